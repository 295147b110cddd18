"""FlexMux streams (ISO/IEC 14496-1 FlexMux tool, simple mode) of SL packets, for pipes and sockets.

A FlexMux packet in simple mode is ``index`` (8 bits), ``length`` (8 bits) and ``length`` bytes of payload,
here always one SL packet (14496-1 §7.3.2: SL packet = SL packet header + SL packet payload).  With at most
255 bytes per packet, an access unit is split over several SL packets marked with accessUnitStartFlag and
accessUnitEndFlag.

The SL packet header of every media stream follows one custom SLConfigDescriptor (predefined 0x00, chosen
here): useAccessUnitStartFlag, useAccessUnitEndFlag, useRandomAccessPointFlag, useTimeStampsFlag = 1,
timeStampResolution = the stream's clock (1000 Hz for TTSI; e.g. 30000 Hz for FBA at 30000/1001 fps),
timeStampLength 32, AU_seqNumLength 8 (so that a lost access unit is noticed), everything else 0, and
durationFlag = 1 with accessUnitDuration = the stream's usual duration when it has one below 2^16.  Each
access unit carries its compositionTimeStamp, and its decodingTimeStamp only when that differs (DTS = CTS
when absent, §7.3.2.4 semantics).  A first SL packet header is 6 bytes (10 with a DTS), a continuation 1.

Stream preamble and control channel (a project decision; MPEG-4 would carry the ES_Descriptors in an
object descriptor stream announced by an initial object descriptor, which a pipe has no room for):
FlexMux index 0 carries control messages, each an "access unit" of SL packets with only the start and end
flags (a 1-byte header).  A message is a type byte and a body:

* ``0x01`` header: ``"M4FX"``, version 1, the number of streams (1 byte).  It is the first message.
* ``0x02`` stream: its FlexMux index (1..237), then its ES_Descriptor (ES_ID = the index, OTI/streamType
  as in MP4, the decoder specific info, the custom SLConfigDescriptor above).  One per stream, right
  after the header message; the reader yields a :class:`FlexMuxHeader` after the last one.
* ``0x03`` duration: a FlexMux index and a 32-bit duration (stream ticks) for the *next* access unit on that
  index, sent only when it differs from the SLConfigDescriptor's accessUnitDuration (SL headers carry no
  per-unit duration).
* ``0x05`` user data: a 4-character key and bytes (e.g. ``m4fa``, the encoder's VTTS parameters), between
  the header message and the stream messages; the reader hands them over in :class:`FlexMuxHeader`.
* ``0x04`` end: the stream is complete.  A reader treats end of input without it as truncation, so every
  cut stream is an error (the units read before the cut have been yielded by then).

Access units of all streams are written in decoding order; the reader checks that order, the sequence
numbers, that the packets of one unit are not interrupted by the start of another, and that a unit does
not grow past :data:`MAX_AU_BYTES`.  It reads exactly the bytes of one FlexMux packet at a time and yields
each unit as soon as its last packet has arrived, so it works on a pipe while the writer is still writing.
"""

from __future__ import annotations

import io
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import BinaryIO

import construct as cs

from ...bits import BitReader, BitWriter, EndOfStream
from ...errors import InputError, UnsupportedError, UsageError
from ..access_unit import STREAM_KINDS, AccessUnit, StreamKind
from ..descriptors import (
    OTI_MPEG4_AUDIO,
    OTI_MPEG4_VISUAL,
    STREAM_TYPE_AUDIO,
    STREAM_TYPE_VISUAL,
    DecoderConfigDescriptor,
    ESDescriptor,
    ParseContext,
    SLConfigDescriptor,
    parse_es_descriptor,
    stream_kind,
)

__all__ = [
    "CONTROL_INDEX",
    "MAX_AU_BYTES",
    "MAX_INDEX",
    "TIME_STAMP_LENGTH",
    "FlexMuxEvent",
    "FlexMuxHeader",
    "FlexMuxStream",
    "FlexMuxWriter",
    "iter_flexmux",
    "read_flexmux",
    "write_flexmux",
]

CONTROL_INDEX = 0
MAX_INDEX = 237
"""Media streams use FlexMux indices 1..237; 240..255 select MuxCode mode and 238/239 are left alone."""

