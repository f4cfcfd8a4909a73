"""The IR checks between passes (sdfc/compiler/verify.py): every compiled scene
and random tree passes them, and corrupted programs and DAGs are caught with a
message naming the function and line (or the group, or the node)."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from conftest import ROOT, SCENES, random_tree, run_cli, scene_ids
from msgspec import structs

import sdfc
from sdfc.compiler import fold as fold_stage
from sdfc.compiler import linearize as linearize_stage
from sdfc.compiler import lower as lower_stage
from sdfc.compiler.accel import build as accel
from sdfc.compiler.interface import compile_program
from sdfc.compiler.verify import VerifyError, check_node, verify, verify_lowered, verifying
from sdfc.core.errors import SdfcError, UsageError
from sdfc.core.ir import Builtin, Form, Function, Line, LNode, NodeKind, Program, ValueType
from sdfc.glsl import validate
from sdfc.scene import Animation

STRATEGIES = accel.STRATEGIES


def example_scenes() -> list[tuple[str, sdfc.Scene]]:
    """Every scene examples/ holds: its animations at a few times, and the
    scenes a batch manifest there names."""
    out = []
    for path in sorted((ROOT / "examples").glob("*.json")):
        doc = json.loads(path.read_text())
        if "scenes" in doc:  # a batch manifest: the scene files it renders
            for name in doc["scenes"]:
                scene_path = (path.parent / name).resolve()
                out.append((f"{path.stem}:{scene_path.stem}", sdfc.load(scene_path)
                            if "animation" not in json.loads(scene_path.read_text())
                            else Animation.load(scene_path).scene(0.0)))
            continue
        anim = Animation.load(path)
        out += [(f"{path.stem}@{t}", anim.scene(t)) for t in (0.0, 0.7)]
    return out


def check(root, strategy: str = "auto", animated=frozenset()) -> Program:
    """``root`` compiled with ``strategy`` and checked (program and DAG)."""
    program = compile_program(root, strategy, animated=animated)
    verify(program)
    verify_lowered(program.lowered)
    return program


def test_the_suite_runs_with_the_checks_on():
    assert verifying()  # tests/conftest.py sets SDFC_VERIFY=1 for every test


@pytest.mark.parametrize("path", SCENES, ids=scene_ids(SCENES))
def test_every_scene_verifies(path):
    scene = sdfc.load(path)
    for strategy in STRATEGIES:
        check(scene.root, strategy)
    scene.compile()


def test_every_example_verifies():
    found = example_scenes()
    assert len(found) >= 4
    for _, scene in found:
        for strategy in STRATEGIES:
            check(scene.root, strategy, scene.animated)


@pytest.mark.parametrize("seed", range(12))
def test_random_trees_verify(seed):
    root = random_tree(np.random.default_rng(500 + seed), depth=4)
    for strategy in STRATEGIES:
        check(root, strategy)


def spheres(n: int, seed: int = 1) -> list:
    rng = np.random.default_rng(seed)
    return [sdfc.sphere(radius=float(r)).translate(tuple(float(x) for x in o))
            for r, o in zip(rng.uniform(0.1, 0.3, n), rng.uniform(-3, 3, (n, 3)), strict=True)]


def blobs(n: int, seed: int = 2) -> sdfc.Node:
    rng = np.random.default_rng(seed)
    return sdfc.blend(*[sdfc.blob(centre=tuple(float(x) for x in o), radius=0.8)
                        for o in rng.uniform(-2, 2, (n, 3))])


def scene_tree() -> sdfc.Node:
    """Subtrees reached from several places (functions of the scene), a warp
    with a post bound, a union grid inside a function and a blend grid."""
    c = sdfc.smooth_union(sdfc.sphere(radius=0.5), sdfc.ellipsoid(radii=(0.3, 0.5, 0.4)),
                          radius=0.2)
    b = sdfc.union(c, sdfc.torus(major_radius=0.5, minor_radius=0.1).translate((0, 1, 0)),
                   sdfc.smooth_union(*spheres(3), radius=0.1))
    return sdfc.union(b.translate((1, 0, 0)), b.translate((-1, 0, 0)), sdfc.twist(c, rate=0.5),
                      sdfc.offset(c, radius=0.1), blobs(3).translate((0, 2, 0)))


def bound_tree() -> sdfc.Node:
    """Subtrees with local bounds reached from several places (functions of
    the bound), a blend grid's local bound among them."""
    s = sdfc.smooth_union(sdfc.sphere(radius=0.5), sdfc.sphere(radius=0.3).translate((0.5, 0, 0)),
                          radius=0.2)
    return sdfc.union(s.translate((1, 0, 0)), s.translate((-1, 0, 0)),
                      blobs(50).translate((0, 2, 0)), blobs(50).translate((0, -2, 0)),
                      sdfc.offset(s, radius=0.1).scale(2.0))


