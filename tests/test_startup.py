"""What a fresh process imports: ``import sdfc`` nothing but itself, each
command only the modules its work needs (sdfc/core/lazy.py, the facade's
names imported on first use), and the facade's names all there."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT

import sdfc
from sdfc.core import lazy

SPHERE = {"scene": {"op": "sphere", "radius": 1.0}, "render": {"width": 32, "height": 24}}

# Never on the path of a render: the mesher, the batch runner, the live view,
# the numpy evaluators and the parser of the helper files they translate, and
# the libraries of videos and meshes.
FORMULA_PARSER = ("sdfc.core.formulas.syntax", "sdfc.core.formulas.types",
                  "sdfc.core.formulas.emit")
# The readers of the shapes made from files, for a scene that has none.
FILE_READERS = ("sdfc.core.fonts", "sdfc.core.outline_grid", "sdfc.core.pictures",
                "sdfc.core.meshes")
# The records are msgspec Structs, made without exec: Python 3.11 makes each of
# a frozen dataclass's six methods with exec, some 1.2 ms a class here, and the
# 33 records a mesh loads cost 45 ms of every command as dataclasses.
RECORDS = ("dataclasses",)
NOT_FOR_RENDER = ("sdfc.mesh", "sdfc.batch", "sdfc.view", "sdfc.cpu", "sdfc.compare",
                  "imageio", "scipy", "trimesh", "tqdm", "watchfiles", "http.server",
                  *FORMULA_PARSER, *FILE_READERS, *RECORDS)
NOT_FOR_MESH = ("sdfc.batch", "sdfc.view", "sdfc.cpu", "sdfc.compare", "imageio", "PIL",
                "scipy", "trimesh", "tqdm", "watchfiles", "http.server", *FORMULA_PARSER,
                *FILE_READERS, *RECORDS)


def modules_after(code: str) -> list[str]:
    """The modules a fresh interpreter holds after running ``code`` (it may exit)."""
    probe = ("import atexit, json, sys\n"
             "atexit.register(lambda: print('\\n' + json.dumps(sorted(sys.modules))))\n" + code)
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          cwd=ROOT, timeout=300)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def command_modules(*args: str) -> list[str]:
    return modules_after(f"import runpy\nsys.argv = ['sdfc', *{list(args)!r}]\n"
                         "runpy.run_module('sdfc', run_name='__main__')")


def under(found: list[str], prefixes: tuple[str, ...]) -> list[str]:
    return [m for m in found if any(m == p or m.startswith(p + ".") for p in prefixes)]


def test_import_sdfc_imports_nothing_else():
    found = modules_after("import sdfc")
    assert [m for m in found if m.startswith("sdfc")] == ["sdfc"]
    assert under(found, ("numpy", "moderngl", "PIL", "click")) == []


def test_a_render_imports_no_mesher_view_or_batch(tmp_path, gl_ready):
    scene = tmp_path / "sphere.json"
    scene.write_text(json.dumps(SPHERE))
    found = command_modules("render", str(scene), "-o", str(tmp_path / "out.png"), "-q")
    assert (tmp_path / "out.png").stat().st_size > 0
    assert "sdfc.gl.runner" in found
    assert under(found, NOT_FOR_RENDER) == []


def test_a_mesh_imports_no_view_batch_or_images(tmp_path, gl_ready):
    scene = tmp_path / "sphere.json"
    scene.write_text(json.dumps(SPHERE))
    found = command_modules("mesh", str(scene), "-o", str(tmp_path / "out.stl"), "--cells",
                            "16", "-q")
    assert (tmp_path / "out.stl").stat().st_size > 0
    assert "sdfc.mesh.extract" in found
    assert under(found, NOT_FOR_MESH) == []


def test_a_text_scene_loads_the_font_reader_when_it_needs_it(tmp_path, gl_ready):
    scene = ROOT / "scenes" / "text.json"
    found = command_modules("render", str(scene), "-o", str(tmp_path / "out.png"), "-q",
                            "--size", "64x48")
    assert (tmp_path / "out.png").stat().st_size > 0
    assert under(found, FILE_READERS) == ["sdfc.core.fonts", "sdfc.core.outline_grid"]


def test_help_imports_no_command_module():
    found = command_modules("--help")
    assert under(found, ("sdfc.mesh", "sdfc.batch", "sdfc.view", "sdfc.gl", "moderngl")) == []


def test_every_name_of_the_facade_is_there():
    names = sdfc.__all__
    for name in names:
        assert getattr(sdfc, name) is not None, name
    assert {"sphere", "union", "translate", "Scene", "load", "compile", "OPS"} <= set(names)
    assert set(names) <= set(dir(sdfc))
    assert {op.name for op in sdfc.OPS} <= set(names)
    star: dict = {}
    exec("from sdfc import *", star)
    assert set(names) <= set(star)
    with pytest.raises(AttributeError, match="no attribute 'spherre'"):
        sdfc.spherre  # noqa: B018


def test_nodes_and_scenes_from_a_fresh_facade_are_complete():
    """The first name of the facade brings what completes nodes and scenes:
    the builders' methods, a node's call as its field, a scene's notebook page."""
    found = modules_after(
        "import numpy as np\nimport sdfc\n"
        "node = sdfc.sphere(radius=1.0).translate((1, 0, 0))\n"
        "assert abs(float(node(np.zeros((1, 3)))[0])) < 1e-6\n"
        "assert 'iframe' in sdfc.Scene(node)._repr_html_()\n")
    assert "sdfc.view.notebook" in found


