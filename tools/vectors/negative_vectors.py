"""The negative vectors: valid streams with documented bytes changed (see tools/gen_vectors.py)."""

from __future__ import annotations

import functools
import re

from mpeg4fa.codecs.fba import EncodeResult, EncoderOptions, encode_stream
from mpeg4fa.codecs.fba.inspect import inspect
from mpeg4fa.codecs.fba.syntax import SyntaxElement
from mpeg4fa.codecs.ttsi.rawfile import write_ttsi_file
from mpeg4fa.codecs.ttsi.syntax import read_audio_specific_config, read_tts_sentence
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.vtts.encoder import Encoded, flexmux_bytes, mp4_bytes

from .common import (
    Made,
    _encoded,
    negative,
)
from .fap_vectors import _masks_table


# -- negative vectors (valid streams with bytes changed: a decoder must reject them) ---------------------------
def _set_bits(data: bytes, bit: int, nbits: int, value: int) -> bytes:
    """``data`` with the ``nbits`` bits from ``bit`` (MSB first) replaced by ``value``."""
    number, total = int.from_bytes(data, "big"), 8 * len(data)
    shift = total - bit - nbits
    number = (number & ~(((1 << nbits) - 1) << shift)) | (value << shift)
    return number.to_bytes(len(data), "big")


def _where(bit: int) -> str:
    return f"bit {bit} (byte {bit // 8}, bit {bit % 8} from the MSB)"


def _fba_element(data: bytes, name: str, nth: int = 0) -> SyntaxElement:
    """The ``nth`` element called ``name`` in a raw FBA stream (its bit offset, width, value)."""
    return [e for e in inspect(data).elements if e.name == name][nth]


@functools.cache
def _valid_fba_result() -> EncodeResult:
    """The FBA stream the FBA negatives damage: the first 30 frames of _masks_table, default options."""
    return encode_stream(_masks_table()[:30], EncoderOptions())


def _valid_fba() -> bytes:
    return _valid_fba_result().data


@functools.cache
def _valid_encoded() -> Encoded:
    """The script the MP4, FlexMux, TTSI and timeline negatives damage: small_values.txt, default options."""
    return _encoded("small_values.txt")


@functools.cache
def _valid_mp4() -> bytes:
    return mp4_bytes(_valid_encoded())


def _unit_offset(data: bytes, payload: bytes) -> int:
    """The byte offset of an access unit's payload in a container (it must occur once)."""
    assert data.count(payload) == 1, "an access unit's bytes occur more than once"
    return data.index(payload)


def _ttsi_text(k: int = 0) -> tuple[int, bytes]:
    """The bit offset of TTS_Text of TTSI access unit ``k`` in _valid_mp4, and the text."""
    encoded = _valid_encoded()
    assert encoded.ttsi is not None
    payload = encoded.ttsi_units[k].payload
    sequence = read_audio_specific_config(encoded.ttsi.config_bytes, "config").tts_sequence
    trace: list[SyntaxElement] = []
    text = read_tts_sentence(payload, sequence, "unit", trace).text
    element = next(e for e in trace if e.name == "TTS_Text")
    return 8 * _unit_offset(_valid_mp4(), payload) + element.bit, text


def _fba_negative(feature: str, reject: tuple[str, str], clause: str, bit: int, nbits: int, value: int) -> Made:
    """_valid_fba with ``nbits`` bits from ``bit`` set to ``value``; the description says the old and new bits."""
    data = _valid_fba()
    old = (int.from_bytes(data, "big") >> (8 * len(data) - bit - nbits)) & ((1 << nbits) - 1)
    return Made(
        _set_bits(data, bit, nbits, value),
        ".fba",
        [feature],
        [clause],
        reject={"error": reject[0], "path": reject[1]},
        detail=f"({_where(bit)}: {nbits} bit(s) {old:0{nbits}b} -> {value:0{nbits}b})",
    )


@negative
def fba_truncated_plane() -> Made:
    """A raw .fba cut inside its last plane's arithmetic-coded data: the segment runs past the end of the
    stream (14496-2 s6.2 fba_object_plane_data; EndOfStream, a truncated stream)."""
    data = _valid_fba()
    cut = _valid_fba_result().plane_bits[-1] // 8 + 3  # three bytes into the last plane
    return Made(
        data[:cut],
        ".fba",
        ["truncated stream"],
        ["14496-2 s6.2 (fba_object_plane_data)"],
        reject={"error": "EndOfStream", "path": "fba_object_plane_data"},
        detail=f"(the {len(data)}-byte stream cut to its first {cut} bytes)",
    )


