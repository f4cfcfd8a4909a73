"""sdfc.fogleman, fogleman/sdf's API over sdfc, against fogleman/sdf itself
(sdf-fork, the test extra): every name's field at random points within 1e-4
(and, for the rows sdfc computes differently, where the docstrings say it is the
same), the meshes of fogleman's example scripts and of small scripts of our own
within two of fogleman's sampling steps of fogleman's meshes, and the objects
accepted wherever sdfc takes a node."""

from __future__ import annotations

import math
import shutil
import struct
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import sdf
import trimesh

import sdfc
import sdfc.fogleman as fg
from sdfc.fogleman.core import TO_SDFC

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "bench"))
from bench_fogleman import surface_distance  # noqa: E402  (the benchmark's own measure)

EXAMPLES = Path(__file__).resolve().parents[2] / "shared" / "third_party" / \
    "fogleman-sdf-examples"
SAMPLES = 2 ** 16  # the example scripts' meshes, reduced from their 2^22 to 2^26
TOL = 1e-4

rng = np.random.default_rng(7)
P3 = np.concatenate([rng.uniform(-2, 2, (4000, 3)), rng.uniform(-0.8, 0.8, (2000, 3))])
P2 = np.concatenate([rng.uniform(-2, 2, (4000, 2)), rng.uniform(-0.8, 0.8, (2000, 2))])


def near(theirs, pts):
    return np.abs(theirs) < 0.1


def within(radius, z=None):
    """Points within ``radius`` of the Z axis (and inside the range ``z``)."""
    def where(theirs, pts):
        keep = np.hypot(pts[:, 0], pts[:, 1]) < radius
        if z is not None:
            keep &= (pts[:, 2] > z[0]) & (pts[:, 2] < z[1])
        return keep
    return where


def inside_above_base(theirs, pts):
    """Inside the pyramid, nearer a slanted face than its base (fogleman's formula
    measures to the slanted faces only)."""
    return (theirs <= 0) & (-theirs <= pts[:, 2])


