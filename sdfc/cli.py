"""The ``sdfc`` command line.

Exit codes: see ``sdfc.core.errors.EXIT_CODES`` (``sdfc --help`` lists them).
"""

from __future__ import annotations

import gc
import json
import os
import re
import signal
import sys
import time
import warnings
from pathlib import Path

import click
import numpy as np
from msgspec import structs

from .compiler.accel import STRATEGIES as ACCEL_STRATEGIES
from .compiler.accel import TEX_WIDTH, strategies_help
from .core import assets, files, lazy, outputs
from .core.errors import (
    CHECK_FAILED,
    EXIT_CODES,
    SIGNAL_BASE,
    BatchError,
    GLContextError,
    SdfcError,
    ShaderError,
    TracerWarning,
    UsageError,
    catch_sigterm,
    did_you_mean,
    one_line,
    quote,
    restore_sigterm,
    stopping_signal,
)
from .core.outputs import AOV_DOC, AOV_GROUPS, expand_aovs
from .frontend.sceneio import SceneWarning
from .frontend.settings import (
    DEFAULT_SIZE,
    MAX_SAMPLES,
    MAX_SIZE,
    SHADINGS,
    SIZE_FORM,
    TRACERS,
    SizeError,
    parse_size,
)
from .glsl import export
from .scene import Animation, Scene

# The modules of each command, imported when the command runs (see
# sdfc/core/lazy.py): `sdfc render` never imports the mesher, the batch
# runner or the live view's server.
compare = lazy.module("sdfc.compare")
meshing = lazy.module("sdfc.mesh")
manifest = lazy.module("sdfc.batch.manifest")
runner = lazy.module("sdfc.batch.runner")
accel = lazy.module("sdfc.compiler.accel.build")
optable = lazy.module("sdfc.frontend.optable")
frontend_schema = lazy.module("sdfc.frontend.schema")
gl = lazy.module("sdfc.gl.runner")
glsl = lazy.module("sdfc.glsl.codegen")
validate = lazy.module("sdfc.glsl.validate")
view_server = lazy.module("sdfc.view.server")
progress_bars = lazy.module("tqdm")

class _Choice(click.Choice):
    """click's Choice whose refusal quotes the value as sdfc's errors do (short,
    escaped) and suggests the closest choices."""

    def convert(self, value, param, ctx):
        try:
            return super().convert(value, param, ctx)
        except click.BadParameter:
            names = [str(c) for c in self.choices]
            self.fail(f"{quote(value)}{did_you_mean(value, names)} is not one of "
                      + ", ".join(quote(c) for c in names) + ".", param, ctx)


class _FirstUseDefault(click.Option):
    """An option whose default (a function) is read from a module imported on
    first use: called when the command runs or its help is shown, so that the
    other commands do not import that module."""

    def get_default(self, ctx: click.Context, call: bool = True):
        value = super().get_default(ctx, call=call)
        return value() if callable(value) else value


def _fail(exc: SdfcError) -> None:
    if not isinstance(exc, ShaderError):  # one line, whatever the input held
        click.echo(f"sdfc: error: {one_line(str(exc) or type(exc).__name__)}", err=True)
        sys.exit(exc.exit_code)
    first = str(exc).splitlines() or [type(exc).__name__]  # a compiler's log follows
    click.echo(f"sdfc: error: {one_line(first[0])}", err=True)
    for line in first[1:]:
        click.echo(f"    {one_line(line)}", err=True)
    sys.exit(exc.exit_code)


class _Group(click.Group):
    """Turns sdfc's exceptions into one clear line and the documented exit code,
    and SIGINT (Ctrl-C) or SIGTERM into a stop that removes the file being
    written and exits with 128 + the signal."""

    def invoke(self, ctx: click.Context):
        previous = catch_sigterm()
        try:
            return super().invoke(ctx)
        except SdfcError as exc:
            _fail(exc)
        except KeyboardInterrupt as exc:
            signum = stopping_signal(exc)
            click.echo(f"\nsdfc: interrupted ({signal.Signals(signum).name})", err=True)
            sys.exit(SIGNAL_BASE + signum)
        finally:
            restore_sigterm(previous)


