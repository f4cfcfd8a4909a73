"""fogleman/sdf's text and pictures as profiles: ``text``, ``image``,
``measure_text`` and ``measure_image``.

fogleman/sdf draws the text (or takes the picture), thresholds it and samples a
distance transform of the pixels.  Here the text is sdfc's own ``text`` row:
the exact distance to the font's curves (read with fontTools, kerned by the
font's GPOS or ``kern`` pairs as the imaging library fogleman uses kerns), its
box measured as that library measures it; a picture's outlines are traced
where its grey crosses the middle (marching squares over the picture as
fogleman scales it, at most ``pixels`` pixels), simplified within half a pixel,
and each outline becomes an sdfc ``polygon`` (the exact distance to it).
Contours wound one way are filled and those wound the other way (inside a
filled one) are holes.  As in fogleman's, the ink's box (the text's, or the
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
from PIL import Image

from ..core import fonts
from ..core.errors import SceneError, UsageError
from ..core.ops import text as text_row
from .core import SDF2, B

PIXELS = 2 ** 22
SIMPLIFY = 0.5       # pixels: the largest gap between a picture's trace and its outline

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


# ------------------------------------------------------------------ outlines to a shape
def _area(c: np.ndarray) -> float:
    x, y = c[:, 0], c[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _inside(point: np.ndarray, c: np.ndarray) -> bool:
    """Whether ``point`` is inside the closed outline ``c`` (even-odd)."""
    a, b = c, np.roll(c, -1, axis=0)
    crosses = (a[:, 1] > point[1]) != (b[:, 1] > point[1])
    with np.errstate(divide="ignore", invalid="ignore"):
        x = a[:, 0] + (point[1] - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return bool(np.count_nonzero(crosses & (point[0] < x)) % 2)


def _clean(c: np.ndarray) -> np.ndarray | None:
    """The outline without repeated points (closed implicitly), or None if it
    encloses nothing."""
    c = np.asarray(c, np.float64)
    keep = np.any(np.abs(c - np.roll(c, -1, axis=0)) > 0, axis=1)
    c = c[keep]
    if len(c) < 3:
        return None
    extent = float(np.max(c.max(0) - c.min(0)))
    return c if abs(_area(c)) > 1e-9 * extent * extent else None


def _shape(contours: list[np.ndarray], width: float | None, height: float | None,
           box: tuple[float, float, float, float] | None = None) -> tuple[Any, float, float]:
    """The profile of ``contours`` (y up) with ``box`` (x0, y0, x1, y1; default their
    own) spanning width x height about the origin; and that width and height."""
    cs = [c for c in (_clean(c) for c in contours) if c is not None]
    if not cs:
        raise UsageError("nothing to draw: no outline encloses an area")
    if box is None:
        every = np.concatenate(cs)
        box = (*every.min(axis=0), *every.max(axis=0))
    x0, y0, x1, y1 = box
    w, h = _size((x1 - x0) / (y1 - y0), width, height)
    centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
    scale = np.array([w / (x1 - x0), h / (y1 - y0)])
    cs = [(c - centre) * scale for c in cs]
    areas = [_area(c) for c in cs]
    fill_sign = np.sign(areas[int(np.argmax(np.abs(areas)))])
    fills = [c for c, a in zip(cs, areas, strict=True) if np.sign(a) == fill_sign]
    holes = [c for c, a in zip(cs, areas, strict=True) if np.sign(a) != fill_sign]
    # Each hole is cut from the smallest fill around it.
    owner: dict[int, list[np.ndarray]] = {}
    fill_area = [abs(_area(f)) for f in fills]
    for g in holes:
        around = [k for k, f in enumerate(fills) if _inside(g[0], f)]
        if around:
            owner.setdefault(min(around, key=lambda k: fill_area[k]), []).append(g)
    pieces = []
    for k, f in enumerate(fills):
        node = B["polygon"](points=[tuple(p) for p in f])
        inner = [B["polygon"](points=[tuple(p) for p in g]) for g in owner.get(k, [])]
        pieces.append(B["difference"](node, *inner) if inner else node)
    return (B["union"](*pieces) if len(pieces) > 1 else pieces[0]), w, h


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


def _grey(thing: Any, pixels: int) -> np.ndarray:
    """The picture as fogleman scales it (at most ``pixels`` pixels), grey in [0, 1]."""
    im = _load_image(thing).convert("L")
    tw, th = im.size
    factor = (pixels / (tw * th)) ** 0.5
    if factor < 1:
        im = im.resize((int(round(tw * factor)), int(round(th * factor))))
    return np.asarray(im, dtype=np.float64) / 255.0


# Marching squares: the corner of a cell is 1 where the picture is light.  Each
# case's segments run from one edge of the cell to another with the light side on
# their left; the edges are 0 top, 1 right, 2 bottom, 3 left (rows down), the
# corners' bits 1 top left, 2 top right, 4 bottom right, 8 bottom left.
_SEGMENTS = {
    1: [(3, 0)], 2: [(0, 1)], 3: [(3, 1)], 4: [(1, 2)], 6: [(0, 2)], 7: [(3, 2)],
    8: [(2, 3)], 9: [(2, 0)], 11: [(2, 1)], 12: [(1, 3)], 13: [(1, 0)], 14: [(0, 3)],
    5: [(3, 0), (1, 2)], 10: [(0, 1), (2, 3)],
}
_JOINED = {5: [(3, 2), (1, 0)], 10: [(0, 3), (2, 1)]}  # saddles whose centre is light


def _trace(grey: np.ndarray) -> list[np.ndarray]:
    """The closed outlines where ``grey`` crosses 1/2, in pixel coordinates
    (x = column, y = row), each with the light side on its left."""
    v = np.pad(grey, 1)  # a dark border closes every outline
    rows, cols = v.shape
    light = v > 0.5
    tl, tr = light[:-1, :-1], light[:-1, 1:]
    br, bl = light[1:, 1:], light[1:, :-1]
    case = tl * 1 + tr * 2 + br * 4 + bl * 8
    centre = (v[:-1, :-1] + v[:-1, 1:] + v[1:, 1:] + v[1:, :-1]) / 4 > 0.5

    def crossing(i: np.ndarray, j: np.ndarray, edge: np.ndarray) -> np.ndarray:
        """Where the level crosses edge ``edge`` of cell (i, j): (x, y) - 1 for the pad."""
        a = np.where(edge == 0, v[i, j], np.where(edge == 1, v[i, j + 1],
                     np.where(edge == 2, v[i + 1, j], v[i, j])))
        b = np.where(edge == 0, v[i, j + 1], np.where(edge == 1, v[i + 1, j + 1],
                     np.where(edge == 2, v[i + 1, j + 1], v[i + 1, j])))
        t = np.clip((0.5 - a) / np.where(b != a, b - a, 1.0), 0, 1)
        x = np.where(edge == 0, j + t, np.where(edge == 1, j + 1.0,
                     np.where(edge == 2, j + t, j + 0.0)))
        y = np.where(edge == 0, i + 0.0, np.where(edge == 1, i + t,
                     np.where(edge == 2, i + 1.0, i + t)))
        return np.stack([x - 1, y - 1], axis=1)

    def key(i: np.ndarray, j: np.ndarray, edge: np.ndarray) -> np.ndarray:
        """One number per edge of the grid, shared by the two cells beside it."""
        horizontal = (edge == 0) | (edge == 2)
        ii = np.where(edge == 2, i + 1, i)
        jj = np.where(edge == 1, j + 1, j)
        return np.where(horizontal, 0, 1) + 2 * (ii * (cols + 1) + jj)

    starts, ends, start_pts = [], [], []
    for c, segs in _SEGMENTS.items():
        i, j = np.nonzero(case == c)
        if not len(i):
            continue
        for light_centre in (False, True):
            pick = centre[i, j] == light_centre
            ii, jj = i[pick], j[pick]
            if not len(ii):
                continue
            chosen = _JOINED[c] if light_centre and c in _JOINED else segs
            for a, b in chosen:
                ea, eb = np.full(len(ii), a), np.full(len(ii), b)
                starts.append(key(ii, jj, ea))
                ends.append(key(ii, jj, eb))
                start_pts.append(crossing(ii, jj, ea))
    if not starts:
        return []
    start, end = np.concatenate(starts), np.concatenate(ends)
    point = np.concatenate(start_pts)
    following = dict(zip(start.tolist(), range(len(start)), strict=True))
    nxt = np.array([following[e] for e in end.tolist()])
    seen = np.zeros(len(start), bool)
    outlines = []
    for first in range(len(start)):
        if seen[first]:
            continue
        loop, k = [], first
        while not seen[k]:
            seen[k] = True
            loop.append(k)
            k = nxt[k]
        outlines.append(point[loop])
    return outlines


def _simplify(c: np.ndarray, tolerance: float) -> np.ndarray:
    """The closed outline ``c`` with the points left out that lie within
    ``tolerance`` of the chord between those kept (Douglas and Peucker)."""
    n = len(c)
    if n <= 4:
        return c
    far = int(np.argmax(np.linalg.norm(c - c[0], axis=1)))
    keep = np.zeros(n, bool)
    keep[[0, far]] = True
    stack = [(0, far), (far, n)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        p0, p1 = c[a], c[b % n]
        seg = c[a + 1:b]
        d = p1 - p0
        length = float(np.hypot(*d))
        if length == 0:
            dist = np.linalg.norm(seg - p0, axis=1)
        else:
            dist = np.abs(d[0] * (seg[:, 1] - p0[1]) - d[1] * (seg[:, 0] - p0[0])) / length
        k = int(np.argmax(dist))
        if dist[k] > tolerance:
            m = a + 1 + k
            keep[m] = True
            stack += [(a, m), (m, b)]
    return c[keep]


def image(thing: Any, width: float | None = None, height: float | None = None,
          pixels: int = PIXELS) -> SDF2:
    """A picture (a file, an array or an imaging-library picture) as a profile: its
    light part (grey above the middle) inside, the whole picture spanning
    width x height about the origin (1 high by default)."""
    grey = _grey(thing, pixels)
    th, tw = grey.shape
    outlines = [_simplify(c, SIMPLIFY) for c in _trace(grey)]
    # Pixel centre (i, j) lies at x = -w / 2 + i w / tw, y = h / 2 - j h / th, as in
    # fogleman's sampling: columns 0 to tw, rows th to 0, flipped to y up.
    contours = [np.column_stack([c[:, 0], -c[:, 1]]) for c in outlines]
    node, _, _ = _shape(contours, width, height, box=(0.0, -float(th), float(tw), 0.0))
    return SDF2(node)