@negative
def fba_marker_bit_zero() -> Made:
    """The marker_bit before fap_group[1] of plane 0 set to 0 (a marker_bit is always 1: 14496-2 s6.2)."""
    e = _fba_element(_valid_fba(), "marker_bit")
    return _fba_negative("marker bit", ("InputError", "marker_bit"), "14496-2 s6.2 (marker_bit)", e.bit, 1, 0)


@negative
def fba_reserved_object_mask() -> Made:
    """Plane 0's fba_object_mask set to 00: a plane with neither FAPs nor BAPs (reserved, 14496-2 s6.3)."""
    e = _fba_element(_valid_fba(), "fba_object_mask")
    return _fba_negative(
        "reserved value",
        ("InputError", "fba_object_mask"),
        "14496-2 s6.3 (fba_object_mask)",
        e.bit,
        2,
        0,
    )


@negative
def fba_frame_rate_zero() -> Made:
    """Plane 0's frame_rate set to 0 (with seconds 0 and frequency_offset 0): a rate of 0 fps, which no
    plane timing can use (14496-2 s6.3 decode_frame_rate)."""
    e = _fba_element(_valid_fba(), "frame_rate")
    return _fba_negative(
        "reserved value",
        ("InputError", "decode_frame_rate"),
        "14496-2 s6.3 (frame_rate)",
        e.bit,
        8,
        0,
    )


@negative
def fba_not_a_face_object() -> Made:
    """visual_object_type 0100 (FBA) changed to 0011 (mesh): the stream's object is not a face animation
    object, so an FBA decoder must not read on (14496-2 s6.3 visual_object_type)."""
    e = _fba_element(_valid_fba(), "visual_object_type")
    return _fba_negative(
        "unsupported object",
        ("UnsupportedError", "visual_object_type"),
        "14496-2 s6.3 (visual_object_type)",
        e.bit,
        4,
        0b0011,
    )


@negative
def fba_missing_stuffing() -> Made:
    """A stuffed '1' after 22 zeros of arithmetic-coded data set to 0 (the coder stuffs a 1 after every 22
    zeros, so that no start code can appear: fba.md s5, [VE] bit_in_psc_layer).  The stream is all 66 FAPs
    falling by 15 each frame, fap_quant 8: its P planes code long runs of the lowest symbol."""
    table = FapTable.from_frames(25, [{n: 300 - 15 * k for n in range(3, 69)} for k in range(15)])
    data = encode_stream(table, EncoderOptions(fap_quant=8)).data
    bits = "".join(f"{b:08b}" for b in data)
    runs = [m.start() for m in re.finditer("(?<=1)0{22}1", bits)]  # start codes have 23 zeros
    assert runs, "no stuffed bit in the stream"
    bit = runs[0] + 22
    return Made(
        _set_bits(data, bit, 1, 0),
        ".fba",
        ["missing stuffing"],
        ["fba.md s5 (bit stuffing)"],
        reject={"error": "InputError", "path": "fap_segment"},
        detail=f"({_where(bit)}: the stuffed 1 -> 0)",
    )


@negative
def mp4_box_past_parent() -> Made:
    """The MP4 of small_values.txt with the size of moov's first child, mvhd, set to the size of moov itself:
    the box runs past its parent (14496-12 s4.2)."""
    data = _valid_mp4()
    moov, mvhd = data.index(b"moov") - 4, data.index(b"mvhd") - 4
    size = int.from_bytes(data[moov : moov + 4], "big")
    old = int.from_bytes(data[mvhd : mvhd + 4], "big")
    return Made(
        data[:mvhd] + size.to_bytes(4, "big") + data[mvhd + 4 :],
        ".mp4",
        ["box past parent"],
        ["14496-12 s4.2 (box size)"],
        reject={"error": "InputError", "path": "mvhd"},
        detail=f"(bytes {mvhd}..{mvhd + 3}: size {old} -> {size})",
    )


@negative
def flexmux_packet_past_end() -> Made:
    """The FlexMux stream of small_values.txt cut in the middle of its last packets: a packet's length runs
    past the end of the stream, and no end message came (14496-1 s11.2)."""
    data = flexmux_bytes(_valid_encoded())
    cut = len(data) - 40
    return Made(
        data[:cut],
        ".m4fx",
        ["FlexMux cut"],
        ["14496-1 s11.2 (FlexMux packet)"],
        reject={"error": "InputError", "path": "packet"},
        detail=f"(the {len(data)}-byte stream cut to its first {cut} bytes)",
    )