def _size(value: str | None) -> tuple[int, int] | None:
    if value is None:
        return None
    try:
        return parse_size(value)
    except SizeError as exc:
        raise UsageError(f"--size: {exc}") from None


def _samples(value: str | None) -> int | None:
    if value is None:
        return None
    try:
        n = int(value.strip())
    except ValueError:
        n = 0
    if not 1 <= n <= MAX_SAMPLES or str(n) != value.strip():
        raise UsageError(f"--samples: expected a whole number of samples per pixel from 1 to "
                         f"{MAX_SAMPLES}, got {quote(value)}")
    return n


def _aov_names(values: tuple[str, ...]) -> tuple[str, ...]:
    """The AOV files that the --aov values (repeatable, comma-separated) name."""
    names = [n.strip() for v in values for n in v.split(",")]
    if values and not all(names):
        raise UsageError(f"--aov: expected a comma-separated list of AOV names such as "
                         f"color,depth,normal, got {quote(','.join(values))}")
    return expand_aovs(names)


_AOV_HELP = ("What to write, comma-separated or repeated (default: color): color (PNG), "
             "depth (16-bit PNG and .npy), normal (PNG), steps (heat-map PNG and 16-bit PNG "
             "of the counts), curvature (PNG of the mean-curvature ramp and .npy of H and K); "
             "single files: " + ", ".join(a for a in AOV_DOC
                                         if a not in ("color", "normal", *AOV_GROUPS))
             + ".  Without {aov} in -o the files are OUT.png, OUT.depth.png, "
             "OUT.depth_raw.npy, OUT.normal.png, OUT.steps_heat.png, OUT.steps.png, "
             "OUT.curvature.png, OUT.curvature_raw.npy...")


def _exit_codes_help() -> str:
    """The exit codes as a paragraph of the help that click leaves as it is."""
    rows = [(str(code), meaning) for code, meaning in EXIT_CODES.items()]
    rows.append((f"{SIGNAL_BASE} + N", f"stopped by signal N (Ctrl-C: "
                 f"{SIGNAL_BASE + signal.SIGINT}, SIGTERM: {SIGNAL_BASE + signal.SIGTERM})"))
    width = max(len(code) for code, _ in rows)
    return "\b\nExit codes:\n" + "\n".join(f"  {code:<{width}}  {meaning}"
                                            for code, meaning in rows)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]},
             help="sdfc compiles signed-distance-field scenes to GLSL and renders them "
                  f"headless.\n\n{_exit_codes_help()}")
@click.version_option(package_name="sdfc")
@click.option("--allow-outside", is_flag=True,
              help="Let scene files name fonts, pictures and meshes outside their own folder "
              f"(or through a link out of it); the same as {assets.ALLOW_ENV}=1.")
def main(allow_outside: bool) -> None:
    """The sdfc command (its help: the exit codes and the commands)."""
    if allow_outside:  # in the environment, so that worker processes inherit it
        os.environ[assets.ALLOW_ENV] = "1"


def _batch_options(func):
    """The options `render` and `batch` share: where and how the jobs run."""
    options = [
        click.option("-j", "--jobs", type=click.IntRange(1, 256), default=1, show_default=True,
                     help="Worker processes, each with its own EGL context, at most one "
                     "a job (1: render in this process)."),
        click.option("--device", metavar="N[,N...]",
                     help="EGL device indices to pin the workers' contexts to, round-robin "
                     "(machines with several GPUs; default: $SDFC_DEVICE or the driver's)."),
        click.option("--shard", metavar="K/N",
                     help="Render only the K-th of N disjoint, deterministic slices of the "
                     "jobs (job arrays); videos and contact sheets are left to a run "
                     "without --shard."),
        click.option("--resume", is_flag=True,
                     help="Skip the jobs whose files all exist and are complete."),
        click.option("--scheduler", metavar="tcp://HOST:PORT",
                     help="Run the jobs on the workers of this Dask distributed scheduler "
                     "(pip install 'sdfc[dask]'); outputs must be on a shared file system."),
        click.option("--report", type=click.Path(dir_okay=False),
                     help="Write the JSON report of the batch here (per job: outputs, "
                     "timings, status, error)."),
        click.option("-q", "--quiet", is_flag=True,
                     help="No progress bar or log lines; print only failures."),
    ]
    for option in reversed(options):
        func = option(func)
    return func


