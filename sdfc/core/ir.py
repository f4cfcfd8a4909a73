"""The compiler's intermediate forms, shared by every stage after ``lower``.

``LNode``/``Lowered``: the deduplicated DAG that ``sdfc.compiler.lower`` makes;
``Slot``/``Line``/``Function``/``Program``: the SSA program that
``sdfc.compiler.linearize`` makes of it and that the GLSL writer, the numpy
reference and the GL runner read; ``Group``/``BlendGroup``: the acceleration
grids a program evaluates from its table (built by
``sdfc.compiler.accel.build``).

The vocabulary is typed: ``NodeKind`` (a lowered node's kind: its row's
category, or a form the compiler introduces), ``ValueType`` (what a line
computes), ``Form`` (how a line computes it) and ``Builtin`` (the helper lines
that are no row of the table).  Each is a ``StrEnum``, so a member equals its
name as a string.  What each form and helper line takes and gives is written
once, in ``FORMS``, ``BUILTINS`` and ``ROW_SIGNATURES``: the GLSL writer and
``sdfc.compiler.verify`` read them.
"""

from __future__ import annotations

from enum import StrEnum
from typing import ClassVar

import numpy as np
from msgspec import Struct

from . import ops
from .ops import Box
from .rows import Rows

# ------------------------------------------------------------------ vocabulary


class NodeKind(StrEnum):
    """A lowered node's kind: the category of its row (``ops.CATEGORIES``;
    ``op`` names the row, ``args`` holds its helper's numbers), or one of the
    compiler's forms: ``translate``, ``affine`` and ``permute`` (the transform
    rows, fused: ``args`` holds the offset, or the inverse matrix's three rows;
    ``scale`` the distance factor or None; a permute's ``op`` is its signed
    axes, see ``signed_axes``, and its ``args`` the offset subtracted after
    them, or none) and ``paint`` (``args`` holds the colour)."""

    PRIMITIVE = "primitive"
    COMBINATOR = "combinator"
    MODIFIER = "modifier"
    WARP = "warp"
    FIELD = "field"
    BLEND = "blend"
    TRANSLATE = "translate"
    AFFINE = "affine"
    PERMUTE = "permute"
    PAINT = "paint"


# The kinds of nodes that are rows of the table: every category but the
# transforms, which lower to TRANSFORM_KINDS (NodeKind raises here if a
# category has no kind).
ROW_KINDS = frozenset(NodeKind(c) for c in ops.CATEGORIES if c != "transform")
TRANSFORM_KINDS = (NodeKind.TRANSLATE, NodeKind.AFFINE, NodeKind.PERMUTE)
assert ROW_KINDS | {*TRANSFORM_KINDS, NodeKind.PAINT} == set(NodeKind)


# A signed permutation of the coordinates, written as the point it makes:
# "+y-x+z" is (p.y, -p.x, p.z).  A rotation by quarter turns about the axes is
# one; its code reads no number and multiplies nothing.
AXES = "xyz"


def signed_axes(linear: np.ndarray) -> str | None:
    """The signed axes of a 3x3 matrix whose rows each hold one 1 or -1 (the
    rest exactly 0), in distinct columns; None for any other matrix and for the
    identity."""
    m = np.asarray(linear, dtype=np.float64)
    nonzero = m != 0.0
    if m.shape != (3, 3) or not (nonzero.sum(axis=0) == 1).all() \
            or not (nonzero.sum(axis=1) == 1).all() or not (np.abs(m[nonzero]) == 1.0).all():
        return None
    cols = nonzero.argmax(axis=1)
    axes = "".join(("+" if m[i, c] > 0 else "-") + AXES[c] for i, c in enumerate(cols))
    return None if axes == "+x+y+z" else axes


def axes_indices(axes: str) -> tuple[list[int], list[float]]:
    """The coordinate each component of ``axes`` takes, and its sign."""
    return [AXES.index(a) for a in axes[1::2]], [-1.0 if s == "-" else 1.0 for s in axes[::2]]


def inverse_rows(node: LNode) -> tuple[tuple[float, ...], ...]:
    """The three rows [A | b] of the map a transform node gives its child's
    point, q = A p + b, whatever its kind."""
    if node.kind is NodeKind.AFFINE:
        return node.args
    rows = np.zeros((3, 4))
    if node.kind is NodeKind.TRANSLATE:
        rows[:, :3] = np.eye(3)
        offset = node.args[0]
    else:
        index, sign = axes_indices(node.op)
        rows[range(3), index] = sign
        offset = node.args[0] if node.args else (0.0, 0.0, 0.0)
    rows[:, 3] = -np.asarray(offset, dtype=np.float64)
    return tuple(tuple(float(x) for x in r) for r in rows)


