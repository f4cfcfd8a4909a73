"""Stage ``lower``: scene tree -> deduplicated DAG of lowered nodes.

Lowering fuses every chain of affine transforms into one transform (a plain
offset when the chain only translates, a 3x4 matrix otherwise, plus a distance
factor when it scales), turns node colours into ``paint`` nodes, merges
identical subtrees, and annotates each lowered node with its Lipschitz bound,
exactness and bounding box from the operation table.  It is a pure function
of the tree and never recurses.
"""

from __future__ import annotations

import hashlib
import struct
from dataclasses import dataclass, field

import numpy as np

from . import ops
from .nodes import Node
from .ops import Box


@dataclass(frozen=True, eq=False)
class LNode:
    """A lowered node.

    ``kind`` is ``prim`` or ``comb`` (``op`` names the table row), ``translate``
    or ``affine`` (``args`` holds the offset, or the three rows of the inverse
    matrix; ``scale`` the distance factor or None), or ``paint`` (``args`` holds
    the colour).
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
    digest: bytes = b""

    def shape(self) -> tuple:
        """What the generated code depends on (numbers excluded)."""
        return (self.kind, self.op, self.scale is not None, len(self.children))


@dataclass(frozen=True)
class Lowered:
    """The lowered DAG and what the compiler reports about it."""

    root: LNode
    nodes_in: int        # nodes of the tree as written
    nodes_unique: int    # distinct subtrees of the tree
    nodes_lowered: int   # distinct lowered nodes (after fusion and dedup)
    inexact: tuple[str, ...]  # ops whose result is only a bound


def lower(root: Node) -> Lowered:
    """Lower a scene tree (pure; see the module docstring)."""
    interned: dict[bytes, LNode] = {}

    def intern(node: LNode) -> LNode:
        h = hashlib.blake2b(digest_size=16)
        h.update(f"{node.kind}/{node.op}/{node.scale is not None}".encode())
        h.update(_pack(node.args) + _pack(node.scale or 0.0))
        for c in node.children:
            h.update(c.digest)
        key = h.digest()
        if key not in interned:
            object.__setattr__(node, "digest", key)
            interned[key] = node
        return interned[key]

    done: dict[bytes, LNode] = {}
    inexact: list[str] = []
    for node in root.unique():
        spec = node.spec
        params = node.param_dict()
        kids = [done[c.digest] for c in node.children]
        if spec.category == "primitive":
            low = LNode("prim", node.op, spec.shader_args(params), (),
                        lipschitz=spec.lipschitz(params, []), exact=spec.exact(params, []),
                        bounds=spec.bounds(params, []))
        elif spec.category == "combinator":
            low = LNode("comb", node.op, (), tuple(kids),
                        lipschitz=spec.lipschitz(params, [k.lipschitz for k in kids]),
                        exact=spec.exact(params, [k.exact for k in kids]),
                        bounds=spec.bounds(params, [k.bounds for k in kids]))
        else:
            low = _fuse(spec, params, kids[0])
        if not low.exact and all(k.exact for k in kids) and node.op not in inexact:
            inexact.append(node.op)
        low = intern(low)
        if node.color is not None:
            low = intern(LNode("paint", "paint", (node.color,), (low,), lipschitz=low.lipschitz,
                               exact=low.exact, bounds=low.bounds))
        done[node.digest] = low
    return Lowered(done[root.digest], root.count, len(done), _count(done[root.digest]),
                   tuple(inexact))


def _fuse(spec: ops.Op, params: dict, child: LNode) -> LNode:
    """Transform ``spec`` applied over ``child``, fused with it if it is a transform."""
    matrix, factor = spec.affine(params)
    translate_only = spec.name == "translate"
    scale = factor if spec.name == "scale" else None
    if child.kind in ("translate", "affine"):
        matrix = matrix @ child.forward
        translate_only = translate_only and child.kind == "translate"
        if child.scale is not None:
            scale = (scale if scale is not None else 1.0) * child.scale
        child = child.children[0]
    inverse = np.linalg.inv(matrix)
    if translate_only:
        kind, args = "translate", (tuple(matrix[:3, 3]),)
    else:
        kind, args = "affine", tuple(tuple(row) for row in inverse[:3])
    return LNode(kind, kind, args, (child,), scale=scale, lipschitz=child.lipschitz,
                 exact=child.exact, bounds=_transform_box(matrix, child.bounds),
                 forward=matrix)


def _transform_box(matrix: np.ndarray, box: Box) -> Box:
    lo, hi = box
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        return ops.INF_BOX
    corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    moved = corners @ matrix.T
    return moved[:, :3].min(axis=0), moved[:, :3].max(axis=0)


def _count(root: LNode) -> int:
    seen = {root.digest}
    stack = [root]
    while stack:
        for c in stack.pop().children:
            if c.digest not in seen:
                seen.add(c.digest)
                stack.append(c)
    return len(seen)


def _pack(value) -> bytes:
    if isinstance(value, tuple):
        return b"(" + b"".join(_pack(v) for v in value) + b")"
    return struct.pack("<d", float(value))
