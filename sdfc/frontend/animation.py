"""Animated scene files: keyframed numbers and camera paths, evaluated at a time.

A pure pre-pass in front of the loader: ``at(data, time)`` turns the parsed JSON
of an animated scene file into the plain scene dict of that instant, which
``sdfc.load`` then validates exactly as it validates any other scene.  Only
numbers change from one instant to the next, so every frame of an animation
compiles to the same GLSL (one compile for the whole sequence).

Forms accepted in place of any number or vector of a scene file (node
parameters, ``color``, camera, lights, background, render fields):

- a bare list of keys ``[[time, value], ...]`` (linear interpolation);
- an object ``{"keys": [[time, value], ...], "interpolation": "smooth",
  "loop": true}``;
- for a vector, either whole-vector keys (``[[0, [0, 0, 0]], [2, [1, 0, 0]]]``)
  or a vector whose components are numbers or animated numbers
  (``[0, {"keys": [[0, 0], [1, 2]]}, 0]``).

Times are in seconds.  Before the first key the first value holds, after the
last key the last value (``loop`` repeats the keys instead).  A camera may
follow a named path (``"camera": {"path": {"type": "orbit", "period": 5}}``),
and the top-level ``"animation": {"duration": 5, "fps": 24}`` says which
frames the animation has.
"""

from __future__ import annotations

import bisect
import contextlib
import math
import os
from typing import Any

from msgspec import Struct

from ..core import assets, files, ops
from ..core.errors import SceneError, UsageError
from ..core.errors import escape as _escape
from ..core.nodes import Node
from ..core.params import Param, finite_number
from . import sceneio
from .settings import (
    ANIMATION_FIELDS,
    DEFAULT_FPS,
    Background,
    Camera,
    Light,
    RenderSettings,
    check_block,
    check_fields,
)

INTERPOLATIONS = ("linear", "smooth", "spline", "step")
INTERPOLATION_DOC = {
    "linear": "straight lines between keys",
    "smooth": "ease in and out of every key (smoothstep): never overshoots, stops at each key",
    "spline": "a cubic through the keys with continuous velocity (Catmull-Rom slopes); "
              "may overshoot",
    "step": "holds each key's value until the next key",
}
KEY_FIELDS = ("keys", "interpolation", "loop")
PATH_TYPES = ("orbit", "turntable")
PATH_DOC = {
    "orbit": "the eye (and up) turn about the axis through the target; scene and lights stay",
    "turntable": "the scene turns about the axis through the target in front of a fixed "
                 "camera and fixed lights",
}
PATH_FIELDS = (
    Param("type", "enum", "the kind of path: " + "; ".join(f"{k}: {v}" for k, v in
                                                           PATH_DOC.items()),
          choices=PATH_TYPES),
    Param("period", "float", "seconds per full turn, negative to turn the other way "
          "(default: the animation's duration)", None),
    Param("axis", "vec3", "axis of the turn, through the camera target", (0.0, 1.0, 0.0),
          nonzero=True),
    Param("phase", "float", "angle in degrees at time 0", 0.0),
)

# Where a turntable puts the scene's root node (under translate, rotate, translate).
_WRAPPED = "/scene/children/0/children/0/children/0"
# Containers whose fields are numbers that may be animated, and their field table.
_RECORDS = ("camera", "background", "render")


class Track(Struct, frozen=True):
    """One animated value: where it lives in the scene dict and its keys."""

    where: tuple[str | int, ...]
    pointer: str
    times: tuple[float, ...]
    values: tuple[tuple[float, ...], ...]
    vector: bool
    interpolation: str = "linear"
    loop: bool = False
    integer: bool = False

    def value(self, time: float) -> float | int | list[float]:
        """The value at ``time`` (seconds)."""
        out = _interpolate(self.times, self.values, self.interpolation, self.loop, time)
        if self.integer:
            out = tuple(float(round(v)) for v in out)
        if self.vector:
            return list(out)
        return int(out[0]) if self.integer else out[0]


class CameraPath(Struct, frozen=True):
    """A named camera path: ``orbit`` or ``turntable`` about ``axis`` through the target."""

    type: str
    period: float
    axis: tuple[float, float, float]
    phase: float

    def angle(self, time: float) -> float:
        """Degrees turned at ``time``, in [0, 360)."""
        return (self.phase + 360.0 * time / self.period) % 360.0


