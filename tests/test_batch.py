"""Batch rendering, run as a user runs it: manifests, frames, outputs, failures,
interrupts and resume, shards, worker processes and a Dask cluster."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, run_cli
from PIL import Image

import sdfc
from sdfc.batch import manifest, runner
from sdfc.core import files, outputs
from sdfc.gl import runner as gl
from sdfc.scene import Animation

SHOWCASE = ROOT / "scenes" / "showcase.json"
SPHERE = ROOT / "scenes" / "sphere.json"
BOX = ROOT / "scenes" / "box.json"


def write(path: Path, data: dict) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data))
    return path


def turntable(folder: Path, period: float = 2.0, scene: Path = SHOWCASE) -> Path:
    data = json.loads(scene.read_text())
    data.setdefault("camera", {})["path"] = {"type": "orbit", "period": period}
    return write(folder / f"{scene.stem}_turn.json", data)


def contents(folder: Path) -> dict[str, bytes]:
    """Every file below ``folder`` but reports, by relative path."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and not p.name.endswith("report.json")}


def temporaries(folder: Path) -> list[Path]:
    return [p for p in folder.rglob("*") if p.name.endswith(".tmp")]


def sdfc_process(*args: object) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "sdfc", *map(str, args)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_files(folder: Path, pattern: str, count: int, proc: subprocess.Popen,
                   limit: float = 120.0) -> int:
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline:
        n = len(list(folder.glob(pattern))) if folder.exists() else 0
        if n >= count or proc.poll() is not None:
            return n
        time.sleep(0.005)
    raise AssertionError(f"no {count} files {pattern} in {limit} s")


