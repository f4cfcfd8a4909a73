"""Benchmark: from saving a scene file to the new picture in `sdfc view`'s page.

    python bench/bench_view.py [--size 640x480] [--repeat 3] [SCENE.json]

Runs `sdfc view` on a copy of SCENE (default scenes/showcase.json) and opens
its page in headless Chromium (the system's, through Playwright) with a canvas
of --size.  Each numeric edit changes one radius; each structural edit swaps
a sphere for a box and back.  A run's times go from just before the file is
written to the moments the page showed the draft and the full picture of
that version (each after a pixel read-back that waits for the frame), on one
clock.  Printed, as a Markdown table, the median of --repeat runs of: the
time to the draft picture and to the full one, the part before the page
received the update (watcher, sdfc's build, the event), the browser's shader
link (structural only), the draft's tracing (with a structural edit it
includes the driver compiling the new shader) and its scale (draft pixels per
canvas pixel, a side), and the full frame's tracing (its bands together).
Also the time sdfc takes to build the edited file (parse, load, compile).
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sdfc.view import build  # noqa: E402

FLAGS = ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
         "--disable-gpu-sandbox", "--no-first-run", "--disable-background-networking"]
PANEL = 300


def variants(text: str) -> tuple[list[str], list[str]]:
    """Numeric variants (another radius) and structural ones (another op)."""
    old = '"radius": 0.8'
    if old not in text:
        raise SystemExit("the scene needs a '\"radius\": 0.8' to edit (the showcase has one)")
    numeric = [text.replace(old, '"radius": 0.7', 1), text.replace(old, '"radius": 0.9', 1)]
    sphere = '"op": "sphere",\n            "radius": 0.8'
    if sphere not in text:
        raise SystemExit("the structural edit needs the showcase's sphere of radius 0.8")
    structural = [text.replace(sphere, '"op": "box",\n            "size": [1.1, 1.1, 1.1]', 1),
                  text]
    return numeric, structural


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", nargs="?", default=str(ROOT / "scenes" / "showcase.json"))
    ap.add_argument("--size", default="640x480")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    w, h = (int(x) for x in args.size.split("x"))
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    folder = Path(tempfile.mkdtemp(prefix="sdfc-bench-view-"))
    path = folder / Path(args.scene).name
    original = Path(args.scene).read_text()
    path.write_text(original)
    numeric, structural = variants(original)

    def sdfc_build(text: str) -> float:
        t0 = time.perf_counter()
        build.build(text, str(path))
        return time.perf_counter() - t0

    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-m", "sdfc", "view", str(path), "--port", "0",
                             "--no-browser"], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True, env=env)
    url = proc.stdout.readline().rsplit(" at ", 1)[1].strip()
    rows = []
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=chromium, args=FLAGS)
            page = browser.new_context(bypass_csp=True, viewport={
                "width": w + PANEL, "height": h}).new_page()
            page.goto(url)
            page.wait_for_function("Number(document.body.dataset.sdcFrames) > 0",
                                   timeout=300_000)

            def data(key: str) -> str:
                return page.evaluate(f"document.body.dataset.{key}")

            def one(text: str) -> dict[str, float]:
                version = int(data("sdcVersion"))
                links = int(data("sdcLinks"))
                time.sleep(0.5)  # the last frame's statistics read-back is done
                t0 = time.time()
                path.write_text(text)
                page.wait_for_function(
                    f"Number(document.body.dataset.sdcDraftVersion) > {version}",
                    timeout=300_000, polling=5)
                page.wait_for_function(
                    f"Number(document.body.dataset.sdcDrawnVersion) > {version}",
                    timeout=300_000, polling=5)
                draft = float(data("sdcDraftAt")) / 1000
                drawn = float(data("sdcDrawnAt")) / 1000
                received = float(data("sdcReceivedAt")) / 1000
                relinked = int(data("sdcLinks")) > links
                link = float(data("sdcLinkMs")) / 1000 if relinked else 0.0
                return {"draft": draft - t0, "full": drawn - t0, "server": received - t0,
                        "link": link, "draft_frame": float(data("sdcDraftMs")) / 1000,
                        "scale": float(data("sdcDraftScale")),
                        "frame": float(data("sdcFrameMs")) / 1000}

            for kind, texts in (("numeric", numeric), ("structural", structural)):
                runs = [one(texts[i % len(texts)]) for i in range(args.repeat)]
                compile_s = statistics.median(sdfc_build(texts[i % len(texts)])
                                              for i in range(args.repeat))
                med = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
                rows.append((kind, compile_s, med))
            renderer = page.evaluate(
                "(() => { const g = document.createElement('canvas').getContext('webgl2');"
                " const e = g.getExtension('WEBGL_debug_renderer_info');"
                " return e ? g.getParameter(e.UNMASKED_RENDERER_WEBGL) : '?'; })()")
            browser.close()
    finally:
        path.write_text(original)
        proc.terminate()
        proc.wait()
        shutil.rmtree(folder, ignore_errors=True)
    print(f"{Path(args.scene).name}, canvas {w}x{h}, {renderer}; median of {args.repeat}\n")
    print("| edit | sdfc build (s) | to draft picture (s) | to full picture (s) "
          "| file to page (s) | link (s) | draft frame (s) | draft scale | full frame (s) |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for kind, compile_s, m in rows:
        print(f"| {kind} | {compile_s:.3f} | {m['draft']:.3f} | {m['full']:.3f} | "
              f"{m['server']:.3f} | {m['link']:.3f} | {m['draft_frame']:.3f} | "
              f"{m['scale']:.2f} | {m['frame']:.3f} |")


if __name__ == "__main__":
    main()
