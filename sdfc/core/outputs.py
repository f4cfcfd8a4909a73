"""Encoding a render's images (AOVs) and frame sequences into files.

Every encoder returns bytes; the caller writes them with ``files.write_bytes``
(temporary name, then rename), so no reader ever sees half a file.  Encodings
are deterministic: the same arrays give the same bytes.

AOVs (arbitrary output variables) of a render and their files: see ``AOV_DOC``;
``sdfc render --aov`` also takes the groups of ``AOV_GROUPS``.
"""

from __future__ import annotations

import io
import json
import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from . import lazy
from .errors import UsageError, did_you_mean, quote
from .literals import literal32
from .shading import CURVATURE_CONCAVE, CURVATURE_CONVEX, CURVATURE_FLAT

AOVS = ("color", "depth", "depth_raw", "normal", "steps", "steps_heat", "evals", "mask",
        "curvature", "curvature_raw")
AOV_DOC = {
    "color": "RGB PNG, 8 or 16 bits per channel",
    "depth": "16-bit greyscale PNG of the ray distance from depth_range[0] (0) to "
             "depth_range[1] (65535); misses 65535",
    "depth_raw": ".npy float32 ray distances, inf on misses",
    "normal": "RGB PNG of normal * 0.5 + 0.5 (8 or 16 bits); misses grey",
    "steps": "16-bit greyscale PNG of tracing steps per pixel",
    "steps_heat": "RGB PNG heat map of tracing steps, from dark blue (0) through red to "
                  "light yellow (the image's most)",
    "evals": "16-bit greyscale PNG of field evaluations per pixel (clipped at 65535)",
    "mask": "8-bit greyscale PNG, 255 where the ray hit the surface",
    "curvature": "RGB PNG of the mean curvature H on the ramp of curvature shading (blue "
                 "concave, grey flat, red convex; render.curvature_scale), unlit; misses "
                 "black",
    "curvature_raw": ".npy float32 (H, W, 2): mean curvature H and Gaussian curvature K, "
                     "NaN on misses",
}
EXTENSIONS = {aov: ".npy" if aov.endswith("_raw") else ".png" for aov in AOVS}
# What each name given to `sdfc render --aov` writes (a name not listed: itself).
AOV_GROUPS = {"depth": ("depth", "depth_raw"), "steps": ("steps_heat", "steps"),
              "curvature": ("curvature", "curvature_raw")}
CURVATURE_AOVS = ("curvature", "curvature_raw")  # need the tracer's curvature
GEOMETRY_AOVS = ("depth", "depth_raw", "normal")  # need the render's geometry layer

# The encoders' libraries, imported on first use (a mesh or a compile writes no image).
Image = lazy.module("PIL.Image")
shutil = lazy.module("shutil")  # to find ffmpeg, for a video
ImageDraw = lazy.module("PIL.ImageDraw")
ImageFont = lazy.module("PIL.ImageFont")
iio = lazy.module("imageio.v3")
pypng = lazy.module("png")


def expand_aovs(names: Sequence[str]) -> tuple[str, ...]:
    """The AOVs (files) that ``sdfc render --aov`` names stand for, each once, in
    order; an unknown name is a ``UsageError``."""
    out: list[str] = []
    for name in names:
        if name not in AOVS:
            known = tuple(dict.fromkeys(("color", *AOV_GROUPS, *AOVS)))
            raise UsageError(f"--aov: unknown AOV {quote(name)}{did_you_mean(name, known)}; "
                             f"expected a comma-separated list of {', '.join(known)}")
        for aov in AOV_GROUPS.get(name, (name,)):
            if aov not in out:
                out.append(aov)
    return tuple(out)


def needs_curvature(aovs: Sequence[str]) -> bool:
    """Whether writing ``aovs`` needs the curvature computed by the tracer."""
    return any(aov in CURVATURE_AOVS for aov in aovs)


def needs_geometry(aovs: Sequence[str]) -> bool:
    """Whether writing ``aovs`` needs the render's depth or normals
    (``Scene.render``'s ``geometry``)."""
    return any(aov in GEOMETRY_AOVS for aov in aovs)


VIDEO_FORMATS = (".gif", ".mp4")

_PNG_END = b"\x00\x00\x00\x00IEND\xaeB`\x82"


