"""Surfaces from the leaf blocks of a grid: marching cubes and dual contouring.

Both work on batches of leaves (see ``grid.leaf_values``) and name what they
make by global grid indices, so the pieces of different batches fit together
without seams: a marching-cubes vertex is the grid edge it lies on, a
dual-contouring vertex the cell it lies in.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from functools import cache

import numpy as np
from msgspec import Struct

from ..core import threads
from ..core.errors import SdfcError
from . import tables
from .grid import BATCH_LEAVES, LEAF, Grid, Samples, UnsoundBound
from .tables import CORNERS, EDGE_AXIS, EDGE_CORNERS

# A crossing is kept this far (in edges) from the edge's ends, so that two crossings
# never fall on one point (a sample where the field is exactly 0).
_END = 1e-4

MAX_TRIANGLES = 100_000_000  # documented cap on a mesh's size


class TooLarge(SdfcError):
    """The mesh would have more than MAX_TRIANGLES triangles."""


def _corner_values(values: np.ndarray) -> np.ndarray:
    """(8, leaves, LEAF, LEAF, LEAF): each cell's value at corner c."""
    return np.stack([values[:, x:x + LEAF, y:y + LEAF, z:z + LEAF]
                     for x, y, z in CORNERS.tolist()])


def _cases(corners: np.ndarray) -> np.ndarray:
    weights = (1 << np.arange(8, dtype=np.int64)).reshape(8, 1, 1, 1, 1)
    return ((corners < 0) * weights).sum(axis=0)


def _check_faces(grid: Grid, origins: np.ndarray, values: np.ndarray,
                 active: np.ndarray) -> None:
    """Raise UnsoundBound where the surface crosses a leaf's face into a leaf that
    pruning dropped (a sound bound never lets that happen)."""
    inside = values < 0
    leaf_n = np.array(grid.n) // LEAF
    ids = origins // LEAF
    for axis in range(3):
        for side, step in ((0, -1), (LEAF, 1)):
            face = np.take(inside, side, axis=axis + 1).reshape(len(origins), -1)
            mixed = face.any(axis=1) & ~face.all(axis=1)
            if not mixed.any():
                continue
            nb = ids[mixed].copy()
            nb[:, axis] += step
            inside_grid = np.all((nb >= 0) & (nb < leaf_n), axis=1)
            key = (nb[:, 0] * leaf_n[1] + nb[:, 1]) * leaf_n[2] + nb[:, 2]
            pos = np.searchsorted(active, key).clip(0, len(active) - 1)
            missing = ~inside_grid | (active[pos] != key)
            if missing.any():
                where = grid.points(origins[mixed][missing][:1])[0]
                raise UnsoundBound(
                    "the surface runs into a block that the scene's Lipschitz bound "
                    f"proved empty (near {', '.join(f'{x:.4g}' for x in where)}): the "
                    "bound is too small")


def leaf_keys(grid: Grid, leaves: np.ndarray) -> np.ndarray:
    """Sorted linear ids of leaves (their origins in cells)."""
    leaf_n = np.array(grid.n) // LEAF
    ids = leaves // LEAF
    return np.sort((ids[:, 0] * leaf_n[1] + ids[:, 1]) * leaf_n[2] + ids[:, 2])


def _sample_ids(grid: Grid, ijk: np.ndarray) -> np.ndarray:
    ny, nz = grid.samples[1], grid.samples[2]
    return (ijk[..., 0] * ny + ijk[..., 1]) * nz + ijk[..., 2]


