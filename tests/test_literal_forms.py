"""The literal forms of baked-in numbers (sdfc/glsl/literal_forms.py): the
GLSL they write, and the field of a baked program against the uniform one
and against numpy at the same points."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SCENES, scene_ids

import sdfc
from sdfc import compare
from sdfc.gl import runner as gl
from sdfc.glsl import literal_forms


def test_uniform_scale_is_one_multiply_and_add():
    rows = [(2.0, 0.0, 0.0, 1.0), (0.0, 2.0, 0.0, -0.5), (0.0, 0.0, 2.0, 0.0)]
    assert literal_forms.affine(["p"], rows) == "p * 2.0 + vec3(1.0, -0.5, 0.0)"


def test_zero_entries_and_unit_factors_are_dropped():
    rows = [(0.5, 0.0, -0.5, 0.0), (0.0, 1.0, 0.0, 0.25), (0.0, 0.0, -1.0, -3.0)]
    assert literal_forms.affine(["q"], rows) == \
        "vec3(0.5 * q.x - 0.5 * q.z, q.y + 0.25, -q.z - 3.0)"


def test_full_matrix_keeps_the_helper():
    rows = [(0.9, 0.1, 0.2, 0.0), (0.1, 0.8, 0.3, 0.0), (0.2, 0.3, 0.7, 1.0)]
    assert literal_forms.affine(["p"], rows) is None
    assert literal_forms.form("sdc_sphere", ["p"], [(1.0,)]) is None


def test_planes_along_an_axis_read_one_component():
    assert literal_forms.plane(["p"], [(0.0, 1.0, 0.0), (-1.0,)]) == "p.y + 1.0"
    assert literal_forms.plane(["p"], [(0.0, 0.0, -1.0), (2.0,)]) == "-p.z - 2.0"
    assert literal_forms.plane(["p"], [(0.6, 0.8, 0.0), (0.0,)]) is None


def _uses_a_form(scene: sdfc.Scene) -> bool:
    return any(line.helper in literal_forms.FORMS and line.slots
               for fn in scene.program.functions for line in fn.lines)


FORM_SCENES = [p for p in SCENES if _uses_a_form(sdfc.load(p))]


def test_scene_files_exercise_every_form():
    helpers = {line.helper for p in FORM_SCENES for fn in sdfc.load(p).program.functions
               for line in fn.lines}
    assert set(literal_forms.FORMS) <= helpers
    shadertoy = sdfc.compile(sdfc.load(next(p for p in SCENES if p.stem == "showcase")),
                             target="shadertoy")
    assert "sdc_plane(" not in shadertoy.split("float sdc_dist(")[1].split("\n}\n")[0]


@pytest.mark.parametrize("path", FORM_SCENES, ids=scene_ids(FORM_SCENES))
def test_baked_field_equals_the_uniform_one(gl_ready, path):
    scene = sdfc.load(path)
    pts, size = compare.sample_points(scene, 4000, seed=3)
    pts = pts.astype(np.float32)
    baked = gl.evaluate(scene.program, pts, inline=True)[:, 0]
    uniform = gl.evaluate(scene.program, pts)[:, 0]
    ref = scene.evaluate(pts, backend="numpy")[:, 0]
    # Only the order of a sum differs: a few float32 ulps of the scene's size.
    assert np.max(np.abs(baked - uniform)) <= 3.2e-6 * max(size, 1.0)
    assert compare.compare_fields(baked, ref, size).ok


def test_twists_about_an_axis_turn_two_components():
    assert literal_forms.twist(["p"], [(0.0, 1.0, 0.0), (1.5,), (0.5,)]) == \
        "sdc_twist_axial(p.yzx, 1.5, 0.5).zxy"
    assert literal_forms.twist(["p"], [(1.0, 0.0, 0.0), (2.0,), (0.25,)]) == \
        "sdc_twist_axial(p.xyz, 2.0, 0.25)"
    assert literal_forms.twist_outside(["q"], [(0.0, 0.0, 1.0), (1.0,), (0.5,)]) == \
        "(length(q.xy) - 0.5)"
    for axis in [(0.0, -1.0, 0.0), (0.6, 0.8, 0.0)]:
        assert literal_forms.twist(["p"], [axis, (1.0,), (1.0,)]) is None
        assert literal_forms.twist_outside(["p"], [axis, (1.0,), (1.0,)]) is None


@pytest.mark.parametrize("axis", [(1, 0, 0), (0, 1, 0), (0, 0, 1), (0, 0, -1)])
def test_a_baked_twist_about_each_axis_is_the_helper(gl_ready, axis):
    """Points inside, on and outside the twisted region (radius 0.9 about the
    axis), through the baked form, the helper with uniforms and numpy."""
    shape = sdfc.box(size=(0.6, 1.8, 0.3)).rotate(axis=(1, 1, 0), angle=30)
    scene = sdfc.Scene(sdfc.twist(shape, axis=axis, rate=70.0) | sdfc.sphere(radius=0.2))
    assert _uses_a_form(scene)
    rng = np.random.default_rng(5)
    pts = rng.uniform(-1.5, 1.5, (4000, 3)).astype(np.float32)
    baked = gl.evaluate(scene.program, pts, inline=True)[:, 0]
    uniform = gl.evaluate(scene.program, pts)[:, 0]
    ref = scene.evaluate(pts, backend="numpy")[:, 0]
    assert np.max(np.abs(baked - uniform)) <= 1e-5
    assert np.max(np.abs(baked - ref)) <= 1e-5
