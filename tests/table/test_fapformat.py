"""The compiled .fap writer (``table/_fapformat.c``) against the Python one (``fap_frame_lines``): the same bytes."""

from __future__ import annotations

import os
import subprocess
import sys
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.table import fapfile
from mpeg4fa.table.fap_table import NUM_FIELDS, FapTable
from mpeg4fa.table.fapfile import COMPILED_FRAME_LINES, fap_frame_text, read_fap_text, write_fap_text
from tests.hypothesis_profiles import examples

from .fap_strategies import fap_tables
from .test_fapfile_writer import EXPECTED_25, small_table

pytestmark = pytest.mark.skipif(
    COMPILED_FRAME_LINES is None, reason="the compiled .fap writer is not built (no C compiler at install time?)"
)


def both(table: FapTable, first_index: int = 0) -> tuple[str, str]:
    return fap_frame_text(table, first_index), fap_frame_text(table, first_index, compiled=False)


@settings(max_examples=examples(150), deadline=None)
@given(table=fap_tables(max_frames=40), first_index=st.sampled_from((0, 1, 7, 99_999, 2**40)))
def test_random_tables_write_the_same_text(table: FapTable, first_index: int) -> None:
    compiled, python = both(table, first_index)
    assert compiled == python


def test_the_hand_written_table_is_written_exactly_by_both() -> None:
    body = EXPECTED_25.split("\n", 1)[1].removesuffix("\n")
    assert both(small_table()) == (body, body)
    assert write_fap_text(small_table()) == EXPECTED_25


def test_extreme_values_and_every_mask_shape() -> None:
    """int32's ends in low-level fields, a frame with no FAP, with one, with all; long tables (several of the
    Python writer's blocks) and a decoded table (the masks a stream repeats)."""
    n = 9_000
    rng = np.random.default_rng(5)
    mask = rng.random((n, 68)) < 0.5
    mask[0] = False
    mask[1] = np.arange(68) == 40
    mask[2] = True
    values = np.zeros((n, NUM_FIELDS), np.int64)
    values[:, 10:] = rng.integers(-(2**31), 2**31, size=(n, NUM_FIELDS - 10))
    values[3, 10:] = -(2**31)
    values[4, 10:] = 2**31 - 1
    table = FapTable(Fraction(30000, 1001), mask, values)
    compiled, python = both(table, 3)
    assert compiled == python
    again = read_fap_text(write_fap_text(table)).table
    assert np.array_equal(again.values, table.values) and np.array_equal(again.mask, table.mask)


def test_an_empty_table_writes_no_frame_line() -> None:
    assert both(FapTable.empty(25)) == ("", "")
    assert write_fap_text(FapTable.empty(25)) == "2.1 mpeg4fa 25 0\n"


def test_mismatched_buffers_are_refused_not_read_past() -> None:
    assert COMPILED_FRAME_LINES is not None
    fields = bytes(range(68)) + bytes(8)
    mask, values = bytes(68 * 2), bytes(4 * NUM_FIELDS * 2)
    assert COMPILED_FRAME_LINES(mask, values, 2, 0, fields[:NUM_FIELDS]).count("\n") == 3
    with pytest.raises(ValueError, match="sizes"):
        COMPILED_FRAME_LINES(mask, values, 3, 0, fields[:NUM_FIELDS])
    with pytest.raises(ValueError, match="sizes"):
        COMPILED_FRAME_LINES(mask, values[:-1], 2, 0, fields[:NUM_FIELDS])
    with pytest.raises(ValueError, match="sizes"):
        COMPILED_FRAME_LINES(mask, values, -1, 0, fields[:NUM_FIELDS])
    with pytest.raises(ValueError, match="out of range"):
        COMPILED_FRAME_LINES(mask, values, 2, 0, bytes([68]) + fields[1:NUM_FIELDS])


def test_mpeg4fa_pure_selects_the_python_writer() -> None:
    code = "from mpeg4fa.table import fapfile; print(fapfile.COMPILED_FRAME_LINES is None)"
    env = {**os.environ, "MPEG4FA_PURE": "1"}
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert run.stdout == "True\n"
    assert fapfile.COMPILED_FRAME_LINES is not None  # this process: the compiled one
