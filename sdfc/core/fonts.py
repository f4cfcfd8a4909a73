"""Fonts for the text row: a font file read with fontTools, its glyphs' outlines
as quadratic Bezier segments and lines, and a string laid out in it.

Outlines.  TrueType's quadratic B-splines are split at their implied on-curve
points into quadratic Bezier segments, exactly; a segment whose control point
lies on its chord is a line.  CFF (OpenType .otf) cubics are converted to
quadratic splines by fontTools' cu2qu within ``CUBIC_TOLERANCE`` of the em (the
largest distance between a cubic and its quadratics): the only approximation
of the outlines.  Composite glyphs are drawn with their components
(fontTools' decomposing pen), contours closed by a line where they do not end
where they start.

Layout.  Each glyph's advance comes from ``hmtx``; kerning from the GPOS table's
pair adjustments (PairPos formats 1 and 2 of the lookups of the ``kern``
feature, for the Latin script or else the default one) where the font has them, else from
the ``kern`` table (format 0), as text shapers do (a font with both keeps the
older table for older software).  "\\n" starts a new line, ``line_spacing``
times the font's line height (hhea: ascent - descent + line gap) below.  All
lengths here are in ems (font units over unitsPerEm), y up.

Everything made from a file is cached by its content hash (``assets.memo``).
"""

from __future__ import annotations

import io
from functools import cached_property
from typing import Any

import numpy as np
from msgspec import Struct

from . import assets, lazy
from .errors import SceneError, one_line
from .file_shapes import FONT_NOUN

ttlib = lazy.module("fontTools.ttLib")
recording = lazy.module("fontTools.pens.recordingPen")
basepen = lazy.module("fontTools.pens.basePen")
cu2qu = lazy.module("fontTools.cu2qu")

MAX_FONT_BYTES = 32 * 2 ** 20
CUBIC_TOLERANCE = 1e-3  # of the em: CFF cubics to quadratics (cu2qu's max_err)


class FontError(ValueError):
    """A font file fontTools cannot read, or one without what text needs."""


class NoGlyph(LookupError):
    """A character of the string that the font has no glyph for."""


class Blank(ValueError):
    """A string that draws nothing."""


class Font:
    """A parsed font (one per content: files of the same bytes share it): what
    layout reads of it, and the glyph outlines and layouts made from it so far."""

    def __init__(self, digest: str, tt: Any, em: float, cmap: dict, advances: dict,
                 ascent: float, descent: float, line_height: float, kerning: Any,
                 cubic: bool) -> None:
        self.digest = digest        # the file's content hash
        self.tt = tt
        self.em = em
        self.cmap = cmap
        self.advances = advances    # glyph name -> advance, font units
        self.ascent = ascent        # font units, hhea
        self.descent = descent
        self.line_height = line_height
        self.kerning = kerning      # _Kerning
        self.cubic = cubic          # CFF outlines (converted by cu2qu)
        self.glyph_set = tt.getGlyphSet()
        self.glyphs: dict[str, tuple] = {}
        self.layouts: dict[tuple, Layout] = {}


class Layout(Struct, frozen=True, dict=True):
    """A string set in a font, in ems: its segments (``quads[i]`` the start,
    control and end point; a line's control point is its midpoint), which are
    lines, the contour each belongs to, the box of the ink, each line's pen
    start and end (x) and baseline (y); and, asked, whether contours cross or
    lie in one another's fill (then the distance to them is only a bound)."""

    quads: np.ndarray       # (n, 3, 2)
    is_line: np.ndarray     # (n,) bool
    contour: np.ndarray     # (n,) int
    ink: tuple[float, float, float, float]
    lines: tuple[tuple[float, float, float], ...]  # (start x, end x, baseline y)
    ascent: float
    descent: float

    @cached_property
    def overlapping(self) -> bool:
        """Whether some contour is not the boundary of the fill (``overlapping``)."""
        return overlapping(self.quads, self.is_line, self.contour)

    @property
    def advance_box(self) -> tuple[float, float, float, float]:
        """The box the lines' advances and the font's ascent and descent span."""
        x0 = min(s for s, _, _ in self.lines)
        x1 = max(e for _, e, _ in self.lines)
        return (x0, self.lines[-1][2] + self.descent, x1, self.lines[0][2] + self.ascent)


