"""Accelerated unions (sdfc/compiler/accel/build.py): the grid gives the pictures of the full
evaluation, on the GPU and in numpy, and a wrong cell list is caught."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ROOT, centre_rule
from test_export import SIZE, chromium, close_fraction, write_page  # noqa: F401 (fixture)

import sdfc
from sdfc.compiler.accel import build as accel
from sdfc.cpu import reference

OPTS = dict(shadow_steps=0, ao_samples=0)


def instances(rng: np.random.Generator, n: int, spread: float = 2.0) -> list:
    r = 0.6 * spread / n ** (1 / 3)
    out = []
    for i in range(n):
        kind = i % 4
        node = (sdfc.sphere(radius=r) if kind == 0 else
                sdfc.box(size=(1.4 * r, r, 1.2 * r)) if kind == 1 else
                sdfc.capsule(a=(0, 0, 0), b=(r, 0.5 * r, 0), radius=0.4 * r) if kind == 2 else
                sdfc.torus(major_radius=0.6 * r, minor_radius=0.25 * r))
        if i % 5 == 0:
            node = node.rotate(tuple(rng.normal(size=3)), float(rng.uniform(0, 180)))
        out.append(node.translate(tuple(rng.uniform(-spread, spread, 3))))
    return out


def mixed_scene(seed: int, n: int) -> sdfc.Scene:
    """Hard and smooth unions of n primitives under transforms, cut by a box
    and twisted."""
    rng = np.random.default_rng(seed)
    kids = instances(rng, n)
    half = n // 2
    a = sdfc.union(*kids[:half], color=(0.9, 0.3, 0.2))
    b = sdfc.smooth_union(*kids[half:], radius=0.05).scale(0.9).translate((0.1, 0, 0))
    root = sdfc.difference(sdfc.union(a, b), sdfc.box(size=(5, 0.6, 0.6)).translate((0, 1.5, 0)))
    if seed % 2:
        root = root.twist(rate=11.5)
    return sdfc.Scene(root, camera=sdfc.Camera(eye=(0, 2.5, 7.5), fov=45))


def same_picture(scene: sdfc.Scene, size=(96, 72)) -> tuple[dict, dict]:
    grid = scene.render(*size, accel="grid", **OPTS)
    full = scene.render(*size, accel="inline", **OPTS)
    return grid, full


@pytest.mark.parametrize(("seed", "n"), [(0, 50), (1, 120), (2, 500)])
def test_grid_matches_full_evaluation(gl_ready, seed, n):
    scene = mixed_scene(seed, n)
    grouped = scene.replace(settings=scene.settings.replace(accel="grid"))
    assert len(grouped.program.groups) == 2
    grid, full = same_picture(scene)
    assert full["hit"].mean() > 0.1
    assert np.mean(grid["hit"] == full["hit"]) >= 0.999
    both = grid["hit"] & full["hit"]
    eps = scene.settings.epsilon
    assert np.mean(np.abs(grid["depth"][both] - full["depth"][both])
                   <= 2 * eps * full["depth"][both]) >= 0.999
    # Smooth unions fold a subset of the children: shading may move a little.
    assert np.mean(np.abs(grid["color"] - full["color"]) < 2 / 255) >= 0.97


def test_numpy_reference_uses_the_same_grid(gl_ready):
    scene = mixed_scene(3, 80).replace()
    scene = scene.replace(settings=scene.settings.replace(accel="grid"))
    rng = np.random.default_rng(4)
    pts = rng.uniform(-3, 3, (20000, 3)).astype(np.float32)
    gpu = scene.evaluate(pts, backend="gl")
    ref = scene.evaluate(pts)
    np.testing.assert_allclose(gpu[:, 0], ref[:, 0], atol=2e-5)
    g = scene.render(48, 36, **OPTS)
    r = scene.render(48, 36, backend="numpy", **OPTS)
    assert np.mean(g["hit"] == r["hit"]) >= 0.995
    assert np.mean(np.abs(g["evals"] - r["evals"]) <= 1) >= 0.99


def test_union_values_are_exact_inside_the_grid():
    rng = np.random.default_rng(5)
    kids = instances(rng, 200)
    grid = sdfc.Scene(sdfc.union(*kids), settings=sdfc.RenderSettings(accel="grid"))
    full = sdfc.Scene(sdfc.union(*kids), settings=sdfc.RenderSettings(accel="inline"))
    g = grid.program.groups[0]
    hi = g.lo + g.cell * np.array(g.dims)
    pts = rng.uniform(g.lo, hi, (50000, 3))
    # The same nearest child and colour everywhere; the distance to float
    # rounding (the table applies a translation as a matrix row) within the
    # shading band of the surface, and below the full one farther out.
    a, b = grid.evaluate(pts), full.evaluate(pts)
    np.testing.assert_array_equal(a[:, 1:], b[:, 1:])
    band = b[:, 0] < accel.SHADE_BAND
    assert band.mean() > 0.3
    np.testing.assert_allclose(a[band, 0], b[band, 0], atol=1e-6)
    assert np.all(a[:, 0] <= b[:, 0] + 1e-6)


def test_a_wrong_cell_list_is_caught(monkeypatch):
    # Prune with a bound that is too tight (U shrunk by a cell): children that
    # are the nearest somewhere go missing and the values differ.
    rng = np.random.default_rng(6)
    kids = instances(rng, 200)
    real = accel._cell_lists

    def too_tight(lo, cell, dims, los, his, centres, at_centre, slack, lower=None):
        return real(lo, cell, dims, los, his, centres, at_centre, slack - 1.5 * cell, lower)

    monkeypatch.setattr(accel, "_cell_lists", too_tight)
    grid = sdfc.Scene(sdfc.union(*kids), settings=sdfc.RenderSettings(accel="grid"))
    full = sdfc.Scene(sdfc.union(*kids), settings=sdfc.RenderSettings(accel="inline"))
    g = grid.program.groups[0]
    pts = rng.uniform(g.lo, g.lo + g.cell * np.array(g.dims), (50000, 3))
    assert np.max(np.abs(grid.evaluate(pts)[:, 0] - full.evaluate(pts)[:, 0])) > 1e-3


def test_auto_picks_by_size():
    rng = np.random.default_rng(7)
    small = sdfc.Scene(sdfc.union(*instances(rng, accel.GROUP_MIN - 1)))
    large = sdfc.Scene(sdfc.union(*instances(rng, accel.GROUP_MIN)))
    assert not small.program.groups and len(large.program.groups) == 1
    assert "sdc_table" in large.compile() and "sdc_table" not in small.compile()
    # Standalone exports write every child out.
    assert "sdc_table" not in large.compile("shadertoy")
    assert "sdc_table" not in large.compile("glsl", inline=True)


def test_ten_thousand_primitives(gl_ready):
    rng = np.random.default_rng(8)
    scene = sdfc.Scene(sdfc.smooth_union(*instances(rng, 10000), radius=0.05),
                       camera=sdfc.Camera(eye=(0, 2.5, 7.5), fov=45))
    img = scene.render(64, 48, **OPTS)
    assert img["hit"].mean() > 0.3
    # Code size grows with the kinds of primitive, not with their number.
    small = sdfc.Scene(sdfc.smooth_union(*instances(rng, 100), radius=0.05))
    assert abs(len(scene.compile()) - len(small.compile())) < 200


# ------------------------------------------------------------------ blends

def blob_scene(n: int, far_field: float, seed: int = 9) -> sdfc.Scene:
    rng = np.random.default_rng(seed)
    blobs = [sdfc.blob(centre=tuple(rng.uniform(-2, 2, 3)), radius=float(rng.uniform(0.5, 0.9)),
                       strength=float(rng.uniform(0.7, 1.2))) for _ in range(n)]
    return sdfc.Scene(sdfc.blend(*blobs, threshold=0.5, far_field=far_field),
                      camera=sdfc.Camera(eye=(0, 3, 8), fov=45))


def with_accel(scene: sdfc.Scene, accel_: str) -> sdfc.Scene:
    return scene.replace(settings=scene.settings.replace(accel=accel_))


@pytest.mark.parametrize("far_field", [0.0, 1.0])
def test_blend_grid_matches_full_evaluation(gl_ready, far_field):
    scene = blob_scene(120, far_field)
    grid, full = with_accel(scene, "grid"), with_accel(scene, "inline")
    assert isinstance(grid.program.groups[0], accel.BlendGroup)
    rng = np.random.default_rng(10)
    pts = rng.uniform(-3, 3, (30000, 3)).astype(np.float32)
    a, b = grid.evaluate(pts), full.evaluate(pts)
    # Where any support reaches, the field is the full one; elsewhere both
    # are bounds of the distance and the grid's is never above the full.
    threshold, inv_lipschitz, _ = grid.program.lowered.root.args
    near = a[:, 0] < threshold * inv_lipschitz + 1e-7
    np.testing.assert_allclose(a[near, 0], b[near, 0], atol=1e-6)
    assert np.all(a[:, 0] <= b[:, 0] + 1e-6)
    # Sphere tracing crawls through the plain field (far_field 0).
    for tracer in ("sphere", "segment") if far_field else ("segment",):
        g = grid.render(80, 60, tracer=tracer, **OPTS)
        f = full.render(80, 60, tracer=tracer, **OPTS)
        assert f["hit"].mean() > 0.1
        assert np.mean(g["hit"] == f["hit"]) >= 0.999


def test_blend_grid_local_bound_is_the_full_one():
    scene = blob_scene(120, 0.0)
    grid, full = with_accel(scene, "grid"), with_accel(scene, "inline")
    rng = np.random.default_rng(11)
    a = rng.uniform(-3, 3, (20000, 3)).astype(np.float32)
    d = rng.normal(size=a.shape).astype(np.float32)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    length = np.exp(rng.uniform(-6, 0.5, len(a))).astype(np.float32)
    kg = reference.local_bound(grid.program, a, d, length)
    kf = reference.local_bound(full.program, a, d, length)
    # Each blob the segment meets counted once: the same sum, to rounding.
    np.testing.assert_allclose(kg, kf, rtol=1e-5, atol=1e-9)


def test_blend_grid_gpu_matches_numpy(gl_ready):
    scene = with_accel(blob_scene(90, 0.0), "grid")
    g = scene.render(64, 48, tracer="segment", **OPTS)
    r = scene.render(64, 48, tracer="segment", backend="numpy", **OPTS)
    assert np.mean(g["hit"] == r["hit"]) >= 0.995
    assert np.mean(np.abs(g["evals"] - r["evals"]) <= 1) >= 0.99


def test_a_blob_missing_from_its_cells_is_caught(monkeypatch):
    scene = blob_scene(120, 0.0)
    real = accel.build_blend

    def shrunk(node, name, base):
        g = real(node, name, base)
        keep = np.ones(len(g.lists), bool)
        keep[::7] = False  # drop every seventh entry of the cell lists
        counts = np.array([keep[int(o):int(o + c)].sum() for o, c in g.cells[:, :2]])
        cells = g.cells.copy()
        cells[:, 1] = counts
        cells[1:, 0] = np.cumsum(counts)[:-1]
        return accel.BlendGroup(g.name, g.base, g.cells_base, g.lists_base, g.lo, g.cell,
                                g.dims, g.margin, g.total_slope, g.data, cells, g.lists[keep])

    monkeypatch.setattr(accel, "build_blend", shrunk)
    grid, full = with_accel(scene, "grid"), with_accel(scene, "inline")
    pts = np.random.default_rng(12).uniform(-2, 2, (20000, 3)).astype(np.float32)
    assert np.max(np.abs(grid.evaluate(pts)[:, 0] - full.evaluate(pts)[:, 0])) > 1e-4


def test_molecule_hits_what_the_paper_reports(gl_ready):
    # The Segment Tracing paper's molecule (bench/suite.py): its code's hit
    # mask has 34,380 of the 250,000 pixels.
    import sys

    sys.path.insert(0, str(ROOT / "bench"))
    from suite import molecule

    scene = molecule()
    assert isinstance(scene.program.groups[0], accel.BlendGroup)
    img = scene.render(tracer="segment", **OPTS)
    assert abs(int(img["hit"].sum()) - 34380) <= 0.001 * 250000
    assert img["evals"].mean() <= 8


def test_grid_shaders_pass_glslang_and_the_cli_writes_the_table(tmp_path):
    import json

    from conftest import run_cli

    from sdfc.glsl import export, validate

    rng = np.random.default_rng(13)
    scene = sdfc.Scene(sdfc.union(sdfc.smooth_union(*instances(rng, 60), radius=0.05),
                                  sdfc.blend(*[sdfc.blob(centre=tuple(rng.uniform(-2, 2, 3)),
                                                         radius=0.6) for _ in range(60)])))
    assert len(scene.program.groups) == 2
    for target in ("glsl", "webgl2"):
        for stage, text in export.shaders(scene, target):
            validate.validate(text, stage)
    path = tmp_path / "s.json"
    path.write_text(json.dumps(scene.to_dict()))
    res = run_cli("compile", path, "-o", tmp_path / "s.frag", "--table", tmp_path / "t.bin")
    assert res.returncode == 0, res.stderr
    data = np.fromfile(tmp_path / "t.bin", dtype="<f4").reshape(-1, accel.TEX_WIDTH, 4)
    np.testing.assert_array_equal(data, scene.program.table)
    res = run_cli("compile", path, "--target", "shadertoy", "--table", tmp_path / "u.bin")
    assert res.returncode == 2 and "--table" in res.stderr
    assert not (tmp_path / "u.bin").exists()
    res = run_cli("compile", path, "-o", tmp_path / "s2.frag")
    assert res.returncode == 0 and "sdc_table" in res.stderr
    res = run_cli("compile", path, "-o", tmp_path / "s3.frag", "--accel", "inline")
    assert res.returncode == 0 and "sdc_table" not in (tmp_path / "s3.frag").read_text()
    grids = json.loads(run_cli("info", path, "--json").stdout)["grids"]
    assert len(grids) == 2 and "blend of 60 blobs" in " ".join(grids)


def test_html_page_carries_the_grids(chromium, tmp_path):  # noqa: F811 (the fixture)

    rng = np.random.default_rng(14)
    scene = sdfc.Scene(sdfc.smooth_union(*instances(rng, 80), radius=0.05),
                       camera=sdfc.Camera(eye=(0, 2.5, 7.5), fov=45))
    page = sdfc.compile(scene, target="html")
    assert "sampler2D sdc_table" in page and '"table":' in page
    chromium.open(write_page(tmp_path, "grid.html", page), SIZE)
    assert chromium.error_text() is None
    assert close_fraction(chromium.screenshot(), scene.render(*SIZE)["color"], 3 / 255) >= 0.98
    standalone = sdfc.compile(scene, target="html", inline=True)
    assert "sampler2D sdc_table" not in standalone and '"table":' not in standalone


def test_painted_children_keep_their_colour(gl_ready):
    rng = np.random.default_rng(15)
    kids = []
    for i, node in enumerate(instances(rng, 120)):
        rgb = tuple(float(x) for x in rng.uniform(0, 1, 3))
        # Colours on the primitive (under the transform) or on the transform.
        kids.append(node.colored(rgb) if i % 3 else node)
    grid = sdfc.Scene(sdfc.union(*kids), camera=sdfc.Camera(eye=(0, 2.5, 7.5), fov=45),
                      settings=sdfc.RenderSettings(accel="grid"))
    full = grid.replace(settings=grid.settings.replace(accel="inline"))
    g = grid.program.groups[0]
    assert np.any(g.colors[:, 3] > 0.5) and np.any(g.colors[:, 3] < 0.5)
    pts = rng.uniform(g.lo, g.lo + g.cell * np.array(g.dims), (30000, 3))
    a, b = grid.evaluate(pts), full.evaluate(pts)
    np.testing.assert_array_equal(a[:, 1:], b[:, 1:])
    gpu = grid.evaluate(pts.astype(np.float32), backend="gl")
    ref = grid.evaluate(pts.astype(np.float32))
    np.testing.assert_allclose(gpu, ref, atol=2e-5)
    img_g, img_f = grid.render(80, 60, **OPTS), full.render(80, 60, **OPTS)
    assert np.mean(np.abs(img_g["color"] - img_f["color"]).max(-1) < 2 / 255) >= 0.99


def test_nested_unions_become_one_group():
    rng = np.random.default_rng(16)
    kids = [node.colored(tuple(float(x) for x in rng.uniform(0, 1, 3)))
            for node in instances(rng, 120)]
    root = sdfc.union(*[sdfc.union(*kids[i:i + 30]) for i in range(0, 120, 30)])
    grid = sdfc.Scene(root)
    full = grid.replace(settings=grid.settings.replace(accel="inline"))
    (g,) = grid.program.groups
    assert g.data.shape[0] == 120
    pts = rng.uniform(g.lo, g.lo + g.cell * np.array(g.dims), (30000, 3))
    a, b = grid.evaluate(pts), full.evaluate(pts)
    np.testing.assert_array_equal(a[:, 1:], b[:, 1:])
    band = b[:, 0] < accel.SHADE_BAND
    np.testing.assert_allclose(a[band, 0], b[band, 0], atol=1e-6)


# ------------------------------------------------------------------ table textures

def sphere_cloud(seed: int, n: int = 60) -> sdfc.Scene:
    rng = np.random.default_rng(seed)
    kids = [sdfc.sphere(radius=float(rng.uniform(0.1, 0.3))).translate(
        tuple(rng.uniform(-2, 2, 3))) for _ in range(n)]
    return sdfc.Scene(sdfc.union(*kids), camera=sdfc.Camera(eye=(0, 2.5, 7.5), fov=45),
                      settings=sdfc.RenderSettings(accel="grid"))


def test_a_table_at_a_freed_tables_address_gets_its_own_texture(gl_ready):
    import gc

    from msgspec import structs

    from sdfc.gl import runner as gl

    pts = np.random.default_rng(17).uniform(-2.5, 2.5, (4000, 3)).astype(np.float32)
    first = sphere_cloud(18)
    # Lists copy their records, so the table's size depends on the scene: a
    # second scene with a table of the same shape.
    second = next(s for s in map(sphere_cloud, range(19, 60))
                  if s.program.table.shape == first.program.table.shape)
    first.evaluate(pts, backend="gl")
    # The second scene's table in the first one's array: the same object, so
    # the same id(), with other numbers.
    table = first.program.table
    assert table.shape == second.program.table.shape
    table[...] = second.program.table
    moved = structs.replace(second.program, table=table)
    np.testing.assert_allclose(gl.evaluate(moved, pts)[:, 0],
                               reference.evaluate(second.program, pts)[:, 0], atol=2e-5)
    # Scenes made and dropped one after another: each draws its own grid, and
    # the textures of old ones are released.
    for seed in range(20, 32):
        scene = sphere_cloud(seed)
        np.testing.assert_allclose(scene.evaluate(pts, backend="gl")[:, 0],
                                   scene.evaluate(pts)[:, 0], atol=2e-5)
        del scene
        gc.collect()
        assert gl.table_textures() <= gl.TABLE_CACHE
    last = sphere_cloud(40)
    g = last.render(40, 30, **OPTS)
    r = last.render(40, 30, backend="numpy", **OPTS)
    assert g["hit"].mean() > 0.05
    assert np.mean(g["hit"] == r["hit"]) >= 0.995


# ------------------------------------------------------------------ every kind in a group

def kind_group(kind: str, n: int, seed: int) -> list:
    """n primitives of one groupable kind with their own random numbers, moved,
    some rotated."""
    from conftest import random_node

    from sdfc.core import ops

    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        node = random_node(ops.get(kind), rng)
        if i % 3 == 1:
            node = node.rotate(tuple(rng.normal(size=3)), float(rng.uniform(0, 180)))
        out.append(node.translate(tuple(rng.uniform(-3, 3, 3))))
    return out


@pytest.mark.parametrize("kind", accel.KINDS)
def test_every_groupable_kind_is_1_lipschitz(kind):
    """The cell lists' tests (the box centres' upper bound, the centre values'
    cut) read each child as 1-Lipschitz: the table's bound for every kind, and
    no sampled pair of points farther apart in value than in space."""
    scene = sdfc.Scene(kind_group(kind, 1, 30)[0])
    assert scene.lipschitz == 1.0
    rng = np.random.default_rng(31)
    a = rng.uniform(-4, 4, (20000, 3))
    b = a + rng.normal(scale=0.05, size=a.shape)
    fa, fb = (scene.distance(x, backend="numpy").astype(np.float64) for x in (a, b))
    assert np.all(np.abs(fa - fb) <= np.linalg.norm(a - b, axis=1) * (1 + 1e-4) + 1e-5)


@pytest.mark.parametrize("kind", accel.KINDS)
def test_packed_twins_take_numbers_per_point(kind):
    """A group evaluates each kind's twin once for many children: per-point
    numbers give each point its own child's value."""
    from conftest import random_node

    from sdfc.core import ops

    rng = np.random.default_rng(20)
    spec = ops.get(kind)
    nodes = [random_node(spec, rng) for _ in range(5)]
    args = [spec.shader_args(n.param_dict()) for n in nodes]
    p = rng.uniform(-1.5, 1.5, (5, 3))
    one_by_one = [float(spec.numpy(p[i:i + 1], *args[i])[0]) for i in range(5)]
    packed = [np.array([a[j] for a in args]) for j in range(len(args[0]))]
    np.testing.assert_allclose(spec.numpy(p, *packed), one_by_one, atol=1e-12)


