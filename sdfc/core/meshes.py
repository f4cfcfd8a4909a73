"""Triangle meshes read from files, and their distance sampled on a grid (the
``mesh_file`` row, sdfc/core/ops/meshfile.py; its field: shaders/meshfile.glsl).

A mesh file (STL, OBJ, PLY, glTF: read by trimesh; a glTF scene's meshes with
their transforms, concatenated) keeps its own coordinates and units; with
``up="z"`` a Z-up file (most CAD and STL files) is turned so that its +Z is
sdfc's +Y.  Its distance is sampled at the points ``origin + step (i, j, k)`` of
a grid over the mesh's box padded by ``PAD`` cells, ``resolution`` cells along
the box's longest side: the exact distance to the triangles (libigl's AABB tree)
with, for a closed mesh, the sign of its generalized winding number (libigl's
fast winding number: inside where |w| > 1/2, so a mesh turned inside out, whose
w is -1 inside, is read the right way round); for any surface, with ``mode
"unsigned"``, the distance alone (the row takes a thickness off it: a shell).

A grid is cached by the file's content hash and the parameters that shape it:
in the process (``assets.memo``) and on disk (``disk_cache``, kind "meshes":
written atomically; a file that does not check out is made again),
so a live view, an animation's frames and a batch's processes make it once.
"""

from __future__ import annotations

import importlib
import io
import json
import math
import struct
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from msgspec import Struct

from . import assets, disk_cache
from .errors import SceneError, SdfcError, one_line
from .file_shapes import MESH_FORMATS
from .params import MAX_MAGNITUDE
from .rows import Rows

MAX_FILE_BYTES = 256 << 20   # a mesh file's size, checked before it is read
MAX_TRIANGLES = 2_000_000
# Samples of a grid: 2^22 of them are 16 MB of float32 texels and 32 MB of
# float64 numbers in the numpy reference (a cube at resolution 156).
MAX_SAMPLES = 1 << 22
PAD = 2  # cells between the mesh's box and the grid's faces: d > 0 there
SHELL_CELLS = math.sqrt(3.0) / 2  # an unsigned shell's least thickness, in cells
# What the cache files' contents depend on besides the parameters: bump it when
# the sampling changes.
CACHE_VERSION = 1


