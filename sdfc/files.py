"""Writing outputs so that no reader ever sees half a file.

Everything is written to a temporary name in the destination folder and
renamed over the target only once complete; on any failure the temporary file
is removed and an existing target is left as it was.
"""

from __future__ import annotations

import io
import os
import re
import socket
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

from .errors import UsageError

# Temporary names carry the writer's host and process id, so that a later run can
# tell the leftovers of a killed writer (SIGKILL leaves no chance to clean up)
# from the files of a writer still at work: .NAME.sdfc-PID@HOST.RANDOM.tmp
_HOST = re.sub(r"[^A-Za-z0-9-]", "-", socket.gethostname())[:40] or "host"
_TEMP_RE = re.compile(r"^\.(?P<name>.+)\.sdfc-(?P<pid>\d+)@(?P<host>[A-Za-z0-9-]+)\.[^.]+\.tmp$")


def write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Atomically write ``data`` to ``path``."""
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.sdfc-{os.getpid()}@{_HOST}.",
                               suffix=".tmp", dir=folder)
    try:
        os.fchmod(fd, 0o666 & ~_UMASK)  # mkstemp makes 0600; outputs get the usual mode
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def write_text(path: str | os.PathLike, text: str) -> None:
    """Atomically write ``text`` (UTF-8) to ``path``."""
    write_bytes(path, text.encode("utf-8"))


def stale_temporaries(folder: str | os.PathLike) -> list[Path]:
    """Temporary files in ``folder`` left by writers of this host that no longer
    run (killed before they could remove them)."""
    out = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return out
    for entry in entries:
        m = _TEMP_RE.match(entry.name)
        if m and m.group("host") == _HOST and not _alive(int(m.group("pid"))):
            out.append(Path(folder) / entry.name)
    return sorted(out)


def temporary_target(path: str | os.PathLike) -> str | None:
    """The file name a temporary file of ``write_bytes`` stands for, or None."""
    m = _TEMP_RE.match(Path(path).name)
    return m.group("name") if m else None


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def png_bytes(rgb: np.ndarray) -> bytes:
    """8-bit PNG of an (H, W, 3) float image in [0, 1]."""
    image = Image.fromarray(np.round(np.clip(rgb, 0.0, 1.0) * 255).astype(np.uint8), "RGB")
    buf = io.BytesIO()
    image.save(buf, format="PNG")
    return buf.getvalue()


def _read_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# Read once, at import: os.umask can only be read by setting it, which would
# race with threads that create files (the batch writer thread).
_UMASK = _read_umask()


def read_text(path: str | os.PathLike) -> str:
    """The UTF-8 text of an input file; UsageError naming it when it cannot be read."""
    name = str(path)
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise UsageError(f"{name}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise UsageError(f"{name}: cannot read: {exc}") from None
