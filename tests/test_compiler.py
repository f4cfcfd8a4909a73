"""The compiler stages: lowering, deduplication, fusion, the emitted GLSL."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SCENES, random_tree, scene_ids

import sdfc
from sdfc import compare
from sdfc.compiler.linearize import linearize
from sdfc.compiler.lower import lower
from sdfc.core import literals
from sdfc.cpu import reference
from sdfc.glsl import codegen as glsl
from sdfc.glsl import validate


@pytest.mark.parametrize("path", SCENES, ids=scene_ids(SCENES))
@pytest.mark.parametrize("target", glsl.TARGETS)
@pytest.mark.parametrize("inline", [False, True])
def test_every_shader_passes_glslang(path, target, inline):
    scene = sdfc.load(path)
    validate.validate(scene.compile(target, inline), "frag")


@pytest.mark.parametrize("target", glsl.TARGETS)
def test_vertex_shaders_pass_glslang(target):
    validate.validate(glsl.vertex(target), "vert")
    validate.validate(glsl.points_vertex(sdfc.load(SCENES[0]).program), "vert")


@pytest.mark.parametrize("path", SCENES, ids=scene_ids(SCENES))
@pytest.mark.parametrize("inline", [False, True])
def test_distance_shaders_pass_glslang(path, inline):
    """The fragment shaders of ``gl.distance`` (sdfc.glsl.codegen.distance_fragment)
    and of ``gl.block_distance`` (blocks_fragment)."""
    program = sdfc.load(path).program
    for target in glsl.TARGETS:
        validate.validate(glsl.distance_fragment(program, target, inline), "frag")
    validate.validate(glsl.blocks_fragment(program, inline), "frag")


def test_glslang_catches_errors():
    with pytest.raises(sdfc.ShaderError):
        validate.validate("#version 300 es\nprecision highp float;\n"
                          "void main() { float k = 1; }\n", "frag")


def test_literals_have_a_decimal_point_and_refuse_nan():
    assert literals.literal(1) == "1.0"
    assert literals.literal(1e-5) == "1.0e-05"
    assert literals.literal(2.5e20) == "2.5e+20"
    assert float(literals.literal(0.1)) == 0.1
    for bad in (float("nan"), float("inf"), -float("inf")):
        with pytest.raises(ValueError):
            literals.literal(bad)


def test_affine_chains_fuse_into_one_transform():
    node = sdfc.box(size=(1, 1, 1))
    for _i in range(50):
        node = node.rotate_y(7).translate((0.01, 0, 0)).scale(1.01)
    prog = linearize(lower(node))
    ops_used = [line.op for line in prog.functions[-1].lines]
    assert ops_used.count("affine") == 1 and ops_used.count("scale_dist") == 1
    pts = np.random.default_rng(0).uniform(-3, 3, (2000, 3))
    np.testing.assert_allclose(reference.evaluate(prog, pts)[:, 0],
                               reference.eval_tree(node, pts)[:, 0], atol=1e-9)


def test_translations_fuse_into_an_offset():
    node = sdfc.sphere(radius=1).translate((1, 0, 0)).translate((0, 2, 0))
    lines = linearize(lower(node)).functions[-1].lines
    assert [line.op for line in lines] == ["input", "translate", "sphere"]


def test_shared_subtrees_become_one_function():
    wheel = sdfc.torus(major_radius=0.4, minor_radius=0.1) | sdfc.sphere(radius=0.15)
    car = sdfc.union(wheel.translate((1, 0, 0)), wheel.translate((-1, 0, 0)),
                     wheel.translate((0, 0, 1)))
    scene = sdfc.Scene(car)
    src = scene.compile()
    assert len(scene.program.functions) == 2
    assert src.count("sdc_node0(") == 4  # one definition, three calls
    assert scene.program.lowered.nodes_in > scene.program.lowered.nodes_lowered
    pts = np.random.default_rng(1).uniform(-2, 2, (3000, 3))
    np.testing.assert_allclose(scene.distance(pts), reference.eval_tree(car, pts)[:, 0],
                               atol=1e-5)


@pytest.mark.parametrize("seed", range(12))
def test_random_trees_lines_vs_tree_and_gpu(gl_ready, seed):
    rng = np.random.default_rng(seed)
    root = random_tree(rng, depth=4)
    scene = sdfc.Scene(root)
    pts, size = compare.sample_points(scene, 4000, seed=seed)
    np.testing.assert_allclose(reference.evaluate(scene.program, pts)[:, 0],
                               reference.eval_tree(root, pts)[:, 0], atol=1e-9 * size)
    gpu = scene.distance(pts, backend="gl")
    assert compare.compare_fields(gpu, scene.distance(pts), size).ok
    validate.validate(scene.compile("webgl2"), "frag")


def test_same_shape_same_glsl():
    a = sdfc.Scene(sdfc.box(size=(1, 2, 3)).rotate((0, 1, 0), 10) | sdfc.sphere(radius=1))
    b = sdfc.Scene(sdfc.box(size=(3, 1, 1)).rotate((1, 0, 0), 80) | sdfc.sphere(radius=2))
    assert a.compile() == b.compile()
    assert a.compile(inline=True) != b.compile(inline=True)


def test_deep_nesting_compiles_without_recursion():
    node = sdfc.sphere(radius=1)
    for i in range(999):
        node = node.translate((0.001, 0, 0)) if i % 2 else node.rotate_z(0.1)
    scene = sdfc.Scene(node)
    assert len(scene.program.functions[-1].lines) == 3
    validate.validate(scene.compile(), "frag")


def test_union_with_one_child_is_refused():
    with pytest.raises(sdfc.SceneError, match="2 or more children"):
        sdfc.union(sdfc.sphere(radius=1))


@pytest.mark.parametrize("accel", ["inline", "grid"])
def test_one_blob_twice_in_a_blend_compiles_and_renders(gl_ready, accel):
    """Identical fields in a blend merge into one lowered node used twice; each
    use is the field's own line."""
    from sdfc.glsl import export

    blob = sdfc.blob(centre=(0.0, 0.0, 0.0), radius=1.0)
    seg = sdfc.blob_segment(a=(0.4, -0.5, 0.0), b=(0.6, 0.6, 0.2), radius=0.6)
    twice = sdfc.Scene(sdfc.blend(blob, blob, seg, seg, far_field=1.0),
                       camera=sdfc.Camera(eye=(0, 1, 4), fov=45),
                       settings=sdfc.RenderSettings(accel=accel))
    once = twice.replace(root=sdfc.blend(sdfc.blob(centre=(0.0, 0.0, 0.0), radius=1.0,
                                                   strength=2.0),
                                         sdfc.blob_segment(a=(0.4, -0.5, 0.0), b=(0.6, 0.6, 0.2),
                                                           radius=0.6, strength=2.0),
                                         far_field=1.0))
    for target in ("glsl", "webgl2", "shadertoy"):
        for stage, text in export.shaders(twice, target):
            validate.validate(text, stage)
    pts, size = compare.sample_points(twice, 4000, seed=9)
    pts = pts.astype(np.float32)
    ref = twice.evaluate(pts, backend="numpy")
    assert compare.compare_fields(twice.evaluate(pts, backend="gl")[:, 0], ref[:, 0], size).ok
    np.testing.assert_allclose(ref[:, 0], once.evaluate(pts)[:, 0], atol=1e-5)
    checks = compare.compare_images(twice.render(48, 36, backend="gl"),
                                    twice.render(48, 36, backend="numpy"))
    assert all(c.ok for c in checks), [c.text for c in checks if not c.ok]
