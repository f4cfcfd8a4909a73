"""Primitives: exact distances (or a bound, for the ellipsoid) to shapes at the
origin.  Each numpy function mirrors the GLSL helper of the same name in
shaders/sdf.glsl.  The twins of the kinds an acceleration group packs
(sdfc/compiler/accel/build.py ``KINDS``) also take one set of numbers per point: floats as
(N,) arrays, vectors as (N, w), against points (N, 3)."""

from __future__ import annotations

import numpy as np

from ..params import Param
from .core import Local, Op, arr, centred_box, clamp, dot, length, max_last, minus_row, unit

# ---------------------------------------------------------------- numpy twins


def np_sphere(p, radius):
    return length(p) - radius


def np_box(p, half):
    q = minus_row(np.abs(p), arr(half))
    return np.minimum(max_last(q), 0) + length(np.maximum(q, 0))


def per_point(x):
    """A float argument against 3-vectors: a per-point array (an acceleration
    group's children, one number each) gets a trailing axis, a scalar stays."""
    return x[..., None] if isinstance(x, np.ndarray) and x.ndim else x


def np_rounded_box(p, half, radius):
    q = np.abs(p) - arr(half) + per_point(radius)
    return np.minimum(max_last(q), 0) + length(np.maximum(q, 0)) - radius


def np_torus(p, major, minor):
    q = np.stack([length(p[..., [0, 2]]) - major, p[..., 1]], axis=-1)
    return length(q) - minor


def np_capsule(p, a, b, radius):
    pa = p - arr(a)
    ba = arr(b) - arr(a)
    h = clamp(dot(pa, ba) / np.maximum(dot(ba, ba), arr(1e-20)), 0, 1)
    return length(pa - ba * h[..., None]) - radius


def np_cylinder(p, radius, half_height):
    d = np.stack([length(p[..., [0, 2]]) - radius, np.abs(p[..., 1]) - half_height], axis=-1)
    return np.minimum(np.maximum(d[..., 0], d[..., 1]), 0) + length(np.maximum(d, 0))


def np_plane(p, normal, offset):
    return dot(p, arr(normal)) - offset


def np_seg_plane(a, d, length_, normal, offset):
    return np.abs(dot(d, arr(normal)))


def np_seg_sphere(a, d, length_, radius):
    b = a + d * np.asarray(length_)[..., None]
    dl = length(d)

    def slope(x):
        n = length(x)
        return np.where(n > 0, np.abs(dot(x, d)) / np.where(n > 0, n, 1), dl)

    return np.maximum(slope(a), slope(b))


def np_disc(p, radius, half_thickness):
    q = np.stack([np.maximum(length(p[..., [0, 2]]) - radius, 0), p[..., 1]], axis=-1)
    return length(q) - half_thickness


def np_ellipsoid(p, radii, min_radius):
    return (length(p / arr(radii)) - 1) * min_radius


def _pair(a, b, dtype):
    """The 2-vectors (a, b), of numbers or of per-point arrays (n, 2)."""
    return np.stack(np.broadcast_arrays(np.asarray(a, dtype), np.asarray(b, dtype)), -1)


def np_capped_cone(p, half_height, r1, r2):
    q = np.stack([length(p[..., [0, 2]]), p[..., 1]], axis=-1)
    k1 = _pair(r2, half_height, p.dtype)
    k2 = _pair(r2 - r1, 2 * half_height, p.dtype)
    ca = np.stack([q[..., 0] - np.minimum(q[..., 0], np.where(q[..., 1] < 0, r1, r2)),
                   np.abs(q[..., 1]) - half_height], axis=-1)
    t = clamp(dot(k1 - q, k2) / dot(k2, k2), 0, 1)
    cb = q - k1 + k2 * t[..., None]
    s = np.where((cb[..., 0] < 0) & (ca[..., 1] < 0), -1, 1).astype(p.dtype)
    return s * np.sqrt(np.minimum(dot(ca, ca), dot(cb, cb)))


def np_round_cone(p, a, b, ra, rb):
    ba = arr(b) - arr(a)
    l2 = dot(ba, ba)
    rr = ra - rb
    a2 = l2 - rr * rr
    il2 = 1 / l2
    pa = p - arr(a)
    y = dot(pa, ba)
    z = y - l2
    xv = pa * per_point(l2) - ba * y[..., None]
    x2 = dot(xv, xv)
    y2 = y * y * l2
    z2 = z * z * l2
    k = np.sign(rr) * rr * rr * x2
    far_b = np.sign(z) * a2 * z2 > k
    far_a = np.sign(y) * a2 * y2 < k
    side = (np.sqrt(x2 * a2 * il2) + y * rr) * il2 - ra
    return np.where(far_b, np.sqrt(x2 + z2) * il2 - rb,
                    np.where(far_a, np.sqrt(x2 + y2) * il2 - ra, side))