def encode(aov: str, image: dict[str, np.ndarray], bits: int = 8,
           depth_range: tuple[float, float] = (0.0, 100.0), level: int = 6,
           curvature_scale: float = 1.0) -> bytes:
    """The file contents of ``aov`` from a render's dict of arrays; ``level`` is
    the PNG (zlib) compression level, 0 to 9; ``curvature_scale`` the scale of
    the curvature ramp (the render's ``curvature_scale``)."""
    if aov == "color":
        return png(image["color"], bits, level)
    if aov == "normal":
        return png(image["normal"] * 0.5 + 0.5, bits, level)
    if aov == "depth":
        near, far = depth_range
        scaled = (image["depth"].astype(np.float64) - near) / (far - near)
        scaled = np.where(np.isfinite(scaled), np.clip(scaled, 0.0, 1.0), 1.0)
        return png_uint(np.round(scaled * 65535).astype(np.uint16), level)
    if aov == "depth_raw":
        return npy(image["depth"].astype(np.float32))
    if aov in ("steps", "evals"):
        return png_uint(np.clip(image[aov], 0, 65535).astype(np.uint16), level)
    if aov == "mask":
        return png_uint(np.where(image["hit"], 255, 0).astype(np.uint8), level)
    if aov == "steps_heat":
        return png(heat_map(image["steps"]), 8, level)
    if aov in CURVATURE_AOVS:
        if "mean_curvature" not in image:
            raise UsageError(f"the {aov} AOV needs a render with curvature "
                             "(render(..., curvature=True))")
        if aov == "curvature_raw":
            return npy(np.stack([image["mean_curvature"], image["gauss_curvature"]],
                                -1).astype(np.float32))
        rgb = curvature_ramp(image["mean_curvature"], curvature_scale)
        return png(np.where(image["hit"][..., None], rgb, 0.0), bits, level)
    raise UsageError(f"unknown AOV {aov!r}; expected one of {', '.join(AOVS)}")


# Stops of the steps heat map, evenly spaced from 0 to the image's most steps:
# the steps_heat AOV (heat_map) and the live view's steps (heat_glsl).
HEAT_STOPS = np.array([(0.05, 0.03, 0.25), (0.45, 0.05, 0.55), (0.85, 0.2, 0.25),
                       (0.98, 0.6, 0.1), (1.0, 0.98, 0.75)])


def heat_map(counts: np.ndarray) -> np.ndarray:
    """(H, W, 3) colours in [0, 1] of per-pixel counts on ``HEAT_STOPS``, 0 to the
    largest count."""
    top = max(int(np.max(counts, initial=0)), 1)
    x = np.clip(counts.astype(np.float64) / top, 0.0, 1.0) * (len(HEAT_STOPS) - 1)
    i = np.minimum(np.floor(x).astype(int), len(HEAT_STOPS) - 2)
    w = (x - i)[..., None]
    return HEAT_STOPS[i] * (1.0 - w) + HEAT_STOPS[i + 1] * w


def heat_glsl(name: str = "sdc_heat") -> str:
    """``vec3 name(float x)``: the colour of ``heat_map`` at x = count / the
    largest count, in GLSL (desktop and ES 3.00), from ``HEAT_STOPS``."""
    n = len(HEAT_STOPS)
    stops = ", ".join("vec3(" + ", ".join(literal32(c) for c in stop) + ")"
                      for stop in HEAT_STOPS)
    return (f"vec3 {name}(float x) {{\n"
            f"    const vec3 stops[{n}] = vec3[{n}]({stops});\n"
            f"    float s = clamp(x, 0.0, 1.0) * {literal32(n - 1)};\n"
            f"    int i = min(int(floor(s)), {n - 2});\n"
            "    return mix(stops[i], stops[i + 1], s - float(i));\n"
            "}\n")


