"""The timeline stream (mpeg4fa/codecs/timeline): its syntax byte by byte, the encoder's exactness check, and
the decoder's checks on damaged or mismatched units."""

from __future__ import annotations

import struct
from dataclasses import replace

import pytest

from mpeg4fa.codecs.timeline import TimelineDecoder, decode_timeline, encode_timeline
from mpeg4fa.codecs.timeline.syntax import (
    PhonemeSpan,
    TimelineSentence,
    read_timeline_config,
    read_timeline_sentence,
    write_timeline_config,
    write_timeline_sentence,
)
from mpeg4fa.errors import InputError, UsageError
from mpeg4fa.script import parse_script
from mpeg4fa.timing import PhonemeTiming
from mpeg4fa.vtts.decoder import demux, fap_path, vtts_path
from mpeg4fa.vtts.encoder import VttsOptions, encode_script, flexmux_bytes, mp4_bytes
from tests.robustness.readers import small_script, small_timeline


def test_the_syntax_is_the_documented_byte_layout() -> None:
    """Written by hand from the table in syntax.py's docstring, field by field, big-endian: a sentence whose
    phonemes tile it, with short times (T = 16, no Phoneme_Start), and one that needs neither flag."""
    unit = TimelineSentence(
        5, 1000, 300, 20, (PhonemeSpan("ʃ", 0, 120), PhonemeSpan("", 120, 180)), ((0, 250),), (None, 40)
    )
    expected = (
        struct.pack(">H", 5 << 6 | 1 << 5 | 1 << 4)  # TTS_Sentence_ID 10, Phonemes_Tile, Short_Times, reserved 4
        + struct.pack(">III", 1000, 300, 20)  # Sentence_Start, Sentence_Duration, Gap_After
        + struct.pack(">H", 2)  # Number_of_Phonemes
        + struct.pack(">HB", 120, 2) + "ʃ".encode() + struct.pack(">HB", 180, 0)  # duration, symbol
        + struct.pack(">HHH", 1, 0, 250)  # one word
        + struct.pack(">HHH", 2, 0xFFFF, 40)  # a bookmark not reported, one at 40 ms
    )  # fmt: skip
    assert write_timeline_sentence(unit) == expected
    assert read_timeline_sentence(expected) == unit
    loose = TimelineSentence(1, 0, 70_000, 0, (PhonemeSpan("a", 10, 70_000),), (), (65_535,))
    expected = (
        struct.pack(">H", 1 << 6)  # neither flag: T = 24
        + struct.pack(">III", 0, 70_000, 0)
        + struct.pack(">H", 1) + (10).to_bytes(3, "big") + (70_000).to_bytes(3, "big") + b"\x01a"
        + struct.pack(">H", 0)
        + struct.pack(">H", 1) + (65_535).to_bytes(3, "big")
    )  # fmt: skip
    assert write_timeline_sentence(loose) == expected
    assert read_timeline_sentence(expected) == loose
    assert write_timeline_config() == b"m4ft\x01"
    assert read_timeline_config(b"m4ft\x01") == 1


@pytest.mark.parametrize(
    ("config", "element", "words"),
    [
        (b"m4fx\x01", "magic", "expected the magic"),
        (b"m4ft\x02", "version", "version 2"),
        (b"m4ft", "version", "expected"),
        (b"m4ft\x01\x00", "Timeline_Config", "after the Timeline_Config"),
    ],
)
def test_a_bad_config_is_refused_where_it_is(config: bytes, element: str, words: str) -> None:
    with pytest.raises(InputError) as caught:
        read_timeline_config(config, "t")
    assert element in caught.value.path and words in caught.value.message


def _unit() -> bytes:
    return write_timeline_sentence(TimelineSentence(0, 0, 100, 0, (PhonemeSpan("a", 0, 100),), (), ()))


@pytest.mark.parametrize(
    ("damage", "element", "words"),
    [
        (lambda b: b[:1] + b"\x01" + b[2:], "reserved", "reserved bits"),
        (lambda b: b[:14] + b"\xff\xff" + b[16:], "Number_of_Phonemes", "65535 needs"),  # past the unit's end
        (lambda b: b[:18] + b"\x01\xff" + b[20:], "Phoneme_Symbol", "not UTF-8"),  # Symbol_Length at byte 18
        (lambda b: b[:18] + b"\x01 " + b[20:], "Phoneme_Symbol", "a space"),
        (lambda b: b + b"\x00", "Timeline_Sentence", "after the Timeline_Sentence"),
        (lambda b: b[:10], "Gap_After", "expected"),
    ],
)
def test_a_damaged_unit_is_refused_at_its_element(damage, element: str, words: str) -> None:  # type: ignore[no-untyped-def]
    data = damage(_unit())
    with pytest.raises(InputError) as caught:
        read_timeline_sentence(data, "t")
    e = caught.value
    assert element in e.path and words in e.message and e.bit is not None


