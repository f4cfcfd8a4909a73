"""Pictures as 2D shapes (the ``image`` row, sdfc/core/pictures.py): the field
against independent distances (a disc's and a ring's closed forms; on a small
bitmap, each texel's nearest texel of the other side found by brute force and
interpolated here), the sign in a hole, the measured slopes against the declared
bound (and the bound reached), inside light, alpha, the resolution cap, the
cache, measure_image, an extruded ring meshed closed with its hole, a Shadertoy
export of a large grid through glslang, and hostile files as located errors."""

from __future__ import annotations

import io
import json
import math
import os
import re
import struct
import zlib

import numpy as np
import pytest
from conftest import ROOT, run_cli
from PIL import Image

import sdfc
from sdfc.core import assets, pictures
from sdfc.core.errors import SceneError
from sdfc.cpu import reference
from sdfc.glsl import export, validate

LOGO = ROOT / "scenes" / "assets" / "logo.png"
SQRT2 = math.sqrt(2.0)


def save(folder, name: str, grey: np.ndarray | Image.Image) -> str:
    """``grey`` (rows from the top, 0 dark to 255 light; or a picture) as a PNG."""
    im = grey if isinstance(grey, Image.Image) else Image.fromarray(grey.astype(np.uint8))
    path = os.path.join(folder, name)
    im.save(path)
    return path


def ink(mask: np.ndarray) -> np.ndarray:
    """Dark ink where ``mask`` holds, on white."""
    return np.where(mask, 0, 255)


def scene_of(node: sdfc.Node) -> sdfc.Scene:
    """A 2D shape's field in the plane: its extrusion far taller than its values."""
    return sdfc.Scene(node.extrude(height=100.0))


def plane(scene: sdfc.Scene, p: np.ndarray, backend: str = "numpy") -> np.ndarray:
    pts = np.concatenate([p, np.zeros((len(p), 1))], 1)
    if backend == "float64":  # the program's lines in float64
        return reference.evaluate(scene.program, pts)[:, 0]
    return scene.distance(pts.astype(np.float32), backend=backend).astype(np.float64)


def pixel_centres(cols: int, rows: int) -> tuple[np.ndarray, np.ndarray]:
    """Pixel centres (i + 1/2, j + 1/2), j counted from the top."""
    j, i = np.mgrid[0:rows, 0:cols]
    return i + 0.5, j + 0.5


def to_scene(px, py, cols: int, rows: int, width: float) -> np.ndarray:
    """Pixel coordinates (y down) to scene coordinates (y up, centred, ``width`` wide)."""
    t = width / cols
    return np.stack([-width / 2 + np.asarray(px) * t, rows * t / 2 - np.asarray(py) * t], -1)


# ------------------------------------------------------------------ closed forms

DISC = dict(cols=120, rows=90, cx=50.3, cy=41.7, r=28.4)


@pytest.fixture(scope="module")
def disc(tmp_path_factory):
    """A disc drawn pixel by pixel (inside where the pixel's centre is), its
    centre and radius in scene units, and the texel's size; 3 wide."""
    d = DISC
    px, py = pixel_centres(d["cols"], d["rows"])
    mask = np.hypot(px - d["cx"], py - d["cy"]) < d["r"]
    path = save(tmp_path_factory.mktemp("disc"), "disc.png", ink(mask))
    t = 3.0 / d["cols"]
    return path, to_scene(d["cx"], d["cy"], d["cols"], d["rows"], 3.0), d["r"] * t, t


def test_a_disc_is_within_a_texel_of_the_circle(gl_ready, disc):
    path, c, r, t = disc
    node = sdfc.image(path, width=3.0)
    scene = scene_of(node)
    rng = np.random.default_rng(0)
    p = rng.uniform([-1.6, -1.2], [1.6, 1.2], (20000, 2))
    exact = np.linalg.norm(p - c, axis=1) - r
    g = pictures.grid(path, width=3.0)
    in_box = np.all((p >= g.lo) & (p <= g.hi), axis=1)
    assert in_box.sum() > 5000 and (~in_box).sum() > 5000 and (exact < 0).sum() > 3000
    for backend in ("numpy", "gl"):
        f = plane(scene, p, backend)
        # Within the grid: the thresholded pixels' outline is within a texel of
        # the circle, and the field within a texel of its distance.
        err = np.abs(f - exact)[in_box]
        assert err.max() < t, (backend, err.max() / t)
        # Outside: a lower bound, positive.
        out = f[~in_box]
        assert np.all(out > 0) and np.all(out <= exact[~in_box] + 0.5 * t), backend
        assert np.all(np.sign(f[np.abs(exact) > t]) == np.sign(exact[np.abs(exact) > t]))