@main.command()
@click.argument("scenes", nargs=-1, required=True, type=click.Path(dir_okay=False),
                metavar="SCENE...")
@click.option("-o", "--output",
              help="PNG to write (default: the scene's name with .png); with several scenes "
              "or frames a pattern such as out/{scene}/{frame:04d}.png (the default then).")
@click.option("--size", help=f"{SIZE_FORM} in pixels, 1 to {MAX_SIZE} a side (default: the "
              f"scene's render block, else {DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]}).")
@click.option("--backend", type=_Choice(["gl", "numpy"]), default="gl", show_default=True,
              help="gl: the generated shader on EGL; numpy: the CPU reference.")
@click.option("--frames", metavar="A:B[:STEP]",
              help="Frames of an animated scene: A to B-1 every STEP, one frame number, or "
              "'all' (the scene's animation block).")
@click.option("--aov", "aovs", multiple=True, metavar="AOV[,AOV...]", help=_AOV_HELP)
@click.option("--bits", type=_Choice(["8", "16"]), default="8", show_default=True,
              help="Bits per channel of colour and normal PNGs.")
@click.option("--tracer", type=_Choice(list(TRACERS)),
              help="How rays find the surface (default: the scene's render block, else "
              "sphere): march, sphere, enhanced or segment.")
@click.option("--shading", type=_Choice(list(SHADINGS)),
              help="Surface colour (default: the scene's render block, else color): color, "
              "or curvature (the mean curvature on a blue-grey-red ramp).")
@click.option("--samples", metavar="N",
              help=f"Supersampling: N sub-pixel rays per pixel (1 to {MAX_SAMPLES}, n-rooks "
              "pattern), colour averaged in linear light; the other AOVs come from the ray "
              "through the pixel centre (default: the scene's render block, else 1).")
@click.option("--video", metavar="FILE",
              help="Also make an animated GIF or an MP4 (by its extension) of the frames; a "
              "pattern with {scene} for several scenes.")
@click.option("--contact-sheet", metavar="FILE",
              help="Also make a PNG contact sheet of the frames (pattern as for --video).")
@_batch_options
def render(scenes: tuple[str, ...], output: str | None, size: str | None, backend: str,
           frames: str | None, aovs: tuple[str, ...], bits: str, tracer: str | None,
           shading: str | None, samples: str | None, video: str | None,
           contact_sheet: str | None, jobs: int, device: str | None, shard: str | None,
           resume: bool, scheduler: str | None, report: str | None, quiet: bool) -> None:
    """Render SCENE (scene files) to PNG images.

    One scene without --frames or any batch option: one image, as the scene's
    render block says.  Several scenes, --frames or a batch option: a batch
    (see `sdfc batch`), one job per scene and frame.
    """
    wh = _size(size)
    n_samples = _samples(samples)
    files_wanted = _aov_names(aovs)
    batch_mode = (len(scenes) > 1 or frames is not None or aovs or bits != "8" or video
                  or contact_sheet or jobs > 1 or device or shard or resume or scheduler
                  or report)
    settings = {"tracer": tracer, "shading": shading, "samples": n_samples}
    settings = {k: v for k, v in settings.items() if v is not None}
    if not batch_mode:
        _render_one(scenes[0], output, wh, backend, quiet, settings)
        return
    if frames is not None:
        try:
            manifest.parse_frames(frames, "--frames")
        except SdfcError as exc:
            raise UsageError(f"--frames: expected {exc.expected}, got {quote(frames)}") from None
    data: dict = {"scenes": list(scenes), "frames": frames if frames is not None else "0",
                  "aovs": list(files_wanted or ("color",)), "bits": int(bits),
                  "backend": backend,
                  "output": output or ("out/{scene}/{frame:04d}.png" if frames is not None
                                       else "{dir}/{scene}.png")}
    if wh:
        data["sizes"] = [list(wh)]
    if settings:
        name = ",".join(str(v) if k != "samples" else f"samples={v}"
                        for k, v in settings.items())
        data["params"] = [{"name": name,
                           "set": {f"/render/{k}": v for k, v in settings.items()}}]
    if video:
        data["video"] = {"output": video}
    if contact_sheet:
        data["contact_sheet"] = {"output": contact_sheet}
    try:
        # The user's own command line: its paths may lead anywhere.
        plan = manifest.plan(data, Path("."), "command line", allow_outside=True)
    except SdfcError as exc:
        raise UsageError(_option_error(exc)) from None
    _run_batch(plan, jobs, device, shard, resume, scheduler, report, quiet)


