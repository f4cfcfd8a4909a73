"""Stage ``linearize``: lowered DAG -> SSA lines grouped in functions.

Point values (vec3) and distance values (vec4: distance and colour) are kept
apart.  A lowered node reached from several places (that is not a single
primitive) becomes a function of its own, called from each place, so the code
stays as small as the DAG.  Every number becomes a ``Slot`` of one packed
array of vec4s: the generated text depends on the shape of the scene only.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from ..core import ops
from ..core.errors import SceneError
from ..core.ir import (
    BUILTINS,
    LEAF,
    Builtin,
    Form,
    Function,
    Line,
    NodeKind,
    Program,
    Scope,
    Slot,
    ValueType,
    callees_first,
)
from ..core.rows import Rows, as_array, is_array
from .accel import build as accel_mod
from .accel.header import header
from .lower import LNode, Lowered
from .segment import bound_functions, permute
from .verify import verify, verifying

POINT, DIST, FIELD, SCALAR = ValueType.POINT, ValueType.DIST, ValueType.FIELD, ValueType.SCALAR

# The most vec4s of numbers read from the uniform array sdc_p: WebGL2
# guarantees a fragment shader 224 uniform vectors (GL 3.3: 1024 components,
# 256 vectors), and the tracer's own inputs take about 40 of them with eight
# lights.  Beyond it the numbers are texels of the table (sdc_table), so that
# a large written-out scene still links ("too many fragment shader default
# uniform block components" otherwise).
PARAM_VECTORS = 160
# The most SSA lines a scene may write out.  GL drivers compile a shader in
# time and memory that grow faster than its size: on llvmpipe (2 busy cores)
# the written-out smooth union of bench_scale.py's 300 spheres, boxes and capsules
# (900 lines) took 15 s to compile and link, of 1,000 (3,000 lines) 99 s, and
# 3,000 twisted boxes (9,000 lines) were still compiling after 3 minutes with
# 14 GB of memory.  A larger scene is refused before anything compiles, with
# what to do (tests/test_scale.py).
MAX_LINES = 4096


class _Packer:
    """Best-fit packing of numbers into vec4 slots (a float fills the spare
    component a vec3 left), in constant time per number; an array argument
    takes whole slots of its own, kept as one numpy block."""

    def __init__(self) -> None:
        self.used: list[int] = []  # per slot, the floats taken
        self.rows: dict[int, list[float]] = {}  # the slots of single numbers
        self.arrays: list[tuple[int, np.ndarray]] = []  # (first slot, its rows)
        self.memo: dict[tuple, Slot] = {}
        self.free: dict[int, list[int]] = {1: [], 2: [], 3: []}  # spare floats -> slots

    def put(self, owner: bytes, k: object, value) -> Slot:
        key = (owner, k)
        if key in self.memo:
            return self.memo[key]
        if is_array(value):
            return self._put_array(key, value)
        vals = tuple(float(v) for v in value) if isinstance(value, tuple) else (float(value),)
        w = len(vals)
        spare = next((c for c in range(w, 4) if self.free[c]), None)
        if spare is None:
            i = len(self.used)
            self.used.append(0)
            self.rows[i] = [0.0] * 4
        else:
            i = self.free[spare].pop()
        off = self.used[i]
        self.rows[i][off:off + w] = vals
        self.used[i] += w
        if self.used[i] < 4:
            self.free[4 - self.used[i]].append(i)
        slot = Slot(i, off, w, vals)
        self.memo[key] = slot
        return slot

    def _put_array(self, key: tuple, rows: Rows | tuple) -> Slot:
        """An array of vec4s (``Rows`` or a tuple of 4-tuples): whole slots of its
        own, in order, its value the Rows."""
        i = len(self.used)
        value = rows if isinstance(rows, Rows) else Rows(as_array(rows))
        self.used.extend([4] * len(value))
        self.arrays.append((i, value.array))
        slot = Slot(i, 0, 4, value, len(value))
        self.memo[key] = slot
        return slot

    def values(self) -> np.ndarray:
        """The packed numbers, (slots, 4) float64."""
        out = np.zeros((len(self.used), 4), np.float64)
        if self.rows:
            out[np.fromiter(self.rows, np.int64, len(self.rows))] = list(self.rows.values())
        for first, table in self.arrays:
            out[first:first + len(table)] = table
        return out


def schedule(lines: tuple[Line, ...] | list[Line], result: int) -> tuple[Line, ...]:
    """The lines in the order of first need: the inputs first, then each line
    right after the lines it reads, depth first from ``result``, left operand
    first (unused lines last).  Any such order computes the same values; this
    one keeps few values alive at once, so a fold of many children evaluates
    each child just before it is folded in instead of all children first
    (llvmpipe drew a 12-child smooth union 15% faster so: fewer spills of its
    SIMD registers)."""
    by_dst = {line.dst: line for line in lines}
    out = [line for line in lines if line.form is Form.INPUT]
    placed = {line.dst for line in out}
    stack: list[tuple[int, bool]] = [(result, False)]
    while stack:
        dst, ready = stack.pop()
        if dst in placed:
            continue
        line = by_dst[dst]
        if ready:
            placed.add(dst)
            out.append(line)
            continue
        stack.append((dst, True))
        stack.extend((a, False) for a in reversed(line.args) if a not in placed)
    out.extend(line for line in lines if line.dst not in placed)
    return tuple(out)


def _finish(node: LNode, point: int, slots: tuple, kids: list[int], emit, packer) -> int:
    """Emit the lines that combine a node's evaluated children; returns its value."""
    if node.kind is NodeKind.COMBINATOR:
        spec = ops.get(node.op)
        dst = kids[0]
        for k in kids[1:]:
            dst = emit(DIST, node.op, (dst, k, point) if spec.point else (dst, k), slots,
                       helper=spec.glsl)
        return dst
    if node.kind is NodeKind.MODIFIER:
        return emit(DIST, node.op, (kids[0], point), slots, helper=node.helper)
    if node.kind is NodeKind.BLEND:
        total = kids[0]
        for k in kids[1:]:
            total = _builtin(emit, Builtin.ADD, (total, k))
        return emit(DIST, node.op, (total,), slots, helper=ops.get(node.op).glsl, wrap=LEAF)
    if node.kind is NodeKind.PAINT:
        return _builtin(emit, Builtin.PAINT, (kids[0],), slots)
    if node.kind is NodeKind.WARP:
        post = ops.get(node.op).post
        if post is None:
            return kids[0]
        bound = emit(SCALAR, node.op, (point,), slots, helper=post.glsl)
        return _builtin(emit, Builtin(post.mode), (kids[0], bound))
    if node.scale is not None:  # translate / affine that scales
        factor = packer.put(node.digest, "scale", node.scale)
        return _builtin(emit, Builtin.SCALE_DIST, (kids[0],), (factor,))
    return kids[0]