def test_a_ring_s_hole_is_outside(gl_ready, tmp_path):
    """A ring: its hole is outside, its band inside, and the field within a texel
    of the annulus's distance."""
    cols = rows = 80
    px, py = pixel_centres(cols, rows)
    rho = np.hypot(px - 40.0, py - 40.0)
    path = save(tmp_path, "ring.png", ink((rho > 18.0) & (rho < 30.0)))
    t = 2.0 / cols
    scene = scene_of(sdfc.image(path, width=2.0))
    rng = np.random.default_rng(1)
    p = rng.uniform(-0.76, 0.76, (12000, 2))  # within the grid's box
    exact = np.abs(np.linalg.norm(p, axis=1) - 24.0 * t) - 6.0 * t
    for backend in ("numpy", "gl"):
        f = plane(scene, p, backend)
        assert np.abs(f - exact).max() < t, (backend, np.abs(f - exact).max() / t)
        centre = plane(scene, np.array([[0.0, 0.0], [0.1, -0.1]]), backend)
        assert np.all(centre > 0.25), centre  # the hole: about 18 texels from the band
        band = plane(scene, np.array([[24.0 * t, 0.0], [0.0, -24.0 * t]]), backend)
        assert np.all(band < -5 * t), band


# ------------------------------------------------------------------ brute force

def brute_texels(mask: np.ndarray, t: float) -> np.ndarray:
    """Each texel's value, by brute force over every pair of texel centres: its
    distance to the nearest texel of the other side less half a texel, negative
    inside; ``mask`` (rows from the bottom) bordered by one ring of outside."""
    m = np.pad(mask, 1, constant_values=False)
    jj, ii = np.nonzero(np.ones_like(m))
    centres = np.stack([ii, jj], 1) * t
    inside = m.ravel()
    out = np.empty(len(centres))
    for k, c in enumerate(centres):
        other = centres[inside != inside[k]]
        d = np.sqrt(np.min(np.sum((other - c) ** 2, axis=1)))
        out[k] = -(d - t / 2) if inside[k] else d - t / 2
    return out.reshape(m.shape)


def bilinear(values: np.ndarray, lo: np.ndarray, t: float, p: np.ndarray) -> np.ndarray:
    """The bilinear interpolation of ``values`` (rows from the bottom, texel (0, 0)
    centred at ``lo``) at points within the centres' box; beyond it the distance
    to the box combined with the value at the nearest point of the box."""
    rows, cols = values.shape
    hi = lo + (np.array([cols, rows]) - 1) * t
    q = np.clip(p, lo, hi)
    u = (q - lo) / t
    i = np.minimum(np.floor(u[:, 0]).astype(int), cols - 2)
    j = np.minimum(np.floor(u[:, 1]).astype(int), rows - 2)
    fx, fy = u[:, 0] - i, u[:, 1] - j
    v = ((1 - fx) * (1 - fy) * values[j, i] + fx * (1 - fy) * values[j, i + 1]
         + (1 - fx) * fy * values[j + 1, i] + fx * fy * values[j + 1, i + 1])
    h2 = np.sum((p - q) ** 2, axis=1)
    return np.where(h2 > 0, np.sqrt(h2 + v * v), v)


@pytest.fixture(scope="module")
def speckle(tmp_path_factory):
    """A small random bitmap with inside pixels on each of its edges (so the grid
    is the whole picture and its border), lone pixels among them; 1.3 wide."""
    rng = np.random.default_rng(7)
    cols, rows = 13, 9
    mask = rng.uniform(size=(rows, cols)) < 0.35  # rows from the top
    mask[0, 3] = mask[-1, 5] = mask[4, 0] = mask[2, -1] = True
    mask[5:8, 8:11] = False
    mask[6, 9] = True  # a lone pixel: the bound is reached beside it
    path = save(tmp_path_factory.mktemp("speckle"), "speckle.png", ink(mask))
    return path, mask, 1.3 / cols


