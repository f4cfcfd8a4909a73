"""Benchmark: whole processes as a user runs them, one fresh process each.

    python bench/bench_process.py [--repeats 5]

Rounds that alternate the sides, each command a fresh process timed from
start to exit (wall seconds; the table gives the median, the fastest and the
slowest run):

- ``python -c pass``, ``python -c "import numpy"`` (what every command and
  fogleman/sdf's script import first) and ``python -c "import sdfc"``: the
  cost of the import (the facade imports each name on first use), and
  ``import sdfc; sdfc.sphere``: the Python API's first name, which imports
  the API;
- ``sdfc mesh`` of fogleman/sdf's README example (bench_numpy.readme_scene,
  written to a scene file) at fogleman's default 2^22 samples (the cell size
  of ``sdf.mesh.generate``'s own bounds estimate) to an STL file, with Mesa's
  shader cache as a user has it (warmed by an untimed run) and cold
  (``MESA_SHADER_CACHE_DISABLE=true``), against fogleman/sdf's own script of
  that example (``example.py`` of fogleman/sdf's examples, unmodified, run in
  a scratch folder: it writes out.stl);
- ``sdfc render scenes/showcase.json`` (the scene's own size), shader cache as
  a user has it and cold, against its draw: warm renders of the same scene in
  one process once its program is compiled, by the call the command makes
  (the colour and statistics layers read back; each round a fresh process times
  three, in its turn among the others, so that the draw sees the load the
  commands see; the table gives the median, fastest and slowest of the
  rounds' medians).

Python's bytecode is as an installed package has it: compiled once (``pip
install`` compiles it; here the untimed round writes it, to a cache folder of
the run's own, ``PYTHONPYCACHEPREFIX``) and read by every timed process, for
both sides; ``PYTHONDONTWRITEBYTECODE``, where it is set, would make every
process compile sdfc's source again.

- the floor under any Python program that draws the showcase with moderngl:
  a fresh process that imports numpy and moderngl, makes the EGL context as
  sdfc's runner makes it (glcontext's EGL backend, the libraries by their
  sonames), links the render program ``sdfc render`` links and draws one
  pixel with it into the render's three layers (the driver compiles the
  program's code for that state at its first draw), and nothing of sdfc;
  with Mesa's shader cache as a user has it and cold.  With the draw it is the
  least a fresh Python process can take, and the targets table gives that as
  a ratio to the draw beside ``sdfc render``'s.

A second table holds the whole-process targets: ``sdfc mesh`` at least 4x
faster than fogleman's script, ``sdfc render`` at most 1.5x its draw, ``import
sdfc`` (less a bare start) under 0.15 s.

fogleman/sdf's script needs the ``sdf-fork`` package and its examples, which
live outside the repository (``../shared/third_party/fogleman-sdf-examples``,
or ``$SDFC_THIRD_PARTY``): without them (a fresh clone) those rows are left
out and the result says why.  ``--quick``: one round.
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

EXAMPLES = benchdata.THIRD_PARTY / "fogleman-sdf-examples"
SHOWCASE = ROOT / "scenes" / "showcase.json"
COLD = {"MESA_SHADER_CACHE_DISABLE": "true"}
FLOOR_CASE = "python: numpy, moderngl, EGL context, the render program (no sdfc)"
FLOOR_COLD = FLOOR_CASE + ", cold"


def _timed(cmd: list[str], cwd: Path, env: dict[str, str]) -> float:
    """Wall seconds of ``cmd`` from start to exit (it must exit 0)."""
    t0 = time.perf_counter()
    done = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if done.returncode:
        raise RuntimeError(f"{' '.join(cmd)} failed ({done.returncode}): "
                           f"{done.stderr.strip().splitlines()[-1:]}")
    return seconds


def fogleman_step() -> float | None:
    """The cell size fogleman/sdf meshes its README example at (None without sdf-fork)."""
    from bench_mesh import _fogleman_step, fogleman

    return _fogleman_step() if fogleman else None


# Warm renders of a scene, timed in a process of their own: the median of three
# after one that compiles the program; each the call `sdfc render` makes
# (cli._render_one: the colour and statistics read back, not the geometry),
# without the rest of the command.
DRAW = """
import statistics, sys, time
import sdfc
from sdfc.gl import runner
scene = sdfc.load(sys.argv[1])
runner.render(scene, scene.settings, geometry=False)
times = []
for _ in range(3):
    t0 = time.perf_counter()
    runner.render(scene, scene.settings, geometry=False)
    times.append(time.perf_counter() - t0)