def worker_processes(parent: int) -> list[int]:
    """Process ids of the spawned workers of ``parent``."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            ppid = int(stat.read_text().rsplit(")", 1)[1].split()[1])
            cmdline = (stat.parent / "cmdline").read_bytes()
        except (OSError, IndexError, ValueError):
            continue
        if ppid == parent and b"spawn_main" in cmdline:
            found.append(int(stat.parent.name))
    return found


# ------------------------------------------------------------------ failures
def test_broken_scene_among_good_ones(tmp_path, gl_ready):
    broken = write(tmp_path / "broken.json", {"scene": {"op": "union", "children": [
        {"op": "sphere", "radius": 1}, {"op": "box", "size": [1, -2, 1]}]}})
    (tmp_path / "garbled.json").write_text('{"scene": {"op": ')
    spin = turntable(tmp_path, scene=SPHERE)
    write(tmp_path / "shrinks.json", {"scene": {"op": "sphere", "radius": [[0, 1], [1, -1]]},
                                      "animation": {"fps": 1}})
    m = write(tmp_path / "m.json", {
        "scenes": [str(SPHERE), "broken.json", "garbled.json", spin.name,
                   {"path": str(BOX), "frames": 0}, "shrinks.json"],
        "frames": "0:3", "sizes": ["32x24"], "aovs": ["color", "mask"],
        "output": "out/{scene}/{frame:04d}.png", "report": "out/report.json",
        "video": {"output": "out/{scene}.gif"}})
    res = run_cli("batch", m, "-q")
    assert res.returncode == 5, res.stderr
    assert res.stderr.splitlines()[-1].startswith(
        "sdfc: error: 4 of 12 jobs and 1 of 4 videos or contact sheets failed")
    out = tmp_path / "out"
    report = json.loads((out / "report.json").read_text())
    assert report["status"] == "failed" and report["summary"]["ok"] == 8
    shrinks = [j for j in report["jobs"] if j["scene"] == "shrinks"]
    assert [j["status"] for j in shrinks] == ["ok", "failed", "failed"]
    assert shrinks[1]["error"] == f"{tmp_path / 'shrinks.json'} at t=1 s: /scene/radius: " \
                                  "a finite number > 0, got -1.0"
    videos = {Path(v["output"]).name: (v["status"], v["error"]) for v in report["sequences"]}
    assert videos["shrinks.gif"] == ("failed", "2 of its 3 frames failed")
    assert videos["sphere.gif"] == ("ok", None) and (out / "sphere.gif").exists()
    assert not (out / "shrinks.gif").exists()
    bad = {j["scene"]: j["error"] for j in report["jobs"] if j["status"] == "failed"}
    assert bad["broken"] == f"{broken}: /scene/children/1/size: an array of 3 finite numbers " \
                            "> 0, got [1, -2, 1]"
    assert bad["garbled"].startswith(f"{tmp_path / 'garbled.json'}: /: valid JSON (line 1")
    # every good output is there and whole; nothing of the broken scenes
    good = sorted(str(p.relative_to(out)) for p in out.rglob("*.png"))
    assert good == sorted([f"{s}/{f:04d}{x}.png" for s in ("box", "sphere", "sphere_turn")
                           for f in ((0,) if s == "box" else (0, 1, 2)) for x in ("", ".mask")]
                          + ["shrinks/0000.png", "shrinks/0000.mask.png"])
    for path in out.rglob("*.png"):
        assert outputs.is_complete(path)
        assert Image.open(path).size == (32, 24)
    expected = sdfc.load(SPHERE).render(32, 24)["color"]
    assert (out / "sphere" / "0002.png").read_bytes() == outputs.png(expected, level=1)
    # the failures are also said on standard error, one line each
    assert sum(": failed: " in line for line in res.stderr.splitlines()) == 4
    assert "shrinks.gif: not made: 2 of its 3 frames failed" in res.stderr


def test_bad_manifests_are_one_line_exit_2_naming_file_and_path(tmp_path):
    cases = [
        ({"scenes": []}, "/scenes: a non-empty array of scene files"),
        ({"scenes": ["a.json"], "frame": "0:3"}, "/frame: unknown manifest field 'frame' (did "
         "you mean 'frames'?); expected one of the manifest fields scenes, frames,"),
        ({"scenes": ["a.json"], "frames": "3:1"}, "/frames: frames start >= 0, stop > start"),
        ({"scenes": ["a.json"], "frames": "x"}, '/frames: frames as "start:stop[:step]"'),
        ({"scenes": ["a.json"], "output": "o/{scene}/{frm}.png"},
         "/output: placeholders among {scene}, {dir}, {camera}, {params}, {size}, {width}, "
         "{height}, {frame}, {time}, {aov}, got '{frm}' (did you mean '{frame}'?)"),
        ({"scenes": ["a.json"], "aovs": ["colour"]}, "/aovs/0: unknown AOV 'colour' (did you "
         "mean 'color'?); expected one of color, depth"),
        ({"scenes": ["a.json"], "sizes": ["32x"]}, '/sizes/0: a size "WIDTHxHEIGHT"'),
        ({"scenes": ["a.json"], "bits": 12}, "/bits: 8 or 16"),
        ({"scenes": ["a.json"], "compression": 10}, "/compression: a PNG compression level"),
        ({"scenes": ["a.json"], "cameras": [{"name": "a b"}]}, "/cameras/0/name: a name of"),
        ({"scenes": ["a.json"], "cameras": [{"name": "c", "fov": 0}]},
         "/cameras/0/fov: a finite number > 0"),
        ({"scenes": ["a.json"], "params": [{"name": "p", "set": {"scene/radius": 1}}]},
         "/params/0/set: JSON pointers into the scene file"),
        ({"scenes": ["a.json"], "video": {"output": "v.avi"}},
         "/video/output: a file name ending in .gif or .mp4"),
        ({"scenes": ["a.json"], "video": {"output": "v-{frame}.gif"}},
         "/video/output: placeholders among {scene}, {dir}, {camera}, {params}, {size}, "
         "{width}, {height}, got '{frame}'"),
        ({"scenes": ["a.json"], "aovs": ["depth"], "contact_sheet": {"output": "s.png"}},
         '/contact_sheet: "color" among the aovs'),
        ({"scenes": ["a.json", "b/a.json"]}, "/scenes/1: a scene name of its own"),
        ({"scenes": ["a.json"], "frames": "0:2", "output": "out/{scene}.png"},
         "/output: a pattern that gives each job its own files"),
    ]
    write(tmp_path / "a.json", {"scene": {"op": "sphere", "radius": 1}})
    write(tmp_path / "b" / "a.json", {"scene": {"op": "sphere", "radius": 1}})
    m = tmp_path / "m.json"
    for data, message in cases:
        write(m, data)
        with pytest.raises(sdfc.SceneError) as err:
            manifest.load(m)
        assert str(err.value).startswith(f"{m}: {message}"), (message, str(err.value))
        assert "\n" not in str(err.value)
    for data, message in cases[1:3]:  # as the command line says it
        write(m, data)
        res = run_cli("batch", m)
        assert res.returncode == 2, (data, res.stderr)
        assert res.stderr.startswith(f"sdfc: error: {m}: {message}"), res.stderr
        assert len(res.stderr.strip().splitlines()) == 1
    (tmp_path / "m.json").write_text("[1, 2")
    res = run_cli("batch", tmp_path / "m.json")
    assert res.returncode == 2 and "/: valid JSON" in res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "b", "m.json"]
    res = run_cli("batch", tmp_path / "m.json", "--shard", "4/3")
    assert res.returncode == 2


def test_a_setting_that_does_not_fit_one_scene_fails_only_that_scene(tmp_path, gl_ready):
    m = write(tmp_path / "m.json", {
        "scenes": [str(SPHERE), str(SHOWCASE)], "sizes": [[16, 12]],
        "params": [{"name": "small", "set": {"/scene/children/1/color": [0, 0, 1],
                                             "/render/ambient": 0.5}}],
        "output": "{scene}.png"})
    res = run_cli("batch", m, "-q")
    assert res.returncode == 5
    report = json.loads((tmp_path / "m.report.json").read_text())
    status = {j["scene"]: (j["status"], j["error"]) for j in report["jobs"]}
    assert status["showcase"] == ("ok", None)
    assert status["sphere"][1].startswith(f"{m}: /params/0/set/~1scene~1children~11~1color: "
                                          "a pointer to a value of the scene")
    # the parameter really was set: ambient 0.5 and a blue box
    data = json.loads(SHOWCASE.read_text())
    data["scene"]["children"][1]["color"] = [0, 0, 1]
    data["render"]["ambient"] = 0.5
    expected = sdfc.load(data).render(16, 12)["color"]
    assert (tmp_path / "showcase.png").read_bytes() == outputs.png(expected, level=1)


# ------------------------------------------------------------------ animation
def test_animated_frame_equals_the_scene_set_by_hand(tmp_path, gl_ready):
    data = json.loads(SHOWCASE.read_text())
    data["scene"]["children"][1]["children"][1]["radius"] = {
        "keys": [[0, 0.5], [1, 1.0]], "interpolation": "smooth"}
    data["scene"]["children"][2]["offset"] = [[0, [-1.8, -0.4, 0.2]], [1, [-1.8, 0.6, 0.2]]]
    data["animation"] = {"duration": 1, "fps": 4}
    scene = write(tmp_path / "anim.json", data)
    res = run_cli("render", scene, "--frames", "all", "--size", "40x30", "-o",
                  tmp_path / "out" / "{frame}.png", "--aov", "color", "--aov", "depth_raw",
                  "--report", tmp_path / "report.json")
    assert res.returncode == 0, res.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        f"{f}{x}" for f in range(4) for x in (".depth_raw.npy", ".png")]
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["summary"]["programs_compiled"] == 1  # four frames, one compile
    # frame 2 is t = 0.5 s: smoothstep(0.5) = 0.5, so radius 0.75 and offset y 0.1
    by_hand = json.loads(SHOWCASE.read_text())
    by_hand["scene"]["children"][1]["children"][1]["radius"] = 0.75
    by_hand["scene"]["children"][2]["offset"] = [-1.8, 0.1, 0.2]
    image = sdfc.load(by_hand).render(40, 30)
    assert (tmp_path / "out" / "2.png").read_bytes() == outputs.png(image["color"], level=1)
    depth = np.load(tmp_path / "out" / "2.depth_raw.npy")
    assert np.array_equal(depth, image["depth"])
    # and frame 0 has the keys' first values
    by_hand["scene"]["children"][1]["children"][1]["radius"] = 0.5
    by_hand["scene"]["children"][2]["offset"] = [-1.8, -0.4, 0.2]
    assert (tmp_path / "out" / "0.png").read_bytes() == \
        outputs.png(sdfc.load(by_hand).render(40, 30)["color"], level=1)
    assert (tmp_path / "out" / "1.png").read_bytes() != (tmp_path / "out" / "2.png").read_bytes()


def test_orbit_frame_equals_the_camera_set_by_hand(tmp_path, gl_ready):
    spin = turntable(tmp_path, period=4.0)
    res = run_cli("render", spin, "--frames", "24", "--size", "40x30", "-o",
                  tmp_path / "f.png", "-q")
    assert res.returncode == 0, res.stderr
    # frame 24 at 24 fps is t = 1 s, a quarter turn: eye (3.2, 2.2, 4.6) -> (4.6, 2.2, -3.2)
    data = json.loads(SHOWCASE.read_text())
    data["camera"]["eye"] = [4.6, 2.2, -3.2]
    expected = np.round(sdfc.load(data).render(40, 30)["color"] * 255)
    got = np.asarray(Image.open(tmp_path / "f.png"), dtype=np.float64)
    assert np.mean(np.abs(got - expected) <= 1) >= 0.999


def test_one_compile_per_topology_for_the_whole_batch(tmp_path, gl_ready):
    spin = turntable(tmp_path)
    plan = manifest.plan({"scenes": [str(spin), {"path": str(SPHERE), "frames": 0}],
                          "frames": "0:6",
                          "sizes": ["16x12"], "output": "{scene}/{frame}.png"}, tmp_path)
    from sdfc.batch import runner as batch

    before = gl.program_count()
    outcome = batch.run(plan, batch.InProcess())
    assert outcome.exit_code == 0 and outcome.report["summary"]["ok"] == 7
    # two topologies (the showcase, a sphere): at most two new programs for 7 frames
    assert gl.program_count() - before <= 2
    assert sum(j["compiled"] for j in outcome.report["jobs"]) == gl.program_count() - before
    again = batch.run(plan, batch.InProcess())
    assert again.report["summary"]["programs_compiled"] == 0


# ------------------------------------------------------------------ outputs
def test_aovs_videos_and_contact_sheet(tmp_path, gl_ready):
    spin = turntable(tmp_path, period=1.0)
    m = write(tmp_path / "m.json", {
        "scenes": [str(spin)], "frames": "0:24:6", "sizes": ["34x22"], "bits": 16,
        "compression": 6,
        "aovs": list(outputs.AOVS), "depth_range": [0, 20],
        "output": "out/{aov}/{frame:03d}.png",
        "video": [{"output": "out/{scene}.gif", "fps": 10}, {"output": "out/{scene}.mp4"}],
        "contact_sheet": {"output": "out/{scene}_sheet.png", "columns": 2, "width": 30}})
    res = run_cli("batch", m, "-q")
    assert res.returncode == 0, res.stderr
    out = tmp_path / "out"
    names = {aov: sorted(p.name for p in (out / aov).iterdir()) for aov in outputs.AOVS}
    assert names["color"] == ["000.png", "006.png", "012.png", "018.png"]
    assert names["depth_raw"] == ["000.npy", "006.npy", "012.npy", "018.npy"]
    scene = Animation.load(spin).frame(12)
    # A curvature AOV among them: the job traces with curvature on (wider taps).
    image = scene.render(34, 22, curvature=True)
    png16 = (out / "color" / "012.png").read_bytes()
    assert png16[24:26] == bytes([16, 2])  # IHDR: 16 bits per channel, RGB
    assert png16 == outputs.png(image["color"], 16, level=6)
    assert png16 != outputs.png(image["color"], 16, level=1)  # the level reached the encoder
    depth16 = np.asarray(Image.open(out / "depth" / "012.png")).astype(np.float64)
    hit = image["hit"]
    near = np.minimum(image["depth"][hit], 20)  # the far plane goes past the range
    assert np.allclose(depth16[hit] / 65535 * 20, near, atol=20 / 65535)
    assert np.all(depth16[~hit] == 65535)
    assert np.array_equal(np.load(out / "depth_raw" / "012.npy"), image["depth"])
    mask = np.asarray(Image.open(out / "mask" / "012.png"))
    assert np.array_equal(mask == 255, hit) and set(np.unique(mask)) <= {0, 255}
    steps = np.asarray(Image.open(out / "steps" / "012.png"))
    assert np.array_equal(steps, image["steps"])
    gif = Image.open(out / "showcase_turn.gif")
    assert gif.n_frames == 4 and gif.size == (34, 22) and gif.info["duration"] == 100
    import imageio.v3 as iio

    video = iio.imread(out / "showcase_turn.mp4", plugin="FFMPEG")
    assert video.shape == (4, 22, 34, 3)
    first = outputs.read_rgb8(out / "color" / "000.png").astype(int)
    assert np.mean(np.abs(video[0].astype(int) - first)) < 8   # lossy, but that frame
    sheet = Image.open(out / "showcase_turn_sheet.png")
    assert sheet.size[0] == 2 * (30 + 4) + 4 and sheet.size[1] > 2 * 20


def test_png_images_round_trip():
    """Every PNG sdfc writes comes from sdfc.core.outputs and reads back as it was
    given: 8-bit RGB and greyscale through Pillow, 16-bit greyscale too, 16-bit
    RGB through read_rgb8, a contact sheet as the picture it holds."""
    rng = np.random.default_rng(4)
    rgb = rng.uniform(0, 1, (6, 9, 3))
    back = np.asarray(Image.open(io.BytesIO(outputs.png(rgb))))
    assert back.dtype == np.uint8 and np.array_equal(back, np.round(rgb * 255))
    grey8 = rng.integers(0, 256, (5, 4), dtype=np.uint8)
    assert np.array_equal(np.asarray(Image.open(io.BytesIO(outputs.png_uint(grey8)))), grey8)
    grey16 = rng.integers(0, 65536, (5, 4), dtype=np.uint16)
    with Image.open(io.BytesIO(outputs.png_uint(grey16))) as im:
        assert im.mode.startswith("I") and np.array_equal(np.asarray(im), grey16)
    frame = rng.integers(0, 256, (20, 30, 3), dtype=np.uint8)
    with Image.open(io.BytesIO(outputs.contact_sheet([frame], [""], width=30))) as im:
        assert im.size == (38, 28)
        assert np.array_equal(np.asarray(im.convert("RGB"))[4:24, 4:34], frame)


def test_png_files_have_one_encoder():
    """No module of sdfc but sdfc/core/outputs.py encodes a PNG itself."""
    package = ROOT / "sdfc"
    for path in sorted(package.rglob("*.py")):
        if path == package / "core" / "outputs.py":
            continue
        text = path.read_text()
        for needle in ("import zlib", "import png", 'format="PNG"', "format='PNG'",
                       "pypng", "b\"IHDR\"", ".save(buf"):
            assert needle not in text, f"{path.relative_to(ROOT)} writes PNGs ({needle})"


def test_outputs_are_deterministic_and_checked_whole(tmp_path):
    import png

    rgb = np.random.default_rng(1).uniform(0, 1, (5, 7, 3))
    assert outputs.png(rgb, 16) == outputs.png(rgb, 16)
    path = tmp_path / "x.png"
    path.write_bytes(outputs.png(rgb, 16))
    w, h, rows, info = png.Reader(filename=str(path)).asDirect()
    back = np.vstack([np.asarray(r) for r in rows]).reshape(h, w, 3)
    assert info["bitdepth"] == 16 and np.array_equal(back, np.round(rgb * 65535))
    assert outputs.read_rgb8(path).tolist() == np.round(rgb * 255).astype(np.uint8).tolist()
    assert outputs.is_complete(path)
    path.write_bytes(outputs.png(rgb)[:-4])
    assert not outputs.is_complete(path)
    npy = tmp_path / "x.npy"
    npy.write_bytes(outputs.npy(np.ones((3, 4), np.float32)))
    assert outputs.is_complete(npy)
    npy.write_bytes(npy.read_bytes()[:-1])
    assert not outputs.is_complete(npy) and not outputs.is_complete(tmp_path / "none.png")


# ------------------------------------------------------------------ nothing lost
def test_killed_batch_resumed_equals_an_uninterrupted_run(tmp_path, gl_ready):
    spin = turntable(tmp_path)
    m = write(tmp_path / "m.json", {"scenes": [str(spin)], "frames": "0:60",
                                    "sizes": ["40x30"], "aovs": ["color", "depth_raw"],
                                    "output": "out/{frame:04d}.png"})
    out = tmp_path / "out"
    proc = sdfc_process("batch", m)
    done = wait_for_files(out, "*.npy", 5, proc)
    proc.kill()
    proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL and done < 60
    # A SIGKILL can land in the middle of a write: that file is still under its
    # temporary name (swept by the next run); every file under its own name is whole.
    partial = {k: v for k, v in contents(out).items() if not k.endswith(".tmp")}
    assert 5 <= len(partial) < 120
    for name in partial:
        assert outputs.is_complete(out / name), name
    # a writer killed in the middle of a file leaves its temporary file behind
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    leftover = out / f".0059.png.sdfc-{dead}@{files._HOST}.abc123.tmp"
    leftover.write_bytes(b"half a png")
    res = run_cli("batch", m, "--resume")
    assert res.returncode == 0, res.stderr
    report = json.loads((tmp_path / "m.report.json").read_text())
    assert report["summary"]["skipped"] >= len(partial) // 2 - 1
    assert report["summary"]["ok"] + report["summary"]["skipped"] == 60
    assert not temporaries(tmp_path)
    resumed = contents(out)
    res = run_cli("batch", m, "--report", tmp_path / "whole.json")
    assert res.returncode == 0, res.stderr
    assert contents(out) == resumed and len(resumed) == 120


def start_two_workers(tmp_path, size: str, written: int):
    """A 60-frame turntable batch on 2 workers, run until ``written`` frames
    exist: (scene file, manifest, output folder, process, frames written)."""
    spin = turntable(tmp_path)
    m = write(tmp_path / "m.json", {"scenes": [str(spin)], "frames": "0:60",
                                    "sizes": [size], "output": "out/{frame:04d}.png"})
    out = tmp_path / "out"
    proc = sdfc_process("batch", m, "--jobs", "2")
    return spin, m, out, proc, wait_for_files(out, "*.png", written, proc)


def test_sigterm_stops_workers_cleanly_and_resume_completes(tmp_path, gl_ready):
    spin, m, out, proc, done = start_two_workers(tmp_path, "40x30", 6)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert done < 60 and "stopped by SIGTERM" in err and "--resume" in err
    report = json.loads((tmp_path / "m.report.json").read_text())
    assert report["status"] == "interrupted" and report["summary"]["not_run"] > 0
    assert not temporaries(tmp_path)
    for path in out.iterdir():
        assert outputs.is_complete(path)
    res = run_cli("batch", m, "--jobs", "2", "--resume", "-q")
    assert res.returncode == 0, res.stderr
    resumed = contents(out)
    whole = tmp_path / "whole"
    m2 = write(tmp_path / "m2.json", {"scenes": [str(spin)], "frames": "0:60",
                                      "sizes": ["40x30"], "output": "whole/{frame:04d}.png"})
    res = run_cli("batch", m2, "-q")  # in one process: the same bytes as 2 workers
    assert res.returncode == 0, res.stderr
    assert contents(whole) == resumed and len(resumed) == 60


def finish(proc: subprocess.Popen, timeout: float) -> str:
    """The standard error of ``proc`` once it ends; if it has not ended within
    ``timeout`` seconds, it and its workers print their stacks (SIGUSR1), it is
    killed and the test fails with them."""
    try:
        return proc.communicate(timeout=timeout)[1]
    except subprocess.TimeoutExpired:
        for pid in (proc.pid, *worker_processes(proc.pid)):
            os.kill(pid, signal.SIGUSR1)
        time.sleep(3)
        proc.kill()
        err = proc.communicate()[1]
        pytest.fail(f"the batch did not end in {timeout} s; its stacks:\n{err[-20000:]}")


def test_sigusr1_shows_the_stacks_and_the_batch_goes_on(tmp_path, gl_ready):
    _, _, out, proc, _ = start_two_workers(tmp_path, "40x30", 2)
    workers = worker_processes(proc.pid)
    assert len(workers) == 2
    for pid in (proc.pid, workers[0]):
        os.kill(pid, signal.SIGUSR1)
    err = finish(proc, 300)
    assert proc.returncode == 0, err
    # faulthandler's dump of each thread: the batch's main thread waits on its
    # workers, the worker's runs a job or waits for one.
    assert err.count("Current thread 0x") == 2, err
    assert "sdfc/batch/runner.py" in err and "concurrent/futures" in err, err
    assert sorted(p.name for p in out.iterdir()) == [f"{f:04d}.png" for f in range(60)]


def test_a_killed_worker_loses_nothing(tmp_path, gl_ready):
    _, _, out, proc, _ = start_two_workers(tmp_path, "48x36", 4)
    workers = worker_processes(proc.pid)
    assert workers, proc.communicate()[1]
    os.kill(workers[0], signal.SIGKILL)
    err = finish(proc, 240)
    assert proc.returncode == 0, err   # the jobs it held ran again elsewhere
    assert not temporaries(tmp_path)
    assert sorted(p.name for p in out.iterdir()) == [f"{f:04d}.png" for f in range(60)]
    assert all(outputs.is_complete(p) for p in out.iterdir())


def _die_holding_the_result_lock(marker: str) -> None:
    """A worker's job: once its sibling is busy (``marker`` exists), take the
    lock of the pool's result queue and die holding it, as a worker killed
    while it sends a result back does."""
    while not os.path.exists(marker):
        time.sleep(0.01)
    frame = sys._getframe()
    while frame.f_code.co_name != "_process_worker":
        frame = frame.f_back
    frame.f_locals["result_queue"]._wlock.acquire()
    os.kill(os.getpid(), signal.SIGKILL)


def _busy(marker: str) -> None:
    Path(marker).touch()
    time.sleep(60)  # still in its job when its sibling dies: the reap ends it


def test_a_new_pool_starts_every_worker_and_its_watcher_before_a_job():
    """Spawned by the submits, a worker can join the pool after its manager
    thread has listed the workers whose death it waits for: that worker's
    death then wakes nothing, and the batch hangs where it held the result
    queue's lock (the test below, at the wrong moment)."""
    ex = runner.Processes(2)
    try:
        pool = ex._new_pool()
        assert len(pool._processes) == 2
        assert pool._executor_manager_thread.is_alive()
        assert pool.submit(os.getpid).result(timeout=120) in pool._processes
        assert len(pool._processes) == 2
    finally:
        ex.close()


