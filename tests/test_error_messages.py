"""Errors show what was typed: the offending value quoted (short, escaped, on one
line) and, for a name from a fixed set, the closest names of that set."""

from __future__ import annotations

import json
import re

import pytest
from click.testing import CliRunner
from conftest import ROOT, run_cli

import sdfc
from sdfc import cli
from sdfc.batch import manifest
from sdfc.core.errors import ManifestError, SceneError, did_you_mean, quote, summarize
from sdfc.scene import Animation

SPHERE = {"op": "sphere", "radius": 1}


def load_error(data: dict, tmp_path, name: str = "bad.json") -> str:
    """The message of loading ``data`` written to a file ``name`` as the command
    line does (animated or not)."""
    path = tmp_path / name
    path.write_text(json.dumps(data))
    with pytest.raises(SceneError) as err:
        Animation.load(path).scene(0.0)
    message = str(err.value)
    assert "\n" not in message and "\x1b" not in message
    return message


def invoke(*args) -> tuple[int, str]:
    res = CliRunner().invoke(cli.main, [str(a) for a in args])
    if res.exception and not isinstance(res.exception, SystemExit):
        raise res.exception
    return res.exit_code, res.stderr


# ------------------------------------------------------------------ names
def test_a_misspelt_op_is_quoted_with_the_near_miss(tmp_path):
    data = {"scene": {"op": "union", "children": [SPHERE, {"op": "spherre", "radius": 1}]}}
    message = load_error(data, tmp_path)
    assert message.startswith(f"{tmp_path / 'bad.json'}: /scene/children/1/op: unknown op "
                              "'spherre' (did you mean 'sphere'?); expected one of sphere, box,")


def test_a_misspelt_parameter_names_the_key_not_its_value(tmp_path):
    message = load_error({"scene": {"op": "sphere", "radiuss": "hidden"}}, tmp_path)
    assert message == (f"{tmp_path / 'bad.json'}: /scene/radiuss: unknown parameter 'radiuss' "
                       "(did you mean 'radius'?); expected a parameter of sphere (radius, "
                       "color, children)")


@pytest.mark.parametrize(("data", "path", "typed", "meant"), [
    ({"scene": SPHERE, "render": {"tracer": "sphre"}}, "/render/tracer", "tracer 'sphre'",
     "'sphere'"),
    ({"scene": SPHERE, "render": {"shading": "curvatur"}}, "/render/shading",
     "shading 'curvatur'", "'curvature'"),
    ({"scene": SPHERE, "render": {"accel": "Grid"}}, "/render/accel", "accel 'Grid'",
     "'grid'"),
    ({"scene": {"op": "smooth_union", "radius": 0.2, "kernel": "cubc",
                "children": [SPHERE, SPHERE]}}, "/scene/kernel", "kernel 'cubc'", "'cubic'"),
    ({"scene": SPHERE, "render": {"tracr": "sphere"}}, "/render/tracr", "field 'tracr'",
     "'tracer'"),
    ({"scnee": SPHERE, "scene": SPHERE}, "/scnee", "top-level field 'scnee'", "'scene'"),
    ({"scene": {"ref": "wheal"}, "defs": {"wheel": SPHERE}}, "/scene/ref",
     "definition 'wheal'", "'wheel'"),
    ({"scene": {"op": "sphere", "radius": {"keys": [[0, 1], [1, 2]],
                                           "interpolation": "smoth"}}},
     "/scene/radius/interpolation", "interpolation 'smoth'", "'smooth'"),
    ({"scene": {"op": "sphere", "radius": {"keys": [[0, 1], [1, 2]], "lop": True}}},
     "/scene/radius/lop", "keyframe field 'lop'", "'loop'"),
    ({"scene": SPHERE, "camera": {"path": {"type": "orbitt", "period": 2}}},
     "/camera/path/type", "type 'orbitt'", "'orbit'"),
    ({"scene": {"op": "rotat", "angle": 10, "children": [SPHERE]}}, "/scene/op",
     "op 'rotat'", "'rotate', 'rotate_x' or 'rotate_y'"),
])
def test_a_misspelt_name_suggests_the_closest(tmp_path, data, path, typed, meant):
    message = load_error(data, tmp_path)
    assert f": {path}: unknown {typed} (did you mean {meant}?); expected " in message, message


