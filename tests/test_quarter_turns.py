"""Rotations by quarter turns: exact matrices, lowered to ``permute`` nodes
(sdfc/compiler/fold.py) whose code takes the coordinates in another order and
sign and reads no number.  Every evaluator computes the same field as the
affine form they replace, bit for bit, and the field of a turned shape is that
of the shape written turned (a box with its sizes swapped), by an independent
formula."""

from __future__ import annotations

import itertools
import re

import numpy as np
import pytest
from conftest import ROOT
from msgspec.structs import replace
from test_segment import worst_ratio

import sdfc
from sdfc.compiler.linearize import linearize
from sdfc.compiler.lower import lower
from sdfc.compiler.verify import VerifyError, check_node, verify
from sdfc.core.ir import NodeKind, signed_axes
from sdfc.core.ops.core import rotation
from sdfc.cpu import reference
from sdfc.cpu.gradient import analytic_gradient
from sdfc.gl import runner as gl
from sdfc.glsl import export, validate
from sdfc.mesh import intervals
from sdfc.scene import Animation

RNG = np.random.default_rng(90)
POINTS = RNG.uniform(-2, 2, (3000, 3)).astype(np.float32)
BOX = sdfc.box(size=(0.6, 1.0, 0.8))
# A shape without symmetry: a box and a sphere off its centre.
ODD = sdfc.union(BOX, sdfc.sphere(radius=0.3).translate((0.3, 0.5, 0.2)))


def turns():
    """The 24 rotations of the cube, each as a chain of rotate_x, rotate_y and
    rotate_z by quarter turns (with the forms that repeat some)."""
    seen: dict[bytes, tuple] = {}
    for a, b, c in itertools.product((0, 90, 180, 270), repeat=3):
        m = (rotation((0, 0, 1), c) @ rotation((0, 1, 0), b) @ rotation((1, 0, 0), a))[:3, :3]
        seen.setdefault(m.tobytes(), (a, b, c))
    return list(seen.values())


def turned(node, abc):
    a, b, c = abc
    return node.rotate_x(a).rotate_y(b).rotate_z(c)


def test_quarter_turns_are_exact():
    # R_z(90) written out from the definition (x to y, y to -x).
    np.testing.assert_array_equal(rotation((0, 0, 1), 90)[:3, :3],
                                  [[0, -1, 0], [1, 0, 0], [0, 0, 1]])
    for axis, k in itertools.product(np.eye(3), range(-8, 9)):
        m = rotation(axis, 90.0 * k)
        assert set(np.unique(m)) <= {-1.0, 0.0, 1.0}, (axis, k)
        np.testing.assert_allclose(m, rotation(axis, 90.0 * k + 1e-9), atol=1e-10)
    np.testing.assert_array_equal(rotation((0, 1, 0), 360.0 * 2**52), np.eye(4))
    assert len(turns()) == 24


def test_signed_axes_reads_only_signed_permutations():
    assert signed_axes(np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1.0]])) == "+y-x+z"
    assert signed_axes(np.eye(3)) is None
    assert signed_axes(np.array([[0, 1, 0], [1, 0, 0], [0, 1, 0.0]])) is None  # no permutation
    assert signed_axes(np.array([[0, 2, 0], [1, 0, 0], [0, 0, 1.0]])) is None  # a scale
    assert signed_axes(np.array([[6e-17, 1, 0], [-1, 6e-17, 0], [0, 0, 1.0]])) is None


