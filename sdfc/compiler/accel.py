"""Acceleration of large unions and blends: a grid of per-cell child lists,
evaluated by a loop over a packed table instead of one line of code per child.

A ``union`` or ``smooth_union`` whose children are many exact primitives
(each alone or under one translation or similarity, painted or not) becomes a
*group*: its
children's numbers go into a float texture (``sdc_table``), a uniform grid over
the group's box is built at compile time, and each cell lists the children that
can be the nearest in that cell (or within the smooth radius of it), the
interval-pruning idea: with U the smallest upper bound of any child's distance
over the cell (|p - x| + d(x) at the farthest p of the cell, x the centre of the
child's box), a child whose box is farther than U + radius from the whole cell
cannot change the result there.  The generated function finds the point's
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
Exactness: within w of the surface, v <= w (union) while c - e >= c + m - w,
so the value is v wherever w <= m - r / 2.  The margin is at least
``SHADE_BAND`` + r: the grid's value is the full fold wherever normals,
ambient occlusion and soft shadows read it near the surface.

A ``blend`` of many point blobs becomes a ``BlendGroup``: each cell lists the
blobs whose support meets it, so the summed field is the full one, and the
local bound of segment tracing walks the cells along the segment (see
``glsl_blend``).

Code size then grows with the number of distinct primitive kinds in the group,
not with its children, and each evaluation costs the length of one cell list.
Shadertoy has no textures: that export and ``--inline`` shaders are written
without groups (the html page carries the table).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core import ops
from ..core.helpers import HELPERS
from ..core.literals import literal32
from .lower import LNode

STRATEGIES = ("auto", "inline", "grid")
GROUP_MIN = 48  # children from which "auto" builds a grid
KINDS = ("sphere", "box", "rounded_box", "capsule", "torus", "cylinder")
TEX_WIDTH = 1024  # a power of two: the shader splits a texel index by mask and shift
MAX_DIM = 48
ARGS = 5  # texel of a union child's first argument
# Distance from the surface (in the group's units) within which a union
# group's value is its full fold: ambient occlusion reads up to 0.13 along the
# normal, a soft shadow's penumbra 8 f / t reads f < t / 8, and shadow rays
# leaving the grid read the hull's distance beyond it.
SHADE_BAND = 0.5


@dataclass(frozen=True, eq=False)
class Group:
    """One accelerated union: its place in the table and its grid."""

    name: str
    op: str                      # union | smooth_union
    kinds: tuple[str, ...]
    widths: tuple[tuple[int, ...], ...]  # per kind: its arguments' widths
    stride: int                  # texels per child
    base: int                    # first texel of the children
    cells_base: int
    lists_base: int
    lo: np.ndarray
    cell: float
    dims: tuple[int, int, int]
    margin: float
    radius: float
    kernel: float
    hull_lo: np.ndarray          # the hull of the children's boxes
    hull_hi: np.ndarray
    data: np.ndarray             # (children, stride, 4)
    cells: np.ndarray            # (cells, 4): list offset, count
    lists: np.ndarray            # (entries,) child indices


def _instance(child: LNode) -> tuple[LNode, tuple, float, tuple | None] | None:
    """(primitive, inverse rows, distance factor, colour or None) of an eligible
    child: a primitive, painted or not, under at most one transform."""
    node, color = child, None
    if node.kind == "paint":
        node, color = node.children[0], node.args[0]
    rows, factor = tuple(tuple(r) for r in np.eye(3, 4)), 1.0
    if node.kind in ("translate", "affine"):
        if node.kind == "translate":
            off = node.args[0]
            rows = tuple((*np.eye(3)[i], -off[i]) for i in range(3))
        else:
            rows = node.args
        factor = 1.0 if node.scale is None else node.scale
        node = node.children[0]
        if node.kind == "paint":  # the inner colour is the one that shows
            node, color = node.children[0], node.args[0]
    if node.kind != "prim" or node.op not in KINDS or not child.exact:
        return None
    if not ops.core.bounded(child.bounds):
        return None
    return node, rows, factor, color


def members(node: LNode) -> list[LNode]:
    """The children a union group folds: a hard union's nested hard unions are
    flattened (min is associative, and the last of equal children still wins);
    a smooth union's children as they are."""
    if node.op != "union":
        return list(node.children)
    out: list[LNode] = []
    stack = [node]
    while stack:
        n = stack.pop()
        if n.kind == "comb" and n.op == "union":
            stack.extend(reversed(n.children))
        else:
            out.append(n)
    return out


