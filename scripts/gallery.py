"""Render the README's pictures with sdfc itself.

    python scripts/gallery.py            # docs/showcase.png, docs/gallery/*.png
    python scripts/gallery.py curvature  # only docs/gallery/curvature.png
    python scripts/gallery.py scale      # only docs/gallery/molecule.png, spheres.png
    python scripts/gallery.py files      # only the text, picture and mesh showcases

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
from sdfc.core import files, outputs  # noqa: E402

SHOWCASES = ("twisted_column", "blob_creature", "noisy_rock", "colonnade", "profile_part",
             "engraved_text", "picture_relief", "mesh_csg")
FROM_FILES = ("engraved_text", "picture_relief", "mesh_csg")  # a font, a picture, a mesh
TILE = (160, 120)


def _png(path: Path, rgb: np.ndarray) -> None:
    files.write_bytes(path, outputs.png(rgb))


def curvature(gallery: Path) -> None:
    """The showcase in curvature shading, as `sdfc render scenes/showcase.json
    --shading curvature --samples 4 --size 480x360` draws it."""
    scene = sdfc.load(ROOT / "scenes" / "showcase.json")
    _png(gallery / "curvature.png",
         scene.render(480, 360, shading="curvature", samples=4)["color"])


def scale(gallery: Path) -> None:
    """Large scenes on their acceleration grids: the Segment Tracing paper's
    molecule (1,001 blobs, its camera, segment tracing) and 10,000 primitives
    in a smooth union (bench/bench_scale.py's family)."""
    sys.path.insert(0, str(ROOT / "bench"))
    from bench_scale import family
    from suite import molecule

    from sdfc.core.nodes import make

    mol = molecule()
    root = make(mol.root.op, mol.root.param_dict(), mol.root.children, color=(0.95, 0.6, 0.3))
    # Lit from the camera's side (the scene is +z up, seen along +y); no soft
    # shadows: the blend's local bounds, loose next to its surface, darken
    # the penumbra estimate there.
    lights = (sdfc.Light(direction=(0.4, -1.0, 0.7)), sdfc.Light(direction=(-0.6, -0.5, -0.3),
                                                                 intensity=0.4))
    _png(gallery / "molecule.png",
         mol.replace(root=root, lights=lights).render(500, 500, tracer="segment", samples=4,
                                                      shadow_steps=0)["color"])
    _png(gallery / "spheres.png", family(10000).render(480, 360, samples=4)["color"])


def from_files(gallery: Path) -> None:
    """The showcases of shapes read from files (a font, a picture, a mesh)."""
    for name in FROM_FILES:
        _png(gallery / f"{name}.png", sdfc.load(ROOT / "scenes" / f"{name}.json")
             .render(480, 360)["color"])


PARTS = {"curvature": curvature, "scale": scale, "files": from_files}


def main() -> None:
    docs = ROOT / "docs"
    gallery = docs / "gallery"
    gallery.mkdir(parents=True, exist_ok=True)
    if sys.argv[1:]:
        unknown = [a for a in sys.argv[1:] if a not in PARTS]
        if unknown:
            sys.exit(f"usage: python scripts/gallery.py [{'|'.join(PARTS)}]..., got "
                     f"{' '.join(unknown)}")
        for name in sys.argv[1:]:
            PARTS[name](gallery)
            print(f"wrote the {name} pictures in docs/gallery")
        return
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
    files.write_bytes(gallery / "operations.png", outputs.png_uint(np.asarray(sheet)))
    curvature(gallery)
    print(f"wrote docs/showcase.png and {len(SHOWCASES) + 2} pictures in docs/gallery/")


if __name__ == "__main__":
    main()
