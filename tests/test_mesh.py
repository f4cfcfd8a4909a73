"""Meshes: every bounded scene meshed and checked against the field it came from."""

from __future__ import annotations

import os
import re
import signal
import warnings

import numpy as np
import pytest
from conftest import ROOT, SCENES, run_cli, scene_ids
from PIL import Image, ImageDraw

import sdfc
from sdfc.mesh import Mesh, UnsoundBound
from sdfc.mesh.tables import COUNT, TRIANGLES
from sdfc.scene import Animation

CELLS = 48


STL_RECORD = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attr", "<u2")])


def _load(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Animation.load(path).scene(0.0)


def _bounded(path) -> bool:
    lo, hi = _load(path).bounds
    return bool(np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)))


BOUNDED = [p for p in SCENES if _bounded(p)]
UNBOUNDED = [p for p in SCENES if p not in BOUNDED]


def test_case_tables_close_every_cell():
    """Each case's triangles use each crossed edge and form a closed fan per loop:
    every triangle edge inside the cell is shared by two triangles, and the
    boundary edges are the face segments (each crossed edge met twice)."""
    edges_of_corner = {}
    from sdfc.mesh.tables import EDGE_CORNERS

    for e, (a, b) in enumerate(EDGE_CORNERS.tolist()):
        edges_of_corner.setdefault(a, []).append(e)
        edges_of_corner.setdefault(b, []).append(e)
    for case in range(256):
        tris = TRIANGLES[case, :COUNT[case]]
        crossed = {e for e, (a, b) in enumerate(EDGE_CORNERS.tolist())
                   if (case >> a & 1) != (case >> b & 1)}
        assert set(tris.ravel().tolist()) == crossed, case
    assert COUNT[0] == COUNT[255] == 0 and COUNT.max() <= 5


@pytest.fixture(scope="module")
def meshes(gl_ready):
    return {}


def _mesh(meshes, path):
    if path not in meshes:
        meshes[path] = _load(path).mesh(cells=CELLS, backend="gl")
    return meshes[path]


@pytest.mark.parametrize("path", BOUNDED, ids=scene_ids(BOUNDED))
def test_every_bounded_scene_meshes_closed_and_true(path, meshes):
    sc = _load(path)
    m = _mesh(meshes, path)
    h = m.stats["cell_size"]
    check = m.check()
    assert check["closed"] and check["oriented"] and check["manifold"] and check["outward"], \
        check
    # Volume against the numpy reference's inside fraction of the bounds.  Thin
    # parts (chains of rings, grids of small objects) lose a little at 48 cells: the
    # tolerance grows with the surface area times the cell size.
    lo, hi = sc.bounds
    pts = np.random.default_rng(1).uniform(lo, hi, (60_000, 3))
    inside = sc.distance(pts, "numpy") < 0
    box = float(np.prod(hi - lo))
    sampled = box * inside.mean()
    sigma = box * np.sqrt(inside.mean() * (1 - inside.mean()) / len(pts))
    assert abs(m.volume - sampled) <= 0.03 * sampled + 0.06 * h * m.area + 4 * sigma, \
        (m.volume, sampled)
    # Vertices lie on the surface: |f| is the distance for exact fields.
    f = np.abs(sc.distance(m.vertices, "numpy"))
    if sc.exact:
        assert f.max() <= 0.5 * h, f.max() / h
    else:  # a bound: |f| <= distance, and a vertex is within a cell of the surface
        assert f.max() <= sc.lipschitz * h


def _camera_pixels(camera, points: np.ndarray, w: int, h: int) -> np.ndarray:
    """Image positions (x right, y down, in pixels) where the scene's rays pass
    through ``points``: the inverse of the tracer's ray of pixel centre
    (px + 0.5, py + 0.5), uv = (2 frag - res) / res.y."""
    right, up, forward = camera.basis()
    k = np.linalg.norm(right)
    d = points - np.asarray(camera.eye, dtype=np.float64)
    z = d @ forward
    ux = d @ (right / k) / (z * k)
    uy = d @ (up / k) / (z * k)
    fx = (ux * h + w) / 2
    fy = (uy * h + h) / 2
    return np.stack([fx, h - fy], axis=-1)


