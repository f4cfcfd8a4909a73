"""fogleman/sdf's meshing calls (``generate``, ``save``, ``sample_slice``,
``show_slice``) over sdfc's mesher (``sdfc.mesh``).

The box is fogleman's: the ``bounds`` given, or estimated as fogleman/sdf
estimates them (a 16^3 grid of samples shrunk, up to 32 times, to the samples
within half a grid cell's diagonal of the surface, until that half diagonal
stops changing; the samples are the GPU's, taken by the block sampler of the
program that meshes the shape, the doubtful ones again in float64 by the numpy
reference, which alone takes them without a GL context).  The cell size is
``step``, or the edge of a cube of the box's volume over ``samples``.  sdfc's
mesher then samples the field on its sparse grid (pruned by the Lipschitz
bound), extracts a closed, outward-facing mesh (closed at the box where the
surface leaves it) and the vertices are mapped back into fogleman's frame.
``workers``, ``batch_size`` and ``sparse`` are accepted for fogleman's
signature; sdfc's mesher chooses its own blocks and
threads and always prunes."""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np

from ..core import lazy
from ..core.errors import GLContextError
from .core import SDF3, TO_SDFC, _program, node_of

# sdfc's GL runner, mesher and scenes, imported when first used.
gl = lazy.module("sdfc.gl.runner")
meshing = lazy.module("sdfc.mesh")
scenes = lazy.module("sdfc.scene")

WORKERS = os.cpu_count() or 1  # fogleman's default: multiprocessing.cpu_count()
SAMPLES = 2 ** 22
BATCH_SIZE = 32

_backend: list[str] = []  # "gl", or "numpy" once a GL context could not be had
N = 16  # samples along each axis of fogleman's estimate
N_BITS = 4  # N = 2^N_BITS: the estimate's grid is one block of sdfc's block sampler


def _grid(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Every (x, y, z) of the three axes' samples, z fastest: (nx ny nz, 3)."""
    gx, gy, gz = np.meshgrid(x, y, z, indexing="ij")
    return np.stack([gx.ravel(), gy.ravel(), gz.ravel()], axis=1)


def _gl_ready() -> bool:
    """Whether sdfc's GL backend runs here (an EGL context could be had)."""
    if not _backend:
        try:
            gl.context()
            _backend.append("gl")
        except GLContextError:
            _backend.append("numpy")
    return _backend[0] == "gl"


def _on_gpu(sdf: SDF3) -> Any:
    """The field on fogleman's N^3 grid of the axes given, computed on the GPU
    in float32 by the program that meshes it (its block sampler: the grid's
    points made there from the axes, no other shader compiled), with the
    samples whose magnitude lies near ``reach`` taken again in float64 by the
    numpy reference: fogleman's estimate keeps the samples with |f| <= reach,
    and on its first grids (a billion across) the samples nearest the shape
    fall within a part in 10^8 of that reach."""
    program = _program(node_of(sdf))
    origin = np.zeros((1, 3), np.int64)

    def field(axes: list[np.ndarray], reach: float) -> np.ndarray:
        x, y, z = axes
        # fogleman's (x, y, z) is sdfc's (x, z, -y): sdfc's block of samples
        # (x, z, -y), C order, is fogleman's grid with its last two axes swapped.
        coords = [np.asarray(a, np.float32) for a in (x, z, -y)]
        values = gl.block_distance(program, origin, coords, N_BITS).astype(np.float64)
        values = values.reshape((N, N, N)).transpose(0, 2, 1).reshape(-1)
        p = _grid(x, y, z)
        scale = np.abs(p).max(axis=1) + np.abs(values)
        doubt = np.abs(np.abs(values) - reach) <= 1e-5 * scale + 1e-6
        if doubt.any():
            values[doubt] = sdf(p[doubt]).ravel()
        return values
    return field


def estimate_bounds(sdf: SDF3) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """fogleman/sdf's estimate of the box that holds the surface (its frame).  The
    samples are the GPU's with the doubtful ones taken again in float64, or,
    without a GL context, sdfc's numpy reference's (float64)."""
    def exact(axes: list[np.ndarray], reach: float) -> np.ndarray:
        return sdf(_grid(*axes)).ravel()

    field = _on_gpu(sdf) if _gl_ready() else exact
    lo = np.full(3, -1e9)
    hi = np.full(3, 1e9)
    last = None
    for _ in range(32):
        axes = [np.linspace(lo[i], hi[i], N) for i in range(3)]
        cell = np.array([a[1] - a[0] for a in axes])
        reach = float(np.linalg.norm(cell)) / 2
        if reach == last:
            break
        last = reach
        values = field(axes, reach).reshape((N, N, N))
        near = np.argwhere(np.abs(values) <= reach)
        if len(near) == 0:
            raise ValueError("could not estimate the bounds of this shape (no sample lies "
                             "near its surface): give bounds=((x0, y0, z0), (x1, y1, z1))")
        lo, hi = (lo + near.min(axis=0) * cell - cell / 2,
                  lo + near.max(axis=0) * cell + cell / 2)
    return tuple(float(v) for v in lo), tuple(float(v) for v in hi)


_estimate_bounds = estimate_bounds  # fogleman's name


def _sdfc_box(bounds: Any) -> np.ndarray:
    """fogleman's box ((x0, y0, z0), (x1, y1, z1)) as sdfc's x0, y0, z0, x1, y1, z1."""
    lo, hi = (np.asarray(b, np.float64) for b in bounds)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])]) @ TO_SDFC.T
    return np.concatenate([corners.min(axis=0), corners.max(axis=0)])


