"""The sampling grid of a mesh and its sparse, coarse-to-fine evaluation.

The field sampled is the scene's field clipped to the bounds,
g = max(f, box), with ``box`` the exact distance to the bounds shrunk by half a
cell: the outermost samples are always outside, so the surface closes there.

Pruning (see ``active_leaves``): over a block, f stays within L r of its centre
value and the box within r, which bounds g; a block whose bound excludes 0
holds no sample of the other sign and no surface.  L is the scene's bound, or
a smaller one per block where the scene gives one (a blend of blobs: only the
blobs whose support meets the block vary there).  Blocks of 64 cells are tested,
the survivors split in eight down to leaves of ``LEAF`` cells, and only the
corners of the cells of surviving leaves are evaluated.  Every cell the surface
crosses lies in a surviving leaf, and its corners get the values a dense grid
would give it, so the pruned mesh is the dense one.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator

import numpy as np
from msgspec import Struct

from ..core import threads
from ..core.errors import SdfcError, UsageError

LEAF = 4  # cells along a leaf block's side
TOP = 64  # cells along a block's side at the first pruning level
BATCH_LEAVES = 2 ** 19 // LEAF ** 3  # leaves evaluated together (under a million points)

# Caps, checked before any evaluation (see docs/meshes.md).
MAX_SIDE = 4096  # cells along any side of the grid
MAX_CELLS = 2 ** 33  # cells in the whole grid

Field = Callable[[np.ndarray], np.ndarray]
# g = max(f, clip box) at the samples of blocks of side 2^bits: (origins (n, 3)
# as sample indices, the per-axis float32 coordinates, bits, out, samples, the
# per-axis float32 |x - centre| - half size of the clip box) -> out, filled:
# with samples None every sample, (n * side^3,) in block order and C order
# within a block, else those of these flat indices into them, in their order
# (``gl.block_distance``, which computes the clip in float32).
BlockField = Callable[[np.ndarray, list, int, np.ndarray | None, np.ndarray | None, list],
                      np.ndarray]
LEAF_BITS = LEAF.bit_length() - 1


class UnsoundBound(SdfcError):
    """The surface runs into a block that pruning proved empty: the scene's
    Lipschitz bound is too small (a bug in an operation's bound)."""


class Grid(Struct, frozen=True):
    """Samples lo + (i, j, k) * h for 0 <= i, j, k <= n; the surface is clipped to
    [clip_lo, clip_hi]."""

    lo: np.ndarray
    h: float
    n: tuple[int, int, int]
    clip_lo: np.ndarray
    clip_hi: np.ndarray

    @property
    def samples(self) -> tuple[int, int, int]:
        return tuple(int(x) + 1 for x in self.n)

    @property
    def dense_evaluations(self) -> int:
        """Samples a dense grid over the same cells evaluates."""
        return math.prod(self.samples)

    def points(self, index: np.ndarray) -> np.ndarray:
        """Positions of samples given by integer (..., 3) indices."""
        return self.lo + index.astype(np.float64) * self.h

    def clip(self, points: np.ndarray) -> np.ndarray:
        """Exact distance to the clip box (float64), computed per coordinate
        (numpy's fast loops are the long 1-D ones)."""
        centre = (self.clip_lo + self.clip_hi) / 2
        half = (self.clip_hi - self.clip_lo) / 2
        pts = np.asarray(points, np.float64)
        return _box_distance([np.abs(pts[..., a] - centre[a]) - half[a] for a in range(3)])


def _box_distance(q: list[np.ndarray]) -> np.ndarray:
    """A box's exact distance from q, its per-axis |x - centre| - half extent:
    the length of q's positive part plus max(qx, qy, qz) where that is negative."""
    inside = np.minimum(np.maximum(np.maximum(q[0], q[1]), q[2]), 0.0)
    out = [np.maximum(x, 0.0) for x in q]
    return np.sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2]) + inside