def eligible(node: LNode, strategy: str) -> bool:
    """Whether ``node`` becomes a group under ``strategy``."""
    if strategy == "inline" or node.kind != "comb" or node.op not in ("union", "smooth_union"):
        return False
    kids = members(node)
    if len(kids) < (2 if strategy == "grid" else GROUP_MIN):
        return False
    return all(_instance(c) is not None for c in kids)


def _cell_id(ix: np.ndarray, dims) -> np.ndarray:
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
    kinds = tuple(sorted({p.op for p, _, _, _ in inst}, key=KINDS.index))
    widths = []
    for k in kinds:
        prim = next(p for p, _, _, _ in inst if p.op == k)
        widths.append(tuple(len(a) if isinstance(a, tuple) else 1 for a in prim.args))
    # Texels per child: 3 inverse matrix rows, (kind, distance factor),
    # (colour, painted), then the primitive's arguments.
    stride = ARGS + max(len(w) for w in widths)
    data = np.zeros((len(inst), stride, 4))
    for i, (prim, rows, factor, color) in enumerate(inst):
        data[i, :3] = rows
        data[i, 3, :2] = (kinds.index(prim.op), factor)
        if color is not None:
            data[i, 4] = (*color, 1.0)
        for j, a in enumerate(prim.args):
            vals = a if isinstance(a, tuple) else (a,)
            data[i, ARGS + j, :len(vals)] = vals
    radius, kernel = (node.args[0], node.args[1]) if node.op == "smooth_union" else (0.0, 0.0)

    los = np.array([c.bounds[0] for c in kids])
    his = np.array([c.bounds[1] for c in kids])
    lo, hi = los.min(0), his.max(0)
    extent = float(np.max(hi - lo))
    # The value is exact within margin - radius / 2 of the surface (see the
    # module docstring).
    margin = max(2.0 * radius, 0.02 * extent, SHADE_BAND + radius)
    hull_lo, hull_hi = lo, hi
    lo, hi = lo - margin, hi + margin
    size = hi - lo
    cell = 0.5 * float(np.cbrt(np.prod(size) / len(inst)))
    cell = max(cell, float(np.max(size)) / MAX_DIM)
    dims = tuple(int(max(1, min(MAX_DIM, np.ceil(s / cell)))) for s in size)
    # Each child's distance at its box centre x bounds it above everywhere:
    # d(p) <= |p - x| + d(x) (an exact distance is 1-Lipschitz).
    centres = 0.5 * (los + his)
    at_centre = _child_distances(data, kinds, widths, centres, HELPERS)
    cells, lists = _cell_lists(lo, cell, dims, los, his, centres, at_centre,
                               radius + 1e-6 * extent)
    cells_base = base + len(inst) * stride
    lists_base = cells_base + len(cells)
    return Group(name, node.op, kinds, tuple(widths), stride, base, cells_base, lists_base,
                 lo, cell, dims, margin, float(radius), float(kernel), hull_lo, hull_hi, data,
                 cells, lists)


def _child_distances(rows: np.ndarray, kinds, widths, x: np.ndarray, helpers: dict
                     ) -> np.ndarray:
    """Each child's distance (times its factor) at its point x (n, 3), from its
    packed texels ``rows`` (n, stride, 4), in the rows' dtype."""
    q = np.einsum("nij,nj->ni", rows[:, :3, :3], x) + rows[:, :3, 3]
    out = np.zeros(len(rows), rows.dtype)
    for k, (kind, w_k) in enumerate(zip(kinds, widths, strict=True)):
        m = np.flatnonzero(rows[:, 3, 0] == k)
        if len(m):
            args = [rows[m, ARGS + j, :w] if w > 1 else rows[m, ARGS + j, 0]
                    for j, w in enumerate(w_k)]
            out[m] = helpers[ops.get(kind).glsl](q[m], *args)
    return (out * rows[:, 3, 1]).astype(rows.dtype)


