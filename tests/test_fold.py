"""Constant folding in ``lower`` (sdfc/compiler/fold.py): identity nodes and
nested unions fold away with the field, the bounds and the picture unchanged;
numbers that an animation moves are never folded on; an edit in the live view
that folds is a new shader."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

import sdfc
from sdfc import compare
from sdfc.compiler.linearize import linearize
from sdfc.compiler.lower import lower
from sdfc.core import ops
from sdfc.cpu import reference
from sdfc.gl import runner as gl
from sdfc.glsl import export
from sdfc.scene import Animation
from sdfc.view import build as view

RNG = np.random.default_rng(13)
POINTS = RNG.uniform(-3, 3, (4000, 3)).astype(np.float32)

SPHERE = sdfc.sphere(radius=0.8)
BOX = sdfc.box(size=(0.6, 1.0, 0.8))
TORUS = sdfc.torus(major_radius=0.7, minor_radius=0.2)
NOISE = {"frequency": 2.0, "octaves": 3}

# (name, node, the node it folds to)
IDENTITIES = [
    ("translate 0", SPHERE.translate((0, 0, 0)), SPHERE),
    ("rotate 0", BOX.rotate((1, 2, 3), 0), BOX),
    ("rotate_x 0", BOX.rotate_x(0), BOX),
    ("rotate 360", BOX.rotate_y(360), BOX),
    ("rotate_z -720", BOX.rotate_z(-720), BOX),
    ("quarter turns that cancel", BOX.rotate_x(90).rotate_y(180).rotate_x(90).rotate_y(180),
     BOX),
    ("scale 1", BOX.scale(1), BOX),
    ("scale_xyz 1", BOX.scale_xyz((1, 1, 1)), BOX),
    ("matrix I", sdfc.matrix([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0], BOX), BOX),
    ("a chain back home", BOX.translate((0.5, 0, 0)).scale(2).scale(0.5)
     .translate((-0.5, 0, 0)), BOX),
    ("scale 1 over a turn", BOX.rotate_y(30).scale(1), BOX.rotate_y(30)),
    ("translations back home", SPHERE.translate((0.25, 1, 0)).translate((-0.25, -1, 0)),
     SPHERE),
    ("offset 0", sdfc.offset(BOX, radius=0.0), BOX),
    ("displace 0", sdfc.displace(TORUS, amplitude=0.0, **NOISE), TORUS),
    ("warp_noise 0", sdfc.warp_noise(TORUS, amplitude=0.0, **NOISE), TORUS),
    ("elongate 0", sdfc.elongate(TORUS, size=(0, 0, 0)), TORUS),
]
# Nodes that must stay: close to the identity, or of zero amount but another field.
KEPT = [
    ("translate 1e-9", SPHERE.translate((1e-9, 0, 0))),
    ("rotate 1e-9", BOX.rotate_y(1e-9)),
    ("rotate 90.0000001", BOX.rotate_y(90.0000001)),
    ("scale 1.0000001", BOX.scale(1.0000001)),
    ("offset 1e-9", sdfc.offset(BOX, radius=1e-9)),
    ("displace 1e-9", sdfc.displace(TORUS, amplitude=1e-9, falloff=0.5, radius=0.5, **NOISE)),
    ("elongate y", sdfc.elongate(TORUS, size=(0, 0.1, 0))),
    # At rate 0 these still clamp the point to their region: not the child's field.
    ("twist 0", sdfc.twist(BOX, rate=0.0)),
    ("bend 0", sdfc.bend(BOX, rate=0.0)),
    ("taper 0", sdfc.taper(BOX, rate=0.0)),
]


def programs(node):
    """The program of ``node`` folded and unfolded."""
    return linearize(lower(node)), linearize(lower(node, fold=False))


def assert_same_field(folded, unfolded):
    np.testing.assert_array_equal(reference.evaluate(folded, POINTS),
                                  reference.evaluate(unfolded, POINTS))
    assert folded.lipschitz == unfolded.lipschitz
    for a, b in zip(folded.bounds, unfolded.bounds, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("name,node,child", IDENTITIES, ids=[c[0] for c in IDENTITIES])
def test_identity_nodes_fold_to_their_child(name, node, child):
    folded, unfolded = programs(node)
    want = lower(child).root
    assert folded.lowered.root.digest == want.digest
    assert len(folded.functions[-1].lines) < len(unfolded.functions[-1].lines)
    assert_same_field(folded, unfolded)
    # The folded field is the child's own, so exact where the child is.
    assert folded.exact == want.exact


@pytest.mark.parametrize("name,node", KEPT, ids=[c[0] for c in KEPT])
def test_nodes_that_are_not_the_identity_stay(name, node):
    folded, unfolded = programs(node)
    assert folded.lowered.root.digest == unfolded.lowered.root.digest
    assert folded.lowered.root.op == unfolded.lowered.root.op


# Rows with a lean form for no region (Op.lean): (name, node without a region).
LEAN = [
    ("displace", sdfc.displace(TORUS, amplitude=0.15, **NOISE)),
    ("displace 1e-9", sdfc.displace(TORUS, amplitude=1e-9, **NOISE)),
    ("warp_noise", sdfc.warp_noise(TORUS, amplitude=0.15, **NOISE)),
    ("box region, falloff 0", sdfc.displace(TORUS, amplitude=0.15, region="box",
                                            size=(1, 1, 1), **NOISE)),
]


@pytest.mark.parametrize("name,node", LEAN, ids=[c[0] for c in LEAN])
def test_no_region_takes_the_lean_helper(name, node):
    folded, unfolded = programs(node)
    root, full = folded.lowered.root, unfolded.lowered.root
    assert (root.lean, root.op, root.helper) == (True, full.op,
                                                 ops.get(full.op).glsl + "_everywhere")
    assert not full.lean and len(root.args) < len(full.args)
    assert_same_field(folded, unfolded)
    # The lean shader against the numpy reference of the scene tree (the full
    # row's twin), and the region's code is left out of it.
    scene = sdfc.Scene(node)
    pts = compare.field_points(scene, 2000, seed=5)[0].astype(np.float32)
    want = reference.eval_tree(node, pts)[:, 0]
    np.testing.assert_allclose(gl.evaluate(folded, pts)[:, 0], want, rtol=0, atol=1e-5)
    assert "sdc_region" not in scene.compile()


@pytest.mark.parametrize("op", ["displace", "warp_noise"])
def test_a_region_keeps_the_full_helper(op):
    node = getattr(sdfc, op)(TORUS, amplitude=0.15, falloff=0.4, radius=0.3, **NOISE)
    folded, unfolded = programs(node)
    assert not folded.lowered.root.lean
    assert folded.lowered.root.digest == unfolded.lowered.root.digest
    assert "sdc_region" in sdfc.Scene(node).compile()


def test_twist_at_rate_0_is_another_field_than_its_child():
    """Why twist, bend and taper at rate 0 are kept: they clamp to their region."""
    prog = linearize(lower(sdfc.twist(BOX, rate=0.0), fold=False))
    child = linearize(lower(BOX))
    far = np.array([[2.5, 0.0, 0.0], [0.0, 0.0, 2.5]], np.float32)
    assert not np.allclose(reference.evaluate(prog, far)[:, 0],
                           reference.evaluate(child, far)[:, 0])


def red(n):
    return n.colored((1, 0, 0))


def green(n):
    return n.colored((0, 1, 0))


def blue(n):
    return n.colored((0, 0, 1))


PLANE = sdfc.plane(normal=(0, 1, 0), offset=0.0)
# (name, node, children of the folded root, its op)
NESTS = [
    ("intersection ties",
     sdfc.intersection(red(PLANE), sdfc.intersection(green(PLANE), blue(PLANE))), 3),
    ("intersection", sdfc.intersection(sdfc.intersection(SPHERE, BOX), TORUS), 3),
    ("difference", sdfc.difference(sdfc.difference(SPHERE, BOX), TORUS), 3),
    ("smooth union", sdfc.smooth_union(sdfc.smooth_union(SPHERE, BOX, radius=0.2), TORUS,
                                       radius=0.2), 3),
    ("smooth intersection", sdfc.smooth_intersection(
        sdfc.smooth_intersection(SPHERE, BOX, radius=0.1, kernel="quadratic"), TORUS,
        radius=0.1, kernel="quadratic"), 3),
    ("smooth difference", sdfc.smooth_difference(
        sdfc.smooth_difference(SPHERE, BOX, radius=0.1), TORUS, radius=0.1), 3),
]
NOT_NESTED = [
    # Hard unions stay nested: a grid groups the inner union by itself.
    ("union right", sdfc.union(SPHERE, sdfc.union(BOX.translate((1, 0, 0)), TORUS))),
    ("union left and right",
     sdfc.union(sdfc.union(SPHERE, TORUS), sdfc.union(BOX, sdfc.union(SPHERE.translate(
         (0, 1, 0)), BOX.translate((0, -1, 0)))))),
    ("union ties", sdfc.union(red(PLANE), sdfc.union(green(PLANE), blue(PLANE)))),
    ("union ties left", sdfc.union(sdfc.union(red(PLANE), green(PLANE)), blue(PLANE))),
    ("painted inner union", sdfc.union(SPHERE, red(sdfc.union(BOX, TORUS)))),
    ("difference second", sdfc.difference(SPHERE, sdfc.difference(BOX, TORUS))),
    ("smooth union second",
     sdfc.smooth_union(SPHERE, sdfc.smooth_union(BOX, TORUS, radius=0.2), radius=0.2)),
    ("smooth union radii",
     sdfc.smooth_union(sdfc.smooth_union(SPHERE, BOX, radius=0.2), TORUS, radius=0.3)),
    ("smooth union kernels", sdfc.smooth_union(
        sdfc.smooth_union(SPHERE, BOX, radius=0.2), TORUS, radius=0.2, kernel="quadratic")),
    ("union in intersection", sdfc.intersection(sdfc.union(SPHERE, BOX), TORUS)),
    # A subtree used twice stays whole: one function.
    ("shared inner union", sdfc.union(sdfc.union(SPHERE, TORUS), sdfc.union(
        SPHERE, TORUS).translate((2, 0, 0)))),
    # A polyline lowers to a union but keeps its own row's bounds.
    ("polyline", sdfc.union(sdfc.polyline(points=[(0, 0, 0), (1, 0, 0), (1, 1, 0)],
                                          radii=[0.1, 0.2, 0.1]), SPHERE)),
]


@pytest.mark.parametrize("name,node,count", NESTS, ids=[c[0] for c in NESTS])
def test_nested_combinators_flatten(name, node, count):
    folded, unfolded = programs(node)
    assert len(folded.lowered.root.children) == count
    assert folded.lowered.root.op == node.op
    assert_same_field(folded, unfolded)
    assert folded.exact == unfolded.exact
    # Against the tree as written, straight from the table.
    np.testing.assert_allclose(reference.evaluate(folded, POINTS),
                               reference.eval_tree(node, POINTS), atol=1e-6)


@pytest.mark.parametrize("name,node", NOT_NESTED, ids=[c[0] for c in NOT_NESTED])
def test_combinators_that_are_not_nested_stay(name, node):
    folded, unfolded = programs(node)
    assert len(folded.lowered.root.children) == len(unfolded.lowered.root.children)
    assert folded.lowered.nodes_lowered == unfolded.lowered.nodes_lowered
    assert [f.comment for f in folded.functions] == [f.comment for f in unfolded.functions]


def test_union_ties_keep_the_last_colour():
    # Three copies of one plane: ties everywhere, so the colour tells which child won.
    prog = linearize(lower(dict((n, t) for n, t in NOT_NESTED)["union ties"]))
    np.testing.assert_array_equal(reference.evaluate(prog, POINTS)[:, 1:],
                                  np.tile([0.0, 0.0, 1.0], (len(POINTS), 1)))


def identity_scene() -> sdfc.Scene:
    """Every kind of identity node and nesting in one scene."""
    rock = sdfc.displace(sdfc.warp_noise(TORUS.rotate_x(90).scale(1), amplitude=0.0, **NOISE),
                         amplitude=0.0, **NOISE)
    stack = sdfc.offset(sdfc.elongate(BOX.translate((0, 0, 0)), size=(0, 0, 0)), radius=0.0)
    root = sdfc.union(sdfc.union(red(SPHERE.translate((-1.2, 0, 0))).rotate_y(0), blue(stack)),
                      green(sdfc.union(rock, sdfc.union(TORUS.translate((1.3, 0, 0)),
                                                        SPHERE.scale(0.5).scale(2)))))
    return sdfc.Scene(root, camera=sdfc.Camera(eye=(0.5, 2.0, 4.5), target=(0, 0, 0), fov=50))


def expected_field(p: np.ndarray) -> np.ndarray:
    """The identity scene's distance, written out by hand."""
    def box(q, half):
        e = np.abs(q) - half
        return np.linalg.norm(np.maximum(e, 0), axis=-1) + np.minimum(np.max(e, -1), 0)

    def torus(q):  # about the y axis; the scene's turned one has x, z, -y
        return np.hypot(np.hypot(q[:, 0], q[:, 2]) - 0.7, q[:, 1]) - 0.2

    sphere = np.linalg.norm(p - (-1.2, 0, 0), axis=-1) - 0.8
    upright = np.stack([p[:, 0], p[:, 2], -p[:, 1]], -1)  # rotate_x(90) undone
    return np.minimum.reduce([sphere, box(p, np.array([0.3, 0.5, 0.4])), torus(upright),
                              torus(p - (1.3, 0, 0)), np.linalg.norm(p, axis=-1) - 0.8])