_OPTION_OF = {"/output": "-o/--output", "/frames": "--frames", "/video": "--video",
              "/contact_sheet": "--contact-sheet", "/sizes": "--size", "/scenes": "SCENE"}


def _option_error(exc: SdfcError) -> str:
    """A manifest error made from command-line options, named by the option."""
    path = getattr(exc, "path", "")
    for prefix, option in _OPTION_OF.items():
        if path == prefix or path.startswith(prefix + "/"):
            return f"{option}: {exc.detail('expected ')}"
    return str(exc)


def _render_one(scene: str, output: str | None, wh: tuple[int, int] | None, backend: str,
                quiet: bool, settings: dict | None = None) -> None:
    out = Path(output) if output else Path(scene).with_suffix(".png")
    sc = Animation.load(scene).scene(0.0)
    files.check_output(out)  # before the work: a path that cannot be written fails now
    if settings:
        sc = sc.replace(settings=sc.settings.replace(**settings))
    w, h = wh or (sc.settings.width, sc.settings.height)
    start = time.perf_counter()
    if backend == "gl":
        bar = _progress_bar(h, quiet)

        def advance(done: int, total: int) -> None:  # rows of every pass (--samples)
            bar.total = total
            bar.update(done - bar.n)

        img = gl.render(sc, sc.settings.replace(width=w, height=h),
                        progress=advance if bar else None, geometry=False)
        if bar:
            bar.close()
    else:
        img = sc.render(w, h, backend="numpy")
    files.write_bytes(out, outputs.png(img["color"]))
    if not quiet:
        click.echo(f"wrote {one_line(out)} ({w}x{h}, {time.perf_counter() - start:.2f} s, "
                   f"{img['hit'].mean() * 100:.1f}% hit, "
                   f"{img['steps'].mean():.1f} steps/pixel)")


@main.command()
@click.argument("manifest_file", metavar="MANIFEST", type=click.Path(dir_okay=False))
@click.option("--dry-run", is_flag=True,
              help="List the jobs and the files each would write; render nothing.")
@click.option("--output-root", metavar="DIR",
              help="Folder the manifest's outputs and report are relative to and must stay "
              "in (default: the manifest's folder).")
@click.option("--allow-outside", is_flag=True,
              help="Let the manifest's outputs and report go outside that folder (absolute "
              "paths, '..'); without it such a manifest is refused before any rendering.")
@_batch_options
def batch(manifest_file: str, dry_run: bool, output_root: str | None, allow_outside: bool,
          jobs: int, device: str | None, shard: str | None,
          resume: bool, scheduler: str | None, report: str | None, quiet: bool) -> None:
    """Run the batch MANIFEST describes (a JSON file: scenes x frames x cameras x
    parameter sets x sizes x AOVs, an output pattern, videos, contact sheets).

    Exit codes: 0 every job done, 2 a bad manifest, 3 no GL context, 5 some jobs
    failed (the others are complete; the report lists each), 128 + N stopped by
    signal N (run again with --resume).  SIGUSR1 to the batch process or to one
    of its workers prints that process's stacks to standard error (it goes on).
    """
    runner.show_stacks_on_sigusr1()
    plan = manifest.load(manifest_file, output_root, allow_outside)
    if report is None:
        stem = Path(manifest_file)
        report = plan.report or str(stem.with_name(stem.stem + ".report.json"))
        if shard:
            k, n = _shard(shard)
            report = str(Path(report).with_suffix(f".shard-{k}-of-{n}.json"))
    if dry_run:
        selected = plan.shard(*_shard(shard)) if shard else plan
        for job in selected.jobs:
            click.echo(f"{job.id}: " + (", ".join(p for _, p in job.outputs)
                                        or f"fails: {job.error}"))
        for seq in selected.sequences:
            click.echo(f"{seq.kind}: {seq.output} ({len(seq.frames)} frames)")
        return
    _run_batch(plan, jobs, device, shard, resume, scheduler, report, quiet)