def curvature_ramp(mean: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """(H, W, 3) colours of the mean curvature on the ramp of curvature shading
    (``sdc_curvature_color`` in shaders/shade.glsl): u = H s / (1 + |H s|) from
    grey (0) to red (1) or blue (-1); NaN gives the grey."""
    v = np.nan_to_num(np.asarray(mean, np.float64) * scale)
    v = (v / (1.0 + np.abs(v)))[..., None]
    flat = np.array(CURVATURE_FLAT)
    return np.where(v >= 0, flat + (np.array(CURVATURE_CONVEX) - flat) * v,
                    flat + (np.array(CURVATURE_CONCAVE) - flat) * -v)


def png(rgb: np.ndarray, bits: int = 8, level: int = 6) -> bytes:
    """RGB PNG of an (H, W, 3) float image in [0, 1], 8 or 16 bits per channel."""
    top = 255 if bits == 8 else 65535
    values = np.round(np.clip(rgb, 0.0, 1.0) * top)
    return png_uint(values.astype(np.uint8 if bits == 8 else np.uint16), level)


def png_uint(pixels: np.ndarray, level: int = 6) -> bytes:
    """PNG of an (H, W) greyscale or (H, W, 3) RGB array of uint8 or uint16.

    pypng writes both depths: its rows go to zlib unfiltered, a few percent
    larger than Pillow's adaptive filters at a third of the time, and without
    Pillow's import (its plugins load at the first save) on a render's path."""
    if pixels.dtype not in (np.uint8, np.uint16):
        raise TypeError(f"a PNG holds uint8 or uint16 pixels, not {pixels.dtype}")
    h, w = pixels.shape[:2]
    planes = 1 if pixels.ndim == 2 else pixels.shape[2]
    writer = pypng.Writer(w, h, greyscale=planes == 1, bitdepth=pixels.itemsize * 8,
                          compression=level)
    buf = io.BytesIO()
    if pixels.dtype == np.uint8:
        writer.write(buf, np.ascontiguousarray(pixels).reshape(h, w * planes))
    else:
        writer.write_array(buf, np.ascontiguousarray(pixels).reshape(-1))
    return buf.getvalue()


def npy(array: np.ndarray) -> bytes:
    """The ``.npy`` file of ``array``."""
    buf = io.BytesIO()
    np.save(buf, array, allow_pickle=False)
    return buf.getvalue()


def read_rgb8(path: str | os.PathLike) -> np.ndarray:
    """An image file as (H, W, 3) uint8 (16-bit PNGs are scaled down)."""
    data = Path(path).read_bytes()
    if not (data[:8] == b"\x89PNG\r\n\x1a\n" and data[24] == 16):
        with Image.open(io.BytesIO(data)) as im:
            return np.asarray(im.convert("RGB"))
    w, h, rows, info = pypng.Reader(bytes=data).asDirect()
    planes = info["planes"]
    data = np.vstack([np.asarray(r, dtype=np.uint32) for r in rows]).reshape(h, w, planes)
    data = (data * 255 + 32767) // 65535 if info["bitdepth"] == 16 else data
    if planes == 1:
        data = np.repeat(data, 3, axis=2)
    return data[..., :3].astype(np.uint8)


def video(frames: Sequence[np.ndarray], suffix: str, fps: float) -> bytes:
    """An animated GIF or an MP4 (H.264) of RGB uint8 frames."""
    if not frames:
        raise UsageError("a video needs at least one frame")
    if suffix == ".gif":
        # GIF delays are in hundredths of a second.
        return iio.imwrite("<bytes>", np.stack(frames), extension=".gif",
                           duration=round(100.0 / fps) * 10, loop=0)
    if suffix == ".mp4":
        _use_system_ffmpeg()
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise UsageError("MP4 output needs imageio-ffmpeg: pip install 'sdfc[video]' "
                             "(it runs Debian's ffmpeg when installed: apt-get install "
                             "ffmpeg)") from None
        # H.264 in yuv420p needs even sides: repeat the last row/column if needed.
        padded = [np.pad(f, ((0, f.shape[0] % 2), (0, f.shape[1] % 2), (0, 0)), mode="edge")
                  for f in frames]
        return iio.imwrite("<bytes>", np.stack(padded), extension=".mp4", plugin="FFMPEG",
                           fps=fps, codec="libx264", pixelformat="yuv420p",
                           macro_block_size=1, ffmpeg_log_level="error")
    raise UsageError(f"unknown video format {suffix!r}; expected one of "
                     + ", ".join(VIDEO_FORMATS))


def _use_system_ffmpeg() -> None:
    """Prefer the system's ffmpeg (Debian's package) when there is one."""
    if not os.environ.get("IMAGEIO_FFMPEG_EXE"):
        exe = shutil.which("ffmpeg")
        if exe:
            os.environ["IMAGEIO_FFMPEG_EXE"] = exe


def contact_sheet(frames: Sequence[np.ndarray], labels: Sequence[str], columns: int = 0,
                  width: int = 160) -> bytes:
    """A PNG grid of thumbnails ``width`` pixels wide, each with its label below."""
    if not frames:
        raise UsageError("a contact sheet needs at least one frame")
    columns = columns or math.ceil(math.sqrt(len(frames)))
    rows = math.ceil(len(frames) / columns)
    h0, w0 = frames[0].shape[:2]
    tw = max(1, min(width, w0 * 8))
    th = max(1, round(h0 * tw / w0))
    font = ImageFont.load_default()
    label_h = 14 if any(labels) else 0
    pad = 4
    sheet = Image.new("RGB", (columns * (tw + pad) + pad, rows * (th + label_h + pad) + pad),
                      (32, 32, 32))
    draw = ImageDraw.Draw(sheet)
    for i, (frame, label) in enumerate(zip(frames, labels, strict=True)):
        x = pad + (i % columns) * (tw + pad)
        y = pad + (i // columns) * (th + label_h + pad)
        thumb = Image.fromarray(frame).resize((tw, th), Image.Resampling.LANCZOS)
        sheet.paste(thumb, (x, y))
        if label:
            draw.text((x + 2, y + th + 1), label, fill=(230, 230, 230), font=font)
    return png_uint(np.asarray(sheet))


def is_complete(path: str | os.PathLike) -> bool:
    """True if ``path`` exists and holds a whole file of its kind (a PNG up to its
    end chunk, a ``.npy`` with all its data, a GIF up to its trailer)."""
    p = Path(path)
    try:
        size = p.stat().st_size
        if size == 0:
            return False
        suffix = p.suffix.lower()
        with open(p, "rb") as fh:
            if suffix == ".png":
                fh.seek(max(0, size - len(_PNG_END)))
                return fh.read() == _PNG_END
            if suffix == ".gif":
                fh.seek(size - 1)
                return fh.read() == b";"
            if suffix == ".npy":
                fmt = np.lib.format
                version = fmt.read_magic(fh)
                read = fmt.read_array_header_1_0 if version == (1, 0) else \
                    fmt.read_array_header_2_0
                shape, _, dtype = read(fh)
                return size - fh.tell() == math.prod(shape) * dtype.itemsize
            if suffix == ".json":
                json.loads(fh.read())
                return True
        return True
    except (OSError, ValueError):
        return False