# ------------------------------------------------------------------ reading

def read(path: str, where: str = "font") -> Font:
    """The font at ``path`` (resolved already), read once per content; a
    ``SceneError`` at ``where`` naming the file if it is too big or unreadable."""
    data = assets.read_bytes(path, where, MAX_FONT_BYTES, FONT_NOUN)
    name = path.replace("\\", "/").rsplit("/", 1)[-1]
    digest = assets.digest(data)
    try:
        return assets.memo(("font", digest), lambda: _parse(data, digest))
    except FontError as exc:
        raise SceneError(where, f"a {FONT_NOUN} fontTools reads ({name}: {exc})", name) from exc


def _summary(exc: BaseException) -> str:
    text = one_line(str(exc)) or "no detail"
    return f"{type(exc).__name__}: {text[:160]}"


def _parse(data: bytes, digest: str) -> Font:
    try:
        # Tables and their parts are read when first used (a glyph's at its
        # drawing, a kerning pair's at its lookup, whose errors are caught
        # there): a large font's unused glyphs and pairs cost nothing (all of
        # DejaVu Sans's GPOS: 0.13 s).
        tt = ttlib.TTFont(io.BytesIO(data), fontNumber=0, lazy=True)
        em = float(tt["head"].unitsPerEm)
        cmap = tt.getBestCmap() or {}
        advances = {g: float(m[0]) for g, m in tt["hmtx"].metrics.items()}
        hhea = tt["hhea"]
        ascent, descent, gap = float(hhea.ascent), float(hhea.descent), float(hhea.lineGap)
        cubic = "glyf" not in tt
        if cubic and "CFF " not in tt and "CFF2" not in tt:
            raise FontError("no outlines: neither a glyf nor a CFF table")
        kerning = _Kerning(tt)
    except FontError:
        raise
    except Exception as exc:  # fontTools raises many kinds on a malformed file
        raise FontError(_summary(exc)) from None
    if not 16 <= em <= 16384:
        raise FontError(f"unitsPerEm {em:g} out of 16 to 16384")
    if not cmap:
        raise FontError("no character map")
    height = ascent - descent + gap
    if not height > 0:
        height = em * 1.2
    try:
        return Font(digest, tt, em, cmap, advances, ascent, descent, height, kerning, cubic)
    except Exception as exc:
        raise FontError(_summary(exc)) from None


# ------------------------------------------------------------------ kerning

class _Kerning:
    """Pair adjustments: GPOS ``kern`` feature's PairPos lookups, else ``kern``."""

    def __init__(self, tt: Any) -> None:
        self.lookups: list[list[Any]] = []
        self.pairs: dict = {}
        self.cache: dict = {}
        if "GPOS" in tt:
            self.lookups = _gpos_kern_lookups(tt["GPOS"].table)
        if not self.lookups and "kern" in tt:
            for table in getattr(tt["kern"], "kernTables", []):
                if getattr(table, "format", 0) != 0:
                    continue
                coverage = getattr(table, "coverage", 1)
                if isinstance(coverage, int) and (coverage & 0x4):  # cross-stream
                    continue
                for pair, value in (getattr(table, "kernTable", {}) or {}).items():
                    self.pairs[pair] = self.pairs.get(pair, 0) + value

    @property
    def source(self) -> str:
        return "GPOS" if self.lookups else "kern" if self.pairs else "none"

    def adjust(self, left: str, right: str) -> tuple[float, float, float, float]:
        """(x placement of left, its advance's change, x placement of right, its
        advance's change), in font units."""
        key = (left, right)
        if key in self.cache:
            return self.cache[key]
        try:
            out = self._adjust(left, right)
        except Exception as exc:  # a malformed table, read only now
            raise FontError(f"kerning of {left!r} and {right!r}: {_summary(exc)}") from None
        if len(self.cache) < 65536:
            self.cache[key] = out
        return out

    def _adjust(self, left: str, right: str) -> tuple[float, float, float, float]:
        key = (left, right)
        if not self.lookups:
            out = (0.0, float(self.pairs.get(key, 0)), 0.0, 0.0)
        else:
            total = [0.0, 0.0, 0.0, 0.0]
            for subtables in self.lookups:
                found = _pair_value(subtables, left, right)
                if found is not None:
                    total = [a + b for a, b in zip(total, found, strict=True)]
            out = tuple(total)
        return out  # type: ignore[return-value]


