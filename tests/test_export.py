"""Exports (shadertoy, html, glsl, webgl2) work as they are: validated by
glslang, run on the Mesa context and in headless Chromium, and compared with
sdfc's own render of the same scene."""

from __future__ import annotations

import base64
import io
import json
import math
import os
import re
import select
import shutil
import signal
import subprocess
import time
from pathlib import Path

import moderngl
import numpy as np
import pytest
from conftest import ROOT, SCENES, run_cli, scene_ids
from PIL import Image

import sdfc
from sdfc.compiler.interface import frame_modes, frame_uniforms
from sdfc.core import files
from sdfc.gl import runner as gl
from sdfc.glsl import codegen as glsl
from sdfc.glsl import export, validate
from sdfc.scene import Animation
from sdfc.view import notebook

SIZE = (96, 72)
SHOWCASE = next(p for p in SCENES if p.stem == "showcase")

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--use-angle=swiftshader",
                  "--enable-unsafe-swiftshader", "--disable-gpu-sandbox", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update",
                  "--disable-sync", "--disable-quic"]

SHADERTOY_INPUTS = {"iResolution", "iTime", "iMouse", "iFrame"}

# Words GLSL ES 3.00 keeps for itself (keywords and reserved for future use)
# that a careless generator could pick as names.
ES_RESERVED = set("""
attribute const uniform varying layout centroid flat smooth break continue do for while
switch case default if else in out inout float int void bool true false invariant discard
return struct lowp mediump highp precision sampler2D sampler3D samplerCube uint
coherent volatile restrict readonly writeonly resource atomic_uint noperspective patch
sample subroutine common partition active asm class union enum typedef template this goto
inline noinline public static extern external interface long short double half fixed
unsigned superp input output hvec2 hvec3 hvec4 dvec2 dvec3 dvec4 fvec2 fvec3 fvec4 filter
sizeof cast namespace using
""".split())

DECL_RE = re.compile(r"\b(?:float|int|bool|vec[234]|void)\s+([A-Za-z_]\w*)\s*(?=[=;,()\[])")


def strip_comments(text: str) -> str:
    return re.sub(r"//[^\n]*", "", text)


def close_fraction(a: np.ndarray, b: np.ndarray, tol: float) -> float:
    """Fraction of pixels whose channels all differ by at most ``tol``."""
    return float(np.mean(np.abs(a - b).max(-1) <= tol + 1e-6))


# ------------------------------------------------------------ every scene, every target

@pytest.mark.parametrize("path", SCENES, ids=scene_ids(SCENES))
@pytest.mark.parametrize("target", export.TARGETS)
def test_every_export_passes_glslang(path, target):
    scene = sdfc.load(path)
    checked = export.shaders(scene, target)
    assert {stage for stage, _ in checked} == {"frag", "vert"}
    for stage, source in checked:
        assert source.startswith("#version 300 es\n" if target != "glsl"
                                 else "#version 330 core\n")
        validate.validate(source, stage)


@pytest.mark.parametrize("path", SCENES, ids=scene_ids(SCENES))
def test_shadertoy_code_is_self_contained(path):
    text = sdfc.compile(sdfc.load(path), target="shadertoy")
    code = strip_comments(text)
    assert "#version" not in code and "precision" not in code and "layout" not in code
    assert not re.search(r"^\s*(uniform|in|out)\s", code, re.M), "no inputs or outputs of its own"
    assert not re.search(r"\bsdc_p\b", code), "every number is baked in"
    assert code.count("void mainImage(out vec4 fragColor, in vec2 fragCoord)") == 1
    assert not re.search(r"\bmain\s*\(", code)
    used = set(re.findall(r"\bi[A-Z]\w*", code))
    assert used <= SHADERTOY_INPUTS and "iResolution" in used and "iMouse" in used


def preprocessed(source: str) -> str:
    out = subprocess.run([validate.glslang_path(), "-E", "--stdin", "-S", "frag"],
                         input=source, capture_output=True, text=True, check=True)
    return strip_comments(out.stdout)


