"""Round trips FapTable -> .fba -> FapTable (hypothesis): exact at fap_quant 0, within half a step
otherwise, for every option; the decoded stream parameters reproduce the coding exactly."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpeg4fa.codecs.fba import EncoderOptions, decode, encode, encode_stream, reconstruct
from mpeg4fa.table.fap_table import NUM_FIELDS, FapTable, field_fap
from tests.hypothesis_profiles import examples

from .fba_roundtrip_support import half_steps
from .fba_strategies import encoder_options, fba_tables

SETTINGS = settings(max_examples=examples(250), deadline=None, suppress_health_check=[HealthCheck.too_slow])


def hold(table: FapTable) -> FapTable:
    """What "hold" output means: every FAP sent so far stays, at its last sent value."""
    mask = np.logical_or.accumulate(table.mask, axis=0)
    values = table.values.copy()
    cols = np.array([field_fap(c) - 1 for c in range(NUM_FIELDS)])
    for k in range(1, table.num_frames):
        unsent = ~table.mask[k, cols]
        values[k, unsent] = values[k - 1, unsent]
    return FapTable(table.fps, mask, values)


@SETTINGS
@given(fba_tables(), encoder_options)
def test_round_trip(table: FapTable, options: EncoderOptions) -> None:
    result = encode_stream(table, options)
    decoded = decode(result.data, unsent="drop")
    out = decoded.table
    assert out.fps == table.fps and out.num_frames == table.num_frames
    assert np.array_equal(out.mask, table.mask)
    error = np.abs(out.values.astype(np.int64) - table.values)
    assert (error <= half_steps(options.fap_quant)).all()
    if options.fap_quant == 0:
        assert out == table
    # The decoder recovers exactly the parameters the encoder used.
    assert decoded.params == result.params
    assert not decoded.warnings and not decoded.lost
    # Coding another time with the recovered pattern, or reconstructing without bits, gives the same.
    again = encode(table, decoded.params.encoder_options(), pattern=decoded.params)
    assert decode(again, unsent="drop").table == out
    assert reconstruct(table, decoded.params, unsent="drop") == out
    assert reconstruct(table, decoded.params) == decode(result.data).table


@SETTINGS
@given(fba_tables(max_frames=8))
def test_hold_is_the_default(table: FapTable) -> None:
    data = encode(table, EncoderOptions(fap_quant=0))
    assert decode(data).table == hold(table)


@settings(max_examples=examples(50), deadline=None)
@given(fba_tables(max_frames=6), encoder_options)
def test_deterministic(table: FapTable, options: EncoderOptions) -> None:
    assert encode(table, options) == encode(table, options)


@settings(max_examples=examples(100), deadline=None)
@given(fba_tables(max_frames=10), st.sampled_from((Fraction(25), Fraction(30000, 1001))))
def test_ntsc_and_pal_rates(table: FapTable, fps: Fraction) -> None:
    table = FapTable(fps, table.mask, table.values)
    out = decode(encode(table, EncoderOptions(fap_quant=0, time_codes=True)), unsent="drop")
    assert out.table == table and out.params.fps == fps