MAX_AU_BYTES = 1 << 24
"""A reader refuses an access unit larger than this (16 MiB), so a bad stream cannot exhaust memory."""

TIME_STAMP_LENGTH = 32
AU_SEQ_NUM_LENGTH = 8
MAGIC = b"M4FX"
VERSION = 1
_MSG_HEADER, _MSG_STREAM, _MSG_DURATION, _MSG_END, _MSG_USER_DATA = 0x01, 0x02, 0x03, 0x04, 0x05

_PACKET = cs.Struct("index" / cs.Int8ub, "payload" / cs.Prefixed(cs.Int8ub, cs.GreedyBytes))
_CONTROL = cs.Struct(
    "type" / cs.Int8ub,
    "body"
    / cs.Switch(
        cs.this.type,
        {
            _MSG_HEADER: cs.Struct(
                "magic" / cs.Const(MAGIC), "version" / cs.Int8ub, "stream_count" / cs.Int8ub, cs.Terminated
            ),
            _MSG_STREAM: cs.Struct("index" / cs.Int8ub, "es_descriptor" / cs.GreedyBytes),
            _MSG_DURATION: cs.Struct("index" / cs.Int8ub, "duration" / cs.Int32ub, cs.Terminated),
            _MSG_END: cs.Struct(cs.Terminated),
            _MSG_USER_DATA: cs.Struct("key" / cs.Bytes(4), "payload" / cs.GreedyBytes),
        },
        default=cs.Error,
    ),
)
_CONTROL_SL = SLConfigDescriptor(0, use_access_unit_start_flag=True, use_access_unit_end_flag=True)
"""The fixed, never transmitted SL configuration of index 0: start and end flags only (a 1-byte header)."""
_IDS: dict[StreamKind, tuple[int, int]] = {
    "ttsi": (OTI_MPEG4_AUDIO, STREAM_TYPE_AUDIO),
    "fba": (OTI_MPEG4_VISUAL, STREAM_TYPE_VISUAL),
}


@dataclass(frozen=True, slots=True)
class FlexMuxStream:
    """One elementary stream of a FlexMux stream.

    Attributes:
        kind: ``"ttsi"`` or ``"fba"`` (one stream of each kind at most).
        index: its FlexMux channel, 1..237.
        timescale: timeStampResolution in Hz; access units are read back on ``Fraction(1, timescale)``.
        decoder_specific_info: as for MP4 (AudioSpecificConfig; VOS/VO headers).
        default_duration: the duration most units have (ticks, < 2^16), sent once in the SLConfigDescriptor;
            units with another duration get a duration message.  None: every unit gets one.
    """

    kind: StreamKind
    index: int
    timescale: int
    decoder_specific_info: bytes
    default_duration: int | None = None

    @property
    def time_base(self) -> Fraction:
        return Fraction(1, self.timescale)

    @classmethod
    def for_units(
        cls,
        kind: StreamKind,
        index: int,
        decoder_specific_info: bytes,
        units: Sequence[AccessUnit],
        timescale: int | None = None,
    ) -> FlexMuxStream:
        """A description fitted to ``units``: their time base's clock, their commonest duration."""
        if timescale is None:
            if not units:
                raise UsageError(f"no {kind} access units to take a timescale from: give it")
            timescale = units[0].time_base.denominator
        tick = Fraction(1, timescale)
        counts: dict[int, int] = {}
        for au in units:
            d = au.rescale(tick).duration
            counts[d] = counts.get(d, 0) + 1
        common = sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))
        default = common[0][0] if common and common[0][0] < 1 << 16 else None
        return cls(kind, index, timescale, decoder_specific_info, default)

    def sl_config(self) -> SLConfigDescriptor:
        """The custom SLConfigDescriptor of this stream's SL packet headers (see the module docstring)."""
        has_default = self.default_duration is not None
        return SLConfigDescriptor(
            0,
            use_access_unit_start_flag=True,
            use_access_unit_end_flag=True,
            use_random_access_point_flag=True,
            use_time_stamps_flag=True,
            duration_flag=has_default,
            time_stamp_resolution=self.timescale,
            time_stamp_length=TIME_STAMP_LENGTH,
            au_seq_num_length=AU_SEQ_NUM_LENGTH,
            time_scale=self.timescale if has_default else 0,
            access_unit_duration=self.default_duration or 0,
            composition_unit_duration=self.default_duration or 0,
        )

    def es_descriptor(self) -> ESDescriptor:
        oti, stream_type = _IDS[self.kind]
        return ESDescriptor(
            self.index,
            DecoderConfigDescriptor(oti, stream_type, self.decoder_specific_info),
            self.sl_config(),
        )