# Each: an id, a function of the module (fogleman's sdf or sdfc.fogleman) making
# the shape, and where the two fields agree (None: everywhere).
SOLIDS = [
    ("sphere", lambda m: m.sphere(0.8, center=(0.1, 0.2, -0.3)), None),
    ("sphere_default", lambda m: m.sphere(), None),
    ("plane", lambda m: m.plane((0.3, 0.5, 1), (0.1, 0.2, 0.3)), None),
    ("plane_default", lambda m: m.plane(), None),
    ("slab", lambda m: m.slab(x0=-0.5, y1=0.6, z0=-0.2, z1=0.7), None),
    ("slab_k", lambda m: m.slab(x0=-0.5, x1=0.4, y0=-0.3, y1=0.6, z0=-0.2, k=0.3), None),
    ("box", lambda m: m.box((1, 0.6, 0.4), center=(0.1, 0.2, 0.3)), None),
    ("box_cube", lambda m: m.box(1.5), None),
    ("box_corners", lambda m: m.box(a=(-1, -0.5, 0), b=(0.5, 1, 0.6)), None),
    ("rounded_box", lambda m: m.rounded_box((1, 0.6, 0.8), 0.1), None),
    ("wireframe_box", lambda m: m.wireframe_box((1, 0.6, 0.8), 0.1), None),
    ("torus", lambda m: m.torus(1, 0.25), None),
    ("capsule", lambda m: m.capsule((0, 0, -0.5), (0.3, 0.5, 0.6), 0.3), None),
    ("cylinder", lambda m: m.cylinder(0.5), None),
    ("capped_cylinder", lambda m: m.capped_cylinder((0, 0, -0.5), (0.3, 0.5, 0.6), 0.3), None),
    ("rounded_cylinder", lambda m: m.rounded_cylinder(1, 0.2, 1.5), None),
    ("capped_cone", lambda m: m.capped_cone((0, 0, -0.5), (0.3, 0.5, 0.6), 0.5, 0.2), None),
    ("rounded_cone", lambda m: m.rounded_cone(0.5, 0.2, 1.0), None),
    ("pyramid", lambda m: m.pyramid(1.2), inside_above_base),
    ("tetrahedron", lambda m: m.tetrahedron(1), None),
    ("octahedron", lambda m: m.octahedron(1.2), None),
    ("dodecahedron", lambda m: m.dodecahedron(1.2), None),
    ("icosahedron", lambda m: m.icosahedron(1.2), None),
    ("translate", lambda m: m.box(0.8).translate((0.3, -0.2, 0.5)), None),
    ("scale", lambda m: m.box(0.8).scale(1.5), None),
    ("scale_xyz", lambda m: m.box(0.8).scale((1.5, 0.7, 1.2)), None),
    ("rotate", lambda m: m.box((1, 0.5, 0.3)).rotate(0.7, (1, 2, 3)), None),
    ("rotate_z", lambda m: m.box((1, 0.5, 0.3)).translate((0.5, 0, 0)).rotate(m.pi / 3), None),
    ("rotate_to", lambda m: m.capped_cone((0, 0, -0.5), (0.3, 0.5, 0.6), 0.5, 0.2)
     .rotate_to((0.3, -1, 0.4), (1, 1, 1)), None),
    ("orient_x", lambda m: m.capped_cone((0, 0, -0.5), (0.3, 0.5, 0.6), 0.5, 0.2)
     .orient(m.X), None),
    ("orient_y", lambda m: m.capped_cone((0, 0, -0.5), (0.3, 0.5, 0.6), 0.5, 0.2)
     .orient(m.Y), None),
    ("orient_down", lambda m: m.capped_cone((0, 0, -0.5), (0.3, 0.5, 0.6), 0.5, 0.2)
     .orient(-m.Z), None),
    ("orient_up", lambda m: m.capped_cone((0, 0, -0.5), (0.3, 0.5, 0.6), 0.5, 0.2)
     .orient(m.Z), None),
    ("circular_array", lambda m: m.box((0.3, 0.2, 0.5)).circular_array(8, 1.2), None),
    ("elongate", lambda m: m.sphere(0.5).elongate((0.3, 0.2, 0.4)), None),
    ("elongate_offcentre", lambda m: m.box((0.5, 0.3, 0.2), center=(0.1, 0.05, 0.1))
     .elongate((0.3, 0.2, 0.4)), None),
    ("elongate_flat", lambda m: m.sphere(0.5).elongate((0.3, 0, 0.4)), None),
    ("union", lambda m: m.sphere(0.7) | m.box(0.9).translate((0.5, 0, 0)), None),
    ("union_k", lambda m: m.sphere(0.7) | m.box(0.9).translate((0.5, 0, 0)).k(0.2), None),
    ("union_k_call", lambda m: m.sphere(0.7).union(
        m.box(0.9).translate((0.5, 0, 0)), m.capsule(-m.Z, m.Z, 0.2), k=0.3), None),
    ("union_mixed", lambda m: m.union(m.sphere(0.7), m.box(0.6).translate((0.6, 0, 0)).k(0.2),
                                      m.capsule(-m.Z, m.Z, 0.2)), None),
    ("difference", lambda m: m.sphere(0.9) - m.box(0.9).translate((0.5, 0, 0)), None),
    ("difference_k", lambda m: m.sphere(0.9) - m.box(0.9).translate((0.5, 0, 0)).k(0.2), None),
    ("intersection", lambda m: m.sphere(0.9) & m.box(0.9).translate((0.5, 0, 0)), None),
    ("intersection_k", lambda m: m.sphere(0.9) & m.box(0.9).translate((0.5, 0, 0)).k(0.2),
     None),
    ("blend", lambda m: m.sphere(0.9).blend(m.box(0.9), k=0.3), None),
    ("blend_default", lambda m: m.blend(m.sphere(0.9), m.box(0.9)), None),
    ("negate", lambda m: m.sphere(0.9).negate(), None),
    ("dilate", lambda m: m.box(0.9).dilate(0.1), None),
    ("erode", lambda m: m.box(0.9).erode(0.1), None),
    ("shell", lambda m: m.sphere(0.9).shell(0.1), None),
    ("twist", lambda m: m.box((1, 0.6, 0.4)).translate((0.3, -0.2, 0.1)).twist(0.7),
     within(0.6)),
    ("bend", lambda m: m.box((1, 0.6, 0.4)).translate((0.3, -0.2, 0.1)).bend(0.7),
     within(0.9, (-0.1, 0.3))),
    ("bend_linear", lambda m: m.box((1, 0.4, 0.6)).bend_linear(
        (-0.5, 0, 0.2), (0.6, 0.3, 0), (0, 0.2, 0.3), m.ease.in_out_quad), None),
    ("bend_radial", lambda m: m.box((1, 0.4, 0.6)).bend_radial(0.2, 0.9, 0.4,
                                                               m.ease.in_bounce), None),
    ("transition_linear", lambda m: m.capped_cylinder((0, 0, -0.7), (0, 0, 0.7), 0.5)
     .transition_linear(m.box((0.5, 0.7, 1.4)), (0, 0, -0.5), (0.1, 0, 0.6)), near),
    ("transition_cylinders", lambda m: m.cylinder(0.5).transition_linear(
        m.cylinder(0.2), m.Z * -0.5, m.Z * 0.7, m.ease.out_quad), near),
    ("transition_radial", lambda m: m.capped_cylinder((0, 0, -0.7), (0, 0, 0.7), 0.5)
     .transition_radial(m.box((0.5, 0.7, 1.4)), 0.1, 0.5, m.ease.in_out_cubic), near),
    ("wrap_around", lambda m: m.box((10, 0.2, 0.3)).wrap_around(-3, 3, 1.0), None),
    ("repeat", lambda m: m.sphere(0.3).repeat((1.0, 0.8, 0)), near),
    ("repeat_count", lambda m: m.sphere(0.3).repeat(1.0, count=(1, 2, 1)), near),
    ("repeat_padding", lambda m: m.sphere(0.3).repeat(1.0, count=1, padding=1), near),
    ("repeat_wide", lambda m: m.box((1.5, 0.3, 0.3)).repeat((1.0, 1.0, 0), padding=1), near),
    ("repeat_wide_count", lambda m: m.box((1.5, 0.3, 0.3)).repeat((1.0, 1.0, 0), count=1,
                                                                  padding=1), near),
    ("repeat_long", lambda m: m.rounded_box((0.2, 1e9, 0.5), 0.05).repeat((0.9, 0, 0)), near),
    ("extrude", lambda m: m.hexagon(0.8).extrude(0.6), None),
    ("extrude_to", lambda m: m.circle(0.8).extrude_to(m.rectangle((0.6, 0.5)), 1.2,
                                                      m.ease.in_out_quad), None),
    ("revolve", lambda m: m.circle(0.3, center=(0.2, 0.1)).revolve(0.7), None),
]

