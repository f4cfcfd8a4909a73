"""Stage ``lower``: scene tree -> deduplicated DAG of lowered nodes.

Lowering expands macro rows (a pyramid into half-spaces, a polyline into round
cones), fuses every chain of affine transforms into one transform (a plain
offset when the chain only translates, a 3x4 matrix otherwise, plus a distance
factor, the smallest singular value, when it scales), folds constants (see
``fold``: identity nodes, nested unions), turns node colours into ``paint``
nodes, merges identical subtrees, and annotates each lowered node with its
Lipschitz bound, exactness and bounding box from the operation table.

A row whose second helper is combined by min (``Post`` mode "min": repetitions
and circular arrays, a bound on the copies in the other cells) gets its child
clipped to the child's box: intersection(box, child), the box grown by
``CLIP_PAD`` of its size.  The cell-wall bound (the distance to the cell's walls
plus the child's clearance from them) agrees with the child's copies across a
wall only where the child's value there is at least that clearance; an exact
child's is (it is at least the distance to its box), a bound's need not be (a
blend that leaves its far field out, a smooth union on a grid, an
intersection, a non-uniform scale), and where it is not the field jumps at
the walls.  The box's distance is at least the clearance on every wall and
below the child's distance everywhere (the child lies in its box), so the clip
changes nothing but the values of a bound between the shape and the walls, and
the margin the row reads from the clipped child's box holds whatever kind of
bound the child is.  (The copies' box is still the row's rule over the child's
own box.)  This needs the declared boxes to hold their shapes, which
the tests check for every row.
It is a pure function of the tree and never recurses (expansions are lowered
on their own, one level deep).
"""

from __future__ import annotations

import hashlib
import struct
from collections.abc import Collection
from typing import NamedTuple

import numpy as np
from msgspec.structs import force_setattr

from ..core import ops
from ..core.errors import SceneError
from ..core.ir import TRANSFORM_KINDS, LNode, Lowered, NodeKind, kind_of
from ..core.nodes import Node, build
from ..core.ops import Box
from ..core.ops.core import translated
from ..core.rows import Rows
from .fold import Folder
from .verify import verify_lowered, verifying

_EYE3 = np.eye(3)
# A clip box's growth over the child's box, in units of the box's reach (the
# largest coordinate or size): far above float32's rounding of both distances,
# so that on a face of a shape that touches its box the child's value (and
# colour) wins.
CLIP_PAD = 1e-5


class _Interner:
    """Merges lowered nodes with the same content."""

    def __init__(self) -> None:
        self.nodes: dict[bytes, LNode] = {}

    def __call__(self, node: LNode) -> LNode:
        h = hashlib.blake2b(digest_size=16)
        h.update(f"{node.kind}/{node.op}/{node.scale is not None}/{node.exact}/"
                 f"{node.lean}".encode())
        h.update(_pack(node.args) + _pack(node.scale or 0.0) + _pack(node.lipschitz))
        h.update(np.asarray(node.bounds, dtype=np.float64).tobytes())
        for c in node.children:
            h.update(c.digest)
        key = h.digest()
        if key not in self.nodes:
            force_setattr(node, "digest", key)
            self.nodes[key] = node
        return self.nodes[key]


def lower(root: Node, held: Collection[bytes] = frozenset(), fold: bool = True) -> Lowered:
    """Lower a scene tree (pure; see the module docstring).  ``held``: digests of
    the nodes whose numbers change over time, which no fold reads; ``fold``
    False lowers without constant folding."""
    inexact: list[str] = []
    low = _lower_tree(root, Folder(_Interner(), root, held, fold), inexact, _first_paths(root))
    out = Lowered(low, root.count, len(root.unique()), _count(low), tuple(inexact))
    if verifying():
        verify_lowered(out)
    return out


def lowered_nodes(root: Node) -> dict[bytes, LNode]:
    """The lowered node of every distinct subtree of ``root``, by its digest."""
    done: dict[bytes, LNode] = {}
    _lower_tree(root, Folder(_Interner(), root), [], _first_paths(root), done)
    return done


def _lower_tree(root: Node, folder: Folder, inexact: list[str],
                paths: dict[bytes, str], done: dict[bytes, LNode] | None = None) -> LNode:
    done = {} if done is None else done
    for node in root.unique():
        try:
            low = _lower_node(node, [done[c.digest] for c in node.children], folder, inexact)
        except SceneError as exc:  # a rule refused: name the node it belongs to
            where = paths.get(node.digest, "")
            raise SceneError(f"{where}/{exc.path.lstrip('/')}", exc.expected, exc.got,
                             show_got=exc.show_got) from None
        if node.color is not None:
            low = folder.intern(LNode(NodeKind.PAINT, "paint", (node.color,), (low,),
                                      lipschitz=low.lipschitz, exact=low.exact,
                                      bounds=low.bounds))
        done[node.digest] = low
    return done[root.digest]


