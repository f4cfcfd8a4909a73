"""Fuzzing the command line with hostile scene files, trees, file names and
output patterns: every run ends in success or in exit 2 with one located line
on standard error, never a traceback, and a refused run writes nothing."""

from __future__ import annotations

import copy
import json
import random

import pytest
from click.testing import CliRunner
from conftest import SCENES

from sdfc.cli import main

# Values that have broken parsers: out of float32's range, denormal, integers
# beyond any float, wrong types, empty containers.
HOSTILE = [1e39, -1e39, 1e-39, -0.0, 0, 10**20, 10**400, 1e308, -1, 3.5e38, "1", "", None,
           True, [], {}, [1, 2], [[1, 2, 3]], {"keys": []}, 1e-300, 2**31, -(2**63)]


def _leaves(value, path=()):
    """Paths of the numbers, strings and short lists inside a JSON value."""
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(value, list):
        yield path
        for i, v in enumerate(value):
            yield from _leaves(v, (*path, i))
    else:
        yield path


def _set(doc, path, value):
    for key in path[:-1]:
        doc = doc[key]
    doc[path[-1]] = value


def _run(args, tmp_path):
    """Exit code, standard error and what the run left in an empty folder."""
    out = tmp_path / "out"
    out.mkdir(exist_ok=True)
    result = CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=True)
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise AssertionError(f"traceback for {args}: {result.exception!r}")
    return result.exit_code, result.stderr, sorted(p.name for p in out.iterdir())


def _check_refusal(code, err, left, name):
    assert code in (0, 2), (code, err)
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("sdfc: error:"), err
        assert name in lines[0], err  # the message names the file
        assert left == [], left


MUTATIONS = [(path, seed) for seed, path in enumerate(SCENES * 2)]


@pytest.mark.parametrize(("path", "seed"), MUTATIONS, ids=[f"{p.stem}-{s}" for p, s in MUTATIONS])
def test_mutated_scene_files(tmp_path, path, seed):
    rng = random.Random(seed)
    doc = json.loads(path.read_text())
    for _ in range(3):
        mutated = copy.deepcopy(doc)
        leaves = [p for p in _leaves(mutated["scene"], ("scene",)) if len(p) > 1]
        _set(mutated, rng.choice(leaves), copy.deepcopy(rng.choice(HOSTILE)))
        scene = tmp_path / "mutated.json"
        scene.write_text(json.dumps(mutated))
        code, err, left = _run(["compile", scene, "--target", "shadertoy", "--no-validate",
                                "-o", tmp_path / "out" / "s.glsl"], tmp_path)
        _check_refusal(code, err, left, "mutated.json")
        for f in (tmp_path / "out").iterdir():
            f.unlink()


def _tree(rng, depth, width):
    if depth == 0 or rng.random() < 0.2:
        return {"op": "sphere", "radius": rng.uniform(0.01, 1.0)}
    op = rng.choice(["union", "smooth_union", "intersection", "translate", "offset"])
    if op == "translate":
        return {"op": op, "offset": [rng.uniform(-1, 1) for _ in range(3)],
                "children": [_tree(rng, depth - 1, width)]}
    if op == "offset":
        return {"op": op, "radius": 0.01, "children": [_tree(rng, depth - 1, width)]}
    node = {"op": op, "children": [_tree(rng, depth - 1, width)
                                   for _ in range(rng.randint(1, width))]}
    if op == "smooth_union":
        node["radius"] = 0.1
    return node


@pytest.mark.parametrize(("depth", "width"), [(60, 1), (300, 1), (6, 4), (2, 400), (1, 2000)])
def test_deep_and_wide_trees(tmp_path, depth, width):
    scene = tmp_path / "tree.json"
    scene.write_text(json.dumps({"scene": _tree(random.Random(depth * width), depth, width)}))
    code, err, left = _run(["compile", scene, "--no-validate", "-o", tmp_path / "out" / "t.frag"],
                           tmp_path)
    _check_refusal(code, err, left, "tree.json")
    if code == 0:
        assert left == ["t.frag"]


@pytest.mark.parametrize("name", ["a b.json", "ü.json", "-dash.json", "...json", "a\nb.json",
                                  "x;rm.json", "%s%n.json", "{scene}.json"])
def test_odd_file_names(tmp_path, name):
    scene = tmp_path / name
    scene.write_text(SCENES[0].read_text())
    code, err, left = _run(["compile", scene, "--target", "shadertoy", "--no-validate",
                            "-o", tmp_path / "out" / "s.glsl"], tmp_path)
    assert code == 0, err
    text = (tmp_path / "out" / "s.glsl").read_text()
    assert "\nb.json" not in text  # a newline in the name never starts a line of code


@pytest.mark.parametrize("pattern", ["{frame:c}{frame:c}.png", "{frame:0400000000d}.png",
                                     "../{scene}.png", "/tmp/{scene}.png", "{scene!r}.png",
                                     "{0}.png", "{frame.__class__}.png", "{nope}.png"])
def test_hostile_output_patterns(tmp_path, pattern):
    scene = tmp_path / "s.json"
    scene.write_text(SCENES[0].read_text())
    manifest = tmp_path / "m.json"
    manifest.write_text(json.dumps({"scenes": ["s.json"], "frames": "0:2",
                                    "output": pattern}))
    code, err, left = _run(["batch", manifest, "--dry-run", "-q"], tmp_path)
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("sdfc: error:") and "m.json" in lines[0]