@pytest.mark.parametrize("target", export.TARGETS)
def test_call_sites_of_the_scene_function(target):
    """Every export carries the tracer sdfc runs: the scene's definition and
    the colour lookup at the hit, the distance-only variant's definition and
    its call in each phase (a loop per phase, or on the desktop one loop over
    the hit's probes; the browser's targets write the six normal taps out;
    the Hessian's taps only with curvature), or the
    scene's definition and its one call
    (compact, for scenes too large to inline at every phase)."""
    shader = "webgl2" if target == "html" else target
    showcase = sdfc.load(SHOWCASE)
    curved = showcase.replace(settings=showcase.settings.replace(shading="curvature"))
    for path, scene in [(p, sdfc.load(p)) for p in SCENES] + [(SHOWCASE, curved)]:
        taps = 6 if glsl.taps_written_out(export.standalone(scene).program
                                          if target == "shadertoy" else scene.program,
                                          shader) else 1
        # The fragment shader as the driver compiles it: preprocessed (one
        # tracer's march), by glslang.
        text = preprocessed(dict(export.shaders(scene, target))["frag"])
        loops = glsl.structure_for(scene.program) == "loops"
        assert text.count("sdc_scene(") == 2, (target, path.stem)
        hessian = 1 if frame_modes(scene.settings)["sdc_curvature"] else 0
        assert hessian or scene is not curved
        # Definition, march, shadow, occlusion and taps; or with the hit's
        # probes in one loop, definition, march and probes.
        probes = glsl.probes_for(export.standalone(scene).program if target == "shadertoy"
                                 else scene.program, shader)
        calls = (3 if probes else 4 + taps) + hessian
        assert text.count("sdc_dist(") == (calls if loops else 0), (target, path.stem)


# ------------------------------------------------------------ ES pitfalls

def test_es_pitfalls_are_caught_by_the_validation():
    scene = sdfc.load(SHOWCASE)
    code = sdfc.compile(scene, target="shadertoy")
    # Implicit int-to-float conversion: fine in desktop GLSL, an error in ES.
    broken = code.replace("void mainImage(out vec4 fragColor, in vec2 fragCoord) {",
                          "void mainImage(out vec4 fragColor, in vec2 fragCoord) {\n"
                          "    float sdc_k = 1;", 1)
    assert broken != code
    with pytest.raises(sdfc.ShaderError, match="cannot convert"):
        validate.validate(export.shadertoy_harness(broken), "frag")
    # A fragment shader without a default float precision is refused in ES:
    # the webgl2 header declares it.
    es = sdfc.compile(scene, target="webgl2")
    assert es.startswith("#version 300 es\nprecision highp float;\nprecision highp int;\n")
    bare = es.replace("precision highp float;\n", "", 1).replace("precision highp int;\n", "", 1)
    with pytest.raises(sdfc.ShaderError):
        validate.validate(bare, "frag")


def test_shadertoy_tracer_loops_have_constant_bounds():
    code = strip_comments(sdfc.compile(sdfc.load(SHOWCASE), target="shadertoy"))
    consts = set(re.findall(r"\bconst\s+int\s+(\w+)", code))
    tracer = code[code.index("void sdc_trace("):]
    loops = re.findall(r"for\s*\(\s*int\s+(\w+)\s*=[^;]*;([^;]*);", tracer)
    assert len(loops) >= 2
    for var, cond in loops:
        names = set(re.findall(r"[A-Za-z_]\w*", cond)) - {var}
        assert names <= consts, f"loop over {var} is bounded by non-constants {names - consts}"


@pytest.mark.parametrize("target", ["glsl", "webgl2", "shadertoy"])
def test_generated_identifiers_are_prefixed_and_not_reserved(target):
    scene = sdfc.Scene(sdfc.union(*[sdfc.torus(major_radius=0.4, minor_radius=0.1)
                                    .translate((x, 0, 0)) for x in (-1, 0, 1)],
                                  sdfc.sphere(radius=0.3, color=(1, 0, 0))))
    code = strip_comments(sdfc.compile(scene, target=target))
    depth = np.cumsum([{"{": 1, "}": -1, "(": 1, ")": -1}.get(ch, 0) for ch in code])
    for m in DECL_RE.finditer(code):
        name = m.group(1)
        assert name not in ES_RESERVED and "__" not in name and not name.startswith("gl_"), name
        if depth[m.start()] == 0:  # global scope (not a parameter): only sdfc's own names
            assert re.match(r"(sdc_|SDC_)", name) or name in ("main", "mainImage"), name
    # The scene's own code (built from the scene) names nothing but sdc_ values.
    for body in re.findall(r"vec4 sdc_(?:scene|node\d+)\(vec3 sdc_v0\) \{(.*?)\n\}", code, re.S):
        words = set(re.findall(r"(?<!\.)\b[A-Za-z_]\w*", body)) - {  # swizzles aside
            "vec2", "vec3", "vec4", "float", "return"}
        assert all(w.startswith("sdc_") for w in words), words