def kind_of(category: str) -> NodeKind:
    """The kind of a lowered node of a row of ``category`` (not a transform)."""
    kind = NodeKind(category)
    assert kind in ROW_KINDS, category
    return kind


class ValueType(StrEnum):
    """What a line computes."""

    POINT = "point"    # vec3
    DIST = "dist"      # vec4: distance and colour
    FIELD = "field"    # vec2: a blob's field and support distance
    SCALAR = "scalar"  # float

    @property
    def glsl(self) -> str:
        """The GLSL type of the value."""
        return _GLSL_TYPES[self]


_GLSL_TYPES = {ValueType.POINT: "vec3", ValueType.DIST: "vec4", ValueType.FIELD: "vec2",
               ValueType.SCALAR: "float"}


class Form(StrEnum):
    """How a line computes its value.  Every form but ``helper`` is written
    inline by each evaluator (its ``op`` is the form itself); a ``helper``
    line is ``wrap(helper(args..., slots...))``, its ``op`` a table row or a
    ``Builtin``."""

    INPUT = "input"              # a parameter of the function
    CALL = "call"                # the function ``callee`` of the program
    TRANSLATE = "translate"      # args[0] - slots[0]
    PERMUTE = "permute"          # args[0]'s coordinates by the line's ``axes``
    GROUP = "group"              # the acceleration group ``callee``
    GROUP_BOUND = "group_bound"  # the local bound of the blend group ``callee``
    HELPER = "helper"


class Scope(StrEnum):
    """Which program a function belongs to: the scene (``Program.functions``,
    ``sdc_scene`` last) or its local bound along a segment (``Program.bound``,
    ``sdc_bound`` last, see sdfc/compiler/segment.py)."""

    SCENE = "scene"
    BOUND = "bound"


class Callee(StrEnum):
    """What a line's ``callee`` names."""

    NONE = ""
    FUNCTION = "function"        # an earlier function of the line's own scope
    GROUP = "group"              # one of ``Program.groups``
    BLEND_GROUP = "blend group"  # one of ``Program.groups`` that is a BlendGroup


class Signature(Struct, frozen=True):
    """What a function or a line takes and gives: its operands' types and its
    result's."""

    args: tuple[ValueType, ...]
    result: ValueType


class FormSpec(Struct, frozen=True):
    """A line form: its operands' types (None: the callee's inputs), the
    types its result may have, what its ``callee`` names, the widths of the
    numbers it reads (None: any, as its helper's), the scopes whose
    functions may hold it, and whether the distance-only program
    (sdfc/glsl/codegen.py) calls a distance-only variant of the callee where
    the line's value is a distance."""

    form: Form
    args: tuple[ValueType, ...] | None
    results: tuple[ValueType, ...]
    callee: Callee = Callee.NONE
    slots: tuple[int, ...] | None = ()
    scopes: tuple[Scope, ...] = (Scope.SCENE, Scope.BOUND)
    dist_variant: bool = False


_P, _D, _F, _S = ValueType.POINT, ValueType.DIST, ValueType.FIELD, ValueType.SCALAR

FORMS: dict[Form, FormSpec] = {f.form: f for f in (
    FormSpec(Form.INPUT, (), (_P, _S)),
    # The callee's result: a distance in the scene, a bound in the bound.
    FormSpec(Form.CALL, None, (_D, _S), Callee.FUNCTION, dist_variant=True),
    FormSpec(Form.TRANSLATE, (_P,), (_P,), slots=(3,)),
    FormSpec(Form.PERMUTE, (_P,), (_P,)),
    # A union group's value is a distance, a blend group's the summed field.
    FormSpec(Form.GROUP, (_P,), (_D, _F), Callee.GROUP, scopes=(Scope.SCENE,),
             dist_variant=True),
    FormSpec(Form.GROUP_BOUND, (_P, _P, _S), (_F,), Callee.BLEND_GROUP, scopes=(Scope.BOUND,)),
    FormSpec(Form.HELPER, None, tuple(ValueType), slots=None),
)}
assert set(FORMS) == set(Form)

# A function's inputs and result, per scope.
SCOPES: dict[Scope, Signature] = {
    Scope.SCENE: Signature((_P,), _D),
    Scope.BOUND: Signature((_P, _P, _S), _S),  # start a, direction d, length
}

# The wrap of a distance computed as a float: no colour (sdc_leaf in shaders/sdf.glsl).
LEAF = "sdc_leaf"


