"""Descriptors of ISO/IEC 14496-1: expandable sizes, ES/DecoderConfig/SLConfig/IOD round trips, bad input."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mpeg4fa.errors import InputError, UsageError
from mpeg4fa.systems.descriptors import (
    OTI_USER_PRIVATE,
    STREAM_IDS,
    STREAM_TYPE_USER_PRIVATE,
    TIMELINE_DSI_MAGIC,
    DecoderConfigDescriptor,
    ESDescriptor,
    InitialObjectDescriptor,
    ParseContext,
    SLConfigDescriptor,
    _read_header,
    audio_object_type,
    audio_sampling_frequency,
    descriptor_bytes,
    encode_size,
    parse_es_descriptor,
    parse_initial_object_descriptor,
    stream_kind,
    visual_object_type,
)

from .support import FBA_DSI, TTSI_DSI, ttsi_config


def _parse_es(data: bytes) -> ESDescriptor:
    es, end = parse_es_descriptor(data, 0, len(data), ParseContext(0, "<t>", ("esds",)))
    assert end == len(data)
    return es


@given(st.integers(0, (1 << 28) - 1))
def test_expandable_size_round_trip(size: int) -> None:
    field = encode_size(size)
    assert len(field) == max(1, (size.bit_length() + 6) // 7)
    head = b"\x05" + field
    # only the header is materialised: the reader compares the size with the room it is told about
    assert _read_header(head, 0, len(head) + size, ParseContext()) == (5, len(head), len(head) + size)
    if size:
        with pytest.raises(InputError, match="larger than"):
            _read_header(head, 0, len(head) + size - 1, ParseContext())
    if size <= 300:
        assert descriptor_bytes(0x05, bytes(size)) == head + bytes(size)


def test_expandable_size_known_bytes() -> None:
    assert encode_size(0) == b"\x00" and encode_size(127) == b"\x7f" and encode_size(128) == b"\x81\x00"
    assert encode_size((1 << 28) - 1) == b"\xff\xff\xff\x7f"
    with pytest.raises(UsageError):
        encode_size(1 << 28)


def test_mp4_es_descriptor_bytes() -> None:
    es = ESDescriptor(
        0,
        DecoderConfigDescriptor(0x40, 0x05, TTSI_DSI, buffer_size_db=100, max_bitrate=1000, avg_bitrate=500),
    )
    data = es.to_bytes()
    # tag 03, size, ES_ID 0000, flags 00 | tag 04, OTI 40, streamType 5 << 2 | reserved 1 = 0x15, ...
    assert data.hex() == "031d00000004154015000064000003e8000001f4050664084656e000060102"
    assert _parse_es(data) == es


def _long(tag: int, body: bytes) -> bytes:
    """A descriptor with its size in the 4-byte form (0x80 0x80 0x80 n) that many muxers write."""
    size = len(body)
    return bytes([tag, 0x80 | size >> 21, 0x80 | (size >> 14) & 0x7F, 0x80 | (size >> 7) & 0x7F, size & 0x7F]) + body


def test_long_form_sizes_are_read() -> None:
    config = _long(0x04, bytes.fromhex("40 15 000064 000003e8 000001f4") + _long(0x05, TTSI_DSI))
    es = _parse_es(_long(0x03, b"\x00\x00\x00" + config + _long(0x06, b"\x02")))
    assert es.decoder_config.decoder_specific_info == TTSI_DSI and es.sl_config.predefined == 2
    assert es.decoder_config.max_bitrate == 1000


@given(
    st.builds(
        SLConfigDescriptor,
        st.just(0),
        st.booleans(),
        st.booleans(),
        st.booleans(),
        st.booleans(),
        st.booleans(),
        st.booleans(),
        st.booleans(),
        st.booleans(),
        st.integers(0, 2**32 - 1),
        st.integers(0, 2**32 - 1),
        st.integers(0, 64),
        st.integers(0, 64),
        st.integers(0, 32),
        st.integers(0, 255),
        st.integers(0, 15),
        st.integers(0, 16),
        st.integers(0, 16),
    )
)
def test_custom_sl_config_round_trip(sl: SLConfigDescriptor) -> None:
    es = ESDescriptor(
        7,
        DecoderConfigDescriptor(0x20, 0x04, FBA_DSI),
        sl,
        stream_priority=3,
        depends_on_es_id=9,
        url=b"x",
        ocr_es_id=5,
    )
    assert _parse_es(es.to_bytes()) == es


def test_sl_config_with_durations_and_start_stamps() -> None:
    sl = SLConfigDescriptor(
        0,
        use_time_stamps_flag=False,
        duration_flag=True,
        time_stamp_length=33,
        time_scale=30000,
        access_unit_duration=1001,
        composition_unit_duration=1001,
        start_decoding_time_stamp=2**33 - 1,
        start_composition_time_stamp=5,
    )
    es = ESDescriptor(1, DecoderConfigDescriptor(0x20, 0x04, FBA_DSI), sl)
    assert _parse_es(es.to_bytes()) == es


def test_initial_object_descriptor_round_trip() -> None:
    iod = InitialObjectDescriptor(1, 0xFF, 0xFF, 0xFE, 0x61, 0xFF, es_id_incs=(1, 2))
    data = iod.to_bytes()
    # MP4_IOD_Tag, size 19, ObjectDescriptorID 1 | URL 0 | inline 0 | reserved 1111, profiles, 2 ES_ID_Inc
    assert data.hex() == "1013004fffff" + "fe61ff" + "0e0400000001" + "0e0400000002"
    assert parse_initial_object_descriptor(data, 0, len(data), ParseContext()) == iod
    streamed = InitialObjectDescriptor(
        1, es_descriptors=(ESDescriptor(1, DecoderConfigDescriptor(0x40, 5, TTSI_DSI)),), tag=0x02
    )
    data = streamed.to_bytes()
    assert parse_initial_object_descriptor(data, 0, len(data), ParseContext()) == streamed


@pytest.mark.parametrize(
    "data, message",
    [
        (b"", "expected a descriptor tag"),
        (b"\x03", "size field is cut off"),
        (b"\x03\x80\x80\x80\x80\x01", "more than 4 bytes"),
        (b"\x03\x10\x00\x00", "declared size 16 is larger than the 2 byte"),
        (b"\x04\x00", "expected an ES_Descriptor"),
        (b"\x03\x03\x00\x01\x00", "no DecoderConfigDescriptor"),
        (b"\x03\x05\x00\x01\x00\x04\x00", "malformed"),
        (bytes.fromhex("03 14 0000 00 04 0d 40 15 000000 00000000 00000000 06 00"), "cut off"),
        (bytes.fromhex("03 12 0000 00 04 0d 40 15 000000 00000000 00000000"), "no SLConfigDescriptor"),
        (bytes.fromhex("03 16 0000 00 04 0d 40 15 000000 00000000 00000000 06 02 00 ff"), "cut off"),
        (bytes.fromhex("03 17 0000 00 04 0d 40 15 000000 00000000 00000000 06 01 02 05 05"), "larger than"),
    ],
)
def test_bad_es_descriptors(data: bytes, message: str) -> None:
    with pytest.raises(InputError, match=message) as info:
        parse_es_descriptor(data, 0, len(data), ParseContext(100, "<t>", ("esds",)))
    assert info.value.bit is not None and info.value.bit >= 800  # absolute: the context's base counts
    assert info.value.path[0] == "esds"


def test_truncated_es_descriptor_is_always_an_input_error() -> None:
    es = ESDescriptor(
        0,
        DecoderConfigDescriptor(0x40, 5, TTSI_DSI),
        SLConfigDescriptor(0, True, True, True, time_stamp_resolution=1000, time_stamp_length=32, au_seq_num_length=8),
    )
    data = es.to_bytes()
    for cut in range(len(data)):
        with pytest.raises(InputError):
            parse_es_descriptor(data[:cut], 0, cut, ParseContext())


def test_dsi_sniffing() -> None:
    assert audio_object_type(TTSI_DSI) == 12 and audio_sampling_frequency(TTSI_DSI) == 16000
    assert audio_sampling_frequency(ttsi_config(sfi=7)) == 22050
    assert audio_object_type(b"\xf8\x20") == 32 + 1  # escape 31, then 6 bits
    assert audio_object_type(b"") is None and audio_sampling_frequency(b"\x60") is None
    assert visual_object_type(FBA_DSI) == 4
    assert visual_object_type(bytes.fromhex("000001b0 01 000001b5 89 10")) == 1  # verid/priority then type 1
    assert visual_object_type(b"\x00\x00\x01\xb5") is None and visual_object_type(b"") is None
    assert stream_kind(0x40, 5, TTSI_DSI) == ("ttsi", "")
    assert stream_kind(0x20, 4, FBA_DSI) == ("fba", "")
    assert stream_kind(0x40, 5, bytes.fromhex("1210"))[0] is None  # AAC LC
    assert "visual_object_type 1" in stream_kind(0x20, 4, bytes.fromhex("000001b5 09"))[1]
    assert "without a visual object header" in stream_kind(0x20, 4, b"")[1]
    assert stream_kind(0x6B, 5, b"")[0] is None
    assert stream_kind(0xC0, 0x20, b"m4ft\x01") == ("timeline", "") == stream_kind(0xC0, 0x20, b"m4ft")
    for oti, stream_type, dsi in (
        (0xC0, 0x20, b"m4f"),
        (0xC0, 0x20, b"M4FT\x01"),
        (0xC1, 0x20, b"m4ft"),
        (0xC0, 5, b"m4ft"),
    ):
        assert stream_kind(oti, stream_type, dsi)[0] is None, (oti, stream_type, dsi)
    # the first user-private values (14496-1 §7.2.6.6.2 Tables 5 and 6): 0xC0..0xFE and 0x20..0x3F
    assert (OTI_USER_PRIVATE, STREAM_TYPE_USER_PRIVATE, TIMELINE_DSI_MAGIC) == (0xC0, 0x20, b"m4ft")
    assert STREAM_IDS == {"ttsi": (0x40, 0x05), "fba": (0x20, 0x04), "timeline": (0xC0, 0x20)}
    why = stream_kind(0xC0, 0x20, b"\x00" * 1000)[1]
    assert "user-private" in why and "'m4ft'" in why and len(why) < 200  # a bounded reason for any DSI
