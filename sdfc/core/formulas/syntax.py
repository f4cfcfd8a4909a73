"""The GLSL subset the helper files are written in: tokens, syntax tree, parser.

The subset is what distance formulas need: functions (overloads, ``out``
parameters), the scalar and vector types of float, int, uint and bool, fixed-size
arrays, declarations, assignments (``=``, compound, ``++``/``--``), ``if``,
``for`` with one loop variable, ``return``, ``break``, and C's expressions with
swizzles, constructors and calls.  Anything else is a ``FormulaError`` naming the
file and line, so a helper that would not translate is refused where it is written.
"""

from __future__ import annotations

import re
from typing import NamedTuple

from msgspec import Struct

from ..errors import SdfcError


class FormulaError(SdfcError, ValueError):
    """A helper file outside the subset, or ill-typed (``where`` is file:line)."""

    def __init__(self, where: str, message: str) -> None:
        self.where = where
        super().__init__(f"{where}: {message}")


# ---------------------------------------------------------------- syntax tree

class _Typed(Struct, eq=False, kw_only=True):
    type: object = None  # an expression's type, set by the checker


class Expr(_Typed):
    line: int


class Num(Expr):
    text: str  # as written: "1.0", "12u", "3"


class Name(Expr):
    name: str


class Unary(Expr):
    op: str  # "-", "+", "!", "~"
    operand: Expr


class Binary(Expr):
    op: str
    left: Expr
    right: Expr


class Ternary(Expr):
    cond: Expr
    then: Expr
    other: Expr


class Call(Expr):
    name: str       # a function, a built-in or a type (a constructor)
    args: list[Expr]
    array: int | None = None  # ``float[6](...)``: an array constructor of this size
    overload: object = None  # the function or built-in called, set by the checker


class Index(Expr):
    base: Expr
    index: Expr


class Swizzle(Expr):
    base: Expr
    fields: str  # "x", "xz", "yzw"


class Stmt(Struct, eq=False):
    line: int


class Decl(Stmt):
    type_name: str
    name: str
    array: int | None
    init: Expr | None
    const: bool = False


class Assign(Stmt):
    target: Expr   # Name or Index of a Name
    op: str        # "=", "+=", ... ; "++"/"--" have no value
    value: Expr | None


class ExprStmt(Stmt):
    expr: Expr


class If(Stmt):
    cond: Expr
    then: list[Stmt]
    other: list[Stmt]


class For(Stmt):
    var: str
    start: Expr
    cond: Expr
    step: Assign
    body: list[Stmt]


class Return(Stmt):
    value: Expr | None


class Break(Stmt):
    pass


class ParamDecl(Struct, frozen=True):
    type_name: str
    name: str
    array: int | None = None
    out: bool = False


class Function(Struct, eq=False):
    ret: str
    name: str
    params: list[ParamDecl]
    body: list[Stmt]
    file: str
    line: int

    @property
    def where(self) -> str:
        return f"{self.file}:{self.line}"


# ---------------------------------------------------------------- tokens

TYPE_NAMES = frozenset(
    ["void", "float", "int", "uint", "bool"]
    + [f"{p}vec{n}" for p in ("", "i", "u", "b") for n in (2, 3, 4)])

_TOKEN = re.compile(r"""
    (?P<space>[ \t\r]+) | (?P<newline>\n) | (?P<comment>//[^\n]*|/\*.*?\*/)
  | (?P<num>(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?u?)
  | (?P<name>[A-Za-z_]\w*)
  | (?P<op>\+\+|--|<<=|>>=|<<|>>|<=|>=|==|!=|&&|\|\||\^\^|[-+*/%&|^]=|[-+*/%<>=!~&|^?:;,.(){}\[\]])
""", re.VERBOSE | re.DOTALL)


class Token(NamedTuple):
    # A tuple: the helper files make some 30,000 of them a process.
    kind: str
    text: str
    line: int


def tokenize(text: str, file: str, line: int = 1) -> list[Token]:
    """The tokens of ``text``, whose first line is line ``line`` of ``file``."""
    out: list[Token] = []
    pos = 0
    for m in _TOKEN.finditer(text):
        if m.start() != pos:  # finditer skipped what no token matches
            break
        kind = m.lastgroup
        tok = m.group()
        if kind in ("num", "name", "op"):
            out.append(Token(kind, tok, line))
        elif kind != "space":
            line += tok.count("\n")
        pos = m.end()
    if pos < len(text):
        raise FormulaError(f"{file}:{line}", f"unexpected character {text[pos]!r}")
    out.append(Token("end", "", line))
    return out