@pytest.mark.parametrize(("name", "root"), [
    ("union grid", sdfc.union(*spheres(30))),
    ("smooth union grid", sdfc.smooth_union(*spheres(30), radius=0.1)),
    ("blend grid", blobs(60)),
    ("numbers in the table", sdfc.union(*spheres(30), *[
        sdfc.twist(sdfc.box(size=(0.2, 0.3, 0.2)), rate=0.1 * k).translate((k, 0, 0))
        for k in range(1, 101)])),
    ("shared subtrees", scene_tree()),
    ("shared local bounds", bound_tree()),
], ids=lambda x: x if isinstance(x, str) else "")
def test_grids_and_functions_verify(name, root):
    for strategy in STRATEGIES:
        program = check(root, strategy)
        if strategy == "grid":
            assert program.groups
    if name == "numbers in the table":  # past the uniforms' room, after the groups' texels
        program = compile_program(root)
        assert program.groups and program.params_base == accel.texels(program.groups[0])


def test_a_grid_inside_a_function_runs(gl_ready):
    """A group read in a function other than the scene's (ordering the functions
    once took the group for a function and failed): glslang takes the shader and
    the GPU gives the numpy reference's field."""
    scene = sdfc.Scene(scene_tree())
    scene = scene.replace(settings=scene.settings.replace(accel="grid"))
    assert any(x.form is Form.GROUP for fn in scene.program.functions[:-1] for x in fn.lines)
    validate.validate(scene.compile(), "frag")
    pts = np.random.default_rng(4).uniform(-3, 3, (20_000, 3)).astype(np.float32)
    gpu, cpu = scene.distance(pts, backend="gl"), scene.distance(pts)
    assert np.max(np.abs(gpu - cpu)) <= 1e-4 * (1 + np.max(np.abs(cpu)))


# ------------------------------------------------------------------ corrupted programs


@pytest.fixture(scope="module")
def program() -> Program:
    """A program with functions calling each other and union and blend groups."""
    out = compile_program(scene_tree(), "grid")
    assert len(out.functions) > 2
    assert {type(g) for g in out.groups} == {accel.Group, accel.BlendGroup}
    return out


@pytest.fixture(scope="module")
def bounded() -> Program:
    """A program whose local bound has functions calling each other and a blend
    group's bound."""
    out = compile_program(bound_tree())
    assert len(out.bound) > 2
    assert any(x.form is Form.GROUP_BOUND for fn in out.bound for x in fn.lines)
    return out


def find(functions: tuple[Function, ...], test) -> tuple[Function, int, Line]:
    """The first (function, index, line) of ``functions`` where ``test(function,
    index, line)`` holds."""
    for fn in functions:
        for i, line in enumerate(fn.lines):
            if test(fn, i, line):
                return fn, i, line
    raise AssertionError("no such line")


def with_line(program: Program, fn: Function, i: int, line: Line | None) -> Program:
    """``program`` with line ``i`` of ``fn`` replaced by ``line`` (None: removed)."""
    lines = fn.lines[:i] + ((line,) if line is not None else ()) + fn.lines[i + 1:]
    new = structs.replace(fn, lines=lines)

    def swap(fns):
        return tuple(new if f is fn else f for f in fns)

    return structs.replace(program, functions=swap(program.functions),
                               bound=swap(program.bound))


