"""Every row of the operation table: GLSL vs numpy, exactness, Lipschitz bound."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from conftest import ROOT

import sdfc
from sdfc import compare
from sdfc.core import ops
from sdfc.cpu import reference
from sdfc.glsl.codegen import HELPER_FILES, shader_file

ROWS = [op.name for op in ops.OPS]
PRIMITIVES = [op.name for op in ops.OPS if op.category == "primitive"]
HELPERS = "".join(shader_file(name) for name in HELPER_FILES)


def op_scene(name: str) -> sdfc.Scene:
    return sdfc.load(ROOT / "scenes" / f"{name}.json")


@pytest.mark.parametrize("name", ROWS)
def test_row_is_complete(name):
    op = ops.get(name)
    assert op.doc and op.category in ops.CATEGORIES and op.exact_doc and op.lipschitz_doc
    assert (ROOT / "scenes" / f"{name}.json").exists(), "one small scene per operation"
    if op.category == "transform":
        assert op.affine is not None
    elif op.expand is None:
        assert op.numpy is not None and f" {op.glsl}(" in HELPERS, op.glsl
    if op.post is not None:
        assert f" {op.post.glsl}(" in HELPERS and op.post.mode in ("min", "max")
    for p in op.params:
        assert p.doc, f"{name}.{p.name} is undocumented"


@pytest.mark.parametrize("name", ROWS)
def test_gpu_matches_numpy(gl_ready, name):
    scene = op_scene(name)
    pts, size = compare.sample_points(scene, 20000, seed=1)
    gpu = scene.evaluate(pts, backend="gl")
    ref = scene.evaluate(pts, backend="numpy")
    assert compare.compare_fields(gpu[:, 0], ref[:, 0], size).ok, \
        np.max(np.abs(gpu[:, 0] - ref[:, 0])) / size
    np.testing.assert_allclose(gpu[:, 1:], ref[:, 1:], atol=1e-6)


@pytest.mark.parametrize("name", ROWS)
def test_lines_match_tree_walk(name):
    """The lowered program (float64) equals the tree as written, walked from the table."""
    scene = op_scene(name)
    pts, _ = compare.sample_points(scene, 5000, seed=2)
    lines = reference.evaluate(scene.program, pts.astype(np.float64))
    tree = reference.eval_tree(scene.root, pts)
    np.testing.assert_allclose(lines[:, 0], tree[:, 0], atol=1e-9)


def measured_lipschitz(scene, n=100_000, seed=3, h=1e-4):
    pts, size = compare.sample_points(scene, n, seed=seed)
    rng = np.random.default_rng(seed + 1)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    step = h * size
    a = reference.evaluate(scene.program, pts)[:, 0]
    b = reference.evaluate(scene.program, pts + d * step)[:, 0]
    return np.abs(b - a) / step


@pytest.mark.parametrize("name", ROWS)
def test_lipschitz_bound_holds(name):
    scene = op_scene(name)
    slopes = measured_lipschitz(scene)
    assert slopes.max() <= scene.lipschitz * (1 + 1e-6), (slopes.max(), scene.lipschitz)


TETRA = np.array([(1, -1, -1), (-1, -1, 1), (-1, 1, -1), (1, 1, 1)], float)


def surface_samples(scene, n=12000, seed=4, steps=12):
    """Points on the zero set by Newton projection of random points (float64;
    gradients from four tetrahedral taps)."""
    pts, size = compare.sample_points(scene, n, seed=seed)
    prog = scene.program
    h = 1e-6 * size
    for _ in range(steps):
        taps = np.stack([reference.evaluate(prog, pts + e * h)[:, 0] for e in TETRA], 1)
        f = taps.mean(1)
        g = taps @ TETRA / (4 * h)
        pts = pts - (f / np.maximum(np.sum(g * g, 1), 1e-12))[:, None] * g
    f = reference.evaluate(prog, pts)[:, 0]
    taps = np.stack([reference.evaluate(prog, pts + e * h)[:, 0] for e in TETRA], 1)
    g = taps @ TETRA / (4 * h)
    # A field that is flat 0 over a region is not on its surface there.
    return pts[(np.abs(f) < 1e-9 * size) & (np.sum(g * g, 1) > 1e-6)], size


@functools.cache
def row_surface(name: str) -> tuple[np.ndarray, float]:
    """surface_samples of op_scene(name), once per row (two tests read them)."""
    return surface_samples(op_scene(name))


@pytest.mark.parametrize("name", ROWS)
def test_field_against_brute_force_distance(name):
    """Exact rows equal the distance to their surface; bound rows never exceed it."""
    scene = op_scene(name)
    surface, size = row_surface(name)
    assert len(surface) > 1000
    probes, _ = compare.sample_points(scene, 300, seed=5)
    f = np.abs(reference.evaluate(scene.program, probes)[:, 0]) / scene.lipschitz
    brute = np.array([np.min(np.linalg.norm(surface - p, axis=1)) for p in probes])
    # The brute-force distance over-estimates by at most the sampling gap.
    assert np.all(f <= brute + 1e-9 * size), np.max(f - brute) / size
    if scene.exact:
        assert np.quantile(brute - f, 0.95) < 0.03 * size, np.quantile(brute - f, 0.95)


EXACT_PRIMITIVES = [n for n in PRIMITIVES if op_scene(n).exact]


def test_exact_primitives_are_declared_exact():
    assert set(PRIMITIVES) - set(EXACT_PRIMITIVES) == {"ellipsoid", "pyramid", "mesh_file",
                                                        "text", "image"}


@pytest.mark.parametrize("name", EXACT_PRIMITIVES)
def test_exact_primitive_has_unit_gradient(name):
    slopes_scene = op_scene(name)
    pts, size = compare.sample_points(slopes_scene, 20000, seed=6)
    h = 1e-6 * size
    g = np.stack([(reference.evaluate(slopes_scene.program, pts + e * h)[:, 0]
                   - reference.evaluate(slopes_scene.program, pts - e * h)[:, 0]) / (2 * h)
                  for e in np.eye(3)], 1)
    norms = np.linalg.norm(g, axis=1)
    assert np.mean(np.abs(norms - 1) < 1e-4) > 0.97, np.mean(np.abs(norms - 1) < 1e-4)


KNOWN_SURFACE = {
    # Points on each primitive's surface by its definition in the table.
    "sphere": (dict(radius=1.5), [(1.5, 0, 0), (0, -1.5, 0)]),
    "box": (dict(size=(2.0, 1.0, 4.0)), [(1.0, 0, 0), (0, 0.5, 0), (0.3, 0.2, 2.0)]),
    "rounded_box": (dict(size=(2.0, 1.0, 4.0), radius=0.25), [(1.0, 0, 0), (0, 0, -2.0)]),
    "torus": (dict(major_radius=1.0, minor_radius=0.25), [(1.25, 0, 0), (0, 0.25, 1.0)]),
    "capsule": (dict(a=(0, 0, 0), b=(2, 0, 0), radius=0.5), [(-0.5, 0, 0), (1, 0.5, 0)]),
    "cylinder": (dict(radius=0.5, height=3.0), [(0.5, 0, 0), (0, 1.5, 0.2)]),
    "plane": (dict(normal=(0, 2, 0), offset=0.5), [(3, 0.5, -7)]),
    "disc": (dict(radius=1.0, thickness=0.2), [(0.5, 0.1, 0), (1.1, 0, 0)]),
    "ellipsoid": (dict(radii=(1.0, 2.0, 3.0)), [(1, 0, 0), (0, -2, 0), (0, 0, 3)]),
    "cone": (dict(radius=1.0, height=2.0), [(0, 1, 0), (1, -1, 0), (0.5, 0, 0)]),
    "capped_cone": (dict(height=2.0, bottom_radius=1.0, top_radius=0.5),
                    [(1, -1, 0), (0.5, 1, 0), (0, 1, 0.2), (0.75, 0, 0)]),
    "round_cone": (dict(a=(0, 0, 0), b=(0, 2, 0), radius_a=0.5, radius_b=0.5),
                   [(0.5, 1, 0), (0, -0.5, 0), (0, 2.5, 0)]),
    "pyramid": (dict(base=2.0, height=2.0), [(0, 1, 0), (0.3, -1, 0.2), (0.5, 0, 0)]),
    "octahedron": (dict(size=1.0), [(1, 0, 0), (0, 0, -1), (1 / 3, 1 / 3, 1 / 3)]),
    "hex_prism": (dict(radius=1.0, height=2.0), [(0, 0, 1), (0, 1, 0), (2 / 3 ** 0.5, 0, 0)]),
    "triangle": (dict(a=(0, 0, 0), b=(1, 0, 0), c=(0, 1, 0), thickness=0.2),
                 [(0.2, 0.2, 0.1), (0.3, 0.3, -0.1)]),
    "quad": (dict(a=(0, 0, 0), b=(1, 0, 0), c=(1, 1, 0), d=(0, 1, 0), thickness=0.2),
             [(0.5, 0.5, 0.1), (0.9, 0.9, -0.1)]),
    "bezier": (dict(a=(0, 0, 0), b=(1, 1, 0), c=(2, 0, 0), radius=0.1),
               [(0, 0, 0.1), (1, 0.6, 0), (2.1, 0, 0)]),
    "bezier3": (dict(a=(0, 0, 0), b=(1, 1, 0), c=(2, 1, 0), d=(3, 0, 0), radius=0.1),
                [(0, 0, 0.1), (1.5, 0.85, 0), (3.1, 0, 0)]),
    "polyline": (dict(points=[(0, 0, 0), (1, 0, 0), (1, 1, 0)], radii=[0.1, 0.1, 0.1]),
                 [(0.5, 0.1, 0), (1.1, 0.5, 0), (1, 1.1, 0)]),
    # 2D shapes: points of the plane, checked on an extrusion at z = 0.
    "circle": (dict(radius=1.5), [(1.5, 0), (0, -1.5)]),
    "rectangle": (dict(size=(2.0, 1.0)), [(1, 0), (0, 0.5), (0.3, -0.5)]),
    "rounded_rectangle": (dict(size=(2.0, 1.0), radii=(0.1, 0.4, 0.2, 0.3)),
                          [(1, 0), (0.6 + 0.4 / 2 ** 0.5, 0.1 + 0.4 / 2 ** 0.5),
                           (-0.7 - 0.3 / 2 ** 0.5, -0.2 - 0.3 / 2 ** 0.5)]),
    "regular_polygon": (dict(sides=5, radius=1.0),
                        [(0, 1), (math.sin(0.4 * math.pi), math.cos(0.4 * math.pi)),
                         (math.sin(0.4 * math.pi) / 2, (1 + math.cos(0.4 * math.pi)) / 2)]),
    "equilateral_triangle": (dict(size=2.0), [(0, 2 / 3 ** 0.5), (0.3, -1 / 3 ** 0.5)]),
    "hexagon": (dict(radius=1.0), [(0, 1), (0.2, -1), (2 / 3 ** 0.5, 0)]),
    "rounded_x": (dict(size=2.0, radius=0.1),
                  [(1 + 0.1 / 2 ** 0.5, 1 + 0.1 / 2 ** 0.5),
                   (0.5 + 0.1 / 2 ** 0.5, 0.5 - 0.1 / 2 ** 0.5)]),
    "vesica": (dict(width=1.0, height=2.0), [(0, 1), (0, -1), (0.5, 0), (-0.5, 0)]),
    "arc": (dict(radius=1.0, angle=180.0, thickness=0.2), [(0, 1.1), (0, 0.9), (1, -0.1)]),
    "ring": (dict(radius=1.0, thickness=0.2, angle=180.0), [(0, 1.1), (0, 0.9), (1.05, 0)]),
    "star": (dict(points=5, radius=1.0, inner_radius=0.5),
             [(0, 1), (0.5 * math.sin(math.pi / 5), 0.5 * math.cos(math.pi / 5))]),
    "half_plane": (dict(normal=(0, 2), offset=0.5), [(3, 0.5), (-7, 0.5)]),
    "slab_2d": (dict(normal=(1, 0), offset=0.2, thickness=0.4), [(0.4, 3), (0, -5)]),
    "bezier_2d": (dict(a=(0, 0), b=(1, 1), c=(2, 0), radius=0.1),
                  [(1, 0.6), (2 + 0.1 / 2 ** 0.5, -0.1 / 2 ** 0.5)]),
    "bezier3_2d": (dict(a=(0, 0), b=(1, 1), c=(2, 1), d=(3, 0), radius=0.1),
                   [(1.5, 0.85), (3 + 0.1 / 2 ** 0.5, -0.1 / 2 ** 0.5)]),
    "polygon": (dict(points=[(0, 0), (2, 0), (2, 1), (1, 0.5), (0, 1)]),
                [(1, 0), (2, 0.5), (1, 0.5), (0.5, 0.75), (0, 0.2)]),
    # scenes/assets/logo.png (scripts/picture_logo.py), 2 wide: 1/32 a pixel; its bar's
    # columns 30 to 41 and rows 6 to 33 (from the top): edges midway between pixels.
    "image": (dict(path=str(ROOT / "scenes" / "assets" / "logo.png"), width=2.0),
              [(-0.0625, 0.625 - 12.5 / 32), (-0.0625, 0.625 - 20.5 / 32),
               (0.3125, 0.625 - 28.5 / 32), (-1 + 35.5 / 32, 0.4375)]),
    # DejaVu Sans' L (2048 units to the em) at 2.048 ems: its corners in thousandths.
    "text": (dict(string="L", font=str(ROOT / "scenes" / "assets" / "DejaVuSans-ASCII.ttf"),
                  size=2.048, align="left"),
             [(0.201, 1.493), (0.403, 0.8), (1.13, 0.085), (0.6, 0.0), (0.302, 1.493)]),
}

PHI = (1 + 5 ** 0.5) / 2
KNOWN_SURFACE.update({
    # The solids of sdfc/core/ops/solids.py: vertices, face centres, rims.
    "slab": (dict(x0=-0.6, x1=0.6, y0=-0.4, y1=0.5), [(0.6, 0, 5), (0, 0.5, -3), (-0.6, -0.4, 0)]),
    "wireframe_box": (dict(size=(1.0, 1.0, 1.0), thickness=0.2),
                      [(0.6, 0.6, 0), (0.4, 0.5, 0), (0.5, 0.6, 0.6)]),
    "tetrahedron": (dict(radius=3 ** 0.5), [(1, 1, -1), (-1, -1, -1), (1 / 3, 1 / 3, 1 / 3)]),
    "dodecahedron": (dict(radius=1.5), [(1.5 / 3 ** 0.5,) * 3, tuple(
        1.5 * 0.7946544722917661 * c / math.hypot(1, PHI) for c in (1, PHI, 0))]),
    "icosahedron": (dict(radius=1.5), [tuple(1.5 * c / math.hypot(1, PHI) for c in (0, PHI, 1)),
                                       (1.5 * 0.7946544722917661 / 3 ** 0.5,) * 3]),
    "rounded_cylinder": (dict(radius=0.5, rounding=0.1, height=1.0),
                         [(0.5, 0, 0), (0, 0.5, 0.3),
                          (0.4 + 0.1 / 2 ** 0.5, 0.4 + 0.1 / 2 ** 0.5, 0)]),
    "capped_cylinder": (dict(a=(0, 0, 0), b=(0, 2, 0), radius=0.5),
                        [(0.5, 1, 0), (0, 2, 0.2), (0.3, 0, 0)]),
    "frustum": (dict(a=(0, 0, 0), b=(2, 0, 0), radius_a=1.0, radius_b=0.5),
                [(0, 1, 0), (2, 0, 0.3), (1, 0.75, 0)]),
    # scenes/assets/plate.stl (scripts/mesh_plate.py), Z up: its faces at x, z = +-1 and
    # y = +-0.25 lie on the grid's planes at resolution 16, where the samples are 0.
    "mesh_file": (dict(path=str(ROOT / "scenes" / "assets" / "plate.stl"), resolution=16,
                       up="z"), [(0.8, 0.25, 0.8), (1, 0.1, 0.3), (-0.3, -0.25, -0.9)]),
})


@pytest.mark.parametrize("name", PRIMITIVES)
def test_primitive_geometry_matches_its_definition(name):
    params, points = KNOWN_SURFACE[name]
    node = getattr(sdfc, name)(**params)
    if node.dim == 2:  # a 2D shape: its extrusion at z = 0
        node, points = node.extrude(height=1.0), [(*p, 0.0) for p in points]
    scene = sdfc.Scene(node)
    d = scene.distance(np.array(points, float))
    np.testing.assert_allclose(d, 0, atol=1e-6)


def test_rounded_box_overall_size():
    scene = sdfc.Scene(sdfc.rounded_box(size=(2.0, 2.0, 2.0), radius=0.5))
    lo, hi = scene.bounds
    np.testing.assert_allclose(hi, [1, 1, 1])
    assert abs(scene.distance(np.array([[1.0, 0, 0]]))[0]) < 1e-6


def inside_points(scene, n=40000, seed=7):
    """Points inside the shape by an inside test that does not use the bounding
    rules (each warp's child at the warped point, sdfc.cpu.reference.eval_tree
    without posts), drawn in the scene's box and around it, with that test's
    values; also the points surely outside and the scene's size."""
    pts, size = compare.sample_points(scene, n, seed=seed)
    lo, hi = scene.bounds
    if np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)):
        rng = np.random.default_rng(seed + 1)
        pts = np.concatenate([pts, rng.uniform(lo, hi, (n, 3))])
    oracle = reference.eval_tree(scene.root, pts, posts=False)[:, 0]
    tol = 1e-3 * size
    return pts[oracle < -tol], pts[oracle > tol], size


