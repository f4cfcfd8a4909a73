"""Benchmark: the tracer's two structures by the size of the scene function.

    python bench/bench_structure.py [--counts 10,30,100,300,1000] [--size 160]
                                    [--loops-max 300]

sdfc writes the tracer as a loop per phase (``loops``, shaders/trace.frag:
the scene inlined at each phase's call site) or as one loop with a single
call site (``compact``, shaders/trace_compact.frag), and picks by the number
of lines of the scene's functions (``sdfc.glsl.codegen.COMPACT_SIZE``).  For the
showcase and for smooth unions of N primitives written out line by line
(``accel: inline``, the family of bench_scale.py), this prints the lines of
the scene function, then per structure the compile time (GLSL text, GL compile
and link and the first 1x1 draw, Mesa's shader cache off) and the frame time at
SIZE x SIZE (median of 3 after a warm-up), and which structure the rule picks.
With ``--all-scenes`` a second table gives the compile time of every scene in
scenes/ under both structures (the loop-per-phase one must not compile slower
on them).  With ``--probes`` (alone: ``--counts ""``), a table of the two ways
the loop-per-phase structure shades the hit, a loop per phase
(shaders/hit_phases.glsl) against one loop of probes (hit_probes.glsl, which
the rule gives scene functions of ``PROBE_SIZE`` or more), on scenes on both
sides of the rule: compile and frame time, the median over ``--rounds``
rounds that alternate which goes first, and whether the pictures are the same
bit for bit.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

os.environ.setdefault("MESA_SHADER_CACHE_DISABLE", "true")

from bench_scale import family  # noqa: E402
from suite import ROOT  # noqa: E402

import sdfc  # noqa: E402

_RUNS = iter(range(1 << 30))


def _fresh(source: str) -> str:
    """``source`` made unique by a comment, so that the GL runner's program
    cache (by source) never answers for the driver."""
    return f"{source}\n// run {next(_RUNS)}\n"

from sdfc.compiler.interface import frame_modes  # noqa: E402
from sdfc.gl import runner as gl  # noqa: E402
from sdfc.glsl import codegen as glsl  # noqa: E402


def measure(scene: sdfc.Scene, structure: str, size: int) -> tuple[float, float]:
    """(compile seconds, frame seconds) of ``scene`` with the tracer ``structure``."""
    opts = scene.settings.replace(width=size, height=size)
    t0 = time.perf_counter()
    source = glsl.fragment(scene.program, len(scene.lights), frame_modes(opts),
                           structure=structure)
    prog = gl.program(glsl.vertex(), _fresh(source))
    one = opts.replace(width=1, height=1)
    gl._trace(prog, scene, one, False, (0.0, 0.0), None, 0, 1)
    compile_s = time.perf_counter() - t0
    times = []
    for _ in range(4):
        t0 = time.perf_counter()
        gl._trace(prog, scene, opts, False, (0.0, 0.0), None, 0, size)
        times.append(time.perf_counter() - t0)
    return compile_s, statistics.median(times[1:])


def _probes_measure(scene: sdfc.Scene, probes: bool, size: int
                    ) -> tuple[float, float, dict]:
    """(compile s, frame s, images) with the hit shaded by probes or by phases."""
    keep = glsl.PROBE_SIZE
    glsl.PROBE_SIZE = 0 if probes else 1 << 62
    try:
        opts = scene.settings.replace(width=size, height=size)
        t0 = time.perf_counter()
        source = glsl.fragment(scene.program, len(scene.lights), frame_modes(opts))
        prog = gl.program(glsl.vertex(), _fresh(source))
        gl._trace(prog, scene, opts.replace(width=1, height=1), False, (0.0, 0.0), None, 0, 1)
        compile_s = time.perf_counter() - t0
        times, images = [], {}
        for _ in range(4):
            t0 = time.perf_counter()
            images = gl._trace(prog, scene, opts, False, (0.0, 0.0), None, 0, size)
            times.append(time.perf_counter() - t0)
        return compile_s, statistics.median(times[1:]), images
    finally:
        glsl.PROBE_SIZE = keep


PROBE_SCENES = ("twisted_column", "showcase", "displace", "colonnade", "noisy_rock",
                "warp_noise")


def probes_table(size: int, rounds: int) -> None:
    """Phases against probes on PROBE_SCENES (see the module's text)."""
    print(f"| scene | size | phases compile s | probes compile s | phases frame ms "
          f"| probes frame ms | probes / phases frame | same pictures | rule picks "
          f"(PROBE_SIZE {glsl.PROBE_SIZE}) |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | --- | --- |")
    for name in PROBE_SCENES:
        scene = sdfc.load(ROOT / "scenes" / f"{name}.json")
        runs: dict[bool, list] = {False: [], True: []}
        for r in range(rounds):
            for probes in ((False, True) if r % 2 == 0 else (True, False)):
                runs[probes].append(_probes_measure(scene, probes, size))
        same = all(np.array_equal(runs[False][-1][2][k], runs[True][-1][2][k], equal_nan=True)
                   for k in ("color", "t", "evals"))
        c = {k: statistics.median(x[0] for x in v) for k, v in runs.items()}
        f = {k: statistics.median(x[1] for x in v) for k, v in runs.items()}
        picks = "probes" if glsl.probes_for(scene.program, "glsl") else "phases"
        print(f"| {name} | {glsl.scene_size(scene.program)} | {c[False]:.2f} | {c[True]:.2f} "
              f"| {1000 * f[False]:.0f} | {1000 * f[True]:.0f} | {f[True] / f[False]:.2f} "
              f"| {'yes' if same else 'no'} | {picks} |", flush=True)
    print()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--counts", default="10,30,100,300,1000")
    ap.add_argument("--size", type=int, default=160)
    ap.add_argument("--loops-max", type=int, default=300,
                    help="largest N compiled with the loop-per-phase structure")
    ap.add_argument("--all-scenes", action="store_true",
                    help="also compile every scene in scenes/ with both structures")
    ap.add_argument("--probes", action="store_true",
                    help="also compare the hit's shading by phases and by probes")
    ap.add_argument("--rounds", type=int, default=3, help="rounds of --probes")
    args = ap.parse_args()
    if args.probes:
        probes_table(args.size, args.rounds)
    if args.all_scenes:
        compile_table(args.size)
    if not args.counts:
        return
    cases = [("showcase", sdfc.load(ROOT / "scenes" / "showcase.json"), 0)]
    for n in (int(x) for x in args.counts.split(",")):
        base = family(n)
        cases.append((f"smooth union of {n}, inline",
                      base.replace(settings=base.settings.replace(accel="inline")), n))
    print(f"| scene | size | loops compile s | loops frame ms | compact compile s "
          f"| compact frame ms | rule picks (COMPACT_SIZE {glsl.COMPACT_SIZE}) |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | --- |")
    for name, scene, n in cases:
        lines = glsl.scene_size(scene.program)
        cells = []
        for structure in glsl.STRUCTURES:
            if structure == "loops" and n > args.loops_max:
                cells += ["-", "-"]
                continue
            c, f = measure(scene, structure, args.size)
            cells += [f"{c:.2f}", f"{1000 * f:.0f}"]
        print(f"| {name} | {lines} | {' | '.join(cells)} | "
              f"{glsl.structure_for(scene.program)} |", flush=True)


def compile_table(size: int) -> None:
    """Compile times of every scene in scenes/ under both structures, and of
    the one the rule picks against the compact one (the only structure before
    the loop-per-phase one)."""
    print("| scene | size | loops compile s | compact compile s | rule picks | picked / compact |")
    print("| --- | ---: | ---: | ---: | --- | ---: |")
    totals = {s: 0.0 for s in (*glsl.STRUCTURES, "picked")}
    for path in sorted((ROOT / "scenes").glob("*.json")):
        scene = sdfc.load(path)
        times = {}
        for structure in glsl.STRUCTURES:
            opts = scene.settings.replace(width=1, height=1)
            t0 = time.perf_counter()
            source = glsl.fragment(scene.program, len(scene.lights), frame_modes(opts),
                                   structure=structure)
            prog = gl.program(glsl.vertex(), _fresh(source))
            gl._trace(prog, scene, opts, False, (0.0, 0.0), None, 0, 1)
            times[structure] = time.perf_counter() - t0
            totals[structure] += times[structure]
        picked = glsl.structure_for(scene.program)
        totals["picked"] += times[picked]
        print(f"| {path.stem} | {glsl.scene_size(scene.program)} | {times['loops']:.2f} | "
              f"{times['compact']:.2f} | {picked} | {times[picked] / times['compact']:.2f} |",
              flush=True)
    print(f"| all | | {totals['loops']:.1f} | {totals['compact']:.1f} | | "
          f"{totals['picked'] / totals['compact']:.2f} |\n")


if __name__ == "__main__":
    main()
