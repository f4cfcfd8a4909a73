"""Benchmark: a turntable batch against the same number of warm frames.

    python bench/bench_batch.py [--frames 120] [--size 256] [--jobs 1,2]

Renders a FRAMES-frame turntable of scenes/showcase.json at SIZE x SIZE with
`sdfc batch` (a fresh process each: start-up, the one compile, every frame,
the PNG writes and the report included) and compares its wall time with
FRAMES times one warm frame (the median of 5 renders of frame 0 once its
program is compiled, readback included).  Also prints FRAMES warm frames of
the turntable rendered one after the other by the API (each rebuilt from the
scene file, no files written), and the programs each batch compiled.
Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MESA_SHADER_CACHE_DISABLE", "true")  # measure real compiles

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sdfc import gl  # noqa: E402
from sdfc.animation import Animation  # noqa: E402

SHOWCASE = ROOT / "scenes" / "showcase.json"


def turntable(frames: int) -> dict:
    """The showcase with a turntable of one turn over ``frames`` frames at 24 fps."""
    data = json.loads(SHOWCASE.read_text())
    data["camera"]["path"] = {"type": "turntable", "period": frames / 24.0}
    data["animation"] = {"duration": frames / 24.0, "fps": 24}
    return data


def warm_frame(anim: Animation, size: int) -> float:
    scene = anim.frame(0)
    scene.render(size, size)  # compile + first draw
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        scene.render(size, size)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def render_only(anim: Animation, frames: int, size: int) -> float:
    """Seconds to render every frame with a warm program (scenes built beforehand)."""
    scenes = [anim.frame(f) for f in range(frames)]
    total = 0.0
    for scene in scenes:
        t0 = time.perf_counter()
        scene.render(size, size)
        total += time.perf_counter() - t0
    return total


def batch(folder: Path, scene: Path, frames: int, size: int, jobs: int) -> tuple[float, dict]:
    out = folder / f"jobs{jobs}"
    manifest = {"scenes": [str(scene)], "frames": f"0:{frames}", "sizes": [f"{size}x{size}"],
                "output": str(out / "{frame:04d}.png"), "report": str(out / "report.json")}
    path = folder / f"manifest{jobs}.json"
    path.write_text(json.dumps(manifest))
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "sdfc", "batch", str(path), "-q", "--jobs",
                          str(jobs)], cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        raise SystemExit(f"batch failed ({res.returncode}): {res.stderr}")
    return wall, json.loads((out / "report.json").read_text())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=120)
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--jobs", default="1,2", help="worker counts to run the batch with")
    args = parser.parse_args()
    info = gl.info()
    print(f"GL: {info['renderer']} ({info['version']}), {os.cpu_count()} CPUs, "
          f"{args.frames} frames at {args.size}x{args.size}\n")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        scene = folder / "turntable.json"
        data = turntable(args.frames)
        scene.write_text(json.dumps(data))
        anim = Animation(data, str(scene))
        warm = warm_frame(anim, args.size)
        base = args.frames * warm
        same = render_only(anim, args.frames, args.size)
        rows = [("one warm frame (frame 0, median of 5)", warm, "", ""),
                (f"{args.frames} x one warm frame", base, "1.000", ""),
                (f"the {args.frames} frames, each rendered warm (render calls only)", same,
                 f"{same / base:.3f}", "the same work as the batch, without its overhead")]
        for jobs in map(int, args.jobs.split(",")):
            wall, report = batch(folder, scene, args.frames, args.size, jobs)
            s = report["summary"]
            per = {k: statistics.mean(j["timings"][k] for j in report["jobs"]) * 1e3
                   for k in ("load_s", "render_s", "write_s")}
            rows.append((f"`sdfc batch --jobs {jobs}` (fresh process: start-up, compile, "
                         "PNGs, report)", wall, f"{wall / base:.3f} ({wall / same:.3f} vs "
                         "the frames warm)", f"{s['ok']} frames, {s['programs_compiled']} "
                         f"programs compiled; per frame {per['load_s']:.1f} ms scene, "
                         f"{per['render_s']:.0f} ms render, {per['write_s']:.1f} ms PNG"))
    print(f"| run | seconds | vs {args.frames} x one warm frame | notes |")
    print("| --- | ---: | ---: | --- |")
    for name, seconds, ratio, notes in rows:
        print(f"| {name} | {seconds:.2f} | {ratio} | {notes} |", flush=True)


if __name__ == "__main__":
    main()
