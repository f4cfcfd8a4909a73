"""Every command that reads a scene file takes every scene file ``render`` takes:
one loader (``sdfc.scene.Animation``) serves them all, animated files included."""

from __future__ import annotations

import json

import pytest
from conftest import ROOT, run_cli

from sdfc.scene import Animation

ANIMATED = sorted(p for p in (ROOT / "examples").glob("*.json")
                  if "scene" in json.loads(p.read_text()) and Animation.load(p).animated)


def test_the_examples_hold_animated_scene_files():
    assert ANIMATED, "examples/ should hold an animated scene file"


@pytest.mark.parametrize("path", ANIMATED, ids=lambda p: p.name)
def test_every_scene_command_takes_an_animated_file(tmp_path, path, gl_ready):
    commands = [
        ("render", path, "-o", tmp_path / "a.png", "--size", "16x12", "--backend", "numpy"),
        ("compile", path, "-o", tmp_path / "a.frag"),
        ("info", path),
        ("check", path, "--size", "16x12", "--points", "64"),
    ]
    for args in commands:
        result = run_cli(*args)
        assert result.returncode == 0, (args[0], result.stderr)
