"""Shared fixtures: scene files, random trees built from the operation table."""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest

import sdfc
from sdfc.core import ops
from sdfc.core.errors import SceneError
from sdfc.core.nodes import Node, make

os.environ["SDFC_VERIFY"] = "1"  # the compiler checks its IR between passes (verify.py)
# A cache folder of the run's own (grids of pictures, mesh files and texts), for
# the commands the tests start too: no test reads what an earlier run left.
_CACHE = tempfile.mkdtemp(prefix="sdfc-test-cache-")
os.environ["SDFC_CACHE_DIR"] = _CACHE
atexit.register(shutil.rmtree, _CACHE, True)
ROOT = Path(__file__).resolve().parent.parent
SCENES = sorted((ROOT / "scenes").glob("*.json"))


def scene_ids(paths):
    return [p.stem for p in paths]


@pytest.fixture(scope="session")
def gl_ready():
    """A real EGL context; the suite requires one (no skipping)."""
    from sdfc.gl import runner as gl

    return gl.context()


def example_file(p) -> str:
    """The file of scenes/assets/ a ``file`` parameter accepts (by its suffixes,
    ``Param.choices``): the one the per-operation scenes use."""
    assets = sorted((ROOT / "scenes" / "assets").iterdir())
    return str(next(f for f in assets if f.suffix.lower() in p.choices))


def random_value(p, rng: np.random.Generator):
    if p.kind == "file":
        return example_file(p)
    if p.kind == "text":
        return str(rng.choice(["sdfc", "Go 42", "a", "Hello, world"]))
    if p.kind == "enum":
        return str(rng.choice(p.choices))
    if p.kind == "color":
        return tuple(rng.uniform(0, 1, 3))
    lo = p.minimum if p.minimum is not None else -1.0
    lo = max(lo, -1.0)
    base = 0.15 if p.minimum is not None and p.minimum >= 0 else lo
    hi = p.maximum if p.maximum is not None else base + 1.0
    if p.name == "angle":
        base, hi = -180.0, 180.0
    if p.kind == "int":  # from the minimum up to 4 (the minimum itself where it is more)
        least = int(max(base, lo))
        return int(rng.integers(least, max(int(min(hi, base + 4)), least) + 1))
    if p.kind == "float":
        return float(rng.uniform(base, hi))
    return tuple(float(x) for x in rng.uniform(base, hi, 3))


def random_node(op: ops.Op, rng: np.random.Generator, children=()) -> Node:
    for _ in range(100):
        params = {p.name: random_value(p, rng) for p in op.params}
        try:
            return make(op.name, params, children)
        except SceneError:
            continue
    raise AssertionError(f"could not draw parameters for {op.name}")


def _leaves() -> list[Node]:
    """Roots of the small per-operation scenes that are bounded shapes."""
    out = []
    for path in SCENES:
        root = sdfc.load(path).root
        if root.spec.category != "blend" and np.all(np.isfinite(sdfc.Scene(root).bounds[0])):
            out.append(root)
    return out


LEAVES: list[Node] = []
# Rows above the leaves of random trees.  Not wrap_around: its field jumps at the
# seam where the strip's ends meet unless the child is the same at x0 and x1 (as
# fogleman/sdf's), so no bound holds for an arbitrary child; its own tests
# (tests/test_solids.py) give it children that close.
INNER = [o for o in ops.OPS if o.category in ("combinator", "modifier", "transform", "warp")
         and o.name != "wrap_around"]


def random_tree(rng: np.random.Generator, depth: int = 4) -> Node:
    """A random tree: per-operation scenes at the leaves, random rows of every
    other category above them (redrawn until the compiler accepts them)."""
    if not LEAVES:
        LEAVES.extend(_leaves())
    if depth == 0 or rng.uniform() < 0.25:
        leaf = LEAVES[rng.integers(len(LEAVES))]
        return leaf.translate(tuple(rng.uniform(-0.5, 0.5, 3)))
    for _ in range(200):
        op = INNER[rng.integers(len(INNER))]
        n = 1 if op.max_children == 1 else int(rng.integers(op.min_children,
                                                            (op.max_children or 3) + 1))
        kids = tuple(random_tree(rng, depth - 1) for _ in range(n))
        try:
            node = random_node(op, rng, kids)
            scene = sdfc.Scene(node)
            scene.program  # noqa: B018  (lowering checks the rules)
        except (SceneError, AssertionError):
            continue
        if scene.lipschitz < 50:
            return node
    raise AssertionError("could not draw a random tree")


def run_cli(*args, env=None, cwd=None):
    """Run ``python -m sdfc`` as a user would; returns the CompletedProcess."""
    import subprocess
    import sys

    full_env = dict(os.environ)
    full_env.update(env or {})
    return subprocess.run([sys.executable, "-m", "sdfc", *map(str, args)], capture_output=True,
                          text=True, env=full_env, cwd=cwd or ROOT, timeout=600)


__all__ = ["ROOT", "SCENES", "random_tree", "random_node", "run_cli", "scene_ids", "sdfc"]


def centre_rule(keep: np.ndarray, kids: list, c_lo: np.ndarray, cell: float,
                slack: float) -> np.ndarray:
    """The grid build's second test on (cell, child) pairs ``keep`` (cells
    with lower corners ``c_lo``, by rows): a child stays where its value at the
    cell's centre is within the cell's diagonal plus ``slack`` of the nearest
    kept child's there; the values from each child as a scene of its own."""
    centre = c_lo + 0.5 * cell
    value = np.stack([sdfc.Scene(k).evaluate(centre, backend="numpy")[:, 0] for k in kids],
                     axis=1).astype(np.float64)
    nearest = np.where(keep, value, np.inf).min(axis=1, keepdims=True)
    return keep & (value <= nearest + np.sqrt(3) * cell + slack)
