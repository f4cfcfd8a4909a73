"""The numpy twin of every GLSL helper the compiled lines call (``HELPERS``):
the table's rows plus the lowered forms the compiler adds.  The numpy
reference runs the lines with them; the acceleration grids use them to bound
their members while building."""

from __future__ import annotations

import numpy as np

from . import ops
from .ops.blobs import np_field_add, np_seg_field_add
from .ops.core import with_distance

# numpy twins of the lowered-form helpers at the end of shaders/sdf.glsl.

def np_affine(p, r0, r1, r2):
    rows = np.stack([r0, r1, r2]).astype(p.dtype)
    return p @ rows[:, :3].T + rows[:, 3]


def np_scale_dist(d, factor):
    return with_distance(d, d[..., 0] * factor)


def np_paint(d, color):
    return np.where(d[..., 1:2] < 0, np.concatenate(
        [d[..., :1], np.broadcast_to(np.asarray(color, d.dtype), d.shape[:-1] + (3,))], -1), d)


def np_max_dist(d, x):
    return with_distance(d, np.maximum(d[..., 0], x))


def np_min_dist(d, x):
    return with_distance(d, np.minimum(d[..., 0], x))


# numpy twins of the composition helpers of shaders/segment.glsl.

def np_seg_const(d, lipschitz):
    return lipschitz * np.sqrt(np.sum(d * d, -1))


def np_seg_add(k, d, extra):
    return k + extra * np.sqrt(np.sum(d * d, -1))


def np_seg_scale(k, factor):
    return k * factor


def np_nonzero(d):
    f = d.dtype.type
    return np.where(np.abs(d) < f(1e-12), f(1e-12), d).astype(d.dtype)


def np_box_span(a, d, length, lo, hi):
    """sdc_box_span: (near, far) of each segment a + u d, 0 <= u <= length, in
    the box [lo, hi]."""
    f = d.dtype.type
    inv = (f(1) / np_nonzero(d)).astype(d.dtype)
    ta, tb = (lo - a) * inv, (hi - a) * inv
    near = np.maximum(f(0), np.minimum(ta, tb).max(-1))
    far = np.minimum(length, np.maximum(ta, tb).min(-1))
    return near.astype(d.dtype), far.astype(d.dtype)


def np_seg_linear(d, r0, r1, r2):
    rows = np.stack([r0, r1, r2]).astype(d.dtype)
    return d @ rows[:, :3].T


HELPERS = {**ops.numpy_helpers(), "sdc_affine": np_affine, "sdc_scale_dist": np_scale_dist,
           "sdc_paint": np_paint, "sdc_max_dist": np_max_dist, "sdc_min_dist": np_min_dist,
           "sdc_leaf": ops.leaf, "sdc_field_add": np_field_add, "sdc_seg_const": np_seg_const,
           "sdc_seg_add": np_seg_add, "sdc_seg_scale": np_seg_scale,
           "sdc_seg_linear": np_seg_linear, "sdc_seg_field_add": np_seg_field_add,
           "sdc_nonzero": np_nonzero, "sdc_box_span": np_box_span,
           "max": np.maximum}