def test_a_scene_of_identity_nodes_compiles_shorter_to_the_same_field(gl_ready):
    scene = identity_scene()
    unfolded = linearize(lower(scene.root, fold=False))
    plain = scene.frame.replace(program=unfolded)
    assert_same_field(scene.program, unfolded)
    np.testing.assert_allclose(scene.distance(POINTS), expected_field(POINTS.astype(np.float64)),
                               atol=2e-6)
    text, before = scene.compile(), export.compile(plain, "glsl")
    assert len(text) < len(before)
    body = text.split("vec4 sdc_scene(", 1)[1].split("\n}\n", 1)[0]
    # The torus's quarter turn takes (x, z, -y): no matrix, no number.
    assert "sdc_affine(" not in body
    assert re.search(r"vec3\((sdc_v\d+)\.x, \1\.z, -\1\.y\)", body), body
    for op in ("sdc_scale_dist", "sdc_offset", "sdc_displace", "sdc_warp_noise",
               "sdc_elongate"):
        assert op + "(" not in body, op
    # The GPU computes the same field and draws the same picture.
    pts, size = compare.sample_points(scene, 3000, seed=3)
    assert compare.compare_fields(scene.distance(pts, backend="gl"),
                                  gl.evaluate(unfolded, pts)[:, 0], size).ok
    opts = scene.settings.replace(width=96, height=72)
    got, want = gl.render(scene.frame, opts), gl.render(plain, opts)
    np.testing.assert_array_equal(got["hit"], want["hit"])
    assert np.abs(got["color"] - want["color"]).max() <= 2 / 255
    checks = compare.compare_images(got, reference.render(scene.frame, opts))
    assert all(c.ok for c in checks), [c.text for c in checks if not c.ok]


