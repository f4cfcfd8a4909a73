"""Acceleration of large unions and blends: a grid of per-cell child lists,
evaluated by a loop over a packed table instead of one line of code per child.

A ``union`` or ``smooth_union`` whose children are many primitives of
``KINDS`` (each possibly elongated and rounded, under one affine map, painted
or not; nested hard unions and left-nested chains of blends of one radius
and kernel flattened, see ``members``) becomes a *group*: its
children's numbers go into a float texture (``sdc_table``), a uniform grid over
the group's box is built at compile time, and each cell lists the children that
can be the nearest in that cell (or within the smooth radius of it), the
interval-pruning idea: with U the smallest upper bound of any child's distance
over the cell (|p - x| + d(x) at the farthest p of the cell, x the centre of the
child's box), a child whose box is farther than U + radius from the whole cell
cannot change the result there.  Each list is then cut by the children's
values at the cell's centre (``_refine``: a child more than the cell's
diagonal plus the radius above the nearest one there cannot change it
either).  The generated function finds the point's
cell and folds only its list, in the children's order, with the same helper as
the full fold: for ``union`` the result is the same value and colour; for
``smooth_union`` the same within the blend's rounding.

The grid is the group's box H (the hull of the children's boxes) grown by a
margin m, and the value is stitched to the outside so that it stays
continuous and 1-Lipschitz (times the group's bound) across the grid's walls.
With r the blend radius (0 for ``union``), h(p) = |p - H| - r (the distance to
the hull), e(p) the signed distance to the grid box and c = m - r:

    outside the grid (e > 0):  h(p)
    inside (e <= 0):           min(v(p), max(h(p), c - e(p)))   v: the fold over
                                                              p's cell list

Lower bound: every child lies in its box, inside H, so its distance from p is
at least |p - H|; a polynomial smooth fold of values that are all >= x is
>= x - r (each step subtracts r t^k / 6 or / 4 with t = 1 - |a - b| / r, and
the total x_{k+1} = x_k + (1 - x_k)^3 / 6, in units of r, never passes 1),
hence h is below the group's value outside, and inside min(v, .) <= v.
Continuity: on a wall (e = 0) the point is at least m from H, so h >= m - r =
c - e and the inner max is h; the listed children are all at least |p - H|
away, so v >= h and both sides give h.  Slope: h and c - e are 1-Lipschitz, v
has the group's bound, min and max keep the larger bound, and two pieces that
agree on the wall keep it along any segment that crosses it.
Non-uniform scales: a child's value s_min d(A^-1 p) is only at least
lower = s_min / s_max times its distance to its box, so a child is pruned
only beyond (U + radius) / lower of a cell, h(p) = lower |p - H| - r,
c = lower m - r and the margin grows to (SHADE_BAND + r) / lower.
Exactness: within w of the surface, v <= w (union) while c - e >= c + m - w,
so the value is v wherever w <= m - r / 2.  The margin is at least
``SHADE_BAND`` + r: the grid's value is the full fold wherever normals,
ambient occlusion and soft shadows read it near the surface.

Table layout of a union group (``Group``): per cell one texel (where its
list starts, its length); per list entry the child's whole record, copied
into every list that holds it so that the loop reads consecutive texels with
no index in between: a centre and a code (kind * ``CODE_SCALE`` + child)
when every child is under a plain translation, else the 3x4 inverse rows and
the distance factor, then the kind's arguments packed tight (2 texels for a
translated sphere or box).  A hard union folds the distance alone (the march
reads only that) and keeps the nearest child's code, whose colour texel is
read once after the loop; a smooth union carries the colour in the record.
Copies cost ``COPY_TEXELS`` texels at most a group (16 MiB); longer lists
hold child indices into one record per child instead.

A ``blend`` of many point blobs becomes a ``BlendGroup``: each cell lists the
blobs whose support meets it, so the summed field is the full one, and the
local bound of segment tracing walks the cells along the segment (see
``sdfc.glsl.accel_glsl.glsl_blend``).

Code size then grows with the number of distinct primitive kinds in the group,
not with its children, and each evaluation costs the length of one cell list.
Shadertoy has no textures: that export and ``--inline`` shaders are written
without groups (the html page carries the table).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from msgspec import Struct

from ...core import ops, threads
from ...core.helpers import HELPERS
from ...core.ir import (
    TRANSFORM_KINDS,
    BlendGroup,
    Group,
    Layout,
    LNode,
    NodeKind,
    inverse_rows,
)
from . import BLEND_MIN, GROUP_MIN, STRATEGIES, TEX_WIDTH  # noqa: F401 (quoted as build.*)

KINDS = ("sphere", "box", "rounded_box", "capsule", "torus", "cylinder", "disc", "cone",
         "capped_cone", "round_cone", "octahedron", "hex_prism", "triangle")
MAX_DIM = 48
# A child's code in its record: kind * CODE_SCALE + its index, exact in a
# float32; a float compare picks the kind, a mask the child.
CODE_SCALE = 1 << 20
# Texels of a union group's lists with each entry's record copied in place
# (16 MiB of RGBA32F); longer lists hold child indices instead.
COPY_TEXELS = 1 << 20
KEY_SHIFT = 21  # a (cell, child) sort key: cell << KEY_SHIFT | child, child <= CODE_SCALE
BIG = 1e30  # the hard fold's start: above any child's distance
# A union grid's cell, in units of the box's volume per child: finer cells
# make shorter lists (each entry costs a whole record) for more table texels.
CELL_FACTOR = 0.35
# Distance from the surface (in the group's units) within which a union
# group's value is its full fold: ambient occlusion reads up to 0.13 along the
# normal, a soft shadow's penumbra 8 f / t reads f < t / 8, and shadow rays
# leaving the grid read the hull's distance beyond it.
SHADE_BAND = 0.5
# List entries of a union group up to which the lists are cut by the
# children's values at the cells' centres (``_refine``): 0.15 s a million on
# 2 cores.
REFINE_ENTRIES = 1 << 22


def _layout(affine: bool, widths, smooth: bool, elong: bool = False,
            rounded: bool = False) -> Layout:
    geometry = 12 if affine else 3
    code = geometry if not affine else None
    at = geometry + (0 if affine else 1)
    args = []
    for w in widths:
        offsets = np.concatenate([[0], np.cumsum(w)[:-1]]).astype(int) + at
        args.append(tuple(int(x) for x in offsets))
    at += max(sum(w) for w in widths)
    elong_at = round_at = None
    if elong:
        elong_at, at = at, at + 3
    if rounded:
        round_at, at = at, at + 1
    factor = None
    if affine:
        factor, code, at = at, at + 1, at + 2
    color = None
    if smooth:
        color, at = at, at + 3
    return Layout(affine, int(code), factor, tuple(args), color, -(-at // 4), elong_at,
                  round_at)


class _Inst(Struct, frozen=True):
    """An eligible child: its primitive, the inverse rows and distance factor
    of its transform (``linear``: whether it has a matrix, not only an
    offset), its colour, an elongation's half sizes and a rounding."""

    prim: LNode
    rows: tuple
    factor: float
    color: tuple | None
    half: tuple | None
    round: float
    linear: bool = False


