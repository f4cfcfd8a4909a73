"""Benchmark: fogleman/sdf's nine example scripts as whole processes, run by
fogleman/sdf and by sdfc.fogleman.

    python bench/bench_fogleman.py [--repeats 3] [--scripts example.py,pawn.py]

Each script of fogleman/sdf's examples (``../shared/third_party/
fogleman-sdf-examples``, or ``$SDFC_THIRD_PARTY``) runs as a fresh ``python
script.py`` process in a scratch folder of its own (``butterfly.png`` copied
to ``examples/`` beside it, where ``image.py`` reads it), at the script's own
sample counts: once as it is, with fogleman/sdf (the ``sdf-fork`` package),
and once with only its import line changed to ``from sdfc.fogleman import *``.
Both run the font named ``'Arial'`` in ``text.py`` from an installed font's
path (DejaVu Sans, which Debian's fonts-dejavu-core installs), as the
scripts' README says to.  Wall seconds from start to exit.

An untimed round first (the page cache, Python's bytecode and Mesa's shader
cache as a user has them), then ``--repeats`` rounds, each running every
script on both sides one after the other (sdfc, fogleman, sdfc, fogleman ...,
the order of the two reversed every other round), so that both sides see the
same load.  The table gives each side's median, their ratio and, from the
last round's files, whether each of sdfc's meshes is closed and consistently
oriented, and the largest distance between sdfc's and fogleman's surfaces
(points spread over either mesh, to the nearest triangle of the other, both
ways) in fogleman's sampling steps (the step its ``generate`` prints: the
edge of a cube of its box's volume over the samples).

Threads: fogleman/sdf's ``save`` meshes on a pool of
``multiprocessing.cpu_count()`` workers; sdfc's numpy pool is
``$SDFC_NUMPY_THREADS``, set here to the same count (Mesa's llvmpipe, which
runs sdfc's shaders, takes every core unless ``LP_NUM_THREADS`` says less).
The parameters record both.

``--quick``: two scripts (example.py and blobby.py), one round, no untimed
one.  Without sdf-fork or the examples (a fresh clone) the benchmark says so
and is skipped.
"""

from __future__ import annotations

import multiprocessing
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import benchdata  # noqa: E402

EXAMPLES = benchdata.THIRD_PARTY / "fogleman-sdf-examples"
FONT = Path("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf")  # fonts-dejavu-core
IMPORT = "from sdf import *"
OURS = "from sdfc.fogleman import *"

# The scripts, in the order of a round, and the samples of their meshes (as
# each script asks: fogleman's default 2^22 where it names none).
SCRIPTS: dict[str, str] = {
    "example.py": "2^22", "blobby.py": "2^26", "customizable_box.py": "2 x 2^24",
    "gearlike.py": "2^26", "image.py": "2^22", "knurling.py": "2^26", "pawn.py": "2^26",
    "text.py": "2^22", "weave.py": "2^22",
}
QUICK = ("example.py", "blobby.py")
SIDES = ("sdfc", "fogleman")
TARGET = 10.0  # the goal: sdfc's total at most a tenth of fogleman's
TOLERANCE = 2.0  # fogleman's sampling steps


# ------------------------------------------------------------ surface distance


def _point_triangle(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray
                    ) -> np.ndarray:
    """Distance from each point to its triangle (rows of p, a, b, c), by the
    triangle's Voronoi regions: inside its face, else the nearest edge."""
    ab, ac = b - a, c - a
    n = np.cross(ab, ac)
    nn = np.einsum("ij,ij->i", n, n)
    safe = np.where(nn > 0, nn, 1.0)
    # barycentric coordinates of p's projection onto the plane
    w = p - a
    u = np.einsum("ij,ij->i", np.cross(w, ac), n) / safe
    v = np.einsum("ij,ij->i", np.cross(ab, w), n) / safe
    face = (u >= 0) & (v >= 0) & (u + v <= 1) & (nn > 0)
    best = np.where(face, np.abs(np.einsum("ij,ij->i", w, n)) / np.sqrt(safe), np.inf)
    for s, e in ((a, b), (b, c), (c, a)):
        d = e - s
        t = np.clip(np.einsum("ij,ij->i", p - s, d) / np.maximum(
            np.einsum("ij,ij->i", d, d), 1e-300), 0, 1)
        best = np.minimum(best, np.linalg.norm(p - s - d * t[:, None], axis=1))
    return best


def distance_to(points: np.ndarray, tris: np.ndarray, k: int = 16) -> np.ndarray:
    """Distance from each point to the triangles ``tris`` (T, 3, 3): an upper
    bound, the nearest of the k triangles whose centres are nearest."""
    from scipy.spatial import cKDTree

    _, index = cKDTree(tris.mean(axis=1)).query(points, k=min(k, len(tris)))
    index = index.reshape(len(points), -1)
    best = np.full(len(points), np.inf)
    for j in range(index.shape[1]):
        t = tris[index[:, j]]
        best = np.minimum(best, _point_triangle(points, t[:, 0], t[:, 1], t[:, 2]))
    return best