def np_octahedron(p, s):
    p = np.abs(p)
    m = np.sum(p, axis=-1) - s
    px, py, pz = p[..., 0], p[..., 1], p[..., 2]
    q = np.where((3 * px < m)[..., None], p,
                 np.where((3 * py < m)[..., None], p[..., [1, 2, 0]], p[..., [2, 0, 1]]))
    inside = ~((3 * px < m) | (3 * py < m) | (3 * pz < m))
    k = clamp(0.5 * (q[..., 2] - q[..., 1] + s), 0, s)
    d = length(np.stack([q[..., 0], q[..., 1] - s + k, q[..., 2] - k], axis=-1))
    return np.where(inside, m * p.dtype.type(0.57735027), d)


HEX_K = (-0.8660254, 0.5, 0.57735)


def np_hex_prism(p, apothem, half_height):
    k = np.array(HEX_K, p.dtype)
    q = np.abs(p[..., [0, 2, 1]])  # the hexagon in XZ, the axis along Y
    xy = q[..., :2]
    xy = xy - 2 * np.minimum(dot(k[:2], xy), 0)[..., None] * k[:2]
    dx = length(xy - np.stack([clamp(xy[..., 0], -k[2] * apothem, k[2] * apothem),
                               np.full(xy.shape[:-1], apothem, p.dtype)], -1))
    dx = dx * np.sign(xy[..., 1] - apothem)
    d = np.stack([dx, q[..., 2] - half_height], -1)
    return np.minimum(max_last(d), 0) + length(np.maximum(d, 0))


def _dot2(v):
    return dot(v, v)


def _edge(e, pe):
    h = clamp(dot(e, pe) / dot(e, e), 0, 1)
    return _dot2(e * h[..., None] - pe)


def np_triangle(p, a, b, c, half_thickness):
    a, b, c = arr(a), arr(b), arr(c)
    ba, pa, cb, pb, ac, pc = b - a, p - a, c - b, p - b, a - c, p - c
    nor = np.cross(ba, ac)
    outside = (np.sign(dot(np.cross(ba, nor), pa)) + np.sign(dot(np.cross(cb, nor), pb))
               + np.sign(dot(np.cross(ac, nor), pc))) < 2
    edges = np.minimum(np.minimum(_edge(ba, pa), _edge(cb, pb)), _edge(ac, pc))
    face = dot(nor, pa) ** 2 / _dot2(nor)
    return np.sqrt(np.where(outside, edges, face)) - half_thickness


def np_quad(p, a, b, c, d, half_thickness):
    a, b, c, d = arr(a), arr(b), arr(c), arr(d)
    ba, pa, cb, pb, dc, pc, ad, pd = b - a, p - a, c - b, p - b, d - c, p - c, a - d, p - d
    nor = np.cross(ba, ad)
    outside = (np.sign(dot(np.cross(ba, nor), pa)) + np.sign(dot(np.cross(cb, nor), pb))
               + np.sign(dot(np.cross(dc, nor), pc)) + np.sign(dot(np.cross(ad, nor), pd))) < 3
    edges = np.minimum(np.minimum(_edge(ba, pa), _edge(cb, pb)),
                       np.minimum(_edge(dc, pc), _edge(ad, pd)))
    face = dot(nor, pa) ** 2 / _dot2(nor)
    return np.sqrt(np.where(outside, edges, face)) - half_thickness


# ---------------------------------------------------------------- analytic gradients
# Each takes the arguments of the numpy twin above and returns grad f at p, (N, 3).
# Where f has a crease (a box's medial planes, a sphere's centre) they return one
# side's gradient (0 at a point where every direction is a crease).


def _unit_rows(v):
    """v / |v| row by row, 0 where v is 0."""
    n = length(v)[..., None]
    return np.where(n > 0, v / np.where(n > 0, n, 1), 0)


def _signs(p):
    return np.where(p < 0, -1.0, 1.0).astype(p.dtype)


