"""Benchmark: large smooth unions with and without the acceleration grid.

    python bench/bench_scale.py [--size 256] [--counts 10,100,1000,10000]
                                [--inline-max 1000] [--family spheres|mixed]
    python bench/bench_scale.py --threshold [--size 128] [--counts 8,16,24,32,48,64]
    python bench/bench_scale.py --targets [--size 256] [--rounds 3]

The benchmark's own family (``spheres``): N random spheres, boxes and capsules in a
smooth union (radius 0.05) filling the view; ``mixed``: rounded boxes,
cylinders, elongated cylinders and spheres under rotations and non-uniform
scales, in a quadratic smooth union (the make-up of the Trees scene).  For
each N and strategy (``grid``: the cell lists of sdfc/compiler/accel/build.py; ``inline``:
every child written out, no culling) it prints the grid build time (scene to
SSA, the grid included), the compile time (that, the GLSL text, GL compile and
link with the first 1x1 draw, Mesa's shader cache off), the frame time at
SIZE x SIZE (median of 2 after a warm-up; shadows and AO on), mean field
evaluations per pixel, and the hit-mask agreement of the grid with the inline
render where both ran.

``--threshold`` measures both strategies on the ``mixed`` family for small N
and prints, per N, which costs less for compile + one frame and for frames
alone: the smallest N from which the grid wins both is what
``accel.GROUP_MIN`` should be on this machine.

``--targets`` checks the targets of large scenes on the ``mixed`` family
(every child rotated, a quarter non-uniformly scaled): for 1,000 children the
grid's compile (the scene to the grid and SSA, the GLSL text, GL compile and
link and the first 1x1 draw) and its frame against the frame of the
written-out shader with every number baked in as a constant (``inline=True``,
``accel: inline``), the two frames interleaved ROUNDS times in one process
(one pass, shadows and AO on; the ratio is the median of the rounds'
ratios); for 10,000 the grid's compile.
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
from sdfc.compiler.accel import build as accel  # noqa: E402
from sdfc.compiler.interface import frame_modes  # noqa: E402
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


def mixed(n: int, seed: int = 0) -> sdfc.Scene:
    rng = np.random.default_rng(seed)
    r = 0.6 * 2.0 / n ** (1 / 3)
    kids = []
    for i in range(n):
        node = (sdfc.rounded_box(size=(1.4 * r, r, 1.2 * r), radius=0.2 * r) if i % 4 == 0 else
                sdfc.cylinder(radius=0.4 * r, height=1.5 * r) if i % 4 == 1 else
                sdfc.cylinder(radius=0.3 * r, height=r).elongate(size=(0.6 * r, 0, 0))
                if i % 4 == 2 else
                sdfc.sphere(radius=0.6 * r).scale_xyz(factors=(1.3, 0.7, 1.0)))
        node = node.rotate(tuple(rng.normal(size=3)), float(rng.uniform(0, 180)))
        kids.append(node.translate(tuple(rng.uniform(-2, 2, 3))))
    return sdfc.Scene(sdfc.smooth_union(*kids, radius=0.05, kernel="quadratic"),
                      camera=sdfc.Camera(eye=(0, 2.5, 7.5), fov=45))


FAMILIES = {"spheres": family, "mixed": mixed}


def measure(n: int, accel: str, size: int, make=family) -> dict:
    base = make(n)
    scene = base.replace(settings=base.settings.replace(accel=accel))
    t0 = time.perf_counter()
    groups = len(scene.program.groups)
    build_s = time.perf_counter() - t0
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
    return {"n": n, "accel": accel, "compile_s": compile_s, "build_s": build_s, "groups": groups,
            "frame_s": statistics.median(times), "evals": float(img["evals"].mean()),
            "hit": img["hit"], "bytes": len(source)}


COUNTS = "10,100,1000,10000"


def threshold(counts: list[int], size: int) -> None:
    """Both strategies on the mixed family, interleaved per N."""
    print(f"\nmixed smooth union, {size}x{size}, {gl.context().info['GL_RENDERER']}\n")
    print("| N | inline compile (s) | grid compile (s) | inline frame (s) | grid frame (s) "
          "| grid wins compile + frame | grid wins frame |")
    print("| ---: | ---: | ---: | ---: | ---: | --- | --- |")
    first = None
    for n in counts:
        full = measure(n, "inline", size, mixed)
        grid = measure(n, "grid", size, mixed)
        both = grid["compile_s"] + grid["frame_s"] < full["compile_s"] + full["frame_s"]
        frame = grid["frame_s"] < full["frame_s"]
        if both and frame and first is None:
            first = n
        elif not (both and frame):
            first = None
        print(f"| {n} | {full['compile_s']:.2f} | {grid['compile_s']:.2f} | "
              f"{full['frame_s']:.3f} | {grid['frame_s']:.3f} | {'yes' if both else 'no'} | "
              f"{'yes' if frame else 'no'} |", flush=True)
    print(f"\nthe grid wins from N = {first} on (accel.GROUP_MIN is "
          f"{accel.GROUP_MIN})" if first else "\nthe grid does not win at these N")


_RUNS = iter(range(1 << 30))


def compiled(scene: sdfc.Scene, size: int, baked: bool = False):
    """(compile seconds, frame, program, settings) of ``scene`` as it is
    rendered: with ``baked`` the written-out shader with its numbers as
    constants.  The source is made unique so that no cache answers."""
    opts = scene.settings.replace(width=size, height=size)
    t0 = time.perf_counter()
    frame = scene.frame
    source = glsl.fragment(frame.program, len(frame.lights), frame_modes(opts), inline=baked)
    prog = gl.program(glsl.vertex(), f"{source}\n// run {next(_RUNS)}\n")
    gl._trace(prog, frame, opts.replace(width=1, height=1), False, (0.0, 0.0), None, 0, 1)
    return time.perf_counter() - t0, frame, prog, opts


def _frame(case) -> float:
    _, frame, prog, opts = case
    t0 = time.perf_counter()
    gl._trace(prog, frame, opts, False, (0.0, 0.0), None, 0, opts.height)
    return time.perf_counter() - t0


def targets(size: int, rounds: int) -> None:
    """The large-scene targets (see the module docstring)."""
    def with_accel(n: int, how: str) -> sdfc.Scene:
        base = mixed(n)
        return base.replace(settings=base.settings.replace(accel=how))

    grid = compiled(with_accel(1000, "grid"), size)
    baked = compiled(with_accel(1000, "inline"), size, baked=True)
    _frame(grid), _frame(baked)  # warm-up
    g_times, b_times = [], []
    for _ in range(rounds):
        g_times.append(_frame(grid))
        b_times.append(_frame(baked))
    ratio = statistics.median(g / b for g, b in zip(g_times, b_times, strict=True))
    big = compiled(with_accel(10000, "grid"), size)
    big_frame = _frame(big)
    print(f"\nmixed smooth union (rotated, a quarter non-uniformly scaled), {size}x{size}, "
          f"{gl.context().info['GL_RENDERER']}\n")
    print("| N | shader | compile (s) | frame (s) | grid frame / baked frame | target |")
    print("| ---: | --- | ---: | ---: | ---: | --- |")
    print(f"| 1000 | grid | {grid[0]:.2f} | {statistics.median(g_times):.3f} | {ratio:.3f} | "
          f"frame <= 0.25x: {'met' if ratio <= 0.25 else 'missed'}; compile <= 2 s: "
          f"{'met' if grid[0] <= 2 else 'missed'} |")
    print(f"| 1000 | written out, constants baked | {baked[0]:.2f} | "
          f"{statistics.median(b_times):.3f} | - | - |")
    print(f"| 10000 | grid | {big[0]:.2f} | {big_frame:.3f} | - | compile <= 5 s: "
          f"{'met' if big[0] <= 5 else 'missed'} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--counts", default=COUNTS)
    ap.add_argument("--inline-max", type=int, default=1000)
    ap.add_argument("--family", choices=sorted(FAMILIES), default="spheres")
    ap.add_argument("--threshold", action="store_true",
                    help="compare the strategies on small mixed unions (choosing GROUP_MIN)")
    ap.add_argument("--targets", action="store_true",
                    help="the large-scene targets: 1,000 and 10,000 mixed primitives")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved frames of --targets")
    args = ap.parse_args()
    if args.targets:
        targets(args.size, args.rounds)
        return
    if args.threshold:
        threshold([int(x) for x in args.counts.split(",")] if args.counts != COUNTS
                  else [8, 16, 24, 32, 48, 64], args.size)
        return
    make = FAMILIES[args.family]
    rows = []
    for n in (int(x) for x in args.counts.split(",")):
        grid = measure(n, "grid", args.size, make)
        rows.append(grid)
        print(f"  N={n} grid: {grid['build_s']:.2f} s build, {grid['compile_s']:.2f} s compile, "
              f"{grid['frame_s']:.2f} s frame", flush=True)
        if n <= args.inline_max:
            try:
                full = measure(n, "inline", args.size, make)
            except sdfc.SceneError as exc:  # too large to write out (linearize.MAX_LINES)
                print(f"  N={n} inline: refused ({exc})", flush=True)
                continue
            full["agree"] = grid["agree"] = float(np.mean(full["hit"] == grid["hit"]))
            rows.append(full)
            print(f"  N={n} inline: {full['compile_s']:.2f} s compile, "
                  f"{full['frame_s']:.2f} s frame", flush=True)
    print(f"\nSmooth union of N primitives, {args.size}x{args.size}, "
          f"{gl.context().info['GL_RENDERER']}\n")
    print("| N | strategy | shader bytes | grid build (s) | compile+link (s) | frame (s) "
          "| evals/pixel | hit mask = inline |")
    print("| ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in rows:
        agree = f"{100 * r['agree']:.2f}%" if "agree" in r else "-"
        build = f"{r['build_s']:.2f}" if r["groups"] else "-"
        print(f"| {r['n']} | {r['accel']} | {r['bytes']} | {build} | {r['compile_s']:.2f} | "
              f"{r['frame_s']:.2f} | {r['evals']:.1f} | {agree} |")


if __name__ == "__main__":
    main()
