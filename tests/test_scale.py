"""Large scenes: a scene too large to write out is refused before anything
compiles, with what to do; the grid build of non-uniformly scaled children
lists exactly the pairs its rule keeps."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import centre_rule, run_cli

import sdfc
from sdfc.compiler import linearize
from sdfc.compiler.accel import build as accel
from sdfc.core.errors import SceneError
from sdfc.cpu import reference


def twisted(n: int, seed: int = 0) -> sdfc.Node:
    """A smooth union of n twisted rounded boxes: no grid takes a twist."""
    rng = np.random.default_rng(seed)
    r = 1.2 / n ** (1 / 3)
    return sdfc.smooth_union(*[
        sdfc.rounded_box(size=(1.4 * r, r, 1.2 * r), radius=0.2 * r).twist(rate=3.0)
        .translate(tuple(rng.uniform(-2, 2, 3))) for _ in range(n)], radius=0.05)


def spheres(n: int, seed: int = 1) -> sdfc.Node:
    rng = np.random.default_rng(seed)
    return sdfc.union(*[sdfc.sphere(radius=0.05).translate(tuple(rng.uniform(-2, 2, 3)))
                        for _ in range(n)])


@pytest.mark.parametrize("strategy", ["inline", "auto"])
def test_a_huge_written_out_scene_is_refused(strategy):
    # 3,000 twisted boxes write out 9,000 lines: llvmpipe was still compiling
    # them after minutes, with 14 GB of memory.
    scene = sdfc.Scene(twisted(3000), settings=sdfc.RenderSettings(accel=strategy))
    with pytest.raises(SceneError, match="at most 4096 lines") as err:
        scene.compile()
    assert err.value.exit_code == 2
    assert "twist" in str(err.value) and "whole union" in str(err.value)


def test_a_groupable_scene_written_out_says_to_use_the_grid():
    inline = sdfc.Scene(spheres(3000), settings=sdfc.RenderSettings(accel="inline"))
    with pytest.raises(SceneError, match="accel auto or grid"):
        inline.compile()
    with pytest.raises(SceneError, match="not as a standalone shader"):
        sdfc.Scene(spheres(3000)).compile("shadertoy")
    grid = sdfc.Scene(spheres(3000))
    assert len(grid.program.groups) == 1 and "sdc_table" in grid.compile()


def test_the_written_out_benchmarks_stay_below_the_limit():
    # bench_scale.py and bench_structure.py write out smooth unions of 1,000.
    scene = sdfc.Scene(twisted(1000), settings=sdfc.RenderSettings(accel="inline"))
    lines = sum(len(f.lines) for f in scene.program.functions)
    assert 3000 < lines <= linearize.MAX_LINES


def test_the_cli_refuses_it_in_one_line(tmp_path):
    path = tmp_path / "twisted.json"
    path.write_text(sdfc.Scene(twisted(2000)).to_json())
    out = tmp_path / "out.frag"
    res = run_cli("compile", path, "-o", out)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("sdfc: error:")
    assert "twisted.json" in lines[0] and "twist" in lines[0]
    assert not out.exists()


def test_scaled_cell_lists_are_those_of_every_pair():
    """The octree build keeps exactly the (child, cell) pairs of the rules
    under non-uniform scales: a child is out of a cell beyond (U + slack) /
    lower of it, or where its value at the centre is too far above the
    nearest child's."""
    rng = np.random.default_rng(70)
    kids = []
    for i in range(300):
        node = (sdfc.sphere(radius=0.12) if i % 2 else sdfc.rounded_box(
            size=(0.2, 0.1, 0.15), radius=0.02)).scale_xyz(factors=tuple(rng.uniform(0.5, 2, 3)))
        node = node.rotate(tuple(rng.normal(size=3)), float(rng.uniform(0, 180)))
        kids.append(node.translate(tuple(rng.uniform(-1.5, 1.5, 3))))
    scene = sdfc.Scene(sdfc.smooth_union(*kids, radius=0.08),
                       settings=sdfc.RenderSettings(accel="grid"))
    (g,) = scene.program.groups
    assert g.lower < 1 and max(g.dims) > 8  # non-uniform, several octree levels
    members = accel.members(scene.program.lowered.root)
    los = np.array([c.bounds[0] for c in members])
    his = np.array([c.bounds[1] for c in members])
    lowers = accel._lowers([accel._instance(c) for c in members],
                           np.array([accel._instance(c).rows for c in members]).reshape(-1, 12))
    assert np.min(lowers) == g.lower
    centres = 0.5 * (los + his)
    at_centre = accel.child_distances(g.data, g.layout, g.kinds, g.widths, centres,
                                       reference.HELPERS)
    slack = g.radius + 1e-6 * float(np.max(g.hull_hi - g.hull_lo))
    upper = accel._upper_bounds(g.lo, g.cell, np.array(g.dims), centres, at_centre)
    ix = np.stack(np.meshgrid(*[np.arange(d) for d in g.dims], indexing="ij"), -1).reshape(-1, 3)
    ids = accel.cell_id(ix, g.dims)
    c_lo = g.lo + ix * g.cell
    gap = accel._box_gap(c_lo[:, None], c_lo[:, None] + g.cell, los[None], his[None])
    keep = gap <= np.maximum(upper[ids] + slack, 0)[:, None] * (1.0 / lowers)[None]
    keep = centre_rule(keep, kids, c_lo, g.cell, slack)[np.argsort(ids)]
    assert keep.sum() == len(g.lists)
    for c, (start, count, _, _) in enumerate(g.cells):
        np.testing.assert_array_equal(np.flatnonzero(keep[c]),
                                      g.lists[int(start):int(start) + int(count)])