_IDENTITY_ROWS = tuple(tuple(float(x) for x in r) for r in np.eye(3, 4))


def _instance(child: LNode) -> _Inst | None:
    """How a child is evaluated in a group, or None if it cannot be: a
    primitive of ``KINDS``, possibly elongated and rounded (``offset`` by a
    radius >= 0), painted or not, under at most one affine map.  Its box must
    also be bounded (``eligible`` checks all children's at once)."""
    node, color = child, None
    if node.kind is NodeKind.PAINT:
        node, color = node.children[0], node.args[0]
    rows, factor, linear = _IDENTITY_ROWS, 1.0, False
    if node.kind in TRANSFORM_KINDS:
        rows, linear = inverse_rows(node), node.kind is not NodeKind.TRANSLATE
        factor = 1.0 if node.scale is None else node.scale
        node = node.children[0]
    half, rounding = None, 0.0
    while True:
        if node.kind is NodeKind.PAINT:  # the inner colour is the one that shows
            node, color = node.children[0], node.args[0]
        elif node.kind is NodeKind.MODIFIER and node.op == "offset" and node.args[0] >= 0:
            node, rounding = node.children[0], rounding + float(node.args[0])
        elif node.kind is NodeKind.WARP and node.op == "elongate" and half is None:
            node, half = node.children[0], tuple(node.args[0])
        else:
            break
    if node.kind is not NodeKind.PRIMITIVE or node.op not in KINDS or not node.exact:
        return None
    return _Inst(node, rows, factor, color, half, rounding, linear)


def _lowers(inst: list[_Inst], rows: np.ndarray) -> np.ndarray:
    """Per child, ``lower``: its value is at least that times its distance to
    its box (1 for exact distances, s_min / s_max under a non-uniform scale).
    The child's distance in its own space is at least its distance to its box
    there, which is at least the world distance over s_max; times the factor
    s_min.  One batched SVD for all matrices (the same numbers as one call
    each: LAPACK runs on each matrix alike)."""
    lower = np.ones(len(inst))
    m = np.flatnonzero([c.linear for c in inst])
    if len(m):
        sv = np.linalg.svd(rows.reshape(-1, 3, 4)[m, :, :3], compute_uv=False)
        ratio = sv[:, -1] / sv[:, 0]
        lower[m] = np.where(ratio > 1 - 1e-9, 1.0, ratio)  # 1: a rotation
    return lower


def members(node: LNode) -> list[LNode]:
    """The children a union group folds: a hard union's nested hard unions are
    flattened (min is associative, and the last of equal children still wins);
    a smooth union's first child too while it is a smooth union of the same
    radius and kernel (a chain of binary blends folds left to right, as one
    blend of all its children does)."""
    out: list[LNode] = []
    if node.op == "smooth_union":
        chain = [node]
        while (chain[-1].children[0].kind is NodeKind.COMBINATOR
               and chain[-1].children[0].op == "smooth_union"
               and chain[-1].children[0].args == node.args):
            chain.append(chain[-1].children[0])
        out = list(chain[-1].children)
        for n in reversed(chain[:-1]):
            out.extend(n.children[1:])
        return out
    if node.op != "union":
        return list(node.children)
    stack = [node]
    while stack:
        n = stack.pop()
        if n.kind is NodeKind.COMBINATOR and n.op == "union":
            stack.extend(reversed(n.children))
        else:
            out.append(n)
    return out


