"""Rendered images: the GPU and the numpy reference trace the same pictures."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SCENES, scene_ids

import sdfc
from sdfc import compare
from sdfc.core import outputs
from sdfc.gl import runner as gl

SIZE = (120, 90)


@pytest.mark.parametrize("path", SCENES, ids=scene_ids(SCENES))
def test_gpu_render_matches_numpy(gl_ready, path):
    scene = sdfc.load(path)
    gpu = scene.render(*SIZE, backend="gl")
    ref = scene.render(*SIZE, backend="numpy")
    assert gpu["hit"].any(), "the scene shows nothing"
    for check in compare.compare_images(gpu, ref):
        assert check.ok, f"{check.name}: {check.text}"
    # Counts agree too: both run the same loop.
    assert np.mean(gpu["steps"] == ref["steps"]) > 0.99


def test_aovs_have_documented_shapes(gl_ready):
    scene = sdfc.load(SCENES[0])
    img = scene.render(32, 24)
    assert img["color"].shape == (24, 32, 3) and img["color"].dtype == np.float32
    assert img["depth"].shape == (24, 32) and np.all(np.isinf(img["depth"][~img["hit"]]))
    assert img["normal"].shape == (24, 32, 3)
    assert img["steps"].dtype == np.int32 and img["hit"].dtype == bool
    n = np.linalg.norm(img["normal"][img["hit"]], axis=-1)
    np.testing.assert_allclose(n, 1, atol=1e-4)


def test_image_rows_run_top_to_bottom(gl_ready):
    # A sphere above the camera's axis appears in the upper half of the image.
    scene = sdfc.Scene(sdfc.sphere(radius=0.3).translate((0, 1.0, 0)),
                       camera=sdfc.Camera(eye=(0, 0, 5), target=(0, 0, 0)))
    for backend in ("gl", "numpy"):
        hit = scene.render(40, 40, backend=backend)["hit"]
        rows = np.nonzero(hit.any(axis=1))[0]
        assert rows.max() < 20, backend


def test_colour_is_carried_through_unions(gl_ready):
    red, blue = (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)
    root = sdfc.union(sdfc.sphere(radius=0.6, color=red),
                      sdfc.sphere(radius=0.6, color=blue).translate((1.5, 0, 0)))
    scene = sdfc.Scene(root)
    got = scene.evaluate(np.array([[0.0, 0, 0.7], [1.5, 0, 0.7]]), backend="gl")
    np.testing.assert_allclose(got[:, 1:], [red, blue])


def test_inner_colour_wins_over_outer(gl_ready):
    inner = sdfc.sphere(radius=0.5, color=(0.0, 1.0, 0.0))
    root = sdfc.union(inner, sdfc.box(size=(1, 1, 1)).translate((2, 0, 0)), color=(1, 0, 0))
    got = sdfc.Scene(root).evaluate(np.array([[0, 0, 0.6], [2, 0, 0.6]]), backend="gl")
    np.testing.assert_allclose(got[:, 1:], [(0, 1, 0), (1, 0, 0)])


def test_numbers_change_without_recompiling(gl_ready):
    a = sdfc.load(SCENES[-1])
    b = sdfc.Scene(sdfc.sphere(radius=0.5))
    c = sdfc.Scene(sdfc.sphere(radius=0.9))
    assert b.compile() == c.compile()
    b.render(16, 16)
    programs = len(gl._programs)
    img = c.render(16, 16)
    assert len(gl._programs) == programs, "a new number must not compile a new program"
    assert img["hit"].mean() > b.render(16, 16)["hit"].mean()
    assert a.compile() != b.compile()


@pytest.mark.parametrize("samples", [1, 4])
def test_a_render_without_geometry_reads_the_same_colour_and_counts(gl_ready, samples):
    # `sdfc render` writes the colour only: its pass (and every sub-pixel pass
    # of a supersampled one) leaves the geometry layer unread.
    scene = sdfc.load(SCENES[0])
    opts = scene.settings.replace(width=40, height=30, samples=samples)
    full = gl.render(scene.frame, opts)
    lean = gl.render(scene.frame, opts, geometry=False)
    assert {"depth", "normal", "t"} <= set(full) and not {"depth", "normal", "t"} & set(lean)
    assert set(lean) == set(full) - {"depth", "normal", "t"}
    for name in lean:
        np.testing.assert_array_equal(lean[name], full[name], err_msg=name)
    assert full["hit"].any() and not full["hit"].all()


@pytest.mark.parametrize("aov", outputs.AOVS)
def test_each_aov_is_written_from_the_render_its_job_asks_for(gl_ready, aov):
    # A batch job renders with the geometry layer only where its AOVs need it
    # (outputs.needs_geometry): every AOV's file is the same from that render.
    scene = sdfc.load(SCENES[0])
    curvature = outputs.needs_curvature([aov])
    full = scene.render(24, 18, curvature=curvature)
    lean = scene.render(24, 18, curvature=curvature, geometry=outputs.needs_geometry([aov]))
    assert outputs.encode(aov, lean) == outputs.encode(aov, full)


def test_the_reference_leaves_the_same_images_out(gl_ready):
    scene = sdfc.load(SCENES[0])
    gpu = scene.render(24, 18, geometry=False)
    ref = scene.render(24, 18, backend="numpy", geometry=False)
    full = scene.render(24, 18, backend="numpy")
    assert set(ref) == set(gpu) == set(full) - {"depth", "normal", "t"}
    for name in ref:
        np.testing.assert_array_equal(ref[name], full[name], err_msg=name)
