"""Files a scene names (fonts, pictures, meshes): resolved in the scene file's
folder, refused outside it unless allowed, read with a size cap, cached by content."""

from __future__ import annotations

import json
import os
import shutil

import pytest
from conftest import ROOT, run_cli

from sdfc.core import assets
from sdfc.core.errors import SceneError, UsageError
from sdfc.core.params import Param

FONT = Param("font", "file", "the font", noun="font file", choices=(".ttf",))


@pytest.fixture
def folder(tmp_path):
    scene = tmp_path / "scene"
    (scene / "assets").mkdir(parents=True)
    (scene / "assets" / "a.ttf").write_bytes(b"font bytes")
    (tmp_path / "outside.ttf").write_bytes(b"other")
    os.symlink(tmp_path / "outside.ttf", scene / "link.ttf")
    os.symlink(scene / "assets" / "a.ttf", scene / "inner-link.ttf")
    return scene


def _check(value, folder, allow=False):
    with assets.scene_folder(folder, allow):
        return FONT.check(value, "/scene/font")


def test_relative_to_the_scene_folder(folder, monkeypatch):
    monkeypatch.chdir(folder.parent)  # the working folder plays no part
    assert _check("assets/a.ttf", folder) == str(folder / "assets" / "a.ttf")
    assert _check("assets/../assets/a.ttf", folder) == str(folder / "assets" / "a.ttf")
    # a link that stays inside resolves to its target
    assert _check("inner-link.ttf", folder) == str(folder / "assets" / "a.ttf")


@pytest.mark.parametrize("value, how", [
    ("../outside.ttf", "a path out of it"),
    ("link.ttf", "a link out of it"),
    ("/etc/hostname", "a path out of it"),
])
def test_outside_refused_unless_allowed(folder, value, how):
    with pytest.raises(SceneError) as err:
        _check(value, folder)
    message = str(err.value)
    assert message.startswith("/scene/font: a font file inside the scene's folder")
    assert how in message and "--allow-outside" in message and repr(value) in message
    if value != "/etc/hostname" or os.path.exists(value):
        assert _check(value, folder, allow=True) == os.path.realpath(folder / value)


def test_environment_allows_outside(folder, monkeypatch):
    monkeypatch.setenv(assets.ALLOW_ENV, "1")
    with assets.scene_folder(folder):
        assert FONT.check("../outside.ttf", "/f") == str(folder.parent / "outside.ttf")
    monkeypatch.setenv(assets.ALLOW_ENV, "yes")
    with pytest.raises(UsageError, match="SDFC_ALLOW_OUTSIDE must be 0 or 1"):
        assets.outside_allowed()


@pytest.mark.parametrize("value, expected", [
    ("missing.ttf", "an existing font file (relative to the scene's folder"),
    ("assets", "a font file that is a regular file"),
    ("", "the path of a font file, 1 to 4096 characters"),
    ("a\0b", "the path of a font file, 1 to 4096 characters with no NUL"),
    ("x" * 5000, "the path of a font file, 1 to 4096 characters"),
    (3, "the path of a font file, got 3"),
    (None, "the path of a font file, got null"),
])
def test_bad_paths_are_located(folder, value, expected):
    with pytest.raises(SceneError) as err:
        _check(value, folder)
    assert str(err.value).startswith("/scene/font: ")
    assert expected in str(err.value)
    assert "\0" not in str(err.value) and len(str(err.value)) < 600


def test_python_api_is_relative_to_the_working_folder(folder, monkeypatch):
    monkeypatch.chdir(folder)
    assert FONT.check("assets/a.ttf", "font") == str(folder / "assets" / "a.ttf")
    # no scene folder: any file the user names
    assert FONT.check("../outside.ttf", "font") == str(folder.parent / "outside.ttf")


def test_reads_are_capped_before_reading(folder):
    path = str(folder / "assets" / "a.ttf")
    assert assets.read_bytes(path, "/scene/font", 100, "font file") == b"font bytes"
    with pytest.raises(SceneError, match=r"a font file of at most 4 bytes; .* has 10"):
        assets.read_bytes(path, "/scene/font", 4, "font file")


def test_memo_keys_by_content(folder):
    made = []
    key = (assets.digest(b"font bytes"), 1.0)
    for _ in range(3):
        assert assets.memo(key, lambda: made.append(1) or "grid") == "grid"
    assert made == [1]
    assets.memo((assets.digest(b"other bytes"), 1.0), lambda: made.append(2))
    assert made == [1, 2]


