"""Local Lipschitz bounds along a segment: the compiler's second function.

Segment tracing (Galin et al. 2020) steps by |f| / K, where K bounds the slope
of f along the candidate segment [t, t + len] of the ray rather than over all
space.  ``bound_functions`` writes that bound as SSA lines, ``float
sdc_bound(vec3 a, vec3 d, float len)``, from the same lowered DAG and the same
packed numbers as ``sdc_scene``:

- a row with a ``local`` rule (plane, sphere, blob fields, blend) calls its
  helper from ``shaders/segment.glsl``;
- combinators take the max of their children's bounds (min, max and the
  smooth blends move between their children's gradients);
- modifiers add their own slope, the difference of their global bound and
  their child's (displacement adds a w L_noise; offset and shell add nothing);
- translations, permutations and matrices map the segment (start and direction) into the
  child's space and keep the distance factor;
- any subtree without a local rule below it, and every warp, is a constant:
  its global bound times |d| (warps bend the segment into a curve).

A bound is sound when |f(a + u d) - f(a + v d)| <= K |u - v| on [0, len];
tests/test_segment.py measures that for every rule.
"""

from __future__ import annotations

from collections.abc import Callable

from ..core import ops
from ..core.ir import (
    BUILTINS,
    TRANSFORM_KINDS,
    Builtin,
    Form,
    Function,
    Line,
    NodeKind,
    Scope,
    ValueType,
    callees_first,
)
from ..frontend.sceneio import deep_recursion
from .lower import LNode, Lowered

START, DIRECTION, LENGTH = 0, 1, 2
_P, _F, _S = ValueType.POINT, ValueType.FIELD, ValueType.SCALAR


def local_digests(root: LNode) -> set[bytes]:
    """Digests of the lowered nodes whose bound depends on the segment."""
    order: list[LNode] = []  # children before parents (post-order over the DAG)
    seen = {root.digest}
    stack: list[tuple[LNode, bool]] = [(root, False)]
    while stack:
        node, expanded = stack.pop()
        if expanded:
            order.append(node)
            continue
        stack.append((node, True))
        for c in node.children:
            if c.digest not in seen:
                seen.add(c.digest)
                stack.append((c, False))
    local: set[bytes] = set()
    for node in order:
        if node.kind in (NodeKind.PRIMITIVE, NodeKind.FIELD, NodeKind.BLEND):
            rule = ops.get(node.op).local is not None
            if node.kind is NodeKind.BLEND:
                rule = rule and all(c.kind is NodeKind.FIELD and c.digest in local
                                    for c in node.children)
        elif node.kind is NodeKind.MODIFIER:
            rule = node.lipschitz >= node.children[0].lipschitz
            rule = rule and node.children[0].digest in local
        elif node.kind is NodeKind.COMBINATOR:
            # A local bound never exceeds the global one, so a child without a
            # local rule whose global bound is the largest decides the max.
            fixed = max((c.lipschitz for c in node.children if c.digest not in local),
                        default=0.0)
            rule = any(c.digest in local and c.lipschitz > fixed for c in node.children)
            # The max of the children's bounds holds for a node whose global bound
            # is theirs (min, max, the blends), not for a mix whose weight varies.
            rule = rule and node.lipschitz <= max(c.lipschitz for c in node.children)
        elif node.kind in (*TRANSFORM_KINDS, NodeKind.PAINT):
            rule = any(c.digest in local for c in node.children)
        else:  # warps bend the segment
            rule = False
        if rule:
            local.add(node.digest)
    return local


def permute(emit, node: LNode, point: int, slots: tuple) -> int:
    """The lines of the point a ``permute`` node gives its child: the
    coordinates by its axes, less its offset where it has one (``slots``).
    ``emit(type, op, args, slots, axes=...)`` writes a line (``linearize``'s
    or the local bound's)."""
    inner = emit(ValueType.POINT, Form.PERMUTE, (point,), axes=node.op)
    return emit(ValueType.POINT, Form.TRANSLATE, (inner,), slots) if slots else inner