# ------------------------------------------------------------------ animations

ANIMATED = {
    # A turntable starts at angle 0: a rotation by 0 at t = 0, by quarter turns at t = 1, 2, 3.
    "turntable": {"scene": {"op": "box", "size": [1, 0.5, 0.8]},
                  "camera": {"path": {"type": "turntable", "period": 4}},
                  "animation": {"duration": 4, "fps": 2}},
    "slide": {"scene": {"op": "union", "children": [
        {"op": "translate", "offset": [{"keys": [[0, -1], [2, 1]]}, 0, 0],
         "children": [{"op": "sphere", "radius": 0.5}]},
        {"op": "box", "size": [1, 1, 1]}]}, "animation": {"duration": 2, "fps": 2}},
    "grow": {"scene": {"op": "offset", "radius": [[0, 0], [1, 0.2]],
                       "children": [{"op": "box", "size": [1, 1, 1]}]},
             "animation": {"duration": 1, "fps": 4}},
    # A still translation fused with a moving one that cancels it at t = 1.
    "fused": {"scene": {"op": "translate", "offset": [1, 0, 0], "children": [
        {"op": "translate", "offset": [[0, [-2, 0, 0]], [2, [0, 0, 0]]],
         "children": [{"op": "sphere"}]}]}, "animation": {"duration": 2, "fps": 2}},
    # The same through a still translation in between.
    "fused three": {"scene": {"op": "translate", "offset": [1, 0, 0], "children": [
        {"op": "translate", "offset": [0.5, 0, 0], "children": [
            {"op": "translate", "offset": [[0, [-2.5, 0, 0]], [2, [-0.5, 0, 0]]],
             "children": [{"op": "sphere"}]}]}]}, "animation": {"duration": 2, "fps": 2}},
    # A region that fades in from none: the lean helper at t = 0 only.
    "region": {"scene": {"op": "displace", "amplitude": 0.1, "frequency": 2, "octaves": 2,
                         "radius": 0.4, "falloff": [[0, 0], [1, 0.5]],
                         "children": [{"op": "sphere"}]},
               "animation": {"duration": 1, "fps": 2}},
    "smooth": {"scene": {"op": "smooth_union", "radius": 0.2, "children": [
        {"op": "smooth_union", "radius": [[0, 0.2], [2, 0.4]],
         "children": [{"op": "sphere"}, {"op": "box", "size": [1, 1, 1]}]},
        {"op": "torus", "major_radius": 0.7, "minor_radius": 0.2}]},
               "animation": {"duration": 2, "fps": 2}},
}


