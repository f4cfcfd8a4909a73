"""Render the README's pictures with sdfc itself.

    python scripts/gallery.py            # docs/showcase.png, docs/gallery/*.png
    python scripts/gallery.py curvature  # only docs/gallery/curvature.png

The showcase at 800x600, the modelling showcases at 480x360, the showcase in
curvature shading at 480x360 with 4 samples per pixel and a labelled contact
sheet of the one-operation scenes.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from PIL import Image, ImageDraw  # noqa: E402
from tqdm import tqdm  # noqa: E402

import sdfc  # noqa: E402
from sdfc import files  # noqa: E402

SHOWCASES = ("twisted_column", "blob_creature", "noisy_rock", "colonnade")
TILE = (160, 120)


def _png(path: Path, rgb: np.ndarray) -> None:
    files.write_bytes(path, files.png_bytes(rgb))


def curvature(gallery: Path) -> None:
    """The showcase in curvature shading, as `sdfc render scenes/showcase.json
    --shading curvature --samples 4 --size 480x360` draws it."""
    scene = sdfc.load(ROOT / "scenes" / "showcase.json")
    _png(gallery / "curvature.png",
         scene.render(480, 360, shading="curvature", samples=4)["color"])


def main() -> None:
    docs = ROOT / "docs"
    gallery = docs / "gallery"
    gallery.mkdir(parents=True, exist_ok=True)
    if sys.argv[1:] == ["curvature"]:
        curvature(gallery)
        print("wrote docs/gallery/curvature.png")
        return
    if sys.argv[1:]:
        sys.exit(f"usage: python scripts/gallery.py [curvature], got {' '.join(sys.argv[1:])}")
    _png(docs / "showcase.png",
         sdfc.load(ROOT / "scenes" / "showcase.json").render(800, 600)["color"])
    for name in tqdm(SHOWCASES, desc="showcases"):
        _png(gallery / f"{name}.png", sdfc.load(ROOT / "scenes" / f"{name}.json")
             .render(480, 360)["color"])
    singles = [p for p in sorted((ROOT / "scenes").glob("*.json"))
               if p.stem not in SHOWCASES + ("showcase",)]
    cols = 8
    rows = (len(singles) + cols - 1) // cols
    sheet = Image.new("RGB", (cols * TILE[0], rows * TILE[1]), "white")
    draw = ImageDraw.Draw(sheet)
    for i, path in enumerate(tqdm(singles, desc="operations")):
        img = sdfc.load(path).render(*TILE)["color"]
        tile = Image.fromarray(np.round(np.clip(img, 0, 1) * 255).astype(np.uint8))
        r, c = divmod(i, cols)
        sheet.paste(tile, (c * TILE[0], r * TILE[1]))
        draw.text((c * TILE[0] + 4, r * TILE[1] + 3), path.stem, fill=(20, 20, 20))
    sheet.save(gallery / "operations.png")
    curvature(gallery)
    print(f"wrote docs/showcase.png and {len(SHOWCASES) + 2} pictures in docs/gallery/")


if __name__ == "__main__":
    main()
