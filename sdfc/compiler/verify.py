"""Stage ``verify``: checks of the compiler's forms between passes.

``verify(program)`` checks an SSA program (``sdfc.compiler.linearize``): every
line's type is a ``ValueType`` and its form known; its operands' count and
types match its form (``ir.FORMS``), its builtin (``ir.BUILTINS``) or its row's
category (``ir.ROW_SIGNATURES``); every value is defined before it is read and
once, every callee (an earlier function of the same scope, or a group) before
it is called; each function's inputs and result have its scope's types; every
number's slot lies in ``Program.values`` and holds the number; the acceleration
groups' arrays agree with their grids, their texels follow each other, their
headers hold their numbers and ``Program.table`` holds all of them.
``verify_lowered(lowered)`` checks the lowered DAG (``sdfc.compiler.lower``):
kinds, ops and children against the operation table.

Both raise ``VerifyError`` naming what is wrong and where (the function and
line, the group, the node).  With ``SDFC_VERIFY=1`` (``verifying``) the
compiler runs them as it goes: ``check_node`` on each node constant folding
returns, ``verify_lowered`` at the end of ``lower``, ``verify`` at the end of
``linearize``.  The test suite turns it on.
"""

from __future__ import annotations

import math
import os
from typing import NoReturn

import numpy as np

from ..core import ops
from ..core.errors import SdfcError, UsageError, one_line
from ..core.ir import (
    AXES,
    BUILTINS,
    FORMS,
    ROW_KINDS,
    ROW_SIGNATURES,
    SCOPES,
    BlendGroup,
    Builtin,
    Callee,
    Form,
    Function,
    Group,
    HelperSpec,
    Line,
    LNode,
    Lowered,
    NodeKind,
    Program,
    Scope,
    Slot,
    ValueType,
    group_type,
    row_helpers,
)
from ..core.rows import Rows
from .accel import build as accel
from .accel.header import header


class VerifyError(SdfcError):
    """The compiler made a program or a DAG that breaks the IR's rules (a bug in sdfc)."""

    exit_code = 4

    def __init__(self, where: str, problem: str) -> None:
        self.where = where
        self.problem = problem
        super().__init__(one_line(f"sdfc built an invalid program (a bug in sdfc): "
                                  f"{where}: {problem}"))


def verifying() -> bool:
    """Whether the compiler checks its forms as it goes: $SDFC_VERIFY, 1 or 0 (the default)."""
    raw = os.environ.get("SDFC_VERIFY", "").strip()
    if raw not in ("", "0", "1"):
        raise UsageError(f"SDFC_VERIFY must be 0 or 1, got {one_line(raw)!r}")
    return raw == "1"


# ------------------------------------------------------------------ programs

_BUILTIN_NAMES = frozenset(b.value for b in Builtin)


def verify(program: Program) -> None:
    """Check ``program`` (see the module docstring); raises ``VerifyError``."""
    _check_values(program)
    groups = _check_groups(program)
    seen: set[str] = set(groups)
    for scope, functions in ((Scope.SCENE, program.functions), (Scope.BOUND, program.bound)):
        last = "sdc_scene" if scope is Scope.SCENE else "sdc_bound"
        if not functions or functions[-1].name != last:
            raise VerifyError(f"the {scope} functions", f"the last one must be {last}, got "
                              f"{[f.name for f in functions][-1:] or 'none'}")
        defined: dict[str, Function] = {}
        later = {f.name for f in functions}
        for fn in functions:
            if not isinstance(fn, Function):
                raise VerifyError(f"the {scope} functions", f"{fn!r} is no Function")
            if fn.name in seen:
                raise VerifyError(fn.name, "a second function or group of that name")
            seen.add(fn.name)
            _Checker(program, scope, fn, defined, later, groups).run()
            defined[fn.name] = fn