@pytest.mark.parametrize("name", sorted(ANIMATED))
def test_animated_numbers_are_never_folded(name):
    anim = Animation(ANIMATED[name])
    scenes = [anim.frame(f) for f in anim.frames]
    assert len({s.compile() for s in scenes}) == 1
    # The same trees compiled without the animation's marks fold at some frame
    # (a turntable at each quarter turn).
    assert len({sdfc.Scene(s.root).compile() for s in scenes}) >= 2
    table = anim.uniform_table()
    assert len(table["time"]) == len(anim.frames)
    for s in scenes:  # held or not, the field is the same
        np.testing.assert_array_equal(s.distance(POINTS), sdfc.Scene(s.root).distance(POINTS))


def test_still_numbers_of_an_animation_fold():
    doc = {"scene": {"op": "union", "children": [
        {"op": "translate", "offset": [0, 0, 0], "children": [{"op": "sphere"}]},
        {"op": "offset", "radius": 0, "children": [
            {"op": "box", "size": [{"keys": [[0, 1], [1, 2]]}, 1, 1]}]}]},
        "animation": {"duration": 1, "fps": 2}}
    anim = Animation(doc)
    lines = [line.op for line in anim.frame(0).program.functions[-1].lines]
    assert lines == ["input", "sphere", "box", "union"]
    assert anim.frame(0).compile() == anim.frame(1).compile()