def _shard(value: str) -> tuple[int, int]:
    m = re.match(r"^\s*(\d+)\s*/\s*(\d+)\s*$", value)
    if not m or not (1 <= int(m.group(1)) <= int(m.group(2))):
        raise UsageError("--shard: expected K/N with 1 <= K <= N (such as 2/8), got "
                         f"{quote(value)}")
    return int(m.group(1)), int(m.group(2))


def _devices(value: str | None) -> tuple[int, ...]:
    if not value:
        return ()
    try:
        devices = tuple(int(v) for v in value.split(","))
    except ValueError:
        raise UsageError(f"--device: expected EGL device indices such as 0 or 0,1, got "
                         f"{quote(value)}") from None
    if any(d < 0 for d in devices):
        raise UsageError(f"--device: device indices are >= 0, got {quote(value)}")
    return devices


def _run_batch(plan, jobs: int, device: str | None, shard: str | None, resume: bool,
               scheduler: str | None, report: str | None, quiet: bool) -> None:
    if report:
        manifest.check_report(report, "--report")
    devices = _devices(device)
    label = None
    if shard:
        k, n = _shard(shard)
        plan = plan.shard(k, n)
        label = f"{k}/{n}"
    if scheduler:
        if jobs > 1 or devices:
            raise UsageError("--scheduler runs the jobs on the Dask workers: --jobs and "
                             "--device do not apply (set SDFC_DEVICE on each worker)")
        executor = runner.Dask(scheduler)
    elif jobs > 1:
        executor = runner.Processes(jobs, devices)
    else:
        executor = runner.InProcess(devices[0] if devices else None)
    progress = runner.Progress(len(plan.jobs), quiet)
    outcome = runner.run(plan, executor, resume=resume, progress=progress, report_path=report,
                         shard=label)
    summary = outcome.report["summary"]
    where = f"; report: {outcome.report_path}" if outcome.report_path else ""
    if not quiet:
        click.echo(f"sdfc: {summary['jobs']} jobs: {summary['ok']} ok, {summary['skipped']} "
                   f"skipped, {summary['failed']} failed, {summary['not_run']} not run in "
                   f"{outcome.report['wall_s']:.1f} s on {executor.name} "
                   f"({summary['programs_compiled']} programs compiled){where}", err=True)
    if outcome.interrupted is not None:
        name = signal.Signals(outcome.interrupted).name
        click.echo(f"sdfc: error: stopped by {name} with {summary['not_run']} of "
                   f"{summary['jobs']} jobs not run; run again with --resume to finish",
                   err=True)
        sys.exit(outcome.exit_code)
    if outcome.fatal:
        raise GLContextError(outcome.fatal)
    if outcome.failed:
        bad_seq = outcome.failed - summary["failed"]
        parts = [f"{summary['failed']} of {summary['jobs']} jobs"] if summary["failed"] else []
        if bad_seq:
            parts.append(f"{bad_seq} of {summary['sequences']} videos or contact sheets")
        raise BatchError(" and ".join(parts) + f" failed{where}")


def _progress_bar(total: int, quiet: bool):
    if quiet or not sys.stderr.isatty():
        return None
    return progress_bars.tqdm(total=total, unit="row", desc="render", leave=False)


@main.command(name="mesh")
@click.argument("scene", type=click.Path(dir_okay=False))
@click.option("-o", "--output", required=True,
              help="Mesh file to write: .stl (binary), .obj, .ply (binary) or .glb (glTF).")
@click.option("--resolution", metavar="H",
              help="Cell size in scene units (instead of --cells).")
@click.option("--cells", metavar="N",
              help="Cells along the longest side of the bounds (default 256, at most 4096).")
@click.option("--bounds", metavar="x0,y0,z0,x1,y1,z1",
              help="Box to mesh; the surface is cut and closed there (default: the scene's "
              "bounds; unbounded scenes need it).")
@click.option("--method", type=_Choice(["marching-cubes", "dual-contouring"]),
              default="marching-cubes", show_default=True,
              help="dual-contouring keeps sharp edges and corners (vertices from the gradient).")