@pytest.mark.parametrize("n", [3, 60])
@pytest.mark.parametrize("kind", accel.KINDS)
def test_every_groupable_kind_matches_the_full_union(gl_ready, kind, n):
    kids = kind_group(kind, n, seed=21 + n)
    grid = sdfc.Scene(sdfc.union(*kids), settings=sdfc.RenderSettings(accel="grid"))
    full = grid.replace(settings=grid.settings.replace(accel="inline"))
    (g,) = grid.program.groups
    assert g.kinds == (kind,) and g.data.shape[0] == n
    rng = np.random.default_rng(22)
    # Points in and around every child, and across the whole grid.
    lo, hi = grid.bounds
    near = np.concatenate([rng.uniform(c.bounds[0] - 0.1, c.bounds[1] + 0.1, (400, 3))
                           for c in accel.members(full.program.lowered.root)])
    pts = np.concatenate([near, rng.uniform(lo - 1, hi + 1, (4000, 3))])
    a, b = grid.evaluate(pts)[:, 0], full.evaluate(pts)[:, 0]
    assert np.mean(b < 0) > 0.01 and np.mean(b > 0) > 0.3
    # Exact near the surface, a lower bound everywhere.
    band = b < accel.SHADE_BAND
    np.testing.assert_allclose(a[band], b[band], atol=1e-6)
    assert np.all(a <= b + 1e-6)
    p32 = pts.astype(np.float32)
    np.testing.assert_allclose(grid.evaluate(p32, backend="gl"), grid.evaluate(p32), atol=2e-5)