def test_units_out_of_order_or_with_a_gap_that_lies_are_refused() -> None:
    decoder = TimelineDecoder(write_timeline_config(), "t")
    decoder.push(write_timeline_sentence(TimelineSentence(0, 0, 100, 50)))
    with pytest.raises(InputError, match="a sentence is missing"):
        decoder.push(write_timeline_sentence(TimelineSentence(2, 150, 100)))
    with pytest.raises(InputError, match="where the previous one and its gap end at 150 ms"):
        decoder.push(write_timeline_sentence(TimelineSentence(1, 100, 100)))
    decoder.push(write_timeline_sentence(TimelineSentence(1, 150, 100)))
    assert decoder.timeline(parse_script("a. b.")).duration_ms == 250


def test_units_that_do_not_fit_the_script_are_refused() -> None:
    script = small_script()
    stream = encode_timeline(script, small_timeline(script))
    payloads = [u.payload for u in stream.access_units]
    with pytest.raises(InputError, match="times 2 sentence"):
        decode_timeline(stream.config_bytes, payloads[:2], script)
    other = parse_script("Hello world. <PAUSE 120>Eyebrows up!")  # the same sentences, no bookmarks
    with pytest.raises(InputError, match="bookmark time"):
        decode_timeline(stream.config_bytes, payloads, other)


def test_the_encoder_refuses_a_timeline_it_cannot_carry_exactly() -> None:
    script = small_script()
    timeline = small_timeline(script)
    late = replace(timeline.sentences[0], start_ms=30)  # its first phoneme, at 0 ms, lies before it
    with pytest.raises(UsageError, match="--no-timeline"):
        encode_timeline(script, replace(timeline, sentences=(late, *timeline.sentences[1:])))
    with pytest.raises(UsageError, match="cannot be carried"):
        encode_timeline(script, replace(timeline, phonemes=(PhonemeTiming("a b", 0, 10), *timeline.phonemes[1:])))


@pytest.mark.parametrize("container", ["mp4", "flexmux"])
def test_a_damaged_timeline_stream_in_a_container_names_it(container: str) -> None:
    script = small_script()
    encoded = encode_script(script, VttsOptions(), timeline=small_timeline(script))
    assert encoded.timeline_stream is not None
    unit = encoded.timeline_units[1]
    bad = replace(unit, payload=unit.payload[:1] + b"\x3f" + unit.payload[2:])  # reserved bits set
    damaged = replace(encoded, timeline_units=(encoded.timeline_units[0], bad, *encoded.timeline_units[2:]))
    data = mp4_bytes(damaged) if container == "mp4" else flexmux_bytes(damaged)
    demuxed = demux(data, "d")
    with pytest.raises(InputError) as caught:
        vtts_path(demuxed, speech=False)
    assert "(timeline stream) access unit 1" in str(caught.value.source) and "reserved" in caught.value.path
    assert vtts_path(demuxed, timing="tts").timing == "tts"  # the decoder's own TTS does not read it
    assert fap_path(demuxed).table.num_frames > 0  # nor does the FAP path


def test_a_timeline_past_the_duration_cap_is_refused_as_it_arrives() -> None:
    from mpeg4fa.script.limits import duration_cap

    decoder = TimelineDecoder(write_timeline_config(), "t")
    decoder.push(write_timeline_sentence(TimelineSentence(0, 0, 3_000_000, 0)))  # 50 min: within the 1 h cap
    with pytest.raises(InputError, match="more than the cap of 1 h") as caught:
        decoder.push(write_timeline_sentence(TimelineSentence(1, 3_000_000, 700_000)))
    assert caught.value.path[-1] == "Sentence_Duration" and caught.value.bit == 48
    with duration_cap(2 * 3_600_000):
        again = TimelineDecoder(write_timeline_config(), "t")
        again.push(write_timeline_sentence(TimelineSentence(0, 0, 3_000_000, 0)))
        again.push(write_timeline_sentence(TimelineSentence(1, 3_000_000, 700_000)))