def _builtin(emit, op: Builtin, args: tuple, slots: tuple = ()) -> int:
    """Emit a line of the compiler's own helper ``op`` (``ir.BUILTINS``) in a scene function."""
    spec = BUILTINS[Scope.SCENE, op]
    return emit(spec.sig.result, op, args, slots, helper=spec.helper, wrap=spec.wrap)


def linearize(lowered: Lowered, accel: str = "auto") -> Program:
    """Turn the lowered DAG into SSA functions (pure).  ``accel`` is the
    strategy for large unions (``accel.STRATEGIES``): ``auto`` puts those of
    ``accel.GROUP_MIN`` or more primitives on a grid, ``grid`` every eligible
    one, ``inline`` none."""
    if accel not in accel_mod.STRATEGIES:
        raise ValueError(f"unknown acceleration {accel!r}; expected one of "
                         f"{', '.join(accel_mod.STRATEGIES)}")
    groups: dict[bytes, accel_mod.Group | accel_mod.BlendGroup] = {}
    headers: dict[str, tuple[tuple[str, Slot], ...]] = {}  # accel/header.py, per group
    group_base = [0]
    uses: Counter[bytes] = Counter()
    stack, seen = [lowered.root], {lowered.root.digest}
    while stack:
        node = stack.pop()
        for c in node.children:
            uses[c.digest] += 1
            if c.digest not in seen:
                seen.add(c.digest)
                stack.append(c)

    packer = _Packer()
    functions: list[Function] = []
    names: dict[bytes, str] = {}
    # Bodies are emitted callee-first: a node is queued as a function when first
    # met, and its body compiled before any function that calls it is finished.
    pending: list[LNode] = []

    def is_function(node: LNode) -> bool:
        # A primitive or a blob's field is one helper line: written again where
        # it is used (a field's vec2 also has no place among the functions,
        # which return distance values).
        return uses[node.digest] > 1 and node.kind not in (NodeKind.PRIMITIVE, NodeKind.FIELD)

    def body(top: LNode, name: str) -> Function:
        lines: list[Line] = [Line(0, POINT, Form.INPUT, ())]
        memo: dict[tuple[bytes, int], int] = {}
        counter = [1]

        def emit(type_: ValueType, op: str, args: tuple, slots: tuple = (), callee: str = "",
                 helper: str = "", wrap: str = "", axes: str = "") -> int:
            dst = counter[0]
            counter[0] += 1
            lines.append(Line(dst, type_, op, args, slots, callee, helper, wrap, axes))
            return dst

        results: list[int] = []
        # Work items: ("eval", node, point, is_top) or ("finish", node, point, slots).
        work: list[tuple] = [("eval", top, 0, True)]
        while work:
            item = work.pop()
            if item[0] == "eval":
                _, node, point, is_top = item
                key = (node.digest, point)
                if key in memo:
                    results.append(memo[key])
                    continue
                builder = accel_mod.group_of(node, accel)
                if builder is not None:
                    if node.digest not in groups:
                        g = builder(node, f"sdc_group{len(groups)}", group_base[0])
                        group_base[0] += accel_mod.texels(g)
                        groups[node.digest] = g
                        headers[g.name] = tuple(
                            (f, packer.put(node.digest, ("grid", f), v)) for f, v in header(g))
                    g = groups[node.digest]
                    if isinstance(g, accel_mod.BlendGroup):  # the group sums the fields
                        slots = tuple(packer.put(node.digest, k, a)
                                      for k, a in enumerate(node.args))
                        total = emit(FIELD, Form.GROUP, (point,), callee=g.name)
                        dst = _finish(node, point, slots, [total], emit, packer)
                    else:
                        dst = emit(DIST, Form.GROUP, (point,), callee=g.name)
                    memo[key] = dst
                    results.append(dst)
                    continue
                if not is_top and is_function(node):
                    if node.digest not in names:
                        names[node.digest] = f"sdc_node{len(names)}"
                        pending.append(node)
                    dst = emit(DIST, Form.CALL, (point,), callee=names[node.digest])
                    memo[key] = dst
                    results.append(dst)
                    continue
                slots = tuple(packer.put(node.digest, k, a) for k, a in enumerate(node.args))
                if node.kind is NodeKind.PRIMITIVE:
                    dst = emit(DIST, node.op, (point,), slots, helper=ops.get(node.op).glsl,
                               wrap=LEAF)
                    memo[key] = dst
                    results.append(dst)
                    continue
                if node.kind is NodeKind.FIELD:
                    dst = emit(FIELD, node.op, (point,), slots, helper=ops.get(node.op).glsl)
                    memo[key] = dst
                    results.append(dst)
                    continue
                work.append(("finish", node, point, slots))
                if node.kind is NodeKind.TRANSLATE:
                    inner = emit(POINT, Form.TRANSLATE, (point,), slots)
                    work.append(("eval", node.children[0], inner, False))
                elif node.kind is NodeKind.AFFINE:
                    inner = _builtin(emit, Builtin.AFFINE, (point,), slots)
                    work.append(("eval", node.children[0], inner, False))
                elif node.kind is NodeKind.PERMUTE:
                    inner = permute(emit, node, point, slots)
                    work.append(("eval", node.children[0], inner, False))
                elif node.kind is NodeKind.WARP:
                    inner = emit(POINT, node.op, (point,), slots, helper=node.helper)
                    work.append(("eval", node.children[0], inner, False))
                else:  # comb, mod, blend, paint: children at the same point
                    for c in reversed(node.children):
                        work.append(("eval", c, point, False))
            else:
                _, node, point, slots = item
                n = len(node.children)
                kids = results[len(results) - n:]
                del results[len(results) - n:]
                dst = _finish(node, point, slots, kids, emit, packer)
                memo[(node.digest, point)] = dst
                results.append(dst)
        comment = f"{top.kind} {top.op}" if top.kind is NodeKind.PERMUTE else top.op
        return Function(name, schedule(lines, results[-1]), results[-1], comment, top.digest)

    main = body(lowered.root, "sdc_scene")
    done: dict[str, Function] = {}
    order: list[str] = []
    while pending:
        node = pending.pop(0)
        name = names[node.digest]
        done[name] = body(node, name)
        order.append(name)
    functions = [done[n] for n in callees_first(done, order)] + [main]
    written = sum(len(f.lines) for f in functions)
    if written > MAX_LINES:
        raise SceneError("/scene", f"a scene of at most {MAX_LINES} lines of shader code "
                         f"written out (this one has {written}; GL drivers take minutes and "
                         f"gigabytes to compile that): {accel_mod.refusal(lowered.root)}",
                         show_got=False)

    blends = {k: g for k, g in groups.items() if isinstance(g, accel_mod.BlendGroup)}
    bound = bound_functions(lowered, packer.put, set(groups) - set(blends), blends)
    values = packer.values()
    found = tuple(groups.values())
    heads = tuple(headers[g.name] for g in found)
    if len(values) > PARAM_VECTORS:
        program = Program(tuple(functions), len(values), values, lowered, bound, found,
                          accel_mod.table(list(found), values), group_base[0], heads)
    else:
        program = Program(tuple(functions), len(values), values, lowered, bound, found,
                          accel_mod.table(list(found)) if found else None, headers=heads)
    if verifying():
        verify(program)
    return program
