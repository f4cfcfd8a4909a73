"""sdfc view in a real headless Chromium (Playwright driving the system's
chromium): the page draws what `sdfc render` draws, follows the file's
numeric and structural edits and its errors, the panel previews and saves,
and the server refuses requests without the run's token.  Also the
notebook display of a Scene and the number-preserving JSON edits."""

from __future__ import annotations

import difflib
import html as htmllib
import io
import json
import os
import shutil
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT
from PIL import Image

import sdfc
from sdfc.view import jsontext

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
         "--disable-gpu-sandbox", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync"]
PANEL = 300  # px: the side panel's width (shaders/view.html)
SIZE = (160, 120)  # the canvas

SCENE = """{
  "scene": {"op": "union", "children": [
    {"op": "sphere", "radius": 0.8, "color": [0.9, 0.3, 0.2]},
    {"op": "translate", "offset": [1.2, 0, 0], "children": [
      {"op": "box", "size": [0.8, 0.8, 0.8], "color": [0.2, 0.5, 0.9]}]}]},
  "camera": {"eye": [0, 1.5, 4], "target": [0.4, 0, 0], "fov": 45},
  "render": {"width": 160, "height": 120}
}
"""

ANIMATED = """{
  "scene": {"op": "sphere", "color": [0.85, 0.3, 0.25],
            "radius": {"keys": [[0, 0.5], [1, 1.1]]}},
  "camera": {"eye": [0, 1.5, 4], "target": [0, 0, 0]},
  "animation": {"duration": 1, "fps": 4}
}
"""


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    if CHROMIUM is None:
        pytest.fail("chromium is not installed: ./bootstrap.sh installs it "
                    "(Debian/Ubuntu: apt-get install chromium)")
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        yield b
        b.close()


class Viewer:
    """`sdfc view FILE --port 0 --no-browser` in a subprocess, and a page on it."""

    def __init__(self, browser, path: Path) -> None:
        env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get(
            "PYTHONPATH", ""))
        self.path = path
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "sdfc", "view", str(path), "--port", "0", "--no-browser"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        line = self.proc.stdout.readline()
        assert " at http://127.0.0.1:" in line, line + self.proc.stderr.read()
        self.url = line.rsplit(" at ", 1)[1].strip()
        self.origin = self.url.split("/?", 1)[0]
        self.token = self.url.split("token=", 1)[1]
        # The page forbids eval (its policy); Playwright's waits need it.
        self.context = browser.new_context(bypass_csp=True, viewport={
            "width": SIZE[0] + PANEL, "height": SIZE[1]})
        self.page = self.context.new_page()
        self.page.goto(self.url)
        self.wait("Number(document.body.dataset.sdcFrames) > 0 || "
                  "document.body.dataset.sdcStatus === 'error'")

    def data(self, key: str) -> str | None:
        return self.page.evaluate(f"document.body.dataset.{key}")

    def wait(self, condition: str, timeout: float = 20) -> None:
        self.page.wait_for_function(condition, timeout=timeout * 1000, polling=20)

    def wait_version(self, after: int, timeout: float = 20) -> None:
        self.wait(f"Number(document.body.dataset.sdcVersion) > {after} && "
                  "(document.body.dataset.sdcStatus === 'error' || "
                  f"Number(document.body.dataset.sdcDrawnVersion) > {after})", timeout)

    def canvas(self) -> np.ndarray:
        png = self.page.locator("#sdc-canvas").screenshot()
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), np.float32) / 255

    def write(self, text: str) -> int:
        """Write the scene file; returns the page's version before."""
        version = int(self.data("sdcVersion"))
        self.path.write_text(text)
        return version

    def close(self) -> None:
        self.context.close()
        self.proc.terminate()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture
def viewer(browser, tmp_path):
    path = tmp_path / "scene.json"
    path.write_text(SCENE)
    v = Viewer(browser, path)
    yield v
    v.close()


def close_fraction(a: np.ndarray, b: np.ndarray, tol: float = 8 / 255) -> float:
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.mean(np.all(np.abs(a - b) <= tol, axis=-1)))


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sdfc", *args], capture_output=True,
                          text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)))


def cli_render(path: Path, out: Path, *extra: str) -> np.ndarray:
    done = cli("render", str(path), "-o", str(out), "--size", f"{SIZE[0]}x{SIZE[1]}", "-q",
               *extra)
    assert done.returncode == 0, done.stderr
    return np.asarray(Image.open(out).convert("RGB"), np.float32) / 255


