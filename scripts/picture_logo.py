"""The example picture of the ``image`` row, scenes/assets/logo.png: a 64 x 40
logo drawn with Pillow in dark ink on a transparent background (so its alpha is
laid over the background when read): a ring, whose hole is outside; a bar of
whole pixels, whose left edge tests/test_ops.py knows; and a triangle.

    python scripts/picture_logo.py [-o scenes/assets/logo.png]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from PIL import Image, ImageDraw

ROOT = Path(__file__).resolve().parent.parent
SIZE = (64, 40)
INK = (30, 40, 60, 255)
# The bar: columns 30 to 41 and rows 6 to 33 of the picture (rows from the top),
# whole pixels, so its left edge lies at pixel boundary x = 30.
BAR = (30, 6, 41, 33)


def draw() -> Image.Image:
    """The logo as an RGBA picture."""
    im = Image.new("RGBA", SIZE, (255, 255, 255, 0))
    pen = ImageDraw.Draw(im)
    pen.ellipse((3, 6, 27, 30), outline=INK, width=6)     # a ring with a hole
    pen.rectangle(BAR, fill=INK)                           # the bar
    pen.polygon([(45, 33), (61, 33), (53, 7)], fill=INK)   # a triangle
    return im


def main() -> None:
    """Write the logo (optimised PNG) where -o says."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output", type=Path, default=ROOT / "scenes" / "assets" / "logo.png")
    args = ap.parse_args()
    draw().save(args.output, optimize=True)
    print(f"{args.output}: {args.output.stat().st_size} bytes")


if __name__ == "__main__":
    main()
