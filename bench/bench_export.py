"""Benchmark: size and glslang validation time of the exports of a few scenes.

    python bench/bench_export.py [--repeat 5] [SCENE.json ...]

For scenes/showcase.json (or the scene files given), 1,000 spheres in a union
and 100 copies of one shared subtree, and for every target (glsl, webgl2,
shadertoy, html), prints a Markdown table: the export's size in bytes and
lines, the time sdfc takes to write it, and the time glslangValidator takes to
accept every shader the export holds (the fragment shader and the short vertex
shader; the Shadertoy code inside the stand-in for Shadertoy's wrapper),
median of --repeat runs.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from bench_scenes import sphere_family  # noqa: E402

import sdfc  # noqa: E402
from sdfc.glsl import export, validate  # noqa: E402


def shared_wheels(n: int = 100) -> sdfc.Scene:
    """``n`` copies, in a grid, of one painted subtree of four nodes."""
    wheel = sdfc.union(sdfc.torus(major_radius=0.3, minor_radius=0.08),
                       sdfc.cylinder(radius=0.08, height=0.5).rotate_x(90),
                       sdfc.sphere(radius=0.12), color=(0.8, 0.3, 0.2))
    side = max(1, round(n ** 0.5))
    copies = [wheel.translate((0.8 * (i % side) - 0.4 * side, 0.0, 0.8 * (i // side) - 0.4 * side))
              for i in range(n)]
    return sdfc.Scene(sdfc.union(*copies),
                      camera=sdfc.Camera(eye=(0, 6, 7), target=(0, 0, 0), fov=50))


def measure(name: str, scene: sdfc.Scene, target: str, repeat: int) -> dict:
    fresh = sdfc.Scene(scene.root, scene.camera, scene.lights, scene.background, scene.settings)
    t0 = time.perf_counter()
    text = export.compile(fresh, target)
    t_export = time.perf_counter() - t0
    shaders = export.shaders(fresh, target)
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for stage, source in shaders:
            validate.validate(source, stage)
        runs.append(time.perf_counter() - t0)
    return {"scene": name, "target": target, "bytes": len(text.encode()),
            "lines": text.count("\n") + 1, "export_ms": t_export * 1e3,
            "glslang_ms": statistics.median(runs) * 1e3}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="*", help="scene files (default: scenes/showcase.json)")
    parser.add_argument("--repeat", type=int, default=5, help="glslang runs per export")
    args = parser.parse_args()
    if validate.glslang_path() is None:
        sys.exit(f"bench_export: {validate.INSTALL_HINT}")
    scenes = [(Path(p).name, sdfc.load(p)) for p in
              (args.scenes or [str(ROOT / "scenes" / "showcase.json")])]
    scenes += [("1,000 spheres", sphere_family(1000)), ("100 shared subtrees", shared_wheels())]
    rows = [measure(name, scene, target, args.repeat) for name, scene in scenes
            for target in export.TARGETS]
    print("| scene | target | bytes | lines | export (ms) | glslang (ms) |")
    print("| --- | --- | ---: | ---: | ---: | ---: |")
    for r in rows:
        print(f"| {r['scene']} | {r['target']} | {r['bytes']:,} | {r['lines']:,} | "
              f"{r['export_ms']:.1f} | {r['glslang_ms']:.0f} |")


if __name__ == "__main__":
    main()