def test_page_draws_what_sdfc_render_draws(viewer, tmp_path):
    assert viewer.data("sdcStatus") == "drawn"
    assert viewer.data("sdcLinks") == "1"
    got = viewer.canvas()
    want = cli_render(viewer.path, tmp_path / "want.png")
    assert close_fraction(got, want) >= 0.99
    # The AOVs are other pictures of the same frame; the statistics are read back.
    viewer.wait("Number(document.body.dataset.sdcEvals) > 1")
    viewer.page.select_option("#sdc-aov", "normal")
    viewer.wait("document.body.dataset.sdcAov === 'normal'")
    assert close_fraction(viewer.canvas(), want) < 0.5
    assert "evaluations / pixel" in viewer.page.locator("#sdc-stats").inner_text()
    viewer.page.select_option("#sdc-aov", "color")
    # Another tracer is another shader (a constant of it): a relink.
    viewer.page.select_option("#sdc-tracer", "segment")
    viewer.wait("document.body.dataset.sdcLinks === '2' && !document.body.dataset.sdcPreviewing"
                " && document.body.dataset.sdcDrawnHash === document.body.dataset.sdcHash")
    want = cli_render(viewer.path, tmp_path / "segment.png", "--tracer", "segment")
    assert close_fraction(viewer.canvas(), want) >= 0.99


def test_page_offers_sdfc_s_tracers_and_shadings_and_its_steps_heat_map(viewer, tmp_path):
    """The view's choices are the settings' (in their order), and its steps
    are the steps_heat AOV of `sdfc render --aov steps`, pixel for pixel."""
    from sdfc.frontend.settings import SHADINGS, TRACERS

    for select, names in (("#sdc-tracer", TRACERS), ("#sdc-shading", SHADINGS)):
        got = viewer.page.evaluate(f"[...document.querySelectorAll('{select} option')]"
                                   ".map((o) => o.value)")
        assert got == list(names), select
    viewer.wait("Number(document.body.dataset.sdcEvals) > 1")  # the frame's most steps
    viewer.page.select_option("#sdc-aov", "steps")
    viewer.wait("document.body.dataset.sdcAov === 'steps'")
    done = cli("render", str(viewer.path), "-o", str(tmp_path / "want.png"), "--size",
               f"{SIZE[0]}x{SIZE[1]}", "-q", "--aov", "steps")
    assert done.returncode == 0, done.stderr
    want = np.asarray(Image.open(tmp_path / "want.steps_heat.png").convert("RGB"),
                      np.float32) / 255
    assert close_fraction(viewer.canvas(), want, 2 / 255) >= 0.99


def test_numeric_edit_updates_the_uniforms_without_a_relink(viewer, tmp_path):
    before = viewer.canvas()
    hash_before = viewer.data("sdcHash")
    start = time.monotonic()
    version = viewer.write(SCENE.replace('"radius": 0.8', '"radius": 0.5'))
    viewer.wait_version(version, timeout=2)
    assert time.monotonic() - start < 2
    assert viewer.data("sdcLinks") == "1"  # the same program
    assert viewer.data("sdcHash") == hash_before
    got = viewer.canvas()
    assert close_fraction(got, before) < 0.95
    assert close_fraction(got, cli_render(viewer.path, tmp_path / "want.png")) >= 0.99


def test_numeric_edit_shows_a_draft_then_the_full_picture(viewer, tmp_path):
    # A tiny budget forces the smallest draft; a long idle delay keeps it on
    # screen long enough to look at it.
    viewer.page.evaluate("window.sdfcView.tune({draftMs: 0.01, idleMs: 3000})")
    before = viewer.canvas()
    version = viewer.write(SCENE.replace('"radius": 0.8', '"radius": 0.5'))
    viewer.wait(f"Number(document.body.dataset.sdcDraftVersion) > {version}")
    change = viewer.data("sdcDraftChange")
    assert change == viewer.data("sdcChange")
    assert float(viewer.data("sdcDraftScale")) == pytest.approx(1 / 8, abs=0.01)
    assert int(viewer.data("sdcDrawnVersion")) == version  # the full frame waits
    draft = viewer.canvas()  # before the render below lets the idle delay pass
    assert int(viewer.data("sdcDrawnVersion")) == version
    want = cli_render(viewer.path, tmp_path / "want.png")
    assert close_fraction(draft, before) < 0.95  # the draft shows the edit...
    assert close_fraction(draft, want) < 0.99  # ...in blocks of 8 x 8 pixels
    assert close_fraction(draft, want, 64 / 255) >= 0.8
    viewer.wait(f"document.body.dataset.sdcFullChange === '{change}' && "
                f"Number(document.body.dataset.sdcDrawnVersion) > {version}")
    assert float(viewer.data("sdcDrawnAt")) > float(viewer.data("sdcDraftAt"))
    assert viewer.data("sdcLinks") == "1"
    assert close_fraction(viewer.canvas(), want) >= 0.99


