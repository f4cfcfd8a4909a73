"""Pictures as signed distances: reading a picture file, its size in scene
units, and the grid of distances the ``image`` row samples (shaders/picture.glsl).

A picture becomes a 2D shape in four steps:

1. read: the file's bytes (at most ``MAX_BYTES``), its header's size checked
   (at most ``MAX_PIXELS``) before anything is decoded, in one of ``FORMATS``
   only (Pillow's other plugins, some of which run programs, are never asked);
2. grey: the first frame in [0, 1] (ITU-R 601 luma of colour, 16-bit grey
   scaled by 65535), its alpha laid over the background (white where the dark
   part is inside, black where the light part is), resampled by Pillow to at
   most ``resolution`` texels along the longer side (and to the stretched
   aspect where both a width and a height are given, so texels stay about
   square);
3. threshold: inside where the grey is below ``threshold`` (``inside`` dark) or
   above it (light);
4. distance: the exact Euclidean distance transform of the inside and of the
   outside, measured between texel centres in scene units (edt's, in whole
   texels squared, where the texels are square; scipy's, weighted by the two
   spacings, where they are not); a texel's value
   is its distance to the nearest texel of the other side less half a texel,
   negative inside, so the zero set runs midway between an inside and an
   outside texel.  One ring of background texels borders the grid, which is
   then cropped to the inside's box and that ring.

Along an axis, neighbouring values differ by at most the texels' spacing
(distances to a set of points are 1-Lipschitz; an inside texel and an outside
neighbour are each other's nearest, so they differ by exactly the spacing less
the two halves' difference), which bounds the bilinear field's gradient by
sqrt(2) (``file_shapes.PICTURE_LIPSCHITZ``; the derivative along each axis is a mix of such
differences over the spacing).

Pillow, edt and scipy are imported on first use; what is made is cached by the
file's content hash and the parameters (``assets.memo``).
"""

from __future__ import annotations

import io
import math
import os
import warnings
from typing import Any

import numpy as np
from msgspec import Struct

from . import assets, files, lazy, outputs
from .errors import SceneError, one_line
from .file_shapes import (
    DEFAULT_RESOLUTION,
    MAX_RESOLUTION,
    PICTURE_NOUN,
)
from .rows import Rows

Image = lazy.module("PIL.Image")
edt = lazy.module("edt")
ndimage = lazy.module("scipy.ndimage")  # for texels that are not square

MAX_BYTES = 64 * 2 ** 20       # a picture file's most bytes
MAX_PIXELS = 64 * 10 ** 6      # a picture's most pixels, by its header
# Texels at most this much wider than high (or higher than wide): the bound's
# derivation needs their sides within a factor 2 (the sign) and 3 (the slope).
MAX_TEXEL_ASPECT = 1.5
FORMATS = ("PNG", "JPEG", "BMP", "GIF", "TIFF", "WEBP", "PPM")
_WIDE = ("I;16", "I;16L", "I;16B", "I;16N", "I", "F")  # grey of more than 8 bits


class Grid(Struct, frozen=True):
    """A picture's signed distances at texel centres, in scene units.

    ``values`` is (rows, cols), row 0 at the bottom (y up); ``lo`` the centre of
    texel (0, 0), ``step`` the texels' width and height; ``size`` the whole
    picture's width and height (it is centred on the origin); ``rows`` the
    values four to a vec4, row by row (the helper's array argument)."""

    values: np.ndarray
    lo: tuple[float, float]
    step: tuple[float, float]
    size: tuple[float, float]
    texels: tuple[int, int]  # the picture's own texels (cols, rows), before the border
    rows: tuple[tuple[float, float, float, float], ...]

    @property
    def shape(self) -> tuple[float, float]:
        """(cols, rows) of the grid, as the helper takes them."""
        return (float(self.values.shape[1]), float(self.values.shape[0]))

    @property
    def hi(self) -> tuple[float, float]:
        """The centre of the last texel (top right)."""
        return (self.lo[0] + (self.values.shape[1] - 1) * self.step[0],
                self.lo[1] + (self.values.shape[0] - 1) * self.step[1])


