"""Animated scene files: keyframes, camera paths, the pre-pass, errors and schema."""

from __future__ import annotations

import copy
import json
import math

import jsonschema
import numpy as np
import pytest
from conftest import ROOT, SCENES

import sdfc
from sdfc.frontend.animation import at
from sdfc.scene import Animation

SHOWCASE = ROOT / "scenes" / "showcase.json"


def sphere_scene(radius) -> dict:
    return {"scene": {"op": "sphere", "radius": radius},
            "camera": {"eye": [0, 1, 4], "target": [0, 0, 0]}}


def radius_at(radius, t: float) -> float:
    return at(sphere_scene(radius), t)["scene"]["radius"]


def test_linear_keys_bare_and_object_forms():
    keys = [[0, 1.0], [2, 3.0], [3, 2.0]]
    for form in (keys, {"keys": keys}, {"keys": keys, "interpolation": "linear"}):
        assert radius_at(form, -1) == 1.0          # before the first key: hold
        assert radius_at(form, 0) == 1.0
        assert radius_at(form, 0.5) == pytest.approx(1.5)
        assert radius_at(form, 2) == 3.0
        assert radius_at(form, 2.5) == pytest.approx(2.5)
        assert radius_at(form, 10) == 2.0          # after the last key: hold


def test_smooth_step_spline_and_loop():
    keys = [[0, 1.0], [1, 2.0], [2, 4.0]]
    smooth = {"keys": keys, "interpolation": "smooth"}
    assert radius_at(smooth, 0.5) == pytest.approx(1.5)       # symmetric midpoint
    assert radius_at(smooth, 0.25) == pytest.approx(1 + 0.15625)  # 3u^2 - 2u^3
    # smooth never leaves the range of its two keys and stops at each key
    values = [radius_at(smooth, t) for t in np.linspace(0, 2, 81)]
    assert min(values) >= 1.0 and max(values) <= 4.0
    assert radius_at(smooth, 1.001) - radius_at(smooth, 1.0) < 1e-5
    step = {"keys": keys, "interpolation": "step"}
    assert [radius_at(step, t) for t in (0, 0.99, 1, 1.5, 2.5)] == [1, 1, 2, 2, 4]
    spline = {"keys": keys, "interpolation": "spline"}
    for t, v in keys:
        assert radius_at(spline, t) == pytest.approx(v)
    # continuous velocity through the middle key (Catmull-Rom slope (4 - 1) / 2)
    h = 1e-4
    left = (radius_at(spline, 1) - radius_at(spline, 1 - h)) / h
    right = (radius_at(spline, 1 + h) - radius_at(spline, 1)) / h
    assert left == pytest.approx(1.5, rel=1e-3) and right == pytest.approx(1.5, rel=1e-3)
    loop = {"keys": [[0, 1.0], [1, 2.0]], "loop": True}
    assert radius_at(loop, 1.25) == pytest.approx(1.25)
    assert radius_at(loop, 7.5) == pytest.approx(1.5)


def test_vectors_whole_and_by_component_and_colours():
    data = {"scene": {"op": "translate", "offset": [[0, [0, 0, 0]], [1, [2, 4, 6]]],
                      "color": [[0, [0, 0, 0]], [1, [1, 0.5, 0]]],
                      "children": [{"op": "box", "size": [1, {"keys": [[0, 1], [1, 3]]}, 1]}]},
            "render": {"max_steps": [[0, 10], [1, 21]]}}
    frame = at(data, 0.5)
    assert frame["scene"]["offset"] == pytest.approx([1, 2, 3])
    assert frame["scene"]["color"] == pytest.approx([0.5, 0.25, 0])
    assert frame["scene"]["children"][0]["size"] == pytest.approx([1, 2, 1])
    assert frame["render"]["max_steps"] == 16 and isinstance(frame["render"]["max_steps"], int)
    scene = sdfc.load(frame)
    assert scene.root.param("offset") == pytest.approx((1, 2, 3))


def test_the_input_is_never_modified_and_unanimated_parts_are_shared():
    data = json.loads(SHOWCASE.read_text())
    data["scene"]["children"][1]["children"][1]["radius"] = [[0, 0.5], [1, 0.9]]
    data["camera"]["path"] = {"type": "orbit", "period": 4}
    before = copy.deepcopy(data)
    frame = at(data, 0.5)
    assert data == before
    assert frame["scene"]["children"][1]["children"][1]["radius"] == pytest.approx(0.7)
    assert frame["scene"]["children"][0] is data["scene"]["children"][0]
    assert "path" not in frame["camera"] and "animation" not in frame


def test_a_plain_scene_passes_through_unchanged():
    data = json.loads(SHOWCASE.read_text())
    anim = Animation(data)
    assert not anim.animated and anim.frames == range(1)
    assert sdfc.load(anim.at(3.0)).compile() == sdfc.load(data).compile()