def test_a_new_change_cancels_the_pending_full_frame(viewer):
    viewer.page.evaluate("window.sdfcView.tune({draftMs: 0.01, idleMs: 500})")
    frames = int(viewer.data("sdcFrames"))
    box = viewer.page.locator("#sdc-canvas").bounding_box()
    x, y = box["x"] + 80, box["y"] + 60
    viewer.page.mouse.move(x, y)
    viewer.page.mouse.down()
    for i in range(1, 6):  # an orbit: a draft each step, no full frame between
        change = int(viewer.data("sdcChange"))
        viewer.page.mouse.move(x + 4 * i, y)
        viewer.wait(f"Number(document.body.dataset.sdcDraftChange) > {change}")
        time.sleep(0.2)  # shorter than the idle delay, 1 s in all
    viewer.page.mouse.up()
    assert int(viewer.data("sdcFrames")) == frames
    viewer.wait("document.body.dataset.sdcFullChange === document.body.dataset.sdcChange")
    assert int(viewer.data("sdcFrames")) == frames + 1
    assert viewer.data("sdcView") != "0,0,1"


def test_structural_edit_sends_a_new_shader_and_keeps_the_camera(viewer, tmp_path):
    # Turn the view first: the new shape must be seen from there too.
    box = viewer.page.locator("#sdc-canvas").bounding_box()
    x, y = box["x"] + 80, box["y"] + 60
    frames = int(viewer.data("sdcFrames"))
    viewer.page.mouse.move(x, y)
    viewer.page.mouse.down()
    viewer.page.mouse.move(x + 12, y - 6)
    viewer.page.mouse.up()
    viewer.wait(f"Number(document.body.dataset.sdcFrames) > {frames}")
    turned = viewer.data("sdcView")
    assert turned != "0,0,1"
    before = viewer.canvas()
    version = viewer.write(SCENE.replace('{"op": "sphere", "radius": 0.8,',
                                         '{"op": "torus", "major_radius": 0.7, '
                                         '"minor_radius": 0.25,'))
    viewer.wait_version(version)
    assert viewer.data("sdcStatus") == "drawn"
    assert viewer.data("sdcLinks") == "2"
    assert viewer.data("sdcView") == turned
    assert close_fraction(viewer.canvas(), before) < 0.95


def test_numeric_edit_that_folds_a_node_relinks(viewer, tmp_path):
    # A translation set to 0 folds away: another shader with its numbers in other
    # slots, so the page must link it, not set the new numbers on the old one.
    hash_before = viewer.data("sdcHash")
    version = viewer.write(SCENE.replace('"offset": [1.2, 0, 0]', '"offset": [0, 0, 0]'))
    viewer.wait_version(version)
    assert viewer.data("sdcLinks") == "2" and viewer.data("sdcHash") != hash_before
    assert close_fraction(viewer.canvas(), cli_render(viewer.path, tmp_path / "home.png")) >= 0.99
    version = viewer.write(SCENE.replace('"offset": [1.2, 0, 0]', '"offset": [0.5, 0.3, 0]'))
    viewer.wait_version(version)
    assert viewer.data("sdcLinks") == "3" and viewer.data("sdcHash") == hash_before
    assert close_fraction(viewer.canvas(), cli_render(viewer.path, tmp_path / "back.png")) >= 0.99


