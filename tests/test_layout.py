"""The package's layout: imports point down the stages only, with no circle.

Reads every module's imports from its source (``import`` and ``from`` forms,
at the top, inside functions and under ``TYPE_CHECKING`` alike), so an import
hidden in a function cannot hold a circle together.  A module imported on
first use (``lazy.module("sdfc.mesh")``, see sdfc/core/lazy.py) counts as an
import of it, with the same rules."""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "sdfc"

# The stages, lowest first: a module may import its own stage's modules and
# those of the stages before it, never one after it.
STAGES = (
    ("core", ("sdfc.core",)),
    ("frontend", ("sdfc.frontend",)),
    ("compiler", ("sdfc.compiler",)),
    ("glsl", ("sdfc.glsl",)),
    ("cpu", ("sdfc.cpu",)),
    ("gl", ("sdfc.gl",)),
    ("mesh", ("sdfc.mesh",)),
    ("scene", ("sdfc.scene",)),
    ("batch", ("sdfc.batch",)),
    ("view", ("sdfc.view",)),
    ("fogleman", ("sdfc.fogleman",)),
    ("top", ("sdfc.compare", "sdfc.cli", "sdfc.__main__", "sdfc")),
)

# Imports allowed inside functions: optional dependencies, absent from a plain install.
OPTIONAL = ("dask", "distributed", "imageio_ffmpeg", "IPython", "fontTools", "meshio",
            "matplotlib")


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def stage_of(module: str) -> int:
    best, rank = -1, -1
    for i, (_, prefixes) in enumerate(STAGES):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best:
                best, rank = len(prefix), i
    assert rank >= 0, f"{module} is in no stage of STAGES"
    return rank


