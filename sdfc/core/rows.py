"""An array argument of a helper: N vec4s held as one read-only numpy block.

A picture's texels, a mesh's samples and a font's cells are some 10^5 vec4s;
made into Python tuples and back they cost more than the draw of a mesh's
first block.  ``Rows`` keeps them as a (N, 4) float64 array, hashed once, and
the compiler places them as they are (``compiler.lower``'s node digest, the
program's numbers in ``compiler.linearize``, ``formulas.split_data`` for the
tree walks).  Every row that has an array argument gives it as Rows (a
polygon's vertices too); a tuple of 4-tuples, which the consumers also take,
is for arrays written by hand.
"""

from __future__ import annotations

import hashlib

import numpy as np


class Rows:
    """N vec4s, read-only; equal (and hashed) by their numbers."""

    __slots__ = ("array", "digest")

    def __init__(self, values: object) -> None:
        array = np.array(values, dtype=np.float64).reshape(-1, 4)
        array.setflags(write=False)
        self.array = array
        self.digest = hashlib.blake2b(array.tobytes(), digest_size=16).digest()

    def __len__(self) -> int:
        return len(self.array)

    def __array__(self, dtype: object = None, copy: object = None) -> np.ndarray:
        if dtype is not None:
            return self.array.astype(dtype)
        return self.array.copy() if copy else self.array

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Rows) and other.digest == self.digest

    def __hash__(self) -> int:
        return hash(self.digest)

    def __repr__(self) -> str:
        return f"Rows({len(self)} vec4s)"


def is_array(value: object) -> bool:
    """Whether a helper argument is an array of vec4s (Rows or a tuple of 4-tuples)."""
    return isinstance(value, Rows) or (isinstance(value, tuple) and bool(value)
                                        and isinstance(value[0], tuple))


def as_array(value: Rows | tuple) -> np.ndarray:
    """An array argument as a (N, 4) float64 array."""
    if isinstance(value, Rows):
        return value.array
    table = np.asarray(value, np.float64)
    if table.shape != (len(value), 4):
        raise ValueError(f"an array argument is made of vec4s, not of shape {table.shape}")
    return table
