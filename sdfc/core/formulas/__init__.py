"""Each formula written once, in GLSL: the helper files in ``shaders/`` are the
source of the GPU code and, translated, of the numpy evaluation and of the
analytic gradients.

``library()`` parses and type-checks the helper files (``HELPER_FILES``, in
order: a helper calls those above it), each function when its name is first
needed, and ``numpy_helpers()`` / ``dual_helpers()`` give, per helper name, a
Python callable that evaluates it
over arrays of points (see ``emit``) on numbers or on dual numbers.  A name
with several overloads (a float and a vec4 form) calls the widest, the one that
carries colour; ``Helper.overload`` picks another.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, MutableMapping
from contextlib import contextmanager
from contextvars import ContextVar
from functools import cache, partial
from pathlib import Path

import numpy as np

from .. import lazy
from ..rows import as_array, is_array

# The parser, checker and translator run when a numpy or dual form is first asked
# for: the GPU path (render, mesh, export) reads only the helper files' text.
emit = lazy.module("sdfc.core.formulas.emit")
runtime = lazy.module("sdfc.core.formulas.runtime")
syntax = lazy.module("sdfc.core.formulas.syntax")
types = lazy.module("sdfc.core.formulas.types")

# The GLSL helpers and page templates: sdfc/shaders, the files themselves in a
# wheel and a link to the repository's shaders/ in a checkout.
SHADER_DIR = Path(__file__).resolve().parents[2] / "shaders"

HELPER_FILES = ("noise.glsl", "ease.glsl", "sdf.glsl", "curves.glsl", "segment.glsl",
                "shapes2d.glsl", "solids.glsl", "picture.glsl",
                "meshfile.glsl", "text.glsl")


@cache
def shader_file(name: str) -> str:
    """The text of a file in shaders/."""
    return (SHADER_DIR / name).read_text()


# A program's numbers, read by helpers through DATA_READER: the GLSL writer
# defines the reader for each program (sdfc/glsl/codegen.py), the numpy
# evaluation reads the array that ``program_data`` gives.
DATA_READER = "sdc_data"
_DATA: ContextVar[np.ndarray] = ContextVar("sdc_data")


@contextmanager
def program_data(values: np.ndarray) -> Iterator[None]:
    """Within it, helpers' ``sdc_data(k)`` is row k of ``values``, an (N, 4)
    array: a program's numbers (``Program.values``), whose array arguments come
    in as the index of their first row."""
    token = _DATA.set(values)
    try:
        yield
    finally:
        _DATA.reset(token)


def _read_data(dt: np.dtype, k) -> np.ndarray:
    values = _DATA.get(None)
    if values is None:
        raise RuntimeError(f"{DATA_READER} read outside program_data: an array argument's "
                           "numbers were not given")
    # An index that varies from point to point (a picture's texel) is whole and
    # piecewise constant: on dual numbers its value alone picks the row.
    k = getattr(k, "v", k)
    return np.asarray(values[np.asarray(k).astype(np.int64)], dt)


def split_data(args: tuple) -> tuple[tuple, np.ndarray | None]:
    """A row's helper arguments as the tree walk has them (an array argument
    ``Rows`` or a tuple of 4-tuples) made ready to call: each array replaced by
    the index of its first row in the data returned for ``program_data`` (None:
    no array)."""
    parts: list[np.ndarray] = []
    first = 0
    out = []
    for a in args:
        if is_array(a):
            table = as_array(a)
            out.append(float(first))
            parts.append(table)
            first += len(table)
        else:
            out.append(a)
    return tuple(out), (np.concatenate(parts) if parts else None)


# The text of the helper files, read without parsing them (the GLSL writer cuts
# them the same way, sdfc/glsl/codegen.py).
IDENTIFIER = re.compile(r"\b[A-Za-z_]\w*")
COMMENT = re.compile(r"//[^\n]*")
# The first line of a function definition in a helper file: type, name and
# "(" (a ";" before any "{" makes it a prototype).  Anything else at the top
# level is always kept.
FUNCTION_START = re.compile(r"^[A-Za-z_][\w ]*?\b(\w+)\s*\([^;{]*(\{|$)")


def calls(code: str) -> list[str]:
    """The names a helper's code may call: its identifiers, comments left out
    (the numpy library and the GLSL writer both read what a helper reaches so)."""
    return IDENTIFIER.findall(COMMENT.sub("", code))


def chunks(text: str) -> tuple[tuple[str | None, str], ...]:
    """A helper file's text cut into top-level pieces: (function name, its text
    with the comment lines right above it), or (None, other text); together
    the whole text, in order."""
    out: list[tuple[str | None, str]] = []
    pending: list[str] = []
    lines = text.splitlines(keepends=True)
    i = 0
    while i < len(lines):
        m = FUNCTION_START.match(lines[i])
        if m is None:
            pending.append(lines[i])
            i += 1
            continue
        body: list[str] = []
        depth, opened = 0, False
        while i < len(lines):
            code = lines[i].split("//")[0]
            depth += code.count("{") - code.count("}")
            opened = opened or "{" in code
            body.append(lines[i])
            i += 1
            if opened and depth == 0:
                break
        k = len(pending)
        while k > 0 and pending[k - 1].lstrip().startswith("//"):
            k -= 1
        out.append((None, "".join(pending[:k])))
        out.append((m.group(1), "".join(pending[k:] + body)))
        pending = []
    out.append((None, "".join(pending)))
    return tuple(out)


def _pieces(file: str, text: str) -> list[tuple[str | None, str, int, str]]:
    """``chunks`` of a file with their places: (function name or None, file,
    first line, text)."""
    out, line = [], 1
    for name, piece in chunks(text):
        if piece:
            out.append((name, file, line, piece))
            line += piece.count("\n")
    return out


class Library:
    """The checked helper functions and their Python forms, made on demand.  A
    function is parsed and checked when its name is first asked for, after the
    functions it calls (a helper calls those above it): a sphere's numpy
    evaluation reads sdc_sphere and what it calls, not the fonts' helpers.
    ``eager``: every function at once (the files' errors raised here)."""

    def __init__(self, files: dict[str, str], eager: bool = True) -> None:
        self.checker = types.Checker()
        self.pieces = [p for file, text in files.items() for p in _pieces(file, text)]
        self.parsed: set[int] = set()  # the pieces parsed and checked
        self.homes: dict[str, list[int]] = {}  # a name's pieces (one per overload)
        for k, (name, _, _, _) in enumerate(self.pieces):
            if name is not None:
                self.homes.setdefault(name, []).append(k)
        # The pieces each piece calls into (itself included), read from its code.
        self.reaches = [{k} | {home for w in calls(text) for home in self.homes.get(w, ())}
                        for k, (_, _, _, text) in enumerate(self.pieces)]
        self.sources: dict[str, str] = {}
        self.spaces = {"numpy": {"_M": runtime.NUMPY, "np": np, "_data": _read_data},
                       "dual": {"_M": runtime.DUAL, "np": np, "_data": _read_data}}
        if eager:
            self._load(set(range(len(self.pieces))))

    def _load(self, wanted: set[int]) -> None:
        """Parse and check the pieces ``wanted`` and those they reach, in order."""
        todo, need = list(wanted), set()
        while todo:
            k = todo.pop()
            if k not in need and k not in self.parsed:
                need.add(k)
                todo.extend(self.reaches[k])
        for k in sorted(need):
            _, file, line, text = self.pieces[k]
            for fn in syntax.parse(text, file, line):
                self.checker.add(fn)
            self.parsed.add(k)

    @property
    def parsed_files(self) -> set[str]:
        """The files of which some function is parsed."""
        return {self.pieces[k][1] for k in self.parsed}

    @property
    def names(self) -> list[str]:
        self._load(set(range(len(self.pieces))))
        return list(self.checker.overloads)

    def overloads(self, name: str) -> list[types.Overload]:
        if any(k not in self.parsed for k in self.homes.get(name, ())):
            self._load(set(self.homes[name]))
        return self.checker.overloads[name]

    def need(self, ov: types.Overload, varying: tuple[bool, ...]) -> str:
        """The Python name of ``ov`` specialized on ``varying``, its text made
        (with its callees') if it is not yet."""
        name = emit.spec_name(ov, varying)
        if name not in self.sources:
            self.sources[name] = ""  # a placeholder while the callees are made
            self.sources[name] = (f"def {name}(_dt, k):\n    return _data(_dt, k)\n"
                                  if ov.fn.name == DATA_READER else
                                  emit.source(ov, varying, name, self.need))
        return name

    def function(self, mode: str, ov: types.Overload, varying: tuple[bool, ...]):
        name = self.need(ov, varying)
        space = self.spaces[mode]
        if name not in space:
            for spec, text in self.sources.items():
                if spec not in space:
                    exec(compile(text, f"<sdfc formula {spec}>", "exec"), space)  # noqa: S102
        return space[name]


def _varies(t: types.Type, x) -> bool:
    """Whether an argument holds one value per point."""
    if t.array is not None:
        return any(_varies(t.element(), e) for e in x)
    if isinstance(x, runtime.Dual):
        x = x.v
    return np.ndim(x) > (0 if t.width == 1 else 1)


class Helper:
    """A helper name as a Python callable over arrays (see the module docstring)."""

    def __init__(self, lib: Library, name: str, mode: str,
                 ov: types.Overload | None = None) -> None:
        self.lib = lib
        self.name = name
        self.mode = mode
        self.ov = ov or max(lib.overloads(name), key=lambda o: sum(t.width for t in o.params))
        self.ins = [t for p, t in zip(self.ov.fn.params, self.ov.params, strict=True)
                    if not p.out]
        self.outs = [p.out for p in self.ov.fn.params]
        # An argument varies where it has more axes than one value of its type
        # (None: arrays and duals, asked of _varies).
        self.lane_ndim = [None if t.array is not None or mode == "dual"
                          else (0 if t.width == 1 else 1) for t in self.ins]
        self.cache: dict[tuple, object] = {}

    def overload(self, *type_names: str) -> Helper:
        for ov in self.lib.overloads(self.name):
            if tuple(t.name for t in ov.params) == type_names:
                return Helper(self.lib, self.name, self.mode, ov)
        raise KeyError(f"{self.name}({', '.join(type_names)})")

    def bound(self, varying: tuple[bool, ...], dt: np.dtype, numbers: tuple = ()):
        """The helper's Python form for arguments that vary (per point) as
        ``varying`` says, in dtype ``dt``, the last of them being ``numbers``:
        called without this dispatch (nor its floating-point error guard, which
        the caller then holds)."""
        return partial(self._specialized(tuple(varying)), dt)

    def _specialized(self, varying: tuple[bool, ...]):
        """The Python form for in-arguments that vary as ``varying`` says (out
        parameters never do)."""
        fn = self.cache.get(varying)
        if fn is None:
            full = iter(varying)
            spec = tuple(False if out else next(full) for out in self.outs)
            fn = self.cache[varying] = self.lib.function(self.mode, self.ov, spec)
        return fn

    def __call__(self, *args):
        if len(args) != len(self.ins):
            raise TypeError(f"{self.name} takes {len(self.ins)} arguments "
                            f"({', '.join(map(str, self.ins))}), got {len(args)}")
        dt = runtime.dtype_of(*args)
        varying = []
        for t, a, lanes in zip(self.ins, args, self.lane_ndim, strict=True):
            if isinstance(a, (tuple, list)) and t.array is None:  # Python vectors (tree walks)
                args = tuple(np.asarray(x, dt if u.base == "float" else None)
                             if isinstance(x, (tuple, list)) and u.array is None else x
                             for u, x in zip(self.ins, args, strict=True))
                return self(*args)
            varying.append(_varies(t, a) if lanes is None else getattr(a, "ndim", 0) > lanes)
        fn = self._specialized(tuple(varying))
        # GLSL raises nothing on a division by zero or a wrapped integer: nor does this.
        with np.errstate(all="ignore"):
            return fn(dt, *args)

    def __repr__(self) -> str:
        return f"<formula {self.name}({', '.join(map(str, self.ins))}) on {self.mode}>"


@cache
def library() -> Library:
    return Library({name: shader_file(name) for name in HELPER_FILES}, eager=False)


class Helpers(MutableMapping):
    """Helper name -> its Python form on ``mode`` ("numpy" or "dual"), each made
    (and its file parsed) when first asked for.  An entry set (a test putting a
    broken helper in place) stands until it is deleted."""

    def __init__(self, lib: Library, mode: str) -> None:
        self.lib = lib
        self.mode = mode
        self.made: dict[str, Helper] = {}

    def __getitem__(self, name: str) -> Helper:
        helper = self.made.get(name)
        if helper is None:
            if name not in self.lib.homes:
                raise KeyError(name)
            helper = self.made[name] = Helper(self.lib, name, self.mode)
        return helper

    def __setitem__(self, name: str, helper: Helper) -> None:
        self.made[name] = helper

    def __delitem__(self, name: str) -> None:
        del self.made[name]

    def __contains__(self, name: object) -> bool:
        return name in self.lib.homes or name in self.made

    def __iter__(self) -> Iterator[str]:
        return iter(self.lib.names)

    def __len__(self) -> int:
        return len(self.lib.names)


@cache
def numpy_helpers() -> Helpers:
    """Helper name -> its numpy evaluation, for every helper in ``HELPER_FILES``."""
    return Helpers(library(), "numpy")


@cache
def dual_helpers() -> Helpers:
    """Helper name -> its evaluation on dual numbers (``runtime.Dual``)."""
    return Helpers(library(), "dual")


__all__ = ["COMMENT", "DATA_READER", "FUNCTION_START", "HELPER_FILES", "IDENTIFIER",
           "SHADER_DIR", "Helper", "Helpers", "Library", "calls", "chunks",
           "dual_helpers", "library", "numpy_helpers", "program_data", "shader_file",
           "split_data"]
