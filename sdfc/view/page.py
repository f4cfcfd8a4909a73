"""The live view's page: one self-contained HTML file (shaders/view.html)
with the scene's build and the panel's controls in its script, and the
JavaScript it shares with the html export (shaders/common.js)."""

from __future__ import annotations

import html as html_text
import json
from typing import Any

from ..core.formulas import shader_file
from ..core.outputs import heat_glsl
from ..frontend.settings import SHADINGS, TRACERS
from ..glsl.export import common_script, fill

TEMPLATE = "view.html"
CSP = ("default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; "
       "connect-src @CONNECT@; img-src data:; base-uri 'none'; form-action 'none'")


def script_json(value: Any) -> str:
    """``value`` as JSON that can stand inside a <script> element: every '<'
    escaped, so no string of the scene file can close the element."""
    text = json.dumps(value, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c").replace("\u2028", "\\u2028").replace("\u2029", "\\u2029")


def page(state: dict[str, Any], title: str, token: str | None = None,
         panel: bool = True) -> str:
    """The page drawing ``state`` (``id``, ``base``, ``build``, ``controls``,
    ``error``): served by ``sdfc view`` when ``token`` is given (it then
    follows the server's updates), standalone otherwise."""
    config = {"live": token is not None, "token": token, "state": state, "panel": panel,
              "tracers": list(TRACERS), "shadings": list(SHADINGS)}
    # No network: a standalone page may connect nowhere, a served one only home.
    csp = CSP.replace("@CONNECT@", "'self'" if token is not None else "'none'")
    return fill(shader_file(TEMPLATE), {
        "@SDC_CSP@": html_text.escape(csp, quote=False), "@SDC_TITLE@": html_text.escape(title),
        "@SDC_COMMON_JS@": common_script(), "@SDC_CONFIG@": script_json(config),
        "@SDC_HEAT_GLSL@": heat_glsl().rstrip("\n")})
