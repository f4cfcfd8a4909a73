"""The package as pip installs it: a wheel holds the GLSL helpers and page
templates beside the code and renders what the checkout renders, and the
editable install (the README's set-up) is a path on sys.path, which every
Python process reads for free, not an import hook it loads at start."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

from conftest import ROOT

SCENE = {"scene": {"op": "smooth_union", "radius": 0.2, "children": [
    {"op": "torus", "major_radius": 0.6, "minor_radius": 0.2},
    {"op": "displace", "amplitude": 0.05, "frequency": 3.0,
     "children": [{"op": "sphere", "radius": 0.5}]}]},
    "render": {"width": 48, "height": 32}}


def _run(cmd: list[str], cwd: Path, env: dict[str, str] | None = None) -> str:
    done = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, env=env, timeout=600)
    assert done.returncode == 0, f"{' '.join(cmd)}:\n{done.stdout}\n{done.stderr}"
    return done.stdout


def test_a_wheel_renders_what_the_checkout_renders(tmp_path):
    # Built from a copy of the sources: a build/ folder left in the checkout
    # could hold files the sources no longer name.
    source = tmp_path / "source"
    for name in ("sdfc", "shaders"):
        shutil.copytree(ROOT / name, source / name, symlinks=True,
                        ignore=shutil.ignore_patterns("__pycache__"))
    for path in ROOT.glob("*"):
        if path.is_file() and path.name in ("pyproject.toml", "README.md", "LICENSE"):
            shutil.copy(path, source / path.name)
    wheels = tmp_path / "wheels"
    _run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(wheels),
          str(source)], tmp_path)
    (wheel,) = wheels.glob("sdfc-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    shaders = {f"sdfc/shaders/{p.name}" for p in (ROOT / "shaders").iterdir() if p.is_file()}
    assert shaders and shaders <= names, sorted(shaders - names)
    code = {p.relative_to(ROOT).as_posix() for p in (ROOT / "sdfc").rglob("*.py")}
    assert code <= names, sorted(code - names)

    site = tmp_path / "site"
    _run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-index",
          "--target", str(site), str(wheel)], tmp_path)
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps(SCENE))
    # The wheel's copy first on the path (before the checkout's editable path).
    env = {"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"}
    where = _run([sys.executable, "-c", "import sdfc.scene, sys; "
                  "print(sys.modules['sdfc'].__file__)"], tmp_path, env)
    assert Path(where.strip()).is_relative_to(site), where
    _run([sys.executable, "-m", "sdfc", "render", str(scene), "-q", "-o",
          str(tmp_path / "wheel.png")], tmp_path, env)
    _run([sys.executable, "-m", "sdfc", "render", str(scene), "-q", "-o",
          str(tmp_path / "checkout.png")], ROOT)
    wheel_png = (tmp_path / "wheel.png").read_bytes()
    assert wheel_png == (tmp_path / "checkout.png").read_bytes()
    # The live view's page from the wheel's templates.
    page = _run([sys.executable, "-c", "from sdfc.view.page import page; "
                 "print(page({'id': 0, 'base': '', 'build': '', 'controls': [], "
                 "'error': None}, 't'))"], tmp_path, env)
    assert page.lstrip().startswith("<!DOCTYPE html>") and "@SDC_" not in page


def test_a_fresh_process_loads_no_import_hook_for_sdfc():
    found = _run([sys.executable, "-c", "import json, sys; "
                  "print(json.dumps([m for m in sys.modules if 'editable' in m] + "
                  "[type(f).__name__ for f in sys.meta_path if 'editable' in "
                  "type(f).__module__]))"], ROOT)
    assert json.loads(found) == []