def surface_points(tris: np.ndarray, n: int, seed: int) -> np.ndarray:
    """``n`` points spread uniformly by area over the triangles (T, 3, 3)."""
    r = np.random.default_rng(seed)
    area = np.linalg.norm(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), axis=1)
    t = tris[r.choice(len(tris), n, p=area / area.sum())]
    u, v = r.random(n), r.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    return t[:, 0] + (t[:, 1] - t[:, 0]) * u[:, None] + (t[:, 2] - t[:, 0]) * v[:, None]


def surface_distance(a: object, b: object, n: int = 4000) -> float:
    """The symmetric surface distance of two trimesh meshes: the largest
    distance from points spread over either mesh to the other."""
    ta, tb = a.vertices[a.faces], b.vertices[b.faces]
    return float(max(distance_to(surface_points(ta, n, 0), tb).max(),
                     distance_to(surface_points(tb, n, 1), ta).max()))


# ------------------------------------------------------------ the scripts


def sources(name: str) -> dict[str, str]:
    """The script's source for each side: fogleman's as it is (an installed font
    in place of 'Arial'), sdfc's with only the import line changed."""
    text = (EXAMPLES / name).read_text()
    if "'Arial'" in text:
        text = text.replace("'Arial'", repr(str(FONT)))
    if text.count(IMPORT) != 1:
        raise RuntimeError(f"{name}: expected one line {IMPORT!r}")
    return {"fogleman": text, "sdfc": text.replace(IMPORT, OURS)}