def _lower_node(node: Node, kids: list[LNode], folder: Folder,
                inexact: list[str]) -> LNode:
    spec = node.spec
    params = node.param_dict()
    if spec.expand is not None:
        sub = _lower_tree(build(spec.expand(params, node.children)), folder, inexact, {})
        low = LNode(sub.kind, sub.op, sub.args, sub.children, sub.scale,
                    lipschitz=spec.lipschitz(params, kids), exact=spec.exact(params, kids),
                    bounds=spec.bounds(params, kids), forward=sub.forward)
    elif spec.category == "transform":
        low = _fuse(spec, params, kids[0])
    else:
        # The child clipped to its box (the module docstring): its numbers and
        # slope from the clip, the box of the copies from the child's own.
        given = [_clipped(kids[0], folder)] if kids and clips(spec, kids[0]) else kids
        low = LNode(kind_of(spec.category), node.op, spec.shader_args(params, given),
                    tuple(given), lipschitz=spec.lipschitz(params, given),
                    exact=spec.exact(params, given), bounds=spec.bounds(params, kids))
    low = folder(node, kids, low)
    if (spec.category != "field" and not low.exact and all(k.exact for k in kids)
            and node.op not in inexact):
        inexact.append(node.op)
    return low


class _Clip(NamedTuple):
    """What a row's rules read of a clipped child (``ops.core.Info``)."""

    lipschitz: float
    exact: bool
    bounds: Box


def clips(spec: ops.Op, child) -> bool:
    """Whether ``spec``'s ``child`` (an ``ops.core.Info``) is clipped to its box
    (the module docstring): under a row whose second helper is combined by min,
    where the box is closed along some axis."""
    return spec.post is not None and spec.post.mode == "min" and bool(
        np.any(np.isfinite(child.bounds[0]) & np.isfinite(child.bounds[1])))


def clip_info(child) -> _Clip:
    """The rules' view of ``child`` clipped to its box: the box grown by
    CLIP_PAD of its reach (along its closed axes), a bound of the child's slope
    and the box's."""
    lo, hi = (np.asarray(b, dtype=np.float64) for b in child.bounds)
    closed = np.isfinite(lo) & np.isfinite(hi)
    reach = max(float(np.max(np.abs(lo[closed]))), float(np.max(np.abs(hi[closed]))),
                float(np.max(hi[closed] - lo[closed])))
    pad = CLIP_PAD * reach if reach > 0 else CLIP_PAD
    spec = ops.get("intersection")
    return _Clip(spec.lipschitz({}, (child, _BOX_INFO)), False, (lo - pad, hi + pad))


_BOX_INFO = _Clip(1.0, True, ops.INF_BOX)


def _clip_frame(box: Box) -> tuple[np.ndarray, dict]:
    """The rows [I | -centre] of the map from space to the clip box's frame (a
    row of zeros along an open axis: the box's distance does not depend on that
    coordinate) and the box row's parameters (its size along an open axis: 1,
    of no effect at 0)."""
    lo, hi = box
    closed = np.isfinite(lo) & np.isfinite(hi)
    rows = np.zeros((3, 4))
    for i in np.flatnonzero(closed):
        rows[i, i] = 1.0
        rows[i, 3] = -float((lo[i] + hi[i]) * 0.5)
    size = np.where(closed, np.where(closed, hi, 1.0) - np.where(closed, lo, 0.0), 1.0)
    return rows, {"size": tuple(float(x) for x in size)}


def clip_value(box: Box, q: np.ndarray, d: np.ndarray) -> np.ndarray:
    """intersection(box, d) at the child's points ``q`` (N, 3) over ``box`` (a
    ``clip_info`` box), its value ``d`` (N, 4): the tree walk's form of the clip,
    the same operations as the lines of ``_clipped``."""
    rows, size = _clip_frame(box)
    spec = ops.get("box")
    closed = rows[:, :3].any(axis=1)
    if closed.all():  # a translation (``_clipped``)
        local = q - (-rows[:, 3])
    else:
        local = translated("sdc_affine")(q, *(tuple(r) for r in rows))
    return translated("sdc_intersection")(
        ops.leaf(spec.numpy(local, *spec.shader_args(size))), d)


