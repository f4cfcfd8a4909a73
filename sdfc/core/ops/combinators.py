"""Combinators (two or more children) and modifiers (one child's distance
reshaped): CSG, the course's smooth blends, offset, shell, morph, additive noise."""

from __future__ import annotations

import numpy as np

from ..params import Param
from . import noise
from .core import Lean, Op, clamp, grow, hull, meet, mix, pick, with_distance

KERNELS = ("cubic", "quadratic")


# ---------------------------------------------------------------- numpy twins

def np_union(a, b):
    return pick(a[..., 0] < b[..., 0], a, b)


def np_intersection(a, b):
    return pick(a[..., 0] > b[..., 0], a, b)


def _negate(b):
    return with_distance(b, -b[..., 0])


def np_difference(a, b):
    nb = _negate(b)
    return pick(nb[..., 0] > a[..., 0], nb, a)


def _correction(a, b, radius, kernel):
    """The smooth-min correction g(a, b) >= 0: the course's r h^3 / 6 (cubic) or
    r h^2 / 4 (quadratic), h = max(r - |a - b|, 0) / r."""
    h = np.maximum(radius - np.abs(a - b), 0) / radius
    return np.where(kernel < 0.5, radius * h * h * h / 6, radius * h * h / 4)


def _blend_color(a, b, w):
    """Colour of a smooth blend: mixed where both sides are painted, else the nearer's."""
    both = (a[..., 1] >= 0) & (b[..., 1] >= 0)
    mixed = mix(b[..., 1:], a[..., 1:], w[..., None])
    return np.where(both[..., None], mixed, np.where((w >= 0.5)[..., None], a[..., 1:],
                                                     b[..., 1:]))


def np_smooth_union(a, b, radius, kernel):
    d = np.minimum(a[..., 0], b[..., 0]) - _correction(a[..., 0], b[..., 0], radius, kernel)
    w = clamp(0.5 + 0.5 * (b[..., 0] - a[..., 0]) / radius, 0, 1)
    return np.concatenate([d[..., None], _blend_color(a, b, w)], -1)


def np_smooth_intersection(a, b, radius, kernel):
    d = np.maximum(a[..., 0], b[..., 0]) + _correction(a[..., 0], b[..., 0], radius, kernel)
    w = clamp(0.5 + 0.5 * (a[..., 0] - b[..., 0]) / radius, 0, 1)
    return np.concatenate([d[..., None], _blend_color(a, b, w)], -1)


def np_smooth_difference(a, b, radius, kernel):
    return np_smooth_intersection(a, _negate(b), radius, kernel)


def np_morph(a, b, t):
    d = mix(a[..., 0], b[..., 0], t)
    return np.concatenate([d[..., None], _blend_color(a, b, np.full_like(d, 1 - t))], -1)


def np_offset(d, p, radius):
    return with_distance(d, d[..., 0] - radius)


def np_shell(d, p, half_thickness):
    return with_distance(d, np.abs(d[..., 0]) - half_thickness)


def np_displace_everywhere(d, p, amplitude, frequency, octaves, lacunarity, gain, seed):
    n = noise.np_fbm(p * frequency, octaves, lacunarity, gain, seed)
    return with_distance(d, d[..., 0] + amplitude * n)


def np_displace(d, p, amplitude, frequency, octaves, lacunarity, gain, seed, centre, radius,
                size, falloff, shape):
    m = noise.np_region(p, centre, radius, size, falloff, shape)
    return np_displace_everywhere(d, p, amplitude * m, frequency, octaves, lacunarity, gain, seed)


# ---------------------------------------------------------------- analytic gradients
# Combinators: (d/da, d/db) of the result's distance, a and b the children's values;
# modifiers: (d/dd, explicit d/dp or None).  The forward pass of sdfc/cpu/gradient.py
# blends the children's gradients with these weights.


def _pair(first):
    w = first.astype(np.float64)
    return w, 1 - w


def grad_union(a, b):
    return _pair(a[..., 0] < b[..., 0])


def grad_intersection(a, b):
    return _pair(a[..., 0] > b[..., 0])


def grad_difference(a, b):
    wa, wb = _pair(~(-b[..., 0] > a[..., 0]))
    return wa, -wb


def _kernel_slope(a, b, radius, kernel):
    """-dg/d|a - b| of the smooth-min correction: h^2 / 2 (cubic) or h / 2 (quadratic),
    so the nearer child (union) or the farther (intersection) weighs 1 - k."""
    h = np.maximum(radius - np.abs(a - b), 0) / radius
    return np.where(kernel < 0.5, h * h / 2, h / 2)


def grad_smooth_union(a, b, radius, kernel):
    k = _kernel_slope(a[..., 0], b[..., 0], radius, kernel)
    wa = np.where(a[..., 0] < b[..., 0], 1 - k, k)
    return wa, 1 - wa


def grad_smooth_intersection(a, b, radius, kernel):
    k = _kernel_slope(a[..., 0], b[..., 0], radius, kernel)
    wa = np.where(a[..., 0] > b[..., 0], 1 - k, k)
    return wa, 1 - wa


def grad_smooth_difference(a, b, radius, kernel):
    wa, wb = grad_smooth_intersection(a, _negate(b), radius, kernel)
    return wa, -wb


def grad_morph(a, b, t):
    one = np.ones(a.shape[:-1])
    return (1 - t) * one, t * one


def grad_offset(d, p, radius):
    return np.ones(d.shape[:-1]), None


def grad_shell(d, p, half_thickness):
    return np.where(d[..., 0] < 0, -1.0, 1.0), None


# ---------------------------------------------------------------- rows

