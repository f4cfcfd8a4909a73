"""The JSON Schema of scene files, generated from the operation table, the
settings' field tables and the animation forms: above both loaders, so it
describes what each accepts."""

from __future__ import annotations

from ..core import ops
from . import animation
from .settings import Background, Camera, Light, RenderSettings

REF_SCHEMA = {"type": "object", "title": "ref", "required": ["ref"],
              "additionalProperties": False,
              "properties": {"ref": {"type": "string", "description": "name of a definition"},
                             "color": ops.COLOR.schema()}}


def _node_schema(variants: list[dict]) -> dict:
    """A node: a reference, or an object whose ``op`` picks one variant.

    Written as if/then on ``op`` rather than ``oneOf``: a validator then checks a
    node's children against its own variant only, in time linear in the tree
    (``oneOf`` tries every variant at every level, exponential in the depth)."""
    names = [v["properties"]["op"]["const"] for v in variants]
    rules: list[dict] = [
        {"if": {"required": ["ref"]}, "then": REF_SCHEMA,
         "else": {"required": ["op"], "properties": {"op": {"enum": names}}}},
    ]
    rules += [{"if": {"required": ["op"], "properties": {"op": {"const": name}}},
               "then": variant} for name, variant in zip(names, variants, strict=True)]
    return {"type": "object", "allOf": rules}


def schema() -> dict:
    """The JSON Schema (draft 2020-12) of scene files, generated from the table."""
    variants = []
    for op in ops.OPS:
        props: dict = {"op": {"const": op.name, "description": op.doc}}
        props.update({p.name: p.schema() for p in op.params})
        props["color"] = ops.COLOR.schema()
        required = ["op"] + [p.name for p in op.params if p.required]
        if op.max_children != 0:
            children: dict = {"type": "array", "items": {"$ref": "#/$defs/node"},
                              "minItems": op.min_children}
            if op.max_children is not None:
                children["maxItems"] = op.max_children
            props["children"] = children
            required.append("children")
        variants.append({"type": "object", "properties": props, "required": required,
                         "additionalProperties": False, "title": op.name})
    lights = {"type": "array", "items": Light.schema()}
    animated, camera_path = animation.block_schemas()
    records = [Camera.schema(), lights["items"], Background.schema(), RenderSettings.schema()]
    for props in [v["properties"] for v in variants] + [r["properties"] for r in records]:
        props.update({k: animation.animatable(v) for k, v in props.items()
                      if k not in ("op", "children")})
    records[0]["properties"]["path"] = {"$ref": "#/$defs/camera_path"}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "sdfc scene",
        "type": "object",
        "additionalProperties": False,
        "required": ["scene"],
        "properties": {
            "scene": {"$ref": "#/$defs/node", "description": "the root node"},
            "defs": {"type": "object", "description": "named nodes, used by "
                     "{\"ref\": NAME}; each becomes one GLSL function",
                     "additionalProperties": {"$ref": "#/$defs/node"}},
            "camera": records[0],
            "lights": lights,
            "background": records[2],
            "render": records[3],
            "animation": animated,
        },
        "$defs": {"node": _node_schema(variants),
                  "keyframes": animation.keyframes_schema(),
                  "camera_path": camera_path},
    }
