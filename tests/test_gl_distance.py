"""``gl.distance``, the fragment-shader evaluation of the distance-only GLSL:
the values of ``gl.evaluate`` bit for bit, on every scene file, a grid scene
(its table on another texture unit) and any number of points."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SCENES, scene_ids
from test_numpy_speedpath import same_bits, sample

import sdfc
from sdfc import compare
from sdfc.gl import runner as gl


@pytest.mark.parametrize("path", SCENES, ids=scene_ids(SCENES))
def test_distance_is_the_evaluated_distance(gl_ready, path):
    scene = sdfc.load(path)
    pts = sample(scene, 3001, seed=11).astype(np.float32)
    got = gl.distance(scene.program, pts)
    assert same_bits(got, gl.evaluate(scene.program, pts)[:, 0])
    assert same_bits(scene.distance(pts, backend="gl"), got)
    _, size = compare.sample_points(scene, 10, seed=1)
    assert compare.compare_fields(got, scene.distance(pts, backend="numpy"), size).ok


def test_a_grid_scene_reads_its_table_beside_the_points(gl_ready):
    kids = [sdfc.box(size=(0.2, 0.3, 0.1)).rotate(axis=(1, 2, 3), angle=10 * k)
            .translate((0.35 * (k % 6), 0.35 * (k // 6), 0)) for k in range(36)]
    scene = sdfc.Scene(sdfc.union(*kids))
    scene = scene.replace(settings=scene.settings.replace(accel="grid"))
    assert scene.program.table is not None
    pts = sample(scene, 5000, seed=2).astype(np.float32)
    assert same_bits(gl.distance(scene.program, pts), gl.evaluate(scene.program, pts)[:, 0])
    assert np.allclose(gl.distance(scene.program, pts), scene.distance(pts), atol=2e-5)


def test_any_number_of_points_in_draws_of_a_few_rows(gl_ready, monkeypatch):
    scene = sdfc.Scene(sdfc.sphere(radius=1.0))
    monkeypatch.setattr(gl, "POINT_ROWS", 2)  # 2,048 points a draw
    for n in (0, 1, gl.TEX_WIDTH + 1, 5000):
        pts = np.random.default_rng(n).uniform(-2, 2, (n, 3)).astype(np.float32)
        got = gl.distance(scene.program, pts)
        assert got.shape == (n,) and got.dtype == np.float32
        assert np.allclose(got, np.linalg.norm(pts, axis=1) - 1.0, atol=1e-6)


@pytest.mark.parametrize("bits", [1, 2])
def test_block_distance_makes_the_points_it_would_be_given(gl_ready, monkeypatch, bits):
    """``gl.block_distance``: the samples of blocks of a grid, their points made
    on the GPU from per-axis tables longer than a texture row (here 3,000
    entries), in draws of a few rows: bit for bit ``gl.distance`` at the same
    float32 points, in block order and C order within a block, all of them or
    those of a list of flat indices; with a clip box, clipped by it."""
    kids = [sdfc.box(size=(0.2, 0.3, 0.1)).rotate(axis=(1, 2, 3), angle=10 * k)
            .translate((0.35 * (k % 6), 0.35 * (k // 6), 0)) for k in range(36)]
    scene = sdfc.Scene(sdfc.union(*kids))
    scene = scene.replace(settings=scene.settings.replace(accel="grid"))
    rng = np.random.default_rng(bits)
    side = 1 << bits
    coords = [np.sort(rng.uniform(-0.5, 2.3, 3000)).astype(np.float32) for _ in range(3)]
    monkeypatch.setattr(gl, "POINT_ROWS", 3)
    for n in (0, 1, 700):
        origins = rng.integers(0, 3000 - side, (n, 3))
        offsets = np.stack(np.meshgrid(*[np.arange(side)] * 3, indexing="ij"), -1)
        index = origins[:, None, :] + offsets.reshape(1, -1, 3)
        pts = np.stack([coords[a][index[..., a]] for a in range(3)], -1).reshape(-1, 3)
        got = gl.block_distance(scene.program, origins, coords, bits)
        assert got.shape == (n * side ** 3,) and got.dtype == np.float32
        assert same_bits(got, gl.distance(scene.program, pts))
        # Some of the samples, by their flat indices.
        some = np.flatnonzero(rng.random(n * side ** 3) < 0.3)
        picked = gl.block_distance(scene.program, origins, coords, bits, samples=some)
        assert same_bits(picked, got[some])
        # With a clip box: max(distance, the box's exact distance), the latter
        # written here from its definition (float64).
        centre, half = np.array([0.9, 1.1, 0.8]), np.array([0.7, 0.5, 0.9])
        q = [np.abs(coords[a].astype(np.float64) - centre[a]) - half[a] for a in range(3)]
        clipped = gl.block_distance(scene.program, origins, coords, bits,
                                    clip=[x.astype(np.float32) for x in q])
        qp = np.abs(pts.astype(np.float64) - centre) - half
        box = np.linalg.norm(np.maximum(qp, 0), axis=1) + np.minimum(qp.max(axis=1), 0)
        assert np.allclose(clipped, np.maximum(got, box), rtol=0, atol=1e-6)
        if n > 100:
            assert (box > got).mean() > 0.2  # the clip decides many of these


def test_a_zero_keeps_its_sign(gl_ready):
    # On the plane a difference cuts with, inside the sphere, the field is
    # max(-1, -(+0)) = -0.0: the draws' blend (runner._draw_rows) keeps every
    # bit of a fragment's value, its sign among them.
    scene = sdfc.Scene(sdfc.difference(sdfc.sphere(1.0), sdfc.plane((0, 0, 1), 0.0)))
    coords = [np.array([0.0, 0.25], np.float32), np.array([0.0, 0.5], np.float32),
              np.array([0.0, 0.5], np.float32)]
    pts = np.stack(np.meshgrid(*coords, indexing="ij"), -1).reshape(-1, 3)
    want = gl.evaluate(scene.program, pts)[:, 0]
    assert np.signbit(want[pts[:, 2] == 0]).all() and (want[pts[:, 2] == 0] == 0).all()
    assert same_bits(gl.distance(scene.program, pts), want)
    blocks = gl.block_distance(scene.program, np.zeros((1, 3), np.int32), coords, 1)
    assert same_bits(blocks, want)