def test_animation_block_gives_frames_and_times():
    data = sphere_scene([[0, 1], [2, 2]])
    assert Animation(data).frame_count == 48          # default 24 fps, duration = last key
    data["animation"] = {"duration": 1.5, "fps": 10}
    anim = Animation(data)
    assert anim.frames == range(15) and anim.time_of(3) == pytest.approx(0.3)
    # a plain loader accepts (and checks) the animation block of a static scene
    assert sdfc.load({**sphere_scene(1), "animation": {"fps": 30}}).root.param("radius") == 1
    with pytest.raises(sdfc.SceneError, match="/animation/fps: a finite number > 0"):
        sdfc.load({**sphere_scene(1), "animation": {"fps": -1}})


def test_orbit_moves_the_eye_about_the_target():
    data = {"scene": {"op": "sphere", "radius": 1},
            "camera": {"eye": [0, 1, 4], "target": [0, 1, 0],
                       "path": {"type": "orbit", "period": 8}}}
    anim = Animation(data)
    assert anim.duration == 8
    for t, eye in ((0, [0, 1, 4]), (2, [4, 1, 0]), (4, [0, 1, -4]), (6, [-4, 1, 0])):
        assert anim.at(t)["camera"]["eye"] == pytest.approx(eye, abs=1e-12)
    data["camera"]["path"].update(period=-8, phase=90)
    assert Animation(data).at(0)["camera"]["eye"] == pytest.approx([4, 1, 0], abs=1e-12)
    assert Animation(data).at(2)["camera"]["eye"] == pytest.approx([0, 1, 4], abs=1e-12)


def test_turntable_turns_the_scene_and_keeps_its_error_paths():
    data = {"scene": {"op": "union", "children": [
        {"op": "sphere", "radius": 1}, {"op": "box", "size": [1, 1, 1]}]},
        "camera": {"target": [0, 0.5, 0], "path": {"type": "turntable", "period": 4}}}
    anim = Animation(data)
    scene = anim.scene(1.0)
    assert scene.root.op == "translate" and scene.root.children[0].param("angle") == 90
    p = np.array([[1.5, 0.5, 0.2], [0.3, -0.7, 2.0]])
    turned = np.array([[0.2, 0.5, -1.5], [2.0, -0.7, -0.3]])  # p turned by -90 about Y
    plain = sdfc.load({"scene": data["scene"]})
    assert scene.distance(p) == pytest.approx(plain.distance(turned), abs=1e-5)
    # every frame has the same shape: one compile for the whole turn
    assert len({anim.scene(t).compile() for t in (0, 0.5, 1.7, 3.9)}) == 1
    data["scene"]["children"][1]["size"] = [1, -1, 1]
    with pytest.raises(sdfc.SceneError) as err:
        Animation(data, "spin.json").scene(1.0)
    assert str(err.value).startswith("spin.json at t=1 s: /scene/children/1/size: ")


@pytest.mark.parametrize("radius,path,expected", [
    ([[0, 1], [0, 2]], "/scene/radius/1/0", "a time later than the previous key's (0)"),
    ([[0, 1], [1]], "/scene/radius/1", "a key [time, value]"),
    ([[0, 1], ["x", 2]], "/scene/radius/1/0", "a time in seconds"),
    ([[0, 1], [1, [1, 2, 3]]], "/scene/radius/1/1", "a finite number like the first key's"),
    ([[0, 1], [1, None]], "/scene/radius/1/1", "a finite number"),
    ({"keys": [[0, 1]], "interpolation": "cubic"}, "/scene/radius/interpolation", "one of"),
    ({"keys": [[0, 1]], "loop": 1}, "/scene/radius/loop", "true or false"),
    ({"keys": [[0, 1]], "ease": 1}, "/scene/radius/ease", "one of the keyframe fields"),
    ({"interpolation": "smooth"}, "/scene/radius/keys", "(required)"),
    ({"keys": []}, "/scene/radius/keys", "a non-empty array"),
])
def test_keyframe_errors_name_the_json_path(radius, path, expected):
    with pytest.raises(sdfc.SceneError) as err:
        Animation(sphere_scene(radius), "a.json")
    assert err.value.path == path and expected in err.value.expected
    assert str(err.value).startswith(f"a.json: {path}: ")


def test_path_and_value_errors():
    bad_paths = [({"type": "spiral", "period": 1}, "/camera/path/type"),
                 ({"type": "orbit"}, "/camera/path/period"),
                 ({"type": "orbit", "period": 0}, "/camera/path/period"),
                 ({"type": "orbit", "period": 1, "axis": [0, 0, 0]}, "/camera/path/axis"),
                 ({"period": 1}, "/camera/path/type"),
                 ({"type": "orbit", "period": 1, "speed": 2}, "/camera/path/speed")]
    for path, where in bad_paths:
        data = sphere_scene(1)
        data["camera"]["path"] = path
        with pytest.raises(sdfc.SceneError) as err:
            Animation(data)
        assert err.value.path == where, (path, err.value)
    data = {"scene": {"op": "translate", "offset": [0, [[0, 0]], 0, 1],
                      "children": [{"op": "sphere", "radius": 1}]}}
    with pytest.raises(sdfc.SceneError, match="/scene/offset: an array of 3 numbers"):
        Animation(data)
    # a value out of range at one instant: the loader says where and when
    with pytest.raises(sdfc.SceneError) as err:
        Animation(sphere_scene([[0, 1], [1, -1]]), "s.json").scene(0.75)
    assert str(err.value) == "s.json at t=0.75 s: /scene/radius: a finite number > 0, got -0.5"
    # the plain loader refuses keyframes with the path of the value
    with pytest.raises(sdfc.SceneError, match="/scene/radius: a finite number > 0"):
        sdfc.load(sphere_scene([[0, 1], [1, 2]]))


