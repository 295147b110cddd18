"""Encoder decisions: plane types, skipped frames, range codes, values out of range, framing options."""

from __future__ import annotations

import hashlib
from fractions import Fraction

import numpy as np
import pytest

from mpeg4fa.codecs.fba import (
    EncoderOptions,
    StreamParams,
    decode,
    encode,
    encode_stream,
    inspect,
    reconstruct,
)
from mpeg4fa.errors import InputError, UsageError
from mpeg4fa.table.fap_table import FapTable


def _types(table: FapTable, **options: object) -> str:
    return encode_stream(table, EncoderOptions(**options)).params.frame_types()  # type: ignore[arg-type]


def test_value_beyond_every_range_names_frame_and_fap() -> None:
    table = FapTable.from_frames(25, [{3: 10}, {3: 12, 48: -7716}])
    with pytest.raises(InputError) as info:
        encode(table, EncoderOptions(fap_quant=0), source="talk.fap")
    e = info.value
    assert "frame 1, FAP 48 (head_pitch) = -7716" in e.message
    assert e.source == "talk.fap" and e.hint is not None and "fap_quant 1" in e.hint
    out = decode(encode(table, EncoderOptions(fap_quant=1)), unsent="drop").table
    assert abs(int(out.values[1, 55]) + 7716) <= 85  # head_pitch QP 170: within half a step


def test_no_fap_quant_fits() -> None:
    table = FapTable.from_frames(25, [{3: 10000}])  # open_jaw, QP 4: at most 1860 levels of 4
    with pytest.raises(InputError) as info:
        encode(table, EncoderOptions(fap_quant=1))
    assert info.value.hint is not None and "no fap_quant" in info.value.hint


def test_boundary_values() -> None:
    # 1860 is the largest lossless magnitude; at fap_quant 7 the limit is 265 levels of 7.
    table = FapTable.from_frames(25, [{61: 1860}, {61: -1860}])
    assert decode(encode(table, EncoderOptions(fap_quant=0)), unsent="drop").table == table
    with pytest.raises(InputError, match="FAP 61"):
        encode(FapTable.from_frames(25, [{61: 1859}]), EncoderOptions(fap_quant=7))
    encode(FapTable.from_frames(25, [{61: 1858}]), EncoderOptions(fap_quant=7))


def _range_codes(data: bytes) -> dict[str, int]:
    return {
        e.name: int(e.value)
        for e in inspect(data).elements
        if e.name.split("[")[0] in ("i_new_max", "i_new_min", "p_new_max", "p_new_min")
    }


def test_ranges_are_widened_to_fit() -> None:
    # lower_t_midlip: table range +-600 levels at fap_quant 1 (QP 2); 1500 FAPU = 750 levels -> code 13.
    table = FapTable.from_frames(25, [{4: 1500}, {4: -300}])
    for ranges in ("tight", "default"):
        data = encode(table, EncoderOptions(fap_quant=1, ranges=ranges))
        codes = _range_codes(data)
        assert codes["i_new_max[lower_t_midlip]"] == 13
        assert codes["p_new_min[lower_t_midlip]"] == 15  # a change of -1800 FAPU is -900 levels
        out = decode(data, unsent="drop").table
        assert out.values[:, 11].tolist() == [1500, -300]
    tight = _range_codes(encode(table, EncoderOptions(ranges="tight")))
    default = _range_codes(encode(table, EncoderOptions(ranges="default")))
    assert tight["i_new_min[lower_t_midlip]"] == 0 and default["i_new_min[lower_t_midlip]"] == 10


def test_p_range_overflow_forces_an_i_plane() -> None:
    table = FapTable.from_frames(25, [{3: -1800}, {3: -1700}, {3: 1800}, {3: 1790}])
    assert _types(table, fap_quant=0) == "IPIP"


def test_mask_change_forces_an_i_plane() -> None:
    table = FapTable.from_frames(25, [{3: 1}, {3: 2}, {3: 3, 4: 1}, {3: 4, 4: 2}, {4: 3}])
    assert _types(table, fap_quant=0) == "IPIPI"


def test_intra_period() -> None:
    table = FapTable.from_frames(25, [{3: k} for k in range(10)])
    assert _types(table, fap_quant=0, intra_period=4) == "IPPPIPPPIP"
    assert _types(table, fap_quant=0, intra_period=0) == "IPPPPPPPPP"
    assert _types(table, fap_quant=0, intra_period=1) == "IIIIIIIIII"


def test_skipped_frames() -> None:
    table = FapTable.from_frames(25, [{3: 1}, {3: 1}, {3: 1}, {3: 2}, {3: 2}])
    assert _types(table, fap_quant=0) == "I--P-"
    assert _types(table, fap_quant=0, skip_frames=False) == "IPPPP"
    result = encode_stream(table, EncoderOptions(fap_quant=0))
    assert result.params.skips() == (2, 1)
    assert decode(result.data, unsent="drop").table == table