# ------------------------------------------------------------------ the grid's walls

def border_crossings(g, rng: np.random.Generator, n: int, samples: int = 49):
    """n segments through random points of the grid box's faces, in random
    directions, each sampled at ``samples`` points: (n, samples, 3) in the
    group's coordinates and the spacing of the samples."""
    lo, hi = g.lo, g.lo + g.cell * np.array(g.dims)
    b = rng.uniform(lo, hi, (n, 3))
    axis, side = rng.integers(3, size=n), rng.integers(2, size=n)
    b[np.arange(n), axis] = np.where(side == 1, hi[axis], lo[axis])
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    half = 0.2 * g.cell
    s = np.linspace(-half, half, samples)
    return b[:, None, :] + d[:, None, :] * s[None, :, None], s[1] - s[0]


def grouped_tree(kind: str, seed: int):
    """A random tree around one accelerated union: (scene, the group's forward
    matrix to world space)."""
    from sdfc.core.ops.core import rotation

    rng = np.random.default_rng(seed)
    if kind == "spheres":
        kids = [sdfc.sphere(radius=float(rng.uniform(0.1, 0.4))).translate(
            tuple(rng.uniform(-2, 2, 3))) for _ in range(60)]
    elif kind == "boxes":
        kids = [sdfc.box(size=tuple(rng.uniform(0.2, 0.8, 3))).translate(
            tuple(rng.uniform(-2, 2, 3))) for _ in range(60)]
    else:
        kids = instances(rng, 80)
    group = (sdfc.union(*kids) if seed % 2 == 0 else
             sdfc.smooth_union(*kids, radius=float(rng.uniform(0.02, 0.2))))
    axis, angle, scale = tuple(rng.normal(size=3)), float(rng.uniform(0, 180)), 0.7
    offset = tuple(rng.uniform(-1, 1, 3))
    placed = group.rotate(axis, angle).scale(scale).translate(offset)
    forward = np.eye(4)
    forward[:3, 3] = offset
    forward = forward @ np.diag([scale, scale, scale, 1.0]) @ rotation(axis, angle)
    other = sdfc.capsule(a=(-3, 0, 0), b=(3, 1, 0), radius=0.3)
    root = [sdfc.union(placed, other), sdfc.difference(placed, other),
            sdfc.smooth_union(placed, other, radius=0.3)][seed % 3]
    return sdfc.Scene(root, settings=sdfc.RenderSettings(accel="auto")), forward


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("kind", ["spheres", "boxes", "mixed"])
def test_field_is_lipschitz_across_the_grids_walls(kind, seed):
    scene, forward = grouped_tree(kind, seed)
    (g,) = scene.program.groups
    rng = np.random.default_rng(seed + 30)
    local, step = border_crossings(g, rng, 3000)
    world = local @ forward[:3, :3].T + forward[:3, 3]
    f = reference.evaluate(scene.program, world.reshape(-1, 3))[:, 0].reshape(world.shape[:2])
    slopes = np.abs(np.diff(f, axis=1)) / (step * 0.7)
    assert slopes.max() <= scene.lipschitz * (1 + 1e-6), (slopes.max(), scene.lipschitz)