class Timeline:
    """A scene file's data with its animated values found and checked once.

    ``at(time)`` gives the plain scene dict of an instant; ``frames`` are the
    frame numbers the animation has and ``time_of(frame)`` the time of one.
    ``sdfc.scene.Animation`` adds the validated ``Scene`` of an instant.
    """

    def __init__(self, data: dict, source: str = "<dict>",
                 folder: str | os.PathLike | None = None) -> None:
        try:
            sceneio.check_top(data)  # before any value is read (and quoted)
        except SceneError as exc:
            raise exc.with_source(source) from None
        self.data = data
        self.source = source
        self.folder = folder  # the scene file's: the files its nodes name resolve there
        try:
            self.tracks = tuple(_find_tracks(data))
            block = check_block(data.get("animation", {}), "/animation")
            self.path = _camera_path(data.get("camera"), block.get("duration"))
        except SceneError as exc:
            raise exc.with_source(source) from None
        self.fps = float(block.get("fps", DEFAULT_FPS))
        duration = block.get("duration")
        if duration is None:
            ends = [t.times[-1] for t in self.tracks]
            if self.path is not None:
                ends.append(abs(self.path.period))
            duration = max(ends, default=0.0)
        self.duration = float(duration)

    @classmethod
    def load(cls, path: str | os.PathLike) -> Timeline:
        """Read a scene file (animated or not)."""
        name = str(path)
        return cls(sceneio.parse(files.read_text(path), name), name,
                   os.path.dirname(os.path.abspath(path)))

    def files(self) -> contextlib.AbstractContextManager:
        """The context in which the files the scene's nodes name are resolved: its
        file's folder (see sdfc.core.assets), or the working folder."""
        return assets.scene_folder(self.folder) if self.folder is not None else \
            contextlib.nullcontext()

    @property
    def animated(self) -> bool:
        """True if anything changes with time."""
        return bool(self.tracks) or self.path is not None

    @property
    def frame_count(self) -> int:
        """Frames in [0, duration): ``round(duration * fps)``, at least 1."""
        return max(1, round(self.duration * self.fps))

    @property
    def frames(self) -> range:
        """Every frame number of the animation (``range(0, frame_count)``)."""
        return range(self.frame_count)

    def time_of(self, frame: int) -> float:
        """Time in seconds of ``frame``."""
        return frame / self.fps

    def at(self, time: float) -> dict:
        """The plain scene dict at ``time`` seconds (the input is not modified)."""
        if not math.isfinite(time):
            raise UsageError(f"time must be a finite number of seconds, got {time!r}")
        out = dict(self.data)
        out.pop("animation", None)
        copies: dict[tuple, Any] = {}
        for track in self.tracks:
            _assign(out, track.where, track.value(time), copies)
        if self.path is None:
            return out
        camera = dict(out.get("camera", {}))
        camera.pop("path", None)
        try:
            out.update(_follow(self.path, camera, out.get("scene"), time))
        except SceneError as exc:
            raise exc.with_source(self.source) from None
        return out

    def animated_nodes(self, root: Node) -> frozenset[bytes]:
        """Digests of the nodes of ``root`` (the scene tree at any time) whose
        numbers change over time: the compiler folds no constant of theirs, so
        that every frame compiles to the same program (see sdfc/compiler/fold.py)."""
        out: set[bytes] = set()
        top = root
        if self.path is not None and self.path.type == "turntable":
            # The wrapper turns (and follows the camera's target): held, all three.
            out.update((root.digest, root.children[0].digest,
                        root.children[0].children[0].digest))
            top = root.children[0].children[0].children[0]
        for track in self.tracks:
            if track.where[0] != "scene":
                continue
            node, rest = top, track.where[1:]
            while len(rest) > 2 and rest[0] == "children":
                node, rest = node.children[rest[1]], rest[2:]
            out.add(node.digest)
        return frozenset(out)

    def where(self, time: float) -> str:
        """How errors name the scene at ``time``: the file, and the time if animated."""
        return self.source if not self.animated else f"{self.source} at t={time:g} s"

    def renamed(self, exc: SceneError, time: float) -> SceneError:
        """``exc``, raised by the scene at ``time``, naming the file and the time,
        and the node as the file has it."""
        path = exc.path
        if self.path is not None and self.path.type == "turntable":
            # Name the node as the file has it, not under the turntable's wrapper.
            if path == _WRAPPED or path.startswith(_WRAPPED + "/"):
                path = "/scene" + path[len(_WRAPPED):]
        return exc.moved(path, self.where(time))


def at(data: dict, time: float, source: str = "<dict>") -> dict:
    """The plain scene dict of the (possibly animated) scene ``data`` at ``time``."""
    return Timeline(data, source).at(time)


