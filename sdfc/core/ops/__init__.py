"""The operation table: every node kind sdfc knows, declared once.

Each ``Op`` row (see ``core.py``) holds everything that must agree about one
kind of node: its parameters, its GLSL helper (in ``shaders/``), its numpy
evaluation (the living definition of what it means), its Lipschitz rule,
whether its result is an exact distance, and its bounding-box rule.  The
compiler, the numpy reference, the scene-file schema, ``sdfc ops`` and the
README table are generated from this table, and ``tests/test_ops.py`` walks
every row.  The rows live by family in the modules of this package.
"""

from __future__ import annotations

from ..params import Param
from .blobs import BLOBS
from .combinators import COMBINATORS, MODIFIERS
from .core import AS_CHILDREN, CATEGORIES, INF_BOX, Box, Info, Lean, Local, Op, Post, leaf
from .curves import CURVES
from .deformations import DEFORMATIONS
from .meshfile import ROWS as MESH_FILES
from .picture import ROWS as PICTURES
from .primitives import PRIMITIVES
from .shapes2d import ROWS as SHAPES2D
from .solids import BENDS, ROTATIONS, SHAPING, SOLIDS, TRANSITIONS
from .text import ROWS as TEXT
from .transforms import AFFINE, WARPS

OPS: tuple[Op, ...] = (PRIMITIVES + SOLIDS + CURVES + COMBINATORS + TRANSITIONS + MODIFIERS
                       + SHAPING + AFFINE + ROTATIONS + WARPS + DEFORMATIONS + BENDS + BLOBS
                       + SHAPES2D + TEXT + PICTURES + MESH_FILES)

OPS_BY_NAME: dict[str, Op] = {op.name: op for op in OPS}
assert len(OPS_BY_NAME) == len(OPS), "two rows share a name"

# Parameters every node accepts, whatever its op.
COLOR = Param("color", "color", "RGB colour in [0, 1] of the surfaces below this node "
              "that have none of their own", None)


def get(name: str) -> Op:
    """The row of the operation called ``name`` (KeyError if none)."""
    return OPS_BY_NAME[name]


__all__ = ["AS_CHILDREN", "CATEGORIES", "COLOR", "INF_BOX", "OPS", "OPS_BY_NAME", "Box", "Info",
           "Lean", "Local", "Op", "Post", "get", "leaf"]
