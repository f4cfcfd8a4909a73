"""Text as a 2D shape: a font's glyph contours (shaders/text.glsl).

The string is set in the font (sdfc/core/fonts.py: advances, GPOS or ``kern``
kerning, lines) and its field is the signed distance to the glyphs' contours,
quadratic Bezier segments and lines, computed exactly on the GPU (and, from the
same helper, in numpy): the closest point on each segment by the closed-form
cubic.  A cell grid over the ink's padded box lists, for each cell, the
segments that can be nearest to it (sdfc/core/outline_grid.py), so a point
costs about the same however long the string.  Inside is the nonzero rule, the
winding number counted from a reference point of the cell.

TrueType outlines are used as they are; CFF cubics become quadratics within
1/1000 of the em (fontTools' cu2qu).  The field is the exact distance within
the grid's box (the ink's box and at least 1/4 em around it) where no two
contours overlap; beyond the box it is sqrt(|p - q|^2 + d(q)^2) with q the
box's nearest point, a lower bound that meets the distance on the box (and
reads up to 1 - 1/sqrt(2) low of it); so the row declares a bound.  Where
contours overlap (crossing components, tight kerning), the distance to every
contour, some of them inside the fill, is a bound too.  Lipschitz 1 either way.
"""

from __future__ import annotations

import os

from .. import assets, lazy
from ..errors import SceneError, one_line
from ..file_shapes import ALIGNS, FONT_NOUN
from ..params import Param
from ..rows import Rows
from .core import Op
from .shapes2d import flat_box

# The font reader and the outline grids, loaded when a scene first sets a text.
fonts = lazy.module("sdfc.core.fonts")
outline_grid = lazy.module("sdfc.core.outline_grid")

MAX_CHARS = 1000

PARAMS = (
    Param("string", "text", "the text; a newline (\\n) starts a line", min_items=1,
          max_items=MAX_CHARS),
    Param("font", "file", "the font: a TrueType (.ttf) or OpenType (.otf) file", noun=FONT_NOUN,
          choices=(".ttf", ".otf")),
    Param("size", "float", "the em's height in scene units (the font's size)", 1.0,
          minimum=0.0, exclusive=True),
    Param("align", "enum", "where the origin is: center, the centre of the ink's box; left, "
          "the start of the first line's baseline (lines start there); right, the end of "
          "the first line's baseline (lines end there)", "center", choices=ALIGNS),
    Param("line_spacing", "float", "the distance between baselines in the font's line "
          "heights", 1.0, minimum=0.0, maximum=100.0, exclusive=True),
)


class _Problem(Exception):
    def __init__(self, name: str, expected: str) -> None:
        super().__init__(expected)
        self.name, self.expected = name, expected


def _font(path: str) -> fonts.Font:
    try:
        return fonts.read(path)
    except SceneError as exc:
        raise _Problem("font", exc.expected) from None


def _layout(p: dict) -> tuple[fonts.Font, fonts.Layout]:
    font = _font(p["font"])
    name = os.path.basename(p["font"])
    try:
        return font, fonts.layout(font, p["string"], p["align"], p["line_spacing"])
    except fonts.NoGlyph as exc:
        raise _Problem("string", f"characters {name} has glyphs for ({exc.args[0]} "
                       "has none)") from None
    except fonts.Blank as exc:
        raise _Problem("string", str(exc)) from None
    except fonts.FontError as exc:
        raise _Problem("font", f"a {FONT_NOUN} fontTools reads ({name}: {exc})") from None
    except Exception as exc:  # a table fontTools reads only when it is used
        raise _Problem("font", f"a {FONT_NOUN} fontTools reads ({name}: "
                       f"{type(exc).__name__}: {one_line(str(exc))[:160]})") from None


def _check(p: dict):
    try:
        _layout(p)
    except _Problem as exc:
        return exc.name, exc.expected
    return None


def layout_of(p: dict) -> fonts.Layout:
    """The layout of a text node's parameters (SceneError at the parameter at fault)."""
    try:
        return _layout(p)[1]
    except _Problem as exc:
        raise SceneError(exc.name, exc.expected, p[exc.name]) from None


def _key(font: fonts.Font, p: dict) -> tuple:
    return (font.digest, p["string"], p["align"], p["line_spacing"])


def grid_of(p: dict) -> outline_grid.Grid:
    """The cell grid of a text node's parameters, made once per font content,
    string, alignment and spacing."""
    font, lay = _layout(p)

    def make() -> outline_grid.Grid:
        try:
            return outline_grid.cached_build(lay.quads, lay.is_line)
        except ValueError as exc:
            raise SceneError("string", f"a text the grid can hold ({exc})", p["string"]) \
                from None

    return assets.memo(("text grid", *_key(font, p)), make)


def _args(p: dict, kids) -> tuple:
    grid = grid_of(p)
    rows = assets.memo(("text rows", *_key(_layout(p)[0], p)),
                       lambda: Rows(grid.rows))
    return (rows, grid.box, (float(grid.cells[0]), float(grid.cells[1])), grid.cell,
            float(grid.segs), p["size"])


def _bounds(p: dict, kids):
    x0, y0, x1, y1 = layout_of(p).ink
    s = p["size"]
    return flat_box((x0 * s, y0 * s), (x1 * s, y1 * s))


TEXT = Op(
    "text", "primitive", "the string set in a font, as the 2D shape of its glyphs (kerned, "
    "lines by \\n), the em `size` high in scene units",
    PARAMS, glsl="sdc_text", prepare=_args, bounds=_bounds, check=_check,
    exact=lambda p, kids: False, dim=2,
    exact_doc="bound: the exact distance to the glyphs' contours (of a CFF font, to their "
    "quadratics, within 1/1000 em) within the ink's box grown by 1/4 em, where no two contours "
    "overlap; beyond that box sqrt(|p - q|^2 + d(q)^2), q the box's nearest point, a lower "
    "bound equal to the distance on the box; where contours overlap, the distance to every "
    "contour, some inside the fill",
    lipschitz_doc="1")

ROWS: tuple[Op, ...] = (TEXT,)


def measure_text(string: str, font: str, size: float = 1.0,
                 line_spacing: float = 1.0) -> tuple[float, float]:
    """The (width, height) ``string`` takes in ``font`` (a file's path, relative
    to the working folder) at ``size`` (the em in scene units): its longest
    line's advance, kerned, and the font's ascent less its descent plus the
    spacing of the further lines."""
    params = {"string": PARAMS[0].check(string, "measure_text/string"),
              "font": PARAMS[1].check(font, "measure_text/font"),
              "size": PARAMS[2].check(size, "measure_text/size"),
              "align": "left",
              "line_spacing": PARAMS[4].check(line_spacing, "measure_text/line_spacing")}
    try:
        lay = layout_of(params)
    except SceneError as exc:
        raise exc.moved(f"measure_text/{exc.path.lstrip('/')}") from None
    x0, y0, x1, y1 = lay.advance_box
    return ((x1 - x0) * params["size"], (y1 - y0) * params["size"])


__all__ = ["MAX_CHARS", "PARAMS", "ROWS", "TEXT", "grid_of", "layout_of", "measure_text"]
