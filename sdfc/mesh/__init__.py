"""Meshes from scenes: ``mesh(scene, ...)`` (also ``Scene.mesh``) samples the field
through the compiled program on a sparse grid (``grid``), extracts the surface
by marching cubes or dual contouring (``extract``) and returns a ``Mesh``
(``formats``) that saves itself as STL, OBJ, PLY or glTF binary."""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np

from ..core import lazy
from ..core.errors import UsageError, one_line
from ..core.ir import Program
from ..core.nodes import Node
from ..frontend.settings import BACKENDS, RenderSettings
from . import intervals
from .extract import (
    MAX_TRIANGLES,
    TooLarge,
    UnsoundBound,
    dual_contouring,
    leaf_keys,
    marching_cubes,
)
from .formats import FORMATS, Mesh, file_format
from .grid import (
    MAX_CELLS,
    MAX_SIDE,
    Grid,
    LocalBound,
    Stats,
    Thin,
    active_leaves,
    leaf_values,
    make_grid,
    sample_leaves,
    support_bound,
)

# The backends' evaluators, imported for the backend a mesh uses.
gl = lazy.module("sdfc.gl.runner")
reference = lazy.module("sdfc.cpu.reference")


class Scene(Protocol):
    """What the mesher reads of a scene (``sdfc.Scene`` has all of it): the
    tree and its compiled program, the field and its bound, the box, the
    settings."""

    root: Node
    program: Program
    lipschitz: float
    bounds: tuple[np.ndarray, np.ndarray]
    settings: RenderSettings

    def distance(self, points: Any, backend: str = ...) -> np.ndarray: ...

    def evaluate(self, points: Any, backend: str = ...) -> np.ndarray: ...

    def gradient(self, points: Any, method: str = ...) -> np.ndarray: ...

METHODS = ("marching-cubes", "dual-contouring")
DEFAULT_CELLS = 256

__all__ = ["DEFAULT_CELLS", "FORMATS", "MAX_CELLS", "MAX_SIDE", "MAX_TRIANGLES", "METHODS",
           "Mesh", "TooLarge", "UnsoundBound", "file_format", "mesh", "plan"]