# ------------------------------------------------------------ Shadertoy code on the Mesa context

def render_shadertoy(code: str, size: tuple[int, int], mouse=(0.0, 0.0, 0.0, 0.0),
                     time: float = 0.0) -> np.ndarray:
    """(H, W, 3) float colour of Shadertoy code run inside the stand-in wrapper."""
    ctx = gl.context()
    prog = gl.program(glsl.vertex("webgl2"), export.shadertoy_harness(code))
    w, h = size
    values = {"iResolution": (float(w), float(h), 1.0), "iTime": time, "iMouse": mouse,
              "iFrame": 0}
    for name, value in values.items():
        if name in prog:
            prog[name].value = value
    tex = ctx.texture((w, h), 4, dtype="f4")
    fbo = ctx.framebuffer(color_attachments=[tex])
    vao = ctx.vertex_array(prog, [])
    try:
        fbo.use()
        ctx.viewport = (0, 0, w, h)
        vao.render(moderngl.TRIANGLES, vertices=3)
        rgba = np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32).reshape(h, w, 4)
    finally:
        vao.release()
        fbo.release()
        tex.release()
    return rgba[::-1, :, :3]


# The Shadertoy code inlines every number of the scene, a font's cells and a
# picture's or a mesh's grid among them, as one constant array; past a few
# thousand vec4s llvmpipe draws it for minutes (a 48^3 mesh grid: over ten),
# so the gallery's file-based scenes are checked by glslang above, not drawn.
DRAWN_DATA_LIMIT = 2000


@pytest.mark.parametrize("path", SCENES, ids=scene_ids(SCENES))
def test_shadertoy_code_renders_like_sdfc(gl_ready, path):
    scene = sdfc.load(path)
    inlined = export.standalone(scene).program.slots
    if inlined > DRAWN_DATA_LIMIT:
        pytest.skip(f"{inlined} vec4s of inlined data: too slow to draw on llvmpipe")
    own = scene.render(*SIZE)
    assert own["hit"].any(), "the scene shows nothing"
    got = render_shadertoy(sdfc.compile(scene, target="shadertoy"), SIZE)
    assert close_fraction(got, own["color"], 2 / 255) >= 0.99


@pytest.mark.parametrize("tracer", ["march", "enhanced", "segment"])
@pytest.mark.parametrize("name", ["blend", "plane", "twist"])
def test_shadertoy_code_keeps_the_tracer(gl_ready, name, tracer):
    # The tracer and its parameters are constants of the export.
    scene = sdfc.load(ROOT / "scenes" / f"{name}.json")
    opts = {"tracer": tracer, "max_steps": 1200} if tracer == "march" else {"tracer": tracer}
    scene = scene.replace(settings=scene.settings.replace(**opts))
    own = scene.render(*SIZE)
    got = render_shadertoy(sdfc.compile(scene, target="shadertoy"), SIZE)
    assert close_fraction(got, own["color"], 2 / 255) >= 0.99


def test_shadertoy_mouse_orbits_the_camera(gl_ready):
    scene = sdfc.load(SHOWCASE)
    code = sdfc.compile(scene, target="shadertoy")
    for name in ("limit", "turn", "tilt"):  # the orbit's numbers are Python's
        number = getattr(export, f"ORBIT_{name.upper()}")
        assert f"const float sdc_orbit_{name} = {glsl.value('float', number)};" in code
    w, h = SIZE
    home = scene.render(*SIZE)["color"]
    for fx, fy in ((0.5, 0.5), (0.7, 0.65), (0.2, 0.3)):
        mouse = (fx * w, fy * h, fx * w, fy * h)
        got = render_shadertoy(code, SIZE, mouse)
        camera = export.orbit_camera(scene.camera, 2 * math.pi * (fx - 0.5), math.pi * (fy - 0.5))
        want = scene.replace(camera=camera).render(*SIZE)["color"]
        assert close_fraction(got, want, 2 / 255) >= 0.99, (fx, fy)
        moved = 1 - close_fraction(got, home, 2 / 255)
        assert (moved < 0.01) if (fx, fy) == (0.5, 0.5) else (moved > 0.5), (fx, fy, moved)
    # Time does not move anything yet (no animated parameters).
    assert close_fraction(render_shadertoy(code, SIZE, time=3.5), home, 2 / 255) >= 0.99


