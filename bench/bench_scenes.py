"""Benchmark: compile and frame times of every scene in scenes/ and of N spheres.

    python bench/bench_scenes.py [--size 512] [--spheres 10,100,1000]

Prints a Markdown table: scene-to-GLSL time (lower + linearize + render),
GL compile+link time (Mesa's shader cache disabled, first 1x1 draw included),
frame time at SIZE x SIZE (median of 3 after a warm-up, readback included) and
mean steps per pixel.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("MESA_SHADER_CACHE_DISABLE", "true")  # measure real compiles

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

import sdfc  # noqa: E402
from sdfc.gl import runner as gl  # noqa: E402
from sdfc.glsl import codegen as glsl  # noqa: E402


def sphere_family(n: int, seed: int = 0) -> sdfc.Scene:
    """N random spheres in a plain union, filling the view."""
    rng = np.random.default_rng(seed)
    spread = 2.0
    radius = 0.6 * spread / max(n, 1) ** (1 / 3)
    nodes = [sdfc.sphere(radius=float(radius * rng.uniform(0.6, 1.0)))
             .translate(tuple(rng.uniform(-spread, spread, 3))) for _ in range(n)]
    root = nodes[0] if n == 1 else sdfc.union(*nodes)
    return sdfc.Scene(root, camera=sdfc.Camera(eye=(0, 2.5, 7.5), target=(0, 0, 0), fov=45))


def measure(name: str, scene: sdfc.Scene, size: int) -> dict:
    t0 = time.perf_counter()
    fresh = sdfc.Scene(scene.root, scene.camera, scene.lights, scene.background, scene.settings)
    source = fresh.compile()
    t_glsl = time.perf_counter() - t0
    # Mesa compiles the machine code at the first draw, not at link time:
    # a 1x1 frame is part of "compile+link".
    t0 = time.perf_counter()
    gl.program(glsl.vertex(), source)
    fresh.render(1, 1)
    t_link = time.perf_counter() - t0
    fresh.render(size, size)  # warm-up
    frames = []
    for _ in range(3):
        t0 = time.perf_counter()
        img = fresh.render(size, size)
        frames.append(time.perf_counter() - t0)
    return {"scene": name, "glsl_ms": t_glsl * 1e3, "link_s": t_link,
            "frame_s": statistics.median(frames), "steps": float(img["steps"].mean()),
            "lines": source.count("\n")}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--spheres", default="10,100,1000")
    parser.add_argument("--scenes", default=str(ROOT / "scenes"))
    args = parser.parse_args()
    info = gl.info()
    print(f"GL: {info['renderer']} ({info['version']}), {os.cpu_count()} CPUs, "
          f"{args.size}x{args.size}\n")
    print("| scene | GLSL lines | scene to GLSL (ms) | compile+link (s) | frame (s) | "
          "steps/pixel |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    rows = [(p.stem, sdfc.load(p)) for p in sorted(Path(args.scenes).glob("*.json"))]
    rows += [(f"{n} spheres", sphere_family(n)) for n in map(int, args.spheres.split(","))]
    for name, scene in rows:
        r = measure(name, scene, args.size)
        print(f"| {r['scene']} | {r['lines']} | {r['glsl_ms']:.1f} | {r['link_s']:.2f} | "
              f"{r['frame_s']:.3f} | {r['steps']:.1f} |", flush=True)


if __name__ == "__main__":
    main()