def _gpos_kern_lookups(gpos: Any) -> list[list[Any]]:
    """The PairPos subtables of each lookup of the ``kern`` feature of the
    default language of the Latin script, else of the default script (DFLT),
    else of the first script that has one."""
    if gpos is None or gpos.FeatureList is None or gpos.LookupList is None:
        return []
    records = list(gpos.ScriptList.ScriptRecord) if gpos.ScriptList else []
    features = gpos.FeatureList.FeatureRecord
    records.sort(key=lambda r: {"latn": 0, "DFLT": 1}.get(r.ScriptTag, 2))
    indices: list[int] = []
    for record in records:  # the first script whose default language kerns
        langsys = record.Script.DefaultLangSys
        if langsys is not None:
            indices = [i for i in langsys.FeatureIndex if i < len(features)
                       and features[i].FeatureTag == "kern"]
        if indices:
            break
    if not records:
        indices = [i for i, f in enumerate(features) if f.FeatureTag == "kern"]
    lookup_ids = sorted({k for i in indices for k in features[i].Feature.LookupListIndex})
    out = []
    for k in lookup_ids:
        lookup = gpos.LookupList.Lookup[k]
        subtables = []
        for sub in lookup.SubTable:
            if lookup.LookupType == 9:  # an extension: its own subtable
                if sub.ExtensionLookupType != 2:
                    continue
                sub = sub.ExtSubTable
            elif lookup.LookupType != 2:
                continue
            if sub.Format in (1, 2) and sub.Coverage is not None:
                subtables.append(_PairTable(sub))
        if subtables:
            out.append(subtables)
    return out


def _value(record: Any) -> tuple[float, float]:
    if record is None:
        return (0.0, 0.0)
    return (float(getattr(record, "XPlacement", 0) or 0),
            float(getattr(record, "XAdvance", 0) or 0))


class _PairTable:
    """One PairPos subtable with its coverage as a dict."""

    def __init__(self, sub: Any) -> None:
        self.sub = sub
        self.coverage = {g: i for i, g in enumerate(sub.Coverage.glyphs)}
        if sub.Format == 1:  # a first glyph's pairs, read when first asked for
            self.sets: dict[int, dict] = {}
        else:
            self.class1 = sub.ClassDef1.classDefs if sub.ClassDef1 else {}
            self.class2 = sub.ClassDef2.classDefs if sub.ClassDef2 else {}

    def find(self, left: str, right: str) -> tuple[float, float, float, float] | None:
        i = self.coverage.get(left)
        if i is None:
            return None
        if self.sub.Format == 1:
            pairs = self.sets.get(i)
            if pairs is None:
                pairs = self.sets[i] = {r.SecondGlyph: r for r in
                                        (self.sub.PairSet[i].PairValueRecord or [])}
            record = pairs.get(right)
            if record is None:
                return None
            v1, v2 = getattr(record, "Value1", None), getattr(record, "Value2", None)
        else:
            c1, c2 = self.class1.get(left, 0), self.class2.get(right, 0)
            if c1 >= len(self.sub.Class1Record):
                return None
            row = self.sub.Class1Record[c1].Class2Record
            if c2 >= len(row):
                return None
            v1, v2 = getattr(row[c2], "Value1", None), getattr(row[c2], "Value2", None)
        return (*_value(v1), *_value(v2))


def _pair_value(subtables: list[_PairTable], left: str, right: str):
    for table in subtables:
        found = table.find(left, right)
        if found is not None:
            return found
    return None


# ------------------------------------------------------------------ outlines