def test_skipping_follows_the_reconstruction() -> None:
    # At fap_quant 1 raise_b_midlip has step 2: a change of 1 quantises to 0, so the frame is skipped, and
    # the decoder's held value is within half a step of the input.
    table = FapTable.from_frames(25, [{5: 10}, {5: 11}, {5: 12}])
    assert _types(table, fap_quant=1) == "I-P"
    # A change of a 1-bit field is never skipped.
    table = FapTable.from_frames(25, [{1: (3, 4, 10, 0)}, {1: (3, 4, 10, 1)}])
    assert _types(table, fap_quant=1) == "IP"


def test_due_intra_plane_waits_for_a_coded_frame() -> None:
    table = FapTable.from_frames(25, [{3: 1}] * 5 + [{3: 2}])
    assert _types(table, fap_quant=0, intra_period=2) == "I----I"


def test_skip_run_longer_than_a_chunk() -> None:
    table = FapTable.from_frames(25, [{3: 1}] * 40 + [{3: 2}])
    result = encode_stream(table, EncoderOptions(fap_quant=0))
    assert result.params.skips() == (39, 0)
    assert decode(result.data, unsent="drop").table == table


def test_time_codes() -> None:
    table = FapTable.from_frames(Fraction(30000, 1001), [{3: k % 3} for k in range(200)])
    data = encode(table, EncoderOptions(fap_quant=0, intra_period=60, time_codes=True, skip_frames=False))
    seconds = [int(e.value) for e in inspect(data).elements if e.name == "time_code_seconds"]
    assert seconds == [0, 2, 4, 6]  # I planes at frames 0, 60, 120, 180 of 29.97 fps
    result = decode(data)
    assert result.params.time_codes and [p.time_code for p in result.planes if p.is_intra][1] == (0, 0, 2)


def test_start_code_styles() -> None:
    table = FapTable.from_frames(25, [{3: k} for k in range(6)])
    counts = {
        style: encode(table, EncoderOptions(fap_quant=0, intra_period=3, plane_start_codes=style)).count(
            b"\x00\x00\x01\xbb"
        )
        for style in ("none", "intra", "all")
    }
    assert counts == {"none": 0, "intra": 2, "all": 6}


def test_mask_types() -> None:
    table = FapTable.from_frames(25, [{**{n: 1 for n in range(3, 19)}, 19: 4, 48: 2}])  # group 2 full
    types = [
        int(e.value)
        for e in inspect(encode(table, EncoderOptions(partial_mask_type=2))).elements
        if e.name == "fap_mask_type"
    ]
    assert types == [0, 3, 2, 0, 0, 0, 2, 0, 0, 0]


def test_frame_rate_that_cannot_be_sent() -> None:
    table = FapTable.from_frames(Fraction(2997, 100), [{3: 1}])
    with pytest.raises(InputError, match="cannot express 2997/100"):
        encode(table)


def test_empty_table() -> None:
    with pytest.raises(InputError, match="empty"):
        encode(FapTable.empty(25, 0))


def test_bad_options() -> None:
    for kwargs in (
        {"fap_quant": 32},
        {"intra_period": -1},
        {"plane_start_codes": "some"},
        {"header": "x"},
        {"partial_mask_type": 3},
        {"ranges": "wide"},
    ):
        with pytest.raises(UsageError):
            EncoderOptions(**kwargs)  # type: ignore[arg-type]


def test_pattern_is_followed() -> None:
    table = FapTable.from_frames(25, [{3: k, 4: -k} for k in range(8)])
    pattern = StreamParams(Fraction(25), 8, (0, 2, 3, 6), (True, False, True, False), (1, 1, 2, 2))
    data = encode(table, EncoderOptions(), pattern=pattern)
    result = decode(data, unsent="drop")
    assert result.params.plane_frames == pattern.plane_frames
    assert result.params.intra == pattern.intra and result.params.fap_quant == pattern.fap_quant
    assert result.table == reconstruct(table, pattern, unsent="drop")
    assert result.params.frame_types() == "I-PI--P-"


