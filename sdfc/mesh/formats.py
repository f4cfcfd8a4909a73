"""``Mesh``: what ``Scene.mesh`` returns, its checks and its files.

Files are written through trimesh (binary STL, OBJ, binary PLY, glTF binary)
and atomically, as every output of sdfc (see ``sdfc.core.files``).
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Iterator
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from msgspec import Struct, field

from ..core import files, threads
from ..core.errors import UsageError, one_line


def _optional(module: str) -> Any:
    """``module``, a dependency of meshes alone (the ``mesh`` extra: trimesh
    for the files, scipy for the checks), imported when first needed: it
    costs ``import sdfc`` half a second."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise UsageError(f"meshes need {module.split('.')[0]}, which is not installed: "
                         "pip install 'sdfc[mesh]'") from None

FORMATS = {".stl": "stl", ".obj": "obj", ".ply": "ply", ".glb": "glb"}
# Triangles a part of a written STL (0.8 MB): a part's working arrays stay in
# the cache (measured on 2 cores: 16k a part 20% faster than 64k, 4k 60% slower).
STL_SPAN = 1 << 14
COLOR_FORMATS = (".ply", ".glb", ".obj")


def file_format(path: str | os.PathLike) -> str:
    """The trimesh file type for ``path``'s extension; UsageError otherwise."""
    ext = Path(path).suffix.lower()
    if ext not in FORMATS:
        raise UsageError(f"{one_line(path)}: unknown mesh extension {one_line(ext or '(none)')}; "
                         f"expected one of {', '.join(FORMATS)}")
    return FORMATS[ext]


class Mesh(Struct, dict=True):
    """A triangle mesh: ``vertices`` (V, 3) float64, ``faces`` (F, 3) int64
    (counter-clockwise seen from outside), ``colors`` (V, 3) float32 in [0, 1]
    or None; ``normals`` (V, 3), the unit area-weighted normals of the faces
    around each vertex; ``stats``, what making it took (grid, evaluations,
    fraction pruning saved, seconds)."""

    vertices: np.ndarray
    faces: np.ndarray
    colors: np.ndarray | None = None
    stats: dict[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:
        return f"Mesh({len(self.vertices)} vertices, {len(self.faces)} triangles)"

    @cached_property
    def normals(self) -> np.ndarray:
        p = self.vertices[self.faces]
        cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])  # length: twice the area
        nv = len(self.vertices)
        corner = self.faces.ravel()
        acc = np.stack([np.bincount(corner, np.repeat(cross[:, a], 3), nv)
                        for a in range(3)], axis=1)
        norm = np.linalg.norm(acc, axis=1, keepdims=True)
        return np.divide(acc, norm, out=np.zeros_like(acc), where=norm > 0)

    @property
    def volume(self) -> float:
        """Enclosed volume (positive when the faces point outward)."""
        p = self.vertices[self.faces]
        return float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6)

    @property
    def area(self) -> float:
        p = self.vertices[self.faces]
        return float(np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]),
                                    axis=1).sum() / 2)

    def check(self) -> dict[str, bool | int]:
        """Topology: ``closed`` (every edge in two faces), ``oriented`` (its two faces
        run it in opposite directions), ``manifold`` (closed, and the faces around
        each vertex form one fan), ``outward`` (positive volume), ``components``."""
        f = self.faces
        if len(f) == 0:
            return {"closed": True, "oriented": True, "manifold": True, "outward": False,
                    "components": 0}
        nv = len(self.vertices)
        src = f.ravel()
        dst = f[:, [1, 2, 0]].ravel()
        directed = src * nv + dst
        uniq, counts = np.unique(directed, return_counts=True)
        twin = dst * nv + src
        pos = np.searchsorted(uniq, twin).clip(0, len(uniq) - 1)
        has_twin = uniq[pos] == twin
        oriented = bool(counts.max() == 1 and has_twin.all())
        undirected = np.minimum(src, dst) * nv + np.maximum(src, dst)
        _, ucount = np.unique(undirected, return_counts=True)
        closed = bool(np.all(ucount == 2))
        manifold = closed and oriented and self._one_fan(directed, twin, pos)
        components = self._components()
        return {"closed": closed, "oriented": oriented, "manifold": manifold,
                "outward": self.volume > 0, "components": components}

    def _one_fan(self, directed: np.ndarray, twin: np.ndarray, pos: np.ndarray) -> bool:
        """Each vertex's corners are linked through the faces sharing its edges
        into a single cycle (no two cones meeting at a point)."""
        coo_matrix = _optional("scipy.sparse").coo_matrix
        connected_components = _optional("scipy.sparse.csgraph").connected_components
        # Corner k of face i is node 3i + k; half-edge 3i + k starts at that corner.
        order = np.argsort(directed)
        twin_half = order[np.searchsorted(directed[order], twin)]
        # The corner at the start of half-edge h and the corner at the end of its
        # twin are the same vertex in the two faces that share the edge.
        end_of_twin = (twin_half // 3) * 3 + (twin_half % 3 + 1) % 3
        n = len(directed)
        graph = coo_matrix((np.ones(n), (np.arange(n), end_of_twin)), shape=(n, n))
        _, labels = connected_components(graph, directed=False)
        vertex = self.faces.ravel()
        pairs = np.unique(vertex.astype(np.int64) * n + labels)
        return len(pairs) == len(np.unique(vertex))

    def _components(self) -> int:
        coo_matrix = _optional("scipy.sparse").coo_matrix
        connected_components = _optional("scipy.sparse.csgraph").connected_components
        f = self.faces
        nv = len(self.vertices)
        rows = np.concatenate([f[:, 0], f[:, 1]])
        cols = np.concatenate([f[:, 1], f[:, 2]])
        graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(nv, nv))
        _, labels = connected_components(graph, directed=False)
        return len(np.unique(labels[np.unique(f)]))

    def to_trimesh(self) -> Any:
        """The mesh as a ``trimesh.Trimesh`` (vertex colours as 8-bit RGBA)."""
        trimesh = _optional("trimesh")
        kwargs: dict[str, Any] = {}
        if self.colors is not None:
            rgb = np.round(np.clip(self.colors, 0, 1) * 255).astype(np.uint8)
            kwargs["vertex_colors"] = np.concatenate(
                [rgb, np.full((len(rgb), 1), 255, np.uint8)], axis=1)
        return trimesh.Trimesh(self.vertices, self.faces, vertex_normals=self.normals,
                               process=False, validate=False, **kwargs)

    def encode(self, fmt: str) -> bytes:
        """The file's bytes in ``fmt`` (stl, obj, ply or glb)."""
        if fmt not in FORMATS.values():
            raise UsageError(f"unknown mesh format {fmt!r}; expected one of "
                             f"{', '.join(FORMATS.values())}")
        if fmt == "stl":
            return self._stl().tobytes()
        tm = self.to_trimesh()
        if fmt == "obj":
            data = tm.export(file_type="obj", include_normals=True,
                             include_color=self.colors is not None)
        else:
            data = tm.export(file_type=fmt)
        return data.encode("utf-8") if isinstance(data, str) else bytes(data)

    def _stl(self) -> np.ndarray:
        """Binary STL as one uint8 array (``_stl_parts`` joined)."""
        return np.concatenate([part.reshape(-1) for part in self._stl_parts()])

    def _stl_parts(self) -> Iterator[np.ndarray]:
        """Binary STL in parts (uint8 arrays): an 80-byte header and the count,
        then per span of at most STL_SPAN triangles their records (see
        ``_stl_records``).
        Written from the arrays directly: trimesh's writer first builds normals
        per vertex, which STL has no room for, and takes longer than the mesh
        itself.  The spans are made on the worker threads (``core.threads``),
        a few ahead of the one taken."""
        count = len(self.faces)
        head = np.zeros(84, np.uint8)
        head[:80] = np.frombuffer(b"sdfc binary STL".ljust(80, b" "), np.uint8)
        head[80:84] = np.frombuffer(np.uint32(count).tobytes(), np.uint8)
        yield head
        corners = np.ascontiguousarray(self.vertices, np.float32)
        faces = np.ascontiguousarray(self.faces, np.int64)
        yield from threads.map_ahead(lambda span: _stl_records(corners, faces, *span),
                                     threads.spans(count, most=STL_SPAN))

    def save(self, path: str | os.PathLike) -> None:
        """Write the mesh to ``path``, in the format its extension names (.stl,
        .obj, .ply, .glb), atomically."""
        fmt = file_format(path)
        files.check_output(path)
        if fmt == "stl":  # written span by span as the spans are made
            files.write_parts(path, (part.reshape(-1) for part in self._stl_parts()))
        else:
            files.write_bytes(path, self.encode(fmt))


