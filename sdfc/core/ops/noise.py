"""Gradient noise with an integer hash, identical in GLSL (shaders/noise.glsl)
and numpy to float32 rounding, its fBm, and their bounds.

The lattice hash works on 32-bit unsigned integers in both languages (no
sin-based hashing, whose results differ between drivers).  Each lattice point
gets one of the 12 cube-edge gradients; values are blended with the quintic
fade.  ``NOISE_SLOPE`` bounds |grad n| over every possible assignment of
gradients (the maximum over a fine grid of the cell, for the worst choice at
each corner, is 3.75; 3.8 leaves room for the grid), ``NOISE_MAX`` bounds |n|
(1.036 on the same grid).
"""

from __future__ import annotations

import numpy as np

from ..params import Param

NOISE_SLOPE = 3.8
NOISE_MAX = 1.05
MAX_OCTAVES = 12

_U32 = np.uint32

GRADIENTS = np.array(
    [(u, v, 0) for v in (1, -1) for u in (1, -1)]
    + [(u, 0, v) for v in (1, -1) for u in (1, -1)]
    + [(0, u, v) for v in (1, -1) for u in (1, -1)], dtype=np.float32)


def np_hash(c: np.ndarray, seed) -> np.ndarray:
    """32-bit hash of integer lattice points (N, 3) uint32 and a seed."""
    with np.errstate(over="ignore"):
        h = _U32(seed) * _U32(747796405) + _U32(2891336453)
        h = h ^ (c[..., 0] * _U32(1597334677))
        h = (h ^ (h >> _U32(16))) * _U32(2246822519)
        h = h ^ (c[..., 1] * _U32(3812015801))
        h = (h ^ (h >> _U32(13))) * _U32(3266489917)
        h = h ^ (c[..., 2] * _U32(2798796415))
        h = (h ^ (h >> _U32(16))) * _U32(2246822519)
        h = h ^ (h >> _U32(13))
    return h


def _gradient(h: np.ndarray) -> np.ndarray:
    k = h % _U32(12)
    u = np.where((k & _U32(1)) == 0, 1.0, -1.0).astype(np.float32)
    v = np.where((k & _U32(2)) == 0, 1.0, -1.0).astype(np.float32)
    pair = k >> _U32(2)
    zero = np.zeros_like(u)
    return np.where((pair == 0)[..., None], np.stack([u, v, zero], -1),
                    np.where((pair == 1)[..., None], np.stack([u, zero, v], -1),
                             np.stack([zero, u, v], -1)))


def np_noise(p: np.ndarray, seed) -> np.ndarray:
    """Gradient noise in about [-1, 1] at points p (float32 or float64)."""
    i = np.floor(p)
    f = p - i
    c = i.astype(np.int32).view(np.uint32)
    w = f * f * f * (f * (f * 6 - 15) + 10)

    def corner(dx: int, dy: int, dz: int) -> np.ndarray:
        off = np.array([dx, dy, dz])
        g = _gradient(np_hash(c + off.astype(np.uint32), seed)).astype(p.dtype)
        return np.sum(g * (f - off.astype(p.dtype)), -1)

    def mix(a, b, t):  # GLSL's mix, operation for operation
        return a * (1 - t) + b * t

    wx, wy, wz = w[..., 0], w[..., 1], w[..., 2]
    x00 = mix(corner(0, 0, 0), corner(1, 0, 0), wx)
    x10 = mix(corner(0, 1, 0), corner(1, 1, 0), wx)
    x01 = mix(corner(0, 0, 1), corner(1, 0, 1), wx)
    x11 = mix(corner(0, 1, 1), corner(1, 1, 1), wx)
    return mix(mix(x00, x10, wy), mix(x01, x11, wy), wz)


def np_fbm(p: np.ndarray, octaves, lacunarity, gain, seed) -> np.ndarray:
    """Sum of ``octaves`` noise octaves: gain^o n(lacunarity^o p, seed + o)."""
    total = np.zeros(p.shape[:-1], dtype=p.dtype)
    amp = p.dtype.type(1.0)
    q = p
    for o in range(int(octaves)):
        total = total + amp * np_noise(q, int(seed) + o)
        amp = amp * p.dtype.type(gain)
        q = q * p.dtype.type(lacunarity)
    return total