def test_field_is_the_brute_force_nearest_texel_interpolated(gl_ready, speckle):
    path, mask, t = speckle
    rows, cols = mask.shape
    values = brute_texels(mask[::-1], t)
    lo = np.array([-cols * t / 2 - t / 2, -rows * t / 2 - t / 2])  # the border's first centre
    scene = scene_of(sdfc.image(path, width=cols * t))
    g = pictures.grid(path, width=cols * t)
    np.testing.assert_allclose(g.lo, lo, atol=1e-12)
    np.testing.assert_allclose(g.values, values, atol=1e-12)
    rng = np.random.default_rng(3)
    jj, ii = np.mgrid[0:rows + 2, 0:cols + 2]
    centres = lo + np.stack([ii.ravel(), jj.ravel()], 1) * t
    p = np.concatenate([centres, rng.uniform(lo - 3 * t, lo + (np.array([cols, rows]) + 4) * t,
                                              (8000, 2))])
    want = bilinear(values, lo, t, p)
    for backend in ("float64", "numpy", "gl"):
        got = plane(scene, p, backend)
        tol = 1e-9 if backend == "float64" else 2e-6
        assert np.abs(got - want).max() < tol, (backend, np.abs(got - want).max())
    # The sign at each pixel's centre is the pixel's side.
    at = plane(scene, centres, "float64").reshape(rows + 2, cols + 2)[1:-1, 1:-1]
    np.testing.assert_array_equal(at < 0, mask[::-1])


def slopes(scene: sdfc.Scene, p: np.ndarray, d: np.ndarray, step: float) -> np.ndarray:
    a = plane(scene, p, "float64")
    b = plane(scene, p + d * step, "float64")
    return np.abs(b - a) / step


def test_measured_slopes_stay_under_the_declared_bound(speckle):
    """Random short steps across texels, inside and outside, never slope more than
    sqrt(2), the declared bound; beside the lone pixel, along the diagonal, the
    slope is sqrt(2): the bound cannot be lowered."""
    path, mask, t = speckle
    rows, cols = mask.shape
    scene = scene_of(sdfc.image(path, width=cols * t))
    assert math.isclose(scene.lipschitz, SQRT2) and not scene.exact
    rng = np.random.default_rng(4)
    p = rng.uniform([-cols * t, -rows * t], [cols * t, rows * t], (200_000, 2))
    ang = rng.uniform(0, 2 * np.pi, len(p))
    d = np.stack([np.cos(ang), np.sin(ang)], 1)
    s = slopes(scene, p, d, 1e-3 * t)
    f = plane(scene, p, "float64")
    for side in (f < 0, f > 0):
        assert side.sum() > 10000
        assert s[side].max() <= SQRT2 * (1 + 1e-9), s[side].max()
    assert s.max() > 1.3  # steep cells are among the samples
    lone = to_scene(9.5, 6.5, cols, rows, cols * t)  # the lone pixel's centre
    # Its cell towards +x, -y: f = t (-1/2 + u + v - u v) in the cell's units.
    q = lone + rng.uniform(1e-4, 1e-3, (200, 2)) * t * np.array([1.0, -1.0])
    diagonal = np.array([1.0, -1.0]) / SQRT2
    near = slopes(scene, q, np.broadcast_to(diagonal, q.shape), 1e-4 * t)
    assert near.min() > SQRT2 * 0.998, near.min()
    assert near.max() <= SQRT2 * (1 + 1e-9)


def test_a_broken_grid_exceeds_the_bound(speckle, monkeypatch):
    """The slope test has teeth: one texel raised by a texel's length (a distance
    transform off by one) slopes over sqrt(2)."""
    path, mask, t = speckle
    rows, cols = mask.shape
    signed = pictures._signed

    def bumped(inside, tx, ty):
        values = signed(inside, tx, ty)
        values[4, 6] += tx
        return values

    monkeypatch.setattr(pictures, "_signed", bumped)
    scene = scene_of(sdfc.image(path, width=cols * t, threshold=0.51))  # not the cached grid
    rng = np.random.default_rng(5)
    p = rng.uniform([-cols * t / 2, -rows * t / 2], [cols * t / 2, rows * t / 2], (50000, 2))
    ang = rng.uniform(0, 2 * np.pi, len(p))
    d = np.stack([np.cos(ang), np.sin(ang)], 1)
    assert slopes(scene, p, d, 1e-3 * t).max() > SQRT2 * 1.05


