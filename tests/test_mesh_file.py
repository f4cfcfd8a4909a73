"""mesh_file: a triangle mesh's sampled distance, against a distance computed
here from the formulas (closest points on triangles by brute force, the sign by
the solid angles' sum), for a cube, an icosphere and a torus (whose hole is
outside); its slopes measured against the bound it declares; the formats, the
refusals, the caches; CSG with it meshed closed; its Shadertoy export validated."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import trimesh
from conftest import ROOT, run_cli
from scipy.interpolate import RegularGridInterpolator

import sdfc
from sdfc.core import assets, disk_cache, meshes
from sdfc.core.ops import meshfile
from sdfc.cpu import reference
from sdfc.glsl import export, validate

SQRT3 = math.sqrt(3.0)


@pytest.fixture(autouse=True)
def cache_dir(tmp_path, monkeypatch):
    """A cache folder of the test's own: what one test writes no other reads."""
    folder = tmp_path / "cache"
    monkeypatch.setenv(assets.CACHE_ENV, str(folder))
    return folder


# ---------------------------------------------------------------- the oracle


def _segment_distance(p, a, b):
    """|p - closest point of segment ab|, p (n, 1, 3), a and b (1, m, 3)."""
    e = b - a
    t = np.clip(np.sum((p - a) * e, -1) / np.sum(e * e, -1), 0.0, 1.0)
    return np.linalg.norm(p - a - t[..., None] * e, axis=-1)


