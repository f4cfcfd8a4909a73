"""Benchmark: where the time of one ``sdfc render`` goes.

    python bench/bench_cli.py [--scene scenes/showcase.json] [--size 640x480] [--repeats 3]

Runs ``sdfc render SCENE --size WxH -o OUT.png -q`` as a whole process (median
wall time of REPEATS runs, Mesa's shader cache off as on a fresh machine), then
the same work stage by stage in one fresh process: Python start and import of
sdfc, the EGL context, loading and compiling the scene to GLSL, the GL compile
and link (with the first 1x1 draw, where Mesa compiles), the draw, the readback
of the colour and statistics layers (the command reads no geometry), and the
PNG encode.  Prints a table of each stage.
``--quick``: 320x240, one run each.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import benchdata  # noqa: E402

from sdfc.frontend.settings import parse_size  # noqa: E402

# The stages, timed in a child process so that imports are cold.
STAGES = r"""
import json, sys, time
t = [time.perf_counter()]
import numpy as np
import moderngl
import sdfc
from sdfc.core import outputs
from sdfc.gl import runner as gl
from sdfc.glsl import codegen as glsl
from sdfc.compiler.interface import frame_modes, frame_uniforms, images
t.append(time.perf_counter())
ctx = gl.context()
t.append(time.perf_counter())
scene = sdfc.load(sys.argv[1])
w, h = int(sys.argv[2]), int(sys.argv[3])
opts = scene.settings.replace(width=w, height=h)
source = glsl.fragment(scene.program, len(scene.lights), frame_modes(opts))
t.append(time.perf_counter())
prog = gl.program(glsl.vertex(), source)
one = opts.replace(width=1, height=1)
gl._trace(prog, scene, one, False, (0.0, 0.0), None, 0, 1)
t.append(time.perf_counter())
gl._set_uniforms(prog, frame_uniforms(scene, opts))
gl._bind_table(ctx, prog, scene.program)
tex = [ctx.texture((w, h), 4, dtype="f4") for _ in range(3)]
fbo = ctx.framebuffer(color_attachments=tex)
vao = ctx.vertex_array(prog, [])
fbo.use()
ctx.viewport = (0, 0, w, h)
vao.render(moderngl.TRIANGLES, vertices=3)
ctx.finish()
t.append(time.perf_counter())
color, stats = (np.frombuffer(fbo.read(components=4, attachment=i, dtype="f4"),
                              dtype=np.float32).reshape(h, w, 4)[::-1] for i in (0, 2))
image = images(color, None, stats)  # what the command reads back: no geometry
t.append(time.perf_counter())
data = outputs.png(image["color"])
t.append(time.perf_counter())
print(json.dumps([b - a for a, b in zip(t, t[1:])]))
"""

NAMES = ("import (numpy, moderngl, sdfc)", "EGL context", "load + compile to GLSL",
         "GL compile + link (first 1x1 draw)", "draw", "readback", "PNG encode")


def figures(scene: str, size: str, repeats: int) -> benchdata.Result:
    """The whole process's wall time and the stages' seconds (medians)."""
    w, h = (str(side) for side in parse_size(size))
    env = dict(os.environ, MESA_SHADER_CACHE_DISABLE="true",
               PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    walls = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeats):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "sdfc", "render", scene, "--size",
                            size, "-o", str(Path(tmp) / "out.png"), "-q"],
                           check=True, env=env)
            walls.append(time.perf_counter() - t0)
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = subprocess.run([sys.executable, "-c", STAGES, scene, w, h], check=True,
                             env=env, capture_output=True, text=True).stdout
        total = time.perf_counter() - t0
        stages = json.loads(out.strip().splitlines()[-1])
        runs.append([total - sum(stages)] + stages)
    med = [statistics.median(col) for col in zip(*runs, strict=True)]
    table = benchdata.Table(
        "stages", f"`sdfc render {Path(scene).name} --size {size}`, Mesa's shader cache off: "
        f"the whole process and its stages, each in a fresh process (median of {repeats})",
        [("stage", ""), ("seconds", ".3f")])
    table.add("whole process (`sdfc render`)", statistics.median(walls))
    for name, sec in zip(("Python start and exit",) + NAMES, med, strict=True):
        table.add(name, sec)
    return benchdata.Result([table], params={"scene": Path(scene).name, "size": size,
                                             "repeats": repeats})


def main(argv: list[str] | None = None) -> None:
    ap = benchdata.parser(__doc__, repeats=3, quick_repeats=1)
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "showcase.json"))
    ap.add_argument("--size", default=None, help="WxH (default 640x480, 320x240 with --quick)")
    benchdata.main(ap, lambda args: figures(
        args.scene, benchdata.pick(args.size, args, "640x480", "320x240"),
        benchdata.repeats(args)), argv)


if __name__ == "__main__":
    main()
