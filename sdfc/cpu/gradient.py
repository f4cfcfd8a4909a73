"""Analytic gradients of a compiled scene, on the CPU.

``analytic_gradient`` runs the SSA lines of ``Program.functions`` (the lines
``reference.evaluate`` interprets) in forward mode: every point value carries
its Jacobian with respect to the input point (an (N, 3, 3) array) and every
distance value its gradient ((N, 3)), computed in the same pass as the values,
in float64.  Each line's local derivative comes from its row's ``gradient``
rule in the operation table (see ``sdfc/core/ops/core.py`` for the signature per
category) and is chained with its arguments' derivatives:

- a primitive at the point q with Jacobian J:    grad = J^T grad_q f(q)
- a combinator of a and b:                        grad = wa grad a + wb grad b
- a modifier:                                     grad = wd grad d + J^T df/dp
- a warp or transform giving q' to its child:    J' = (dq'/dq) J
- the distance factor of a scaling transform:    grad = factor grad

so a child under a fused affine transform gets factor * A^T grad_child, A the
3x3 part of the inverse matrix.  Where a field has a crease (a min, a max, an
edge of a box) the rules return the gradient of one side, as the values pick
it; central differences there give the average of the two.

A scene holding a node whose row has no rule (warps with a bound, noise, blob
fields, curves...) is refused with ``NoGradientRule`` naming the first such op
in evaluation order; ``Scene.gradient(points, method="auto")`` then falls
back to central differences.
"""

from __future__ import annotations

import numpy as np

from ..compiler.interface import Frame
from ..core import ops
from ..core.errors import SdfcError, UsageError
from ..core.helpers import HELPERS, np_affine
from ..core.ir import Function, Line, Program
from ..frontend.sceneio import deep_recursion
from . import geometry

METHODS = ("auto", "analytic", "central")

# Lowered forms the compiler introduces, and the table row whose rule they follow:
# a fused chain of transforms is one general matrix (or a pure offset).
_LOWERED_POINT = {"translate": "translate", "affine": "matrix"}


class NoGradientRule(SdfcError, ValueError):
    """The scene holds an op whose row gives no analytic gradient rule (``.op``)."""

    def __init__(self, op: str) -> None:
        self.op = op
        super().__init__(f"no analytic gradient for op {op!r}: its row in the operation table "
                         "gives no gradient rule; use method=\"central\" (or \"auto\", which "
                         "falls back to central differences)")


def _rule_of(line: Line):
    """The gradient rule of a line's row, None for the forms handled inline; raises
    ``NoGradientRule`` where there is none (a warp's bound, a blob field's sum too)."""
    if line.op in ("input", "call", "scale_dist", "paint") or line.op in _LOWERED_POINT:
        return None
    spec = ops.OPS_BY_NAME.get(line.op)
    if spec is None or spec.gradient is None or line.type in ("scalar", "field"):
        raise NoGradientRule(line.op)
    return spec.gradient


def missing_rule(program: Program) -> str | None:
    """The first op (in evaluation order) without an analytic gradient rule, or None
    when every line of the scene has one."""
    fns = {f.name: f for f in program.functions}
    checked: set[str] = set()

    def walk(fn: Function) -> str | None:
        for line in fn.lines:
            if line.op == "call":
                if line.callee not in checked:
                    found = walk(fns[line.callee])
                    if found is not None:
                        return found
                    checked.add(line.callee)
                continue
            try:
                _rule_of(line)
            except NoGradientRule as exc:
                return exc.op
        return None

    with deep_recursion():
        return walk(program.functions[-1])