PROFILES = [
    ("circle", lambda m: m.circle(0.8, center=(0.1, 0.2)), None),
    ("line", lambda m: m.line((0.3, 1), (0.1, 0.2)), None),
    ("slab_2d", lambda m: m.d2.slab(x0=-0.5, y1=0.6, y0=-0.2, k=0.2), None),
    ("rectangle", lambda m: m.rectangle((1, 0.6), center=(0.1, 0.2)), None),
    ("rectangle_corners", lambda m: m.rectangle(a=(-1, -0.5), b=(0.5, 1)), None),
    ("rounded_rectangle", lambda m: m.rounded_rectangle(np.array((1.5, 1)),
                                                        (0.1, 0.2, 0.3, 0.4)), None),
    ("rounded_rectangle_one", lambda m: m.rounded_rectangle(np.array((1.5, 1)), 0.2), None),
    ("equilateral_triangle", lambda m: m.equilateral_triangle(), None),
    ("hexagon", lambda m: m.hexagon(0.8), None),
    ("rounded_x", lambda m: m.rounded_x(1.2, 0.1), None),
    ("polygon", lambda m: m.polygon([(0, 0), (1, 0.2), (0.8, 1), (0.2, 0.6), (-0.5, 1.1)]),
     None),
    ("translate_2d", lambda m: m.rectangle((1, 0.6)).translate((0.3, -0.2)), None),
    ("scale_2d", lambda m: m.rectangle((1, 0.6)).scale((1.5, 2)), None),
    ("scale_2d_uniform", lambda m: m.rectangle((1, 0.6)).scale(1.5), None),
    ("rotate_2d", lambda m: m.rectangle((1, 0.6)).translate((0.3, 0.1)).rotate(0.6), None),
    ("circular_array_2d", lambda m: m.rectangle((0.3, 0.2)).translate((1, 0))
     .circular_array(5), None),
    ("elongate_2d", lambda m: m.circle(0.4, center=(0.1, 0.05)).elongate((0.3, 0.2)), None),
    ("union_2d_k", lambda m: m.circle(0.7) | m.rectangle(0.9).translate((0.5, 0)).k(0.2), None),
    ("difference_2d", lambda m: m.circle(0.7) - m.rectangle(0.5), None),
    ("shell_2d", lambda m: m.circle(0.7).shell(0.1), None),
    ("repeat_2d", lambda m: m.circle(0.3).repeat((1, 0.8)), near),
    ("slice", lambda m: m.box((1, 0.6, 0.4)).rotate(0.5, (1, 1, 0)).slice(), None),
]


