"""Files a scene names (fonts, pictures, meshes): where they resolve, how much of
them is read, and a cache of what is made from them.

A scene file's paths are relative to the scene file's folder and must stay in
it: a path out of it, or a symbolic link out of it, is refused unless outside
files are allowed (``sdfc --allow-outside ...`` or ``SDFC_ALLOW_OUTSIDE=1``), as
batch manifests' outputs are.  Outside a scene file (the Python API, a dict, a
string) paths are relative to the working folder, and any file may be named.

What is made from a file (a glyph outline table, a distance grid) is cached by
the file's content hash and the parameters that shaped it: a live view that
reloads the scene, an animation's frames and a batch's jobs read each file once.
"""

from __future__ import annotations

import hashlib
import os
import stat
import time
from collections import OrderedDict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path
from typing import Any, TypeVar

from msgspec import Struct

from .errors import SceneError, UsageError, one_line

ALLOW_ENV = "SDFC_ALLOW_OUTSIDE"
CACHE_ENV = "SDFC_CACHE_DIR"
MAX_PATH_CHARS = 4096


class _Root(Struct, frozen=True):
    folder: Path  # real path of the scene file's folder
    allow_outside: bool


_ROOT: ContextVar[_Root | None] = ContextVar("sdfc_scene_folder", default=None)


def outside_allowed() -> bool:
    """Whether a scene may name files outside its folder: $SDFC_ALLOW_OUTSIDE,
    1 or 0 (the default)."""
    raw = os.environ.get(ALLOW_ENV, "").strip()
    if raw not in ("", "0", "1"):
        raise UsageError(f"{ALLOW_ENV} must be 0 or 1, got {one_line(raw)!r}")
    return raw == "1"


@contextmanager
def scene_folder(folder: str | os.PathLike, allow_outside: bool | None = None) -> Iterator[None]:
    """Within it, the files nodes name resolve in ``folder`` (a scene file's) and
    may not leave it unless ``allow_outside`` (default: ``outside_allowed()``)."""
    allow = outside_allowed() if allow_outside is None else allow_outside
    token = _ROOT.set(_Root(Path(os.path.realpath(folder)), allow))
    try:
        yield
    finally:
        _ROOT.reset(token)


def resolve(value: str, where: str, what: str = "file") -> str:
    """The real path of the existing regular file ``value`` names (see the module
    notes for the folder it is relative to); SceneError at ``where`` otherwise."""
    root = _ROOT.get()
    base = root.folder if root is not None else Path.cwd()
    within = f" (relative to the scene's folder {one_line(base)})" if root is not None else ""
    if not value or len(value) > MAX_PATH_CHARS or "\0" in value:
        raise SceneError(where, f"the path of a {what}, 1 to {MAX_PATH_CHARS} characters "
                         "with no NUL", value)
    real = Path(os.path.realpath(base / value))
    if root is not None and not root.allow_outside and not real.is_relative_to(base):
        lexical = Path(os.path.normpath(base / value))
        how = "a link out of it" if lexical.is_relative_to(base) else "a path out of it"
        raise SceneError(where, f"a {what} inside the scene's folder {one_line(base)} ({how} "
                         f"is refused: give sdfc --allow-outside or {ALLOW_ENV}=1 to allow "
                         "it)", value)
    try:
        info = os.stat(real)
    except FileNotFoundError:
        raise SceneError(where, f"an existing {what}{within}: no such file", value) from None
    except OSError as exc:
        raise SceneError(where, f"a readable {what}{within}: {exc.strerror or exc}",
                         value) from None
    if not stat.S_ISREG(info.st_mode):
        raise SceneError(where, f"a {what} that is a regular file{within}", value)
    return str(real)


def read_bytes(path: str, where: str, limit: int, what: str = "file") -> bytes:
    """The bytes of the file at ``path`` (already resolved), refused by its size
    before any is read when over ``limit`` bytes (a file that grows while read
    stops at ``limit + 1``)."""
    try:
        with open(path, "rb") as fh:
            size = os.fstat(fh.fileno()).st_size
            if size > limit:
                raise SceneError(where, f"a {what} of at most {limit:,} bytes; "
                                 f"{one_line(path)} has {size:,}", Path(path).name)
            data = fh.read(limit + 1)
    except OSError as exc:
        raise SceneError(where, f"a readable {what}: {exc.strerror or exc}",
                         Path(path).name) from None
    if len(data) > limit:
        raise SceneError(where, f"a {what} of at most {limit:,} bytes (it grew while read)",
                         Path(path).name)
    return data


def digest(data: bytes) -> str:
    """The content hash that keys what is made from a file."""
    return hashlib.sha256(data).hexdigest()


# Content hashes by file identity (path, device, inode, size, times), so that an
# unchanged file is hashed once.  A file changed in the last RECENT seconds is
# hashed again: a rewrite within the clock's tick could keep its size and times.
_DIGESTS: dict[tuple, str] = {}
RECENT = 2.0


def file_digest(path: str, read: Callable[[], bytes]) -> tuple[str, bytes | None]:
    """The content hash of the file at ``path``, and its bytes when ``read()``
    had to be called for it (None: the hash of the unchanged file was known)."""
    try:
        s = os.stat(path)
        ident = (path, s.st_dev, s.st_ino, s.st_size, s.st_mtime_ns, s.st_ctime_ns)
        if time.time() - max(s.st_mtime, s.st_ctime) < RECENT:
            ident = None
    except OSError:
        ident = None
    known = _DIGESTS.get(ident) if ident is not None else None
    if known is not None:
        return known, None
    data = read()
    found = digest(data)
    if ident is not None:
        if len(_DIGESTS) > 256:
            _DIGESTS.clear()
        _DIGESTS[ident] = found
    return found, data


T = TypeVar("T")
_MEMO: OrderedDict[tuple, Any] = OrderedDict()
_MEMO_ITEMS = 64


def memo(key: tuple, make: Callable[[], T]) -> T:
    """``make()``, or what an earlier call with the same ``key`` made (the last
    64 kept); ``key`` holds a content hash and the parameters that shape it."""
    if key in _MEMO:
        _MEMO.move_to_end(key)
        return _MEMO[key]
    value = make()
    _MEMO[key] = value
    while len(_MEMO) > _MEMO_ITEMS:
        _MEMO.popitem(last=False)
    return value


def cache_folder() -> Path:
    """Where results that outlive a process are kept: $SDFC_CACHE_DIR, else
    $XDG_CACHE_HOME/sdfc, else ~/.cache/sdfc."""
    raw = os.environ.get(CACHE_ENV)
    if raw:
        return Path(raw)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "sdfc"