def regroup(node: LNode, intern: Callable[[LNode], LNode]) -> LNode:
    """A hard union holding GROUP_MIN or more children a grid takes beside others
    it does not (a ground plane, a twisted child), with those children put in a
    union of their own after the others: the same field, and a grid can take
    that inner union (``eligible`` takes a union only if every member is
    groupable).  ``intern`` makes the inner node (``lower``'s interner).  Only
    the node's own children are looked at, so that ``lower``, which calls this
    on every node of a chain of binary unions, stays linear in its size."""
    if node.kind is not NodeKind.COMBINATOR or node.op != "union":
        return node
    groupable = [_instance(k) is not None for k in node.children]
    ok = tuple(k for k, g in zip(node.children, groupable, strict=True) if g)
    rest = tuple(k for k, g in zip(node.children, groupable, strict=True) if not g)
    if not rest or not GROUP_MIN <= len(ok) <= CODE_SCALE:
        return node
    union = ops.get("union")
    inner = intern(LNode(NodeKind.COMBINATOR, "union", (), ok, lipschitz=union.lipschitz({}, ok),
                         exact=union.exact({}, ok), bounds=union.bounds({}, ok)))
    return LNode(NodeKind.COMBINATOR, "union", (), (*rest, inner), lipschitz=node.lipschitz,
                 exact=node.exact, bounds=node.bounds)


def eligible(node: LNode, strategy: str) -> bool:
    """Whether ``node`` becomes a group under ``strategy``."""
    if (strategy == "inline" or node.kind is not NodeKind.COMBINATOR
            or node.op not in ("union", "smooth_union")):
        return False
    kids = members(node)
    if not (2 if strategy == "grid" else GROUP_MIN) <= len(kids) <= CODE_SCALE:
        return False
    if not all(_instance(c) is not None for c in kids):
        return False
    return bool(np.isfinite([(c.bounds[0], c.bounds[1]) for c in kids]).all())


def refusal(root: LNode) -> str:
    """What to do about a scene whose written-out code is too large: the
    largest union's children and why they are not on a grid."""
    best, size = None, 0
    stack, seen = [root], {root.digest}
    while stack:
        node = stack.pop()
        if node.kind is NodeKind.COMBINATOR and node.op in ("union", "smooth_union"):
            k = len(members(node))
            if k > size:
                best, size = node, k
        for c in node.children:
            if c.digest not in seen:
                seen.add(c.digest)
                stack.append(c)
    if best is None or size < 2:
        return "split the scene into smaller ones"
    if eligible(best, "grid"):
        return (f"its {best.op} of {size} children goes on an acceleration grid with accel "
                f"auto or grid, which reads a texture: render it, or export it with its "
                f"table (glsl, webgl2 or html, not inline), not as a standalone shader")
    kids = members(best)
    bad = next((c for c in kids if _instance(c) is None or not ops.core.bounded(c.bounds)),
               kids[0])
    while bad.kind in (NodeKind.PAINT, *TRANSFORM_KINDS) or (bad.kind, bad.op) in (
            (NodeKind.MODIFIER, "offset"), (NodeKind.WARP, "elongate")):
        bad = bad.children[0]
    return (f"its {best.op} of {size} children is written out child by child, since a "
            f"grid takes only primitives ({', '.join(KINDS)}) under transforms, elongate, "
            f"offset and colours, and one child holds {bad.op}: apply {bad.op} to the "
            f"whole union instead of to each child, or split the scene into smaller ones")


def cell_id(ix: np.ndarray, dims) -> np.ndarray:
    """Flat index of grid cells ix (..., 3), x fastest (as in the shaders)."""
    return ix[..., 0] + dims[0] * (ix[..., 1] + dims[1] * ix[..., 2])


def _box_gap(lo_a, hi_a, lo_b, hi_b) -> np.ndarray:
    """Smallest distance between boxes a (..., 3) and b (..., 3)."""
    gap = np.maximum(0, np.maximum(lo_a - hi_b, lo_b - hi_a))
    return np.sqrt(np.sum(gap * gap, -1))


