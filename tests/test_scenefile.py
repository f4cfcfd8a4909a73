"""Scene files: round trips, the schema, and bad input refused with clear errors."""

from __future__ import annotations

import json

import jsonschema
import numpy as np
import pytest
from conftest import ROOT, SCENES, run_cli, scene_ids

import sdfc
from sdfc import MAX_DEPTH
from sdfc.frontend import optable
from sdfc.frontend.sceneio import deep_recursion


@pytest.mark.parametrize("path", SCENES, ids=scene_ids(SCENES))
def test_round_trip_gives_equal_tree_and_identical_glsl(path):
    scene = sdfc.load(path)
    again = sdfc.loads(scene.to_json())
    assert again.root == scene.root
    assert again.to_dict() == scene.to_dict()
    assert again.compile() == scene.compile()
    assert again.compile("webgl2", inline=True) == scene.compile("webgl2", inline=True)


@pytest.fixture(scope="module")
def validator():
    jsonschema.Draft202012Validator.check_schema(sdfc.schema())
    return jsonschema.Draft202012Validator(sdfc.schema())


@pytest.mark.parametrize("path", SCENES, ids=scene_ids(SCENES))
def test_scene_files_follow_the_schema(validator, path):
    validator.validate(json.loads(path.read_text()))


def test_schema_rejects_what_the_loader_rejects():
    bad = {"scene": {"op": "sphere", "radius": -1}}
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, sdfc.schema())
    with pytest.raises(sdfc.SceneError):
        sdfc.load(bad)


def test_readme_table_is_generated_from_the_table():
    page = (ROOT / "docs" / "operations.md").read_text()
    assert optable.markdown() in page, "run: python tests/test_docs.py --write"


def test_python_api_builds_the_same_tree_as_the_file():
    s = sdfc.sphere(radius=1.0) | sdfc.box(size=(1.5, 1.5, 1.5)).translate((0.8, 0, 0))
    doc = {"scene": {"op": "union", "children": [
        {"op": "sphere", "radius": 1},
        {"op": "translate", "offset": [0.8, 0, 0],
         "children": [{"op": "box", "size": [1.5, 1.5, 1.5]}]}]}}
    assert sdfc.load(doc).root == s


def nest(depth: int) -> dict:
    node: dict = {"op": "sphere", "radius": 1}
    for _ in range(depth - 1):
        node = {"op": "translate", "offset": [0, 0, 0], "children": [node]}
    return {"scene": node}


def test_nesting_up_to_the_cap_loads():
    with deep_recursion():
        text = json.dumps(nest(MAX_DEPTH))
    scene = sdfc.loads(text)
    assert scene.root.depth == MAX_DEPTH
    assert sdfc.loads(scene.to_json()).root == scene.root


@pytest.mark.parametrize("depth", [MAX_DEPTH + 1, 200_000])
def test_nesting_beyond_the_cap_is_refused_without_recursion_error(depth):
    text = '{"scene": ' + '{"op": "translate", "offset": [0,0,0], "children": [' * (depth - 1) \
        + '{"op": "sphere", "radius": 1}' + "]}" * (depth - 1) + "}"
    with pytest.raises(sdfc.SceneError, match=f"nesting at most {MAX_DEPTH} nodes deep") as e:
        sdfc.loads(text, "deep.json")
    assert str(e.value).startswith("deep.json: /scene/children/0/")


def test_python_trees_beyond_the_cap_are_refused():
    node = sdfc.sphere(radius=1)
    for _ in range(MAX_DEPTH):
        node = node.translate((0, 0, 0))
    with pytest.raises(sdfc.SceneError, match="nesting"):
        sdfc.Scene(node)


