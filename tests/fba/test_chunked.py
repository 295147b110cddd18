"""The FAP stream coded chunk by chunk (vtts.stream_encoder.ChunkEncoder): the joined access units are one
valid stream whose decoding is the closed loop's reconstruction, legacy-decoder safe, random access at every
chunk; one chunk is exactly the batch encoder's stream."""

from __future__ import annotations

import itertools
from dataclasses import replace
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.codecs.fba import EncoderOptions, decode, encode_stream, reconstruct
from mpeg4fa.codecs.fba.legacy import legacy_stops, stream_segments
from mpeg4fa.errors import InputError, UsageError
from mpeg4fa.table.fap_table import NUM_FIELDS, FapTable
from mpeg4fa.vtts.encoder import join_fba, split_encoded, split_fba
from mpeg4fa.vtts.stream_encoder import ChunkEncoder
from tests.hypothesis_profiles import examples

from .fba_strategies import encoder_options, fba_tables


def _chunks(draw: st.DrawFn, table: FapTable) -> list[FapTable]:
    cuts = sorted(draw(st.lists(st.integers(0, table.num_frames), max_size=5)))
    bounds = [0, *cuts, table.num_frames]
    return [table[a:b] for a, b in itertools.pairwise(bounds)]


@given(st.data())
@settings(max_examples=examples(120), deadline=None)
def test_joined_chunks_decode_to_the_closed_loop(data: st.DataObject) -> None:
    table = data.draw(fba_tables(max_frames=24))
    options = replace(data.draw(encoder_options), time_codes=False)
    chunks = _chunks(data.draw, table)
    encoder = ChunkEncoder(options, table.fps)
    units = [u for chunk in chunks for u in encoder.push(chunk)] + encoder.finish()
    joined = join_fba(encoder.config, [payload for payload, _, _, _ in units])
    decoded = decode(joined)
    assert decoded.params == encoder.params
    assert decoded.table == reconstruct(table, decoded.params)
    assert split_fba(joined) == (encoder.config, units)  # the carriage form of the joined stream
    frames = [(frame, frames) for _, frame, frames, _ in units]
    assert [f for f, _ in frames] == [sum(n for _, n in frames[:k]) for k in range(len(frames))]
    assert sum(n for _, n in frames) == table.num_frames
    starts = [sum(c.num_frames for c in chunks[:k]) for k, c in enumerate(chunks) if c.num_frames]
    assert {frame for _, frame, _, intra in units if intra} >= set(starts)  # every chunk opens with an I plane
    assert legacy_stops(joined, stream_segments(joined)) == encoder.legacy_stops


@given(fba_tables(max_frames=16), encoder_options)
@settings(max_examples=examples(60), deadline=None)
def test_one_chunk_is_the_batch_stream(table: FapTable, options: EncoderOptions) -> None:
    options = replace(options, time_codes=False)
    encoder = ChunkEncoder(options, table.fps)
    carried = replace(options, header="vos", plane_start_codes="all")
    assert (encoder.config, encoder.push(table)) == split_encoded(encode_stream(table, carried))


def _open_jaw(values: list[int], fps: Fraction = Fraction(25)) -> FapTable:
    mask = np.zeros((len(values), 68), bool)
    mask[:, 2] = True
    rows = np.zeros((len(values), NUM_FIELDS), np.int64)
    rows[:, 10] = values  # FAP 3's column
    return FapTable(fps, mask, rows)


def test_refusals_and_errors_name_the_chunk() -> None:
    with pytest.raises(UsageError, match="time codes"):
        ChunkEncoder(EncoderOptions(time_codes=True), Fraction(25))
    encoder = ChunkEncoder(EncoderOptions(fap_quant=0), Fraction(25))
    assert encoder.push(_open_jaw([])) == []
    assert len(encoder.push(_open_jaw([0, 10, 20]))) == 3
    with pytest.raises(UsageError, match="at 30 fps"):
        encoder.push(_open_jaw([1], Fraction(30)))
    with pytest.raises(InputError, match="FAP 3") as e:
        encoder.push(_open_jaw([0, 100_000]))
    assert "chunk from frame 3" in str(e.value)
    encoder.finish()
    with pytest.raises(UsageError, match="after finish"):
        encoder.push(_open_jaw([0]))
