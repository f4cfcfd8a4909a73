"""Writing outputs so that no reader ever sees half a file.

Everything is written to a temporary name in the destination folder and
renamed over the target only once complete; on any failure the temporary file
is removed and an existing target is left as it was.
"""

from __future__ import annotations

import json
import os
import re
import stat
from collections.abc import Iterable
from pathlib import Path

from . import lazy
from .errors import BigNumber, UsageError, one_line

threads = lazy.module("sdfc.core.threads")

# Temporary names carry the writer's host and process id, so that a later run can
# tell the leftovers of a killed writer (SIGKILL leaves no chance to clean up)
# from the files of a writer still at work: .NAME.sdfc-PID@HOST.RANDOM.tmp
_HOST = re.sub(r"[^A-Za-z0-9-]", "-", os.uname().nodename)[:40] or "host"
_TEMP_RE = re.compile(r"^\.(?P<name>.+)\.sdfc-(?P<pid>\d+)@(?P<host>[A-Za-z0-9-]+)\.[^.]+\.tmp$")


def check_output(path: str | os.PathLike) -> None:
    """Refuse, with a UsageError naming it, an output path that sdfc cannot or must
    not write: one that exists and is not a regular file (a folder, a symbolic
    link, a FIFO, a device: replacing it would destroy the node), or whose folder
    is missing, is not a folder or cannot be written in."""
    name = one_line(path)
    target = Path(path)
    try:
        info = os.lstat(target)
    except (FileNotFoundError, NotADirectoryError):  # the folder is checked below
        info = None
    except OSError as exc:
        raise UsageError(f"{name}: cannot write: {exc.strerror or exc}") from None
    if info is not None and not stat.S_ISREG(info.st_mode):
        raise UsageError(f"{name}: {_kind(info.st_mode)}, not a regular file: expected a new "
                         "file name or a regular file to replace")
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.exists():
        raise UsageError(f"{name}: no such folder {one_line(folder)} (create it first)")
    if not folder.is_dir():
        raise UsageError(f"{name}: {one_line(folder)} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UsageError(f"{name}: cannot write in the folder {one_line(folder)} "
                         "(permission denied)")


