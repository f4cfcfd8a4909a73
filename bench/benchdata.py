"""What every benchmark returns, and the flags they share.

A benchmark is a module of bench/ with a ``figures(...)`` function that
returns a ``Result``: its tables as data (column names and format specs,
rows of plain numbers and strings), the parts it could not run and why, and
the parameters it ran with.  Its command line (``python bench/bench_x.py``)
is a thin wrapper made by ``main``: the common flags ``--repeats N``,
``--quick`` (a fast smoke run: small sizes, few repeats) and ``--json PATH``
(the result as JSON, what ``python -m bench`` reads), then the Markdown
tables on stdout.  A benchmark that cannot run at all here (a missing
program, files outside the repository) raises ``Skip`` with the reason.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BENCH = ROOT / "bench"

# Where the peers' code lives that some benchmarks run beside sdfc (the paper's
# C++, fogleman/sdf's examples): outside the repository, so a fresh clone may
# not have it.  $SDFC_THIRD_PARTY names another folder.
THIRD_PARTY = Path(os.environ.get("SDFC_THIRD_PARTY")
                   or ROOT.parent / "shared" / "third_party")

# The benchmarks python -m bench runs, name: (script, what it measures), in
# the order of a full run and of docs/benchmarks.md.
BENCHMARKS: dict[str, tuple[str, str]] = {
    "numpy": ("bench_numpy.py", "Field evaluation throughput against fogleman/sdf, at one "
              "thread and on every core"),
    "mesh": ("bench_mesh.py", "Meshing against fogleman/sdf, warm in one process"),
    "process": ("bench_process.py", "Whole processes as a user runs them"),
    "fogleman": ("bench_fogleman.py", "fogleman/sdf's nine example scripts as whole "
                 "processes"),
    "cli": ("bench_cli.py", "Where the time of one `sdfc render` goes"),
    "handwritten": ("bench_handwritten.py", "Generated shaders against shaders written by hand"),
    "compile": ("bench_compile.py", "Compile time against an earlier revision"),
    "reference": ("bench_reference.py", "The numpy reference against an earlier revision"),
    "export": ("bench_export.py", "Exports: size and validation time"),
    "scenes": ("bench_scenes.py", "Compile and frame time of every scene"),
    "tracers": ("bench_tracers.py", "Every tracer on the tracer suite"),
    "molecule": ("bench_molecule.py", "Segment tracing of the molecule against the paper's C++"),
    "structure": ("bench_structure.py", "The tracer's structures by the size of the scene"),
    "scale": ("bench_scale.py", "Large smooth unions with and without the acceleration grid"),
    "trees": ("bench_trees.py", "The Trees scene of the Lipschitz Pruning paper"),
    "batch": ("bench_batch.py", "A turntable batch against warm frames"),
    "view": ("bench_view.py", "From saving a scene file to the new picture in `sdfc view`"),
    "text": ("bench_text.py", "The text row: 4 glyphs against 40"),
}


# The variables that set how many threads numpy's BLAS, OpenMP, sdfc's own
# pool and Mesa's llvmpipe use.
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS",
                    "SDFC_NUMPY_THREADS", "LP_NUM_THREADS")


def blas_threads() -> int | None:
    """The threads of the OpenBLAS that numpy loaded in this process (None
    where it cannot be asked: another BLAS, no /proc)."""
    import ctypes

    import numpy  # noqa: F401  (loads its BLAS)

    try:
        maps = Path("/proc/self/maps").read_text()
    except OSError:
        return None
    for lib in sorted({line.split()[-1] for line in maps.splitlines()
                       if "openblas" in line.lower() and line.split()[-1].startswith("/")}):
        try:
            handle = ctypes.CDLL(lib)
        except OSError:
            continue
        for name in ("openblas_get_num_threads", "openblas_get_num_threads64_",
                     "scipy_openblas_get_num_threads64_", "scipy_openblas_get_num_threads"):
            if hasattr(handle, name):
                return int(getattr(handle, name)())
    return None


def thread_env(threads: int) -> dict[str, str]:
    """The variables that put numpy's BLAS, OpenMP, sdfc's pool and llvmpipe
    on ``threads`` threads each."""
    return {k: str(threads) for k in THREAD_VARIABLES}


class Skip(Exception):
    """The benchmark cannot run here; the message says why."""


@dataclass
class Table:
    """One table: ``columns`` are (name, format spec) pairs, the spec applied
    to numbers with ``format`` ("" for text; a spec makes the column right
    aligned); a cell is a number, a string, a bool or None (empty)."""

    key: str
    title: str
    columns: list[tuple[str, str]]
    rows: list[list] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    commands: list[str] = field(default_factory=list)

    def add(self, *cells: object) -> None:
        if len(cells) != len(self.columns):
            raise ValueError(f"table {self.key}: a row of {len(cells)} cells for "
                             f"{len(self.columns)} columns")
        self.rows.append([_plain(c) for c in cells])

    def to_dict(self) -> dict:
        return {"key": self.key, "title": self.title,
                "columns": [list(c) for c in self.columns], "rows": self.rows,
                "notes": self.notes, "commands": self.commands}

    @classmethod
    def from_dict(cls, data: dict) -> Table:
        return cls(data["key"], data["title"], [tuple(c) for c in data["columns"]],
                   data["rows"], list(data.get("notes", [])), list(data.get("commands", [])))


@dataclass
class Result:
    """A benchmark's tables, the parts it left out (each with the reason) and
    the parameters it ran with."""

    tables: list[Table] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    params: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"tables": [t.to_dict() for t in self.tables], "skipped": self.skipped,
                "params": {k: _plain(v) for k, v in self.params.items()}}


def _plain(value: object) -> object:
    """``value`` as JSON holds it: numpy scalars as Python numbers, NaN and
    infinities as None, tuples as lists."""
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


# ------------------------------------------------------------ Markdown


def cell(value: object, spec: str) -> str:
    """One cell as text."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float)) and spec:
        return format(value, spec)
    return str(value).replace("|", "\\|").replace("\n", " ")