def _compare(make, pts, where):
    mine = make(fg)(pts)
    theirs = make(sdf)(pts)
    assert mine.shape == (len(pts), 1) and mine.dtype == np.float64
    keep = np.ones(len(pts), bool) if where is None else where(theirs.ravel(), pts)
    assert keep.sum() >= 50, keep.sum()
    err = np.abs(mine - theirs).ravel()[keep]
    assert err.max() < TOL, (err.max(), pts[keep][np.argmax(err)])


@pytest.mark.parametrize(("name", "make", "where"), SOLIDS, ids=[s[0] for s in SOLIDS])
def test_solid_fields_are_fogleman_s(name, make, where):
    _compare(make, P3, where)


@pytest.mark.parametrize(("name", "make", "where"), PROFILES, ids=[s[0] for s in PROFILES])
def test_profile_fields_are_fogleman_s(name, make, where):
    _compare(make, P2, where)


def test_the_fields_that_differ_have_fogleman_s_surface():
    """ellipsoid and pyramid (and beyond the copies, repeat) are other functions
    than fogleman's: the same inside and outside, so the same surface."""
    for make in (lambda m: m.ellipsoid((1, 0.5, 0.7)), lambda m: m.pyramid(1.2),
                 lambda m: m.sphere(0.3).repeat((1.0, 0.8, 0))):
        mine, theirs = make(fg)(P3).ravel(), make(sdf)(P3).ravel()
        assert np.all(np.sign(mine) == np.sign(theirs))
        assert np.abs(mine - theirs).max() > 1e-2  # they are not the same numbers


def test_a_wrong_field_is_caught():
    """The comparison fails on a field that is off by a little."""
    with pytest.raises(AssertionError):
        _compare(lambda m: m.sphere(0.8 + (2e-4 if m is fg else 0)), P3, None)


def test_every_public_name_of_fogleman_s_is_here():
    theirs, mine = {}, {}
    exec("from sdf import *", theirs)
    exec("from sdfc.fogleman import *", mine)
    assert set(theirs) <= set(mine)
    for name in ("X", "Y", "Z", "ORIGIN", "UP"):
        assert np.array_equal(mine[name], theirs[name])
    assert mine["pi"] == math.pi
    for module in ("d2", "d3", "ease"):
        names = {n for n in dir(getattr(sdf, module)) if not n.startswith("_")
                 and callable(getattr(getattr(sdf, module), n))
                 and getattr(getattr(getattr(sdf, module), n), "__module__", "").startswith("sdf")}
        assert names <= set(dir(getattr(fg, module))), names - set(dir(getattr(fg, module)))


def test_methods_are_fogleman_s():
    for cls, theirs in ((fg.SDF3, sdf.d3._ops), (fg.SDF2, sdf.d2._ops)):
        assert set(theirs) <= set(cls.OPS), set(theirs) - set(cls.OPS)
    f = fg.sphere(1)
    assert {"save", "generate", "show_slice", "k", "translate", "shell"} <= set(dir(f))
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = f.nope


@pytest.mark.parametrize("name", [n for n in dir(sdf.ease) if not n.startswith("_")
                                  and n not in ("np",)])
def test_easing_curves(name):
    t = np.linspace(0, 1, 2001)
    with np.errstate(invalid="ignore"):  # fogleman's in_out_circ takes sqrt(-0)
        mine, theirs = getattr(fg.ease, name)(t), getattr(sdf.ease, name)(t)
    tol = 2 ** -10 if "expo" in name else 1e-9  # sdfc's expo curves are continuous
    assert np.abs(mine - theirs).max() <= tol


def test_what_sdfc_cannot_compile_is_refused_with_a_reason():
    with pytest.raises(TypeError, match="a Python function cannot be one"):
        fg.box(1).bend_linear(fg.ORIGIN, fg.X, fg.Z, lambda t: t * t)
    with pytest.raises(ValueError, match="in_square"):
        fg.box(1).bend_linear(fg.ORIGIN, fg.X, fg.Z, fg.ease.in_square)

    @fg.sdf3
    def numpy_sphere(r):
        return lambda p: np.linalg.norm(p, axis=1) - r

    with pytest.raises(TypeError, match="numpy function cannot be one"):
        numpy_sphere(1)

    @fg.op3
    def grown(other, r):  # an operation of our names is fine
        return other.dilate(r)

    np.testing.assert_allclose(fg.sphere(1).grown(0.5)(np.array([[2.0, 0, 0]])), 0.5)
    # fogleman's own curve objects are taken by name
    f = fg.box(1).bend_linear(fg.ORIGIN, fg.X, fg.Z, sdf.ease.in_out_quad)
    g = sdf.box(1).bend_linear(sdf.ORIGIN, sdf.X, sdf.Z, sdf.ease.in_out_quad)
    np.testing.assert_allclose(f(P3), g(P3), atol=TOL)