@click.option("--colors", is_flag=True, help="Vertex colours from the scene (.ply, .glb, .obj).")
@click.option("--backend", type=_Choice(["gl", "numpy"]), default="gl", show_default=True,
              help="gl: the generated program on EGL; numpy: the CPU reference.")
@click.option("--time", "at", type=float, default=0.0, show_default=True,
              help="Time of an animated scene, in seconds.")
@click.option("-q", "--quiet", is_flag=True, help="No progress bar or summary line.")
def mesh_cmd(scene: str, output: str, resolution: str | None, cells: str | None,
             bounds: str | None, method: str, colors: bool, backend: str, at: float,
             quiet: bool) -> None:
    """Mesh SCENE's surface into a watertight, outward-oriented triangle mesh.

    Caps, refused before any work (exit 2): at most 4096 cells a side and 2^33
    cells in all; a mesh past 100,000,000 triangles stops with exit 2 and
    writes nothing.
    """

    meshing.file_format(output)
    if resolution is not None and cells is not None:
        raise UsageError("--resolution and --cells: give one of them, not both")
    resolution, cells = _mesh_size(resolution, cells)
    box = _mesh_bounds(bounds)
    sc = Animation.load(scene).scene(at)
    try:
        grid = meshing.plan(sc, resolution, cells, box)
    except UsageError as exc:
        message = str(exc).replace("as bounds x0", "as --bounds x0")
        raise UsageError(f"{one_line(scene)}: {message}") from None
    files.check_output(output)
    files.sweep(Path(output).parent)  # a killed mesh's leftovers
    bar = None
    if not quiet and sys.stderr.isatty() and grid.dense_evaluations > 2_000_000:
        bar = progress_bars.tqdm(unit="block", desc="mesh", leave=False)

    def advance(done: int, total: int) -> None:
        bar.total = total
        bar.update(done - bar.n)

    result = sc.mesh(resolution, cells, box, method, colors, backend,
                     progress=advance if bar else None)
    if bar:
        bar.close()
    result.save(output)
    if not len(result.faces):
        click.echo("sdfc: warning: the mesh is empty: no sample of the grid lies inside the "
                   "surface (finer cells, or bounds that reach the shape?)", err=True)
    if not quiet:
        st = result.stats
        nx, ny, nz = st["cells"]
        click.echo(f"wrote {one_line(output)} ({len(result.vertices):,} vertices, "
                   f"{len(result.faces):,} triangles, {nx}x{ny}x{nz} cells of "
                   f"{st['cell_size']:.4g}, {st['seconds']:.2f} s; pruning saved "
                   f"{st['saved'] * 100:.1f}% of {st['dense_evaluations']:,} evaluations)")


def _mesh_size(resolution: str | None, cells: str | None) -> tuple[float | None, int | None]:

    h = n = None
    if resolution is not None:
        try:
            h = float(resolution)
        except ValueError:
            h = float("nan")
        if not (np.isfinite(h) and h > 0):
            raise UsageError(f"--resolution: expected a positive cell size, got "
                             f"{quote(resolution)}")
    if cells is not None:
        n = int(cells) if cells.strip().isdigit() else 0
        if not 1 <= n <= meshing.MAX_SIDE:
            raise UsageError("--cells: expected a whole number of cells from 1 to "
                             f"{meshing.MAX_SIDE} (the cap on a side), got {quote(cells)}")
    return h, n


def _mesh_bounds(value: str | None) -> tuple[float, ...] | None:
    if value is None:
        return None
    try:
        box = tuple(float(v) for v in value.split(","))
    except ValueError:
        box = ()
    if len(box) != 6 or not all(np.isfinite(box)) or not all(
            box[i] < box[i + 3] for i in range(3)):
        raise UsageError(f"--bounds: expected six numbers x0,y0,z0,x1,y1,z1 with x0 < x1, "
                         f"y0 < y1, z0 < z1, got {quote(value)}")
    return box


@main.command(name="compile")
@click.argument("scene", type=click.Path(dir_okay=False))
@click.option("-o", "--output",
              help="File to write (default: standard output); a new name or a regular file "
              "(a folder, a symbolic link, a FIFO or a device is refused).")
