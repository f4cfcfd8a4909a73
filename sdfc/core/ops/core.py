"""The ``Op`` row type of the operation table and helpers shared by its rows.

Categories, and the GLSL helper signature each implies (numpy twins have the
same signature, on arrays):

- ``primitive``:  ``float h(vec3 p, args...)``          a distance
- ``combinator``: ``vec4 h(vec4 a, vec4 b, args...)``   folded over 2+ children
- ``modifier``:   ``vec4 h(vec4 d, vec3 p, args...)``   one child's distance reshaped
- ``transform``:  affine; fused by the compiler into one matrix or offset
- ``warp``:       ``vec3 h(vec3 p, args...)``           the point given to the child,
                  then optionally ``float post(vec3 p, args...)`` combined with the
                  child's distance by max (a lower bound outside the warp's region)
                  or min (a bound on copies in other cells)
- ``field``:      ``float h(vec3 p, args...)``          a blob's field value, only
                  under ``blend``
- ``blend``:      ``vec4 h(float sum, args...)``        the sum of its fields to a distance

Local Lipschitz bounds along a segment (segment tracing): a row may give a
``local`` rule, a helper bounding |d . grad f| over the segment a + u d,
0 <= u <= len, from the segment and its own arguments:

- ``primitive``: ``float h(vec3 a, vec3 d, float len, args...)``
- ``field``:     ``vec2 h(vec3 a, vec3 d, float len, args...)``: the field's slope
                 bound, 0 where the segment misses its support, and the support
                 distance at a
- ``blend``:     ``float h(vec2 total, vec3 d, float len, args...)``

Every other node composes its children's local bounds by its category (see
sdfc/compiler/segment.py): combinators take the max, modifiers add their own slope,
transforms map the segment, and a subtree with no local rule anywhere in it
uses its global bound times |d|.

Analytic gradients on the CPU (sdfc/cpu/gradient.py): a row may give a
``gradient`` rule, a numpy function on the same arguments as its numpy twin
(the helper's numbers last), giving the local derivatives that the forward
pass over the SSA lines chains together:

- ``primitive``:  ``(N, 3) g(p, args...)``           grad of the distance at p
- ``combinator``: ``((N,), (N,)) g(a, b, args...)``  d/da and d/db of the
                  result's distance (a, b: the children's vec4 values); the
                  gradient is wa grad a + wb grad b
- ``modifier``:   ``((N,), (N, 3) | None) g(d, p, args...)``  d/dd and the
                  explicit d/dp of the result's distance
- ``warp``:       ``(N, 3, 3) g(p, args...)``        the Jacobian dq/dp of the
                  point q given to the child (a warp with ``post`` has none)
- ``transform``:  ``(N, 3, 3) g(p, args...)``        the same Jacobian, on the
                  helper arguments of the lowered form (the offset of
                  ``translate``, the inverse's three rows of ``affine``); the
                  lowered distance factor multiplies the gradient
- ``field``, ``blend``: none yet

A node whose row has no rule makes ``analytic_gradient`` refuse the scene.

A modifier or warp row with no gradient or local rule may give a ``lean``
form: a cheaper helper (and numpy twin, with its own ``prepare``) that computes
exactly the row's field at the parameters its ``when`` accepts, such as a
displacement with no region (the region's weight is 1 there).  Constant folding
picks it (sdfc/compiler/fold.py), so a node whose numbers move keeps the full
helper.

``prepare`` turns a node's parameters (and what the compiler knows of its
children) into the helper's numeric arguments; ``expand`` rewrites a node into
other rows (a pyramid into half-spaces), described as nested ``(op, params,
children)`` tuples that ``sdfc.core.nodes.build`` turns into nodes; rules
raise ``SceneError`` with the parameter name as path, which the compiler re-roots at the node.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..errors import SceneError
from ..params import Param

Box = tuple[np.ndarray, np.ndarray]  # (lo, hi); components may be +-inf
INF_BOX: Box = (np.full(3, -np.inf), np.full(3, np.inf))

CATEGORIES = ("primitive", "combinator", "modifier", "transform", "warp", "field", "blend")


class Info(Protocol):
    """What the compiler knows of a child when applying a rule."""

    lipschitz: float
    exact: bool
    bounds: Box


@dataclass(frozen=True)
class Post:
    """A warp's second helper, combined with the child's distance by ``mode``."""

    glsl: str
    numpy: Callable
    mode: str  # "max" | "min"


def _max_lipschitz(p: dict, kids: Sequence[Info]) -> float:
    return max((k.lipschitz for k in kids), default=1.0)


def _all_exact(p: dict, kids: Sequence[Info]) -> bool:
    return all(k.exact for k in kids)


@dataclass(frozen=True)
class Local:
    """A row's local bound along a segment: GLSL helper and numpy twin."""

    glsl: str
    numpy: Callable