def caught(program: Program, *parts: str) -> str:
    with pytest.raises(VerifyError) as info:
        verify(program)
    message = str(info.value)
    for part in parts:
        assert part in message, message
    return message


def names_line(fn: Function, i: int) -> str:
    return f"{fn.name}, line {i} "


def test_the_real_programs_verify(program, bounded):
    verify(program)
    verify(bounded)


def test_a_call_given_a_distance_for_its_point(program):
    fn, i, line = find(program.functions, lambda f, i, x: x.form is Form.CALL and any(
        y.type is ValueType.DIST for y in f.lines[:i]))
    dist = next(x.dst for x in fn.lines[:i] if x.type is ValueType.DIST)
    bad = with_line(program, fn, i, structs.replace(line, args=(dist,)))
    caught(bad, names_line(fn, i), f"operand 0 (sdc_v{dist}) is a dist, expected a point")


def test_a_call_typed_as_a_point(program):
    fn, i, line = find(program.functions, lambda f, i, x: x.form is Form.CALL)
    bad = with_line(program, fn, i, structs.replace(line, type=ValueType.POINT))
    caught(bad, names_line(fn, i), "computes a point, expected")


def test_a_value_read_before_it_is_defined(program):
    fn, i, line = find(program.functions,
                       lambda f, i, x: x.form is Form.HELPER and len(x.args) == 2)
    later = max(x.dst for x in fn.lines) + 1
    bad = with_line(program, fn, i, structs.replace(line, args=(line.args[0], later)))
    caught(bad, names_line(fn, i), f"reads sdc_v{later} before it is defined")
    # Lines out of order: a value's line moved after a line that reads it.
    fn, i, line = find(program.functions,
                       lambda f, i, x: x.form is Form.HELPER and x.args[0] > 0)
    j = next(k for k, x in enumerate(fn.lines) if x.dst == line.args[0])
    lines = fn.lines[:j] + fn.lines[j + 1:i + 1] + (fn.lines[j],) + fn.lines[i + 1:]
    bad = structs.replace(program, functions=tuple(
        structs.replace(f, lines=lines) if f is fn else f for f in program.functions))
    caught(bad, names_line(fn, i - 1), f"reads sdc_v{line.args[0]} before it is defined")


def test_a_value_defined_twice(program):
    fn, i, line = find(program.functions, lambda f, i, x: x.form is Form.HELPER and x.dst > 2)
    bad = with_line(program, fn, i, structs.replace(line, dst=fn.lines[i - 1].dst))
    caught(bad, names_line(fn, i), "is defined a second time")


def test_a_missing_callee(program):
    fn, i, line = find(program.functions, lambda f, i, x: x.form is Form.CALL)
    bad = with_line(program, fn, i, structs.replace(line, callee="sdc_node99"))
    caught(bad, names_line(fn, i), "calls 'sdc_node99', which is no function")


def test_a_callee_defined_after_its_caller(program):
    callee = program.functions[0]
    swapped = (program.functions[1], callee) + program.functions[2:]
    fn, i, line = find(swapped,
                       lambda f, i, x: x.form is Form.CALL and x.callee == callee.name)
    caught(structs.replace(program, functions=swapped), names_line(fn, i),
           f"calls {callee.name} before it is defined")


def test_a_missing_group(program):
    fn, i, line = find(program.functions, lambda f, i, x: x.form is Form.GROUP)
    bad = with_line(program, fn, i, structs.replace(line, callee="sdc_group9"))
    caught(bad, names_line(fn, i), "reads the group 'sdc_group9', which is none of")


def test_a_group_of_the_wrong_type(program):
    fn, i, line = find(program.functions,
                       lambda f, i, x: x.form is Form.GROUP and x.type is ValueType.FIELD)
    bad = with_line(program, fn, i, structs.replace(line, type=ValueType.DIST))
    caught(bad, names_line(fn, i), "computes a dist, expected field")