# ------------------------------------------------------------------ options

def test_inside_light_is_the_negative_picture(disc, tmp_path):
    path, c, r, t = disc
    grey = np.asarray(Image.open(path))
    negative = save(tmp_path, "negative.png", 255 - grey)
    rng = np.random.default_rng(6)
    p = rng.uniform([-2, -1.5], [2, 1.5], (5000, 2))
    dark = plane(scene_of(sdfc.image(path, width=3.0)), p, "float64")
    light = plane(scene_of(sdfc.image(negative, width=3.0, inside="light")), p, "float64")
    np.testing.assert_array_equal(dark, light)
    # The same picture with its light part inside: the disc is a hole.
    flipped = plane(scene_of(sdfc.image(path, width=3.0, inside="light")), p, "float64")
    exact = np.linalg.norm(p - c, axis=1) - r
    deep = np.abs(exact) > t
    within = deep & np.all(np.abs(p) < [1.4, 1.0], axis=1)  # off the picture's edge
    assert np.all(np.sign(flipped[within]) == -np.sign(exact[within]))


def test_alpha_is_laid_over_the_background(tmp_path):
    """Transparent pixels are background whatever colour they hold: dark ink
    over white for inside dark, light over black for inside light."""
    rng = np.random.default_rng(8)
    mask = np.zeros((20, 24), bool)
    mask[4:15, 5:18] = True
    rgba = np.zeros((20, 24, 4), np.uint8)  # transparent black everywhere
    rgba[mask] = (20, 20, 20, 255)
    rgba[~mask, :3] = rng.integers(0, 256, ((~mask).sum(), 3))  # any colour, alpha 0
    clear = save(tmp_path, "clear.png", Image.fromarray(rgba, "RGBA"))
    flat = save(tmp_path, "flat.png", ink(mask))
    p = rng.uniform(-1, 1, (3000, 2))
    want = plane(scene_of(sdfc.image(flat, width=1.2)), p, "float64")
    np.testing.assert_array_equal(plane(scene_of(sdfc.image(clear, width=1.2)), p, "float64"),
                                  want)
    rgba[mask, :3] = 235
    rgba[~mask, :3] = 255 - rgba[~mask, :3] // 8  # light, but transparent
    light = save(tmp_path, "light.png", Image.fromarray(rgba, "RGBA"))
    np.testing.assert_array_equal(
        plane(scene_of(sdfc.image(light, width=1.2, inside="light")), p, "float64"), want)


def test_sixteen_bit_grey_reads_as_eight_bit(disc, tmp_path):
    path, *_ = disc
    grey = np.asarray(Image.open(path)).astype(np.uint16) * 257
    deep = save(tmp_path, "deep.png", Image.fromarray(grey))
    assert Image.open(deep).mode.startswith("I")
    a, b = (pictures.grid(x, width=3.0).values for x in (path, deep))
    np.testing.assert_array_equal(a, b)


def test_threshold_moves_the_outline(tmp_path):
    """A left-to-right ramp: the outline is where the grey crosses the threshold."""
    cols, rows = 64, 8
    ramp = np.tile(np.round((np.arange(cols) + 0.5) / cols * 255), (rows, 1))
    path = save(tmp_path, "ramp.png", ramp)
    y0 = np.array([[0.0, 0.0]])
    for threshold in (0.25, 0.5, 0.75):
        node = sdfc.image(path, width=2.0, threshold=threshold)
        first_light = int(np.argmax(ramp[0] / 255 >= threshold))  # dark texels before it
        edge = -1 + first_light * 2 / cols
        scene = scene_of(node)
        assert abs(plane(scene, y0 + [edge, 0.0], "float64")[0]) < 1e-12
        assert plane(scene, y0 + [edge - 0.1, 0.0], "float64")[0] < 0