@dataclass(frozen=True)
class Lean:
    """A row's cheaper helper, the same field where ``when`` holds for its parameters."""

    when: Callable[[dict], bool]
    glsl: str
    numpy: Callable
    prepare: Callable[[dict, Sequence[Info]], tuple]


@dataclass(frozen=True)
class Op:
    """One row of the operation table."""

    name: str
    category: str
    doc: str
    params: tuple[Param, ...]
    min_children: int = 0
    max_children: int | None = 0
    glsl: str | None = None
    numpy: Callable | None = None
    prepare: Callable[[dict, Sequence[Info]], tuple] | None = None
    lipschitz: Callable[[dict, Sequence[Info]], float] = _max_lipschitz
    exact: Callable[[dict, Sequence[Info]], bool] = _all_exact
    bounds: Callable[[dict, Sequence[Info]], Box] = lambda p, kids: INF_BOX
    affine: Callable[[dict], np.ndarray] | None = None  # transforms: forward 4x4 matrix
    scales: bool = False  # transforms that may scale: the distance gets a factor
    post: Post | None = None
    local: Local | None = None
    lean: Lean | None = None
    gradient: Callable | None = None  # analytic gradient rule (see the module docstring)
    expand: Callable[[dict, tuple], tuple] | None = None  # -> (op, params, children)
    check: Callable[[dict], tuple[str, str] | None] = lambda p: None
    # Constant folding (sdfc/compiler/fold.py): the index of the child whose field
    # this node's is, exactly, at these parameters (an offset by 0), else None.
    identity: Callable[[dict], int | None] | None = None
    # Combinators: "any" where a nested node of the same op anywhere among the
    # children may give it its children (an associative fold), "first" where a
    # first child of the same op and arguments may (the left fold linearize emits).
    flatten: str = ""
    exact_doc: str = "exact"
    lipschitz_doc: str = "1"
    param_index: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        assert self.category in CATEGORIES, self.category
        assert self.flatten in ("", "any", "first"), self.flatten
        # linearize takes a lean helper for modifiers and warps; acceleration
        # groups pack primitives and fields by row, and the gradient and local
        # rules read the full helper's arguments.
        assert self.lean is None or (self.category in ("modifier", "warp")
                                     and self.gradient is None and self.local is None), self.name
        object.__setattr__(self, "param_index", {p.name: p for p in self.params})

    def shader_args(self, params: dict, kids: Sequence[Info] = ()) -> tuple:
        """The helper's numeric arguments for a node with ``params``."""
        if self.prepare is not None:
            return self.prepare(params, kids)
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


# ---------------------------------------------------------------- shared helpers

# np.sum over a short last axis costs an inner-loop call per row (10-20x the
# arithmetic).  ``sum_last`` adds the columns instead, in the order np.sum does
# for fewer than 8 of them (its identity +0 first, then each column left to
# right), so every result is bit for bit np.sum's.


def sum_last(v: np.ndarray) -> np.ndarray:
    """np.sum(v, axis=-1), bit for bit."""
    k = v.shape[-1] if v.ndim else 0
    if not 2 <= k <= 4 or v.dtype.kind != "f":
        return np.sum(v, axis=-1)
    s = v[..., 0] + v[..., 1]  # = (+0 + v0) + v1: only the sign of 0 + -0 differs ...
    for i in range(2, k):
        s += v[..., i]
    s += 0  # ... and this makes an all-zero sum +0, as np.sum's
    return s