def plan(scene: Scene, resolution: float | None = None, cells: int | None = None,
         bounds: Sequence[float] | None = None) -> Grid:
    """The grid a mesh of ``scene`` would sample, checked against the caps (nothing
    is evaluated).  Without ``bounds`` the scene's own bounds, widened by two
    cells; an unbounded scene (a plane, an infinite repeat) needs ``bounds``."""
    if resolution is not None and cells is not None:
        raise UsageError("give the cell size (resolution) or the cells along the longest "
                         "side (cells), not both")
    if bounds is None:
        lo, hi = scene.bounds
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise UsageError("the scene is unbounded (a plane, an infinite repeat...): give "
                             "the box to mesh as bounds x0,y0,z0,x1,y1,z1")
        return make_grid((lo, hi), resolution, cells, pad=True)
    try:
        box = np.asarray(bounds, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise UsageError(f"bounds: expected six numbers x0,y0,z0,x1,y1,z1, got "
                         f"{one_line(repr(bounds))}") from None
    if box.shape != (6,):
        raise UsageError(f"bounds: expected six numbers x0,y0,z0,x1,y1,z1, got {len(box)}")
    return make_grid((box[:3], box[3:]), resolution, cells)


def mesh(scene: Scene, resolution: float | None = None, cells: int | None = None,
         bounds: Sequence[float] | None = None, method: str = "marching-cubes",
         colors: bool = False, backend: str = "gl", prune: bool = True,
         lipschitz: float | None = None,
         progress: Callable[[int, int], None] | None = None) -> Mesh:
    """A watertight mesh of ``scene``'s surface.

    ``resolution`` is the cell size, or ``cells`` the cells along the longest side
    of the bounds (default 256); ``bounds`` (x0, y0, z0, x1, y1, z1) the box the
    surface is clipped to and closed at (default: the scene's bounds); ``method``
    "marching-cubes" or "dual-contouring" (sharp edges and corners, vertices
    placed from the field's gradient); ``colors`` the scene's node colours at the
    vertices; ``backend`` "gl" (the compiled program) or "numpy" (the reference).
    ``prune=False`` evaluates the dense grid (the same mesh, slower);
    ``lipschitz`` replaces the bound of the field in the pruning test (default
    scene.lipschitz, and local bounds where the scene has them; for tests).
    ``progress(leaves done, leaves)`` is called as blocks are meshed."""
    if method not in METHODS:
        raise UsageError(f"unknown mesh method {method!r}; expected one of {', '.join(METHODS)}")
    if backend not in BACKENDS:
        raise UsageError(f"unknown backend {backend!r}; expected one of {', '.join(BACKENDS)}")
    start = time.perf_counter()
    grid = plan(scene, resolution, cells, bounds)
    # The bound of f; the clip box's (1) is taken apart (see grid.active_leaves).
    bound = scene.lipschitz if lipschitz is None else float(lipschitz)
    if not (math.isfinite(bound) and bound > 0):
        raise UsageError(f"the Lipschitz bound must be a positive number, got {bound!r}")

    program = scene.program

    def f(points: np.ndarray) -> np.ndarray:
        # The grid's points are finite by construction: straight to the program,
        # in the float32 it reads them as.
        pts = np.ascontiguousarray(points, dtype=np.float32)
        if backend == "gl":
            return gl.distance(program, pts)
        return reference.evaluate(program, pts)[:, 0]

    # The GL backend makes the leaves' sample points on the GPU.
    blocks = functools.partial(gl.block_distance, program) if backend == "gl" else None
    stats = Stats(dense=grid.dense_evaluations)
    local = _local_bound(scene, grid) if lipschitz is None else None
    # Ranges of f over blocks from its parts, where a steep part does not reach
    # every block (a given lipschitz replaces them, for tests).
    field_range = intervals.ranges(program.lowered, _evaluator(backend),
                                   scene.settings.accel) \
        if prune and lipschitz is None and local is None else None
    leaves = active_leaves(grid, f, bound, stats, prune, local, blocks, field_range)
    stats.leaves = len(leaves)
    if not len(leaves) and stats.pruned_inside and stats.pruned_outside:
        raise UnsoundBound("pruning dropped every block, some inside the surface and some "
                           "outside: the Lipschitz bound is too small")
    done = [0]

    def advance(n: int) -> None:
        done[0] += n
        if progress:
            progress(done[0], len(leaves))

    # Within the leaves, the samples of the sub-blocks the same test keeps,
    # by the bound on each leaf (from the ranges' slopes where they are).
    thin = Thin(bound, local if field_range is None else _slopes(grid, field_range)) \
        if prune else None
    if method == "marching-cubes":
        samples = sample_leaves(grid, f, leaves, stats, blocks, thin)
        vertices, faces = marching_cubes(grid, samples, prune, advance)
    else:
        keys = leaf_keys(grid, leaves) if prune else None
        vertices, faces = dual_contouring(grid, leaf_values(grid, f, leaves, stats,
                                                            blocks=blocks, thin=thin),
                                          _clipped_gradient(scene, grid, backend),
                                          keys, advance)
    rgb = _colors(scene, vertices, backend) if colors else None
    info = {"cells": tuple(int(x) for x in grid.n), "cell_size": grid.h,
            "dense_evaluations": stats.dense, "evaluations": stats.evaluated,
            "saved": stats.saved, "leaves": stats.leaves, "method": method,
            "backend": backend, "seconds": time.perf_counter() - start}
    return Mesh(vertices, faces, rgb, info)


def _slopes(grid: Grid, ranges: intervals.Ranges) -> LocalBound:
    """The ranges' bound of the slope on each block (its ball)."""
    def local(origins: np.ndarray, size: int) -> np.ndarray:
        return ranges.slope(grid.points(origins + size // 2),
                            size * grid.h * math.sqrt(3) / 2 * (1 + 1e-9))
    return local


def _evaluator(backend: str) -> intervals.Evaluate:
    """The field of a program at float64 points on ``backend``: float32 on the
    GPU, float64 in numpy."""
    if backend == "gl":
        return lambda program, points: gl.distance(program, points)
    return lambda program, points: reference.evaluate(program, points)[:, 0]


def _local_bound(scene: Scene, grid: Grid) -> LocalBound | None:
    """Block-by-block bounds for a scene that is a blend of blobs, else None.

    blend = (T - sum g_i) / sum L_i + w max(s, 0), with g_i the blob fields (g_i
    is L_i-Lipschitz and 0 outside its support) and s the distance to the
    nearest support (1-Lipschitz).  On a block, the g_i whose support misses it
    are 0 and do not vary, so for p, q in the block
    |blend(p) - blend(q)| <= (sum over the supports meeting it of L_i / sum L_i
    + w) |p - q|.  A block that meets no support has the constant
    T / sum L_i > 0 plus the far field: bound w, and no surface."""
    root = scene.root
    if root.op != "blend" or not all(c.spec.category == "field" for c in root.children):
        return None
    try:
        params = [c.param_dict() for c in root.children]
        slopes = np.array([c.spec.lipschitz(p, []) for c, p in
                           zip(root.children, params, strict=True)], np.float64)
        boxes = [c.spec.bounds(p, []) for c, p in zip(root.children, params, strict=True)]
        lo = np.array([b[0] for b in boxes], np.float64).reshape(-1, 3)
        hi = np.array([b[1] for b in boxes], np.float64).reshape(-1, 3)
        far = float(root.param("far_field"))
    except (TypeError, ValueError, KeyError):  # parameters that are not plain numbers
        return None
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and slopes.sum() > 0):
        return None
    # Rounded up: the scene sums the same slopes in float32.
    return support_bound(grid, lo, hi, slopes / slopes.sum() * (1 + 1e-6), far)


def _clipped_gradient(scene: Scene, grid: Grid, backend: str
                      ) -> Callable[[np.ndarray], np.ndarray]:
    """grad g for g = max(f, clip box): the box's where it is the larger."""
    def gradient(points: np.ndarray) -> np.ndarray:
        if len(points) == 0:
            return np.zeros((0, 3))
        grad = scene.gradient(points)
        box = grid.clip(points)
        on_box = box >= scene.distance(points, backend)
        if on_box.any():
            p = points[on_box]
            eps = grid.h * 1e-3
            grad[on_box] = np.stack([(grid.clip(p + eps * e) - grid.clip(p - eps * e))
                                     / (2 * eps) for e in np.eye(3)], axis=1)
        return grad
    return gradient


def _colors(scene: Scene, vertices: np.ndarray, backend: str) -> np.ndarray:
    if len(vertices) == 0:
        return np.zeros((0, 3), np.float32)
    rgb = scene.evaluate(vertices, backend)[:, 1:4].astype(np.float32)
    unpainted = rgb[:, 0] < 0
    rgb[unpainted] = np.asarray(scene.settings.default_color, np.float32)
    return np.clip(rgb, 0.0, 1.0)

