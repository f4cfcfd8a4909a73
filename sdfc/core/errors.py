"""Exceptions sdfc raises, each with a message written for people.

The CLI maps each class to an exit code (see ``EXIT_CODES``), so the code that
raises decides what the user sees, in one place.
"""

from __future__ import annotations

import re
import signal
import threading
from collections.abc import Iterable, Sequence
from typing import Any

from . import lazy

difflib = lazy.module("difflib")  # for a near miss, when a name is wrong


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
    ``expected`` says what would have been accepted.  The message quotes
    ``got`` (see ``quote``); with ``summary`` only its type and size (a value
    of a file not yet known to be a scene).  A name chosen from a fixed set
    gives its ``noun`` and the set, ``choices``: the message then reads
    ``unknown op 'spherre' (did you mean 'sphere'?); expected ...``.
    """

    def __init__(self, path: str, expected: str, got: object = None,
                 source: str | None = None, *, show_got: bool = True,
                 noun: str | None = None, choices: Sequence[str] = (),
                 summary: bool = False) -> None:
        self.path = path or "/"
        self.expected = expected
        self.got = got
        self.show_got = show_got
        self.source = source
        self.noun = noun
        self.choices = tuple(choices)
        self.summary = summary
        super().__init__(self._format())

    def _format(self) -> str:
        where = f"{one_line(self.source)}: " if self.source else ""
        return one_line(f"{where}{_clip(self.path)}: {self.detail()}")

    def detail(self, expected: str = "") -> str:
        """The message without the file and the path: what was expected (after the
        word ``expected``, as command-line options put it), what was given."""
        if not self.show_got:
            return expected + self.expected
        if self.summary:
            return f"{expected}{self.expected}, got {summarize(self.got)}"
        if self.noun is not None and isinstance(self.got, str):
            return (f"unknown {self.noun} {quote(self.got)}"
                    f"{did_you_mean(self.got, self.choices)}; expected {self.expected}")
        return (f"{expected}{self.expected}, got {quote(self.got)}"
                f"{did_you_mean(self.got, self.choices)}")

    def moved(self, path: str | None = None, source: str | None = None) -> SceneError:
        """The same error (of the same class) at ``path`` and naming the file
        ``source`` (each kept as it is when not given)."""
        return type(self)(self.path if path is None else path, self.expected, self.got,
                          self.source if source is None else source, show_got=self.show_got,
                          noun=self.noun, choices=self.choices, summary=self.summary)

    def with_source(self, source: str) -> SceneError:
        """The same error, naming the file it came from."""
        return self.moved(source=source)

    @classmethod
    def unknown_field(cls, path: str, key: object, known: Sequence[str],
                      what: str = "field") -> SceneError:
        """The error of the field ``key`` of the object at ``path``, which is none
        of the ``known`` (``what``: the word for one of them): it names the key
        and the known ones closest to it."""
        return cls(f"{path.rstrip('/')}/{escape(str(key))}", f"one of the {what}s "
                   + ", ".join(known), str(key), noun=what, choices=known)


class ManifestError(SceneError):
    """A batch manifest is not valid (``source``, ``path``, ``expected`` and the
    rest as for ``SceneError``)."""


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


# What each exit status of the sdfc command means, for its help and the README.
CHECK_FAILED = 1  # the status of `sdfc check` when it finds differences
SIGNAL_BASE = 128  # stopped by signal N: SIGNAL_BASE + N
EXIT_CODES = {
    0: "success",
    CHECK_FAILED: "sdfc check found differences",
    SdfcError.exit_code: "bad input or usage",
    GLContextError.exit_code: "no usable GL context",
    ShaderError.exit_code: "a bug in sdfc (a shader rejected, an SDFC_VERIFY check failed)",
    BatchError.exit_code: "some jobs of a batch failed (the others completed)",
}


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


QUOTE_LIMIT = 40  # most characters of a string a message quotes
_CONTAINER_LIMIT = 64  # most characters of an array or object it writes out


def quote(value: object, limit: int = QUOTE_LIMIT) -> str:
    """``value`` as an error message shows it, on one line and short.

    A string in single quotes, every character that is not printable (control
    characters, ANSI escapes, line separators, lone surrogates...) and the quote
    and backslash written as escapes, cut after ``limit`` characters of that
    text (``'abc...'... (10,000 characters)``); numbers, booleans and null as
    they are; an array or object written out when it is short, else by its type
    and size (``an array of 1,000 items``)."""
    if isinstance(value, str):
        text, cut = _quote_text(value, limit)
        return f"{text}... ({len(value):,} characters)" if cut else text
    if isinstance(value, (list, tuple, dict)):
        return _written(value, _CONTAINER_LIMIT) or summarize(value)
    return _scalar(value)


def summarize(value: object) -> str:
    """``value`` by its type and size only (``a string of 6 characters``, ``an
    array of 3 items``): for the values of a file not known to be a scene,
    which may be anything (credentials...)."""
    if isinstance(value, str):
        n = len(value)
        return f"a string of {n:,} character{'s' if n != 1 else ''}" if n else "an empty string"
    if isinstance(value, (list, tuple)):
        n = len(value)
        return f"an array of {n:,} item{'s' if n != 1 else ''}"
    if isinstance(value, dict):
        n = len(value)
        return f"an object of {n:,} field{'s' if n != 1 else ''}"
    return _scalar(value)


def _scalar(value: object) -> str:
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
    if isinstance(value, (str, list, tuple, dict)):
        return summarize(value)
    name = getattr(value, "op", None)
    kind = type(value).__name__
    return f"a {kind} ({quote(name)})" if isinstance(name, str) else f"a value of type {kind}"


_ESCAPED = {"\\": "\\\\", "'": "\\'", "\n": "\\n", "\r": "\\r", "\t": "\\t"}


def _escaped(ch: str) -> str:
    if ch in _ESCAPED:
        return _ESCAPED[ch]
    if ch.isprintable():
        return ch
    code = ord(ch)
    return f"\\x{code:02x}" if code < 0x100 else (
        f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}")


def _quote_text(text: str, limit: int) -> tuple[str, bool]:
    """``text`` quoted and escaped, cut once the escaped text passes ``limit``
    characters (an escape is never split), and whether it was cut."""
    out: list[str] = []
    width = 0
    for ch in text:
        piece = _escaped(ch)
        width += len(piece)
        if width > limit:
            return "'" + "".join(out) + "'", True
        out.append(piece)
    return "'" + "".join(out) + "'", False


def _written(value: object, budget: int) -> str | None:
    """A short array or object written out, or None when it takes more than
    ``budget`` characters (a string in it is quoted whole or not at all)."""
    if isinstance(value, str):
        text, cut = _quote_text(value, budget - 2)
        return None if cut else text
    if isinstance(value, (list, tuple, dict)):
        dict_ = isinstance(value, dict)
        parts: list[str] = []
        used = 2
        for item in (value.items() if dict_ else value):
            if dict_:
                key = _written(str(item[0]), budget - used)
                inner = None if key is None else _written(item[1], budget - used - len(key) - 2)
                part = None if inner is None else f"{key}: {inner}"
            else:
                part = _written(item, budget - used)
            if part is None:
                return None
            used += len(part) + (2 if parts else 0)
            if used > budget:
                return None
            parts.append(part)
        return ("{" if dict_ else "[") + ", ".join(parts) + ("}" if dict_ else "]")
    text = _scalar(value)
    return text if len(text) <= budget else None


def did_you_mean(word: object, choices: Iterable[str]) -> str:
    """`` (did you mean 'sphere'?)`` when ``word`` is close to one or a few of
    ``choices`` (``difflib.get_close_matches``, or the start of a name; a name
    that differs only in case or in - for _ first), else an empty string."""
    if not isinstance(word, str) or not word.strip() or len(word) > _MATCH_LIMIT:
        return ""
    names = [c for c in dict.fromkeys(choices) if c != word]
    folded = word.strip().lower().replace("-", "_")
    matches = [c for c in names if c.lower().replace("-", "_") == folded][:1]
    if not matches:
        close = difflib.get_close_matches(word, names, n=3, cutoff=0.6)
        ratio = {m: difflib.SequenceMatcher(None, word, m).ratio() for m in close}
        # those nearly as close as the closest, and those the word begins (at
        # least three letters of them), in the order of ``choices``
        matches = [m for m in names if (m in ratio and ratio[m] >= max(ratio.values()) - 0.1)
                   or (len(folded) >= 3 and m.lower().replace("-", "_").startswith(folded))]
        matches = matches[:3]
    if not matches:
        return ""
    quoted = [quote(m) for m in matches]
    listed = quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " or " + quoted[-1]
    return f" (did you mean {listed}?)"


_MATCH_LIMIT = 64  # a longer word is no misspelt name (and would be slow to compare)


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
