"""Results that outlive a process: one file per result under
``assets.cache_folder()/KIND``, named by a key that hashes everything the
result depends on (``key``).

A file is a magic line, a JSON header (the key, the result's plain fields,
each array's dtype and shape, and the sha256 of all of these and the arrays'
bytes) on one line, then the arrays' bytes.  A file that is not whole, not intact or not of its
key reads as absent, so the result is made again; a cache that cannot be
written (a read-only home) costs only the computation.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from . import assets, files
from .errors import SdfcError

MAGIC = b"sdfc-cache 1\n"
_HEAD_LIMIT = 1 << 16  # bytes of a header
# The dtypes a file may hold (little-endian, as written).
_DTYPES = ("<f8", "<f4", "<i8", "<i4", "|u1")

Arrays = dict[str, np.ndarray]


def key(*parts: Any) -> str:
    """The hex key of a result made from ``parts`` (JSON values: a format
    version, content hashes, parameters)."""
    return hashlib.sha256(json.dumps(parts).encode()).hexdigest()


def path(kind: str, name: str) -> Path:
    """The file of the result ``name`` (a key) of ``kind``."""
    return assets.cache_folder() / kind / f"{name}.bin"


def encode(name: str, fields: dict[str, Any], arrays: Arrays) -> bytes:
    """The file of a result: ``fields`` (JSON values) and ``arrays``."""
    blobs, specs = [], []
    for label, array in arrays.items():
        data = np.ascontiguousarray(array)
        dtype = data.dtype.newbyteorder("<") if data.dtype.byteorder == ">" else data.dtype
        if dtype.str not in _DTYPES:
            raise TypeError(f"a cached array of dtype {dtype.str}")
        blobs.append(data.astype(dtype, copy=False).tobytes())
        specs.append({"name": label, "dtype": dtype.str, "shape": list(data.shape)})
    payload = b"".join(blobs)
    head = {"key": name, "fields": fields, "arrays": specs,
            "sha256": _digest(fields, specs, payload)}
    return MAGIC + json.dumps(head).encode() + b"\n" + payload


def _digest(fields: dict[str, Any], specs: list, payload: bytes | memoryview) -> str:
    """The hash of what a file holds: its fields, its arrays' layout and bytes."""
    h = hashlib.sha256(json.dumps([fields, specs], sort_keys=True).encode())
    h.update(payload)
    return h.hexdigest()


def decode(data: bytes, name: str) -> tuple[dict[str, Any], Arrays] | None:
    """The fields and arrays of a file of the result ``name``, or None where it
    is not one whole and intact (the arrays read-only)."""
    if not data.startswith(MAGIC):
        return None
    end = data.find(b"\n", len(MAGIC), len(MAGIC) + _HEAD_LIMIT)
    if end < 0:
        return None
    try:
        head = json.loads(data[len(MAGIC):end])
        if head["key"] != name or not isinstance(head["fields"], dict):
            return None
        specs = [(str(s["name"]), str(s["dtype"]), tuple(int(n) for n in s["shape"]))
                 for s in head["arrays"]]
        payload = memoryview(data)[end + 1:]
        if _digest(head["fields"], head["arrays"], payload) != head["sha256"]:
            return None
    except (ValueError, KeyError, TypeError):
        return None
    arrays, at = {}, 0
    for label, dtype, shape in specs:
        if dtype not in _DTYPES or any(n < 0 for n in shape):
            return None
        size = np.dtype(dtype).itemsize * int(np.prod(shape, dtype=np.int64))
        if at + size > len(payload):
            return None
        array = np.frombuffer(payload[at:at + size], dtype).reshape(shape)
        if not array.flags.aligned:  # the header's length sets the bytes' offset
            array = array.copy()
            array.flags.writeable = False
        arrays[label] = array
        at += size
    if at != len(payload):
        return None
    return head["fields"], arrays


def read(kind: str, name: str, limit: int) -> tuple[dict[str, Any], Arrays] | None:
    """The cached result ``name`` of ``kind`` (a file of at most ``limit`` bytes),
    or None."""
    try:
        with open(path(kind, name), "rb") as fh:
            if os.fstat(fh.fileno()).st_size > limit:
                return None
            data = fh.read()
    except OSError:
        return None
    return decode(data, name)


def write(kind: str, name: str, fields: dict[str, Any], arrays: Arrays) -> None:
    """Keep a result on disk where that can be done."""
    target = path(kind, name)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        files.write_bytes(target, encode(name, fields, arrays))
    except (OSError, SdfcError):
        pass
