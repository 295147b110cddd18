"""MPEG-4 Systems descriptors (ISO/IEC 14496-1 §7.2, §7.3.2.3, §8.3.3), written and parsed.

Covered: the expandable size field of every descriptor (§8.3.3: 1 to 4 bytes of 7 bits, the top bit saying
"another byte follows"), ES_Descriptor (tag 0x03, §7.2.6.5), DecoderConfigDescriptor (0x04, §7.2.6.6),
DecoderSpecificInfo (0x05, §7.2.6.7), SLConfigDescriptor (0x06, §7.3.2.3) in its predefined and custom
forms, and the initial object descriptor of an MP4 ``iods`` box (MP4_IOD_Tag 0x10 with ES_ID_Inc 0x0E
entries, ISO/IEC 14496-14 §3.1.3).  Clause numbers are those of the 2010 edition as public implementations
quote them; the normative text was not available.  Not covered: IPMP, OCI, QoS, language, registration
and extension descriptors (skipped, size-checked, when parsing), ExtendedSLConfigDescriptor.  What a
decoder specific info says about its stream (:func:`stream_kind`) is in :mod:`.kinds`; every name of it is
re-exported here.

The fixed byte-aligned parts are construct ``Struct``s (kept private); the nesting and the bit-packed custom
SLConfigDescriptor are hand code on :class:`~mpeg4fa.bits.BitReader`.  Every parse error is an
:class:`~mpeg4fa.errors.InputError` with the absolute bit offset and a path such as
``moov -> trak[0] -> ... -> esds -> ES_Descriptor -> DecoderConfigDescriptor``.
"""

from __future__ import annotations

import io
from collections.abc import Iterator
from dataclasses import dataclass, field

import construct as cs

from ..bits import BitReader, BitWriter, EndOfStream
from ..errors import InputError, UsageError
from .kinds import (
    AOT_TTSI,
    OTI_MPEG4_AUDIO,
    OTI_MPEG4_VISUAL,
    OTI_USER_PRIVATE,
    STREAM_IDS,
    STREAM_TYPE_AUDIO,
    STREAM_TYPE_USER_PRIVATE,
    STREAM_TYPE_VISUAL,
    TIMELINE_DSI_MAGIC,
    VISUAL_OBJECT_TYPE_FBA,
    audio_object_type,
    audio_sampling_frequency,
    stream_kind,
    visual_object_type,
)

__all__ = [
    "AOT_TTSI",
    "OTI_MPEG4_AUDIO",
    "OTI_MPEG4_VISUAL",
    "OTI_USER_PRIVATE",
    "STREAM_IDS",
    "STREAM_TYPE_AUDIO",
    "STREAM_TYPE_USER_PRIVATE",
    "STREAM_TYPE_VISUAL",
    "TAG_DECODER_CONFIG",
    "TAG_DECODER_SPECIFIC_INFO",
    "TAG_ES",
    "TAG_ES_ID_INC",
    "TAG_INITIAL_OBJECT",
    "TAG_MP4_IOD",
    "TAG_SL_CONFIG",
    "TIMELINE_DSI_MAGIC",
    "VISUAL_OBJECT_TYPE_FBA",
    "DecoderConfigDescriptor",
    "ESDescriptor",
    "InitialObjectDescriptor",
    "ParseContext",
    "SLConfigDescriptor",
    "audio_object_type",
    "audio_sampling_frequency",
    "descriptor_bytes",
    "encode_size",
    "parse_es_descriptor",
    "parse_initial_object_descriptor",
    "stream_kind",
    "visual_object_type",
]

# Class tags (14496-1 §7.2.2.1 Table 1; 0x0E/0x10 are reserved for the file format by 14496-14 §3.1.3).
TAG_INITIAL_OBJECT = 0x02
TAG_ES = 0x03
TAG_DECODER_CONFIG = 0x04
TAG_DECODER_SPECIFIC_INFO = 0x05
TAG_SL_CONFIG = 0x06
TAG_ES_ID_INC = 0x0E
TAG_MP4_IOD = 0x10