def make_grid(bounds: tuple[np.ndarray, np.ndarray], resolution: float | None = None,
              cells: int | None = None, pad: bool = False) -> Grid:
    """The grid over ``bounds`` with cells of side ``resolution``, or ``cells``
    cells along the longest side.  ``pad`` (for a scene's own bounds) widens the
    bounds by two cells so the clip never touches the shape."""
    lo = np.asarray(bounds[0], dtype=np.float64)
    hi = np.asarray(bounds[1], dtype=np.float64)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(hi > lo)):
        raise UsageError("mesh bounds must be finite with x0 < x1, y0 < y1, z0 < z1")
    extent = hi - lo
    if resolution is None:
        cells = 256 if cells is None else cells
        if not (isinstance(cells, (int, np.integer)) and not isinstance(cells, bool)
                and 1 <= cells <= MAX_SIDE):
            raise UsageError(f"cells must be a whole number from 1 to {MAX_SIDE} (the cap on "
                             f"a side), got {cells!r}")
        # Two cells of padding on each side are part of the count.
        h = float(extent.max()) / (cells - 4 if pad and cells > 8 else cells)
    else:
        if not (isinstance(resolution, (int, float, np.integer, np.floating))
                and not isinstance(resolution, bool) and math.isfinite(resolution)
                and resolution > 0):
            raise UsageError(f"resolution must be a positive cell size, got {resolution!r}")
        h = float(resolution)
    if pad:
        lo, hi = lo - 2 * h, hi + 2 * h
        extent = hi - lo
    n = np.maximum(np.ceil(extent / h - 1e-9).astype(np.int64), 1)
    if n.max() > MAX_SIDE or math.prod(int(x) for x in n) > MAX_CELLS:
        raise UsageError(f"a grid of {n[0]}x{n[1]}x{n[2]} cells is beyond the cap of "
                         f"{MAX_SIDE} cells a side and {MAX_CELLS:,} cells in all; use "
                         "coarser cells or smaller bounds")
    # Leaves tile the grid: extra cells past hi lie outside the clip box.
    n_padded = tuple(int(-(-x // LEAF) * LEAF) for x in n)
    return Grid(lo, h, n_padded, lo + h / 2, lo + n * h - h / 2)


class Stats(Struct):
    """What the sparse evaluation did."""

    dense: int = 0  # evaluations of a dense grid
    evaluated: int = 0  # evaluations made (block centres and leaf samples)
    leaves: int = 0
    # Signs of the blocks pruning dropped: both with no leaf left means the
    # surface between them was missed (the bound is too small).
    pruned_inside: bool = False
    pruned_outside: bool = False

    @property
    def saved(self) -> float:
        """Fraction of the dense grid's evaluations pruning saved."""
        return 1.0 - self.evaluated / self.dense if self.dense else 0.0


def clipped(grid: Grid, f: Field) -> Field:
    """g = max(f, clip box), float32 like the scene's own values."""
    def g(points: np.ndarray) -> np.ndarray:
        if len(points) == 0:
            return np.zeros(0, np.float32)
        values = np.asarray(f(points), dtype=np.float32)
        return np.maximum(values, grid.clip(points).astype(np.float32))
    return g


# The Lipschitz bound of f on each block: (origins in cells, side in cells) ->
# one bound per block, never above the global one.
LocalBound = Callable[[np.ndarray, int], np.ndarray]
# Bounds of f over balls: ((N, 3) float64 centres, radius) -> (lo, hi), (N,)
# each (``intervals.Ranges``).
FieldRange = Callable[[np.ndarray, float], tuple[np.ndarray, np.ndarray]]


def active_leaves(grid: Grid, f: Field, lipschitz: float, stats: Stats,
                  prune: bool = True, local: LocalBound | None = None,
                  blocks_field: BlockField | None = None,
                  ranges: FieldRange | None = None) -> np.ndarray:
    """Integer origins (in cells) of the leaf blocks that may hold surface, in
    x-major order; ``lipschitz`` bounds the slope of f, ``local`` (optional) bounds
    it block by block.  The blocks' centres are samples of the grid: f there
    comes from ``blocks_field`` where given (blocks of one sample: the program
    that samples the leaves, so a mesh compiles one), else from ``f``.  With
    ``ranges``, f's range over each block's ball comes from it instead (its
    pieces evaluated at the centres; ``local`` and ``lipschitz`` unused).

    Soundness: a block lies within r (its half-diagonal) of its centre c, f is
    L-Lipschitz on it and the clip box 1-Lipschitz, so over the block
    f in [f(c) - L r, f(c) + L r] and box in [box(c) - r, box(c) + r], and
    g = max(f, box) lies in [max of the lows, max of the highs].  A block whose
    interval excludes 0 has every sample of one sign, so no cell of it is
    crossed and dropping it changes nothing in the mesh.  With L the global
    bound this prunes at least what |g(c)| > max(L, 1) r did."""
    n = np.array(grid.n)
    if not prune:
        axes = [np.arange(0, x, LEAF) for x in grid.n]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    lip = float(lipschitz)
    size = TOP
    while size // 2 >= LEAF and size > n.max():
        size //= 2
    axes = [np.arange(0, x, size) for x in grid.n]
    blocks = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    inherited = np.full(len(blocks), lip)
    coords = ([_axis(grid, a, grid.n[a] + TOP).astype(np.float32) for a in range(3)]
              if blocks_field is not None else None)
    while True:
        middle = blocks + size // 2
        centres = grid.points(middle)
        box = grid.clip(centres)
        stats.evaluated += len(blocks)
        radius = size * grid.h * math.sqrt(3) / 2
        bound = inherited
        if ranges is not None:
            f_lo, f_hi = ranges(centres, radius * (1 + 1e-9))
            f_lo, f_hi = f_lo - 1e-6 * grid.h, f_hi + 1e-6 * grid.h
        else:
            if not len(centres):
                fc = np.zeros(0)
            elif coords is not None:
                fc = blocks_field(middle, coords, 0, None, None, None).astype(np.float64)
            else:
                fc = np.asarray(f(centres), dtype=np.float64)
            if local is not None:
                bound = np.minimum(bound, local(blocks, size))
            # Slack for the float32 rounding of the values.
            reach = bound * radius * (1 + 1e-4) + 1e-6 * grid.h + 1e-6 * np.abs(fc)
            f_lo, f_hi = fc - reach, fc + reach
        lo = np.maximum(f_lo, box - radius)
        hi = np.maximum(f_hi, box + radius)
        outside, inside = lo > 0, hi < 0
        keep = ~(outside | inside)
        stats.pruned_inside |= bool(inside.any())
        stats.pruned_outside |= bool(outside.any())
        blocks = blocks[keep]
        if size == LEAF:
            break
        # A child's bound is at most its parent's: it is a part of it.
        inherited = np.repeat(bound[keep], len(CHILDREN))
        size //= 2
        offsets = CHILDREN * size
        blocks = (blocks[:, None, :] + offsets[None]).reshape(-1, 3)
        within = (blocks[:, 0] < n[0]) & (blocks[:, 1] < n[1]) & (blocks[:, 2] < n[2])
        blocks, inherited = blocks[within], inherited[within]
    order = np.lexsort((blocks[:, 2], blocks[:, 1], blocks[:, 0]))
    return blocks[order]


def support_bound(grid: Grid, box_lo: np.ndarray, box_hi: np.ndarray, slopes: np.ndarray,
                  base: float, cap: int = 2 ** 25) -> LocalBound:
    """A LocalBound for a field whose slope on a block is ``base`` plus the sum of
    ``slopes[i]`` over the terms whose support (inside the box
    [box_lo[i], box_hi[i]]) meets the block: the sums of a level are read off a
    summed difference array over that level's blocks.  Levels whose array would
    pass ``cap`` entries give +inf (the caller keeps the parent's bound)."""
    slopes = np.asarray(slopes, np.float64)
    # Rounding in the sums below is covered by a hair of extra slope.
    hair = 1e-9 * float(slopes.sum()) + 1e-12
    spread = 1e-6 * float(np.max(grid.h * np.array(grid.n)))
    lo = (np.asarray(box_lo, np.float64) - spread - grid.lo) / grid.h
    hi = (np.asarray(box_hi, np.float64) + spread - grid.lo) / grid.h

    def local(origins: np.ndarray, size: int) -> np.ndarray:
        m = np.array([-(-x // size) for x in grid.n])
        if math.prod(int(x) + 1 for x in m) > cap:
            return np.full(len(origins), np.inf)
        # Block k spans cells [k size, (k + 1) size]: a support box [a, b] (in
        # cells) meets blocks floor(a / size) - 1 .. floor(b / size), a superset.
        k0 = np.floor(lo / size).astype(np.int64) - 1
        k1 = np.floor(hi / size).astype(np.int64)
        meets = np.all((k1 >= 0) & (k0 <= m - 1), axis=1)
        k0 = np.clip(k0[meets], 0, m - 1)
        k1 = np.clip(k1[meets], 0, m - 1) + 1
        s = slopes[meets]
        diff = np.zeros(tuple(int(x) + 1 for x in m))
        for corner in CHILDREN:
            at = np.where(corner[:, None], k1.T, k0.T)
            sign = -1.0 if corner.sum() % 2 else 1.0
            np.add.at(diff, (at[0], at[1], at[2]), sign * s)
        for axis in range(3):
            np.cumsum(diff, axis=axis, out=diff)
        k = origins // size
        return base + np.maximum(diff[k[:, 0], k[:, 1], k[:, 2]], 0.0) + hair

    return local


CHILDREN = np.array([(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)],
                    dtype=np.int64)
_SIDE = LEAF + 1
# A leaf owns the samples at its origin + 0..LEAF-1 along each axis; the rest of
# its (LEAF + 1)^3 corners belong to the seven leaves above it.  Bit
# (i * LEAF + j) * LEAF + k of _REGION[d] marks the owned samples (i, j, k) that
# the leaf at offset -d needs: all of them along axes where d is 0, the first
# layer where d is 1.
_OWN = np.stack(np.meshgrid(*[np.arange(LEAF)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
_REGION = np.array([sum(1 << b for b, ijk in enumerate(_OWN.tolist())
                        if all(x == 0 for x, dx in zip(ijk, d, strict=True) if dx))
                    for d in CHILDREN.tolist()], dtype=np.uint64)
_BITS = np.arange(LEAF ** 3, dtype=np.uint64)
_STEPS = np.arange(LEAF)


# _WANTED[code]: the owned samples of a leaf that the leaves at offsets -CHILDREN[d]
# need, for the d set in ``code`` (an upper neighbour of active leaves that is
# not active itself needs only some of its first layers).
_CODES = (np.arange(256)[:, None] >> np.arange(8) & 1).astype(bool)  # [code, d]: d in code
_WANTED = ((np.bitwise_or.reduce(np.where(_CODES, _REGION, np.uint64(0)), axis=1)[:, None]
            >> _BITS) & np.uint64(1)).astype(bool)
CHUNK = 2 ** 20  # points per call of the field (bounds the GL buffers)


class Samples(Struct, frozen=True):
    """g = max(f, clip box) at every corner of the cells of a set of leaves, each
    sample evaluated once.  ``values[k]`` are the LEAF^3 samples owner k owns
    (its origin + 0..LEAF-1 along each axis): owners 0..len(leaves)-1 are the
    leaves themselves, in order, the rest the inactive leaves above them that
    they reach into (only the samples those need are set).  ``owners[i, d]`` is
    the owner at ``leaves[i] + CHILDREN[d] * LEAF``; ``keys`` the leaves' linear
    ids (sorted)."""

    leaves: np.ndarray
    keys: np.ndarray
    owners: np.ndarray
    values: np.ndarray
    strides: np.ndarray

    def blocks(self, start: int, stop: int, data: np.ndarray | None = None) -> np.ndarray:
        """g at the (LEAF + 1)^3 corners of leaves start..stop-1, or whatever
        ``data`` (shaped and ordered like ``values``) holds there."""
        data = self.values if data is None else data
        stop = min(stop, len(self.leaves))
        own = self.owners[start:stop]
        out = np.empty((len(own), _SIDE, _SIDE, _SIDE), data.dtype)
        out[:, :LEAF, :LEAF, :LEAF] = data[start:stop]
        for d, (dx, dy, dz) in enumerate(CHILDREN.tolist()[1:], start=1):
            # Offset d fills the corners with index LEAF along its axes.
            sx = slice(0, 1) if dx else slice(0, LEAF)
            sy = slice(0, 1) if dy else slice(0, LEAF)
            sz = slice(0, 1) if dz else slice(0, LEAF)
            tx = slice(LEAF, _SIDE) if dx else slice(0, LEAF)
            ty = slice(LEAF, _SIDE) if dy else slice(0, LEAF)
            tz = slice(LEAF, _SIDE) if dz else slice(0, LEAF)
            out[:, tx, ty, tz] = data[own[:, d], sx, sy, sz]
        return out


def sample_leaves(grid: Grid, f: Field, leaves: np.ndarray, stats: Stats,
                  blocks: BlockField | None = None, thin: Thin | None = None) -> Samples:
    """Evaluate g at the samples of ``leaves`` (x-major, as ``active_leaves`` gives
    them): each sample is owned by one leaf (see _REGION), so every sample
    needed is evaluated once, and without sorting sample indices: the owned
    samples of the leaves (by ``blocks`` where given, which makes the points
    and the clip itself, else by ``f`` at points made here and clipped here),
    and those of the inactive leaves above them that their faces reach.

    With ``thin`` (the bound of pruning), only the samples of the sub-blocks
    that may hold surface: each leaf's eight blocks of 2^3 cells are tested as
    pruning tests a block (``_sub_blocks``), and a sample every one of whose
    sub-blocks passes the test takes, in place of its value, a number of the
    sign all its sub-block's samples share (no cell it is a corner of is
    crossed, and marching cubes reads only the signs of such cells)."""
    leaf_dims = np.array(grid.n) // LEAF + 1  # one more: the neighbours above
    strides = np.array([leaf_dims[1] * leaf_dims[2], leaf_dims[2], 1])
    n = len(leaves)
    keys = (leaves // LEAF) @ strides  # sorted: leaves are x-major
    need = keys[:, None] + CHILDREN @ strides  # (n, 8)
    owners, missing, extra, inverse = _owners(keys, need, int(np.prod(leaf_dims)))
    # Which offsets reach each extra owner: one leaf per offset, so the sum of
    # the distinct bits is their OR.
    reach = np.broadcast_to(1 << np.arange(8), need.shape)[missing]
    code = np.bincount(inverse, reach, len(extra)).astype(np.uint8)
    wanted = _WANTED[code].reshape(-1, LEAF, LEAF, LEAF)
    extra_ijk = np.stack([extra // strides[0], extra // strides[1] % leaf_dims[1],
                          extra % leaf_dims[2]], axis=-1) * LEAF

    tables = _Tables(grid)
    q32 = [q.astype(np.float32) for q in tables.q] if blocks is not None else None
    if thin is not None and n:
        values, counted = _thinned(grid, f, leaves, owners, extra_ijk, tables, blocks, q32,
                                   thin)
        stats.evaluated += counted
        return Samples(leaves, keys, owners, values, strides)
    values = np.empty((n + len(extra), LEAF, LEAF, LEAF), np.float32)
    # Samples no leaf needs: +inf, so they take no part in the clip test.
    rest = values[n:].reshape(-1)
    rest[...] = np.inf
    at = np.flatnonzero(wanted)
    if blocks is not None:
        blocks(leaves, tables.coord, LEAF_BITS, values[:n].reshape(-1), None, q32)
        rest[at] = blocks(extra_ijk, tables.coord, LEAF_BITS, None, at, q32)
    else:
        values[:n] = _evaluate(f, tables.points(leaves).reshape(-1, 3)).reshape(-1, LEAF, LEAF,
                                                                                LEAF)
        rest[at] = _evaluate(f, tables.sample_points(extra_ijk, at))
        tables.clip(values, np.concatenate([leaves, extra_ijk]))
    stats.evaluated += n * LEAF ** 3 + len(at)
    return Samples(leaves, keys, owners, values, strides)


class Thin(Struct, frozen=True):
    """What ``sample_leaves`` tests sub-blocks with: the bound of the field's
    slope, per leaf where ``local`` gives one (the bound on the leaf)."""

    lipschitz: float
    local: LocalBound | None = None
    # Within the open sub-blocks, only the samples marching cubes reads (see
    # _refined): always, never, or (None) where the field costs more than
    # FINE_COST seconds a sample on the leaves' first samples.
    fine: bool | None = None


# Seconds a sample above which the passes of _refined cost less than the
# samples they save (measured on 2 cores: their numpy work is about a
# microsecond a sample saved).
FINE_COST = 2e-6


SUB = 2  # cells along a sub-block's side
# A leaf's sub-blocks: their first samples' offsets, and their centres' (a sample).
_SUB_FIRST = CHILDREN * SUB
_SUB_CENTRE = _SUB_FIRST + SUB // 2
# Each sub-block's centre's place among its leaf's LEAF^3 samples (C order).
_SUB_PLACE = (_SUB_CENTRE[:, 0] * LEAF + _SUB_CENTRE[:, 1]) * LEAF + _SUB_CENTRE[:, 2]


def _sub_blocks(grid: Grid, f: Field, leaves: np.ndarray, blocks: BlockField | None,
                tables: _Tables, q32: list | None, thin: Thin
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Per leaf and sub-block (n, 8): 0 where the sub-block may hold surface,
    else a number of the sign all its samples share (float32, never 0); g at
    the sub-blocks' centres (samples the mesh keeps), (n, 8); the leaves'
    bounds of g's slope; and the seconds a sample the centres took.  The test
    is active_leaves': g within max(L, 1) r of its centre's value over the
    ball of radius r = sqrt(3) h that holds the sub-block's samples, L the
    leaf's bound."""
    n = len(leaves)
    radius = SUB * grid.h * math.sqrt(3) / 2
    # The centres are owned samples of their leaves.
    at = (np.arange(n)[:, None] * LEAF ** 3 + _SUB_PLACE[None]).reshape(-1)
    start = time.perf_counter()
    exact = _values_at(f, blocks, tables, q32, leaves, at)
    cost = (time.perf_counter() - start) / max(len(at), 1)
    g = exact.astype(np.float64)
    bound = np.full(n, float(thin.lipschitz))
    if thin.local is not None:
        bound = np.minimum(bound, thin.local(leaves, LEAF))
    # g = max(f, box): its slope is at most max(L, 1).
    bound = np.repeat(np.maximum(bound, 1.0) * (1 + 1e-4), 8)
    reach = bound * radius + 1e-6 * grid.h + 1e-6 * np.abs(g)
    lo, hi = g - reach, g + reach
    sign = np.where(lo > 0, np.maximum(lo, 1e-20), np.where(hi < 0, np.minimum(hi, -1e-20), 0))
    return sign.astype(np.float32).reshape(n, 8), exact.reshape(n, 8), bound[::8], cost


def _thinned(grid: Grid, f: Field, leaves: np.ndarray, owners: np.ndarray,
             extra_ijk: np.ndarray, tables: _Tables, blocks: BlockField | None,
             q32: list | None, thin: Thin) -> tuple[np.ndarray, int]:
    """The owners' values (see ``sample_leaves``' ``thin``) and the evaluations made.

    Per owner, three masks of its LEAF^3 samples (a bit each, as _REGION): those
    some open sub-block holds (to evaluate), and those closed ones hold with
    each sign; a leaf's sub-blocks reach its own samples and the first layers
    of the owners above it (_SUB_MASKS)."""
    n = len(leaves)
    total = n + len(extra_ijk)
    sign, exact, bound, cost = _sub_blocks(grid, f, leaves, blocks, tables, q32, thin)
    if thin.fine or (thin.fine is None and cost > FINE_COST):
        return _refined(grid, f, leaves, owners, extra_ijk, tables, blocks, q32, sign, exact,
                        bound)
    masks = [np.zeros(total, np.uint64) for _ in range(3)]  # open, negative, positive
    kinds = (sign == 0, sign < 0, sign > 0)
    for d in range(8):
        rows = slice(None) if d == 0 else owners[:, d]
        for mask, kind in zip(masks, kinds, strict=True):
            bits = np.zeros(n, np.uint64)
            for s in range(8):
                if _SUB_MASKS[d, s]:
                    bits |= np.where(kind[:, s], _SUB_MASKS[d, s], np.uint64(0))
            if d == 0:
                mask[:n] |= bits
            else:  # one leaf a row per offset: no row twice
                mask[rows] |= bits
    # The centres' values, kept.
    centre_bits = np.bitwise_or.reduce(np.uint64(1) << _SUB_PLACE.astype(np.uint64))
    masks[0][:n] &= ~centre_bits
    need, negative, positive = (_unpack(m) for m in masks)
    # A number of the shared sign where closed sub-blocks hold a sample; +inf
    # where no leaf reads it (it takes no part in the clip test).
    values = np.where(negative, np.float32(-1), np.where(positive, np.float32(1),
                                                            np.float32(np.inf)))
    values[:n, _SUB_PLACE] = exact
    counted = exact.size + _evaluate_marked(values.reshape(-1), need, leaves, extra_ijk, f,
                                            blocks, tables, q32)
    # A sample of a block proved of one sign, evaluated for an open one beside
    # it, has that sign: else the bound is too small.
    need[:n, _SUB_PLACE] = True
    _agree(grid, (negative & positive) |
           (need & ((negative & (values >= 0)) | (positive & (values <= 0)))), leaves,
           extra_ijk)
    return values.reshape(total, LEAF, LEAF, LEAF), counted


def _values_at(f: Field, blocks: BlockField | None, tables: _Tables, q32: list | None,
               origins: np.ndarray, at: np.ndarray) -> np.ndarray:
    """g at the samples ``at`` (flat indices over the LEAF^3 samples, C order, of
    the leaf blocks at ``origins``): on the GPU's block sampler where there is
    one, else f at the points, clipped by the box."""
    if blocks is not None:
        return blocks(origins, tables.coord, LEAF_BITS, None, at, q32)
    return np.maximum(_evaluate(f, tables.sample_points(origins, at)),
                      tables.sample_clip(origins, at).astype(np.float32))


def _evaluate_marked(flat: np.ndarray, need: np.ndarray, leaves: np.ndarray,
                     extra_ijk: np.ndarray, f: Field, blocks: BlockField | None,
                     tables: _Tables, q32: list | None) -> int:
    """Into ``flat`` (the owners' samples: the leaves', then the extra owners'),
    g at the samples ``need`` marks (an owner a row); how many were evaluated."""
    count = 0
    for first, origins in ((0, leaves), (len(leaves), extra_ijk)):
        at = np.flatnonzero(need[first:first + len(origins)])
        if len(at):
            flat[first * LEAF ** 3 + at] = _values_at(f, blocks, tables, q32, origins, at)
            count += len(at)
    return count


def _agree(grid: Grid, wrong: np.ndarray, leaves: np.ndarray, extra_ijk: np.ndarray
           ) -> None:
    """Raise UnsoundBound where ``wrong`` (owners, LEAF^3) marks a sample whose
    sign contradicts one a block or a neighbour proved for it."""
    if not wrong.any():
        return
    owner, place = np.divmod(int(np.flatnonzero(wrong)[0]), LEAF ** 3)
    origin = leaves[owner] if owner < len(leaves) else extra_ijk[owner - len(leaves)]
    where = grid.points(origin + _OWN[place])
    raise UnsoundBound("a sample of a block of cells that the scene's Lipschitz bound "
                       f"proved of one sign has the other (near "
                       f"{', '.join(f'{x:.4g}' for x in where)}): the bound is too small")


# A leaf's (LEAF + 1)^3 corners: which sub-blocks hold each (float32, for
# products), and the corners of the even lattice (every coordinate even).
_CORNER = np.stack(np.meshgrid(*[np.arange(_SIDE)] * 3, indexing="ij"), -1).reshape(-1, 3)
_HOLDS = np.all((_CORNER[None] >= _SUB_FIRST[:, None]) &
                (_CORNER[None] <= _SUB_FIRST[:, None] + SUB), axis=2).astype(np.float32)
_EVEN = np.all(_CORNER % 2 == 0, axis=1).reshape(_SIDE, _SIDE, _SIDE)
_REGIONS = [(tuple(slice(0, 1) if k else slice(0, LEAF) for k in step),
             tuple(slice(LEAF, _SIDE) if k else slice(0, LEAF) for k in step))
            for step in CHILDREN.tolist()]  # per offset: the owner's part, the leaf's


def _gather(owners: np.ndarray, data: np.ndarray) -> np.ndarray:
    """``data`` (owners, LEAF, LEAF, LEAF) at each leaf's (LEAF + 1)^3 corners."""
    n = len(owners)
    out = np.empty((n, _SIDE, _SIDE, _SIDE), data.dtype)
    for d, (src, dst) in enumerate(_REGIONS):
        rows = slice(0, n) if d == 0 else owners[:, d]
        out[(slice(None), *dst)] = data[(rows, *src)]
    return out


def _scatter(owners: np.ndarray, mask: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``out`` (owners, LEAF, LEAF, LEAF) bool, or'd with each leaf's corner mask
    ``mask`` (n, LEAF + 1, ...) at its owners (one leaf a row per offset)."""
    n = len(owners)
    for d, (src, dst) in enumerate(_REGIONS):
        rows = slice(0, n) if d == 0 else owners[:, d]
        out[(rows, *src)] |= mask[(slice(None), *dst)]
    return out


def _shifted(a: np.ndarray, axis: int, step: int, fill: bool = False) -> np.ndarray:
    """a moved by ``step`` (+1 or -1) along ``axis`` of its corners: out[p] = a[p +
    step e_axis], ``fill`` past the edge."""
    out = np.full_like(a, fill)
    take = [slice(None)] * a.ndim
    put = [slice(None)] * a.ndim
    take[axis] = slice(1, None) if step > 0 else slice(0, -1)
    put[axis] = slice(0, -1) if step > 0 else slice(1, None)
    out[tuple(put)] = a[tuple(take)]
    return out


def _refined(grid: Grid, f: Field, leaves: np.ndarray, owners: np.ndarray,
             extra_ijk: np.ndarray, tables: _Tables, blocks: BlockField | None,
             q32: list | None, sign: np.ndarray, exact: np.ndarray, bound: np.ndarray
             ) -> tuple[np.ndarray, int]:
    """``_thinned`` with ``Thin.fine``: of the open sub-blocks' samples, only
    those marching cubes reads (the ends of the grid edges the surface
    crosses), found in passes over the leaves' corners:

    1. the sub-blocks' centres (the odd lattice), which ``_sub_blocks`` took;
    2. the open sub-blocks' corners (the even lattice);
    3. of the rest, those whose sign no evaluated neighbour h away settles
       (|g| above the leaf's bound times h there: they share its sign), each
       such corner lying h from a sample of 1. or 2. in its open sub-block;
    4. where two neighbours' signs (evaluated, settled, or from a closed
       sub-block) differ, the ends not yet evaluated.
    Every other sample takes a number of its known sign."""
    n = len(leaves)
    total = n + len(extra_ijk)
    shape = (total, LEAF, LEAF, LEAF)
    values = np.zeros(shape, np.float32)
    done = np.zeros(shape, bool)  # evaluated
    known = np.zeros(shape, np.int8)  # -1, 1: the sign a closed sub-block or a neighbour settles
    flat = values.reshape(-1)
    counted = [0]

    def evaluate(need: np.ndarray) -> None:
        need &= ~done
        counted[0] += _evaluate_marked(flat, need, leaves, extra_ijk, f, blocks, tables, q32)
        done[need] = True

    # 1. The centres.
    values.reshape(total, -1)[:n, _SUB_PLACE] = exact
    done.reshape(total, -1)[:n, _SUB_PLACE] = True
    counted[0] += exact.size
    corners = (n, _SIDE, _SIDE, _SIDE)
    open5 = ((sign == 0).astype(np.float32) @ _HOLDS > 0).reshape(corners)
    for s_value, k in ((1, sign > 0), (-1, sign < 0)):
        closed5 = (k.astype(np.float32) @ _HOLDS > 0).reshape(corners)
        hit = _scatter(owners, closed5, np.zeros(shape, bool))
        _agree(grid, (hit & (known == -s_value)).reshape(total, -1), leaves, extra_ijk)
        known[hit] = s_value
    # 2. The even lattice of the open sub-blocks.
    evaluate(_scatter(owners, open5 & _EVEN, np.zeros(shape, bool)))
    # 3. Signs settled by a neighbour h away.
    v5, d5 = _gather(owners, values), _gather(owners, done)
    reach = (bound * grid.h + 1e-6 * grid.h)[:, None, None, None]
    margin = np.abs(v5) * (1 - 1e-6) - reach
    above = d5 & (margin > 0) & (v5 > 0)
    below = d5 & (margin > 0) & (v5 < 0)
    up, down = np.zeros(corners, bool), np.zeros(corners, bool)
    for axis in (1, 2, 3):
        for step in (1, -1):
            up |= _shifted(above, axis, step)
            down |= _shifted(below, axis, step)
    settled = open5 & ~d5 & (up | down)
    for s_value, k in ((1, settled & up), (-1, settled & down)):
        hit = _scatter(owners, k, np.zeros(shape, bool))
        _agree(grid, (hit & (known == -s_value)).reshape(total, -1), leaves, extra_ijk)
        known[hit] = s_value
    evaluate(_scatter(owners, open5 & ~d5 & ~(up | down), np.zeros(shape, bool)))
    # 4. The ends of the edges whose ends' signs differ.
    v5, d5, k5 = _gather(owners, values), _gather(owners, done), _gather(owners, known)
    s5 = np.where(d5, np.where(v5 < 0, -1, 1), k5).astype(np.int8)
    ends = np.zeros(corners, bool)
    for axis in (1, 2, 3):
        cross = (s5 != _shifted(s5, axis, 1)) & (_shifted(s5, axis, 1) != 0) & (s5 != 0)
        ends |= cross | _shifted(cross, axis, -1)
    evaluate(_scatter(owners, ends & ~d5, np.zeros(shape, bool)))
    _agree(grid, (done & (((known < 0) & (values >= 0)) | ((known > 0) & (values <= 0))))
           .reshape(total, -1), leaves, extra_ijk)
    # The rest: their known sign, or +inf where no leaf reads them.
    rest = ~done
    values[rest] = np.where(known[rest] < 0, np.float32(-1),
                            np.where(known[rest] > 0, np.float32(1), np.float32(np.inf)))
    return values, counted[0]


def _unpack(mask: np.ndarray) -> np.ndarray:
    """(n, LEAF^3) bool: bit b of each uint64 mask at column b."""
    bytes_ = np.ascontiguousarray(mask, "<u8").view(np.uint8).reshape(len(mask), 8)
    return np.unpackbits(bytes_, axis=1, bitorder="little").view(bool)


def _sub_masks() -> np.ndarray:
    """[d, s]: the samples of the owner at offset d (CHILDREN) from a leaf that
    the leaf's sub-block s holds, as a bit mask over the owner's LEAF^3 samples
    (bit (i LEAF + j) LEAF + k for sample (i, j, k))."""
    # [d, b]: owned sample b of the owner at offset d, as a place among the
    # leaf's (LEAF + 1)^3 corners; held[d, s, b] where sub-block s holds it.
    corner = _OWN[None] + LEAF * CHILDREN[:, None]
    first = _SUB_FIRST[None, :, None]
    held = np.all((corner[:, None] >= first) & (corner[:, None] <= first + SUB)
                  & (corner[:, None] <= LEAF), axis=3)
    return np.bitwise_or.reduce(held.astype(np.uint64) << _BITS, axis=2)


_SUB_MASKS = _sub_masks()


# Leaf ids up to which the owners are found through a table over all of them
# (an int64 each: 128 MiB at the cap); past it, by searching the active
# leaves' sorted ids.
DENSE_KEYS = 1 << 24


def _owners(keys: np.ndarray, need: np.ndarray, total: int
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """For the sorted leaf ids ``keys`` and the ids ``need`` (n, 8) of their
    upper neighbours: each neighbour's owner (its index in keys, or n + its
    index among the extra leaves), where it is not in keys, the extra leaves'
    ids (sorted, distinct) and each missing neighbour's index among them."""
    n = len(keys)
    if total <= DENSE_KEYS:
        table = np.full(total, -1, np.int64)
        table[keys] = np.arange(n)
        owners = table.take(need)
        missing = owners < 0
        wanted = need[missing]
        mark = np.zeros(total, bool)
        mark[wanted] = True
        extra = np.flatnonzero(mark)
        table[extra] = n + np.arange(len(extra))
        owners[missing] = table.take(wanted)
        return owners, missing, extra, owners[missing] - n
    pos = np.searchsorted(keys, need).clip(0, max(n - 1, 0))
    missing = keys[pos] != need if n else np.ones(need.shape, bool)
    extra, inverse = np.unique(need[missing], return_inverse=True)
    pos[missing] = n + inverse
    return pos, missing, extra, inverse


def leaf_values(grid: Grid, f: Field, leaves: np.ndarray, stats: Stats,
                batch: int = BATCH_LEAVES, blocks: BlockField | None = None,
                thin: Thin | None = None) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """For batches of leaves (x-major, as ``active_leaves`` gives them): their
    origins and g = max(f, clip box) at their (LEAF + 1)^3 samples, shape (leaves,
    LEAF + 1, LEAF + 1, LEAF + 1) (with ``thin``, as ``sample_leaves`` says); the
    field is evaluated (by ``sample_leaves``) when the first batch is asked for."""
    samples = sample_leaves(grid, f, leaves, stats, blocks, thin)
    for start in range(0, len(leaves), batch):
        yield leaves[start:start + batch], samples.blocks(start, start + batch)


def _evaluate(f: Field, points: np.ndarray) -> np.ndarray:
    out = np.empty(len(points), np.float32)
    for start in range(0, len(points), CHUNK):
        out[start:start + CHUNK] = f(points[start:start + CHUNK])
    return out


def _axis(grid: Grid, axis: int, last: int) -> np.ndarray:
    """The coordinates of samples 0..last along ``axis`` (float64, as
    ``Grid.points`` computes them)."""
    return grid.lo[axis] + np.arange(last + 1) * grid.h


class _Tables:
    """Per-axis tables over every sample index (a leaf past the grid: the owners
    above the last leaves), from which points and the clip box's distance are
    built by broadcasting over each leaf's LEAF^3 samples."""

    _SHAPES = ((-1, LEAF, 1, 1), (-1, 1, LEAF, 1), (-1, 1, 1, LEAF))

    def __init__(self, grid: Grid):
        centre = (grid.clip_lo + grid.clip_hi) / 2
        half = (grid.clip_hi - grid.clip_lo) / 2
        self.coord, self.q = [], []
        for a in range(3):
            x = _axis(grid, a, grid.n[a] + LEAF)
            # float32(lo + i h), the value grid.points rounds to.
            self.coord.append(x.astype(np.float32))
            # |x - centre| - half extent: the clip box's distance is a function of
            # these three (as grid.clip computes it).
            self.q.append(np.abs(x - centre[a]) - half[a])

    def points(self, origins: np.ndarray) -> np.ndarray:
        """(leaves, LEAF, LEAF, LEAF, 3) float32 sample positions (spans of
        leaves on the worker threads)."""
        out = np.empty((len(origins), LEAF, LEAF, LEAF, 3), np.float32)

        def fill(a0: int, b0: int) -> None:
            for a in range(3):
                index = origins[a0:b0, a, None] + np.arange(LEAF)
                out[a0:b0, ..., a] = self.coord[a][index].reshape(self._SHAPES[a])

        threads.each_span(fill, len(origins))
        return out

    def sample_points(self, origins: np.ndarray, at: np.ndarray) -> np.ndarray:
        """(len(at), 3) float32 positions of the samples ``at`` (flat indices into
        (leaves, LEAF^3))."""
        leaf, place = np.divmod(at, LEAF ** 3)
        out = np.empty((len(at), 3), np.float32)
        for a in range(3):
            index = np.ascontiguousarray(origins[:, a]).take(leaf) + _OWN[:, a].take(place)
            out[:, a] = self.coord[a].take(index)
        return out

    def sample_clip(self, origins: np.ndarray, at: np.ndarray) -> np.ndarray:
        """The clip box's exact distance (float64, as ``clip``) at the samples
        ``at`` (flat indices into (leaves, LEAF^3))."""
        leaf, place = np.divmod(at, LEAF ** 3)
        return _box_distance([self.q[a].take(np.ascontiguousarray(origins[:, a]).take(leaf)
                                             + _OWN[:, a].take(place)) for a in range(3)])

    def clip(self, values: np.ndarray, origins: np.ndarray) -> None:
        """values = max(values, clip box), in place, for leaves with these origins.

        Inside the box its distance is max(qx, qy, qz), whose largest over a leaf is
        at the leaf's corners (each q is convex).  Only leaves where that reaches
        the smallest value, or with a sample outside the box, can change: those
        take the exact distance (float64, as grid.clip), the rest are left alone."""
        if not len(values):
            return
        first = [origins[:, a] for a in range(3)]
        last = [x + LEAF - 1 for x in first]
        top = np.maximum.reduce([np.maximum(self.q[a][first[a]], self.q[a][last[a]])
                                 for a in range(3)])
        # float32 rounding keeps the order, so top below the float32 values is
        # enough; the smallest value of a leaf is needed only where top reaches
        # the smallest of all.
        flat = values.reshape(len(values), LEAF ** 3)
        top32 = top.astype(np.float32)
        maybe = np.flatnonzero(top32 >= flat.min())
        reach = np.zeros(len(values), bool)
        reach[maybe] = top32[maybe] >= flat[maybe].min(axis=1)
        touched = np.flatnonzero((top >= 0) | reach)

        def clip(a0: int, b0: int) -> None:
            touch = touched[a0:b0]
            # Per leaf, |x - centre| - half extent along each axis at its LEAF
            # coordinates, shaped to broadcast over the leaf's samples (C order).
            q = [self.q[a].take(first[a][touch, None] + _STEPS).reshape(self._SHAPES[a])
                 for a in range(3)]
            # Inside the box its distance is max(qx, qy, qz); the whole formula
            # only for the leaves with a sample outside.
            box = np.minimum(np.maximum(np.maximum(q[0], q[1]), q[2]), 0.0)
            far = np.flatnonzero(top[touch] >= 0)
            if len(far):
                box[far] = _box_distance([x[far] for x in q])
            flat[touch] = np.maximum(flat[touch], box.reshape(len(touch), -1).astype(np.float32))

        threads.each_span(clip, len(touched))
