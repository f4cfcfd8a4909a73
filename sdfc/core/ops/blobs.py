"""Blobs (Wyvill): compactly supported fields around point and segment
skeletons, summed by ``blend`` and turned into a distance bound.

Each field is g(r) = s (1 - r^2 / R^2)^3 for r < R, else 0, with r the distance
to the skeleton; its slope is at most 96 s / (25 sqrt(5) R) = 1.7173 s / R.
``blend`` returns (T - sum g) / sum(L_i): a field with Lipschitz bound 1 whose
zero set is the iso-surface sum g = T, so it is a distance bound.  Far from
the blobs that is the constant T / sum(L_i), which would make the tracer crawl:
each field also reports the distance to its support (skeleton distance minus R),
and blend adds the positive part of the nearest one (times ``far_field``).  The
sum stays 1-Lipschitz (inside the supports only the first term varies, outside only the second, and
the two meet where every g is 0) and a distance bound (from outside, the surface
is at least T / sum(L_i) beyond the supports).  A field value is therefore a
pair (g, support distance).

Local bounds (segment tracing): a field's slope counts only where the segment
meets its support, so a blend's bound along a segment sums the few fields near
it (at least 1 if the segment may leave the supports).
"""

from __future__ import annotations

import math

import numpy as np

from ..params import Param
from .core import Local, Op, arr, clamp, dot, hull

SLOPE = 96 / (25 * math.sqrt(5))  # max |g'| for R = s = 1


def _falloff(r2, radius, strength):
    t = np.maximum(1 - r2 / (radius * radius), 0)
    return strength * t * t * t


def _field(r2, radius, strength):
    return np.stack([_falloff(r2, radius, strength), np.sqrt(r2) - radius], -1)


def np_blob(p, centre, radius, strength):
    d = p - arr(centre)
    return _field(dot(d, d), radius, strength)


def np_blob_segment(p, a, b, radius, strength):
    pa = p - arr(a)
    ba = arr(b) - arr(a)
    h = clamp(dot(pa, ba) / np.maximum(dot(ba, ba), np.float32(1e-20)), 0, 1)
    d = pa - ba * h[..., None]
    return _field(dot(d, d), radius, strength)


def np_field_add(a, b):
    return np.stack([a[..., 0] + b[..., 0], np.minimum(a[..., 1], b[..., 1])], -1)


def np_blend(total, threshold, inv_lipschitz, far_field):
    return (threshold - total[..., 0]) * inv_lipschitz + far_field * np.maximum(total[..., 1], 0)


# ---------------------------------------------------------------- local bounds

BLOB_SLOPE = 1.7173003  # SLOPE rounded up, as in shaders/segment.glsl


def np_seg_exit(a, d, centre, reach):
    ca = arr(centre) - a
    dd = np.maximum(dot(d, d), 1e-30)
    b = dot(ca, d)
    c = dot(ca, ca) - reach * reach
    return np.where(c < 0, (b + np.sqrt(np.maximum(b * b - dd * c, 0))) / dd, 0)


def np_seg_touch(a, d, length_, centre, reach, slope):
    ca = arr(centre) - a
    u = clamp(dot(ca, d) / np.maximum(dot(d, d), 1e-30), 0, length_)
    gap = a + d * u[..., None] - arr(centre)
    return np.where(dot(gap, gap) < reach * reach, slope * np.sqrt(dot(d, d)), 0)


def np_seg_blob(a, d, length_, centre, radius, strength):
    c = arr(centre)
    dd = np.maximum(dot(d, d), 1e-30)
    dl = np.sqrt(dd)
    l = dot(c - a, d) / dd
    gap = a + d * l[..., None] - c
    chord = radius * radius - dot(gap, gap)
    reach = np.sqrt(np.maximum(chord, 0))
    s0 = np.maximum(-l * dl, -reach)
    s1 = np.minimum((length_ - l) * dl, reach)
    near = np.where(s0 > 0, s0, np.where(s1 < 0, -s1, 0))
    s = clamp(np.float32(0.4472136) * reach, near, np.maximum(-s0, s1))
    w = (chord - s * s) / (radius * radius)
    slope = np.where((chord > 0) & (s0 <= s1), 6 * strength * s / (radius * radius) * w * w, 0)
    return np.stack([slope * dl, np_seg_exit(a, d, centre, radius)], -1)


