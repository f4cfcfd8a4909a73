"""2D shapes, and the rows between 2D and 3D (shaders/shapes2d.glsl).

A 2D shape lies in the XY plane: its helper reads only the x and y of the point,
so as a field of space it is the same at every z (the infinite prism along Z over
the shape), and its bounding box is open along Z.  Each row declares its
dimension (``Op.dim``): the 2D primitives are 2, the combinators, transforms and
the modifiers and warps that keep the plane (offset, shell, symmetry, mirror,
repetition, elongation, circular_2d) take their children's, and the frontend
refuses a mix (sdfc.core.nodes).  Three rows cross over:

- ``extrude`` (2D to 3D) caps the prism at z = +-height/2: the 2D distance d and
  |z| - height/2 combined as the distance to the quadrant they bound, exact for
  an exact d (Quilez's extrusion).  The profile keeps its place in the XY plane
  and the solid runs along Z, as fogleman/sdf extrudes; sdfc's own solids of an
  axis run along Y (cylinder, cone), so extrude(circle) is a cylinder along Z:
  rotate_x(90) stands it on the Y axis.
- ``revolve`` (2D to 3D) turns the profile about the Y axis: its x is the
  distance from the axis less ``offset``, its y the height, so the silhouette the
  default camera sees is the profile itself.
- ``slice`` (3D to 2D) is a solid's section by the plane z = 0 (a bound: the
  solid's distance, which may come nearer out of the plane).

Every 2D primitive here is the exact 2D distance, with Lipschitz bound 1.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..params import Param
from ..rows import Rows
from . import ease
from .core import INF_BOX, Box, Op, Post, bounded, need_bounded
from .transforms import sector_margin

# ---------------------------------------------------------------- shared rules


def flat_box(lo, hi) -> Box:
    """The box of a 2D shape whose xy lie in [lo, hi]: open along Z."""
    return (np.array([lo[0], lo[1], -np.inf]), np.array([hi[0], hi[1], np.inf]))


def _centred(hx: float, hy: float) -> Box:
    return flat_box((-hx, -hy), (hx, hy))


def _points_box(points, r: float = 0.0) -> Box:
    pts = np.asarray(points, dtype=np.float64)
    return flat_box(pts.min(0) - r, pts.max(0) + r)


def _all_exact(p: dict, kids) -> bool:
    return all(k.exact for k in kids)


def _unit2(v) -> tuple[float, float]:
    n = math.hypot(v[0], v[1])
    return (v[0] / n, v[1] / n)


def _sin_cos(degrees: float) -> tuple[float, float]:
    a = math.radians(degrees)
    return (math.sin(a), math.cos(a))


def _pos(name: str, doc: str, default=None, zero_ok: bool = False) -> Param:
    if default is None:
        return Param(name, "float", doc, minimum=0.0, exclusive=not zero_ok)
    return Param(name, "float", doc, default, minimum=0.0, exclusive=not zero_ok)


def _point(name: str, doc: str) -> Param:
    return Param(name, "vec2", doc)


def _shape(name: str, doc: str, params, glsl: str, bounds, **kw) -> Op:
    return Op(name, "primitive", doc, params, glsl=glsl, bounds=bounds, dim=2, **kw)


# ---------------------------------------------------------------- 2D primitives

SIZE = Param("size", "vec2", "full width (x) and height (y)", minimum=0.0, exclusive=True)
RADIUS = Param("radius", "float", "radius of the swept disc (half the stroke's width)",
               minimum=0.0, exclusive=True)
ANGLE = Param("angle", "float", "angle in degrees the ring spans, centred on +Y (360: whole)",
              360.0, minimum=0.0, maximum=360.0, exclusive=True)


def _rounded_check(p: dict):
    limit = min(p["size"]) / 2
    if max(p["radii"]) > limit:
        return "radii", f"corner radii of at most half the smaller size ({limit:g})"
    return None


def _vesica_circles(p: dict) -> tuple[float, float]:
    """The radius and the centres' distance from the Y axis of the two circles
    whose common part is the lens of full ``width`` and ``height``."""
    w, h = p["width"] / 2, p["height"] / 2
    s = h * h / w  # radius + d, from (radius - d) (radius + d) = h^2
    return (w + s) / 2, (s - w) / 2


def _star_check(p: dict):
    if p["inner_radius"] >= p["radius"]:
        return "inner_radius", f"a radius less than the points' radius ({p['radius']:g})"
    return None


SHAPES: tuple[Op, ...] = (
    _shape("circle", "disc of `radius` centred at the origin",
           (Param("radius", "float", "radius", 1.0, minimum=0.0, exclusive=True),),
           "sdc_circle", lambda p, _: _centred(p["radius"], p["radius"])),
    _shape("rectangle", "rectangle centred at the origin; size is the full width and height",
           (SIZE,), "sdc_rectangle", lambda p, _: _centred(*np.asarray(p["size"]) / 2),
           prepare=lambda p, _: (tuple(s / 2 for s in p["size"]),)),
    _shape("rounded_rectangle", "rectangle of full `size` with each corner rounded by its own "
           "radius", (SIZE, Param("radii", "floats", "the corners' radii: top left, top right, "
                                  "bottom right, bottom left, each at most half the smaller "
                                  "size", min_items=4, max_items=4, minimum=0.0)),
           "sdc_rounded_rectangle", lambda p, _: _centred(*np.asarray(p["size"]) / 2),
           prepare=lambda p, _: (tuple(s / 2 for s in p["size"]), tuple(p["radii"])),
           check=_rounded_check),
    _shape("regular_polygon", "regular polygon of `sides` sides, a vertex at `radius` on +Y",
           (Param("sides", "int", "number of sides", minimum=3, maximum=4096),
            Param("radius", "float", "distance from the centre to each vertex", minimum=0.0,
                  exclusive=True)),
           "sdc_regular_polygon", lambda p, _: _centred(p["radius"], p["radius"]),
           prepare=lambda p, _: (p["radius"], float(p["sides"]))),
    _shape("equilateral_triangle", "equilateral triangle of side `size` centred at its "
           "centroid, a vertex on +Y",
           (Param("size", "float", "length of each side", minimum=0.0, exclusive=True),),
           "sdc_regular_polygon",
           lambda p, _: _centred(p["size"] / 3 ** 0.5, p["size"] / 3 ** 0.5),
           prepare=lambda p, _: (p["size"] / 3 ** 0.5, 3.0)),
    _shape("hexagon", "regular hexagon centred at the origin, flat sides at y = +-radius "
           "(the 2D section of hex_prism)",
           (Param("radius", "float", "distance from the centre to each flat side",
                  minimum=0.0, exclusive=True),),
           "sdc_hexagon", lambda p, _: _centred(p["radius"] * 2 / 3 ** 0.5, p["radius"])),
    _shape("rounded_x", "an X: the diagonals of the square of full `size`, swept by a disc "
           "of `radius`", (Param("size", "float", "full width and height of the diagonals",
                                 minimum=0.0, exclusive=True), RADIUS),
           "sdc_rounded_x",
           lambda p, _: _centred(p["size"] / 2 + p["radius"], p["size"] / 2 + p["radius"]),
           prepare=lambda p, _: (p["size"] / 2, p["radius"])),
    _shape("vesica", "lens (the common part of two discs) of full `width` and `height`, its "
           "tips on the Y axis",
           (Param("width", "float", "full width across the lens", minimum=0.0, exclusive=True),
            Param("height", "float", "full height from tip to tip, at least the width",
                  minimum=0.0, exclusive=True)),
           "sdc_vesica", lambda p, _: _centred(p["width"] / 2, p["height"] / 2),
           prepare=lambda p, _: _vesica_circles(p),
           check=lambda p: ("height", f"a height of at least the width ({p['width']:g}; "
                            "rotate_z(90) gives a wide lens)")
           if p["height"] < p["width"] else None),
    _shape("arc", "arc of a circle centred on +Y spanning `angle` degrees, swept by a disc "
           "(round ends)",
           (Param("radius", "float", "radius of the arc's centre line", minimum=0.0,
                  exclusive=True),
            Param("thickness", "float", "full width of the stroke", minimum=0.0,
                  exclusive=True),
            Param("angle", "float", "angle in degrees the arc spans, centred on +Y",
                  minimum=0.0, maximum=360.0, exclusive=True)),
           "sdc_arc", lambda p, _: _centred(p["radius"] + p["thickness"] / 2,
                                            p["radius"] + p["thickness"] / 2),
           prepare=lambda p, _: (_sin_cos(p["angle"] / 2), p["radius"], p["thickness"] / 2)),
    _shape("ring", "annulus of centre-line `radius` and full `thickness`; with an `angle` "
           "under 360, the part centred on +Y spanning it, cut square",
           (Param("radius", "float", "radius of the ring's centre line", minimum=0.0,
                  exclusive=True),
            Param("thickness", "float", "full width of the ring, less than twice the radius",
                  minimum=0.0, exclusive=True), ANGLE),
           "sdc_ring", lambda p, _: _centred(p["radius"] + p["thickness"] / 2,
                                             p["radius"] + p["thickness"] / 2),
           prepare=lambda p, _: (_sin_cos(p["angle"] / 2), p["radius"], p["thickness"] / 2),
           check=lambda p: ("thickness", f"a thickness less than twice the radius "
                            f"({2 * p['radius']:g})")
           if p["thickness"] >= 2 * p["radius"] else None),
    _shape("star", "star of `points` points at `radius` (one on +Y) with its inner corners "
           "at `inner_radius`",
           (Param("points", "int", "number of points", 5, minimum=2, maximum=4096),
            Param("radius", "float", "distance from the centre to each point", minimum=0.0,
                  exclusive=True),
            Param("inner_radius", "float", "distance from the centre to each inner corner",
                  minimum=0.0, exclusive=True)),
           "sdc_star", lambda p, _: _centred(p["radius"], p["radius"]),
           prepare=lambda p, _: (float(p["points"]), p["radius"], p["inner_radius"]),
           check=_star_check),
    _shape("half_plane", "half-plane dot(p.xy, n) - offset <= 0 (a line and its inner side; n "
           "is normalised)",
           (Param("normal", "vec2", "outward normal (normalised by sdfc)", nonzero=True),
            Param("offset", "float", "signed distance of the line from the origin", 0.0)),
           "sdc_half_plane", lambda p, _: INF_BOX,
           prepare=lambda p, _: (_unit2(p["normal"]), p["offset"])),
    _shape("slab_2d", "band between two parallel lines: |dot(p.xy, n) - offset| <= "
           "thickness / 2 (n is normalised)",
           (Param("normal", "vec2", "normal of the lines (normalised by sdfc)", nonzero=True),
            Param("offset", "float", "signed distance of the band's centre line from the "
                  "origin", 0.0),
            Param("thickness", "float", "full width of the band", minimum=0.0,
                  exclusive=True)),
           "sdc_slab_2d", lambda p, _: INF_BOX,
           prepare=lambda p, _: (_unit2(p["normal"]), p["offset"], p["thickness"] / 2)),
    _shape("bezier_2d", "stroke along the quadratic Bezier curve a, b, c in the plane",
           (_point("a", "start point"), _point("b", "control point"),
            _point("c", "end point"), RADIUS), "sdc_bezier_2d",
           lambda p, _: _points_box([p["a"], p["b"], p["c"]], p["radius"])),
    _shape("bezier3_2d", "stroke along the cubic Bezier curve a, b, c, d in the plane",
           (_point("a", "start point"), _point("b", "first control point"),
            _point("c", "second control point"), _point("d", "end point"), RADIUS),
           "sdc_bezier3_2d",
           lambda p, _: _points_box([p["a"], p["b"], p["c"], p["d"]], p["radius"])),
)


# ---------------------------------------------------------------- polygon

MAX_VERTICES = 16384  # a polygon's most vertices (its numbers: 8,192 vec4s)


def outline(points) -> np.ndarray:
    """A polygon's vertices as an (n, 2) array, a last point equal to the first
    (an outline written closed) left out."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(pts) > 3 and np.array_equal(pts[0], pts[-1]):
        pts = pts[:-1]
    return pts


