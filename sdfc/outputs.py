"""Encoding a render's images (AOVs) and frame sequences into files.

Every encoder returns bytes; the caller writes them with ``files.write_bytes``
(temporary name, then rename), so no reader ever sees half a file.  Encodings
are deterministic: the same arrays give the same bytes.

AOVs (arbitrary output variables) of a render and their files: see ``AOV_DOC``.
"""

from __future__ import annotations

import io
import math
import os
import shutil
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from .errors import UsageError

AOVS = ("color", "depth", "depth_raw", "normal", "steps", "evals", "mask")
AOV_DOC = {
    "color": "RGB PNG, 8 or 16 bits per channel",
    "depth": "16-bit greyscale PNG of the ray distance from depth_range[0] (0) to "
             "depth_range[1] (65535); misses 65535",
    "depth_raw": ".npy float32 ray distances, inf on misses",
    "normal": "RGB PNG of normal * 0.5 + 0.5 (8 or 16 bits); misses grey",
    "steps": "16-bit greyscale PNG of tracing steps per pixel",
    "evals": "16-bit greyscale PNG of field evaluations per pixel (clipped at 65535)",
    "mask": "8-bit greyscale PNG, 255 where the ray hit the surface",
}
EXTENSIONS = {aov: ".npy" if aov == "depth_raw" else ".png" for aov in AOVS}
VIDEO_FORMATS = (".gif", ".mp4")

_PNG_END = b"\x00\x00\x00\x00IEND\xaeB`\x82"


def encode(aov: str, image: dict[str, np.ndarray], bits: int = 8,
           depth_range: tuple[float, float] = (0.0, 100.0), level: int = 6) -> bytes:
    """The file contents of ``aov`` from a render's dict of arrays; ``level`` is
    the PNG (zlib) compression level, 0 to 9."""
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
    raise UsageError(f"unknown AOV {aov!r}; expected one of {', '.join(AOVS)}")


def png(rgb: np.ndarray, bits: int = 8, level: int = 6) -> bytes:
    """RGB PNG of an (H, W, 3) float image in [0, 1], 8 or 16 bits per channel."""
    top = 255 if bits == 8 else 65535
    values = np.round(np.clip(rgb, 0.0, 1.0) * top)
    return png_uint(values.astype(np.uint8 if bits == 8 else np.uint16), level)


def png_uint(pixels: np.ndarray, level: int = 6) -> bytes:
    """PNG of an (H, W) greyscale or (H, W, 3) RGB array of uint8 or uint16."""
    if pixels.dtype == np.uint8:
        mode = "L" if pixels.ndim == 2 else "RGB"
        buf = io.BytesIO()
        Image.fromarray(np.ascontiguousarray(pixels), mode).save(buf, format="PNG",
                                                                 compress_level=level)
        return buf.getvalue()
    import png as pypng  # Pillow writes no 16-bit RGB PNG

    h, w = pixels.shape[:2]
    planes = 1 if pixels.ndim == 2 else pixels.shape[2]
    writer = pypng.Writer(w, h, greyscale=planes == 1, bitdepth=16, compression=level)
    buf = io.BytesIO()
    writer.write_array(buf, np.ascontiguousarray(pixels, dtype=np.uint16).reshape(-1))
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
    import png as pypng  # Pillow reads 16-bit RGB as 8 bits by truncation

    w, h, rows, info = pypng.Reader(bytes=data).asDirect()
    planes = info["planes"]
    data = np.vstack([np.asarray(r, dtype=np.uint32) for r in rows]).reshape(h, w, planes)
    data = (data * 255 + 32767) // 65535 if info["bitdepth"] == 16 else data
    if planes == 1:
        data = np.repeat(data, 3, axis=2)
    return data[..., :3].astype(np.uint8)


def video(frames: Sequence[np.ndarray], suffix: str, fps: float) -> bytes:
    """An animated GIF or an MP4 (H.264) of RGB uint8 frames."""
    import imageio.v3 as iio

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
    buf = io.BytesIO()
    sheet.save(buf, format="PNG")
    return buf.getvalue()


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
                import json

                json.loads(fh.read())
                return True
        return True
    except (OSError, ValueError):
        return False