def imports(path: Path, modules: set[str], text: str | None = None
            ) -> list[tuple[str, int, bool]]:
    """(imported module, line, inside a function) for every import of ``path``
    (of ``text`` as if it were that module's source, when given)."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = []

    def visit(node: ast.AST, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inside = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                       ast.Lambda))
            if isinstance(child, ast.Import):
                out.extend((a.name, child.lineno, inside) for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")[:len(package.split(".")) - child.level + 1]
                    target = ".".join(base + ([child.module] if child.module else []))
                else:
                    target = child.module or ""
                # ``from pkg import module`` depends on the module, not on pkg's __init__
                names = [f"{target}.{a.name}" for a in child.names]
                out.extend((n, child.lineno, inside) for n in names if n in modules)
                if not all(n in modules for n in names):
                    out.append((target, child.lineno, inside))
            elif lazy_target(child) is not None:
                out.append((lazy_target(child), child.lineno, inside))
            visit(child, inside)

    visit(ast.parse(path.read_text() if text is None else text, str(path)), False)
    return out


def lazy_target(node: ast.AST) -> str | None:
    """The module of a ``lazy.module("name")`` call (None for any other node)."""
    if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
            and node.func.attr == "module" and isinstance(node.func.value, ast.Name)
            and node.func.value.id == "lazy"):
        assert len(node.args) == 1 and isinstance(node.args[0], ast.Constant) and isinstance(
            node.args[0].value, str), f"line {node.lineno}: lazy.module takes a module's name"
        return node.args[0].value
    return None


def graph() -> tuple[dict[str, Path], dict[str, list[tuple[str, int, bool]]]]:
    files = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}
    return files, {m: imports(p, set(files)) for m, p in files.items()}


def upward(files, edges) -> list[str]:
    bad = []
    for mod, found in edges.items():
        for target, line, _ in found:
            if target in files and target != "sdfc" and stage_of(target) > stage_of(mod):
                bad.append(f"{files[mod].name}:{line}: {mod} ({STAGES[stage_of(mod)][0]}) "
                           f"imports {target} ({STAGES[stage_of(target)][0]})")
    return bad


def circles(files, edges) -> list[list[str]]:
    """Every strongly connected set of more than one module (Tarjan, iterative)."""
    succ = {m: sorted({t for t, _, _ in found if t in files and t != m and t != "sdfc"})
            for m, found in edges.items()}
    index, low, on, stack, out, counter = {}, {}, set(), [], [], [0]
    for start in succ:
        if start in index:
            continue
        work = [(start, iter(succ[start]))]
        index[start] = low[start] = counter[0]
        counter[0] += 1
        stack.append(start)
        on.add(start)
        while work:
            node, it = work[-1]
            nxt = next(it, None)
            if nxt is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    group = []
                    while True:
                        m = stack.pop()
                        on.discard(m)
                        group.append(m)
                        if m == node:
                            break
                    if len(group) > 1:
                        out.append(sorted(group))
            elif nxt not in index:
                index[nxt] = low[nxt] = counter[0]
                counter[0] += 1
                stack.append(nxt)
                on.add(nxt)
                work.append((nxt, iter(succ[nxt])))
            elif nxt in on:
                low[node] = min(low[node], index[nxt])
    return out


def test_every_module_is_in_a_stage():
    files, _ = graph()
    for mod in files:
        stage_of(mod)


def test_imports_point_down_the_stages():
    files, edges = graph()
    assert upward(files, edges) == []


def test_no_import_circle():
    files, edges = graph()
    assert circles(files, edges) == []


def test_no_import_inside_a_function_but_optional_dependencies():
    files, edges = graph()
    bad = [f"{mod}:{line}: {target}" for mod, found in edges.items()
           for target, line, inside in found
           if inside and target.split(".")[0] not in OPTIONAL]
    assert bad == []


def test_the_checks_catch_what_they_look_for():
    """An upward import and a circle planted in a copy of the graph are found."""
    files, edges = graph()
    edges = {m: list(v) for m, v in edges.items()}
    edges["sdfc.core.nodes"].append(("sdfc.scene", 1, True))
    assert any("sdfc.core.nodes (core) imports sdfc.scene" in b for b in upward(files, edges))
    assert any("sdfc.core.nodes" in c and "sdfc.scene" in c for c in circles(files, edges))



def test_the_records_are_structs():
    """No module makes a dataclass: the records are msgspec Structs (see
    tests/test_startup.py, RECORDS), so a command loads no class made by exec."""
    bad = [f"{path.relative_to(PACKAGE.parent)}:{node.lineno}"
           for path in sorted(PACKAGE.rglob("*.py"))
           for node in ast.walk(ast.parse(path.read_text()))
           if isinstance(node, ast.Import | ast.ImportFrom)
           and "dataclasses" in ([a.name for a in node.names] if isinstance(node, ast.Import)
                                 else [node.module])]
    assert bad == []

def test_lazy_modules_exist():
    """Every module named to ``lazy.module`` exists (a misspelt name would
    fail only when its first attribute is read)."""
    files, _ = graph()
    lazy = {(mod, target) for mod, path in files.items()
            for target in filter(None, map(lazy_target, ast.walk(ast.parse(path.read_text()))))}
    assert lazy, "no module is imported on first use"
    for mod, target in lazy:
        assert target in files if target.startswith("sdfc.") else (
            importlib.util.find_spec(target) is not None), f"{mod}: no module {target}"


@pytest.mark.parametrize("source, expected", [
    ("from ..scene import Scene\n", "sdfc.scene"),
    ("def f():\n    from . import reference\n", "sdfc.cpu.reference"),
    ("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from ..gl import runner\n",
     "sdfc.gl.runner"),
    ("from ..core import lazy\nrunner = lazy.module('sdfc.gl.runner')\n", "sdfc.gl.runner"),
])
def test_imports_are_read_in_every_form(source, expected):
    files, _ = graph()
    found = [t for t, _, _ in imports(PACKAGE / "cpu" / "geometry.py", set(files), source)]
    assert expected in found
