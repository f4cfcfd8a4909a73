"""The cell grid over a set of closed contours (quadratic Bezier segments and
lines) that ``sdc_text`` (shaders/text.glsl) reads: for each cell, the segments
that can be nearest to a point of it, and a reference point with its winding
number.

The grid is uniform over the contours' box padded by ``PAD`` ems (at least a
cell): cells of side ``CELL`` ems, larger where the grid would pass
``MAX_CELLS``.  Each segment is sampled at points at most ``CELL / 8`` apart
along it, so that every point of the segment lies within r (its own bound of
half its samples' spacing along the curve) of a sample.  For a cell C:

- the least upper bound T = min over segments s of max over C of d(., s),
  bounded above by the farthest corner from each of the segment's samples;
- the candidates: every s whose lower bound of d(C, s) (the nearest sample's
  distance to C less r) is at most T.  A point of C has its nearest segment
  there, since that segment's distance is at most T.  A k-d tree of the
  samples finds, for each cell, the samples within d(centre, nearest sample)
  + the cell's diagonal + the largest r, the only ones that can decide;
- those that can touch C (lower bound at most a small slack) are the segments
  the path from the reference point to a point of the cell may cross.  A list
  holds the lines that do not touch C, the lines that do, the curves that do,
  the curves that do not: the lines, the curves and those that touch are
  each one run of it.

Reference points are the cells' centres, moved (to the point of a 7 x 7
lattice in the cell farthest from the contours) where a centre lies within
``MARGIN`` of a cell's side of a contour, so that on the GPU the crossings
near it are never in doubt; their winding numbers come exactly from
``fonts.winding``.

``cached_build`` keeps each grid on disk (``disk_cache``, kind "text"), keyed
by the contours it was built from: a text is laid out in every process (the
font is read), but its grid, the costly part, is made once.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from msgspec import Struct

from . import assets, disk_cache, fonts, lazy

spatial = lazy.module("scipy.spatial")

CELL = 1 / 16           # ems: a cell's side
PAD = 0.25              # ems: the grid's margin around the contours
MAX_CELLS = 1 << 16
MAX_LIST = 4096         # segments a cell may list (the helper's loops' bound)
SPACING = 1 / 8         # of a cell: the largest gap between a segment's samples
MARGIN = 0.05           # of a cell: how far a reference point stays from the contours
# What the grids on disk depend on besides their contours: bump it when build's
# result changes.
CACHE_VERSION = 1
CACHE_KIND = "text"
_CACHE_LIMIT = 1 << 30  # bytes of a cache file read


class Grid(Struct, frozen=True):
    """The numbers ``sdc_text`` reads (``rows``, four to a row) and its
    arguments: the grid's box (lo.x, lo.y, hi.x, hi.y), its columns and rows,
    the cell's side, the row of segment 0; and each cell's list lengths."""

    rows: np.ndarray               # (k, 4) float64
    box: tuple[float, float, float, float]
    cells: tuple[int, int]
    cell: float
    segs: int
    candidates: np.ndarray         # (cells,) the list's length
    crossing: np.ndarray           # (cells,) how many of the list can cross the cell
    lines: np.ndarray              # (cells,) how many of the list are lines


def _grid_shape(lo: np.ndarray, hi: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """The cell's side, the grid's lower corner and its counts (columns, rows)."""
    cell = CELL
    while True:
        pad = max(PAD, cell)
        extent = hi - lo + 2 * pad
        counts = np.maximum(1, np.ceil(extent / cell)).astype(np.int64)
        if counts[0] * counts[1] <= MAX_CELLS:
            break
        cell *= math.sqrt(counts[0] * counts[1] / MAX_CELLS) * 1.01
    centre = (lo + hi) / 2
    start = centre - counts * cell / 2
    return cell, start, counts


def _samples(quads: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points along each segment at most ``spacing`` apart along it, each point's
    segment, and each segment's r (every point of it lies within r of a sample):
    |B'(t)| <= 2 max(|b - a|, |c - b|), so the curve between two samples of
    parameter step h is at most that times h long."""
    a, b, c = quads[:, 0], quads[:, 1], quads[:, 2]
    speed = 2 * np.maximum(np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1))
    steps = np.maximum(1, np.ceil(speed / spacing)).astype(np.int64)
    owner = np.repeat(np.arange(len(quads)), steps + 1)
    first = np.concatenate([[0], np.cumsum(steps + 1)[:-1]])
    t = (np.arange(len(owner)) - first[owner]) / steps[owner]
    u = t[:, None]
    pts = (1 - u) ** 2 * a[owner] + 2 * u * (1 - u) * b[owner] + u * u * c[owner]
    return pts, owner, speed / (2 * steps)