def _radial(p):
    """The unit vector (x, 0, z) / |(x, z)| (0 on the Y axis)."""
    r = p.copy()
    r[..., 1] = 0
    return _unit_rows(r)


def _axis(n, i, dtype):
    out = np.zeros((n, 3), dtype)
    out[:, i] = 1
    return out


def grad_sphere(p, radius):
    return _unit_rows(p)


def grad_box(p, half):
    q = np.abs(p) - arr(half)
    inner = np.eye(3, dtype=p.dtype)[np.argmax(q, axis=-1)]
    outer = _unit_rows(np.maximum(q, 0))
    return _signs(p) * np.where((np.max(q, axis=-1) <= 0)[..., None], inner, outer)


def grad_rounded_box(p, half, radius):
    return grad_box(p, arr(half) - radius)


def grad_torus(p, major, minor):
    rho = length(p[..., [0, 2]])
    q = _unit_rows(np.stack([rho - major, p[..., 1]], axis=-1))
    return q[..., :1] * _radial(p) + q[..., 1:] * _axis(len(p), 1, p.dtype)


def grad_capsule(p, a, b, radius):
    pa = p - arr(a)
    ba = arr(b) - arr(a)
    h = clamp(dot(pa, ba) / np.maximum(dot(ba, ba), arr(1e-20)), 0, 1)
    return _unit_rows(pa - ba * h[..., None])


def grad_cylinder(p, radius, half_height):
    d = np.stack([length(p[..., [0, 2]]) - radius, np.abs(p[..., 1]) - half_height], axis=-1)
    inside = (np.max(d, axis=-1) <= 0)[..., None]
    gd = np.where(inside, np.eye(2, dtype=p.dtype)[np.argmax(d, axis=-1)],
                  _unit_rows(np.maximum(d, 0)))
    axial = gd[..., 1:] * _signs(p[..., 1:2])
    return gd[..., :1] * _radial(p) + axial * _axis(len(p), 1, p.dtype)


def grad_plane(p, normal, offset):
    return np.broadcast_to(arr(normal).astype(p.dtype), p.shape).copy()


def grad_disc(p, radius, half_thickness):
    rho = length(p[..., [0, 2]])
    q = _unit_rows(np.stack([np.maximum(rho - radius, 0), p[..., 1]], axis=-1))
    return q[..., :1] * _radial(p) + q[..., 1:] * _axis(len(p), 1, p.dtype)


def grad_ellipsoid(p, radii, min_radius):
    r = arr(radii)
    n = length(p / r)[..., None]
    return min_radius * np.where(n > 0, p / (r * r) / np.where(n > 0, n, 1), 0)


# ---------------------------------------------------------------- rows

def _pos(name: str, doc: str, *, zero_ok: bool = False) -> Param:
    return Param(name, "float", doc, minimum=0.0, exclusive=not zero_ok)


def _point(name: str, doc: str) -> Param:
    return Param(name, "vec3", doc)


RADIUS = _pos("radius", "radius")
SIZE = Param("size", "vec3", "full edge lengths along x, y, z", minimum=0.0, exclusive=True)
HEIGHT = _pos("height", "full length along Y")
THICKNESS = _pos("thickness", "full thickness around the face")


def _prim(name, doc, params, glsl, numpy, bounds, **kw) -> Op:
    return Op(name, "primitive", doc, params, glsl=glsl, numpy=numpy, bounds=bounds, **kw)


def _rounded_box_check(p: dict):
    if 2 * p["radius"] > min(p["size"]):
        return "radius", f"a number <= half the smallest size ({min(p['size']) / 2:g})"
    return None


def _seg_bounds(points, r):
    pts = np.asarray(points, dtype=np.float64)
    return (pts.min(axis=0) - r, pts.max(axis=0) + r)


def _round_cone_check(p: dict):
    length_ab = float(np.linalg.norm(np.subtract(p["b"], p["a"])))
    if abs(p["radius_a"] - p["radius_b"]) >= length_ab:
        return "radius_b", (f"a radius differing from radius_a by less than the distance "
                            f"from a to b ({length_ab:g})")
    return None


def _triangle_check(p: dict):
    a, b, c = (np.asarray(p[k]) for k in "abc")
    if np.linalg.norm(np.cross(b - a, c - a)) < 1e-9:
        return "c", "a point not on the line through a and b"
    return None