def _cell_lists(lo, cell, dims, los, his, centres, at_centre, slack
                ) -> tuple[np.ndarray, np.ndarray]:
    """Per cell (x fastest), the children that may matter there (see the module
    docstring), in the children's order; linear in the children for scenes
    that fill their box."""
    dims_a = np.array(dims)
    ncells = int(np.prod(dims_a))

    # Upper bound U per cell from the children whose centres lie in the cells
    # around it (more rings where those are empty): a min over fewer children
    # is still an upper bound.
    home = np.clip(np.floor((centres - lo) / cell).astype(np.int64), 0, dims_a - 1)
    upper = np.full(ncells, np.inf)
    ring = 1
    while True:
        rng = np.arange(-ring, ring + 1)
        for o in np.stack(np.meshgrid(rng, rng, rng, indexing="ij"), -1).reshape(-1, 3):
            if np.max(np.abs(o)) < ring and ring > 1:
                continue
            ix = home + o
            ok = np.all((ix >= 0) & (ix < dims_a), -1)
            c_lo = lo + ix[ok] * cell
            far = np.maximum(np.abs(c_lo + cell - centres[ok]), np.abs(centres[ok] - c_lo))
            np.minimum.at(upper, _cell_id(ix[ok], dims),
                          np.sqrt(np.sum(far * far, -1)) + at_centre[ok])
        if np.all(np.isfinite(upper)) or ring >= max(dims):
            break
        ring += 1
    # A child can only matter in cells within U + slack of its box; where U +
    # slack < 0 (a cell deep inside a child) every child whose box meets the
    # cell may, and the one that gave U is among them.
    reach = max(float(np.max(upper)) + slack, 0.0)

    def near(i: int, c_lo: np.ndarray, ids: np.ndarray) -> np.ndarray:
        return _box_gap(c_lo, c_lo + cell, los[i], his[i]) <= np.maximum(upper[ids] + slack, 0)

    return _lists(lo, cell, dims, los - reach, his + reach, near)


def _lists(lo, cell, dims, box_lo, box_hi, keep) -> tuple[np.ndarray, np.ndarray]:
    """Cell lists from each child's candidate cells (those its box
    ``box_lo[i]..box_hi[i]`` meets) filtered by ``keep(i, cell corners, cell
    ids)``: per cell (list offset, count, 0, 0), and the lists' child indices,
    each list in the children's order."""
    dims_a = np.array(dims)
    pairs_cell, pairs_child = [], []
    for i in range(len(box_lo)):
        a = np.clip(np.floor((box_lo[i] - lo) / cell).astype(np.int64), 0, dims_a - 1)
        b = np.clip(np.floor((box_hi[i] - lo) / cell).astype(np.int64), 0, dims_a - 1)
        ix = np.stack(np.meshgrid(*[np.arange(a[k], b[k] + 1) for k in range(3)],
                                  indexing="ij"), -1).reshape(-1, 3)
        ids = _cell_id(ix, dims)
        ids = ids[keep(i, lo + ix * cell, ids)]
        pairs_cell.append(ids)
        pairs_child.append(np.full(len(ids), i))
    cell_of = np.concatenate(pairs_cell)
    child_of = np.concatenate(pairs_child)
    order = np.lexsort((child_of, cell_of))
    counts = np.bincount(cell_of, minlength=int(np.prod(dims_a)))
    cells = np.zeros((len(counts), 4))
    cells[:, 1] = counts
    cells[1:, 0] = np.cumsum(counts)[:-1]
    return cells, child_of[order].astype(np.float64)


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


