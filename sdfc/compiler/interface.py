"""The values of the tracer's uniforms for one frame, the sub-pixel pattern
of supersampling and the images read back from the tracer's outputs; the
``Frame`` those are computed from.

Both the GL runner and the numpy reference read these, so the two trace with
exactly the same numbers (camera basis, 1/L, epsilon, lights, sub-pixel
offsets...) and assemble their images the same way.
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Callable, Sequence
from functools import cache
from typing import Any

import numpy as np
from msgspec import Struct, structs

from ..core.errors import SceneError, TracerWarning
from ..core.ir import Program
from ..core.nodes import Node
from ..core.shading import GAMMA
from ..frontend.settings import SHADINGS, TRACERS, Background, Camera, Light, RenderSettings
from .accel import build as accel
from .linearize import linearize
from .lower import lower


class Frame(Struct, frozen=True):
    """What the stages after the compiler read of a scene: the tree, its compiled
    program and how it is viewed.  ``sdfc.Scene.frame`` makes one; the runners
    and exports take it instead of the ``Scene`` facade."""

    root: Node
    program: Program
    camera: Camera
    lights: tuple[Light, ...]
    background: Background
    settings: RenderSettings
    source: str | None = None
    animated: frozenset[bytes] = frozenset()  # nodes whose numbers move (see fold.py)

    @property
    def lipschitz(self) -> float:
        return self.program.lipschitz

    @property
    def exact(self) -> bool:
        return self.program.exact

    def replace(self, **changes: Any) -> Frame:
        """A copy with some fields changed, compiled again if the ``accel`` setting changes."""
        out = structs.replace(self, **changes)
        if "program" not in changes and out.settings.accel != self.settings.accel:
            out = structs.replace(out, program=compile_program(out.root, out.settings.accel,
                                                                   out.source, out.animated))
        return out


def compile_program(root: Node, accel_strategy: str = "auto", source: str | None = None,
                    animated: frozenset[bytes] = frozenset()) -> Program:
    """The lowered, linearized ``root``, large unions accelerated as
    ``accel_strategy`` says; errors name ``source`` (the scene file); no
    constant of the ``animated`` nodes is folded."""
    try:
        return linearize(lower(root, animated), accel_strategy)
    except SceneError as exc:
        if source and not exc.source:
            raise exc.with_source(source) from None
        raise


def frame_uniforms(scene: Frame, opts: RenderSettings, curvature: bool = False,
                   offset: Sequence[float] = (0.0, 0.0)) -> dict[str, object]:
    """Uniform name -> value (numpy float32 arrays, Python ints).

    ``curvature``: compute the mean and Gaussian curvature at the hits (always
    done with ``opts.shading == "curvature"``); ``offset``: where the rays go
    through each pixel, in pixels from its centre."""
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
        **frame_modes(opts, curvature),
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
        "sdc_relaxation": f32(opts.relaxation),
        "sdc_march_step": f32(opts.march_step),
        "sdc_refine_steps": int(opts.refine_steps),
        "sdc_growth": f32(opts.growth),
        "sdc_max_segment": f32(_max_segment(scene, opts)),
        **_box(scene, opts),
        "sdc_hessian_step": f32(opts.curvature_step if wants_curvature(opts, curvature)
                                else 0.0),
        "sdc_curvature_scale": f32(opts.curvature_scale),
        "sdc_subpixel": np.asarray(offset, f32).reshape(2),
        "sdc_p": scene.program.values.astype(f32),
    }


def frame_modes(opts: RenderSettings, curvature: bool = False) -> dict[str, object]:
    """The tracer inputs that choose code paths (``glsl.MODE_INPUTS``):
    constants of the compiled shader, so a change of them compiles another."""
    return {"sdc_tracer": TRACERS.index(opts.tracer),
            "sdc_shading": SHADINGS.index(opts.shading),
            "sdc_curvature": wants_curvature(opts, curvature)}


def _max_segment(scene: Frame, opts: RenderSettings) -> float:
    """The segment tracer's longest candidate: a few cells of a blend grid,
    whose local bound walks at most accel.DDA_CELLS cells (else unbounded)."""
    cells = [g.cell for g in scene.program.groups if isinstance(g, accel.BlendGroup)]
    return accel.SEGMENT_CELLS * min(cells) if cells else 4.0 * opts.max_distance


def _box(scene: Frame, opts: RenderSettings) -> dict[str, np.ndarray]:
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


def wants_curvature(opts: RenderSettings, curvature: bool = False) -> bool:
    """Whether the tracer computes curvature: asked for, or the shading needs it."""
    return curvature or opts.shading == "curvature"


# The images of a render made from its geometry layer (see ``images``).
GEOMETRY_IMAGES = ("depth", "normal", "t")


def images(color: np.ndarray, geom: np.ndarray | None, stats: np.ndarray,
           curvature: bool = False) -> dict[str, np.ndarray]:
    """The AOV dict from the three output layers (rows top to bottom): colour
    (rgb, a = hit), geometry (normal, ray distance where tracing stopped) and
    statistics (steps, evaluations, mean and Gaussian curvature).  With
    ``curvature`` it holds ``mean_curvature`` and ``gauss_curvature`` too (NaN
    on misses); without ``geom`` (None: not read back) it has no ``depth``,
    ``normal`` or ``t``."""
    hit = color[..., 3] > 0.5
    evals = stats[..., 1]
    cut = int(np.count_nonzero(evals < 0))  # the tracer negates them (see trace.frag)
    if cut:
        warnings.warn(TracerWarning(
            f"the GL driver stopped the tracing loop early on {cut} of {evals.size} pixels; "
            f"they may be wrong (lower max_steps, or use the sphere or segment tracer)"),
            stacklevel=3)
    out = {"color": np.clip(color[..., :3], 0, 1),
           "steps": stats[..., 0].astype(np.int32), "evals": np.abs(evals).astype(np.int32),
           "hit": hit}
    if geom is not None:
        t = geom[..., 3].astype(np.float32)
        out["depth"] = np.where(hit, t, np.inf).astype(np.float32)
        out["normal"] = np.where(hit[..., None], geom[..., :3], 0.0).astype(np.float32)
        out["t"] = t
    if curvature:
        out["mean_curvature"] = np.where(hit, stats[..., 2], np.nan).astype(np.float32)
        out["gauss_curvature"] = np.where(hit, stats[..., 3], np.nan).astype(np.float32)
    return out


@cache
def subpixel_offsets(n: int) -> tuple[tuple[float, float], ...]:
    """The ``n`` sub-pixel positions of supersampling, in pixels from the pixel
    centre (x right, y up), sorted by x: one in each column and each row of an
    n x n grid of cells over the pixel (n-rooks), at the cells' centres.

    For n = m^2 the cells (a m + b, b m + m - 1 - a), a square m x m lattice
    turned by atan(1/m) (n = 4: the rotated-grid pattern, (+-1/8, +-3/8) and
    (+-3/8, -+1/8)); otherwise, up to 8, the n-rooks arrangement whose closest
    two positions are farthest apart (the pattern repeats in every pixel, so
    across pixel borders too; the first such permutation); beyond 8 the
    lattice (i, g i mod n) with the g prime to n that spreads them most."""
    if n < 1:
        raise ValueError(f"supersampling needs at least 1 sample, got {n}")
    m = math.isqrt(n)
    if m * m == n:
        cells = [(a * m + b, b * m + (m - 1 - a)) for a in range(m) for b in range(m)]
    elif n <= 8:
        perms = np.array(list(itertools.permutations(range(n))))
        cells = [(i, int(y)) for i, y in enumerate(perms[np.argmax(_spread(perms, n))])]
    else:
        gs = [g for g in range(1, n) if math.gcd(g, n) == 1]
        lattices = np.array([[g * i % n for i in range(n)] for g in gs])
        g = gs[int(np.argmax(_spread(lattices, n)))]
        cells = [(i, g * i % n) for i in range(n)]
    return tuple(((x + 0.5) / n - 0.5, (y + 0.5) / n - 0.5) for x, y in sorted(cells))


def _spread(rows: np.ndarray, n: int) -> np.ndarray:
    """For each row (the y cell of x = 0..n-1): the squared distance of its two
    closest positions, the pattern repeated in every pixel."""
    i, j = np.triu_indices(n, 1)
    dx = (j - i)[None, :]
    dy = np.abs(rows[:, i] - rows[:, j])
    return np.min(np.minimum(dx, n - dx) ** 2 + np.minimum(dy, n - dy) ** 2, axis=1)


def average_colors(colors: Sequence[np.ndarray]) -> np.ndarray:
    """The mean of gamma-encoded (H, W, 3) colours taken in linear light:
    (sum c^2.2 / n)^(1/2.2), float32."""
    acc = np.zeros(colors[0].shape, np.float64)
    for c in colors:
        acc += np.clip(c, 0.0, 1.0).astype(np.float64) ** GAMMA
    return ((acc / len(colors)) ** (1.0 / GAMMA)).astype(np.float32)


def supersample(trace: Callable[[tuple[float, float], bool], dict[str, np.ndarray]],
                opts: RenderSettings) -> dict[str, np.ndarray]:
    """A frame of ``opts.samples`` passes: ``trace(offset, geometry)`` renders
    the whole image with the rays moved by ``offset`` pixels (``geometry``
    False: its depth, normal and t may be left out).  Every image but the
    colour comes from the pass through the pixel centres; with more than one
    sample the colour is the linear-light mean of the ``subpixel_offsets``
    passes (which the centre pass then adds to: n + 1 passes), whose
    geometry is never used."""
    image = trace((0.0, 0.0), True)
    if opts.samples > 1:
        image["color"] = average_colors([trace(off, False)["color"]
                                         for off in subpixel_offsets(opts.samples)])
    return image
