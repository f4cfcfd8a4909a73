"""Text as a 2D shape: a font's glyph contours (shaders/text.glsl)."""

from __future__ import annotations

from .core import Op

ROWS: tuple[Op, ...] = ()