def _mesh(sdf: SDF3, bounds: Any, step: float) -> Any:
    node = node_of(sdf)
    scene = scenes.Scene(node)
    # The program the estimate ran (the same compile of the same tree).
    scene.__dict__["program"] = _program(node)
    backend = "gl" if _gl_ready() else "numpy"
    return meshing.mesh(scene, resolution=step, bounds=_sdfc_box(bounds), backend=backend)


def generate(sdf: SDF3, step: Any = None, bounds: Any = None, samples: int | None = SAMPLES,
             workers: int = WORKERS, batch_size: int = BATCH_SIZE, verbose: bool = True,
             sparse: bool = True) -> list[np.ndarray]:
    """The surface's triangles, as fogleman/sdf returns them: a list of vertices
    ((3,) arrays of fogleman's frame), three per triangle, counter-clockwise seen
    from outside."""
    return list(_triangles(sdf, step, bounds, samples, verbose))


def _triangles(sdf: SDF3, step: Any, bounds: Any, samples: int | None,
               verbose: bool) -> np.ndarray:
    mesh = _surface(sdf, step, bounds, samples, verbose)
    return mesh.vertices[mesh.faces].reshape((-1, 3))


def _surface(sdf: SDF3, step: Any, bounds: Any, samples: int | None, verbose: bool) -> Any:
    """sdfc's Mesh of the surface, its vertices in fogleman's frame."""
    start = time.perf_counter()
    if bounds is None:
        bounds = estimate_bounds(sdf)
    (x0, y0, z0), (x1, y1, z1) = bounds
    if step is None:
        if samples is None:
            raise ValueError("give step or samples")
        step = ((x1 - x0) * (y1 - y0) * (z1 - z0) / samples) ** (1 / 3)
    steps = np.broadcast_to(np.asarray(step, np.float64), (3,))
    h = float(steps.min())  # sdfc's cells are cubes: the finest step given
    if verbose:
        print(f"min {x0:g}, {y0:g}, {z0:g}")
        print(f"max {x1:g}, {y1:g}, {z1:g}")
        print(f"step {steps[0]:g}, {steps[1]:g}, {steps[2]:g}")
    out = _mesh(sdf, bounds, h)
    mesh = meshing.Mesh(_to_fogleman(out.vertices), out.faces, None, out.stats)
    if verbose:
        cells = out.stats.get("cells", ())
        print(f"{'x'.join(str(c) for c in cells)} cells, {out.stats.get('evaluations', 0)} "
              f"samples ({out.stats.get('backend', '')})")
        print(f"{len(out.faces)} triangles in {time.perf_counter() - start:g} seconds")
    return mesh


