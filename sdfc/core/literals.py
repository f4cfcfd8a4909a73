"""Numbers as GLSL float literals: the one place they are formatted, for the
GLSL writer and the acceleration grids alike."""

from __future__ import annotations

import math

import numpy as np


def literal(x: float) -> str:
    """A GLSL float literal that round-trips ``x``; refuses NaN and infinity."""
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"cannot write {x!r} as a GLSL literal")
    text = repr(x)
    if "e" in text and "." not in text.split("e")[0]:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}.0e{exponent}"
    elif "." not in text and "e" not in text:
        text += ".0"
    return text


def literal32(x: float) -> str:
    """The shortest GLSL float literal that a 32-bit float reads as
    ``float32(x)``: the value a uniform set to ``x`` holds (``0.1`` rather
    than ``0.10000000149011612``); refuses NaN and infinity."""
    f = np.float32(x)
    if not np.isfinite(f):
        raise ValueError(f"cannot write {x!r} as a 32-bit GLSL literal")
    short = float(str(f))
    # Exact whether the compiler reads the text straight to 32 bits or
    # through a double first; otherwise write the float32 value in full.
    return literal(short if np.float32(short) == f else float(f))