class Builtin(StrEnum):
    """The ops of helper lines that the compiler introduces (no row of the table)."""

    ADD = "add"                # the sum of two fields
    PAINT = "paint"            # a colour given to a distance that has none
    SCALE_DIST = "scale_dist"  # a distance times a transform's factor
    AFFINE = "affine"          # the point through an inverse matrix
    LINEAR = "linear"          # a direction through the matrix's linear part
    MAX = "max"                # a warp's post bound combined by max (or, bounds: their max)
    MIN = "min"                # a warp's post bound combined by min
    CONST = "const"            # a subtree's global bound times |d|
    SCALE = "scale"            # a bound times a transform's factor


class Rule(StrEnum):
    """Which of its row's helpers a row's line calls."""

    HELPER = "helper"  # ``Op.glsl``, or its lean form's (``Op.lean``)
    POST = "post"      # ``Op.post``
    LOCAL = "local"    # ``Op.local``


class HelperSpec(Struct, frozen=True):
    """A helper line: its signature, the helper it calls (``helper``, or the
    row's by ``rule``), the widths of its numbers (None: the row's) and its
    wrap."""

    sig: Signature
    helper: str = ""
    rule: Rule | None = None
    slots: tuple[int, ...] | None = None
    wrap: str = ""


BUILTINS: dict[tuple[Scope, Builtin], HelperSpec] = {
    (Scope.SCENE, Builtin.ADD): HelperSpec(Signature((_F, _F), _F), "sdc_field_add", slots=()),
    (Scope.SCENE, Builtin.PAINT): HelperSpec(Signature((_D,), _D), "sdc_paint", slots=(3,)),
    (Scope.SCENE, Builtin.SCALE_DIST): HelperSpec(Signature((_D,), _D), "sdc_scale_dist",
                                                  slots=(1,)),
    (Scope.SCENE, Builtin.AFFINE): HelperSpec(Signature((_P,), _P), "sdc_affine",
                                              slots=(4, 4, 4)),
    (Scope.SCENE, Builtin.MAX): HelperSpec(Signature((_D, _S), _D), "sdc_max_dist", slots=()),
    (Scope.SCENE, Builtin.MIN): HelperSpec(Signature((_D, _S), _D), "sdc_min_dist", slots=()),
    (Scope.BOUND, Builtin.ADD): HelperSpec(Signature((_F, _F), _F), "sdc_seg_field_add",
                                           slots=()),
    (Scope.BOUND, Builtin.AFFINE): HelperSpec(Signature((_P,), _P), "sdc_affine",
                                              slots=(4, 4, 4)),
    (Scope.BOUND, Builtin.LINEAR): HelperSpec(Signature((_P,), _P), "sdc_seg_linear",
                                              slots=(4, 4, 4)),
    (Scope.BOUND, Builtin.MAX): HelperSpec(Signature((_S, _S), _S), "max", slots=()),
    (Scope.BOUND, Builtin.CONST): HelperSpec(Signature((_P,), _S), "sdc_seg_const",
                                             slots=(1,)),
    (Scope.BOUND, Builtin.SCALE): HelperSpec(Signature((_S,), _S), "sdc_seg_scale",
                                             slots=(1,)),
}

# The lines of a row's node, per scope and kind (the helper signatures of
# sdfc/core/ops/core.py's docstring, with the line's operands).
ROW_SIGNATURES: dict[tuple[Scope, NodeKind], tuple[HelperSpec, ...]] = {
    (Scope.SCENE, NodeKind.PRIMITIVE): (HelperSpec(Signature((_P,), _D), rule=Rule.HELPER,
                                                   wrap=LEAF),),
    (Scope.SCENE, NodeKind.FIELD): (HelperSpec(Signature((_P,), _F), rule=Rule.HELPER),),
    (Scope.SCENE, NodeKind.BLEND): (HelperSpec(Signature((_F,), _D), rule=Rule.HELPER,
                                               wrap=LEAF),),
    (Scope.SCENE, NodeKind.COMBINATOR): (HelperSpec(Signature((_D, _D), _D),
                                                    rule=Rule.HELPER),
                                         # a row with ``point`` (ops.Op.point)
                                         HelperSpec(Signature((_D, _D, _P), _D),
                                                    rule=Rule.HELPER)),
    (Scope.SCENE, NodeKind.MODIFIER): (HelperSpec(Signature((_D, _P), _D), rule=Rule.HELPER),),
    (Scope.SCENE, NodeKind.WARP): (HelperSpec(Signature((_P,), _P), rule=Rule.HELPER),
                                   HelperSpec(Signature((_P,), _S), rule=Rule.POST)),
    (Scope.BOUND, NodeKind.PRIMITIVE): (HelperSpec(Signature((_P, _P, _S), _S),
                                                   rule=Rule.LOCAL),),
    (Scope.BOUND, NodeKind.FIELD): (HelperSpec(Signature((_P, _P, _S), _F), rule=Rule.LOCAL),),
    (Scope.BOUND, NodeKind.BLEND): (HelperSpec(Signature((_F, _P, _S), _S), rule=Rule.LOCAL),),
    # A modifier's own slope added to its child's bound, times |d|.
    (Scope.BOUND, NodeKind.MODIFIER): (HelperSpec(Signature((_S, _P), _S), "sdc_seg_add",
                                                  slots=(1,)),),
}