@click.option("--target", type=_Choice(list(export.TARGETS)), default="glsl",
              show_default=True,
              help="; ".join(f"{k}: {v}" for k, v in export.TARGET_HELP.items()) + ".")
@click.option("--inline", is_flag=True,
              help="Bake the numbers in as constants (shadertoy: always).")
@click.option("--vertex", is_flag=True,
              help="Write the matching vertex shader instead (glsl and webgl2).")
@click.option("--no-validate", is_flag=True, help="Skip the glslangValidator check.")
@click.option("--accel", type=_Choice(list(ACCEL_STRATEGIES)),
              help=f"Large unions and blends: {strategies_help()}. Default: the scene's "
                   "render.accel.")
@click.option("--table",
              help="Write the acceleration table a glsl or webgl2 shader with grids reads "
                   f"as sdc_table: raw little-endian float32 RGBA, {TEX_WIDTH} texels a row.")
def compile_cmd(scene: str, output: str | None, target: str, inline: bool, vertex: bool,
                no_validate: bool, accel: str | None, table: str | None) -> None:
    """Compile SCENE for a target: a fragment shader (uniform interface: see
    docs/exports.md), Shadertoy code or a WebGL2 page."""
    if vertex and target not in glsl.TARGETS:
        raise UsageError(f"--vertex: the {target} target has no separate vertex shader "
                         f"(it applies to {' and '.join(glsl.TARGETS)})")
    anim = Animation.load(scene)
    for path in (output, table):  # before the work, and none written if one cannot be
        if path:
            files.check_output(path)

    def with_accel(sc: Scene) -> Scene:
        return sc.replace(settings=sc.settings.replace(accel=accel)) if accel else sc

    sc = with_accel(anim.scene(0.0))
    grids = target in glsl.TARGETS and not inline and not vertex and sc.program.table is not None
    if table and not grids:
        raise UsageError("--table: this shader reads no acceleration table (no grid, or a "
                         "standalone target)")
    if grids and not table:
        click.echo("sdfc: warning: the shader reads its grids from the texture sdc_table; "
                   "write it with --table FILE, or use --accel inline", err=True)
    if anim.animated and not vertex and target != "html":
        click.echo(f"sdfc: warning: {one_line(scene)} is animated; the {target} export shows it at "
                   "t = 0 (the html export plays it)", err=True)
    if vertex:
        source = glsl.vertex(target)
        checks = [("vert", source)]
    elif target == "html":  # a page plays the animation from a table of its frames
        source = export.html(sc.frame, inline, Path(scene).stem,
                             animation=anim.page_frames(with_accel))
        checks = export.shaders(sc, target, inline)
    else:
        source = export.compile(sc, target, inline, name=Path(scene).stem)
        checks = export.shaders(sc, target, inline)
    if not no_validate:
        if validate.glslang_path() is None:
            click.echo(f"sdfc: warning: not validated: {validate.INSTALL_HINT}", err=True)
        else:
            for stage, text in checks:
                validate.validate(text, stage)
    for path in (table, output):
        if path:
            files.sweep(Path(path).parent)  # a killed compile's leftovers
    if table:
        files.write_bytes(table, sc.program.table.astype("<f4").tobytes())
    if output:
        files.write_text(output, source)
    else:
        click.echo(source, nl=False)


@main.command()
@click.argument("scene", type=click.Path(dir_okay=False))
@click.option("--size", default="160x120", show_default=True, help=f"{SIZE_FORM} of the check.")
@click.option("--points", default=4096, show_default=True, help="Random points for the field.")
@click.option("--tracer", type=_Choice(list(TRACERS)),
              help="Tracer of both renders (default: the scene's render block, else sphere).")
def check(scene: str, size: str, points: int, tracer: str | None) -> None:
    """Compare the GPU with the numpy reference on SCENE, and a render with
    acceleration grids with one without; exit 1 on differences."""
    w, h = _size(size)
    sc = Animation.load(scene).scene(0.0)  # any scene file render takes, at t = 0
    if tracer:
        sc = sc.replace(settings=sc.settings.replace(tracer=tracer))
    pts, extent, inside = compare.field_points(sc, points)
    field = compare.compare_fields(sc.distance(pts, "gl"), sc.distance(pts, "numpy"), extent)
    results = [structs.replace(field, text=f"{field.text} ({inside} of {len(pts)} points "
                                                  "inside)")]
    image = sc.render(w, h, backend="gl")
    results += compare.compare_images(image, sc.render(w, h, backend="numpy"))
    if sc.program.groups:
        full = sc.replace(settings=sc.settings.replace(accel="inline"))
        results.append(compare.compare_grid(image, full.render(w, h, backend="gl")))
    for r in results:
        click.echo(f"{'ok  ' if r.ok else 'FAIL'} {r.name:<9} {r.text}")
    if not all(r.ok for r in results):
        sys.exit(CHECK_FAILED)


