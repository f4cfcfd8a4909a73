"""The ``Op`` row type of the operation table and helpers shared by its rows.

Each row names its GLSL helper in ``shaders/``: the formula is written there
once, and its numpy evaluation and its derivative are translated from that text
(``sdfc.core.formulas``; ``Op.numpy`` and the ``numpy`` of ``Post``, ``Local`` and
``Lean`` look the translation up by the helper's name).  Categories, and the
GLSL helper signature each implies:

- ``primitive``:  ``float h(vec3 p, args...)``          a distance
- ``combinator``: ``vec4 h(vec4 a, vec4 b, args...)``   folded over 2+ children
                  (``vec4 h(vec4 a, vec4 b, vec3 p, args...)`` for a row with ``point``)
- ``modifier``:   ``vec4 h(vec4 d, vec3 p, args...)``   one child's distance reshaped
- ``transform``:  affine; fused by the compiler into one matrix or offset
- ``warp``:       ``vec3 h(vec3 p, args...)``           the point given to the child,
                  then optionally ``float post(vec3 p, args...)`` combined with the
                  child's distance by max (a lower bound outside the warp's region)
                  or min (a bound on copies in other cells)
- ``field``:      ``vec2 h(vec3 p, args...)``           a blob's field value and the
                  distance to its support, only under ``blend``
- ``blend``:      ``float h(vec2 sum, args...)``        the sum of its fields to a distance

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

Analytic gradients (sdfc/cpu/gradient.py) need nothing from a row: they run the
translated helpers on dual numbers.

A modifier or warp row with no local rule may give a ``lean`` form: a cheaper
helper that computes exactly the row's field at the parameters its ``when``
accepts, such as a displacement with no region (the region's weight is 1
there).  Constant folding picks it (sdfc/compiler/fold.py), so a node whose
numbers move keeps the full helper.

``prepare`` turns a node's parameters (and what the compiler knows of its
children) into the helper's numeric arguments; ``expand`` rewrites a node into
other rows (a pyramid into half-spaces), described as nested ``(op, params,
children)`` tuples that ``sdfc.core.nodes.build`` turns into nodes; rules
raise ``SceneError`` with the parameter name as path, which the compiler re-roots at the node.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Protocol

import numpy as np
from msgspec import Struct
from msgspec.structs import force_setattr

from ..errors import SceneError
from ..formulas import numpy_helpers
from ..params import Param

Box = tuple[np.ndarray, np.ndarray]  # (lo, hi); components may be +-inf
INF_BOX: Box = (np.full(3, -np.inf), np.full(3, np.inf))

CATEGORIES = ("primitive", "combinator", "modifier", "transform", "warp", "field", "blend")

# A node's dimension: 3 (a solid's field), 2 (a shape in the XY plane: its helper
# reads only p.xy, so its field is the same at every z) or AS_CHILDREN (the
# dimension of its children, which must all have the same).
AS_CHILDREN = "as children"


class Info(Protocol):
    """What the compiler knows of a child when applying a rule."""

    lipschitz: float
    exact: bool
    bounds: Box


def translated(glsl: str) -> Callable:
    """The numpy evaluation of the GLSL helper ``glsl`` (see ``sdfc.core.formulas``;
    the helper files are read on first use)."""
    return numpy_helpers()[glsl]


class Post(Struct, frozen=True):
    """A warp's second helper, combined with the child's distance by ``mode``."""

    glsl: str
    mode: str  # "max" | "min"

    @property
    def numpy(self) -> Callable:
        return translated(self.glsl)


def _max_lipschitz(p: dict, kids: Sequence[Info]) -> float:
    return max((k.lipschitz for k in kids), default=1.0)


def _all_exact(p: dict, kids: Sequence[Info]) -> bool:
    return all(k.exact for k in kids)


class Local(Struct, frozen=True):
    """A row's local bound along a segment: its GLSL helper."""

    glsl: str

    @property
    def numpy(self) -> Callable:
        return translated(self.glsl)


class Lean(Struct, frozen=True):
    """A row's cheaper helper, the same field where ``when`` holds for its parameters."""

    when: Callable[[dict], bool]
    glsl: str
    prepare: Callable[[dict, Sequence[Info]], tuple]

    @property
    def numpy(self) -> Callable:
        return translated(self.glsl)