def test_a_pool_for_fewer_jobs_than_workers_starts_one_worker_a_job(tmp_path, gl_ready):
    plan = manifest.plan({"scenes": [str(SPHERE)], "frames": 0, "sizes": ["16x12"],
                          "output": "{frame}.png"}, tmp_path)
    assert len(plan.jobs) == 1
    ex = runner.Processes(3)
    try:
        results = list(ex.run(plan.jobs))
        assert [r["status"] for r in results] == ["ok"]
        assert len(ex._pool._processes) == 1
    finally:
        ex.close()


def test_the_pool_after_a_death_has_no_more_workers_than_jobs_left(tmp_path, gl_ready):
    plan = manifest.plan({"scenes": [str(SPHERE)], "frames": 0, "sizes": ["16x12"],
                          "output": "{frame}.png"}, tmp_path)
    ex = runner.Processes(3)
    try:
        first = ex._new_pool(len(plan.jobs))
        for p in first._processes.values():  # the job then runs in a new pool
            p.kill()
        assert [r["status"] for r in ex.run(plan.jobs)] == ["ok"]
        assert ex._pool is not first and len(ex._pool._processes) == 1
    finally:
        ex.close()


def test_a_worker_left_waiting_on_a_dead_siblings_lock_is_reaped(tmp_path, monkeypatch):
    """The sibling ends its job at the pool's SIGTERM, then waits forever on the
    lock to send that back; the broken pool's shutdown waited for it."""
    monkeypatch.setattr(runner, "REAP_SECONDS", 1.0)
    ex = runner.Processes(2)
    pool = ex._new_pool()
    marker = str(tmp_path / "busy")
    futures = [pool.submit(_die_holding_the_result_lock, marker), pool.submit(_busy, marker)]
    wait(futures, timeout=120)
    assert all(isinstance(f.exception(), BrokenProcessPool) for f in futures)
    stuck = list(pool._processes.values())
    renewed = threading.Event()
    threading.Thread(target=lambda: (ex._new_pool(), renewed.set()), daemon=True).start()
    if not renewed.wait(60):
        for p in stuck:
            p.kill()
        pytest.fail("the broken pool's shutdown waits for a worker that never ends")
    assert not any(p.is_alive() for p in stuck)
    ex.close()