def np_seg_blob_segment(a, d, length_, p0, p1, radius, strength):
    p0, p1 = arr(p0), arr(p1)
    ba = p1 - p0
    h = clamp(dot(a - p0, ba) / np.maximum(dot(ba, ba), np.float32(1e-20)), 0, 1)
    reach = radius + 0.5 * np.sqrt(dot(ba, ba))
    return np.stack([np_seg_touch(a, d, length_, 0.5 * (p0 + p1), reach,
                                  BLOB_SLOPE * strength / radius),
                     np_seg_exit(a, d, p0 + ba * h[..., None], radius)], -1)


def np_seg_field_add(a, b):
    return np.stack([a[..., 0] + b[..., 0], np.maximum(a[..., 1], b[..., 1])], -1)


def np_seg_blend(total, d, length_, threshold, inv_lipschitz, far_field):
    k = total[..., 0] * inv_lipschitz
    return np.where(length_ > total[..., 1], np.maximum(k, far_field * np.sqrt(dot(d, d))), k)


RADIUS = Param("radius", "float", "radius of the field's support", minimum=0.0, exclusive=True)
STRENGTH = Param("strength", "float", "field value at the skeleton", 1.0, minimum=0.0,
                 exclusive=True)


def _field_lipschitz(p: dict, kids) -> float:
    return SLOPE * p["strength"] / p["radius"]


def _field_row(name, doc, params, glsl, numpy, bounds, local) -> Op:
    return Op(name, "field", doc, params, glsl=glsl, numpy=numpy, lipschitz=_field_lipschitz,
              local=local,
              exact=lambda p, kids: False, bounds=bounds, exact_doc="field (under blend)",
              lipschitz_doc="1.7173 strength / radius")


def _total_lipschitz(kids) -> float:
    return sum(k.lipschitz for k in kids)


BLOBS: tuple[Op, ...] = (
    _field_row("blob", "point skeleton: field s (1 - r^2 / R^2)^3 around `centre`; only under "
           "blend", (Param("centre", "vec3", "the skeleton point", (0.0, 0.0, 0.0)), RADIUS,
                     STRENGTH), "sdc_blob", np_blob,
           lambda p, _: (np.asarray(p["centre"]) - p["radius"],
                         np.asarray(p["centre"]) + p["radius"]),
           Local("sdc_seg_blob", np_seg_blob)),
    _field_row("blob_segment", "segment skeleton a-b with the same field; only under blend",
           (Param("a", "vec3", "first end"), Param("b", "vec3", "second end"), RADIUS, STRENGTH),
           "sdc_blob_segment", np_blob_segment,
           lambda p, _: (np.minimum(p["a"], p["b"]) - p["radius"],
                         np.maximum(p["a"], p["b"]) + p["radius"]),
           Local("sdc_seg_blob_segment", np_seg_blob_segment)),
    Op("blend", "blend", "sum of blob fields; the surface is where the sum reaches "
       "`threshold`", (Param("threshold", "float", "iso-value T of the summed field", 0.5,
                             minimum=0.0, exclusive=True),
                       Param("far_field", "float", "weight w of the distance to the supports "
                             "added outside them: 1 lets sphere tracing stride through empty "
                             "space, 0 leaves the plain field, which segment tracing crosses "
                             "faster (its local bound is 0 where no support is met)", 1.0,
                             minimum=0.0, maximum=1.0)),
       min_children=1, max_children=None, glsl="sdc_blend", numpy=np_blend,
       prepare=lambda p, kids: (p["threshold"], 1 / _total_lipschitz(kids), p["far_field"]),
       lipschitz=lambda p, kids: 1.0, exact=lambda p, kids: False,
       bounds=lambda p, kids: hull([k.bounds for k in kids]),
       exact_doc="bound: (T - sum g) / sum L_i + w max(distance to the supports, 0)",
       lipschitz_doc="1", local=Local("sdc_seg_blend", np_seg_blend)),
)
