"""Bad streams: every problem is an InputError (or UnsupportedError) with a bit offset and a syntax path,
never another exception or a hang; --resync continues at the next I plane and reports the frames lost."""

from __future__ import annotations

import random

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpeg4fa.bits import EndOfStream
from mpeg4fa.codecs.fba import EncoderOptions, decode, encode, inspect
from mpeg4fa.codecs.fba.arith import StuffingError
from mpeg4fa.errors import InputError, UnsupportedError
from mpeg4fa.table.fap_table import FapTable
from tests.hypothesis_profiles import examples


def _table(frames: int = 12) -> FapTable:
    rows = []
    for k in range(frames):
        rows.append(
            {
                1: (k % 15, (k + 3) % 15, (5 * k) % 64, k % 2),
                2: (k % 7, 40, 2, 10, 0, 1),
                3: 30 * k - 100,
                19: -k,
                48: 200 * k,
            }
        )
    return FapTable.from_frames(25, rows)


def _stream(**options: object) -> bytes:
    return encode(_table(), EncoderOptions(fap_quant=0, **options))  # type: ignore[arg-type]


def _element(data: bytes, name: str, nth: int = 0, path_part: str = "") -> tuple[int, int]:
    """(bit, nbits) of the ``nth`` element called ``name`` (whose path contains ``path_part``)."""
    found = [e for e in inspect(data).elements if e.name == name and path_part in e.path and e.nbits is not None]
    element = found[nth]
    assert element.nbits is not None
    return element.bit, element.nbits


def _patch(data: bytes, bit: int, nbits: int, value: int) -> bytes:
    whole = int.from_bytes(data, "big")
    total = len(data) * 8
    shift = total - bit - nbits
    whole &= ~(((1 << nbits) - 1) << shift)
    whole |= value << shift
    return whole.to_bytes(len(data), "big")


def _fails(data: bytes, cls: type[InputError] = InputError, **kw: object) -> InputError:
    with pytest.raises(cls) as info:
        decode(data, **kw)  # type: ignore[arg-type]
    error = info.value
    assert error.bit is not None and error.path, str(error)
    return error


# -- truncation and random damage ------------------------------------------------------------------------
@pytest.mark.parametrize(
    "options",
    [
        {"plane_start_codes": "none", "header": "none"},
        {"plane_start_codes": "all", "header": "vos"},
        {"plane_start_codes": "intra", "header": "vo", "time_codes": True, "intra_period": 4},
    ],
)
def test_truncation_at_every_byte(options: dict[str, object]) -> None:
    data = _stream(**options)
    full = decode(data, unsent="drop").table
    for cut in range(len(data)):
        for resync in (False, True):
            try:
                result = decode(data[:cut], unsent="drop", resync=resync)
            except InputError as e:
                assert e.bit is not None
                continue
            table = result.table
            assert table.num_frames <= full.num_frames
            if not result.lost:  # a clean shorter decode is a prefix of the full one
                assert table == full[: table.num_frames]


@settings(max_examples=examples(300), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 255)), min_size=1, max_size=4),
    st.booleans(),
    st.sampled_from(("none", "intra", "all")),
)
def test_damaged_streams_only_raise_input_errors(edits: list[tuple[int, int]], resync: bool, starts: str) -> None:
    data = bytearray(_stream(plane_start_codes=starts, intra_period=4))
    for where, value in edits:
        data[where % len(data)] = value
    try:
        decode(bytes(data), resync=resync)
    except InputError as e:
        assert e.bit is not None or e.path
    inspect(bytes(data))  # never raises for bad data


@settings(max_examples=examples(300), deadline=None)
@given(st.binary(max_size=200))
def test_arbitrary_bytes(data: bytes) -> None:
    for prefix in (b"", b"\x00\x00\x01\xba", b"\x00\x00\x01\xb0\x61\x00\x00\x01\xb5\x23\x00\x00\x01\xba"):
        try:
            decode(prefix + data, resync=True)
        except InputError:
            pass


# -- start codes and headers -----------------------------------------------------------------------------
def test_not_a_stream() -> None:
    e = _fails(b"\x00\x00\x01\xb3" + bytes(20))
    assert e.bit == 0 and "not an FBA elementary stream" in e.message
    _fails(b"")


def test_wrong_fba_object_start_code() -> None:
    data = _stream(header="vos")
    bit, _ = _element(data, "fba_object_start_code")
    e = _fails(_patch(data, bit, 32, 0x000001BC))
    assert e.bit == bit and e.path[-1] == "fba_object"