def _polygon_check(p: dict):
    pts = outline(p["points"])
    if len(pts) < 3:
        return "points", "at least 3 distinct vertices"
    step = np.roll(pts, -1, axis=0) - pts
    same = np.flatnonzero(~np.any(step, axis=1))
    if len(same):
        i = int(same[0])
        return "points", (f"no two consecutive vertices at the same place (vertices {i} and "
                          f"{(i + 1) % len(pts)} are)")
    area = 0.5 * abs(float(np.sum(pts[:, 0] * np.roll(pts[:, 1], -1)
                                  - np.roll(pts[:, 0], -1) * pts[:, 1])))
    extent = float(np.max(pts.max(0) - pts.min(0)))
    if not area > 1e-9 * extent * extent:
        return "points", "vertices that enclose an area (these lie on one line)"
    return None


def _polygon_args(p: dict, kids) -> tuple:
    """The vertices two to a vec4 (an array argument: sdc_polygon reads them with
    sdc_data from the index of the first) and their count."""
    pts = outline(p["points"])
    flat = np.zeros((len(pts) + 1) // 2 * 4)
    flat[:2 * len(pts)] = pts.reshape(-1)
    return (Rows(flat), float(len(pts)))


POLYGON = _shape(
    "polygon", "polygon through `points` (closed from the last back to the first), inside by "
    "the even-odd rule: a self-intersecting outline's every edge stays a boundary",
    (Param("points", "vec2s", "the vertices in order, either way round", min_items=3,
           max_items=MAX_VERTICES),),
    "sdc_polygon", lambda p, _: _points_box(outline(p["points"])),
    prepare=_polygon_args, check=_polygon_check)


# ---------------------------------------------------------------- rows of 2D children

def _circular_margin(p: dict, kids) -> float:
    """The child's clearance from its sector's walls (sdc_circular_2d_bound)."""
    lo, hi = kids[0].bounds
    need_bounded((lo[:2], hi[:2]), "a circular array")
    pts = np.array([(x, y) for x in (lo[0], hi[0]) for y in (lo[1], hi[1])])
    return sector_margin(pts, p["count"], "the origin")


def _circular_bounds(p: dict, kids) -> Box:
    lo, hi = kids[0].bounds
    r = max(math.hypot(x, y) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]))
    return (np.array([-r, -r, lo[2]]), np.array([r, r, hi[2]]))


