"""Pictures as 2D shapes: a thresholded bitmap's signed distance (shaders/picture.glsl)."""

from __future__ import annotations

from .core import Op

ROWS: tuple[Op, ...] = ()
