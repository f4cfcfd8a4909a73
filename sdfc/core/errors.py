"""Exceptions sdfc raises, each with a message written for people.

The CLI maps each class to an exit code (see ``EXIT_CODES``), so the code that
raises decides what the user sees, in one place.
"""

from __future__ import annotations

import re
import signal
import threading
from typing import Any


class SdfcError(Exception):
    """Base class of every error sdfc raises on purpose."""

    exit_code = 2


class Interrupted(KeyboardInterrupt):
    """SIGTERM (or SIGINT) arrived: stop, clean up; the CLI exits with 128 + signum."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def raise_interrupted(signum: int, frame: Any) -> None:
    """A signal handler: raise Interrupted, once (further ``signum`` are
    ignored, so that the clean-up and the report finish)."""
    signal.signal(signum, signal.SIG_IGN)
    raise Interrupted(signum)


def catch_sigterm() -> Any:
    """Make SIGTERM raise Interrupted, as Ctrl-C raises KeyboardInterrupt: the
    handler it replaces, for ``restore_sigterm`` (None off the main thread,
    where handlers cannot be set and nothing changes)."""
    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGTERM, raise_interrupted)


def restore_sigterm(previous: Any) -> None:
    if previous is not None:
        signal.signal(signal.SIGTERM, previous)


def stopping_signal(exc: KeyboardInterrupt) -> int:
    """The signal a KeyboardInterrupt stands for: SIGTERM's Interrupted, else SIGINT."""
    return exc.signum if isinstance(exc, Interrupted) else signal.SIGINT.value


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
        where = f"{one_line(self.source)}: " if self.source else ""
        tail = f", got {describe(self.got)}" if self.show_got else ""
        return one_line(f"{where}{_clip(self.path)}: {self.expected}{tail}")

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


# Control characters (C0, DEL, C1) and the Unicode line and paragraph separators:
# what could break a message into several lines or move the terminal's cursor.
_CONTROL = re.compile("[\x00-\x1f\x7f-\x9f\u2028\u2029]")


def one_line(text: object) -> str:
    """``text`` with every control character written as an escape (``\\n``,
    ``\\x1b``...): one line, whatever a file name or a key holds."""
    return _CONTROL.sub(lambda m: _ESCAPES.get(m.group(), f"\\x{ord(m.group()):02x}")
                        if ord(m.group()) < 0x100 else f"\\u{ord(m.group()):04x}", str(text))


_ESCAPES = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def _clip(text: str, limit: int = 200) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


def describe(value: object) -> str:
    """What ``value`` is, for an error message: numbers, booleans and null as they
    are, any other value by its type and size only.  The content of a string,
    array or object never reaches a message (or a batch report): a file that is
    not a scene may hold a secret."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, BigNumber):
        return f"a number of {value.digits} digits"
    if isinstance(value, int):
        if abs(value) < 10 ** 24:
            return str(value)
        return f"an integer of about {int(value.bit_length() * 0.30103) + 1} digits"
    if isinstance(value, float):
        return "NaN" if value != value else repr(float(value))
    if isinstance(value, str):
        return f"a string of {len(value)} characters" if value else "an empty string"
    if isinstance(value, (list, tuple)):
        n = len(value)
        if 0 < n <= 4 and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                              and not isinstance(v, BigNumber) and abs(v) < 10 ** 24
                              for v in value):
            return "[" + ", ".join(describe(v) for v in value) + "]"
        return f"an array of {n} item{'s' if n != 1 else ''}"
    if isinstance(value, dict):
        n = len(value)
        return f"an object of {n} field{'s' if n != 1 else ''}"
    name = getattr(value, "op", None)
    kind = type(value).__name__
    return f"a {kind} ({name})" if isinstance(name, str) else f"a value of type {kind}"


class BigNumber(float):
    """A JSON number with too many digits to be read as one (it stands in, as
    infinity, for the number; ``digits`` counts them)."""

    digits: int

    def __new__(cls, digits: int) -> BigNumber:
        self = super().__new__(cls, float("inf"))
        self.digits = digits
        return self


def escape(key: str) -> str:
    """``key`` as one JSON pointer segment (RFC 6901)."""
    return key.replace("~", "~0").replace("/", "~1")


class TracerWarning(UserWarning):
    """The driver ended some pixels' tracing loop before the tracer decided
    them (a hit or a miss): those pixels may differ from the numpy reference.
    Mesa's llvmpipe caps a shader's loop iterations (about 65,535 in all,
    inner loops of the scene included); lower max_steps or use a tracer
    that takes fewer steps."""
