"""Exports of a scene for use outside sdfc.

Targets of ``compile`` (and of ``sdfc compile --target``):

- ``glsl``: desktop ``#version 330 core`` fragment shader; its inputs are the
  uniforms of ``glsl.TRACE_UNIFORMS`` (values: ``interface.frame_uniforms``),
  drawn with the vertex shader of ``glsl.vertex``.
- ``webgl2``: the same as GLSL ES 3.00.
- ``shadertoy``: the text of a Shadertoy Image tab.  Every parameter is a
  constant; the only inputs are Shadertoy's iResolution, iTime and iMouse;
  the mouse orbits the camera about the scene's target.
- ``html``: one self-contained page running the ``webgl2`` shader on a WebGL2
  canvas, with mouse orbit, wheel zoom, resizing and a frame loop; given an
  animation's table (``animation_table``, ``sdfc.scene.Animation.page_frames``)
  it plays the animation.

All targets share the tracer of ``shaders/trace.frag``, so they draw the same
picture as ``Scene.render``.  ``shaders`` gives the complete shaders a target
contains (the Shadertoy text inside a stand-in for Shadertoy's own wrapper), to
validate or to run them.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Sequence
from functools import lru_cache
from typing import Any

import numpy as np

from ..compiler.interface import Frame, frame_modes, frame_uniforms
from ..compiler.lower import lower
from ..core import lazy
from ..core.errors import UsageError
from ..core.nodes import Node
from ..frontend.settings import Camera
from . import codegen as glsl

html_text = lazy.module("html")  # the page target's escaping
base64 = lazy.module("base64")  # the page target's table

TARGETS = ("glsl", "webgl2", "shadertoy", "html")

TARGET_HELP = {
    "glsl": "desktop GLSL 3.30 fragment shader with sdfc's uniform interface",
    "webgl2": "GLSL ES 3.00 fragment shader with sdfc's uniform interface",
    "shadertoy": "paste-ready code for Shadertoy's Image tab, every number baked in",
    "html": "self-contained web page with a WebGL2 canvas (mouse orbit, wheel zoom; plays "
            "animations)",
}

# What Shadertoy puts around the code of an Image tab, as far as a shader can
# tell: GLSL ES 3.00, default precisions, its inputs as uniforms and a main()
# that calls mainImage().  Used to validate and run the export here.
SHADERTOY_PROLOGUE = """#version 300 es
precision highp float;
precision highp int;
precision mediump sampler3D;
#define HW_PERFORMANCE 1
uniform vec3 iResolution;
uniform float iTime;
uniform float iTimeDelta;
uniform float iFrameRate;
uniform int iFrame;
uniform float iChannelTime[4];
uniform vec3 iChannelResolution[4];
uniform vec4 iMouse;
uniform vec4 iDate;
uniform float iSampleRate;
uniform sampler2D iChannel0;
uniform sampler2D iChannel1;
uniform sampler2D iChannel2;
uniform sampler2D iChannel3;
out vec4 sdc_image;
"""

SHADERTOY_EPILOGUE = """
void main() {
    vec4 color = vec4(0.0, 0.0, 0.0, 1.0);
    mainImage(color, gl_FragCoord.xy);
    sdc_image = vec4(color.rgb, 1.0);
}
"""

# The orbit of the pages and of the Shadertoy export, declared once: the
# pages' JavaScript (shaders/common.js) and the Shadertoy code get these.
ORBIT_LIMIT = 1.55  # radians: the eye stays within this of the horizon
ORBIT_TURN = 2 * math.pi  # yaw of a drag across the view's height (Shadertoy: its width)
ORBIT_TILT = math.pi  # pitch of a drag across the view's height
ZOOM_RATE = 0.001  # the wheel: the distance times exp(ZOOM_RATE * deltaY)
ZOOM_RANGE = (1e-3, 1e3)  # the page's zoom factor stays in this range

# The uniforms a page sets itself (window size, orbit camera).
PAGE_UNIFORMS = frozenset({"sdc_resolution", "sdc_cam_pos", "sdc_cam_right", "sdc_cam_up",
                           "sdc_cam_forward"})
# An animation longer than this is played from every k-th frame: a page
# carries the uniforms of every frame it plays.
PAGE_FRAMES = 240

_UNSAFE_IN_COMMENT = re.compile(r"[^ -\[\]-~]")  # printable ASCII but the backslash
_PLACEHOLDER = re.compile(r"@SDC_[A-Z_]+@")


def comment_text(text: object, limit: int = 120) -> str:
    """``text`` reduced to what can go in a ``//`` comment of generated code (or
    a page's title): printable ASCII only, one line, no backslash (which would
    continue the comment on the next line), at most ``limit`` characters; every
    other character becomes ``?``.  Every string of the user's that reaches an
    export goes through it."""
    out = _UNSAFE_IN_COMMENT.sub("?", str(text))
    return out if len(out) <= limit else out[: limit - 3] + "..."


# Most shared subtrees lowered again to find where in the scene file each
# function's node is (comments only): keeps exports of huge scenes fast.
_PATH_BUDGET = 20000


def compile(scene: Frame, target: str = "glsl", inline: bool = False,  # noqa: A001
            name: str | None = None) -> str:
    """The text of ``scene`` for ``target`` (one of ``TARGETS``).

    ``inline=True`` bakes the scene's numbers into the ``glsl``, ``webgl2`` and
    ``html`` shaders as constants (a ``shadertoy`` export always has them
    baked); ``name`` (for example the scene file's name) titles the
    ``shadertoy`` and ``html`` exports."""
    if target in glsl.TARGETS:
        if inline:  # a shader with its numbers baked in stands alone
            scene = standalone(scene)
        return glsl.fragment(scene.program, len(scene.lights), frame_modes(scene.settings),
                             target, inline, function_notes(scene))
    if target == "shadertoy":
        return shadertoy(scene, name)
    if target == "html":
        return html(scene, inline=inline, name=name)
    raise UsageError(f"unknown target {target!r}; expected one of {', '.join(TARGETS)}")


def standalone(scene: Frame) -> Frame:
    """``scene`` compiled without acceleration tables (textures), for exports
    that must stand alone."""
    if scene.settings.accel == "inline":
        return scene
    return scene.replace(settings=scene.settings.replace(accel="inline"))


def shadertoy(scene: Frame, name: str | None = None) -> str:
    """Code for Shadertoy's Image tab: ``mainImage`` tracing ``scene``, with the
    camera, lights, background, render settings and the scene's numbers as
    constants.  iMouse zero gives exactly the scene's camera."""
    scene = standalone(scene)
    u = frame_uniforms(scene, scene.settings)
    right, up, forward = (u["sdc_cam_right"], u["sdc_cam_up"], u["sdc_cam_forward"])
    constants = dict(u)
    constants.update({
        "sdc_home_eye": u["sdc_cam_pos"],
        "sdc_home_target": np.asarray(scene.camera.target, np.float32),
        "sdc_home_up": np.asarray(scene.camera.up, np.float32),
        "sdc_home_right": right, "sdc_home_cam_up": up, "sdc_home_forward": forward,
        "sdc_tan_half_fov": np.float32(math.tan(math.radians(scene.camera.fov) / 2)),
        "sdc_orbit_limit": ORBIT_LIMIT, "sdc_orbit_turn": ORBIT_TURN,
        "sdc_orbit_tilt": ORBIT_TILT,
    })
    for key, val in constants.items():  # through float32, as the uniforms would be
        if isinstance(val, np.ndarray | np.floating):
            constants[key] = np.asarray(val, np.float32).astype(np.float64)
    title = f"{comment_text(name)}: " if name else ""
    preamble = (
        f"// {title}a signed distance field traced by sdfc, for Shadertoy's Image tab.\n"
        "// Paste all of it over the Image tab's code.  The mouse position orbits the\n"
        "// camera about the scene's target (centre of the view: the scene's camera).\n"
        f"// Field: Lipschitz bound {scene.lipschitz:g}, "
        f"{'exact distance' if scene.exact else 'a bound of the distance'}; "
        f"{len(scene.program.functions)} function(s).\n")
    return glsl.shadertoy(scene.program, len(scene.lights), constants,
                          function_notes(scene), preamble)


def shadertoy_harness(source: str) -> str:
    """``source`` (Shadertoy Image-tab code) inside a stand-in for the wrapper
    Shadertoy adds: a complete GLSL ES 3.00 fragment shader with one output."""
    return SHADERTOY_PROLOGUE + "\n" + source + SHADERTOY_EPILOGUE


def html(scene: Frame, inline: bool = False, name: str | None = None,
         fragment: str | None = None, animation: dict[str, Any] | None = None) -> str:
    """One self-contained HTML page drawing ``scene`` with WebGL2.

    ``fragment`` replaces the page's fragment shader (default: the scene's
    ``webgl2`` shader); the page shows the compiler's log if it fails.  A
    scene with acceleration grids carries their table in the page (base64
    float32), unless ``inline`` writes every child out.  ``animation`` (an
    ``animation_table`` of the frames of ``scene``'s animation) makes the
    page play it in a loop."""
    if inline:
        scene = standalone(scene)
    fragment = compile(scene, "webgl2", inline) if fragment is None else fragment
    vertex = glsl.vertex("webgl2")
    u = frame_uniforms(scene, scene.settings)
    dynamic = set(PAGE_UNIFORMS)
    if inline:
        dynamic.add("sdc_p")
        if animation and any("sdc_p" in f["uniforms"] for f in animation["frames"]):
            raise UsageError("an animation that moves the scene's numbers cannot play with "
                             "them baked in (inline): export it without --inline")
    config = {
        "uniforms": {k: json_value(v) for k, v in u.items() if k not in dynamic},
        "camera": page_camera(scene, u),
        "animation": animation,
    }
    if scene.program.table is not None:
        rows, width, _ = scene.program.table.shape
        config["table"] = {"width": width, "rows": rows, "data": base64.b64encode(
            scene.program.table.astype("<f4").tobytes()).decode("ascii")}
    for label, text in (("vertex", vertex), ("fragment", fragment)):
        if "</" in text:
            raise UsageError(f"the {label} shader cannot go in a page: it contains '</'")
    title = f"{comment_text(name)} (sdfc)" if name else "sdfc scene"
    return fill(glsl.shader_file("page.html"), {
        "@SDC_TITLE@": html_text.escape(title), "@SDC_VERTEX@": vertex.strip(),
        "@SDC_FRAGMENT@": fragment.strip(), "@SDC_COMMON_JS@": common_script(),
        "@SDC_CONFIG@": json.dumps(config, separators=(",", ":"), allow_nan=False)})


def fill(template: str, values: dict[str, str]) -> str:
    """``template`` with each ``@SDC_NAME@`` in ``values`` replaced, in one
    pass (so a value holding a placeholder's name stays as it is)."""
    return _PLACEHOLDER.sub(lambda m: values.get(m.group(0), m.group(0)), template)


def orbit_numbers() -> dict[str, float]:
    """The orbit's numbers as shaders/common.js reads them (its ``ORBIT``)."""
    return {"limit": ORBIT_LIMIT, "turn": ORBIT_TURN, "tilt": ORBIT_TILT,
            "zoom_rate": ZOOM_RATE, "zoom_min": ZOOM_RANGE[0], "zoom_max": ZOOM_RANGE[1]}


def common_script() -> str:
    """The JavaScript both pages share (shaders/common.js: the orbit camera
    and the frame an animation shows), its numbers filled in from here."""
    return fill(glsl.shader_file("common.js"),
                {"@SDC_ORBIT@": json.dumps(orbit_numbers())}).rstrip("\n")


def page_camera(scene: Frame, u: dict[str, Any]) -> dict[str, Any]:
    """The camera of ``scene`` as a page orbits it: eye, target and up, the
    camera uniforms ``u`` (``frame_uniforms``) hold for it, tan(fov / 2)."""
    cam = scene.camera
    return {"eye": json_value(u["sdc_cam_pos"]), "target": json_value(cam.target),
            "up": json_value(cam.up), "right": json_value(u["sdc_cam_right"]),
            "cam_up": json_value(u["sdc_cam_up"]), "forward": json_value(u["sdc_cam_forward"]),
            "tan_half_fov": math.tan(math.radians(cam.fov) / 2)}


def animation_table(rows: Sequence[tuple[float, Frame]], fps: float,
                    duration: float) -> dict[str, Any]:
    """What a page plays: ``rows`` (time, frame) of an animation whose frames
    all compile to the same code, shown ``fps`` a second in a loop (see
    ``frame_index``).  Each frame carries the uniforms that move during the
    animation and its camera (``page_camera``)."""
    if not rows:
        raise ValueError("an animation table needs at least one frame")
    values = [(t, frame, frame_uniforms(frame, frame.settings)) for t, frame in rows]
    first = values[0][2]
    moving = sorted(k for k in first if k not in PAGE_UNIFORMS
                    and any(not np.array_equal(np.asarray(u[k]), np.asarray(first[k]))
                            for _, _, u in values))
    return {"fps": float(fps), "duration": float(duration),
            "frames": [{"time": float(t), "uniforms": {k: json_value(u[k]) for k in moving},
                        "camera": page_camera(frame, u)} for t, frame, u in values]}


def frame_index(table: dict[str, Any], seconds: float) -> int:
    """The index in ``table["frames"]`` a page shows ``seconds`` after the
    animation started (``frameIndex`` of shaders/common.js): each frame for
    1 / fps seconds, in a loop; a frame's own time shows it despite rounding."""
    return math.floor(seconds * table["fps"] + 1e-6) % len(table["frames"])


def shaders(scene: Frame, target: str, inline: bool = False) -> list[tuple[str, str]]:
    """(stage, source) of each complete shader that ``target``'s export holds
    (``frag`` or ``vert``), ready for glslangValidator or a GL driver; the
    Shadertoy code comes inside ``shadertoy_harness``."""
    if target in glsl.TARGETS:
        return [("frag", compile(scene, target, inline)), ("vert", glsl.vertex(target))]
    if target == "shadertoy":
        return [("frag", shadertoy_harness(shadertoy(scene))), ("vert", glsl.vertex("webgl2"))]
    if target == "html":
        return [("frag", compile(scene, "webgl2", inline)), ("vert", glsl.vertex("webgl2"))]
    raise UsageError(f"unknown target {target!r}; expected one of {', '.join(TARGETS)}")


def orbit_camera(camera: Camera, yaw: float, pitch: float, zoom: float = 1.0) -> Camera:
    """``camera`` turned ``yaw`` radians about its up vector around its target,
    tilted ``pitch`` radians up (the elevation stays within ``ORBIT_LIMIT``,
    about 89 degrees, of the horizon) and moved to ``zoom`` times its distance: the orbit of the
    ``shadertoy`` and ``html`` exports."""
    target = np.asarray(camera.target, np.float64)
    up = np.asarray(camera.up, np.float64)
    up = up / np.linalg.norm(up)
    offset = np.asarray(camera.eye, np.float64) - target
    elevation = math.asin(min(max(float(offset @ up) / float(np.linalg.norm(offset)), -1.0),
                              1.0))
    tilt = min(max(elevation + pitch, min(-ORBIT_LIMIT, elevation)),
               max(ORBIT_LIMIT, elevation)) - elevation
    axis = np.cross(offset, up)
    offset = _rotate(offset, axis / np.linalg.norm(axis), tilt)
    offset = _rotate(offset, up, yaw)
    eye = target + offset * zoom
    return Camera(eye=tuple(float(x) for x in eye), target=camera.target, up=camera.up,
                  fov=camera.fov)


def _rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    c = math.cos(angle)
    return v * c + np.cross(axis, v) * math.sin(angle) + axis * (float(axis @ v) * (1 - c))


def function_notes(scene: Frame) -> dict[str, str]:
    """Function name -> where its node is in the scene file (a JSON pointer such
    as ``/scene/children/2``), appended to the comment above each function."""
    paths = _shared_paths(scene.root)
    out = {"sdc_scene": " at /scene"}
    for fn in scene.program.functions[:-1]:
        if fn.digest in paths:
            out[fn.name] = (f" at {comment_text(paths[fn.digest])} (a subtree used in several "
                            "places)")
    return out


@lru_cache(maxsize=64)
def _shared_paths(root: Node) -> dict[bytes, str]:
    """Digest of a lowered node -> JSON pointer of the first tree node that
    lowers to it, for the subtrees used more than once."""
    first: dict[bytes, str] = {}
    refs: dict[bytes, int] = {}
    order: list[Node] = []
    stack: list[tuple[Node, str]] = [(root, "/scene")]
    while stack:  # pre-order, children in order, each distinct subtree once
        node, path = stack.pop()
        if node.digest in first:
            continue
        first[node.digest] = path
        order.append(node)
        for i in range(len(node.children) - 1, -1, -1):
            child = node.children[i]
            refs[child.digest] = refs.get(child.digest, 0) + 1
            stack.append((child, f"{path}/children/{i}"))
    out: dict[bytes, str] = {}
    budget = _PATH_BUDGET
    for node in order[1:]:
        if refs.get(node.digest, 0) < 2:
            continue
        budget -= node.count
        if budget < 0:
            break
        out.setdefault(lower(node).root.digest, first[node.digest])
    return out


def json_value(x: object) -> object:
    """Numbers as float32 holds them (what the uniforms receive), integers
    (and booleans) as integers: the JSON a page sets its uniforms from."""
    if isinstance(x, bool | int | np.integer):
        return int(x)
    arr = np.asarray(x, np.float32).astype(np.float64)
    return arr.tolist() if arr.ndim else float(arr)
