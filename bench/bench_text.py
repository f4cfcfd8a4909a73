"""Benchmark: the text row's cost for 4 glyphs against 40.

    python bench/bench_text.py [--size 320] [--points 100000] [--repeats 5]

For a string of 4 glyphs and one of 40 (scenes/assets/DejaVuSans-ASCII.ttf,
extruded 0.3 deep), prints two Markdown tables.  The first: the time to lay
the string out and build its cell grid (fontTools' outlines read afresh), the
grid's cells, its numbers (vec4s) and its lists' mean and largest length, the
scene's GLSL and GL compile time (Mesa's shader cache disabled, the first 1x1
draw included).  The second: the frame time at SIZE x SIZE/2 with the camera
on the first four glyphs (the same picture for both strings: what the string's
length costs a pixel) and framing the whole string, and the field's
evaluation at POINTS points in the text's box on the GPU and in numpy
(float32, on sdfc's numpy threads), medians of --repeats after a warm-up.
``--quick``: 160 x 80, 20,000 points, one repeat.
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("MESA_SHADER_CACHE_DISABLE", "true")  # measure real compiles

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import benchdata  # noqa: E402
import numpy as np  # noqa: E402

import sdfc  # noqa: E402
from sdfc.core import fonts, outline_grid, threads  # noqa: E402
from sdfc.gl import runner as gl  # noqa: E402
from sdfc.glsl import codegen as glsl  # noqa: E402

FONT = ROOT / "scenes" / "assets" / "DejaVuSans-ASCII.ttf"
STRINGS = ("Wave", "TheQuickBrownFoxJumpsOverTheLazyDog12345")
DEPTH = 0.3


def scene(string: str, whole: bool) -> sdfc.Scene:
    """The extruded string from x = 0 on its baseline; the camera on its first
    four glyphs, or (``whole``) on all of it."""
    node = sdfc.text(string, font=str(FONT), align="left").extrude(height=DEPTH)
    lo, hi = sdfc.Scene(node).bounds
    first = fonts.layout(fonts.read(str(FONT)), string[:4], "left").ink
    x0, x1 = (lo[0], hi[0]) if whole else (first[0], first[2])
    cx, cy = (x0 + x1) / 2, (lo[1] + hi[1]) / 2
    reach = 0.62 * (x1 - x0)  # the width fills the view at 90 degrees across
    camera = sdfc.Camera(eye=(cx, cy + 0.2 * reach, reach * 1.2 + DEPTH), target=(cx, cy, 0),
                         fov=45)
    return sdfc.Scene(node, camera=camera)


def build_time(string: str, repeats: int) -> tuple[float, outline_grid.Grid]:
    """The layout and the grid made afresh (the font's glyph and layout caches
    emptied), median seconds, and the grid."""
    font = fonts.read(str(FONT))
    runs, grid = [], None
    for _ in range(repeats):
        font.glyphs.clear()
        font.layouts.clear()
        t0 = time.perf_counter()
        lay = fonts.layout(font, string)
        grid = outline_grid.build(lay.quads, lay.is_line)
        runs.append(time.perf_counter() - t0)
    return statistics.median(runs), grid


def compile_times(sc: sdfc.Scene) -> tuple[float, float]:
    fresh = sdfc.Scene(sc.root, sc.camera, sc.lights, sc.background, sc.settings)
    t0 = time.perf_counter()
    source = fresh.compile()
    t_glsl = time.perf_counter() - t0
    t0 = time.perf_counter()
    gl.program(glsl.vertex(), source)
    fresh.render(1, 1)
    return t_glsl, time.perf_counter() - t0


def median_time(run, repeats: int) -> float:
    run()  # warm-up
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run()
        out.append(time.perf_counter() - t0)
    return statistics.median(out)


BUILD_COLUMNS = [("glyphs", ","), ("segments", ","), ("layout + grid (ms)", ".0f"),
                 ("cells", ","), ("vec4s", ","), ("mean list", ".1f"), ("longest list", ","),
                 ("GLSL (ms)", ".0f"), ("GL compile (ms)", ".0f")]
RUN_COLUMNS = [("glyphs", ","), ("frame, first 4 glyphs (ms)", ".1f"),
               ("frame, whole string (ms)", ".1f"), ("GPU field (ms)", ".1f"),
               ("numpy field (ms)", ".0f")]


def figures(size: int, points: int, repeats: int) -> benchdata.Result:
    build = benchdata.Table("build", f"Layout, grid and compile of 4 and 40 glyphs "
                            f"(median of {repeats})", BUILD_COLUMNS)
    run = benchdata.Table("run", f"Frames at {size} x {size // 2} and the field at {points:,} "
                          f"points (median of {repeats})", RUN_COLUMNS)
    for string in STRINGS:
        glyphs = sum(not c.isspace() for c in string)
        t_build, grid = build_time(string, repeats)
        near, whole = scene(string, False), scene(string, True)
        t_glsl, t_link = compile_times(near)
        lay = fonts.layout(fonts.read(str(FONT)), string)
        segments = len(lay.quads)
        build.add(glyphs, segments, t_build * 1e3, len(grid.candidates), grid.rows.shape[0],
                  float(grid.candidates.mean()), int(grid.candidates.max()), t_glsl * 1e3,
                  t_link * 1e3)
        f_near = median_time(lambda s=near: s.render(size, size // 2), repeats)
        f_whole = median_time(lambda s=whole: s.render(size, size // 2), repeats)
        lo, hi = near.bounds
        pts = np.random.default_rng(0).uniform(lo, hi, (points, 3)).astype(np.float32)
        t_gpu = median_time(lambda s=near, p=pts: s.evaluate(p, backend="gl"), repeats)
        t_np = median_time(lambda s=near, p=pts: s.evaluate(p, backend="numpy"), repeats)
        run.add(glyphs, f_near * 1e3, f_whole * 1e3, t_gpu * 1e3, t_np * 1e3)
    run.notes.append("The first-four-glyphs frames draw the same picture for both strings: "
                     "a pixel's cost does not grow with the string's length.")
    return benchdata.Result([build, run], params={"size": size, "points": points,
                                                  "repeats": repeats, "strings": STRINGS,
                                                  "numpy_threads": threads.threads()})


def main(argv: list[str] | None = None) -> None:
    ap = benchdata.parser(__doc__, repeats=5, quick_repeats=1)
    ap.add_argument("--size", type=int, default=None, help="frame width (default 320)")
    ap.add_argument("--points", type=int, default=None,
                    help="points of the field's evaluation (default 100,000)")
    benchdata.main(ap, lambda args: figures(
        int(benchdata.pick(args.size, args, 320, 160)),
        int(benchdata.pick(args.points, args, 100_000, 20_000)), benchdata.repeats(args)),
        argv)


if __name__ == "__main__":
    main()