_MAX_SIZE = (1 << 28) - 1  # expandable(2^28-1): four 7-bit groups

_TAG_NAMES = {
    TAG_INITIAL_OBJECT: "InitialObjectDescriptor",
    TAG_ES: "ES_Descriptor",
    TAG_DECODER_CONFIG: "DecoderConfigDescriptor",
    TAG_DECODER_SPECIFIC_INFO: "DecoderSpecificInfo",
    TAG_SL_CONFIG: "SLConfigDescriptor",
    TAG_ES_ID_INC: "ES_ID_Inc",
    TAG_MP4_IOD: "MP4_IOD",
}


# --------------------------------------------------------------------------------------------------------
# Framing


def encode_size(size: int) -> bytes:
    """The expandable size field (§8.3.3) in its shortest form: the writer's choice, for compactness."""
    if not 0 <= size <= _MAX_SIZE:
        raise UsageError(f"descriptor body of {size} bytes does not fit the 28-bit size field")
    groups = [size & 0x7F]
    size >>= 7
    while size:
        groups.append(size & 0x7F)
        size >>= 7
    groups.reverse()
    return bytes([g | 0x80 for g in groups[:-1]] + [groups[-1]])


def descriptor_bytes(tag: int, body: bytes) -> bytes:
    """A whole descriptor: tag, expandable size, body."""
    return bytes([tag]) + encode_size(len(body)) + body


@dataclass(frozen=True, slots=True)
class ParseContext:
    """Where a byte string sits in the input, for error messages.

    Attributes:
        base: absolute byte offset of ``data[0]`` in the input.
        source: the input's name.
        path: the syntax path of the enclosing structure.
    """

    base: int = 0
    source: str | None = None
    path: tuple[str, ...] = ()

    def error(self, message: str, pos: int, *more: str, bit: int = 0) -> InputError:
        return InputError(message, source=self.source, bit=(self.base + pos) * 8 + bit, path=(*self.path, *more))

    def inside(self, *names: str) -> ParseContext:
        return ParseContext(self.base, self.source, (*self.path, *names))


def _read_header(data: bytes, pos: int, end: int, ctx: ParseContext) -> tuple[int, int, int]:
    """(tag, body_start, body_end) of the descriptor at ``pos``; the body is checked to end by ``end``."""
    if pos >= end:
        raise ctx.error("expected a descriptor tag, found the end of the enclosing structure", pos)
    tag = data[pos]
    name = _TAG_NAMES.get(tag, f"descriptor 0x{tag:02x}")
    size = 0
    cur = pos + 1
    for count in range(4):
        if cur >= end:
            raise ctx.error("the size field is cut off", cur, name)
        byte = data[cur]
        cur += 1
        size = (size << 7) | (byte & 0x7F)
        if not byte & 0x80:
            break
        if count == 3:
            raise ctx.error("the size field has more than 4 bytes", cur - 1, name)
    if size > end - cur:
        raise ctx.error(f"declared size {size} is larger than the {end - cur} byte(s) left", pos, name)
    return tag, cur, cur + size


def _children(data: bytes, pos: int, end: int, ctx: ParseContext) -> Iterator[tuple[int, int, int, int]]:
    """(tag, offset, body_start, body_end) of each descriptor in ``data[pos:end]``, each checked to end by ``end``."""
    while pos < end:
        tag, body, stop = _read_header(data, pos, end, ctx)
        yield tag, pos, body, stop
        pos = stop


def _parse_struct(
    struct: cs.Construct, data: bytes, start: int, end: int, ctx: ParseContext, name: str
) -> tuple[cs.Container, int]:
    """construct's parse and the bytes it used; its errors become InputError at the byte they happened."""
    stream = io.BytesIO(data[start:end])
    try:
        return struct.parse_stream(stream), stream.tell()
    except cs.ConstructError as e:
        detail = str(e).splitlines()[-1] if str(e) else type(e).__name__
        raise ctx.error(f"malformed ({detail})", start + stream.tell()) from None


# --------------------------------------------------------------------------------------------------------
# SLConfigDescriptor (§7.3.2.3)