def test_resolution_caps_the_texels(tmp_path):
    """A picture larger than the resolution is resampled to it along its longer
    side; the field stays within a (larger) texel of the circle."""
    cols, rows = 600, 300
    px, py = pixel_centres(cols, rows)
    path = save(tmp_path, "big.png", ink(np.hypot(px - 300, py - 150) < 100))
    for resolution, want in ((64, (64, 32)), (256, (256, 128)), (1024, (600, 300))):
        g = pictures.grid(path, width=2.0, resolution=resolution)
        assert g.texels == want and g.size == (2.0, 1.0)
        assert max(g.values.shape) <= min(resolution, 600) + 2
    node = sdfc.image(path, width=2.0, resolution=64)
    t = 2.0 / 64
    rng = np.random.default_rng(9)
    p = rng.uniform(-0.36, 0.36, (4000, 2))  # within the grid's box
    exact = np.linalg.norm(p, axis=1) - 100 * 2 / cols
    assert np.abs(plane(scene_of(node), p, "float64") - exact).max() < t
    with pytest.raises(SceneError, match="resolution.*<= 1024"):
        sdfc.image(path, resolution=1025)
    assert sdfc.measure_image(path, width=2.0) == (2.0, 1.0)


def test_width_height_and_stretch(disc):
    path, *_ = disc
    assert sdfc.measure_image(path) == (4 / 3, 1.0)  # 1 high by default, as fogleman's
    assert sdfc.measure_image(path, width=3.0) == (3.0, 2.25)
    assert sdfc.measure_image(path, height=3.0) == (4.0, 3.0)
    assert sdfc.measure_image(path, width=2.0, height=2.0) == (2.0, 2.0)
    for kw, size in ((dict(width=3.0), (3.0, 2.25)), (dict(height=3.0), (4.0, 3.0)),
                     (dict(width=2.0, height=2.0), (2.0, 2.0))):
        g = pictures.grid(path, **kw)
        assert g.size == size
        tx, ty = g.step
        assert np.isclose(tx * g.texels[0], size[0]) and np.isclose(ty * g.texels[1], size[1])
        assert max(tx, ty) / min(tx, ty) < 1.02  # stretched by resampling: about square
        lo, hi = sdfc.Scene(sdfc.image(path, **kw).extrude(height=1.0)).bounds
        assert np.all(lo[:2] >= -np.array(size) / 2 - tx) and np.all(hi[:2] <= np.array(size)
                                                                       / 2 + tx)


def test_the_grid_is_made_once_per_content(tmp_path):
    a = save(tmp_path, "a.png", ink(np.eye(12, dtype=bool)))
    b = save(tmp_path, "b.png", ink(np.eye(12, dtype=bool)))
    assert pictures.grid(a, width=1.0) is pictures.grid(b, width=1.0)  # the same content
    assert pictures.grid(a, width=1.0) is not pictures.grid(a, width=2.0)
    save(tmp_path, "a.png", ink(np.eye(12, dtype=bool)[::-1]))  # new content, same size
    assert not np.array_equal(pictures.grid(a, width=1.0).values,
                              pictures.grid(b, width=1.0).values)


def test_a_picture_in_memory_becomes_one_cached_file(tmp_path, monkeypatch, disc):
    """What fogleman's image() of an array or a Pillow picture names: a PNG in
    the cache folder, one per content."""
    monkeypatch.setenv("SDFC_CACHE_DIR", str(tmp_path / "cache"))
    path, *_ = disc
    grey = np.asarray(Image.open(path))
    light = grey < 128  # the disc, light on dark
    paths = {pictures.picture_file(light), pictures.picture_file(light.astype(float)),
             pictures.picture_file(Image.fromarray(np.where(light, 255, 0).astype(np.uint8)))}
    assert len(paths) == 1
    made = paths.pop()
    assert made.startswith(str(tmp_path / "cache" / "pictures")) and os.path.isfile(made)
    p = np.random.default_rng(10).uniform(-2, 2, (3000, 2))
    np.testing.assert_array_equal(
        plane(scene_of(sdfc.image(made, width=3.0, inside="light")), p, "float64"),
        plane(scene_of(sdfc.image(path, width=3.0)), p, "float64"))
    with pytest.raises(SceneError, match="an array of rows x columns"):
        pictures.picture_file(np.zeros((4, 4, 2)))
    assert pictures.resolution_for_pixels(600, 300, 2 ** 16) == 362
    assert pictures.resolution_for_pixels(600, 300, 2 ** 22) == 600
    assert pictures.resolution_for_pixels(8000, 4000, 2 ** 22) == pictures.MAX_RESOLUTION