def test_orbit_camera():
    cam = sdfc.Camera(eye=(3, 2, 4), target=(0, -0.5, 0), fov=50)
    same = export.orbit_camera(cam, 2 * math.pi, 0.0)
    np.testing.assert_allclose(same.eye, cam.eye, atol=1e-9)
    far = export.orbit_camera(cam, 0.7, 0.2, zoom=2.0)
    dist = np.linalg.norm(np.subtract(cam.eye, cam.target))
    assert np.linalg.norm(np.subtract(far.eye, far.target)) == pytest.approx(2 * dist)
    assert far.target == cam.target and far.fov == cam.fov
    top = export.orbit_camera(cam, 0.0, 10.0)
    elevation = math.asin((top.eye[1] - cam.target[1]) / dist)
    assert elevation == pytest.approx(1.55)


# ------------------------------------------------------------ the page in headless Chromium
#
# Chromium is driven over the DevTools protocol on a pipe (no network port):
# the test waits until the page says it has drawn, then takes the screenshot.
# (The one-shot --screenshot with --virtual-time-budget sometimes never
# returns on a loaded machine, a known problem of that mode.)

class Chromium:
    """Headless Chromium with one page, driven through --remote-debugging-pipe."""

    def __init__(self, profile: Path, *flags: str) -> None:
        exe = shutil.which("chromium") or shutil.which("chromium-browser")
        if exe is None:
            pytest.fail("chromium is not installed: ./bootstrap.sh installs it "
                        "(Debian/Ubuntu: apt-get install chromium)")
        to_child, self._out = os.pipe()
        self._in, from_child = os.pipe()

        def pipes_on_3_and_4() -> None:  # the protocol's fds in the child
            a, b = os.dup(to_child), os.dup(from_child)
            os.dup2(a, 3)
            os.dup2(b, 4)

        self.proc = subprocess.Popen(
            [exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "--remote-debugging-pipe",
             *flags, "about:blank"], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL, preexec_fn=pipes_on_3_and_4, close_fds=False,
            start_new_session=True)
        os.close(to_child)
        os.close(from_child)
        self._buf = b""
        self._id = 0
        self.session = None
        targets = self.call("Target.getTargets")["targetInfos"]
        page = next(t for t in targets if t["type"] == "page")
        self.session = self.call("Target.attachToTarget",
                                 {"targetId": page["targetId"], "flatten": True})["sessionId"]

    def call(self, method: str, params: dict | None = None, timeout: float = 60) -> dict:
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params or {}}
        if self.session:
            msg["sessionId"] = self.session
        os.write(self._out, json.dumps(msg).encode() + b"\0")
        end = time.monotonic() + timeout
        while True:
            while b"\0" not in self._buf:
                left = end - time.monotonic()
                ready = select.select([self._in], [], [], max(left, 0))[0] if left > 0 else []
                if not ready:
                    pytest.fail(f"chromium did not answer {method} within {timeout} s")
                chunk = os.read(self._in, 1 << 20)
                if not chunk:
                    pytest.fail(f"chromium exited during {method}")
                self._buf += chunk
            raw, self._buf = self._buf.split(b"\0", 1)
            reply = json.loads(raw)
            if reply.get("id") == self._id:
                assert "error" not in reply, f"{method}: {reply['error']}"
                return reply["result"]

    def evaluate(self, expression: str):
        result = self.call("Runtime.evaluate", {"expression": expression, "returnByValue": True})
        return result["result"].get("value")

    def resize(self, size: tuple[int, int]) -> None:
        self.call("Emulation.setDeviceMetricsOverride", {"width": size[0], "height": size[1],
                                                         "deviceScaleFactor": 1, "mobile": False})

    def frames(self) -> int:
        return int(self.evaluate("Number(document.body && document.body.dataset.sdcFrames"
                                 " || 0)") or 0)

    def wait(self, condition: str, timeout: float = 60) -> None:
        """Poll the JavaScript ``condition`` until it is true."""
        end = time.monotonic() + timeout
        while not self.evaluate(condition):
            if time.monotonic() > end:
                pytest.fail(f"the page never got to {condition!r}")
            time.sleep(0.05)

    def open(self, url: str, size: tuple[int, int]) -> None:
        """Load ``url`` in a viewport of ``size`` and wait until it drew or failed."""
        self.resize(size)
        self.call("Page.navigate", {"url": url})
        self.wait("document.readyState === 'complete' && document.body.dataset.sdcStatus"
                  " !== undefined")

    def after_frame(self, action) -> None:
        """Run ``action`` and wait for the frame it causes."""
        before = self.frames()
        action()
        self.wait(f"Number(document.body.dataset.sdcFrames) > {before}")

    def mouse(self, kind: str, x: float, y: float, **extra) -> None:
        self.call("Input.dispatchMouseEvent", {"type": kind, "x": x, "y": y, **extra})

    def screenshot(self) -> np.ndarray:
        data = self.call("Page.captureScreenshot", {"format": "png"})["data"]
        rgb = Image.open(io.BytesIO(base64.b64decode(data))).convert("RGB")
        return np.asarray(rgb, dtype=np.float32) / 255

    def error_text(self) -> str | None:
        return self.evaluate("(e => e.hidden ? null : e.textContent)"
                             "(document.getElementById('sdc-error'))")

    def close(self) -> None:
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        self.proc.wait()
        os.close(self._in)
        os.close(self._out)