# ------------------------------------------------------------------ reading

def _summary(exc: BaseException) -> str:
    """Pillow's exception in a few words (its "cannot identify" names a buffer's
    address, which says nothing)."""
    if type(exc).__name__ == "UnidentifiedImageError":
        return "not a picture in a format read here (" + ", ".join(FORMATS) + ")"
    text = one_line(str(exc)).strip() or "no detail"
    return f"{type(exc).__name__}: {text[:160]}"


def _refuse(where: str, path: str, why: str) -> SceneError:
    return SceneError(where, f"a readable {PICTURE_NOUN} ({why})", os.path.basename(path))


def _open(data: bytes, path: str, where: str) -> Any:
    """The picture in ``data`` opened (its header read, nothing decoded) and its
    size checked against ``MAX_PIXELS``."""
    try:
        with warnings.catch_warnings():  # Pillow's warning of large pictures: ours is below
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            im = Image.open(io.BytesIO(data), formats=list(FORMATS))
        cols, rows = im.size
    except Image.DecompressionBombError:
        raise SceneError(where, f"a picture of at most {MAX_PIXELS:,} pixels (its header "
                         f"declares more than {2 * Image.MAX_IMAGE_PIXELS:,})",
                         os.path.basename(path)) from None
    except Exception as exc:  # any failure of a decoder is the file's fault
        raise _refuse(where, path, _summary(exc)) from None
    if cols < 1 or rows < 1:
        raise _refuse(where, path, f"its header gives a size of {cols} x {rows} pixels")
    if cols * rows > MAX_PIXELS:
        raise SceneError(where, f"a picture of at most {MAX_PIXELS:,} pixels (its header "
                         f"declares {cols:,} x {rows:,})", os.path.basename(path))
    return im


def _read(path: str, where: str) -> bytes:
    return assets.read_bytes(path, where, MAX_BYTES, PICTURE_NOUN)


def picture_size(path: str, where: str = "path") -> tuple[int, int]:
    """(columns, rows) of the picture file at ``path`` (resolved), from its header."""
    im = _open(_read(path, where), path, where)
    try:
        return im.size
    finally:
        im.close()


def dimensions(cols: int, rows: int, width: float | None,
               height: float | None) -> tuple[float, float]:
    """The picture's (width, height) in scene units: as given, a missing one (None
    or 0) by the picture's aspect, 1 high when neither is given (as fogleman/sdf's
    ``image``)."""
    w = float(width) if width else None
    h = float(height) if height else None
    if w is None and h is None:
        h = 1.0
    if w is None:
        w = h * cols / rows
    if h is None:
        h = w * rows / cols
    return w, h


def measure_image(path: str | os.PathLike, width: float | None = None,
                  height: float | None = None) -> tuple[float, float]:
    """The (width, height) in scene units that ``sdfc.image(path, width=...,
    height=...)`` spans (centred on the origin): as given, a missing side by the
    picture's aspect, 1 high when neither is given.  ``path`` is relative to the
    working folder; only the file's header is decoded."""
    where = "path"
    real = assets.resolve(os.fspath(path), where, PICTURE_NOUN)
    for name, v in (("width", width), ("height", height)):
        if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
            raise SceneError(name, "a finite number >= 0 (0 or None: by the picture's aspect)",
                             v)
    cols, rows = picture_size(real, where)
    return dimensions(cols, rows, width, height)


# ------------------------------------------------------------------ grey levels

def _grey(im: Any, background: int) -> Any:
    """The first frame as a one-channel picture: mode ``L`` (8 bits) with its
    alpha laid over ``background`` (0 or 255), or ``F`` in [0, 1] for deeper grey."""
    if im.mode in _WIDE:
        a = np.asarray(im, dtype=np.float64)
        if im.mode != "F":
            a = a / 65535.0
        return Image.fromarray(np.clip(np.nan_to_num(a), 0.0, 1.0).astype(np.float32), "F")
    if im.mode in ("P", "PA") or "transparency" in im.info:
        im = im.convert("RGBA")
    if im.mode in ("RGBA", "RGBa", "LA", "La"):
        grey, alpha = im.convert("LA").split()
        return Image.composite(grey, Image.new("L", im.size, background), alpha)
    return im.convert("L")


