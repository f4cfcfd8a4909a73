"""docs/benchmarks.md holds what ``python -m bench --tables`` makes from the
committed results files, and the runner writes results files that carry what
a table needs (commit, machine, GL renderer, threads, versions, commands), in
the shape of the committed ones."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from conftest import ROOT

sys.path.insert(0, str(ROOT / "bench"))

import benchdata  # noqa: E402
import benchdocs  # noqa: E402


def committed_results() -> list:
    """The results files git tracks (a run left in bench/results/ is not theirs)."""
    out = subprocess.run(["git", "ls-files", "bench/results/*.json"], cwd=ROOT,
                         capture_output=True, text=True)
    if out.returncode != 0:
        pytest.skip("not a git checkout: the committed results files are unknown")
    return [ROOT / line for line in out.stdout.split()]


def test_docs_tables_are_made_from_the_committed_results():
    files = committed_results()
    assert files, "bench/results/ holds no committed results file"
    assert benchdocs.check(benchdocs.DOCS, files) == []


def test_the_check_sees_a_changed_or_missing_table(tmp_path):
    files = committed_results()
    text = benchdocs.DOCS.read_text()
    sections = benchdocs.sections(files)
    name, section = next(iter(sections.items()))
    rows = [line for line in section.splitlines() if line.startswith("| ") and "---" not in line]
    row = rows[1]  # the first row under a header
    edited = row.replace(" | ", " | 9", 1)
    assert edited != row
    docs = tmp_path / "benchmarks.md"
    docs.write_text(text.replace(row, edited, 1))
    problems = benchdocs.check(docs, files)
    assert len(problems) == 1 and name in problems[0], problems
    docs.write_text(text.replace(section, ""))
    problems = benchdocs.check(docs, files)
    assert len(problems) == 1 and f"no section for {name}" in problems[0], problems


def test_every_committed_benchmark_ran_or_says_why():
    for path in committed_results():
        run = json.loads(path.read_text())
        assert set(run["benchmarks"]) <= set(benchdata.BENCHMARKS)
        for name, rec in run["benchmarks"].items():
            assert rec["status"] in ("ok", "skipped", "failed"), (path.name, name)
            if rec["status"] == "ok":
                assert rec["tables"], (path.name, name)
            else:
                assert rec.get("reason") or rec.get("error"), (path.name, name)


def _shape(rec: dict) -> list:
    return [(t["key"], [c[0] for c in t["columns"]]) for t in rec["tables"]]


def test_a_quick_run_writes_the_committed_shape(gl_ready, tmp_path):
    """A fresh results folder, no third-party code: the runner makes the folder,
    records the run, and its tables have the committed tables' columns; the
    paper's C++ row is left out with the reason."""
    out = tmp_path / "results"
    env = dict(os.environ, SDFC_THIRD_PARTY=str(tmp_path / "none"))
    done = subprocess.run([sys.executable, "-m", "bench", "cli", "molecule", "--quick",
                           "--out", str(out)], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    (path,) = out.glob("*.json")
    run = json.loads(path.read_text())
    assert path.name.endswith(f"-{run['short']}.json")
    assert len(run["commit"]) == 40 and isinstance(run["dirty"], bool)
    assert run["date"].endswith("Z") and run["quick"] is True
    assert run["machine"]["cores"] == os.cpu_count() and run["machine"]["memory_gib"] > 0
    assert run["machine"]["cpu"]
    assert run["gl"]["renderer"] == gl_ready.info["GL_RENDERER"]
    assert run["threads"]["sdfc_numpy_threads"] >= 1
    assert run["versions"]["python"] and run["versions"]["numpy"]
    cli, molecule = run["benchmarks"]["cli"], run["benchmarks"]["molecule"]
    assert cli["status"] == molecule["status"] == "ok"
    assert cli["command"] == "python bench/bench_cli.py --quick"
    for table in cli["tables"] + molecule["tables"]:
        assert table["commands"] and table["rows"]
    assert [r[0] for r in molecule["tables"][0]["rows"]] == ["sdfc (GL, segment tracing)"]
    assert len(molecule["skipped"]) == 1 and "is not at" in molecule["skipped"][0]
    committed = {}
    for f in committed_results():
        for name, rec in json.loads(f.read_text())["benchmarks"].items():
            if rec["status"] == "ok":
                committed[name] = rec
    assert _shape(cli) == _shape(committed["cli"])
    assert _shape(molecule) == _shape(committed["molecule"])
    # The page made from this run alone names it.
    page = benchdocs.render([path])
    assert f"commit {run['short']}" in page and "**quick run**" in page
    assert "Left out of this run: paper's C++" in page


def test_a_benchmark_that_cannot_run_says_why(tmp_path):
    out = tmp_path / "compile.json"
    done = subprocess.run([sys.executable, str(ROOT / "bench" / "bench_compile.py"),
                           "--before", "0" * 40, "--json", str(out)], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "does not have" in json.loads(out.read_text())["skipped"]


def _run_with_goals(path, date: str, short: str, measured: list, quick: bool = False):
    table = benchdata.Table("goals", "Targets", [("target", ""), ("measured", ".2f"),
                                                 ("goal", ""), ("met", "")])
    table.add("speed-up (x)", measured[0], ">= 4", measured[0] >= 4)
    table.add("a floor (x)", measured[1], "-", "-")
    path.write_text(json.dumps({
        "date": date, "commit": short * 5, "short": short, "dirty": False, "quick": quick,
        "benchmarks": {"process": {"title": "Whole processes", "status": "ok", "quick": quick,
                                   "tables": [table.to_dict()]}}}))
    return path


def test_a_targets_table_is_followed_by_every_full_run_s_measure(tmp_path):
    files = [_run_with_goals(tmp_path / "a.json", "2026-01-01", "aaaaaaa", [4.4, 1.5]),
             _run_with_goals(tmp_path / "b.json", "2026-01-02", "bbbbbbb", [3.7, 1.4]),
             _run_with_goals(tmp_path / "q.json", "2026-01-03", "ccccccc", [9.0, 1.0], True),
             _run_with_goals(tmp_path / "c.json", "2026-01-04", "ddddddd", [4.1, 1.6])]
    section = benchdocs.sections(files)["process"]
    history = section[section.index("**The targets in the newest"):]
    lines = [line for line in history.splitlines() if line.startswith("| `")]
    # Newest first; the quick run is not one of them; the floor is shown, never "met".
    assert [line.split(" | ")[1] for line in lines] == ["ddddddd", "bbbbbbb", "aaaaaaa"]
    assert lines[0].endswith("| 4.10 (met) | 1.60 |") and lines[1].endswith("| 3.70 | 1.40 |")
    assert "full runs of 3**" in history
    assert "Met in these runs: speed-up (x): 2 of 3." in history