@dataclass(frozen=True, slots=True)
class FlexMuxHeader:
    """The first event of :func:`iter_flexmux`: every stream the FlexMux stream carries."""

    streams: tuple[FlexMuxStream, ...]
    source: str | None = None
    user_data: tuple[tuple[str, bytes], ...] = ()

    def stream(self, kind: StreamKind) -> FlexMuxStream:
        """The stream of ``kind``.

        Raises:
            InputError: there is none.
        """
        for s in self.streams:
            if s.kind == kind:
                return s
        have = ", ".join(f"{s.kind} on index {s.index}" for s in self.streams) or "none"
        raise InputError(
            f"the FlexMux stream has no {kind} stream",
            source=self.source,
            path=("flexmux",),
            hint=f"streams: {have}",
        )


FlexMuxEvent = FlexMuxHeader | AccessUnit


# --------------------------------------------------------------------------------------------------------
# SL packet headers


def _sl_header(config: SLConfigDescriptor, start: bool, end: bool, au: AccessUnit | None, seq: int) -> bytes:
    """An SL packet header for ``config``, covering the fields the writer's configurations use."""
    w = BitWriter()
    w.write_flag(start)
    w.write_flag(end)
    if start and au is not None:
        w.write_flag(au.random_access)
        w.write_u(seq, config.au_seq_num_length)
        with_dts = au.dts != au.cts
        w.write_flag(with_dts)  # decodingTimeStampFlag
        w.write_flag(True)  # compositionTimeStampFlag
        if with_dts:
            w.write_u(au.dts, config.time_stamp_length)
        w.write_u(au.cts, config.time_stamp_length)
    return w.getvalue()  # byte-aligned with zero bits


@dataclass(frozen=True, slots=True)
class _SLHeader:
    start: bool
    end: bool
    padding_only: bool
    random_access: bool
    au_seq: int | None
    dts: int | None
    cts: int | None
    length: int  # header bytes


