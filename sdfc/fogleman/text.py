"""fogleman/sdf's text and pictures as profiles: ``text``, ``image``,
``measure_text`` and ``measure_image``.

fogleman/sdf draws the text (or takes the picture), thresholds it and samples a
distance transform of the pixels.  Here the text is sdfc's own ``text`` row:
the exact distance to the font's curves (read with fontTools, kerned by the
font's GPOS or ``kern`` pairs as the imaging library fogleman uses kerns), its
box measured as that library measures it; a picture is sdfc's own ``image`` row (the
exact distance transform of its pixels thresholded at the middle grey, at most
``pixels`` texels as fogleman scales it, interpolated between texels), a
picture in memory first written once to a PNG named by its hash in sdfc's
cache folder.  As in fogleman's, the ink's box (the text's, or the
whole picture) spans ``width`` x ``height`` about the origin, by default 1 high
and as wide as its aspect; so the shapes are fogleman's within about a pixel of
its rendering, and the field is the exact distance to the outlines where
fogleman's is its pixels' (scaled by the padded texture's width, not the
ink's, so it reads low by its padding's share).  A text given both a width and
a height that stretch it is scaled by axis (a bound, as fogleman's scale).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from ..core import assets, fonts, lazy, pictures
from ..core.errors import SceneError, UsageError
from ..core.ops import text as text_row
from .core import SDF2, B

Image = lazy.module("PIL.Image")  # a picture given as an array or a Pillow image

PIXELS = 2 ** 22

FONT_DIRS = ("/usr/share/fonts", "/usr/local/share/fonts", "~/.local/share/fonts", "~/.fonts",
             "/Library/Fonts", "/System/Library/Fonts", "~/Library/Fonts",
             "C:/Windows/Fonts")


# ------------------------------------------------------------------ sizes
def _size(aspect: float, width: float | None, height: float | None) -> tuple[float, float]:
    """fogleman's rule: 1 high by default; a missing side from the aspect."""
    if width is None and height is None:
        height = 1.0
    if width is None:
        width = height * aspect
    if height is None:
        height = width / aspect
    return float(width), float(height)


# ------------------------------------------------------------------ fonts
def _font_path(name: str) -> Path:
    """A font file: ``name`` itself, or a file of that name (with .ttf or .otf)
    in the system's font folders, as the imaging library fogleman uses looks."""
    path = Path(os.path.expanduser(name))
    if path.is_file():
        return path
    wanted = {name.lower(), f"{name.lower()}.ttf", f"{name.lower()}.otf"}
    for folder in FONT_DIRS:
        root = Path(os.path.expanduser(folder))
        if root.is_dir():
            for found in sorted(root.rglob("*")):
                if found.name.lower() in wanted and found.is_file():
                    return found
    raise UsageError(f"font {name!r}: no such file, nor a font of that name in the system's "
                     "font folders (give a font file's path: fc-match -f '%{file}' "
                     "'DejaVu Sans' prints one)")


def _text_params(name: str, string: str) -> dict:
    """The text row's parameters for ``string`` in the font ``name``, from the
    start of its first baseline."""
    path = _font_path(name)
    try:
        fonts.read(str(path))  # for its error; the row reads it from the cache
    except SceneError as exc:
        why = exc.__cause__ if isinstance(exc.__cause__, fonts.FontError) else exc.expected
        raise UsageError(f"{path}: not a font fontTools reads ({why})") from None
    return {"string": string, "font": str(path), "size": 1.0, "align": "left",
            "line_spacing": 1.0}


def _text_box(params: dict) -> tuple[float, float, float, float]:
    """The text's box in ems as the imaging library fogleman uses measures it:
    across, from the pen's start (or the ink, if it starts before) to its end
    after the last advance (or the ink's end); up, the ink's."""
    try:
        lay = text_row.layout_of(params)
    except SceneError as exc:
        raise UsageError(f"text {params['string']!r} in {params['font']}: {exc.detail()}") \
            from None
    x0, y0, x1, y1 = lay.ink
    return (min(0.0, x0), y0, max(max(e for _, e, _ in lay.lines), x1), y1)


def measure_text(name: str, text: str, width: float | None = None,
                 height: float | None = None) -> tuple[float, float]:
    """The (width, height) ``text`` takes: 1 high by default, as wide as its ink's
    aspect (or the other side from the one given)."""
    x0, y0, x1, y1 = _text_box(_text_params(name, text))
    return _size((x1 - x0) / (y1 - y0), width, height)


def text(font_name: str, text: str, width: float | None = None, height: float | None = None,
         pixels: int = PIXELS, points: int = 512) -> SDF2:
    """``text`` in the font ``font_name`` (a file, or a font file's name in the system's
    font folders) as a profile whose ink spans width x height about the origin:
    sdfc's text row.  ``pixels`` and ``points`` set fogleman's rendering and are
    not needed here: the outlines are the font's own curves."""
    params = _text_params(font_name, text)
    x0, y0, x1, y1 = _text_box(params)
    w, h = _size((x1 - x0) / (y1 - y0), width, height)
    sx, sy = w / (x1 - x0), h / (y1 - y0)
    centre = ((x0 + x1) / 2, (y0 + y1) / 2)
    if abs(sx - sy) <= 1e-12 * max(sx, sy):
        node = B["text"](**{**params, "size": sx}).translate((-centre[0] * sx,
                                                               -centre[1] * sx))
    else:
        node = B["text"](**params).translate((-centre[0], -centre[1])).scale_xyz(
            factors=(sx, sy, min(sx, sy)))
    return SDF2(node)


# ------------------------------------------------------------------ pictures
def _load_image(thing: Any) -> Any:
    if isinstance(thing, (str, os.PathLike)):
        try:
            return Image.open(thing)
        except OSError as exc:
            raise UsageError(f"{thing}: not a picture the imaging library reads ({exc})") \
                from None
    if isinstance(thing, Image.Image):
        return thing
    return Image.fromarray(np.asarray(thing))


def measure_image(thing: Any, width: float | None = None,
                  height: float | None = None) -> tuple[float, float]:
    """The (width, height) the picture takes: 1 high by default, as wide as its aspect."""
    w, h = _load_image(thing).size
    return _size(w / h, width, height)


def image(thing: Any, width: float | None = None, height: float | None = None,
          pixels: int = PIXELS) -> SDF2:
    """A picture (a file, an array or an imaging-library picture) as a profile: its
    light part (grey above the middle) inside, the whole picture spanning
    width x height about the origin (1 high by default), at most ``pixels`` texels:
    sdfc's ``image`` row (the exact distance transform of the thresholded
    pixels, interpolated)."""
    if isinstance(thing, (str, os.PathLike)):
        _load_image(thing).close()  # an unreadable file named as fogleman's reader names it
        path = os.fspath(thing)
    else:
        path = pictures.picture_file(_load_image(thing))
    cols, rows = pictures.picture_size(assets.resolve(path, "image", pictures.PICTURE_NOUN))
    resolution = pictures.resolution_for_pixels(cols, rows, pixels)
    node = B["image"](path=path, width=width or 0.0, height=height or 0.0, inside="light",
                      resolution=resolution)
    # fogleman places the centre of texel i at i w / n from the left edge (n texels
    # across), half a texel left of (and, for rows, above) sdfc's i + 1/2.
    w, h = pictures.dimensions(cols, rows, width, height)
    n_cols = max(1, round(cols * resolution / max(cols, rows)))
    n_rows = max(1, round(rows * resolution / max(cols, rows)))
    return SDF2(node.translate((-w / n_cols / 2, h / n_rows / 2)))