@pytest.mark.parametrize("tx, ty", [(0.1, 0.1), (0.1, 0.13)], ids=["square", "stretched"])
def test_distances_are_the_brute_force_nearest_texels(tx, ty):
    """Each texel's distance to the nearest texel of the other kind, against every
    pair of centres: square texels by edt's whole squared texels, stretched ones
    by scipy's weighted transform."""
    rng = np.random.default_rng(11)
    far = rng.uniform(size=(23, 31)) > 0.08
    far[0, 0] = False
    got = pictures._distance(far, tx, ty)
    jj, ii = np.nonzero(np.ones_like(far))
    centres = np.stack([jj * ty, ii * tx], 1)
    near = centres[~far.ravel()]
    want = np.sqrt(((centres[:, None] - near[None]) ** 2).sum(-1).min(1)).reshape(far.shape)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=0)


def test_a_picture_of_square_texels_needs_no_scipy():
    from test_startup import modules_after, under

    found = modules_after(f"from sdfc.core import pictures\npictures.grid({str(LOGO)!r})")
    assert "edt" in found and under(found, ("scipy",)) == []


def test_import_sdfc_leaves_pillow_and_scipy_alone():
    from test_startup import modules_after, under

    found = modules_after("import sdfc\nsdfc.measure_image")
    assert under(found, ("PIL", "scipy")) == []
    found = modules_after(f"import sdfc\nprint(sdfc.measure_image({str(LOGO)!r}))")
    assert under(found, ("scipy",)) == []


# ------------------------------------------------------------------ meshes and exports

def test_an_extruded_ring_meshes_closed_with_its_hole(gl_ready, tmp_path):
    cols = rows = 64
    px, py = pixel_centres(cols, rows)
    rho = np.hypot(px - 32.0, py - 32.0)
    path = save(tmp_path, "ring.png", ink((rho > 14.0) & (rho < 26.0)))
    m = sdfc.Scene(sdfc.image(path, width=2.0).extrude(height=0.4)).mesh(cells=48)
    check = m.check()
    assert check["closed"] and check["oriented"] and check["manifold"] and check["outward"]
    assert check["components"] == 1
    # A closed surface of genus 1: V - E + F = 0.
    edges = {tuple(sorted(e)) for f in m.faces.tolist() for e in zip(f, f[1:] + f[:1],
                                                                     strict=True)}
    assert len(m.vertices) - len(edges) + len(m.faces) == 0
    # Its volume: the ring's area (the pixels' count) times the height, within a few %.
    area = ((rho > 14.0) & (rho < 26.0)).sum() * (2.0 / cols) ** 2
    assert abs(m.volume - area * 0.4) < 0.05 * area * 0.4, (m.volume, area * 0.4)


def test_a_shadertoy_export_of_a_large_grid_passes_glslang(tmp_path):
    """A picture at the default resolution, its grid (about 7k vec4s) inlined
    as constants."""
    big = Image.open(LOGO).resize((256, 160), Image.Resampling.NEAREST)
    path = save(tmp_path, "big.png", big)
    node = sdfc.image(path, width=2.0)
    g = pictures.grid(path, width=2.0)
    assert g.texels == (256, 160) and len(g.rows) > 6000
    scene = sdfc.Scene(node.extrude(height=0.2))
    code = sdfc.compile(scene, target="shadertoy")
    assert "sdc_picture" in code and not re.search(r"\bsdc_p\b", code)
    assert code.count("vec4(") > len(g.rows)
    for stage, source in export.shaders(scene, "shadertoy"):
        validate.validate(source, stage)


# ------------------------------------------------------------------ hostile files