def test_k_changes_the_shape_it_is_called_on_as_fogleman_s():
    a = fg.sphere(1)
    assert a.k(0.25) is a and a._k == 0.25
    smooth = fg.box(1) | a
    sharp = fg.box(1) | fg.sphere(1)
    assert smooth.node.op == "smooth_union" and sharp.node.op == "union"


# ------------------------------------------------------------------ sdfc's side

def _sdfc_points(pts: np.ndarray) -> np.ndarray:
    return pts @ TO_SDFC.T


def test_shapes_are_nodes_wherever_sdfc_takes_one(gl_ready):
    f = fg.capsule(-fg.Z, fg.Z, 0.4) | fg.sphere(0.7, center=(0.5, 0, 0))
    scene = sdfc.Scene(f)
    assert scene.root is f.node
    # Z up in fogleman's frame is Y up in sdfc's
    np.testing.assert_allclose(scene.distance(_sdfc_points(P3)), f(P3).ravel(), atol=1e-5)
    np.testing.assert_allclose(scene.distance(np.array([[0, 1.4, 0.0]])), 0, atol=1e-6)
    both = sdfc.union(f, sdfc.sphere(radius=0.3).translate((0, 2, 0)))
    assert both.children[0] is f.node
    assert sdfc.translate((1, 0, 0), f).children[0] is f.node
    assert (sdfc.sphere(radius=0.3) | f).children[1] is f.node  # sdfc's operator, a node
    assert isinstance(f | sdfc.sphere(radius=0.3), fg.SDF3)     # fogleman's, a shape
    image = sdfc.Scene(f, camera=sdfc.Camera(eye=(0, 0.5, 5), target=(0, 0, 0))).render(
        width=40, height=30)
    assert image["hit"].any() and not image["hit"].all()
    assert "mainImage" in scene.compile("shadertoy")
    with pytest.raises(sdfc.SceneError, match="3D shape at the root"):
        sdfc.Scene(fg.circle(1))


def test_generate_returns_fogleman_s_list_of_vertices():
    f = fg.sphere(1) & fg.box(1.5)
    points = f.generate(samples=2 ** 14, verbose=False)
    theirs = sdf.generate(sdf.sphere(1) & sdf.box(1.5), samples=2 ** 14, verbose=False)
    assert isinstance(points, list) and len(points) % 3 == 0
    assert all(isinstance(p, np.ndarray) and p.shape == (3,) for p in points[:10])
    tri = np.array(points).reshape(-1, 3, 3)
    volume = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6
    mesh = trimesh.Trimesh(np.array(theirs), np.arange(len(theirs)).reshape(-1, 3))
    assert volume == pytest.approx(mesh.volume, rel=0.02)  # outward, as fogleman's
    assert np.abs(f(np.array(points))).max() < 0.05


def test_estimated_bounds_are_fogleman_s():
    shapes = (lambda m: (m.sphere(1) & m.box(1.5)) - m.cylinder(0.5),
              lambda m: m.capsule(-m.Z, m.X * 2, 0.3).translate((0.2, -0.7, 0.4)))
    for make in shapes:
        mine = fg.mesh.estimate_bounds(make(fg))
        theirs = sdf.mesh._estimate_bounds(make(sdf))
        np.testing.assert_allclose(np.array(mine), np.array(theirs), atol=1e-6)


def test_slices_and_stl_are_fogleman_s(tmp_path):
    make = lambda m: m.rounded_box((1, 0.6, 0.8), 0.1).rotate(0.3)  # noqa: E731
    bounds = ((-1, -1, -1), (1, 1, 1))
    for axis in "xyz":
        mine = fg.sample_slice(make(fg), 30, 20, bounds=bounds, **{axis: 0.1})
        theirs = sdf.sample_slice(make(sdf), 30, 20, bounds=bounds, **{axis: 0.1})
        np.testing.assert_allclose(mine[0], theirs[0], atol=TOL)
        assert mine[1:] == theirs[1:]
    tri = np.random.default_rng(0).normal(size=(9, 3))
    fg.write_binary_stl(str(tmp_path / "a.stl"), list(tri))
    sdf.write_binary_stl(str(tmp_path / "b.stl"), list(tri))
    assert (tmp_path / "a.stl").read_bytes() == (tmp_path / "b.stl").read_bytes()