# A misspelt name whose value is an object or an array of arrays (what an animated
# value looks like) or an array holding one: the name is what is wrong, not the value.
@pytest.mark.parametrize(("data", "path", "typed", "meant"), [
    ({"scene": {"op": "displace", "amplitude": 0.1, "child": SPHERE}}, "/scene/child",
     "parameter 'child'", "'children'"),
    ({"scene": {"op": "displace", "amplitude": 0.1, "chldren": [SPHERE]}}, "/scene/chldren",
     "parameter 'chldren'", "'children'"),
    ({"scene": {"op": "translate", "offst": [1, {"keys": [[0, 0], [1, 1]]}, 0],
                "children": [SPHERE]}}, "/scene/offst", "parameter 'offst'", "'offset'"),
    ({"scene": SPHERE, "camera": {"eey": [[0, [1, 2, 3]], [1, [2, 3, 4]]]}}, "/camera/eey",
     "field 'eey'", "'eye'"),
    ({"scene": SPHERE, "lights": [{"directon": [[0, [1, 1, 1]], [1, [0, 1, 0]]]}]},
     "/lights/0/directon", "field 'directon'", "'direction'"),
    ({"scene": SPHERE, "render": {"widht": {"keys": [[0, 64], [1, 32]]}}}, "/render/widht",
     "field 'widht'", "'width'"),
])
def test_a_misspelt_name_with_an_animated_looking_value_is_named(tmp_path, data, path, typed,
                                                                 meant):
    message = load_error(data, tmp_path)
    assert f": {path}: unknown {typed} (did you mean {meant}?); expected " in message, message


def test_an_unknown_name_far_from_every_name_suggests_nothing(tmp_path):
    message = load_error({"scene": {"op": "qqqqq"}}, tmp_path)
    assert "unknown op 'qqqqq'; expected one of sphere" in message


def test_an_animated_scene_keeps_the_suggestion_with_its_time(tmp_path):
    data = {"scene": {"op": "union", "children": [{"op": "spherre"},
                                                  {"op": "sphere", "radius": [[0, 1], [1, 2]]}]}}
    with pytest.raises(SceneError) as err:
        Animation(data, "a.json").scene(0.5)
    assert str(err.value).startswith("a.json at t=0.5 s: /scene/children/0/op: unknown op "
                                     "'spherre' (did you mean 'sphere'?)")


def test_the_python_api_suggests_too():
    with pytest.raises(SceneError, match=r"^sphere/radiu: unknown parameter 'radiu' \(did you "
                                         r"mean 'radius'\?\)"):
        sdfc.sphere(radiu=1)


# ------------------------------------------------------------------ values
def test_a_value_with_a_newline_and_an_ansi_escape_is_escaped_on_one_line(tmp_path):
    message = load_error({"scene": {"op": "sphere", "radius": "\u001b[31mred\nline"}},
                         tmp_path)
    assert message.endswith(r"/scene/radius: a finite number > 0, got '\x1b[31mred\nline'")
    # in a name, and in a key (the path escapes it, the quoted key too)
    message = load_error({"scene": {"op": "\u001b[2Jsphere\r"}}, tmp_path)
    assert r"unknown op '\x1b[2Jsphere\r'" in message
    message = load_error({"scene": {"op": "sphere", "a\u2028b\u202e": 1}}, tmp_path)
    assert r"unknown parameter 'a\u2028b\u202e'" in message


