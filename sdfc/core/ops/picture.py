"""Pictures as 2D shapes: a thresholded bitmap's signed distance (shaders/picture.glsl).

The picture is read, thresholded and turned into a grid of signed distances by
sdfc.core.pictures (an exact Euclidean distance transform between texel
centres); the helper interpolates the grid bilinearly and, outside the grid's
box, takes the distance to the box combined with the field on its edge.

The bound: along each axis neighbouring texels differ by at most their spacing,
so the bilinear field's derivative along x and along y is at most 1 and its
gradient at most sqrt(2) (reached near a lone inside texel, whose four cells
slope by a whole texel per texel along both axes).  Outside the box, with q the
point clamped to it and h its distance from the box, the field sqrt(h^2 + d(q)^2)
has gradient norm at most max(1, |d'|), d' the derivative along the box's edge,
where the bilinear field is linear between texels (at most 1).
"""

from __future__ import annotations

from .. import lazy
from ..file_shapes import (
    DEFAULT_RESOLUTION,
    MAX_RESOLUTION,
    PICTURE_LIPSCHITZ,
    PICTURE_NOUN,
    PICTURE_SUFFIXES,
)
from ..params import Param
from .core import Op
from .shapes2d import flat_box

# The picture reader, loaded when a scene first uses a picture.
pictures = lazy.module("sdfc.core.pictures")


def _grid(p: dict) -> pictures.Grid:
    return pictures.grid(p["path"], "path", p["width"], p["height"], p["threshold"], p["inside"],
                p["resolution"])


def _check(p: dict) -> None:
    _grid(p)  # a SceneError of the file's content, at "path" (Op.validate roots it)


def _args(p: dict, kids) -> tuple:
    g = _grid(p)
    return (g.rows, g.shape, g.lo, g.step)


def _bounds(p: dict, kids):
    g = _grid(p)
    return flat_box(g.lo, g.hi)


IMAGE = Op(
    "image", "primitive", "a picture as a 2D shape centred on the origin: its dark (or light) "
    "pixels inside, `width` wide (or `height` high; 1 high when neither is given)",
    (Param("path", "file", "the picture (PNG, JPEG, BMP, GIF, TIFF, WebP or PNM; a scene "
           "file's is relative to its folder)", noun=PICTURE_NOUN, choices=PICTURE_SUFFIXES),
     Param("width", "float", "width in scene units (0: by the height and the picture's "
           "aspect)", 0.0, minimum=0.0),
     Param("height", "float", "height in scene units (0: by the width and the picture's "
           "aspect; both given stretch the picture)", 0.0, minimum=0.0),
     Param("threshold", "float", "grey level in [0, 1] between inside and outside, once the "
           "picture's alpha is laid over the background", 0.5, minimum=0.0, maximum=1.0),
     Param("inside", "enum", "which pixels are inside: those darker or those lighter than "
           "the threshold", "dark", choices=("dark", "light")),
     Param("resolution", "int", "the most texels along the picture's longer side (a larger "
           "picture is resampled)", DEFAULT_RESOLUTION, minimum=4, maximum=MAX_RESOLUTION)),
    glsl="sdc_picture", prepare=_args, bounds=_bounds, check=_check, dim=2,
    lipschitz=lambda p, kids: PICTURE_LIPSCHITZ, exact=lambda p, kids: False,
    exact_doc="bound: the bilinear interpolation of the exact Euclidean distance transform "
    "of the thresholded pixels (within about a texel of the distance to their outline, which "
    "runs midway between inside and outside texel centres); outside the grid's box, the "
    "distance to the box combined with the field on its edge (a lower bound)",
    lipschitz_doc="sqrt(2): a bilinear field of texels whose neighbours differ by at most "
    "their spacing")

ROWS: tuple[Op, ...] = (IMAGE,)
