"""Typed parameters of operations: validation, defaults and JSON Schema.

A ``Param`` is one entry of an operation's row in the table (see ``ops.py``).
It turns a raw JSON or Python value into the canonical value stored in a node
(a float, an int, a str, or a tuple of floats) and explains in words what it
expected when it refuses one.
"""

from __future__ import annotations

import math
import os
import sys
import warnings
from typing import Any

from msgspec import Struct

from . import assets
from .errors import SceneError, one_line

REQUIRED: Any = object()  # marker: the parameter has no default

# Every number of a scene is used as a 32-bit float by the shader, often squared
# or summed with others (lengths, norms, products of a radius and a rate): so a
# number's magnitude is at most MAX_MAGNITUDE and, unless it is 0, at least
# MIN_MAGNITUDE, which keeps it, its square and the norm of a vector of three of
# them finite and normal in float32 (whose range is about 1.2e-38 to 3.4e38).
MAX_MAGNITUDE = 1e18
MIN_MAGNITUDE = 1e-18
MAGNITUDE_TEXT = "(each number of magnitude at most 1e18 and, unless 0, at least 1e-18: " \
    "32-bit floats with room for squares)"
# Integers go to the shader as 32-bit ints.
MAX_INT = 2 ** 31 - 1

KINDS = ("float", "vec2", "vec3", "int", "enum", "color", "floats", "vec2s", "vec3s", "text",
         "file")


class Param(Struct, frozen=True):
    """One parameter of an operation.

    ``kind`` is one of ``float``, ``vec2``, ``vec3``, ``int``, ``enum``, ``color``,
    or a list: ``floats``, ``vec2s`` (2D points, as a polygon's) or ``vec3s``;
    ``text`` is a string of ``min_items`` to ``max_items`` characters, ``file``
    the path of a file, stored resolved (``sdfc.core.assets.resolve``: in a scene
    file, relative to its folder and within it);
    ``minimum``/``maximum`` bound every component (``exclusive`` makes the
    minimum strict); ``nonzero`` refuses the zero vector.
    """

    name: str
    kind: str
    doc: str
    default: Any = REQUIRED
    minimum: float | None = None
    maximum: float | None = None
    exclusive: bool = False
    nonzero: bool = False
    choices: tuple[str, ...] = ()
    min_items: int = 1  # floats / vec2s / vec3s: list lengths accepted
    max_items: int | None = None
    noun: str = "file"  # file: what the file holds, in errors ("font file"); its
    # suffixes are ``choices`` (".ttf", ".otf")

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    @property
    def width(self) -> int:
        """Number of floats the value occupies."""
        return 3 if self.kind in ("vec3", "color") else 2 if self.kind == "vec2" else 1

    def _items(self) -> str:
        if self.max_items == self.min_items:
            return f"{self.min_items}"
        if self.max_items is None:
            return f"{self.min_items} or more"
        return f"{self.min_items} to {self.max_items}"

    def expected(self) -> str:
        """Words for what this parameter accepts, used in error messages."""
        if self.kind == "enum":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind == "text":
            return f"a string of {self._items()} characters"
        if self.kind == "file":
            return f"the path of a {self.noun}"
        noun = {
            "floats": f"an array of {self._items()} finite numbers",
            "vec2s": f"an array of {self._items()} points [x, y]",
            "vec3s": f"an array of {self._items()} points [x, y, z]",
            "float": "a finite number",
            "int": "an integer",
            "vec2": "an array of 2 finite numbers",
            "vec3": "an array of 3 finite numbers",
            "color": "an array of 3 numbers in [0, 1]",
        }[self.kind]
        limits = []
        if self.minimum is not None and self.kind != "color":
            limits.append(("> " if self.exclusive else ">= ") + _num(self.minimum))
        if self.maximum is not None and self.kind != "color":
            limits.append("<= " + _num(self.maximum))
        if self.nonzero:
            limits.append("not all zero")
        return noun + (" " + " and ".join(limits) if limits else "")

    def check(self, value: Any, path: str) -> Any:
        """Validate ``value`` and return its canonical form, or raise SceneError."""
        if self.kind == "enum":
            if not isinstance(value, str) or value not in self.choices:
                raise SceneError(path, self.expected(), value, noun=self.name,
                                 choices=self.choices)
            return value
        if self.kind == "text":
            n = len(value) if isinstance(value, str) else -1
            if n < self.min_items or (self.max_items is not None and n > self.max_items):
                raise SceneError(path, self.expected(), value)
            return value
        if self.kind == "file":
            if not isinstance(value, (str, os.PathLike)):
                raise SceneError(path, self.expected(), value)
            return assets.resolve(os.fspath(value), path, self.noun)
        if self.kind == "int":
            if isinstance(value, bool) or not isinstance(value, int):
                if not (isinstance(value, float) and value.is_integer()):
                    raise SceneError(path, self.expected(), value)
            if not -MAX_INT <= value <= MAX_INT:
                raise SceneError(path, f"{self.expected()} of magnitude at most {MAX_INT}",
                                 value)
            value = int(value)
            self._check_range((value,), path, value)
            return value
        if self.kind == "float":
            number = _finite(value)
            if number is None:
                raise SceneError(path, self.expected(), value)
            self._check_range((number,), path, value)
            self._check_magnitude((number,), path, value)
            return number
        if self.kind in ("floats", "vec2s", "vec3s"):
            return self._check_list(value, path)
        # vec2 / vec3 / color
        if not isinstance(value, (list, tuple)) or len(value) != self.width:
            raise SceneError(path, self.expected(), value)
        numbers = tuple(_finite(v) for v in value)
        if any(n is None for n in numbers):
            raise SceneError(path, self.expected(), value)
        self._check_range(numbers, path, value)
        if self.nonzero and not any(numbers):
            raise SceneError(path, self.expected(), value)
        self._check_magnitude(numbers, path, value)
        return numbers

    def _check_list(self, value: Any, path: str) -> tuple:
        n = len(value) if isinstance(value, (list, tuple)) else -1
        if n < self.min_items or (self.max_items is not None and n > self.max_items):
            raise SceneError(path, self.expected(), value)
        if self.kind == "floats":
            numbers = tuple(_finite(v) for v in value)
            if any(x is None for x in numbers):
                raise SceneError(path, self.expected(), value)
            self._check_range(numbers, path, value)
            self._check_magnitude(numbers, path, value)
            return numbers
        item = Param(self.name, self.kind[:-1], self.doc)
        return tuple(item.check(v, f"{path}/{i}") for i, v in enumerate(value))

    def _check_range(self, numbers: tuple, path: str, raw: Any) -> None:
        lo, hi = (0.0, 1.0) if self.kind == "color" else (self.minimum, self.maximum)
        for n in numbers:
            if lo is not None and (n < lo or (self.exclusive and n == lo)):
                raise SceneError(path, self.expected(), raw)
            if hi is not None and n > hi:
                raise SceneError(path, self.expected(), raw)

    def _check_magnitude(self, numbers: tuple, path: str, raw: Any) -> None:
        for n in numbers:
            if abs(n) > MAX_MAGNITUDE or (n != 0 and abs(n) < MIN_MAGNITUDE):
                raise SceneError(path, f"{self.expected()} {MAGNITUDE_TEXT}", raw)

    def to_json(self, value: Any) -> Any:
        if self.kind in ("vec2s", "vec3s"):
            return [list(v) for v in value]
        return list(value) if self.width > 1 or self.kind == "floats" else value

    def schema(self) -> dict:
        """The JSON Schema of this parameter."""
        if self.kind == "enum":
            out: dict = {"enum": list(self.choices)}
        elif self.kind == "text":
            out = {"type": "string", "minLength": self.min_items}
            if self.max_items is not None:
                out["maxLength"] = self.max_items
        elif self.kind == "file":
            out = {"type": "string", "minLength": 1, "maxLength": assets.MAX_PATH_CHARS}
        elif self.kind in ("floats", "vec2s", "vec3s"):
            n = 2 if self.kind == "vec2s" else 3
            item = ({"type": "number", **self._range_schema()} if self.kind == "floats" else
                    {"type": "array", "items": {"type": "number"}, "minItems": n, "maxItems": n})
            out = {"type": "array", "items": item, "minItems": self.min_items}
            if self.max_items is not None:
                out["maxItems"] = self.max_items
        elif self.kind in ("float", "int"):
            out = {"type": "number" if self.kind == "float" else "integer"}
            out.update(self._range_schema())
        else:
            item = {"type": "number"}
            if self.kind == "color":
                item.update(minimum=0, maximum=1)
            else:
                item.update(self._range_schema())
            out = {"type": "array", "items": item, "minItems": self.width,
                   "maxItems": self.width}
        out["description"] = self.doc
        if not self.required and self.default is not None:
            out["default"] = self.to_json(self.default)
        return out

    def _range_schema(self) -> dict:
        out: dict = {}
        if self.minimum is not None:
            out["exclusiveMinimum" if self.exclusive else "minimum"] = self.minimum
        if self.maximum is not None:
            out["maximum"] = self.maximum
        return out