def brute_distance(points, vertices, faces):
    """The unsigned distance to the triangles: to the plane where the point's
    foot lies inside the triangle (on the inner side of its three edges), else
    to the nearest edge; the least over all triangles."""
    tri = vertices[faces]
    a, b, c = (tri[None, :, k] for k in range(3))
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    out = []
    for chunk in np.array_split(points, max(1, len(points) // 2000)):
        p = chunk[:, None, :]
        height = np.sum((p - a) * n, -1)
        foot = p - height[..., None] * n
        inside = np.ones(height.shape, bool)
        for u, v in ((a, b), (b, c), (c, a)):
            inside &= np.sum(np.cross(v - u, foot - u) * n, -1) >= 0
        d = np.where(inside, np.abs(height), np.inf)
        for u, v in ((a, b), (b, c), (c, a)):
            d = np.minimum(d, _segment_distance(p, u, v))
        out.append(d.min(1))
    return np.concatenate(out)


def winding_number(points, vertices, faces):
    """Sum of the solid angles the triangles subtend at each point over 4 pi
    (Van Oosterom and Strackee's formula): 1 inside a closed outward mesh."""
    tri = vertices[faces]
    total = np.zeros(len(points))
    for chunk in np.array_split(np.arange(len(points)), max(1, len(points) // 2000)):
        p = points[chunk][:, None, :]
        a, b, c = (tri[None, :, i] - p for i in range(3))
        la, lb, lc = (np.linalg.norm(x, axis=-1) for x in (a, b, c))
        num = np.sum(a * np.cross(b, c), -1)
        den = (la * lb * lc + np.sum(a * b, -1) * lc + np.sum(a * c, -1) * lb
               + np.sum(b * c, -1) * la)
        total[chunk] = np.sum(2 * np.arctan2(num, den), 1) / (4 * np.pi)
    return total


def brute_signed(points, vertices, faces):
    d = brute_distance(points, vertices, faces)
    return np.where(winding_number(points, vertices, faces) > 0.5, -d, d)


# ---------------------------------------------------------------- meshes


def quantized(mesh: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray]:
    """Vertices on multiples of 1/64 (the same bits in float32 and in text)."""
    return np.round(np.asarray(mesh.vertices) * 64) / 64, np.asarray(mesh.faces, np.int64)


MESHES = {
    "cube": quantized(trimesh.creation.box(extents=(2.0, 1.5, 1.0))),
    "icosphere": quantized(trimesh.creation.icosphere(subdivisions=1, radius=1.0)),
    "torus": quantized(trimesh.creation.torus(major_radius=1.0, minor_radius=0.4,
                                              major_sections=16, minor_sections=8)),
}


def write(path, vertices, faces, file_type=None):
    trimesh.Trimesh(vertices, faces, process=False).export(str(path), file_type=file_type)
    return str(path)


def field64(scene, points):
    """The numpy reference's field in float64."""
    return reference.evaluate(scene.program, np.asarray(points, np.float64))[:, 0]


def grid_of(path, resolution=10, mode="signed", thickness=0.0, up="y"):
    return meshes.load(str(path), meshes.Shape(resolution, mode, thickness, up))


def trilinear(grid, points):
    """scipy's interpolation of the grid's samples, points clamped to its box."""
    nx, ny, nz = grid.shape
    axes = [grid.origin[i] + grid.step * np.arange(n) for i, n in enumerate((nx, ny, nz))]
    f = RegularGridInterpolator(axes, np.transpose(grid.values, (2, 1, 0)))
    return f(np.clip(points, grid.origin, grid.hi))


def corner_spread(grid, points):
    """sum_c w_c |c - p| over the corners c of each point's cell (w_c its trilinear
    weights): |interpolation - d| is at most this for any 1-Lipschitz d."""
    g = (np.clip(points, grid.origin, grid.hi) - grid.origin) / grid.step
    c = np.minimum(np.floor(g), np.array(grid.cells) - 1)
    t = g - c
    out = np.zeros(len(points))
    for corner in np.ndindex(2, 2, 2):
        o = np.array(corner)
        w = np.prod(np.where(o == 1, t, 1 - t), axis=1)
        out += w * np.linalg.norm((c + o - g) * grid.step, axis=1)
    return out


@pytest.mark.parametrize("name", list(MESHES))
def test_samples_are_the_brute_force_signed_distance(tmp_path, name):
    v, f = MESHES[name]
    grid = grid_of(write(tmp_path / f"{name}.stl", v, f), resolution=10)
    pts = grid.points().reshape(-1, 3)
    np.testing.assert_allclose(grid.values.reshape(-1), brute_signed(pts, v, f), atol=1e-9)
    assert grid.values.min() < 0 < grid.values.max()


@pytest.mark.parametrize("name", list(MESHES))
def test_field_between_samples_and_outside(tmp_path, gl_ready, name):
    """Inside the grid the field is scipy's trilinear interpolation of the samples,
    within the corners' spread of the true distance; outside it it is
    sqrt(|p - q|^2 + f(q)^2), a lower bound up to the spread at q; numpy and GL agree."""
    v, f = MESHES[name]
    path = write(tmp_path / f"{name}.stl", v, f)
    grid = grid_of(path, resolution=10)
    scene = sdfc.Scene(sdfc.mesh_file(path, resolution=10))
    rng = np.random.default_rng(1)
    lo, hi = grid.origin, grid.hi
    inner = rng.uniform(lo, hi, (1200, 3))
    field = field64(scene, inner)
    np.testing.assert_allclose(field, trilinear(grid, inner), atol=1e-9)
    true = brute_signed(inner, v, f)
    spread = corner_spread(grid, inner)
    assert np.all(np.abs(field - true) <= spread + 1e-9)
    # On smooth parts far better than the spread: half a cell's worth at most.
    assert np.median(np.abs(field - true)) < 0.05 * grid.step
    outer = rng.uniform(lo - 3, hi + 3, (1500, 3))
    outer = outer[np.any((outer < lo) | (outer > hi), axis=1)]
    q = np.clip(outer, lo, hi)
    field = field64(scene, outer)
    np.testing.assert_allclose(field, np.hypot(np.linalg.norm(outer - q, axis=1),
                                               trilinear(grid, q)), atol=1e-9)
    assert np.all(field <= brute_distance(outer, v, f) + corner_spread(grid, q) + 1e-9)
    assert np.all(field >= np.linalg.norm(outer - q, axis=1) - 1e-9)
    both = np.concatenate([inner, outer]).astype(np.float32)
    gpu = scene.evaluate(both, backend="gl")[:, 0]
    ref = scene.evaluate(both, backend="numpy")[:, 0]
    np.testing.assert_allclose(gpu, ref, atol=2e-5 * float(np.max(hi - lo)))


def test_the_torus_hole_is_outside(tmp_path, gl_ready):
    v, f = MESHES["torus"]
    scene = sdfc.Scene(sdfc.mesh_file(write(tmp_path / "torus.ply", v, f), resolution=12))
    pts = np.array([[0, 0, 0], [0, 0, 0.3], [1.0, 0, 0], [0, -1.0, 0]], np.float32)
    want = brute_signed(pts.astype(float), v, f)
    assert want[0] > 0.5 and want[2] < -0.3  # the hole's centre, the tube's core
    for backend in ("numpy", "gl"):
        got = scene.evaluate(pts, backend=backend)[:, 0]
        assert np.all(np.sign(got) == np.sign(want)), (backend, got, want)


def _slopes(scene, points, step):
    rng = np.random.default_rng(2)
    d = rng.normal(size=points.shape)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return np.abs(field64(scene, points + d * step) - field64(scene, points)) / step


@pytest.mark.parametrize("name", list(MESHES))
def test_measured_slopes_stay_under_the_declared_bound(tmp_path, name):
    """sqrt(3) inside the grid, sqrt(2) outside it (the module notes of
    sdfc/core/ops/meshfile.py); and more than 1 somewhere: a bound of 1 would
    not hold."""
    v, f = MESHES[name]
    path = write(tmp_path / f"{name}.obj", v, f)
    grid = grid_of(path, resolution=10)
    scene = sdfc.Scene(sdfc.mesh_file(path, resolution=10))
    assert scene.lipschitz == SQRT3 and not scene.exact
    rng = np.random.default_rng(3)
    inner = rng.uniform(grid.origin, grid.hi, (20000, 3))
    step = 1e-5 * grid.step
    inside = _slopes(scene, inner, step)
    assert inside.max() <= SQRT3 * (1 + 1e-6), inside.max()
    # Along the gradient of the interpolation its full norm shows.
    g = scene.gradient(inner)
    norms = np.linalg.norm(g, axis=1)
    assert norms.max() <= SQRT3 * (1 + 1e-6) and norms.max() > 1.05, norms.max()
    outer = rng.uniform(grid.origin - 2, grid.hi + 2, (20000, 3))
    outer = outer[np.any((outer < grid.origin - 2 * step) | (outer > grid.hi + 2 * step),
                         axis=1)]
    outside = _slopes(scene, outer, step)
    assert outside.max() <= math.sqrt(2) * (1 + 1e-6), outside.max()
    # Across the box's faces: dense steps along segments that cross them.
    a = rng.uniform(grid.origin, grid.hi, (500, 3))
    b = a + rng.normal(size=a.shape) * float(np.max(grid.hi - grid.origin))
    u = np.linspace(0, 1, 300)
    seg = a[:, None] + (b - a)[:, None] * u[None, :, None]
    vals = field64(scene, seg.reshape(-1, 3)).reshape(seg.shape[:2])
    gaps = np.linalg.norm(np.diff(seg, axis=1), axis=-1)
    assert np.max(np.abs(np.diff(vals, axis=1)) / gaps) <= SQRT3 * (1 + 1e-6)


# ---------------------------------------------------------------- formats and parameters


def test_every_format_gives_the_same_grid(tmp_path):
    v, f = MESHES["torus"]
    paths = [write(tmp_path / "binary.stl", v, f),
             write(tmp_path / "ascii.stl", v, f, file_type="stl_ascii"),
             write(tmp_path / "mesh.obj", v, f), write(tmp_path / "mesh.ply", v, f),
             write(tmp_path / "mesh.glb", v, f)]
    embedded = trimesh.Trimesh(v, f, process=False).export(file_type="gltf", embed_buffers=True)
    (tmp_path / "mesh.gltf").write_bytes(embedded["model.gltf"])
    paths.append(str(tmp_path / "mesh.gltf"))
    assert open(paths[1], "rb").read(5) == b"solid"
    grids = [grid_of(p) for p in paths]
    for g in grids[1:]:
        assert g.shape == grids[0].shape and g.step == grids[0].step
        np.testing.assert_array_equal(g.origin, grids[0].origin)
        np.testing.assert_allclose(g.values, grids[0].values, atol=1e-12)


def test_a_gltf_scene_is_its_meshes_moved_and_joined(tmp_path):
    """Two nodes of a glTF scene, each with its transform: the grid of the two
    meshes moved as the nodes say, written as one mesh."""
    v, f = MESHES["cube"]
    scene = trimesh.Scene()
    moves = ([2.0, 0.0, 0.0], [-2.0, 0.5, 0.0])
    for i, move in enumerate(moves):
        scene.add_geometry(trimesh.Trimesh(v, f, process=False), node_name=f"part{i}",
                           transform=trimesh.transformations.translation_matrix(move))
    scene.export(str(tmp_path / "parts.glb"))
    joined = np.concatenate([v + moves[0], v + moves[1]]), np.concatenate([f, f + len(v)])
    a = grid_of(tmp_path / "parts.glb")
    b = grid_of(write(tmp_path / "joined.stl", *joined))
    np.testing.assert_array_equal(a.origin, b.origin)
    np.testing.assert_allclose(a.values, b.values, atol=1e-12)
    assert a.triangles == 2 * len(f)


def test_a_mesh_turned_inside_out_gives_the_same_grid(tmp_path):
    """Faces wound the other way (negative volume): the winding number is -1
    inside, read as inside; one face wound wrong: turned to agree."""
    v, f = MESHES["icosphere"]
    want = grid_of(write(tmp_path / "ball.stl", v, f)).values
    inverted = grid_of(write(tmp_path / "inverted.stl", v, f[:, ::-1])).values
    np.testing.assert_allclose(inverted, want, atol=1e-12)
    one = f.copy()
    one[7] = one[7, ::-1]
    np.testing.assert_allclose(grid_of(write(tmp_path / "one.obj", v, one)).values, want,
                               atol=1e-12)


def test_up_z_turns_the_file_s_z_to_y(tmp_path):
    v, f = MESHES["cube"]  # 2 x 1.5 x 1: its z extent becomes y
    turned = grid_of(write(tmp_path / "z_up.stl", v, f), up="z")
    by_hand = grid_of(write(tmp_path / "y_up.stl", np.c_[v[:, 0], v[:, 2], -v[:, 1]], f))
    np.testing.assert_allclose(turned.values, by_hand.values, atol=1e-12)
    np.testing.assert_allclose(turned.box[1], [1.0, 0.5, 0.75])
    node = sdfc.mesh_file(str(tmp_path / "z_up.stl"), resolution=10, up="z")
    lo, hi = sdfc.Scene(node).bounds
    assert np.all(lo < [-1, -0.5, -0.75]) and np.all(hi > [1, 0.5, 0.75])


def test_an_open_mesh_is_refused_and_unsigned_makes_a_shell(tmp_path):
    v, f = MESHES["cube"]
    f = f[~np.all(v[f][:, :, 0] == 1.0, axis=1)]  # the face at x = +1 gone: 4 open edges
    path = write(tmp_path / "open.stl", v, f)
    with pytest.raises(sdfc.SceneError, match=r"mesh_file/path: a closed mesh: open\.stl is "
                       r"not closed \(4 open edges\); give mode 'unsigned'"):
        sdfc.mesh_file(path, resolution=10)
    # Cells of (2 + 2 t) / 10: a shell of t = 0.2 could vanish between samples.
    with pytest.raises(sdfc.SceneError, match=r"mesh_file/thickness: a thickness of more than "
                       r"sqrt\(3\)/2 of a grid cell \(more than 0.2095 at resolution 10"):
        sdfc.mesh_file(path, resolution=10, mode="unsigned", thickness=0.2)
    node = sdfc.mesh_file(path, resolution=10, mode="unsigned", thickness=0.25)
    grid = meshfile.grid(node.param_dict())
    pts = grid.points().reshape(-1, 3)
    np.testing.assert_allclose(grid.values.reshape(-1), brute_distance(pts, v, f), atol=1e-9)
    scene = sdfc.Scene(node)
    # The shell is the distance less the thickness: the box's inside is outside the
    # shell, the open side's middle too (0.5 from its rim), the faces' points inside.
    probe = np.array([[0, 0, 0], [1.0, 0, 0], [-1.0, 0.2, 0.1], [0.3, 0.75, -0.2]])
    got = field64(scene, probe)
    want = brute_distance(probe, v, f) - 0.25
    assert np.all(np.abs(got - want) <= corner_spread(grid, probe) + 1e-9)
    np.testing.assert_allclose(want, [0.25, 0.25, -0.25, -0.25], atol=1e-12)
    assert np.all(np.sign(got) == np.sign(want)), got
    faces = np.random.default_rng(4).uniform(-1, 1, (500, 3)) * [1, 0.75, 0.5]
    faces[:, 0] = -1.0  # points of the face at x = -1: all inside the shell
    assert np.all(field64(scene, faces) < 0)
    lo, hi = scene.bounds
    assert np.all(lo < v.min(0) - 0.25) and np.all(hi > v.max(0) + 0.25)


@pytest.mark.parametrize("params, where, expected", [
    (dict(mode="unsigned"), "thickness", "a thickness > 0 with mode 'unsigned'"),
    (dict(thickness=0.1), "thickness", "0 with mode 'signed'"),
    (dict(resolution=256), "resolution", "a grid of at most 4,194,304 samples"),
    (dict(resolution=7), "resolution", "an integer >= 8 and <= 256"),
    (dict(mode="solid"), "mode", "unknown mode 'solid'"),
])
def test_bad_parameters_are_located(tmp_path, params, where, expected):
    path = write(tmp_path / "cube.stl", *MESHES["cube"])
    with pytest.raises(sdfc.SceneError) as info:
        sdfc.mesh_file(path, **params)
    assert info.value.path == f"mesh_file/{where}" and expected in str(info.value), info.value


def _bytes_of(mesh_type: str) -> bytes:
    return trimesh.Trimesh(*MESHES["cube"], process=False).export(file_type=mesh_type)


BAD_FILES = [
    ("truncated.stl", _bytes_of("stl")[:300],
     "not a valid STL file (a binary STL of 12 triangles, as its header says, has 684 bytes, "
     "this one 300"),
    ("short.stl", b"\x00" * 40, "shorter than a binary STL's 84-byte header"),
    ("empty.obj", b"", "empty.obj has none (empty, truncated or not a mesh)"),
    ("garbage.obj", b"v 0 0 0\nv 1 0 0\nf 1 2 3\n", "garbage.obj is not a valid OBJ file ("),
    ("truncated.ply", _bytes_of("ply")[:400], "truncated.ply is not a valid PLY file ("),
    ("truncated.glb", _bytes_of("glb")[:200], "truncated.glb is not a valid GLB file ("),
    ("huge.obj", b"v 0 0 0\nv 1e30 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n",
     "coordinates are finite numbers of magnitude at most 1e+18"),
    ("point.obj", b"v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n", "point.obj has no triangles of "
     "three distinct vertices"),
    ("mesh.txt", b"solid x\nendsolid x\n", "a mesh file ending in one of .stl"),
    ("outside.gltf", json.dumps({"asset": {"version": "2.0"}, "buffers": [
        {"uri": "../secret.bin", "byteLength": 8}]}).encode(),
     "a glTF file whose buffers are embedded (data: URIs), or a .glb: outside.gltf names the "
     "file '../secret.bin'"),
    ("list.gltf", b"[1, 2]", "list.gltf is not a valid glTF file (AttributeError"),
]


@pytest.mark.parametrize("name, data, message", BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_a_bad_file_is_one_located_line(tmp_path, name, data, message):
    (tmp_path / name).write_bytes(data)
    (tmp_path / "scene.json").write_text(json.dumps(
        {"scene": {"op": "union", "children": [
            {"op": "sphere", "radius": 0.5},
            {"op": "mesh_file", "path": name, "resolution": 8}]}}))
    with pytest.raises(sdfc.SceneError) as info:
        sdfc.load(tmp_path / "scene.json")
    text = str(info.value)
    assert "\n" not in text and "Traceback" not in text
    assert "scene.json: /scene/children/1/path: " in text and message in text, text


def test_bad_file_on_the_command_line_is_exit_2_and_writes_nothing(tmp_path):
    (tmp_path / "part.stl").write_bytes(_bytes_of("stl")[:-7])
    (tmp_path / "scene.json").write_text(json.dumps(
        {"scene": {"op": "mesh_file", "path": "part.stl", "resolution": 8}}))
    out = tmp_path / "out.png"
    done = run_cli("render", tmp_path / "scene.json", "-o", out, "--size", "32x24")
    assert done.returncode == 2 and not out.exists()
    assert done.stderr.count("\n") == 1 and "/scene/path: a readable mesh file: part.stl is " \
        "not a valid STL file" in done.stderr, done.stderr


def test_caps_are_checked_before_the_work(tmp_path, monkeypatch):
    path = write(tmp_path / "ball.stl", *MESHES["icosphere"])
    monkeypatch.setattr(meshes, "MAX_FILE_BYTES", 1000)
    with pytest.raises(sdfc.SceneError, match=r"a mesh file of at most 1,000 bytes; .*ball\.stl "
                       r"has 4,084"):
        sdfc.mesh_file(path)
    monkeypatch.setattr(meshes, "MAX_FILE_BYTES", 1 << 20)
    monkeypatch.setattr(meshes, "MAX_TRIANGLES", 79)
    with pytest.raises(sdfc.SceneError, match="a mesh of at most 79 triangles: ball.stl has 80"):
        sdfc.mesh_file(path)


def test_a_missing_dependency_names_the_extra():
    with pytest.raises(sdfc.SceneError, match=r"not installed: pip install 'sdfc\[mesh\]'"):
        meshes._optional("sdfc_no_such_module")


# ---------------------------------------------------------------- caches


def _counting(monkeypatch) -> list:
    calls = []
    compute = meshes.compute

    def counted(*args, **kwargs):
        calls.append(args[2])
        return compute(*args, **kwargs)

    monkeypatch.setattr(meshes, "compute", counted)
    return calls


def test_a_grid_is_computed_once_in_a_process_and_once_on_disk(tmp_path, monkeypatch,
                                                                cache_dir):
    calls = _counting(monkeypatch)
    path = write(tmp_path / "ball.stl", *MESHES["icosphere"])
    first = sdfc.Scene(sdfc.mesh_file(path, resolution=9))
    first.distance(np.zeros((1, 3)))
    sdfc.Scene(sdfc.mesh_file(path, resolution=9)).distance(np.zeros((1, 3)))
    assert len(calls) == 1  # check, bounds and numbers of two nodes: one computation
    files = list((cache_dir / "meshes").iterdir())
    assert len(files) == 1 and files[0].suffix == ".bin"
    # Another process (the disk layer, without the process's memo): read, not made.
    data = open(path, "rb").read()
    shape = meshes.Shape(9, "signed", 0.0, "y")
    again = meshes.cached_grid(data, "ball.stl", ".stl", shape)
    assert len(calls) == 1
    np.testing.assert_array_equal(again.values, meshfile.grid(first.root.param_dict()).values)
    # Another resolution, and the same bytes under another name: the key is the content.
    meshes.cached_grid(data, "copy.stl", ".stl", meshes.Shape(10, "signed", 0.0, "y"))
    meshes.cached_grid(data, "copy.stl", ".stl", shape)
    assert len(calls) == 2


@pytest.mark.parametrize("damage", ["flip", "truncate", "header", "empty", "other_key"])
def test_a_damaged_cache_file_is_made_again(tmp_path, monkeypatch, cache_dir, damage):
    calls = _counting(monkeypatch)
    data = open(write(tmp_path / "ball.stl", *MESHES["icosphere"]), "rb").read()
    shape = meshes.Shape(9, "signed", 0.0, "y")
    want = meshes.cached_grid(data, "ball.stl", ".stl", shape)
    (cached,) = (cache_dir / "meshes").iterdir()
    raw = bytearray(cached.read_bytes())
    if damage == "flip":
        raw[-100] ^= 0x40
    elif damage == "truncate":
        raw = raw[:len(raw) // 2]
    elif damage == "header":
        raw = raw.replace(b'"step": ', b'"step": -')
    elif damage == "empty":
        raw = bytearray()
    else:  # a grid of other parameters under this one's name
        other = meshes.cached_grid(data, "ball.stl", ".stl", meshes.Shape(8, "signed", 0.0, "y"))
        raw = bytearray(disk_cache.encode("0" * 64, *meshes._fields(other)))
    cached.write_bytes(bytes(raw))
    before = len(calls)
    got = meshes.cached_grid(data, "ball.stl", ".stl", shape)
    assert len(calls) == before + 1
    np.testing.assert_array_equal(got.values, want.values)
    assert meshes._read_cache(shape.key(assets.digest(data))) is not None  # rewritten


def test_an_unwritable_cache_only_costs_the_computation(tmp_path, monkeypatch):
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("")
    monkeypatch.setenv(assets.CACHE_ENV, str(blocker))
    path = write(tmp_path / "ball.stl", *MESHES["icosphere"])
    assert sdfc.Scene(sdfc.mesh_file(path, resolution=8)).distance(np.zeros((1, 3)))[0] < 0


# ---------------------------------------------------------------- with the rest of sdfc


def test_csg_with_a_box_meshes_closed(tmp_path, gl_ready):
    path = write(tmp_path / "ball.stl", *MESHES["icosphere"])
    ball = sdfc.mesh_file(path, resolution=16)
    part = sdfc.difference(ball, sdfc.box(size=(1.0, 1.0, 3.0)).translate((0.6, 0.0, 0.0)))
    m = sdfc.Scene(part).mesh(cells=40, backend="gl")
    check = m.check()
    assert check["closed"] and check["oriented"] and check["manifold"] and check["outward"], \
        check
    assert check["components"] == 1 and len(m.faces) > 1000


def test_the_example_scene_exports_to_shadertoy_and_validates():
    scene = sdfc.load(ROOT / "scenes" / "mesh_file.json")
    text = sdfc.compile(scene, target="shadertoy")
    assert len(text) < 120_000, len(text)  # the samples inlined: the example stays modest
    for stage, source in export.shaders(scene, "shadertoy"):
        validate.validate(source, stage)