# ------------------------------------------------------------------ shading reads the grid

def plate_and_spheres(seed: int, smooth: bool = True) -> sdfc.Scene:
    rng = np.random.default_rng(seed)
    kids = [sdfc.sphere(radius=float(rng.uniform(0.15, 0.35))).translate(
        tuple(rng.uniform(-1.5, 1.5, 3) * (1, 0.4, 1) + (0, 0.5, 0))) for _ in range(48)]
    group = sdfc.smooth_union(*kids, radius=0.15) if smooth else sdfc.union(*kids)
    plate = sdfc.box(size=(5, 0.1, 5)).translate((0, -0.2, 0))
    return sdfc.Scene(sdfc.union(plate, group), camera=sdfc.Camera(eye=(0, 3, 6), fov=45))


@pytest.mark.parametrize("scene", [plate_and_spheres(23), plate_and_spheres(24, smooth=False),
                                   mixed_scene(25, 120)], ids=["smooth", "hard", "mixed"])
def test_shadows_and_occlusion_see_the_full_field(gl_ready, scene):
    """Soft shadows, ambient occlusion and normals read the field near the
    surface: with grids the colours are those without."""
    from sdfc import compare

    assert scene.program.groups
    grid = scene.render(128, 96)
    full = scene.render(128, 96, accel="inline")
    assert full["hit"].mean() > 0.1
    check = compare.compare_grid(grid, full)
    assert check.ok, check.text