def _texels(cols: int, rows: int, w: float, h: float, resolution: int,
            stretched: bool) -> tuple[int, int]:
    """The texels (columns, rows) the picture is resampled to: its own pixels when
    they fit and keep its aspect, else at most ``resolution`` along the longer side
    at the aspect w : h."""
    if not stretched and max(cols, rows) <= resolution:
        return cols, rows
    longest = min(resolution, max(cols, rows))
    aspect = w / h
    if aspect >= 1:
        return longest, max(1, round(longest / aspect))
    return max(1, round(longest * aspect)), longest


def _signed(inside: np.ndarray, tx: float, ty: float) -> np.ndarray:
    """The signed distances at the texels of the mask ``inside`` (row 0 at the
    bottom), bordered by one ring of outside texels: each texel's distance to the
    nearest texel of the other side, less half the larger spacing."""
    mask = np.pad(inside, 1, constant_values=False)
    to_inside, to_outside = _distance(~mask, tx, ty), _distance(mask, tx, ty)
    half = max(tx, ty) / 2
    return np.where(mask, half - to_outside, to_inside - half)


def _distance(far: np.ndarray, tx: float, ty: float) -> np.ndarray:
    """Each texel's distance to the nearest texel where ``far`` is False, in
    scene units, exact in float64.  Square texels: edt's squared distances in
    whole texels are whole numbers (exact below 2^24, and a grid has at most
    about 2 x 1026^2), scaled once; it is four times faster than scipy's,
    whose import costs a quarter of a second."""
    if abs(tx - ty) <= 1e-12 * max(tx, ty):
        return np.sqrt(edt.edtsq(far, black_border=False).astype(np.float64)) * tx
    return ndimage.distance_transform_edt(far, sampling=(ty, tx))