@pytest.mark.parametrize("name", ROWS)
def test_field_inside_the_shape(gl_ready, name):
    """Inside the shape the field is negative, the GPU agrees with numpy, the
    slopes stay under the declared bound and |f| / L under the distance to the
    surface."""
    scene = op_scene(name)
    inside, outside, size = inside_points(scene)
    assert len(inside) >= 200, len(inside)
    f = reference.evaluate(scene.program, inside)[:, 0]
    assert np.all(f < 0), (np.mean(f >= 0), f.max())
    assert np.all(reference.evaluate(scene.program, outside)[:, 0] > 0)
    p32 = inside[:5000].astype(np.float32)
    gpu = scene.evaluate(p32, backend="gl")[:, 0]
    ref = scene.evaluate(p32, backend="numpy")[:, 0]
    assert compare.compare_fields(gpu, ref, size).ok, np.max(np.abs(gpu - ref)) / size
    rng = np.random.default_rng(8)
    d = rng.normal(size=inside.shape)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    step = 1e-4 * size
    b = reference.evaluate(scene.program, inside + d * step)[:, 0]
    slopes = np.abs(b - f) / step
    assert slopes.max() <= scene.lipschitz * (1 + 1e-6), (slopes.max(), scene.lipschitz)
    surface, _ = row_surface(name)
    probes = inside[:: max(1, len(inside) // 300)]
    fp = np.abs(reference.evaluate(scene.program, probes)[:, 0]) / scene.lipschitz
    brute = np.array([np.min(np.linalg.norm(surface - p, axis=1)) for p in probes])
    assert np.all(fp <= brute + 1e-9 * size), np.max(fp - brute) / size


@pytest.mark.parametrize("deform", ["bend", "taper", "twist"])
def test_a_deformed_tool_carves_and_a_deformed_shell_is_hollow(gl_ready, deform):
    tool = getattr(sdfc.box(size=(1.6, 0.3, 0.4)), deform)(rate=0.3)
    carved = sdfc.Scene(sdfc.difference(sdfc.box(size=(1.0, 1.0, 1.0)), tool))
    shell = sdfc.Scene(sdfc.shell(tool, thickness=0.02))
    centre = np.zeros((1, 3), np.float32)
    for scene in (carved, shell):
        for backend in ("numpy", "gl"):
            assert scene.evaluate(centre, backend=backend)[0, 0] > 0.05, (backend, scene.root.op)


STITCHED = [op.name for op in ops.OPS if op.post is not None]


@pytest.mark.parametrize("name", STITCHED)
def test_field_is_continuous_where_a_bounding_rule_takes_over(name):
    """Rows whose value is stitched from the child's and a bound (max with the
    distance to a region, min with a bound on other cells): dense samples along
    short segments, many of them across the region's boundary or the cells'
    walls, never slope more than the declared bound."""
    scene = op_scene(name)
    spec = ops.get(name)
    root = scene.program.lowered.root
    while root.op != name:  # the row's node under the scene's transforms
        root = root.children[0]
    pts, size = compare.sample_points(scene, 200_000, seed=9)
    if spec.post.mode == "max":  # near the region's boundary
        s = spec.post.numpy(pts, *root.args)
        pts = pts[np.abs(s) < 0.02 * size]
    pts = pts[:3000]
    assert len(pts) > 500
    rng = np.random.default_rng(10)
    d = rng.normal(size=pts.shape)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    u = np.linspace(-0.02, 0.02, 41) * size
    seg = pts[:, None, :] + d[:, None, :] * u[None, :, None]
    f = reference.evaluate(scene.program, seg.reshape(-1, 3))[:, 0].reshape(seg.shape[:2])
    slopes = np.abs(np.diff(f, axis=1)) / (u[1] - u[0])
    assert slopes.max() <= scene.lipschitz * (1 + 1e-6), (slopes.max(), scene.lipschitz)
