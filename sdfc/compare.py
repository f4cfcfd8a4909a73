"""GPU vs numpy comparison used by ``sdfc check`` and the tests.

The thresholds are the product's promise (docs/correctness.md): hit masks
agree on 99.5% of pixels, depth on common hits within 1e-3 relative, normals
within 1 degree, field values within 1e-5 of the scene size.  A scene drawn
with acceleration grids gives the picture of its written-out evaluation: 99%
of the pixels within 8/255 in every channel.
"""

from __future__ import annotations

import numpy as np
from msgspec import Struct

MASK_AGREEMENT = 0.995
DEPTH_REL = 1e-3
NORMAL_DEG = 1.0
FIELD_REL = 1e-5
# Pixels allowed outside the depth/normal tolerance among common hits: grazing
# and silhouette pixels may stop one step apart in float32.
OUTLIER_FRACTION = 0.005
GRID_COLOR = 8 / 255
GRID_COLOR_FRACTION = 0.99


class Check(Struct, frozen=True):
    name: str
    value: float
    limit: float
    ok: bool
    text: str


def compare_images(gpu: dict, ref: dict) -> list[Check]:
    """Checks of one rendered frame against its numpy reference."""
    mask = float(np.mean(gpu["hit"] == ref["hit"]))
    both = gpu["hit"] & ref["hit"]
    out = [Check("hit mask", mask, MASK_AGREEMENT, mask >= MASK_AGREEMENT,
                 f"{mask * 100:.2f}% of pixels agree (need >= {MASK_AGREEMENT * 100:g}%)")]
    if both.any():
        rel = np.abs(gpu["depth"][both] - ref["depth"][both]) / np.maximum(ref["depth"][both],
                                                                          1e-6)
        bad_depth = float(np.mean(rel > DEPTH_REL))
        out.append(Check("depth", bad_depth, OUTLIER_FRACTION, bad_depth <= OUTLIER_FRACTION,
                         f"{bad_depth * 100:.2f}% of common hits off by > {DEPTH_REL:g} "
                         f"relative (max {rel.max():.2e})"))
        cos = np.clip(np.sum(gpu["normal"][both] * ref["normal"][both], -1), -1, 1)
        angle = np.degrees(np.arccos(cos))
        bad_normal = float(np.mean(angle > NORMAL_DEG))
        out.append(Check("normal", bad_normal, OUTLIER_FRACTION,
                         bad_normal <= OUTLIER_FRACTION,
                         f"{bad_normal * 100:.2f}% of common hits off by > {NORMAL_DEG:g} "
                         f"degree (median {np.median(angle):.3f})"))
        dc = np.max(np.abs(gpu["color"][both] - ref["color"][both]), -1)
        bad_color = float(np.mean(dc > 2 / 255))
        out.append(Check("color", bad_color, 0.01, bad_color <= 0.01,
                         f"{bad_color * 100:.2f}% of common hits differ by > 2/255"))
    return out


def compare_grid(grid: dict, full: dict) -> Check:
    """The colours of a render with acceleration grids against the same scene
    with every child written out (both from one backend)."""
    dc = np.max(np.abs(grid["color"] - full["color"]), -1)
    close = float(np.mean(dc <= GRID_COLOR))
    return Check("grid", close, GRID_COLOR_FRACTION, close >= GRID_COLOR_FRACTION,
                 f"{close * 100:.2f}% of pixels within {GRID_COLOR * 255:g}/255 of the "
                 f"render without grids (need >= {GRID_COLOR_FRACTION * 100:g}%, "
                 f"max {dc.max() * 255:.0f}/255)")


def compare_fields(gpu: np.ndarray, ref: np.ndarray, size: float) -> Check:
    """Field values at the same points: max difference relative to the scene size."""
    err = float(np.max(np.abs(gpu - ref))) / size if len(gpu) else 0.0
    return Check("field", err, FIELD_REL, err <= FIELD_REL,
                 f"max |f_gl - f_numpy| = {err:.2e} x scene size (need <= {FIELD_REL:g})")


def sample_points(scene, n: int = 4096, seed: int = 0) -> tuple[np.ndarray, float]:
    """Random points in the scene's bounding box grown by 25% (a box around the
    camera target for unbounded scenes) and the size of that box."""
    lo, hi = scene.bounds
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        centre = np.asarray(scene.camera.target, float)
        reach = np.linalg.norm(np.subtract(scene.camera.eye, centre))
        lo, hi = centre - reach, centre + reach
    pad = 0.25 * (hi - lo) + 1e-3
    lo, hi = lo - pad, hi + pad
    rng = np.random.default_rng(seed)
    return rng.uniform(lo, hi, (n, 3)), float(np.max(hi - lo))


def field_points(scene, n: int = 4096, seed: int = 0) -> tuple[np.ndarray, float, int]:
    """Points for comparing two evaluations of a field: a third uniform in the
    box of ``sample_points``, a third inside the shapes (f < 0) and a third
    near the surface (|f| within 2% of the box), drawn from eight times as many
    uniform candidates by the numpy reference; where the shapes hold too few
    candidates inside or near, uniform ones fill in.  Returns the points, the
    size of the box and how many are inside."""
    cand, size = sample_points(scene, 8 * n, seed)
    f = scene.distance(cand, "numpy")
    third = n // 3
    inside = np.flatnonzero(f < 0)[:third]
    near = np.flatnonzero((np.abs(f) < 0.02 * size) & (f >= 0))[:third]
    rest = np.setdiff1d(np.arange(len(cand)), np.concatenate([inside, near]))
    take = np.concatenate([inside, near, rest[: n - len(inside) - len(near)]])
    return cand[take], size, len(inside)