def test_workers_end_with_a_killed_batch(tmp_path, gl_ready):
    spin = turntable(tmp_path)
    m = write(tmp_path / "m.json", {"scenes": [str(spin)], "frames": "0:60",
                                    "sizes": ["40x30"], "output": "out/{frame:04d}.png"})
    proc = sdfc_process("batch", m, "--jobs", "2")
    wait_for_files(tmp_path / "out", "*.png", 2, proc)
    workers = worker_processes(proc.pid)
    assert len(workers) == 2
    proc.kill()
    proc.communicate(timeout=60)  # the workers hold its pipes: they must end too
    deadline = time.monotonic() + 20
    while any(Path(f"/proc/{w}").exists() for w in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(Path(f"/proc/{w}/cmdline").exists() and b"spawn_main" in
                   Path(f"/proc/{w}/cmdline").read_bytes() for w in workers)
    res = run_cli("batch", m, "--resume", "-q")
    assert res.returncode == 0 and not temporaries(tmp_path)
    assert len(list((tmp_path / "out").iterdir())) == 60
    # killed while its workers are still starting up: they end too
    proc = sdfc_process("batch", m, "--jobs", "2")
    deadline = time.monotonic() + 60
    while not (workers := worker_processes(proc.pid)) and time.monotonic() < deadline:
        time.sleep(0.002)
    assert workers
    proc.kill()
    proc.communicate(timeout=60)


# ------------------------------------------------------------------ many machines
def test_shards_together_are_the_whole_batch(tmp_path, gl_ready):
    spin = turntable(tmp_path)
    batch_def = {"scenes": [str(spin), str(SPHERE)], "frames": "0:5", "sizes": ["24x16"],
                 "cameras": [{"name": "near"}, {"name": "far", "eye": [0, 3, 9]}],
                 "output": "{dest}/{scene}/{camera}/{frame}.png"}
    for dest in ("whole", "shards"):
        data = dict(batch_def, output=batch_def["output"].replace("{dest}", dest))
        write(tmp_path / f"{dest}.json", data)
    res = run_cli("batch", tmp_path / "whole.json", "-q")
    assert res.returncode == 0, res.stderr
    owners: dict[str, int] = {}
    for k in (1, 2, 3):
        listed = run_cli("batch", tmp_path / "shards.json", "--shard", f"{k}/3", "--dry-run")
        assert listed.returncode == 0
        res = run_cli("batch", tmp_path / "shards.json", "--shard", f"{k}/3", "-q")
        assert res.returncode == 0, res.stderr
        report = json.loads((tmp_path / f"shards.report.shard-{k}-of-3.json").read_text())
        assert report["shard"] == f"{k}/3"
        for job in report["jobs"]:
            assert job["status"] == "ok"
            for path in job["outputs"].values():
                assert path not in owners, "shards overlap"
                owners[path] = k
    assert len(owners) == 20 and set(owners.values()) == {1, 2, 3}
    assert contents(tmp_path / "shards") == contents(tmp_path / "whole")


def test_dask_executor_writes_the_same_files_as_the_local_one(tmp_path, gl_ready):
    import distributed

    spin = turntable(tmp_path)
    for dest in ("local", "dask"):
        write(tmp_path / f"{dest}.json", {"scenes": [str(spin), str(BOX)], "frames": "0:8",
                                          "sizes": ["32x24"], "aovs": ["color", "depth_raw"],
                                          "output": dest + "/{scene}/{frame:02d}.png",
                                          "video": {"output": dest + "/{scene}.gif"}})
    res = run_cli("batch", tmp_path / "local.json", "-q")
    assert res.returncode == 0, res.stderr
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=2, processes=True,
                                       host="127.0.0.1", scheduler_port=0,
                                       dashboard_address=":0", silence_logs=40)
    try:
        res = run_cli("batch", tmp_path / "dask.json", "--scheduler",
                      cluster.scheduler_address, "-q")
    finally:
        cluster.close(timeout=30)
    assert res.returncode == 0, res.stderr
    report = json.loads((tmp_path / "dask.report.json").read_text())
    assert report["executor"].startswith("Dask at tcp://127.0.0.1:")
    assert report["summary"]["ok"] == 16
    # workers keep their programs: at most one compile per topology per worker
    assert report["summary"]["programs_compiled"] <= 2 * 2
    assert len({j["worker"] for j in report["jobs"]}) <= 2
    assert contents(tmp_path / "dask") == contents(tmp_path / "local")
    assert len(contents(tmp_path / "local")) == 2 * 16 + 2