@pytest.fixture(scope="module")
def chromium(tmp_path_factory):
    browser = Chromium(tmp_path_factory.mktemp("chromium"))
    yield browser
    browser.close()


def write_page(tmp_path: Path, name: str, text: str) -> str:
    path = tmp_path / name
    files.write_text(path, text)
    return path.as_uri()


def test_html_page_in_chromium_renders_like_sdfc(chromium, tmp_path):
    scene = sdfc.load(SHOWCASE)
    cam = scene.camera
    url = write_page(tmp_path, "showcase.html", sdfc.compile(scene, target="html"))
    chromium.open(url, SIZE)
    assert chromium.error_text() is None
    got = chromium.screenshot()
    assert got.shape == (SIZE[1], SIZE[0], 3)
    assert close_fraction(got, scene.render(*SIZE)["color"], 3 / 255) >= 0.98

    def expect(camera: sdfc.Camera, size: tuple[int, int]) -> None:
        got = chromium.screenshot()
        assert got.shape == (size[1], size[0], 3)
        want = scene.replace(camera=camera).render(*size)["color"]
        assert close_fraction(got, want, 3 / 255) >= 0.98

    # The window shrinks: the canvas follows.
    other = (80, 60)
    chromium.after_frame(lambda: chromium.resize(other))
    expect(cam, other)
    # Dragging turns the view: a drag across the height is 2 pi of yaw and pi of pitch.
    w, h = other

    def drag() -> None:
        chromium.mouse("mousePressed", 40, 30, button="left", buttons=1, clickCount=1)
        chromium.mouse("mouseMoved", 52, 24, button="left", buttons=1)
        chromium.mouse("mouseReleased", 52, 24, button="left", buttons=0, clickCount=1)

    chromium.after_frame(drag)
    yaw, pitch = -2 * math.pi * 12 / h, math.pi * -6 / h
    expect(export.orbit_camera(cam, yaw, pitch), other)
    # The wheel zooms out (positive deltaY) by exp(deltaY / 1000).
    chromium.after_frame(lambda: chromium.mouse("mouseWheel", 40, 30, deltaX=0, deltaY=200))
    expect(export.orbit_camera(cam, yaw, pitch, math.exp(0.2)), other)
    # A view given in the address replaces it.
    chromium.after_frame(lambda: chromium.evaluate(
        "window.location.hash = 'yaw=0.8&pitch=0.3&zoom=1.3'"))
    expect(export.orbit_camera(cam, 0.8, 0.3, 1.3), other)
    assert close_fraction(chromium.screenshot(), scene.render(*other)["color"], 3 / 255) < 0.5

    def double_click() -> None:
        for clicks in (1, 2):
            chromium.mouse("mousePressed", 40, 30, button="left", buttons=1, clickCount=clicks)
            chromium.mouse("mouseReleased", 40, 30, button="left", buttons=0,
                           clickCount=clicks)

    # A double-click goes back to the scene's own view.
    chromium.after_frame(double_click)
    expect(cam, other)
    # A still scene: an idle page draws nothing more.
    frames = chromium.frames()
    time.sleep(0.3)
    assert chromium.frames() == frames


SPIN = ROOT / "examples" / "spin.json"


def page_uniform(browser: Chromium, name: str) -> np.ndarray:
    return np.array(browser.evaluate(f"window.sdfcPage.uniform({name!r})"), np.float32)


