"""The operation table: every node kind sdfc knows, declared once.

Each ``Op`` row holds everything that must agree about one kind of node: its
parameters, the name of its GLSL helper (in ``shaders/sdf.glsl``), its numpy
evaluation (the living definition of what it means), its Lipschitz rule, whether
its result is an exact distance, and its bounding-box rule.  The compiler, the
numpy reference, the scene-file schema, ``sdfc ops`` and the README table are
all generated from this table, and ``tests/test_ops.py`` walks every row.

Conventions: right-handed, Y up; f < 0 inside.  A distance value carries its
colour with it: an (N, 4) array (distance, r, g, b), colour -1 meaning "not
painted yet".  Transforms receive the inverse transform of the point.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .errors import SceneError
from .params import Param

Box = tuple[np.ndarray, np.ndarray]  # (lo, hi); components may be +-inf
INF_BOX: Box = (np.full(3, -np.inf), np.full(3, np.inf))


@dataclass(frozen=True)
class Op:
    """One row of the operation table."""

    name: str
    category: str  # "primitive" | "combinator" | "transform"
    doc: str
    params: tuple[Param, ...]
    min_children: int = 0
    max_children: int | None = 0
    glsl: str | None = None  # helper name in shaders/sdf.glsl
    numpy: Callable | None = None  # same signature as the GLSL helper
    # Shader arguments (floats or 3-tuples) from the node's parameter dict.
    prepare: Callable[[dict], tuple] | None = None
    # Lipschitz bound from params and the children's bounds.
    lipschitz: Callable[[dict, Sequence[float]], float] = lambda p, ls: max(ls, default=1.0)
    # Exact distance (True) or only a bound (False), from the children's flags.
    exact: Callable[[dict, Sequence[bool]], bool] = lambda p, ex: all(ex)
    # Axis-aligned bounding box in the node's own space.
    bounds: Callable[[dict, Sequence[Box]], Box] = lambda p, bs: INF_BOX
    # Transforms only: forward 4x4 matrix and the factor applied to the distance.
    affine: Callable[[dict], tuple[np.ndarray, float]] | None = None
    # Cross-parameter checks; returns (param name, expected) on failure.
    check: Callable[[dict], tuple[str, str] | None] = lambda p: None
    exact_doc: str = "exact"
    lipschitz_doc: str = "1"
    param_index: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "param_index", {p.name: p for p in self.params})

    def shader_args(self, params: dict) -> tuple:
        if self.prepare is not None:
            return self.prepare(params)
        return tuple(params[p.name] for p in self.params)

    def validate(self, params: dict, path: str) -> None:
        problem = self.check(params)
        if problem is not None:
            name, expected = problem
            raise SceneError(f"{path}/{name}", expected, params[name])

    def arity_text(self) -> str:
        if self.max_children == 0:
            return "none"
        if self.max_children is None:
            return f"{self.min_children} or more"
        if self.min_children == self.max_children:
            return str(self.min_children)
        return f"{self.min_children} to {self.max_children}"


# ---------------------------------------------------------------- helpers

def _length(v: np.ndarray) -> np.ndarray:
    return np.sqrt(np.sum(v * v, axis=-1))


def _f(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float32) if np.ndim(x) else x


def _box(half) -> Box:
    h = np.asarray(half, dtype=np.float64)
    return (-h, h.copy())


def _hull(boxes: Sequence[Box]) -> Box:
    return (np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0))


def _meet(boxes: Sequence[Box]) -> Box:
    return (np.max([b[0] for b in boxes], axis=0), np.min([b[1] for b in boxes], axis=0))


def _leaf(d: np.ndarray) -> np.ndarray:
    out = np.full(d.shape + (4,), -1.0, dtype=d.dtype)
    out[..., 0] = d
    return out


def _pick(cond: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.where(cond[..., None], a, b)


def _rotation(axis: Sequence[float], degrees: float) -> np.ndarray:
    """Right-handed rotation by ``degrees`` about ``axis`` (the course's R_u)."""
    u = np.asarray(axis, dtype=np.float64)
    u = u / np.linalg.norm(u)
    a = math.radians(degrees)
    c, s = math.cos(a), math.sin(a)
    x, y, z = u
    r = np.array([
        [c + x * x * (1 - c), x * y * (1 - c) - z * s, x * z * (1 - c) + y * s],
        [y * x * (1 - c) + z * s, c + y * y * (1 - c), y * z * (1 - c) - x * s],
        [z * x * (1 - c) - y * s, z * y * (1 - c) + x * s, c + z * z * (1 - c)],
    ])
    m = np.eye(4)
    m[:3, :3] = r
    return m


# ---------------------------------------------------------------- numpy definitions
# Each mirrors the GLSL helper of the same name in shaders/sdf.glsl.

def np_sphere(p, radius):
    return _length(p) - radius


def np_box(p, half):
    q = np.abs(p) - _f(half)
    return np.minimum(np.max(q, axis=-1), 0) + _length(np.maximum(q, 0))


def np_rounded_box(p, half, radius):
    q = np.abs(p) - _f(half) + radius
    return np.minimum(np.max(q, axis=-1), 0) + _length(np.maximum(q, 0)) - radius


def np_torus(p, major, minor):
    q = np.stack([_length(p[..., [0, 2]]) - major, p[..., 1]], axis=-1)
    return _length(q) - minor


def np_capsule(p, a, b, radius):
    pa = p - _f(a)
    ba = _f(b) - _f(a)
    h = np.clip(np.sum(pa * ba, axis=-1) / max(float(np.dot(ba, ba)), 1e-20), 0, 1)
    return _length(pa - ba * h[..., None]) - radius


def np_cylinder(p, radius, half_height):
    d = np.abs(np.stack([_length(p[..., [0, 2]]), p[..., 1]], axis=-1))
    d = d - np.asarray([radius, half_height], dtype=p.dtype)
    return np.minimum(np.maximum(d[..., 0], d[..., 1]), 0) + _length(np.maximum(d, 0))


def np_plane(p, normal, offset):
    return np.sum(p * _f(normal), axis=-1) - offset


def np_disc(p, radius, half_thickness):
    q = np.stack([np.maximum(_length(p[..., [0, 2]]) - radius, 0), p[..., 1]], axis=-1)
    return _length(q) - half_thickness


def np_union(a, b):
    return _pick(a[..., 0] < b[..., 0], a, b)


def np_intersection(a, b):
    return _pick(a[..., 0] > b[..., 0], a, b)


def np_difference(a, b):
    nb = b.copy()
    nb[..., 0] = -b[..., 0]
    return _pick(nb[..., 0] > a[..., 0], nb, a)


# ---------------------------------------------------------------- the table

def _radius(doc: str = "radius", exclusive: bool = True) -> Param:
    return Param("radius", "float", doc, minimum=0.0, exclusive=exclusive)


def _size(doc: str) -> Param:
    return Param("size", "vec3", doc, minimum=0.0, exclusive=True)


def _rounded_box_check(p: dict):
    if 2 * p["radius"] > min(p["size"]):
        return "radius", f"a number <= half the smallest size ({min(p['size']) / 2:g})"
    return None


def _capsule_bounds(p: dict, _):
    a, b, r = np.asarray(p["a"]), np.asarray(p["b"]), p["radius"]
    return (np.minimum(a, b) - r, np.maximum(a, b) + r)


def _translate(p: dict):
    m = np.eye(4)
    m[:3, 3] = p["offset"]
    return m, 1.0


def _scale(p: dict):
    s = p["factor"]
    m = np.diag([s, s, s, 1.0])
    return m, s


def _axis_rotation(axis):
    return lambda p: (_rotation(axis, p["angle"]), 1.0)


ANGLE = Param("angle", "float", "angle in degrees, right-handed about the axis")

_PRIMITIVE = dict(category="primitive")
_COMBINATOR = dict(category="combinator", min_children=2, max_children=None)
_TRANSFORM = dict(category="transform", min_children=1, max_children=1)

OPS: tuple[Op, ...] = (
    Op("sphere", doc="sphere centred at the origin", params=(_radius(),),
       glsl="sdc_sphere", numpy=np_sphere,
       bounds=lambda p, _: _box([p["radius"]] * 3), **_PRIMITIVE),
    Op("box", doc="box centred at the origin; size is the full edge lengths",
       params=(_size("full edge lengths along x, y, z"),),
       glsl="sdc_box", numpy=np_box,
       prepare=lambda p: (tuple(s / 2 for s in p["size"]),),
       bounds=lambda p, _: _box(np.asarray(p["size"]) / 2), **_PRIMITIVE),
    Op("rounded_box", doc="box of overall size `size` whose edges are rounded inward by `radius`",
       params=(_size("overall edge lengths along x, y, z"),
               _radius("rounding radius, at most half the smallest size", exclusive=False)),
       glsl="sdc_rounded_box", numpy=np_rounded_box,
       prepare=lambda p: (tuple(s / 2 for s in p["size"]), p["radius"]),
       bounds=lambda p, _: _box(np.asarray(p["size"]) / 2), check=_rounded_box_check,
       **_PRIMITIVE),
    Op("torus", doc="ring in the XZ plane around the Y axis",
       params=(Param("major_radius", "float", "radius of the ring's centre line",
                     minimum=0.0, exclusive=True),
               Param("minor_radius", "float", "radius of the tube", minimum=0.0,
                     exclusive=True)),
       glsl="sdc_torus", numpy=np_torus,
       bounds=lambda p, _: _box([p["major_radius"] + p["minor_radius"], p["minor_radius"],
                                 p["major_radius"] + p["minor_radius"]]), **_PRIMITIVE),
    Op("capsule", doc="segment from a to b swept by a sphere",
       params=(Param("a", "vec3", "first end of the segment"),
               Param("b", "vec3", "second end of the segment"),
               _radius()),
       glsl="sdc_capsule", numpy=np_capsule, bounds=_capsule_bounds, **_PRIMITIVE),
    Op("cylinder", doc="capped cylinder along Y, centred; height is the full length",
       params=(_radius(),
               Param("height", "float", "full length along Y", minimum=0.0, exclusive=True)),
       glsl="sdc_cylinder", numpy=np_cylinder,
       prepare=lambda p: (p["radius"], p["height"] / 2),
       bounds=lambda p, _: _box([p["radius"], p["height"] / 2, p["radius"]]), **_PRIMITIVE),
    Op("plane", doc="half-space dot(p, n) - offset <= 0 (n is normalised)",
       params=(Param("normal", "vec3", "outward normal (normalised by sdfc)", nonzero=True),
               Param("offset", "float", "signed distance of the plane from the origin", 0.0)),
       glsl="sdc_plane", numpy=np_plane,
       prepare=lambda p: (tuple(np.asarray(p["normal"]) / np.linalg.norm(p["normal"])),
                          p["offset"]),
       **_PRIMITIVE),
    Op("disc", doc="flat disc of `radius` in XZ swept by a sphere of diameter `thickness`",
       params=(_radius(),
               Param("thickness", "float", "full thickness (the sweeping sphere's diameter)",
                     minimum=0.0, exclusive=True)),
       glsl="sdc_disc", numpy=np_disc,
       prepare=lambda p: (p["radius"], p["thickness"] / 2),
       bounds=lambda p, _: _box([p["radius"] + p["thickness"] / 2, p["thickness"] / 2,
                                 p["radius"] + p["thickness"] / 2]), **_PRIMITIVE),
    Op("union", doc="min of the children; keeps the nearest child's colour", params=(),
       glsl="sdc_union", numpy=np_union, bounds=lambda p, bs: _hull(bs),
       exact_doc="exact outside if the children are", lipschitz_doc="max of children",
       **_COMBINATOR),
    Op("intersection", doc="max of the children", params=(),
       glsl="sdc_intersection", numpy=np_intersection, bounds=lambda p, bs: _meet(bs),
       exact=lambda p, ex: False, exact_doc="bound", lipschitz_doc="max of children",
       **_COMBINATOR),
    Op("difference", doc="first child minus the others: max(a, -b)", params=(),
       glsl="sdc_difference", numpy=np_difference, bounds=lambda p, bs: bs[0],
       exact=lambda p, ex: False, exact_doc="bound", lipschitz_doc="max of children",
       **_COMBINATOR),
    Op("translate", doc="moves the child by offset", params=(
        Param("offset", "vec3", "translation"),), affine=_translate,
       exact_doc="as the child", lipschitz_doc="as the child", **_TRANSFORM),
    Op("rotate", doc="rotates the child by angle degrees about axis", params=(
        Param("axis", "vec3", "rotation axis (normalised by sdfc)", nonzero=True),
        ANGLE), affine=lambda p: (_rotation(p["axis"], p["angle"]), 1.0),
       exact_doc="as the child", lipschitz_doc="as the child", **_TRANSFORM),
    *(Op(f"rotate_{a}", doc=f"rotates the child by angle degrees about the {a.upper()} axis",
         params=(ANGLE,), affine=_axis_rotation(v),
         exact_doc="as the child", lipschitz_doc="as the child", **_TRANSFORM)
      for a, v in (("x", (1, 0, 0)), ("y", (0, 1, 0)), ("z", (0, 0, 1)))),
    Op("scale", doc="uniform scale s * f(p / s)", params=(
        Param("factor", "float", "scale factor", minimum=0.0, exclusive=True),),
       affine=_scale, exact_doc="as the child", lipschitz_doc="as the child", **_TRANSFORM),
)

OPS_BY_NAME: dict[str, Op] = {op.name: op for op in OPS}

# Parameters every node accepts, whatever its op.
COLOR = Param("color", "color", "RGB colour in [0, 1] of the surfaces below this node "
              "that have none of their own", None)


def get(name: str) -> Op:
    """The row of the operation called ``name`` (KeyError if none)."""
    return OPS_BY_NAME[name]
