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

import math
from collections.abc import Callable

import numpy as np
from msgspec import structs

from ..compiler.linearize import linearize
from ..core.helpers import HELPERS
from ..core.ir import TRANSFORM_KINDS, LNode, Lowered, NodeKind, Program, inverse_rows
from ..core.ops import ease
from ..core.ops.deformations import twist_factor

# (program, (N, 3) float64 points) -> (N,) values: the backend's evaluation.
Evaluate = Callable[[Program, np.ndarray], np.ndarray]
# The value at the centre, lo and hi over the ball, and a bound of the slope on it.
Range = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]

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
    the balls of ``radius`` around ``centres`` ((N, 3) float64); ``slope(centres,
    radius)``: a bound of its slope on each ball; see the module docstring.
    ``leaves``: the subtrees evaluated on their own."""

    def __init__(self, root: _Piece, leaves: int) -> None:
        self.root = root
        self.leaves = leaves

    def _range(self, centres: np.ndarray, radius: float) -> Range:
        p = np.asarray(centres, np.float64)
        if not len(p):
            return (np.zeros(0),) * 4
        with np.errstate(all="ignore"):
            return self.root.range(p, _size(p), float(radius))

    def __call__(self, centres: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
        _, lo, hi, _ = self._range(centres, radius)
        return lo, hi

    def slope(self, centres: np.ndarray, radius: float) -> np.ndarray:
        return self._range(centres, radius)[3]


def _size(p: np.ndarray) -> np.ndarray:
    """max(|x|, |y|, |z|) of each point (column by column: numpy's fast loops)."""
    return np.maximum(np.maximum(np.abs(p[:, 0]), np.abs(p[:, 1])), np.abs(p[:, 2]))


def _length(v: np.ndarray) -> np.ndarray:
    """|v| of each row of (N, 3) ``v``, column by column."""
    return np.sqrt(v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1] + v[:, 2] * v[:, 2])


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
            memo[node.digest] = linearize(structs.replace(lowered, root=node), accel)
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
        if steep and node.kind in TRANSFORM_KINDS:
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
    def range(self, p: np.ndarray, size: np.ndarray, r: float) -> Range:
        """(value at p, lo, hi over the balls of radius r around p, a bound of
        the slope on them), float64; ``size``: each point's largest
        coordinate's magnitude."""
        raise NotImplementedError


class _Leaf(_Piece):
    """A subtree evaluated on its own: v +- L r (a twist's L from the ball)."""

    def __init__(self, node: LNode, compiled: Callable[[LNode], Program], evaluate: Evaluate):
        self.node = node
        self.program = compiled(node)
        self.evaluate = evaluate
        self.local = _twist_slope(node) if node.kind is NodeKind.WARP and \
            node.op == "twist" else None

    def range(self, p: np.ndarray, size: np.ndarray, r: float) -> Range:
        v = np.asarray(self.evaluate(self.program, p), np.float64)
        if self.local is not None:
            slope = np.minimum(self.node.lipschitz, self.local(p, r))
        else:
            slope = np.full(len(p), self.node.lipschitz)
        reach = slope * (r + SLACK * (size + r)) + SLACK * np.abs(v)
        return v, v - reach, v + reach, slope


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
        rho = _length(p - h[:, None] * axis)
        x = abs(rate) * np.minimum(rho + r, radius) / 2  # as twist_factor, per ball
        return np.maximum(1.0, child * (x + np.sqrt(1 + x * x)) * (1 + 1e-9))

    return slope


def _met(node: LNode, v: np.ndarray, lo: np.ndarray, hi: np.ndarray, slope: np.ndarray,
         r: float) -> Range:
    """The range met with v +- the node's own bound r, the slope with that bound
    (never wider than the global test)."""
    reach = node.lipschitz * r + SLACK * np.abs(v)
    return (v, np.maximum(lo, v - reach), np.minimum(hi, v + reach),
            np.minimum(slope, node.lipschitz))


_FLOAT4 = ("float", "float", "float", "float")


class _Fold(_Piece):
    """A union, intersection, difference, their smooth forms or a morph, folded
    left over its children as its lines are.  The slope on a ball is the
    larger child's (min, max and the smooth forms move between their
    children's gradients), or one child's where the other is farther than the
    smoothing radius above it (a union) or below it (the others) across the
    whole ball: the fold is that child there."""

    def __init__(self, node: LNode, children: list[_Piece]):
        self.node, self.children = node, children
        op = node.op
        self.smooth = _helper("sdc_smooth_union" if op == "smooth_union" else
                              "sdc_smooth_intersection", *_FLOAT4) \
            if op.startswith("smooth_") else None
        self.k = float(node.args[0]) if self.smooth is not None else 0.0

    def _step(self, a: Range, b: Range) -> Range:
        op, args = self.node.op, self.node.args
        if op in ("difference", "smooth_difference"):  # max(a, -b), smoothly
            b = (-b[0], -b[2], -b[1], b[3])
        if op == "morph":
            (t,) = args
            return tuple((1 - t) * x + t * y for x, y in zip(a, b, strict=True))
        if self.smooth is not None:
            v, lo, hi = (self.smooth(x, y, *args) for x, y in zip(a[:3], b[:3], strict=True))
        elif op == "union":
            v, lo, hi = (np.minimum(x, y) for x, y in zip(a[:3], b[:3], strict=True))
        else:
            v, lo, hi = (np.maximum(x, y) for x, y in zip(a[:3], b[:3], strict=True))
        if op in ("union", "smooth_union"):
            a_only, b_only = a[2] + self.k < b[1], b[2] + self.k < a[1]
        else:
            a_only, b_only = a[1] > b[2] + self.k, b[1] > a[2] + self.k
        slope = np.where(a_only, a[3], np.where(b_only, b[3], np.maximum(a[3], b[3])))
        return v, lo, hi, slope

    def range(self, p: np.ndarray, size: np.ndarray, r: float) -> Range:
        out = self.children[0].range(p, size, r)
        for child in self.children[1:]:
            out = self._step(out, child.range(p, size, r))
        return _met(self.node, *out, r)