# ------------------------------------------------------------------ finding tracks
def _find_tracks(data: dict):
    """Every animated value of the scene dict, with its kind from the tables."""
    tables = {"camera": Camera.FIELDS, "background": Background.FIELDS,
              "render": RenderSettings.FIELDS}
    for name in _RECORDS:
        record = data.get(name)
        if isinstance(record, dict):
            kinds = {p.name: p for p in tables[name]}
            for key, value in record.items():
                if key == "path" and name == "camera":
                    continue
                yield from _tracks_of(value, (name, key), kinds.get(key))
    lights = data.get("lights")
    if isinstance(lights, list):
        kinds = {p.name: p for p in Light.FIELDS}
        for i, light in enumerate(lights):
            if isinstance(light, dict):
                for key, value in light.items():
                    yield from _tracks_of(value, ("lights", i, key), kinds.get(key))
    yield from _node_tracks(data.get("scene"))


def _node_tracks(root: Any):
    """Animated parameters of a node tree (iterative: trees may be 1,000 deep)."""
    stack: list[tuple[Any, tuple]] = [(root, ("scene",))]
    while stack:
        node, where = stack.pop()
        if not isinstance(node, dict):
            continue
        try:
            params = ops.get(node.get("op")).param_index
        except (KeyError, TypeError):  # an unknown or malformed op: the loader reports it
            params = {}
        for key, value in node.items():
            if key == "color":
                yield from _tracks_of(value, where + (key,), ops.COLOR)
            elif key not in sceneio.NODE_KEYS:
                yield from _tracks_of(value, where + (key,), params.get(key))
        children = node.get("children")
        if isinstance(children, list):
            for i in reversed(range(len(children))):
                stack.append((children[i], where + ("children", i)))


# Parameter kinds that hold a list of numbers or vectors: their nested lists
# are values, not keyframes.
LIST_KINDS = ("floats", "vec2s", "vec3s")


def _is_keys(value: Any) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, list) for v in value)


def _tracks_of(value: Any, where: tuple, param: Param | None):
    """Tracks of one field's value: none if it is a plain value, or if the field
    is unknown (the loader then names it and its near miss, whatever its value)."""
    if param is None:
        return
    kind = param.kind
    integer = kind == "int"
    if kind in LIST_KINDS:  # lists of numbers (a polyline's points) are not animated
        return
    if isinstance(value, dict) or _is_keys(value):
        if kind == "enum":
            raise SceneError(_pointer(where), f"{param.expected()} (choices are not animated)",
                             value)
        yield _track(value, where, vector=None, integer=integer)
    elif isinstance(value, list) and any(isinstance(v, (dict, list)) for v in value):
        width = param.width if param.width > 1 else 3
        if len(value) != width:
            raise SceneError(_pointer(where), f"an array of {width} numbers, each a number or "
                             "animated", value)
        for i, component in enumerate(value):
            if isinstance(component, (dict, list)):
                yield _track(component, where + (i,), vector=False, integer=integer)


def _track(value: Any, where: tuple, vector: bool | None, integer: bool) -> Track:
    """Parse and check one animated value (bare keys or the object form)."""
    pointer = _pointer(where)
    options: dict = {}
    if isinstance(value, dict):
        for key in value:
            if key not in KEY_FIELDS:
                raise SceneError.unknown_field(pointer, key, KEY_FIELDS, "keyframe field")
        if "keys" not in value:
            raise SceneError(f"{pointer}/keys", "an array of [time, value] keys (required)",
                             show_got=False)
        interpolation = value.get("interpolation", "linear")
        if interpolation not in INTERPOLATIONS:
            raise SceneError(f"{pointer}/interpolation", "one of "
                             + ", ".join(repr(i) for i in INTERPOLATIONS), interpolation,
                             noun="interpolation", choices=INTERPOLATIONS)
        loop = value.get("loop", False)
        if not isinstance(loop, bool):
            raise SceneError(f"{pointer}/loop", "true or false", loop)
        options = {"interpolation": interpolation, "loop": loop}
        keys, keys_pointer = value["keys"], f"{pointer}/keys"
    else:
        keys, keys_pointer = value, pointer
    if not isinstance(keys, list) or not keys:
        raise SceneError(keys_pointer, "a non-empty array of [time, value] keys", keys)
    times: list[float] = []
    values: list[tuple[float, ...]] = []
    for i, key in enumerate(keys):
        here = f"{keys_pointer}/{i}"
        if not isinstance(key, list) or len(key) != 2:
            raise SceneError(here, "a key [time, value]", key)
        t = _number(key[0])
        if t is None:
            raise SceneError(f"{here}/0", "a time in seconds (a finite number)", key[0])
        if times and t <= times[-1]:
            raise SceneError(f"{here}/0", f"a time later than the previous key's "
                             f"({times[-1]:g})", key[0])
        v = key[1]
        if isinstance(v, list):
            numbers = tuple(_number(x) for x in v)
            if len(v) != 3 or any(x is None for x in numbers):
                raise SceneError(f"{here}/1", "a number or an array of 3 finite numbers", v)
        else:
            number = _number(v)
            if number is None:
                raise SceneError(f"{here}/1", "a finite number", v)
            numbers = (number,)
        is_vector = len(numbers) == 3
        if vector is None:
            vector = is_vector
        if is_vector != vector:
            want = "an array of 3 finite numbers" if vector else "a finite number"
            if i == 0:
                want += " (a component of a vector)"
            else:
                want += " like the first key's value"
            raise SceneError(f"{here}/1", want, v)
        times.append(t)
        values.append(numbers)
    return Track(where, pointer, tuple(times), tuple(values), bool(vector), integer=integer,
                 **options)


