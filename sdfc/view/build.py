"""What the live view's page draws, computed from the text of a scene file.

``build`` turns the text (plus the panel's unsaved edits and the view's
tracer and shading) into one JSON-ready dict: the ``webgl2`` fragment
shader and its hash, the uniform values, the camera, the acceleration table,
the frames of an animation and the panel's controls.  The page relinks its
program only when the hash changes; otherwise it sets the new uniforms.

Everything of sdfc this package uses goes through this module.
"""

from __future__ import annotations

import base64
import hashlib
import math
import os
import warnings
from functools import cache
from typing import Any

from ..compiler.interface import frame_uniforms
from ..core.errors import SdfcError, one_line
from ..frontend.sceneio import parse
from ..frontend.schema import schema as scene_schema
from ..frontend.settings import SHADINGS, TRACERS
from ..glsl import export
from ..scene import Animation, Scene
from . import jsontext

# Render fields the view itself decides (size, sampling) or offers as view options.
_VIEW_FIELDS = frozenset({"width", "height", "samples", "tracer", "shading", "accel"})
_AXES = "xyz"


class BuildError(SdfcError):
    """A scene file that cannot be shown; the message is the command line's line."""


def error_line(exc: BaseException) -> str:
    """The one line ``sdfc`` prints for ``exc`` on the command line."""
    text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    if isinstance(exc, SdfcError | jsontext.EditError):
        return f"sdfc: error: {one_line(text)}"
    return f"sdfc: internal error: {type(exc).__name__}: {one_line(text)}"


def read_doc(text: str, source: str) -> Any:
    """The parsed scene file (JSON errors located as the loader reports them)."""
    return parse(text, source)


def build(text: str, source: str, edits: dict[str, Any] | None = None,
          options: dict[str, str] | None = None, doc: Any = None) -> dict[str, Any]:
    """Everything the page needs to draw the scene file ``text`` (named
    ``source`` in errors) with ``edits`` (JSON pointer -> number) applied and
    the view ``options`` (``tracer``, ``shading``) in force.  Raises
    ``SdfcError`` or ``jsontext.EditError`` with the message to show."""
    options = options or {}
    if doc is None:
        doc = read_doc(text, source)
    if edits:
        doc = jsontext.apply(doc, edits)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        anim = Animation(doc, source, os.path.dirname(os.path.abspath(source))
                         if os.path.isfile(source) else None)
        scene = _with_options(anim.scene(0.0), options)
        fragment = scene.compile("webgl2")
        frames = anim.page_frames(lambda sc: _with_options(sc, options))
    out = scene_build(scene, fragment)
    out["animation"] = frames
    out["warnings"] = [one_line(str(w.message)) for w in caught][:5]
    return out


def scene_build(scene: Scene, fragment: str | None = None) -> dict[str, Any]:
    """What the page needs to draw ``scene`` (still, no animation)."""
    if fragment is None:
        fragment = scene.compile("webgl2")
    u = frame_uniforms(scene, scene.settings)
    out: dict[str, Any] = {
        "hash": hashlib.sha256(fragment.encode()).hexdigest()[:20],
        "fragment": fragment,
        "uniforms": {k: export.json_value(v) for k, v in u.items()
                     if k not in export.PAGE_UNIFORMS},
        "camera": export.page_camera(scene.frame, u),
        "table": None, "table_hash": None,
        "animation": None,
        "options": {"tracer": scene.settings.tracer, "shading": scene.settings.shading},
        "warnings": [],
    }
    table = scene.program.table
    if table is not None:
        raw = table.astype("<f4").tobytes()
        out["table"] = {"width": table.shape[1], "rows": table.shape[0],
                        "data": base64.b64encode(raw).decode("ascii")}
        out["table_hash"] = hashlib.sha256(raw).hexdigest()[:20]
    return out


def _with_options(scene: Scene, options: dict[str, str]) -> Scene:
    changes = {}
    if options.get("tracer") in TRACERS:
        changes["tracer"] = options["tracer"]
    if options.get("shading") in SHADINGS:
        changes["shading"] = options["shading"]
    if not changes:
        return scene
    return scene.replace(settings=scene.settings.replace(**changes))


# ------------------------------------------------------------ the panel's controls

@cache
def _schemas() -> tuple[dict[str, dict], dict[str, dict]]:
    """Op name -> properties of its node, record name -> its properties."""
    schema = scene_schema()
    ops = {}
    for rule in schema["$defs"]["node"]["allOf"]:
        op = rule.get("if", {}).get("properties", {}).get("op", {}).get("const")
        if op:
            ops[op] = rule["then"]["properties"]
    props = schema["properties"]
    records = {"camera": props["camera"]["properties"],
               "lights": props["lights"]["items"]["properties"],
               "background": props["background"]["properties"],
               "render": props["render"]["properties"]}
    return ops, records


# A list of more points than this (a polygon of many vertices) gets no sliders.
MAX_POINT_CONTROLS = 64


