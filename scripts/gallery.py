"""Render the README's pictures with sdfc itself.

    python scripts/gallery.py            # writes docs/showcase.png and docs/gallery/*.png
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

import sdfc  # noqa: E402
from sdfc import files  # noqa: E402


def main() -> None:
    docs = ROOT / "docs"
    (docs / "gallery").mkdir(parents=True, exist_ok=True)
    showcase = sdfc.load(ROOT / "scenes" / "showcase.json")
    files.write_bytes(docs / "showcase.png", files.png_bytes(showcase.render(800, 600)["color"]))
    tiles = []
    for path in sorted((ROOT / "scenes").glob("*.json")):
        if path.stem == "showcase":
            continue
        img = sdfc.load(path).render(160, 120)["color"]
        tiles.append((path.stem, img))
    cols = 6
    rows = (len(tiles) + cols - 1) // cols
    sheet = np.ones((rows * 120, cols * 160, 3), np.float32)
    for i, (_, img) in enumerate(tiles):
        r, c = divmod(i, cols)
        sheet[r * 120:(r + 1) * 120, c * 160:(c + 1) * 160] = img
    files.write_bytes(docs / "gallery" / "operations.png", files.png_bytes(sheet))
    names = ", ".join(name for name, _ in tiles)
    print(f"wrote docs/showcase.png and docs/gallery/operations.png ({names})")
    Image.open(docs / "showcase.png").verify()


if __name__ == "__main__":
    main()