def row_helpers(spec: ops.Op, rule: Rule) -> tuple[str, ...]:
    """The GLSL helpers a line of ``spec``'s row may call by ``rule``."""
    if rule is Rule.HELPER:
        return tuple(h for h in (spec.glsl, spec.lean.glsl if spec.lean else None) if h)
    if rule is Rule.POST:
        return (spec.post.glsl,) if spec.post else ()
    return (spec.local.glsl,) if spec.local else ()


# ------------------------------------------------------------------ the DAG


class LNode(Struct, frozen=True, eq=False):
    """A lowered node (``kind``: see ``NodeKind``)."""

    kind: NodeKind
    op: str
    args: tuple
    children: tuple[LNode, ...]
    scale: float | None = None
    lipschitz: float = 1.0
    exact: bool = True
    bounds: Box = ops.INF_BOX
    forward: np.ndarray | None = None  # xform: world matrix
    lean: bool = False  # computed by the row's lean helper (``Op.lean``; ``args`` are its)
    digest: bytes = b""

    def shape(self) -> tuple:
        """What the generated code depends on (numbers excluded)."""
        return (self.kind, self.op, self.scale is not None, len(self.children), self.lean)

    @property
    def helper(self) -> str:
        """The GLSL helper of a row's node (the name of its numpy translation too)."""
        spec = ops.get(self.op)
        return spec.lean.glsl if self.lean else spec.glsl


class Lowered(Struct, frozen=True):
    """The lowered DAG and what the compiler reports about it."""

    root: LNode
    nodes_in: int        # nodes of the tree as written
    nodes_unique: int    # distinct subtrees of the tree
    nodes_lowered: int   # distinct lowered nodes (after fusion and dedup)
    inexact: tuple[str, ...]  # ops whose result is only a bound though their children are exact


# ------------------------------------------------------------------ acceleration groups


class Layout(Struct, frozen=True):
    """Where a union child's numbers lie in its record, as float positions (4
    a texel): the translation (a centre, q = p - centre) or the 3x4 inverse
    rows, the code, the distance factor (affine records only), each kind's
    arguments, the elongation's half sizes and the rounding (where some child
    has them) and, for ``smooth_union``, the colour."""

    affine: bool
    code: int
    factor: int | None
    args: tuple[tuple[int, ...], ...]  # per kind: each argument's first float
    color: int | None
    texels: int
    elong: int | None = None
    round: int | None = None


class Group(Struct, frozen=True, eq=False):
    """One accelerated union: its place in the table and its grid.

    Texels from ``base``: one per cell (``cells_base``: the absolute texel of
    its list, its length); the lists (``lists_base``), with ``copied`` each
    entry's record in place (``layout.texels`` texels), else one texel per
    entry holding the child's index into the records at ``records_base``; for
    ``union`` one colour texel per child at ``colors_base``, read once for
    the nearest child."""

    name: str
    op: str                      # union | smooth_union
    kinds: tuple[str, ...]
    widths: tuple[tuple[int, ...], ...]  # per kind: its arguments' widths
    layout: Layout
    copied: bool
    base: int                    # first texel of the group
    cells_base: int
    lists_base: int
    records_base: int
    colors_base: int
    lo: np.ndarray
    cell: float
    dims: tuple[int, int, int]
    margin: float
    radius: float
    kernel: float
    hull_lo: np.ndarray          # the hull of the children's boxes
    hull_hi: np.ndarray
    data: np.ndarray             # (children, layout.texels, 4) records
    colors: np.ndarray           # (children, 4): colour, painted; (-1, -1, -1, 0) if not
    cells: np.ndarray            # (cells, 4): list offset, count
    lists: np.ndarray            # (entries,) child indices
    lower: float = 1.0           # each child's value is >= lower * its distance to its box

    @property
    def stride(self) -> int:
        return self.layout.texels