# ---------------------------------------------------------------- parser

# Binary operators by precedence, loosest first (C's, as GLSL has them).
_LEVELS = (("||",), ("^^",), ("&&",), ("|",), ("^",), ("&",), ("==", "!="),
           ("<", ">", "<=", ">="), ("<<", ">>"), ("+", "-"), ("*", "/", "%"))
_PRECEDENCE = {op: level for level, ops in enumerate(_LEVELS) for op in ops}
_ASSIGN_OPS = ("=", "+=", "-=", "*=", "/=", "%=", "&=", "|=", "^=", "<<=", ">>=")


class _Parser:
    def __init__(self, text: str, file: str, line: int = 1) -> None:
        self.toks = tokenize(text, file, line)
        self.i = 0
        self.file = file

    # -- token helpers
    @property
    def tok(self) -> Token:
        return self.toks[self.i]

    def peek(self, k: int = 1) -> Token:
        return self.toks[min(self.i + k, len(self.toks) - 1)]

    def fail(self, message: str, tok: Token | None = None) -> FormulaError:
        tok = tok or self.tok
        return FormulaError(f"{self.file}:{tok.line}", message)

    def take(self, text: str | None = None, kind: str | None = None) -> Token:
        tok = self.tok
        if (text is not None and tok.text != text) or (kind is not None and tok.kind != kind):
            want = repr(text) if text is not None else kind
            raise self.fail(f"expected {want}, found {tok.text or 'the end'!r}")
        self.i += 1
        return tok

    def accept(self, text: str) -> bool:
        if self.tok.text == text and self.tok.kind == "op" or (
                self.tok.kind == "name" and self.tok.text == text):
            self.i += 1
            return True
        return False

    # -- top level
    def functions(self) -> list[Function]:
        out = []
        while self.tok.kind != "end":
            out.append(self.function())
        return out

    def function(self) -> Function:
        start = self.tok
        ret = self.type_name()
        name = self.take(kind="name").text
        self.take("(")
        params: list[ParamDecl] = []
        if not self.accept(")"):
            while True:
                out = self.accept("out")
                self.accept("in")
                tname = self.type_name()
                pname = self.take(kind="name").text
                params.append(ParamDecl(tname, pname, self.array_size(), out))
                if self.accept(")"):
                    break
                self.take(",")
        if self.tok.text != "{":
            raise self.fail(f"function {name}: expected a body (prototypes are not in the "
                            "subset)")
        return Function(ret, name, params, self.block(), self.file, start.line)

    def type_name(self) -> str:
        tok = self.take(kind="name")
        if tok.text not in TYPE_NAMES:
            raise self.fail(f"expected a type, found {tok.text!r}", tok)
        return tok.text

    def array_size(self) -> int | None:
        if not self.accept("["):
            return None
        size = self.take(kind="num")
        if not size.text.isdigit():
            raise self.fail("an array size is an integer literal", size)
        self.take("]")
        return int(size.text)

    # -- statements
    def block(self) -> list[Stmt]:
        self.take("{")
        out: list[Stmt] = []
        while not self.accept("}"):
            out.extend(self.statement())
        return out

    def body(self) -> list[Stmt]:
        return self.block() if self.tok.text == "{" else self.statement()

    def statement(self) -> list[Stmt]:
        tok = self.tok
        if tok.text == "{":
            return self.block()
        if tok.kind == "name" and tok.text == "if":
            self.i += 1
            self.take("(")
            cond = self.expr()
            self.take(")")
            then = self.body()
            other = self.body() if self.accept("else") else []
            return [If(tok.line, cond, then, other)]
        if tok.kind == "name" and tok.text == "for":
            return [self.for_loop()]
        if tok.kind == "name" and tok.text == "return":
            self.i += 1
            value = None if self.tok.text == ";" else self.expr()
            self.take(";")
            return [Return(tok.line, value)]
        if tok.kind == "name" and tok.text == "break":
            self.i += 1
            self.take(";")
            return [Break(tok.line)]
        if tok.kind == "name" and tok.text in ("while", "do", "continue", "switch", "discard"):
            raise self.fail(f"{tok.text!r} is not in the subset (use for with a literal bound)")
        if self.is_declaration():
            out = self.declaration()
            self.take(";")
            return out
        stmt = self.simple()
        self.take(";")
        return [stmt]

    def is_declaration(self) -> bool:
        tok = self.tok
        if tok.kind != "name":
            return False
        if tok.text == "const":
            return True
        return tok.text in TYPE_NAMES and self.peek().kind == "name"

    def declaration(self) -> list[Stmt]:
        const = self.accept("const")
        line = self.tok.line
        tname = self.type_name()
        out: list[Stmt] = []
        while True:
            name = self.take(kind="name").text
            size = self.array_size()
            init = self.expr() if self.accept("=") else None
            out.append(Decl(line, tname, name, size, init, const))
            if not self.accept(","):
                return out

    def simple(self) -> Stmt:
        """An assignment, an increment or an expression (a call)."""
        line = self.tok.line
        if self.tok.text in ("++", "--"):
            op = self.take().text
            return Assign(line, self.postfix(), op, None)
        target = self.expr()
        tok = self.tok
        if tok.text in _ASSIGN_OPS:
            self.i += 1
            return Assign(line, target, tok.text, self.expr())
        if tok.text in ("++", "--"):
            self.i += 1
            return Assign(line, target, tok.text, None)
        return ExprStmt(line, target)

    def for_loop(self) -> For:
        line = self.take("for").line
        self.take("(")
        if self.tok.text != "int":
            raise self.fail("a for loop declares one int variable")
        decls = self.declaration()
        if len(decls) != 1 or decls[0].init is None:
            raise self.fail("a for loop declares one int variable with a start value")
        self.take(";")
        cond = self.expr()
        self.take(";")
        step = self.simple()
        self.take(")")
        decl = decls[0]
        if not (isinstance(step, Assign) and isinstance(step.target, Name)
                and step.target.name == decl.name):
            raise self.fail("a for loop steps its own variable", self.toks[self.i - 1])
        return For(line, decl.name, decl.init, cond, step, self.body())

    # -- expressions
    def expr(self) -> Expr:
        cond = self.binary(0)
        if self.tok.text == "?":
            line = self.take("?").line
            then = self.expr()
            self.take(":")
            return Ternary(line, cond, then, self.expr())
        return cond

    def binary(self, level: int) -> Expr:
        """Operators of ``level`` and tighter, left to right (precedence climbing)."""
        left = self.unary()
        while True:
            tok = self.tok
            prec = _PRECEDENCE.get(tok.text, -1) if tok.kind == "op" else -1
            if prec < level:
                return left
            self.i += 1
            left = Binary(tok.line, tok.text, left, self.binary(prec + 1))

    def unary(self) -> Expr:
        tok = self.tok
        if tok.kind == "op" and tok.text in ("-", "+", "!", "~"):
            self.i += 1
            return Unary(tok.line, tok.text, self.unary())
        if tok.kind == "op" and tok.text in ("++", "--"):
            raise self.fail("++ and -- are statements in the subset")
        return self.postfix()

    def postfix(self) -> Expr:
        e = self.primary()
        while True:
            if self.accept("["):
                index = self.expr()
                self.take("]")
                e = Index(e.line, e, index)
            elif self.accept("."):
                fields = self.take(kind="name")
                if not re.fullmatch(r"[xyzw]{1,4}", fields.text):
                    raise self.fail(f"unknown swizzle .{fields.text} (xyzw only)", fields)
                e = Swizzle(e.line, e, fields.text)
            else:
                return e

    def primary(self) -> Expr:
        tok = self.tok
        if tok.kind == "num":
            self.i += 1
            return Num(tok.line, tok.text)
        if tok.kind == "name":
            self.i += 1
            if tok.text in ("true", "false"):
                return Name(tok.line, tok.text)
            array = None
            if tok.text in TYPE_NAMES and self.tok.text == "[":
                array = self.array_size()
            if self.accept("("):
                args: list[Expr] = []
                if not self.accept(")"):
                    while True:
                        args.append(self.expr())
                        if self.accept(")"):
                            break
                        self.take(",")
                return Call(tok.line, tok.text, args, array)
            return Name(tok.line, tok.text)
        if self.accept("("):
            e = self.expr()
            self.take(")")
            return e
        raise self.fail(f"expected an expression, found {tok.text or 'the end'!r}")


def parse(text: str, file: str, line: int = 1) -> list[Function]:
    """The functions of one helper file (or of a part of it that starts at line
    ``line``)."""
    return _Parser(text, file, line).functions()