@pytest.mark.parametrize("abc", turns(), ids=lambda t: "x{} y{} z{}".format(*t))
def test_every_turn_of_the_cube_is_a_permutation(abc, gl_ready):
    for offset in ((0, 0, 0), (0.25, -0.5, 1.0)):
        node = turned(ODD.translate(offset), abc)
        folded, unfolded = linearize(lower(node)), linearize(lower(node, fold=False))
        root = folded.lowered.root
        identity = np.array_equal(root.forward if root.forward is not None else np.eye(4),
                                  np.eye(4))
        if not identity and abc != (0, 0, 0) and signed_axes(root.forward[:3, :3]):
            assert root.kind is NodeKind.PERMUTE
            assert len(root.args) == (1 if any(offset) else 0)
        glsl = sdfc.Scene(node).compile()
        assert "sdc_affine(" not in glsl.split("vec4 sdc_scene(", 1)[1]
        # The numbers it reads: the shapes' and the offset, no matrix.
        assert folded.slots < unfolded.slots or unfolded.slots == folded.slots == 1
        want = reference.evaluate(unfolded, POINTS)
        np.testing.assert_array_equal(reference.evaluate(folded, POINTS), want)
        np.testing.assert_array_equal(gl.evaluate(folded, POINTS), gl.evaluate(unfolded, POINTS))
        for a, b in zip(folded.bounds, unfolded.bounds, strict=True):
            np.testing.assert_array_equal(a, b)


def test_a_turned_box_is_the_box_with_its_sizes_swapped(gl_ready):
    cases = [(BOX.rotate_z(90), (1.0, 0.6, 0.8)), (BOX.rotate_x(-90), (0.6, 0.8, 1.0)),
             (BOX.rotate_y(270).rotate_z(180), (0.8, 1.0, 0.6))]
    for node, size in cases:
        scene, want = sdfc.Scene(node), sdfc.Scene(sdfc.box(size=size))
        assert scene.program.lowered.root.kind is NodeKind.PERMUTE
        # |p| per component: the box's formula sees the same numbers, but for
        # the order in which its length sums their squares (one rounding).
        for backend in ("numpy", "gl"):
            np.testing.assert_allclose(scene.distance(POINTS, backend=backend),
                                       want.distance(POINTS, backend=backend),
                                       rtol=3e-7, atol=1e-7)
        for backend in ("numpy", "gl"):
            a, b = scene.mesh(cells=24, backend=backend), want.mesh(cells=24, backend=backend)
            np.testing.assert_array_equal(a.faces, b.faces)
            np.testing.assert_allclose(a.vertices, b.vertices, atol=1e-6)


def test_the_glsl_of_a_turn_is_a_swizzle():
    body = sdfc.Scene(BOX.translate((0.5, 0, 0)).rotate_z(90)).compile()
    body = body.split("vec4 sdc_scene(", 1)[1].split("\n}\n", 1)[0]
    # p turned back (y, -x, z), then less the box's own offset (0.5, 0, 0).
    assert re.search(r"vec3 (sdc_v\d+) = vec3\(sdc_v0\.y, -sdc_v0\.x, sdc_v0\.z\);\n"
                     r"    vec3 sdc_v\d+ = \1 - sdc_p\[\d\]\.\w+;", body), body
    # R_z(-90) R_y(-90) sends (x, y, z) to (y, z, x): its inverse takes (z, x, y).
    assert "sdc_v0.zxy;" in sdfc.Scene(BOX.rotate_y(270).rotate_z(270)).compile()
    scene = sdfc.Scene(BOX.translate((0.5, 0, 0)).rotate_z(90))
    shadertoy = scene.compile("shadertoy")
    assert "vec3(sdc_v0.y, -sdc_v0.x, sdc_v0.z);" in shadertoy
    assert "- vec3(0.5, 0.0, 0.0);" in shadertoy
    # What every target writes, the Khronos compiler takes.
    for target, inline in itertools.product(export.TARGETS, (False, True)):
        for stage, source in export.shaders(scene.frame, target, inline):
            validate.validate(source, stage)


def test_an_animated_turn_stays_a_matrix():
    doc = {"scene": {"op": "rotate_y", "angle": [[0, 0], [1, 90], [2, 180]],
                     "children": [{"op": "box", "size": [0.6, 1.0, 0.8]}]},
           "animation": {"duration": 2, "fps": 2}}
    anim = Animation(doc)
    sources = {anim.frame(f).compile() for f in anim.frames}
    assert len(sources) == 1 and "sdc_affine(" in sources.pop()