def test_save_writes_a_binary_stl_in_fogleman_s_frame(tmp_path):
    f = fg.capped_cylinder((0, 0, 0), (0, 0, 2), 0.5)  # along fogleman's Z
    f.save(str(tmp_path / "c.stl"), samples=2 ** 14, verbose=False)
    data = (tmp_path / "c.stl").read_bytes()
    (count,) = struct.unpack("<I", data[80:84])
    assert len(data) == 84 + 50 * count and count > 100
    mesh = trimesh.load(tmp_path / "c.stl", force="mesh")
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0
    lo, hi = mesh.bounds
    assert hi[2] - lo[2] == pytest.approx(2, abs=0.1)  # its length is along Z
    assert hi[0] - lo[0] == pytest.approx(1, abs=0.1)
    f.save(str(tmp_path / "c.ply"), samples=2 ** 12, verbose=False)
    assert trimesh.load(tmp_path / "c.ply", force="mesh").is_watertight


# ------------------------------------------------------------------ whole scripts

def test_surface_distance_sees_a_shift():
    a = trimesh.creation.icosphere(3)
    b = a.copy()
    assert surface_distance(a, b) < 1e-9
    b.apply_translation((0.05, 0, 0))
    assert 0.04 < surface_distance(a, b) <= 0.05 + 1e-9


FONT = Path("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf")  # fonts-dejavu-core


def _font() -> str:
    if not FONT.is_file():
        pytest.skip(f"no font at {FONT} (Debian's fonts-dejavu-core installs it)")
    return str(FONT)


def _run(source: str, module: str, folder: Path, samples: int, monkeypatch) -> dict:
    """Run a fogleman script with ``module`` (sdf or sdfc.fogleman) in ``folder``,
    every save at ``samples`` samples; returns each file's sampling step."""
    lib = sdf if module == "sdf" else fg
    cls = lib.SDF3
    steps: dict[str, float] = {}
    estimate = sdf.mesh._estimate_bounds if module == "sdf" else fg.mesh.estimate_bounds
    original = cls.save

    def save(self, path, *args, **kwargs):
        bounds = kwargs.get("bounds") or estimate(self)
        (x0, y0, z0), (x1, y1, z1) = bounds
        steps[path] = ((x1 - x0) * (y1 - y0) * (z1 - z0) / samples) ** (1 / 3)
        original(self, path, bounds=bounds, samples=samples, verbose=False)

    monkeypatch.setattr(cls, "save", save)
    monkeypatch.chdir(folder)
    code = source.replace("from sdf import *", f"from {module} import *")
    assert code.count(f"from {module} import *") == 1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # fogleman's own divisions
        exec(compile(code, "script.py", "exec"), {"__name__": "__main__"})
    monkeypatch.undo()
    return steps


def _compare_scripts(source: str, tmp_path: Path, monkeypatch, samples: int = SAMPLES):
    ours, theirs = tmp_path / "sdfc", tmp_path / "sdf"
    for folder in (ours, theirs):
        folder.mkdir()
        if EXAMPLES.is_dir():
            (folder / "examples").mkdir()
            for picture in EXAMPLES.glob("*.png"):
                shutil.copy(picture, folder / "examples")
    steps = _run(source, "sdf", theirs, samples, monkeypatch)
    _run(source, "sdfc.fogleman", ours, samples, monkeypatch)
    assert steps
    for name, step in steps.items():
        mine = trimesh.load(ours / name, force="mesh")
        assert mine.is_watertight and mine.is_winding_consistent and mine.volume > 0, name
        fog = trimesh.load(theirs / name, force="mesh")
        gap = surface_distance(mine, fog)
        assert gap <= 2 * step, (name, gap, step)


SCRIPTS = ["example.py", "blobby.py", "customizable_box.py", "gearlike.py", "knurling.py",
           "pawn.py", "weave.py", "text.py", "image.py"]


