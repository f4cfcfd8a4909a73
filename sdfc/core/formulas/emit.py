"""Python source for a helper overload, vectorized over points.

A GLSL helper runs once per pixel; its Python form runs once for a whole array
of points.  Each value is either *uniform* (the same for every point: a
parameter, a literal, a loop counter; a Python or numpy scalar, or a (w,) array
for a vector) or *varying* (one per point: (N,) for a scalar, (N, w) for a
vector).  A function is specialized on which of its parameters vary; the
uniform control flow (loops, conditions on parameters) becomes Python control
flow, and control flow on varying conditions becomes masks: both branches run,
each assignment keeps its old value where the mask is off, an early return
stores its value for the masked points and keeps them off afterwards, and a
break does the same for the rest of its loop.

The source calls ``_M``, a namespace of numpy primitives (``runtime.NUMPY``) or
of the same primitives on dual numbers (``runtime.DUAL``), so one text gives the
values and, run on duals, their derivatives.
"""

from __future__ import annotations

from msgspec import Struct, field

from .syntax import (
    Assign,
    Binary,
    Break,
    Call,
    Decl,
    Expr,
    ExprStmt,
    For,
    FormulaError,
    If,
    Index,
    Name,
    Num,
    Return,
    Stmt,
    Swizzle,
    Ternary,
    Unary,
)
from .types import FLOAT, Overload, Type, parse_type

ROW_OPS = {"+": "row_add", "-": "row_sub", "*": "row_mul", "/": "row_div"}


def spec_name(ov: Overload, varying: tuple[bool, ...]) -> str:
    return ov.key + "__" + "".join("V" if v else "U" for v in varying)


def _var(name: str) -> str:
    return "v_" + name


# ---------------------------------------------------------------- uniformity

class _Flow(Struct):
    """What the uniformity pass learns of a function specialization."""

    varying: set[str]
    divergent_loops: set[int] = field(default_factory=set)  # id() of For statements
    varying_return: bool = False


def _vary(e: Expr, varying: set[str]) -> bool:
    if isinstance(e, Num):
        return False
    if isinstance(e, Name):
        return e.name in varying
    if isinstance(e, Unary):
        return _vary(e.operand, varying)
    if isinstance(e, Binary):
        return _vary(e.left, varying) or _vary(e.right, varying)
    if isinstance(e, Ternary):
        return any(_vary(x, varying) for x in (e.cond, e.then, e.other))
    if isinstance(e, Swizzle):
        return _vary(e.base, varying)
    if isinstance(e, Index):
        return _vary(e.base, varying) or _vary(e.index, varying)
    if isinstance(e, Call):
        return any(_vary(a, varying) for a in e.args)
    raise AssertionError(type(e))


def _target_name(e: Expr) -> str:
    return e.name if isinstance(e, Name) else e.base.name  # type: ignore[union-attr]


def analyse(ov: Overload, varying_params: tuple[bool, ...]) -> _Flow:
    """Which variables vary, which loops diverge, whether a return is masked:
    passes over the body until nothing more becomes varying."""
    flow = _Flow({p.name for p, v in zip(ov.fn.params, varying_params, strict=True) if v})
    while True:
        before = (len(flow.varying), len(flow.divergent_loops), flow.varying_return)
        _pass(ov.fn.body, flow, False, None)
        if (len(flow.varying), len(flow.divergent_loops), flow.varying_return) == before:
            return flow


def _pass(stmts: list[Stmt], flow: _Flow, masked: bool, loop: For | None) -> bool:
    """One pass over a block; ``masked``: under a varying condition.  Returns
    whether the block may leave some points (a masked return or break)."""
    diverged = False
    for s in stmts:
        here = masked or diverged
        if isinstance(s, Decl):
            if here or (s.init is not None and _vary(s.init, flow.varying)):
                flow.varying.add(s.name)
        elif isinstance(s, Assign):
            name = _target_name(s.target)
            if here or (s.value is not None and _vary(s.value, flow.varying)) or (
                    isinstance(s.target, Index) and _vary(s.target.index, flow.varying)):
                flow.varying.add(name)
            if s.value is not None and isinstance(s.value, Call):
                _mark_outs(s.value, flow, here)
        elif isinstance(s, ExprStmt):
            _mark_outs(s.expr, flow, here)
        elif isinstance(s, If):
            inner = here or _vary(s.cond, flow.varying)
            a = _pass(s.then, flow, inner, loop)
            b = _pass(s.other, flow, inner, loop)
            diverged = diverged or a or b
        elif isinstance(s, For):
            div = id(s) in flow.divergent_loops
            if _pass(s.body, flow, here or div, s):
                flow.divergent_loops.add(id(s))
            if id(s) in flow.divergent_loops and flow.varying_return:
                diverged = True
        elif isinstance(s, Return):
            if here:
                flow.varying_return = True
                diverged = True
            return diverged
        elif isinstance(s, Break):
            return diverged or here
    return diverged