def _to_fogleman(v: np.ndarray) -> np.ndarray:
    """Points of sdfc's frame in fogleman's, v @ TO_SDFC ((x, y, z) to (x, -z,
    y)), column by column (a BLAS product of a tall (n, 3) array by a 3x3 one
    spins OpenBLAS's threads)."""
    out = np.empty_like(v)
    out[:, 0] = v[:, 0]
    np.negative(v[:, 2], out=out[:, 1])
    out[:, 2] = v[:, 1]
    return out


def save(path: str, sdf: SDF3, *args: Any, **kwargs: Any) -> None:
    """Mesh ``sdf`` (the arguments of ``generate``) and write it to ``path``: binary
    STL for .stl, else OBJ, PLY or glTF binary by sdfc's writers, or any other
    format meshio writes, when meshio is installed."""
    names = ("step", "bounds", "samples", "workers", "batch_size", "verbose", "sparse")
    options = {**dict(zip(names, args, strict=False)), **kwargs}
    mesh = _surface(sdf, options.get("step"), options.get("bounds"),
                    options.get("samples", SAMPLES), options.get("verbose", True))
    suffix = str(path).lower().rsplit(".", 1)[-1] if "." in str(path) else ""
    if f".{suffix}" in meshing.FORMATS:
        mesh.save(path)
        return
    import meshio  # fogleman/sdf writes its other formats through meshio too
    meshio.Mesh(mesh.vertices, [("triangle", mesh.faces)]).write(path)


def sample_slice(sdf: SDF3, w: int = 1024, h: int = 1024, x: float | None = None,
                 y: float | None = None, z: float | None = None,
                 bounds: Any = None) -> tuple[np.ndarray, tuple, str]:
    """The field on the plane x = ..., y = ... or z = ... across the box: a (w, h)
    array, the extent of its axes and their names, as fogleman/sdf returns them."""
    if bounds is None:
        bounds = estimate_bounds(sdf)
    (x0, y0, z0), (x1, y1, z1) = bounds
    if x is not None:
        axes = (np.array([x]), np.linspace(y0, y1, w), np.linspace(z0, z1, h))
        extent, names = (z0, z1, y0, y1), "ZY"
    elif y is not None:
        axes = (np.linspace(x0, x1, w), np.array([y]), np.linspace(z0, z1, h))
        extent, names = (z0, z1, x0, x1), "ZX"
    elif z is not None:
        axes = (np.linspace(x0, x1, w), np.linspace(y0, y1, h), np.array([z]))
        extent, names = (y0, y1, x0, x1), "YX"
    else:
        raise ValueError("x, y, or z position must be specified")
    return sdf(_grid(*axes)).reshape((w, h)), extent, names


def show_slice(*args: Any, **kwargs: Any) -> None:
    """Plot ``sample_slice``'s field with matplotlib (``abs=True``: its magnitude)."""
    import matplotlib.pyplot as plt
    magnitude = kwargs.pop("abs", False)
    a, extent, names = sample_slice(*args, **kwargs)
    image = plt.imshow(np.abs(a) if magnitude else a, extent=extent, origin="lower")
    plt.xlabel(names[0])
    plt.ylabel(names[1])
    plt.colorbar(image)
    plt.show()


def _method(fn, path_first: bool = False):
    def method(self: SDF3, *args: Any, **kwargs: Any) -> Any:
        if path_first:  # f.save(path, ...) calls save(path, f, ...)
            return fn(args[0], self, *args[1:], **kwargs)
        return fn(self, *args, **kwargs)
    method.__name__ = fn.__name__
    method.__doc__ = fn.__doc__
    return method


# fogleman's f.generate(...), f.save(path, ...) and f.show_slice(...).
SDF3.generate = _method(generate)
SDF3.save = _method(save, path_first=True)
SDF3.show_slice = _method(show_slice)
