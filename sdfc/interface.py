"""The values of the tracer's uniforms for one frame.

Both the GL runner and the numpy reference read these, so the two trace with
exactly the same numbers (camera basis, 1/L, epsilon, lights...).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .settings import TRACERS, RenderSettings

if TYPE_CHECKING:
    from .scene import Scene


def frame_uniforms(scene: Scene, opts: RenderSettings) -> dict[str, object]:
    """Uniform name -> value (numpy float32 arrays, Python ints)."""
    right, up, forward = scene.camera.basis()
    lights = scene.lights
    pos = np.zeros((max(len(lights), 1), 4), np.float32)
    col = np.zeros((max(len(lights), 1), 3), np.float32)
    for i, light in enumerate(lights):
        if light.position is not None:
            pos[i] = (*light.position, 1.0)
        else:
            pos[i] = (*light.direction, 0.0)
        col[i] = np.asarray(light.color) * light.intensity
    f32 = np.float32
    return {
        "sdc_resolution": np.array([opts.width, opts.height], f32),
        "sdc_cam_pos": np.asarray(scene.camera.eye, f32),
        "sdc_cam_right": right.astype(f32),
        "sdc_cam_up": up.astype(f32),
        "sdc_cam_forward": forward.astype(f32),
        "sdc_inv_lipschitz": f32(1.0 / scene.program.lipschitz),
        "sdc_epsilon": f32(opts.epsilon),
        "sdc_max_distance": f32(opts.max_distance),
        "sdc_max_steps": int(opts.max_steps),
        "sdc_shadow_steps": int(opts.shadow_steps),
        "sdc_ao_samples": int(opts.ao_samples),
        "sdc_ambient": f32(opts.ambient),
        "sdc_default_color": np.asarray(opts.default_color, f32),
        "sdc_bg_top": np.asarray(scene.background.top, f32),
        "sdc_bg_bottom": np.asarray(scene.background.bottom, f32),
        "sdc_light_pos": pos,
        "sdc_light_color": col,
        "sdc_tracer": TRACERS.index(opts.tracer),
        "sdc_relaxation": f32(opts.relaxation),
        "sdc_march_step": f32(opts.march_step),
        "sdc_refine_steps": int(opts.refine_steps),
        "sdc_growth": f32(opts.growth),
        **_box(scene, opts),
        "sdc_p": scene.program.values.astype(f32),
    }


def _box(scene: Scene, opts: RenderSettings) -> dict[str, np.ndarray]:
    """The scene's bounding box for the segment tracer's clip, grown by the
    width of the hit band at the farthest distance; unbounded sides are put
    beyond anything a ray reaches."""
    lo, hi = (np.asarray(b, np.float64) for b in scene.program.bounds)
    eye = np.asarray(scene.camera.eye, np.float64)
    reach = 2.0 * opts.max_distance + 1.0
    margin = opts.epsilon * opts.max_distance
    lo = np.where(np.isfinite(lo), lo - margin, eye - reach)
    hi = np.where(np.isfinite(hi), hi + margin, eye + reach)
    return {"sdc_box_lo": lo.astype(np.float32), "sdc_box_hi": hi.astype(np.float32)}


def images(color: np.ndarray, geom: np.ndarray, stats: np.ndarray) -> dict[str, np.ndarray]:
    """The AOV dict from the three output layers (rows top to bottom)."""
    hit = color[..., 3] > 0.5
    depth = np.where(hit, geom[..., 3], np.inf).astype(np.float32)
    normal = np.where(hit[..., None], geom[..., :3], 0.0).astype(np.float32)
    return {"color": np.clip(color[..., :3], 0, 1), "depth": depth, "normal": normal,
            "steps": stats[..., 0].astype(np.int32), "evals": stats[..., 1].astype(np.int32),
            "hit": hit, "t": stats[..., 2].astype(np.float32)}