def _optional(module: str) -> Any:
    """``module``, a dependency of mesh files alone (the ``mesh`` extra)."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise SceneError("path", f"{module.split('.')[0]} to read mesh files, which is not "
                         "installed: pip install 'sdfc[mesh]'", show_got=False) from None


class Grid(Struct, frozen=True):
    """Samples of a mesh's distance: ``values[k, j, i]`` at ``origin + step (i,
    j, k)``, float64; ``triangles``, the mesh's; ``box``, the mesh's own box
    (lo, hi) in sdfc's coordinates."""

    origin: np.ndarray
    step: float
    values: np.ndarray
    triangles: int
    box: tuple[np.ndarray, np.ndarray]

    @property
    def shape(self) -> tuple[int, int, int]:
        """Samples along x, y and z."""
        nz, ny, nx = self.values.shape
        return (nx, ny, nz)

    @property
    def cells(self) -> tuple[float, float, float]:
        """Cells along x, y and z (one less than the samples)."""
        return tuple(float(n - 1) for n in self.shape)  # type: ignore[return-value]

    @property
    def hi(self) -> np.ndarray:
        """The grid's far corner (``origin`` is the near one)."""
        return self.origin + self.step * (np.array(self.shape, dtype=np.float64) - 1)

    @property
    def row(self) -> int:
        """vec4s of one line of x."""
        return -(-self.shape[0] // 4)

    def points(self) -> np.ndarray:
        """The sample points, (nz, ny, nx, 3), as ``values`` orders them."""
        nx, ny, nz = self.shape
        k, j, i = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
        return self.origin + self.step * np.stack([i, j, k], axis=-1).astype(np.float64)

    def vec4s(self) -> Rows:
        """The samples four to a vec4 along x, each line of x padded with its
        last sample (shaders/meshfile.glsl): the row's array argument (made on
        each call, once a program: the grids the cache keeps stay arrays)."""
        nz, ny, nx = self.values.shape
        wide = self.row * 4
        padded = np.empty((nz, ny, wide))
        padded[:, :, :nx] = self.values
        padded[:, :, nx:] = self.values[:, :, -1:]
        return Rows(padded)


# ---------------------------------------------------------------- reading a mesh


def read_mesh(data: bytes, name: str, suffix: str, noun: str = "mesh file"
              ) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) float64 and triangles (F, 3) int64 of a mesh file's
    bytes (``suffix`` picks the format), duplicate vertices merged; a
    SceneError at ``path`` naming the file when it cannot be read."""
    fmt = MESH_FORMATS.get(suffix.lower())
    if fmt is None:
        raise SceneError("path", f"a {noun} ending in one of {', '.join(MESH_FORMATS)}", name)
    if fmt == "stl":
        _check_stl(data, name)
    elif fmt == "gltf":
        _check_gltf(data, name)
    trimesh = _optional("trimesh")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            mesh = trimesh.load_mesh(io.BytesIO(data), file_type=fmt, process=True)
    except SdfcError:
        raise
    except Exception as exc:  # the parser's own words on a malformed file, in one line
        raise SceneError("path", f"a readable {noun}: {one_line(name)} is not a valid "
                         f"{fmt.upper()} file ({_summary(exc)})", show_got=False) from None
    vertices = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=np.float64)
    faces = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))), dtype=np.int64)
    if faces.ndim != 2 or faces.shape[1:] != (3,) or len(faces) == 0:
        raise SceneError("path", f"a {noun} with triangles: {one_line(name)} has none "
                         "(empty, truncated or not a mesh)", show_got=False)
    # A triangle that names a vertex twice has no area and no solid angle.
    faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2])
                  & (faces[:, 2] != faces[:, 0])]
    if len(faces) == 0:
        raise SceneError("path", f"a {noun} with triangles: {one_line(name)} has no triangles "
                         "of three distinct vertices", show_got=False)
    if len(faces) > MAX_TRIANGLES:
        raise SceneError("path", f"a mesh of at most {MAX_TRIANGLES:,} triangles: "
                         f"{one_line(name)} has {len(faces):,}", show_got=False)
    if not np.all(np.isfinite(vertices)) or np.abs(vertices).max() > MAX_MAGNITUDE:
        raise SceneError("path", f"a {noun} whose coordinates are finite numbers of magnitude"
                         f" at most {MAX_MAGNITUDE:g}: {one_line(name)} has others",
                         show_got=False)
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise SceneError("path", f"a {noun} whose triangles index its vertices: "
                         f"{one_line(name)} has an index out of range", show_got=False)
    return vertices, faces


def _summary(exc: BaseException) -> str:
    text = one_line(str(exc)) or "no message"
    if len(text) > 160:
        text = text[:157] + "..."
    return f"{type(exc).__name__}: {text}"


def _check_stl(data: bytes, name: str) -> None:
    """A binary STL holds exactly its header's count of triangles; anything else
    must be ASCII text starting with 'solid' (trimesh would guess at the
    encoding of a truncated binary file)."""
    if len(data) >= 84:
        count = struct.unpack_from("<I", data, 80)[0]
        if len(data) == 84 + 50 * count:
            return
    head = data[:512].lstrip()
    if head[:5].lower() == b"solid" and data.isascii():
        return
    if len(data) >= 84:
        count = struct.unpack_from("<I", data, 80)[0]
        raise SceneError("path", f"a readable mesh file: {one_line(name)} is not a valid STL "
                         f"file (a binary STL of {count:,} triangles, as its header says, has "
                         f"{84 + 50 * count:,} bytes, this one {len(data):,}; nor is it ASCII "
                         "text starting with 'solid')", show_got=False)
    raise SceneError("path", f"a readable mesh file: {one_line(name)} is not a valid STL file "
                     f"({len(data)} bytes: shorter than a binary STL's 84-byte header, and "
                     "not ASCII text starting with 'solid')", show_got=False)


def _check_gltf(data: bytes, name: str) -> None:
    """A .gltf must hold its buffers (data: URIs): the files it would name are
    neither capped nor kept within the scene's folder (a .glb holds them)."""
    try:
        doc = json.loads(data)
        uris = [b.get("uri", "") for b in doc.get("buffers", [])]
    except (ValueError, AttributeError, TypeError) as exc:
        raise SceneError("path", f"a readable mesh file: {one_line(name)} is not a valid glTF "
                         f"file ({_summary(exc)})", show_got=False) from None
    outside = [u for u in uris if not (isinstance(u, str) and u.startswith("data:"))]
    if outside:
        raise SceneError("path", f"a glTF file whose buffers are embedded (data: URIs), or a "
                         f".glb: {one_line(name)} names the file {one_line(str(outside[0]))!r}",
                         show_got=False)