def test_check_compares_the_grid_with_the_written_out_scene(gl_ready, tmp_path):
    import json

    from conftest import run_cli

    path = tmp_path / "plate.json"
    path.write_text(json.dumps(plate_and_spheres(23).to_dict()))
    res = run_cli("check", path, "--size", "48x36", "--points", "1000")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "ok   grid" in res.stdout, res.stdout


# ------------------------------------------------------------------ table layouts

@pytest.mark.parametrize("smooth", [False, True])
@pytest.mark.parametrize("rotated", [False, True])
def test_copied_and_indexed_lists_give_the_same_field(gl_ready, monkeypatch, smooth, rotated):
    """Records copied into the lists or found through child indices, centres
    or affine rows: the same values, on the GPU and in numpy."""
    rng = np.random.default_rng(41)
    kids = []
    for i in range(90):
        node = (sdfc.sphere(radius=float(rng.uniform(0.1, 0.3))) if i % 2 else
                sdfc.box(size=tuple(rng.uniform(0.2, 0.5, 3))))
        if rotated and i % 7 == 0:
            node = node.rotate(tuple(rng.normal(size=3)), float(rng.uniform(0, 180)))
        node = node.translate(tuple(rng.uniform(-2, 2, 3)))
        kids.append(node.colored(tuple(float(x) for x in rng.uniform(0, 1, 3))) if i % 3 else node)
    root = sdfc.smooth_union(*kids, radius=0.1) if smooth else sdfc.union(*kids)
    pts = rng.uniform(-3, 3, (20000, 3)).astype(np.float32)
    values = []
    for budget in (accel.COPY_TEXELS, 0):
        monkeypatch.setattr(accel, "COPY_TEXELS", budget)
        scene = sdfc.Scene(root, settings=sdfc.RenderSettings(accel="grid"))
        (g,) = scene.program.groups
        assert g.copied == (budget > 0) and g.layout.affine == rotated
        if not rotated:  # a centre, the code and a box's half size (and a colour)
            assert g.stride == (3 if smooth else 2)
        assert scene.program.table.shape[0] == -(-accel.texels(g) // accel.TEX_WIDTH)
        ref = scene.evaluate(pts)
        np.testing.assert_allclose(scene.evaluate(pts, backend="gl"), ref, atol=2e-5)
        values.append(ref)
    np.testing.assert_array_equal(values[0], values[1])


# ------------------------------------------------------------------ the grid build

@pytest.mark.parametrize("n", [7, 300])
def test_cell_lists_are_those_of_every_pair(n):
    """The vectorised build (an octree of blocks, then cell ranges, then the
    values at the cells' centres) lists exactly the (child, cell) pairs that
    the pruning rules keep, checked on every pair, and its per-cell bound is
    above the fold in the cell."""
    rng = np.random.default_rng(50 + n)
    kids = instances(rng, n)
    root = sdfc.smooth_union(*kids, radius=0.1)
    scene = sdfc.Scene(root, settings=sdfc.RenderSettings(accel="grid"))
    (g,) = scene.program.groups
    los = np.array([c.bounds[0] for c in accel.members(scene.program.lowered.root)])
    his = np.array([c.bounds[1] for c in accel.members(scene.program.lowered.root)])
    centres = 0.5 * (los + his)
    at_centre = accel.child_distances(g.data, g.layout, g.kinds, g.widths, centres,
                                       reference.HELPERS)
    slack = g.radius + 1e-6 * float(np.max(g.hull_hi - g.hull_lo))
    dims = np.array(g.dims)
    upper = accel._upper_bounds(g.lo, g.cell, dims, centres, at_centre)
    ix = np.stack(np.meshgrid(*[np.arange(d) for d in g.dims], indexing="ij"), -1).reshape(-1, 3)
    ids = accel.cell_id(ix, g.dims)
    c_lo = g.lo + ix * g.cell
    gap = accel._box_gap(c_lo[:, None], c_lo[:, None] + g.cell, los[None], his[None])
    keep = gap <= np.maximum(upper[ids] + slack, 0)[:, None]
    keep = centre_rule(keep, kids, c_lo, g.cell, slack)
    want = [np.flatnonzero(keep[np.argsort(ids)][c]) for c in range(len(ids))]
    got = [g.lists[int(s):int(s) + int(k)].astype(int) for s, k, _, _ in g.cells]
    assert sum(map(len, want)) == len(g.lists)
    for w, h in zip(want, got, strict=True):
        np.testing.assert_array_equal(w, h)
    # U bounds the nearest child's distance at every point of its cell.
    pick = rng.integers(len(ids), size=3000)
    pts = c_lo[pick] + rng.uniform(0, g.cell, (3000, 3))
    full = sdfc.Scene(sdfc.union(*kids), settings=sdfc.RenderSettings(accel="inline"))
    assert np.all(full.evaluate(pts)[:, 0] <= upper[ids[pick]] + 1e-9)


# ------------------------------------------------------------------ what real scenes are made of

def wrapped(kind: str, rng: np.random.Generator, n: int) -> list:
    """n children of one make: elongated cylinders, rounded (offset) boxes,
    or spheres and capsules under non-uniform scales, rotated and moved."""
    out = []
    for i in range(n):
        if kind == "elongated":
            node = sdfc.cylinder(radius=float(rng.uniform(0.05, 0.15)), height=0.3).elongate(
                size=tuple(rng.uniform(0, 0.3, 3)))
        elif kind == "rounded":
            node = sdfc.box(size=tuple(rng.uniform(0.1, 0.4, 3))).offset(
                radius=float(rng.uniform(0.01, 0.08)))
        else:
            node = (sdfc.sphere(radius=0.15) if i % 2 else
                    sdfc.capsule(a=(0, 0, 0), b=(0.2, 0.1, 0), radius=0.06)).scale_xyz(
                factors=tuple(rng.uniform(0.5, 2.0, 3)))
        node = node.rotate(tuple(rng.normal(size=3)), float(rng.uniform(0, 180)))
        out.append(node.translate(tuple(rng.uniform(-1.5, 1.5, 3))))
    return out


@pytest.mark.parametrize("smooth", [False, True])
@pytest.mark.parametrize("kind", ["elongated", "rounded", "scaled"])
def test_wrapped_primitives_are_grouped(gl_ready, kind, smooth):
    rng = np.random.default_rng(60)
    kids = wrapped(kind, rng, 60)
    root = sdfc.smooth_union(*kids, radius=0.08) if smooth else sdfc.union(*kids)
    grid = sdfc.Scene(root, settings=sdfc.RenderSettings(accel="grid"))
    full = grid.replace(settings=grid.settings.replace(accel="inline"))
    (g,) = grid.program.groups
    assert g.data.shape[0] == 60
    assert (g.lower < 1) == (kind == "scaled")
    lo, hi = grid.bounds
    pts = np.concatenate([rng.uniform(lo - 1, hi + 1, (6000, 3)),
                          rng.uniform(lo, hi, (6000, 3))])
    a, b = grid.evaluate(pts), full.evaluate(pts)
    assert np.mean(b[:, 0] < 0) > 0.01
    band = b[:, 0] < accel.SHADE_BAND
    np.testing.assert_allclose(a[band], b[band], atol=1e-6)
    assert np.all(a[:, 0] <= b[:, 0] + 1e-6)
    p32 = pts.astype(np.float32)
    np.testing.assert_allclose(grid.evaluate(p32, backend="gl"), grid.evaluate(p32), atol=3e-5)


@pytest.mark.parametrize("seed", range(3))
def test_scaled_group_is_lipschitz_across_the_walls(seed):
    rng = np.random.default_rng(70 + seed)
    kids = wrapped("scaled", rng, 50)
    scene = sdfc.Scene(sdfc.smooth_union(*kids, radius=0.1),
                       settings=sdfc.RenderSettings(accel="grid"))
    (g,) = scene.program.groups
    local, step = border_crossings(g, rng, 2000)
    f = reference.evaluate(scene.program, local.reshape(-1, 3))[:, 0].reshape(local.shape[:2])
    slopes = np.abs(np.diff(f, axis=1)) / step
    assert slopes.max() <= scene.lipschitz * (1 + 1e-6), (slopes.max(), scene.lipschitz)


def test_a_chain_of_binary_blends_is_one_group():
    """smooth_union(smooth_union(a, b), c)... of one radius and kernel folds
    its children left to right: one group of them all, the same values."""
    rng = np.random.default_rng(80)
    kids = instances(rng, 37)
    chain = kids[0]
    for k in kids[1:]:
        chain = sdfc.smooth_union(chain, k, radius=0.05, kernel="quadratic")
    flat = sdfc.smooth_union(*kids, radius=0.05, kernel="quadratic")
    grid = sdfc.Scene(chain, settings=sdfc.RenderSettings(accel="grid"))
    (g,) = grid.program.groups
    assert g.data.shape[0] == 37 and g.kernel == 1.0
    pts = rng.uniform(-2.5, 2.5, (5000, 3))
    inline = sdfc.Scene(chain, settings=sdfc.RenderSettings(accel="inline")).evaluate(pts)
    np.testing.assert_allclose(sdfc.Scene(flat, settings=sdfc.RenderSettings(
        accel="inline")).evaluate(pts), inline, atol=1e-12)
    band = inline[:, 0] < accel.SHADE_BAND
    np.testing.assert_allclose(grid.evaluate(pts)[band], inline[band], atol=1e-6)
    # A different radius ends the chain: its first child is then a group's child.
    other = sdfc.smooth_union(chain, kids[0].translate((0.1, 0, 0)), radius=0.06)
    assert len(accel.members(sdfc.Scene(other).program.lowered.root)) == 2


# ------------------------------------------------------------------ past the uniform limit

def test_numbers_past_the_uniform_limit_come_from_the_table(gl_ready, monkeypatch):
    """A written-out scene with more numbers than a uniform array may hold
    reads them from the table: it links, validates for both targets, and
    gives the values and the picture of the uniform array."""
    from sdfc.compiler import linearize
    from sdfc.glsl import validate

    rng = np.random.default_rng(90)

    def boxes(n):
        return sdfc.union(*[sdfc.box(size=tuple(rng.uniform(0.3, 0.8, 3))).rotate(
            tuple(rng.normal(size=3)), float(rng.uniform(0, 180))).translate(
            tuple(rng.uniform(-1.5, 1.5, 3))) for _ in range(n)])

    inline = sdfc.RenderSettings(accel="inline")
    # 60 rotated boxes already need more than the limit.
    big = sdfc.Scene(boxes(60), settings=inline).program
    assert big.slots > linearize.PARAM_VECTORS and big.params_base == 0
    root = boxes(12)
    uniform = sdfc.Scene(root, settings=inline)
    assert uniform.program.params_base is None and "uniform vec4 sdc_p[" in uniform.compile()
    monkeypatch.setattr(linearize, "PARAM_VECTORS", 8)
    scene = sdfc.Scene(root, settings=inline)
    prog = scene.program
    assert prog.params_base == 0 and not prog.groups and prog.table is not None
    source = scene.compile()
    assert "uniform vec4 sdc_p[" not in source and "sdc_texel(" in source
    for target in ("glsl", "webgl2"):
        validate.validate(scene.compile(target))
    pts = rng.uniform(-2, 2, (5000, 3)).astype(np.float32)
    from_table = scene.evaluate(pts, backend="gl")
    np.testing.assert_allclose(from_table, scene.evaluate(pts), atol=2e-5)
    np.testing.assert_array_equal(uniform.evaluate(pts, backend="gl"), from_table)
    image, again = scene.render(48, 36, **OPTS), uniform.render(48, 36, **OPTS)
    assert image["hit"].mean() > 0.1
    np.testing.assert_array_equal(image["color"], again["color"])



@pytest.mark.parametrize("kind", ["union", "blend"])
def test_moving_a_child_keeps_the_program(gl_ready, kind):
    """The grid's numbers (origin, cell, dimensions, hull, table offsets) are
    uniforms: moving a child far changes them and the table, not the shader,
    and the program compiled for the first scene draws the second right."""
    rng = np.random.default_rng(5)
    centres = rng.uniform(-1.5, 1.5, (100 if kind == "union" else 60, 3))

    def scene_with(first: tuple[float, float, float]) -> sdfc.Scene:
        at = [first] + [tuple(c) for c in centres[1:]]
        if kind == "union":
            return sdfc.Scene(sdfc.union(*[sdfc.sphere(radius=0.15).translate(c) for c in at]))
        return sdfc.Scene(sdfc.blend(*[sdfc.blob(centre=c, radius=0.6) for c in at],
                                     threshold=0.5))

    scene = scene_with(tuple(centres[0]))
    moved = scene_with(tuple(centres[0] + (5.0, 0.0, 0.0)))
    assert scene.program.groups and moved.program.groups
    assert not np.array_equal(scene.program.values, moved.program.values)
    for target in ("glsl", "webgl2"):
        assert sdfc.compile(moved, target=target) == sdfc.compile(scene, target=target)
    scene.render(32, 24)  # the program, compiled once and cached by its source
    got, want = moved.render(64, 48), moved.render(64, 48, backend="numpy")
    assert want["hit"].mean() > 0.05
    assert np.mean(got["hit"] == want["hit"]) >= 0.999
    assert np.mean(np.abs(got["color"] - want["color"]) <= 8 / 255) >= 0.99
