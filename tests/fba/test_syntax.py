"""The syntax structures bit for bit (fba.md s1, s5, s6), the temporal header, and stream framings."""

from __future__ import annotations

from fractions import Fraction

import pytest

from mpeg4fa.bits import BitReader, BitWriter
from mpeg4fa.codecs.fba import EncoderOptions, decode, encode
from mpeg4fa.codecs.fba.arith import encode_segment
from mpeg4fa.codecs.fba.constants import DEFAULT_RANGE_CODES, MARKER_BEFORE
from mpeg4fa.codecs.fba.quant import (
    code_for_range,
    codes_for_ranges,
    high_level_ranges,
    max_level,
    quant,
    range_from_code,
)
from mpeg4fa.codecs.fba.syntax import (
    CodingState,
    FbaPlane,
    StreamHeader,
    SyntaxReader,
    SyntaxWriter,
    decode_skip_frames,
    fba_object_plane,
    next_start_code,
    visual_object,
    visual_object_sequence_start,
)
from mpeg4fa.codecs.fba.temporal import fields_from_fps, fps_from_fields, time_code_for
from mpeg4fa.errors import InputError
from mpeg4fa.table.fap_table import FapTable


def _hex_bits(bits: str) -> bytes:
    bits = bits.replace(" ", "")
    assert len(bits) % 8 == 0, len(bits)
    return int(bits, 2).to_bytes(len(bits) // 8, "big")


def test_minimal_stream_bit_for_bit() -> None:
    """One I plane sending FAP 3 = 0 at fap_quant 1, 25 fps, Visage framing: every bit spelled out."""
    table = FapTable.from_frames(25, [{3: 0}])
    data = encode(table, EncoderOptions(fap_quant=1, header="none", plane_start_codes="none"))
    groups = "1 00" + " 1 01 1000000000000000" + " 1 00" * 8
    ranges = "1 00000" + " 1" * 17  # 18 marker bits per list; FAP 3's code right after the first
    plane = (
        "1 01"  # is_intra, fba_object_mask = FAPs
        " 1 00011001 0000 0"  # is_frame_rate, frame_rate 25, seconds 0, frequency_offset 0
        " 0 0"  # is_time_code, skip_frames
        " 00001 " + groups + " 0 0 1111 " + " ".join([ranges] * 4) + " 01"  # ... the empty-range segment flush
    )
    bits = plane.replace(" ", "")
    stuffing = 8 - len(bits) % 8
    expected = b"\x00\x00\x01\xba" + _hex_bits(bits + "0" + "1" * (stuffing - 1)) + b"\x00\x00\x01\xb1"
    assert data == expected
    assert decode(data, unsent="drop").table == table


def test_vos_and_vo_headers() -> None:
    table = FapTable.from_frames(25, [{3: 5}])
    vos = encode(table, EncoderOptions(header="vos"))
    assert vos[:4] == b"\x00\x00\x01\xb0" and vos[4] == 0x61
    assert vos[5:10] == b"\x00\x00\x01\xb5\x23"  # is_visual_object_identifier 0, type 0100, stuffing 011
    assert vos[10:14] == b"\x00\x00\x01\xba"
    vo = encode(table, EncoderOptions(header="vo"))
    assert vo[:5] == b"\x00\x00\x01\xb5\x23"
    for data, style in ((vos, "vos"), (vo, "vo"), (encode(table, EncoderOptions(header="none")), "none")):
        result = decode(data)
        assert result.header.style == style and result.params.header == style
        assert data.endswith(b"\x00\x00\x01\xb1")


def test_visual_object_identifier_and_user_data_are_read() -> None:
    w = BitWriter()
    io = SyntaxWriter(w)
    header = StreamHeader(
        profile_and_level_indication=0x62,
        is_visual_object_identifier=True,
        visual_object_verid=1,
        visual_object_priority=3,
    )
    visual_object_sequence_start(io, header)
    w.write_u(0x000001B2, 32)  # user data after the profile
    w.write_u(int.from_bytes(b"hello", "big"), 40)
    visual_object(io, header)
    body = encode(FapTable.from_frames(25, [{3: 5}]), EncoderOptions(fap_quant=0, header="none"))
    data = w.getvalue() + body
    result = decode(data)
    assert result.header.user_data == [b"hello"]
    assert result.header.visual_object_verid == 1 and result.header.visual_object_priority == 3
    assert result.header.profile_and_level_indication == 0x62
    assert result.table.values[0, 10] == 5


def test_next_start_code() -> None:
    for already in range(8):
        w = BitWriter()
        w.write_u(0, already)
        next_start_code(SyntaxWriter(w))
        count = 8 - already
        assert w.tell() == 8 and w.bits_from(already) == ((1 << (count - 1)) - 1, count)


@pytest.mark.parametrize(
    "skip, chunks",
    [
        (0, "0000"),
        (14, "1110"),
        (15, "1111 0000"),
        (16, "1111 0001"),
        (30, "1111 1111 0000"),
        (47, "1111 1111 1111 0010"),
    ],
)
def test_skip_frame_chunks(skip: int, chunks: str) -> None:
    w = BitWriter()
    plane = FbaPlane(number_of_frames_to_skip=skip)
    decode_skip_frames(SyntaxWriter(w), plane)
    bits = chunks.replace(" ", "")
    assert w.bits_from(0) == (int(bits, 2), len(bits))
    back = FbaPlane()
    decode_skip_frames(SyntaxReader(BitReader(w.getvalue())), back)
    assert back.number_of_frames_to_skip == skip


@pytest.mark.parametrize(
    "fps, fields",
    [
        (Fraction(25), (25, 0, 0)),
        (Fraction(30000, 1001), (30, 0, 1)),
        (Fraction(24000, 1001), (24, 0, 1)),
        (Fraction(60000, 1001), (60, 0, 1)),
        (Fraction(10), (10, 0, 0)),
        (Fraction(50), (50, 0, 0)),
        (Fraction(25, 2), (12, 8, 0)),
        (Fraction(1, 2), (0, 8, 0)),
        (Fraction(4095, 16), (255, 15, 0)),
    ],
)
def test_frame_rate_fields(fps: Fraction, fields: tuple[int, int, int]) -> None:
    assert fields_from_fps(fps) == fields
    assert fps_from_fields(*fields) == fps


@pytest.mark.parametrize("fps", [Fraction(2997, 100), Fraction(256), Fraction(1, 3), Fraction(100, 3)])
def test_inexpressible_frame_rates(fps: Fraction) -> None:
    with pytest.raises(InputError, match="cannot express"):
        fields_from_fps(fps)


def test_time_code() -> None:
    assert time_code_for(Fraction(0)) == (0, 0, 0)
    assert time_code_for(Fraction(3661999, 1000)) == (1, 1, 1)
    with pytest.raises(InputError):
        time_code_for(Fraction(24 * 3600))


def test_quantiser() -> None:
    assert [quant(x, 2) for x in (-3, -2, -1, 0, 1, 2, 3)] == [-2, -1, 0, 0, 0, 1, 2]
    assert [quant(x, 3) for x in (-2, -1, 1, 2, 4, 5)] == [-1, 0, 0, 1, 1, 2]
    assert quant(-7716, 170) == -45 and quant(17, 0) == 17
    for step in range(1, 40):
        for x in range(-200, 201):
            assert abs(quant(x, step) * step - x) <= step // 2


def test_ranges() -> None:
    assert range_from_code(31, 0) == 1860 and range_from_code(31, 1) == 1860
    assert range_from_code(31, 7) == 265 and range_from_code(1, 31) == 1
    assert max_level(31) == 60
    assert code_for_range(0, 0) == 0 and code_for_range(1, 0) == 1 and code_for_range(60, 0) == 1
    assert code_for_range(61, 0) == 2 and code_for_range(1861, 0) is None
    for fq in range(32):
        for level in range(0, max_level(fq) + 1, 7):
            code = code_for_range(level, fq)
            assert code is not None and range_from_code(code, fq) >= level
            assert code == 0 or range_from_code(code - 1, fq) < level
        levels = list(range(max_level(fq) + 1))  # the encoder's form for an I plane's four slots: the same codes
        assert codes_for_ranges(levels, fq) == [code_for_range(level, fq) for level in levels]
        with pytest.raises(ValueError, match="no range code"):
            codes_for_ranges([0, max_level(fq) + 1], fq)
    assert DEFAULT_RANGE_CODES[63] == (12, 12, 3, 3)  # raise_nose: 680 rounds up to 720
    assert high_level_ranges(2)[0][2] == (0, 32) and high_level_ranges(0)[1][2] == (-63, 63)
    assert len(MARKER_BEFORE) == 18


def _write_plane(plane: FbaPlane, st: CodingState) -> tuple[int, int]:
    w = BitWriter()
    fba_object_plane(SyntaxWriter(w), st, plane)
    return w.bits_from(0)


def test_ranges_not_resent_fall_back_to_the_defaults() -> None:
    """A foreign stream that sends no new min/max: the fba.md s3 defaults (rounded to 60) apply."""
    plane = FbaPlane(
        is_frame_rate=True,
        frame_rate=25,
        fap_quant=1,
        is_i_new_max=False,
        is_i_new_min=False,
        is_p_new_max=False,
        is_p_new_min=False,
    )
    plane.fap_mask_type[1] = 1
    plane.fap_mask[2] = True  # FAP 3 open_jaw: I range +-1080, P range +-360 at fap_quant 1
    plane.faps = [-1080]
    st = CodingState()
    head = _write_plane(plane, st)
    assert st.low_i_min == [-1080] and st.low_p_max == [360]
    p = FbaPlane(is_intra=False, faps=[360])
    tail = _write_plane(p, st)
    w = BitWriter()
    w.write_u(0x000001BA, 32)
    w.write_u(*head)
    w.write_u(*tail)
    next_start_code(SyntaxWriter(w))
    w.write_u(0x000001B1, 32)
    out = decode(w.getvalue(), unsent="drop").table
    assert out.values[:, 10].tolist() == [-4320, -4320 + 1440]  # open_jaw has QP 4


def test_segment_layout_of_a_p_plane() -> None:
    """A P plane: is_intra, mask, skip flag, a segment per masked high-level FAP, the FAP segment."""
    table = FapTable.from_frames(25, [{1: (1, 2, 30, 0), 3: 10}, {1: (1, 2, 30, 1), 3: 11}])
    data = encode(table, EncoderOptions(fap_quant=0, header="none", plane_start_codes="none"))
    result = decode(data, unsent="drop")
    assert result.table == table
    second = result.planes[1]
    assert not second.is_intra
    st = CodingState()
    first = FbaPlane()
    reader = SyntaxReader(BitReader(data))
    reader.bits.seek(32)
    fba_object_plane(reader, st, first)
    plane = FbaPlane(index=1)
    fba_object_plane(reader, st, plane)
    assert plane.viseme == [0, 0, 0] and plane.viseme_def == 1 and plane.faps == [1]
    # 3 header bits + skip flag, viseme segment, viseme_def, FAP segment.
    p_models = [29, 29, 127]
    viseme_bits = encode_segment(p_models, [14, 14, 63])[1]
    assert plane.end - plane.bit > 4 + viseme_bits


def test_syntax_functions_cite_their_source() -> None:
    """One function per syntax structure, named as in the standard, its docstring starting with the clause."""
    import inspect as pyinspect

    from mpeg4fa.codecs.fba import syntax

    names = [
        name
        for name, obj in vars(syntax).items()
        if pyinspect.isfunction(obj) and obj.__module__ == syntax.__name__ and not name.startswith("_")
    ]
    assert {
        "fba_object_plane",
        "fba_object_plane_header",
        "fba_object_plane_data",
        "decode_new_minmax",
        "decode_ifap",
        "decode_pfap",
        "decode_viseme",
        "decode_expression",
        "decode_i_segment",
        "decode_skip_frames",
        "decode_time_code",
        "decode_frame_rate",
        "next_start_code",
    } <= set(names)
    for name in names:
        doc = getattr(syntax, name).__doc__ or ""
        assert doc.startswith("(14496-"), name
