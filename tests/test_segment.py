"""Local Lipschitz bounds along segments (segment tracing): every rule is sound,
measured on random segments, and local (smaller than the global bound)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ROOT, SCENES, random_tree, scene_ids

import sdfc
from sdfc import compare
from sdfc.compiler.segment import local_digests
from sdfc.core.nodes import make
from sdfc.cpu import reference

SAMPLES = 33  # points along each segment


def segments(scene: sdfc.Scene, n: int, seed: int):
    """Random segments: starts around the scene, unit directions, lengths from
    a thousandth of the scene's size to twice it."""
    rng = np.random.default_rng(seed)
    start, size = compare.sample_points(scene, n, seed=seed)
    d = rng.normal(size=start.shape)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    length = size * np.exp(rng.uniform(np.log(1e-3), np.log(2.0), n))
    return start, d, length


def worst_ratio(scene: sdfc.Scene, n: int = 1500, seed: int = 0) -> float:
    """Largest measured slope of f along a segment over its bound K (<= 1 when
    sound).  Slopes between neighbouring samples are at most the largest
    derivative on the segment (mean value theorem)."""
    a, d, length = segments(scene, n, seed)
    k = reference.local_bound(scene.program, a, d, length)
    u = np.linspace(0, 1, SAMPLES)
    pts = a[:, None, :] + d[:, None, :] * (length[:, None] * u)[..., None]
    f = reference.evaluate(scene.program, pts.reshape(-1, 3))[:, 0].reshape(n, SAMPLES)
    slope = np.max(np.abs(np.diff(f, axis=1)), axis=1) / (length / (SAMPLES - 1))
    return float(np.max(slope / np.maximum(k, 1e-300)))


@pytest.mark.parametrize("path", SCENES, ids=scene_ids(SCENES))
def test_local_bound_is_sound_on_every_scene(path):
    assert worst_ratio(sdfc.load(path)) <= 1 + 1e-6


def _local_leaves() -> list:
    names = ("plane", "sphere", "blend", "blob_segment", "blob_creature")
    return [sdfc.load(ROOT / "scenes" / f"{n}.json").root for n in names]


@pytest.mark.parametrize("seed", range(6))
def test_local_bound_is_sound_on_random_compositions(seed):
    rng = np.random.default_rng(700 + seed)
    leaves = _local_leaves()
    parts = [random_tree(rng, depth=2) for _ in range(2)]
    parts += [leaves[i].translate(tuple(rng.uniform(-0.5, 0.5, 3)))
              .rotate(tuple(rng.normal(size=3)), float(rng.uniform(0, 180)))
              .scale(float(rng.uniform(0.5, 2.0)))
              for i in rng.choice(len(leaves), 2, replace=False)]
    op = ("union", "smooth_union", "intersection", "difference")[seed % 4]
    params = {"radius": 0.2} if op.startswith("smooth") else {}
    root = make(op, params, tuple(parts))
    if seed % 2:
        root = make("displace", {"amplitude": 0.05, "frequency": 2.0}, (root,))
    scene = sdfc.Scene(root)
    assert local_digests(scene.program.lowered.root), "no local rule to test"
    assert worst_ratio(scene, seed=seed) <= 1 + 1e-6


def test_a_wrong_rule_is_caught(monkeypatch):
    # The measurement can fail: a plane rule that claims half its slope.
    scene = sdfc.load(ROOT / "scenes" / "plane.json")
    assert worst_ratio(scene) <= 1 + 1e-6
    sound = reference.HELPERS["sdc_seg_plane"]
    monkeypatch.setitem(reference.HELPERS, "sdc_seg_plane", lambda *a: 0.5 * sound(*a))
    scene = sdfc.Scene(sdfc.load(ROOT / "scenes" / "plane.json").root.translate((0, 0.1, 0)))
    assert worst_ratio(scene) > 1.5


def ten_blobs() -> sdfc.Scene:
    rng = np.random.default_rng(3)
    blobs = [sdfc.blob(centre=tuple(rng.uniform(-2, 2, 3)), radius=1.0) for _ in range(10)]
    return sdfc.Scene(sdfc.blend(*blobs, threshold=0.5))


def test_blend_bound_is_local():
    # Short segments inside the supports meet a few of them: K is far below
    # the global bound 1.
    scene = ten_blobs()
    _, d, _ = segments(scene, 4000, 1)
    rng = np.random.default_rng(2)
    centres = np.array([c.param_dict()["centre"] for c in scene.root.children])
    a = centres[rng.integers(10, size=4000)] + 0.5 * d[::-1]
    k = reference.local_bound(scene.program, a, d, np.full(len(a), 0.05))
    assert np.median(k) < 0.4
    assert np.all(k <= 1.0 + 1e-6)


def test_plane_bound_is_directional():
    scene = sdfc.Scene(sdfc.plane(normal=(0, 1, 0)))
    d = np.array([[1.0, 0.01, 0.0], [0.0, 1.0, 0.0]])
    k = reference.local_bound(scene.program, np.zeros((2, 3)), d, np.ones(2))
    np.testing.assert_allclose(k, [0.01, 1.0])


def test_segment_tracer_cuts_evaluations(gl_ready):
    # On a blend, sphere tracing with the global bound needs more than twice
    # the evaluations, and its |f| < epsilon t (f divided by the sum of all
    # slopes) lets rays stop short of the surface; segment tracing agrees
    # with the converged reference.
    scene = ten_blobs()
    opts = dict(shadow_steps=0, ao_samples=0)
    exact = scene.render(64, 48, tracer="sphere", epsilon=1e-6, max_steps=10000, **opts)
    plain = scene.render(64, 48, tracer="sphere", **opts)
    seg = scene.render(64, 48, tracer="segment", **opts)
    assert np.mean(seg["hit"] == exact["hit"]) >= 0.99
    assert seg["evals"].mean() < 0.5 * plain["evals"].mean()