def _mark_outs(e: Expr, flow: _Flow, here: bool) -> None:
    if not isinstance(e, Call) or e.overload is None:
        return
    vary = here or any(_vary(a, flow.varying) for a in e.args)
    for p, a in zip(e.overload.fn.params, e.args, strict=True):
        if p.out and vary:
            flow.varying.add(a.name)  # type: ignore[attr-defined]


# ---------------------------------------------------------------- emission

class _Ctx(Struct):
    mask: str | None            # the points that run this code (None: all)
    loop_mask: str | None = None  # the mask at the top of the innermost loop body
    brk: str | None = None      # the innermost divergent loop's break mask


class _Emitter:
    def __init__(self, ov: Overload, varying: tuple[bool, ...], need) -> None:
        self.ov = ov
        self.flow = analyse(ov, varying)
        self.need = need  # need(overload, varying) -> the callee's Python name
        self.lines: list[str] = []
        self.n = 0
        self.decl_mask: dict[str, str | None] = {}
        self.types: dict[str, Type] = {}
        self.outs = [p.name for p in ov.fn.params if p.out]

    def fail(self, node, message: str) -> FormulaError:
        return FormulaError(f"{self.ov.fn.file}:{node.line}", message)

    def tmp(self, stem: str) -> str:
        self.n += 1
        return f"_{stem}{self.n}"

    def emit(self, depth: int, text: str) -> None:
        self.lines.append("    " * depth + text)

    def vary(self, e: Expr) -> bool:
        return _vary(e, self.flow.varying)

    # -- the function
    def source(self, name: str) -> str:
        fn = self.ov.fn
        params = [p for p in fn.params if not p.out]
        # _dt: the float dtype the caller runs in, handed down to every callee.
        self.emit(0, f"def {name}({', '.join(['_dt'] + [_var(p.name) for p in params])}):")
        for p, t in zip(fn.params, self.ov.params, strict=True):
            self.types[p.name] = t
            self.decl_mask[p.name] = None
            if p.out:
                self.emit(1, f"{_var(p.name)} = {self.zero(t)}")
            elif t.array is not None:
                self.emit(1, f"{_var(p.name)} = list({_var(p.name)})")
        if self.flow.varying_return:
            self.emit(1, f"_ret = {self.zero(self.ov.ret)}")
            self.emit(1, "_done = False")
        self.block(fn.body, _Ctx(None), 1)
        if self.flow.varying_return:
            self.emit(1, f"return {self.result('_ret')}")
        elif not fn.body or not isinstance(fn.body[-1], Return):
            if self.ov.ret.base != "void":
                raise self.fail(fn, f"{fn.name} may end without a return")
            self.emit(1, f"return {self.result('None')}")
        return "\n".join(self.lines) + "\n"

    def result(self, value: str) -> str:
        return ", ".join([value] + [_var(o) for o in self.outs]) if self.outs else value

    def zero(self, t: Type) -> str:
        one = {"float": "_dt.type(0)", "int": "0", "uint": "_M.U32(0)", "bool": "False"}[t.base]
        if t.width > 1:
            one = f"_M.splat({t.width}, {one})"
        if t.array is not None:
            return f"[{one}] * {t.array}"
        return one

    # -- statements
    def block(self, stmts: list[Stmt], ctx: _Ctx, depth: int) -> bool:
        """Emit a block; returns whether it may leave some points."""
        entry = ctx.mask
        start = len(self.lines)
        left_any = False
        for s in stmts:
            left = self.stmt(s, ctx, depth)
            left_any = left_any or left
            if isinstance(s, (Return, Break)):
                break
            if left:  # some points may have left: the rest runs without them
                fresh = self.tmp("m")
                gone = [x for x in ("_done" if self.flow.varying_return else None, ctx.brk)
                        if x]
                self.emit(depth, f"{fresh} = _M.live({entry or 'True'}, {', '.join(gone)})")
                ctx = _Ctx(fresh, ctx.loop_mask, ctx.brk)
        if len(self.lines) == start:
            self.emit(depth, "pass")
        return left_any

    def stmt(self, s: Stmt, ctx: _Ctx, depth: int) -> bool:
        """Emit one statement; returns whether it may leave some points."""
        if isinstance(s, Decl):
            t = parse_type(s.type_name, s.array)
            self.types[s.name] = t
            self.decl_mask[s.name] = ctx.mask
            if s.init is None:
                value = self.zero(t)
            elif isinstance(s.init, Call) and self._has_out(s.init):
                value = self.call_with_outs(s.init, ctx, depth)
            else:
                value = self.conv(s.init, t)
                if t.array is not None:
                    value = f"list({value})"
            self.emit(depth, f"{_var(s.name)} = {value}")
            return False
        if isinstance(s, Assign):
            return self.assign(s, ctx, depth)
        if isinstance(s, ExprStmt):
            if self._has_out(s.expr):
                self.emit(depth, f"_ = {self.call_with_outs(s.expr, ctx, depth)}")
            return False
        if isinstance(s, If):
            return self.if_(s, ctx, depth)
        if isinstance(s, For):
            return self.for_(s, ctx, depth)
        if isinstance(s, Return):
            value = self.conv(s.value, self.ov.ret) if s.value is not None else "None"
            if ctx.mask is None:
                self.emit(depth, f"return {self.result(value)}")
                return False
            self.emit(depth, f"_ret = {self.where(ctx.mask, value, '_ret', self.ov.ret)}")
            self.emit(depth, f"_done = _M.either(_done, {ctx.mask})")
            return True
        if isinstance(s, Break):
            if ctx.mask == ctx.loop_mask or ctx.brk is None:
                self.emit(depth, "break")
                return False
            self.emit(depth, f"{ctx.brk} = _M.either({ctx.brk}, {ctx.mask})")
            return True
        raise self.fail(s, f"unknown statement {type(s).__name__}")

    def _has_out(self, e: Expr) -> bool:
        return isinstance(e, Call) and e.overload is not None and any(
            p.out for p in e.overload.fn.params)

    def call_with_outs(self, e: Call, ctx: _Ctx, depth: int) -> str:
        """A call with out arguments: the call as a statement, the out variables
        merged under the mask; returns the name holding its value."""
        ov = e.overload
        outs = [a for p, a in zip(ov.fn.params, e.args, strict=True) if p.out]
        got = self.tmp("r")
        temps = [self.tmp("o") for _ in outs]
        self.emit(depth, f"{', '.join([got] + temps)} = {self.call_text(e, ov)}")
        for a, t in zip(outs, temps, strict=True):
            self.store(a.name, t, ctx, depth)  # type: ignore[attr-defined]
        return got

    def store(self, name: str, value: str, ctx: _Ctx, depth: int) -> None:
        t = self.types[name]
        if ctx.mask is None or self.decl_mask.get(name) == ctx.mask:
            self.emit(depth, f"{_var(name)} = {value}")
        elif t.array is not None:
            self.emit(depth, f"{_var(name)} = _M.merge_list({ctx.mask}, {value}, "
                             f"{_var(name)}, {self._kind(t)})")
        else:
            self.emit(depth, f"{_var(name)} = {self.where(ctx.mask, value, _var(name), t)}")

    def assign(self, s: Assign, ctx: _Ctx, depth: int) -> bool:
        target = s.target
        t = target.type
        if s.value is None:
            value = f"({self.expr(target)} {'+' if s.op == '++' else '-'} 1)"
            if t.base == "uint":
                value = f"({self.expr(target)} {'+' if s.op == '++' else '-'} _M.U32(1))"
        elif s.op == "=":
            if isinstance(s.value, Call) and self._has_out(s.value):
                value = self.call_with_outs(s.value, ctx, depth)
            else:
                value = self.conv(s.value, t)
        else:
            value = self.binary(s.op[:-1], target, s.value, t)
        if isinstance(target, Name):
            self.store(target.name, value, ctx, depth)
            return False
        assert isinstance(target, Index) and isinstance(target.base, Name)
        name = target.base.name
        base_t = self.types[name]
        if base_t.array is None:
            raise self.fail(s, "the subset assigns to array elements, not vector components")
        index = self.expr(target.index)
        masked = not (ctx.mask is None or self.decl_mask.get(name) == ctx.mask)
        if self.vary(target.index):
            self.emit(depth, f"_M.scatter({_var(name)}, {index}, {value}, "
                             f"{ctx.mask if masked else 'True'}, {self._kind(t)})")
        elif masked:
            old = f"{_var(name)}[{index}]"
            self.emit(depth, f"{old} = {self.where(ctx.mask, value, old, t)}")
        else:
            self.emit(depth, f"{_var(name)}[{index}] = {value}")
        return False

    def if_(self, s: If, ctx: _Ctx, depth: int) -> bool:
        cond = self.expr(s.cond)
        if not self.vary(s.cond):
            self.emit(depth, f"if {cond}:")
            a = self._sub(s.then, ctx, depth + 1)
            b = False
            if s.other:
                self.emit(depth, "else:")
                b = self._sub(s.other, ctx, depth + 1)
            return a or b
        c = self.tmp("c")
        self.emit(depth, f"{c} = {cond}")
        m_then = self.tmp("m")
        self.emit(depth, f"{m_then} = _M.both({ctx.mask or 'True'}, {c})")
        a = self._sub(s.then, _Ctx(m_then, ctx.loop_mask, ctx.brk), depth)
        b = False
        if s.other:
            m_else = self.tmp("m")
            self.emit(depth, f"{m_else} = _M.both({ctx.mask or 'True'}, _M.negate({c}))")
            b = self._sub(s.other, _Ctx(m_else, ctx.loop_mask, ctx.brk), depth)
        return a or b

    def _sub(self, stmts: list[Stmt], ctx: _Ctx, depth: int) -> bool:
        """A nested block; returns whether any of it may leave some points."""
        return self.block(stmts, ctx, depth)

    def for_(self, s: For, ctx: _Ctx, depth: int) -> bool:
        var = _var(s.var)
        self.types[s.var] = Type("int")
        self.decl_mask[s.var] = None
        if self.vary(s.start) or self.vary(s.cond):
            raise self.fail(s, "a loop's bounds are the same for every point")
        self.emit(depth, f"{var} = {self.expr(s.start)}")
        divergent = id(s) in self.flow.divergent_loops
        brk = None
        if divergent:
            brk = self.tmp("brk")
            self.emit(depth, f"{brk} = False")
        self.emit(depth, f"while {self.expr(s.cond)}:")
        if divergent:
            body_mask = self.tmp("m")
            gone = [x for x in ("_done" if self.flow.varying_return else None, brk) if x]
            self.emit(depth + 1, f"{body_mask} = _M.live({ctx.mask or 'True'}, "
                                 f"{', '.join(gone)})")
            self.emit(depth + 1, f"if _M.none({body_mask}):")
            self.emit(depth + 2, "break")
            inner = _Ctx(body_mask, body_mask, brk)
        else:
            inner = _Ctx(ctx.mask, ctx.mask, None)
        self.block(s.body, inner, depth + 1)
        step = s.step
        delta = "+ 1" if step.op == "++" else "- 1" if step.op == "--" else None
        if delta is None:
            if step.op not in ("+=", "-=") or self.vary(step.value):
                raise self.fail(s, "a loop steps by ++, --, += or -= a uniform int")
            delta = f"{step.op[0]} {self.expr(step.value)}"
        self.emit(depth + 1, f"{var} = {var} {delta}")
        return divergent and self.flow.varying_return

    # -- expressions
    def _kind(self, t: Type) -> str:
        return "1" if t.width == 1 else str(t.width)

    def where(self, cond: str, a: str, b: str, t: Type) -> str:
        """a where cond, else b, for values of type t."""
        if t.base == "float":
            return f"_M.fwhere({cond}, {a}, {b}, {t.width}, _dt)"
        return f"_M.where({cond}, {a}, {b}, {t.width})"

    def conv(self, e: Expr, t: Type) -> str:
        """e as a value of type t (GLSL's implicit int -> float, int -> uint)."""
        if e.type == t or t.array is not None:
            return self.expr(e)
        if isinstance(e, Num):
            if t.base == "float":
                return repr(float(e.text.rstrip("u")))
            if t.base == "uint":
                return f"_M.U32({int(e.text.rstrip('u'))})"
        if t.base == "float":
            return f"_M.to_float({self.expr(e)}, _dt)"
        if t.base == "uint":
            return f"_M.to_uint({self.expr(e)})"
        if t.base == "int":
            return f"_M.to_int({self.expr(e)})"
        return f"({self.expr(e)} != 0)"

    def spread(self, e: Expr, width: int, t: Type | None = None) -> str:
        """A scalar operand beside vectors of ``width``: a varying one gets a
        trailing axis to broadcast against them."""
        text = self.conv(e, t) if t is not None else self.expr(e)
        if width > 1 and e.type.width == 1 and self.vary(e):
            return f"_M.ex({text})"  # a varying value may still be one number at run time
        return text

    def expr(self, e: Expr) -> str:
        if isinstance(e, Num):
            if e.text.endswith("u"):
                return f"_M.U32({int(e.text[:-1])})"
            return e.text if e.type != FLOAT or any(c in e.text for c in ".eE") else (
                e.text + ".0")
        if isinstance(e, Name):
            if e.name in ("true", "false"):
                return "True" if e.name == "true" else "False"
            return _var(e.name)
        if isinstance(e, Unary):
            x = self.expr(e.operand)
            if e.op == "!":
                return f"_M.negate({x})" if self.vary(e.operand) else f"(not {x})"
            if e.op == "~":
                return f"(~{x})"
            return f"({e.op}{x})"
        if isinstance(e, Binary):
            return self.binary(e.op, e.left, e.right, e.type)
        if isinstance(e, Ternary):
            t = e.type
            a, b = self.conv(e.then, t), self.conv(e.other, t)
            if not self.vary(e.cond):
                return f"({a} if {self.expr(e.cond)} else {b})"
            return self.where(self.expr(e.cond), a, b, t)
        if isinstance(e, Swizzle):
            idx = ["xyzw".index(c) for c in e.fields]
            base = self.expr(e.base)
            if len(idx) == 1:
                return f"{base}[..., {idx[0]}]"
            return f"_M.cols({base}, {tuple(idx)!r})"
        if isinstance(e, Index):
            base = self.expr(e.base)
            index = self.expr(e.index)
            if e.base.type.array is not None:
                if self.vary(e.index):
                    return f"_M.gather({base}, {index}, {self._kind(e.type)})"
                return f"{base}[{index}]"
            if self.vary(e.index):
                raise FormulaError(f"{self.ov.fn.file}:{e.line}",
                                   "a vector's component index is the same for every point")
            return f"{base}[..., {index}]"
        if isinstance(e, Call):
            return self.call(e)
        raise AssertionError(type(e))

    def binary(self, op: str, left: Expr, right: Expr, t: Type) -> str:
        if op in ("&&", "||", "^^"):
            a, b = self.expr(left), self.expr(right)
            if not (self.vary(left) or self.vary(right)):
                py = {"&&": "and", "||": "or", "^^": "!="}[op]
                return f"({a} {py} {b})"
            fn = {"&&": "both", "||": "either", "^^": "differ"}[op]
            return f"_M.{fn}({a}, {b})"
        if op in ("==", "!=", "<", ">", "<=", ">="):
            bases = {left.type.base, right.type.base}
            common = Type(next(b for b in ("float", "uint", "int", "bool") if b in bases))
            return f"({self.conv(left, common)} {op} {self.conv(right, common)})"
        operand = t if t.width == 1 else t.scalar()
        a = self.spread(left, t.width, Type(operand.base, left.type.width))
        b = self.spread(right, t.width, Type(operand.base, right.type.width))
        if op == "/" and t.base in ("int", "uint"):
            return f"_M.idiv({a}, {b})"
        if op == "%" and t.base == "int":
            return f"_M.irem({a}, {b})"
        if (op in ROW_OPS and t.width > 1 and left.type.width == right.type.width
                and self.vary(left) and not self.vary(right)):
            return f"_M.{ROW_OPS[op]}({a}, {b})"  # points with one vector, column by column
        return f"({a} {op} {b})"

    def call(self, e: Call) -> str:
        t = e.type
        if e.array is not None:
            elem = t.element()
            return "[" + ", ".join(self.conv(a, elem) for a in e.args) + "]"
        try:
            ctor = parse_type(e.name)
        except ValueError:
            ctor = None
        if ctor is not None:
            return self.construct(e, ctor)
        if e.overload is not None:
            ov = e.overload
            if any(p.out for p in ov.fn.params):
                raise FormulaError(f"{self.ov.fn.file}:{e.line}", f"{e.name} has out "
                                   "parameters: call it as a statement or initializer")
            return self.call_text(e, ov)
        return self.builtin(e)

    def call_text(self, e: Call, ov: Overload) -> str:
        ins = [(p, a, pt) for p, a, pt in zip(ov.fn.params, e.args, ov.params, strict=True)
               if not p.out]
        # The callee specialization: which of its in parameters vary here.
        full = tuple(not p.out and self.vary(a) for p, a in zip(ov.fn.params, e.args,
                                                                strict=True))
        name = self.need(ov, full)
        return f"{name}({', '.join(['_dt'] + [self.conv(a, pt) for _, a, pt in ins])})"

    def construct(self, e: Call, t: Type) -> str:
        parts = [self.conv(a, Type(t.base, a.type.width)) if a.type.base != t.base
                 else self.expr(a) for a in e.args]
        kind = {"float": "_dt", "int": "_M.I32", "uint": "_M.U32T", "bool": "_M.BOOL"}[t.base]
        if t.width == 1:
            src = e.args[0].type
            parts[0] = self.expr(e.args[0])
            if src.width > 1:
                parts[0] = f"{parts[0]}[..., 0]"
            if src.base == t.base:
                return parts[0]
            return {"float": f"_M.to_float({parts[0]}, _dt)", "int": f"_M.to_int({parts[0]})",
                    "uint": f"_M.to_uint({parts[0]})",
                    "bool": f"({parts[0]} != 0)"}[t.base]
        if len(e.args) == 1 and e.args[0].type.width == 1:
            return f"_M.splat({t.width}, {parts[0]}, {kind})"
        last = e.args[-1]
        k = len(e.args) - 1
        if (isinstance(last, Swizzle) and last.fields == "xyzw"[k:t.width]
                and last.base.type == t and self.vary(last.base)
                and all(a.type.width == 1 for a in e.args[:-1])):
            # vec4(x, d.yzw): d with its first components replaced (one copy of d)
            return f"_M.overlay({self.expr(last.base)}, {', '.join(parts[:-1])})"
        if len(e.args) == 1 and e.args[0].type.width > t.width:
            return f"_M.cast({parts[0]}[..., :{t.width}], {kind})"
        widths = [a.type.width for a in e.args]
        return f"_M.vec({kind}, {widths!r}, {', '.join(parts)})"

    def builtin(self, e: Call) -> str:
        name, t = e.name, e.type
        w = max(a.type.width for a in e.args)
        if name in ("length", "dot", "normalize", "cross"):
            args = ", ".join(self.expr(a) for a in e.args)
            return f"_M.{name}({args})"
        if name in ("mix", "clamp", "min", "max", "step", "smoothstep", "mod", "pow", "atan"):
            scalar_t = Type(t.base)
            args = ", ".join(self.spread(a, w, Type(scalar_t.base, a.type.width))
                             for a in e.args)
            fn = {"min": "minimum", "max": "maximum", "atan": "atan2" if len(e.args) == 2
                  else "arctan"}.get(name, name)
            if name in ("step", "smoothstep"):
                return f"_M.{fn}({args}, _dt)"
            return f"_M.{fn}({args})"
        fn = {"abs": "absolute", "inversesqrt": "rsqrt"}.get(name, name)
        return f"_M.{fn}({self.expr(e.args[0])})"


def source(ov: Overload, varying: tuple[bool, ...], name: str, need) -> str:
    """The Python text of ``ov`` specialized on ``varying``, defining ``name``;
    ``need(overload, varying)`` returns a callee's name (and makes it)."""
    return _Emitter(ov, varying, need).source(name)