def test_a_bad_slot_index(program):
    fn, i, line = find(program.functions, lambda f, i, x: bool(x.slots))
    slot = structs.replace(line.slots[0], index=program.slots)
    bad = with_line(program, fn, i, structs.replace(line, slots=(slot, *line.slots[1:])))
    caught(bad, names_line(fn, i), f"slot index {program.slots} out of Program.slots")


def test_a_slot_that_does_not_hold_its_number(program):
    fn, i, line = find(program.functions, lambda f, i, x: bool(x.slots))
    s = line.slots[0]
    slot = structs.replace(s, value=tuple(v + 1.0 for v in s.value))
    bad = with_line(program, fn, i, structs.replace(line, slots=(slot, *line.slots[1:])))
    caught(bad, names_line(fn, i), "but Program.values")


def test_a_wrong_arity(program):
    fn, i, line = find(program.functions, lambda f, i, x: x.op == "smooth_union")
    bad = with_line(program, fn, i, structs.replace(line, args=line.args[:1]))
    caught(bad, names_line(fn, i), "takes 2 operands (dist, dist), has 1")
    fn, i, line = find(program.functions, lambda f, i, x: x.op == "sphere")
    bad = with_line(program, fn, i, structs.replace(line, slots=()))
    verify(bad)  # a row's numbers are its own: their count is not checked here
    bad = with_line(program, fn, i, structs.replace(line, args=(0, 0)))
    caught(bad, names_line(fn, i), "takes 1 operand (point), has 2")


def test_a_type_or_form_that_is_no_member(program):
    fn, i, line = find(program.functions, lambda f, i, x: x.form is Form.HELPER)
    caught(with_line(program, fn, i, structs.replace(line, type="vec3")),
           names_line(fn, i), "its type 'vec3' is no ValueType")
    caught(with_line(program, fn, i, structs.replace(line, op="spehre")),
           names_line(fn, i), "'spehre' is neither a row of the operation table")
    fn, i, line = find(program.functions, lambda f, i, x: x.form is Form.CALL)
    caught(with_line(program, fn, i, structs.replace(line, op="call")),
           names_line(fn, i), "written as the string 'call'")
    fn, i, line = find(program.functions, lambda f, i, x: x.op == Builtin.MAX)
    caught(with_line(program, fn, i, structs.replace(line, op="max")),
           names_line(fn, i), "written as a string")


def test_a_helper_or_wrap_that_is_not_the_rows(program):
    fn, i, line = find(program.functions, lambda f, i, x: x.op == "sphere")
    caught(with_line(program, fn, i, structs.replace(line, helper="sdc_box")),
           names_line(fn, i), "calls 'sdc_box', expected 'sdc_sphere'")
    caught(with_line(program, fn, i, structs.replace(line, wrap="")),
           names_line(fn, i), "wrapped in 'nothing', expected 'sdc_leaf'")


def test_bound_lines(bounded):
    fn, i, line = find(bounded.bound, lambda f, i, x: x.op == Builtin.MAX)
    caught(with_line(bounded, fn, i, structs.replace(line, op=Builtin.PAINT)),
           names_line(fn, i), "paint is no builtin of bound functions")
    fn, i, line = find(bounded.bound, lambda f, i, x: x.form is Form.CALL)
    caught(with_line(bounded, fn, i, structs.replace(line, args=line.args[:2])),
           names_line(fn, i), "takes 3 operands (point, point, scalar), has 2")
    caught(with_line(bounded, fn, i, structs.replace(line, type=ValueType.DIST)),
           names_line(fn, i), "computes a dist, expected scalar")
    fn, i, line = find(bounded.bound, lambda f, i, x: x.form is Form.GROUP_BOUND)
    caught(with_line(bounded, fn, i, structs.replace(line, op=Form.GROUP)),
           names_line(fn, i), "a group line in a bound function")
    fn, i, line = find(bounded.bound, lambda f, i, x: x.op == "sphere")
    caught(with_line(bounded, fn, i, structs.replace(line, helper="sdc_sphere")),
           names_line(fn, i), "calls 'sdc_sphere', expected 'sdc_seg_sphere'")


