"""Cheaper GLSL for lines whose numbers are literals (the inline targets).

With numbers baked in (the Shadertoy export, ``inline=True``) some helper calls
can be written the way a shader author would: an affine map with zero or unit
entries as the few products it needs, a plane along an axis as one component,
a twist about a coordinate axis as the turn of the two other components.
Drivers that keep IEEE semantics (SwiftShader, which cannot drop ``x * 0.0``:
it is NaN for an infinite x) otherwise pay for every product.  Each form
drops only products by exactly 0 and factors of exactly 1 and keeps the
helper's order of operations for the rest, so values match the helper's but
for the order of a sum (and a twist's component along its axis, which the
helper rounds).  Targets with numbers in uniforms never use them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from ..core.literals import literal32

AXES = "xyz"


def _linear(point: str, coeffs: Sequence[float], const: float) -> str:
    """``coeffs . point + const`` without the zero products and unit factors."""
    terms = []
    for axis, c in zip(AXES, coeffs, strict=True):
        if c == 0.0:
            continue
        term = f"{point}.{axis}" if c in (1.0, -1.0) else f"{literal32(abs(c))} * {point}.{axis}"
        terms.append(("- " if c < 0 else "+ ") + term)
    if const != 0.0 or not terms:
        terms.append(("- " if const < 0 else "+ ") + literal32(abs(const)))
    text = " ".join(terms)
    return text[2:] if text.startswith("+ ") else "-" + text[2:]


def affine(args: Sequence[str], values: Sequence[tuple]) -> str | None:
    """``sdc_affine(p, r0, r1, r2)``: a uniform scale as ``p * s + t``, a map
    with zero entries row by row; None (the helper) for a full matrix."""
    rows = [tuple(float(v) for v in r) for r in values]
    p = args[0]
    m = [r[:3] for r in rows]
    s = m[0][0]
    if all(m[i][j] == (s if i == j else 0.0) for i in range(3) for j in range(3)):
        offset = "vec3(" + ", ".join(literal32(r[3]) for r in rows) + ")"
        return f"{p} * {literal32(s)} + {offset}"
    if not any(c == 0.0 for r in m for c in r):
        return None
    return "vec3(" + ", ".join(_linear(p, r[:3], r[3]) for r in rows) + ")"


def plane(args: Sequence[str], values: Sequence[tuple]) -> str | None:
    """``sdc_plane(p, n, offset)`` with n along an axis: one component."""
    n = tuple(float(v) for v in values[0])
    if sum(c != 0.0 for c in n) != 1 or max(abs(c) for c in n) != 1.0:
        return None
    return _linear(args[0], n, -float(values[1][0]))


def _axis(values: tuple) -> int | None:
    """The index of the coordinate axis a unit vector is (+x, +y or +z), or None."""
    v = tuple(float(c) for c in values)
    return v.index(1.0) if sorted(v) == [0.0, 0.0, 1.0] else None


def _cyclic(a: int) -> tuple[str, str]:
    """The swizzle that puts axis ``a`` first (then the next two in cyclic
    order), and the one that puts such a vector back in x, y, z order."""
    order = AXES[a:] + AXES[:a]
    return order, "".join(AXES[order.index(c)] for c in AXES)


def twist(args: Sequence[str], values: Sequence[tuple]) -> str | None:
    """``sdc_twist(p, axis, rate, radius)`` about +x, +y or +z: the turn of the
    two other components alone (``sdc_twist_axial``)."""
    a = _axis(values[0])
    if a is None:
        return None
    to, back = _cyclic(a)
    call = (f"sdc_twist_axial({args[0]}.{to}, {literal32(float(values[1][0]))}, "
            f"{literal32(float(values[2][0]))})")
    return call if back == AXES else f"{call}.{back}"


def twist_outside(args: Sequence[str], values: Sequence[tuple]) -> str | None:
    """``sdc_twist_outside`` about +x, +y or +z: the distance to the axis from
    the two other components."""
    a = _axis(values[0])
    if a is None:
        return None
    return f"(length({args[0]}.{_cyclic(a)[0][1:]}) - {literal32(float(values[2][0]))})"


# helper -> form(argument names, slot values) -> GLSL expression or None.
FORMS: dict[str, Callable[[Sequence[str], Sequence[tuple]], str | None]] = {
    "sdc_affine": affine,
    "sdc_plane": plane,
    "sdc_twist": twist,
    "sdc_twist_outside": twist_outside,
}


def form(helper: str, args: Sequence[str], values: Sequence[tuple]) -> str | None:
    """The literal form of a call of ``helper``, or None to call it."""
    rule = FORMS.get(helper)
    return rule(args, values) if rule is not None else None
