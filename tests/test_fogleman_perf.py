"""What makes fogleman/sdf's scripts fast over sdfc, checked for soundness (no
timings): the mesher's ranges of a field over balls (sdfc/mesh/intervals.py)
hold every value of the field in each ball, measured by dense samples of the
ball against the whole scene's numpy reference in float64; a mesh pruned by
them is the dense grid's mesh; and they are narrower than the global test
where a steep part stays away."""

from __future__ import annotations

import numpy as np
import pytest

import sdfc
import sdfc.fogleman as fg
from sdfc.cpu import reference
from sdfc.gl import runner as gl
from sdfc.mesh import UnsoundBound, grid, intervals

rng = np.random.default_rng(11)


def _pawn_section(m, z0, z1, d0, d1, e):
    f = m.cylinder(d0 / 2).transition_linear(m.cylinder(d1 / 2), m.Z * z0, m.Z * z1, e)
    return f & m.slab(z0=z0, z1=z1)


# Scenes whose bound exceeds 1, each exercising rules of the ranges.
SCENES = {
    "pawn_sections": lambda m: _pawn_section(m, 0, 0.2, 1, 1.25, m.ease.linear).union(
        _pawn_section(m, 0.2, 0.25, 1.25, 1, m.ease.out_quad), k=0.05) | m.sphere(0.3).translate(
        m.Z * 0.5),
    "transition_back": lambda m: m.capped_cylinder((0, 0, -0.7), (0, 0, 0.7), 0.5)
    .transition_linear(m.box((0.5, 0.7, 1.4)), (0, 0, -0.1), (0.1, 0, 0.1), m.ease.in_out_back),
    "transition_radial": lambda m: m.capped_cylinder((0, 0, -0.7), (0, 0, 0.7), 0.6)
    .transition_radial(m.box((0.5, 0.7, 1.4)), 0.2, 0.3, m.ease.out_elastic),
    "knurl": lambda m: (m.rounded_cylinder(0.6, 0.05, 1.6) - (
        m.box((0.3, 0.3, 1.6)).rotate(m.pi / 4).circular_array(8, 0.6).twist(1.5)).k(0.05)),
    "twist_moved": lambda m: m.box((0.6, 0.3, 1.2)).twist(2.0).rotate(0.4, (1, 1, 0))
    .translate((0.2, -0.1, 0.3)),
    "twist_quarter_turn": lambda m: m.box((0.6, 0.3, 1.2)).twist(2.0).rotate(m.pi / 2, m.X)
    .translate((0.2, -0.1, 0.3)),
    "folds": lambda m: m.intersection(
        m.difference(m.sphere(0.9).twist(1.2), m.box(0.5).twist(2), k=0.1),
        m.slab(z0=-0.5).k(0.1), m.box(1.5).twist(0.5)),
    "morph_shell": lambda m: m.blend(m.box(0.8).twist(1.7), m.sphere(0.6), k=0.3).shell(0.1)
    .dilate(0.05),
    "scaled": lambda m: _pawn_section(m, -0.3, 0.1, 1, 0.6, m.ease.in_quad).scale(1.7)
    .rotate(0.3),
}


def _ball_points(centres: np.ndarray, r: float, k: int) -> np.ndarray:
    """k points in each ball (half of them on its sphere), (len(centres), k, 3)."""
    d = rng.normal(size=(len(centres), k, 3))
    d /= np.linalg.norm(d, axis=2, keepdims=True)
    s = np.where(np.arange(k) % 2 == 0, 1.0, rng.random(k) ** (1 / 3))
    return centres[:, None, :] + d * (r * s)[None, :, None]


def _ranges(node, backend):
    program = sdfc.Scene(node).program
    if backend == "gl":
        evaluate = gl.distance
    else:
        def evaluate(p, x):
            return reference.evaluate(p, x)[:, 0]
    found = intervals.ranges(program.lowered, evaluate)
    assert found is not None and found.leaves >= 1
    return program, found


