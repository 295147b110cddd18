"""Reading a FlexMux stream: :func:`iter_flexmux` (incremental, for pipes) and :func:`read_flexmux`."""

from __future__ import annotations

import io
from collections.abc import Iterator
from dataclasses import dataclass
from fractions import Fraction
from typing import BinaryIO

import construct as cs

from ...bits import EndOfStream
from ...errors import InputError, UnsupportedError, UsageError
from ..access_unit import AccessUnit
from ..descriptors import ParseContext, SLConfigDescriptor, parse_es_descriptor
from ..kinds import stream_kind
from .model import (
    CONTROL,
    CONTROL_INDEX,
    CONTROL_SL,
    MAX_AU_BYTES,
    MAX_INDEX,
    MAX_USER_DATA_BYTES,
    MSG_DURATION,
    MSG_HEADER,
    MSG_STREAM,
    MSG_USER_DATA,
    VERSION,
    FlexMuxEvent,
    FlexMuxHeader,
    FlexMuxStream,
)
from .sl import SLHeader, parse_sl_header

__all__ = ["iter_flexmux", "read_flexmux"]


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
    header: SLHeader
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
        self.user_data_bytes = 0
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
                message = self._assemble(index, CONTROL_SL, payload, at, where)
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
            header = parse_sl_header(payload, config, start_default=current is None)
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
        if body:  # an empty packet adds nothing to keep: a pipe of them must not grow the memory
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
            if len(message) == 6 and message[0] == MSG_DURATION:
                # The one message that comes with access units, read by hand: construct's parse contexts
                # are reference cycles, which a long stream would pile up until a full garbage collection.
                parsed = cs.Container(
                    type=MSG_DURATION, body=cs.Container(index=message[1], duration=int.from_bytes(message[2:], "big"))
                )
            else:
                parsed = CONTROL.parse(message)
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
        if self.expected_streams is None and kind != MSG_HEADER:
            raise self.error(
                f"expected the header message first, found message type {kind}",
                at,
                where,
                "control",
                hint="this is not an mpeg4fa FlexMux stream, or its start is missing",
            )
        if kind == MSG_HEADER:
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
        if kind == MSG_USER_DATA:
            if self.header_sent or self.streams:
                raise self.error("user data after the stream messages", at, where, "control")
            self.user_data_bytes += len(message)
            if self.user_data_bytes > MAX_USER_DATA_BYTES:
                raise self.error(
                    f"user data messages past {MAX_USER_DATA_BYTES} bytes (MAX_USER_DATA_BYTES) in all",
                    at,
                    where,
                    "control",
                    hint="mpeg4fa writes one user data message of about 500 bytes",
                )
            self.user_data.append((parsed.body.key.decode("latin-1"), bytes(parsed.body.payload)))
            return False, None
        if kind == MSG_STREAM:
            if self.header_sent:
                raise self.error("a stream message after the stream header was complete", at, where, "control")
            self._declare(parsed.body.index, message, at, where)
            if len(self.streams) == self.expected_streams:
                self.header_sent = True
                return False, FlexMuxHeader(tuple(self.streams.values()), self.source, tuple(self.user_data))
            return False, None
        if not self.header_sent:
            raise self.error(f"message type {kind} before the stream header was complete", at, where, "control")
        if kind == MSG_DURATION:
            index = parsed.body.index
            if index not in self.streams:
                raise self.error(f"duration message for unknown FlexMux index {index}", at + 1, where, "control")
            self.durations[index] = parsed.body.duration
            return False, None
        return True, None  # MSG_END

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
                f"stream on index {index} is none of TTSI, FBA and timeline: {why}",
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
        UnsupportedError: a stream other than TTSI/FBA/timeline, another format version or SL configuration.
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