def test_scheduler_that_cannot_be_reached_is_a_usage_error(tmp_path):
    write(tmp_path / "a.json", {"scene": {"op": "sphere", "radius": 1}})
    m = write(tmp_path / "m.json", {"scenes": ["a.json"]})
    res = run_cli("batch", m, "--scheduler", "tcp://127.0.0.1:9", "-q")
    assert res.returncode == 2 and "cannot reach the Dask scheduler" in res.stderr
    res = run_cli("batch", m, "--scheduler", "tcp://127.0.0.1:9", "--jobs", "2")
    assert res.returncode == 2


# ------------------------------------------------------------------ command line
def test_render_short_form(tmp_path, gl_ready):
    res = run_cli("render", SPHERE, BOX, "-o", tmp_path / "{scene}.png", "--size", "20x10")
    assert res.returncode == 0, res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["box.png", "sphere.png"]
    assert (tmp_path / "box.png").read_bytes() == \
        outputs.png(sdfc.load(BOX).render(20, 10)["color"], level=1)
    assert "[2/2]" in res.stderr  # a log line per job off a terminal
    res = run_cli("render", SPHERE, BOX, "-o", tmp_path / "same.png")
    assert res.returncode == 2 and "-o/--output: expected a pattern" in res.stderr
    res = run_cli("render", SPHERE, "--frames", "5:2")
    assert res.returncode == 2 and res.stderr.startswith("sdfc: error: --frames: expected")
    res = run_cli("render", SPHERE, "--frames", "0:2", "--shard", "x")
    assert res.returncode == 2 and "--shard" in res.stderr
    for cmd in (("batch", "--help"), ("render", "--help")):
        res = run_cli(*cmd)
        assert res.returncode == 0 and "--resume" in res.stdout and "--jobs" in res.stdout