class _Outline:
    """Segments of one glyph in font units, from a recording pen's operations."""

    def __init__(self, cubic_error: float) -> None:
        self.segs: list[tuple[tuple, tuple, tuple, bool]] = []
        self.contour: list[int] = []
        self.count = 0
        self.start: tuple | None = None
        self.cur: tuple | None = None
        self.cubic_error = cubic_error

    def _quad(self, a: tuple, b: tuple, c: tuple) -> None:
        if a == c and b == a:
            return
        ab = (b[0] - a[0], b[1] - a[1])
        ac = (c[0] - a[0], c[1] - a[1])
        cross = ab[0] * ac[1] - ab[1] * ac[0]
        along = ab[0] * ac[0] + ab[1] * ac[1]
        span = ac[0] * ac[0] + ac[1] * ac[1]
        # A control point on the chord (between its ends) traces the chord.
        if cross == 0 and 0 <= along <= span and span > 0:
            self._line(a, c)
            return
        self.segs.append((a, b, c, False))
        self.contour.append(self.count)

    def _line(self, a: tuple, c: tuple) -> None:
        if a == c:
            return
        mid = ((a[0] + c[0]) / 2, (a[1] + c[1]) / 2)
        self.segs.append((a, mid, c, True))
        self.contour.append(self.count)

    def _close(self) -> None:
        if self.start is not None and self.cur is not None and self.cur != self.start:
            self._line(self.cur, self.start)
        if self.start is not None:
            self.count += 1
        self.start = self.cur = None

    def _spline(self, points: list[tuple]) -> None:
        """A TrueType spline from the current point: off-curve points, then the
        on-curve end; between two off-curve points the implied one (the midpoint)."""
        *offs, end = points
        cur = self.cur
        for i, b in enumerate(offs):
            nxt = end if i == len(offs) - 1 else ((b[0] + offs[i + 1][0]) / 2,
                                                  (b[1] + offs[i + 1][1]) / 2)
            self._quad(cur, b, nxt)
            cur = nxt
        if not offs:
            self._line(cur, end)
        self.cur = end

    def play(self, ops: list) -> None:
        for op, args in ops:
            pts = [tuple(float(v) for v in a) if a is not None else None for a in args]
            if op == "moveTo":
                self._close()
                self.start = self.cur = pts[0]
            elif op == "lineTo":
                self._line(self.cur, pts[0])
                self.cur = pts[0]
            elif op == "qCurveTo":
                if pts[-1] is None:  # a contour of off-curve points only
                    offs = pts[:-1]
                    self._close()
                    first = ((offs[-1][0] + offs[0][0]) / 2, (offs[-1][1] + offs[0][1]) / 2)
                    self.start = self.cur = first
                    self._spline([*offs, first])
                else:
                    if self.cur is None:
                        raise FontError("a curve before any point")
                    self._spline(pts)
            elif op == "curveTo":
                if self.cur is None:
                    raise FontError("a curve before any point")
                if len(pts) == 1:
                    self._line(self.cur, pts[0])
                    self.cur = pts[0]
                    continue
                if len(pts) == 2:  # one off-curve point: a quadratic
                    self._spline(pts)
                    continue
                for c1, c2, end in basepen.decomposeSuperBezierSegment(pts):
                    spline = cu2qu.curve_to_quadratic([self.cur, c1, c2, end],
                                                      self.cubic_error)
                    self._spline([tuple(map(float, q)) for q in spline[1:]])
            elif op in ("closePath", "endPath"):
                self._close()
            else:
                raise FontError(f"an outline operation {op!r} text does not draw")
        self._close()