def edge_balance(faces: np.ndarray) -> tuple[int, int]:
    """(open, misturned): of the mesh's edges whose two directions are not used
    equally often (its winding number is then no integer off the surface), those
    used an odd number of times (a boundary: the mesh is not closed) and the
    others (faces that disagree on which side is out)."""
    directed = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    lo, hi = directed.min(1), directed.max(1)
    forward = (directed[:, 0] == lo).astype(np.int64) * 2 - 1
    keys = lo * (int(faces.max()) + 1) + hi
    order = np.argsort(keys, kind="stable")
    keys, forward = keys[order], forward[order]
    starts = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
    uses = np.diff(np.r_[starts, len(keys)])
    net = np.add.reduceat(forward, starts)
    odd = uses % 2 == 1
    return int(np.count_nonzero(odd)), int(np.count_nonzero((net != 0) & ~odd))


def turned_up(vertices: np.ndarray, up: str) -> np.ndarray:
    """The vertices in sdfc's coordinates: as they are for ``up="y"``; for
    ``"z"`` the file's (x, y, z) becomes (x, z, -y), its +Z sdfc's +Y."""
    if up == "y":
        return vertices
    return np.stack([vertices[:, 0], vertices[:, 2], -vertices[:, 1]], axis=1)


def closed_faces(vertices: np.ndarray, faces: np.ndarray, name: str) -> np.ndarray:
    """``faces``, refused with a located error where the mesh is not closed, and
    turned to agree on their outside where they do not."""
    open_edges, misturned = edge_balance(faces)
    if open_edges:
        edges = f"{open_edges:,} open edge" + ("s" if open_edges > 1 else "")
        raise SceneError("path", f"a closed mesh: {one_line(name)} is not closed ({edges}); "
                         "give mode 'unsigned' and a thickness for a shell around an open "
                         "surface", show_got=False)
    if misturned:
        trimesh = _optional("trimesh")
        mesh = trimesh.Trimesh(vertices, faces, process=False)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            trimesh.repair.fix_winding(mesh)
        faces = np.asarray(mesh.faces, dtype=np.int64)
        left = edge_balance(faces)[1]
        if left:
            raise SceneError("path", f"a closed mesh whose faces agree on its outside: "
                             f"{one_line(name)} has {left:,} edges between faces turned "
                             "opposite ways that could not be turned to agree; give mode "
                             "'unsigned' and a thickness for a shell", show_got=False)
    return faces


# ---------------------------------------------------------------- the grid


class Shape(Struct, frozen=True):
    """What shapes a grid, besides the file: its key in the caches."""

    resolution: int
    mode: str
    thickness: float
    up: str

    def key(self, digest: str) -> str:
        return disk_cache.key(CACHE_VERSION, digest, self.resolution, self.mode,
                              repr(float(self.thickness)), self.up)


def layout(lo: np.ndarray, hi: np.ndarray, resolution: int, name: str
           ) -> tuple[np.ndarray, float, tuple[int, int, int]]:
    """(origin, step, samples along x, y, z) of the grid over the box [lo, hi]:
    ``resolution`` cells along its longest side, ``PAD`` more on every side,
    centred on the box."""
    extent = hi - lo
    longest = float(extent.max())
    if not longest > 0 or not math.isfinite(longest):
        raise SceneError("path", f"a mesh that spans some space: {one_line(name)}'s vertices "
                         "all lie at one point", show_got=False)
    step = longest / resolution
    cells = np.maximum(np.ceil(extent / step - 1e-9), 1).astype(np.int64)
    counts = cells + 1 + 2 * PAD
    samples = int(np.prod(counts))
    if samples > MAX_SAMPLES:
        fit = math.floor(resolution * (MAX_SAMPLES / samples) ** (1 / 3))
        raise SceneError("resolution", f"a grid of at most {MAX_SAMPLES:,} samples "
                         f"({int(counts[0])} x {int(counts[1])} x {int(counts[2])} = "
                         f"{samples:,} at this resolution; about {max(fit, 1)} fits this mesh)",
                         resolution)
    origin = (lo + hi) / 2 - step * (counts - 1) / 2
    return origin, step, (int(counts[0]), int(counts[1]), int(counts[2]))


