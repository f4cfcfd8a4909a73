"""The text row (sdfc/core/ops/text.py): its field against a brute force written
here (the glyphs drawn by fontTools through a pen of our own, flattened finely,
set at the positions HarfBuzz gives through Pillow's raqm layout; the distance
to the polylines and their nonzero winding number), the counters' sign, the
kerning, measure_text against the fonts' advances, the cell lists' structure,
fonts made here (CFF cubics, overlapping contours, a kern table), the located
errors, a watertight mesh and a Shadertoy export glslang accepts."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, run_cli
from fontTools.feaLib.builder import addOpenTypeFeaturesFromString
from fontTools.fontBuilder import FontBuilder
from fontTools.pens.basePen import BasePen
from fontTools.pens.t2CharStringPen import T2CharStringPen
from fontTools.pens.ttGlyphPen import TTGlyphPen
from fontTools.ttLib import TTFont, newTable
from fontTools.ttLib.tables._k_e_r_n import KernTable_format_0
from PIL import ImageFont
from scipy.spatial import cKDTree

import sdfc
from sdfc import compare
from sdfc.core import fonts, outline_grid
from sdfc.core.errors import SceneError
from sdfc.core.ops import text as text_row
from sdfc.cpu import reference
from sdfc.glsl import export, validate

FONT = ROOT / "scenes" / "assets" / "DejaVuSans-ASCII.ttf"
FULL = Path("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf")  # fonts-dejavu-core
TOL = 1e-5  # ems: the brute force's chords lie within this of the curves


# ------------------------------------------------------------------ brute force

class Chords(BasePen):
    """A glyph's contours as closed polylines: each quadratic or cubic cut into
    chords within TOL of it (fontTools splits the splines into single curves)."""

    def __init__(self, glyphs) -> None:
        super().__init__(glyphs)
        self.contours: list[list] = []

    def _moveTo(self, pt):
        self.contours.append([pt])

    def _lineTo(self, pt):
        self.contours[-1].append(pt)

    def _cut(self, ctrl, bend):
        n = max(1, math.ceil(math.sqrt(bend / (8 * TOL * self.em))))
        t = np.linspace(0, 1, n + 1)[1:, None]
        k = len(ctrl) - 1
        pts = sum(math.comb(k, i) * t ** i * (1 - t) ** (k - i) * ctrl[i] for i in range(k + 1))
        self.contours[-1].extend(map(tuple, pts))

    def _qCurveToOne(self, p1, p2):
        c = np.array([self._getCurrentPoint(), p1, p2], float)
        self._cut(c, 2 * np.linalg.norm(c[0] - 2 * c[1] + c[2]))

    def _curveToOne(self, p1, p2, p3):
        c = np.array([self._getCurrentPoint(), p1, p2, p3], float)
        self._cut(c, 6 * max(np.linalg.norm(c[0] - 2 * c[1] + c[2]),
                             np.linalg.norm(c[1] - 2 * c[2] + c[3])))

    def _closePath(self):
        pass

    def _endPath(self):
        pass


def brute_outline(string: str, path: Path, align: str = "center", spacing: float = 1.0):
    """The string's contours (polylines in ems) at the positions HarfBuzz lays
    its glyphs at (x of glyph i: the kerned length of the first i + 1 less glyph
    i's own advance), placed as ``align`` says, and the grid box's padding."""
    tt = TTFont(str(path))
    em = tt["head"].unitsPerEm
    glyphs, cmap = tt.getGlyphSet(), tt.getBestCmap()
    shaper = ImageFont.truetype(str(path), em, layout_engine=ImageFont.Layout.RAQM)
    hhea = tt["hhea"]
    step = spacing * (hhea.ascent - hhea.descent + hhea.lineGap) / em
    polys = []
    for k, line in enumerate(string.split("\n")):
        end = shaper.getlength(line) / em
        shift = {"left": 0.0, "right": -end, "center": -end / 2}[align]
        for i, ch in enumerate(line):
            x = (shaper.getlength(line[:i + 1]) - shaper.getlength(ch)) / em + shift
            pen = Chords(glyphs)
            pen.em = em
            glyphs[cmap[ord(ch)]].draw(pen)
            polys += [np.array(c, float) / em + (x, -k * step) for c in pen.contours]
    if align == "center":
        every = np.concatenate(polys)
        centre = (every.min(0) + every.max(0)) / 2
        polys = [p - centre for p in polys]
    return polys


def brute_field(points: np.ndarray, polys) -> np.ndarray:
    """The distance from each point (N, 2) to the polylines, negative where
    their winding number is not 0 (crossings of a ray towards +x, by the side of
    its line each edge's ends are on)."""
    a = np.concatenate(polys)
    b = np.concatenate([np.roll(p, -1, axis=0) for p in polys])
    e = b - a
    ee = np.maximum(np.sum(e * e, 1), 1e-300)
    dist, wind = np.empty(len(points)), np.zeros(len(points))
    for i in range(0, len(points), 128):
        p = points[i:i + 128, None, :]
        q = p - a
        t = np.clip(np.sum(q * e, 2) / ee, 0, 1)
        r = q - t[..., None] * e
        dist[i:i + 128] = np.sqrt(np.min(np.sum(r * r, 2), 1))
        up = (a[:, 1] <= p[..., 1]) & (b[:, 1] > p[..., 1])
        down = (a[:, 1] > p[..., 1]) & (b[:, 1] <= p[..., 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            x = a[:, 0] + (p[..., 1] - a[:, 1]) * e[:, 0] / e[:, 1]
        beyond = x > p[..., 0]
        wind[i:i + 128] = np.sum(up & beyond, 1) - np.sum(down & beyond, 1)
    return np.where(wind != 0, -dist, dist)


def plane(node, p2: np.ndarray, backend: str = "float64") -> np.ndarray:
    """The 2D node's field at points of the plane (its extrusion at z = 0)."""
    scene = sdfc.Scene(node.extrude(height=10.0))
    p3 = np.column_stack([p2, np.zeros(len(p2))])
    if backend == "float64":
        return reference.evaluate(scene.program, p3)[:, 0]
    return scene.evaluate(p3.astype(np.float32), backend=backend)[:, 0]


def grid_box(string, path=FONT, **kw):
    grid = text_row.grid_of({"string": string, "font": str(path), "size": 1.0,
                             "align": kw.get("align", "center"),
                             "line_spacing": kw.get("line_spacing", 1.0)})
    return grid, np.array(grid.box[:2]), np.array(grid.box[2:])


def points_around(lo, hi, n, seed, reach=0.6):
    rng = np.random.default_rng(seed)
    return np.concatenate([rng.uniform(lo, hi, (n, 2)),
                           rng.uniform(lo - reach, hi + reach, (n // 4, 2))])


# ------------------------------------------------------------------ the field

@pytest.mark.parametrize("string, kw", [
    ("AVo8B&g", {}),
    ("Wave\nTo 42", {"align": "left", "line_spacing": 1.3}),
    ("fi j%", {"align": "right"}),
])
def test_field_is_the_brute_force_distance_and_sign(string, kw):
    node = sdfc.text(string, font=str(FONT), **kw)
    polys = brute_outline(string, FONT, kw.get("align", "center"), kw.get("line_spacing", 1.0))
    grid, lo, hi = grid_box(string, **kw)
    p = points_around(lo, hi, 1600, seed=len(string))
    f, b = plane(node, p), brute_field(p, polys)
    inside_box = np.all((p >= lo) & (p <= hi), axis=1)
    # In the grid's box: the distance itself, within the chords' error.
    assert np.max(np.abs(f - b)[inside_box]) < 2 * TOL, np.max(np.abs(f - b)[inside_box])
    clear = np.abs(b) > 2 * TOL
    assert np.all(np.sign(f[clear]) == np.sign(b[clear]))
    assert np.mean(f < 0) > 0.05
    # Beyond it: a lower bound, at least 1/sqrt(2) of the distance.
    out = ~inside_box
    assert out.sum() > 100
    assert np.all(f[out] <= b[out] + TOL) and np.all(f[out] >= b[out] / 2 ** 0.5 - TOL)


def test_size_scales_the_field():
    p = np.random.default_rng(1).uniform(-1.5, 1.5, (500, 2))
    one = plane(sdfc.text("Go", font=str(FONT)), p / 2.5)
    big = plane(sdfc.text("Go", font=str(FONT), size=2.5), p)
    np.testing.assert_allclose(big, 2.5 * one, atol=1e-9)


def test_counters_are_outside_and_strokes_inside():
    """The holes of o, B and 8 (points deep in each glyph's inner contours) are
    outside; points just inside the outer contours are inside."""
    for ch in "oB8":
        polys = brute_outline(ch, FONT)
        areas = [0.5 * np.sum(c[:, 0] * np.roll(c[:, 1], -1) - np.roll(c[:, 0], -1) * c[:, 1])
                 for c in polys]
        outer = int(np.argmax(np.abs(areas)))
        holes = [c for c, a in zip(polys, areas, strict=True)
                 if np.sign(a) != np.sign(areas[outer])]
        assert len(holes) == {"o": 1, "B": 2, "8": 2}[ch]
        centres = np.array([c.mean(0) for c in holes])
        f = plane(sdfc.text(ch, font=str(FONT)), centres)
        assert np.all(f > 0.05), (ch, f)
        np.testing.assert_allclose(f, brute_field(centres, polys), atol=2 * TOL)
        # Points of the outer contour moved a little inwards (towards the ink's
        # centre) lie in the stroke.
        rim = polys[outer][::97]
        inward = rim + 0.01 * (centres.mean(0) - rim) / np.linalg.norm(
            centres.mean(0) - rim, axis=1, keepdims=True)
        fb = brute_field(inward, polys)
        assert np.all(np.sign(plane(sdfc.text(ch, font=str(FONT)), inward)) == np.sign(fb))
        assert np.mean(fb < 0) > 0.5


def test_gpu_matches_numpy_inside_and_outside(gl_ready):
    for string in ("sdfc", "The quick brown fox jumps over 13 lazy dogs."):
        scene = sdfc.Scene(sdfc.text(string, font=str(FONT)).extrude(height=0.3))
        pts, size, _ = compare.field_points(scene, 6000, seed=2)
        gpu = scene.evaluate(pts.astype(np.float32), backend="gl")[:, 0]
        ref = scene.evaluate(pts.astype(np.float32), backend="numpy")[:, 0]
        assert compare.compare_fields(gpu, ref, size).ok
        assert np.max(np.abs(gpu - ref)) < 2e-5, np.max(np.abs(gpu - ref))
        assert np.mean(ref < 0) > 0.1


# ------------------------------------------------------------------ layout

def raqm_length(string: str, path: Path) -> float:
    em = TTFont(str(path))["head"].unitsPerEm
    return ImageFont.truetype(str(path), em, layout_engine=ImageFont.Layout.RAQM) \
        .getlength(string) / em


def test_kerning_narrows_av_by_the_font_s_pair_adjustment():
    w_av = sdfc.measure_text("AV", str(FONT))[0]
    w_a, w_v = sdfc.measure_text("A", str(FONT))[0], sdfc.measure_text("V", str(FONT))[0]
    assert w_av < w_a + w_v - 0.03
    assert w_av == pytest.approx(raqm_length("AV", FONT), abs=1e-9)
    # The field moved the V: its ink ends that much nearer the A.
    x0, _, x1, _ = fonts.layout(fonts.read(str(FONT)), "AV", "left").ink
    x0a, _, x1a, _ = fonts.layout(fonts.read(str(FONT)), "A", "left").ink
    assert x1 - x0 < (x1a - x0a) + sdfc.measure_text("V", str(FONT))[0] - 0.03


@pytest.mark.parametrize("path", [FONT, FULL], ids=["ascii_gpos", "full"])
def test_measure_text_is_the_fonts_advances(path):
    if not path.is_file():
        pytest.skip(f"no font at {path} (Debian's fonts-dejavu-core installs it)")
    tt = TTFont(str(path))
    em, cmap, hmtx = tt["head"].unitsPerEm, tt.getBestCmap(), tt["hmtx"]
    hhea = tt["hhea"]
    for string in ("Hello", "AV", "Type: WAVY, yet kerned.", "To 42"):
        plain = sum(hmtx[cmap[ord(c)]][0] for c in string) / em
        w, h = sdfc.measure_text(string, str(path), size=2.0)
        assert w == pytest.approx(2 * raqm_length(string, path), abs=1e-9), string
        if string == "Hello":  # no pair of it kerns
            assert w == pytest.approx(2 * plain, abs=1e-12)
        assert h == pytest.approx(2 * (hhea.ascent - hhea.descent) / em)
    w, h = sdfc.measure_text("ab\nlonger\nc", str(path), line_spacing=1.5)
    assert w == pytest.approx(raqm_length("longer", path))
    assert h == pytest.approx((hhea.ascent - hhea.descent + 3 * (hhea.ascent - hhea.descent
                                                                  + hhea.lineGap)) / em)


# ------------------------------------------------------------------ the grid

def test_cell_lists_hold_the_nearest_segment_and_stay_short():
    """For points all over the grid, the nearest segment (by dense sampling) is in
    the list of the point's cell, and the lists are as short for 40 glyphs as for 4."""
    font = fonts.read(str(FONT))
    short, long_ = "Wave", "TheQuickBrownFoxJumpsOverTheLazyDog12345"
    assert len(long_) == 40
    grids = {}
    for string in (short, long_):
        lay = fonts.layout(font, string)
        grid = outline_grid.build(lay.quads, lay.is_line)
        grids[string] = grid
        lo, hi = np.array(grid.box[:2]), np.array(grid.box[2:])
        nx, ny = grid.cells
        assert nx * ny == len(grid.candidates)
        assert np.allclose(lo + np.array(grid.cells) * grid.cell, hi)
        dense = fonts.sample(lay.quads, np.linspace(0, 1, 1025))
        owner = np.repeat(np.arange(len(lay.quads)), dense.shape[1])
        p = np.random.default_rng(5).uniform(lo, hi, (4000, 2))
        _, nearest = cKDTree(dense.reshape(-1, 2)).query(p)
        ij = np.clip(np.floor((p - lo) / grid.cell).astype(int), 0, [nx - 1, ny - 1])
        info = grid.rows[2 * (ij[:, 1] * nx + ij[:, 0]) + 1]
        for k in range(len(p)):
            row, count = int(info[k, 0]), int(info[k, 2])
            listed = grid.rows[row:row + (count + 3) // 4].ravel()[:count].astype(int)
            assert owner[nearest[k]] in listed, k
    assert grids[long_].candidates.max() <= max(16, grids[short].candidates.max() + 4)
    assert grids[long_].candidates.mean() <= 1.5 * grids[short].candidates.mean()
    assert grids[long_].crossing.max() <= 8
    # 10 times the glyphs, about 10 times the cells: cost in memory, not per point
    assert len(grids[long_].candidates) < 12 * len(grids[short].candidates)


def test_reference_points_carry_the_exact_winding():
    font = fonts.read(str(FONT))
    lay = fonts.layout(font, "@B8")
    grid = outline_grid.build(lay.quads, lay.is_line)
    refs = grid.rows[0:grid.segs:2, :3]
    polys = brute_outline("@B8", FONT)
    b = brute_field(refs[:, :2], polys)
    assert np.all(np.abs(b) > 0.02 * grid.cell)  # clear of the contours
    assert np.all((np.abs(refs[:, 2]) > 0.5) == (b < 0))


# ------------------------------------------------------------------ fonts made here

def _font_file(tmp_path: Path, name: str, draw: dict, cff: bool = False,
               kern: dict | None = None, features: str = "") -> Path:
    """A font of 1000 units to the em whose glyphs ``draw`` draws (name -> a
    function of a pen), mapped from their names' characters, with a ``kern``
    table of those pairs and the OpenType ``features`` (feature file syntax)."""
    order = [".notdef", *draw]
    fb = FontBuilder(1000, isTTF=not cff)
    fb.setupGlyphOrder(order)
    fb.setupCharacterMap({ord(g): g for g in draw})
    if cff:
        strings = {}
        for g in order:
            pen = T2CharStringPen(600, None)
            if g in draw:
                draw[g](pen)
            strings[g] = pen.getCharString()
        fb.setupCFF("Made", {"FullName": "Made"}, strings, {})
    else:
        glyphs = {}
        for g in order:
            pen = TTGlyphPen(None)
            if g in draw:
                draw[g](pen)
            glyphs[g] = pen.glyph()
        fb.setupGlyf(glyphs)
    # (a TrueType glyph's left side bearing is its xMin, which places it)
    glyf = fb.font["glyf"] if not cff else None
    fb.setupHorizontalMetrics({g: (600, getattr(glyf[g], "xMin", 0) if glyf else 0)
                               for g in order})
    fb.setupHorizontalHeader(ascent=800, descent=-200)
    fb.setupNameTable({"familyName": "Made", "styleName": "Regular"})
    fb.setupOS2()
    fb.setupPost()
    if kern:
        table = newTable("kern")
        table.version = 0
        sub = KernTable_format_0()
        sub.version, sub.coverage, sub.kernTable = 0, 1, dict(kern)
        table.kernTables = [sub]
        fb.font["kern"] = table
    if features:
        addOpenTypeFeaturesFromString(fb.font, features)
    path = tmp_path / name
    fb.save(str(path))
    return path


def _square(x0, y0, x1, y1, clockwise=True):
    def draw(pen):
        pts = [(x0, y0), (x0, y1), (x1, y1), (x1, y0)]
        if not clockwise:
            pts = pts[::-1]
        pen.moveTo(pts[0])
        for q in pts[1:]:
            pen.lineTo(q)
        pen.closePath()
    return draw


def _circle(cx, cy, r, k=0.5522847498):
    def draw(pen):
        pen.moveTo((cx + r, cy))
        for a in range(4):
            c, s = math.cos(a * math.pi / 2), math.sin(a * math.pi / 2)
            c1, s1 = math.cos((a + 1) * math.pi / 2), math.sin((a + 1) * math.pi / 2)
            pen.curveTo((cx + r * (c - k * s), cy + r * (s + k * c)),
                        (cx + r * (c1 + k * s1), cy + r * (s1 - k * c1)),
                        (cx + r * c1, cy + r * s1))
        pen.closePath()
    return draw


def test_cff_cubics_within_the_stated_tolerance(tmp_path):
    path = _font_file(tmp_path, "made.otf", {"O": _circle(300, 300, 250)}, cff=True)
    font = fonts.read(str(path))
    assert font.cubic
    node = sdfc.text("O", font=str(path), align="left")
    p = np.random.default_rng(3).uniform(0.0, 0.6, (3000, 2))
    polys = brute_outline("O", path, "left")
    f, b = plane(node, p), brute_field(p, polys)
    grid, lo, hi = grid_box("O", path, align="left")
    inside_box = np.all((p >= lo) & (p <= hi), axis=1)
    err = np.abs(f - b)[inside_box]
    assert err.max() <= fonts.CUBIC_TOLERANCE + 2 * TOL, err.max()
    assert err.max() > 1e-6  # the quadratics are an approximation, so seen here
    # Against the circle the cubics themselves stand for (within 3e-4 of it).
    circle = np.hypot(p[:, 0] - 0.3, p[:, 1] - 0.3) - 0.25
    assert np.max(np.abs(f - circle)[inside_box]) < fonts.CUBIC_TOLERANCE + 3e-4


def test_overlapping_contours_are_a_bound_with_the_nonzero_sign(tmp_path):
    def two(pen):
        _square(100, 100, 400, 400)(pen)
        _square(250, 250, 550, 550)(pen)

    path = _font_file(tmp_path, "overlap.ttf", {"X": two, "H": _square(100, 100, 400, 400)})
    font = fonts.read(str(path))
    assert fonts.layout(font, "X").overlapping
    assert not fonts.layout(font, "H").overlapping
    assert not fonts.layout(fonts.read(str(FONT)), "AVo8B&g").overlapping
    node = sdfc.text("X", font=str(path), align="left")
    p = np.random.default_rng(4).uniform(0, 0.7, (3000, 2))
    f = plane(node, p)
    # The union of the two squares (nonzero: the overlap is inside once).
    a = np.all((p > 0.1) & (p < 0.4), axis=1)
    b = np.all((p > 0.25) & (p < 0.55), axis=1)
    union = np.array([[0.1, 0.1], [0.1, 0.4], [0.25, 0.4], [0.25, 0.55], [0.55, 0.55],
                      [0.55, 0.25], [0.4, 0.25], [0.4, 0.1]])
    edges = brute_field(p, [union])
    clear = np.abs(edges) > 1e-6
    assert np.all((f[clear] < 0) == (a | b)[clear])
    assert np.all(np.abs(f) <= np.abs(edges) + 1e-9)  # a bound: never beyond the distance
    assert np.any(np.abs(f) < np.abs(edges) - 0.01)   # and inside the overlap, below it


def test_a_kern_table_kerns_where_there_is_no_gpos(tmp_path):
    path = _font_file(tmp_path, "kerned.ttf", {"A": _square(50, 0, 550, 700),
                                                "B": _square(50, 0, 550, 700)},
                      kern={("A", "B"): -120})
    assert fonts.read(str(path)).kerning.source == "kern"
    assert sdfc.measure_text("AB", str(path))[0] == pytest.approx(1.08)
    assert sdfc.measure_text("BA", str(path))[0] == pytest.approx(1.2)
    assert sdfc.measure_text("AB", str(path))[0] == pytest.approx(raqm_length("AB", path))


def test_gpos_pairs_of_both_formats_over_a_kern_table(tmp_path):
    """Glyph pairs (PairPos format 1) and class pairs (format 2) of the kern
    feature; the kern table the font also has is left aside, as HarfBuzz does."""
    box = _square(50, 0, 550, 700)
    features = """
    languagesystem DFLT dflt;
    languagesystem latn dflt;
    @LEFT = [C D];
    @RIGHT = [A];
    feature kern {
        pos A B -80;
        pos @LEFT @RIGHT -50;
    } kern;
    """
    path = _font_file(tmp_path, "gpos.ttf", {c: box for c in "ABCD"},
                      kern={("A", "B"): -120}, features=features)
    gpos = TTFont(str(path))["GPOS"].table
    assert sorted(st.Format for lk in gpos.LookupList.Lookup for st in lk.SubTable) == [1, 2]
    assert fonts.read(str(path)).kerning.source == "GPOS"
    for string, want in (("AB", 1.12), ("BA", 1.2), ("CA", 1.15), ("DA", 1.15), ("AC", 1.2),
                         ("ABDA", 2.27)):
        w = sdfc.measure_text(string, str(path))[0]
        assert w == pytest.approx(want), string
        assert w == pytest.approx(raqm_length(string, path)), string


def test_a_font_s_pairs_are_read_when_first_looked_up(tmp_path):
    """A glyph's kerning pairs are read from the font when a string first sets
    that glyph before another (a large font's GPOS is mostly never read)."""
    box = _square(50, 0, 550, 700)
    features = "languagesystem DFLT dflt;\nfeature kern {\n pos A B -80;\n pos C A -30;\n} kern;\n"
    path = _font_file(tmp_path, "pairs.ttf", {c: box for c in "ABC"}, features=features)
    font = fonts.read(str(path))
    table = next(t for subs in font.kerning.lookups for t in subs if t.sub.Format == 1)
    assert table.sets == {}
    assert font.kerning.adjust("A", "B")[1] == -80
    assert list(table.sets) == [table.coverage["A"]]
    assert font.kerning.adjust("C", "A")[1] == -30 and len(table.sets) == 2


@pytest.mark.skipif(not FULL.is_file(), reason=f"no font at {FULL}")
def test_composite_glyphs_draw_their_components():
    """DejaVu Sans' accented letters are composites (a base and a mark)."""
    tt = TTFont(str(FULL))
    assert tt["glyf"][tt.getBestCmap()[ord("\u00e9")]].isComposite()
    string = "caf\u00e9 \u00c5"
    node = sdfc.text(string, font=str(FULL))
    grid, lo, hi = grid_box(string, FULL)
    p = np.random.default_rng(9).uniform(lo, hi, (1200, 2))
    f, b = plane(node, p), brute_field(p, brute_outline(string, FULL))
    assert np.max(np.abs(f - b)) < 2 * TOL
    assert np.mean(f < 0) > 0.05


# ------------------------------------------------------------------ errors

def _scene(tmp_path: Path, **params) -> Path:
    doc = {"scene": {"op": "extrude", "height": 0.2,
                     "children": [{"op": "text", **params}]}}
    path = tmp_path / "s.json"
    path.write_text(json.dumps(doc))
    return path


def _error(tmp_path, **params) -> str:
    with pytest.raises(SceneError) as info:
        sdfc.load(_scene(tmp_path, **params))
    message = str(info.value)
    assert "\n" not in message and "s.json: /scene/children/0/" in message
    return message


def test_bad_fonts_and_strings_are_located_one_line_errors(tmp_path):
    data = FONT.read_bytes()
    (tmp_path / "noise.ttf").write_bytes(b"not a font at all" * 10)
    (tmp_path / "cut.ttf").write_bytes(data[:len(data) // 3])
    with open(tmp_path / "huge.ttf", "wb") as fh:  # sparse: its size is read, not it
        fh.truncate(fonts.MAX_FONT_BYTES + 1)
    (tmp_path / "font.ttf").write_bytes(data)
    m = _error(tmp_path, string="x", font="noise.ttf")
    assert "/font: a font file fontTools reads (noise.ttf: " in m
    m = _error(tmp_path, string="x", font="cut.ttf")
    assert "/font: a font file fontTools reads (cut.ttf: " in m
    m = _error(tmp_path, string="x", font="huge.ttf")
    assert "/font: a font file of at most 33,554,432 bytes" in m
    m = _error(tmp_path, string="ab\u00e9c", font="font.ttf")
    assert "/string: characters font.ttf has glyphs for ('\u00e9' (U+00E9, character 2 of " \
        "the string) has none)" in m
    assert "/string: " in _error(tmp_path, string="", font="font.ttf")
    m = _error(tmp_path, string=" \n  ", font="font.ttf")
    assert "/string: a string that draws something" in m
    assert "/string: a string of 1 to 1000 characters" in _error(tmp_path, string="x" * 1001,
                                                                  font="font.ttf")
    assert "/size: " in _error(tmp_path, string="x", font="font.ttf", size=0)
    m = _error(tmp_path, string="x", font="font.ttf", align="middle")
    assert "/align: unknown align 'middle'" in m
    m = _error(tmp_path, string="x", font="missing.ttf")
    assert "/font: an existing font file" in m


def test_fonts_out_of_the_scene_s_folder_are_refused(tmp_path, monkeypatch):
    monkeypatch.delenv("SDFC_ALLOW_OUTSIDE", raising=False)
    inner = tmp_path / "scene"
    inner.mkdir()
    (tmp_path / "outside.ttf").write_bytes(FONT.read_bytes())
    os.symlink(tmp_path / "outside.ttf", inner / "link.ttf")
    m = _error(inner, string="x", font="../outside.ttf")
    assert "/font: a font file inside the scene's folder" in m and "a path out of it" in m
    m = _error(inner, string="x", font="link.ttf")
    assert "a link out of it" in m
    done = run_cli("check", _scene(inner, string="x", font="../outside.ttf"))
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "inside the scene's folder" in done.stderr
    monkeypatch.setenv("SDFC_ALLOW_OUTSIDE", "1")
    assert sdfc.load(_scene(inner, string="x", font="../outside.ttf")).bounds is not None


def test_measure_text_errors_name_the_parameter():
    with pytest.raises(SceneError, match="measure_text/string: characters .* \\('\u2603' "
                       r"\(U\+2603, character 5"):
        sdfc.measure_text("snow \u2603", str(FONT))
    with pytest.raises(SceneError, match="measure_text/font: an existing font file"):
        sdfc.measure_text("x", "no/such/font.ttf")


# ------------------------------------------------------------------ meshes, exports

def test_extruded_text_meshes_watertight(gl_ready):
    scene = sdfc.Scene(sdfc.text("B8o", font=str(FONT), size=1.0).extrude(height=0.25))
    mesh = scene.mesh(cells=96, backend="gl")
    check = mesh.check()
    assert check["closed"] and check["oriented"] and check["manifold"] and check["outward"], \
        check
    # three glyphs, each with its counters: a solid of genus 1 + 2 + 2 in three pieces
    v, f = mesh.vertices, mesh.faces
    edges = len({tuple(sorted(e)) for t in f.tolist() for e in ((t[0], t[1]), (t[1], t[2]),
                                                              (t[2], t[0]))})
    euler = len(v) - edges + len(f)
    assert euler == 2 * (3 - 5) and check["components"] == 3


def test_shadertoy_export_of_text_passes_glslang():
    scene = sdfc.load(ROOT / "scenes" / "text.json")
    code = sdfc.compile(scene, target="shadertoy")
    assert "sdc_text(" in code and "const vec4 sdc_values[" in code
    validate.validate(export.shadertoy_harness(code), "frag")


# ------------------------------------------------------------------ the grid's cache
def _counting_builds(monkeypatch) -> list:
    calls = []
    build = outline_grid.build

    def counted(quads, is_line):
        calls.append(len(quads))
        return build(quads, is_line)

    monkeypatch.setattr(outline_grid, "build", counted)
    return calls


def _grid_fields(grid: outline_grid.Grid) -> list:
    return [grid.rows, grid.box, grid.cells, grid.cell, grid.segs, grid.candidates,
            grid.crossing, grid.lines]


def test_a_text_grid_is_built_once_on_disk_for_every_process(tmp_path, monkeypatch):
    monkeypatch.setenv("SDFC_CACHE_DIR", str(tmp_path / "cache"))
    calls = _counting_builds(monkeypatch)
    node = sdfc.text("Kiwi", font=str(FONT))
    made = text_row.grid_of(node.param_dict())
    (cached,) = (tmp_path / "cache" / outline_grid.CACHE_KIND).iterdir()
    monkeypatch.setattr(text_row.assets, "_MEMO", type(text_row.assets._MEMO)())  # a new process
    again = text_row.grid_of(node.param_dict())
    assert calls == [len(text_row._layout(node.param_dict())[1].quads)]
    for a, b in zip(_grid_fields(made), _grid_fields(again), strict=True):
        np.testing.assert_array_equal(a, b)
    # Another string is another grid.
    text_row.grid_of(sdfc.text("Kiwis", font=str(FONT)).param_dict())
    assert len(calls) == 2 and cached.is_file()


@pytest.mark.parametrize("damage", ["flip", "truncate", "cell", "empty"])
def test_a_damaged_text_grid_file_is_built_again(tmp_path, monkeypatch, damage):
    monkeypatch.setenv("SDFC_CACHE_DIR", str(tmp_path / "cache"))
    lay = text_row._layout(sdfc.text("Ox", font=str(FONT)).param_dict())[1]
    want = outline_grid.cached_build(lay.quads, lay.is_line)
    (cached,) = (tmp_path / "cache" / outline_grid.CACHE_KIND).iterdir()
    raw = bytearray(cached.read_bytes())
    if damage == "flip":
        raw[-9] ^= 0x10
    elif damage == "truncate":
        raw = raw[:len(raw) * 2 // 3]
    elif damage == "cell":
        raw = raw.replace(b'"cell": ', b'"cell": -', 1)
    else:
        raw = bytearray()
    cached.write_bytes(bytes(raw))
    calls = _counting_builds(monkeypatch)
    got = outline_grid.cached_build(lay.quads, lay.is_line)
    assert len(calls) == 1
    for a, b in zip(_grid_fields(want), _grid_fields(got), strict=True):
        np.testing.assert_array_equal(a, b)
    outline_grid.cached_build(lay.quads, lay.is_line)
    assert len(calls) == 1  # written again whole


TEXT_PROBE = """
import atexit, json, runpy, sys
atexit.register(lambda: print("\\n" + json.dumps("scipy.spatial" in sys.modules)))
sys.argv = ["sdfc", "render", {scene!r}, "-q", "-o", {out!r}]
runpy.run_module("sdfc", run_name="__main__")
"""


def test_a_second_process_renders_a_text_from_the_cached_grid(tmp_path, gl_ready):
    env = dict(os.environ, SDFC_CACHE_DIR=str(tmp_path / "cache"))
    scene = ROOT / "scenes" / "text.json"
    built = []
    for k in range(2):
        out = tmp_path / f"{k}.png"
        done = subprocess.run([sys.executable, "-c", TEXT_PROBE.format(scene=str(scene),
                                                                       out=str(out))],
                              capture_output=True, text=True, env=env, cwd=ROOT, timeout=300)
        assert done.returncode == 0, done.stderr
        built.append(json.loads(done.stdout.strip().splitlines()[-1]))
    assert built == [True, False]  # the k-d tree of the outline only in the first
    assert (tmp_path / "0.png").read_bytes() == (tmp_path / "1.png").read_bytes()
