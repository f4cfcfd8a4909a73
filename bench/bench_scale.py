"""Benchmark: large smooth unions with and without the acceleration grid.

    python bench/bench_scale.py [--size 256] [--counts 10,100,1000,10000]
                                [--inline-max 1000]

The family of issue 7: N random spheres, boxes and capsules in a smooth union
(radius 0.05) filling the view.  For each N and strategy (``grid``: the cell
lists of sdfc/compiler/accel.py; ``inline``: every child written out, no culling) it
prints the compile time (scene to GLSL, grid build included, plus GL compile
and link with the first 1x1 draw, Mesa's shader cache off), the frame time at
SIZE x SIZE (median of 2 after a warm-up; shadows and AO on), mean field
evaluations per pixel, and the hit-mask agreement of the grid with the inline
render where both ran.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("MESA_SHADER_CACHE_DISABLE", "true")

import numpy as np  # noqa: E402
from suite import ROOT  # noqa: E402,F401  (puts the checkout on sys.path)

import sdfc  # noqa: E402
from sdfc.gl import runner as gl  # noqa: E402
from sdfc.glsl import codegen as glsl  # noqa: E402


def family(n: int, seed: int = 0) -> sdfc.Scene:
    rng = np.random.default_rng(seed)
    r = 0.6 * 2.0 / n ** (1 / 3)
    kids = []
    for i in range(n):
        node = (sdfc.sphere(radius=r) if i % 3 == 0 else
                sdfc.box(size=(1.4 * r, r, 1.2 * r)) if i % 3 == 1 else
                sdfc.capsule(a=(0, 0, 0), b=(r, 0.5 * r, 0), radius=0.4 * r))
        kids.append(node.translate(tuple(rng.uniform(-2, 2, 3))))
    return sdfc.Scene(sdfc.smooth_union(*kids, radius=0.05),
                      camera=sdfc.Camera(eye=(0, 2.5, 7.5), fov=45))


def measure(n: int, accel: str, size: int) -> dict:
    base = family(n)
    scene = base.replace(settings=base.settings.replace(accel=accel))
    t0 = time.perf_counter()
    source = scene.compile()
    gl.program(glsl.vertex(), source)
    scene.render(1, 1)
    compile_s = time.perf_counter() - t0
    scene.render(size, size)
    times = []
    for _ in range(2):
        t0 = time.perf_counter()
        img = scene.render(size, size)
        times.append(time.perf_counter() - t0)
    return {"n": n, "accel": accel, "compile_s": compile_s,
            "frame_s": statistics.median(times), "evals": float(img["evals"].mean()),
            "hit": img["hit"], "bytes": len(source)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--counts", default="10,100,1000,10000")
    ap.add_argument("--inline-max", type=int, default=1000)
    args = ap.parse_args()
    rows = []
    for n in (int(x) for x in args.counts.split(",")):
        grid = measure(n, "grid", args.size)
        rows.append(grid)
        print(f"  N={n} grid: {grid['compile_s']:.2f} s compile, {grid['frame_s']:.2f} s frame",
              flush=True)
        if n <= args.inline_max:
            full = measure(n, "inline", args.size)
            full["agree"] = grid["agree"] = float(np.mean(full["hit"] == grid["hit"]))
            rows.append(full)
            print(f"  N={n} inline: {full['compile_s']:.2f} s compile, "
                  f"{full['frame_s']:.2f} s frame", flush=True)
    print(f"\nSmooth union of N primitives, {args.size}x{args.size}, "
          f"{gl.context().info['GL_RENDERER']}\n")
    print("| N | strategy | shader bytes | compile+link (s) | frame (s) | evals/pixel "
          "| hit mask = inline |")
    print("| ---: | --- | ---: | ---: | ---: | ---: | ---: |")
    for r in rows:
        agree = f"{100 * r['agree']:.2f}%" if "agree" in r else "-"
        print(f"| {r['n']} | {r['accel']} | {r['bytes']} | {r['compile_s']:.2f} | "
              f"{r['frame_s']:.2f} | {r['evals']:.1f} | {agree} |")


if __name__ == "__main__":
    main()