def _check_values(program: Program) -> None:
    values = program.values
    if not isinstance(program.slots, int) or program.slots < 0:
        raise VerifyError("Program.slots", f"a count of vec4s, got {program.slots!r}")
    if not isinstance(values, np.ndarray) or values.shape != (program.slots, 4):
        raise VerifyError("Program.values", f"an array of shape ({program.slots}, 4) "
                          f"(Program.slots vec4s), got {_shape(values)}")


class _Checker:
    """The checks of one function, line by line."""

    def __init__(self, program: Program, scope: Scope, fn: Function,
                 defined: dict[str, Function], later: set[str],
                 groups: dict[str, Group | BlendGroup]) -> None:
        self.program, self.scope, self.fn = program, scope, fn
        self.defined, self.later, self.groups = defined, later, groups
        self.types: dict[int, ValueType] = {}

    def fail(self, i: int, line: object, problem: str) -> NoReturn:
        what = f"sdc_v{line.dst} = {line.op}" if isinstance(line, Line) else repr(line)
        raise VerifyError(f"{self.fn.name}, line {i} ({what})", problem)

    def run(self) -> None:
        fn = self.fn
        sig = SCOPES[self.scope]
        inputs: list[ValueType] = []
        for i, line in enumerate(fn.lines):
            if not isinstance(line, Line):
                self.fail(i, line, "no Line")
            self.line(i, line)
            if line.form is Form.INPUT:
                k = len(inputs)
                if k != i or line.dst != i:
                    self.fail(i, line, f"the inputs come first, numbered from 0 "
                                       f"(this is input {k} at line {i})")
                if k >= len(sig.args):
                    self.fail(i, line, f"a {self.scope} function takes {len(sig.args)} "
                                       f"input{'s' * (len(sig.args) != 1)}")
                if line.type != sig.args[k]:
                    self.fail(i, line, f"input {k} of a {self.scope} function is a "
                                       f"{sig.args[k]}, not a {line.type}")
                inputs.append(line.type)
        if len(inputs) != len(sig.args):
            raise VerifyError(fn.name, f"a {self.scope} function takes {len(sig.args)} "
                              f"input{'s' * (len(sig.args) != 1)} {_types(sig.args)}, it has "
                              f"{len(inputs)}")
        if fn.result not in self.types:
            raise VerifyError(fn.name, f"its result sdc_v{fn.result} is no line of it")
        if self.types[fn.result] != sig.result:
            raise VerifyError(fn.name, f"a {self.scope} function returns a {sig.result}, "
                              f"its result sdc_v{fn.result} is a {self.types[fn.result]}")

    def line(self, i: int, line: Line) -> None:
        if not isinstance(line.type, ValueType):
            self.fail(i, line, f"its type {line.type!r} is no ValueType (one of "
                               f"{', '.join(ValueType)})")
        if not isinstance(line.op, str) or not line.op:
            self.fail(i, line, f"its op {line.op!r} is no name")
        if not isinstance(line.dst, int) or isinstance(line.dst, bool) or line.dst < 0:
            self.fail(i, line, f"its destination {line.dst!r} is no value number")
        if line.dst in self.types:
            self.fail(i, line, f"sdc_v{line.dst} is defined a second time")
        if not isinstance(line.args, tuple):
            self.fail(i, line, f"its operands {line.args!r} are no tuple")
        for a in line.args:
            if a not in self.types:
                self.fail(i, line, f"reads sdc_v{a} before it is defined")
        form = line.form
        spec = FORMS[form]
        if form is not Form.HELPER and not isinstance(line.op, Form):
            self.fail(i, line, f"the {form} form is written as the string {line.op!r}, "
                               f"not as ir.Form.{form.name}")
        if self.scope not in spec.scopes:
            self.fail(i, line, f"a {form} line in a {self.scope} function "
                               f"(it belongs in {' or '.join(spec.scopes)} functions)")
        if spec.callee is Callee.NONE and line.callee:
            self.fail(i, line, f"a {form} line calls nothing, it names {line.callee!r}")
        if form is Form.HELPER:
            args, results, slots, helpers, wrap = self.helper(i, line)
        else:
            args, results, slots = spec.args, spec.results, spec.slots
            helpers, wrap = ("",), ""
            if spec.callee is Callee.FUNCTION:
                callee = self.function(i, line)
                args = tuple(x.type for x in callee.lines if x.form is Form.INPUT)
                results = (SCOPES[self.scope].result,)
            elif spec.callee is not Callee.NONE:
                group = self.group(i, line, spec.callee)
                if form is Form.GROUP:
                    results = (group_type(group),)
        if line.helper not in helpers:
            self.fail(i, line, f"calls {line.helper or 'no helper'!r}, expected "
                               f"{' or '.join(repr(h) for h in helpers if h) or 'no helper'}")
        if line.wrap != wrap:
            self.fail(i, line, f"wrapped in {line.wrap or 'nothing'!r}, expected "
                               f"{wrap or 'no wrap'!r}")
        if form is Form.PERMUTE and not _is_axes(line.axes):
            self.fail(i, line, f"its axes {line.axes!r} are no signed permutation of x, y and "
                               f"z but the identity (such as '+y-x+z')")
        if form is not Form.PERMUTE and line.axes:
            self.fail(i, line, f"a {form} line takes no axes, it has {line.axes!r}")
        self.operands(i, line, args)
        if line.type not in results:
            self.fail(i, line, f"computes a {line.type}, expected {' or '.join(results)}")
        self.slots(i, line, slots)
        self.types[line.dst] = line.type

    def helper(self, i: int, line: Line):
        """(operand types, result types, slot widths, helpers, wrap) of a helper line."""
        if isinstance(line.op, Builtin):
            found = BUILTINS.get((self.scope, line.op))
            if found is None:
                self.fail(i, line, f"{line.op} is no builtin of {self.scope} functions")
            return self._helper_line(found, None)
        if line.op in _BUILTIN_NAMES:
            self.fail(i, line, f"the builtin {line.op!r} is written as a string, not as "
                               f"ir.Builtin.{Builtin(line.op).name}")
        row = ops.OPS_BY_NAME.get(line.op)
        if row is None:
            self.fail(i, line, f"{line.op!r} is neither a row of the operation table, nor a "
                               f"builtin, nor a form")
        if row.category == "transform":
            self.fail(i, line, f"{line.op} is a transform row: transforms are fused into "
                               f"translate, permute and affine lines")
        specs = ROW_SIGNATURES.get((self.scope, NodeKind(row.category)), ())
        fit = [k for k in specs if k.sig.result == line.type
               and (row.category != "combinator" or len(k.sig.args) == 2 + row.point)]
        if not fit:
            allowed = " or ".join(k.sig.result for k in specs) or "nothing"
            self.fail(i, line, f"a {row.category} line of a {self.scope} function computes "
                               f"{allowed}, not a {line.type}")
        return self._helper_line(fit[0], row)

    @staticmethod
    def _helper_line(spec: HelperSpec, row: ops.Op | None):
        helpers = ((spec.helper,) if spec.helper else
                   row_helpers(row, spec.rule) if row is not None and spec.rule else ())
        return spec.sig.args, (spec.sig.result,), spec.slots, helpers, spec.wrap

    def function(self, i: int, line: Line) -> Function:
        callee = self.defined.get(line.callee)
        if callee is None:
            if line.callee in self.later:
                self.fail(i, line, f"calls {line.callee} before it is defined (callees come "
                                   f"first)")
            self.fail(i, line, f"calls {line.callee!r}, which is no function of the "
                               f"{self.scope}")
        return callee

    def group(self, i: int, line: Line, kind: Callee) -> Group | BlendGroup:
        group = self.groups.get(line.callee)
        if group is None:
            self.fail(i, line, f"reads the group {line.callee!r}, which is none of "
                               f"Program.groups ({', '.join(self.groups) or 'none'})")
        if kind is Callee.BLEND_GROUP and not isinstance(group, BlendGroup):
            self.fail(i, line, f"reads the local bound of {line.callee}, which is no blend group")
        return group

    def operands(self, i: int, line: Line, args: tuple[ValueType, ...] | None) -> None:
        if args is None:
            return
        if len(line.args) != len(args):
            self.fail(i, line, f"takes {len(args)} operand{'s' * (len(args) != 1)} "
                               f"{_types(args)}, has {len(line.args)}")
        for k, (a, want) in enumerate(zip(line.args, args, strict=True)):
            if self.types[a] != want:
                self.fail(i, line, f"operand {k} (sdc_v{a}) is a {self.types[a]}, expected a "
                                   f"{want}")

    def slots(self, i: int, line: Line, widths: tuple[int, ...] | None) -> None:
        if not isinstance(line.slots, tuple):
            self.fail(i, line, f"its numbers {line.slots!r} are no tuple")
        if widths is not None and tuple(getattr(s, "width", None) for s in line.slots) != widths:
            self.fail(i, line, f"reads numbers of widths {list(widths)}, has "
                               f"{[getattr(s, 'width', s) for s in line.slots]}")
        for k, slot in enumerate(line.slots):
            problem = _slot_problem(self.program, slot)
            if problem:
                self.fail(i, line, f"number {k}: {problem}")