def _clipped(child: LNode, folder: Folder) -> LNode:
    """intersection(box, child) over the clip box (``clip_info``): the box goes
    first, so that on a tie the child's colour wins."""
    info = clip_info(child)
    rows, size = _clip_frame(info.bounds)
    box_spec = ops.get("box")
    box = folder.intern(LNode(NodeKind.PRIMITIVE, "box", box_spec.shader_args(size), (),
                              bounds=box_spec.bounds(size, ())))
    closed = rows[:, :3].any(axis=1)
    open_box = (np.where(closed, info.bounds[0], -np.inf), np.where(closed, info.bounds[1], np.inf))
    if closed.all():
        forward = np.eye(4)
        forward[:3, 3] = -rows[:, 3]
        moved = LNode(NodeKind.TRANSLATE, NodeKind.TRANSLATE,
                      (tuple(float(x) for x in -rows[:, 3]),), (box,),
                      bounds=open_box, forward=forward)
    else:  # a projection along the open axes: no forward matrix
        moved = LNode(NodeKind.AFFINE, NodeKind.AFFINE, tuple(tuple(r) for r in rows), (box,),
                      bounds=open_box)
    kids = (folder.intern(moved), child)
    return folder.intern(LNode(NodeKind.COMBINATOR, "intersection",
                               ops.get("intersection").shader_args({}, kids), kids,
                               lipschitz=info.lipschitz, exact=info.exact, bounds=info.bounds))


def _fuse(spec: ops.Op, params: dict, child: LNode) -> LNode:
    """Transform ``spec`` applied over ``child``, fused with it if it is a transform."""
    matrix = spec.affine(params)
    translate_only = spec.name == "translate"
    scales = spec.scales
    if child.kind in TRANSFORM_KINDS:
        matrix = matrix @ child.forward
        translate_only = translate_only and child.kind is NodeKind.TRANSLATE
        scales = scales or child.scale is not None
        child = child.children[0]
    linear = matrix[:3, :3]
    # Rotations and offsets only: an orthogonal matrix is a similarity and has
    # no factor, so the SVD (most of the lowering of large scenes) is skipped;
    # the test passes only where the SVD's would.
    if not scales and np.abs(linear.T @ linear - _EYE3).max() <= 1e-13:
        sv, similar = None, True
    else:
        sv = np.linalg.svd(linear, compute_uv=False)
        similar = sv[0] - sv[-1] <= 1e-12 * sv[0]
    if translate_only:
        kind, args = NodeKind.TRANSLATE, (tuple(matrix[:3, 3]),)
    elif sv is None:  # orthogonal: the inverse is the transpose, moved back
        inverse = np.empty((3, 4))
        inverse[:, :3] = linear.T
        inverse[:, 3] = -(linear.T @ matrix[:3, 3])
        kind, args = NodeKind.AFFINE, tuple(tuple(row) for row in inverse)
    else:
        kind, args = NodeKind.AFFINE, tuple(tuple(row) for row in np.linalg.inv(matrix)[:3])
    return LNode(kind, kind, args, (child,), scale=float(sv[-1]) if scales else None,
                 lipschitz=child.lipschitz, exact=child.exact and similar,
                 bounds=_transform_box(matrix, child.bounds), forward=matrix)


def _transform_box(matrix: np.ndarray, box: Box) -> Box:
    """The box around the moved box: its centre moved, its half sizes through
    |M| (the extent of the moved corners along each axis).  An axis the box
    leaves open (a 2D shape's z) opens the axes the matrix sends it to."""
    lo, hi = (np.asarray(b, dtype=np.float64) for b in box)
    linear = matrix[:3, :3]
    shut = np.isfinite(lo) & np.isfinite(hi)
    if not shut.any():
        return ops.INF_BOX
    centre = linear[:, shut] @ ((lo[shut] + hi[shut]) * 0.5) + matrix[:3, 3]
    half = np.abs(linear[:, shut]) @ ((hi[shut] - lo[shut]) * 0.5)
    if shut.all():
        return centre - half, centre + half
    opened = np.any(linear[:, ~shut] != 0, axis=1)
    return np.where(opened, -np.inf, centre - half), np.where(opened, np.inf, centre + half)


def _first_paths(root: Node) -> dict[bytes, str]:
    """JSON pointer of the first place each distinct subtree appears."""
    paths = {root.digest: "/scene"}
    stack = [root]
    while stack:
        node = stack.pop()
        for i, c in enumerate(node.children):
            if c.digest not in paths:
                paths[c.digest] = f"{paths[node.digest]}/children/{i}"
                stack.append(c)
    return paths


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
    if isinstance(value, Rows):  # an array argument held by numpy: hashed once
        return b"[" + value.digest + b"]"
    if isinstance(value, tuple):
        if not any(isinstance(v, (tuple, Rows)) for v in value):  # flat numbers: one pack
            return b"(" + struct.pack(f"<{len(value)}d", *map(float, value)) + b")"
        return b"(" + b"".join(_pack(v) for v in value) + b")"
    return struct.pack("<d", float(value))
