"""A ``Scene`` in a notebook: a small PNG render (``_repr_png_``) and the
interactive page in an iframe (``_repr_html_``, ``show``), which needs no
server and reaches no network."""

from __future__ import annotations

import html as html_text
from typing import TYPE_CHECKING, Any

from sdfc.errors import GLContextError, UsageError

from . import build
from .page import page

if TYPE_CHECKING:
    from sdfc.scene import Scene

PNG_WIDTH = 320  # the widest _repr_png_ picture; narrower scenes keep their size


def png(scene: Scene, width: int | None = None) -> bytes | None:
    """A PNG of ``scene`` at most ``width`` (320) pixels wide, of the
    scene's aspect; None where no GL context can be had (the notebook then
    shows the next representation)."""
    from sdfc.outputs import png as encode

    w0, h0 = scene.settings.width, scene.settings.height
    w = min(w0, width or PNG_WIDTH)
    h = max(1, round(h0 * w / w0))
    try:
        image = scene.render(w, h)
    except GLContextError:
        return None
    return encode(image["color"])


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