def _slot_problem(program: Program, slot: object) -> str:
    """What is wrong with ``slot`` as a number of ``program``, or ''."""
    if not isinstance(slot, Slot):
        return f"{slot!r} is no Slot"
    if slot.count:  # an array: whole vec4s from index on
        if not isinstance(slot.count, int) or slot.count < 0 or slot.offset or \
                slot.width != 4 or not 0 <= slot.index <= program.slots - slot.count:
            return (f"an array of {slot.count!r} vec4s from {slot.index!r} out of "
                    f"Program.slots ({program.slots})")
        if not isinstance(slot.value, Rows) or len(slot.value) != slot.count:
            return f"holds {slot.value!r}, not Rows of {slot.count} vec4s"
        stored = program.values[slot.index:slot.index + slot.count]
        if not np.array_equal(stored, slot.value.array):
            return f"holds numbers that Program.values[{slot.index}:] does not"
        return ""
    if not isinstance(slot.index, int) or not 0 <= slot.index < program.slots:
        return f"slot index {slot.index!r} out of Program.slots ({program.slots})"
    if not isinstance(slot.width, int) or not isinstance(slot.offset, int) \
            or slot.width < 1 or slot.offset < 0 or slot.offset + slot.width > 4:
        return f"offset {slot.offset!r} and width {slot.width!r} do not fit in a vec4"
    if not isinstance(slot.value, tuple) or len(slot.value) != slot.width:
        return f"holds {slot.value!r}, not {slot.width} number{'s' * (slot.width != 1)}"
    stored = program.values[slot.index, slot.offset:slot.offset + slot.width]
    if not np.array_equal(stored, np.asarray(slot.value, dtype=np.float64)):
        return (f"holds {list(slot.value)} but Program.values[{slot.index}]."
                f"{slot.swizzle()} is {stored.tolist()}")
    return ""