class _Transition(_Piece):
    """transition_linear and transition_radial (shaders/solids.glsl).  The slope
    of (1 - w) a + w b on a ball: max over its w of |1 - w| Sa + |w| Sb, plus,
    where t is not clamped over all of it, S |grad t| max |b - a| (w moves by
    at most S |grad t| per unit); then at least the ball term's 1."""

    def __init__(self, node: LNode, children: list[_Piece]):
        self.node, self.children = node, children
        self.linear = node.op == "transition_linear"
        if self.linear:
            start, end, kind, centre, radius = node.args
            self.start = np.asarray(start, np.float64)
            self.ab = np.asarray(end, np.float64) - self.start
            self.gain = 1 / float(np.linalg.norm(self.ab))  # |grad t|
        else:
            r0, r1, kind, centre, radius = node.args
            self.r0, self.r1 = float(r0), float(r1)
            self.gain = 1 / abs(self.r1 - self.r0)
        self.kind = float(kind)
        self.centre, self.radius = np.asarray(centre, np.float64), float(radius)
        self.curve = ease.curve(ease.EASINGS[int(round(self.kind))])
        self.ease = HELPERS["sdc_ease"]

    def range(self, p: np.ndarray, size: np.ndarray, r: float) -> Range:
        a, b = (c.range(p, size, r) for c in self.children)
        # The point the ramp reads: p clamped to the ball (sdc_ball_point).
        off = p - self.centre
        d = _length(off)
        q = self.centre + off * np.minimum(1.0, self.radius / np.maximum(d, 1e-300))[:, None]
        if self.linear:
            t = (q - self.start) @ self.ab / float(self.ab @ self.ab)
        else:
            t = (np.hypot(q[:, 0], q[:, 2]) - self.r0) / (self.r1 - self.r0)
        d -= self.radius
        # The value at the centre, as sdc_transition_mix: max(mix(a, b, w), d).
        w0 = self.ease(np.clip(t, 0.0, 1.0), self.kind)
        v = np.maximum(a[0] + w0 * (b[0] - a[0]), d)
        span = r * self.gain * (1 + 1e-9)
        t_lo, t_hi = np.clip(t - span, 0.0, 1.0), np.clip(t + span, 0.0, 1.0)
        e_lo, e_hi = self.ease(t_lo, self.kind), self.ease(t_hi, self.kind)
        mid = (e_lo + e_hi) / 2
        half = self.curve.steepest * (t_hi - t_lo) / 2 + 1e-9
        w = (np.maximum(mid - half, self.curve.low), np.minimum(mid + half, self.curve.high))
        mixes = [x + y * (z - x) for x in a[1:3] for z in b[1:3] for y in w]
        lo, hi = np.minimum.reduce(mixes), np.maximum.reduce(mixes)
        mix = np.maximum.reduce([np.abs(1 - y) * a[3] + np.abs(y) * b[3] for y in w])
        spread = np.maximum(np.abs(b[2] - a[1]), np.abs(a[2] - b[1]))
        ramp = np.where(t_hi > t_lo, self.curve.steepest * self.gain * spread, 0.0)
        slope = np.maximum(mix + ramp, 1.0) * (1 + 1e-9)
        return _met(self.node, v, np.maximum(lo, d - r), np.maximum(hi, d + r), slope, r)


class _Shift(_Piece):
    """offset (d - r) and shell (|d| - t / 2): the child's slope."""

    def __init__(self, node: LNode, child: _Piece):
        self.node, self.child = node, child

    def range(self, p: np.ndarray, size: np.ndarray, r: float) -> Range:
        v, lo, hi, slope = self.child.range(p, size, r)
        (k,) = self.node.args
        if self.node.op == "offset":
            return _met(self.node, v - k, lo - k, hi - k, slope, r)
        low = np.where((lo < 0) & (hi > 0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))
        return _met(self.node, np.abs(v) - k, low - k, np.maximum(np.abs(lo), np.abs(hi)) - k,
                    slope, r)


class _Transform(_Piece):
    """A translation, permutation or affine map: the ball taken to the child's
    space (an affine map's grown by its largest singular value), the value times the
    distance factor, the slope times both."""

    def __init__(self, node: LNode, child: _Piece):
        self.node, self.child = node, child
        rows = np.array(inverse_rows(node), np.float64)
        self.matrix, self.offset = rows[:, :3], rows[:, 3]
        self.stretch = float(np.linalg.norm(self.matrix, 2)) * (1 + 1e-12)
        self.factor = 1.0 if node.scale is None else float(node.scale)

    def range(self, p: np.ndarray, size: np.ndarray, r: float) -> Range:
        q = p + self.offset if self.node.kind is NodeKind.TRANSLATE else \
            p @ self.matrix.T + self.offset
        v, lo, hi, slope = self.child.range(q, _size(q), r * self.stretch)
        f = self.factor
        return v * f, lo * f, hi * f, slope * (f * self.stretch)


__all__ = ["MAX_LEAVES", "Ranges", "ranges"]