def test_a_plane_pattern_that_breaks_its_rules_is_refused() -> None:
    """StreamParams checks the pattern (frames increasing, an I plane first at frame 0, the last inside the
    table, fap_quant changing at I planes only), whether fap_quant is one value throughout or not."""
    good = (Fraction(25), 8, (0, 2, 3, 6), (True, False, True, False))
    StreamParams(*good, (1, 1, 2, 2))
    StreamParams(*good, (3, 3, 3, 3))
    for frames, intra, fap_quant, message in (
        ((0, 3, 2, 6), good[3], (1, 1, 1, 1), "increase"),
        ((1, 2, 3, 6), good[3], (1, 1, 1, 1), "I plane at frame 0"),
        ((0, 2, 3, 8), good[3], (1, 1, 1, 1), "inside the table"),
        ((0, 2, 3, 6), (False, False, True, False), (1, 1, 1, 1), "I plane at frame 0"),
        ((0, 2, 3, 6), good[3], (1, 2, 2, 2), "only change at an I plane"),
        ((0, 2, 3, 6), good[3], (1, 1, 2, 3), "only change at an I plane"),
        ((0, 2, 3, 6), good[3], (1, 1, 1), "one entry per plane"),
    ):
        with pytest.raises(UsageError, match=message):
            StreamParams(Fraction(25), 8, frames, intra, fap_quant)


def test_pattern_tolerates_other_masks() -> None:
    # Coding a table "as stream S was coded" when its masks differ: P planes hold what it lacks.
    table = FapTable.from_frames(25, [{3: 5, 4: 6}, {3: 7}, {3: 8, 4: 9, 5: 1}])
    pattern = StreamParams(Fraction(25), 3, (0, 1, 2), (True, False, False), (0, 0, 0))
    out = reconstruct(table, pattern, unsent="drop")
    assert out.values[:, 10:12].tolist() == [[5, 6], [7, 6], [8, 9]]
    assert not out.mask[:, 4].any()


def test_deterministic_bytes() -> None:
    """A fixed table and options always give these bytes (change only deliberately, with spec_notes)."""
    rng = np.random.default_rng(2024)
    mask = np.zeros((50, 68), bool)
    mask[:, [0, 1, 2, 3, 18, 47]] = True
    values = np.zeros((50, 76), np.int64)
    values[:, 0] = rng.integers(0, 15, 50)
    values[:, 2] = rng.integers(0, 64, 50)
    values[:, 4] = 3
    values[:, 5] = 40
    values[:, 10] = np.cumsum(rng.integers(-20, 21, 50))
    values[:, 11] = rng.integers(-50, 51, 50)
    values[:, 26] = rng.integers(-100, 101, 50)
    values[:, 55] = np.cumsum(rng.integers(-900, 901, 50))
    table = FapTable(25, mask, values)
    data = encode(table, EncoderOptions(fap_quant=1, intra_period=20, time_codes=True))
    assert encode(table, EncoderOptions(fap_quant=1, intra_period=20, time_codes=True)) == data
    assert hashlib.sha256(data).hexdigest()[:16] == GOLDEN, hashlib.sha256(data).hexdigest()[:16]


GOLDEN = "de8d322209ac2808"


def test_segment_spans_are_the_sequence_of_pairs_they_replaced() -> None:
    """EncodeResult.segments (SegmentSpans, one int64 array of (start, end, flush slack)) reads, compares and
    hashes as the tuple of (start, end) pairs it was before session 12 (equal to tuples, not to lists); the
    slack is not part of it."""
    from array import array

    from mpeg4fa.codecs.fba import SegmentSpans

    spans = SegmentSpans(array("q", [3, 10, -1, 12, 30, 7, 31, 40, 0]))
    pairs = ((3, 10), (12, 30), (31, 40))
    assert len(spans) == 3 and tuple(spans) == pairs and list(spans) == list(pairs)
    assert spans[0] == (3, 10) and spans[-1] == (31, 40) and spans[1:] == pairs[1:] and spans[::-1] == pairs[::-1]
    with pytest.raises(IndexError):
        spans[3]
    with pytest.raises(IndexError):
        spans[-4]
    assert spans == pairs and pairs == spans and hash(spans) == hash(pairs)
    assert spans != list(pairs) and list(pairs) != spans  # as the tuple was: equal to tuples only
    source = array("q", [1, 2, 0])
    kept = SegmentSpans(source)
    source[0] = 5  # the caller's array changed afterwards: the spans keep their own copy
    assert kept == ((1, 2),) and hash(kept) == hash(((1, 2),))
    assert spans == SegmentSpans(array("q", [3, 10, 5, 12, 30, 0, 31, 40, 9]))  # another slack: the same spans
    assert spans != SegmentSpans(array("q", [3, 10, -1, 12, 31, 7, 31, 40, 0]))
    assert spans != pairs[:2] and spans != ((3, 10), (12, 30), (31, 41)) and spans != "abc"
    assert SegmentSpans() == () and len(SegmentSpans()) == 0
    for bad in ([3, 10, -1], array("i", [3, 10, -1]), array("q", [3, 10])):
        with pytest.raises(UsageError, match="triples"):
            SegmentSpans(bad)  # type: ignore[arg-type]