def build(quads: np.ndarray, is_line: np.ndarray) -> Grid:
    """The grid over the closed contours made of ``quads`` (n, 3, 2: start,
    control, end; a line's control point its midpoint), ``is_line`` (n,)."""
    n = len(quads)
    lo_q, hi_q = fonts.quad_box(quads)
    lo, hi = lo_q.min(0), hi_q.max(0)
    cell, start, counts = _grid_shape(lo, hi)
    nx, ny = int(counts[0]), int(counts[1])
    ncell = nx * ny
    half = cell / 2
    slack = 1e-4 * cell
    iy, ix = np.divmod(np.arange(ncell), nx)
    centres = start + (np.stack([ix, iy], 1) + 0.5) * cell

    pts, owner, radius = _samples(quads, SPACING * cell)
    rmax = float(radius.max())
    tree = spatial.cKDTree(pts)
    nearest, _ = tree.query(centres)
    reach = nearest + 2 * math.sqrt(2) * half + rmax + 2 * slack

    kept_cell, kept_seg, kept_rank = [], [], []
    chunk = 2048
    for c0 in range(0, ncell, chunk):
        c1 = min(ncell, c0 + chunk)
        found = tree.query_ball_point(centres[c0:c1], reach[c0:c1], return_sorted=False)
        sizes = np.fromiter(map(len, found), np.int64, c1 - c0)
        cells_of = np.repeat(np.arange(c0, c1), sizes)
        sample = np.fromiter(itertools.chain.from_iterable(found), np.int64, int(sizes.sum()))
        q = pts[sample] - centres[cells_of]
        # Distance from the sample to the cell (grown by the slack), and to its
        # farthest corner.
        outside = np.maximum(np.abs(q) - (half + slack), 0.0)
        near = np.hypot(outside[:, 0], outside[:, 1])
        far = np.hypot(np.abs(q[:, 0]) + half + slack, np.abs(q[:, 1]) + half + slack)
        seg = owner[sample]
        key = cells_of * n + seg
        order = np.argsort(key, kind="stable")
        key, near, far, seg, cells_of = key[order], near[order], far[order], seg[order], \
            cells_of[order]
        heads = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
        pair_cell = cells_of[heads]
        pair_seg = seg[heads]
        # Samples out of reach are at least reach - the half diagonal from the cell.
        lower = np.minimum(np.minimum.reduceat(near, heads),
                           reach[pair_cell] - math.sqrt(2) * (half + slack)) \
            - radius[pair_seg]
        upper = np.minimum.reduceat(far, heads)
        bound = np.full(c1 - c0, np.inf)
        np.minimum.at(bound, pair_cell - c0, upper)
        keep = lower <= bound[pair_cell - c0]
        cross = (lower <= slack)[keep]
        ps = pair_seg[keep]
        kept_cell.append(pair_cell[keep])
        kept_seg.append(ps)
        # Per cell: the lines that do not cross it, the lines that do, the
        # curves that do, the curves that do not; so the lines, the curves and
        # the crossing segments each make one run.
        kept_rank.append(np.where(is_line[ps], np.where(cross, 1, 0), np.where(cross, 2, 3)))
    pc, ps, rank = (np.concatenate(x) for x in (kept_cell, kept_seg, kept_rank))
    order = np.lexsort((ps, rank, pc))
    pc, ps, rank = pc[order], ps[order], rank[order]
    counts_of = np.stack([np.bincount(pc[rank == r], minlength=ncell) for r in range(4)])
    n_cand = counts_of.sum(0)
    n_lines = counts_of[0] + counts_of[1]
    cross_from = counts_of[0]
    n_cross = counts_of[1] + counts_of[2]
    if n_cand.max() > MAX_LIST:
        raise ValueError(f"a cell near {int(n_cand.max())} segments (at most {MAX_LIST})")

    refs = _reference_points(centres, cell, tree, rmax)
    wind = fonts.winding(refs, quads, is_line)

    # The numbers: cells, segments, lists.
    segs_row = 2 * ncell
    list_rows = (n_cand + 3) // 4
    list_start = segs_row + 2 * n + np.concatenate([[0], np.cumsum(list_rows)[:-1]])
    # (and a last row of zeros, which an empty last list starts at)
    total = segs_row + 2 * n + int(list_rows.sum()) + 1
    rows = np.zeros((total, 4))
    rows[0:segs_row:2, 0:2] = refs
    rows[0:segs_row:2, 2] = wind
    rows[0:segs_row:2, 3] = cross_from + n_cross
    rows[1:segs_row:2, 0] = list_start
    rows[1:segs_row:2, 1] = n_lines
    rows[1:segs_row:2, 2] = n_cand
    rows[1:segs_row:2, 3] = cross_from
    rows[segs_row:segs_row + 2 * n:2, 0:2] = quads[:, 0]
    rows[segs_row:segs_row + 2 * n:2, 2:4] = quads[:, 2]
    rows[segs_row + 1:segs_row + 2 * n:2, 0:2] = quads[:, 1]
    rows[segs_row + 1:segs_row + 2 * n:2, 2] = is_line
    # Each list from its own row: an entry's place is 4 (its list's row) + its rank in the list.
    first_of = np.concatenate([[0], np.cumsum(n_cand)[:-1]])
    where = 4 * (list_start[pc] - segs_row - 2 * n) + np.arange(len(pc)) - first_of[pc]
    flat = np.zeros(int(list_rows.sum()) * 4)
    flat[where] = ps
    rows[segs_row + 2 * n:total - 1] = flat.reshape(-1, 4)
    hi_box = start + counts * cell
    return Grid(rows, (float(start[0]), float(start[1]), float(hi_box[0]), float(hi_box[1])),
                (nx, ny), float(cell), segs_row, n_cand, n_cross, n_lines)


