"""Typed parameters of operations: validation, defaults and JSON Schema.

A ``Param`` is one entry of an operation's row in the table (see ``ops.py``).
It turns a raw JSON or Python value into the canonical value stored in a node
(a float, an int, a str, or a tuple of floats) and explains in words what it
expected when it refuses one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .errors import SceneError

REQUIRED: Any = object()  # marker: the parameter has no default

KINDS = ("float", "vec3", "int", "enum", "color", "floats", "vec3s")


@dataclass(frozen=True)
class Param:
    """One parameter of an operation.

    ``kind`` is one of ``float``, ``vec3``, ``int``, ``enum`` or ``color``;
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
    min_items: int = 1  # floats / vec3s: list lengths accepted
    max_items: int | None = None

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    @property
    def width(self) -> int:
        """Number of floats the value occupies."""
        return 3 if self.kind in ("vec3", "color") else 1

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
        noun = {
            "floats": f"an array of {self._items()} finite numbers",
            "vec3s": f"an array of {self._items()} points [x, y, z]",
            "float": "a finite number",
            "int": "an integer",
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
                raise SceneError(path, self.expected(), value)
            return value
        if self.kind == "int":
            if isinstance(value, bool) or not isinstance(value, int):
                if not (isinstance(value, float) and value.is_integer()):
                    raise SceneError(path, self.expected(), value)
            value = int(value)
            self._check_range((value,), path, value)
            return value
        if self.kind == "float":
            number = _finite(value)
            if number is None:
                raise SceneError(path, self.expected(), value)
            self._check_range((number,), path, value)
            return number
        if self.kind in ("floats", "vec3s"):
            return self._check_list(value, path)
        # vec3 / color
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            raise SceneError(path, self.expected(), value)
        numbers = tuple(_finite(v) for v in value)
        if any(n is None for n in numbers):
            raise SceneError(path, self.expected(), value)
        self._check_range(numbers, path, value)
        if self.nonzero and not any(numbers):
            raise SceneError(path, self.expected(), value)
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
            return numbers
        item = Param(self.name, "vec3", self.doc)
        return tuple(item.check(v, f"{path}/{i}") for i, v in enumerate(value))

    def _check_range(self, numbers: tuple, path: str, raw: Any) -> None:
        lo, hi = (0.0, 1.0) if self.kind == "color" else (self.minimum, self.maximum)
        for n in numbers:
            if lo is not None and (n < lo or (self.exclusive and n == lo)):
                raise SceneError(path, self.expected(), raw)
            if hi is not None and n > hi:
                raise SceneError(path, self.expected(), raw)

    def to_json(self, value: Any) -> Any:
        if self.kind == "vec3s":
            return [list(v) for v in value]
        return list(value) if self.width == 3 or self.kind == "floats" else value

    def schema(self) -> dict:
        """The JSON Schema of this parameter."""
        if self.kind == "enum":
            out: dict = {"enum": list(self.choices)}
        elif self.kind in ("floats", "vec3s"):
            item = ({"type": "number", **self._range_schema()} if self.kind == "floats" else
                    {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3})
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
            out = {"type": "array", "items": item, "minItems": 3, "maxItems": 3}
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


def _finite(value: Any) -> float | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    number = float(value)
    return number if math.isfinite(number) else None


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else repr(x)