@dataclass(frozen=True, slots=True)
class SLConfigDescriptor:
    """SLConfigDescriptor; the custom fields matter only when ``predefined == 0``.

    ``predefined`` 0x02 is the value an MP4 file stores (14496-14 §3.1.1); 0x00 means "the fields below".
    """

    predefined: int = 0x02
    use_access_unit_start_flag: bool = False
    use_access_unit_end_flag: bool = False
    use_random_access_point_flag: bool = False
    has_random_access_units_only_flag: bool = False
    use_padding_flag: bool = False
    use_time_stamps_flag: bool = False
    use_idle_flag: bool = False
    duration_flag: bool = False
    time_stamp_resolution: int = 0
    ocr_resolution: int = 0
    time_stamp_length: int = 0
    ocr_length: int = 0
    au_length: int = 0
    instant_bitrate_length: int = 0
    degradation_priority_length: int = 0
    au_seq_num_length: int = 0
    packet_seq_num_length: int = 0
    time_scale: int = 0
    access_unit_duration: int = 0
    composition_unit_duration: int = 0
    start_decoding_time_stamp: int = 0
    start_composition_time_stamp: int = 0

    def __post_init__(self) -> None:
        limits = {
            "time_stamp_length": 64,
            "ocr_length": 64,
            "au_length": 32,
            "au_seq_num_length": 16,
            "packet_seq_num_length": 16,
            "degradation_priority_length": 15,
        }
        for name, limit in limits.items():
            if not 0 <= getattr(self, name) <= limit:
                raise UsageError(f"SLConfigDescriptor.{name} must be 0..{limit}, not {getattr(self, name)}")
        if not 0 <= self.predefined <= 0xFF:
            raise UsageError(f"SLConfigDescriptor.predefined must be one byte, not {self.predefined}")

    def to_bytes(self) -> bytes:
        w = BitWriter()
        w.write_u(self.predefined, 8)
        if self.predefined == 0:
            for flag in (
                self.use_access_unit_start_flag,
                self.use_access_unit_end_flag,
                self.use_random_access_point_flag,
                self.has_random_access_units_only_flag,
                self.use_padding_flag,
                self.use_time_stamps_flag,
                self.use_idle_flag,
                self.duration_flag,
            ):
                w.write_flag(flag)
            w.write_u(self.time_stamp_resolution, 32)
            w.write_u(self.ocr_resolution, 32)
            w.write_u(self.time_stamp_length, 8)
            w.write_u(self.ocr_length, 8)
            w.write_u(self.au_length, 8)
            w.write_u(self.instant_bitrate_length, 8)
            w.write_u(self.degradation_priority_length, 4)
            w.write_u(self.au_seq_num_length, 5)
            w.write_u(self.packet_seq_num_length, 5)
            w.write_u(0b11, 2)  # reserved
            if self.duration_flag:
                w.write_u(self.time_scale, 32)
                w.write_u(self.access_unit_duration, 16)
                w.write_u(self.composition_unit_duration, 16)
            if not self.use_time_stamps_flag:
                w.write_u(self.start_decoding_time_stamp, self.time_stamp_length)
                w.write_u(self.start_composition_time_stamp, self.time_stamp_length)
        return descriptor_bytes(TAG_SL_CONFIG, w.getvalue())

    @classmethod
    def parse_body(cls, body: bytes, ctx: ParseContext) -> SLConfigDescriptor:
        """From the descriptor body (after tag and size); ``ctx.base`` is the body's absolute offset."""
        r = BitReader(body, source=ctx.source or "<bytes>")
        try:
            predefined = r.read_u(8)
            if predefined != 0:
                return cls(predefined=predefined)
            f = [r.read_flag() for _ in range(8)]
            v = [r.read_u(n) for n in (32, 32, 8, 8, 8, 8, 4, 5, 5)]
            r.read_u(2)  # reserved
            for value, name, limit in (
                (v[2], "timeStampLength", 64),
                (v[3], "OCRLength", 64),
                (v[4], "AU_Length", 32),
                (v[7], "AU_seqNumLength", 16),
                (v[8], "packetSeqNumLength", 16),
            ):
                if value > limit:
                    raise ctx.error(f"{name} {value} is larger than {limit}", 0)
            durations = [r.read_u(n) for n in (32, 16, 16)] if f[7] else [0, 0, 0]
            starts = [r.read_u(v[2]), r.read_u(v[2])] if not f[5] else [0, 0]
        except EndOfStream as e:
            raise ctx.error(f"cut off: {e.message}", 0, bit=e.bit or 0) from None
        return cls(0, f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], *v, *durations, *starts)