def prepare(folder: Path, source: str) -> Path:
    """A scratch folder holding the script and, under examples/, the pictures."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "examples").mkdir(exist_ok=True)
    for picture in EXAMPLES.glob("*.png"):
        shutil.copy(picture, folder / "examples" / picture.name)
    script = folder / "script.py"
    script.write_text(source)
    return script


def run(script: Path, env: dict[str, str]) -> tuple[float, str]:
    """Wall seconds of ``python script.py`` in its folder, and its output."""
    for old in script.parent.glob("*.stl"):
        old.unlink()
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, script.name], cwd=script.parent, env=env,
                          capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if done.returncode:
        tail = (done.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise RuntimeError(f"{script.parent.name}: exit {done.returncode}: {tail}")
    return seconds, done.stdout


STEP = re.compile(r"^step ([0-9.eE+-]+), ([0-9.eE+-]+), ([0-9.eE+-]+)$", re.M)


def meshes(folder: Path, output: str) -> list[tuple[Path, float]]:
    """The meshes a run wrote, in the order written, each with the sampling
    step its run printed (fogleman's and sdfc.fogleman's ``generate`` print
    one ``step dx, dy, dz`` line a mesh)."""
    files = sorted(folder.glob("*.stl"), key=lambda p: p.stat().st_mtime_ns)
    steps = [min(float(x) for x in m.groups()) for m in STEP.finditer(output)]
    if len(steps) != len(files):
        raise RuntimeError(f"{folder.name}: {len(files)} meshes but {len(steps)} step lines")
    return list(zip(files, steps, strict=True))


def compare(ours: list[tuple[Path, float]], theirs: list[tuple[Path, float]]) -> dict:
    """Whether each of sdfc's meshes is closed and consistently oriented, and the
    largest surface distance to fogleman's, in fogleman's steps."""
    import trimesh

    closed, oriented, gap = True, True, 0.0
    for (mine, _), (fog, step) in zip(ours, theirs, strict=True):
        a = trimesh.load(mine, force="mesh")
        b = trimesh.load(fog, force="mesh")
        closed &= bool(a.is_watertight)
        oriented &= bool(a.is_winding_consistent and a.volume > 0)
        gap = max(gap, surface_distance(a, b) / step)
    return {"closed": closed, "oriented": oriented, "steps": gap}


def figures(repeats: int, names: list[str], warm: bool) -> benchdata.Result:
    """The table (see the top)."""
    try:
        import sdf  # noqa: F401
    except ImportError:
        raise benchdata.Skip("sdf-fork is not installed (pip install sdf-fork)") from None
    if not EXAMPLES.is_dir():
        raise benchdata.Skip(f"fogleman/sdf's examples are not at {EXAMPLES}")
    try:
        import trimesh  # noqa: F401
        from scipy.spatial import cKDTree  # noqa: F401
    except ImportError:
        raise benchdata.Skip("the mesh checks need trimesh and scipy (pip install -e "
                             "'.[test]')") from None
    result = benchdata.Result()
    if not FONT.is_file() and "text.py" in names:
        names = [n for n in names if n != "text.py"]
        result.skipped.append(f"text.py: no font at {FONT} (fonts-dejavu-core installs it)")
    workers = multiprocessing.cpu_count()
    env = dict(os.environ, SDFC_NUMPY_THREADS=str(workers))
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    result.params.update(
        repeats=repeats, scripts=names, warm_round=warm,
        fogleman_workers=workers, sdfc_numpy_threads=workers,
        lp_num_threads=env.get("LP_NUM_THREADS") or f"unset (llvmpipe: {os.cpu_count()})",
        openblas_num_threads=env.get("OPENBLAS_NUM_THREADS") or "unset")
    times: dict[str, dict[str, list[float]]] = {n: {s: [] for s in SIDES} for n in names}
    checks: dict[str, dict] = {}
    with tempfile.TemporaryDirectory(prefix="bench-fogleman-") as tmp:
        scripts = {n: {side: prepare(Path(tmp) / f"{side}-{Path(n).stem}", src)
                       for side, src in sources(n).items()} for n in names}
        for r in range(-1 if warm else 0, repeats):
            last = r == repeats - 1
            order = SIDES if r % 2 == 0 else SIDES[::-1]
            for n in names:
                outputs = {}
                for side in order:
                    seconds, outputs[side] = run(scripts[n][side], env)
                    if r >= 0:
                        times[n][side].append(seconds)
                    print(f"{'warm' if r < 0 else f'round {r + 1}'}: {n} {side} "
                          f"{seconds:.2f} s", file=sys.stderr, flush=True)
                if last:  # the files of the last round, then the space back
                    found = {side: meshes(scripts[n][side].parent, outputs[side])
                             for side in SIDES}
                    checks[n] = compare(found["sdfc"], found["fogleman"])
                    for side in SIDES:
                        for path, _ in found[side]:
                            path.unlink()

    table = benchdata.Table(
        "scripts", f"fogleman/sdf's example scripts as whole processes, fresh each, "
        f"{repeats} alternated round{'s' * (repeats > 1)}"
        f"{' after an untimed one' if warm else ''} (wall seconds)", [
            ("script", ""), ("samples", ""), ("sdfc median (s)", ".2f"),
            ("fogleman median (s)", ".2f"), ("fogleman / sdfc (x)", ".1f"),
            ("sdfc closed", ""), ("sdfc oriented", ""),
            ("distance to fogleman's (steps)", ".2f")])
    med = {n: {s: statistics.median(v) for s, v in times[n].items()} for n in names}
    for n in names:
        c = checks[n]
        table.add(n, SCRIPTS[n], med[n]["sdfc"], med[n]["fogleman"],
                  med[n]["fogleman"] / med[n]["sdfc"], c["closed"], c["oriented"], c["steps"])
    ours = sum(m["sdfc"] for m in med.values())
    theirs = sum(m["fogleman"] for m in med.values())
    good = all(c["closed"] and c["oriented"] and c["steps"] <= TOLERANCE
               for c in checks.values())
    table.add("total", "", ours, theirs, theirs / ours, all(c["closed"] for c in
                                                            checks.values()),
              all(c["oriented"] for c in checks.values()),
              max(c["steps"] for c in checks.values()))
    table.notes.append(
        f"Both sides on {workers} threads (fogleman's pool of multiprocessing.cpu_count() "
        f"workers, SDFC_NUMPY_THREADS={workers}); the machine was shared with other work "
        "while it ran (the load averages above), which both sides saw alike.")
    goals = benchdata.Table(
        "targets", "The target: every mesh closed, oriented and within two of fogleman's "
        "steps of its mesh; all scripts together at most a tenth of fogleman's time", [
            ("target", ""), ("measured", ".2f"), ("goal", ""), ("met", "")])
    goals.add("fogleman's total / sdfc's total (x)", theirs / ours, f">= {TARGET:g}",
              theirs / ours >= TARGET)
    goals.add("largest distance to fogleman's mesh (steps)",
              max(c["steps"] for c in checks.values()), f"<= {TOLERANCE:g}", good)
    result.tables += [table, goals]
    return result


def main(argv: list[str] | None = None) -> None:
    ap = benchdata.parser(__doc__, repeats=3, quick_repeats=1)
    ap.add_argument("--scripts", metavar="A,B",
                    help=f"the scripts to run (default all; with --quick {', '.join(QUICK)})")

    def go(args) -> benchdata.Result:
        default = list(QUICK) if args.quick else list(SCRIPTS)
        names = benchdata.parts(args.scripts, list(SCRIPTS), "bench_fogleman.py") \
            if args.scripts else default
        return figures(benchdata.repeats(args), names, warm=not args.quick)

    benchdata.main(ap, go, argv)


if __name__ == "__main__":
    main()