_PACKAGE = os.path.dirname(os.path.dirname(os.path.abspath(__file__))) + os.sep


class AngleUnitWarning(UserWarning):
    """An angle in degrees that equals a common angle in radians (pi / 2, pi...):
    almost surely given in the wrong unit."""


_RADIAN_VALUES = {f"{name}": value for name, value in (
    ("pi/6", math.pi / 6), ("pi/4", math.pi / 4), ("pi/3", math.pi / 3),
    ("pi/2", math.pi / 2), ("2pi/3", 2 * math.pi / 3), ("3pi/4", 3 * math.pi / 4),
    ("pi", math.pi), ("3pi/2", 3 * math.pi / 2), ("2pi", 2 * math.pi))}


def warn_if_radians(degrees: float, where: str) -> None:
    """Warn (``AngleUnitWarning``) when an angle sdfc takes in degrees equals, within
    1e-6, a common angle in radians: ``rotate_x(math.pi / 2)`` turns by 1.57 degrees."""
    for name, value in _RADIAN_VALUES.items():
        if abs(abs(degrees) - value) <= 1e-6:
            sign = "-" if degrees < 0 else ""
            level, frame = 1, sys._getframe(0)  # point at the first caller outside sdfc
            while frame is not None and frame.f_code.co_filename.startswith(_PACKAGE):
                frame, level = frame.f_back, level + 1
            warnings.warn(AngleUnitWarning(
                f"{one_line(where)}: {degrees:.7g} is {sign}{name}: sdfc takes angles in "
                f"degrees (this turns by {degrees:.3g} degrees); for {sign}{name} radians "
                f"give {math.degrees(degrees):.6g}"), stacklevel=level)
            return


def _finite(value: Any) -> float | None:
    """``value`` as a finite float, or None (not a number, infinite, NaN, or an
    integer too large for a float)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    try:
        number = float(value)
    except OverflowError:
        return None
    return number if math.isfinite(number) else None


def finite_number(value: Any) -> float | None:
    """``value`` as a finite float within the magnitudes a scene accepts (see
    ``MAX_MAGNITUDE``), or None."""
    number = _finite(value)
    if number is None or abs(number) > MAX_MAGNITUDE or (
            number != 0 and abs(number) < MIN_MAGNITUDE):
        return None
    return number


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else repr(x)