def test_html_page_plays_an_animation(chromium, tmp_path):
    """The page of an animated scene file shows at each time the frame `sdfc
    render --frames` draws there: its uniforms are Python's for that frame."""
    out = tmp_path / "spin.html"
    res = run_cli("compile", SPIN, "--target", "html", "-o", out)  # validates the shaders
    assert res.returncode == 0, res.stderr
    assert "is animated" not in res.stderr
    anim = Animation.load(SPIN)
    table = anim.page_frames()
    assert len(table["frames"]) == anim.frame_count and table["fps"] == anim.fps
    assert {"sdc_p", "sdc_box_lo"} <= set(table["frames"][0]["uniforms"])
    page = out.read_text()
    assert export.html(anim.scene(0.0).frame, name="spin", animation=table) == page
    for stage, source in export.shaders(anim.scene(0.0), "html"):
        validate.validate(source, stage)
    with pytest.raises(sdfc.UsageError, match="inline"):  # its moving numbers baked in
        export.html(anim.scene(0.0).frame, inline=True, animation=table)
    url = out.as_uri()
    chromium.open(url + "#time=0", SIZE)
    assert chromium.error_text() is None
    # (the box of the segment tracer moves too, but this shader does not read it)
    names = ("sdc_p", "sdc_cam_pos", "sdc_cam_right", "sdc_cam_up", "sdc_cam_forward",
             "sdc_light_pos", "sdc_epsilon")
    for seconds in (0.3, 1.72, 2.95, 5.1, -0.5):
        index = export.frame_index(table, seconds)
        assert index == math.floor(seconds * anim.fps) % anim.frame_count  # the render's frame
        chromium.evaluate(f"window.location.hash = 'time={seconds}'")
        chromium.wait(f"document.body.dataset.sdcFrame === '{index}'")
        shape = json.dumps({"fps": table["fps"], "frames": [0] * len(table["frames"])})
        assert chromium.evaluate(f"window.sdfcPage.frameIndex({shape}, {seconds})") == index
        scene = anim.frame(index)
        want = frame_uniforms(scene.frame, scene.settings)
        for name in names:
            np.testing.assert_array_equal(page_uniform(chromium, name),
                                          np.asarray(want[name], np.float32).ravel(),
                                          err_msg=f"{name} at t={seconds}")
    # The picture of a held instant is the render of its frame.
    assert close_fraction(chromium.screenshot(), anim.frame(index).render(*SIZE)["color"],
                          3 / 255) >= 0.98
    # Without a time it plays: the frames shown move on by themselves.
    chromium.evaluate("window.location.hash = ''")
    seen = set()
    end = time.monotonic() + 60
    while len(seen) < 3 and time.monotonic() < end:
        seen.add(chromium.evaluate("document.body.dataset.sdcFrame"))
        time.sleep(0.05)
    assert len(seen) >= 3, seen


def test_page_orbit_is_pythons(chromium, tmp_path):
    """The orbit of shaders/common.js (both pages) against export.orbit_camera
    and Camera.basis on random cameras and views; its numbers are Python's."""
    scene = sdfc.Scene(sdfc.sphere(radius=1.0))
    chromium.open(write_page(tmp_path, "orbit.html", sdfc.compile(scene, target="html")), SIZE)
    rng = np.random.default_rng(17)
    cases = []
    while len(cases) < 200:
        target = rng.uniform(-2, 2, 3)
        eye = target + rng.normal(size=3) * rng.uniform(0.5, 4)
        up = rng.normal(size=3)
        offset = eye - target
        if abs(np.dot(up, offset)) > 0.99 * np.linalg.norm(up) * np.linalg.norm(offset):
            continue  # up along the view: no orbit axis
        view = {"yaw": rng.uniform(-7, 7), "pitch": rng.uniform(-4, 4),
                "zoom": rng.uniform(0.2, 3)}
        cases.append((sdfc.Camera(eye=tuple(eye), target=tuple(target), up=tuple(up),
                                  fov=rng.uniform(20, 90)), view))
    js = [{"eye": list(c.eye), "target": list(c.target), "up": list(c.up),
           "tan_half_fov": math.tan(math.radians(c.fov) / 2)} for c, _ in cases]
    got = chromium.evaluate(f"{json.dumps(js)}.map((c, i) => window.sdfcPage.orbit(c, "
                            f"{json.dumps([v for _, v in cases])}[i]))")
    for (camera, view), out in zip(cases, got, strict=True):
        moved = export.orbit_camera(camera, view["yaw"], view["pitch"], view["zoom"])
        right, up, forward = moved.basis()
        for key, want in (("sdc_cam_pos", moved.eye), ("sdc_cam_right", right),
                          ("sdc_cam_up", up), ("sdc_cam_forward", forward)):
            np.testing.assert_allclose(out[key], want, rtol=0, atol=1e-9, err_msg=key)
    common = export.common_script()
    numbers = json.loads(re.search(r"const ORBIT = (\{.*?\});", common).group(1))
    assert numbers == export.orbit_numbers()
    assert numbers["limit"] == export.ORBIT_LIMIT and numbers["turn"] == 2 * math.pi
    # Both pages carry the one script, and neither writes an orbit number itself.
    standalone = notebook.standalone_page(scene)
    for text in (sdfc.compile(scene, target="html"), standalone):
        assert common in text
        rest = text.replace(common, "")
        for needle in ("1.55", "Math.PI", "Math.exp", "function rotate", "1e-3"):
            assert needle not in rest, needle