REPEAT_DOC = ("bound: each copy is cut at its sector's walls plus the child's clearance, "
              "so no copy is ever overestimated")

PLANAR: tuple[Op, ...] = (
    Op("circular_2d", "warp", "circular array in the plane: `count` copies of the 2D child "
       "around the origin; the child sits around the +X axis within half a sector",
       (Param("count", "int", "number of copies", minimum=2, maximum=4096),),
       min_children=1, max_children=1, glsl="sdc_circular_2d",
       prepare=lambda p, kids: (float(p["count"]), _circular_margin(p, kids)),
       post=Post("sdc_circular_2d_bound", "min"), exact=lambda p, kids: False,
       bounds=_circular_bounds, dim=2, exact_doc=REPEAT_DOC, lipschitz_doc="as the child"),
)


# ---------------------------------------------------------------- 2D to 3D and back

class _Box(NamedTuple):
    """A box as a child's bounds (what _extrude_bounds reads of a child)."""

    lo: np.ndarray
    hi: np.ndarray

    @property
    def bounds(self) -> Box:
        return (self.lo, self.hi)


def _extrude_bounds(p: dict, kids) -> Box:
    lo, hi = kids[0].bounds
    h = p["height"] / 2
    return (np.array([lo[0], lo[1], -h]), np.array([hi[0], hi[1], h]))