def bound_functions(lowered: Lowered, put: Callable, constant: set[bytes] = frozenset(),
                    blend_groups: dict | None = None) -> tuple[Function, ...]:
    """The SSA functions of the local bound, ``sdc_bound`` last (a local node
    reached from several places gets a function of its own, as in
    ``linearize``); ``put(digest, key, value)`` packs a number (the packer of
    ``linearize``, so the scene and its bound share slots); nodes in
    ``constant`` (accelerated unions) use their global bound, and blends in
    ``blend_groups`` (digest -> accel.BlendGroup) walk their grid."""
    blend_groups = blend_groups or {}
    local = local_digests(lowered.root) - set(constant)
    uses: dict[bytes, int] = {}
    seen = {lowered.root.digest}
    stack = [lowered.root]
    while stack:
        node = stack.pop()
        if node.digest not in local or node.digest in blend_groups:
            continue
        for c in node.children:
            uses[c.digest] = uses.get(c.digest, 0) + 1
            if c.digest not in seen:
                seen.add(c.digest)
                stack.append(c)
    names: dict[bytes, str] = {}
    pending: list[LNode] = []

    def body(top: LNode, name: str, comment: str) -> Function:
        lines = [Line(START, _P, Form.INPUT, ()), Line(DIRECTION, _P, Form.INPUT, ()),
                 Line(LENGTH, _S, Form.INPUT, ())]
        memo: dict[tuple, int] = {}

        def emit(type_: ValueType, op: str, args: tuple, slots: tuple = (), helper: str = "",
                 callee: str = "", axes: str = "") -> int:
            dst = len(lines)
            lines.append(Line(dst, type_, op, args, slots, callee, helper, axes=axes))
            return dst

        def builtin(op: Builtin, args: tuple, slots: tuple = ()) -> int:
            return emit(BUILTINS[Scope.BOUND, op].sig.result, op, args, slots,
                        BUILTINS[Scope.BOUND, op].helper)

        def node_slots(node: LNode) -> tuple:
            return tuple(put(node.digest, k, a) for k, a in enumerate(node.args))

        def bound(node: LNode, a: int, d: int, is_top: bool = False) -> int:
            key = (node.digest, a, d)
            if key in memo:
                return memo[key]
            if not is_top and node.digest in local and uses.get(node.digest, 0) > 1:
                if node.digest not in names:
                    names[node.digest] = f"sdc_bound{len(names)}"
                    pending.append(node)
                memo[key] = emit(_S, Form.CALL, (a, d, LENGTH), callee=names[node.digest])
            else:
                memo[key] = _bound(node, a, d)
            return memo[key]

        def _bound(node: LNode, a: int, d: int) -> int:
            if node.digest not in local:
                return builtin(Builtin.CONST, (d,), (put(node.digest, "lipschitz",
                                                         node.lipschitz),))
            if node.kind is NodeKind.PRIMITIVE:
                return emit(_S, node.op, (a, d, LENGTH), node_slots(node),
                            ops.get(node.op).local.glsl)
            if node.kind is NodeKind.BLEND:
                if node.digest in blend_groups:
                    total = emit(_F, Form.GROUP_BOUND, (a, d, LENGTH),
                                 callee=blend_groups[node.digest].name)
                else:
                    total = None
                    for c in node.children:
                        k = emit(_F, c.op, (a, d, LENGTH), node_slots(c),
                                 ops.get(c.op).local.glsl)
                        total = k if total is None else builtin(Builtin.ADD, (total, k))
                return emit(_S, node.op, (total, d, LENGTH), node_slots(node),
                            ops.get(node.op).local.glsl)
            if node.kind is NodeKind.COMBINATOR:
                out = bound(node.children[0], a, d)
                for c in node.children[1:]:
                    out = builtin(Builtin.MAX, (out, bound(c, a, d)))
                return out
            child = node.children[0]
            if node.kind is NodeKind.MODIFIER:
                k = bound(child, a, d)
                extra = node.lipschitz - child.lipschitz
                if extra <= 0:
                    return k
                return emit(_S, node.op, (k, d), (put(node.digest, "slope", extra),),
                            "sdc_seg_add")
            if node.kind is NodeKind.PAINT:
                return bound(child, a, d)
            if node.kind is NodeKind.TRANSLATE:
                return bound(child, emit(_P, Form.TRANSLATE, (a,), node_slots(node)), d)
            if node.kind is NodeKind.PERMUTE:  # the segment turned, its length kept
                return bound(child, permute(emit, node, a, node_slots(node)),
                             emit(_P, Form.PERMUTE, (d,), axes=node.op))
            rows = node_slots(node)  # affine: the inverse matrix's rows
            k = bound(child, builtin(Builtin.AFFINE, (a,), rows),
                      builtin(Builtin.LINEAR, (d,), rows))
            if node.scale is None:
                return k
            return builtin(Builtin.SCALE, (k,), (put(node.digest, "scale", node.scale),))

        result = bound(top, START, DIRECTION, is_top=True)
        return Function(name, tuple(lines), result, comment, top.digest)

    with deep_recursion():
        main = body(lowered.root, "sdc_bound",
                    "local Lipschitz bound of sdc_scene along a + u d, 0 <= u <= len")
        done: dict[str, Function] = {}
        while pending:
            node = pending.pop(0)
            done[names[node.digest]] = body(node, names[node.digest],
                                            f"local bound of {node.op}")
    return (*[done[n] for n in callees_first(done, list(done))], main)