def test_html_page_shows_compile_errors(chromium, tmp_path):
    scene = sdfc.Scene(sdfc.sphere(radius=1.0))
    good = sdfc.compile(scene, target="webgl2")
    broken = good.replace("void main() {", "void main() {\n    float sdc_broken = 1;", 1)
    assert broken != good
    chromium.open(write_page(tmp_path, "broken.html", export.html(scene, fragment=broken)), SIZE)
    text = chromium.error_text()
    assert text is not None, "the error box is still hidden"
    assert "the fragment shader did not compile" in text
    assert "ERROR" in text and "sdc_broken = 1;" in text  # the log and the offending line
    assert chromium.evaluate("document.body.dataset.sdcStatus") == "error"
    # The message is on the page, not only in the DOM.
    shot = chromium.screenshot()
    assert np.mean(np.all(shot > 0.95, axis=-1)) > 0.5, "the error box covers the page"


def test_html_page_without_webgl2_says_so(tmp_path):
    url = write_page(tmp_path, "sphere.html",
                     sdfc.compile(sdfc.Scene(sdfc.sphere(radius=1.0)), target="html"))
    browser = Chromium(tmp_path / "profile", "--disable-webgl2")
    try:
        browser.open(url, SIZE)
        text = browser.error_text()
        assert text is not None and "needs WebGL2" in text
    finally:
        browser.close()


def test_html_page_is_self_contained():
    scene = sdfc.load(SHOWCASE)
    page = sdfc.compile(scene, target="html")
    lowered = page.lower()
    for needle in ("http:", "https:", "<link", " src=", "import(", "fetch(", "xmlhttprequest",
                   "@import", "url("):
        assert needle not in lowered, needle
    assert page.count("<script") == 3
    assert sdfc.compile(scene, target="webgl2").strip() in page
    inline = export.html(scene, inline=True)
    assert not re.search(r"\bsdc_p\b", inline) and "uniform vec4 sdc_p[" in page
    for stage, source in export.shaders(scene, "html", inline=True):
        validate.validate(source, stage)


def test_readme_documents_every_tracer_input():
    page = (ROOT / "docs" / "exports.md").read_text()
    table = page[page.index("## Uniform interface of the generated shader"):]
    table = table[:table.index("\nOutputs:")]
    for type_, name, _ in glsl.trace_inputs():
        assert re.search(rf"`({type_} )?{name}(\[\])?`", table), name


# ------------------------------------------------------------ compact, readable code

def test_shared_subtrees_stay_functions_with_their_place():
    wheel = sdfc.torus(major_radius=0.4, minor_radius=0.1) | sdfc.sphere(radius=0.15)

    def car(n: int) -> sdfc.Scene:
        return sdfc.Scene(sdfc.union(*[wheel.translate((i, 0, 0)) for i in range(n)]))

    small, big = (sdfc.compile(car(n), target="shadertoy") for n in (3, 30))
    assert small.count("vec4 sdc_node0(vec3 sdc_v0)") == 1
    assert strip_comments(big).count("sdc_node0(") == 31
    assert strip_comments(big).count("sdc_node0_dist(") == 31  # the distance-only variant
    assert "// sdc_node0: union at /scene/children/0/children/0" in small
    assert "// sdc_scene: union at /scene" in small
    per_wheel = (len(big) - len(small)) / 27
    # A copy costs a call in the scene function and one in its distance-only
    # variant, not the subtree's code.
    assert per_wheel < 2 * 200, "a copy of the subtree costs a call, not its code"


@pytest.mark.parametrize("target", ["glsl", "shadertoy"])
def test_exports_hold_only_the_functions_they_call(target):
    for path in SCENES:
        code = strip_comments(sdfc.compile(sdfc.load(path), target=target))
        defined = re.findall(r"^\w+ (sdc_\w+)\(", code, re.M)
        assert defined, path.stem
        for name in set(defined):
            calls = len(re.findall(rf"\b{name}\(", code)) - defined.count(name)
            assert calls >= 1, f"{path.stem}: {name} is defined but never called"