@pytest.mark.parametrize("script", SCRIPTS)
def test_fogleman_s_example_scripts(script, tmp_path, monkeypatch):
    if not (EXAMPLES / script).is_file():
        pytest.skip(f"fogleman/sdf's examples are not in {EXAMPLES} (a fresh clone): "
                    "the scripts of our own below cover the same names")
    source = (EXAMPLES / script).read_text()
    if script == "text.py":  # it names Arial, which these machines lack (its README)
        source = source.replace("'Arial'", repr(_font()))
    _compare_scripts(source, tmp_path, monkeypatch)


# Small scripts of our own, written as fogleman/sdf scripts, over the names the
# example scripts use (and a few more).
OWN = {
    "drilled_cube": """
from sdf import *
f = sphere(0.9) & box((1.4, 1.3, 1.2))
hole = cylinder(0.35)
f -= hole.orient(X) | hole.orient(Y) | hole
f.save('drilled.stl', samples=2**15)
""",
    "blobs": """
from sdf import *
arm = capsule(-Z * 2, Z * 2, 0.4) | sphere(0.6).translate(Z * 2)
f = sphere(1.2).union(arm.orient(X), arm.orient(Y), k=0.5)
f = f.union(arm, k=0.3)
f.save('blobs.stl', samples=2**15)
""",
    "tray": """
from sdf import *
wall = rounded_box((0.15, 1e9, 1.0), 0.05).translate(Z * 0.5).repeat((1.5, 0, 0))
f = rounded_box((6, 3, 1e9), 0.4) & slab(z0=0.1).k(0.2)
inner = wall & f
f = f.shell(0.2) & slab(z1=1.2).k(0.1)
(f | inner).save('tray.stl', samples=2**15)
""",
    "gear": """
from sdf import *
f = sphere(1.6) & slab(z0=-0.4, z1=0.4).k(0.1)
f -= cylinder(0.6).k(0.1)
f -= cylinder(0.2).circular_array(12, 1.5).k(0.05)
f.save('gear.stl', samples=2**15)
""",
    "grip": """
from sdf import *
f = rounded_cylinder(0.8, 0.1, 3)
ridge = box((0.5, 0.5, 3)).rotate(pi / 4).circular_array(16, 1.0)
f -= (ridge.twist(0.5) | ridge.twist(-0.5)).k(0.05)
f -= cylinder(0.3).k(0.05)
f -= cylinder(0.15).orient(Y).translate(Z * 1.0).k(0.05)
f.save('grip.stl', samples=2**15)
""",
    "vase": """
from sdf import *
def ring(z0, z1, r0, r1, e=ease.linear):
    return cylinder(r0).transition_linear(cylinder(r1), Z * z0, Z * z1, e) & \\
        slab(z0=z0, z1=z1)
f = ring(0, 0.5, 0.6, 0.9, ease.out_quad)
f |= ring(0.5, 1.5, 0.9, 0.4, ease.in_out_sine).k(0.05)
f |= rounded_cylinder(0.5, 0.05, 0.2).translate(Z * 1.6).k(0.05)
f |= sphere(0.25).translate(Z * 1.9).k(0.05)
f.save('vase.stl', samples=2**15)
""",
    "lattice": """
from sdf import *
strip = rounded_box([2.4, 0.6, 0.2], 0.05).translate((1.1, 0, 0.05))
strip = strip.bend_linear(X * 0.5, X * 1.8, Z * -0.35, ease.in_out_quad)
cell = strip.circular_array(3, 0)
f = cell.repeat((2.0, 4.0, 0), padding=1)
f |= f.translate((1.0, 2.0, 0))
f &= cylinder(5)
f |= (cylinder(6) - cylinder(5)) & slab(z0=-0.6, z1=0.4).k(0.2)
f.save('lattice.stl', samples=2**16)
""",
    "profiles": """
from sdf import *
gear = circle(1).difference(rectangle((0.3, 0.6)).translate((1, 0)).circular_array(8), k=0.05)
f = gear.extrude(0.4) | hexagon(0.4).extrude_to(circle(0.2), 1.2).translate(Z * 0.6)
f |= rounded_rectangle(np.array((0.4, 0.6)), 0.1).translate((1.6, 0)).revolve(0).k(0.05)
f -= polygon([(-0.2, -0.2), (0.3, -0.1), (0.0, 0.3)]).elongate((0.1, 0)).extrude(2)
f.save('profiles.stl', samples=2**15)
""",
}


@pytest.mark.parametrize("name", sorted(OWN))
def test_scripts_of_our_own(name, tmp_path, monkeypatch):
    _compare_scripts(OWN[name], tmp_path, monkeypatch, samples=2 ** 15)