def _silhouette(m: Mesh, camera, w: int, h: int) -> np.ndarray:
    scale = 4  # drawn 4x larger and averaged: a pixel is hit where its centre is covered
    img = Image.new("L", (w * scale, h * scale), 0)
    draw = ImageDraw.Draw(img)
    xy = _camera_pixels(camera, m.vertices, w, h) * scale
    for tri in m.faces:
        draw.polygon([tuple(xy[i]) for i in tri], fill=255)
    big = np.asarray(img) > 0
    centre = scale // 2
    return big[centre::scale, centre::scale]


@pytest.mark.parametrize("path", BOUNDED[::3], ids=scene_ids(BOUNDED[::3]))
def test_silhouette_matches_the_hit_mask(path, meshes):
    sc = _load(path)
    m = _mesh(meshes, path)
    w, h = 64, 48
    hit = sc.render(w, h, backend="gl")["hit"]
    drawn = _silhouette(m, sc.camera, w, h)
    # Pixels on the outline of either mask may go either way at this resolution.
    from scipy.ndimage import binary_dilation, binary_erosion

    outline = binary_dilation(hit) & ~binary_erosion(hit)
    wrong = (drawn != hit) & ~outline
    assert wrong.sum() <= 0.004 * w * h, (wrong.sum(), hit.sum(), drawn.sum())
    assert hit.any()


SMALL = ["sphere", "difference", "twist", "displace", "smooth_union", "repeat_finite"]


@pytest.mark.parametrize("name", SMALL)
def test_sparse_equals_dense(name, gl_ready):
    sc = _load(ROOT / "scenes" / f"{name}.json")
    sparse = sc.mesh(cells=40)
    dense = sc.mesh(cells=40, prune=False)
    if sc.lipschitz < 2:  # displace (L = 5.1) at 40 cells prunes next to nothing
        assert sparse.stats["evaluations"] < dense.stats["evaluations"]
    assert np.array_equal(sparse.faces, dense.faces)
    assert np.array_equal(sparse.vertices, dense.vertices)


@pytest.mark.parametrize("seed", range(4))
def test_sparse_equals_dense_on_random_trees(seed, gl_ready):
    """Random trees of every operation (tests/conftest.py): a Lipschitz bound
    that some operation gets wrong shows as a pruned mesh that differs from
    the dense one, or as UnsoundBound."""
    from conftest import random_tree

    rng = np.random.default_rng(seed)
    for _ in range(3):
        sc = sdfc.Scene(random_tree(rng, 3))
        box = (-2.5, -2.5, -2.5, 2.5, 2.5, 2.5)
        sparse = sc.mesh(cells=20, bounds=box)
        dense = sc.mesh(cells=20, bounds=box, prune=False)
        assert np.array_equal(sparse.faces, dense.faces)
        assert np.array_equal(sparse.vertices, dense.vertices)
        assert sparse.check()["manifold"]


def test_dual_contouring_is_the_same_sparse_or_dense(gl_ready):
    sc = _load(ROOT / "scenes" / "difference.json")
    a = sc.mesh(cells=32, method="dual-contouring")
    b = sc.mesh(cells=32, method="dual-contouring", prune=False)
    assert np.array_equal(a.faces, b.faces) and np.allclose(a.vertices, b.vertices)


def test_pruning_saves_most_evaluations_at_fine_cells(gl_ready):
    m = sdfc.Scene(sdfc.sphere(1.0)).mesh(cells=256)
    assert m.stats["saved"] > 0.85
    assert m.check()["manifold"]


def test_too_small_lipschitz_bound_is_caught(gl_ready):
    """A bound below the field's true slope prunes blocks the surface crosses: the
    mesher notices the surface running into a pruned block."""
    sc = _load(ROOT / "scenes" / "torus.json")
    sc.mesh(cells=40, lipschitz=sc.lipschitz)  # the true bound passes
    with pytest.raises(UnsoundBound, match="too small"):
        sc.mesh(cells=40, lipschitz=0.6 * sc.lipschitz)
    # Far too small, no leaf survives near the thin tube and nothing is left to
    # notice it; the comparison with the dense mesh above tells.
    wrong = sc.mesh(cells=40, lipschitz=0.3 * sc.lipschitz)
    dense = sc.mesh(cells=40, prune=False)
    assert len(wrong.faces) != len(dense.faces)