def test_bad_edit_shows_the_located_error_over_the_last_picture(viewer):
    before = viewer.canvas()
    broken = SCENE.replace('"radius": 0.8,', '"radius": 0.8')
    version = viewer.write(broken)
    viewer.wait_version(version)
    assert viewer.data("sdcStatus") == "error"
    line = cli("render", str(viewer.path), "-o", str(viewer.path.with_suffix(".png")))
    assert line.returncode == 2
    message = line.stderr.strip().splitlines()[-1]
    assert message.startswith("sdfc: error: ") and "valid JSON (line 3" in message
    assert viewer.data("sdcError") == message
    assert viewer.page.locator("#sdc-error").inner_text() == message
    # The picture under the message is the last good one.
    viewer.page.evaluate("document.getElementById('sdc-error').hidden = true")
    assert close_fraction(viewer.canvas(), before, 1 / 255) == 1.0
    viewer.page.evaluate("document.getElementById('sdc-error').hidden = false")
    # A value out of range: the same, with the JSON path.
    version = viewer.write(SCENE.replace('"radius": 0.8', '"radius": -1'))
    viewer.wait_version(version)
    assert viewer.data("sdcError").endswith("/scene/children/0/radius: a finite number > 0, "
                                            "got -1")
    # When the page takes the good file, its status drops the error before the
    # picture is drawn (so that nothing waiting on it takes the old error for
    # the new file's).
    viewer.page.evaluate("""() => { window.sdcSeen = [];
        new MutationObserver(() => window.sdcSeen.push(document.body.dataset.sdcStatus))
            .observe(document.body, {attributes: true, attributeFilter: ["data-sdc-version"]});
    }""")
    version = viewer.write(SCENE)
    viewer.wait_version(version)
    assert viewer.page.evaluate("window.sdcSeen") == ["drawing"]
    assert viewer.data("sdcStatus") == "drawn"
    assert viewer.page.locator("#sdc-error").is_hidden()
    assert viewer.data("sdcLinks") == "1"  # the shader never changed


def uniform(viewer, name: str) -> list[float]:
    return viewer.page.evaluate(f"Array.from(window.sdfcView.uniform({name!r}))")


def test_slider_changes_the_uniform_and_save_writes_exactly_that_value(viewer, tmp_path):
    pointer = "/scene/children/0/radius"
    slider = viewer.page.locator(f'input[type=range][data-pointer="{pointer}"]')
    assert slider.get_attribute("min") == "0"
    frames = int(viewer.data("sdcFrames"))
    slider.fill("0.6")  # sets the value and fires input
    viewer.wait(f"Number(document.body.dataset.sdcFrames) > {frames} && "
                "!document.body.dataset.sdcPreviewing")
    assert viewer.data("sdcLinks") == "1"
    want = sdfc.loads(SCENE.replace('"radius": 0.8', '"radius": 0.6')).program.values
    got = np.array(viewer.page.evaluate("window.sdfcView.uniform('sdc_p')"), np.float32)
    assert np.allclose(got.reshape(want.shape), want)
    assert viewer.path.read_text() == SCENE  # nothing written without Save
    assert viewer.data("sdcEdits") == "1"
    version = int(viewer.data("sdcVersion"))
    viewer.page.click("#sdc-save")
    viewer.wait(f"Number(document.body.dataset.sdcVersion) > {version}")
    saved = viewer.path.read_text()
    diff = [d for d in difflib.ndiff(SCENE.splitlines(), saved.splitlines())
            if d[:1] in "+-"]
    assert diff == ['-     {"op": "sphere", "radius": 0.8, "color": [0.9, 0.3, 0.2]},',
                    '+     {"op": "sphere", "radius": 0.6, "color": [0.9, 0.3, 0.2]},']
    assert viewer.data("sdcEdits") == "0"
    assert viewer.data("sdcLinks") == "1"


def request(url: str, body: dict | None = None, headers: dict | None = None) -> int:
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url, data=data, headers={
        "Content-Type": "application/json", **(headers or {})})
    try:
        with urllib.request.urlopen(req, timeout=10) as reply:
            return reply.status
    except urllib.error.HTTPError as err:
        return err.code