# --------------------------------------------------------------------------------------------------------
# DecoderConfigDescriptor (§7.2.6.6), ES_Descriptor (§7.2.6.5)

_DECODER_CONFIG = cs.Struct(
    "object_type_indication" / cs.Int8ub,
    "bits" / cs.BitStruct("stream_type" / cs.BitsInteger(6), "up_stream" / cs.Flag, "reserved" / cs.Bit),
    "buffer_size_db" / cs.Int24ub,
    "max_bitrate" / cs.Int32ub,
    "avg_bitrate" / cs.Int32ub,
)

_ES_HEAD = cs.Struct(
    "es_id" / cs.Int16ub,
    "bits"
    / cs.BitStruct(
        "stream_dependence_flag" / cs.Flag,
        "url_flag" / cs.Flag,
        "ocr_stream_flag" / cs.Flag,
        "stream_priority" / cs.BitsInteger(5),
    ),
    "depends_on_es_id" / cs.If(cs.this.bits.stream_dependence_flag, cs.Int16ub),
    "url" / cs.If(cs.this.bits.url_flag, cs.Prefixed(cs.Int8ub, cs.GreedyBytes)),
    "ocr_es_id" / cs.If(cs.this.bits.ocr_stream_flag, cs.Int16ub),
)


@dataclass(frozen=True, slots=True)
class DecoderConfigDescriptor:
    """DecoderConfigDescriptor with its DecoderSpecificInfo bytes (``b""`` = no DecoderSpecificInfo)."""

    object_type_indication: int
    stream_type: int
    decoder_specific_info: bytes = b""
    up_stream: bool = False
    buffer_size_db: int = 0
    max_bitrate: int = 0
    avg_bitrate: int = 0

    def to_bytes(self) -> bytes:
        for name, bits in (
            ("object_type_indication", 8),
            ("stream_type", 6),
            ("buffer_size_db", 24),
            ("max_bitrate", 32),
            ("avg_bitrate", 32),
        ):
            if not 0 <= getattr(self, name) < (1 << bits):
                raise UsageError(f"DecoderConfigDescriptor.{name} {getattr(self, name)} does not fit {bits} bits")
        body = _DECODER_CONFIG.build(
            {
                "object_type_indication": self.object_type_indication,
                "bits": {"stream_type": self.stream_type, "up_stream": self.up_stream, "reserved": 1},
                "buffer_size_db": self.buffer_size_db,
                "max_bitrate": self.max_bitrate,
                "avg_bitrate": self.avg_bitrate,
            }
        )
        if self.decoder_specific_info:
            body += descriptor_bytes(TAG_DECODER_SPECIFIC_INFO, self.decoder_specific_info)
        return descriptor_bytes(TAG_DECODER_CONFIG, body)