def test_schema_accepts_animated_files_and_refuses_bad_keys():
    schema = sdfc.schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    data = json.loads(SHOWCASE.read_text())
    data["scene"]["children"][1]["children"][1]["radius"] = {
        "keys": [[0, 0.5], [2, 0.9]], "interpolation": "smooth", "loop": True}
    data["scene"]["children"][2]["offset"] = [-1.8, [[0, -0.4], [1, 0.4]], 0.2]
    data["lights"][0]["color"] = [[0, [1, 1, 1]], [1, [1, 0.5, 0.2]]]
    data["camera"]["fov"] = [[0, 40], [2, 50]]
    data["camera"]["path"] = {"type": "orbit", "period": 5, "axis": [0, 1, 0]}
    data["animation"] = {"duration": 5, "fps": 24}
    jsonschema.validate(data, schema)
    Animation(data).scene(1.0)  # and sdfc agrees
    for bad in ({"keys": [[0, 1, 2]]}, {"keys": [[0, 1]], "interpolation": "cubic"},
                [[0, "x"]], {"keys": []}):
        data["camera"]["fov"] = bad
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(data, schema)
    data["camera"]["fov"] = 45
    data["animation"] = {"fps": 24, "start": 3}
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(data, schema)


def test_deep_trees_are_walked_without_recursion():
    node: dict = {"op": "sphere", "radius": [[0, 0.5], [1, 1.0]]}
    for _ in range(sdfc.MAX_DEPTH - 1):
        node = {"op": "translate", "offset": [0, 0, 0], "children": [node]}
    anim = Animation({"scene": node})
    assert len(anim.tracks) == 1 and anim.tracks[0].pointer.endswith("/radius")
    frame = anim.at(0.5)
    leaf = frame["scene"]
    while "children" in leaf:
        leaf = leaf["children"][0]
    assert math.isclose(leaf["radius"], 0.75)


def test_uniform_table_for_exports():
    from sdfc.compiler.interface import frame_uniforms

    data = json.loads(SHOWCASE.read_text())
    data["camera"]["path"] = {"type": "orbit", "period": 2}
    data["scene"]["children"][1]["children"][1]["radius"] = [[0, 0.5], [1, 0.9]]
    anim = Animation(data)
    table = anim.uniform_table(range(0, 48, 8), 64, 48)
    assert table["time"].tolist() == pytest.approx([f / 24 for f in range(0, 48, 8)])
    assert table["sdc_p"].shape[0] == 6 and table["source"] == anim.frame(0).compile()
    scene = anim.frame(16)
    expected = frame_uniforms(scene, scene.settings.replace(width=64, height=48))
    for name, value in expected.items():
        assert np.array_equal(table[name][2], np.asarray(value)), name
    assert not np.array_equal(table["sdc_p"][0], table["sdc_p"][2])
    # a shape that changes over time cannot be played from one table
    twins = {"scene": {"op": "union", "children": [
        {"op": "sphere", "radius": [[0, 0.5], [1, 1.0]]},
        {"op": "translate", "offset": [1, 0, 0], "children": [
            {"op": "sphere", "radius": 1.0}]}]}}
    assert Animation(twins).at(1)["scene"]["children"][0]["radius"] == 1.0
    with pytest.raises(sdfc.SceneError, match="shape stays the same"):
        Animation(twins).uniform_table(range(0, 25, 24))


def test_page_frames_refuse_grids_that_change():
    """A colour keyframed in a union on a grid changes the grid's table, not the
    code: a page playing frame 0's table would show the wrong colours."""
    kids = [{"op": "translate", "offset": [float(i), 0, 0], "children": [
        {"op": "sphere", "radius": 0.3, "color": [0.5, 0.5, 0.5]}]} for i in range(60)]
    kids[5]["children"][0]["color"] = [[0, [0.5, 0.5, 0.5]], [1, [0.9, 0.1, 0.1]]]
    data = {"scene": {"op": "union", "children": kids}, "animation": {"duration": 1, "fps": 2}}
    with pytest.raises(sdfc.SceneError, match="other acceleration grids"):
        Animation(data).page_frames()
    assert Animation({"scene": {"op": "sphere"}}).page_frames() is None


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_every_scene_file_loads_as_an_animation(path):
    """`sdfc render` reads scene files through the animation loader: lists of
    numbers (a polyline's points and radii) are values, not keyframes."""
    assert Animation.load(path).scene(0.0).compile() == sdfc.load(path).compile()