def test_wrong_visual_object_start_code() -> None:
    data = _stream(header="vos")
    bit, _ = _element(data, "visual_object_start_code")
    e = _fails(_patch(data, bit, 32, 0x000001B6))
    assert e.bit == bit and e.path == ("visual_object",)


def test_not_an_fba_visual_object() -> None:
    data = _stream(header="vo")
    bit, _ = _element(data, "visual_object_type")
    e = _fails(_patch(data, bit, 4, 0b0001), UnsupportedError)
    assert "video" in e.message and e.path[-1] == "visual_object_type"


def test_bad_stuffing_before_a_start_code() -> None:
    data = _stream(plane_start_codes="all")
    bit, nbits = _element(data, "stuffing", path_part="fba_object_plane[1]")
    e = _fails(_patch(data, bit, nbits, 0))
    assert e.path[-1] == "stuffing" and e.bit == bit


def test_start_code_emulation_is_prevented() -> None:
    """A plane without start code whose first bits would read as a start-code prefix gets one after all."""
    from mpeg4fa.codecs.fba.encoder import _assemble

    first = (0b1011_1111_1111, 12)  # plane 1 starts at bit 44: the decoder checks bits 48..71
    second = (int("001" + "0" * 24 + "1" + "0110", 2), 32)  # "001" header, then 0x000001 at bit 48
    options = EncoderOptions(header="none", plane_start_codes="none")
    data = _assemble([first, second], [False, False], options)
    # fba_object start code, then plane 0, then (stuffing + 0x000001BB) before plane 1.
    assert data.count(b"\x00\x00\x01\xbb") == 1
    bits = format(int.from_bytes(data, "big"), f"0{len(data) * 8}b")
    assert bits[32:44] == "101111111111" and bits[44:48] == "0111" and bits[48:80] == format(0x000001BB, "032b")
    assert bits[80:112] == format(second[0], "032b")
    # Real streams: whatever the values, decoding gives back the table.
    rng = np.random.default_rng(5)
    for _ in range(30):
        mask = np.ones((40, 68), bool) * (rng.random(68) < 0.5)
        mask[:, :2] = False
        values = rng.integers(-3, 4, (40, 76)) * (rng.random((40, 76)) < 0.2)
        table = FapTable(25, mask, values)
        data = encode(table, EncoderOptions(fap_quant=0, plane_start_codes="none", skip_frames=False))
        assert decode(data, unsent="drop").table == table


def test_the_first_emulating_plane_is_found_from_the_prefixes() -> None:
    """encoder._first_emulation looks only near the start-code prefixes in the data: it finds the plane the
    plain check of every plane finds (the first without a start code whose decoder check, at the byte after
    its first bit, reads 0x000001), on random data dense in prefixes."""
    from mpeg4fa.codecs.fba.encoder import _first_emulation

    rng = random.Random(11)
    for _ in range(300):
        data = bytes(rng.choice((0, 0, 1, 0xB0, rng.randrange(256))) for _ in range(rng.randrange(1, 80)))
        positions = sorted(rng.sample(range(len(data) * 8), rng.randrange(min(len(data) * 8, 40) + 1)))
        starts = [rng.random() < 0.3 for _ in positions]
        plain = next(
            (
                i
                for i, pos in enumerate(positions)
                if not starts[i] and data[(pos >> 3) + 1 : (pos >> 3) + 4] == b"\0\0\1"
            ),
            None,
        )
        assert _first_emulation(data, positions, starts) == plain


# -- reserved and impossible values ------------------------------------------------------------------------
def test_body_animation_planes_are_unsupported() -> None:
    data = _stream()
    bit, _ = _element(data, "fba_object_mask")
    for value in (2, 3):
        e = _fails(_patch(data, bit, 2, value), UnsupportedError)
        assert e.path[-1] == "fba_object_mask" and "BAP" in e.message


def test_fba_object_mask_zero_is_reserved() -> None:
    data = _stream()
    bit, _ = _element(data, "fba_object_mask", 1)
    e = _fails(_patch(data, bit, 2, 0))
    assert "reserved" in e.message and e.bit == bit


def test_dct_coding_is_unsupported_not_misparsed() -> None:
    data = _stream()
    bit, _ = _element(data, "coding_type")
    e = _fails(_patch(data, bit, 1, 1), UnsupportedError)
    assert e.bit == bit and e.path[-1] == "coding_type" and "DCT" in e.message
    # --resync does not skip it either: it is not damage.
    _fails(_patch(data, bit, 1, 1), UnsupportedError, resync=True)


