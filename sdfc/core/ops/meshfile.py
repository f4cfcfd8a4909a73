"""Closed triangle meshes (STL, OBJ, PLY, glTF) as solids: a sampled signed
distance (shaders/meshfile.glsl)."""

from __future__ import annotations

from .core import Op

ROWS: tuple[Op, ...] = ()
