"""Types of the GLSL subset and the checker that gives every expression one.

A ``Type`` is a base (float, int, uint, bool), a width (1 for a scalar, 2-4 for a
vector) and an optional array size.  ``check`` resolves each call to a helper
overload or a built-in, and refuses what GLSL would refuse among the forms the
subset has (a vec3 given for a vec4, an int literal where a float is wanted
stays legal as GLSL's implicit conversion makes it).
"""

from __future__ import annotations

from msgspec import Struct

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
    Function,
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

_PREFIX = {"float": "", "int": "i", "uint": "u", "bool": "b"}


class Type(Struct, frozen=True):
    base: str         # "float" | "int" | "uint" | "bool" | "void"
    width: int = 1
    array: int | None = None

    @property
    def name(self) -> str:
        if self.base == "void":
            return "void"
        core = self.base if self.width == 1 else f"{_PREFIX[self.base]}vec{self.width}"
        return core if self.array is None else f"{core}[{self.array}]"

    def element(self) -> Type:
        return Type(self.base, self.width)

    def scalar(self) -> Type:
        return Type(self.base)

    def __str__(self) -> str:
        return self.name


FLOAT, INT, UINT, BOOL, VOID = Type("float"), Type("int"), Type("uint"), Type("bool"), Type("void")


def parse_type(name: str, array: int | None = None) -> Type:
    if name == "void":
        return VOID
    for base, prefix in _PREFIX.items():
        if name == base:
            return Type(base, 1, array)
        if name.startswith(f"{prefix}vec") and name[len(prefix) + 3:].isdigit() and (
                prefix or name.startswith("vec")):
            return Type(base, int(name[len(prefix) + 3:]), array)
    raise ValueError(name)


def _implicit(src: Type, dst: Type) -> bool:
    """GLSL's implicit conversions: int -> uint -> float, same width."""
    if src == dst:
        return True
    if src.array is not None or dst.array is not None or src.width != dst.width:
        return False
    return (src.base, dst.base) in (("int", "float"), ("uint", "float"), ("int", "uint"))


# ---------------------------------------------------------------- built-ins
# Each built-in is a function of the argument types giving the result type, or
# None where GLSL has no such overload.

def _gen(*allowed: str, same_scalar_ok: bool = True):
    """f(genType x, genType or float y, ...) -> genType (min, max, clamp, mod...)."""
    def rule(args: list[Type]) -> Type | None:
        first = args[0]
        if first.array is not None or first.base not in allowed:
            return None
        for a in args[1:]:
            if a.array is not None or not (_implicit(a, first) or (
                    same_scalar_ok and a.width == 1 and _implicit(a, first.scalar()))):
                return None
        return first
    return rule


def _float_gen(n: int):
    def rule(args: list[Type]) -> Type | None:
        if len(args) != n or any(a.array is not None or a.base not in ("float", "int")
                                 for a in args):
            return None
        w = max(a.width for a in args)
        if any(a.width not in (1, w) for a in args) or args[0].width != w:
            return None
        return Type("float", w)
    return rule


def _reduce(result_of_width):
    def rule(args: list[Type]) -> Type | None:
        if any(a.array is not None or a.base != "float" for a in args):
            return None
        if any(a.width != args[0].width for a in args):
            return None
        return result_of_width(args[0].width)
    return rule


def _mix(args: list[Type]) -> Type | None:
    if len(args) != 3:
        return None
    a, b, t = args
    if a.base != "float" or not _implicit(b, a) or not (_implicit(t, a) or t == FLOAT):
        return None
    return a


def _step(args: list[Type]) -> Type | None:
    if len(args) != 2:
        return None
    edge, x = args
    if x.base != "float" or not (_implicit(edge, x) or edge.width == 1):
        return None
    return x


def _smoothstep(args: list[Type]) -> Type | None:
    if len(args) != 3:
        return None
    e0, e1, x = args
    if x.base != "float" or not all(_implicit(e, x) or e.width == 1 for e in (e0, e1)):
        return None
    return x