def test_a_long_string_is_cut_and_its_length_given(tmp_path):
    long = "x" * 10_000
    message = load_error({"scene": {"op": "sphere", "radius": long}}, tmp_path)
    assert message.endswith(f"got '{'x' * 40}'... (10,000 characters)")
    assert len(message) < len(str(tmp_path)) + 120
    message = load_error({"scene": {"op": long}}, tmp_path)
    assert f"unknown op '{'x' * 40}'... (10,000 characters); expected one of" in message


def test_an_escape_is_never_split_by_the_cut():
    text = quote("a" * 38 + "\x1b" * 5)
    assert text == "'" + "a" * 38 + "'... (43 characters)"
    assert quote("a" * 36 + "\x1b" * 5) == "'" + "a" * 36 + "\\x1b'... (41 characters)"


@pytest.mark.parametrize(("value", "shown"), [
    ("it's", r"'it\'s'"),
    ("back\\slash", r"'back\\slash'"),
    ("\ud800", r"'\ud800'"),
    ("tab\there", r"'tab\there'"),
    ("\x00\x7f\x9b", r"'\x00\x7f\x9b'"),
    ("\U000e0041", r"'\U000e0041'"),
    ("é ü 球", "'é ü 球'"),
    ("", "''"),
    ([1, "x", None, True, 2.5], "[1, 'x', null, true, 2.5]"),
    ({"a": [1, 2]}, "{'a': [1, 2]}"),
    (list(range(1000)), "an array of 1,000 items"),
    (["y" * 80], "an array of 1 item"),
    ({str(i): i for i in range(50)}, "an object of 50 fields"),
    ([[[[[[]]]]]] * 40, "an array of 40 items"),
    (float("nan"), "NaN"),
    (10 ** 30, "an integer of about 31 digits"),
])
def test_quote(value, shown):
    assert quote(value) == shown


def test_a_big_array_is_summarised(tmp_path):
    message = load_error({"scene": {"op": "translate", "offset": list(range(1000)),
                                    "children": [SPHERE]}}, tmp_path)
    assert message.endswith("/scene/offset: an array of 3 finite numbers, got an array of "
                            "1,000 items")


def test_did_you_mean():
    names = ["marching-cubes", "dual-contouring"]
    assert did_you_mean("dual", names) == " (did you mean 'dual-contouring'?)"
    assert did_you_mean("MARCHING_CUBES", names) == " (did you mean 'marching-cubes'?)"
    assert did_you_mean("marching-cubes", names) == ""
    assert did_you_mean("x" * 65, ["x" * 64]) == ""
    assert did_you_mean(3, names) == ""


# ------------------------------------------------------------------ files not scenes
@pytest.mark.parametrize("data", [
    {"token": "ghp_HIDDEN_hidden_1234"},
    {"camera": {"eye": "ghp_HIDDEN_hidden_1234"}},
    {"animation": "ghp_HIDDEN_hidden_1234"},
    ["ghp_HIDDEN_hidden_1234"],
    "ghp_HIDDEN_hidden_1234",
])
def test_a_file_not_shaped_as_a_scene_has_no_value_quoted(tmp_path, data):
    (tmp_path / "creds.json").write_text(json.dumps(data))
    for load in (sdfc.load, Animation.load):
        with pytest.raises(SceneError) as err:
            load(tmp_path / "creds.json")
        assert "HIDDEN" not in str(err.value), str(err.value)