def test_requests_without_the_token_are_refused(viewer):
    base = viewer.page.evaluate("document.body.dataset.sdcVersion")
    assert base
    edits = {"edits": {"/scene/children/0/radius": 0.3}}
    o = viewer.origin
    assert request(f"{o}/save", edits) == 403
    assert request(f"{o}/save", edits, {"X-Sdfc-Token": "x" + viewer.token}) == 403
    assert request(f"{o}/preview", edits) == 403
    assert request(f"{o}/") == 403
    assert request(f"{o}/events") == 403
    assert request(f"{o}/?token=wrong") == 403
    assert request(f"{o}/scene.json?token={viewer.token}") == 404
    # The right token from another page (its Origin) or host name is refused too.
    token = {"X-Sdfc-Token": viewer.token}
    assert request(f"{o}/save", edits, {**token, "Origin": "http://example.com"}) == 403
    assert request(f"{o}/?token={viewer.token}", None, {"Host": "evil.example:80"}) == 403
    assert viewer.path.read_text() == SCENE
    assert request(f"{o}/?token={viewer.token}") == 200
    assert viewer.data("sdcStatus") == "drawn"


def test_animated_scene_plays_and_scrubs(browser, tmp_path):
    path = tmp_path / "anim.json"
    path.write_text(ANIMATED)
    v = Viewer(browser, path)
    try:
        assert v.page.locator("#sdc-anim").is_visible()
        v.page.click("#sdc-play")  # pause
        assert v.page.locator("#sdc-play").inner_text() == "Play"
        frames = int(v.data("sdcFrames"))
        v.page.locator("#sdc-time").fill("0")
        v.wait(f"Number(document.body.dataset.sdcFrames) > {frames}")
        first = v.canvas()
        assert float(v.data("sdcTime")) == 0
        frames = int(v.data("sdcFrames"))
        v.page.locator("#sdc-time").fill("3")
        v.wait(f"Number(document.body.dataset.sdcFrames) > {frames}")
        assert float(v.data("sdcTime")) == 0.75
        assert close_fraction(v.canvas(), first) < 0.95
        assert v.data("sdcLinks") == "1"
    finally:
        v.close()


def test_repr_png_is_a_png_of_the_scene(gl_ready):
    scene = sdfc.loads(SCENE)
    png = scene._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    got = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), np.float32) / 255
    h, w = got.shape[:2]
    assert w <= 400 and abs(w / h - 4 / 3) < 0.02
    assert close_fraction(got, scene.render(w, h)["color"], 1 / 255) >= 0.999


def test_repr_html_embeds_the_page_without_a_server():
    scene = sdfc.loads(SCENE)
    html = scene._repr_html_()
    assert html.startswith("<iframe") and "srcdoc=" in html
    doc = htmllib.unescape(html.split('srcdoc="', 1)[1].split('"', 1)[0])
    assert 'sandbox="allow-scripts"' in html
    assert "connect-src 'none'" in doc  # the page's policy: no request anywhere
    lowered = doc.lower()
    for needle in ("http:", "https:", "<link", " src=", "import(", "url("):
        assert needle not in lowered, needle


def test_number_edits_keep_the_rest_of_the_text():
    text = '{"b": [1, {"s": "x]}\\"{"}, 2.50e0],\n  "a": {"n": -3}, "a": {"n": 4}}'
    out = jsontext.replace_numbers(text, {"/b/2": 0.125, "/a/n": 5})
    assert out == '{"b": [1, {"s": "x]}\\"{"}, 0.125],\n  "a": {"n": -3}, "a": {"n": 5}}'
    with pytest.raises(jsontext.EditError):
        jsontext.replace_numbers(text, {"/b/1": 2})  # an object, not a number
    with pytest.raises(jsontext.EditError):
        jsontext.replace_numbers(text, {"/c": 2})
    with pytest.raises(jsontext.EditError):
        jsontext.replace_numbers(text, {"/b/0": float("nan")})


def test_example_notebook_runs_as_far_as_it_can_without_jupyter(monkeypatch):
    book = json.loads((ROOT / "examples" / "view.ipynb").read_text())
    assert book["nbformat"] == 4
    cells = ["".join(c["source"]) for c in book["cells"] if c["cell_type"] == "code"]
    assert any("show(" in c for c in cells)
    monkeypatch.chdir(ROOT / "examples")
    space: dict = {}
    for cell in cells:
        if "show(" not in cell:  # display needs a notebook
            exec(compile(cell, "view.ipynb", "exec"), space)  # noqa: S102
    assert isinstance(space["scene"], sdfc.Scene) and isinstance(space["small"], sdfc.Scene)
    assert space["small"]._repr_html_().startswith("<iframe")
