"""Surfaces from the leaf blocks of a grid: marching cubes and dual contouring.

Both work on batches of leaves (see ``grid.leaf_values``) and name what they
make by global grid indices, so the pieces of different batches fit together
without seams: a marching-cubes vertex is the grid edge it lies on, a
dual-contouring vertex the cell it lies in.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np

from ..core.errors import SdfcError
from . import tables
from .grid import LEAF, Grid
from .tables import CORNERS, EDGE_AXIS, EDGE_CORNERS

# A crossing is kept this far (in edges) from the edge's ends, so that two crossings
# never fall on one point (a sample where the field is exactly 0).
_END = 1e-4

MAX_TRIANGLES = 100_000_000  # documented cap on a mesh's size


class UnsoundBound(SdfcError):
    """The surface runs into a block that pruning proved empty: the scene's
    Lipschitz bound is too small (a bug in an operation's bound)."""


class TooLarge(SdfcError):
    """The mesh would have more than MAX_TRIANGLES triangles."""


def _corner_values(values: np.ndarray) -> np.ndarray:
    """(8, leaves, LEAF, LEAF, LEAF): each cell's value at corner c."""
    return np.stack([values[:, x:x + LEAF, y:y + LEAF, z:z + LEAF]
                     for x, y, z in CORNERS.tolist()])


def _cases(corners: np.ndarray) -> np.ndarray:
    weights = (1 << np.arange(8, dtype=np.int64)).reshape(8, 1, 1, 1, 1)
    return ((corners < 0) * weights).sum(axis=0)


def _leaf_cases(values: np.ndarray) -> np.ndarray:
    """(leaves, LEAF, LEAF, LEAF) uint8 case numbers, from shifted views of the
    inside mask (no copy of the corner values)."""
    inside = (values < 0).view(np.uint8)
    case = np.zeros((len(values), LEAF, LEAF, LEAF), np.uint8)
    for c, (x, y, z) in enumerate(CORNERS.tolist()):
        case |= inside[:, x:x + LEAF, y:y + LEAF, z:z + LEAF] << np.uint8(c)
    return case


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


def _edge_steps(grid: Grid) -> np.ndarray:
    """Per local edge, its global id minus 3 x the sample id of its cell."""
    start = CORNERS[EDGE_CORNERS[:, 0]]
    return _sample_ids(grid, start) * 3 + EDGE_AXIS


def marching_cubes(grid: Grid, batches: Iterable[tuple[np.ndarray, np.ndarray]],
                   active: np.ndarray | None = None,
                   progress: Callable[[int], None] | None = None
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (float64) and triangles (int64, counter-clockwise seen from
    outside) of the surface g = 0 over the leaves' cells.

    A vertex is the grid edge it lies on (id 3 x start sample + axis), made once
    by the cell whose corner 0 is the edge's start: that cell is crossed, so it
    lies in a surviving leaf (the face check makes sure of it)."""
    faces, ids, positions = [], [], []
    total = 0
    steps = _edge_steps(grid)
    for origins, values in batches:
        if active is not None:
            _check_faces(grid, origins, values, active)
        case = _leaf_cases(values).ravel()
        crossing = np.flatnonzero((case != 0) & (case != 255))
        case = case[crossing].astype(np.int64)
        b, local = np.divmod(crossing, LEAF ** 3)
        # Flat positions in the batch's values, where neighbours are fixed steps.
        sample = b * _SIDE ** 3 + _CELL_SAMPLE[local]
        flat_values = values.reshape(-1)
        count = tables.COUNT[case]
        total += int(count.sum())
        if total > MAX_TRIANGLES:
            raise TooLarge(f"the mesh has more than the cap of {MAX_TRIANGLES:,} triangles; "
                           "use coarser cells or smaller bounds")
        cell_ijk = origins[b] + _CELL[local]
        cell_id = _sample_ids(grid, cell_ijk) * 3
        cell = np.repeat(np.arange(len(case)), count)
        slot = np.arange(len(cell)) - np.repeat(np.cumsum(count) - count, count)
        faces.append(cell_id[cell][:, None] + steps[tables.TRIANGLES[case[cell], slot]])
        v0 = flat_values[sample].astype(np.float64)
        inside0 = (case & 1).astype(bool)
        for axis in range(3):
            # The edge from corner 0 along axis: crossed where corner 1 << axis
            # is on the other side.
            e = np.flatnonzero(inside0 != ((case >> (1 << axis)) & 1).astype(bool))
            w0 = v0[e]
            w1 = flat_values[sample[e] + _SIDE ** (2 - axis)].astype(np.float64)
            t = np.clip(w0 / (w0 - w1), _END, 1 - _END)
            pos = cell_ijk[e].astype(np.float64)
            pos[:, axis] += t
            ids.append(cell_id[e] + axis)
            positions.append(grid.lo + pos * grid.h)
        if progress:
            progress(len(origins))
    if not faces:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    all_ids = np.concatenate(ids)
    order = np.argsort(all_ids)
    unique = all_ids[order]
    vertices = np.concatenate(positions)[order]
    tri_ids = np.concatenate(faces)
    tri = np.searchsorted(unique, tri_ids)
    found = tri < len(unique)
    found[found] = unique[tri[found]] == tri_ids[found]
    if not found.all():
        raise UnsoundBound("the surface runs into a block that the scene's Lipschitz bound "
                           "proved empty: the bound is too small")
    return vertices, tri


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