def _atan(args: list[Type]) -> Type | None:
    if len(args) not in (1, 2) or any(a.base != "float" for a in args):
        return None
    return args[0] if all(a.width == args[0].width for a in args) else None


def _cross(args: list[Type]) -> Type | None:
    return Type("float", 3) if args == [Type("float", 3)] * 2 else None


BUILTINS = {
    "abs": _gen("float", "int"), "sign": _gen("float", "int"), "floor": _gen("float"),
    "ceil": _gen("float"), "fract": _gen("float"), "sqrt": _gen("float"),
    "inversesqrt": _gen("float"), "exp": _gen("float"), "log": _gen("float"),
    "sin": _gen("float"), "cos": _gen("float"), "tan": _gen("float"),
    "min": _gen("float", "int", "uint"), "max": _gen("float", "int", "uint"),
    "clamp": _gen("float", "int", "uint"), "mod": _gen("float"), "pow": _gen("float"),
    "mix": _mix, "step": _step, "smoothstep": _smoothstep, "atan": _atan,
    "length": _reduce(lambda w: FLOAT), "dot": _reduce(lambda w: FLOAT),
    "normalize": _reduce(lambda w: Type("float", w)), "cross": _cross,
}
# One-argument built-ins: the rule's arity is checked here.
_UNARY = {"abs", "sign", "floor", "ceil", "fract", "sqrt", "inversesqrt", "exp", "log",
          "sin", "cos", "tan", "length", "normalize"}
_BINARY = {"min", "max", "mod", "pow", "dot"}


def builtin_type(name: str, args: list[Type]) -> Type | None:
    rule = BUILTINS.get(name)
    if rule is None:
        return None
    if (name in _UNARY and len(args) != 1) or (name in _BINARY and len(args) != 2) or (
            name == "clamp" and len(args) != 3):
        return None
    return rule(args)


# ---------------------------------------------------------------- the checker

class Overload(Struct):
    """A helper function with its resolved parameter and result types."""

    fn: Function
    params: tuple[Type, ...]
    ret: Type

    @property
    def key(self) -> str:
        """A Python identifier unique to this overload."""
        return self.fn.name + "__" + "_".join(t.name.replace("[", "a").replace("]", "")
                                              for t in self.params)


