"""Edits of numbers in JSON text that keep everything else of the text.

``sdfc view`` saves the panel's values by replacing the characters of each
edited number (its span in the file) and nothing else: the other content,
the key order, and the spacing and line breaks of the file stay as
the user wrote them.  The scan is iterative, so any nesting depth the loader
accepts is fine here too.
"""

from __future__ import annotations

import json
import math
from typing import Any

_WS = " \t\n\r"
_NUMBER = json.scanner.NUMBER_RE  # the json module's own pattern of a number


class EditError(ValueError):
    """An edit names no number of the document or gives a value that is not one."""


def split_pointer(pointer: str) -> list[str]:
    """The segments of a JSON pointer (RFC 6901)."""
    if pointer == "":
        return []
    if not pointer.startswith("/"):
        raise EditError(f"{pointer!r} is not a JSON pointer (it starts with '/')")
    return [s.replace("~1", "/").replace("~0", "~") for s in pointer[1:].split("/")]


def get(doc: Any, pointer: str) -> Any:
    """The value at ``pointer`` in the parsed document ``doc``."""
    node = doc
    for seg in split_pointer(pointer):
        if isinstance(node, dict) and seg in node:
            node = node[seg]
        elif isinstance(node, list) and seg.isdigit() and int(seg) < len(node):
            node = node[int(seg)]
        else:
            raise EditError(f"{pointer}: no such value in the scene file")
    return node


def check_number(pointer: str, doc: Any, value: Any) -> int | float:
    """``value`` if it may replace the number at ``pointer`` of ``doc``."""
    old = get(doc, pointer)
    if isinstance(old, bool) or not isinstance(old, int | float):
        raise EditError(f"{pointer}: not a number in the scene file")
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise EditError(f"{pointer}: expected a finite number")
    return value


def apply(doc: Any, edits: dict[str, int | float]) -> Any:
    """A copy of ``doc`` with each number at a pointer of ``edits`` replaced."""
    out = json.loads(json.dumps(doc))
    for pointer, value in edits.items():
        value = check_number(pointer, out, value)
        *head, last = split_pointer(pointer)
        parent = out
        for seg in head:
            parent = parent[int(seg)] if isinstance(parent, list) else parent[seg]
        parent[int(last) if isinstance(parent, list) else last] = value
    return out


def number_text(value: int | float) -> str:
    """The shortest JSON text of ``value`` (an integral value without '.0')."""
    if isinstance(value, int):
        return str(value)
    if value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return repr(float(value))


def span(text: str, pointer: str) -> tuple[int, int]:
    """Start and end offsets in ``text`` of the number at ``pointer`` (the
    last member of a name that occurs twice, as the parser reads it)."""
    pos = _skip_ws(text, 0)
    for seg in split_pointer(pointer):
        if pos >= len(text):
            break
        if text[pos] == "{":
            pos = _member(text, pos, seg)
        elif text[pos] == "[" and seg.isdigit():
            pos = _element(text, pos, int(seg))
        else:
            pos = -1
        if pos < 0:
            raise EditError(f"{pointer}: no such value in the scene file")
    m = _NUMBER.match(text, pos)
    if not m:
        raise EditError(f"{pointer}: not a number in the scene file")
    return m.start(), m.end()


def replace_numbers(text: str, edits: dict[str, int | float]) -> str:
    """``text`` with the number at each pointer of ``edits`` replaced, and
    every other character kept.  Raises ``EditError`` if a pointer names no
    number; the result is checked to parse to the document with the edits
    applied and nothing else changed."""
    want = apply(json.loads(text), edits)  # checks every pointer and value first
    spans = sorted(((span(text, p), number_text(v)) for p, v in edits.items()), reverse=True)
    out = text
    for (start, end), new in spans:
        out = out[:start] + new + out[end:]
    if json.loads(out) != want:
        raise EditError("the edited file does not read back as the edited values")
    return out


def _skip_ws(text: str, pos: int) -> int:
    while pos < len(text) and text[pos] in _WS:
        pos += 1
    return pos


def _string_end(text: str, pos: int) -> tuple[str, int]:
    value, end = json.decoder.scanstring(text, pos + 1)
    return value, end


def _value_end(text: str, pos: int) -> int:
    """The offset just after the value starting at ``pos`` (brackets counted,
    strings skipped whole, so a bracket inside a string does not count)."""
    if text[pos] == '"':
        return _string_end(text, pos)[1]
    if text[pos] not in "[{":  # a number, true, false or null
        while pos < len(text) and text[pos] not in ",]}" + _WS:
            pos += 1
        return pos
    depth = 0
    while pos < len(text):
        c = text[pos]
        if c == '"':
            pos = _string_end(text, pos)[1]
            continue
        if c in "[{":
            depth += 1
        elif c in "]}":
            depth -= 1
            if depth == 0:
                return pos + 1
        pos += 1
    return pos


def _member(text: str, pos: int, name: str) -> int:
    """Offset of the value of the last member ``name`` of the object at ``pos``."""
    found = -1
    pos = _skip_ws(text, pos + 1)
    while pos < len(text) and text[pos] != "}":
        key, pos = _string_end(text, pos)
        pos = _skip_ws(text, pos) + 1  # the colon
        pos = _skip_ws(text, pos)
        if key == name:
            found = pos
        pos = _skip_ws(text, _value_end(text, pos))
        if pos < len(text) and text[pos] == ",":
            pos = _skip_ws(text, pos + 1)
    return found


def _element(text: str, pos: int, index: int) -> int:
    """Offset of element ``index`` of the array at ``pos``."""
    pos = _skip_ws(text, pos + 1)
    i = 0
    while pos < len(text) and text[pos] != "]":
        if i == index:
            return pos
        pos = _skip_ws(text, _value_end(text, pos))
        if pos < len(text) and text[pos] == ",":
            pos = _skip_ws(text, pos + 1)
        i += 1
    return -1