def test_inputs_and_result(program, bounded):
    fn = program.functions[-1]
    caught(with_line(program, fn, 0, None), "sdc_scene, line 0 ",
           "reads sdc_v0 before it is defined")
    point = next(x for x in fn.lines if x.type is ValueType.POINT and x.form is not Form.INPUT)
    caught(structs.replace(program, functions=program.functions[:-1] + (
        structs.replace(fn, result=point.dst),)),
        f"sdc_scene: a scene function returns a dist, its result sdc_v{point.dst} is a point")
    fn = bounded.bound[-1]
    caught(structs.replace(bounded, bound=bounded.bound[:-1] + (
        structs.replace(fn, result=10 ** 6),)),
        "sdc_bound: its result sdc_v1000000 is no line of it")
    line = fn.lines[0]
    caught(with_line(bounded, fn, 0, structs.replace(line, type=ValueType.SCALAR)),
           "sdc_bound, line 0 ", "input 0 of a bound function is a point, not a scalar")
    caught(structs.replace(bounded, bound=bounded.bound[:-1]), "the bound functions",
           "the last one must be sdc_bound")


def test_a_truncated_group_table(program):
    caught(structs.replace(program, table=program.table[:-1]), "Program.table")
    flat = program.table.reshape(-1, 4).copy()
    g = program.groups[0]
    flat[g.base + 1, 1] += 1.0
    caught(structs.replace(program, table=flat.reshape(program.table.shape)),
           "Program.table: texel", f"({g.name})")
    caught(structs.replace(program, table=program.table.astype(np.float64)),
           "Program.table: a float32 array")


@pytest.mark.parametrize("change", [
    lambda g: {"lists": g.lists[:-1]},
    lambda g: {"cells": g.cells[:-1]},
    lambda g: {"data": g.data[:, :1]},
    lambda g: {"dims": (g.dims[0] + 1, g.dims[1], g.dims[2])},
    lambda g: {"lists_base": g.lists_base + 1},
    lambda g: {"lists": np.full_like(g.lists, len(g.data))},
], ids=["lists", "cells", "data", "dims", "lists_base", "entries"])
@pytest.mark.parametrize("which", [accel.Group, accel.BlendGroup], ids=["union", "blend"])
def test_a_group_whose_arrays_disagree(program, change, which):
    k, g = next((k, g) for k, g in enumerate(program.groups) if type(g) is which)
    bad = structs.replace(g, **change(g))
    groups = program.groups[:k] + (bad,) + program.groups[k + 1:]
    caught(structs.replace(program, groups=groups), f"group {g.name}: ")


def test_a_group_header_that_does_not_hold_its_numbers(program):
    head = program.headers[0]
    name, slot = head[1]
    moved = program.headers[1][1][1]  # another group's number
    bad = (head[:1] + ((name, moved),) + head[2:],) + program.headers[1:]
    caught(structs.replace(program, headers=bad), f"the header of {program.groups[0].name}",
           f"{name}: holds")
    caught(structs.replace(program, headers=program.headers[1:]), "Program.headers")


def test_values_of_the_wrong_shape(program):
    caught(structs.replace(program, values=program.values[:-1]),
           f"Program.values: an array of shape ({program.slots}, 4)")


def test_every_message_is_one_line_naming_a_bug(program):
    fn, i, line = find(program.functions, lambda f, i, x: x.form is Form.CALL)
    message = caught(with_line(program, fn, i, structs.replace(line, callee="a\nb")))
    assert "\n" not in message and message.startswith("sdfc built an invalid program (a bug")
    assert issubclass(VerifyError, SdfcError) and VerifyError.exit_code == 4


# ------------------------------------------------------------------ corrupted DAGs


def first(root: LNode, kind: NodeKind) -> LNode:
    """The first node of ``kind`` below ``root``, depth first."""
    stack = [root]
    while stack:
        node = stack.pop()
        if node.kind is kind:
            return node
        stack.extend(reversed(node.children))
    raise AssertionError(f"no {kind} node")


