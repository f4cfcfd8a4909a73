"""The sampling grid of a mesh and its sparse, coarse-to-fine evaluation.

The field sampled is the scene's field clipped to the bounds,
g = max(f, box), with ``box`` the exact distance to the bounds shrunk by half a
cell: the outermost samples are always outside, so the surface closes there.

Pruning: g is L-Lipschitz with L = max(scene bound, 1), so a block of cells whose
centre value exceeds L times the block's half-diagonal holds no sample of the
other sign and no surface.  Blocks of 64 cells are tested, the survivors split
in eight down to leaves of ``LEAF`` cells, and only the corners of the cells of
surviving leaves are evaluated.  Every cell the surface crosses lies in a
surviving leaf, and its corners get the values a dense grid would give it, so
the pruned mesh is the dense one.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from ..core.errors import UsageError

LEAF = 4  # cells along a leaf block's side
TOP = 64  # cells along a block's side at the first pruning level
BATCH_LEAVES = 8192  # leaves evaluated together (about a million points)

# Caps, checked before any evaluation (see the README's "Meshes").
MAX_SIDE = 4096  # cells along any side of the grid
MAX_CELLS = 2 ** 33  # cells in the whole grid

Field = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Grid:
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
        """Exact distance to the clip box (float64)."""
        centre = (self.clip_lo + self.clip_hi) / 2
        q = np.abs(points - centre)
        q -= (self.clip_hi - self.clip_lo) / 2
        inside = np.minimum(q.max(axis=-1), 0.0)
        np.maximum(q, 0.0, out=q)
        q *= q
        return np.sqrt(q.sum(axis=-1)) + inside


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
        if not (isinstance(cells, (int, np.integer)) and 1 <= cells <= MAX_SIDE):
            raise UsageError(f"cells must be a whole number from 1 to {MAX_SIDE} (the cap on "
                             f"a side), got {cells!r}")
        # Two cells of padding on each side are part of the count.
        h = float(extent.max()) / (cells - 4 if pad and cells > 8 else cells)
    else:
        if not (isinstance(resolution, (int, float)) and math.isfinite(resolution)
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


@dataclass
class Stats:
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


def active_leaves(grid: Grid, g: Field, lipschitz: float, stats: Stats,
                  prune: bool = True) -> np.ndarray:
    """Integer origins (in cells) of the leaf blocks that may hold surface, in
    x-major order; ``lipschitz`` bounds the slope of g."""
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
    while True:
        centres = grid.points(blocks) + size * grid.h / 2
        values = g(centres).astype(np.float64)
        stats.evaluated += len(blocks)
        radius = size * grid.h * math.sqrt(3) / 2
        # A hair of slack for float32 rounding of the values.
        keep = np.abs(values) <= lip * radius * (1 + 1e-4) + 1e-6 * grid.h
        stats.pruned_inside |= bool(np.any(values[~keep] < 0))
        stats.pruned_outside |= bool(np.any(values[~keep] > 0))
        blocks = blocks[keep]
        if size == LEAF:
            break
        size //= 2
        offsets = CHILDREN * size
        blocks = (blocks[:, None, :] + offsets[None]).reshape(-1, 3)
        blocks = blocks[np.all(blocks < n, axis=1)]
    order = np.lexsort((blocks[:, 2], blocks[:, 1], blocks[:, 0]))
    return blocks[order]


CHILDREN = np.array([(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)],
                    dtype=np.int64)
_LOCAL = np.stack(np.meshgrid(*[np.arange(LEAF + 1)] * 3, indexing="ij"),
                  axis=-1).reshape(-1, 3)


def leaf_values(grid: Grid, g: Field, leaves: np.ndarray, stats: Stats,
                batch: int = BATCH_LEAVES) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """For batches of leaves: their origins and the values at their (LEAF + 1)^3
    samples, shape (leaves, LEAF + 1, LEAF + 1, LEAF + 1).  Samples shared by
    leaves of a batch are evaluated once."""
    ny, nz = grid.samples[1], grid.samples[2]
    for start in range(0, len(leaves), batch):
        origins = leaves[start:start + batch]
        index = origins[:, None, :] + _LOCAL[None]
        linear = (index[..., 0] * ny + index[..., 1]) * nz + index[..., 2]
        unique, inverse = np.unique(linear.ravel(), return_inverse=True)
        ijk = np.stack([unique // (ny * nz), unique // nz % ny, unique % nz], axis=-1)
        values = g(grid.points(ijk))
        stats.evaluated += len(unique)
        side = LEAF + 1
        yield origins, values[inverse].reshape(len(origins), side, side, side)