def _glyph(font: Font, glyph: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """One glyph's segments in font units (the layout's arrays) and its contours' count."""
    cache = font.glyphs
    if glyph in cache:
        return cache[glyph]
    pen = recording.DecomposingRecordingPen(font.glyph_set)
    try:
        font.glyph_set[glyph].draw(pen)
    except Exception as exc:  # a malformed glyph table
        raise FontError(f"glyph {glyph!r}: {_summary(exc)}") from None
    out = _Outline(CUBIC_TOLERANCE * font.em)
    out.play(pen.value)
    if out.segs:
        quads = np.array([(a, b, c) for a, b, c, _ in out.segs], np.float64)
        is_line = np.array([s[3] for s in out.segs], bool)
        contour = np.array(out.contour, np.int64)
    else:
        quads, is_line, contour = np.zeros((0, 3, 2)), np.zeros(0, bool), np.zeros(0, np.int64)
    if not np.all(np.isfinite(quads)) or (len(quads) and np.abs(quads).max() > 1e6):
        raise FontError(f"glyph {glyph!r} has points out of range")
    cache[glyph] = (quads, is_line, contour, out.count)
    return cache[glyph]


def quad_box(quads: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The exact boxes (lo, hi), each (n, 2), of quadratic Bezier segments (n, 3, 2)."""
    a, b, c = quads[:, 0], quads[:, 1], quads[:, 2]
    den = a - 2 * b + c
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(den != 0, (a - b) / den, 0.0)
    t = np.clip(t, 0, 1)
    ext = (1 - t) ** 2 * a + 2 * t * (1 - t) * b + t * t * c
    return np.minimum(np.minimum(a, c), ext), np.maximum(np.maximum(a, c), ext)


# ------------------------------------------------------------------ layout

def glyph_of(font: Font, string: str) -> list[str | None]:
    """The glyph of each character (None for "\\n"); NoGlyph naming the first
    character the font has none for."""
    out: list[str | None] = []
    for i, ch in enumerate(string):
        if ch == "\n":
            out.append(None)
            continue
        glyph = font.cmap.get(ord(ch))
        if glyph is None:
            raise NoGlyph(f"{ch!r} (U+{ord(ch):04X}, character {i} of the string)")
        out.append(glyph)
    return out


def _lay_line(font: Font, glyphs: list[str]) -> tuple[list[tuple[str, float]], float]:
    """(glyph, x of its origin) for one line from x = 0, and the pen's end: each
    pair's adjustment moves its glyphs (x placement) and changes their advances."""
    place = [0.0] * len(glyphs)
    advance = [font.advances.get(g, 0.0) for g in glyphs]
    for i in range(len(glyphs) - 1):
        p1, a1, p2, a2 = font.kerning.adjust(glyphs[i], glyphs[i + 1])
        place[i] += p1
        advance[i] += a1
        place[i + 1] += p2
        advance[i + 1] += a2
    placed, x = [], 0.0
    for g, dx, adv in zip(glyphs, place, advance, strict=True):
        placed.append((g, x + dx))
        x += adv
    return placed, x


def layout(font: Font, string: str, align: str = "center",
           line_spacing: float = 1.0) -> Layout:
    """``string`` set in ``font`` (see the module notes), placed by ``align``:
    "center" puts the centre of the ink's box at the origin (each line centred
    on the others by its advance); "left" starts every line at x = 0 and
    "right" ends every line's last advance at x = 0, the first baseline at
    y = 0.  NoGlyph for a character without a glyph, Blank for a string that
    draws nothing, FontError for a glyph fontTools cannot draw."""
    key = (string, align, line_spacing)
    cache = font.layouts
    if key in cache:
        return cache[key]
    glyphs = glyph_of(font, string)
    rows: list[list[str]] = [[]]
    for g in glyphs:
        if g is None:
            rows.append([])
        else:
            rows[-1].append(g)
    em = font.em
    step = line_spacing * font.line_height
    parts, contours_so_far, lines = [], 0, []
    for k, row in enumerate(rows):
        placed, end = _lay_line(font, row)
        base = -k * step
        shift = {"left": 0.0, "right": -end, "center": -end / 2}[align]
        lines.append((shift, end + shift, base))
        for g, x in placed:
            quads, is_line, contour, count = _glyph(font, g)
            if len(quads):
                parts.append((quads + (x + shift, base), is_line, contour + contours_so_far))
            contours_so_far += count
    if not parts:
        raise Blank("a string that draws something (every character here is blank)")
    quads = np.concatenate([q for q, _, _ in parts]) / em
    is_line = np.concatenate([s for _, s, _ in parts])
    contour = np.concatenate([c for _, _, c in parts])
    lines_em = [(s / em, e / em, b / em) for s, e, b in lines]
    lo, hi = quad_box(quads)
    ink = np.concatenate([lo.min(0), hi.max(0)])
    if align == "center":
        centre = (ink[:2] + ink[2:]) / 2
        quads = quads - centre
        ink = ink - np.concatenate([centre, centre])
        lines_em = [(s - centre[0], e - centre[0], b - centre[1]) for s, e, b in lines_em]
    out = Layout(quads, is_line, contour, tuple(float(v) for v in ink), tuple(lines_em),
                 font.ascent / em, font.descent / em)
    if len(cache) > 32:
        cache.clear()
    cache[key] = out
    return out


# ------------------------------------------------------------------ geometry on the CPU

def sample(quads: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Points of the segments at parameters ``t``: (n, 3, 2) x (m,) -> (n, m, 2)."""
    a, b, c = (quads[:, None, i] for i in range(3))
    u = t[None, :, None]
    return (1 - u) ** 2 * a + 2 * u * (1 - u) * b + u * u * c


def winding(points: np.ndarray, quads: np.ndarray, is_line: np.ndarray) -> np.ndarray:
    """The winding number of the contours about each point (m, 2), exactly in
    float64: the crossings of a ray towards +x, each where the side of the ray's
    line a segment is on (above, or on or below) changes, so a vertex on the
    ray counts once and a touch not at all.  Points of one height share the
    work (a grid's rows)."""
    points = np.asarray(points, np.float64)
    out = np.zeros(len(points))
    if not len(points) or not len(quads):
        return out
    lo, hi = quad_box(quads)
    heights, group = np.unique(points[:, 1], return_inverse=True)
    order = np.argsort(group, kind="stable")
    bounds = np.searchsorted(group[order], np.arange(len(heights) + 1))
    for k, y0 in enumerate(heights):
        near = np.flatnonzero((lo[:, 1] <= y0) & (hi[:, 1] >= y0))
        mine = order[bounds[k]:bounds[k + 1]]
        if not len(near):
            continue
        a, b, c = quads[near, 0], quads[near, 1], quads[near, 2]
        h0, hb, h1 = a[:, 1] - y0, b[:, 1] - y0, c[:, 1] - y0
        al = np.where(is_line[near], 0.0, h0 - 2 * hb + h1)
        be = np.where(is_line[near], (h1 - h0) / 2, hb - h0)
        xs, signs = [], []
        for t, sign in _toggles(h0, al, be, h0 > 0, h1 > 0):
            keep = sign != 0
            t = t[keep]
            xs.append((1 - t) ** 2 * a[keep, 0] + 2 * t * (1 - t) * b[keep, 0]
                      + t * t * c[keep, 0])
            signs.append(sign[keep])
        x, sign = np.concatenate(xs), np.concatenate(signs)
        by_x = np.argsort(x)
        x, sign = x[by_x], sign[by_x]
        after = np.concatenate([np.cumsum(sign[::-1])[::-1], [0.0]])
        # The crossings beyond each point (x > px); w = -(their sum), as the
        # number is 0 at the ray's far end.
        out[mine] = -after[np.searchsorted(x, points[mine, 0], side="right")]
    return out


def _toggles(h0, al, be, s0, s1):
    """(t, contribution) of each place a segment's side of a line changes: the
    segment's height over the line is h(t) = h0 + 2 be t + al t^2; NaN t where
    there is none.  A change from above to not above adds 1."""
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = np.maximum(be * be - al * h0, 0.0)
        q = -(be + np.where(be >= 0, 1.0, -1.0) * np.sqrt(disc))
        r1 = np.where(al != 0, q / al, np.nan)
        r2 = np.where(q != 0, h0 / q, np.nan)
        one = s0 != s1
        d1 = np.where(np.isnan(r1), np.inf, np.maximum(np.maximum(-r1, r1 - 1), 0))
        d2 = np.where(np.isnan(r2), np.inf, np.maximum(np.maximum(-r2, r2 - 1), 0))
        single = np.clip(np.where(d1 <= d2, r1, r2), 0, 1)
        te = np.where(al != 0, -be / al, np.nan)
        he = h0 - be * be / np.where(al != 0, al, 1.0)
        two = (~one) & (al != 0) & (te > 0) & (te < 1) & ((he > 0) != s0)
        lo, hi = np.minimum(r1, r2), np.maximum(r1, r2)
        first = np.where(s0, 1.0, -1.0)
    yield np.where(one, single, np.nan), np.where(one, first, 0.0)
    yield np.where(two, lo, np.nan), np.where(two, first, 0.0)
    yield np.where(two, hi, np.nan), np.where(two, -first, 0.0)


def flatten(quads: np.ndarray, tolerance: float) -> list[np.ndarray]:
    """Each segment as a polyline within ``tolerance`` of it (its ends exact)."""
    bend = np.linalg.norm(quads[:, 0] - 2 * quads[:, 1] + quads[:, 2], axis=1)
    counts = np.maximum(1, np.ceil(np.sqrt(bend / (4 * tolerance)))).astype(int)
    return [sample(quads[i:i + 1], np.linspace(0, 1, k + 1))[0]
            for i, k in enumerate(counts)]


def overlapping(quads: np.ndarray, is_line: np.ndarray, contour: np.ndarray,
                tolerance: float = 1e-5) -> bool:
    """Whether two contours cross or touch (or a contour itself, away from the
    joints of its consecutive segments), or one lies in another's fill (both
    its sides inside): then some contour is not the boundary of the filled
    region.  Segments are flattened within ``tolerance`` (ems) for the crossings."""
    n = len(quads)
    if n == 0:
        return False
    lo, hi = quad_box(quads)
    order = np.argsort(lo[:, 0], kind="stable")
    polys: dict[int, np.ndarray] = {}
    for k in range(n):
        i = order[k]
        j = order[k + 1:]
        j = j[lo[j, 0] <= hi[i, 0] + tolerance]
        j = j[(lo[j, 1] <= hi[i, 1] + tolerance) & (hi[j, 1] >= lo[i, 1] - tolerance)]
        for jj in j:
            if _neighbours(i, jj, quads, contour):
                continue
            for s in (i, jj):
                if s not in polys:
                    polys[s] = flatten(quads[s:s + 1], tolerance)[0]
            if _polylines_meet(polys[i], polys[jj]):
                return True
    # A contour in another's fill: the winding numbers on both sides of the
    # middle of its first segment (the tangent there is c - a).
    firsts = np.flatnonzero(np.r_[True, contour[1:] != contour[:-1]])
    mid = sample(quads[firsts], np.array([0.5]))[:, 0]
    tangent = quads[firsts, 2] - quads[firsts, 0]
    norm = np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-300)
    normal = np.stack([-tangent[:, 1], tangent[:, 0]], 1) / norm
    w = winding(np.concatenate([mid + tolerance * normal, mid - tolerance * normal]),
                quads, is_line)
    left, right = w[:len(mid)], w[len(mid):]
    return bool(np.any((np.abs(left) > 0.5) & (np.abs(right) > 0.5)))


def _neighbours(i: int, j: int, quads: np.ndarray, contour: np.ndarray) -> bool:
    """Whether segments i and j follow one another in a contour (one's end is
    the other's start)."""
    return bool(contour[i] == contour[j] and (np.array_equal(quads[i, 2], quads[j, 0])
                                              or np.array_equal(quads[j, 2], quads[i, 0])))


def _polylines_meet(p: np.ndarray, q: np.ndarray) -> bool:
    """Whether the polylines p and q cross or touch."""
    a, b = p[:-1, None], p[1:, None]
    c, d = q[None, :-1], q[None, 1:]

    def orient(u, v, w):
        return (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) \
            - (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0])

    o1, o2 = orient(a, b, c), orient(a, b, d)
    o3, o4 = orient(c, d, a), orient(c, d, b)
    hit = (o1 * o2 <= 0) & (o3 * o4 <= 0)
    # Pieces on one line meet only where their extents do.
    flat = (o1 == 0) & (o2 == 0)
    if np.any(flat):
        apart = np.any((np.maximum(c, d) < np.minimum(a, b))
                       | (np.minimum(c, d) > np.maximum(a, b)), axis=-1)
        hit &= ~(flat & apart)
    return bool(np.any(hit))


# ------------------------------------------------------------------ measuring

def measure(font: Font, string: str, line_spacing: float = 1.0) -> tuple[float, float]:
    """The (width, height) in ems of ``string``'s lines: the longest line's
    advance (with kerning) by the font's ascent less its descent plus the
    further lines' spacing."""
    box = layout(font, string, "left", line_spacing).advance_box
    return (box[2] - box[0], box[3] - box[1])


__all__ = ["CUBIC_TOLERANCE", "MAX_FONT_BYTES", "Blank", "Font", "FontError",
           "Layout", "NoGlyph", "flatten", "glyph_of", "layout", "measure", "overlapping",
           "quad_box", "read", "sample", "winding"]