def _make(data: bytes, path: str, where: str, width: float, height: float,
          threshold: float, inside: str, resolution: int) -> Grid:
    im = _open(data, path, where)
    cols, rows = im.size
    w, h = dimensions(cols, rows, width, height)
    stretched = bool(width and height) and abs((w / h) / (cols / rows) - 1) > 1e-9
    nx, ny = _texels(cols, rows, w, h, resolution, stretched)
    tx, ty = w / nx, h / ny
    if max(tx, ty) > MAX_TEXEL_ASPECT * min(tx, ty):
        raise SceneError(where, f"a picture whose texels stay about square (sides within "
                         f"{MAX_TEXEL_ASPECT:g} times each other): {cols} x {rows} pixels "
                         f"make {nx} x {ny} texels of {tx:.4g} x {ty:.4g} at this resolution",
                         os.path.basename(path))
    dark = inside == "dark"
    try:
        if im.format == "JPEG" and (nx < cols or ny < rows):
            im.draft("L", (nx, ny))  # decoded at a fraction of its size, still >= nx x ny
        grey = _grey(im, 255 if dark else 0)
        if grey.size != (nx, ny):
            shrink = nx <= grey.size[0] and ny <= grey.size[1]
            grey = grey.resize((nx, ny), Image.Resampling.BOX if shrink
                               else Image.Resampling.BILINEAR)
        level = np.asarray(grey, dtype=np.float64)
    except SceneError:
        raise
    except Exception as exc:  # a truncated or corrupt file fails while decoding
        raise _refuse(where, path, _summary(exc)) from None
    finally:
        im.close()
    if grey.mode == "L":
        level = level / 255.0
    ink = (level < threshold) if dark else (level > threshold)
    side = f"{inside} pixels (grey {'below' if dark else 'above'} {threshold:g})"
    if not ink.any():
        raise SceneError(where, f"a picture with some {side} inside (it has none at {nx} x "
                         f"{ny} texels)", os.path.basename(path))
    if ink.all():
        raise SceneError(where, f"a picture with some pixels outside (at {nx} x {ny} texels "
                         f"every one is of the {side})", os.path.basename(path))
    values = _signed(ink[::-1], tx, ty)
    # Crop to the inside's box and one ring of background around it: the
    # distances there are the same (every inside texel is kept, and the nearest
    # outside one of each is within the ring), the rest is left to the bound
    # outside the box.
    r = np.flatnonzero(ink[::-1].any(axis=1)) + 1
    c = np.flatnonzero(ink.any(axis=0)) + 1
    r0, r1, c0, c1 = r[0] - 1, r[-1] + 1, c[0] - 1, c[-1] + 1
    values = np.ascontiguousarray(values[r0:r1 + 1, c0:c1 + 1])
    lo = (-w / 2 + (c0 - 0.5) * tx, -h / 2 + (r0 - 0.5) * ty)
    flat = np.zeros(-(-values.size // 4) * 4)
    flat[:values.size] = values.ravel()
    packed = Rows(flat)
    values.setflags(write=False)
    return Grid(values, lo, (tx, ty), (w, h), (nx, ny), packed)


def grid(path: str, where: str = "path", width: float | None = None,
         height: float | None = None, threshold: float = 0.5, inside: str = "dark",
         resolution: int = DEFAULT_RESOLUTION) -> Grid:
    """The distance grid of the picture file at ``path`` (resolved); a SceneError
    at ``where`` for a file that cannot make one (unreadable, malformed, too
    large, all inside or all outside)."""
    if inside not in ("dark", "light"):
        raise SceneError("inside", "one of 'dark', 'light'", inside)
    resolution = int(min(max(resolution, 2), MAX_RESOLUTION))
    digest, data = assets.file_digest(path, lambda: _read(path, where))

    def make() -> Grid:
        raw = data if data is not None else _read(path, where)
        return _make(raw, path, where, width or 0.0, height or 0.0, float(threshold), inside,
                     resolution)

    key = (digest, "picture", float(width or 0.0), float(height or 0.0), float(threshold),
           inside, resolution)
    return assets.memo(key, make)


# ------------------------------------------------------------------ pictures in memory

def resolution_for_pixels(cols: int, rows: int, pixels: int) -> int:
    """The ``resolution`` at which a cols x rows picture keeps at most ``pixels``
    texels (fogleman/sdf's ``pixels`` of ``image``), within 4 to ``MAX_RESOLUTION``."""
    scale = min(1.0, math.sqrt(max(pixels, 1) / (cols * rows)))
    return int(min(MAX_RESOLUTION, max(4, math.floor(max(cols, rows) * scale))))


def picture_file(thing: Any) -> str:
    """The path of a PNG file holding ``thing``: a Pillow picture, or an array of
    grey, RGB or RGBA levels (8-bit integers, booleans, or floats in [0, 1]), as
    grey.
    It is written once, named by its content's hash, in the cache folder
    (``assets.cache_folder()``/pictures), so that a node made from a picture in
    memory names a file, as a scene file's node does."""
    if isinstance(thing, Image.Image):
        im = thing
    else:
        a = np.asarray(thing)
        if a.dtype == bool:
            a = a.astype(np.uint8) * 255
        elif a.dtype.kind == "f":
            a = np.round(np.clip(np.nan_to_num(a), 0.0, 1.0) * 255)
        if a.ndim not in (2, 3) or (a.ndim == 3 and a.shape[2] not in (3, 4)) or not a.size:
            raise SceneError("image", "a picture, or an array of rows x columns (x 3 or 4) "
                             "levels", f"an array of shape {a.shape}", show_got=True)
        im = Image.fromarray(np.clip(a, 0, 255).astype(np.uint8))
    # Grey, as fogleman/sdf reads a picture (its alpha left out), in sdfc's one PNG
    # encoder; written whole or not at all, whoever writes it at once.
    data = outputs.png_uint(np.asarray(im.convert("L"), np.uint8))
    path = assets.cache_folder() / "pictures" / f"{assets.digest(data)}.png"
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        files.write_bytes(path, data)
    return str(path)


__all__ = ["DEFAULT_RESOLUTION", "FORMATS", "Grid", "MAX_BYTES", "MAX_PIXELS",
           "MAX_RESOLUTION", "dimensions", "grid", "measure_image", "picture_file",
           "picture_size", "resolution_for_pixels"]