# ------------------------------------------------------------------ evaluation
def _interpolate(times: tuple[float, ...], values: tuple[tuple[float, ...], ...],
                 mode: str, loop: bool, t: float) -> tuple[float, ...]:
    n = len(times)
    if n == 1:
        return values[0]
    if loop:
        span = times[-1] - times[0]
        t = times[0] + (t - times[0]) % span
    if t <= times[0]:
        return values[0]
    if t >= times[-1]:
        return values[-1]
    i = bisect.bisect_right(times, t) - 1
    t0, t1 = times[i], times[i + 1]
    v0, v1 = values[i], values[i + 1]
    u = (t - t0) / (t1 - t0)
    if mode == "step":
        return v0
    if mode == "linear":
        return tuple(a + u * (b - a) for a, b in zip(v0, v1, strict=True))
    if mode == "smooth":
        s = u * u * (3.0 - 2.0 * u)
        return tuple(a + s * (b - a) for a, b in zip(v0, v1, strict=True))
    # spline: cubic Hermite with Catmull-Rom slopes (one-sided at the ends).
    dt = t1 - t0
    m0 = _slope(times, values, i)
    m1 = _slope(times, values, i + 1)
    h00 = 2 * u ** 3 - 3 * u ** 2 + 1
    h10 = u ** 3 - 2 * u ** 2 + u
    h01 = -2 * u ** 3 + 3 * u ** 2
    h11 = u ** 3 - u ** 2
    return tuple(h00 * a + h10 * dt * ma + h01 * b + h11 * dt * mb
                 for a, b, ma, mb in zip(v0, v1, m0, m1, strict=True))


def _slope(times: tuple[float, ...], values: tuple[tuple[float, ...], ...],
           i: int) -> tuple[float, ...]:
    lo, hi = max(i - 1, 0), min(i + 1, len(times) - 1)
    dt = times[hi] - times[lo]
    return tuple((b - a) / dt for a, b in zip(values[lo], values[hi], strict=True))


def _assign(root: dict, where: tuple, value: Any, copies: dict[tuple, Any]) -> None:
    """Set ``root[where...] = value``, copying every container on the way once
    (the caller's data is shared, never modified)."""
    container: Any = root
    for depth, key in enumerate(where[:-1]):
        prefix = where[:depth + 1]
        child = copies.get(prefix)
        if child is None:
            original = container[key]
            child = dict(original) if isinstance(original, dict) else list(original)
            container[key] = child
            copies[prefix] = child
        container = child
    container[where[-1]] = value


# ------------------------------------------------------------------ camera paths
def _camera_path(camera: Any, duration: float | None) -> CameraPath | None:
    if not isinstance(camera, dict) or "path" not in camera:
        return None
    fields = check_fields(camera["path"], "/camera/path", PATH_FIELDS)
    if "type" not in fields:
        raise SceneError("/camera/path/type", "one of " + ", ".join(repr(t) for t in PATH_TYPES)
                         + " (required)", show_got=False)
    period = fields.get("period", duration)
    if period is None:
        raise SceneError("/camera/path/period", "seconds per turn (required without an "
                         "animation duration)", show_got=False)
    if period == 0:
        raise SceneError("/camera/path/period", "a finite number other than 0", period)
    return CameraPath(fields["type"], float(period), tuple(fields.get("axis", (0.0, 1.0, 0.0))),
                      float(fields.get("phase", 0.0)))


