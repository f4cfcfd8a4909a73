"""Local Lipschitz bounds along a segment: the compiler's second function.

Segment tracing (Galin et al. 2020) steps by |f| / K, where K bounds the slope
of f along the candidate segment [t, t + len] of the ray rather than over all
space.  ``bound_function`` writes that bound as SSA lines, ``float
sdc_bound(vec3 a, vec3 d, float len)``, from the same lowered DAG and the same
packed numbers as ``sdc_scene``:

- a row with a ``local`` rule (plane, sphere, blob fields, blend) calls its
  helper from ``shaders/segment.glsl``;
- combinators take the max of their children's bounds (min, max and the
  smooth blends move between their children's gradients);
- modifiers add their own slope, the difference of their global bound and
  their child's (displacement adds a w L_noise; offset and shell add nothing);
- translations and matrices map the segment (start and direction) into the
  child's space and keep the distance factor;
- any subtree without a local rule below it, and every warp, is a constant:
  its global bound times |d| (warps bend the segment into a curve).

A bound is sound when |f(a + u d) - f(a + v d)| <= K |u - v| on [0, len];
tests/test_segment.py measures that for every rule.
"""

from __future__ import annotations

from collections.abc import Callable

from . import ops
from .linearize import Function, Line
from .lower import LNode, Lowered
from .sceneio import deep_recursion

START, DIRECTION, LENGTH = 0, 1, 2


def local_digests(root: LNode) -> set[bytes]:
    """Digests of the lowered nodes whose bound depends on the segment."""
    order: list[LNode] = []
    seen = {root.digest}
    stack = [root]
    while stack:
        node = stack.pop()
        order.append(node)
        for c in node.children:
            if c.digest not in seen:
                seen.add(c.digest)
                stack.append(c)
    local: set[bytes] = set()
    for node in reversed(order):  # children before parents
        if node.kind in ("prim", "field", "blend"):
            rule = ops.get(node.op).local is not None
            if node.kind == "blend":
                rule = rule and all(c.kind == "field" and c.digest in local
                                    for c in node.children)
        elif node.kind == "mod":
            rule = node.lipschitz >= node.children[0].lipschitz
            rule = rule and node.children[0].digest in local
        elif node.kind in ("comb", "translate", "affine", "paint"):
            rule = any(c.digest in local for c in node.children)
        else:  # warps bend the segment
            rule = False
        if rule:
            local.add(node.digest)
    return local


def bound_function(lowered: Lowered, put: Callable, constant: set[bytes] = frozenset()
                   ) -> Function:
    """The SSA lines of ``sdc_bound``; ``put(digest, key, value)`` packs a
    number (the packer of ``linearize``, so both functions share slots);
    nodes in ``constant`` (accelerated groups) use their global bound."""
    local = local_digests(lowered.root) - set(constant)
    lines = [Line(START, "point", "input", ()), Line(DIRECTION, "point", "input", ()),
             Line(LENGTH, "scalar", "input", ())]
    memo: dict[tuple, int] = {}

    def emit(type_: str, op: str, args: tuple, slots: tuple = (), helper: str = "") -> int:
        dst = len(lines)
        lines.append(Line(dst, type_, op, args, slots, helper=helper))
        return dst

    def node_slots(node: LNode) -> tuple:
        return tuple(put(node.digest, k, a) for k, a in enumerate(node.args))

    def bound(node: LNode, a: int, d: int) -> int:
        key = (node.digest, a, d)
        if key not in memo:
            memo[key] = _bound(node, a, d)
        return memo[key]

    def _bound(node: LNode, a: int, d: int) -> int:
        if node.digest not in local:
            return emit("scalar", "const", (d,), (put(node.digest, "lipschitz",
                                                      node.lipschitz),), "sdc_seg_const")
        if node.kind == "prim":
            return emit("scalar", node.op, (a, d, LENGTH), node_slots(node),
                        ops.get(node.op).local.glsl)
        if node.kind == "blend":
            total = None
            for c in node.children:
                k = emit("field", c.op, (a, d, LENGTH), node_slots(c), ops.get(c.op).local.glsl)
                total = k if total is None else emit("field", "add", (total, k),
                                                     helper="sdc_seg_field_add")
            return emit("scalar", node.op, (total, d, LENGTH), node_slots(node),
                        ops.get(node.op).local.glsl)
        if node.kind == "comb":
            out = bound(node.children[0], a, d)
            for c in node.children[1:]:
                out = emit("scalar", "max", (out, bound(c, a, d)), helper="max")
            return out
        child = node.children[0]
        if node.kind == "mod":
            k = bound(child, a, d)
            extra = node.lipschitz - child.lipschitz
            if extra <= 0:
                return k
            return emit("scalar", node.op, (k, d), (put(node.digest, "slope", extra),),
                        "sdc_seg_add")
        if node.kind == "paint":
            return bound(child, a, d)
        if node.kind == "translate":
            return bound(child, emit("point", "translate", (a,), node_slots(node)), d)
        rows = node_slots(node)  # affine: the inverse matrix's rows
        k = bound(child, emit("point", "affine", (a,), rows, "sdc_affine"),
                  emit("point", "linear", (d,), rows, "sdc_seg_linear"))
        if node.scale is None:
            return k
        return emit("scalar", "scale", (k,), (put(node.digest, "scale", node.scale),),
                    "sdc_seg_scale")

    with deep_recursion():
        result = bound(lowered.root, START, DIRECTION)
    return Function("sdc_bound", tuple(lines), result,
                    "local Lipschitz bound of sdc_scene along a + u d, 0 <= u <= len",
                    lowered.root.digest)