def np_region(p, centre, radius, size, falloff, shape):
    """Weight of a region-limited deformation: 1 within the region (a sphere of
    radius about centre, shape 0, or a box of size about centre, shape 1), fading
    to 0 over falloff beyond it (smoothstep); 1 everywhere when falloff is 0."""
    if falloff <= 0:
        return np.ones(p.shape[:-1], p.dtype)
    q = p - np.asarray(centre, p.dtype)
    if shape < 0.5:
        d = np.sqrt(np.sum(q * q, -1)) - radius
    else:
        e = np.abs(q) - np.asarray(size, p.dtype) / 2
        d = np.sqrt(np.sum(np.maximum(e, 0) ** 2, -1)) + np.minimum(np.max(e, -1), 0)
    t = np.clip(d / falloff, 0, 1)
    return 1 - t * t * (3 - 2 * t)


# ---------------------------------------------------------------- parameters and bounds

REGIONS = ("sphere", "box")

NOISE_PARAMS = (
    Param("amplitude", "float", "amplitude a of the noise", minimum=0.0),
    Param("frequency", "float", "frequency of the first octave", 1.0, minimum=0.0,
          exclusive=True),
    Param("octaves", "int", "number of octaves", 1, minimum=1, maximum=MAX_OCTAVES),
    Param("lacunarity", "float", "frequency factor between octaves", 2.0, minimum=0.0,
          exclusive=True),
    Param("gain", "float", "amplitude factor between octaves", 0.5, minimum=0.0),
    Param("seed", "int", "noise seed", 0, minimum=0, maximum=2 ** 24),
    Param("region", "enum", "shape of the region the deformation is limited to",
          "sphere", choices=REGIONS),
    Param("centre", "vec3", "centre of the region", (0.0, 0.0, 0.0)),
    Param("radius", "float", "sphere region: radius of full effect about the centre", 0.0,
          minimum=0.0),
    Param("size", "vec3", "box region: full edge lengths of full effect", (0.0, 0.0, 0.0),
          minimum=0.0),
    Param("falloff", "float", "width over which the effect fades out beyond radius "
          "(0: no region, the deformation applies everywhere)", 0.0, minimum=0.0),
)


def noise_args(p: dict, kids=()) -> tuple:
    return (p["amplitude"], p["frequency"], float(p["octaves"]), p["lacunarity"], p["gain"],
            float(p["seed"]), p["centre"], p["radius"], p["size"], p["falloff"],
            float(REGIONS.index(p["region"])))


def everywhere(p: dict) -> bool:
    """Whether the deformation has no region (falloff 0: its weight is 1 everywhere)."""
    return p["falloff"] == 0


def noise_args_everywhere(p: dict, kids=()) -> tuple:
    """The arguments of a noise row's lean helper: the fBm's alone (amplitude to seed)."""
    return noise_args(p)[:6]


def still(p: dict) -> int | None:
    """The identity rule of the noise rows: with amplitude 0 the noise moves
    nothing (a * m * n is 0 for the finite n and m in [0, 1]), so the node is its child."""
    return 0 if p["amplitude"] == 0 else None


def fbm_max(p: dict) -> float:
    """Bound of |fBm|."""
    return NOISE_MAX * sum(p["gain"] ** o for o in range(p["octaves"]))


def fbm_slope(p: dict, with_region: bool) -> float:
    """Bound of |grad (m fBm(f p))| per unit amplitude: the noise's slope summed over
    octaves, plus the region weight's slope times |fBm| when a region is set."""
    slope = NOISE_SLOPE * sum(p["gain"] ** o * p["frequency"] * p["lacunarity"] ** o
                              for o in range(p["octaves"]))
    if with_region and p["falloff"] > 0:
        slope += fbm_max(p) * 1.5 / p["falloff"]
    return slope