# ------------------------------------------------------------ API and command line

def test_api_targets():
    scene = sdfc.load(SHOWCASE)
    for target in export.TARGETS:
        assert sdfc.compile(scene, target=target) == scene.compile(target)
    assert sdfc.compile(scene) == scene.compile("glsl")
    with pytest.raises(sdfc.UsageError, match="unknown target"):
        sdfc.compile(scene, target="metal")


@pytest.mark.parametrize("target", ["shadertoy", "html"])
def test_cli_compile_writes_the_export(tmp_path, target):
    out = tmp_path / f"showcase.{target}"
    res = run_cli("compile", SHOWCASE, "--target", target, "-o", out)
    assert res.returncode == 0, res.stderr
    assert out.read_text() == export.compile(sdfc.load(SHOWCASE), target, name="showcase")
    res = run_cli("compile", SHOWCASE, "--target", target, "--vertex", "-o", tmp_path / "v")
    assert res.returncode == 2 and "--vertex" in res.stderr
    assert not (tmp_path / "v").exists()
    assert [p.name for p in tmp_path.iterdir()] == [out.name]


def test_cli_compile_of_an_animated_scene_exports_its_first_instant(tmp_path):
    spin = ROOT / "examples" / "spin.json"
    out = tmp_path / "spin.glsl"
    res = run_cli("compile", spin, "--target", "shadertoy", "-o", out)
    assert res.returncode == 0, res.stderr
    assert "is animated" in res.stderr and "t = 0" in res.stderr
    from sdfc.scene import Animation

    assert out.read_text() == export.compile(Animation.load(spin).scene(0.0), "shadertoy",
                                             name="spin")


def test_browser_targets_write_the_taps_out_for_straight_line_scenes():
    """The taps are six calls in webgl2 and Shadertoy where the scene function is
    straight-line code; a loop in it (fBm noise, an acceleration grid) or a
    desktop target keeps the loop of taps."""
    showcase = sdfc.load(SHOWCASE).program
    rock = sdfc.load(ROOT / "scenes" / "noisy_rock.json").program
    grid = sdfc.Scene(sdfc.union(*[sdfc.sphere(radius=0.1).translate((0.3 * k, 0, 0))
                                   for k in range(30)]))
    grid = grid.replace(settings=grid.settings.replace(accel="grid")).program
    assert not glsl.has_loops(showcase) and glsl.has_loops(rock) and glsl.has_loops(grid)
    assert glsl.taps_written_out(showcase, "webgl2")
    assert glsl.taps_written_out(showcase, "shadertoy")
    assert not glsl.taps_written_out(showcase, "glsl")
    assert not glsl.taps_written_out(rock, "shadertoy")
    assert not glsl.taps_written_out(grid, "webgl2")


@pytest.mark.parametrize("target", export.TARGETS)
def test_long_scenes_are_shaded_at_the_hit_in_one_loop_of_probes(target):
    """On the desktop target, a scene function of glsl.PROBE_SIZE or more (the
    noisy rock, not the showcase) has the hit's normal taps, shadow rays and
    occlusion samples evaluated in one loop over probes with one call of the
    scene: two copies of sdc_dist in all, the march's and the probes'.  The
    browser's targets keep a loop per phase and write a call per light, the
    same sum in the same order."""
    shader = "webgl2" if target == "html" else target
    for name, long in (("showcase", False), ("noisy_rock", True)):
        scene = sdfc.load(ROOT / "scenes" / f"{name}.json")
        assert len(scene.lights) == 2
        assert (glsl.scene_size(scene.program) >= glsl.PROBE_SIZE) == long
        text = preprocessed(dict(export.shaders(scene, target))["frag"])
        calls = [int(k) for k in re.findall(r"lit \+= sdc_lit_by\((\d+),", text)]
        looped = "for(int k = 0;k < SDC_LIGHTS;k ++)lit += sdc_lit_by(k," in text
        dist_calls = len(re.findall(r"[^\w]sdc_dist\(", text)) - 1  # less its definition
        probes = "for(int p = 0;p < SDC_LIGHTS + 2;p ++)" in text
        if long and shader in glsl.PROBE_TARGETS:
            assert (probes, calls, looped, dist_calls) == (True, [], False, 2), (target, name)
        elif shader in glsl.WRITTEN_OUT_LIGHTS:
            assert (probes, calls, looped) == (False, [0, 1], False), (target, name)
        else:
            assert (probes, calls, looped) == (False, [], True), (target, name)
        if not probes:
            assert dist_calls > 2, (target, name)