def test_turned_segments_keep_a_sound_local_bound():
    blend = sdfc.load(ROOT / "scenes" / "blend.json").root
    for node in (turned(blend, (90, 0, 270)),
                 turned(blend.translate((0.2, 0, -0.3)), (0, 180, 90))):
        scene = sdfc.Scene(node)
        assert scene.program.lowered.root.kind is NodeKind.PERMUTE
        assert worst_ratio(scene, n=400) <= 1 + 1e-6
        unfolded = linearize(lower(node, fold=False))
        a = POINTS[:200].astype(np.float64)
        d = np.tile([[0.6, 0.0, 0.8]], (200, 1))
        np.testing.assert_array_equal(reference.local_bound(scene.program, a, d, np.ones(200)),
                                      reference.local_bound(unfolded, a, d, np.ones(200)))


def test_a_grid_of_turned_children(gl_ready):
    rng = np.random.default_rng(4)
    parts, plain = [], []
    for _ in range(40):
        size = tuple(rng.uniform(0.05, 0.2, 3))
        at = tuple(rng.uniform(-1.5, 1.5, 3))
        parts.append(sdfc.box(size=size).rotate_z(90).translate(at))
        plain.append(sdfc.box(size=(size[1], size[0], size[2])).translate(at))
    scene, want = sdfc.Scene(sdfc.union(*parts)), sdfc.Scene(sdfc.union(*plain))
    assert scene.program.groups, "no acceleration grid"
    pts = RNG.uniform(-2, 2, (4000, 3)).astype(np.float32)
    expect = want.distance(pts)
    np.testing.assert_allclose(scene.distance(pts), expect, atol=1e-6)
    np.testing.assert_allclose(scene.distance(pts, backend="gl"), expect, atol=1e-5)


def test_the_gradient_through_a_turn():
    node = turned(ODD.translate((0.1, 0.2, 0.3)), (90, 270, 0))
    folded, unfolded = linearize(lower(node)), linearize(lower(node, fold=False))
    pts = POINTS[:500].astype(np.float64)
    np.testing.assert_array_equal(analytic_gradient(folded, pts),
                                  analytic_gradient(unfolded, pts))


def test_a_corrupted_turn_is_caught():
    program = linearize(lower(BOX.translate((0.5, 0, 0)).rotate_z(90)))
    node = program.lowered.root
    check_node(node)
    for axes in ("+x+y+z", "+y+y+z", "*y-x+z", "+y-x"):
        with pytest.raises(VerifyError, match="a permute node's op is its signed axes"):
            check_node(replace(node, op=axes))
    with pytest.raises(VerifyError, match=r"its arguments are \(\) or \(offset,\)"):
        check_node(replace(node, args=((1.0, 2.0),)))
    fn = program.functions[-1]
    i = next(i for i, x in enumerate(fn.lines) if x.axes)  # the turn; the offset after it
    for at, axes, why in ((i, "+x+y+z", "no signed permutation"),
                          (i + 1, "+y-x+z", "a translate line takes no axes")):
        lines = list(fn.lines)
        lines[at] = replace(lines[at], axes=axes)
        with pytest.raises(VerifyError, match=why):
            verify(replace(program, functions=(*program.functions[:-1],
                                               replace(fn, lines=tuple(lines)))))


def test_the_mesher_passes_its_balls_through_a_turn():
    node = sdfc.twist(BOX, rate=2.0).rotate_x(90).translate((0.2, -0.1, 0.3))
    assert lower(node).root.kind is NodeKind.PERMUTE

    def evaluate(program, p):
        return reference.evaluate(program, p)[:, 0]

    found = intervals.ranges(lower(node), evaluate)
    plain = intervals.ranges(lower(node, fold=False), evaluate)
    assert found is not None and plain is not None
    centres = RNG.uniform(-1.5, 1.5, (500, 3))
    for r in (0.3, 0.02):
        for a, b in zip(found(centres, r), plain(centres, r), strict=True):
            np.testing.assert_array_equal(a, b)