# ------------------------------------------------------------------ groups and the table


def _check_groups(program: Program) -> dict[str, Group | BlendGroup]:
    """Check the groups, their headers and the table; the groups by name."""
    groups: dict[str, Group | BlendGroup] = {}
    if not isinstance(program.groups, tuple):
        raise VerifyError("Program.groups", f"a tuple of groups, got {type(program.groups)}")
    if len(program.headers) != len(program.groups):
        raise VerifyError("Program.headers", f"one header per group ({len(program.groups)}), "
                          f"got {len(program.headers)}")
    at = 0
    for g, head in zip(program.groups, program.headers, strict=True):
        if not isinstance(g, (Group, BlendGroup)):
            raise VerifyError("Program.groups", f"{g!r} is no Group or BlendGroup")
        if g.name in groups:
            raise VerifyError(f"group {g.name}", "a second group of that name")
        groups[g.name] = g
        problem = _group_problem(g, at)
        if problem:
            raise VerifyError(f"group {g.name}", problem)
        _check_header(program, g, head)
        at += accel.texels(g)
    table = program.table
    if program.params_base is not None:
        if program.params_base != at:
            raise VerifyError("Program.params_base", f"the numbers follow the groups' "
                              f"{at} texels, got {program.params_base!r}")
    elif not groups:
        if table is not None:
            raise VerifyError("Program.table", "a table without groups or numbers in it")
        return groups
    if not isinstance(table, np.ndarray) or table.dtype != np.float32 or table.ndim != 3 \
            or table.shape[1:] != (accel.TEX_WIDTH, 4) or table.shape[0] < 1:
        raise VerifyError("Program.table", f"a float32 array of shape (rows, "
                          f"{accel.TEX_WIDTH}, 4), got {_shape(table)}")
    want = accel.table(list(program.groups),
                       program.values if program.params_base is not None else None)
    if want.shape != table.shape:
        raise VerifyError("Program.table", f"{want.shape[0]} rows hold the groups' texels"
                          f"{' and the numbers' if program.params_base is not None else ''}, "
                          f"got {table.shape[0]}")
    bad = np.flatnonzero(np.any(want.reshape(-1, 4) != table.reshape(-1, 4), axis=1))
    if len(bad):
        texel = int(bad[0])
        owner = next((g.name for g in program.groups
                      if g.base <= texel < g.base + accel.texels(g)), "the numbers")
        raise VerifyError("Program.table", f"texel {texel} ({owner}) holds "
                          f"{table.reshape(-1, 4)[texel].tolist()}, the groups give "
                          f"{want.reshape(-1, 4)[texel].tolist()}")
    return groups


