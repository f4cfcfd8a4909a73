"""Analytic gradients of a compiled scene, on the CPU.

``analytic_gradient`` runs the SSA lines of ``Program.functions`` (the lines
``reference.evaluate`` interprets) on dual numbers: every value carries its
derivative with respect to the input point, and every helper is the same
formula as on the GPU, translated from its GLSL (``sdfc.core.formulas``) and run on
duals, so each line's derivative is the derivative of that line's own formula
(forward-mode differentiation), in float64.  Where a field has a crease (a
min, a max, an edge of a box) the result is the gradient of the side the value
takes; central differences there give the average of the two.

An acceleration group (a grid of many children, ``sdfc/compiler/accel``) is a
loop over cell lists rather than a formula: its line's derivative is taken by
central differences of the group alone (step ``GROUP_STEP``) and chained with
the analytic derivative of the point it is given.
"""

from __future__ import annotations

import numpy as np

from ..compiler.interface import Frame
from ..core.errors import UsageError
from ..core.formulas import dual_helpers, numpy_helpers, program_data
from ..core.formulas.runtime import Dual, seed
from ..core.ir import Function, Program
from ..frontend.sceneio import deep_recursion
from . import accel_numpy, geometry
from .reference import permute_points

METHODS = ("auto", "analytic", "central")
GROUP_STEP = 1e-6


def analytic_gradient(program: Program, points: np.ndarray) -> np.ndarray:
    """(N, 3) float64 gradient of the scene's distance at ``points`` ((N, 3)), by
    forward-mode differentiation over the SSA lines (see the module docstring)."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must be an (N, 3) array, got shape {p.shape}")
    fns = {**{f.name: f for f in program.functions}, **{g.name: g for g in program.groups}}
    with deep_recursion(), np.errstate(all="ignore"), program_data(program.values):
        out = _run(fns, program.functions[-1], seed(p))
    return np.array(out.d[:, 0, :])


def _run(fns: dict, fn: Function, p: Dual) -> Dual:
    helpers = dual_helpers()
    vals: dict[int, object] = {0: p}
    for line in fn.lines[1:]:
        args = [vals[i] for i in line.args]
        consts = [float(s.index) if s.count else np.asarray(s.value, np.float64)
                  if s.width > 1 else float(s.value[0]) for s in line.slots]
        if line.op == "call":
            out = _run(fns, fns[line.callee], args[0])
        elif line.op == "group":
            out = _group(fns[line.callee], args[0])
        elif line.op == "translate":
            out = args[0] - consts[0]
        elif line.op == "permute":
            out = permute_points(args[0], line.axes)
        else:
            out = helpers[line.helper](*args, *consts)
            if line.wrap:
                out = helpers[line.wrap](out)
        vals[line.dst] = out
    return vals[fn.result]


def _group(group, q: Dual) -> Dual:
    """A group's value at q and its derivative: central differences of the group
    in its own point, chained with q's derivative."""
    helpers = numpy_helpers()
    value = accel_numpy.evaluate(group, q.v, helpers)
    local = np.empty(value.shape + (3,))
    for k in range(3):
        step = np.zeros(3)
        step[k] = GROUP_STEP
        hi = accel_numpy.evaluate(group, q.v + step, helpers)
        lo = accel_numpy.evaluate(group, q.v - step, helpers)
        local[..., k] = (hi - lo) / (2 * GROUP_STEP)
    return Dual(value, np.einsum("nck,nkj->ncj", local, q.d))


def scene_gradient(scene: Frame, points: np.ndarray, method: str = "auto") -> np.ndarray:
    """grad f at ``points`` by ``method``: ``analytic`` (this module), ``central``
    (``geometry.gradient``, central differences of the tree walk) or ``auto`` (the
    analytic one)."""
    if method not in METHODS:
        raise UsageError(f"unknown gradient method {method!r}; expected one of "
                         f"{', '.join(METHODS)}")
    if method == "central":
        return geometry.gradient(scene, points)
    return analytic_gradient(scene.program, points)


def unit_normals(grad: np.ndarray) -> np.ndarray:
    """grad / |grad| row by row; 0 where the gradient vanishes."""
    n = np.linalg.norm(grad, axis=-1, keepdims=True)
    return np.where(n > 0, grad / np.where(n > 0, n, 1), 0)
