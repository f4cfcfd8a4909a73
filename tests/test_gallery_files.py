"""The gallery's scenes of shapes read from files: engraved text, a picture as
relief, an imported mesh under CSG.  Each renders on the GPU as the numpy
reference draws it, exports to Shadertoy code that glslang accepts with
Shadertoy's prologue, and meshes closed, oriented and manifold."""

from __future__ import annotations

import pytest
from conftest import ROOT, run_cli

import sdfc
from sdfc import compare
from sdfc.glsl import export, validate

GALLERY = {
    "engraved_text": ("sdc_text", 0.2),
    "picture_relief": ("sdc_picture", 0.3),
    "mesh_csg": ("sdc_mesh_file", 0.15),
}


@pytest.mark.parametrize("name", sorted(GALLERY))
def test_renders_like_the_reference(gl_ready, name):
    scene = sdfc.load(ROOT / "scenes" / f"{name}.json")
    gpu = scene.render(48, 36)
    ref = scene.render(48, 36, backend="numpy")
    assert gpu["hit"].mean() > GALLERY[name][1]
    assert all(c.ok for c in compare.compare_images(gpu, ref))


@pytest.mark.parametrize("name", sorted(GALLERY))
def test_exports_to_shadertoy(tmp_path, name):
    res = run_cli("compile", ROOT / "scenes" / f"{name}.json", "--target", "shadertoy",
                  "-o", tmp_path / "x.glsl")
    assert res.returncode == 0, res.stderr
    code = (tmp_path / "x.glsl").read_text()
    assert GALLERY[name][0] in code
    validate.validate(export.shadertoy_harness(code), "frag")


@pytest.mark.parametrize("name", sorted(GALLERY))
def test_meshes_watertight(gl_ready, name):
    mesh = sdfc.load(ROOT / "scenes" / f"{name}.json").mesh(cells=72)
    check = mesh.check()
    assert check["closed"] and check["oriented"] and check["manifold"] and check["outward"], check
