"""The command line, run as a user runs it."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
from conftest import ROOT, run_cli
from PIL import Image

import sdfc
from sdfc.glsl import validate

SHOWCASE = ROOT / "scenes" / "showcase.json"


def test_render_writes_the_png_the_api_renders(tmp_path, gl_ready):
    out = tmp_path / "showcase.png"
    res = run_cli("render", SHOWCASE, "-o", out, "--size", "80x60")
    assert res.returncode == 0, res.stderr
    img = np.asarray(Image.open(out))
    assert img.shape == (60, 80, 3)
    expected = sdfc.load(SHOWCASE).render(80, 60)["color"]
    assert np.max(np.abs(img / 255.0 - expected)) <= 0.5 / 255 + 1e-6
    assert [p.name for p in tmp_path.iterdir()] == ["showcase.png"]


def test_render_numpy_backend(tmp_path):
    out = tmp_path / "x.png"
    res = run_cli("render", ROOT / "scenes" / "sphere.json", "-o", out, "--size", "24x16",
                  "--backend", "numpy")
    assert res.returncode == 0, res.stderr
    assert Image.open(out).size == (24, 16)


def test_bad_size_is_a_usage_error(tmp_path):
    for size in ("800", "9000x10", "0x5"):
        res = run_cli("render", SHOWCASE, "-o", tmp_path / "x.png", "--size", size)
        assert res.returncode == 2 and "--size" in res.stderr
    assert not list(tmp_path.iterdir())


def test_missing_file_is_exit_2():
    res = run_cli("render", "no/such/scene.json")
    assert res.returncode == 2
    assert res.stderr.strip() == "sdfc: error: no/such/scene.json: no such file"


def test_compile_writes_valid_glsl(tmp_path):
    out = tmp_path / "showcase.frag"
    res = run_cli("compile", SHOWCASE, "-o", out)
    assert res.returncode == 0, res.stderr
    text = out.read_text()
    assert text.startswith("#version 330 core")
    assert text == sdfc.load(SHOWCASE).compile()
    validate.validate(text)
    es = run_cli("compile", SHOWCASE, "--target", "webgl2", "--inline")
    assert es.returncode == 0 and es.stdout.startswith("#version 300 es")
    assert "sdc_p[" not in es.stdout
    vert = run_cli("compile", SHOWCASE, "--vertex")
    assert vert.returncode == 0 and "gl_VertexID" in vert.stdout


def test_check_passes_and_reports(gl_ready):
    res = run_cli("check", SHOWCASE, "--size", "64x48")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "hit mask" in res.stdout and "FAIL" not in res.stdout


def test_ops_schema_info():
    ops = run_cli("ops")
    assert ops.returncode == 0 and "rounded_box" in ops.stdout
    table = json.loads(run_cli("ops", "--json").stdout)
    assert [row["op"] for row in table] == [op.name for op in sdfc.OPS]
    schema = json.loads(run_cli("schema").stdout)
    assert schema == sdfc.schema()
    info = json.loads(run_cli("info", "--json").stdout)
    assert info["gl"]["renderer"] and "Glslang" in info["glslang"]
    scene_info = json.loads(run_cli("info", SHOWCASE, "--json").stdout)
    assert scene_info["lipschitz"] == 1.0 and scene_info["field"] == "bound"
    assert "difference" in scene_info["inexact_ops"]


def test_python_m_and_help():
    res = run_cli("--help")
    assert res.returncode == 0
    for cmd in ("render", "compile", "check", "ops", "schema", "info"):
        assert cmd in res.stdout
        assert run_cli(cmd, "--help").returncode == 0


def test_no_egl_is_exit_3_with_install_hint(tmp_path):
    env = {"SDFC_LIBEGL": "/nonexistent/libEGL.so.1"}
    res = run_cli("render", SHOWCASE, "-o", tmp_path / "x.png", env=env)
    assert res.returncode == 3, res.stderr
    assert "EGL" in res.stderr and "apt-get install libegl1" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
    assert not list(tmp_path.iterdir())
    assert run_cli("info", env=env).returncode == 3


def test_egl_by_soname_first_then_as_glcontext_finds_it(monkeypatch, gl_ready):
    """The context is asked of glcontext's EGL backend with the libraries'
    sonames (no ctypes.util, no ldconfig run), and where those do not load,
    of moderngl as glcontext finds them itself; with one of glcontext's own
    variables set, of moderngl only.  (The stand-in hands back the process's
    context: a new one would become current.)"""
    from sdfc.gl import runner

    existing = runner.context()
    asked = []

    def create(device, names, direct):
        asked.append((names, direct))
        if direct:
            raise Exception("libEGL.so.1 not loaded")
        return existing

    monkeypatch.setattr(runner, "_create", create)
    monkeypatch.setattr(runner, "_contexts", {})
    monkeypatch.delenv("SDFC_LIBEGL", raising=False)
    monkeypatch.delenv("SDFC_LIBGL", raising=False)
    assert runner.context() is existing
    assert asked == [({"libegl": "libEGL.so.1", "libgl": "libGL.so.1"}, True), ({}, False)]
    asked.clear()
    monkeypatch.setattr(runner, "_contexts", {})
    monkeypatch.setenv("GLCONTEXT_DEVICE_INDEX", "0")
    assert runner.context() is existing
    assert asked == [({}, False)]


def test_the_direct_egl_context_draws(gl_ready):
    """A context made by glcontext's EGL backend and handed to moderngl, as the
    first try makes it, is a working OpenGL 3.3 context (in a process of its
    own: a second context would become this one's current)."""
    code = ("from sdfc.gl import runner; import moderngl; "
            "ctx = runner._create(None, dict(runner.DEFAULT_LIBRARIES), True); "
            "fbo = ctx.simple_framebuffer((4, 4)); fbo.use(); ctx.clear(0.25, 0.5, 1.0, 1.0); "
            "print(ctx.version_code, list(fbo.read(components=4)[:4]))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    version, pixel = done.stdout.split(" ", 1)
    assert int(version) >= 330
    assert pixel.strip() == "[64, 128, 255, 255]"


def test_outputs_get_the_usual_permissions(tmp_path):
    out = tmp_path / "s.png"
    assert run_cli("render", SHOWCASE, "-o", out, "--size", "8x6").returncode == 0
    assert out.stat().st_mode & 0o777 == 0o666 & ~_umask()


def _umask() -> int:
    import os

    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_check_compares_fields_inside_shapes(gl_ready):
    """`sdfc check` draws a third of its points inside the shapes and a third
    near the surface, where uniform points in the box would rarely fall."""
    from sdfc import compare

    thin = sdfc.Scene(sdfc.box(size=(2.0, 0.05, 2.0)))
    pts, size, inside = compare.field_points(thin, 900)
    f = thin.distance(pts, "numpy")
    assert len(pts) == 900 and inside == 300
    assert np.all(f[:300] < 0) and np.all(np.abs(f[300:600]) < 0.02 * size)
    out = run_cli("check", ROOT / "scenes" / "bend.json", "--size", "32x24")
    assert out.returncode == 0
    m = re.search(r"\((\d+) of 4096 points inside\)", out.stdout)
    assert m and int(m.group(1)) > 1000