# ------------------------------------------------------------------ manifests
@pytest.mark.parametrize(("data", "expected"), [
    ({"scenes": ["a.json"], "framse": "0:3"},
     "/framse: unknown manifest field 'framse' (did you mean 'frames'?)"),
    ({"scenes": ["a.json"], "aovs": ["colour"]},
     "/aovs/0: unknown AOV 'colour' (did you mean 'color'?)"),
    ({"scenes": ["a.json"], "backend": "nunpy"},
     "/backend: unknown backend 'nunpy' (did you mean 'numpy'?)"),
    ({"scenes": [{"path": "a.json", "nmae": "x"}]},
     "/scenes/0/nmae: unknown field 'nmae' (did you mean 'name'?)"),
    ({"scenes": ["a.json"], "output": "{scnee}.png"},
     "/output: placeholders among {scene}, {dir}, {camera}, {params}, {size}, {width}, "
     "{height}, {frame}, {time}, {aov}, got '{scnee}' (did you mean '{scene}'?)"),
    ({"scenes": ["a.json"], "cameras": [{"name": "c", "fvo": 30}]},
     "/cameras/0/fvo: unknown camera field 'fvo' (did you mean 'fov'?)"),
    ({"scenes": ["a.json"], "sizes": ["64x64\x1b[0m"]},
     '/sizes/0: a size "WIDTHxHEIGHT" or [width, height], got ' + r"'64x64\x1b[0m'"),
])
def test_manifest_errors_quote_and_suggest(tmp_path, data, expected):
    (tmp_path / "a.json").write_text(json.dumps({"scene": SPHERE}))
    with pytest.raises(ManifestError) as err:
        manifest.plan(data, tmp_path, "m.json")
    assert str(err.value).startswith(f"m.json: {expected}"), str(err.value)


def test_a_manifest_that_is_not_an_object_is_only_summarised(tmp_path):
    with pytest.raises(ManifestError, match=r"^m.json: /: a JSON object with a \"scenes\" "
                                            r"field, got an array of 1 item$"):
        manifest.plan(["ghp_HIDDEN"], tmp_path, "m.json")
    assert summarize("abc") == "a string of 3 characters"


# ------------------------------------------------------------------ the command line
def test_the_cli_prints_the_quoted_op_and_the_suggestion_on_one_line(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"scene": {"op": "union", "children": [
        SPHERE, {"op": "spherre", "radius": 1}]}}))
    res = run_cli("render", bad, "-o", tmp_path / "out.png", cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert lines[0].startswith(f"sdfc: error: {bad}: /scene/children/1/op: unknown op "
                               "'spherre' (did you mean 'sphere'?); expected one of sphere")
    assert not (tmp_path / "out.png").exists()


@pytest.mark.parametrize(("args", "line"), [
    (("render", "--tracer", "sphre"),
     "Error: Invalid value for '--tracer': 'sphre' (did you mean 'sphere'?) is not one of "
     "'march', 'sphere', 'enhanced', 'segment'."),
    (("mesh", "--method", "dual", "-o", "x.stl"),
     "Error: Invalid value for '--method': 'dual' (did you mean 'dual-contouring'?) is not "
     "one of 'marching-cubes', 'dual-contouring'."),
    (("compile", "--target", "shadertoi"),
     "Error: Invalid value for '--target': 'shadertoi' (did you mean 'shadertoy'?) is not one "
     "of "),
    (("render", "--size", "64x\x1b[31m64"),
     r"sdfc: error: --size: expected WIDTHxHEIGHT such as 800x600, got '64x\x1b[31m64'"),
    (("render", "--aov", "normals"),
     "sdfc: error: --aov: unknown AOV 'normals' (did you mean 'normal'?); expected"),
    (("render", "--samples", "9" * 100),
     f"sdfc: error: --samples: expected a whole number of samples per pixel from 1 to 64, got "
     f"'{'9' * 40}'... (100 characters)"),
    (("render", "-o", "{scnee}.png", "--frames", "0:2"),
     "sdfc: error: -o/--output: expected placeholders among {scene}, {dir}, {camera}, {params}, "
     "{size}, {width}, {height}, {frame}, {time}, {aov}, got '{scnee}' (did you mean "
     "'{scene}'?)"),
])
def test_cli_option_errors_quote_and_suggest(args, line):
    code, err = invoke(*args[:1], ROOT / "scenes" / "sphere.json", *args[1:])
    assert code == 2
    found = [x for x in err.splitlines() if x.startswith(line.split(":")[0])]
    assert len(found) == 1 and found[0].startswith(line), err
    assert not re.search(r"[\x00-\x08\x0b-\x1f\x7f]", err)
