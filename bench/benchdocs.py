"""docs/benchmarks.md from the results files of ``python -m bench``.

Each benchmark's section lies between ``<!-- bench:begin NAME -->`` and
``<!-- bench:end NAME -->`` and is made from one run: the newest full run
that has it, else the newest quick run.  Every table is headed by the run it
comes from (file, commit, date, machine, GL renderer, quick or full) and the
command that produced it.  Text outside the sections is kept as it is;
``check`` lists the sections that differ from what ``write`` would make
(tests/test_bench_tables.py fails on any).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import benchdata

ROOT = benchdata.ROOT
DOCS = ROOT / "docs" / "benchmarks.md"

INTRO = """\
# Benchmarks

Every table below is generated from a results file in `bench/results/` by
`python -m bench --tables`; edit the benchmarks, not the tables.  Each table
says which run it comes from: the file, the commit (and whether the working
tree differed from it), the date, the machine and the GL renderer, and the
command that produced it. A quick run (`--quick`) is a smoke run at small
sizes with few repeats: its tables have the shape of a full run's, but its
times are not the ones to quote.

To reproduce, from the repository root:

```console
pip install -e '.[test]'          # fogleman/sdf (sdf-fork), scipy, playwright ...
python -m bench --quick           # every benchmark, small sizes (minutes)
python -m bench                   # every benchmark, full sizes (an hour or more)
python -m bench numpy mesh        # only those named; --repeats N, --out DIR
python -m bench --list            # the benchmarks
python -m bench --tables          # rewrite this page from bench/results/
```