def _group_problem(g: Group | BlendGroup, base: int) -> str:
    """What is wrong with the arrays of group ``g`` whose texels start at ``base``, or ''."""
    if g.base != base:
        return f"its texels start at {g.base!r}, after the groups before it at {base}"
    if (not isinstance(g.dims, tuple) or len(g.dims) != 3
            or not all(isinstance(n, int) and n >= 1 for n in g.dims)):
        return f"dims {g.dims!r} are not three positive cell counts"
    if not (isinstance(g.cell, float) and math.isfinite(g.cell) and g.cell > 0):
        return f"cell size {g.cell!r} is no positive number"
    if _shape(g.lo) != "(3,)" or not np.all(np.isfinite(g.lo)):
        return f"the grid's corner lo is {g.lo!r}, not three numbers"
    ncells = g.dims[0] * g.dims[1] * g.dims[2]
    n = g.data.shape[0] if isinstance(g.data, np.ndarray) and g.data.ndim == 3 else -1
    stride = g.stride
    if n < 1 or g.data.shape != (n, stride, 4):
        return f"data has shape {_shape(g.data)}, expected (children, {stride}, 4)"
    if not isinstance(g.cells, np.ndarray) or g.cells.shape != (ncells, 4):
        return (f"cells has shape {_shape(g.cells)}, expected ({ncells}, 4) for "
                f"{'x'.join(map(str, g.dims))} cells")
    if not isinstance(g.lists, np.ndarray) or g.lists.ndim != 1:
        return f"lists has shape {_shape(g.lists)}, expected (entries,)"
    counts, starts = g.cells[:, 1], g.cells[:, 0]
    if np.any(counts < 0) or np.any(counts != np.round(counts)):
        return "a cell's count is no count"
    if counts.sum() != len(g.lists):
        return f"the cells count {int(counts.sum())} entries, lists holds {len(g.lists)}"
    if np.any(starts != np.concatenate([[0], np.cumsum(counts)[:-1]])):
        cell = int(np.flatnonzero(starts != np.concatenate([[0], np.cumsum(counts)[:-1]]))[0])
        return f"cell {cell}'s list starts at {starts[cell]}, after the lists before it"
    if len(g.lists) and (np.any(g.lists != np.round(g.lists)) or g.lists.min() < 0
                         or g.lists.max() >= n):
        return f"a list entry is no index of the {n} children"
    lists_base = g.cells_base + ncells
    if isinstance(g, BlendGroup):
        if g.cells_base != g.base + stride * n or g.lists_base != lists_base:
            return (f"cells at {g.cells_base}, lists at {g.lists_base}: expected "
                    f"{g.base + stride * n} and {g.base + stride * n + ncells}")
        return ""
    if g.op not in ("union", "smooth_union"):
        return f"op {g.op!r}, expected union or smooth_union"
    if not g.kinds or any(k not in accel.KINDS for k in g.kinds):
        return f"kinds {g.kinds!r} are not primitives a group takes ({', '.join(accel.KINDS)})"
    if len(g.widths) != len(g.kinds) or len(g.layout.args) != len(g.kinds):
        return (f"{len(g.kinds)} kinds, {len(g.widths)} argument widths and "
                f"{len(g.layout.args)} argument layouts")
    if not isinstance(g.colors, np.ndarray) or g.colors.shape != (n, 4):
        return f"colors has shape {_shape(g.colors)}, expected ({n}, 4)"
    records_base = g.lists_base + len(g.lists) * (stride if g.copied else 1)
    colors_base = records_base + (0 if g.copied else n * stride)
    if (g.cells_base, g.lists_base, g.records_base, g.colors_base) != (
            g.base, lists_base, records_base, colors_base):
        return (f"cells, lists, records and colours at {g.cells_base}, {g.lists_base}, "
                f"{g.records_base}, {g.colors_base}: expected {g.base}, {lists_base}, "
                f"{records_base}, {colors_base}")
    return ""


