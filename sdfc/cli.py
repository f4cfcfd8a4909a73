"""The ``sdfc`` command line.

Exit codes: 0 success, 1 a check found differences, 2 bad input or usage,
3 no usable GL context, 4 a generated shader was rejected (a bug in sdfc).
"""

from __future__ import annotations

import json
import re
import sys
import time
from pathlib import Path

import click
import numpy as np

from . import compare, files, glsl, optable, sceneio, validate
from .errors import SdfcError, UsageError
from .settings import MAX_SIZE

SIZE_RE = re.compile(r"^(\d+)x(\d+)$")


def _fail(exc: SdfcError) -> None:
    first = str(exc).splitlines() or [type(exc).__name__]
    click.echo(f"sdfc: error: {first[0]}", err=True)
    for line in first[1:]:
        click.echo(f"    {line}", err=True)
    sys.exit(exc.exit_code)


class _Group(click.Group):
    """Turns sdfc's exceptions into one clear line and the documented exit code."""

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except SdfcError as exc:
            _fail(exc)


def _size(value: str | None) -> tuple[int, int] | None:
    if value is None:
        return None
    m = SIZE_RE.match(value.strip())
    if not m:
        raise UsageError(f"--size: expected WIDTHxHEIGHT such as 800x600, got {value!r}")
    w, h = int(m.group(1)), int(m.group(2))
    if not (1 <= w <= MAX_SIZE and 1 <= h <= MAX_SIZE):
        raise UsageError(f"--size: each side must be between 1 and {MAX_SIZE} pixels, "
                         f"got {value}")
    return w, h


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="sdfc")
def main() -> None:
    """sdfc compiles signed-distance-field scenes to GLSL and renders them headless.

    Exit codes: 0 success, 1 a check found differences, 2 bad input or usage,
    3 no usable GL context, 4 a generated shader was rejected (please report).
    """


@main.command()
@click.argument("scene", type=click.Path(dir_okay=False))
@click.option("-o", "--output", type=click.Path(dir_okay=False),
              help="PNG to write (default: the scene's name with .png).")
@click.option("--size", help="WIDTHxHEIGHT in pixels (default: the scene's render block).")
@click.option("--backend", type=click.Choice(["gl", "numpy"]), default="gl", show_default=True,
              help="gl: the generated shader on EGL; numpy: the CPU reference.")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing on success.")
def render(scene: str, output: str | None, size: str | None, backend: str, quiet: bool) -> None:
    """Render SCENE (a scene file) to a PNG image."""
    wh = _size(size)
    sc = sceneio.load(scene)
    out = Path(output) if output else Path(scene).with_suffix(".png")
    w, h = wh or (sc.settings.width, sc.settings.height)
    start = time.perf_counter()
    if backend == "gl":
        from . import gl

        bar = _progress_bar(h, quiet)
        img = gl.render(sc, sc.settings.replace(width=w, height=h),
                        progress=(lambda done, total: bar.update(done - bar.n)) if bar else None)
        if bar:
            bar.close()
    else:
        img = sc.render(w, h, backend="numpy")
    files.write_bytes(out, files.png_bytes(img["color"]))
    if not quiet:
        click.echo(f"wrote {out} ({w}x{h}, {time.perf_counter() - start:.2f} s, "
                   f"{img['hit'].mean() * 100:.1f}% hit, "
                   f"{img['steps'].mean():.1f} steps/pixel)")


def _progress_bar(total: int, quiet: bool):
    if quiet or not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="row", desc="render", leave=False)


@main.command(name="compile")
@click.argument("scene", type=click.Path(dir_okay=False))
@click.option("-o", "--output", type=click.Path(dir_okay=False),
              help="File to write (default: standard output).")
@click.option("--target", type=click.Choice(list(glsl.TARGETS)), default="glsl",
              show_default=True, help="glsl: #version 330 core; webgl2: GLSL ES 3.00.")
@click.option("--inline", is_flag=True, help="Bake the numbers in as constants.")
@click.option("--vertex", is_flag=True, help="Write the matching vertex shader instead.")
@click.option("--no-validate", is_flag=True, help="Skip the glslangValidator check.")
def compile_cmd(scene: str, output: str | None, target: str, inline: bool, vertex: bool,
                no_validate: bool) -> None:
    """Compile SCENE to a fragment shader (uniform interface: see the README)."""
    sc = sceneio.load(scene)
    source = glsl.vertex(target) if vertex else sc.compile(target, inline)
    if not no_validate:
        if validate.glslang_path() is None:
            click.echo(f"sdfc: warning: not validated: {validate.INSTALL_HINT}", err=True)
        else:
            validate.validate(source, "vert" if vertex else "frag")
    if output:
        files.write_text(output, source)
    else:
        click.echo(source, nl=False)


@main.command()
@click.argument("scene", type=click.Path(dir_okay=False))
@click.option("--size", default="160x120", show_default=True, help="WIDTHxHEIGHT of the check.")
@click.option("--points", default=4096, show_default=True, help="Random points for the field.")
def check(scene: str, size: str, points: int) -> None:
    """Compare the GPU with the numpy reference on SCENE; exit 1 on differences."""
    w, h = _size(size)
    sc = sceneio.load(scene)
    pts, extent = compare.sample_points(sc, points)
    results = [compare.compare_fields(sc.distance(pts, "gl"), sc.distance(pts, "numpy"),
                                      extent)]
    results += compare.compare_images(sc.render(w, h, backend="gl"),
                                      sc.render(w, h, backend="numpy"))
    for r in results:
        click.echo(f"{'ok  ' if r.ok else 'FAIL'} {r.name:<9} {r.text}")
    if not all(r.ok for r in results):
        sys.exit(1)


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
    click.echo(json.dumps(sceneio.schema(), indent=1))


@main.command()
@click.argument("scene", required=False, type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="As JSON.")
def info(scene: str | None, as_json: bool) -> None:
    """Show the GL context and glslang version, or what the compiler knows of SCENE."""
    if scene is not None:
        data = _scene_info(sceneio.load(scene))
    else:
        from . import gl

        data = {"gl": gl.info(), "glslang": validate.glslang_version() or "not installed"}
    if as_json:
        click.echo(json.dumps(data, indent=1))
        return
    for key, value in data.items():
        if isinstance(value, dict):
            for k, v in value.items():
                click.echo(f"{key} {k}: {v}")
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
    }


def run() -> None:
    """Entry point of the ``sdfc`` script."""
    np.seterr(all="ignore")
    main()