def _follow(path: CameraPath, camera: dict, root: Any, time: float) -> dict:
    """The camera (and for a turntable the scene) at ``time``."""
    fields = {p.name: p for p in Camera.FIELDS}

    def given(name: str) -> tuple:  # the file's value of a camera field, or its default
        return fields[name].check(camera.get(name, list(fields[name].default)), f"/camera/{name}")

    target = given("target")
    angle = path.angle(time)
    if path.type == "turntable":
        if root is None:  # no scene: the loader says so
            return {"camera": camera}
        inner = {"op": "translate", "offset": [-x for x in target], "children": [root]}
        turn = {"op": "rotate", "axis": list(path.axis), "angle": angle, "children": [inner]}
        return {"camera": camera,
                "scene": {"op": "translate", "offset": list(target), "children": [turn]}}
    eye, up = given("eye"), given("up")
    offset = _rotate(tuple(e - t for e, t in zip(eye, target, strict=True)), path.axis, angle)
    camera = dict(camera)
    camera["eye"] = [t + o for t, o in zip(target, offset, strict=True)]
    camera["up"] = list(_rotate(up, path.axis, angle))
    return {"camera": camera}


def _rotate(v: tuple, axis: tuple, degrees: float) -> tuple[float, float, float]:
    """``v`` turned by ``degrees`` about ``axis`` (right-handed; Rodrigues' formula)."""
    norm = math.sqrt(sum(a * a for a in axis))
    k = tuple(a / norm for a in axis)
    a = math.radians(degrees)
    c, s = math.cos(a), math.sin(a)
    dot = sum(x * y for x, y in zip(k, v, strict=True))
    cross = (k[1] * v[2] - k[2] * v[1], k[2] * v[0] - k[0] * v[2], k[0] * v[1] - k[1] * v[0])
    return tuple(x * c + cr * s + kk * dot * (1 - c) for x, cr, kk in zip(v, cross, k,
                                                                           strict=True))


# ------------------------------------------------------------------ schema
def keyframes_schema() -> dict:
    """JSON Schema of an animated number or vector (for ``$defs``)."""
    value = {"oneOf": [{"type": "number"},
                       {"type": "array", "items": {"type": "number"}, "minItems": 3,
                        "maxItems": 3}]}
    keys = {"type": "array", "minItems": 1,
            "items": {"type": "array", "prefixItems": [{"type": "number"}, value],
                      "minItems": 2, "maxItems": 2},
            "description": "[time in seconds, value] pairs, times increasing"}
    return {"oneOf": [keys, {
        "type": "object", "additionalProperties": False, "required": ["keys"],
        "properties": {
            "keys": keys,
            "interpolation": {"enum": list(INTERPOLATIONS), "default": "linear",
                              "description": "; ".join(f"{k}: {v}" for k, v in
                                                       INTERPOLATION_DOC.items())},
            "loop": {"type": "boolean", "default": False,
                     "description": "repeat the keys instead of holding the last value"},
        }}], "description": "an animated value: keyframes"}


def animatable(schema: dict, ref: str = "#/$defs/keyframes") -> dict:
    """``schema`` of a number or vector, widened to accept keyframes too."""
    if "enum" in schema or schema.get("type") not in ("number", "integer", "array"):
        return schema
    plain = {k: v for k, v in schema.items() if k not in ("description", "default")}
    if schema.get("type") == "array":
        item = plain.get("items", {})
        plain["items"] = {"anyOf": [item, {"$ref": ref}]}
    out: dict = {"anyOf": [plain, {"$ref": ref}]}
    for k in ("description", "default"):
        if k in schema:
            out[k] = schema[k]
    return out


def block_schemas() -> tuple[dict, dict]:
    """JSON Schemas of the top-level ``animation`` object and of ``camera.path``."""
    def record(params: tuple[Param, ...], required: list[str]) -> dict:
        """The schema of an object whose fields are ``params``."""
        return {"type": "object", "additionalProperties": False, "required": required,
                "properties": {p.name: p.schema() for p in params}}

    return record(ANIMATION_FIELDS, []), record(PATH_FIELDS, ["type"])


# ------------------------------------------------------------------ helpers
def _number(value: Any) -> float | None:
    return finite_number(value)


def _pointer(where: tuple) -> str:
    return "/" + "/".join(_escape(str(k)) for k in where)