def _parse_sl_header(payload: bytes, config: SLConfigDescriptor, start_default: bool) -> _SLHeader:
    """The SL packet header at the start of ``payload`` (field order of 14496-1 §7.3.2.4, ttsi.md §2.3).

    ``start_default``: the start flag to assume when the configuration does not send one.
    Raises EndOfStream (bit offset relative to ``payload``) when the header is cut off.
    """
    r = BitReader(payload)
    start = r.read_flag() if config.use_access_unit_start_flag else start_default
    end = r.read_flag() if config.use_access_unit_end_flag else True
    ocr_flag = r.read_flag() if config.ocr_length > 0 else False
    if config.use_idle_flag:
        r.read_flag()
    padding = r.read_flag() if config.use_padding_flag else False
    padding_bits = r.read_u(3) if padding else 0
    if padding and padding_bits == 0:
        return _SLHeader(start, end, True, False, None, None, None, len(payload))
    r.read_u(config.packet_seq_num_length)
    if config.degradation_priority_length > 0 and r.read_flag():
        r.read_u(config.degradation_priority_length)
    if ocr_flag:
        r.read_u(config.ocr_length)
    rap = False
    seq = dts = cts = None
    if start:
        rap = r.read_flag() if config.use_random_access_point_flag else config.has_random_access_units_only_flag
        seq = r.read_u(config.au_seq_num_length) if config.au_seq_num_length else None
        dts_flag = cts_flag = False
        if config.use_time_stamps_flag:
            dts_flag = r.read_flag()
            cts_flag = r.read_flag()
        bitrate_flag = r.read_flag() if config.instant_bitrate_length > 0 else False
        if dts_flag:
            dts = r.read_u(config.time_stamp_length)
        if cts_flag:
            cts = r.read_u(config.time_stamp_length)
        r.read_u(config.au_length)
        if bitrate_flag:
            r.read_u(config.instant_bitrate_length)
    r.bytealign()
    return _SLHeader(start, end, False, rap, seq, dts, cts, r.tell() // 8)


def _packets(index: int, config: SLConfigDescriptor, body: bytes, au: AccessUnit | None, seq: int) -> bytes:
    """FlexMux packets carrying ``body`` as one access unit: a first packet, then continuations."""
    out = []
    pos = 0
    first = True
    while True:
        head_len = len(_sl_header(config, first, False, au, seq))
        room = 255 - head_len
        last = len(body) - pos <= room
        chunk = body[pos : pos + room]
        pos += len(chunk)
        payload = _sl_header(config, first, last, au, seq) + chunk  # at most 255 bytes by the room above
        out.append(bytes((index, len(payload))) + payload)  # _PACKET, without construct's per-call cost
        first = False
        if last:
            return b"".join(out)


# --------------------------------------------------------------------------------------------------------
# Writing


class FlexMuxWriter:
    """Writes a FlexMux stream to ``out`` incrementally: the preamble now, then one unit per :meth:`write_au`.

    ``close()`` (or leaving a ``with`` block normally) writes the end message; leaving the block by an
    exception does not, so that a reader sees the stream as cut.  ``out`` is flushed after every unit when
    ``flush`` is true (the default), so a pipe's reader gets each unit at once.

    Raises (constructor):
        UsageError: no streams, two of one kind, a bad index, timescale or default duration.
    """

    def __init__(
        self,
        out: BinaryIO,
        streams: Sequence[FlexMuxStream],
        *,
        flush: bool = True,
        user_data: Sequence[tuple[str, bytes]] = (),
    ) -> None:
        if not streams or len(streams) > MAX_INDEX:
            raise UsageError(f"a FlexMux stream needs 1..{MAX_INDEX} streams, not {len(streams)}")
        by_kind: dict[str, FlexMuxStream] = {}
        indices: set[int] = set()
        for s in streams:
            if s.kind not in STREAM_KINDS or s.kind in by_kind:
                raise UsageError(f"stream kinds must be distinct ones of {STREAM_KINDS}: {s.kind!r}")
            if not 1 <= s.index <= MAX_INDEX or s.index in indices:
                raise UsageError(f"FlexMux index {s.index} must be unique and in 1..{MAX_INDEX}")
            if not 1 <= s.timescale < 1 << 32:
                raise UsageError(f"{s.kind} timescale {s.timescale} must be 1..2^32-1")
            if s.default_duration is not None and not 0 <= s.default_duration < 1 << 16:
                raise UsageError(f"{s.kind} default_duration {s.default_duration} must be 0..65535 or None")
            kind, why = stream_kind(*_IDS[s.kind], s.decoder_specific_info)
            if kind != s.kind:
                raise UsageError(f"{s.kind} decoder_specific_info does not describe {s.kind}: {why}")
            by_kind[s.kind] = s
            indices.add(s.index)
        self._out = out
        self._flush = flush
        self._streams = by_kind
        self._sl = {kind: s.sl_config() for kind, s in by_kind.items()}  # built once, used per unit
        self._seq = {kind: 0 for kind in by_kind}
        self._last_dts: dict[str, int] = {}
        self._last_time: Fraction | None = None
        self._closed = False
        parts = [
            self._control(
                _CONTROL.build(
                    {
                        "type": _MSG_HEADER,
                        "body": {"magic": MAGIC, "version": VERSION, "stream_count": len(streams)},
                    }
                )
            )
        ]
        for key, payload in user_data:
            if len(key.encode("latin-1")) != 4:
                raise UsageError(f"user data key {key!r} must be 4 characters")
            message = {"type": _MSG_USER_DATA, "body": {"key": key.encode("latin-1"), "payload": payload}}
            parts.append(self._control(_CONTROL.build(message)))
        for s in streams:
            parts.append(
                self._control(
                    _CONTROL.build(
                        {
                            "type": _MSG_STREAM,
                            "body": {"index": s.index, "es_descriptor": s.es_descriptor().to_bytes()},
                        }
                    )
                )
            )
        self._emit(b"".join(parts))

    @staticmethod
    def _control(message: bytes) -> bytes:
        return _packets(CONTROL_INDEX, _CONTROL_SL, message, None, 0)

    def _emit(self, data: bytes) -> None:
        self._out.write(data)
        if self._flush:
            self._out.flush()

    def write_au(self, au: AccessUnit) -> None:
        """Append one access unit; units must come in decoding order across all streams.

        Raises:
            UsageError: an unknown stream, a unit out of order, a time stamp that is not a whole number of
                the stream's ticks or does not fit 32 bits, a unit larger than :data:`MAX_AU_BYTES`, a
                closed writer.
        """
        if self._closed:
            raise UsageError("write_au() after close()")
        stream = self._streams.get(au.stream)
        if stream is None:
            raise UsageError(f"this FlexMux stream has no {au.stream!r} stream")
        if len(au.payload) > MAX_AU_BYTES:
            raise UsageError(f"{au.stream} access unit of {len(au.payload)} bytes is larger than {MAX_AU_BYTES}")
        unit = au.rescale(stream.time_base)
        if max(unit.dts, unit.cts) >> TIME_STAMP_LENGTH:
            raise UsageError(
                f"{au.stream} time stamp {max(unit.dts, unit.cts)} does not fit "
                f"{TIME_STAMP_LENGTH} bits at {stream.timescale} Hz"
            )
        if unit.dts < self._last_dts.get(au.stream, 0) or (
            self._last_time is not None and unit.dts_seconds < self._last_time
        ):
            raise UsageError(
                f"{au.stream} access unit at dts {unit.dts} is out of decoding order "
                "(interleave() puts units of several streams in order)"
            )
        self._last_dts[au.stream] = unit.dts
        self._last_time = unit.dts_seconds
        parts = []
        if unit.duration != stream.default_duration:
            if 0 <= unit.duration < 1 << 32:  # _CONTROL's duration message, built by hand (one per unit)
                message = bytes((_MSG_DURATION, stream.index)) + unit.duration.to_bytes(4, "big")
            else:
                message = _CONTROL.build(
                    {"type": _MSG_DURATION, "body": {"index": stream.index, "duration": unit.duration}}
                )
            parts.append(self._control(message))
        seq = self._seq[au.stream]
        self._seq[au.stream] = (seq + 1) % (1 << AU_SEQ_NUM_LENGTH)
        parts.append(_packets(stream.index, self._sl[au.stream], unit.payload, unit, seq))
        self._emit(b"".join(parts))

    def close(self) -> None:
        """Write the end message (once); ``out`` itself stays open."""
        if not self._closed:
            self._closed = True
            self._emit(self._control(_CONTROL.build({"type": _MSG_END, "body": {}})))

    def __enter__(self) -> FlexMuxWriter:  # noqa: PYI034 (typing.Self needs 3.11)
        return self

    def __exit__(self, exc_type: object, exc: object, tb: object) -> None:
        if exc_type is None:
            self.close()
        else:
            self._closed = True  # no end message: the stream must read as cut


def write_flexmux(
    streams: Sequence[FlexMuxStream], access_units: Iterable[AccessUnit], *, user_data: Sequence[tuple[str, bytes]] = ()
) -> bytes:
    """A whole FlexMux stream in memory; ``access_units`` in decoding order (see :func:`interleave`).

    Raises:
        UsageError: as :class:`FlexMuxWriter`.
    """
    out = io.BytesIO()
    with FlexMuxWriter(out, streams, flush=False, user_data=user_data) as writer:
        for au in access_units:
            writer.write_au(au)
    return out.getvalue()


# --------------------------------------------------------------------------------------------------------
# Reading


def _read_exact(stream: BinaryIO, n: int, source: str) -> bytes:
    """Up to ``n`` bytes (fewer only at the end of the input), never reading more than ``n``."""
    chunks = []
    got = 0
    while got < n:
        try:
            chunk = stream.read(n - got)
        except OSError as e:
            raise InputError(f"cannot read: {e.strerror or e}", source=source) from None
        if chunk is None:
            raise UsageError("iter_flexmux() needs a blocking stream")
        if not chunk:
            break
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


@dataclass
class _Assembly:
    offset: int  # byte offset of the first packet
    header: _SLHeader
    parts: list[bytes]
    size: int


class _Demuxer:
    def __init__(self, stream: BinaryIO, source: str) -> None:
        self.stream = stream
        self.source = source
        self.offset = 0
        self.packet = 0
        self.streams: dict[int, FlexMuxStream] = {}
        self.configs: dict[int, SLConfigDescriptor] = {}  # as declared: the reader follows the input's
        self.expected_streams: int | None = None
        self.user_data: list[tuple[str, bytes]] = []
        self.header_sent = False
        self.assembly: dict[int, _Assembly] = {}
        self.durations: dict[int, int] = {}
        self.next_seq: dict[int, int] = {}
        self.last_dts: dict[int, int] = {}
        self.last_time: Fraction | None = None

    def error(
        self,
        message: str,
        offset: int,
        *path: str,
        bit: int = 0,
        hint: str | None = None,
        cls: type[InputError] = InputError,
    ) -> InputError:
        return cls(message, source=self.source, bit=offset * 8 + bit, path=("flexmux", *path), hint=hint)

    def events(self) -> Iterator[FlexMuxEvent]:
        while True:
            at = self.offset
            head = _read_exact(self.stream, 2, self.source)
            if len(head) < 2:
                pending = ", ".join(str(i) for i in self.assembly) or None
                what = (
                    "the FlexMux stream is empty"
                    if at == 0 and not head
                    else (
                        "the FlexMux stream is cut off"
                        + (" inside a packet header" if head else "")
                        + (f" inside an access unit on index {pending}" if pending else "")
                        + " (no end message)"
                    )
                )
                raise self.error(what, at, f"packet[{self.packet}]", hint="the input is truncated")
            index, length = head[0], head[1]
            payload = _read_exact(self.stream, length, self.source)
            if len(payload) < length:
                raise self.error(
                    f"the FlexMux packet declares {length} payload bytes but only {len(payload)} remain",
                    at,
                    f"packet[{self.packet}]",
                    hint="the input is truncated",
                )
            self.offset += 2 + length
            where = f"packet[{self.packet}]"
            self.packet += 1
            if index == CONTROL_INDEX:
                message = self._assemble(index, _CONTROL_SL, payload, at, where)
                if message is not None:
                    done, event = self._control(message[0], message[1], where)
                    if event is not None:
                        yield event
                    if done:
                        return
                continue
            stream = self.streams.get(index)
            if stream is None or not self.header_sent:
                known = ", ".join(str(i) for i in sorted(self.streams)) or "none yet"
                raise self.error(
                    f"unknown FlexMux index {index}",
                    at,
                    where,
                    hint=f"declared indices: {known}"
                    if self.header_sent
                    else "media packets came before the stream header was complete",
                )
            unit = self._assemble(index, self.configs[index], payload, at, where)
            if unit is not None:
                yield self._unit(stream, unit[0], unit[1], where)

    def _assemble(
        self, index: int, config: SLConfigDescriptor, payload: bytes, at: int, where: str
    ) -> tuple[_Assembly, bytes] | None:
        """Add one SL packet to the unit on ``index``; return the unit and its bytes once complete."""
        current = self.assembly.get(index)
        try:
            header = _parse_sl_header(payload, config, start_default=current is None)
        except EndOfStream as e:
            raise self.error(
                "the SL packet header is cut off by the end of the FlexMux packet",
                at + 2,
                where,
                "SL_PacketHeader",
                bit=e.bit or 0,
            ) from None
        if header.padding_only:
            return None
        body = payload[header.length :]
        if header.start:
            if current is not None:
                raise self.error(
                    f"a new access unit starts on index {index} before the one started at byte {current.offset} ended",
                    at,
                    where,
                    "SL_PacketHeader",
                    hint="the SL packets of one access unit were interrupted",
                )
            current = self.assembly[index] = _Assembly(at, header, [], 0)
        elif current is None:
            raise self.error(
                f"an SL packet continues an access unit on index {index} that never started",
                at,
                where,
                "SL_PacketHeader",
                hint="the SL packets of one access unit were interrupted",
            )
        current.parts.append(body)
        current.size += len(body)
        if current.size > MAX_AU_BYTES:
            raise self.error(f"access unit on index {index} grows past {MAX_AU_BYTES} bytes", at, where)
        if not header.end:
            return None
        del self.assembly[index]
        return current, b"".join(current.parts)

    def _control(self, unit: _Assembly, message: bytes, where: str) -> tuple[bool, FlexMuxEvent | None]:
        at = unit.offset + 2 + unit.header.length  # where the message starts (exact when it fits one packet)
        try:
            if len(message) == 6 and message[0] == _MSG_DURATION:
                # The one message that comes with access units, read by hand: construct's parse contexts
                # are reference cycles, which a long stream would pile up until a full garbage collection.
                parsed = cs.Container(
                    type=_MSG_DURATION, body=cs.Container(index=message[1], duration=int.from_bytes(message[2:], "big"))
                )
            else:
                parsed = _CONTROL.parse(message)
        except cs.ConstructError as e:
            detail = str(e).splitlines()[-1].strip() if str(e) else type(e).__name__
            raise self.error(
                f"malformed control message: {detail}",
                at,
                where,
                "control",
                hint="this may not be an mpeg4fa FlexMux stream",
            ) from None
        kind = parsed.type
        if self.expected_streams is None and kind != _MSG_HEADER:
            raise self.error(
                f"expected the header message first, found message type {kind}",
                at,
                where,
                "control",
                hint="this is not an mpeg4fa FlexMux stream, or its start is missing",
            )
        if kind == _MSG_HEADER:
            if self.expected_streams is not None:
                raise self.error("a second header message", at, where, "control")
            if parsed.body.version != VERSION:
                raise self.error(
                    f"FlexMux stream version {parsed.body.version}; this reader knows {VERSION}",
                    at + 5,
                    where,
                    "control",
                    cls=UnsupportedError,
                )
            if parsed.body.stream_count == 0:
                raise self.error("the header message announces no streams", at + 6, where, "control")
            self.expected_streams = parsed.body.stream_count
            return False, None
        if kind == _MSG_USER_DATA:
            if self.header_sent or self.streams:
                raise self.error("user data after the stream messages", at, where, "control")
            self.user_data.append((parsed.body.key.decode("latin-1"), bytes(parsed.body.payload)))
            return False, None
        if kind == _MSG_STREAM:
            if self.header_sent:
                raise self.error("a stream message after the stream header was complete", at, where, "control")
            self._declare(parsed.body.index, message, at, where)
            if len(self.streams) == self.expected_streams:
                self.header_sent = True
                return False, FlexMuxHeader(tuple(self.streams.values()), self.source, tuple(self.user_data))
            return False, None
        if not self.header_sent:
            raise self.error(f"message type {kind} before the stream header was complete", at, where, "control")
        if kind == _MSG_DURATION:
            index = parsed.body.index
            if index not in self.streams:
                raise self.error(f"duration message for unknown FlexMux index {index}", at + 1, where, "control")
            self.durations[index] = parsed.body.duration
            return False, None
        return True, None  # _MSG_END

    def _declare(self, index: int, message: bytes, at: int, where: str) -> None:
        if not 1 <= index <= MAX_INDEX or index in self.streams:
            raise self.error(
                f"stream message for FlexMux index {index}: expected a new index in 1..{MAX_INDEX}",
                at + 1,
                where,
                "control",
            )
        ctx = ParseContext(at, self.source, ("flexmux", where, "control"))
        es, end = parse_es_descriptor(message, 2, len(message), ctx)
        if end != len(message):
            raise self.error(f"{len(message) - end} byte(s) after the ES_Descriptor", at + end, where, "control")
        config = es.decoder_config
        kind, why = stream_kind(config.object_type_indication, config.stream_type, config.decoder_specific_info)
        if kind is None:
            raise self.error(
                f"stream on index {index} is neither TTSI nor FBA: {why}",
                at + 2,
                where,
                "control",
                cls=UnsupportedError,
            )
        if any(s.kind == kind for s in self.streams.values()):
            raise self.error(f"a second {kind} stream (index {index})", at + 2, where, "control", cls=UnsupportedError)
        sl = es.sl_config
        if (
            sl.predefined != 0
            or not sl.use_time_stamps_flag
            or not 0 < sl.time_stamp_length <= 64
            or sl.time_stamp_resolution == 0
            or sl.use_access_unit_start_flag != sl.use_access_unit_end_flag
        ):
            raise self.error(
                f"stream on index {index}: its SLConfigDescriptor has no usable time stamps or access unit boundaries",
                at + 2,
                where,
                "control",
                "SLConfigDescriptor",
                cls=UnsupportedError,
            )
        default = None
        if sl.duration_flag:
            scaled = Fraction(sl.access_unit_duration * sl.time_stamp_resolution, sl.time_scale or 1)
            if sl.time_scale == 0 or scaled.denominator != 1:
                raise self.error(
                    "accessUnitDuration is not a whole number of time stamp ticks",
                    at + 2,
                    where,
                    "control",
                    "SLConfigDescriptor",
                    cls=UnsupportedError,
                )
            default = int(scaled)
        self.streams[index] = FlexMuxStream(
            kind, index, sl.time_stamp_resolution, config.decoder_specific_info, default
        )
        self.configs[index] = sl

    def _unit(self, stream: FlexMuxStream, unit: _Assembly, payload: bytes, where: str) -> AccessUnit:
        header = unit.header
        at = unit.offset
        config = self.configs[stream.index]
        if header.cts is None and header.dts is None:
            raise self.error(f"access unit on index {stream.index} has no time stamp", at, where, "SL_PacketHeader")
        cts = header.cts if header.cts is not None else header.dts
        dts = header.dts if header.dts is not None else cts
        assert dts is not None and cts is not None
        if header.au_seq is not None:
            expected = self.next_seq.get(stream.index, header.au_seq)
            if header.au_seq != expected:
                raise self.error(
                    f"access unit sequence number {header.au_seq} on index {stream.index}, expected {expected}",
                    at,
                    where,
                    "SL_PacketHeader",
                    hint="an access unit was lost",
                )
            self.next_seq[stream.index] = (header.au_seq + 1) % (1 << config.au_seq_num_length)
        time = dts * stream.time_base
        if dts < self.last_dts.get(stream.index, 0) or (self.last_time is not None and time < self.last_time):
            raise self.error(
                f"{stream.kind} access unit at dts {dts} ({float(time):.3f} s) goes back in decoding time",
                at,
                where,
                "SL_PacketHeader",
                hint="access units are out of order",
            )
        self.last_dts[stream.index] = dts
        self.last_time = time
        duration = self.durations.pop(stream.index, stream.default_duration)
        if duration is None:
            raise self.error(f"{stream.kind} access unit at dts {dts} has no duration", at, where)
        return AccessUnit(stream.kind, dts, cts, duration, stream.time_base, header.random_access, payload)


def iter_flexmux(stream: BinaryIO, source: str | None = None) -> Iterator[FlexMuxEvent]:
    """Read a FlexMux stream incrementally: a :class:`FlexMuxHeader`, then each :class:`AccessUnit`.

    Each unit is yielded as soon as its last SL packet has been read; nothing past the packet at hand is
    read, and nothing after the end message.

    Raises:
        InputError: truncation anywhere (no end message), malformed packets or messages, an unknown
            FlexMux index, units out of decoding order, a lost unit (sequence number), the packets of one
            unit interrupted, a unit larger than :data:`MAX_AU_BYTES`.
        UnsupportedError: a stream other than TTSI/FBA, another format version or SL configuration.
    """
    return _Demuxer(stream, source or "<stream>").events()


def read_flexmux(data: bytes, source: str | None = None) -> tuple[FlexMuxHeader, list[AccessUnit]]:
    """A whole FlexMux stream held in memory: its header and its units.

    Raises:
        InputError, UnsupportedError: as :func:`iter_flexmux`.
    """
    header: FlexMuxHeader | None = None
    units: list[AccessUnit] = []
    for event in iter_flexmux(io.BytesIO(data), source or "<bytes>"):
        if isinstance(event, FlexMuxHeader):
            header = event
        else:
            units.append(event)
    assert header is not None  # the end message is refused before the header is complete
    return header, units