class Op(Struct, frozen=True, eq=False):
    """One row of the operation table (each row is its own: rows compare by identity)."""

    name: str
    category: str
    doc: str
    params: tuple[Param, ...]
    min_children: int = 0
    max_children: int | None = 0
    glsl: str | None = None
    prepare: Callable[[dict, Sequence[Info]], tuple] | None = None
    lipschitz: Callable[[dict, Sequence[Info]], float] = _max_lipschitz
    exact: Callable[[dict, Sequence[Info]], bool] = _all_exact
    bounds: Callable[[dict, Sequence[Info]], Box] = lambda p, kids: INF_BOX
    affine: Callable[[dict], np.ndarray] | None = None  # transforms: forward 4x4 matrix
    scales: bool = False  # transforms that may scale: the distance gets a factor
    post: Post | None = None
    local: Local | None = None
    lean: Lean | None = None
    expand: Callable[[dict, tuple], tuple] | None = None  # -> (op, params, children)
    check: Callable[[dict], tuple[str, str] | None] = lambda p: None
    # Constant folding (sdfc/compiler/fold.py): the index of the child whose field
    # this node's is, exactly, at these parameters (an offset by 0), else None.
    identity: Callable[[dict], int | None] | None = None
    # Combinators: "any" where a nested node of the same op anywhere among the
    # children may give it its children (an associative fold), "first" where a
    # first child of the same op and arguments may (the left fold linearize emits).
    flatten: str = ""
    # Combinators whose helper also reads the point, vec4 h(vec4 a, vec4 b, vec3 p,
    # args...): a mix of two children by a weight that varies in space.
    point: bool = False
    exact_doc: str = "exact"
    lipschitz_doc: str = "1"
    # The result's dimension (2, 3 or AS_CHILDREN; None: combinators and
    # transforms as their children, every other row 3), the children's where it
    # differs from the result's (extrude: 2), and for a row of AS_CHILDREN the
    # check of its parameters over 2D children: (name, expected) where the node
    # would make the field depend on z (a rotation about X), else None
    # (transforms are checked by their matrix: sdfc.core.nodes).
    dim: int | str | None = None
    child_dim: int | None = None
    plane: Callable[[dict], tuple[str, str] | None] | None = None
    param_index: dict = {}  # the params by name, made by __post_init__

    def __post_init__(self) -> None:
        assert self.category in CATEGORIES, self.category
        assert self.flatten in ("", "any", "first"), self.flatten
        # linearize takes a lean helper for modifiers and warps; acceleration
        # groups pack primitives and fields by row, and the local rules read the
        # full helper's arguments.
        assert self.lean is None or (self.category in ("modifier", "warp")
                                     and self.local is None), self.name
        force_setattr(self, "param_index", {p.name: p for p in self.params})
        if self.dim is None:
            force_setattr(self, "dim", AS_CHILDREN if self.category in (
                "combinator", "transform") else 3)
        assert self.dim in (2, 3, AS_CHILDREN) and self.child_dim in (None, 2, 3), self.name

    @property
    def dim_doc(self) -> str:
        """The dimensions in words, for the table: "2D", "2D to 3D", "as children"..."""
        if self.child_dim is not None and self.child_dim != self.dim:
            return f"{self.child_dim}D to {self.dim}D"
        return self.dim if self.dim == AS_CHILDREN else f"{self.dim}D"

    @property
    def numpy(self) -> Callable | None:
        """The helper's numpy evaluation, translated from its GLSL."""
        return translated(self.glsl) if self.glsl else None

    def shader_args(self, params: dict, kids: Sequence[Info] = ()) -> tuple:
        """The helper's numeric arguments for a node with ``params``."""
        if self.prepare is not None:
            return self.prepare(params, kids)
        return tuple(params[p.name] for p in self.params)

    def validate(self, params: dict, path: str) -> None:
        try:
            problem = self.check(params)
        except SceneError as exc:  # raised by the check (a file's content): at the node
            raise exc.moved(f"{path}/{exc.path.lstrip('/')}") from None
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
    """A distance value with no colour yet (sdc_leaf)."""
    return translated("sdc_leaf")(d)






_QUARTER_TURNS = ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))


def _cos_sin(degrees: float) -> tuple[float, float]:
    """cos and sin of ``degrees``, exact at whole quarter turns."""
    if math.isfinite(degrees):
        turn = math.fmod(degrees, 360.0)  # exact, as is every step below
        if math.fmod(turn, 90.0) == 0.0:
            return _QUARTER_TURNS[int(turn // 90.0) % 4]
    a = math.radians(degrees)
    return math.cos(a), math.sin(a)


def rotation(axis: Sequence[float], degrees: float) -> np.ndarray:
    """Right-handed rotation by ``degrees`` about ``axis`` (the course's R_u), 4x4.
    A whole number of quarter turns takes its cosine and sine exactly (0, 1 or
    -1, where math.cos(math.radians(90)) is 6e-17): about a coordinate axis the
    matrix is then a signed permutation, which the compiler writes as one
    (``fold``)."""
    u = np.asarray(axis, dtype=np.float64)
    u = u / np.linalg.norm(u)
    c, s = _cos_sin(degrees)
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
