"""Curve skeletons: spheres swept along quadratic and cubic Bezier curves (exact,
by the roots of (c(t) - p) . c'(t) in [0, 1]) and polylines with a radius per
vertex (a union of round cones, tangent at the joints)."""

from __future__ import annotations

import numpy as np

from ..params import Param
from .core import Op, arr

BISECTIONS = {np.dtype(np.float32): 24, np.dtype(np.float64): 44}


def _poly(c, t):
    """Evaluate polynomials with coefficients c[..., k] (power basis) at t (Horner)."""
    out = c[..., -1]
    for k in range(c.shape[-1] - 2, -1, -1):
        out = out * t + c[..., k]
    return out


def _derivative(c):
    k = np.arange(1, c.shape[-1], dtype=c.dtype)
    return c[..., 1:] * k


def roots_in_unit(c: np.ndarray) -> np.ndarray:
    """Real roots in [0, 1] of the polynomials c[..., :] (power basis, degree >= 1),
    NaN where fewer: each root isolated between consecutive roots of the
    derivative (computed first, down to the linear case), then bisected."""
    dtype = c.dtype
    n_bis = BISECTIONS[np.dtype(dtype)]
    chain = [c]
    while chain[-1].shape[-1] > 2:
        chain.append(_derivative(chain[-1]))
    lin = chain[-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        r = -lin[..., 0] / lin[..., 1]
    roots = np.where((r >= 0) & (r <= 1), r, np.nan)[..., None]
    for poly in reversed(chain[:-1]):
        ends = np.concatenate([np.zeros(roots.shape[:-1] + (1,), dtype), roots,
                               np.ones(roots.shape[:-1] + (1,), dtype)], -1)
        ends = np.sort(np.where(np.isnan(ends), 1, ends), axis=-1)
        lo, hi = ends[..., :-1], ends[..., 1:]
        flo = _poly(poly[..., None, :], lo)
        fhi = _poly(poly[..., None, :], hi)
        ok = (flo <= 0) != (fhi <= 0)
        rising = fhi > flo
        for _ in range(n_bis):
            mid = (lo + hi) / 2
            fm = _poly(poly[..., None, :], mid)
            up = (fm <= 0) == rising
            lo = np.where(up, mid, lo)
            hi = np.where(up, hi, mid)
        roots = np.where(ok, (lo + hi) / 2, np.nan)
    return roots


def _bezier_power(ctrl):
    """Power-basis vector coefficients of a Bezier curve from its control points."""
    n = len(ctrl) - 1
    if n == 2:
        a, b, c = ctrl
        return [a, 2 * (b - a), a - 2 * b + c]
    a, b, c, d = ctrl
    return [a, 3 * (b - a), 3 * (a - 2 * b + c), -a + 3 * b - 3 * c + d]


def bezier_distance(p: np.ndarray, ctrl) -> np.ndarray:
    """Exact distance from p to the Bezier curve with control points ctrl."""
    dtype = p.dtype
    coef = [np.asarray(x, dtype) for x in _bezier_power([np.asarray(c, dtype) for c in ctrl])]
    n = len(coef) - 1
    c0 = coef[0] - p  # (N, 3)
    vecs = [c0] + [np.broadcast_to(v, p.shape) for v in coef[1:]]
    deriv = [dtype.type(k) * vecs[k] for k in range(1, n + 1)]
    g = np.zeros(p.shape[:-1] + (2 * n,), dtype)
    for i in range(n + 1):
        for j in range(n):
            g[..., i + j] += np.sum(vecs[i] * deriv[j], -1)
    cand = np.concatenate([np.zeros(p.shape[:-1] + (1,), dtype),
                           np.ones(p.shape[:-1] + (1,), dtype), roots_in_unit(g)], -1)
    cand = np.where(np.isnan(cand), 0, cand)
    pts = vecs[n][..., None, :] * np.ones_like(cand)[..., None]
    for k in range(n - 1, -1, -1):  # Horner, as the shader does
        pts = pts * cand[..., None] + vecs[k][..., None, :]
    return np.sqrt(np.min(np.sum(pts * pts, -1), -1))


def np_bezier2(p, a, b, c, radius):
    return bezier_distance(p, [arr(a), arr(b), arr(c)]) - radius


def np_bezier3(p, a, b, c, d, radius):
    return bezier_distance(p, [arr(a), arr(b), arr(c), arr(d)]) - radius


def _curve_bounds(points, r):
    # A Bezier curve lies in the convex hull of its control points.
    pts = np.asarray(points, dtype=np.float64)
    return pts.min(0) - r, pts.max(0) + r


def _polyline(params: dict, children: tuple):
    pts, radii = params["points"], params["radii"]
    cones = [("round_cone", {"a": pts[i], "b": pts[i + 1], "radius_a": radii[i],
                             "radius_b": radii[i + 1]}, ()) for i in range(len(pts) - 1)]
    return cones[0] if len(cones) == 1 else ("union", {}, tuple(cones))


def _polyline_check(p: dict):
    pts, radii = p["points"], p["radii"]
    if len(radii) != len(pts):
        return "radii", f"one radius per point ({len(pts)})"
    for i in range(len(pts) - 1):
        gap = float(np.linalg.norm(np.subtract(pts[i + 1], pts[i])))
        if abs(radii[i + 1] - radii[i]) >= gap:
            return "radii", (f"radii {i} and {i + 1} differing by less than the distance "
                             f"between their points ({gap:g})")
    return None


RADIUS = Param("radius", "float", "radius of the swept sphere", minimum=0.0, exclusive=True)


def _point(name, doc):
    return Param(name, "vec3", doc)


CURVES: tuple[Op, ...] = (
    Op("bezier", "primitive", "sphere swept along the quadratic Bezier curve a, b, c",
       (_point("a", "start point"), _point("b", "control point"), _point("c", "end point"),
        RADIUS), glsl="sdc_bezier2", numpy=np_bezier2,
       bounds=lambda p, _: _curve_bounds([p["a"], p["b"], p["c"]], p["radius"])),
    Op("bezier3", "primitive", "sphere swept along the cubic Bezier curve a, b, c, d",
       (_point("a", "start point"), _point("b", "first control point"),
        _point("c", "second control point"), _point("d", "end point"), RADIUS),
       glsl="sdc_bezier3", numpy=np_bezier3,
       bounds=lambda p, _: _curve_bounds([p["a"], p["b"], p["c"], p["d"]], p["radius"])),
    Op("polyline", "primitive", "polyline through `points` with a radius per point: round "
       "cones, tangent to the spheres at the joints",
       (Param("points", "vec3s", "the vertices", min_items=2, max_items=256),
        Param("radii", "floats", "radius at each vertex", min_items=2, max_items=256,
              minimum=0.0, exclusive=True)),
       expand=_polyline, check=_polyline_check,
       bounds=lambda p, _: _curve_bounds(p["points"], max(p["radii"])),
       exact_doc="exact outside (union of exact round cones)"),
)
