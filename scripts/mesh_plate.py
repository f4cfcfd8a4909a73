"""The example mesh of the ``mesh_file`` row, scenes/assets/plate.stl: a square
plate 2 x 2 and 0.5 thick with a round hole of radius 0.5 through its middle,
Z up as CAD files are (the plate lies in the file's XY plane), written as a
binary STL of 256 triangles.

The hole is a 32-gon; the plate's outline is the square, sampled at the same 32
angles (its corners among them), so that the top and the bottom are rings of
quads between the two.  Its faces lie at x, y = +-1 and z = +-0.25: on the
planes of a grid at resolution 16 (tests/test_ops.py knows points of them).

    python scripts/mesh_plate.py [-o scenes/assets/plate.stl]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SIDES = 32
HALF = 1.0         # half the plate's side
HOLE = 0.5         # the hole's radius
THICK = 0.25       # half the plate's thickness


def plate() -> tuple[np.ndarray, np.ndarray]:
    """Vertices (4 SIDES, 3) and counter-clockwise (seen from outside) triangles."""
    a = 2 * np.pi * np.arange(SIDES) / SIDES
    c, s = np.cos(a), np.sin(a)
    hole = HOLE * np.stack([c, s], 1)
    rim = HALF * np.stack([c, s], 1) / np.maximum(np.abs(c), np.abs(s))[:, None]
    rim = np.round(rim, 12)  # the corners exactly at +-1
    v = np.concatenate([np.c_[hole, np.full(SIDES, z)] for z in (THICK, -THICK)]
                       + [np.c_[rim, np.full(SIDES, z)] for z in (THICK, -THICK)])
    hole_top, hole_bottom, rim_top, rim_bottom = (np.arange(SIDES) + k * SIDES for k in range(4))
    nxt = np.roll(np.arange(SIDES), -1)
    faces = []

    def quad(a0, a1, b1, b0):  # a0 a1 b1 b0 counter-clockwise from outside
        faces.extend(np.stack([a0, a1, b1], 1))
        faces.extend(np.stack([a0, b1, b0], 1))

    quad(hole_top, rim_top, rim_top[nxt], hole_top[nxt])             # top: +z
    quad(hole_bottom, hole_bottom[nxt], rim_bottom[nxt], rim_bottom)  # bottom: -z
    quad(rim_bottom, rim_bottom[nxt], rim_top[nxt], rim_top)          # outer walls
    quad(hole_top, hole_top[nxt], hole_bottom[nxt], hole_bottom)      # the hole's wall
    return v, np.array(faces, dtype=np.int64)


def stl(vertices: np.ndarray, faces: np.ndarray) -> bytes:
    """A binary STL: an 80-byte header, the count, then per triangle its unit
    normal, its corners (float32) and 2 bytes of attributes."""
    tri = vertices[faces]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    record = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attr", "<u2")])
    out = np.zeros(len(faces), record)
    out["normal"], out["corners"] = n, tri
    header = b"sdfc example: a plate with a hole (scripts/mesh_plate.py)".ljust(80, b" ")
    return header + np.uint32(len(faces)).tobytes() + out.tobytes()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("-o", "--output", default=str(ROOT / "scenes" / "assets" / "plate.stl"))
    args = parser.parse_args()
    v, f = plate()
    Path(args.output).write_bytes(stl(v, f))
    print(f"{args.output}: {len(f)} triangles")


if __name__ == "__main__":
    main()
