"""The hand-written twins of bench/bench_handwritten.py draw what sdfc draws:
each shader, run through the benchmark's own EGL path at a tiny size, agrees
with sdfc's numpy reference render of its scene, and every shader the
benchmark runs passes glslangValidator."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from conftest import ROOT

from sdfc.glsl import validate

sys.path.insert(0, str(ROOT / "bench"))

import bench_handwritten as bench  # noqa: E402

SIZE = (64, 48)


@pytest.fixture(scope="module")
def scenes():
    return {name: case.scene() for name, case in bench.CASES.items()}


def to_bytes(color: np.ndarray) -> np.ndarray:
    """(H, W, 3) float colour in [0, 1] as an RGBA8 framebuffer stores it."""
    return np.floor(np.clip(color, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


@pytest.mark.parametrize("name", list(bench.CASES))
def test_handwritten_shader_draws_the_scene(gl_ready, scenes, name):
    scene = scenes[name]
    ref = scene.render(*SIZE, backend="numpy")
    assert ref["hit"].any() and not ref["hit"].all(), "the view should show scene and sky"
    want = to_bytes(ref["color"])
    got = bench.render_egl(bench.handwritten(bench.CASES[name]), SIZE)
    assert got.shape == want.shape
    assert bench.agreement(got, want, 8) >= 0.97
    # A faithful twin draws sdfc's picture to rounding; a wrong constant (a
    # shadow k of 6 instead of 8, AO samples 0.04 apart instead of 0.03) moves
    # a few per cent of the pixels by a few levels.
    assert bench.agreement(got, want, 2) >= 0.99


@pytest.mark.parametrize("name", list(bench.CASES))
def test_benchmarked_shaders_pass_glslang(scenes, name):
    validate.validate(bench.VERTEX, "vert")
    validate.validate(bench.generated(scenes[name]).fragment, "frag")
    validate.validate(bench.handwritten(bench.CASES[name]).fragment, "frag")


def test_handwritten_grid_lists_give_the_exact_union():
    # Every cell's list holds the nearest child of every point in the cell.
    prims = bench.grid_primitives()
    table = bench.grid_channel()
    centre = np.array([p[1] for p in prims])
    size = np.array([(p[2][0],) * 3 if p[0] == "sphere" else p[2] for p in prims])
    is_box = np.array([p[0] == "box" for p in prims])

    def distance(p, c, s, box):
        q = p - c
        b = np.abs(q) - s
        d_box = np.minimum(b.max(-1), 0) + np.linalg.norm(np.maximum(b, 0), axis=-1)
        return np.where(box, d_box, np.linalg.norm(q, axis=-1) - s[..., 0])

    rng = np.random.default_rng(3)
    points = rng.uniform(bench.BOUND_LO, bench.BOUND_HI, (2000, 3))
    exact = distance(points[:, None], centre, size, is_box).min(1)
    cell = np.minimum(((points - bench.GRID_LO) / bench.GRID_CELL).astype(int),
                      bench.GRID_DIM - 1)
    spans = table[cell[:, 2], cell[:, 0] + bench.GRID_DIM * cell[:, 1]]
    for p, d, (x0, row, count, _) in zip(points, exact, spans, strict=True):
        entries = table[int(row), int(x0):int(x0) + 2 * int(count)]
        head, dims = entries[0::2], entries[1::2]
        got = distance(p, head[:, :3], dims[:, :3], head[:, 3] > 0.5).min()
        assert got == pytest.approx(d, abs=1e-5)
