"""The parameters of the shapes read from files (text set in a font, a picture,
a mesh file): their choices and limits.

They are declared here, apart from the readers (sdfc/core/fonts.py,
pictures.py and meshes.py, which import them from here), because the
operation table's rows quote them: the table then loads without the readers,
and a reader loads when a scene first uses its shape (some 10 ms of every
command whose scene has none)."""

from __future__ import annotations

import math

# Text (sdfc/core/fonts.py)
ALIGNS = ("center", "left", "right")
FONT_NOUN = "font file"

# Pictures (sdfc/core/pictures.py)
MAX_RESOLUTION = 1024          # the most texels along a grid's longer side
DEFAULT_RESOLUTION = 256
PICTURE_LIPSCHITZ = math.sqrt(2.0)
PICTURE_NOUN = "picture file"
PICTURE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".gif", ".tif", ".tiff", ".webp", ".ppm",
                    ".pgm", ".pbm", ".pnm")

# Mesh files (sdfc/core/meshes.py)
MESH_RESOLUTIONS = (8, 256)
MESH_FORMATS = {".stl": "stl", ".obj": "obj", ".ply": "ply", ".glb": "glb", ".gltf": "gltf"}
MESH_MODES = ("signed", "unsigned")
MESH_UPS = ("y", "z")