BAD = [
    ("not json", "{ scene: ", "/: valid JSON (line 1, column 3"),
    ("not an object", "[1, 2]", "/: a JSON object"),
    ("no scene", '{"camera": {}}', "/scene: the root node (required)"),
    ("unknown top-level", '{"scene": {"op": "sphere", "radius": 1}, "extra": 1}',
     "/extra: unknown top-level field 'extra'; expected one of the top-level fields scene, "
     "defs,"),
    ("unknown op", '{"scene": {"op": "blobby", "radius": 1}}', "/scene/op: unknown op 'blobby' "
     "(did you mean 'blob'?); expected one of sphere, box"),
    ("missing parameter", '{"scene": {"op": "cylinder"}}', "/scene/radius: a finite number > 0 "
     "(required)"),
    ("extra parameter", '{"scene": {"op": "sphere", "radius": 1, "size": 2}}',
     "/scene/size: unknown parameter 'size'; expected a parameter of sphere (radius, color, "
     "children)"),
    ("wrong type", '{"scene": {"op": "sphere", "radius": "big"}}',
     "/scene/radius: a finite number > 0, got 'big'"),
    ("NaN", '{"scene": {"op": "sphere", "radius": NaN}}', "/scene/radius: a finite number"),
    ("infinity", '{"scene": {"op": "sphere", "radius": 1e999}}',
     "/scene/radius: a finite number > 0, got inf"),
    ("negative radius", '{"scene": {"op": "union", "children": [{"op": "sphere", "radius": 1},'
     ' {"op": "sphere", "radius": -1}]}}', "/scene/children/1/radius: a finite number > 0, "
     "got -1"),
    ("zero scale", '{"scene": {"op": "scale", "factor": 0, "children": [{"op": "sphere", '
     '"radius": 1}]}}', "/scene/factor: a finite number > 0, got 0"),
    ("children count", '{"scene": {"op": "translate", "offset": [0,0,0], "children": []}}',
     "/scene/children: 1 children for translate, got 0"),
    ("vector length", '{"scene": {"op": "box", "size": [1, 2]}}',
     "/scene/size: an array of 3 finite numbers > 0"),
    ("image too big", '{"scene": {"op": "sphere", "radius": 1}, "render": {"width": 100000}}',
     "/render/width: an integer >= 1 and <= 8192, got 100000"),
    ("bad colour", '{"scene": {"op": "sphere", "radius": 1, "color": [2, 0, 0]}}',
     "/scene/color: an array of 3 numbers in [0, 1]"),
    ("bad camera", '{"scene": {"op": "sphere", "radius": 1}, "camera": {"eye": [0, 0, 0], '
     '"target": [0, 0, 0]}}', "/camera/target: a point other than the eye"),
    ("bad light", '{"scene": {"op": "sphere", "radius": 1}, "lights": [{"color": [1, 1, 1]}]}',
     "/lights/0/direction: exactly one of direction or position"),
    ("rounding too big", '{"scene": {"op": "rounded_box", "size": [1, 1, 1], "radius": 0.6}}',
     "/scene/radius: a number <= half the smallest size"),
]


@pytest.mark.parametrize("label,text,message", BAD, ids=[b[0] for b in BAD])
def test_bad_input_is_one_clear_line_exit_2_and_no_output(tmp_path, label, text, message):
    scene = tmp_path / "bad.json"
    scene.write_text(text)
    out = tmp_path / "out.png"
    kept = tmp_path / "kept.png"
    kept.write_bytes(b"previous contents")
    for target in (out, kept):
        res = run_cli("render", scene, "-o", target)
        assert res.returncode == 2, res.stderr
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1, res.stderr
        assert lines[0].startswith(f"sdfc: error: {scene}: "), lines[0]
        assert message in lines[0], lines[0]
    assert not out.exists()
    assert kept.read_bytes() == b"previous contents"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.json", "kept.png"]


def test_api_errors_name_the_parameter():
    with pytest.raises(sdfc.SceneError, match=r"sphere/radius: a finite number > 0, got -2"):
        sdfc.sphere(radius=-2)
    with pytest.raises(sdfc.SceneError, match="required"):
        sdfc.box()


def test_distance_rejects_bad_points():
    scene = sdfc.Scene(sdfc.sphere(radius=1))
    with pytest.raises(sdfc.UsageError, match=r"\(N, 3\)"):
        scene.distance(np.zeros((4, 2)))


def test_a_scene_from_a_file_equals_the_same_scene_built_in_python(tmp_path):
    """Equality and hashing read what a scene is (tree, camera, lights,
    background, settings), not where it came from: its source file and the
    nodes an animation moves are left out, of its repr too."""
    data = {"scene": {"op": "sphere", "radius": 0.75}, "camera": {"eye": [0, 1, 3]},
            "render": {"width": 48, "height": 32}}
    path = tmp_path / "s.json"
    path.write_text(json.dumps(data))
    loaded = sdfc.load(path)
    built = sdfc.Scene(sdfc.sphere(0.75), camera=sdfc.Camera(eye=(0, 1, 3)),
                       settings=sdfc.RenderSettings(width=48, height=32))
    assert loaded.source and not built.source
    assert loaded == built and hash(loaded) == hash(built)
    assert str(path) not in repr(loaded)
    assert loaded != built.replace(camera=sdfc.Camera(eye=(0, 1, 2)))
    assert loaded != built.replace(animated=frozenset({b"x"})).replace(
        settings=sdfc.RenderSettings(width=40, height=32))
    assert {loaded: 1}[built] == 1