def controls(doc: Any) -> list[dict[str, Any]]:
    """One control per number of the scene file that the panel can edit: a
    slider (``kind`` ``float`` or ``int`` with ``min``, ``max``, ``step`` and
    the schema's bounds), a colour picker (``color``, three pointers) or a
    label for a keyframed value (``animated``), each with its JSON
    ``pointer``, ``label`` and ``group``."""
    if not isinstance(doc, dict):
        return []
    ops, records = _schemas()
    out: list[dict[str, Any]] = []
    stack: list[tuple[Any, str]] = []
    defs = doc.get("defs")
    if isinstance(defs, dict):
        stack += [(node, f"/defs/{jsontext_escape(k)}") for k, node in reversed(defs.items())]
    stack.append((doc.get("scene"), "/scene"))
    nodes = []
    while stack:  # pre-order, children in file order
        node, pointer = stack.pop()
        if not isinstance(node, dict) or not isinstance(node.get("op"), str):
            continue
        nodes.append((node, pointer))
        kids = node.get("children")
        if isinstance(kids, list):
            stack += [(kid, f"{pointer}/children/{i}") for i, kid in reversed(list(
                enumerate(kids)))]
    for node, pointer in nodes:
        props = ops.get(node["op"], {})
        group = f"{node['op']}  {pointer}"
        for key, value in node.items():
            if key in ("op", "children") or key not in props:
                continue
            _param(out, f"{pointer}/{jsontext_escape(key)}", key, value, props[key], group)
    for name in ("camera", "background", "render"):
        block = doc.get(name)
        if isinstance(block, dict):
            for key, value in block.items():
                if key in records[name] and not (name == "render" and key in _VIEW_FIELDS):
                    _param(out, f"/{name}/{jsontext_escape(key)}", key, value,
                           records[name][key], name)
    lights = doc.get("lights")
    if isinstance(lights, list):
        for i, light in enumerate(lights):
            if isinstance(light, dict):
                for key, value in light.items():
                    if key in records["lights"]:
                        _param(out, f"/lights/{i}/{jsontext_escape(key)}", key, value,
                               records["lights"][key], f"light {i}")
    return out


def jsontext_escape(key: str) -> str:
    return key.replace("~", "~0").replace("/", "~1")


def _plain_schema(schema: dict) -> dict:
    """The non-keyframe alternative of an animatable field's schema."""
    for alt in schema.get("anyOf", [schema]):
        if "$ref" not in alt:
            return alt
    return schema


def _keyframed(value: Any) -> bool:
    if isinstance(value, dict):
        return "keys" in value
    return (isinstance(value, list) and bool(value) and isinstance(value[0], list)
            and len(value[0]) == 2 and isinstance(value[0][0], int | float))


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _param(out: list, pointer: str, key: str, value: Any, schema: dict, group: str,
           label: str | None = None) -> None:
    label = label or key
    plain = _plain_schema(schema)
    kind = plain.get("type")
    if kind in ("number", "integer"):
        if _keyframed(value):
            out.append({"kind": "animated", "pointer": pointer, "label": label, "group": group})
        elif _is_number(value):
            out.append(_slider(pointer, label, group, value, plain, key))
        return
    if kind != "array" or not isinstance(value, list):
        if _keyframed(value):
            out.append({"kind": "animated", "pointer": pointer, "label": label, "group": group})
        return
    item = _plain_schema(plain.get("items", {}))
    points = item.get("type") == "array"  # a list of points (a polygon's): never keyframes
    if _keyframed(value) and not points:
        out.append({"kind": "animated", "pointer": pointer, "label": label, "group": group})
        return
    if points and len(value) > MAX_POINT_CONTROLS:
        return
    colour = (len(value) == 3 and item.get("minimum") == 0 and item.get("maximum") == 1
              and all(_is_number(v) for v in value))
    if colour:
        out.append({"kind": "color", "pointer": pointer, "label": label, "group": group,
                    "value": [float(v) for v in value],
                    "pointers": [f"{pointer}/{i}" for i in range(3)]})
        return
    for i, v in enumerate(value):
        name = f"{label}.{_AXES[i]}" if len(value) == 3 else f"{label}[{i}]"
        if isinstance(v, list):
            for j, w in enumerate(v):
                if _is_number(w):
                    out.append(_slider(f"{pointer}/{i}/{j}", f"{label}[{i}].{_AXES[j % 3]}",
                                       group, w, {"type": "number"}, key))
        elif _keyframed(v):
            out.append({"kind": "animated", "pointer": f"{pointer}/{i}", "label": name,
                        "group": group})
        elif _is_number(v):
            out.append(_slider(f"{pointer}/{i}", name, group, v, item, key))


def _slider(pointer: str, label: str, group: str, value: float, schema: dict,
            key: str) -> dict[str, Any]:
    """A slider over the schema's range, or around the value where the
    schema leaves a side open."""
    integer = schema.get("type") == "integer"
    lo, hi = schema.get("minimum"), schema.get("maximum")
    xlo, xhi = schema.get("exclusiveMinimum"), schema.get("exclusiveMaximum")
    span = max(abs(float(value)), 1.0)
    smin = lo if lo is not None else xlo if xlo is not None else value - 2 * span
    smax = hi if hi is not None else xhi if xhi is not None else max(value, smin) + 2 * span
    if key in ("angle", "phase") and lo is None and hi is None:
        smin, smax = min(-180.0, value), max(180.0, value)
    if integer:
        smin, smax = math.floor(smin), math.ceil(max(smax, smin + 1))
        if hi is None and xhi is None:
            smax = max(smax, int(value) + 8)
        step: float = 1
    else:
        step = _nice((smax - smin) / 1000)
    return {"kind": "int" if integer else "float", "pointer": pointer, "label": label,
            "group": group, "value": value, "min": smin, "max": smax, "step": step,
            "minimum": lo, "maximum": hi, "exclusiveMinimum": xlo, "exclusiveMaximum": xhi}


def _nice(x: float) -> float:
    """The largest of 1, 2 or 5 times a power of ten that is at most ``x``."""
    if not x > 0:
        return 0.001
    p = 10.0 ** math.floor(math.log10(x))
    for m in (5, 2, 1):
        if m * p <= x:
            return float(f"{m * p:.3g}")
    return float(f"{p:.3g}")
