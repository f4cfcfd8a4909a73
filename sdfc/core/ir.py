"""The compiler's intermediate forms, shared by every stage after ``lower``.

``LNode``/``Lowered``: the deduplicated DAG that ``sdfc.compiler.lower`` makes;
``Slot``/``Line``/``Function``/``Program``: the SSA program that
``sdfc.compiler.linearize`` makes of it and that the GLSL writer, the numpy
reference and the GL runner read.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import ops
from .ops import Box

# Lowered kinds: the row categories, plus the forms the compiler introduces.
KIND_OF_CATEGORY = {"primitive": "prim", "combinator": "comb", "modifier": "mod",
                    "warp": "warp", "field": "field", "blend": "blend"}


@dataclass(frozen=True, eq=False)
class LNode:
    """A lowered node.

    ``kind`` is ``prim``, ``comb``, ``mod``, ``warp``, ``field`` or ``blend``
    (``op`` names the table row and ``args`` holds the helper's numbers),
    ``translate`` or ``affine`` (``args`` holds the offset, or the three rows
    of the inverse matrix; ``scale`` the distance factor or None), or
    ``paint`` (``args`` holds the colour).
    """

    kind: str
    op: str
    args: tuple
    children: tuple[LNode, ...]
    scale: float | None = None
    lipschitz: float = 1.0
    exact: bool = True
    bounds: Box = ops.INF_BOX
    forward: np.ndarray | None = field(default=None, repr=False)  # xform: world matrix
    lean: bool = False  # computed by the row's lean helper (``Op.lean``; ``args`` are its)
    digest: bytes = b""

    def shape(self) -> tuple:
        """What the generated code depends on (numbers excluded)."""
        return (self.kind, self.op, self.scale is not None, len(self.children), self.lean)

    @property
    def helper(self) -> str:
        """The GLSL helper (and numpy twin's name) of a row's node."""
        spec = ops.get(self.op)
        return spec.lean.glsl if self.lean else spec.glsl


@dataclass(frozen=True)
class Lowered:
    """The lowered DAG and what the compiler reports about it."""

    root: LNode
    nodes_in: int        # nodes of the tree as written
    nodes_unique: int    # distinct subtrees of the tree
    nodes_lowered: int   # distinct lowered nodes (after fusion and dedup)
    inexact: tuple[str, ...]  # ops whose result is only a bound though their children are exact



@dataclass(frozen=True)
class Slot:
    """A number (``width`` floats) stored at ``index``.xyzw[offset:]."""

    index: int
    offset: int
    width: int
    value: tuple

    def swizzle(self) -> str:
        return "xyzw"[self.offset:self.offset + self.width]


@dataclass(frozen=True)
class Line:
    """``dst = wrap(helper(args..., slots...))``.

    ``type`` is ``point`` (vec3), ``dist`` (vec4: distance and colour),
    ``field`` (vec2: a blob's field and support distance) or ``scalar``
    (float); ``op`` names the table row or lowered form it comes from;
    ``helper`` is the GLSL function (numpy twin in the reference), except for
    the forms written inline: ``input``, ``translate`` (p - offset), ``call``
    (of ``callee``), ``group`` (an acceleration group ``callee``, see
    sdfc/compiler/accel/build.py) and ``group_bound`` (that group's local bound).
    """

    dst: int
    type: str
    op: str
    args: tuple[int, ...]
    slots: tuple[Slot, ...] = ()
    callee: str = ""
    helper: str = ""
    wrap: str = ""


@dataclass(frozen=True)
class Function:
    name: str
    lines: tuple[Line, ...]
    result: int
    comment: str
    digest: bytes = b""  # of the lowered node the function computes


@dataclass(frozen=True)
class Program:
    """The whole scene as SSA: ``functions[-1]`` is the scene function and
    ``bound`` its local Lipschitz bound along a segment (sdfc/compiler/segment.py)."""

    functions: tuple[Function, ...]
    slots: int
    values: np.ndarray  # (slots, 4) float64
    lowered: Lowered
    bound: tuple[Function, ...]  # sdc_bound last
    groups: tuple = ()  # accel.Group, evaluated from ``table``
    table: np.ndarray | None = None  # (rows, accel.TEX_WIDTH, 4) float32
    # Where the numbers start in ``table`` when there are more of them than a
    # uniform array may hold (``PARAM_VECTORS``); None: the uniform ``sdc_p``.
    params_base: int | None = None
    # Per group, (field, slot) of the numbers its GLSL reads (compiler/accel/header.py).
    headers: tuple[tuple[tuple[str, Slot], ...], ...] = ()

    @property
    def lipschitz(self) -> float:
        return self.lowered.root.lipschitz

    @property
    def exact(self) -> bool:
        return self.lowered.root.exact

    @property
    def bounds(self):
        return self.lowered.root.bounds



def callees_first(done: dict[str, Function], order: list[str]) -> list[str]:
    """Function names ordered so that each comes after every function it calls."""
    out: list[str] = []
    placed: set[str] = set()
    for start in order:
        stack = [(start, False)]
        while stack:
            name, expanded = stack.pop()
            if name in placed:
                continue
            if expanded:
                placed.add(name)
                out.append(name)
                continue
            stack.append((name, True))
            stack.extend((line.callee, False) for line in done[name].lines
                         if line.callee and line.callee not in placed)
    return out
