"""Exceptions sdfc raises, each with a message written for people.

The CLI maps each class to an exit code (see ``EXIT_CODES``), so the code that
raises decides what the user sees, in one place.
"""

from __future__ import annotations


class SdfcError(Exception):
    """Base class of every error sdfc raises on purpose."""

    exit_code = 2


class SceneError(SdfcError, ValueError):
    """A scene (file, dict or Python tree) is not valid.

    ``source`` names the file (or ``<dict>``), ``path`` is the JSON pointer of
    the offending value (for example ``/scene/children/1/radius``) and
    ``expected`` says what would have been accepted.
    """

    def __init__(self, path: str, expected: str, got: object = None,
                 source: str | None = None, *, show_got: bool = True) -> None:
        self.path = path or "/"
        self.expected = expected
        self.got = got
        self.show_got = show_got
        self.source = source
        super().__init__(self._format())

    def _format(self) -> str:
        where = f"{self.source}: " if self.source else ""
        tail = f", got {_short(self.got)}" if self.show_got else ""
        return f"{where}{self.path}: {self.expected}{tail}"

    def with_source(self, source: str) -> SceneError:
        """The same error, naming the file it came from."""
        return SceneError(self.path, self.expected, self.got, source, show_got=self.show_got)


class ManifestError(SceneError):
    """A batch manifest is not valid (``source``, ``path`` and ``expected`` as for
    ``SceneError``)."""

    def with_source(self, source: str) -> ManifestError:
        """The same error, naming the manifest file it came from."""
        return ManifestError(self.path, self.expected, self.got, source,
                             show_got=self.show_got)


class BatchError(SdfcError):
    """Some jobs of a batch failed (the others completed; the report lists each)."""

    exit_code = 5


class UsageError(SdfcError):
    """A command-line or API argument is out of range or malformed."""


class ShaderError(SdfcError):
    """A generated shader failed validation or compilation (a bug in sdfc)."""

    exit_code = 4


class GLContextError(SdfcError):
    """No usable OpenGL context could be created."""

    exit_code = 3


def _short(value: object, limit: int = 60) -> str:
    text = repr(value)
    if isinstance(value, float) and value != value:
        text = "NaN"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def escape(key: str) -> str:
    """``key`` as one JSON pointer segment (RFC 6901)."""
    return key.replace("~", "~0").replace("/", "~1")


class TracerWarning(UserWarning):
    """The driver ended some pixels' tracing loop before the tracer decided
    them (a hit or a miss): those pixels may differ from the numpy reference.
    Mesa's llvmpipe caps a shader's loop iterations (about 65,535 in all,
    inner loops of the scene included); lower max_steps or use a tracer
    that takes fewer steps."""