@pytest.mark.parametrize("backend", ["numpy", "gl"])
@pytest.mark.parametrize("name", sorted(SCENES))
def test_ranges_hold_every_value_in_the_ball(name, backend, gl_ready):
    node = SCENES[name](fg).node
    program, found = _ranges(node, backend)
    lo_box, hi_box = (np.asarray(b) for b in program.bounds)
    span = np.where(np.isfinite(hi_box - lo_box), hi_box - lo_box, 3.0)
    middle = np.where(np.isfinite(lo_box + hi_box), (lo_box + hi_box) / 2, 0.0)
    for r in (0.4, 0.05, 0.01):
        centres = middle + (rng.random((300, 3)) - 0.5) * span * 1.2
        lo, hi = found(centres, r)
        pts = _ball_points(centres, r, 64)
        f = reference.evaluate(program, pts.reshape(-1, 3))[:, 0].reshape(len(centres), -1)
        assert np.all(f >= lo[:, None]), (r, (lo[:, None] - f).max())
        assert np.all(f <= hi[:, None]), (r, (f - hi[:, None]).max())
        # The slope's bound on the ball holds between any two of its points.
        slope = found.slope(centres, r)
        other = _ball_points(centres, r, 64)
        g = reference.evaluate(program, other.reshape(-1, 3))[:, 0].reshape(len(centres), -1)
        gap = np.linalg.norm(pts - other, axis=2)
        assert np.all(np.abs(f - g) <= slope[:, None] * gap * (1 + 1e-6) + 1e-6), r
        assert np.all(slope <= program.lipschitz * (1 + 1e-9))
        # Never wider than the global test, and centred on the field's value.
        v = reference.evaluate(program, centres)[:, 0]
        reach = program.lipschitz * r
        assert np.all(lo >= v - reach * (1 + 1e-4) - 1e-4)
        assert np.all(hi <= v + reach * (1 + 1e-4) + 1e-4)


def test_ranges_are_narrow_where_the_steep_part_is_away(gl_ready):
    """The pawn's steepest section (a bound near 40 for its ramp 0.05 long) does
    not widen the range of a ball far from its ramp, nor much within it."""
    node = SCENES["pawn_sections"](fg).node
    program, found = _ranges(node, "numpy")
    assert program.lipschitz > 15
    r = 0.02
    centres = np.column_stack([rng.uniform(-0.7, 0.7, 2000), rng.uniform(-0.1, 0.6, 2000),
                               rng.uniform(-0.7, 0.7, 2000)])  # sdfc's frame: Y up
    lo, hi = found(centres, r)
    width = (hi - lo) / (2 * r)  # the slope the range amounts to
    assert np.median(width) < 2.5
    ramp = (centres[:, 1] > 0.2) & (centres[:, 1] < 0.25)
    assert np.median(width[ramp]) < program.lipschitz / 3


PLAIN = {  # bound 1 and beyond, no ranges: sub-blocks by the global bound
    "gear": lambda m: (m.sphere(1.6) & m.slab(z0=-0.4, z1=0.4).k(0.1)) - m.cylinder(0.2)
    .circular_array(12, 1.1).k(0.05),
    "torus": lambda m: m.torus(1, 0.25).translate((0.1, 0, 0)),
    "twisted": lambda m: m.box((0.5, 0.3, 1.4)).twist(1.0).scale((1, 1.3, 1)),
}


