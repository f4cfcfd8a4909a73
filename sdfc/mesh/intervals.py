"""Ranges of a scene's field over balls, for the mesher's pruning (see
``grid.active_leaves``): sound bounds [lo, hi] of f over the ball of radius r
around each of many centres, tighter than f(c) +- L r where the scene's bound
L comes from a steep part that does not reach the ball.

The field's lowered DAG is read from the root down through the nodes whose
bound exceeds 1 (below those, splitting gains nothing: a part of bound 1 has
the range v +- r at best), as a tree of *pieces*:

- a *leaf* is a subtree compiled on its own and evaluated at the centres (on
  the backend the mesh samples with): its range is v +- L r, L the subtree's
  bound, or for a twist the bound of its Jacobian at the ball's largest
  distance from the axis (the twist's rule with that distance in place of
  the child's radius: the point is clamped to the child's cylinder, so no
  point of the ball is twisted farther out);
- the folds (union, intersection, difference, their smooth forms, morph)
  combine their children's ranges: min and max, and the smooth forms of
  ``shaders/sdf.glsl``, are nondecreasing in each argument (the correction
  r h^k / c moves by at most half the change of |a - b|), so the range of the
  fold is the fold of the ranges' ends (a difference's second child enters
  negated);
- the transitions (1 - w) a + w b, w = e(t) (max'd with the distance to their
  ball): t of the ball's clamped point varies by at most r |grad t| over the
  ball, then is clamped to [0, 1]; e over that span stays within S (the
  curve's steepest slope) times half its width of the mean of its ends; the
  mix is multilinear in (a, b, w), so its range over the box of their ranges
  is found at the box's corners;
- offset and shell shift and fold their child's range; a translation, an
  affine map and a paint pass the ball on (an affine map's ball grows by its
  matrix's largest singular value, its value by the distance factor).

Every fold also evaluates its row's helper (the translated GLSL) on its
children's values at the centre and meets its range with that value +- its
own bound times r, so the range is never wider than the scene's global test.
Values come from float32 programs: each leaf's range is widened by a
relative 1e-5 of its value and its points' size, far above their rounding.
tests/test_fogleman_perf.py measures every rule against dense samples.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from ..compiler.linearize import linearize
from ..core.helpers import HELPERS
from ..core.ir import LNode, Lowered, NodeKind, Program
from ..core.ops import ease
from ..core.ops.deformations import twist_factor

# (program, (N, 3) float64 points) -> (N,) values: the backend's evaluation.
Evaluate = Callable[[Program, np.ndarray], np.ndarray]
Range = tuple[np.ndarray, np.ndarray, np.ndarray]  # value at the centre, lo, hi

MAX_LEAVES = 64  # subtrees compiled on their own at most; past it, no ranges
SLACK = 1e-5  # relative widening of a leaf's range (float32 values and points)
FOLDS = {"union", "intersection", "difference", "smooth_union", "smooth_intersection",
         "smooth_difference", "morph"}
TRANSITIONS = {"transition_linear", "transition_radial"}
SHIFTS = {"offset", "shell"}
_STEEP = 1 + 1e-9  # a bound above this is worth splitting


def _helper(name: str, *types: str) -> Callable:
    return HELPERS[name].overload(*types)


class Ranges:
    """``ranges(centres, radius)``: (lo, hi), (N,) float64 bounds of the field over
    the balls of ``radius`` around ``centres`` ((N, 3) float64); see the module
    docstring.  ``leaves``: the subtrees evaluated on their own."""

    def __init__(self, root: _Piece, leaves: int) -> None:
        self.root = root
        self.leaves = leaves

    def __call__(self, centres: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
        if not len(centres):
            return np.zeros(0), np.zeros(0)
        with np.errstate(all="ignore"):
            _, lo, hi = self.root.range(np.asarray(centres, np.float64), float(radius))
        return lo, hi


def ranges(lowered: Lowered, evaluate: Evaluate, accel: str = "auto") -> Ranges | None:
    """The ranges of ``lowered``'s field, or None where they cannot be tighter
    than the global test (its bound is 1, or its steep part is a leaf) or would
    take more than MAX_LEAVES programs."""
    if lowered.root.lipschitz <= _STEEP:
        return None
    count = [0]
    memo: dict[bytes, Program] = {}

    def compiled(node: LNode) -> Program:
        if node.digest not in memo:
            count[0] += 1
            memo[node.digest] = linearize(dataclasses.replace(lowered, root=node), accel)
        return memo[node.digest]

    def build(node: LNode) -> _Piece:
        if count[0] > MAX_LEAVES:
            raise _TooMany
        steep = node.lipschitz > _STEEP
        if steep and node.kind is NodeKind.COMBINATOR and node.op in FOLDS:
            return _Fold(node, [build(c) for c in node.children])
        if steep and node.kind is NodeKind.COMBINATOR and node.op in TRANSITIONS:
            return _Transition(node, [build(c) for c in node.children])
        if steep and node.kind is NodeKind.MODIFIER and node.op in SHIFTS:
            return _Shift(node, build(node.children[0]))
        if steep and node.kind in (NodeKind.TRANSLATE, NodeKind.AFFINE):
            return _Transform(node, build(node.children[0]))
        if steep and node.kind is NodeKind.PAINT:
            return build(node.children[0])
        return _Leaf(node, compiled, evaluate)

    try:
        root = build(lowered.root)
    except _TooMany:
        return None
    if isinstance(root, _Leaf) and root.local is None:
        return None
    return Ranges(root, count[0])


class _TooMany(Exception):
    pass


# ------------------------------------------------------------ pieces


class _Piece:
    def range(self, p: np.ndarray, r: float) -> Range:
        """(value at p, lo, hi over the balls of radius r around p), float64."""
        raise NotImplementedError


class _Leaf(_Piece):
    """A subtree evaluated on its own: v +- L r (a twist's L from the ball)."""

    def __init__(self, node: LNode, compiled: Callable[[LNode], Program], evaluate: Evaluate):
        self.node = node
        self.program = compiled(node)
        self.evaluate = evaluate
        self.local = _twist_slope(node) if node.kind is NodeKind.WARP and \
            node.op == "twist" else None

    def range(self, p: np.ndarray, r: float) -> Range:
        v = np.asarray(self.evaluate(self.program, p), np.float64)
        slope = np.full(len(p), self.node.lipschitz)
        if self.local is not None:
            slope = np.minimum(slope, self.local(p, r))
        size = np.abs(p).max(axis=1) + r
        reach = slope * r + SLACK * (np.abs(v) + slope * size)
        return v, v - reach, v + reach


def _twist_slope(node: LNode) -> Callable[[np.ndarray, float], np.ndarray] | None:
    """The twist's bound on each ball: the child's bound times the Jacobian's
    bound (``twist_factor``) at the ball's largest distance from the axis, at
    most the radius the point is clamped to, and at least the 1 of the clamp's
    own distance term.  None where the node's bound is not that rule's (the
    row's rule changed: no local form then)."""
    axis, rate, radius = (np.asarray(node.args[0], np.float64), float(node.args[1]),
                          float(node.args[2]))
    child = node.children[0].lipschitz
    if not math.isclose(child * twist_factor(rate, radius), node.lipschitz, rel_tol=1e-6):
        return None

    def slope(p: np.ndarray, r: float) -> np.ndarray:
        h = p @ axis
        rho = np.linalg.norm(p - h[:, None] * axis, axis=1)
        x = abs(rate) * np.minimum(rho + r, radius) / 2  # as twist_factor, per ball
        return np.maximum(1.0, child * (x + np.sqrt(1 + x * x)) * (1 + 1e-9))

    return slope


def _met(node: LNode, v: np.ndarray, lo: np.ndarray, hi: np.ndarray, r: float) -> Range:
    """The range met with v +- the node's own bound r (never wider than that)."""
    reach = node.lipschitz * r + SLACK * np.abs(v)
    return v, np.maximum(lo, v - reach), np.minimum(hi, v + reach)


_FLOAT4 = ("float", "float", "float", "float")


class _Fold(_Piece):
    """A union, intersection, difference, their smooth forms or a morph, folded
    left over its children as its lines are."""

    def __init__(self, node: LNode, children: list[_Piece]):
        self.node, self.children = node, children
        op = node.op
        self.smooth = _helper("sdc_smooth_union" if op == "smooth_union" else
                              "sdc_smooth_intersection", *_FLOAT4) \
            if op.startswith("smooth_") else None

    def _step(self, a: Range, b: Range) -> Range:
        op, args = self.node.op, self.node.args
        if op in ("difference", "smooth_difference"):  # max(a, -b), smoothly
            b = (-b[0], -b[2], -b[1])
        if self.smooth is not None:
            return tuple(self.smooth(x, y, *args) for x, y in zip(a, b, strict=True))
        if op == "union":
            return tuple(np.minimum(x, y) for x, y in zip(a, b, strict=True))
        if op == "morph":
            (t,) = args
            v = (1 - t) * a[0] + t * b[0]
            return v, (1 - t) * a[1] + t * b[1], (1 - t) * a[2] + t * b[2]
        return tuple(np.maximum(x, y) for x, y in zip(a, b, strict=True))

    def range(self, p: np.ndarray, r: float) -> Range:
        out = self.children[0].range(p, r)
        for child in self.children[1:]:
            out = self._step(out, child.range(p, r))
        return _met(self.node, *out, r)


class _Transition(_Piece):
    """transition_linear and transition_radial (shaders/solids.glsl)."""

    def __init__(self, node: LNode, children: list[_Piece]):
        self.node, self.children = node, children
        self.linear = node.op == "transition_linear"
        if self.linear:
            start, end, kind, centre, radius = node.args
            self.start = np.asarray(start, np.float64)
            self.ab = np.asarray(end, np.float64) - self.start
            self.gain = 1 / float(np.linalg.norm(self.ab))  # |grad t|
            self.value = _helper("sdc_transition_linear", "float", "float", "vec3", "vec3",
                                 "vec3", "float", "vec3", "float")
        else:
            r0, r1, kind, centre, radius = node.args
            self.r0, self.r1 = float(r0), float(r1)
            self.gain = 1 / abs(self.r1 - self.r0)
            self.value = _helper("sdc_transition_radial", "float", "float", "vec3", "float",
                                 "float", "float", "vec3", "float")
        self.kind = float(kind)
        self.centre, self.radius = np.asarray(centre, np.float64), float(radius)
        self.curve = ease.curve(ease.EASINGS[int(round(self.kind))])
        self.ease = HELPERS["sdc_ease"]
        self.ball = HELPERS["sdc_ball_point"]

    def range(self, p: np.ndarray, r: float) -> Range:
        a, b = (c.range(p, r) for c in self.children)
        v = self.value(a[0], b[0], p, *self.node.args)
        q = self.ball(p, self.centre, self.radius)
        if self.linear:
            t = (q - self.start) @ self.ab / float(self.ab @ self.ab)
        else:
            t = (np.hypot(q[:, 0], q[:, 2]) - self.r0) / (self.r1 - self.r0)
        span = r * self.gain * (1 + 1e-9)
        t_lo, t_hi = np.clip(t - span, 0.0, 1.0), np.clip(t + span, 0.0, 1.0)
        e_lo, e_hi = self.ease(t_lo, self.kind), self.ease(t_hi, self.kind)
        mid = (e_lo + e_hi) / 2
        half = self.curve.steepest * (t_hi - t_lo) / 2 + 1e-9
        w = (np.maximum(mid - half, self.curve.low), np.minimum(mid + half, self.curve.high))
        mixes = [x + y * (z - x) for x in a[1:] for z in b[1:] for y in w]
        lo, hi = np.minimum.reduce(mixes), np.maximum.reduce(mixes)
        d = np.linalg.norm(p - self.centre, axis=1) - self.radius
        return _met(self.node, v, np.maximum(lo, d - r), np.maximum(hi, d + r), r)


class _Shift(_Piece):
    """offset (d - r) and shell (|d| - t / 2)."""

    def __init__(self, node: LNode, child: _Piece):
        self.node, self.child = node, child

    def range(self, p: np.ndarray, r: float) -> Range:
        v, lo, hi = self.child.range(p, r)
        (k,) = self.node.args
        if self.node.op == "offset":
            return _met(self.node, v - k, lo - k, hi - k, r)
        low = np.where((lo < 0) & (hi > 0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))
        return _met(self.node, np.abs(v) - k, low - k, np.maximum(np.abs(lo), np.abs(hi)) - k,
                    r)


class _Transform(_Piece):
    """A translation or an affine map: the ball taken to the child's space (an
    affine map's grown by its largest singular value), the value times the
    distance factor."""

    def __init__(self, node: LNode, child: _Piece):
        self.node, self.child = node, child
        if node.kind is NodeKind.TRANSLATE:
            self.matrix, self.offset = np.eye(3), -np.asarray(node.args[0], np.float64)
        else:
            rows = np.array(node.args, np.float64).reshape(3, 4)
            self.matrix, self.offset = rows[:, :3], rows[:, 3]
        self.stretch = float(np.linalg.norm(self.matrix, 2)) * (1 + 1e-12)
        self.factor = 1.0 if node.scale is None else float(node.scale)

    def range(self, p: np.ndarray, r: float) -> Range:
        v, lo, hi = self.child.range(p @ self.matrix.T + self.offset, r * self.stretch)
        f = self.factor
        return v * f, lo * f, hi * f


__all__ = ["MAX_LEAVES", "Ranges", "ranges"]
