"""The numbers of an acceleration group that its GLSL reads as uniforms.

A group's grid (origin, cell, dimensions), the bound around it (the
children's hull, the radius, the stitch constant) and where its cells, lists,
records and colours start in the table all follow from where the children
are.  ``linearize`` packs them into the scene's number array (``sdc_p``, or
literals in the inline exports) like any node's numbers, so the shader text
depends only on the scene's shape: moving a child changes uniforms and the
table, never the program.  Offsets are texel indices held as floats, exact
below 2^24 (``MAX_OFFSET``).
"""

from __future__ import annotations

from .build import BlendGroup, Group

MAX_OFFSET = 1 << 24


def _offset(x: int) -> float:
    if not 0 <= x < MAX_OFFSET:
        raise ValueError(f"an acceleration table of more than {MAX_OFFSET} texels")
    return float(x)


def header(g: Group | BlendGroup) -> tuple[tuple[str, tuple[float, ...]], ...]:
    """(field, value) of each number the group's GLSL reads, in packing order."""
    grid = (("lo", tuple(float(v) for v in g.lo)), ("cell", (float(g.cell),)),
            ("dims", tuple(float(n) for n in g.dims)))
    if isinstance(g, BlendGroup):
        return grid + (("margin", (float(g.margin),)),
                       ("total_slope", (float(g.total_slope),)),
                       ("cells", (_offset(g.cells_base),)),
                       ("lists", (_offset(g.lists_base),)),
                       ("base", (_offset(g.base),)))
    return grid + (("hull_lo", tuple(float(v) for v in g.hull_lo)),
                   ("hull_hi", tuple(float(v) for v in g.hull_hi)),
                   ("radius", (float(g.radius),)),
                   ("slope", (float(g.lower),)),
                   ("stitch", (float(g.lower * g.margin - g.radius),)),
                   ("cells", (_offset(g.cells_base),)),
                   ("records", (_offset(g.records_base),)),
                   ("colors", (_offset(g.colors_base),)))