class BlendGroup(Struct, frozen=True, eq=False):
    """An accelerated blend of point blobs: per cell, the blobs whose support
    meets it.  Two texels per blob: (centre, radius), (strength, 0, 0, 0)."""

    name: str
    base: int
    cells_base: int
    lists_base: int
    lo: np.ndarray
    cell: float
    dims: tuple[int, int, int]
    margin: float                # supports are at least this far inside the grid
    total_slope: float           # the sum of the blobs' slope bounds
    data: np.ndarray             # (blobs, 2, 4)
    cells: np.ndarray
    lists: np.ndarray

    STRIDE: ClassVar[int] = 2  # texels a blob

    @property
    def stride(self) -> int:
        return self.STRIDE


def group_type(group: Group | BlendGroup) -> ValueType:
    """What a ``group`` line of ``group`` computes: a union's distance, or a
    blend's summed field."""
    return ValueType.FIELD if isinstance(group, BlendGroup) else ValueType.DIST


# ------------------------------------------------------------------ the SSA program


class Slot(Struct, frozen=True):
    """A number (``width`` floats) stored at ``index``.xyzw[offset:], or with
    ``count`` an array of ``count`` vec4s stored from ``index`` on (``width`` 4,
    ``value`` their ``Rows``: a polygon's vertices, a picture's texels), which
    its helper receives as that index and reads with sdc_data (shaders/shapes2d.glsl)."""

    index: int
    offset: int
    width: int
    value: tuple | Rows
    count: int = 0

    def swizzle(self) -> str:
        return "xyzw"[self.offset:self.offset + self.width]


_FORM_OF: dict[str, Form] = {f.value: f for f in Form if f is not Form.HELPER}


class Line(Struct, frozen=True):
    """``dst = wrap(helper(args..., slots...))``, or a form written inline.

    ``type``: what the line computes (``ValueType``); ``op``: the special
    ``Form`` the line is (``input``, ``call`` of ``callee``, ``translate``:
    p - offset, ``permute``: the point's coordinates taken by the signed
    ``axes``, see ``signed_axes``, ``group``: an acceleration group ``callee``,
    see sdfc/compiler/accel/build.py, ``group_bound``: that group's local
    bound), else the table row or ``Builtin`` it comes from, its ``helper``
    the GLSL function (its numpy translation in the reference)."""

    dst: int
    type: ValueType
    op: str
    args: tuple[int, ...]
    slots: tuple[Slot, ...] = ()
    callee: str = ""
    helper: str = ""
    wrap: str = ""
    axes: str = ""

    @property
    def form(self) -> Form:
        return _FORM_OF.get(self.op, Form.HELPER)


class Function(Struct, frozen=True):
    name: str
    lines: tuple[Line, ...]
    result: int
    comment: str
    digest: bytes = b""  # of the lowered node the function computes


class Program(Struct, frozen=True, weakref=True):
    """The whole scene as SSA: ``functions[-1]`` is the scene function and
    ``bound`` its local Lipschitz bound along a segment (sdfc/compiler/segment.py)."""

    functions: tuple[Function, ...]
    slots: int
    values: np.ndarray  # (slots, 4) float64
    lowered: Lowered
    bound: tuple[Function, ...]  # sdc_bound last
    groups: tuple[Group | BlendGroup, ...] = ()  # evaluated from ``table``
    table: np.ndarray | None = None  # (rows, accel.TEX_WIDTH, 4) float32
    # Where the numbers start in ``table`` when there are more of them than a
    # uniform array may hold (``PARAM_VECTORS``); None: the uniform ``sdc_p``.
    params_base: int | None = None
    # Per group, (field, slot) of the numbers its GLSL reads (compiler/accel/header.py).
    headers: tuple[tuple[tuple[str, Slot], ...], ...] = ()

    @property
    def lipschitz(self) -> float:
        return self.lowered.root.lipschitz

    @property
    def exact(self) -> bool:
        return self.lowered.root.exact

    @property
    def bounds(self):
        return self.lowered.root.bounds



def callees_first(done: dict[str, Function], order: list[str]) -> list[str]:
    """Function names ordered so that each comes after every function it
    calls (``call`` lines; a group line's callee is no function)."""
    out: list[str] = []
    placed: set[str] = set()
    for start in order:
        stack = [(start, False)]
        while stack:
            name, expanded = stack.pop()
            if name in placed:
                continue
            if expanded:
                placed.add(name)
                out.append(name)
                continue
            stack.append((name, True))
            stack.extend((line.callee, False) for line in done[name].lines
                         if line.form is Form.CALL and line.callee not in placed)
    return out
