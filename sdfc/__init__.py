"""sdfc: compile signed-distance-field scene graphs to GLSL and render them headless.

    import sdfc
    s = sdfc.sphere(radius=1.0) | sdfc.box(size=(1.5, 1.5, 1.5)).translate((0.8, 0, 0))
    scene = sdfc.Scene(s, camera=sdfc.Camera(eye=(0, 1.5, 4), target=(0, 0, 0), fov=45))
    img = scene.render(width=640, height=480)     # color, depth, normal, steps, evals, hit
    src = sdfc.compile(scene, target="glsl")

``import sdfc`` itself imports nothing else: each name is imported from its
module when it is first used (PEP 562), so a program pays only for what it
uses (and ``sdfc`` on the command line for what its command needs).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .scene import Scene

__version__ = "0.1.0"

# Each name and the module it comes from; the builders (sphere, box, union...)
# come from sdfc.frontend.api, one for each row of the operation table.
_FROM = {
    **dict.fromkeys(("GLContextError", "SceneError", "SdfcError", "ShaderError", "UsageError"),
                    "sdfc.core.errors"),
    **dict.fromkeys(("MAX_DEPTH", "Node"), "sdfc.core.nodes"),
    "OPS": "sdfc.core.ops",
    "measure_image": "sdfc.core.pictures",
    "measure_text": "sdfc.core.ops.text",
    "schema": "sdfc.frontend.schema",
    **dict.fromkeys(("MAX_SIZE", "Background", "Camera", "Light", "RenderSettings"),
                    "sdfc.frontend.settings"),
    **dict.fromkeys(("Render", "Scene", "load", "loads", "save_png"), "sdfc.scene"),
}
_BUILDERS = "sdfc.frontend.api"
# What completes nodes and scenes, imported with any name that makes them:
# the builders' methods of Node and its call as a field (sdfc.scene), and a
# Scene's notebook page (_repr_html_ and show, sdfc.view.notebook).
_COMPLETE = ("sdfc.scene", "sdfc.view.notebook")
_MAKERS = ("sdfc.core.nodes", "sdfc.core.ops", "sdfc.scene", _BUILDERS)
# The subpackages and modules, as attributes (``sdfc.mesh.mesh(...)``).
_SUBMODULES = ("batch", "cli", "compare", "compiler", "core", "cpu", "frontend", "gl", "glsl",
               "mesh", "scene", "view")


def _builders() -> dict[str, Any]:
    for name in _COMPLETE:
        importlib.import_module(name)
    return importlib.import_module(_BUILDERS).BUILDERS


def __getattr__(name: str) -> Any:
    if name in _FROM:
        if _FROM[name] in _MAKERS:
            _builders()
        value = getattr(importlib.import_module(_FROM[name]), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f"{__name__}.{name}")
    elif name == "__all__":
        value = sorted({"compile", *_FROM, *_builders()})
    elif not name.startswith("_") and name in _builders():
        globals().update(_builders())
        return globals()[name]
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__getattr__("__all__"), *_SUBMODULES})


def compile(scene: Scene, target: str = "glsl", inline: bool = False) -> str:  # noqa: A001
    """``scene`` compiled for ``target``: "glsl" or "webgl2" (a fragment shader
    with the uniform interface of docs/exports.md), "shadertoy" (code for
    Shadertoy's Image tab) or "html" (a self-contained WebGL2 page).

    ``inline=True`` bakes every number in as a constant instead of reading the
    ``sdc_p`` uniform array (the "shadertoy" export always does)."""
    return scene.compile(target, inline)
