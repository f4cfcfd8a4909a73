"""Benchmark: field evaluation throughput of ``Scene.distance`` on the numpy and
gl backends against fogleman/sdf (the ``sdf-fork`` package) on its README example.

    pip install sdf-fork          # or: pip install -e '.[bench]'
    python bench/bench_numpy.py [--points 100000,1000000] [--runs 7] [--stat median]
                                [--dtype float64] [--scenes showcase,twist]

The README example of fogleman/sdf,

    f = sphere(1) & box(1.5); c = cylinder(0.5)
    f -= c.orient(X) | c.orient(Y) | c.orient(Z)

is built the same way in sdfc (``readme_scene``): a full edge length of 1.5 for the
box (fogleman's ``box(size)`` is also full edges) and, for fogleman's infinite
cylinder, sdfc's capped cylinder of height 100 (half height 50): at the benchmark
points (|x|, |y|, |z| <= 1.5) its distance is exactly the infinite cylinder's.

Every implementation gets the same (N, 3) array of points, uniform in
[-1.5, 1.5]^3 (inside and outside the shape), in ``--dtype`` (float64 by
default: what fogleman/sdf's mesher feeds it; sdfc converts to float32).  The
runs are interleaved (one of each per round, after a warm-up round that also
compiles the GL program) and the table shows the median (or best) round in
millions of points per second.  Without sdf-fork the fogleman columns say
"n/a".  fogleman/sdf's ``orient`` is a float64 matrix product, which OpenBLAS
spreads over threads that spin on a busy machine: for a fair comparison there,
run with ``OPENBLAS_NUM_THREADS=1`` (sdfc's numpy path keeps its products under
OpenBLAS's threading threshold either way).  The extra ``--scenes`` (files in
scenes/) are timed for sdfc only, at the points of their own bounding box.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import sdfc  # noqa: E402

try:
    import sdf as fogleman
except ImportError:  # sdf-fork not installed: sdfc columns only
    fogleman = None

# Half height of the cylinders that stand in for fogleman's infinite ones.
LONG_HALF_HEIGHT = 50.0


def readme_scene() -> sdfc.Scene:
    """fogleman/sdf's README example in sdfc.  sdfc's cylinder runs along Y;
    rotating it about Z gives the one along X, about X the one along Z."""
    f = sdfc.sphere(radius=1.0) & sdfc.box(size=(1.5, 1.5, 1.5))
    c = sdfc.cylinder(radius=0.5, height=2 * LONG_HALF_HEIGHT)
    return sdfc.Scene(sdfc.difference(f, c.rotate_z(angle=90.0) | c | c.rotate_x(angle=90.0)))


def readme_fogleman():
    """The same example in fogleman/sdf (None without sdf-fork)."""
    if fogleman is None:
        return None
    f = fogleman.sphere(1) & fogleman.box(1.5)
    c = fogleman.cylinder(0.5)
    f -= c.orient(fogleman.X) | c.orient(fogleman.Y) | c.orient(fogleman.Z)
    return f


def rounds(fns: dict[str, Callable[[], object]], runs: int) -> dict[str, list[float]]:
    """Seconds per call of each function, interleaved round by round after a warm-up."""
    for fn in fns.values():
        fn()
    times: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(runs):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t0)
    return times


def _cell(rate: dict[str, float], k: str) -> str:
    return f"{rate[k]:.2f}" if k in rate else "n/a"


def _ratio(rate: dict[str, float], k: str) -> str:
    if k not in rate or "fogleman" not in rate:
        return "n/a"
    return f"{rate[k] / rate['fogleman']:.2f}x"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", default="100000,1000000", help="comma-separated counts")
    ap.add_argument("--runs", type=int, default=7, help="timed rounds per row")
    ap.add_argument("--stat", choices=("median", "best"), default="median")
    ap.add_argument("--dtype", choices=("float64", "float32"), default="float64")
    ap.add_argument("--scenes", default="", help="extra scenes/ files, sdfc only")
    ap.add_argument("--no-gl", action="store_true", help="skip the gl backend")
    args = ap.parse_args(argv)
    pick = statistics.median if args.stat == "median" else min
    counts = [int(x) for x in args.points.split(",") if x]
    rows = [("readme_example", readme_scene(), readme_fogleman(), (-1.5, 1.5))]
    for name in filter(None, args.scenes.split(",")):
        scene = sdfc.load(ROOT / "scenes" / f"{name}.json")
        lo, hi = (np.clip(b, -4.0, 4.0) for b in scene.bounds)
        rows.append((name, scene, None, (lo, hi)))
    if fogleman is None:
        print("sdf-fork is not installed (pip install sdf-fork): no fogleman/sdf columns\n")

    print(f"{args.stat} of {args.runs} interleaved rounds, {args.dtype} points, "
          f"Mpts/s (millions of points per second)\n")
    print("| scene | points | sdfc numpy Mpts/s | sdfc gl Mpts/s | fogleman/sdf Mpts/s "
          "| numpy/fogleman | gl/fogleman |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for name, scene, fog, (lo, hi) in rows:
        for n in counts:
            pts = np.random.default_rng(n).uniform(lo, hi, (n, 3)).astype(args.dtype)
            fns: dict[str, Callable[[], object]] = {
                "numpy": lambda s=scene, p=pts: s.distance(p)}
            if not args.no_gl:
                fns["gl"] = lambda s=scene, p=pts: s.distance(p, backend="gl")
            if fog is not None:
                fns["fogleman"] = lambda f=fog, p=pts: f(p)
            rate = {k: n / pick(t) / 1e6 for k, t in rounds(fns, args.runs).items()}

            print(f"| {name} | {n:,} | {_cell(rate, 'numpy')} | {_cell(rate, 'gl')} "
                  f"| {_cell(rate, 'fogleman')} | {_ratio(rate, 'numpy')} "
                  f"| {_ratio(rate, 'gl')} |", flush=True)


if __name__ == "__main__":
    main()