def test_group_marker_bit() -> None:
    data = _stream()
    bit, _ = _element(data, "marker_bit", path_part="fap_group[4]")
    e = _fails(_patch(data, bit, 1, 0))
    assert e.bit == bit and e.path[-2:] == ("fap_group[4]", "marker_bit")


def test_range_list_marker_bit() -> None:
    data = _stream()
    bit, _ = _element(data, "marker_bit", 7, path_part="decode_new_minmax")
    e = _fails(_patch(data, bit, 1, 0))
    assert e.bit == bit and "decode_new_minmax" in e.path


def test_reserved_time_code() -> None:
    data = _stream(time_codes=True)
    bit, _ = _element(data, "time_code_minutes")
    e = _fails(_patch(data, bit, 6, 60))
    assert "reserved" in e.message and "decode_time_code" in e.path
    bit, _ = _element(data, "marker_bit", path_part="decode_time_code")
    assert "marker_bit" in _fails(_patch(data, bit, 1, 0)).path


def test_zero_frame_rate() -> None:
    data = _stream()
    bit, _ = _element(data, "frame_rate")
    e = _fails(_patch(data, bit, 12, 0))
    assert "0 fps" in e.message and e.path[-1] == "decode_frame_rate"


def test_frame_rate_change() -> None:
    data = _stream(intra_period=4)
    bit, _ = _element(data, "frame_rate", 1)
    _fails(_patch(data, bit, 8, 30), UnsupportedError)


def test_p_plane_first() -> None:
    data = _stream(header="none", plane_start_codes="none")
    e = _fails(_patch(data, 32, 1, 0))
    assert "before any I plane" in e.message