def _stl_records(corners: np.ndarray, faces: np.ndarray, a: int, b: int) -> np.ndarray:
    """STL records of triangles a..b-1, (b - a, 50) uint8: the unit normal, the
    three corners (float32) and a zero attribute word.  The normal is that of
    the triangle as the file stores it, from its float32 corners, computed in
    float32 (a float64 one differs by under 1e-4) but for the triangles whose
    squared normal leaves float32's normal range (edges under about 1e-9 or
    over 1e9: scenes near the magnitude limits), which take float64."""
    m = b - a
    records = np.empty((m, 25), np.uint16)  # 2-byte words: the record's alignment
    records[:, 24] = 0
    p = corners.take(faces[a:b].reshape(-1), axis=0).reshape(m, 9)
    records[:, 6:24] = p.view(np.uint16)
    q = np.ascontiguousarray(p.T)  # rows x0, y0, z0, x1, ... z2
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        n, square = _cross(q)
        odd = np.flatnonzero(~((square > 1e-36) & (square < 1e36)))
        _normalize(n, square)
        if len(odd):
            n[:, odd] = _normalize(*_cross(q[:, odd].astype(np.float64)))
    records[:, :6] = np.ascontiguousarray(n.T).view(np.uint16)
    return records.view(np.uint8)


def _cross(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For triangles as (9, m) rows x0, y0, z0, x1, ... z2: n = (p1 - p0) x
    (p2 - p0), (3, m), and its squared length, in q's type; computed per
    coordinate on whole rows (numpy's fast paths are long contiguous loops)."""
    u, w = q[3:6] - q[0:3], q[6:9] - q[0:3]
    n = np.empty_like(u)
    tmp = np.empty_like(u[0])
    for k in range(3):
        i, j = (k + 1) % 3, (k + 2) % 3
        np.multiply(u[i], w[j], out=n[k])
        n[k] -= np.multiply(u[j], w[i], out=tmp)
    square = np.multiply(n[0], n[0], out=u[0])
    square += np.multiply(n[1], n[1], out=tmp)
    square += np.multiply(n[2], n[2], out=tmp)
    return n, square


def _normalize(n: np.ndarray, square: np.ndarray) -> np.ndarray:
    """n / |n| in place (0 where n is 0), given the squared lengths (reused)."""
    norm = np.sqrt(square, out=square)
    norm[norm == 0] = 1
    n /= norm
    return n
