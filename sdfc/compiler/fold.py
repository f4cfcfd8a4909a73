"""Constant folding, the step of ``lower`` that replaces a lowered node by a
simpler one computing exactly the same field.

The rules come from the operation table (``Op.identity``, ``Op.flatten``):

- a node whose row says it is one of its children at its parameters (an offset
  by 0, a displacement or a noise warp of amplitude 0, an elongation by 0) is
  that child;
- a node whose row has a lean form for its parameters (``Op.lean``: a
  displacement or a noise warp with no region) is computed by that helper,
  which leaves the unused code out of the shader;
- a transform that is the identity (a translation by 0, a rotation by 0
  degrees, a scale by 1) is its child, and so is one that closes a chain whose
  fused matrix is exactly the identity with no distance factor other than 1;
- a fused rotation by quarter turns about the axes (an inverse matrix whose
  linear part is a signed permutation) is a ``permute`` node: its code takes
  the coordinates in another order and sign, and reads and multiplies no
  number (the offset after it, if not 0, is a translation's); a chain of
  rotations that cancel leaves a translation;
- a plain, unpainted child of the same op gives an ``any`` combinator (union,
  intersection) its children in its place: min and max are associative, and the
  last of equal children wins in either grouping, colour included; a ``first``
  one (difference, the smooth blends) takes the children of a first child of the
  same op and the same arguments, since linearize folds children left to right.
  A child reached from several places (a definition used twice) stays whole, so
  that it still becomes one function.

Not folded, because the field would change: twist, bend and taper at rate 0
still clamp the point to their region and take the max with its distance; the
smooth blends refuse radius 0 (their formula divides by it); a shell is never
of thickness 0; a morph at t = 0 or 1 would tighten the bounds that parents
derive numbers from.

Every fold keeps the bounding box and the Lipschitz bound the node had (so the
numbers parents derive from them, and the tracer's step, do not change): one
that would change them is not made.  The exactness becomes the folded node's
own, which is the truth about the field.  (A union or intersection of one child
cannot be built, so there is no rule for it.)

Folding on a number makes the program's shape depend on that number.  An
animation must compile every frame to the same program, so ``held`` names the
nodes whose numbers change over time (``Timeline.animated_nodes``): no fold
reads a number of theirs, nor of a transform fused with theirs.  The nesting
of plain unions and intersections depends on no number and always folds.

A hard union of many primitives beside members an acceleration grid cannot
take (a ground plane) gets those primitives as a union of its own
(``accel.build.regroup``), so that a flat scene file still gets its grid.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Collection, Sequence

import numpy as np
from msgspec.structs import replace

from ..core.ir import TRANSFORM_KINDS, LNode, NodeKind, signed_axes
from ..core.nodes import Node
from .accel.build import regroup
from .verify import check_node, verifying

_EYE4 = np.eye(4)
_IDENTITY_ROWS = tuple(tuple(row) for row in _EYE4[:3])


class Folder:
    """Folds and interns each node as ``lower`` makes it; ``enabled`` False
    interns only (the unfolded lowering, for comparisons)."""

    def __init__(self, intern: Callable[[LNode], LNode], root: Node,
                 held: Collection[bytes] = (), enabled: bool = True) -> None:
        self.intern = intern
        self.held = frozenset(held)  # digests of the scene's nodes whose numbers move
        self.enabled = enabled
        self.live: set[bytes] = set()  # lowered nodes holding numbers that move
        # Subtrees reached from several places stay whole: each becomes one function.
        uses: Counter[bytes] = Counter()
        for node in root.unique():
            uses.update(c.digest for c in node.children)
        self.shared = frozenset(d for d, n in uses.items() if n > 1)
        # Combinators their parent surely takes the children of: each is left
        # as it is and the parent walks down to them (``_flatten``), since
        # flattening every level of a chain of n binary nodes costs n^2.
        self.absorbed = frozenset(
            c.digest for n in root.unique() if n.spec.flatten and n.digest not in self.held
            for i, c in enumerate(n.children)
            if c.op == n.op and c.color is None and c.digest not in self.shared
            and c.digest not in self.held
            and (n.spec.flatten == "any" or (i == 0 and c.param_dict() == n.param_dict())))

    def __call__(self, node: Node, kids: Sequence[LNode], low: LNode) -> LNode:
        """The interned, folded form of ``low``, the lowering of ``node`` over ``kids``."""
        own = node.digest in self.held
        folded = (fold(node, kids, low, own, self.live, self.shared, self.absorbed)
                  if self.enabled and node.digest not in self.absorbed else low)
        out = self.intern(regroup(folded, self.intern) if self.enabled else folded)
        if verifying():
            check_node(out)
        if own or _fused_live(kids, low, self.live):
            self.live.add(out.digest)
        return out


def fold(node: Node, kids: Sequence[LNode], low: LNode, held: bool = False,
         live: Collection[bytes] = (), shared: Collection[bytes] = (),
         absorbed: Collection[bytes] = ()) -> LNode:
    """``low`` (the lowering of ``node`` over ``kids``) folded one step: its
    children are folded already, but for ``absorbed`` ones (scene nodes left
    for this node to flatten through).  ``held``: fold on none of the node's
    numbers; ``live``: lowered nodes whose numbers must not be read either;
    ``shared``: children (scene nodes) not to flatten."""
    spec = node.spec
    if spec.expand is not None:  # its expansion was folded as it was lowered
        return low
    if not held:
        child = None
        if spec.category == "transform":
            if np.array_equal(spec.affine(node.param_dict()), _EYE4):
                child = kids[0]  # the node alone moves nothing (and scales by 1)
            elif not _fused_live(kids, low, live) and _is_identity(low):
                child = low.children[0]  # the chain it closes comes back home
        elif spec.identity is not None:
            index = spec.identity(node.param_dict())
            child = kids[index] if index is not None else None
        if child is not None and _same_bounds(low, child):
            return child
        if spec.category == "transform" and not _fused_live(kids, low, live):
            low = _permuted(low)
        if spec.lean is not None:
            params = node.param_dict()
            if spec.lean.when(params):
                return replace(low, args=spec.lean.prepare(params, kids), lean=True,
                               digest=b"")
    if spec.flatten:
        return _flatten(node, low, held, live, shared, absorbed)
    return low


def _fused_live(kids: Sequence[LNode], low: LNode, live: Collection[bytes]) -> bool:
    """Whether ``low`` is a transform fused with one whose numbers move."""
    return (low.kind in TRANSFORM_KINDS and bool(kids) and kids[0].kind in TRANSFORM_KINDS
            and kids[0].digest in live)


def _is_identity(low: LNode) -> bool:
    """Whether a lowered transform maps every point to itself, distance unscaled."""
    if low.kind not in TRANSFORM_KINDS or low.scale not in (None, 1.0):
        return False
    if low.forward is None or not np.array_equal(low.forward, np.eye(4)):
        return False
    if low.kind is NodeKind.TRANSLATE:
        return not any(low.args[0])
    return low.args == _IDENTITY_ROWS


def _permuted(low: LNode) -> LNode:
    """An affine node whose matrix turns by quarter turns as a ``permute`` node
    (a ``translate`` one where the turns cancel), else ``low``: the same field
    at every finite point, bit for bit (a product of a finite float by 0 or 1,
    and a sum with 0, change nothing), the same box and bounds."""
    if low.kind is not NodeKind.AFFINE or low.scale is not None:
        return low
    rows = np.asarray(low.args, dtype=np.float64)
    offset = tuple(float(-x) for x in rows[:, 3])
    if np.array_equal(rows[:, :3], _EYE4[:3, :3]):
        return replace(low, kind=NodeKind.TRANSLATE, op=NodeKind.TRANSLATE, args=(offset,),
                       digest=b"")
    axes = signed_axes(rows[:, :3])
    if axes is None:
        return low
    return replace(low, kind=NodeKind.PERMUTE, op=axes, args=(offset,) if any(offset) else (),
                   digest=b"")


def _same_bounds(low: LNode, child: LNode) -> bool:
    """Whether the child carries the node's box and Lipschitz bound: the numbers
    parents derive from them, and the tracer's step, stay the same."""
    return (low.lipschitz == child.lipschitz and np.array_equal(low.bounds[0], child.bounds[0])
            and np.array_equal(low.bounds[1], child.bounds[1]))