def analytic_gradient(program: Program, points: np.ndarray) -> np.ndarray:
    """(N, 3) float64 gradient of the scene's distance at ``points`` ((N, 3)), by
    forward propagation over the SSA lines; raises ``NoGradientRule`` naming the
    first op without a rule (see the module docstring)."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must be an (N, 3) array, got shape {p.shape}")
    missing = missing_rule(program)
    if missing is not None:
        raise NoGradientRule(missing)
    fns = {f.name: f for f in program.functions}
    jac = np.broadcast_to(np.eye(3), (len(p), 3, 3))
    with deep_recursion():
        _, grad = _run(fns, program.functions[-1], p, jac)
    return grad


def _run(fns: dict[str, Function], fn: Function, p: np.ndarray,
         jac: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    dtype = p.dtype
    vals: dict[int, np.ndarray] = {0: p}
    ders: dict[int, np.ndarray] = {0: jac}
    for line in fn.lines[1:]:
        args = [vals[i] for i in line.args]
        dargs = [ders[i] for i in line.args]
        consts = [np.asarray(s.value, dtype) if s.width > 1 else dtype.type(s.value[0])
                  for s in line.slots]
        if line.op == "call":
            out, der = _run(fns, fns[line.callee], args[0], dargs[0])
        elif line.op in _LOWERED_POINT:
            out = (args[0] - consts[0] if line.op == "translate"
                   else np_affine(args[0], *consts))
            local = ops.get(_LOWERED_POINT[line.op]).gradient(args[0], *consts)
            der = local @ dargs[0]
        elif line.op == "scale_dist":
            out = HELPERS[line.helper](*args, *consts)
            der = dargs[0] * consts[0]
        elif line.op == "paint":
            out = HELPERS[line.helper](*args, *consts)
            der = dargs[0]
        else:
            rule = _rule_of(line)
            out = HELPERS[line.helper](*args, *consts)
            if line.wrap:
                out = HELPERS[line.wrap](np.asarray(out, dtype))
            der = _chain(ops.get(line.op).category, rule, args, dargs, consts)
        vals[line.dst] = np.asarray(out, dtype)
        ders[line.dst] = der
    return vals[fn.result], ders[fn.result]


def _chain(category: str, rule, args: list, dargs: list, consts: list) -> np.ndarray:
    """One line's derivative from its row's rule and its arguments' derivatives."""
    if category == "primitive":  # args: (point,)
        q, jq = args[0], dargs[0]
        g = np.broadcast_to(rule(q, *consts), q.shape)
        return np.einsum("ni,nij->nj", g, jq)
    if category == "combinator":  # args: (a, b)
        wa, wb = rule(args[0], args[1], *consts)
        return (np.asarray(wa)[..., None] * dargs[0] + np.asarray(wb)[..., None] * dargs[1])
    if category == "modifier":  # args: (d, point)
        wd, wp = rule(args[0], args[1], *consts)
        g = np.asarray(wd)[..., None] * dargs[0]
        if wp is not None:
            g = g + np.einsum("ni,nij->nj", np.broadcast_to(wp, args[1].shape), dargs[1])
        return g
    if category == "warp":  # a point line: args (point,)
        return rule(args[0], *consts) @ dargs[0]
    raise NoGradientRule(category)  # field, blend: no forward rule defined


def scene_gradient(scene: Frame, points: np.ndarray, method: str = "auto") -> np.ndarray:
    """grad f at ``points`` by ``method``: ``analytic`` (this module; raises
    ``NoGradientRule``), ``central`` (``geometry.gradient``, central differences of
    the tree walk) or ``auto`` (analytic when every op of the scene has a rule, else
    central)."""
    if method not in METHODS:
        raise UsageError(f"unknown gradient method {method!r}; expected one of "
                         f"{', '.join(METHODS)}")
    if method == "central" or (method == "auto" and missing_rule(scene.program) is not None):
        return geometry.gradient(scene, points)
    return analytic_gradient(scene.program, points)


def unit_normals(grad: np.ndarray) -> np.ndarray:
    """grad / |grad| row by row; 0 where the gradient vanishes."""
    n = np.linalg.norm(grad, axis=-1, keepdims=True)
    return np.where(n > 0, grad / np.where(n > 0, n, 1), 0)