def _check_header(program: Program, g: Group | BlendGroup, head: object) -> None:
    where = f"the header of {g.name}"
    want = header(g)
    if not isinstance(head, tuple) or [f for f, *_ in head] != [f for f, _ in want]:
        got = [f for f, *_ in head] if isinstance(head, tuple) else head
        raise VerifyError(where, f"the fields {[f for f, _ in want]}, got {got}")
    for (name, slot), (_, value) in zip(head, want, strict=True):
        problem = _slot_problem(program, slot)
        if not problem and slot.value != value:
            problem = f"holds {list(slot.value)}, the group's is {list(value)}"
        if problem:
            raise VerifyError(where, f"{name}: {problem}")


# ------------------------------------------------------------------ the lowered DAG


def verify_lowered(lowered: Lowered) -> None:
    """Check the lowered DAG (each node with ``check_node``, and the counts);
    raises ``VerifyError``."""
    if not isinstance(lowered.root, LNode):
        raise VerifyError("Lowered.root", f"{lowered.root!r} is no LNode")
    seen = {id(lowered.root)}
    digests = set()
    stack = [lowered.root]
    while stack:
        node = stack.pop()
        check_node(node)
        digests.add(node.digest)
        for c in node.children:
            if id(c) not in seen:
                seen.add(id(c))
                stack.append(c)
    if len(digests) != len(seen):
        raise VerifyError("the lowered DAG", f"{len(seen)} nodes with {len(digests)} digests: "
                          f"two nodes of the same content were not merged")
    if lowered.nodes_lowered != len(seen):
        raise VerifyError("Lowered.nodes_lowered", f"the DAG has {len(seen)} nodes, the count "
                          f"says {lowered.nodes_lowered}")