def max_last(v: np.ndarray) -> np.ndarray:
    """np.max(v, axis=-1) by columns; equal to it (NaN included) but for the
    sign of a zero, which callers using it must not depend on."""
    k = v.shape[-1] if v.ndim else 0
    if not 2 <= k <= 4 or v.dtype.kind != "f":
        return np.max(v, axis=-1)
    s = np.maximum(v[..., 0], v[..., 1])
    for i in range(2, k):
        np.maximum(s, v[..., i], out=s)
    return s


def minus_row(p: np.ndarray, v: np.ndarray) -> np.ndarray:
    """p - v for (N, k) p and a (k,) v, column by column: numpy broadcasts v
    with an inner loop of k elements per row, 2-3x slower.  The same single
    subtraction per element, so the same bits."""
    v = np.asarray(v)
    if p.ndim != 2 or v.shape != p.shape[1:] or np.result_type(p, v) != p.dtype:
        return p - v
    out = np.empty_like(p)
    for i in range(len(v)):
        np.subtract(p[:, i], v[i], out=out[:, i])
    return out


def length(v: np.ndarray) -> np.ndarray:
    return np.sqrt(sum_last(v * v))  # squares are >= +0: sum_last's zero rule is moot


def arr(x):
    """A vector argument as an array: as given when the reference passes one (in
    the dtype it runs in), float64 from Python tuples."""
    return x if isinstance(x, np.ndarray) else np.asarray(x, dtype=np.float64)


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return sum_last(a * b)


def clamp(x, lo, hi):
    return np.minimum(np.maximum(x, lo), hi)


def mix(a, b, t):
    return a * (1 - t) + b * t


def centred_box(half) -> Box:
    h = np.asarray(half, dtype=np.float64)
    return (-h, h.copy())


def hull(boxes: Sequence[Box]) -> Box:
    return (np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0))


def meet(boxes: Sequence[Box]) -> Box:
    return (np.max([b[0] for b in boxes], axis=0), np.min([b[1] for b in boxes], axis=0))


def grow(box: Box, r: float) -> Box:
    return (box[0] - r, box[1] + r)


def bounded(box: Box) -> bool:
    # The arrays' own all(): np.all's dispatch cost more than the test (lowering
    # asks once a transform node).
    return bool(np.isfinite(box[0]).all() and np.isfinite(box[1]).all())


def need_bounded(box: Box, what: str) -> None:
    if not bounded(box):
        raise SceneError("children", f"a bounded child for {what} (a plane has no bounds)",
                         show_got=False)


def corners(box: Box) -> np.ndarray:
    lo, hi = box
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                     for z in (lo[2], hi[2])])


def leaf(d: np.ndarray) -> np.ndarray:
    """A distance value with no colour yet (the numpy twin of sdc_leaf)."""
    out = np.full(d.shape + (4,), -1.0, dtype=d.dtype)
    out[..., 0] = d
    return out


def pick(cond: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row a where cond, else row b.  Rows of contiguous (N, k) arrays are
    chosen as whole k-float records (np.where broadcasting cond over the
    columns is ~3x slower); a byte copy, so the same bits either way."""
    if (a.ndim == 2 and a.shape == b.shape and a.dtype == b.dtype and cond.shape == a.shape[:1]
            and a.flags.c_contiguous and b.flags.c_contiguous):
        row = np.dtype((np.void, a.shape[1] * a.itemsize))
        return np.where(cond, a.view(row)[:, 0], b.view(row)[:, 0]).view(a.dtype).reshape(
            a.shape)
    return np.where(cond[..., None], a, b)


def with_distance(d: np.ndarray, x: np.ndarray) -> np.ndarray:
    out = d.copy()
    out[..., 0] = x
    return out


def rotation(axis: Sequence[float], degrees: float) -> np.ndarray:
    """Right-handed rotation by ``degrees`` about ``axis`` (the course's R_u), 4x4."""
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


def unit(v: Sequence[float]) -> tuple[float, float, float]:
    a = np.asarray(v, dtype=np.float64)
    return tuple(float(x) for x in a / np.linalg.norm(a))
