"""FAP 1/2 at fap_quant >= 2: a viseme_blend or an expression intensity of 63 dequantises past 63 (issue 18).

The decoder clamps its output to 0..63 by default (spec_notes "FAPs not sent"); ``clamp_fap12=False`` gives
the dequantised value, as reference-derived decoders output it, in a table that allows it.
"""

from __future__ import annotations

import numpy as np
import pytest

from mpeg4fa.codecs.fba import EncoderOptions, decode, decode_table, encode_stream, reconstruct
from mpeg4fa.codecs.fba.decoder import IncrementalDecoder
from mpeg4fa.errors import UsageError
from mpeg4fa.table.fap_table import NUM_FIELDS, FapTable
from mpeg4fa.vtts.encoder import split_fba

BLEND, INTENSITY1, INTENSITY2 = 2, 5, 7


def _table(blends: list[int]) -> FapTable:
    """FAPs 1 and 2 with blend = intensity 1 = intensity 2 = ``blends[k]``, and one low-level FAP."""
    frames = []
    for k, b in enumerate(blends):
        frames.append({1: (3, 5, b, 0), 2: (1, b, 4, b, 0, 0), 3: k})
    return FapTable.from_frames(25, frames)


@pytest.mark.parametrize(("fap_quant", "dequantised"), [(2, 64), (4, 64), (6, 66), (25, 75), (1, 63), (0, 63)])
def test_a_63_decodes_to_63_and_unclamped_to_its_dequantised_value(fap_quant: int, dequantised: int) -> None:
    table = _table([63, 63, 20, 63])
    result = encode_stream(table, EncoderOptions(fap_quant=fap_quant, skip_frames=False))
    clamped = decode(result.data).table
    assert not clamped.unclamped_fap12
    assert clamped.values[0, [BLEND, INTENSITY1, INTENSITY2]].tolist() == [63, 63, 63]
    out = decode(result.data, clamp_fap12=False).table
    assert out.unclamped_fap12
    assert out.values[0, [BLEND, INTENSITY1, INTENSITY2]].tolist() == [dequantised] * 3
    assert out.values[:, BLEND].max() == dequantised
    # Only those three fields differ, and only where the value passes 63.
    differ = np.argwhere(out.values != clamped.values)
    assert set(differ[:, 1].tolist()) <= {BLEND, INTENSITY1, INTENSITY2}
    assert np.array_equal(np.minimum(out.values, 63)[:, :10], clamped.values[:, :10])
    assert decode_table(result.data, clamp_fap12=False) == out
    # The VTTS path's reconstruction follows the same policy.
    assert reconstruct(table, result.params) == clamped
    assert reconstruct(table, result.params, clamp_fap12=False) == out


def test_the_streaming_decoder_has_the_option() -> None:
    table = _table([63, 40, 63])
    data = encode_stream(table, EncoderOptions(fap_quant=2, plane_start_codes="all", skip_frames=False)).data
    config, units = split_fba(data)
    for clamp, top in ((True, 63), (False, 64)):
        decoder = IncrementalDecoder(config, clamp_fap12=clamp)
        parts = [decoder.push(payload, i) for i, (payload, *_) in enumerate(units)]
        assert [int(p.values[0, BLEND]) for p in parts] == [top, 40, top]
        assert FapTable.concat(parts) == decode(data, clamp_fap12=clamp).table
        assert all(p.unclamped_fap12 is not clamp for p in parts)


def test_the_table_holds_64_only_when_asked() -> None:
    mask = np.zeros((2, 68), bool)
    mask[:, :2] = True
    values = np.zeros((2, NUM_FIELDS), np.int64)
    values[:, BLEND] = 64
    with pytest.raises(UsageError, match="viseme_blend must be in 0..63"):
        FapTable(25, mask, values)
    wide = FapTable(25, mask, values, unclamped_fap12=True)
    assert wide.values[0, BLEND] == 64 and wide.unclamped_fap12
    assert wide[1:].unclamped_fap12 and FapTable.concat([wide, wide]).unclamped_fap12
    # The select fields keep their ranges.
    values[:, 0] = 15
    with pytest.raises(UsageError, match="viseme_select1"):
        FapTable(25, mask, values, unclamped_fap12=True)