@dataclass(frozen=True, slots=True)
class ESDescriptor:
    """ES_Descriptor; stored in MP4, ``es_id`` is 0 and ``sl_config`` predefined 0x02 (14496-14 §3.1.2)."""

    es_id: int
    decoder_config: DecoderConfigDescriptor
    sl_config: SLConfigDescriptor = field(default_factory=SLConfigDescriptor)
    stream_priority: int = 0
    depends_on_es_id: int | None = None
    url: bytes | None = None
    ocr_es_id: int | None = None

    def to_bytes(self) -> bytes:
        if not 0 <= self.es_id <= 0xFFFF or not 0 <= self.stream_priority <= 31:
            raise UsageError(f"ES_ID {self.es_id} / streamPriority {self.stream_priority} out of range")
        if self.url is not None and len(self.url) > 255:
            raise UsageError("ES_Descriptor URL is longer than 255 bytes")
        head = _ES_HEAD.build(
            {
                "es_id": self.es_id,
                "bits": {
                    "stream_dependence_flag": self.depends_on_es_id is not None,
                    "url_flag": self.url is not None,
                    "ocr_stream_flag": self.ocr_es_id is not None,
                    "stream_priority": self.stream_priority,
                },
                "depends_on_es_id": self.depends_on_es_id,
                "url": self.url,
                "ocr_es_id": self.ocr_es_id,
            }
        )
        return descriptor_bytes(TAG_ES, head + self.decoder_config.to_bytes() + self.sl_config.to_bytes())


def _parse_decoder_config(data: bytes, start: int, end: int, ctx: ParseContext) -> DecoderConfigDescriptor:
    name = "DecoderConfigDescriptor"
    fixed, used = _parse_struct(_DECODER_CONFIG, data, start, end, ctx.inside(name), name)
    dsi = b""
    # DecoderSpecificInfo [0..1], then profileLevelIndicationIndexDescriptors (skipped)
    for tag, _, body, stop in _children(data, start + used, end, ctx.inside(name)):
        if tag == TAG_DECODER_SPECIFIC_INFO:
            if dsi:
                raise ctx.error("more than one DecoderSpecificInfo", body, name)
            dsi = data[body:stop]
    return DecoderConfigDescriptor(
        fixed.object_type_indication,
        fixed.bits.stream_type,
        dsi,
        bool(fixed.bits.up_stream),
        fixed.buffer_size_db,
        fixed.max_bitrate,
        fixed.avg_bitrate,
    )


def parse_es_descriptor(data: bytes, pos: int, end: int, ctx: ParseContext) -> tuple[ESDescriptor, int]:
    """The ES_Descriptor at ``data[pos:]`` (which must end by ``end``), and the offset after it.

    Raises:
        InputError: not an ES_Descriptor, sizes past their parent, a missing DecoderConfigDescriptor or
            SLConfigDescriptor, malformed fields.
    """
    tag, start, stop = _read_header(data, pos, end, ctx)
    if tag != TAG_ES:
        raise ctx.error(f"expected an ES_Descriptor (tag 0x03), found tag 0x{tag:02x}", pos)
    inner = ctx.inside("ES_Descriptor")
    head, used = _parse_struct(_ES_HEAD, data, start, stop, inner, "ES_Descriptor")
    decoder_config: DecoderConfigDescriptor | None = None
    sl_config: SLConfigDescriptor | None = None
    for child_tag, _, body, child_end in _children(data, start + used, stop, inner):
        if child_tag == TAG_DECODER_CONFIG and decoder_config is None:
            decoder_config = _parse_decoder_config(data, body, child_end, inner)
        elif child_tag == TAG_SL_CONFIG and sl_config is None:
            sl_config = SLConfigDescriptor.parse_body(
                data[body:child_end],
                ParseContext(inner.base + body, inner.source, (*inner.path, "SLConfigDescriptor")),
            )
        # other descriptors (IPI, IPMP, language, QoS, ...) are allowed and skipped
    if decoder_config is None:
        raise ctx.error("ES_Descriptor has no DecoderConfigDescriptor", pos, "ES_Descriptor")
    if sl_config is None:
        raise ctx.error("ES_Descriptor has no SLConfigDescriptor", pos, "ES_Descriptor")
    es = ESDescriptor(
        head.es_id,
        decoder_config,
        sl_config,
        head.bits.stream_priority,
        head.depends_on_es_id,
        head.url,
        head.ocr_es_id,
    )
    return es, stop


# --------------------------------------------------------------------------------------------------------
# Initial object descriptor (§7.2.6.4; the MP4 form of 14496-14 §3.1.3)