def test_render_of_an_animated_scene_without_frames_is_frame_0(tmp_path, gl_ready):
    spin = ROOT / "examples" / "spin.json"
    res = run_cli("render", spin, "-o", tmp_path / "spin.png", "--size", "32x24")
    assert res.returncode == 0, res.stderr
    image = Animation.load(spin).frame(0).render(32, 24)["color"]
    assert np.array_equal(np.asarray(Image.open(tmp_path / "spin.png")),
                          np.round(np.clip(image, 0, 1) * 255).astype(np.uint8))
    bad = write(tmp_path / "bad.json", {"scene": {"op": "sphere",
                                                  "radius": [[0, 1], [0.5, 2], [0.5, 3]]}})
    res = run_cli("render", bad, "-o", tmp_path / "bad.png")
    assert res.returncode == 2
    assert res.stderr.strip() == (f"sdfc: error: {bad}: /scene/radius/2/0: a time later than "
                                  "the previous key's (0.5), got 0.5")
    assert not (tmp_path / "bad.png").exists()


def test_progress_bar_on_a_terminal_log_lines_otherwise():
    from sdfc.batch.runner import Progress

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    row = {"id": "s/default/default/8x8/0", "status": "ok", "error": None,
           "timings": {"total_s": 0.01}}
    term = Terminal()
    bar = Progress(3, stream=term)
    for _ in range(3):
        bar.update(row)
    bar.update({**row, "status": "failed", "error": "boom"})
    bar.close()
    text = term.getvalue()
    assert "3/3" in text and "frame/s" in text and "sdfc: [4/3]" in text and "boom" in text
    log = io.StringIO()
    lines = Progress(2, stream=log)
    lines.update(row)
    assert log.getvalue() == "sdfc: [1/2] s/default/default/8x8/0: ok (0.01 s)\n"
    quiet = io.StringIO()
    q = Progress(2, quiet=True, stream=quiet)
    q.update(row)
    q.update({**row, "status": "failed", "error": "boom"})
    assert quiet.getvalue() == "sdfc: [2/2] s/default/default/8x8/0: failed: boom\n"