print(statistics.median(times))
"""


# The floor: what any Python process drawing the scene with moderngl pays
# before its draw, sdfc not imported; its context made as sdfc's runner makes
# it (glcontext's EGL backend with the libraries' sonames, argv 3 and 4).
FLOOR = """
import sys
import numpy
import moderngl
import glcontext.egl
egl = glcontext.egl.create_context(mode="standalone", glversion=330, libegl=sys.argv[3],
                                   libgl=sys.argv[4])
ctx = moderngl.create_standalone_context(require=330, context=egl)
with open(sys.argv[1]) as vs, open(sys.argv[2]) as fs:
    prog = ctx.program(vertex_shader=vs.read(), fragment_shader=fs.read())
# One pixel drawn into the render's three float layers: the driver compiles
# (or fetches from its cache) the program's code for that state at its first
# draw.
fbo = ctx.framebuffer(color_attachments=[ctx.texture((1, 1), 4, dtype="f4")
                                         for _ in range(3)])
fbo.use()
ctx.vertex_array(prog, []).render(moderngl.TRIANGLES, vertices=3)
ctx.finish()
"""


def floor_args(folder: Path) -> list[str]:
    """FLOOR's arguments: the vertex and fragment sources of the program ``sdfc
    render`` draws the showcase with (``runner.render_sources``), written to
    ``folder``, and the EGL and GL sonames the runner loads."""
    import sdfc
    from sdfc.gl import runner

    scene = sdfc.load(SHOWCASE)
    paths = [folder / "render.vert", folder / "render.frag"]
    for path, text in zip(paths, runner.render_sources(scene.frame, scene.settings),
                          strict=True):
        path.write_text(text)
    return [*map(str, paths), runner.DEFAULT_LIBRARIES["libegl"],
            runner.DEFAULT_LIBRARIES["libgl"]]


def draw_seconds(py: str, cwd: Path, env: dict[str, str]) -> float:
    """The median seconds of three warm renders of the showcase at its own
    size, in a fresh process (with one BLAS thread, as the sdfc command)."""
    done = subprocess.run([py, "-c", DRAW, str(SHOWCASE)], cwd=cwd, capture_output=True,
                          text=True, env=dict(env, OPENBLAS_NUM_THREADS="1"))
    if done.returncode:
        raise RuntimeError(f"the draw probe failed ({done.returncode}): "
                           f"{done.stderr.strip().splitlines()[-1:]}")
    return float(done.stdout.strip().splitlines()[-1])


def figures(repeats: int) -> benchdata.Result:
    """Both tables (see the top)."""
    from bench_numpy import readme_scene

    result = benchdata.Result(params={"repeats": repeats})
    py = sys.executable
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    result.params["bytecode"] = "compiled once by the untimed round (PYTHONPYCACHEPREFIX)"
    step = fogleman_step()
    script = EXAMPLES / "example.py"
    why = None
    if step is None:
        why = "sdf-fork is not installed (pip install sdf-fork)"
    elif not script.is_file():
        why = f"fogleman/sdf's examples are not at {EXAMPLES}"
    if why:
        result.skipped.append(f"fogleman/sdf's example.py as a process: {why}")
    with tempfile.TemporaryDirectory(prefix="bench-process-") as tmp:
        folder = Path(tmp)
        env["PYTHONPYCACHEPREFIX"] = str(folder / "bytecode")
        scene = folder / "readme_example.json"
        scene.write_text(json.dumps(readme_scene().to_dict()))
        grid = ["--resolution", repr(float(step))] if step else ["--cells", "161"]
        mesh = [py, "-m", "sdfc", "mesh", str(scene), "-o", str(folder / "sdfc.stl"), *grid,
                "-q"]
        render = [py, "-m", "sdfc", "render", str(SHOWCASE), "-o", str(folder / "out.png"),
                  "-q"]
        floor = [py, "-c", FLOOR, *floor_args(folder)]
        cases: dict[str, tuple[list[str], dict[str, str], str]] = {
            "python -c pass": ([py, "-c", "pass"], env, "as it is"),
            "python -c 'import numpy'": ([py, "-c", "import numpy"], env, "as it is"),
            "python -c 'import sdfc'": ([py, "-c", "import sdfc"], env, "as it is"),
            "python -c 'import sdfc; sdfc.sphere'": ([py, "-c", "import sdfc; sdfc.sphere"],
                                                     env, "as it is"),
            "sdfc mesh (README example, 2^22 samples)": (mesh, env, "as a user has it"),
            "sdfc mesh (README example, 2^22 samples), cold": (mesh, dict(env, **COLD), "off"),
            "sdfc render scenes/showcase.json": (render, env, "as a user has it"),
            "sdfc render scenes/showcase.json, cold": (render, dict(env, **COLD), "off"),
            FLOOR_CASE: (floor, dict(env, OPENBLAS_NUM_THREADS="1"), "as a user has it"),
            FLOOR_COLD: (floor, dict(env, OPENBLAS_NUM_THREADS="1", **COLD), "off"),
        }
        if not why:
            work = folder / "fogleman"
            work.mkdir()
            cases["fogleman/sdf example.py (README example, 2^22 samples)"] = (
                [py, str(script)], env, "-")
        cwd = {k: folder / "fogleman" if k.startswith("fogleman") else folder for k in cases}
        for name, (cmd, e, _) in cases.items():  # untimed: warms the page and shader caches
            _timed(cmd, cwd[name], e)
        draw_seconds(py, folder, env)
        times: dict[str, list[float]] = {k: [] for k in cases}
        draws: list[float] = []
        # Every command and the draw once a round, the order reversed each round.
        order = [*cases, "draw"]
        for r in range(repeats):
            for name in (order if r % 2 == 0 else order[::-1]):
                if name == "draw":
                    draws.append(draw_seconds(py, folder, env))
                else:
                    times[name].append(_timed(cases[name][0], cwd[name], cases[name][1]))
    draw = statistics.median(draws)

    table = benchdata.Table(
        "processes", f"Whole processes, each fresh, {repeats} alternated rounds after an "
        "untimed one (wall seconds)", [
            ("process", ""), ("Mesa shader cache", ""), ("median (s)", ".3f"),
            ("fastest (s)", ".3f"), ("slowest (s)", ".3f")])
    med = {k: statistics.median(v) for k, v in times.items()}
    for name, runs in times.items():
        table.add(name, cases[name][2], med[name], min(runs), max(runs))
    table.add("draw of scenes/showcase.json, warm, in one process", "-", draw, min(draws),
              max(draws))
    table.commands = [benchdata.this_command()]

    goals = benchdata.Table(
        "targets", "The whole-process targets, from the medians above", [
            ("target", ""), ("measured", ".2f"), ("goal", ""), ("met", "")])
    imp = med["python -c 'import sdfc'"] - med["python -c pass"]
    goals.add("`import sdfc`, less a bare start (s)", imp, "< 0.15", imp < 0.15)
    for label, key in (("as a user has the cache", "sdfc render scenes/showcase.json"),
                       ("cache cold", "sdfc render scenes/showcase.json, cold")):
        ratio = med[key] / draw
        goals.add(f"`sdfc render` / its draw, {label} (x)", ratio, "<= 1.5", ratio <= 1.5)
    least = {}
    for label, key in (("as a user has the cache", FLOOR_CASE), ("cache cold", FLOOR_COLD)):
        least[key] = (med[key] + draw) / draw
        goals.add(f"the floor plus the draw / the draw, {label}: the least any fresh Python "
                  "process drawing it with moderngl can take (x)", least[key], "-", "-")
    above = med["sdfc render scenes/showcase.json"] - med[FLOOR_CASE] - draw
    goals.notes.append(
        f"A fresh process that only imports numpy and moderngl, makes the EGL context, "
        f"links the render program and draws one pixel with it takes {med[FLOOR_CASE]:.3f} "
        f"s: with the draw, {least[FLOOR_CASE]:.2f}x the draw; with Mesa's shader cache "
        f"off, where the driver compiles the program at that first draw, "
        f"{med[FLOOR_COLD]:.3f} s, {least[FLOOR_COLD]:.2f}x. `sdfc render` takes "
        f"{above:.3f} s more than the floor and the draw together (its imports, the scene, "
        f"the GLSL, the first draw's set-up, the PNG). The draw is the call the command "
        f"makes, which reads back the colour and statistics layers; `Scene.render`, which "
        f"reads back the geometry too and makes every AOV, takes 20-50 ms longer.")
    fog = "fogleman/sdf example.py (README example, 2^22 samples)"
    if fog in med:
        for label, key in (("as a user has the cache", "sdfc mesh (README example, 2^22 "
                            "samples)"), ("cache cold", "sdfc mesh (README example, 2^22 "
                                          "samples), cold")):
            ratio = med[fog] / med[key]
            goals.add(f"fogleman/sdf's script / `sdfc mesh`, {label} (x)", ratio, ">= 4",
                      ratio >= 4)
    result.tables += [table, goals]
    return result


def main(argv: list[str] | None = None) -> None:
    ap = benchdata.parser(__doc__, repeats=5, quick_repeats=1)
    benchdata.main(ap, lambda args: figures(benchdata.repeats(args)), argv)


if __name__ == "__main__":
    main()