def _quad_check(p: dict):
    a, b, c, d = (np.asarray(p[k]) for k in "abcd")
    n = np.cross(b - a, d - a)
    if np.linalg.norm(n) < 1e-9:
        return "d", "a point not on the line through a and b"
    size = max(np.linalg.norm(b - a), np.linalg.norm(d - a))
    if abs(np.dot(c - a, n / np.linalg.norm(n))) > 1e-6 * size:
        return "c", "a point in the plane of a, b and d (a planar quad)"
    return None


def _pyramid(params: dict, children: tuple):
    """A square pyramid as the intersection of its base and four side half-spaces."""
    half, h = params["base"] / 2, params["height"]
    planes = [("plane", {"normal": (0.0, -1.0, 0.0), "offset": h / 2}, ())]
    for nx, nz in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        # The side through the base edge at distance `half` and the apex at (0, h/2, 0).
        n = unit((nx * h, half, nz * h))
        planes.append(("plane", {"normal": n, "offset": n[1] * h / 2}, ()))
    return ("intersection", {}, tuple(planes))


PRIMITIVES: tuple[Op, ...] = (
    _prim("sphere", "sphere centred at the origin", (Param("radius", "float", "radius", 1.0,
                                                         minimum=0.0, exclusive=True),),
          "sdc_sphere", np_sphere,
          lambda p, _: centred_box([p["radius"]] * 3),
          local=Local("sdc_seg_sphere", np_seg_sphere), gradient=grad_sphere),
    _prim("box", "box centred at the origin; size is the full edge lengths", (SIZE,),
          "sdc_box", np_box, lambda p, _: centred_box(np.asarray(p["size"]) / 2),
          prepare=lambda p, _: (tuple(s / 2 for s in p["size"]),), gradient=grad_box),
    _prim("rounded_box", "box of overall size `size` whose edges are rounded inward by "
          "`radius`", (Param("size", "vec3", "overall edge lengths along x, y, z", minimum=0.0,
                             exclusive=True),
                       _pos("radius", "rounding radius, at most half the smallest size",
                            zero_ok=True)),
          "sdc_rounded_box", np_rounded_box, lambda p, _: centred_box(np.asarray(p["size"]) / 2),
          prepare=lambda p, _: (tuple(s / 2 for s in p["size"]), p["radius"]),
          check=_rounded_box_check, gradient=grad_rounded_box),
    _prim("torus", "ring in the XZ plane around the Y axis",
          (_pos("major_radius", "radius of the ring's centre line"),
           _pos("minor_radius", "radius of the tube")), "sdc_torus", np_torus,
          lambda p, _: centred_box([p["major_radius"] + p["minor_radius"], p["minor_radius"],
                                    p["major_radius"] + p["minor_radius"]]), gradient=grad_torus),
    _prim("capsule", "segment from a to b swept by a sphere",
          (_point("a", "first end of the segment"), _point("b", "second end of the segment"),
           RADIUS), "sdc_capsule", np_capsule,
          lambda p, _: _seg_bounds([p["a"], p["b"]], p["radius"]), gradient=grad_capsule),
    _prim("cylinder", "capped cylinder along Y, centred; height is the full length",
          (RADIUS, Param("height", "float", "full length along Y", 2.0, minimum=0.0,
                         exclusive=True)), "sdc_cylinder", np_cylinder,
          lambda p, _: centred_box([p["radius"], p["height"] / 2, p["radius"]]),
          prepare=lambda p, _: (p["radius"], p["height"] / 2), gradient=grad_cylinder),
    _prim("plane", "half-space dot(p, n) - offset <= 0 (n is normalised)",
          (Param("normal", "vec3", "outward normal (normalised by sdfc)", nonzero=True),
           Param("offset", "float", "signed distance of the plane from the origin", 0.0)),
          "sdc_plane", np_plane, lambda p, _: (np.full(3, -np.inf), np.full(3, np.inf)),
          prepare=lambda p, _: (unit(p["normal"]), p["offset"]),
          local=Local("sdc_seg_plane", np_seg_plane), gradient=grad_plane),
    _prim("disc", "flat disc of `radius` in XZ swept by a sphere of diameter `thickness`",
          (RADIUS, _pos("thickness", "full thickness (the sweeping sphere's diameter)")),
          "sdc_disc", np_disc,
          lambda p, _: centred_box([p["radius"] + p["thickness"] / 2, p["thickness"] / 2,
                                    p["radius"] + p["thickness"] / 2]),
          prepare=lambda p, _: (p["radius"], p["thickness"] / 2), gradient=grad_disc),
    _prim("ellipsoid", "ellipsoid with semi-axes `radii` along x, y, z",
          (Param("radii", "vec3", "semi-axes along x, y, z", minimum=0.0, exclusive=True),),
          "sdc_ellipsoid", np_ellipsoid, lambda p, _: centred_box(p["radii"]),
          prepare=lambda p, _: (p["radii"], min(p["radii"])),
          exact=lambda p, kids: False, exact_doc="bound: (|p / r| - 1) min(r)",
          gradient=grad_ellipsoid),
    _prim("cone", "cone along Y, centred: base of `radius` at -height/2, apex at +height/2",
          (RADIUS, HEIGHT), "sdc_capped_cone", np_capped_cone,
          lambda p, _: centred_box([p["radius"], p["height"] / 2, p["radius"]]),
          prepare=lambda p, _: (p["height"] / 2, p["radius"], 0.0)),
    _prim("capped_cone", "truncated cone along Y, centred: `bottom_radius` at -height/2, "
          "`top_radius` at +height/2",
          (HEIGHT, _pos("bottom_radius", "radius at y = -height/2", zero_ok=True),
           _pos("top_radius", "radius at y = +height/2", zero_ok=True)),
          "sdc_capped_cone", np_capped_cone,
          lambda p, _: centred_box([max(p["bottom_radius"], p["top_radius"]), p["height"] / 2,
                                    max(p["bottom_radius"], p["top_radius"])]),
          prepare=lambda p, _: (p["height"] / 2, p["bottom_radius"], p["top_radius"]),
          check=lambda p: ("top_radius", "a positive radius at one end at least")
          if p["top_radius"] == p["bottom_radius"] == 0 else None),
    _prim("round_cone", "spheres of radius_a at a and radius_b at b and the cone tangent to "
          "both", (_point("a", "centre of the first sphere"),
                   _point("b", "centre of the second sphere"),
                   _pos("radius_a", "radius at a"), _pos("radius_b", "radius at b")),
          "sdc_round_cone", np_round_cone,
          lambda p, _: _seg_bounds([p["a"], p["b"]], max(p["radius_a"], p["radius_b"])),
          check=_round_cone_check),
    Op("pyramid", "primitive", "square pyramid along Y, centred: base edge `base` at "
       "-height/2, apex at +height/2; the intersection of five half-spaces",
       (_pos("base", "edge length of the square base"), HEIGHT),
       expand=_pyramid, exact=lambda p, kids: False,
       bounds=lambda p, _: centred_box([p["base"] / 2, p["height"] / 2, p["base"] / 2]),
       exact_doc="bound (intersection of half-spaces)"),
    _prim("octahedron", "regular octahedron with vertices at distance `size` on each axis",
          (_pos("size", "distance from the centre to each vertex"),), "sdc_octahedron",
          np_octahedron, lambda p, _: centred_box([p["size"]] * 3)),
    _prim("hex_prism", "hexagonal prism along Y, centred",
          (_pos("radius", "distance from the axis to each flat side"), HEIGHT),
          "sdc_hex_prism", np_hex_prism,
          lambda p, _: centred_box([p["radius"] * 2 / 3 ** 0.5, p["height"] / 2,
                                    p["radius"] * 2 / 3 ** 0.5]),
          prepare=lambda p, _: (p["radius"], p["height"] / 2)),
    _prim("triangle", "triangle a, b, c thickened by `thickness` (exact distance to the face "
          "minus half the thickness)", (_point("a", "first vertex"), _point("b", "second vertex"),
                                        _point("c", "third vertex"), THICKNESS),
          "sdc_triangle", np_triangle,
          lambda p, _: _seg_bounds([p["a"], p["b"], p["c"]], p["thickness"] / 2),
          prepare=lambda p, _: (p["a"], p["b"], p["c"], p["thickness"] / 2),
          check=_triangle_check),
    _prim("quad", "planar convex quad a, b, c, d thickened by `thickness`",
          (_point("a", "first vertex"), _point("b", "second vertex"),
           _point("c", "third vertex"), _point("d", "fourth vertex"), THICKNESS),
          "sdc_quad", np_quad,
          lambda p, _: _seg_bounds([p["a"], p["b"], p["c"], p["d"]], p["thickness"] / 2),
          prepare=lambda p, _: (p["a"], p["b"], p["c"], p["d"], p["thickness"] / 2),
          check=_quad_check),
)