def test_the_view_plays_an_animation_through_0():
    text = json.dumps(ANIMATED["slide"])
    out = view.build(text, "slide.json")
    assert len(out["animation"]["frames"]) == 4


# ------------------------------------------------------------------ the live view

VIEWED = json.dumps({
    "scene": {"op": "union", "children": [
        {"op": "sphere", "radius": 0.8},
        {"op": "translate", "offset": [1.2, 0, 0], "children": [
            {"op": "box", "size": [0.8, 0.8, 0.8]}]}]},
    "render": {"width": 64, "height": 48}})
OFFSET_X = "/scene/children/1/offset/0"


def test_an_edit_that_folds_is_a_new_shader_for_the_view():
    first = view.build(VIEWED, "v.json")
    moved = view.build(VIEWED, "v.json", {OFFSET_X: 0.7})
    assert moved["hash"] == first["hash"]  # a numeric edit: new uniforms only
    assert moved["uniforms"]["sdc_p"] != first["uniforms"]["sdc_p"]
    home = view.build(VIEWED, "v.json", {OFFSET_X: 0.0})
    assert home["hash"] != first["hash"]  # the translation folded: the page relinks
    saved = sdfc.loads(VIEWED.replace("[1.2, 0, 0]", "[0, 0, 0]"))
    assert home["fragment"] == saved.compile("webgl2")
    assert home["uniforms"]["sdc_p"] == view.scene_build(saved)["uniforms"]["sdc_p"]
    # And back: the shader of the file as it was.
    back = view.build(VIEWED, "v.json", {OFFSET_X: 1.2})
    assert back["hash"] == first["hash"] and back["uniforms"] == first["uniforms"]