_SIDE = LEAF + 1
# A leaf's cells in C order: their (x, y, z) and their corner 0's flat position
# among the leaf's (LEAF + 1)^3 samples.
_CELL = np.stack(np.meshgrid(*[np.arange(LEAF)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
_CELL_SAMPLE = (_CELL[:, 0] * _SIDE + _CELL[:, 1]) * _SIDE + _CELL[:, 2]


_CELLS = LEAF ** 3
_CELL_BITS = _CELLS.bit_length() - 1  # a leaf's cells: a power of two
_OWNED = _CELLS * 3  # edges a leaf owns: from each cell's corner 0 along each axis


def _locate(offset: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For sample offsets (..., 3) from a leaf's origin, each in 0..LEAF: the
    leaf owning the sample (an index into CHILDREN, the leaf itself or one
    above it) and the sample's place among that leaf's LEAF^3 (C order)."""
    return (offset // LEAF) @ np.array([4, 2, 1]), \
        (offset % LEAF) @ np.array([LEAF * LEAF, LEAF, 1])


# Local edge e of cell c starts at the cell's corner CORNERS[EDGE_CORNERS[e, 0]]
# and is owned (numbered) by the cell there, in this leaf or one above it.
_leaf, _place = _locate(_CELL[:, None, :] + CORNERS[EDGE_CORNERS[:, 0]][None])
_EDGE_LEAF = _leaf.ravel()  # index c * 12 + e
_EDGE_OWNED = (_place * 3 + EDGE_AXIS[None]).ravel()
# The far end of the edge from cell c's corner 0 along axis a: index c * 3 + a.
_END_LEAF, _END_PLACE = (x.ravel() for x in _locate(_CELL[:, None, :] + np.eye(3, dtype=int)))
del _leaf, _place


_SLOTS = 5  # triangles of a case at most (tables.COUNT.max())
_LOW = [sum(1 << c for c in range(8) if not c >> a & 1) for a in range(3)]


@cache
def _case_tables() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per case: its triangle count (uint8); which of the edges from corner 0
    along x, y, z it crosses (corner 1 << axis on the other side of corner 0).
    Per (case, cell), bit a: the cell lies on its leaf's lower face along axis a,
    and the case's face there is mixed (so the leaf's face is).  And per (case, slot, cell)
    the three corners of the triangle as (owning leaf's index in CHILDREN) << 8
    | (the edge's place among that leaf's owned edges)."""
    case = np.arange(256)
    crossed = np.stack([((case >> (1 << a)) ^ case) & 1 for a in range(3)], axis=1)
    low = sum(((case[:, None] & m != 0) & (case[:, None] & m != m)
               & (_CELL[None, :, a] == 0)).astype(np.uint8) << a
              for a, m in enumerate(_LOW)).reshape(-1)
    tri = tables.TRIANGLES
    assert tri.shape[1] == _SLOTS
    # [cell, local edge] -> code, gathered at each case's edges: (case, slot, cell, corner).
    per_cell = (_EDGE_LEAF << 8 | _EDGE_OWNED).astype(np.int32).reshape(_CELLS, 12)
    code = np.ascontiguousarray(per_cell[:, np.maximum(tri, 0)].transpose(1, 2, 0, 3))
    return (tables.COUNT.astype(np.uint8), crossed.astype(bool), low,
            code.reshape(-1, 3))


@cache
def _crossed_case() -> np.ndarray:
    """Per case, whether it has triangles (bool)."""
    return _case_tables()[0] > 0


def _unsound(grid: Grid, origin: np.ndarray | None = None) -> UnsoundBound:
    near = "" if origin is None else \
        f" (near {', '.join(f'{x:.4g}' for x in grid.points(origin))})"
    return UnsoundBound("the surface runs into a block that the scene's Lipschitz bound "
                        f"proved empty{near}: the bound is too small")


def _missing_below(samples: Samples, start: int, stop: int) -> np.ndarray:
    """Per leaf of start..stop-1, bit a set where the leaf below it along axis a
    is not active (pruned, or past the grid)."""
    keys, n = samples.keys, len(samples.keys)
    here = keys[start:stop]
    out = np.zeros(len(here), np.uint8)
    for axis in range(3):
        below = here - samples.strides[axis]
        pos = np.searchsorted(keys, below).clip(0, max(n - 1, 0))
        missing = (samples.leaves[start:stop, axis] == 0) | (keys[pos] != below)
        out |= missing.astype(np.uint8) << np.uint8(axis)
    return out


def _leaf_cases(inside: np.ndarray) -> np.ndarray:
    """(leaves, LEAF, LEAF, LEAF) uint8 case numbers from (leaves, LEAF + 1, ...)
    inside flags: bit x + 2y + 4z is the corner at (x, y, z).  Combined along z,
    y, then x on the flat array, where each is a fixed shift."""
    flat = inside.reshape(-1)
    t = flat[:-1] | flat[1:] << np.uint8(4)
    t = t[:-_SIDE] | t[_SIDE:] << np.uint8(2)
    out = np.empty(len(flat), np.uint8)
    step = _SIDE * _SIDE
    np.bitwise_or(t[:-step], t[step:] << np.uint8(1), out=out[:len(t) - step])
    return out.reshape(inside.shape)[:, :LEAF, :LEAF, :LEAF]


def marching_cubes(grid: Grid, samples: Samples, check: bool = True,
                   progress: Callable[[int], None] | None = None,
                   batch: int = BATCH_LEAVES) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (float64) and triangles (int64, counter-clockwise seen from
    outside) of the surface g = 0 over the cells of ``samples``' leaves.

    A vertex is made once, by the cell whose corner 0 is the start of the grid
    edge it lies on (that cell is crossed, so it lies in an active leaf).
    Vertices are numbered leaf by leaf (in the leaves' order), then by cell and
    axis, in a table over the edges the leaves own, so a triangle finds its
    corners by arithmetic on its leaf's and the upper neighbours' places in the
    table, without a search; triangles come leaf by leaf and cell by cell.
    Spans of leaves (at most ``batch``, at least one a worker thread) find
    their crossings and number their vertices from 0, then place their
    vertices and make their triangles (adding the span's first vertex number
    to their corners'), each pass on the threads of ``core.threads``; in order
    are only the spans' counts, summed to where each span's vertices and
    triangles start.
    ``check``: raise UnsoundBound where the surface runs into a leaf that
    pruning dropped."""
    n = len(samples.leaves)
    spans = threads.spans(n, most=batch)
    inside = np.empty(samples.values.shape, np.uint8)
    threads.each_span(lambda a, b: np.less(samples.values[a:b], 0, out=inside[a:b],
                                           casting="unsafe"), len(inside))
    # Per owned edge the surface crosses, its vertex's number among its span's
    # (the rest unset); a span's first vertex number is added per leaf.
    number = np.empty(n * _OWNED, np.int32)
    found: list[_Crossed] = []
    triangles = 0
    for c in threads.map_ahead(lambda span: _crossings(grid, samples, inside, number, *span,
                                                       check), spans):
        found.append(c)
        triangles += int(c.count.sum(dtype=np.int64))
        if triangles > MAX_TRIANGLES:
            raise TooLarge(f"the mesh has more than the cap of {MAX_TRIANGLES:,} triangles; "
                           "use coarser cells or smaller bounds")
    # Each span's vertices and triangles follow the earlier spans', so the
    # threads write them in place.
    first_vertex = np.cumsum([0] + [len(c.positions) for c in found])
    first_face = np.cumsum([0] + [int(c.count.sum(dtype=np.int64)) for c in found])
    if not first_vertex[-1]:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    vertices = np.empty((first_vertex[-1], 3))
    faces = np.empty((first_face[-1], 3), np.int64)
    leaf_base = np.repeat(first_vertex[:-1].astype(np.int32), [b - a for a, b in spans])

    def connect(k: int) -> int:
        vertices[first_vertex[k]:first_vertex[k + 1]] = found[k].positions
        faces[first_face[k]:first_face[k + 1]] = _triangles(grid, samples, number, leaf_base,
                                                             found[k], check)
        return k

    for k in threads.parallel_map(connect, range(len(found))):
        if progress:
            progress(spans[k][1] - spans[k][0])
    return vertices, faces


class _Crossed(Struct, frozen=True):
    """The crossed cells of a span of leaves: their leaf, place and case, the
    triangles of each; the vertices on the owned edges the surface crosses."""

    leaf: np.ndarray
    place: np.ndarray
    case: np.ndarray
    count: np.ndarray
    positions: np.ndarray


def _crossings(grid: Grid, samples: Samples, inside: np.ndarray, number: np.ndarray,
               start: int, stop: int, check: bool) -> _Crossed:
    """The crossed cells of leaves start..stop-1 and the vertices they own,
    numbered from 0 in ``number`` (at the owned edges' ids); ``inside``: the
    samples' signs (as uint8, shaped like ``samples.values``);
    ``check``: raise UnsoundBound where the surface crosses a leaf's lower face."""
    count_of, crossed_of, low_of, _ = _case_tables()
    leaves, owners = samples.leaves, samples.owners
    values = samples.values.reshape(-1)
    case = _leaf_cases(samples.blocks(start, stop, inside)).reshape(-1)
    cell = np.flatnonzero(_crossed_case()[case])  # bool: numpy's fast nonzero
    case = case[cell]
    cell += start * _CELLS  # the leaf's index * _CELLS + the cell's place
    leaf, place = cell >> _CELL_BITS, cell & (_CELLS - 1)
    # The surface crossing a leaf's lower face into a leaf that pruning
    # dropped (a pruned leaf has one sign at all its samples, its upper faces
    # included; crossing an upper face shows as a triangle with a vertex owned
    # by an inactive leaf, see _triangles).
    if check and len(cell):
        missing_below = _missing_below(samples, start, stop)
        bad = low_of[(case.astype(np.int64) << _CELL_BITS) | place] & missing_below[leaf - start]
        if bad.any():
            raise _unsound(grid, leaves[leaf[np.argmax(bad != 0)]])
    # 1-D gathers throughout (numpy's fast ones).
    owned = np.flatnonzero(crossed_of.take(case, axis=0))
    owner, axis = np.divmod(owned, 3)
    start_cell = cell.take(owner)
    number[start_cell * 3 + axis] = np.arange(len(owned), dtype=np.int32)
    at, spot = leaf.take(owner), place.take(owner)
    end = spot * 3 + axis
    far = owners.reshape(-1).take(at * 8 + _END_LEAF.take(end)) * _CELLS + _END_PLACE.take(end)
    w0 = values.take(start_cell).astype(np.float64)
    w1 = values.take(far).astype(np.float64)
    t = np.clip(w0 / (w0 - w1), _END, 1 - _END)
    # The cell's corner in cells (whole numbers, exact as floats), plus t along
    # the edge's axis.
    pos = (leaves.take(at, axis=0) + _CELL.take(spot, axis=0)).astype(np.float64)
    pos.reshape(-1)[np.arange(0, 3 * len(at), 3) + axis] += t
    pos *= grid.h
    pos += grid.lo
    return _Crossed(leaf, place, case, count_of.take(case), pos)


def _triangles(grid: Grid, samples: Samples, number: np.ndarray, leaf_base: np.ndarray,
               c: _Crossed, check: bool) -> np.ndarray:
    """The triangles of crossed cells ``c``, as vertex numbers: ``number`` within
    the owning leaf's span plus ``leaf_base``, where that span's start."""
    _, _, _, corner_code = _case_tables()
    n = len(samples.leaves)
    first = np.cumsum(c.count, dtype=np.int64) - c.count
    # Row (case * _SLOTS + slot) * _CELLS + place of corner_code.
    row = np.repeat(c.case.astype(np.int64) * (_SLOTS * _CELLS) + c.place - first * _CELLS,
                    c.count)
    row += np.arange(0, len(row) * _CELLS, _CELLS)
    # Flat 1-D gathers throughout (numpy's fast ones): the corners' codes, the
    # owners (leaf * 8 + offset), then the vertex numbers.
    code = corner_code.take(row, axis=0)
    leaf = np.repeat(c.leaf, c.count)
    owner = code >> 8
    owner += (leaf * 8).astype(np.int32)[:, None]
    # The leaves owning the corners' edges: where their owned edges start in
    # ``number``, and their spans' first vertex numbers.
    at = samples.owners.reshape(-1).take(owner)
    if at.size and at.max() >= n:  # a vertex in a leaf pruning dropped
        bad = leaf[np.argmax((at >= n).any(axis=1))]
        raise _unsound(grid, samples.leaves[bad] if check else None)
    base = leaf_base.take(at)
    at *= _OWNED
    at += code & 0xFF
    vertex = number.take(at)
    vertex += base
    return vertex


# Quad around an edge along axis a: the cells at these offsets (in the two other
# axes, taken cyclically) from the cell at the edge's start, counter-clockwise
# seen from +a.
_RING = np.array([(0, 0), (-1, 0), (-1, -1), (0, -1)], dtype=np.int64)


def dual_contouring(grid: Grid, batches: Iterable[tuple[np.ndarray, np.ndarray]],
                    gradient: Callable[[np.ndarray], np.ndarray],
                    active: np.ndarray | None = None,
                    progress: Callable[[int], None] | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of g = 0 with one vertex per cell the surface
    crosses, placed where the tangent planes at the cell's edge crossings meet
    (the least-squares point of their QEF, kept in the cell), and a quad (two
    triangles) across each edge the surface crosses.  ``gradient(points)`` is
    grad g."""
    cell_ids, cell_pos, quads, signs = [], [], [], []
    for origins, values in batches:
        if active is not None:
            _check_faces(grid, origins, values, active)
        corners = _corner_values(values)
        case = _cases(corners)
        b, x, y, z = np.nonzero((case != 0) & (case != 255))
        ijk = origins[b] + np.stack([x, y, z], axis=-1)
        inside = (corners[:, b, x, y, z] < 0).T  # (m, 8)
        # Crossings on the cell's 12 edges.
        e_in0, e_in1 = inside[:, EDGE_CORNERS[:, 0]], inside[:, EDGE_CORNERS[:, 1]]
        crossed = e_in0 != e_in1  # (m, 12)
        mc, me = np.nonzero(crossed)
        v0 = corners[EDGE_CORNERS[me, 0], b[mc], x[mc], y[mc], z[mc]].astype(np.float64)
        v1 = corners[EDGE_CORNERS[me, 1], b[mc], x[mc], y[mc], z[mc]].astype(np.float64)
        t = np.clip(v0 / (v0 - v1), _END, 1 - _END)
        local = CORNERS[EDGE_CORNERS[me, 0]].astype(np.float64)
        local[np.arange(len(me)), EDGE_AXIS[me]] += t
        points = grid.lo + (ijk[mc] + local) * grid.h
        normals = gradient(points)
        norm = np.linalg.norm(normals, axis=1, keepdims=True)
        normals = np.divide(normals, norm, out=np.zeros_like(normals), where=norm > 0)
        cell_pos.append(grid.lo + (ijk + _solve_qef(len(ijk), mc, local, normals)) * grid.h)
        cell_ids.append(_sample_ids(grid, ijk))
        # Each crossed edge once: from the cell whose corner 0 is the edge's start.
        for axis in range(3):
            e = 4 * axis  # the local edge from corner 0 along axis
            sel = np.nonzero(crossed[:, e])[0]
            ring = np.zeros((len(sel), 4, 3), dtype=np.int64)
            u, w = (axis + 1) % 3, (axis + 2) % 3
            ring[:, :, u] = _RING[:, 0]
            ring[:, :, w] = _RING[:, 1]
            quads.append(_sample_ids(grid, ijk[sel][:, None, :] + ring))
            signs.append(inside[sel, 0])
        if progress:
            progress(len(origins))
    if not cell_ids:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    ids = np.concatenate(cell_ids)
    order = np.argsort(ids)
    ids = ids[order]
    vertices = np.concatenate(cell_pos)[order]
    quad = np.searchsorted(ids, np.concatenate(quads))
    flip = ~np.concatenate(signs)  # outside at the edge's start: the normal is -axis
    quad[flip] = quad[flip][:, ::-1]
    if 2 * len(quad) > MAX_TRIANGLES:
        raise TooLarge(f"the mesh has more than the cap of {MAX_TRIANGLES:,} triangles; "
                       "use coarser cells or smaller bounds")
    # Split each quad along its shorter diagonal.
    p = vertices[quad]
    d02 = np.linalg.norm(p[:, 0] - p[:, 2], axis=1)
    d13 = np.linalg.norm(p[:, 1] - p[:, 3], axis=1)
    a = d02 <= d13
    tri = np.empty((2 * len(quad), 3), dtype=np.int64)
    tri[0::2] = np.where(a[:, None], quad[:, [0, 1, 2]], quad[:, [0, 1, 3]])
    tri[1::2] = np.where(a[:, None], quad[:, [0, 2, 3]], quad[:, [1, 2, 3]])
    return vertices, tri


def _solve_qef(cells: int, owner: np.ndarray, local: np.ndarray,
               normals: np.ndarray) -> np.ndarray:
    """Per cell, the point (in cell units, 0..1) closest in least squares to the
    planes through its crossings ``local`` with ``normals``; directions the planes
    leave free (a flat face, an edge) are taken from the crossings' mean."""
    count = np.bincount(owner, minlength=cells).astype(np.float64)
    mass = np.stack([np.bincount(owner, local[:, k], cells) for k in range(3)], axis=1)
    mass /= count[:, None]
    ata = np.zeros((cells, 3, 3))
    atb = np.zeros((cells, 3))
    rel = local - mass[owner]
    dots = np.einsum("ij,ij->i", normals, rel)
    for r in range(3):
        atb[:, r] = np.bincount(owner, normals[:, r] * dots, cells)
        for c in range(3):
            ata[:, r, c] = np.bincount(owner, normals[:, r] * normals[:, c], cells)
    w, v = np.linalg.eigh(ata)
    # Truncated pseudo-inverse: eigenvalues under a tenth of the largest are
    # directions along a feature, left at the mass point.
    keep = w > 0.1 * w[:, -1:]
    inv = np.where(keep, 1.0 / np.where(keep, w, 1.0), 0.0)
    x = np.einsum("nij,nj,nkj,nk->ni", v, inv, v, atb)
    return np.clip(mass + x, 0.0, 1.0)