def write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Atomically write ``data`` to ``path`` (see ``check_output`` for what is
    refused); a failure to write (a full disk, a read-only folder) is a
    UsageError naming the file, and leaves no file behind."""
    write_parts(path, (data,))


def write_parts(path: str | os.PathLike, parts: Iterable[bytes | memoryview]) -> None:
    """Atomically write the concatenation of ``parts`` to ``path``, each part
    written as it comes (so that a large output need not be held whole, and
    its parts can be made while the earlier ones are written); with
    $SDFC_SYNC=1 synced to disk before it replaces the target (see
    ``sync_wanted``); failures as ``write_bytes``."""
    sync = sync_wanted()
    check_output(path)
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    # Named before it is made (mkstemp's file exists before its name is returned),
    # so that a signal at any point after leaves a name to remove; 64 random
    # bits and the process id make the name this writer's alone.
    tmp = folder / f".{target.name}.sdfc-{os.getpid()}@{_HOST}.{os.urandom(8).hex()}.tmp"
    try:
        # 0o666 less the umask, as any new file; O_EXCL: never an existing file.
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o666)
        with os.fdopen(fd, "wb") as fh:
            for part in parts:
                fh.write(part)
            fh.flush()
            if sync:
                os.fsync(fh.fileno())
        old = _open_replaced(target)
        try:
            os.replace(tmp, target)
        finally:
            _close_later(old)
    except BaseException as exc:
        if not isinstance(exc, FileExistsError):  # else the name is another file's
            try:
                os.unlink(tmp)
            except OSError:  # not made, or gone: the first error is the one to tell
                pass
        if isinstance(exc, OSError):
            raise UsageError(f"{one_line(path)}: cannot write: {exc.strerror or exc}") from None
        raise


def sync_wanted() -> bool:
    """Whether outputs are synced to disk before they replace their targets:
    $SDFC_SYNC, 1 or 0 (the default).  The rename alone already keeps readers
    and killed processes from half-written files; a sync also keeps a power
    cut from losing a file already in place, at the disk's speed (a 14.5 MB
    mesh: 13-27 ms here, up to a quarter of making it)."""
    raw = os.environ.get("SDFC_SYNC", "").strip()
    if raw not in ("", "0", "1"):
        raise UsageError(f"SDFC_SYNC must be 0 or 1, got {one_line(raw)!r}")
    return raw == "1"


# Below this size a replaced file's blocks are freed in well under a millisecond.
FREE_LATER_BYTES = 1 << 20


def _open_replaced(target: Path) -> int | None:
    """A read descriptor of the regular file ``target`` about to be replaced, or
    None (none there, or smaller than FREE_LATER_BYTES).  The file system frees a
    replaced file's blocks when its last descriptor closes (for a 14 MB file on
    ext4, 7 ms the rename would take), so the replacing thread need not wait
    for it (see ``_close_later``)."""
    try:
        st = os.lstat(target)
        if not stat.S_ISREG(st.st_mode) or st.st_size < FREE_LATER_BYTES:
            return None
        return os.open(target, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError:  # none yet, not readable: the rename frees it
        return None


def _close_later(fd: int | None) -> None:
    """Close ``fd`` on a worker thread, or here: without one, where
    $SDFC_NUMPY_THREADS is malformed (that is told where threads do work), or
    once the interpreter is shutting down (no new work for threads then)."""
    if fd is None:
        return
    try:
        workers = threads.pool()
        if workers is not None:
            workers.submit(os.close, fd)
            return
    except (UsageError, RuntimeError):
        pass
    os.close(fd)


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


def sweep(folder: str | os.PathLike) -> None:
    """Remove what killed writers of this host left in ``folder`` (see
    ``stale_temporaries``)."""
    for path in stale_temporaries(folder):
        try:
            path.unlink()
        except FileNotFoundError:  # another sweeper was first
            pass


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


# Largest input file (scene file or manifest) read, in bytes (documented cap).
MAX_INPUT_BYTES = 16 * 1024 * 1024


def read_text(path: str | os.PathLike, limit: int = MAX_INPUT_BYTES) -> str:
    """The UTF-8 text of an input file; UsageError naming it when it cannot be
    read, is not a regular file (a FIFO, a device such as /dev/zero, a folder)
    or is larger than ``limit`` bytes (at most ``limit + 1`` bytes are read)."""
    name = one_line(path)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    except FileNotFoundError:
        raise UsageError(f"{name}: no such file") from None
    except OSError as exc:
        raise UsageError(f"{name}: cannot read: {exc.strerror or exc}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise UsageError(f"{name}: not a regular file ({_kind(info.st_mode)}); expected "
                             "a JSON file")
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise UsageError(f"{name}: cannot read: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    if size > limit:
        raise UsageError(f"{name}: larger than the {limit // (1024 * 1024)} MiB an input "
                         "file may have")
    try:
        return b"".join(chunks).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UsageError(f"{name}: not UTF-8 text (byte {exc.start}); expected a JSON "
                         "file") from None


def _kind(mode: int) -> str:
    for test, word in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket"), (stat.S_ISLNK, "a symbolic link")):
        if test(mode):
            return word
    return "not a plain file"


# Integers of more digits than this are not converted (Python refuses beyond 4,300
# and no scene needs a tenth of it); they stand in as BigNumber (infinite).
_MAX_DIGITS = 64


def _parse_int(text: str) -> int | float:
    digits = len(text.lstrip("-"))
    return BigNumber(digits) if digits > _MAX_DIGITS else int(text)


def json_loads(text: str):
    """``json.loads`` for input files: an integer of thousands of digits becomes a
    ``BigNumber`` (refused, with its place, by the checks of numbers) rather than
    an exception of the parser."""
    return json.loads(text, parse_int=_parse_int)
