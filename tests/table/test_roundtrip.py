"""Write then read gives the same table, in every format (hypothesis-generated tables)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.table.io import FORMATS, read_table, read_table_bytes, table_to_bytes, write_table
from tests.hypothesis_profiles import examples

from .fap_strategies import FPS_CHOICES, fap_tables


@pytest.mark.parametrize("fmt", FORMATS)
@settings(max_examples=examples(60), deadline=None)
@given(table=fap_tables())
def test_round_trip(fmt: str, table: FapTable) -> None:
    data = table_to_bytes(table, fmt)
    loaded = read_table_bytes(data, fmt, "<rt>")
    assert loaded.table == table
    assert loaded.notes == ()
    # Equal tables give equal bytes, and the bytes survive a second trip unchanged.
    assert table_to_bytes(loaded.table, fmt) == data


@settings(max_examples=examples(30), deadline=None)
@given(table=fap_tables(max_frames=3), name=st.text(min_size=1, max_size=8))
def test_fap_name_round_trip(table: FapTable, name: str) -> None:
    loaded = read_table_bytes(table_to_bytes(table, "fap", name=name), "fap")
    assert loaded.table == table
    assert loaded.name == ("_".join(name.split()) or "mpeg4fa")


def test_the_generator_makes_varied_tables() -> None:
    # The round trips above mean little if the strategy only produced empty tables.
    seen_fps: set[object] = set()
    varied_masks = False

    @settings(max_examples=examples(200), deadline=None)
    @given(table=fap_tables())
    def collect(table: FapTable) -> None:
        nonlocal varied_masks
        seen_fps.add(table.fps)
        if table.num_frames >= 2 and not np.array_equal(table.mask[0], table.mask[1]) and table.mask.any():
            varied_masks = True

    collect()
    assert seen_fps == set(FPS_CHOICES)
    assert varied_masks


@pytest.mark.parametrize("fmt", FORMATS)
def test_files_round_trip(tmp_path: Path, fmt: str) -> None:
    table = FapTable.from_frames("24000/1001", [{1: (1, 2, 3, 1), 2: (6, 0, 1, 63, 1, 1), 48: -7716}, {3: 1}])
    path = tmp_path / f"t.{fmt.upper()}"  # extensions are case-insensitive
    write_table(table, path, name="file")
    assert read_table(path).table == table
    assert not [p for p in tmp_path.iterdir() if p.name != path.name]  # no temporary left behind
