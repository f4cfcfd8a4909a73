"""A ``Scene`` in a notebook: a small PNG render (``_repr_png_``) and the
interactive page in an iframe (``_repr_html_``, ``show``), which needs no
server and reaches no network."""

from __future__ import annotations

import html as html_text
from typing import Any

from ..core.errors import UsageError
from ..scene import Scene
from . import build
from .page import page

PNG_WIDTH = 320  # the widest _repr_png_ picture; narrower scenes keep their size


def standalone_page(scene: Scene, panel: bool = True, title: str = "sdfc scene") -> str:
    """The live view's page drawing ``scene`` on its own: orbit camera, AOVs
    and statistics, no editing (that needs ``sdfc view``)."""
    state = {"id": 1, "base": None, "build": build.scene_build(scene), "controls": [],
             "error": None}
    return page(state, title, None, panel=panel)


def iframe(scene: Scene, width: int = 640, height: int = 400, panel: bool = False) -> str:
    """An iframe holding ``standalone_page`` (sandboxed: scripts only, no
    access to the notebook's page)."""
    if not (1 <= width <= 8192 and 1 <= height <= 8192):
        raise UsageError(f"show: width and height are 1 to 8192 pixels, got {width}x{height}")
    doc = html_text.escape(standalone_page(scene, panel), quote=True)
    return (f'<iframe srcdoc="{doc}" width="{width + (300 if panel else 0)}" '
            f'height="{height}" style="border: 0" sandbox="allow-scripts"></iframe>')


def show(scene: Scene, width: int = 640, height: int = 400, panel: bool = True) -> Any:
    """Display the interactive page of ``scene`` in the running notebook."""
    try:
        from IPython.display import HTML, display
    except ImportError:
        raise UsageError("show() displays in a Jupyter notebook (IPython is not installed); "
                         "outside one, `sdfc view FILE` or `sdfc compile FILE --target html`"
                         ) from None
    display(HTML(iframe(scene, width, height, panel)))


# The facade's notebook methods: sdfc/scene.py sits below this package (it
# keeps only _repr_png_), so the interactive page's methods are added here;
# `import sdfc` imports this module.
Scene._repr_html_ = lambda self: iframe(self)  # type: ignore[attr-defined]
Scene._repr_html_.__doc__ = "The interactive page (orbit camera) in an iframe; no server."
Scene.show = lambda self, width=640, height=400, panel=True: show(  # type: ignore[attr-defined]
    self, width, height, panel)
Scene.show.__doc__ = ("Display the interactive page in a Jupyter notebook, with the panel of "
                      "AOVs and statistics (``sdfc view FILE`` edits a file live).")