def _flatten(node: Node, low: LNode, held: bool, live: Collection[bytes],
             shared: Collection[bytes], absorbed: Collection[bytes] = ()) -> LNode:
    spec = node.spec
    out: list[LNode] = []
    changed = False
    for i, (written, child) in enumerate(zip(node.children, low.children, strict=True)):
        # ``written``: a macro row lowered to a union (a polyline) keeps its own bounds.
        same = (written.op == node.op and child.kind is NodeKind.COMBINATOR and child.op == node.op
                and written.digest not in shared)
        if same and (spec.flatten == "any" or (
                i == 0 and child.args == low.args
                and not (low.args and (held or child.digest in live)))):
            out.extend(_taken(written, child, absorbed))
            changed = True
        else:
            out.append(child)
    if not changed:
        return low
    params = node.param_dict()
    folded = LNode(low.kind, low.op, low.args, tuple(out),
                   lipschitz=spec.lipschitz(params, out), exact=spec.exact(params, out),
                   bounds=spec.bounds(params, out))
    return folded if _same_bounds(low, folded) else low


def _taken(written: Node, child: LNode, absorbed: Collection[bytes]) -> list[LNode]:
    """The children a flattening parent takes from ``child``, the lowering of
    ``written``: its children, and through each absorbed one among them (left
    unflattened by its own fold) that one's, in order."""
    out: list[LNode] = []
    stack: list[tuple[Node | None, LNode]] = [(written, child)]
    while stack:
        w, c = stack.pop()
        if w is None:  # a child taken as it is
            out.append(c)
        elif w.digest in absorbed:  # its children, through the absorbed ones
            stack.extend((sw if sw.digest in absorbed else None, sc)
                         for sw, sc in reversed(list(zip(w.children, c.children,
                                                         strict=True))))
        else:  # flattened by its own fold already
            stack.extend((None, sc) for sc in reversed(c.children))
    return out