def _revolve_bounds(p: dict, kids) -> Box:
    lo, hi = kids[0].bounds
    if not (bounded((lo[:2], hi[:2]))):
        return INF_BOX
    r = max(hi[0] + p["offset"], 0.0)
    return (np.array([-r, lo[1], -r]), np.array([r, hi[1], r]))


def _profiles_box(kids) -> tuple[np.ndarray, np.ndarray]:
    """The xy hull of both profiles' boxes, which must be bounded."""
    for k in kids:
        need_bounded((k.bounds[0][:2], k.bounds[1][:2]), "extrude_to (its profiles' boxes "
                     "bound the mix's slope)")
    return (np.minimum(kids[0].bounds[0][:2], kids[1].bounds[0][:2]),
            np.maximum(kids[0].bounds[1][:2], kids[1].bounds[1][:2]))


def extrude_to_spread(kids) -> float:
    """A bound of |b - a| over the hull of the profiles' boxes: at a point there
    each profile is at most L times its distance to its shape (at most the
    hull's diagonal) and at least -L times half its box's smaller side."""
    lo, hi = _profiles_box(kids)
    diag = float(np.linalg.norm(hi - lo))
    (la, lb), (a, b) = ((k.lipschitz for k in kids), (k.bounds for k in kids))
    depth_a = float(np.min(a[1][:2] - a[0][:2])) / 2
    depth_b = float(np.min(b[1][:2] - b[0][:2])) / 2
    return max(lb * diag + la * depth_a, la * diag + lb * depth_b)