def png_chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(
        ">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def huge_header_png(cols: int, rows: int) -> bytes:
    """A PNG whose header claims cols x rows pixels, with a few bytes of data."""
    head = struct.pack(">IIBBBBB", cols, rows, 8, 0, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", head)
            + png_chunk(b"IDAT", zlib.compress(b"\0" * 64)) + png_chunk(b"IEND", b""))


def scene_file(folder, path: str, **params) -> str:
    doc = {"scene": {"op": "extrude", "height": 0.2, "children": [
        {"op": "image", "path": path, "width": 1.0, **params}]}}
    out = os.path.join(folder, "scene.json")
    with open(out, "w") as fh:
        json.dump(doc, fh)
    return out


HOSTILE = {
    "truncated": (lambda: LOGO.read_bytes()[:200], "truncated|broken|EOF|error"),
    "text": (lambda: b"hello, I am a text file\n" * 10, "not a picture in a format read here"),
    "postscript": (lambda: b"%!PS-Adobe-3.0 EPSF-3.0\n%%BoundingBox: 0 0 10 10\nshowpage\n",
                   "not a picture in a format read here"),
    "empty": (lambda: b"", "not a picture in a format read here"),
    "huge_header": (lambda: huge_header_png(100_000, 100_000),
                    r"at most 64,000,000 pixels \(its header declares more than"),
    "large_header": (lambda: huge_header_png(9_000, 8_000),
                     r"at most 64,000,000 pixels \(its header declares 9,000 x 8,000\)"),
    "blank": (lambda: _png_bytes(np.full((10, 10), 255)), "dark pixels .* has none"),
    "black": (lambda: _png_bytes(np.zeros((10, 10))), "some pixels outside"),
}


def _png_bytes(grey: np.ndarray) -> bytes:
    buf = io.BytesIO()
    Image.fromarray(grey.astype(np.uint8)).save(buf, "PNG")
    return buf.getvalue()


@pytest.mark.parametrize("name", list(HOSTILE))
def test_hostile_pictures_are_located_one_line_errors(tmp_path, name):
    make, pattern = HOSTILE[name]
    (tmp_path / "bad.png").write_bytes(make())
    path = scene_file(tmp_path, "bad.png")
    with pytest.raises(SceneError) as err:
        sdfc.load(path)
    text = str(err.value)
    assert "\n" not in text and "Traceback" not in text
    assert text.startswith(f"{path}: /scene/children/0/path: "), text
    assert text.endswith(", got 'bad.png'"), text
    assert re.search(pattern, text), text


def test_a_file_over_the_byte_cap_is_refused_unread(tmp_path):
    big = tmp_path / "big.png"
    with open(big, "wb") as fh:
        fh.truncate(pictures.MAX_BYTES + 1)  # sparse: nothing written
    with pytest.raises(SceneError, match=r"at most 67,108,864 bytes"):
        sdfc.load(scene_file(tmp_path, "big.png"))


def test_paths_out_of_the_scene_folder_are_refused(tmp_path):
    inside = tmp_path / "scene"
    inside.mkdir()
    outside = tmp_path / "logo.png"
    outside.write_bytes(LOGO.read_bytes())
    with pytest.raises(SceneError, match=r"/scene/children/0/path: .*a path out of it"):
        sdfc.load(scene_file(inside, "../logo.png"))
    os.symlink(outside, inside / "link.png")
    with pytest.raises(SceneError, match=r"a link out of it"):
        sdfc.load(scene_file(inside, "link.png"))
    with pytest.raises(SceneError, match=r"no such file"):
        sdfc.load(scene_file(inside, "missing.png"))
    (inside / "folder.png").mkdir()
    with pytest.raises(SceneError, match=r"regular file"):
        sdfc.load(scene_file(inside, "folder.png"))
    (inside / "logo.png").write_bytes(LOGO.read_bytes())
    assert sdfc.load(scene_file(inside, "logo.png")).program.lipschitz == pytest.approx(SQRT2)


def test_the_cli_reports_a_bad_picture_in_one_line_and_writes_nothing(tmp_path):
    (tmp_path / "bad.png").write_bytes(LOGO.read_bytes()[:300])
    out = tmp_path / "out.png"
    res = run_cli("render", scene_file(tmp_path, "bad.png"), "-o", out, "-q")
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "/scene/children/0/path" in lines[0] and "bad.png" in lines[0]
    assert not out.exists()


def test_measure_image_errors():
    with pytest.raises(SceneError, match="no such file"):
        sdfc.measure_image("no/such/picture.png")
    with pytest.raises(SceneError, match="width"):
        sdfc.measure_image(LOGO, width=-1.0)
    with pytest.raises(SceneError, match="width"):
        sdfc.measure_image(LOGO, width=float("nan"))
    assert assets.digest(LOGO.read_bytes())  # the example is in the repository