def build(node: LNode, name: str, base: int) -> Group:
    """The group of an eligible union node, its texels starting at ``base``."""
    kids = members(node)
    inst = [_instance(c) for c in kids]
    kinds = tuple(sorted({c.prim.op for c in inst}, key=KINDS.index))
    widths = []
    for k in kinds:
        prim = next(c.prim for c in inst if c.prim.op == k)
        widths.append(tuple(len(a) if isinstance(a, tuple) else 1 for a in prim.args))
    smooth = node.op == "smooth_union"
    n = len(inst)
    rows = np.array([c.rows for c in inst], dtype=np.float64).reshape(n, 12)
    factors = np.array([c.factor for c in inst])
    # Children under a plain translation keep a centre only (no matrix, no
    # factor): q = p - centre.
    affine = bool(np.any(rows.reshape(n, 3, 4)[:, :, :3] != np.eye(3)) or np.any(factors != 1))
    halves = [c.half for c in inst]
    roundings = np.array([c.round for c in inst])
    elong = any(h is not None for h in halves)
    layout = _layout(affine, widths, smooth, elong, bool(np.any(roundings)))
    flat = np.zeros((n, 4 * layout.texels))
    colors = np.tile([-1.0, -1.0, -1.0, 0.0], (n, 1))
    kind_of = np.array([kinds.index(c.prim.op) for c in inst])
    if affine:
        flat[:, :12] = rows
        flat[:, layout.factor] = factors
    else:
        flat[:, :3] = -rows[:, 3::4]
    flat[:, layout.code] = kind_of * CODE_SCALE + np.arange(n)
    for k in range(len(kinds)):
        m = np.flatnonzero(kind_of == k)
        for j, at in enumerate(layout.args[k]):
            flat[m, at:at + widths[k][j]] = np.array(
                [inst[i].prim.args[j] for i in m], dtype=np.float64).reshape(len(m), -1)
    if elong:
        flat[:, layout.elong:layout.elong + 3] = [h or (0.0, 0.0, 0.0) for h in halves]
    if layout.round is not None:
        flat[:, layout.round] = roundings
    painted = np.array([c.color is not None for c in inst])
    if painted.any():
        colors[painted, :3] = [c.color for c in inst if c.color is not None]
        colors[painted, 3] = 1.0
    if layout.color is not None:
        flat[:, layout.color:layout.color + 3] = colors[:, :3]
    data = flat.reshape(len(inst), layout.texels, 4)
    radius, kernel = (node.args[0], node.args[1]) if node.op == "smooth_union" else (0.0, 0.0)

    los = np.array([c.bounds[0] for c in kids])
    his = np.array([c.bounds[1] for c in kids])
    lo, hi = los.min(0), his.max(0)
    extent = float(np.max(hi - lo))
    # The value is exact within margin - radius / 2 of the surface (see the
    # module docstring).
    # Under non-uniform scales the children's values grow more slowly than
    # their distance to the hull (``lower``), and the margin with them.
    lams = _lowers(inst, rows)
    lower = float(lams.min())
    margin = max(2.0 * radius, 0.02 * extent, (SHADE_BAND + radius) / lower)
    hull_lo, hull_hi = lo, hi
    lo, hi = lo - margin, hi + margin
    size = hi - lo
    cell = CELL_FACTOR * float(np.cbrt(np.prod(size) / len(inst)))
    cell = max(cell, float(np.max(size)) / MAX_DIM)
    dims = tuple(int(max(1, min(MAX_DIM, np.ceil(s / cell)))) for s in size)
    # Each child's distance at its box centre x bounds it above everywhere:
    # d(p) <= |p - x| + d(x) (an exact distance is 1-Lipschitz).
    centres = 0.5 * (los + his)
    at_centre = child_distances(data, layout, kinds, widths, centres, HELPERS)
    slack = radius + 1e-6 * extent
    cells, lists = _cell_lists(lo, cell, dims, los, his, centres, at_centre, slack, lams)
    cells, lists = _refine(lo, cell, dims, cells, lists, slack, lambda kids, x: child_distances(
        data[kids], layout, kinds, widths, x, HELPERS))
    copied = len(lists) * layout.texels <= COPY_TEXELS
    lists_base = base + len(cells)
    records_base = lists_base + len(lists) * (layout.texels if copied else 1)
    colors_base = records_base + (0 if copied else len(inst) * layout.texels)
    return Group(name, node.op, kinds, tuple(widths), layout, copied, base, base, lists_base,
                 records_base, colors_base, lo, cell, dims, margin, float(radius),
                 float(kernel), hull_lo, hull_hi, data, colors, cells, lists, lower)


def child_distances(records: np.ndarray, layout: Layout, kinds, widths, x: np.ndarray,
                     helpers: dict) -> np.ndarray:
    """Each child's distance (times its factor) at its point x (n, 3), from its
    records (n, texels, 4), in the records' dtype, as the group's loop
    computes it."""
    flat = records.reshape(len(records), -1)
    if layout.affine:
        rows = flat[:, :12].reshape(-1, 3, 4)
        q = np.einsum("nij,nj->ni", rows[:, :, :3], x) + rows[:, :, 3]
    else:
        q = x - flat[:, :3]
    if layout.elong is not None:
        q = helpers["sdc_elongate"](q, flat[:, layout.elong:layout.elong + 3])
    kind = np.floor(flat[:, layout.code].astype(np.float64) / CODE_SCALE).astype(np.int64)
    out = np.zeros(len(records), records.dtype)
    for k, (kind_name, w_k) in enumerate(zip(kinds, widths, strict=True)):
        m = np.flatnonzero(kind == k)
        if len(m):
            args = [flat[m, a:a + w] if w > 1 else flat[m, a]
                    for a, w in zip(layout.args[k], w_k, strict=True)]
            out[m] = helpers[ops.get(kind_name).glsl](q[m], *args)
    if layout.round is not None:
        out = out - flat[:, layout.round]
    if layout.affine:
        out = out * flat[:, layout.factor]
    return out.astype(records.dtype)


