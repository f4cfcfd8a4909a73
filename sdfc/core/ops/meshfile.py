"""Closed triangle meshes (STL, OBJ, PLY, glTF) as solids: a sampled signed
distance (shaders/meshfile.glsl; the file, the grid and its caches:
sdfc/core/meshes.py).

The field is the trilinear interpolation of the mesh's exact distance at the
points of a grid, and outside the grid's box sqrt(|p - q|^2 + d(q)^2) with q the
nearest point of the box.  Its Lipschitz bound, from the samples of a
1-Lipschitz function (the distance, signed or not, less a constant):

- inside the box, d/dx of the interpolation is a mix (weights >= 0 summing to 1)
  of differences (d(x + h) - d(x)) / h of neighbouring samples, each at most 1
  in magnitude, and so for y and z: |grad| <= sqrt(3).  The bound is reached
  where the samples around a cell's corner all climb by h along each axis (a
  spike of the mesh there).
- outside it, the coordinates outside the box's range move p - q only, those
  inside move q only: with r = p - q and g = sqrt(|r|^2 + d(q)^2),
  |grad g|^2 = (|r|^2 + d^2 sum_in (dd/dq_i)^2) / g^2 <= max(1, axes inside)
  <= 2, as at least one coordinate is outside.

So sqrt(3) in all; the two agree on the box's faces, where d > 0 (the grid is
padded by two cells), and the field is continuous.
"""

from __future__ import annotations

import math

import numpy as np

from .. import file_shapes, lazy
from ..params import Param
from .core import Box, Op

# The mesh-file reader, loaded when a scene first uses a mesh file.
meshes = lazy.module("sdfc.core.meshes")

SQRT3 = math.sqrt(3.0)

PARAMS = (
    Param("path", "file", "the mesh file: STL (binary or ASCII), OBJ, PLY, glTF (.glb, or "
          ".gltf with its buffers embedded); its own coordinates and units", noun="mesh file",
          choices=tuple(file_shapes.MESH_FORMATS)),
    Param("resolution", "int", "grid cells along the longest side of the mesh's box (the "
          "samples of the distance: each cell is that side / resolution)", 64,
          minimum=file_shapes.MESH_RESOLUTIONS[0], maximum=file_shapes.MESH_RESOLUTIONS[1]),
    Param("mode", "enum", "'signed': the solid a closed mesh bounds; 'unsigned': any surface, "
          "closed or not, as a shell of `thickness` around it", "signed",
          choices=file_shapes.MESH_MODES),
    Param("thickness", "float", "with mode 'unsigned': the distance of the shell's surface "
          "from the mesh (the shell is twice as thick); 0 with 'signed'", 0.0, minimum=0.0),
    Param("up", "enum", "the file's up axis: 'y' keeps its coordinates, 'z' (CAD and most STL "
          "files) turns its +Z to sdfc's +Y (its (x, y, z) is sdfc's (x, z, -y))", "y",
          choices=file_shapes.MESH_UPS),
)


def _shape(p: dict) -> meshes.Shape:
    return meshes.Shape(p["resolution"], p["mode"], float(p["thickness"]), p["up"])


def grid(p: dict) -> meshes.Grid:
    """The sampled distance of a mesh_file node's parameters (cached)."""
    return meshes.load(p["path"], _shape(p))


def _check(p: dict):
    if p["mode"] == "unsigned" and not p["thickness"] > 0:
        return "thickness", "a thickness > 0 with mode 'unsigned' (the shell's half width)"
    if p["mode"] == "signed" and p["thickness"] != 0:
        return "thickness", ("0 with mode 'signed' (offset the node to grow the solid; a "
                             "thickness makes a shell with mode 'unsigned')")
    grid(p)  # a file that cannot be read, a mesh not closed: a located error now
    return None


def _prepare(p: dict, kids) -> tuple:
    g = grid(p)
    return (g.vec4s(), tuple(float(x) for x in g.origin), g.cells, 1.0 / g.step, float(g.row),
            float(p["thickness"]))


def _bounds(p: dict, kids) -> Box:
    g = grid(p)
    return (np.array(g.origin, dtype=np.float64), g.hi)


ROWS: tuple[Op, ...] = (
    Op("mesh_file", "primitive", "a triangle mesh read from a file (STL, OBJ, PLY, glTF): a "
       "closed mesh's solid, or with mode 'unsigned' a shell around any surface; its distance "
       "sampled on a grid of `resolution` cells along the longest side and interpolated",
       PARAMS, glsl="sdc_mesh_file", prepare=_prepare, bounds=_bounds, check=_check,
       lipschitz=lambda p, kids: SQRT3, exact=lambda p, kids: False,
       exact_doc="sampled: the trilinear interpolation of the mesh's exact distance at the "
       "grid's samples, exact there and between them within the distance to the cell's "
       "corners (measured: a few hundredths of a cell near smooth parts of the surface, up to "
       "a third at edges and creases; a feature thinner than a cell may be lost), and "
       "outside the grid sqrt(|p - q|^2 + d(q)^2), q the nearest point of its box",
       lipschitz_doc="sqrt(3): trilinear interpolation of samples of a 1-Lipschitz distance "
       "(each axis's slope at most 1; sqrt(2) outside the grid)"),
)
