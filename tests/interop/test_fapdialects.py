""".fap dialects: what each writes, and the project's tolerant reader reading each back."""

from __future__ import annotations

from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.errors import UsageError
from mpeg4fa.interop.fapdialects import FAP_DIALECTS, dialect_losses, write_fap_dialect
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.table.fapfile import read_fap_text, write_fap_text
from tests.hypothesis_profiles import examples

from .support import animate, hello_script, load


def _table(frames: list[dict[int, int | tuple[int, ...]]], fps: int | Fraction = 25) -> FapTable:
    return FapTable.from_frames(fps, frames)


SIMPLE = _table(
    [
        {1: (10, 0, 63, 0), 2: (1, 63, 0, 0, 0, 0), 3: 200, 31: -50},
        {1: (4, 0, 63, 0), 2: (6, 63, 0, 0, 0, 0), 3: 150, 31: -50},
        {},
    ]
)


def test_standard_is_the_canonical_writer() -> None:
    assert write_fap_dialect(SIMPLE, "standard", "x y") == write_fap_text(SIMPLE, "x y")


def test_xface_header_and_4_6_values() -> None:
    text = write_fap_dialect(SIMPLE, "xface", "ignored")
    lines = text.splitlines()
    assert lines[0] == "2.1 Xface::FapFile 25 3"
    assert len(lines[1].split()) == 68
    assert lines[2] == "0 10 0 63 0 1 63 0 0 0 0 200 -50"
    assert lines[-1] == "2" and text.endswith("\n")


def test_greta_69_flags_and_single_values() -> None:
    lines = write_fap_dialect(SIMPLE, "greta", "hello").splitlines()
    assert lines[0] == "2.1 hello 25 3"
    flags = lines[1].split()
    assert len(flags) == 69 and flags[68] == "0" and flags[:3] == ["1", "1", "1"]
    assert lines[2] == "0 10 1 200 -50"
    assert lines[4] == "1 4 6 150 -50"


@pytest.mark.parametrize("dialect", FAP_DIALECTS)
def test_each_dialect_reads_back_to_the_same_table(dialect: str) -> None:
    loaded = read_fap_text(write_fap_dialect(SIMPLE, dialect))
    assert loaded.table == SIMPLE
    if dialect == "greta":
        assert any("69 mask flags" in n for n in loaded.notes)
        assert any("FAP 1 given as a single value" in n for n in loaded.notes)
    assert dialect_losses(SIMPLE, dialect) == ()


@pytest.mark.parametrize("dialect", FAP_DIALECTS)
def test_ntsc_rates_read_back_exactly_where_the_dialect_can_say_them(dialect: str) -> None:
    table = _table([{3: 5}] * 3, Fraction(30000, 1001))
    text = write_fap_dialect(table, dialect)
    if dialect == "greta":  # Greta reads an integer rate: this one is lost, and said so
        assert text.startswith("2.1 mpeg4fa 30 3\n0 0 1 ") and read_fap_text(text).table.fps == 30
        assert any("integer frame rate" in loss for loss in dialect_losses(table, dialect))
        return
    assert read_fap_text(text).table == table
    if dialect == "xface":
        assert text.startswith("2.1 Xface::FapFile 29.97 3\n")
        assert any("plays at 29 fps" in loss for loss in dialect_losses(table, dialect))


def test_greta_writes_the_dominant_viseme_and_expression_and_says_so() -> None:
    table = _table([{1: (10, 1, 40, 0)}, {1: (10, 1, 20, 0)}, {2: (1, 20, 6, 50, 0, 0)}, {2: (0, 0, 0, 0, 0, 0)}])
    lines = write_fap_dialect(table, "greta").splitlines()
    assert [lines[i] for i in (2, 4, 6, 8)] == ["0 10", "1 1", "2 6", "3 0"]
    losses = dialect_losses(table, "greta")
    assert any("2 frame(s) with a viseme blend" in loss for loss in losses)
    assert any("1 frame(s)" in loss and "expression" in loss for loss in losses)  # the neutral frame is no loss


def test_converter_output_through_every_dialect() -> None:
    script = hello_script()
    table = animate(script, load("polly", "hello.polly.marks", script), 25)
    assert read_fap_text(write_fap_dialect(table, "xface")).table == table
    greta = read_fap_text(write_fap_dialect(table, "greta")).table
    assert (
        greta.num_frames == table.num_frames
        and (greta.column("raise_l_i_eyebrow") == table.column("raise_l_i_eyebrow")).all()
    )


def test_unknown_dialect() -> None:
    with pytest.raises(UsageError):
        write_fap_dialect(SIMPLE, "visage")
    with pytest.raises(UsageError):
        dialect_losses(SIMPLE, "visage")


_FRAME = st.fixed_dictionaries(
    {},
    optional={
        1: st.tuples(st.integers(0, 14), st.just(0), st.just(63), st.just(0)),
        2: st.tuples(st.integers(1, 6), st.just(63), st.just(0), st.just(0), st.just(0), st.just(0)),
        3: st.integers(0, 4320),
        48: st.integers(-316200, 316200),
        60: st.integers(-1200, 1200),
    },
)


@settings(max_examples=examples(60), deadline=None)
@given(
    st.lists(_FRAME, max_size=6),
    st.sampled_from(FAP_DIALECTS),
    st.sampled_from([Fraction(25), Fraction(10), Fraction(30000, 1001), Fraction(25, 2)]),
)
def test_representable_tables_round_trip(
    frames: list[dict[int, int | tuple[int, ...]]], dialect: str, fps: Fraction
) -> None:
    table = _table(frames, fps)
    if dialect == "greta" and fps.denominator != 1:
        return  # Greta's header holds integer rates only
    assert read_fap_text(write_fap_dialect(table, dialect)).table == table