Each run writes `bench/results/<date>-<commit>.json`. A benchmark that needs
what a fresh clone lacks (Chromium, glslangValidator, a C++ compiler, the
peers' code in `../shared/third_party/` or `$SDFC_THIRD_PARTY`, the git history
of an earlier revision) is recorded as skipped with the reason, or leaves out
only the rows it cannot make and says so under its tables. Each benchmark also
runs alone, `python bench/bench_NAME.py [--quick] [--repeats N]`, and prints
its tables.
"""


# ------------------------------------------------------------ results files


def dumps(data: object) -> str:
    """JSON with a list of plain values (a table row, a column) on one line."""
    def enc(v: object, depth: int) -> str:
        pad = " " * depth
        if isinstance(v, dict):
            if not v:
                return "{}"
            items = [f'{pad} {json.dumps(k)}: {enc(x, depth + 1)}' for k, x in v.items()]
            return "{\n" + ",\n".join(items) + f"\n{pad}}}"
        if isinstance(v, list):
            if all(not isinstance(x, (dict, list)) for x in v):
                return json.dumps(v, allow_nan=False)
            items = [f"{pad} {enc(x, depth + 1)}" for x in v]
            return "[\n" + ",\n".join(items) + f"\n{pad}]"
        return json.dumps(v, allow_nan=False)

    return enc(data, 0) + "\n"


def load(files: list[Path]) -> list[tuple[Path, dict]]:
    """The runs of ``files``, oldest first."""
    runs = [(Path(f), json.loads(Path(f).read_text())) for f in files]
    return sorted(runs, key=lambda r: (r[1].get("date", ""), r[0].name))


def choose(runs: list[tuple[Path, dict]]) -> dict[str, tuple[Path, dict]]:
    """For each benchmark, the run its section comes from: the newest full run
    in which it ran, else the newest quick one, else the newest that tried it."""
    chosen: dict[str, tuple[tuple, Path, dict]] = {}
    for path, run in runs:
        for name, rec in run.get("benchmarks", {}).items():
            ok = rec.get("status") == "ok"
            key = (ok, ok and not rec.get("quick", run.get("quick")), run.get("date", ""),
                   path.name)
            if name not in chosen or key > chosen[name][0]:
                chosen[name] = (key, path, run)
    return {name: (p, r) for name, (_, p, r) in chosen.items()}


# ------------------------------------------------------------ sections


def _shown(path: Path) -> tuple[str, str | None]:
    """(the file's name as shown, its link from docs/ or None)."""
    try:
        rel = path.resolve().relative_to(ROOT)
    except ValueError:
        return str(path), None
    return rel.as_posix(), "../" + rel.as_posix()


def provenance(path: Path, run: dict, quick: bool) -> str:
    """The line that says which run a table comes from."""
    name, link = _shown(path)
    where = f"[`{name}`]({link})" if link else f"`{name}`"
    if run.get("commit"):
        tree = "a working tree that differed from it" if run.get("dirty") else "a clean tree"
        commit = f"commit {run['short']} ({tree})"
    else:
        commit = "no git commit"
    m = run.get("machine", {})
    mem = f", {m['memory_gib']:g} GiB" if m.get("memory_gib") is not None else ""
    gl = run.get("gl", {})
    renderer = (f"{gl.get('renderer')}, OpenGL {gl.get('version')}" if gl.get("renderer")
                else f"no GL ({gl.get('error', 'unknown')})")
    date = run.get("date", "?").replace("T", " ").replace("Z", " UTC")
    kind = ("**quick run** (`--quick`: small sizes, few repeats; not figures to quote)"
            if quick else "full run")
    load = ""
    if m.get("load_before") is not None:
        load = f", load average {m['load_before']:.1f}"
        if m.get("load_after") is not None:
            load += f" before and {m['load_after']:.1f} after"
    return (f"From {where}: {commit}, {date}; {m.get('cpu', '?')}, {m.get('cores', '?')} "
            f"cores{mem}{load}; {renderer}; {kind}.")


HISTORY_RUNS = 12  # the newest full runs a section's history of its targets shows


def history(name: str, key: str, runs: list[tuple[Path, dict]]) -> list[str]:
    """Markdown lines: the targets table ``key`` of benchmark ``name`` as every
    full run of it measured it, newest first (a run measures on a machine whose
    speed drifts; one run is one draw)."""
    rows = []
    for path, run in reversed(runs):
        rec = run.get("benchmarks", {}).get(name, {})
        if rec.get("status") != "ok" or rec.get("quick", run.get("quick")):
            continue
        table = next((benchdata.Table.from_dict(t) for t in rec.get("tables", [])
                      if t.get("key") == key), None)
        if table is not None:
            rows.append((path, run, table))
    if len(rows) < 2:
        return []
    shown = rows[:HISTORY_RUNS]
    names = [c[0] for c in shown[0][2].columns]
    measured, met_at = names.index("measured"), names.index("met")
    targets = [r[0] for r in shown[0][2].rows]
    spec = shown[0][2].columns[measured][1]
    head = ["run", "commit", *targets]
    lines = [f"**The targets in the newest {len(shown)} full runs of {len(rows)}**", "",
             "| " + " | ".join(head) + " |",
             "| " + " | ".join(["---", "---"] + ["---:"] * len(targets)) + " |"]
    met = dict.fromkeys(targets, 0)
    goals = [r[0] for r in shown[0][2].rows if isinstance(r[met_at], bool)]
    for path, run, table in shown:
        same = [c[0] for c in table.columns] == names  # rows of another layout: blank
        by_target = {r[0]: r for r in table.rows} if same else {}
        cells = []
        for target in targets:
            row = by_target.get(target)
            if row is None:
                cells.append("")
                continue
            met[target] += row[met_at] is True
            cells.append(benchdata.cell(row[measured], spec)
                         + (" (met)" if row[met_at] is True else ""))
        commit = run.get("short", "?") + (" (dirty)" if run.get("dirty") else "")
        lines.append("| " + " | ".join([f"`{path.name}`", commit, *cells]) + " |")
    lines += ["", "Met in these runs: " + "; ".join(
        f"{t}: {met[t]} of {len(shown)}" for t in goals) + ".", ""]
    return lines


def section(name: str, path: Path, run: dict,
            runs: list[tuple[Path, dict]] | None = None) -> str:
    """The Markdown of one benchmark's section, markers included; a targets
    table (a "met" column) is followed by its history over ``runs``."""
    rec = run["benchmarks"][name]
    lines = [f"<!-- bench:begin {name} -->", f"## {rec.get('title', name)} (`{name}`)", ""]
    quick = bool(rec.get("quick", run.get("quick")))
    status = rec.get("status")
    if status != "ok":
        what = rec.get("reason") if status == "skipped" else rec.get("error")
        lines += [provenance(path, run, quick), "",
                  f"Not measured ({status}): {what}", "", f"Command: `{rec.get('command')}`", ""]
    for data in rec.get("tables", []) if status == "ok" else []:
        table = benchdata.Table.from_dict(data)
        lines += [f"**{table.title}**", "", provenance(path, run, quick), ""]
        if len(table.commands) == 1:
            lines += [f"Command: `{table.commands[0]}`"]
        else:
            lines += ["Commands:", ""] + [f"- `{c}`" for c in table.commands]
        lines += ["", benchdata.markdown(table), ""]
        for note in table.notes:
            lines += [note, ""]
        if runs and "met" in dict(table.columns):
            lines += history(name, table.key, runs)
    if status == "ok" and rec.get("skipped"):
        lines += ["Left out of this run: " + "; ".join(rec["skipped"]) + ".", ""]
    lines.append(f"<!-- bench:end {name} -->")
    return "\n".join(lines)


def sections(files: list[Path]) -> dict[str, str]:
    """Every benchmark's section made from ``files``, in the runner's order."""
    order = list(benchdata.BENCHMARKS)
    runs = load(files)
    chosen = choose(runs)
    names = sorted(chosen, key=lambda n: (order.index(n) if n in order else len(order), n))
    return {name: section(name, *chosen[name], runs) for name in names}


BLOCK = re.compile(r"<!-- bench:begin (\S+) -->.*?<!-- bench:end \1 -->", re.S)


def render(files: list[Path], current: str | None = None) -> str:
    """The page: ``current`` with its sections remade (those that no run has
    left out, new ones appended), or the intro and every section."""
    made = sections(files)
    if current is None:
        return INTRO + "\n" + "\n\n".join(made.values()) + "\n"
    done: set[str] = set()

    def swap(m: re.Match) -> str:
        done.add(m.group(1))
        return made.get(m.group(1), "")

    text = BLOCK.sub(swap, current)
    extra = [s for n, s in made.items() if n not in done]
    if extra:
        text = text.rstrip("\n") + "\n\n" + "\n\n".join(extra) + "\n"
    return text


def write(docs: Path, files: list[Path]) -> None:
    """Make or remake ``docs`` from ``files``."""
    current = docs.read_text() if docs.is_file() else None
    docs.parent.mkdir(parents=True, exist_ok=True)
    docs.write_text(render(files, current))


def check(docs: Path, files: list[Path]) -> list[str]:
    """What differs between ``docs`` and the sections made from ``files``."""
    if not docs.is_file():
        return [f"{docs} does not exist (python -m bench --tables makes it)"]
    text = docs.read_text()
    made = sections(files)
    found = {m.group(1): m.group(0) for m in BLOCK.finditer(text)}
    problems = []
    for name, want in made.items():
        if name not in found:
            problems.append(f"{docs.name}: no section for {name} (python -m bench --tables)")
        elif found[name] != want:
            got_lines, want_lines = found[name].splitlines(), want.splitlines()
            pairs = zip(got_lines, want_lines, strict=False)
            first = next((i for i, (a, b) in enumerate(pairs) if a != b),
                         min(len(got_lines), len(want_lines)))
            shown = want_lines[first] if first < len(want_lines) else "(end)"
            problems.append(f"{docs.name}: the section of {name} differs from its results "
                            f"file from its line {first + 1}; expected: {shown}")
    for name in sorted(set(found) - set(made)):
        problems.append(f"{docs.name}: a section for {name}, which no results file has")
    return problems
