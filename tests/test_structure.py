"""The tracer's two structures (a loop per phase, one call site) draw the same
images as each other and as the numpy reference; the size rule picks between
them; a loop the driver cuts short is reported, never silently different."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest
from conftest import ROOT

import sdfc
from sdfc.compiler.interface import frame_modes
from sdfc.core.errors import TracerWarning
from sdfc.frontend.settings import TRACERS
from sdfc.gl import runner as gl
from sdfc.glsl import codegen as glsl
from sdfc.glsl import validate

SIZE = (40, 30)
NAMES = ("showcase", "blend", "twist", "displace", "repeat")


def _images(scene, structure, **opts):
    settings = scene.settings.replace(width=SIZE[0], height=SIZE[1], **opts)
    return gl.render(scene, settings, structure=structure)


@pytest.mark.parametrize("tracer", TRACERS)
@pytest.mark.parametrize("name", NAMES)
def test_structures_agree(gl_ready, name, tracer):
    scene = sdfc.load(ROOT / "scenes" / f"{name}.json")
    opts = {"tracer": tracer, "shading": "curvature" if name == "blend" else "color"}
    if tracer == "march":
        opts.update(max_steps=400, march_step=0.05)
    loops = _images(scene, "loops", **opts)
    compact = _images(scene, "compact", **opts)
    ref = scene.render(*SIZE, backend="numpy", **opts)
    assert ref["hit"].any()
    for gpu in (loops, compact):
        assert np.mean(gpu["hit"] == ref["hit"]) >= 0.995
        assert np.mean(np.abs(gpu["evals"] - ref["evals"]) <= 1) >= 0.99
        assert np.mean(np.abs(gpu["color"] - ref["color"]).max(-1) <= 8 / 255) >= 0.99
    both = loops["hit"] & compact["hit"]
    assert np.mean(loops["hit"] == compact["hit"]) >= 0.999
    assert np.mean(np.abs(loops["color"] - compact["color"]).max(-1) <= 2 / 255) >= 0.999
    assert np.mean(np.abs(loops["depth"][both] - compact["depth"][both]) < 1e-4) >= 0.999


def test_rule_picks_by_size():
    small = sdfc.load(ROOT / "scenes" / "showcase.json")
    assert glsl.structure_for(small.program) == "loops"
    n = glsl.COMPACT_SIZE // 3 + 10  # a smooth union takes 3 lines a child
    kids = [sdfc.sphere(radius=0.1).translate((0.01 * i, 0, 0)) for i in range(n)]
    big = sdfc.Scene(sdfc.smooth_union(*kids, radius=0.05))
    big = big.replace(settings=big.settings.replace(accel="inline"))
    assert glsl.scene_size(big.program) > glsl.COMPACT_SIZE
    assert glsl.structure_for(big.program) == "compact"
    assert glsl.structure_for(big.program, "loops") == "loops"
    with pytest.raises(ValueError, match="unknown tracer structure"):
        glsl.structure_for(small.program, "fast")


@pytest.mark.parametrize("structure", glsl.STRUCTURES)
@pytest.mark.parametrize("target", glsl.TARGETS)
def test_both_structures_validate(structure, target):
    scene = sdfc.load(ROOT / "scenes" / "showcase.json")
    for tracer in TRACERS:
        modes = frame_modes(scene.settings.replace(tracer=tracer), curvature=True)
        validate.validate(glsl.fragment(scene.program, len(scene.lights), modes, target,
                                        structure=structure), "frag")


def test_modes_are_constants():
    """Tracer, shading and curvature choose code at compile time: no uniform."""
    scene = sdfc.load(ROOT / "scenes" / "showcase.json")
    src = scene.compile("glsl")
    for _, name in glsl.MODE_INPUTS:
        assert re.search(rf"^const \w+ {name} = ", src, re.M)
        assert f"uniform int {name};" not in src and f"uniform bool {name};" not in src
    other = scene.replace(settings=scene.settings.replace(tracer="segment"))
    assert other.compile("glsl") != src


@pytest.mark.parametrize("structure", glsl.STRUCTURES)
def test_cut_loops_are_reported(gl_ready, structure):
    """A march of 1,000 steps through cubic Bezier curves runs more loop
    iterations than llvmpipe allows a pixel; wherever the GPU's steps or ray
    distances differ from numpy's, a TracerWarning must have said so."""
    scene = sdfc.load(ROOT / "scenes" / "bezier3.json")
    opts = {"tracer": "march", "max_steps": 1000, "shadow_steps": 0, "ao_samples": 0}
    settings = scene.settings.replace(width=24, height=18, **opts)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gpu = gl.render(scene, settings, structure=structure)
    ref = scene.render(24, 18, backend="numpy", **opts)
    warned = [w for w in caught if issubclass(w.category, TracerWarning)]
    if np.mean(gpu["steps"] == ref["steps"]) < 0.99:
        assert warned, "the GPU picture differs from numpy and nothing said so"
    if warned:
        assert np.any(gpu["steps"] < ref["steps"])
    assert np.all(gpu["evals"] >= 0)


@pytest.mark.parametrize("tracer", TRACERS)
@pytest.mark.parametrize("shading", ["color", "curvature"])
def test_the_hit_probes_draw_the_phases_pictures(gl_ready, monkeypatch, tracer, shading):
    """A scene function of glsl.PROBE_SIZE or more shades the hit in one loop
    over probes (hit_probes.glsl); with the size raised past it, the same
    scene gets a loop per phase (hit_phases.glsl): every tracer, colour and
    curvature shading, the same hits, colours, depths, evaluations and
    curvatures, and both agree with numpy."""
    scene = sdfc.load(ROOT / "scenes" / "noisy_rock.json")
    assert glsl.probes_for(scene.program, "glsl")
    opts = {"tracer": tracer, "shading": shading}
    if tracer == "march":
        opts.update(max_steps=400, march_step=0.05)
    settings = scene.settings.replace(width=SIZE[0], height=SIZE[1], **opts)
    source = glsl.fragment(scene.program, len(scene.lights), frame_modes(settings))
    probes = gl.render(scene, settings)
    monkeypatch.setattr(glsl, "PROBE_SIZE", glsl.scene_size(scene.program) + 1)
    assert not glsl.probes_for(scene.program, "glsl")
    assert glsl.fragment(scene.program, len(scene.lights), frame_modes(settings)) != source
    phases = gl.render(scene, settings)
    assert probes["hit"].any()
    assert np.mean(probes["hit"] == phases["hit"]) >= 0.999
    both = probes["hit"] & phases["hit"]
    assert np.mean(np.abs(probes["color"] - phases["color"]).max(-1) <= 1 / 255) >= 0.999
    assert np.mean(np.abs(probes["depth"][both] - phases["depth"][both]) < 1e-5) >= 0.999
    assert np.mean(probes["evals"] == phases["evals"]) >= 0.999
    for key in ("normal", "mean_curvature", "gauss_curvature"):  # the latter two: curvature
        assert (key in probes) == (key in phases)
        if key in probes:
            assert np.allclose(probes[key][both], phases[key][both], rtol=1e-4, atol=1e-4), key
    assert ("mean_curvature" in probes) == (shading == "curvature")
    ref = scene.render(*SIZE, backend="numpy", **opts)
    assert np.mean(probes["hit"] == ref["hit"]) >= 0.995
    assert np.mean(np.abs(probes["evals"] - ref["evals"]) <= 1) >= 0.99
    assert np.mean(np.abs(probes["color"] - ref["color"]).max(-1) <= 8 / 255) >= 0.99