_IOD_HEAD = cs.Struct(
    "bits"
    / cs.BitStruct(
        "object_descriptor_id" / cs.BitsInteger(10),
        "url_flag" / cs.Flag,
        "include_inline_profile_level_flag" / cs.Flag,
        "reserved" / cs.BitsInteger(4),
    ),
    "url" / cs.If(cs.this.bits.url_flag, cs.Prefixed(cs.Int8ub, cs.GreedyBytes)),
    "profiles" / cs.If(~cs.this.bits.url_flag, cs.Bytes(5)),
)


@dataclass(frozen=True, slots=True)
class InitialObjectDescriptor:
    """InitialObjectDescriptor (tag 0x02) or its MP4 file form MP4_IOD (tag 0x10).

    Profile levels 0xFF mean "no capability required", 0xFE "not specified" (14496-1 §7.2.6.4.2).  In a
    file the streams are named by ES_ID_Inc (a track_ID each); in a stream, by whole ES_Descriptors.
    """

    object_descriptor_id: int = 1
    od_profile_level: int = 0xFF
    scene_profile_level: int = 0xFF
    audio_profile_level: int = 0xFF
    visual_profile_level: int = 0xFF
    graphics_profile_level: int = 0xFF
    es_id_incs: tuple[int, ...] = ()
    es_descriptors: tuple[ESDescriptor, ...] = ()
    include_inline_profile_level: bool = False
    url: bytes | None = None
    tag: int = TAG_MP4_IOD

    def to_bytes(self) -> bytes:
        if not 0 < self.object_descriptor_id < 1024:
            raise UsageError(f"ObjectDescriptorID must be 1..1023, not {self.object_descriptor_id}")
        profiles = bytes(
            [
                self.od_profile_level,
                self.scene_profile_level,
                self.audio_profile_level,
                self.visual_profile_level,
                self.graphics_profile_level,
            ]
        )
        body = _IOD_HEAD.build(
            {
                "bits": {
                    "object_descriptor_id": self.object_descriptor_id,
                    "url_flag": self.url is not None,
                    "include_inline_profile_level_flag": self.include_inline_profile_level,
                    "reserved": 0b1111,
                },
                "url": self.url,
                "profiles": None if self.url is not None else profiles,
            }
        )
        for track_id in self.es_id_incs:
            body += descriptor_bytes(TAG_ES_ID_INC, track_id.to_bytes(4, "big"))
        for es in self.es_descriptors:
            body += es.to_bytes()
        return descriptor_bytes(self.tag, body)


def parse_initial_object_descriptor(data: bytes, pos: int, end: int, ctx: ParseContext) -> InitialObjectDescriptor:
    """The (MP4_)InitialObjectDescriptor at ``data[pos:end]``.

    Raises:
        InputError: another tag, sizes past ``end``, a malformed ES_ID_Inc.
    """
    tag, start, stop = _read_header(data, pos, end, ctx)
    if tag not in (TAG_INITIAL_OBJECT, TAG_MP4_IOD):
        raise ctx.error(f"expected an initial object descriptor (tag 0x02 or 0x10), found 0x{tag:02x}", pos)
    name = _TAG_NAMES[tag]
    inner = ctx.inside(name)
    head, used = _parse_struct(_IOD_HEAD, data, start, stop, inner, name)
    incs: list[int] = []
    descriptors: list[ESDescriptor] = []
    for child_tag, child, body, child_end in _children(data, start + used, stop, inner):
        if child_tag == TAG_ES_ID_INC:
            if child_end - body != 4:
                raise inner.error(f"ES_ID_Inc must hold 4 bytes, found {child_end - body}", child, "ES_ID_Inc")
            incs.append(int.from_bytes(data[body:child_end], "big"))
        elif child_tag == TAG_ES:
            descriptors.append(parse_es_descriptor(data, child, stop, inner)[0])
    p = bytes(head.profiles or bytes([0xFF] * 5))
    return InitialObjectDescriptor(
        head.bits.object_descriptor_id,
        p[0],
        p[1],
        p[2],
        p[3],
        p[4],
        tuple(incs),
        tuple(descriptors),
        bool(head.bits.include_inline_profile_level_flag),
        head.url,
        tag,
    )