def test_a_lazy_module_imports_on_first_use():
    name = "sdfc.frontend.optable"
    found = modules_after(f"from sdfc.core import lazy\nm = lazy.module({name!r})\n"
                          f"assert {name!r} not in sys.modules, 'imported too soon'\n"
                          "assert 'not imported yet' in repr(m)\n"
                          "assert m.markdown().startswith('|')\n")
    assert name in found
    proxy = lazy.Module("sdfc.compare")
    proxy.probe_value = np.pi  # set on the module itself
    try:
        assert sys.modules["sdfc.compare"].probe_value == np.pi
        assert "imported" in repr(proxy) and "probe_value" in dir(proxy)
    finally:
        del proxy.probe_value
    assert not hasattr(sys.modules["sdfc.compare"], "probe_value")
    assert lazy.module("sdfc.compare") is sys.modules["sdfc.compare"]


BLAS_THREADS = """
import atexit, ctypes, runpy, sys

def blas_threads():
    for line in open('/proc/self/maps'):
        path = line.split()[-1]
        if 'openblas' in path.lower() and path.startswith('/'):
            lib = ctypes.CDLL(path)
            for name in ('openblas_get_num_threads', 'openblas_get_num_threads64_',
                         'scipy_openblas_get_num_threads64_', 'scipy_openblas_get_num_threads'):
                if hasattr(lib, name):
                    return getattr(lib, name)()

atexit.register(lambda: print('blas threads', blas_threads()))
sys.argv = ['sdfc', 'ops']
runpy.run_module('sdfc', run_name='__main__')
"""


@pytest.mark.parametrize("asked, threads", [(None, 1), ("2", 2)])
def test_the_command_runs_openblas_on_one_thread_unless_asked(asked, threads):
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    if asked:
        env["OPENBLAS_NUM_THREADS"] = asked
    done = subprocess.run([sys.executable, "-c", BLAS_THREADS], capture_output=True, text=True,
                          cwd=ROOT, env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == f"blas threads {threads}"


GC_PROBE = """
import gc, json
import sdfc  # the package first, as python -m sdfc imports it
before = sum(g["collections"] for g in gc.get_stats())
import sdfc.__main__
print(json.dumps([sum(g["collections"] for g in gc.get_stats()) - before, gc.isenabled(),
                  gc.get_freeze_count()]))
"""


def test_the_command_loads_with_the_collector_off_and_freezes_what_it_loaded():
    done = subprocess.run([sys.executable, "-c", GC_PROBE], capture_output=True, text=True,
                          cwd=ROOT, timeout=300)
    assert done.returncode == 0, done.stderr
    collections, enabled, frozen = json.loads(done.stdout.strip().splitlines()[-1])
    assert collections == 0  # none while the command's modules loaded
    assert enabled  # and on again for the command's work
    assert frozen > 10_000  # the modules' objects, out of its walks


def test_a_mesh_compiles_one_program_whose_textures_keep_one_state(gl_ready, monkeypatch):
    """A process's first mesh pays for one program: the pruning reads the
    blocks' centres through the program that samples the leaves, and every
    data texture it draws from has a height that is not a power of two (llvmpipe
    compiles a variant of the shader for each such state of its textures)."""
    from sdfc.gl import runner as gl

    heights = []
    real = type(gl_ready).texture

    def texture(self, size, *args, **kwargs):
        heights.append(size[1])
        return real(self, size, *args, **kwargs)

    monkeypatch.setattr(type(gl_ready), "texture", texture)
    # Numbers of its own: no earlier test compiled this program.
    node = sdfc.smooth_union(sdfc.sphere(radius=0.8123), sdfc.box(size=0.7123), radius=0.1)
    scene = sdfc.Scene(node)
    before = gl.program_count()
    mesh = scene.mesh(cells=40)
    assert len(mesh.faces) and mesh.check()["closed"]
    assert gl.program_count() == before + 1
    scene.distance(np.zeros((5, 3)), "gl")  # the points program, one row of points
    assert heights and all(h & (h - 1) for h in heights), heights