def markdown(table: Table) -> str:
    """The table as Markdown rows (no title)."""
    head = "| " + " | ".join(name for name, _ in table.columns) + " |"
    rule = "| " + " | ".join("---:" if spec else "---" for _, spec in table.columns) + " |"
    body = ["| " + " | ".join(cell(v, spec) for v, (_, spec) in zip(row, table.columns,
                                                                     strict=True)) + " |"
            for row in table.rows]
    return "\n".join([head, rule, *body])


# ------------------------------------------------------------ command lines


def command(script: str | Path, args: Sequence[str] = (), env: dict[str, str] | None = None
            ) -> str:
    """The shell command, from the repository root, that runs ``script`` with
    ``args`` (and the variables ``env`` set)."""
    path = Path(script).resolve()
    try:
        shown = str(path.relative_to(ROOT))
    except ValueError:
        shown = str(path)
    words = [f"{k}={shlex.quote(v)}" for k, v in (env or {}).items()]
    words += ["python", shown, *(shlex.quote(a) for a in args)]
    return " ".join(words)


def this_command(argv: Sequence[str] | None = None) -> str:
    """The command that runs this benchmark process again (``--json`` left out),
    with the thread variables that are set."""
    args = list(sys.argv[1:] if argv is None else argv)
    out, skip = [], False
    for a in args:
        if skip:
            skip = False
            continue
        if a == "--json":
            skip = True
            continue
        if a.startswith("--json="):
            continue
        out.append(a)
    env = {k: os.environ[k] for k in THREAD_VARIABLES if os.environ.get(k)}
    return command(sys.argv[0], out, env)


# ------------------------------------------------------------ the thin CLI


def parser(doc: str | None, repeats: int, quick_repeats: int) -> argparse.ArgumentParser:
    """An argument parser with the common flags."""
    ap = argparse.ArgumentParser(description=(doc or "").split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=None, metavar="N",
                    help=f"timed repeats of each measurement (default {repeats}, "
                    f"{quick_repeats} with --quick)")
    ap.add_argument("--quick", action="store_true",
                    help="a fast smoke run: small sizes and few repeats, every table")
    ap.add_argument("--json", metavar="PATH",
                    help="also write the result as JSON to PATH ('-': stdout, no tables)")
    ap.set_defaults(_repeats=(repeats, quick_repeats))
    return ap


def repeats(args: argparse.Namespace) -> int:
    """--repeats, or the benchmark's default for a full or a quick run."""
    if args.repeats is not None:
        if args.repeats < 1:
            raise SystemExit("--repeats must be at least 1")
        return args.repeats
    full, quick = args._repeats
    return quick if args.quick else full


def parts(value: str, known: Sequence[str], script: str) -> list[str]:
    """The comma-separated parts of ``--parts``, each one of ``known``."""
    wanted = [p for p in value.split(",") if p]
    bad = sorted(set(wanted) - set(known))
    if bad:
        raise SystemExit(f"{script}: unknown part {', '.join(bad)}; expected some of "
                         f"{', '.join(known)}")
    return wanted


def pick(value: object, args: argparse.Namespace, full: object, quick: object) -> object:
    """An option's value: as given, else its full or quick default."""
    if value is not None:
        return value
    return quick if args.quick else full


def main(ap: argparse.ArgumentParser, run: Callable[[argparse.Namespace], Result],
         argv: Sequence[str] | None = None) -> None:
    """Parse, run and report: the Markdown tables on stdout, and with --json
    the result as JSON ({"skipped": reason} for a benchmark that cannot run)."""
    args = ap.parse_args(argv)
    me = this_command(argv)
    try:
        result = run(args)
    except Skip as exc:
        data: dict = {"skipped": str(exc)}
        print(f"skipped: {exc}", file=sys.stderr)
    else:
        for t in result.tables:
            t.commands = t.commands or [me]
        data = result.to_dict()
        data["quick"] = bool(args.quick)
        if args.json != "-":
            for line in result.skipped:
                print(f"not run: {line}", file=sys.stderr)
            for t in result.tables:
                print(f"\n{t.title}\n\n{markdown(t)}")
                for note in t.notes:
                    print(f"\n{note}")
    if args.json:
        text = json.dumps(data, indent=1, allow_nan=False)
        if args.json == "-":
            print(text)
        else:
            Path(args.json).write_text(text + "\n")