def test_readme_documents_every_field_and_its_examples_parse():
    from sdfc.frontend import animation

    batch_part = (ROOT / "docs" / "batch.md").read_text()
    for name in manifest.FIELDS + outputs.AOVS:
        assert f"| `{name}` |" in batch_part, name
    anim_part = (ROOT / "docs" / "animation.md").read_text()
    for name in animation.INTERPOLATIONS + animation.PATH_TYPES + animation.KEY_FIELDS:
        assert f"`{name}`" in anim_part, name
    for p in animation.PATH_FIELDS + animation.ANIMATION_FIELDS:
        assert f"`{p.name}`" in anim_part, p.name
    plan = manifest.load(ROOT / "examples" / "turntable.json")
    assert len(plan.jobs) == 2 * 96 and len(plan.sequences) == 4
    spin = Animation.load(ROOT / "examples" / "spin.json")
    assert spin.frames == range(96) and spin.frame(50).camera.eye != spin.frame(0).camera.eye


def test_readme_examples_are_valid():
    import re

    anim_part = (ROOT / "docs" / "animation.md").read_text()
    batch_part = (ROOT / "docs" / "batch.md").read_text()
    (scene_text,) = re.findall(r"```json\n(.*?)```", anim_part, re.S)
    anim = Animation(json.loads(scene_text))
    assert anim.frames == range(96) and anim.scene(1.5).root.op == "union"
    (manifest_text,) = re.findall(r"```json\n(.*?)```", batch_part, re.S)
    plan = manifest.plan(json.loads(manifest_text), ROOT)
    assert {j.scene for j in plan.jobs} == {"showcase", "spin"}


def test_device_pinning(tmp_path, gl_ready):
    m = write(tmp_path / "m.json", {"scenes": [str(SPHERE)], "frames": "0:4",
                                    "sizes": ["16x12"], "output": "{frame}.png"})
    res = run_cli("batch", m, "--jobs", "2", "--device", "0", "-q")
    assert res.returncode == 0, res.stderr
    report = json.loads((tmp_path / "m.report.json").read_text())
    assert report["executor"] == "2 worker processes on devices 0"
    # a device that is not there: no GL context, exit 3, the report says so
    res = run_cli("batch", m, "--device", "99")
    assert res.returncode == 3, res.stderr
    assert "device index 99" in res.stderr.splitlines()[-1]
    assert json.loads((tmp_path / "m.report.json").read_text())["status"] == "no GL context"
    res = run_cli("batch", m, "--device", "x")
    assert res.returncode == 2 and "--device" in res.stderr