def test_a_ground_plane_beside_a_large_union_keeps_its_grid():
    rng = np.random.default_rng(2)
    kids = [SPHERE.scale(0.1).translate(tuple(rng.uniform(-2, 2, 3))) for _ in range(40)]
    scene = sdfc.Scene(sdfc.union(PLANE.translate((0, -3, 0)), sdfc.union(*kids)))
    assert len(scene.program.groups) == 1


def test_a_flat_union_with_a_plane_gets_its_grid(gl_ready):
    """Primitives written beside a ground plane and a twisted box in one flat
    union: they become a union of their own, which a grid takes; same field."""
    rng = np.random.default_rng(3)
    kids = [SPHERE.scale(0.12).translate(tuple(rng.uniform(-1.5, 1.5, 3))) for _ in range(40)]
    node = sdfc.union(*kids[:20], PLANE.translate((0, -2, 0)), BOX.twist(rate=0.5),
                      *kids[20:])
    assert_same_field(linearize(lower(node), "inline"),
                      linearize(lower(node, fold=False), "inline"))
    scene = sdfc.Scene(node)
    assert len(scene.program.groups) == 1
    assert len(scene.program.groups[0].data) == 40
    got, want = scene.render(64, 48), scene.render(64, 48, backend="numpy")
    assert want["hit"].mean() > 0.3
    assert np.mean(got["hit"] == want["hit"]) >= 0.999
    assert np.mean(np.all(np.abs(got["color"] - want["color"]) <= 8 / 255, -1)) >= 0.99


CHAINS = {"intersection": sdfc.intersection, "difference": sdfc.difference,
          "smooth_union": lambda a, b: sdfc.smooth_union(a, b, radius=0.2)}


@pytest.mark.parametrize("op", sorted(CHAINS))
def test_long_chains_flatten_through_every_level(op):
    kids = [SPHERE.translate((0.01 * i, 0, 0)) for i in range(200)]
    chain = kids[0]
    for k in kids[1:]:
        chain = CHAINS[op](chain, k)
    folded, unfolded = programs(chain)
    assert len(folded.lowered.root.children) == 200
    assert_same_field(folded, unfolded)


def test_a_painted_link_of_a_chain_stays_one_child():
    kids = [SPHERE.translate((0.01 * i, 0, 0)) for i in range(20)]
    inner = kids[0]
    for k in kids[1:10]:
        inner = sdfc.intersection(inner, k)
    chain = red(inner)
    for k in kids[10:]:
        chain = sdfc.intersection(chain, k)
    folded, unfolded = programs(chain)
    root = folded.lowered.root
    assert len(root.children) == 11
    assert root.children[0].kind == "paint" and len(root.children[0].children[0].children) == 10
    assert_same_field(folded, unfolded)