SMOOTH_RADIUS = Param("radius", "float", "blend radius (the course's r)", minimum=0.0,
                      exclusive=True)
KERNEL = Param("kernel", "enum", "smooth-min kernel: cubic is the course's r h^3 / 6, "
               "quadratic r h^2 / 4", "cubic", choices=KERNELS)


def _smooth_args(p: dict, kids) -> tuple:
    return (p["radius"], float(KERNELS.index(p["kernel"])))


def _comb(name, doc, glsl, numpy, bounds, params=(), **kw) -> Op:
    return Op(name, "combinator", doc, params, min_children=2, max_children=None, glsl=glsl,
              numpy=numpy, bounds=bounds, lipschitz_doc="max of children", **kw)


def _never(p, kids) -> bool:
    return False


COMBINATORS: tuple[Op, ...] = (
    _comb("union", "min of the children; keeps the nearest child's colour", "sdc_union",
          np_union, lambda p, kids: hull([k.bounds for k in kids]),
          # Not flattened by the folder: an acceleration grid groups a nested
          # union of primitives on its own (accel.build.members flattens for
          # it), which a union merged with a plane beside it could not be.
          exact_doc="exact outside if the children are", gradient=grad_union),
    _comb("intersection", "max of the children", "sdc_intersection", np_intersection,
          lambda p, kids: meet([k.bounds for k in kids]), exact=_never, exact_doc="bound",
          gradient=grad_intersection, flatten="any"),
    _comb("difference", "first child minus the others: max(a, -b)", "sdc_difference",
          np_difference, lambda p, kids: kids[0].bounds, exact=_never, exact_doc="bound",
          gradient=grad_difference, flatten="first"),
    _comb("smooth_union", "union with the course's smooth correction: min(a, b) - g(a, b); "
          "colours blend", "sdc_smooth_union", np_smooth_union,
          lambda p, kids: hull([k.bounds for k in kids]), (SMOOTH_RADIUS, KERNEL),
          prepare=_smooth_args, exact=_never, exact_doc="bound",
          gradient=grad_smooth_union, flatten="first"),
    _comb("smooth_intersection", "intersection with the smooth correction: max(a, b) + "
          "g(a, b)", "sdc_smooth_intersection", np_smooth_intersection,
          lambda p, kids: meet([k.bounds for k in kids]), (SMOOTH_RADIUS, KERNEL),
          prepare=_smooth_args, exact=_never, exact_doc="bound",
          gradient=grad_smooth_intersection, flatten="first"),
    _comb("smooth_difference", "difference with the smooth correction: max(a, -b) + "
          "g(a, -b)", "sdc_smooth_difference", np_smooth_difference,
          lambda p, kids: kids[0].bounds, (SMOOTH_RADIUS, KERNEL),
          prepare=_smooth_args, exact=_never, exact_doc="bound",
          gradient=grad_smooth_difference, flatten="first"),
    Op("morph", "combinator", "mix of two fields: (1 - t) a + t b",
       (Param("t", "float", "mix factor: 0 gives the first child, 1 the second", 0.5,
              minimum=0.0, maximum=1.0),),
       min_children=2, max_children=2, glsl="sdc_morph", numpy=np_morph,
       lipschitz=lambda p, kids: (1 - p["t"]) * kids[0].lipschitz + p["t"] * kids[1].lipschitz,
       exact=_never, bounds=lambda p, kids: hull([k.bounds for k in kids]),
       exact_doc="bound", lipschitz_doc="(1 - t) La + t Lb", gradient=grad_morph),
)


def _modifier(name, doc, params, glsl, numpy, **kw) -> Op:
    return Op(name, "modifier", doc, params, min_children=1, max_children=1, glsl=glsl,
              numpy=numpy, **kw)


def _displace_lipschitz(p: dict, kids) -> float:
    return kids[0].lipschitz + p["amplitude"] * noise.fbm_slope(p, with_region=True)


def _displace_bounds(p: dict, kids):
    return grow(kids[0].bounds, p["amplitude"] * noise.fbm_max(p))


MODIFIERS: tuple[Op, ...] = (
    _modifier("offset", "grows the child by radius: d - r (rounds its edges)",
              (Param("radius", "float", "offset distance (negative shrinks)"),), "sdc_offset",
              np_offset, exact=lambda p, kids: kids[0].exact and p["radius"] >= 0,
              bounds=lambda p, kids: grow(kids[0].bounds, max(p["radius"], 0.0)),
              exact_doc="as the child, for radius >= 0", lipschitz_doc="as the child",
              gradient=grad_offset, identity=lambda p: 0 if p["radius"] == 0 else None),
    _modifier("shell", "hollows the child into a shell: |d| - thickness / 2",
              (Param("thickness", "float", "full thickness of the shell", minimum=0.0,
                     exclusive=True),), "sdc_shell", np_shell,
              prepare=lambda p, kids: (p["thickness"] / 2,),
              bounds=lambda p, kids: grow(kids[0].bounds, p["thickness"] / 2),
              exact_doc="as the child", lipschitz_doc="as the child", gradient=grad_shell),
    _modifier("displace", "adds fBm gradient noise to the distance: d + a n(p), optionally "
              "only within a region (centre, radius, falloff)", noise.NOISE_PARAMS,
              "sdc_displace", np_displace, prepare=noise.noise_args,
              lipschitz=_displace_lipschitz, exact=_never, bounds=_displace_bounds,
              exact_doc="bound", lipschitz_doc="L + a sum(gain^o f lac^o) Ln (+ region)",
              identity=noise.still,
              lean=Lean(noise.everywhere, "sdc_displace_everywhere", np_displace_everywhere,
                        noise.noise_args_everywhere)),
)