@negative
def ttsi_length_of_text_past_unit() -> Made:
    """Length_of_Text of the first TTS_Sentence raised by 13: the text runs past its access unit (14496-3
    Table 6.2)."""
    bit, text = _ttsi_text()
    bit -= 12  # Length_of_Text is the 12 bits before TTS_Text
    return Made(
        _set_bits(_valid_mp4(), bit, 12, len(text) + 13),
        ".mp4",
        ["Length_of_Text"],
        ["14496-3 Table 6.2 (Length_of_Text)"],
        reject={"error": "InputError", "path": "Length_of_Text"},
        detail=f"({_where(bit)}: Length_of_Text {len(text)} -> {len(text) + 13})",
    )


@negative
def ttsi_text_not_utf8() -> Made:
    """The third byte of the first TTS_Text ('a' of "Small") set to 0xFF, which no UTF-8 text holds
    (ttsi.md s1.2; project: TTS_Text is UTF-8)."""
    bit, text = _ttsi_text()
    bit += 16
    return Made(
        _set_bits(_valid_mp4(), bit, 8, 0xFF),
        ".mp4",
        ["not UTF-8"],
        ["ttsi.md s1.2 (TTS_Text)"],
        reject={"error": "InputError", "path": "TTS_Text"},
        detail=f"({_where(bit)}: 0x{text[2]:02X} -> 0xFF)",
    )


def _bookmark_negative(old: bytes, new: bytes) -> Made:
    bit, text = _ttsi_text()
    changed = text.replace(old, new, 1)
    assert len(changed) == len(text) and changed != text
    at = bit + 8 * text.index(old)
    return Made(
        _set_bits(_valid_mp4(), bit, 8 * len(text), int.from_bytes(changed, "big")),
        ".mp4",
        ["bookmark markup"],
        ["paper s3 (bookmark syntax)", "ttsi.md s3.3"],
        reject={"error": "InputError", "path": "TTS_Text"},
        detail=f"(from {_where(at)}: {old.decode()!r} -> {new.decode()!r})",
    )


@negative
def ttsi_bookmark_no_such_fap() -> Made:
    """A bookmark in TTS_Text naming FAP 99: bookmarks take FAP numbers 2..68 (paper s3)."""
    return _bookmark_negative(b"<FAP 31 100 200>", b"<FAP 99 100 200>")


@negative
def ttsi_bookmark_unterminated() -> Made:
    """A bookmark in TTS_Text whose closing '>' is a space: an unterminated tag (paper s3)."""
    return _bookmark_negative(b"<FAP 31 100 200>", b"<FAP 31 100 200 ")


@negative
def timeline_wrong_sentence_id() -> Made:
    """The first timeline stream unit's TTS_Sentence_ID (its first 10 bits) set to 5: it times a sentence
    that does not come next (project: spec_notes.md "Timeline stream")."""
    data = _valid_mp4()
    bit = 8 * _unit_offset(data, _valid_encoded().timeline_units[0].payload)
    return Made(
        _set_bits(data, bit, 10, 5),
        ".mp4",
        ["timeline sentence id"],
        ["project: the timeline stream (Timeline_Sentence)"],
        reject={"error": "InputError", "path": "TTS_Sentence_ID"},
        detail=f"({_where(bit)}: TTS_Sentence_ID 0 -> 5)",
    )


@negative
def raw_ttsi_record_past_end() -> Made:
    """A raw .ttsi file whose first access unit record's payload_length is raised past the end of the file
    (project: codecs/ttsi/rawfile.py)."""
    encoded = _valid_encoded()
    assert encoded.ttsi is not None
    data = write_ttsi_file(encoded.ttsi)
    at = 7 + len(encoded.ttsi.config_bytes)  # magic, version, config_length, the config
    old = int.from_bytes(data[at : at + 4], "big")
    new = len(data)
    return Made(
        data[:at] + new.to_bytes(4, "big") + data[at + 4 :],
        ".ttsi",
        ["ttsi record past end"],
        ["project: the .ttsi framing"],
        reject={"error": "InputError", "path": "payload_length"},
        detail=f"(bytes {at}..{at + 3}: payload_length {old} -> {new})",
    )