def cached_build(quads: np.ndarray, is_line: np.ndarray) -> Grid:
    """``build``'s grid, read from the disk cache where a process made it before
    (and written there when it is made)."""
    quads = np.ascontiguousarray(quads, dtype="<f8")
    is_line = np.ascontiguousarray(is_line, dtype="|u1")
    name = disk_cache.key(CACHE_VERSION, list(quads.shape),
                          assets.digest(quads.tobytes() + is_line.tobytes()))
    found = disk_cache.read(CACHE_KIND, name, _CACHE_LIMIT)
    grid = _from_cache(*found) if found is not None else None
    if grid is None:
        grid = build(quads, is_line.astype(bool))
        disk_cache.write(CACHE_KIND, name, {
            "box": list(grid.box), "cells": list(grid.cells), "cell": grid.cell,
            "segs": grid.segs}, {"rows": grid.rows, "candidates": grid.candidates,
                                 "crossing": grid.crossing, "lines": grid.lines})
    return grid


def _from_cache(fields: dict, arrays: dict) -> Grid | None:
    """The grid of a cache file's fields and arrays, or None where they are not
    one ``build`` makes."""
    try:
        box = tuple(float(x) for x in fields["box"])
        nx, ny = (int(n) for n in fields["cells"])
        cell, segs = float(fields["cell"]), int(fields["segs"])
        rows, lists = arrays["rows"], [arrays[k] for k in ("candidates", "crossing", "lines")]
    except (ValueError, KeyError, TypeError):
        return None
    sane = (len(box) == 4 and all(map(math.isfinite, box)) and math.isfinite(cell) and cell > 0
            and nx >= 1 and ny >= 1 and nx * ny <= MAX_CELLS
            and rows.ndim == 2 and rows.shape[1] == 4
            and rows.dtype == np.float64 and np.all(np.isfinite(rows))
            and 0 <= segs <= len(rows)
            and all(a.shape == (nx * ny,) and a.dtype.kind == "i" for a in lists))
    return Grid(rows, box, (nx, ny), cell, segs, *lists) if sane else None  # type: ignore[arg-type]


def _reference_points(centres: np.ndarray, cell: float, tree,
                      rmax: float) -> np.ndarray:
    """Each cell's centre, or where it lies within MARGIN of the contours, the
    point of a 7 x 7 lattice in the cell farthest from them."""
    refs = centres.copy()
    clear, _ = tree.query(centres)
    close = np.flatnonzero(clear - rmax < MARGIN * cell)
    if len(close):
        offsets = (np.stack(np.meshgrid(np.arange(7), np.arange(7)), -1).reshape(-1, 2)
                   - 3) / 7 * cell
        cand = centres[close, None, :] + offsets[None]
        d, _ = tree.query(cand.reshape(-1, 2))
        best = np.argmax(d.reshape(len(close), -1), axis=1)
        refs[close] = cand[np.arange(len(close)), best]
    return refs


__all__ = ["CELL", "MAX_CELLS", "MAX_LIST", "PAD", "Grid", "build"]