@pytest.mark.parametrize("fine", [False, True])
@pytest.mark.parametrize("backend", ["gl", "numpy"])
@pytest.mark.parametrize("name", ["pawn_sections", "knurl", "folds", *PLAIN])
def test_a_pruned_mesh_is_the_dense_mesh(name, backend, fine, gl_ready, monkeypatch):
    """Ranges, the leaves and their sub-blocks (and with ``fine`` the passes
    that find the samples marching cubes reads) leave out only what a dense
    grid meshes to nothing: the same vertices and triangles, fewer
    evaluations."""
    monkeypatch.setattr(grid, "FINE_COST", 0.0 if fine else np.inf)
    scene = sdfc.Scene((SCENES.get(name) or PLAIN[name])(fg).node)
    dense = scene.mesh(cells=56, prune=False, backend=backend)
    pruned = scene.mesh(cells=56, backend=backend)
    assert pruned.stats["evaluations"] < (0.6 if fine else 0.8) * dense.stats["evaluations"]
    assert np.array_equal(pruned.faces, dense.faces)
    assert np.array_equal(pruned.vertices, dense.vertices)


def test_no_ranges_where_they_cannot_help():
    for node in (fg.sphere(1).node, (fg.box(1) | fg.sphere(0.7)).node):
        program = sdfc.Scene(node).program
        assert intervals.ranges(program.lowered, gl.distance) is None


def test_a_twist_s_bound_on_a_ball_covers_its_jacobian():
    """The twist's slope on a ball against the largest singular value of the
    twist's map (finite differences of its helper) at points of the ball."""
    from sdfc.core.helpers import HELPERS

    node = sdfc.Scene(fg.box((0.6, 0.3, 2.0)).twist(2.0).node).program.lowered.root
    while node.op != "twist":
        node = node.children[0]
    slope = intervals._twist_slope(node)
    axis, rate, radius = np.asarray(node.args[0]), node.args[1], node.args[2]
    warp = HELPERS["sdc_twist"]
    r = 0.05
    centres = rng.uniform(-radius, radius, (400, 3))
    pts = _ball_points(centres, r, 32).reshape(-1, 3)
    eps = 1e-6
    jac = np.stack([(warp(pts + eps * e, axis, rate, radius) - warp(pts - eps * e, axis, rate,
                                                                      radius)) / (2 * eps)
                    for e in np.eye(3)], axis=2)
    sigma = np.linalg.svd(jac, compute_uv=False)[:, 0].reshape(len(centres), -1).max(axis=1)
    bound = slope(centres, r) / node.children[0].lipschitz
    assert np.all(sigma <= bound * (1 + 1e-6))
    assert np.any(sigma > 0.99 * bound)  # attained: the test sees a smaller one


@pytest.mark.parametrize("fine", [False, True])
def test_a_sub_block_proved_of_the_wrong_sign_is_caught(fine, gl_ready, monkeypatch):
    """Every leaf kept, so only the sub-blocks' test prunes: with the field's
    bound the mesh is the full grid's; with a bound of 1, below the slope of a
    ramp 0.02 long between radii 0.5 and 0.3 (about 10), a sub-block is proved
    of one sign where a sample of it has the other, and the mesher says so."""
    from sdfc.mesh.extract import marching_cubes
    from sdfc.mesh.grid import LEAF, Stats, Thin, make_grid, sample_leaves

    monkeypatch.setattr(grid, "FINE_COST", 0.0 if fine else np.inf)
    steep = fg.cylinder(0.5).transition_linear(fg.cylinder(0.3), fg.Z * 0.0, fg.Z * 0.02)
    sc = sdfc.Scene((steep & fg.slab(z0=-0.5, z1=0.5)).node)
    g = make_grid(sc.bounds, cells=64, pad=True)
    axes = [np.arange(0, x, LEAF) for x in g.n]
    every = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)

    def f(p):
        return sc.distance(p, "gl")
    full = marching_cubes(g, sample_leaves(g, f, every, Stats()))
    thin = marching_cubes(g, sample_leaves(g, f, every, Stats(), thin=Thin(sc.lipschitz)))
    assert np.array_equal(full[1], thin[1]) and np.array_equal(full[0], thin[0])
    with pytest.raises(UnsoundBound, match="proved of one sign"):
        sample_leaves(g, f, every, Stats(), thin=Thin(1.0))