def _cell_lists(lo, cell, dims, los, his, centres, at_centre, slack, lower=None
                ) -> tuple[np.ndarray, np.ndarray]:
    """Per cell (x fastest), the children that may matter there (see the module
    docstring), in the children's order.  Linear in the children and the
    entries: an upper bound per cell, then candidate (child, block of cells)
    pairs refined down an octree, then their cells, all vectorised."""
    dims_a = np.array(dims)
    n = len(los)
    upper = _upper_bounds(lo, cell, dims_a, centres, at_centre)
    # A child can only matter in cells within U + slack of its box; where U +
    # slack < 0 (a cell deep inside a child) every child whose box meets the
    # cell may, and the one that gave U is among them.
    reach = np.maximum(upper + slack, 0.0)
    # A child's value is at least lower times its distance to its box: it is
    # out of reach r farther than r / lower from the box.
    inv = 1.0 / (np.ones(n) if lower is None else np.asarray(lower, dtype=np.float64))
    # An octree over the grid, each block with the largest reach of its
    # cells: a child whose box is farther from a block than that matters
    # nowhere in it; the pairs kept at one level are split in eight below.
    levels = max(0, int(np.ceil(np.log2(max(dims)))) - 2)
    side = 1 << levels
    bdims = -(-dims_a // side)
    breach = _block_reach(reach, dims, side, bdims)
    # The top level: every child against every block, axis by axis.
    g2 = [_axis_gap2(lo[k], side * cell, np.arange(bdims[k])[None], los[:, k, None],
                     his[:, k, None]) for k in range(3)]
    gap = np.sqrt((g2[0][:, None, None, :] + g2[1][:, None, :, None]) + g2[2][:, :, None, None])
    keep = gap <= breach.reshape(tuple(bdims[::-1]))[None] * inv[:, None, None, None]
    child, bz, by, bx = np.nonzero(keep)
    block = [bx, by, bz]
    while side > 2:
        side //= 2
        bdims = -(-dims_a // side)
        breach = _block_reach(reach, dims, side, bdims)
        child, block = _split(lo, side * cell, bdims, child, block, 2, breach, inv, los, his)
    key = _cells_of(lo, cell, dims_a, child, block, side, bdims, breach, reach, inv, los, his)
    # One sort of the int64 keys (cell, child) puts each list in the children's
    # order (the pairs are distinct).
    key.sort()
    ncells = int(np.prod(dims_a))
    starts = np.searchsorted(key, np.arange(ncells + 1, dtype=np.int64) << KEY_SHIFT)
    cells = np.zeros((ncells, 4))
    cells[:, 0] = starts[:-1]
    cells[:, 1] = np.diff(starts)
    return cells, (key & ((1 << KEY_SHIFT) - 1)).astype(np.float64)


def _refine(lo, cell: float, dims, cells: np.ndarray, lists: np.ndarray, slack: float,
            distance: Callable[[np.ndarray, np.ndarray], np.ndarray]
            ) -> tuple[np.ndarray, np.ndarray]:
    """The cell lists cut down by each listed child's value at the cell's
    centre (``distance(children, points)``): every kind is 1-Lipschitz (the
    table's bound, kept under the group's maps and factors), so over a cell
    of half-diagonal w a child's value is at least v(centre) - w and the
    nearest child's at most min v(centre) + w; a child with v(centre) >
    min v(centre) + 2 w + slack is beyond the reach of the module
    docstring's test everywhere in the cell.  The box test alone bounds a
    child by its box and a cell's nearest value by the children's box
    centres, which for rotated and elongated children keeps three times as
    many.  Lists of more than REFINE_ENTRIES entries in all are kept as they
    are (their centre values would cost more than the rest of the build)."""
    entries = len(lists)
    if not 0 < entries <= REFINE_ENTRIES:
        return cells, lists
    counts = cells[:, 1].astype(np.int64)
    cell_of = np.repeat(np.arange(len(counts)), counts)
    kids = lists.astype(np.int64)
    dims_a = np.array(dims)

    def values(span: tuple[int, int]) -> np.ndarray:
        c = cell_of[span[0]:span[1]]
        ix = np.stack([c % dims_a[0], c // dims_a[0] % dims_a[1], c // (dims_a[0] * dims_a[1])],
                      axis=-1)
        return distance(kids[span[0]:span[1]], lo + (ix + 0.5) * cell)

    v = np.concatenate(list(threads.parallel_map(values, threads.spans(entries, most=1 << 16))))
    live = np.flatnonzero(counts)
    nearest = np.full(len(counts), np.inf)
    nearest[live] = np.minimum.reduceat(v, cells[live, 0].astype(np.int64))
    keep = v <= nearest[cell_of] + cell * np.sqrt(3.0) + slack
    out = np.zeros_like(cells)
    out[:, 1] = np.bincount(cell_of[keep], minlength=len(counts))
    out[1:, 0] = np.cumsum(out[:-1, 1])
    return out, lists[keep]


def _axis_gap2(lo: float, step: float, coords: np.ndarray, box_lo: np.ndarray,
               box_hi: np.ndarray) -> np.ndarray:
    """Squared gap along one axis between blocks lo + coords * step .. + step
    and boxes box_lo..box_hi, in the arithmetic of ``_box_gap`` (so that the
    sums of the three axes are its squares to the bit)."""
    b_lo = lo + coords * step
    gap = np.maximum(0, np.maximum(b_lo - box_hi, box_lo - (b_lo + step)))
    return gap * gap


def _gap_tables(lo, step: float, bdims, los: np.ndarray, his: np.ndarray) -> list:
    """Per axis, the squared gap of every child's box to every block
    coordinate of side ``step`` (flat, a row of bdims[k] + 1 per child: the
    last column, past the grid, is inf and never kept, the limits being
    finite).  A row per child: smaller than its pairs."""
    tables = []
    for k in range(3):
        table = np.full((len(los), int(bdims[k]) + 1), np.inf)
        table[:, :-1] = _axis_gap2(lo[k], step, np.arange(int(bdims[k]))[None],
                                   los[:, k, None], his[:, k, None])
        tables.append(table.ravel())
    return tables


def _octants(coords: list, g2: list, bdims, limit: np.ndarray, scaled: np.ndarray):
    """For each of the sub-blocks (ox, oy, oz) of a chunk of pairs, given per
    axis their coordinates (ways, m) and squared gaps: the flat ids (m,) and
    whether each pair is kept there."""
    ways = len(coords[0])
    xs = coords[0]
    ys = coords[1] * bdims[0]  # x + X (y + Y z) = x + X y + X Y z, exact in int64
    zs = coords[2] * (bdims[0] * bdims[1])
    for ox in range(ways):
        for oy in range(ways):
            # (x + y) + z: the order of np.sum over the last axis in _box_gap.
            gxy = g2[0][ox] + g2[1][oy]
            ixy = xs[ox] + ys[oy]
            for oz in range(ways):
                ids = ixy + zs[oz]
                yield ids, np.sqrt(gxy + g2[2][oz]) <= limit.take(ids) * scaled


def _split(lo, step: float, bdims: np.ndarray, child: np.ndarray, block: list, ways: int,
           limit: np.ndarray, inv: np.ndarray, los: np.ndarray, his: np.ndarray,
           chunk: int = 1 << 16) -> tuple[np.ndarray, list]:
    """Pairs (child, block) split into ``ways``**3 sub-blocks of side ``step``
    each, kept where the child's box is within limit[sub-block] * inv[child]
    of it: the kept children and sub-block coordinates [x, y, z].
    Separable: a squared gap is looked up per axis, then the three are summed
    per sub-block."""
    tables = _gap_tables(lo, step, bdims, los, his)
    offsets = np.arange(ways)[:, None]
    out_child, out_ids = [], []
    for s in range(0, len(child), chunk):
        c = child[s:s + chunk]
        coords, g2 = [], []
        for k in range(3):
            sub = ways * block[k][None, s:s + chunk] + offsets
            g2.append(tables[k].take(c * (int(bdims[k]) + 1) + sub))
            coords.append(np.minimum(sub, bdims[k] - 1))
        for ids, ok in _octants(coords, g2, bdims, limit, inv.take(c)):
            out_ids.append(ids.compress(ok))  # compress: much faster than a mask index
            out_child.append(c.compress(ok))
    ids = np.concatenate(out_ids) if out_ids else np.zeros(0, np.int64)
    cat = [ids % bdims[0], ids // bdims[0] % bdims[1], ids // (bdims[0] * bdims[1])]
    return (np.concatenate(out_child) if out_child else np.zeros(0, np.int64)), cat


def _cells_of(lo, cell: float, dims_a: np.ndarray, child: np.ndarray, block: list, side: int,
              bdims: np.ndarray, breach: np.ndarray, reach: np.ndarray, inv: np.ndarray,
              los: np.ndarray, his: np.ndarray, chunk: int = 1 << 16) -> np.ndarray:
    """The kept (cell, child) pairs of pairs (child, block of side**3 cells),
    as keys cell << KEY_SHIFT | child: the block's cells within the block's
    reach of the box (per axis, as whole cells), then each against the reach
    of its own."""
    tables = _gap_tables(lo, cell, dims_a, los, his)
    offsets = np.arange(side)[:, None]
    los_t, his_t = np.ascontiguousarray(los.T), np.ascontiguousarray(his.T)
    out = []
    for s in range(0, len(child), chunk):
        c = child[s:s + chunk]
        b = [x[s:s + chunk] for x in block]
        grow = breach.take(b[0] + bdims[0] * (b[1] + bdims[1] * b[2])) * inv.take(c)
        coords, g2 = [], []
        for k in range(3):
            top = dims_a[k] - 1
            first = np.clip(np.floor((los_t[k].take(c) - grow - lo[k]) / cell), 0, top)
            last = np.clip(np.floor((his_t[k].take(c) + grow - lo[k]) / cell), 0, top)
            first, last = first.astype(np.int64), last.astype(np.int64)
            sub = side * b[k][None] + offsets
            g = tables[k].take(c * (int(dims_a[k]) + 1) + sub)
            np.putmask(g, (sub < first) | (sub > last), np.inf)
            g2.append(g)
            coords.append(np.minimum(sub, top))
        for ids, ok in _octants(coords, g2, dims_a, reach, inv.take(c)):
            ids <<= KEY_SHIFT
            ids |= c
            out.append(ids.compress(ok))
    return np.concatenate(out) if out else np.zeros(0, np.int64)


def _block_reach(reach: np.ndarray, dims, side: int, bdims: np.ndarray) -> np.ndarray:
    """The largest of ``reach`` (per cell, x fastest) over each block of
    side**3 cells (flat, x fastest over blocks ``bdims``)."""
    pad = np.zeros(tuple(bdims[::-1] * side))
    pad[:dims[2], :dims[1], :dims[0]] = reach.reshape(dims[::-1])
    return pad.reshape(bdims[2], side, bdims[1], side, bdims[0], side).max((1, 3, 5)).reshape(-1)


def _upper_bounds(lo, cell, dims_a, centres, at_centre) -> np.ndarray:
    """An upper bound of the fold's distance over each cell (flat, x fastest):
    the smallest |p - x| + d(x) at the cell's farthest p over the children
    whose centres x lie in the 27 cells around it, then relaxed through the
    grid: moving a cell by o moves its farthest point by at most |o|, so
    U(c) <= U(c + o) + |o|."""
    dims = tuple(int(d) for d in dims_a)
    ncells = int(np.prod(dims_a))
    home = np.clip(np.floor((centres - lo) / cell).astype(np.int64), 0, dims_a - 1)
    upper = np.full(ncells, np.inf)
    for o in np.stack(np.meshgrid(*[np.arange(-1, 2)] * 3, indexing="ij"), -1).reshape(-1, 3):
        ix = home + o
        ok = np.all((ix >= 0) & (ix < dims_a), -1)
        c_lo = lo + ix[ok] * cell
        far = np.maximum(np.abs(c_lo + cell - centres[ok]), np.abs(centres[ok] - c_lo))
        np.minimum.at(upper, cell_id(ix[ok], dims),
                      np.sqrt(np.sum(far * far, -1)) + at_centre[ok])
    u = upper.reshape(dims[::-1])  # (z, y, x)
    # The 26 neighbours, as offsets of the (z, y, x) array.
    offsets = [o for o in np.ndindex(3, 3, 3) if o != (1, 1, 1)]
    for _ in range(int(dims_a.sum()) + 1):
        before = u.copy()
        for o in offsets:
            d = np.array(o) - 1
            step = cell * float(np.sqrt(np.sum(d * d)))
            dst = tuple(slice(max(0, -k), n - max(0, k)) for k, n in zip(d, u.shape, strict=True))
            src = tuple(slice(max(0, k), n - max(0, -k)) for k, n in zip(d, u.shape, strict=True))
            np.minimum(u[dst], u[src] + step, out=u[dst])
        if np.array_equal(before, u):
            break
    return u.reshape(-1)


def _ranges(lo, cell, dims_a, box_lo, box_hi) -> tuple[np.ndarray, np.ndarray]:
    """The first and last cell (inclusive, clipped to the grid) that boxes
    box_lo..box_hi (n, 3) meet."""
    top = np.asarray(dims_a) - 1
    a = np.clip(np.floor((box_lo - lo) / cell), 0, top).astype(np.int64)
    b = np.clip(np.floor((box_hi - lo) / cell), 0, top).astype(np.int64)
    return a, b


def _expand(a: np.ndarray, b: np.ndarray, budget: int = 1 << 20):
    """Every cell of the inclusive ranges a[k]..b[k] (n, 3), in chunks of
    about ``budget`` cells: (owner k, cell index (m, 3)) per chunk."""
    ext = np.maximum(b - a + 1, 0)
    count = np.prod(ext, -1)
    ends = np.cumsum(count)
    start, n = 0, len(a)
    while start < n:
        base = int(ends[start - 1]) if start else 0
        stop = max(int(np.searchsorted(ends, base + budget, "right")), start + 1)
        cnt = count[start:stop]
        owner = np.repeat(np.arange(start, stop), cnt)
        local = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        e = ext[owner]
        x = local % e[:, 0]
        rest = local // e[:, 0]
        ix = a[owner] + np.stack([x, rest % e[:, 1], rest // e[:, 1]], -1)
        yield owner, ix
        start = stop


def _gather(lo, cell, dims, a, b, owner_of, keep) -> tuple[np.ndarray, np.ndarray]:
    """Cell lists from candidate cell ranges a[k]..b[k] of child owner_of[k],
    filtered by ``keep(children, cell corners, cell ids)``: per cell (list
    offset, count, 0, 0), and the lists' child indices, each list in the
    children's order (each (child, cell) pair at most once)."""
    dims_a = np.array(dims)
    cells_of, children_of = [], []
    for k, ix in _expand(a, b):
        ids = cell_id(ix, dims)
        child = owner_of[k]
        ok = keep(child, lo + ix * cell, ids)
        cells_of.append(ids[ok])
        children_of.append(child[ok])
    cell_of = np.concatenate(cells_of) if cells_of else np.zeros(0, np.int64)
    child_of = np.concatenate(children_of) if children_of else np.zeros(0, np.int64)
    # One sort of int64 keys, not a lexsort of two arrays (the pairs are distinct).
    key = np.sort((cell_of << KEY_SHIFT) | child_of)
    counts = np.bincount(cell_of, minlength=int(np.prod(dims_a)))
    cells = np.zeros((len(counts), 4))
    cells[:, 1] = counts
    cells[1:, 0] = np.cumsum(counts)[:-1]
    return cells, (key & ((1 << KEY_SHIFT) - 1)).astype(np.float64)


def _lists(lo, cell, dims, box_lo, box_hi, keep) -> tuple[np.ndarray, np.ndarray]:
    """Cell lists from each child's candidate cells (those its box
    ``box_lo[i]..box_hi[i]`` meets) filtered by ``keep(children, cell
    corners, cell ids)`` (see ``_gather``)."""
    a, b = _ranges(lo, cell, np.array(dims), box_lo, box_hi)
    return _gather(lo, cell, dims, a, b, np.arange(len(box_lo)), keep)


def describe(g: Group | BlendGroup) -> str:
    """One line on a group for ``sdfc info``."""
    what = (f"blend of {g.data.shape[0]} blobs" if isinstance(g, BlendGroup)
            else f"{g.op} of {g.data.shape[0]} primitives")
    nx, ny, nz = g.dims
    return (f"{g.name}: {what} on {nx}x{ny}x{nz} cells of {g.cell:.4g}, "
            f"{len(g.lists) / len(g.cells):.1f} children per cell")


def group_of(node: LNode, strategy: str):
    """The builder (``build`` or ``build_blend``, called with the node, a name
    and its first texel) of the group ``node`` becomes under ``strategy``, or
    None when it stays written out."""
    if eligible_blend(node, strategy):
        return build_blend
    if eligible(node, strategy):
        return build
    return None


def _union_texels(g: Group) -> list[np.ndarray]:
    """A union group's texels, from ``g.base`` on (see ``Group``): (m, 4)
    arrays, or (m,) ones for texels whose other three numbers are 0."""
    cells = g.cells.copy()
    if g.copied:
        cells[:, 0] = g.lists_base + g.layout.texels * g.cells[:, 0]
        parts = [cells, g.data[g.lists.astype(np.int64)].reshape(-1, 4)]
    else:
        cells[:, 0] = g.lists_base + g.cells[:, 0]
        parts = [cells, g.lists, g.data.reshape(-1, 4)]
    if g.op == "union":
        parts.append(g.colors)
    return parts


def table(groups: list[Group | BlendGroup], params: np.ndarray | None = None) -> np.ndarray:
    """All groups' texels, then ``params`` (vec4 rows) if given, (rows,
    TEX_WIDTH, 4) float32, for ``sdc_table``."""
    parts = []
    for g in groups:
        if isinstance(g, BlendGroup):
            parts += [g.data.reshape(-1, 4), g.cells, g.lists]
        else:
            parts += _union_texels(g)
    if params is not None:
        parts.append(np.asarray(params, dtype=np.float64).reshape(-1, 4))
    total = max(sum(len(p) for p in parts), 1)
    rows = -(-total // TEX_WIDTH)
    # Written in place: the lists of a large group are millions of texels.
    out = np.zeros((rows * TEX_WIDTH, 4), np.float32)
    at = 0
    for p in parts:
        if p.ndim == 1:
            out[at:at + len(p), 0] = p
        else:
            out[at:at + len(p)] = p
        at += len(p)
    return out.reshape(rows, TEX_WIDTH, 4)


def texels(group: Group | BlendGroup) -> int:
    """Texels the group takes in the table."""
    if isinstance(group, BlendGroup):
        return group.data.shape[0] * group.stride + len(group.cells) + len(group.lists)
    colors = len(group.colors) if group.op == "union" else 0
    return group.colors_base + colors - group.base



# ------------------------------------------------------------------ blends

DDA_CELLS = 24   # cells a segment's local bound walks before it gives up
SEGMENT_CELLS = 8  # the segment tracer's longest candidate, in cells of a blend grid


def eligible_blend(node: LNode, strategy: str) -> bool:
    """Whether the fields of blend ``node`` become a group under ``strategy``."""
    if strategy == "inline" or node.kind is not NodeKind.BLEND:
        return False
    if len(node.children) < (2 if strategy == "grid" else BLEND_MIN):
        return False
    return all(c.kind is NodeKind.FIELD and c.op == "blob" for c in node.children)


def build_blend(node: LNode, name: str, base: int) -> BlendGroup:
    """The group of an eligible blend's fields, its texels starting at ``base``."""
    centres = np.array([c.args[0] for c in node.children], dtype=np.float64)
    radii = np.array([c.args[1] for c in node.children], dtype=np.float64)
    strengths = np.array([c.args[2] for c in node.children], dtype=np.float64)
    data = np.zeros((len(centres), 2, 4))
    data[:, 0, :3] = centres
    data[:, 0, 3] = radii
    data[:, 1, 0] = strengths
    lo = (centres - radii[:, None]).min(0)
    hi = (centres + radii[:, None]).max(0)
    cell = max(float(np.median(radii)), float(np.max(hi - lo)) / (MAX_DIM - 2))
    far = node.args[2] > 0
    # Outside the grid the supports are at least the margin away.
    margin = cell if far else 0.01 * float(np.max(hi - lo)) + 1e-6
    lo, hi = lo - margin, hi + margin
    dims = tuple(int(max(1, min(MAX_DIM, np.ceil(s / cell)))) for s in hi - lo)
    # A blob is listed in every cell its support meets, with a little slack so
    # that rounding in the shader's cell walk never misses one.  With a far
    # field, also in the cells within one cell of its support: the support
    # distance from the list is then exact up to one cell's clearance, and the
    # field does not dip at the cells' walls.
    clearance = cell if far else 0.0
    reach = radii * (1 + 1e-4) + 1e-4 * cell + clearance

    def meets(i: np.ndarray, c_lo: np.ndarray, ids: np.ndarray) -> np.ndarray:
        gap = np.maximum(0, np.maximum(c_lo - centres[i], centres[i] - c_lo - cell))
        return np.sum(gap * gap, -1) < reach[i] ** 2

    cells, lists = _lists(lo, cell, dims, centres - reach[:, None], centres + reach[:, None],
                          meets)
    ncells = len(cells)
    cells[:, 2] = clearance
    slope = float(sum(c.lipschitz for c in node.children))
    cells_base = base + BlendGroup.STRIDE * len(centres)
    return BlendGroup(name, base, cells_base, cells_base + ncells, lo, cell, dims, margin,
                      slope, data, cells, lists)