@main.command()
@click.option("--markdown", "fmt", flag_value="markdown", help="As a Markdown table.")
@click.option("--json", "fmt", flag_value="json", help="As JSON.")
def ops(fmt: str | None) -> None:
    """List the operations a scene can use, with parameters and bounds."""
    if fmt == "markdown":
        click.echo(optable.markdown(), nl=False)
    elif fmt == "json":
        click.echo(json.dumps(optable.as_json(), indent=1))
    else:
        click.echo(optable.plain(), nl=False)


@main.command()
def schema() -> None:
    """Print the JSON Schema of scene files."""
    click.echo(json.dumps(frontend_schema.schema(), indent=1))


@main.command()
@click.argument("scene", required=False, type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="As JSON.")
def info(scene: str | None, as_json: bool) -> None:
    """Show the GL context and glslang version, or what the compiler knows of SCENE."""
    if scene is not None:
        data = _scene_info(Animation.load(scene).scene(0.0))
    else:
        data = {"gl": gl.info(), "glslang": validate.glslang_version() or "not installed"}
    if as_json:
        click.echo(json.dumps(data, indent=1))
        return
    for key, value in data.items():
        if isinstance(value, dict):
            for k, v in value.items():
                click.echo(f"{key} {k}: {v}")
        elif isinstance(value, list):
            click.echo(f"{key}: {', '.join(map(str, value)) or 'none'}")
        else:
            click.echo(f"{key}: {value}")


def _scene_info(sc) -> dict:
    low = sc.program.lowered
    lo, hi = sc.bounds
    return {
        "lipschitz": sc.lipschitz,
        "field": "exact" if sc.exact else "bound",
        "bounds": {"min": [float(x) for x in lo], "max": [float(x) for x in hi]},
        "nodes": {"written": low.nodes_in, "distinct": low.nodes_unique,
                  "lowered": low.nodes_lowered},
        "inexact_ops": list(low.inexact),
        "functions": len(sc.program.functions),
        "uniform_vec4s": sc.program.slots,
        "grids": [accel.describe(g) for g in sc.program.groups],
    }


@main.command()
@click.argument("scene", type=click.Path(dir_okay=False))
@click.option("--port", type=click.IntRange(0, 65535), default=lambda: view_server.DEFAULT_PORT,
              cls=_FirstUseDefault, show_default=True,
              help="Port to listen on (0: any free port).")
@click.option("--host", default="127.0.0.1", show_default=True,
              help="Address to listen on; another than the loopback lets every machine that "
              "can reach it and has the printed address edit the scene file.")
@click.option("--no-browser", is_flag=True, help="Do not open the page in a web browser.")
def view(scene: str, port: int, host: str, no_browser: bool) -> None:
    """Serve SCENE's live view: a WebGL2 page that follows the file as it is
    saved (new numbers without a recompile, a new shader for a new shape, the
    error line over the last picture), with a panel of its parameters whose
    Save writes them back.  Prints the page's address; Ctrl-C stops."""
    view_server.run(scene, host=host, port=port, open_browser=not no_browser)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    click.echo(f"sdfc: warning: {one_line(message)}", err=True)


def run() -> None:
    """Entry point of the ``sdfc`` script."""
    np.seterr(all="ignore")
    warnings.simplefilter("once", SceneWarning)
    warnings.simplefilter("once", TracerWarning)
    warnings.showwarning = _show_warning
    try:
        main()
    finally:
        # The command is done: the interpreter's last garbage collection would
        # walk every object the process made (some 25 ms after the imports of
        # `sdfc mesh`), to free memory the process is about to give back whole.
        gc.freeze()