def test_text_and_pictures_of_our_own(tmp_path, monkeypatch):
    """A plate with a word cut in, and a picture drawn here (a ring with a bar, as
    an array and as a PNG file) standing on it."""
    y, x = np.mgrid[0:300, 0:400]
    r = np.hypot(x - 200, y - 150)
    picture = (((r > 80) & (r < 120)) | ((abs(x - 200) < 15) & (y > 150) & (y < 260))) * 255
    from PIL import Image
    Image.fromarray(picture.astype(np.uint8)).save(tmp_path / "ring.png")
    source = f"""
from sdf import *
import numpy as np
w, h = measure_text({_font()!r}, 'Go 42', height=0.8)
f = rounded_box((w + 0.6, h + 0.6, 0.3), 0.1)
f -= text({_font()!r}, 'Go 42', height=0.8).extrude(1).translate(Z * 0.15)
pw, ph = measure_image({str(tmp_path / "ring.png")!r}, width=1.5)
f |= image({str(tmp_path / "ring.png")!r}, width=1.5).extrude(0.4).translate((0, 0, 0.3))
f |= image(np.load({str(tmp_path / "ring.npy")!r}), height=0.5).extrude(0.2).translate(
    (1.2, 0, 0.3))
f.save('signs.stl', samples=2**15)
"""
    np.save(tmp_path / "ring.npy", picture.astype(np.uint8))
    (tmp_path / "work").mkdir()
    _compare_scripts(source, tmp_path / "work", monkeypatch, samples=2 ** 15)


def test_text_and_picture_fields():
    """The outlines' exact distance has fogleman's sign away from its pixels, and the
    same sizes."""
    font = _font()
    for string, kw in (("Hello, world!", {}), ("jq", {"width": 2.0}), ("AV", {"height": 1.5}),
                       ("Hi", {"width": 2.0, "height": 0.4})):
        assert fg.measure_text(font, string, **kw) == pytest.approx(
            sdf.measure_text(font, string, **kw), rel=0.01)
        mine, theirs = fg.text(font, string, **kw), sdf.text(font, string, **kw)
        assert "text" in {n.op for n in mine.__sdfc_node__().unique()}  # sdfc's own row
        w, h = fg.measure_text(font, string, **kw)
        pts = np.random.default_rng(3).uniform((-w / 2, -h / 2), (w / 2, h / 2), (4000, 2))
        a, b = mine(pts).ravel(), theirs(pts).ravel()
        clear = np.abs(a) > 0.01 * h  # beyond a few of fogleman's pixels
        assert clear.mean() > 0.5 and np.all(np.sign(a[clear]) == np.sign(b[clear]))
    y, x = np.mgrid[0:120, 0:200]
    blob = (np.hypot(x - 70, y - 60) < 40) | ((x > 120) & (x < 180) & (y > 20) & (y < 50))
    picture = (blob * 255).astype(np.uint8)
    assert fg.measure_image(picture) == pytest.approx(sdf.measure_image(picture))
    mine, theirs = fg.image(picture, width=2), sdf.image(picture, width=2)
    assert "image" in {n.op for n in mine.__sdfc_node__().unique()}  # sdfc's own row
    pts = np.random.default_rng(4).uniform((-1, -0.6), (1, 0.6), (4000, 2))
    a, b = mine(pts).ravel(), theirs(pts).ravel()
    clear = np.abs(a) > 2 * 2 / 200  # two pixels
    assert np.all(np.sign(a[clear]) == np.sign(b[clear]))
    # the disc's centre lies 40 pixels inside: the exact distance there
    assert mine(np.array([[-2 / 200 * 30, 0.0]]))[0, 0] == pytest.approx(-40 * 2 / 200, abs=0.01)


def test_unreadable_fonts_and_pictures_are_named(tmp_path):
    with pytest.raises(sdfc.UsageError, match="no such file"):
        fg.text("No Such Font Anywhere", "x")
    (tmp_path / "bad.ttf").write_bytes(b"not a font")
    with pytest.raises(sdfc.UsageError, match="bad.ttf: not a font"):
        fg.text(str(tmp_path / "bad.ttf"), "x")
    (tmp_path / "bad.png").write_bytes(b"not a picture")
    with pytest.raises(sdfc.UsageError, match="bad.png: not a picture"):
        fg.image(str(tmp_path / "bad.png"))