def test_corrupted_lowered_nodes_are_caught():
    low = compile_program(scene_tree()).lowered
    verify_lowered(low)
    node = low.root
    with pytest.raises(VerifyError, match=r"lowered node 'union': 1 children, its row takes "
                                          r"2 or more"):
        check_node(structs.replace(node, children=node.children[:1]))
    with pytest.raises(VerifyError, match="its kind 'comb' is no NodeKind"):
        check_node(structs.replace(node, kind="comb"))
    with pytest.raises(VerifyError, match="a combinator row in a node of kind modifier"):
        check_node(structs.replace(node, kind=NodeKind.MODIFIER))
    with pytest.raises(VerifyError, match="'spehre': no row of the operation table"):
        check_node(structs.replace(node, op="spehre"))
    with pytest.raises(VerifyError, match="not interned"):
        check_node(structs.replace(node, digest=b""))
    field = first(low.root, NodeKind.BLEND).children[0]
    with pytest.raises(VerifyError, match="a field below a node that is no blend"):
        check_node(structs.replace(node, children=(field, *node.children[1:])))
    move = first(low.root, NodeKind.TRANSLATE)
    with pytest.raises(VerifyError, match="its arguments are"):
        check_node(structs.replace(move, args=((1.0, 2.0),)))
    with pytest.raises(VerifyError, match="the DAG has"):
        verify_lowered(structs.replace(low, nodes_lowered=low.nodes_lowered + 1))


# ------------------------------------------------------------------ the debug mode


def test_sdfc_verify_runs_the_checks_in_each_stage(monkeypatch):
    """A stage made to break the IR: caught where it breaks with SDFC_VERIFY=1,
    let through with 0."""
    root = scene_tree()

    schedule = linearize_stage.schedule

    def backwards(lines, result):  # the lines in reverse: values read before they exist
        return tuple(reversed(schedule(lines, result)))

    monkeypatch.setattr(linearize_stage, "schedule", backwards)
    with pytest.raises(VerifyError, match="before it is defined"):
        compile_program(root)
    monkeypatch.setenv("SDFC_VERIFY", "0")
    compile_program(root)
    monkeypatch.undo()

    real = fold_stage.regroup

    def unrooted(node, intern):  # a union left with one child
        out = real(node, intern)
        if out.kind is NodeKind.COMBINATOR and out.op == "union":
            return structs.replace(out, children=out.children[:1], digest=b"")
        return out

    monkeypatch.setattr(fold_stage, "regroup", unrooted)
    with pytest.raises(VerifyError, match="1 children, its row takes 2 or more"):
        compile_program(root)
    monkeypatch.setenv("SDFC_VERIFY", "0")
    compile_program(root)
    monkeypatch.undo()

    monkeypatch.setattr(lower_stage, "_count", lambda low: 1)
    with pytest.raises(VerifyError, match="Lowered.nodes_lowered"):
        compile_program(root)


def test_sdfc_verify_takes_0_or_1(monkeypatch, tmp_path):
    monkeypatch.setenv("SDFC_VERIFY", "yes")
    with pytest.raises(UsageError, match="SDFC_VERIFY must be 0 or 1"):
        verifying()
    res = run_cli("compile", SCENES[0], "-o", tmp_path / "s.frag", env={"SDFC_VERIFY": "2"})
    assert res.returncode == 2 and re.search("SDFC_VERIFY must be 0 or 1", res.stderr)


def test_lines_and_nodes_carry_enum_members():
    program = compile_program(scene_tree(), "grid")
    for fn in program.functions + program.bound:
        for line in fn.lines:
            assert isinstance(line.type, ValueType)
            assert line.form is Form.HELPER or isinstance(line.op, Form)
    stack = [program.lowered.root]
    while stack:
        node: LNode = stack.pop()
        assert isinstance(node.kind, NodeKind)
        stack.extend(node.children)
