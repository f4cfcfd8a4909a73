"""The files of results kept between processes (sdfc/core/disk_cache.py): what
was written reads back equal, and a file that is not whole, intact and of its
key, however it was made, reads as absent."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sdfc.core import disk_cache

KEY = disk_cache.key(1, "content", [2, 3])
FIELDS = {"step": 0.5, "name": "ball", "box": [[0, 0, 0], [1, 1, 1]]}
ARRAYS = {"values": np.linspace(-1, 1, 24).reshape(2, 3, 4),
          "counts": np.arange(5, dtype=np.int32), "flags": np.array([1, 0, 1], np.uint8),
          "empty": np.zeros((0, 4))}


def test_what_is_written_reads_back_equal_and_read_only(tmp_path, monkeypatch):
    monkeypatch.setenv("SDFC_CACHE_DIR", str(tmp_path))
    disk_cache.write("things", KEY, FIELDS, ARRAYS)
    fields, arrays = disk_cache.read("things", KEY, 1 << 20)
    assert fields == FIELDS and list(arrays) == list(ARRAYS)
    for name, array in ARRAYS.items():
        assert arrays[name].dtype == array.dtype and not arrays[name].flags.writeable
        assert arrays[name].flags.aligned and arrays[name].flags.c_contiguous
        np.testing.assert_array_equal(arrays[name], array)
    assert disk_cache.read("things", KEY, 100) is None  # past the size asked for
    assert disk_cache.read("things", disk_cache.key(2, "content", [2, 3]), 1 << 20) is None


def _with_head(change) -> bytes:
    data = disk_cache.encode(KEY, FIELDS, ARRAYS)
    end = data.index(b"\n", len(disk_cache.MAGIC))
    head = json.loads(data[len(disk_cache.MAGIC):end])
    change(head)
    return disk_cache.MAGIC + json.dumps(head).encode() + data[end:]


@pytest.mark.parametrize("make", [
    lambda: b"",
    lambda: disk_cache.MAGIC,
    lambda: disk_cache.encode(KEY, FIELDS, ARRAYS)[:-1],
    lambda: disk_cache.encode(KEY, FIELDS, ARRAYS) + b"\0",
    lambda: disk_cache.encode("0" * 64, FIELDS, ARRAYS),
    lambda: disk_cache.MAGIC + b"{" * 70000,
    lambda: disk_cache.MAGIC + b"[1, 2]\n",
    lambda: _with_head(lambda h: h["arrays"][0].update(shape=[10 ** 12])),
    lambda: _with_head(lambda h: h["arrays"][0].update(shape=[-2, -12])),
    lambda: _with_head(lambda h: h["arrays"][0].update(dtype="|O")),
    lambda: _with_head(lambda h: h["arrays"][1].update(dtype="<i8")),
    lambda: _with_head(lambda h: h.update(sha256="0" * 64)),
    lambda: _with_head(lambda h: h["fields"].update(step=-0.5)),
    lambda: _with_head(lambda h: h.update(fields=[1, 2])),
    lambda: _with_head(lambda h: h.pop("arrays")),
], ids=["empty", "magic only", "short", "long", "other key", "endless header", "not an object",
        "huge shape", "negative shape", "object dtype", "other dtype", "other digest",
        "a field changed",
        "fields not an object", "no arrays"])
def test_a_file_that_does_not_check_out_reads_as_absent(make):
    assert disk_cache.decode(make(), KEY) is None


def test_an_array_of_a_dtype_it_cannot_keep_is_refused():
    with pytest.raises(TypeError, match="dtype"):
        disk_cache.encode(KEY, {}, {"words": np.array(["a"], dtype=object)})