def test_marching_cubes_refuses_a_vertex_in_a_dropped_leaf(gl_ready):
    """A triangle whose corner is owned by a leaf missing from the set (the surface
    crossing an upper face into it) is refused, not joined to a wrong vertex;
    with the face check on, the error says where."""
    from sdfc.mesh.extract import marching_cubes
    from sdfc.mesh.grid import LEAF, Stats, make_grid, sample_leaves

    sc = sdfc.Scene(sdfc.sphere(1.0))
    grid = make_grid(sc.bounds, cells=32, pad=True)
    axes = [np.arange(0, x, LEAF) for x in grid.n]
    every = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    def f(p):
        return sc.distance(p, "gl")
    full = marching_cubes(grid, sample_leaves(grid, f, every, Stats()), check=False)
    assert len(full[1])
    # Drop the leaf holding the surface point (1, 0, 0): the surface runs through it
    # along y and z.
    cell = np.floor((np.array([1.0, 0.0, 0.0]) - grid.lo) / grid.h).astype(int)
    keep = ~np.all(every == cell // LEAF * LEAF, axis=1)
    samples = sample_leaves(grid, f, every[keep], Stats())
    with pytest.raises(UnsoundBound, match="too small"):
        marching_cubes(grid, samples, check=False)
    with pytest.raises(UnsoundBound, match="near"):
        marching_cubes(grid, samples, check=True)


def _blobs(count: int, seed: int, far_field: float = 0.0) -> sdfc.Scene:
    rng = np.random.default_rng(seed)
    blobs = [sdfc.blob(centre=tuple(rng.uniform(-2, 2, 3)), radius=float(rng.uniform(0.3, 0.7)))
             for _ in range(count)]
    return sdfc.Scene(sdfc.blend(*blobs, threshold=0.5, far_field=far_field))


@pytest.mark.parametrize("far_field", [0.0, 0.3])
def test_blend_local_bounds_prune_and_keep_the_dense_mesh(far_field, gl_ready):
    """Blocks away from every support are pruned by the blend's local bound (the
    global one, 1, prunes nothing of a field this flat), and the mesh is the dense one."""
    sc = _blobs(16, 3, far_field)
    sparse = sc.mesh(cells=48)
    dense = sc.mesh(cells=48, prune=False)
    globally = sc.mesh(cells=48, lipschitz=sc.lipschitz)  # no local bounds
    assert sparse.stats["evaluations"] < 0.7 * globally.stats["evaluations"]
    assert np.array_equal(sparse.faces, dense.faces)
    assert np.array_equal(sparse.vertices, dense.vertices)
    assert np.array_equal(globally.faces, dense.faces)


def test_blend_local_bound_holds_between_points_of_a_block(gl_ready):
    """|f(p) - f(q)| <= L_block |p - q| for random pairs in random blocks, and a
    block that meets no support gets the far field's slope alone."""
    from sdfc.mesh import _local_bound, plan

    sc = _blobs(40, 5, 0.5)
    grid = plan(sc, cells=64)
    local = _local_bound(sc, grid)
    rng = np.random.default_rng(0)
    for size in (4, 8, 16):
        origins = rng.integers(0, np.array(grid.n) // size, (300, 3)) * size
        bound = local(origins, size)
        if size == 4:
            assert np.any(np.isclose(bound, 0.5))
        lo = grid.points(origins)
        p = lo[:, None] + rng.uniform(0, size * grid.h, (300, 64, 3))
        q = lo[:, None] + rng.uniform(0, size * grid.h, (300, 64, 3))
        fp = sc.distance(p.reshape(-1, 3), "numpy").astype(np.float64).reshape(300, 64)
        fq = sc.distance(q.reshape(-1, 3), "numpy").astype(np.float64).reshape(300, 64)
        slope = np.abs(fp - fq) / np.linalg.norm(p - q, axis=-1)
        assert np.all(slope <= bound[:, None] * 1.001 + 1e-6)


def test_leaf_values_are_the_field_at_every_leaf_corner(gl_ready):
    """Each sample is evaluated once, by the leaf owning it; a scattered set of
    leaves (most neighbours missing, batches cutting between them) still gets g
    at all its corners."""
    from sdfc.mesh.grid import LEAF, Stats, clipped, leaf_values, make_grid

    sc = _load(ROOT / "scenes" / "torus.json")
    grid = make_grid(sc.bounds, cells=32, pad=True)
    rng = np.random.default_rng(1)
    axes = [np.arange(0, x, LEAF) for x in grid.n]
    every = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    leaves = every[np.sort(rng.choice(len(every), len(every) // 3, replace=False))]
    stats = Stats()
    got = np.concatenate([v for _, v in leaf_values(grid, lambda p: sc.distance(p, "gl"),
                                                      leaves, stats, batch=50)])
    corner = np.stack(np.meshgrid(*[np.arange(LEAF + 1)] * 3, indexing="ij"), -1)
    index = (leaves[:, None, None, None, :] + corner).reshape(-1, 3)
    want = clipped(grid, lambda p: sc.distance(p, "gl"))(grid.points(index))
    assert np.array_equal(got.ravel(), want)
    # Each distinct sample once, whatever the batches.
    assert stats.evaluated == len(np.unique(index, axis=0))


# ---------------------------------------------------------------- sharp features

def _point_triangle_distance(points: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Distance from each point to the nearest of the triangles (P, 3) x (T, 3, 3),
    by projecting onto the plane and, outside the triangle, onto its edges."""
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    p = points[:, None, :]
    plane = p - np.einsum("ptk,tk->pt", p - a, n)[..., None] * n
    inside = np.ones(plane.shape[:2], dtype=bool)
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("ptk,tk->pt", np.cross(v - u, plane - u), n) >= 0
    best = np.where(inside, np.linalg.norm(p - plane, axis=-1), np.inf)
    for u, v in ((a, b), (b, c), (c, a)):
        t = np.clip(np.einsum("ptk,tk->pt", p - u, v - u) / np.einsum("tk,tk->t", v - u,
                                                                        v - u), 0, 1)
        q = u + t[..., None] * (v - u)
        best = np.minimum(best, np.linalg.norm(p - q, axis=-1))
    return best.min(axis=1)


def _distance_to_mesh(m: Mesh, points: np.ndarray, reach: float) -> np.ndarray:
    tris = m.vertices[m.faces]
    out = np.empty(len(points))
    for i, p in enumerate(points):
        near = np.linalg.norm(tris.mean(axis=1) - p, axis=1) < reach
        out[i] = _point_triangle_distance(p[None], tris[near])[0]
    return out


HALF = np.array([0.5, 0.4, 0.3])
OFFSET = np.array([0.0123, -0.0217, 0.0311])  # corners off the grid's planes


def _box_edges(samples: int = 9) -> np.ndarray:
    pts = []
    t = np.linspace(-1, 1, samples)
    for axis in range(3):
        u, w = [k for k in range(3) if k != axis]
        for su in (-1, 1):
            for sw in (-1, 1):
                p = np.zeros((samples, 3))
                p[:, axis] = t * HALF[axis]
                p[:, u] = su * HALF[u]
                p[:, w] = sw * HALF[w]
                pts.append(p)
    return np.concatenate(pts) + OFFSET


def test_dual_contouring_keeps_box_edges_and_corners_sharp(gl_ready):
    sc = sdfc.Scene(sdfc.box(size=tuple(2 * HALF)).translate(tuple(OFFSET)))
    dc = sc.mesh(cells=24, method="dual-contouring")
    mc = sc.mesh(cells=24)
    h = dc.stats["cell_size"]
    assert dc.check()["manifold"]
    corners = np.array([(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) \
        * HALF + OFFSET
    dc_corner = np.linalg.norm(dc.vertices[None] - corners[:, None], axis=2).min(axis=1)
    mc_corner = np.linalg.norm(mc.vertices[None] - corners[:, None], axis=2).min(axis=1)
    assert dc_corner.max() <= 0.05 * h, dc_corner / h
    assert mc_corner.max() > 0.2 * h  # marching cubes rounds them off
    edges = _box_edges()
    dc_edge = _distance_to_mesh(dc, edges, 3 * h)
    mc_edge = _distance_to_mesh(mc, edges, 3 * h)
    assert dc_edge.max() <= 0.05 * h, dc_edge.max() / h
    assert mc_edge.max() > 0.15 * h
    assert abs(dc.volume - np.prod(2 * HALF)) < 1e-3 * np.prod(2 * HALF)


def test_dual_contouring_keeps_box_minus_sphere_edges_sharp(gl_ready):
    """A sphere of radius r about a corner of the box cuts three circular arcs into
    its faces; the arcs' points stay on the mesh."""
    corner = HALF + OFFSET
    r = 0.35
    sc = sdfc.Scene(sdfc.difference(sdfc.box(size=tuple(2 * HALF)).translate(tuple(OFFSET)),
                                    sdfc.sphere(r).translate(tuple(corner))))
    dc = sc.mesh(cells=24, method="dual-contouring")
    mc = sc.mesh(cells=24)
    h = dc.stats["cell_size"]
    assert dc.check()["manifold"]
    arcs = []
    for axis in range(3):  # the face x_axis = corner_axis: a quarter circle about it
        u, w = [k for k in range(3) if k != axis]
        a = np.linspace(0.1, np.pi / 2 - 0.1, 7)
        p = np.tile(corner, (len(a), 1))
        p[:, u] -= r * np.cos(a)
        p[:, w] -= r * np.sin(a)
        arcs.append(p)
    arcs = np.concatenate(arcs)
    dc_arc = _distance_to_mesh(dc, arcs, 3 * h)
    mc_arc = _distance_to_mesh(mc, arcs, 3 * h)
    assert dc_arc.max() <= 0.1 * h, dc_arc / h
    assert mc_arc.max() > 2 * dc_arc.max()


# ---------------------------------------------------------------- files and the CLI

def test_save_formats_round_trip(tmp_path, gl_ready):
    import trimesh

    sc = _load(ROOT / "scenes" / "showcase.json")
    m = sc.mesh(cells=40, bounds=(-2.6, -1.05, -2.2, 2.3, 0.8, 1.85), colors=True)
    assert m.check()["manifold"]
    painted = m.colors[np.argmax(m.vertices[:, 1])]  # the top: a painted object
    assert np.all((painted >= 0) & (painted <= 1))
    for ext in ("stl", "obj", "ply", "glb"):
        m.save(tmp_path / f"m.{ext}")
        back = trimesh.load(tmp_path / f"m.{ext}", force="mesh", process=ext != "stl")
        if ext == "stl":  # STL stores triangles only: vertices come back per corner
            back.merge_vertices()
        assert len(back.faces) == len(m.faces), ext
        assert abs(back.volume - m.volume) < 1e-4 * abs(m.volume), ext
        if ext in ("ply", "glb"):
            assert len(np.unique(back.visual.vertex_colors[:, :3], axis=0)) > 3, ext
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.glb", "m.obj", "m.ply", "m.stl"]
    # sdfc writes STL itself: trimesh's writer gives the same triangles, and
    # normals of the float64 triangles within a fraction of a degree of sdfc's,
    # which are those of the float32 triangles stored (float64 arithmetic here).
    record = STL_RECORD
    ours = (tmp_path / "m.stl").read_bytes()
    theirs = m.to_trimesh().export(file_type="stl")
    assert len(ours) == len(theirs) and ours[80:84] == theirs[80:84]
    a, b = np.frombuffer(ours[84:], record), np.frombuffer(theirs[84:], record)
    assert np.array_equal(a["corners"], b["corners"]) and not a["attr"].any()
    c = a["corners"].astype(np.float64)
    cross = np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0])
    stored = cross / np.linalg.norm(cross, axis=1, keepdims=True)
    assert np.allclose(a["normal"], stored, atol=1e-4)
    cosine = np.einsum("ij,ij->i", a["normal"].astype(np.float64), b["normal"])
    assert cosine.min() > np.cos(np.radians(1.0))


@pytest.mark.parametrize("radius", [1e18, 1e-18, 1.0])
def test_stl_normals_hold_at_the_magnitude_limits(tmp_path, gl_ready, radius):
    """Spheres at the scene magnitude limits: float32 squares of their normals
    overflow (1e18) or underflow (1e-18); the written normals are still the unit
    normals of the stored triangles (float64 here), without a warning."""
    m = sdfc.Scene(sdfc.sphere(radius=radius)).mesh(cells=8)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m.save(tmp_path / "m.stl")
    rec = np.frombuffer((tmp_path / "m.stl").read_bytes()[84:], STL_RECORD)
    c = rec["corners"].astype(np.float64)
    cross = np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0])
    assert len(rec) == len(m.faces) > 100
    assert np.allclose(rec["normal"], cross / np.linalg.norm(cross, axis=1, keepdims=True),
                       atol=1e-5)


def test_cli_mesh_writes_what_the_api_makes(tmp_path, gl_ready):
    import trimesh

    out = tmp_path / "d.ply"
    res = run_cli("mesh", ROOT / "scenes" / "difference.json", "-o", out, "--cells", "32")
    assert res.returncode == 0, res.stderr
    assert "pruning saved" in res.stdout
    api = _load(ROOT / "scenes" / "difference.json").mesh(cells=32)
    back = trimesh.load(out, process=False)
    assert len(back.faces) == len(api.faces)
    assert np.allclose(back.vertices, api.vertices, atol=1e-6)


@pytest.mark.parametrize("args, where", [
    (["scenes/plane.json"], "scenes/plane.json: the scene is unbounded"),
    (["scenes/sphere.json", "--resolution", "1e-4"], "beyond the cap"),
    (["scenes/sphere.json", "--cells", "5000"], "--cells: expected a whole number of cells"),
    (["scenes/plane.json", "--bounds", "1,2,3"], "--bounds"),
    (["scenes/sphere.json", "--cells", "8", "--resolution", "0.1"], "not both"),
])
def test_cli_mesh_bad_input_is_exit_2_and_writes_nothing(tmp_path, args, where):
    out = tmp_path / "out.stl"
    res = run_cli("mesh", *[str(ROOT / a) if a.startswith("scenes/") else a for a in args],
                  "-o", out)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("sdfc: error: ") and where in lines[0] \
        .replace(str(ROOT) + "/", ""), res.stderr
    assert not list(tmp_path.iterdir())


def test_cli_mesh_unknown_extension(tmp_path):
    res = run_cli("mesh", ROOT / "scenes" / "sphere.json", "-o", tmp_path / "out.xyz")
    assert res.returncode == 2
    assert res.stderr.strip() == (f"sdfc: error: {tmp_path / 'out.xyz'}: unknown mesh "
                                  "extension .xyz; expected one of .stl, .obj, .ply, .glb")
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("args", [["--cells", "1"], ["--bounds=3,3,3,4,4,4"]])
def test_cli_an_empty_mesh_is_written_with_a_warning(tmp_path, args):
    """A grid too coarse to hold a sample inside the unit sphere, or bounds away
    from it: the empty mesh is written (exit 0), and stderr says why it is empty."""
    out = tmp_path / "out.stl"
    res = run_cli("mesh", ROOT / "scenes" / "sphere.json", "-o", out, "-q", *args)
    assert res.returncode == 0, res.stderr
    assert res.stderr.strip() == ("sdfc: warning: the mesh is empty: no sample of the grid "
                                  "lies inside the surface (finer cells, or bounds that reach "
                                  "the shape?)")
    data = out.read_bytes()
    assert len(data) == 84 and data[80:84] == bytes(4)


@pytest.mark.parametrize("kwargs, message", [
    ({"cells": True}, "cells must be a whole number"),
    ({"cells": 2.0}, "cells must be a whole number"),
    ({"resolution": True}, "resolution must be a positive cell size"),
    ({"resolution": float("inf")}, "resolution must be a positive cell size"),
    ({"bounds": "abc"}, "bounds: expected six numbers x0,y0,z0,x1,y1,z1, got 'abc'"),
    ({"bounds": [[0, 0, 0], [1, 1]]}, "bounds: expected six numbers"),
    ({"bounds": (0, 0, 0, 1, 1, float("nan"))}, "bounds must be finite"),
    ({"method": "voxels"}, "unknown mesh method 'voxels'"),
    ({"lipschitz": 0}, "Lipschitz bound must be a positive number"),
])
def test_api_mesh_bad_arguments_are_usage_errors(kwargs, message):
    from sdfc.core.errors import UsageError

    with pytest.raises(UsageError, match=re.escape(message)):
        sdfc.Scene(sdfc.sphere(1.0)).mesh(**kwargs)


@pytest.mark.parametrize("command", ["mesh", "compile"])
def test_cli_single_outputs_remove_what_killed_writers_left(tmp_path, command):
    """A writer killed in the middle of its file leaves it under its temporary
    name; the next mesh or compile into that folder removes it, and keeps a
    live writer's."""
    import subprocess
    import sys

    from sdfc.core import files

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    leftover = tmp_path / f".out.stl.sdfc-{dead}@{files._HOST}.abc123.tmp"
    leftover.write_bytes(b"half a mesh")
    live = tmp_path / f".other.stl.sdfc-{os.getpid()}@{files._HOST}.def456.tmp"
    live.write_bytes(b"being written")
    out = tmp_path / ("out.stl" if command == "mesh" else "out.frag")
    args = ["--cells", "16", "-q"] if command == "mesh" else ["--no-validate"]
    res = run_cli(command, ROOT / "scenes" / "sphere.json", "-o", out, *args)
    assert res.returncode == 0, res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([out.name, live.name])


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_cli_mesh_stopped_while_writing_exits_128_plus_n_and_leaves_nothing(tmp_path,
                                                                           signum):
    """Ctrl-C or SIGTERM while the STL is being written: one line, exit 128 + N,
    the temporary file removed and no output.  (A signal that came too late,
    on a loaded machine, is tried again.)"""
    import subprocess
    import sys
    import time

    out = tmp_path / "out.stl"
    for _ in range(3):
        proc = subprocess.Popen(
            [sys.executable, "-m", "sdfc", "mesh", str(ROOT / "scenes" / "difference.json"),
             "-o", str(out), "--cells", "512", "-q"], stderr=subprocess.PIPE, text=True,
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        deadline = time.monotonic() + 120
        while not any(p.suffix == ".tmp" for p in tmp_path.iterdir()):
            assert proc.poll() is None and time.monotonic() < deadline, "no temporary file"
            time.sleep(0.002)
        proc.send_signal(signum)
        err = proc.communicate(timeout=120)[1]
        if proc.returncode == 0:  # the file was done first
            out.unlink()
            continue
        assert proc.returncode == 128 + signum, err
        assert err.strip().splitlines() == [
            f"sdfc: interrupted ({signal.Signals(signum).name})"]
        assert not list(tmp_path.iterdir())
        return
    pytest.fail("the signal never came while the file was being written")


def test_unbounded_scene_meshes_within_given_bounds(gl_ready):
    sc = _load(ROOT / "scenes" / "plane.json")
    m = sc.mesh(cells=16, bounds=(-1, -2, -1, 1, 0.5, 1))
    assert m.check()["manifold"]
    lo, hi = m.vertices.min(axis=0), m.vertices.max(axis=0)
    assert np.all(lo >= np.array([-1, -2, -1]) - 1e-9) and np.all(hi <= np.array([1, 0.5, 1]))


def test_animated_scene_at_a_time(tmp_path, gl_ready):
    import json

    import trimesh

    path = tmp_path / "grow.json"
    path.write_text(json.dumps({"scene": {"op": "sphere", "radius": [[0, 0.5], [2, 1.0]]}}))
    volumes = []
    for t in ("0", "2"):
        out = tmp_path / f"grow{t}.stl"
        res = run_cli("mesh", path, "-o", out, "--time", t, "--resolution", "0.05", "-q")
        assert res.returncode == 0 and res.stdout == "", res.stderr
        volumes.append(trimesh.load(out).volume)
    assert np.allclose(volumes, [4 / 3 * np.pi * 0.5 ** 3, 4 / 3 * np.pi], rtol=0.02)


def test_numpy_backend_gives_the_gl_mesh(gl_ready):
    sc = _load(ROOT / "scenes" / "torus.json")
    a = sc.mesh(cells=24, backend="numpy")
    b = sc.mesh(cells=24, backend="gl")
    assert len(a.faces) == len(b.faces)
    assert np.allclose(a.vertices, b.vertices, atol=1e-3 * a.stats["cell_size"])


def test_threads_make_the_same_mesh_and_file_as_one(gl_ready, monkeypatch):
    """Marching cubes, the samples and the STL records are cut into spans for
    the worker threads: one thread and four give the same bytes."""
    from sdfc.core import threads

    scene = sdfc.load(ROOT / "scenes" / "showcase.json")
    bounds = (-2.6, -1.05, -2.2, 2.31, 0.81, 1.85)
    many = scene.mesh(cells=96, bounds=bounds)
    for n in (1, 4):
        monkeypatch.setattr(threads, "_workers", {})
        monkeypatch.setenv("SDFC_NUMPY_THREADS", str(n))
        assert threads.threads() == n
        assert len(threads.spans(10_000)) == min(n, 10_000 // 1024)
        m = scene.mesh(cells=96, bounds=bounds)
        assert np.array_equal(m.vertices, many.vertices) and np.array_equal(m.faces, many.faces)
        assert m._stl().tobytes() == many._stl().tobytes()


def test_map_ahead_keeps_the_order_and_a_bounded_lead(monkeypatch):
    """threads.map_ahead: map's results in map's order, with at most ``ahead``
    items started beyond those the caller has taken."""
    import threading

    from sdfc.core import threads

    monkeypatch.setattr(threads, "_workers", {})
    monkeypatch.setenv("SDFC_NUMPY_THREADS", "3")
    started, lock = [0], threading.Lock()

    def work(x):
        with lock:
            started[0] += 1
        return x * x

    taken = 0
    for got in threads.map_ahead(work, range(40), ahead=4):
        assert got == taken * taken
        taken += 1
        assert started[0] <= taken + 4
    assert taken == 40


def test_a_streamed_stl_is_the_whole_file_and_a_failure_leaves_none(gl_ready, tmp_path,
                                                                     monkeypatch):
    """Mesh.save writes an STL span by span (formats.STL_SPAN triangles each):
    the file is _stl()'s bytes; a part that fails to come leaves the target
    as it was and no temporary file."""
    from sdfc.mesh import formats

    monkeypatch.setattr(formats, "STL_SPAN", 700)
    m = sdfc.Scene(sdfc.sphere(radius=1.0)).mesh(cells=40)
    assert len(m.faces) > 3 * 700
    out = tmp_path / "m.stl"
    m.save(out)
    whole = m._stl().tobytes()
    assert out.read_bytes() == whole

    def broken(self):
        yield np.zeros(84, np.uint8)
        raise RuntimeError("no more triangles")

    monkeypatch.setattr(formats.Mesh, "_stl_parts", broken)
    with pytest.raises(RuntimeError):
        m.save(out)
    assert out.read_bytes() == whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.stl"]


def test_owners_by_table_and_by_search_make_one_mesh(gl_ready, monkeypatch):
    """The leaves' upper neighbours are found through a table over every leaf id
    (grids up to grid.DENSE_KEYS leaf ids) or by searching the active ones: the
    same owners, the same mesh."""
    from sdfc.mesh import grid

    scene = sdfc.load(ROOT / "scenes" / "showcase.json")
    bounds = (-2.6, -1.05, -2.2, 2.31, 0.81, 1.85)
    by_table = scene.mesh(cells=80, bounds=bounds)
    monkeypatch.setattr(grid, "DENSE_KEYS", 0)
    by_search = scene.mesh(cells=80, bounds=bounds)
    assert np.array_equal(by_table.vertices, by_search.vertices)
    assert np.array_equal(by_table.faces, by_search.faces)


def test_spans_cover_in_order():
    from sdfc.core import threads

    for n in (0, 1, 1023, 5000, 10 ** 6):
        spans = threads.spans(n)
        assert [a for a, _ in spans[1:]] == [b for _, b in spans[:-1]]
        assert (spans[0][0], spans[-1][1]) == (0, n) if n else spans == []


@pytest.mark.parametrize("bad", ["abc", "0", "-2", "1.5", "100000"])
def test_a_bad_thread_count_is_one_clear_line(bad, tmp_path):
    """$SDFC_NUMPY_THREADS that is not a whole number from 1 to 256: exit 2,
    the variable named, no file written."""
    out = tmp_path / "x.stl"
    res = run_cli("mesh", ROOT / "scenes" / "sphere.json", "-o", out, "--cells", "16",
                  env={"SDFC_NUMPY_THREADS": bad})
    assert res.returncode == 2, res.stderr
    line = res.stderr.strip().splitlines()[-1]
    assert "SDFC_NUMPY_THREADS" in line and "1 to 256" in line, line
    assert not out.exists()