def extrude_to_lipschitz(p: dict, kids) -> float:
    """With m the mix, |grad_xy m| <= max(La, Lb) =: l and |dm/dz| <= S D / h =: c
    (S the curve's steepest slope, D the spread); the extrusion is 1-Lipschitz in
    (m, |z| - h/2), so |grad f|^2 is at most the largest eigenvalue of
    [[l^2 + c^2, c], [c, 1]]."""
    c = ease.curve(p["ease"]).steepest * extrude_to_spread(kids) / p["height"]
    a = max(k.lipschitz for k in kids) ** 2 + c * c
    return math.sqrt((a + 1 + math.sqrt((a - 1) ** 2 + 4 * c * c)) / 2) * (1 + 1e-9)


def _extrude_to_check(p: dict):
    problem = ease.bounded_slope(p)
    if problem is None:
        c = ease.curve(p["ease"])
        if c.low < 0 or c.high > 1:
            return "ease", ("an easing that stays within [0, 1] (the elastic and back curves "
                            "overshoot: the mix would leave both profiles)")
    return problem


def _slice_bounds(p: dict, kids) -> Box:
    lo, hi = kids[0].bounds
    return flat_box(lo[:2], hi[:2])


CROSSING: tuple[Op, ...] = (
    Op("extrude", "modifier", "the 2D child extruded along Z: its profile in the XY plane "
       "between z = -height/2 and +height/2",
       (Param("height", "float", "full length along Z", minimum=0.0, exclusive=True),),
       min_children=1, max_children=1, glsl="sdc_extrude",
       prepare=lambda p, kids: (p["height"] / 2,),
       lipschitz=lambda p, kids: max(kids[0].lipschitz, 1.0), exact=_all_exact,
       bounds=_extrude_bounds, dim=3, child_dim=2, exact_doc="as the child",
       lipschitz_doc="max(L, 1)"),
    Op("extrude_to", "combinator", "extrusion along Z of the first 2D child at z = -height/2 "
       "turning into the second at +height/2: their mix by w = ease(t), t = z / height + 1/2 "
       "clamped; its colour blends by w",
       (Param("height", "float", "full length along Z", minimum=0.0, exclusive=True),
        ease.EASE),
       min_children=2, max_children=2, glsl="sdc_extrude_to", point=True,
       prepare=lambda p, kids: (p["height"] / 2, ease.kind(p["ease"]),
                                extrude_to_spread(kids)),
       lipschitz=extrude_to_lipschitz, exact=lambda p, kids: False,
       bounds=lambda p, kids: _extrude_bounds(p, [_Box(*_profiles_box(kids))]),
       check=_extrude_to_check, dim=3, child_dim=2, exact_doc="bound",
       lipschitz_doc="sqrt of the largest eigenvalue of [[l^2 + c^2, c], [c, 1]]: l = max(La, "
       "Lb), c = S D / height, S the curve's steepest slope, D a bound of |b - a| from the "
       "profiles' boxes"),
    Op("revolve", "warp", "the 2D child turned about the Y axis: its x is the distance from "
       "the axis less `offset`, its y the height",
       (Param("offset", "float", "distance from the Y axis of the profile's x = 0", 0.0),),
       min_children=1, max_children=1, glsl="sdc_revolve",
       exact=lambda p, kids: kids[0].exact and bool(kids[0].bounds[0][0] >= -p["offset"]),
       bounds=_revolve_bounds, dim=3, child_dim=2,
       exact_doc="as the child if it lies at x >= -offset (clear of the axis), else a bound",
       lipschitz_doc="as the child"),
    Op("slice", "warp", "the section of the 3D child by the plane z = 0, as a 2D shape",
       (), min_children=1, max_children=1, glsl="sdc_slice",
       exact=lambda p, kids: False, bounds=_slice_bounds, dim=2, child_dim=3,
       exact_doc="bound (the solid's distance, which may come nearer out of the plane)",
       lipschitz_doc="as the child"),
)

ROWS: tuple[Op, ...] = SHAPES + (POLYGON,) + PLANAR + CROSSING

__all__ = ["CROSSING", "MAX_VERTICES", "PLANAR", "POLYGON", "ROWS", "SHAPES", "flat_box",
           "outline"]