class Checker:
    """Types every expression of a set of helper functions, in file order (a
    function may call only those defined above it, as in GLSL)."""

    def __init__(self) -> None:
        self.overloads: dict[str, list[Overload]] = {}

    def add(self, fn: Function) -> Overload:
        try:
            params = tuple(parse_type(p.type_name, p.array) for p in fn.params)
            ret = parse_type(fn.ret)
        except ValueError as exc:
            raise FormulaError(fn.where, f"unknown type {exc}") from None
        ov = Overload(fn, params, ret)
        same = self.overloads.setdefault(fn.name, [])
        if any(o.params == params for o in same):
            raise FormulaError(fn.where, f"{fn.name} is defined twice with these parameters")
        scope = {p.name: t for p, t in zip(fn.params, params, strict=True)}
        self._block(fn.body, [scope], ov)
        same.append(ov)
        return ov

    def resolve(self, name: str, args: list[Type], where: str) -> Overload:
        found = self.overloads.get(name, [])
        exact = [o for o in found if list(o.params) == args]
        if exact:
            return exact[0]
        loose = [o for o in found if len(o.params) == len(args)
                 and all(_implicit(a, p) for a, p in zip(args, o.params, strict=True))]
        if len(loose) == 1:
            return loose[0]
        shown = ", ".join(str(a) for a in args)
        raise FormulaError(where, f"no function {name}({shown})" if not loose else
                           f"ambiguous call {name}({shown})")

    # -- statements
    def _block(self, stmts: list[Stmt], scopes: list[dict], ov: Overload) -> None:
        scopes = scopes + [{}]
        for s in stmts:
            self._stmt(s, scopes, ov)

    def _where(self, ov: Overload, node) -> str:
        return f"{ov.fn.file}:{node.line}"

    def _stmt(self, s: Stmt, scopes: list[dict], ov: Overload) -> None:
        where = self._where(ov, s)
        if isinstance(s, Decl):
            try:
                t = parse_type(s.type_name, s.array)
            except ValueError:
                raise FormulaError(where, f"unknown type {s.type_name}") from None
            if s.init is not None:
                got = self.expr(s.init, scopes, ov)
                if not _implicit(got, t):
                    raise FormulaError(where, f"{s.name}: a {t} initialised with a {got}")
            if any(s.name in sc for sc in scopes[1:]) or s.name in scopes[-1]:
                raise FormulaError(where, f"{s.name} is declared twice")
            scopes[-1][s.name] = t
        elif isinstance(s, Assign):
            target = self.expr(s.target, scopes, ov)
            if not isinstance(s.target, (Name, Index)) or (
                    isinstance(s.target, Index) and not isinstance(s.target.base, Name)):
                raise FormulaError(where, "the subset assigns to a variable or an element of "
                                   "one")
            if s.value is None:
                if target.base not in ("int", "uint") or target.width != 1:
                    raise FormulaError(where, f"{s.op} of a {target}")
            else:
                value = self.expr(s.value, scopes, ov)
                if s.op == "=":
                    ok = _implicit(value, target)
                else:
                    ok = self._binary_type(s.op[:-1], target, value) == target
                if not ok:
                    raise FormulaError(where, f"a {target} assigned ({s.op}) a {value}")
        elif isinstance(s, ExprStmt):
            if not isinstance(s.expr, Call):
                raise FormulaError(where, "an expression statement is a call")
            self.expr(s.expr, scopes, ov)
        elif isinstance(s, If):
            if self.expr(s.cond, scopes, ov) != BOOL:
                raise FormulaError(where, "an if condition is a bool")
            self._block(s.then, scopes, ov)
            self._block(s.other, scopes, ov)
        elif isinstance(s, For):
            if self.expr(s.start, scopes, ov) != INT:
                raise FormulaError(where, "a loop variable starts at an int")
            inner = scopes + [{s.var: INT}]
            if self.expr(s.cond, inner, ov) != BOOL:
                raise FormulaError(where, "a loop condition is a bool")
            self._stmt(s.step, inner, ov)
            self._block(s.body, inner, ov)
        elif isinstance(s, Return):
            got = VOID if s.value is None else self.expr(s.value, scopes, ov)
            if not _implicit(got, ov.ret):
                raise FormulaError(where, f"{ov.fn.name} returns a {ov.ret}, not a {got}")
        elif isinstance(s, Break):
            pass
        else:  # pragma: no cover - the parser makes no other statement
            raise FormulaError(where, f"unknown statement {type(s).__name__}")

    # -- expressions
    def expr(self, e: Expr, scopes: list[dict], ov: Overload) -> Type:
        e.type = self._expr(e, scopes, ov)
        return e.type

    def _expr(self, e: Expr, scopes: list[dict], ov: Overload) -> Type:
        where = self._where(ov, e)
        if isinstance(e, Num):
            if e.text.endswith("u"):
                return UINT
            return FLOAT if any(c in e.text for c in ".eE") else INT
        if isinstance(e, Name):
            if e.name in ("true", "false"):
                return BOOL
            for sc in reversed(scopes):
                if e.name in sc:
                    return sc[e.name]
            raise FormulaError(where, f"{e.name} is not declared")
        if isinstance(e, Unary):
            t = self.expr(e.operand, scopes, ov)
            if e.op == "!" and t == BOOL:
                return t
            if e.op == "~" and t.base in ("int", "uint") and t.array is None:
                return t
            if e.op in "-+" and t.base in ("float", "int", "uint") and t.array is None:
                return t
            raise FormulaError(where, f"{e.op} of a {t}")
        if isinstance(e, Binary):
            a = self.expr(e.left, scopes, ov)
            b = self.expr(e.right, scopes, ov)
            t = self._binary_type(e.op, a, b)
            if t is None:
                raise FormulaError(where, f"{a} {e.op} {b}")
            return t
        if isinstance(e, Ternary):
            if self.expr(e.cond, scopes, ov) != BOOL:
                raise FormulaError(where, "a ?: condition is a bool")
            a = self.expr(e.then, scopes, ov)
            b = self.expr(e.other, scopes, ov)
            if _implicit(b, a):
                return a
            if _implicit(a, b):
                return b
            raise FormulaError(where, f"?: of a {a} and a {b}")
        if isinstance(e, Swizzle):
            t = self.expr(e.base, scopes, ov)
            idx = ["xyzw".index(c) for c in e.fields]
            if t.array is not None or t.width == 1 or max(idx) >= t.width:
                raise FormulaError(where, f".{e.fields} of a {t}")
            return Type(t.base, len(idx))
        if isinstance(e, Index):
            t = self.expr(e.base, scopes, ov)
            i = self.expr(e.index, scopes, ov)
            if i not in (INT, UINT):
                raise FormulaError(where, f"an index is an int, not a {i}")
            if t.array is not None:
                return t.element()
            if t.width > 1:
                return t.scalar()
            raise FormulaError(where, f"indexing a {t}")
        if isinstance(e, Call):
            return self._call(e, scopes, ov, where)
        raise FormulaError(where, f"unknown expression {type(e).__name__}")

    def _call(self, e: Call, scopes, ov, where) -> Type:
        args = [self.expr(a, scopes, ov) for a in e.args]
        if e.array is not None:  # float[6](...)
            elem = parse_type(e.name)
            if len(args) != e.array or not all(_implicit(a, elem) for a in args):
                raise FormulaError(where, f"{e.name}[{e.array}] made of {len(args)} values")
            return Type(elem.base, elem.width, e.array)
        try:
            ctor = parse_type(e.name)
        except ValueError:
            ctor = None
        if ctor is not None:
            if any(a.array is not None for a in args):
                raise FormulaError(where, f"{e.name} of an array")
            total = sum(a.width for a in args)
            if not (total == ctor.width or (len(args) == 1 and args[0].width == 1)
                    or (len(args) == 1 and args[0].width >= ctor.width)):
                raise FormulaError(where, f"{e.name} made of {total} components")
            return ctor
        t = builtin_type(e.name, args)
        if t is not None:
            return t
        if e.name in BUILTINS:
            raise FormulaError(where, f"no built-in {e.name}({', '.join(map(str, args))})")
        target = self.resolve(e.name, args, where)
        e.overload = target
        for i, (p, a) in enumerate(zip(target.fn.params, e.args, strict=True)):
            if p.out and not isinstance(a, Name):
                raise FormulaError(where, f"argument {i + 1} of {e.name} is out: a variable")
        return target.ret

    @staticmethod
    def _binary_type(op: str, a: Type, b: Type) -> Type | None:
        if a.array is not None or b.array is not None:
            return None
        if op in ("&&", "||", "^^"):
            return BOOL if a == b == BOOL else None
        if op in ("==", "!="):
            return BOOL if (_implicit(a, b) or _implicit(b, a)) and a.width == 1 else None
        if op in ("<", ">", "<=", ">="):
            ok = a.width == b.width == 1 and a.base != "bool" and (
                _implicit(a, b) or _implicit(b, a))
            return BOOL if ok else None
        if op in ("&", "|", "^", "%", "<<", ">>"):
            if a.base not in ("int", "uint") or b.base not in ("int", "uint"):
                return None
            if op in ("<<", ">>"):
                return a if b.width in (1, a.width) else None
        elif a.base == "bool" or b.base == "bool":
            return None
        # + - * / & | ^ %: same types, or a scalar with a vector of its base.
        if a == b:
            return a
        if a.width == b.width:
            return a if _implicit(b, a) else (b if _implicit(a, b) else None)
        if a.width == 1 and _implicit(a, b.scalar()):
            return b
        if b.width == 1 and _implicit(b, a.scalar()):
            return a
        return None
