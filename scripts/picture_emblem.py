"""The picture of the gallery's relief, scenes/assets/star_emblem.png: a 192 x 192
compass emblem drawn with Pillow in black on white (a ring, an eight-pointed
star whose points reach the ring, and a small disc with a hole at its centre),
so that ``image`` (dark inside) raises the ink.

    python scripts/picture_emblem.py [-o scenes/assets/star_emblem.png]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from PIL import Image, ImageDraw

ROOT = Path(__file__).resolve().parent.parent
SIZE = 192
C = SIZE / 2


def _star(points: int, outer: float, inner: float, turn: float = 0.0) -> list[tuple]:
    out = []
    for k in range(2 * points):
        r = outer if k % 2 == 0 else inner
        a = turn + math.pi * k / points
        out.append((C + r * math.sin(a), C - r * math.cos(a)))
    return out


def draw() -> Image.Image:
    """The emblem as a greyscale picture."""
    im = Image.new("L", (SIZE, SIZE), 255)
    pen = ImageDraw.Draw(im)
    pen.ellipse((8, 8, SIZE - 8, SIZE - 8), outline=0, width=12)      # the ring
    pen.polygon(_star(4, 78, 20), fill=0)                               # north, east...
    pen.polygon(_star(4, 52, 14, math.pi / 4), fill=0)                  # and between
    pen.ellipse((C - 16, C - 16, C + 16, C + 16), fill=255)            # a hole
    pen.ellipse((C - 8, C - 8, C + 8, C + 8), fill=0)                  # a hub
    return im


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", type=Path, default=ROOT / "scenes" / "assets" /
                        "star_emblem.png")
    args = parser.parse_args()
    draw().save(args.output, optimize=True)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
