"""Array arguments held as Rows (sdfc/core/rows.py): equal by their numbers,
read-only, and placed in a program's numbers as the same values a tuple of
4-tuples gives."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ROOT

import sdfc
from sdfc.compiler.lower import _pack
from sdfc.core import ops
from sdfc.core.formulas import split_data
from sdfc.core.rows import Rows, as_array, is_array

FONT = ROOT / "scenes" / "assets" / "DejaVuSans-ASCII.ttf"


def test_rows_are_equal_by_their_numbers_and_read_only():
    a = np.arange(12.0).reshape(3, 4)
    rows = Rows(a)
    assert rows == Rows(a.copy()) and hash(rows) == hash(Rows(a.copy()))
    assert rows != Rows(a + 1e-12) and len(rows) == 3
    a[0, 0] = 99.0  # the Rows took a copy
    assert rows.array[0, 0] == 0.0
    with pytest.raises(ValueError):
        rows.array[0, 0] = 1.0
    copied = np.array(rows, copy=True)  # a copy asked for is the caller's own
    copied[0, 0] = 5.0
    assert copied.flags.writeable and rows.array[0, 0] == 0.0
    assert np.asarray(rows) is rows.array
    assert is_array(rows) and is_array(((1.0, 2.0, 3.0, 4.0),)) and not is_array((1.0, 2.0))
    np.testing.assert_array_equal(as_array(((1, 2, 3, 4), (5, 6, 7, 8))),
                                  [[1, 2, 3, 4], [5, 6, 7, 8]])
    with pytest.raises(ValueError, match="made of vec4s"):
        as_array(((1.0, 2.0, 3.0),))


def test_a_node_digest_follows_the_numbers_of_its_rows():
    a = np.linspace(0, 1, 400).reshape(-1, 4)
    b = a.copy()
    b[-1, -1] += 1e-9
    assert _pack(Rows(a)) == _pack(Rows(a.copy())) != _pack(Rows(b))


def test_rows_and_tuples_place_the_same_numbers():
    """The text row's cells as Rows and as the tuple of 4-tuples they stand for:
    the same split for the tree walk, the same program numbers and field."""
    node = sdfc.text("Rows", font=str(FONT))
    args = ops.get("text").prepare(node.param_dict(), [])
    rows = next(a for a in args if isinstance(a, Rows))
    as_tuples = tuple(tuple(r) for r in rows.array.tolist())
    split_rows, data_rows = split_data(args)
    split_tuples, data_tuples = split_data(tuple(as_tuples if a is rows else a for a in args))
    assert split_rows == split_tuples
    np.testing.assert_array_equal(data_rows, data_tuples)
    scene = sdfc.Scene(node.extrude(0.2))
    program = scene.program
    slot = next(s for f in program.functions for line in f.lines for s in line.slots
                if s.count)
    assert isinstance(slot.value, Rows) and slot.count == len(rows)
    np.testing.assert_array_equal(program.values[slot.index:slot.index + slot.count],
                                  rows.array)
    pts = np.random.default_rng(3).uniform(-1.5, 1.5, (2000, 3))
    np.testing.assert_allclose(scene.evaluate(pts, backend="gl")[:, 0],
                               scene.evaluate(pts, backend="numpy")[:, 0], atol=2e-5)