def compute(vertices: np.ndarray, faces: np.ndarray, shape: Shape, name: str) -> Grid:
    """The grid of the mesh (in sdfc's coordinates already): see the module notes."""
    igl = _optional("igl")
    if shape.mode == "signed":
        faces = closed_faces(vertices, faces, name)
    lo, hi = vertices.min(0), vertices.max(0)
    grow = shape.thickness if shape.mode == "unsigned" else 0.0
    origin, step, (nx, ny, nz) = layout(lo - grow, hi + grow, shape.resolution, name)
    if shape.mode == "unsigned" and not shape.thickness > SHELL_CELLS * step:
        # Between samples the interpolated distance of a point of the surface is at
        # most its distance to its cell's farthest corner, sqrt(3)/2 of a cell:
        # a thinner shell may vanish there.  With t > that the shell covers the
        # surface; step = (L + 2 t) / resolution gives the least t.
        least = SHELL_CELLS * float((hi - lo).max()) / (shape.resolution - 2 * SHELL_CELLS)
        raise SceneError("thickness", f"a thickness of more than sqrt(3)/2 of a grid cell "
                         f"(more than {least:.4g} at resolution {shape.resolution}, or a higher "
                         "resolution), so that the shell covers the surface between samples",
                         shape.thickness)
    grid = Grid(origin, step, np.zeros((nz, ny, nx)), len(faces), (lo, hi))
    pts = np.ascontiguousarray(grid.points().reshape(-1, 3))
    v = np.ascontiguousarray(vertices)
    f = np.ascontiguousarray(faces)
    dist = igl.signed_distance(pts, v, f, sign_type=igl.SIGNED_DISTANCE_TYPE_UNSIGNED)[0]
    dist = np.abs(np.asarray(dist, dtype=np.float64))
    if shape.mode == "signed":
        # The distance is computed alone: igl's fast-winding-number signed distance
        # gives approximate magnitudes (0.2% off on an icosphere).
        winding = np.asarray(igl.fast_winding_number(v, f, pts), dtype=np.float64)
        dist = np.where(np.abs(winding) > 0.5, -dist, dist)
    values = dist.reshape(nz, ny, nx)
    values.flags.writeable = False
    return Grid(origin, step, values, len(faces), (lo, hi))


# ---------------------------------------------------------------- caches


CACHE_KIND = "meshes"  # the cache's folder (disk_cache)


def _fields(grid: Grid) -> tuple[dict, dict]:
    """A grid as the plain fields and arrays of a cache file."""
    return ({"origin": [float(x) for x in grid.origin], "step": grid.step,
             "triangles": grid.triangles, "box": [[float(x) for x in b] for b in grid.box]},
            {"values": np.asarray(grid.values, dtype="<f8")})


def _read_cache(key: str) -> Grid | None:
    """The grid of ``key`` on disk, or None where it is not there whole, intact
    and sane."""
    found = disk_cache.read(CACHE_KIND, key, 8 * MAX_SAMPLES + 65536)
    if found is None:
        return None
    fields, arrays = found
    try:
        values = arrays["values"]
        origin = np.array(fields["origin"], dtype=np.float64).reshape(3)
        step = float(fields["step"])
        box = tuple(np.array(b, dtype=np.float64).reshape(3) for b in fields["box"])
        triangles = int(fields["triangles"])
    except (ValueError, KeyError, TypeError):
        return None
    if not (values.ndim == 3 and min(values.shape) >= 2 and values.size <= MAX_SAMPLES
            and values.dtype == np.float64 and np.all(np.isfinite(values))
            and math.isfinite(step) and step > 0 and np.all(np.isfinite(origin))):
        return None
    return Grid(origin, step, values, triangles, box)  # type: ignore[arg-type]


def cached_grid(data: bytes, name: str, suffix: str, shape: Shape) -> Grid:
    """The grid of the mesh file whose bytes are ``data``: from the disk cache,
    or computed and written there."""
    key = shape.key(assets.digest(data))
    found = _read_cache(key)
    if found is not None:
        return found
    vertices, faces = read_mesh(data, name, suffix)
    grid = compute(turned_up(vertices, shape.up), faces, shape, name)
    disk_cache.write(CACHE_KIND, key, *_fields(grid))
    return grid


def load(path: str, shape: Shape) -> Grid:
    """The grid of the mesh file at ``path`` (resolved already:
    ``assets.resolve``), from the caches where it was made before."""
    name = Path(path).name
    digest, data = assets.file_digest(
        path, lambda: assets.read_bytes(path, "path", MAX_FILE_BYTES, "mesh file"))

    def make() -> Grid:
        nonlocal data
        if data is None:
            data = assets.read_bytes(path, "path", MAX_FILE_BYTES, "mesh file")
        return cached_grid(data, name, Path(path).suffix, shape)

    return assets.memo(("mesh_file", digest, shape), make)
