"""Bit-identity check of the numpy reference across a change to it.

    python scripts/numpy_identity.py save BEFORE.npz     # on the old code
    python scripts/numpy_identity.py check BEFORE.npz    # on the new code

Records, for every scene in scenes/ and the README example of
bench/bench_numpy.py: the float32 field at seeded random points inside and
outside the shape (1, 2, 7, 5,000 and 100,003 points, so that large inputs
span several evaluation blocks), the float64 field, the local Lipschitz bound
along random segments, and a small numpy render.  ``check`` compares every
array bit for bit (NaNs in the same places) and exits 1 on any difference.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import sdfc  # noqa: E402
from sdfc.cpu import reference  # noqa: E402


def readme_example() -> sdfc.Scene:
    sys.path.insert(0, str(ROOT / "bench"))
    from bench_numpy import readme_scene

    return readme_scene()


def scenes() -> dict[str, sdfc.Scene]:
    out = {p.stem: sdfc.load(p) for p in sorted((ROOT / "scenes").glob("*.json"))}
    out["readme_example"] = readme_example()
    return out


def sample_points(scene: sdfc.Scene, n: int, seed: int) -> np.ndarray:
    """Half the points in the bounding box grown by 30% (mostly outside), half in
    the box shrunk to 40% around its centre (mostly inside a solid shape)."""
    lo, hi = (np.clip(b, -4.0, 4.0) for b in scene.bounds)
    centre, half = (lo + hi) / 2, np.maximum((hi - lo) / 2, 0.05)
    rng = np.random.default_rng(seed)
    outer = centre + rng.uniform(-1.3, 1.3, (n - n // 2, 3)) * half
    inner = centre + rng.uniform(-0.4, 0.4, (n // 2, 3)) * half
    return np.concatenate([outer, inner])


def record(scene: sdfc.Scene, seed: int) -> dict[str, np.ndarray]:
    prog = scene.program
    out: dict[str, np.ndarray] = {}
    for n in (1, 2, 7, 5000, 100_003):
        pts = sample_points(scene, n, seed + n).astype(np.float32)
        out[f"f32_{n}"] = reference.evaluate(prog, pts)
    pts = sample_points(scene, 5000, seed)
    out["f64_5000"] = reference.evaluate(prog, pts)
    out["distance_100003"] = scene.distance(sample_points(scene, 100_003, seed + 1))
    rng = np.random.default_rng(seed + 2)
    for n in (1, 3000, 40_000):
        a = sample_points(scene, n, seed + 3).astype(np.float32)
        d = rng.normal(size=(n, 3)).astype(np.float32)
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        length = rng.uniform(0.01, 1.0, n).astype(np.float32)
        out[f"bound_{n}"] = reference.local_bound(prog, a, d, length)
    image = scene.render(24, 16, backend="numpy")
    for k, v in image.items():
        out[f"render_{k}"] = np.asarray(v)
    return out


def main(argv: list[str]) -> int:
    if len(argv) != 2 or argv[0] not in ("save", "check"):
        print(__doc__)
        return 2
    mode, path = argv
    data: dict[str, np.ndarray] = {}
    for i, (name, scene) in enumerate(scenes().items()):
        for k, v in record(scene, 1000 * i).items():
            data[f"{name}/{k}"] = v
    if mode == "save":
        np.savez_compressed(path, **data)
        print(f"saved {len(data)} arrays to {path}")
        return 0
    old = np.load(path)
    bad = [k for k in sorted(set(old.files) | set(data))
           if k not in old.files or k not in data or old[k].dtype != data[k].dtype
           or old[k].shape != data[k].shape
           or np.ascontiguousarray(old[k]).tobytes() != np.ascontiguousarray(data[k]).tobytes()]
    for k in bad:
        print("DIFFERENT:", k)
    print(f"{len(data) - len(bad)} of {len(data)} arrays bit-identical")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