def check_node(node: LNode) -> None:
    """Check one lowered node against the operation table: its kind, its op, the
    number and kinds of its children, its arguments' shape where the compiler
    makes them; raises ``VerifyError``."""
    where = f"lowered node {getattr(node, 'op', node)!r}"
    if not isinstance(node, LNode):
        raise VerifyError(where, "no LNode")
    if not isinstance(node.kind, NodeKind):
        raise VerifyError(where, f"its kind {node.kind!r} is no NodeKind (one of "
                          f"{', '.join(NodeKind)})")
    if not isinstance(node.digest, bytes) or not node.digest:
        raise VerifyError(where, "not interned (no digest)")
    if not isinstance(node.children, tuple) or not all(isinstance(c, LNode)
                                                       for c in node.children):
        raise VerifyError(where, "its children are no tuple of lowered nodes")
    if isinstance(node.lipschitz, bool) or not isinstance(node.lipschitz, (int, float)) \
            or not node.lipschitz >= 0:
        raise VerifyError(where, f"its Lipschitz bound {node.lipschitz!r} is no bound")
    n = len(node.children)
    if node.kind in ROW_KINDS:
        spec = ops.OPS_BY_NAME.get(node.op)
        if spec is None:
            raise VerifyError(where, "no row of the operation table")
        if spec.category != node.kind:
            raise VerifyError(where, f"a {spec.category} row in a node of kind {node.kind}")
        top = spec.max_children if spec.max_children is not None else math.inf
        if not spec.min_children <= n <= top:
            raise VerifyError(where, f"{n} children, its row takes {spec.arity_text()}")
        if node.lean and spec.lean is None:
            raise VerifyError(where, "marked lean, its row has no lean form")
        fields = [c.kind is NodeKind.FIELD for c in node.children]
        if node.kind is NodeKind.BLEND and not all(fields):
            raise VerifyError(where, "a blend of children that are not fields")
        if node.kind is not NodeKind.BLEND and any(fields):
            raise VerifyError(where, "a field below a node that is no blend")
        return
    if node.kind is NodeKind.PERMUTE:
        if not _is_axes(node.op):
            raise VerifyError(where, f"a permute node's op is its signed axes (such as "
                                     f"'+y-x+z'), not {node.op!r}")
    elif node.op != node.kind:
        raise VerifyError(where, f"a {node.kind} node's op is {node.kind}")
    if n != 1:
        raise VerifyError(where, f"{n} children, a {node.kind} node has 1")
    if node.children[0].kind is NodeKind.FIELD:
        raise VerifyError(where, "a field below a node that is no blend")
    if node.kind is NodeKind.TRANSLATE:
        ok = len(node.args) == 1 and _numbers(node.args[0], 3)
    elif node.kind is NodeKind.AFFINE:
        ok = len(node.args) == 3 and all(_numbers(row, 4) for row in node.args)
    elif node.kind is NodeKind.PERMUTE:
        ok = node.args == () or (len(node.args) == 1 and _numbers(node.args[0], 3))
    else:  # paint
        ok = len(node.args) == 1 and _numbers(node.args[0], 3)
    if not ok:
        shape = {NodeKind.TRANSLATE: "(offset,)", NodeKind.AFFINE: "three rows of 4 numbers",
                 NodeKind.PERMUTE: "() or (offset,)", NodeKind.PAINT: "(colour,)"}[node.kind]
        raise VerifyError(where, f"its arguments are {shape}, got {node.args!r}")


def _is_axes(axes: object) -> bool:
    """Whether ``axes`` is the signed axes of a permutation other than the identity."""
    if not isinstance(axes, str) or len(axes) != 6 or axes == "+x+y+z":
        return False
    return (all(s in "+-" for s in axes[::2]) and sorted(axes[1::2]) == list(AXES))


def _numbers(x: object, n: int) -> bool:
    return (isinstance(x, tuple) and len(x) == n
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in x))


def _shape(x: object) -> str:
    return str(x.shape) if isinstance(x, np.ndarray) else type(x).__name__


def _types(types: tuple[ValueType, ...]) -> str:
    return "(" + ", ".join(types) + ")"