def test_select_out_of_range_through_prediction() -> None:
    # A P plane whose viseme_select1 delta takes it beyond 0..14 cannot come from a valid encoder.
    table = FapTable.from_frames(25, [{1: (14, 0, 0, 0)}, {1: (14, 0, 0, 0)}, {1: (14, 0, 0, 0)}])
    data = encode(table, EncoderOptions(fap_quant=0, skip_frames=False, header="none", plane_start_codes="none"))
    found = inspect(data)
    seg = next(e for e in found.elements if e.name == "viseme_segment" and "plane[1]" in e.path)
    assert seg.nbits is not None
    # Re-encode the P segment with delta +14 in place of 0, same length or not: rebuild by hand.
    from mpeg4fa.codecs.fba.arith import encode_segment
    from mpeg4fa.codecs.fba.models import FenwickModel

    value, count = encode_segment([FenwickModel(29), FenwickModel(29), FenwickModel(127)], [28, 14, 63])
    bits = format(int.from_bytes(data, "big"), f"0{len(data) * 8}b")
    new = bits[: seg.bit] + format(value, f"0{count}b") + bits[seg.bit + seg.nbits :]
    new += "0" * (-len(new) % 8)
    e = _fails(int(new, 2).to_bytes(len(new) // 8, "big"))
    assert "viseme_select1" in e.message and "outside 0..14" in e.message


def test_arithmetic_stuffing_violation_has_a_path() -> None:
    table = FapTable.from_frames(25, [{3: -1860}] + [{3: -1860 + 0}] * 1)
    data = encode(table, EncoderOptions(fap_quant=0, header="none", plane_start_codes="none", skip_frames=False))
    # Force a violation: find a stuffed bit in the coded data by re-encoding a zero-heavy segment.
    from mpeg4fa.codecs.fba.arith import decode_segment, encode_segment

    value, count = encode_segment([2] * 30, [1] * 30)
    assert count > 23
    bad = value & ~(1 << (count - 23))  # clear the stuffed '1' after 22 zeros
    payload = bad.to_bytes((count + 7) // 8 + 2, "big")
    with pytest.raises(StuffingError):
        decode_segment(payload, len(payload) * 8, (len(payload) * 8 - 16) - count, [2] * 30)
    assert decode(data, unsent="drop").table == table


def test_truncated_error_is_end_of_stream() -> None:
    data = _stream()
    e = _fails(data[:40], EndOfStream)
    assert e.bit is not None and e.bit <= 40 * 8


def test_trailing_data_and_missing_end_code() -> None:
    data = _stream()
    assert decode(data + b"junk").warnings
    assert decode(data + b"\x00\x00").warnings == ()
    without = data[:-4]
    result = decode(without[:-1] if without[-1] == 0x7F else without)
    assert any("end_code" in w for w in result.warnings)


@pytest.mark.parametrize("cut", [1, 2, 3])
def test_an_end_code_cut_short_is_a_warning_not_a_phantom_plane(cut: int) -> None:
    """00 / 00 00 / 00 00 01 after the stuffing at the end: the end code cut short (the planes before it are
    whole). It read as a plane whose fba_object_mask said "body animation" (UnsupportedError)."""
    data = _stream()
    assert data.endswith(b"\x00\x00\x01\xb1")
    result = decode(data[:-cut])
    assert result.table == decode(data).table
    want = (
        f"the stream ends inside a start code ({4 - cut} of its 4 bytes, after next_start_code() stuffing): "
        "the end code, or the next plane's start code, cut short"
    )
    assert [w for w in result.warnings if "inside a start code" in w] == [want]
    _fails(data[:-cut] + b"\x07")  # anything else there is still a plane, and damaged


def test_second_fba_object_is_unsupported() -> None:
    data = _stream(header="none")
    _fails(data[:-4] + b"\x00\x00\x01\xba" + data[4:], UnsupportedError)


# -- resynchronisation -------------------------------------------------------------------------------------
def _long_table(frames: int = 100) -> FapTable:
    return FapTable.from_frames(25, [{3: (7 * k) % 300, 19: k % 50, 48: 10 * k} for k in range(frames)])


def test_resync_with_time_codes() -> None:
    table = _long_table()
    data = encode(table, EncoderOptions(fap_quant=0, intra_period=25, time_codes=True, skip_frames=False))
    good = decode(data).table
    bit, _ = _element(data, "marker_bit", path_part="fba_object_plane[25]")  # the I plane at frame 25
    damaged = _patch(data, bit, 1, 0)
    e = _fails(damaged)
    assert e.bit == bit
    result = decode(damaged, resync=True)
    assert [(r.first_frame, r.num_frames) for r in result.lost] == [(25, 25)]
    out = result.table
    assert out.num_frames == 100
    assert out[:25] == good[:25] and out[50:] == good[50:]
    assert (out.values[25:50] == good.values[24]).all()
    assert result.frames_lost == 25


def test_resync_with_start_codes_on_every_plane() -> None:
    table = _long_table()
    data = encode(table, EncoderOptions(fap_quant=0, intra_period=25, plane_start_codes="all", skip_frames=False))
    bit, _ = _element(data, "marker_bit", path_part="fba_object_plane[25]")
    result = decode(_patch(data, bit, 1, 0), resync=True)
    assert [(r.first_frame, r.num_frames) for r in result.lost] == [(25, 25)]
    assert result.table[50:] == decode(data).table[50:]


def test_resync_without_start_codes_stops() -> None:
    table = _long_table(30)
    data = encode(table, EncoderOptions(fap_quant=0, intra_period=10, plane_start_codes="none"))
    bit, _ = _element(data, "marker_bit", path_part="fba_object_plane[10]")
    result = decode(_patch(data, bit, 1, 0), resync=True)
    assert result.lost and result.table.num_frames <= 30
    assert any("no resynchronisation point" in w for w in result.warnings)


def test_tiny_last_plane_without_end_code() -> None:
    # An empty P plane is 6 bits: is_intra 0, mask 01, skip 0, then the empty segment '01'.
    table = FapTable.from_frames(25, [{}, {}])
    data = encode(table, EncoderOptions(header="none", plane_start_codes="none", skip_frames=False))
    body = data[: data.rindex(b"\x00\x00\x01\xb1")]
    bits = format(int.from_bytes(body, "big"), f"0{len(body) * 8}b").rstrip("1")[:-1]  # drop the stuffing
    assert bits.endswith("001001")
    for pad in ("", "00", "0111"):
        padded = bits + pad
        padded += "0" * (-len(padded) % 8)
        result = decode(int(padded, 2).to_bytes(len(padded) // 8, "big"), unsent="drop")
        assert result.table == table and result.warnings


def test_absurd_skip_count_is_refused() -> None:
    from mpeg4fa.bits import BitWriter
    from mpeg4fa.codecs.fba.syntax import CodingState, FbaPlane, SyntaxWriter, fba_object_plane
    from mpeg4fa.table.fap_table import MAX_FRAMES

    w = BitWriter()
    w.write_u(0x000001BA, 32)
    plane = FbaPlane(is_frame_rate=True, frame_rate=25, fap_quant=1, skip_frames=True)
    plane.number_of_frames_to_skip = MAX_FRAMES  # ~140 000 chunks of 15: one frame too many
    fba_object_plane(SyntaxWriter(w), CodingState(), plane)
    e = _fails(w.getvalue())
    assert "number_of_frames_to_skip" in e.message or "frames" in e.message
