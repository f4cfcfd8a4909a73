"""Tracers: march, sphere, enhanced and segment trace the same pictures on the GPU and
in numpy, count the same field evaluations, and never step through a surface."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ROOT, run_cli
from conftest import SCENES as ALL_SCENES

import sdfc
from sdfc.core.errors import SceneError
from sdfc.frontend.settings import TRACERS

SIZE = (64, 48)
# A representative subset of scenes/ (the whole directory x 3 tracers would
# take minutes): exact primitives, a plane at grazing angles, CSG, smooth
# blends, blobs, repetition, deformations, noise and the showcase.
NAMES = ("sphere", "torus", "plane", "union", "smooth_union", "difference", "blend",
         "blob_creature", "repeat", "twist", "bend", "displace", "warp_noise", "showcase")
SCENES = [ROOT / "scenes" / f"{n}.json" for n in NAMES]
# March needs enough fixed steps to cross the scenes; at 1,200 evaluations a
# pixel its numpy reference is slow on the heaviest fields, which it skips.
SETTINGS = {"march": {"max_steps": 1200}, "sphere": {}, "enhanced": {}, "segment": {}}
MARCH_SKIP = {"blob_creature", "displace", "warp_noise"}
CASES = [pytest.param(p, tr, id=f"{p.stem}-{tr}") for p in SCENES for tr in TRACERS
         if not (tr == "march" and p.stem in MARCH_SKIP)]


@pytest.mark.parametrize(("path", "tracer"), CASES)
def test_gpu_matches_numpy(gl_ready, path, tracer):
    scene = sdfc.load(path)
    opts = dict(tracer=tracer, **SETTINGS[tracer])
    gpu = scene.render(*SIZE, backend="gl", **opts)
    ref = scene.render(*SIZE, backend="numpy", **opts)
    assert ref["hit"].any(), "the scene shows nothing"
    assert np.mean(gpu["hit"] == ref["hit"]) >= 0.995
    assert np.mean(np.abs(gpu["evals"] - ref["evals"]) <= 1) >= 0.99
    assert np.mean(np.abs(gpu["steps"] - ref["steps"]) <= 1) >= 0.99


# Every scene with every tracer, tracing only (no shadows or occlusion), small.
# March takes steps of 0.05: llvmpipe caps the loop iterations of a pixel
# (about 65,000), and a Bezier evaluation runs about 60 of them, so 1,200
# steps of a curve scene would be cut short on llvmpipe (not on a GPU).
ALL = [pytest.param(p, tr, id=f"{p.stem}-{tr}") for p in ALL_SCENES for tr in TRACERS]
ALL_SETTINGS = {"march": {"max_steps": 400, "march_step": 0.05}}


@pytest.mark.parametrize(("path", "tracer"), ALL)
def test_every_scene_every_tracer(gl_ready, path, tracer):
    scene = sdfc.load(path)
    opts = dict(tracer=tracer, shadow_steps=0, ao_samples=0, **ALL_SETTINGS.get(tracer, {}))
    gpu = scene.render(32, 24, backend="gl", **opts)
    ref = scene.render(32, 24, backend="numpy", **opts)
    assert ref["hit"].any(), "the scene shows nothing"
    assert np.mean(gpu["hit"] == ref["hit"]) >= 0.995
    assert np.mean(np.abs(gpu["evals"] - ref["evals"]) <= 1) >= 0.99


@pytest.mark.parametrize(("path", "tracer"), [c for c in CASES if c.values[0].stem in
                                             NAMES[:10]])
def test_no_step_through(gl_ready, path, tracer):
    # A converged reference: sphere tracing with a tiny epsilon and many steps
    # finds the first surface along each ray.  No tracer may end beyond it.
    scene = sdfc.load(path)
    exact = scene.render(*SIZE, backend="numpy", tracer="sphere", epsilon=1e-6,
                         max_steps=10000, shadow_steps=0, ao_samples=0)
    got = scene.render(*SIZE, backend="gl", tracer=tracer, shadow_steps=0, ao_samples=0,
                       **SETTINGS[tracer])
    t_ref = np.where(exact["hit"], exact["t"], np.inf)
    tol = 1e-3 * np.maximum(t_ref, 1) + 2 * scene.settings.epsilon
    allowed = 0.0
    if tracer == "march":
        # A fixed step may land inside the epsilon band at a grazing angle,
        # and skip a sliver thinner than a step at a silhouette.
        tol = tol + 0.5 * scene.settings.march_step
        allowed = 0.005
    beyond = got["t"] > t_ref + tol
    assert np.mean(beyond) <= allowed, f"{np.sum(beyond)} rays went through a surface"


def test_enhanced_needs_fewer_evaluations(gl_ready):
    scene = sdfc.load(ROOT / "scenes" / "blend.json")
    plain = scene.render(*SIZE, tracer="sphere", shadow_steps=0, ao_samples=0)
    fast = scene.render(*SIZE, tracer="enhanced", shadow_steps=0, ao_samples=0)
    assert np.mean(fast["hit"] == plain["hit"]) >= 0.995
    assert fast["steps"].mean() < 0.8 * plain["steps"].mean()


def test_relaxation_one_is_sphere_tracing(gl_ready):
    scene = sdfc.load(ROOT / "scenes" / "twist.json")
    a = scene.render(*SIZE, tracer="sphere")
    b = scene.render(*SIZE, tracer="enhanced", relaxation=1.0)
    np.testing.assert_array_equal(a["steps"], b["steps"])


def test_march_refines_to_epsilon(gl_ready):
    scene = sdfc.Scene(sdfc.sphere(radius=1.0), camera=sdfc.Camera(eye=(0, 0, 4)))
    img = scene.render(16, 16, tracer="march", march_step=0.05, shadow_steps=0, ao_samples=0)
    exact = scene.render(16, 16, backend="numpy", epsilon=1e-6, max_steps=10000)
    np.testing.assert_array_equal(img["hit"], exact["hit"])
    hit = img["hit"]
    # Bisection ends in the epsilon band, far closer than a step (the band is
    # wider along the ray at grazing angles).
    err = np.abs(img["t"][hit] - exact["t"][hit])
    assert np.all(err < 0.5 * 0.05)
    assert np.mean(err < 2e-3 * exact["t"][hit]) > 0.8


def test_tracer_in_scene_file_and_errors():
    data = {"scene": {"op": "sphere", "radius": 1}, "render": {"tracer": "enhanced",
                                                                "relaxation": 1.8}}
    scene = sdfc.loads(__import__("json").dumps(data))
    assert scene.settings.tracer == "enhanced" and scene.settings.relaxation == 1.8
    assert sdfc.loads(scene.to_json()).settings == scene.settings
    with pytest.raises(SceneError, match="tracer"):
        sdfc.loads('{"scene": {"op": "sphere", "radius": 1}, "render": {"tracer": "warp"}}')
    with pytest.raises(SceneError):
        scene.render(8, 8, tracer="warp")


def test_cli_tracer_option(gl_ready, tmp_path):
    out = tmp_path / "m.png"
    res = run_cli("render", ROOT / "scenes" / "sphere.json", "-o", out, "--size", "32x24",
                  "--tracer", "enhanced", "-q")
    assert res.returncode == 0, res.stderr
    assert out.exists()
    res = run_cli("check", ROOT / "scenes" / "sphere.json", "--size", "32x24",
                  "--tracer", "march")
    assert res.returncode == 0, res.stdout + res.stderr
    res = run_cli("render", ROOT / "scenes" / "sphere.json", "-o", out, "--tracer", "bogus")
    assert res.returncode == 2 and "bogus" in res.stderr