def test_schema_of_a_file_parameter():
    assert FONT.schema()["type"] == "string"
    assert FONT.expected() == "the path of a font file"


# ------------------------------------------------------------------ through the commands

def _scene_outside(tmp_path):
    """A scene in its own folder whose text names a font beside the folder, and
    one whose picture is a link out of it."""
    scenes = tmp_path / "scenes"
    scenes.mkdir()
    shutil.copyfile(ROOT / "scenes" / "assets" / "DejaVuSans-ASCII.ttf", tmp_path / "font.ttf")
    os.symlink(ROOT / "scenes" / "assets" / "logo.png", scenes / "logo.png")
    text = {"scene": {"op": "extrude", "height": 0.2, "children": [
        {"op": "text", "string": "a", "font": "../font.ttf", "size": 1.0}]}}
    picture = {"scene": {"op": "extrude", "height": 0.2, "children": [
        {"op": "image", "path": "logo.png", "width": 1.0, "resolution": 16}]}}
    (scenes / "text.json").write_text(json.dumps(text))
    (scenes / "picture.json").write_text(json.dumps(picture))
    return scenes


def test_commands_refuse_files_outside_unless_allowed(tmp_path):
    scenes = _scene_outside(tmp_path)
    out = tmp_path / "x.glsl"
    env = {k: v for k, v in os.environ.items() if k != assets.ALLOW_ENV}
    for name, field in (("text", "/scene/children/0/font"), ("picture",
                                                            "/scene/children/0/path")):
        res = run_cli("compile", scenes / f"{name}.json", "-o", out, env=env)
        assert res.returncode == 2, res.stderr
        line = res.stderr.strip().splitlines()[-1]
        assert f"{name}.json: {field}: " in line and "--allow-outside" in line, line
        assert not out.exists(), "nothing written"
        res = run_cli("--allow-outside", "compile", scenes / f"{name}.json", "-o", out, env=env)
        assert res.returncode == 0, res.stderr
        assert out.exists()
        out.unlink()


def test_batch_workers_inherit_the_permission(tmp_path):
    scenes = _scene_outside(tmp_path)
    manifest = tmp_path / "scenes" / "batch.json"
    manifest.write_text(json.dumps({"scenes": ["text.json"], "sizes": ["24x18"],
                                    "output": "out/{scene}.png"}))
    env = {k: v for k, v in os.environ.items() if k != assets.ALLOW_ENV}
    res = run_cli("batch", manifest, "-q", env=env)
    assert res.returncode != 0 and "--allow-outside" in res.stderr + res.stdout
    res = run_cli("--allow-outside", "batch", manifest, "-q", "--jobs", "2", env=env)
    assert res.returncode == 0, res.stderr
    assert (scenes / "out" / "text.png").exists()


def test_the_view_resolves_in_the_scene_folder(tmp_path, monkeypatch):
    from sdfc.view.build import build

    scenes = _scene_outside(tmp_path)
    monkeypatch.chdir(tmp_path)  # the working folder plays no part
    inside = scenes / "inside.json"
    (scenes / "assets").mkdir()
    shutil.copyfile(ROOT / "scenes" / "assets" / "logo.png", scenes / "assets" / "logo.png")
    inside.write_text(json.dumps({"scene": {"op": "extrude", "height": 0.2, "children": [
        {"op": "image", "path": "assets/logo.png", "width": 1.0, "resolution": 16}]}}))
    assert "sdc_picture" in build(inside.read_text(), str(inside))["fragment"]
    monkeypatch.delenv(assets.ALLOW_ENV, raising=False)
    with pytest.raises(SceneError, match="--allow-outside"):
        build((scenes / "text.json").read_text(), str(scenes / "text.json"))


def test_file_digest_reads_an_unchanged_file_once(tmp_path, monkeypatch):
    path = tmp_path / "part.stl"
    path.write_bytes(b"solid one")
    reads = []

    def read():
        reads.append(1)
        return path.read_bytes()

    # Just written: a rewrite within the clock's tick could keep its identity.
    first = assets.file_digest(str(path), read)
    assert first == (assets.digest(b"solid one"), b"solid one")
    assert assets.file_digest(str(path), read)[0] == first[0] and len(reads) == 2
    monkeypatch.setattr(assets, "RECENT", 0.0)  # settled: hashed once, then known
    assets.file_digest(str(path), read)
    assert assets.file_digest(str(path), read) == (first[0], None) and len(reads) == 3
    path.write_bytes(b"solid two")  # a new size: read again
    assert assets.file_digest(str(path), read)[0] == assets.digest(b"solid two")