def table(groups: list[Group]) -> np.ndarray:
    """All groups' texels, (rows, TEX_WIDTH, 4) float32, for ``sdc_table``."""
    parts = []
    for g in groups:
        parts += [g.data.reshape(-1, 4), g.cells]
        entries = np.zeros((len(g.lists), 4))
        entries[:, 0] = g.lists
        parts.append(entries)
    flat = np.concatenate(parts) if parts else np.zeros((1, 4))
    rows = -(-len(flat) // TEX_WIDTH)
    out = np.zeros((rows * TEX_WIDTH, 4), np.float32)
    out[:len(flat)] = flat
    return out.reshape(rows, TEX_WIDTH, 4)


def texels(group: Group) -> int:
    return group.data.shape[0] * group.stride + len(group.cells) + len(group.lists)


# ------------------------------------------------------------------ GLSL

def _vec(v) -> str:
    return "vec3(" + ", ".join(literal32(x) for x in v) + ")"


def glsl(g: Group | BlendGroup) -> str:
    """The GLSL of a group (see ``glsl_union`` and ``glsl_blend``)."""
    return glsl_blend(g) if isinstance(g, BlendGroup) else glsl_union(g)


def glsl_union(g: Group) -> str:
    """``vec4 <name>(vec3 p)``: the group's value at p."""
    branches = []
    for k, (kind, widths) in enumerate(zip(g.kinds, g.widths, strict=True)):
        args = ", ".join(f"sdc_texel(i + {ARGS + j}){'.xyzw'[:1 + w] if w < 4 else ''}"
                         for j, w in enumerate(widths))
        test = "" if k == len(g.kinds) - 1 else f"if (h.x < {k}.5) "
        branches.append(f"{'else ' if k else ''}{test}d = {ops.get(kind).glsl}(q, {args});")
    body = "".join(f"        {b}\n" for b in branches)
    fold = ("sdc_union(acc, v)" if g.op == "union" else
            f"sdc_smooth_union(acc, v, {literal32(g.radius)}, {literal32(g.kernel)})")
    nx, ny, nz = g.dims
    return f"""// {g.name}: a {g.op} of {g.data.shape[0]} children on a {nx}x{ny}x{nz} grid
vec4 {g.name}(vec3 p) {{
    vec3 lo = {_vec(g.lo)};
    vec3 hi = lo + {literal32(g.cell)} * vec3({nx}.0, {ny}.0, {nz}.0);
    // h: distance to the children's hull less the radius, e: signed distance
    // to the grid; h outside, min(fold, max(h, c - e)) inside (continuous on
    // the walls, see sdfc/accel.py).
    vec3 hull_lo = {_vec(g.hull_lo)};
    vec3 hull_hi = {_vec(g.hull_hi)};
    float h0 = length(max(max(hull_lo - p, p - hull_hi), 0.0)) - {literal32(g.radius)};
    float e = sdc_box(p - 0.5 * (lo + hi), 0.5 * (hi - lo));
    if (e > 0.0) return sdc_leaf(h0);
    ivec3 c = clamp(ivec3(floor((p - lo) / {literal32(g.cell)})), ivec3(0),
                    ivec3({nx - 1}, {ny - 1}, {nz - 1}));
    vec4 span = sdc_texel({g.cells_base} + c.x + {nx} * (c.y + {ny} * c.z));
    int first = int(span.x);
    int count = int(span.y);
    vec4 acc = vec4(0.0);
    for (int n = 0; n < count; n++) {{
        int i = {g.base} + {g.stride} * int(sdc_texel({g.lists_base} + first + n).x);
        vec3 q = sdc_affine(p, sdc_texel(i), sdc_texel(i + 1), sdc_texel(i + 2));
        vec4 h = sdc_texel(i + 3);
        float d;
{body}        vec4 c = sdc_texel(i + 4);
        vec4 v = c.w > 0.5 ? vec4(d * h.y, c.xyz) : sdc_leaf(d * h.y);
        acc = n == 0 ? v : {fold};
    }}
    return vec4(min(acc.x, max(h0, {literal32(g.margin - g.radius)} - e)), acc.yzw);
}}
"""


TABLE_DECL = f"""uniform highp sampler2D sdc_table;

vec4 sdc_texel(int i) {{
    return texelFetch(sdc_table, ivec2(i & {TEX_WIDTH - 1}, i >> {TEX_WIDTH.bit_length() - 1}), 0);
}}
"""


# ------------------------------------------------------------------ numpy twin

def evaluate(g: Group | BlendGroup, p: np.ndarray, helpers: dict) -> np.ndarray:
    """The group's value at points p (N, 3), as the generated function computes it."""
    if isinstance(g, BlendGroup):
        return evaluate_blend(g, p, helpers)
    dtype = p.dtype
    f = dtype.type
    lo = g.lo.astype(dtype)
    hi = (lo + f(g.cell) * np.array(g.dims, dtype)).astype(dtype)
    e = np.asarray(helpers["sdc_box"](p - f(0.5) * (lo + hi), f(0.5) * (hi - lo)), dtype)
    gap = np.maximum(np.maximum(g.hull_lo.astype(dtype) - p, p - g.hull_hi.astype(dtype)), 0)
    h0 = (np.sqrt(np.sum(gap * gap, -1)) - f(g.radius)).astype(dtype)
    edge = f(g.margin - g.radius)
    out = ops.leaf(h0).astype(dtype)
    inside = np.flatnonzero(e <= 0)
    c = np.clip(np.floor((p[inside] - lo) / f(g.cell)).astype(np.int64), 0,
                np.array(g.dims) - 1)
    q0 = p[inside]
    first, count, _ = _span(g, c)
    data = g.data.astype(dtype)
    acc = np.zeros((len(inside), 4), dtype)
    union = helpers["sdc_union"]
    smooth = helpers["sdc_smooth_union"]
    for n in range(int(count.max(initial=0))):
        live = np.flatnonzero(n < count)
        child = g.lists[first[live] + n].astype(np.int64)
        rows = data[child]
        v = ops.leaf(_child_distances(rows, g.kinds, g.widths, q0[live], helpers))
        painted = rows[:, 4, 3] > 0.5
        v[painted, 1:] = rows[painted, 4, :3]
        if n == 0:
            acc[live] = v
        elif g.op == "union":
            acc[live] = union(acc[live], v)
        else:
            acc[live] = smooth(acc[live], v, f(g.radius), f(g.kernel))
    acc[:, 0] = np.minimum(acc[:, 0], np.maximum(h0[inside], edge - e[inside]))
    out[inside] = acc
    return out


# ------------------------------------------------------------------ blends

DDA_CELLS = 24   # cells a segment's local bound walks before it gives up
SEGMENT_CELLS = 8  # the segment tracer's longest candidate, in cells of a blend grid


@dataclass(frozen=True, eq=False)
class BlendGroup:
    """An accelerated blend of point blobs: per cell, the blobs whose support
    meets it.  Two texels per blob: (centre, radius), (strength, 0, 0, 0)."""

    name: str
    base: int
    cells_base: int
    lists_base: int
    lo: np.ndarray
    cell: float
    dims: tuple[int, int, int]
    margin: float                # supports are at least this far inside the grid
    total_slope: float           # the sum of the blobs' slope bounds
    data: np.ndarray             # (blobs, 2, 4)
    cells: np.ndarray
    lists: np.ndarray
    stride: int = 2


def eligible_blend(node: LNode, strategy: str) -> bool:
    """Whether the fields of blend ``node`` become a group under ``strategy``."""
    if strategy == "inline" or node.kind != "blend":
        return False
    if len(node.children) < (2 if strategy == "grid" else GROUP_MIN):
        return False
    return all(c.kind == "field" and c.op == "blob" for c in node.children)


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

    def meets(i: int, c_lo: np.ndarray, ids: np.ndarray) -> np.ndarray:
        gap = np.maximum(0, np.maximum(c_lo - centres[i], centres[i] - c_lo - cell))
        return np.sum(gap * gap, -1) < reach[i] ** 2

    cells, lists = _lists(lo, cell, dims, centres - reach[:, None], centres + reach[:, None],
                          meets)
    ncells = len(cells)
    cells[:, 2] = clearance
    slope = float(sum(c.lipschitz for c in node.children))
    cells_base = base + BlendGroup.stride * len(centres)
    return BlendGroup(name, base, cells_base, cells_base + ncells, lo, cell, dims, margin,
                      slope, data, cells, lists)


def glsl_blend(g: BlendGroup) -> str:
    """``vec2 <name>(vec3 p)``, the summed fields and a support distance bound,
    and ``vec2 <name>_bound(vec3 a, vec3 d, float len)``, the summed local
    slopes along the segment (each blob counted in the cell holding the point
    of the segment nearest its centre) and how far the segment surely stays in
    a support."""
    nx, ny, nz = g.dims
    head = f"""    vec3 lo = {_vec(g.lo)};
    vec3 hi = lo + {literal32(g.cell)} * vec3({nx}.0, {ny}.0, {nz}.0);
"""
    cell_of = f"{g.cells_base} + c.x + {nx} * (c.y + {ny} * c.z)"
    top = f"ivec3({nx - 1}, {ny - 1}, {nz - 1})"
    return f"""// {g.name}: a blend of {g.data.shape[0]} blobs on a {nx}x{ny}x{nz} grid
vec2 {g.name}(vec3 p) {{
{head}    vec3 gap = max(max(lo - p, p - hi), 0.0);
    if (dot(gap, gap) > 0.0) return vec2(0.0, length(gap) + {literal32(g.margin)});
    ivec3 c = clamp(ivec3(floor((p - lo) / {literal32(g.cell)})), ivec3(0), {top});
    vec3 clo = lo + vec3(c) * {literal32(g.cell)};
    vec3 inner = min(p - clo, clo + {literal32(g.cell)} - p);
    vec4 span = sdc_texel({cell_of});
    // Supports not listed lie beyond the cell's walls and its clearance.
    vec2 acc = vec2(0.0, max(min(inner.x, min(inner.y, inner.z)), span.z));
    int first = int(span.x);
    int count = int(span.y);
    for (int n = 0; n < count; n++) {{
        int i = {g.base} + {g.stride} * int(sdc_texel({g.lists_base} + first + n).x);
        vec4 b = sdc_texel(i);
        acc = sdc_field_add(acc, sdc_blob(p, b.xyz, b.w, sdc_texel(i + 1).x));
    }}
    return acc;
}}

vec2 {g.name}_bound(vec3 a, vec3 d, float len) {{
{head}    ivec3 top = {top};
    vec2 span = sdc_box_span(a, d, len, lo, hi);
    float u0 = span.x;
    float u1 = span.y;
    if (u0 > u1) return vec2(0.0);
    vec3 ds = sdc_nonzero(d);
    vec3 inv = 1.0 / ds;
    ivec3 c = clamp(ivec3(floor((a + d * u0 - lo) / {literal32(g.cell)})), ivec3(0), top);
    ivec3 dir = ivec3(ds.x > 0.0 ? 1 : -1, ds.y > 0.0 ? 1 : -1, ds.z > 0.0 ? 1 : -1);
    vec3 wall = lo + (vec3(c) + vec3(greaterThan(vec3(dir), vec3(0.0)))) * {literal32(g.cell)};
    vec3 next = (wall - a) * inv;
    vec3 delta = {literal32(g.cell)} * abs(inv);
    float dd = max(dot(d, d), 1e-30);
    float u_in = u0;
    float sum = 0.0;
    float cover = 0.0;
    for (int m = 0; m < {DDA_CELLS}; m++) {{
        float u_out = min(next.x, min(next.y, next.z));
        bool last = u_out >= u1;
        vec4 span = sdc_texel({cell_of});
        int first = int(span.x);
        int count = int(span.y);
        for (int n = 0; n < count; n++) {{
            int i = {g.base} + {g.stride} * int(sdc_texel({g.lists_base} + first + n).x);
            vec4 b = sdc_texel(i);
            float us = clamp(dot(b.xyz - a, d) / dd, 0.0, len);
            vec2 k = sdc_seg_blob(a, d, len, b.xyz, b.w, sdc_texel(i + 1).x);
            if ((m == 0 || us >= u_in) && (last || us < u_out)) sum += k.x;
            if (m == 0) cover = max(cover, k.y);
        }}
        if (last) return vec2(sum, cover);
        int axis = next.x <= next.y && next.x <= next.z ? 0 : (next.y <= next.z ? 1 : 2);
        c[axis] += dir[axis];
        if (c[axis] < 0 || c[axis] > top[axis]) return vec2(sum, cover);
        next[axis] += delta[axis];
        u_in = u_out;
    }}
    // A segment across more cells: every blob may count.
    return vec2({literal32(g.total_slope)} * length(d), cover);
}}
"""


def evaluate_blend(g: BlendGroup, p: np.ndarray, helpers: dict) -> np.ndarray:
    """The numpy twin of ``<name>(p)``: (N, 2) summed fields, support bound."""
    dtype = p.dtype
    f = dtype.type
    outside, inside, c = _locate(g, p)
    out = np.stack([np.zeros(len(p), dtype), outside + f(g.margin)], -1)
    q = p[inside]
    cell = f(g.cell)
    clo = g.lo.astype(dtype) + c.astype(dtype) * cell
    inner = np.minimum(q - clo, clo + cell - q)
    first, count, clear = _span(g, c)
    acc = np.stack([np.zeros(len(q), dtype), np.maximum(inner.min(-1), clear.astype(dtype))],
                   -1)
    data = g.data.astype(dtype)
    blob, add = helpers["sdc_blob"], helpers["sdc_field_add"]
    for n in range(int(count.max(initial=0))):
        live = np.flatnonzero(n < count)
        rows = data[g.lists[first[live] + n].astype(np.int64)]
        acc[live] = add(acc[live], blob(q[live], rows[:, 0, :3], rows[:, 0, 3], rows[:, 1, 0]))
    out[inside] = acc
    return out


def _locate(g: Group | BlendGroup, p: np.ndarray):
    """For points p: the distance to the grid (0 inside), the indices of the
    points inside it and their cells (as the generated functions find them)."""
    f = p.dtype.type
    lo = g.lo.astype(p.dtype)
    hi = (lo + f(g.cell) * np.array(g.dims, p.dtype)).astype(p.dtype)
    gap = np.maximum(np.maximum(lo - p, p - hi), 0)
    g2 = np.sum(gap * gap, -1)
    inside = np.flatnonzero(g2 <= 0)
    c = np.clip(np.floor((p[inside] - lo) / f(g.cell)).astype(np.int64), 0,
                np.array(g.dims) - 1)
    return np.sqrt(g2), inside, c


def _span(g: Group | BlendGroup, c: np.ndarray):
    """The list offset, list length and clearance of cells c."""
    row = g.cells[_cell_id(c, g.dims)]
    return row[:, 0].astype(np.int64), row[:, 1].astype(np.int64), row[:, 2]


def evaluate_blend_bound(g: BlendGroup, a: np.ndarray, d: np.ndarray, length: np.ndarray,
                         helpers: dict) -> np.ndarray:
    """The numpy twin of ``<name>_bound``: the same cell walk for every segment."""
    dtype = a.dtype
    f = dtype.type
    n_seg = len(a)
    length = np.broadcast_to(np.asarray(length, dtype), (n_seg,))
    lo = g.lo.astype(dtype)
    cell = f(g.cell)
    dims = np.array(g.dims)
    hi = (lo + cell * dims.astype(dtype)).astype(dtype)
    u0, u1 = helpers["sdc_box_span"](a, d, length, lo, hi)
    ds = helpers["sdc_nonzero"](d)
    inv = (f(1) / ds).astype(dtype)
    out = np.zeros((n_seg, 2), dtype)
    act = np.flatnonzero(u0 <= u1)
    c = np.clip(np.floor((a[act] + d[act] * u0[act, None] - lo) / cell).astype(np.int64), 0,
                dims - 1)
    direction = np.where(ds[act] > 0, 1, -1)
    wall = lo + (c + (direction > 0)).astype(dtype) * cell
    nxt = ((wall - a[act]) * inv[act]).astype(dtype)
    delta = (cell * np.abs(inv[act])).astype(dtype)
    dd = np.maximum(np.sum(d * d, -1), f(1e-30)).astype(dtype)
    u_in = u0[act].copy()
    total = np.zeros(len(act), dtype)
    cover = np.zeros(len(act), dtype)
    data = g.data.astype(dtype)
    seg_blob = helpers["sdc_seg_blob"]
    live = np.arange(len(act))  # positions in act still walking
    for m in range(DDA_CELLS):
        if not len(live):
            break
        s = act[live]
        u_out = nxt[live].min(-1)
        last = u_out >= u1[s]
        first, count, _ = _span(g, c[live])
        for n in range(int(count.max(initial=0))):
            k = np.flatnonzero(n < count)
            rows = data[g.lists[first[k] + n].astype(np.int64)]
            seg = s[k]
            centre = rows[:, 0, :3]
            us = np.clip(np.sum((centre - a[seg]) * d[seg], -1) / dd[seg], 0, length[seg])
            v = seg_blob(a[seg], d[seg], length[seg], centre, rows[:, 0, 3], rows[:, 1, 0])
            take = ((m == 0) | (us >= u_in[live[k]])) & (last[k] | (us < u_out[k]))
            np.add.at(total, live[k], np.where(take, v[:, 0], 0).astype(dtype))
            if m == 0:
                np.maximum.at(cover, live[k], v[:, 1].astype(dtype))
        step = live[~last]
        axis = np.where((nxt[step, 0] <= nxt[step, 1]) & (nxt[step, 0] <= nxt[step, 2]), 0,
                        np.where(nxt[step, 1] <= nxt[step, 2], 1, 2))
        c[step, axis] += direction[step, axis]
        out_of = (c[step, axis] < 0) | (c[step, axis] > dims[axis] - 1)
        nxt[step, axis] += delta[step, axis]
        u_in[step] = u_out[~last]
        live = step[~out_of]
        if m == DDA_CELLS - 1 and len(live):
            total[live] = f(g.total_slope) * np.sqrt(np.sum(d[act[live]] ** 2, -1))
    out[act, 0] = total
    out[act, 1] = cover
    return out
