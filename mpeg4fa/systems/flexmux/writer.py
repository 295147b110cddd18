"""Writing a FlexMux stream: :class:`FlexMuxWriter` (incremental) and :func:`write_flexmux` (in memory)."""

from __future__ import annotations

import io
from collections.abc import Iterable, Sequence
from fractions import Fraction
from typing import BinaryIO

from ...errors import UsageError
from ..access_unit import STREAM_KINDS, AccessUnit
from ..kinds import stream_kind
from .model import (
    AU_SEQ_NUM_LENGTH,
    CONTROL,
    CONTROL_INDEX,
    CONTROL_SL,
    MAGIC,
    MAX_AU_BYTES,
    MAX_INDEX,
    MSG_DURATION,
    MSG_END,
    MSG_HEADER,
    MSG_STREAM,
    MSG_USER_DATA,
    STREAM_IDS,
    TIME_STAMP_LENGTH,
    VERSION,
    FlexMuxStream,
)
from .sl import packets

__all__ = ["FlexMuxWriter", "StreamingFlexMux", "write_flexmux"]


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
            kind, why = stream_kind(*STREAM_IDS[s.kind], s.decoder_specific_info)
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
                CONTROL.build(
                    {
                        "type": MSG_HEADER,
                        "body": {"magic": MAGIC, "version": VERSION, "stream_count": len(streams)},
                    }
                )
            )
        ]
        for key, payload in user_data:
            if len(key.encode("latin-1")) != 4:
                raise UsageError(f"user data key {key!r} must be 4 characters")
            message = {"type": MSG_USER_DATA, "body": {"key": key.encode("latin-1"), "payload": payload}}
            parts.append(self._control(CONTROL.build(message)))
        for s in streams:
            parts.append(
                self._control(
                    CONTROL.build(
                        {
                            "type": MSG_STREAM,
                            "body": {"index": s.index, "es_descriptor": s.es_descriptor().to_bytes()},
                        }
                    )
                )
            )
        self._emit(b"".join(parts))

    @staticmethod
    def _control(message: bytes) -> bytes:
        return packets(CONTROL_INDEX, CONTROL_SL, message, None, 0)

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
            if 0 <= unit.duration < 1 << 32:  # CONTROL's duration message, built by hand (one per unit)
                message = bytes((MSG_DURATION, stream.index)) + unit.duration.to_bytes(4, "big")
            else:
                message = CONTROL.build(
                    {"type": MSG_DURATION, "body": {"index": stream.index, "duration": unit.duration}}
                )
            parts.append(self._control(message))
        seq = self._seq[au.stream]
        self._seq[au.stream] = (seq + 1) % (1 << AU_SEQ_NUM_LENGTH)
        parts.append(packets(stream.index, self._sl[au.stream], unit.payload, unit, seq))
        self._emit(b"".join(parts))

    def close(self) -> None:
        """Write the end message (once); ``out`` itself stays open."""
        if not self._closed:
            self._closed = True
            self._emit(self._control(CONTROL.build({"type": MSG_END, "body": {}})))

    def __enter__(self) -> FlexMuxWriter:  # noqa: PYI034 (typing.Self needs 3.11)
        return self

    def __exit__(self, exc_type: object, exc: object, tb: object) -> None:
        if exc_type is None:
            self.close()
        else:
            self._closed = True  # no end message: the stream must read as cut


class StreamingFlexMux:
    """A FlexMux stream written as its streams' units are made: the preamble at once, then each unit as soon
    as no unit of another stream can come before it in decoding order.

    The order is :func:`~mpeg4fa.systems.access_unit.interleave`'s, by (dts in seconds, stream name): a
    producer hands over each stream's units in their own order (:meth:`push`) and says how far it has got
    when it has no unit yet (:meth:`advance`: no unit of that stream will have an earlier dts), or that the
    stream is done (:meth:`finish`).  A unit waits while an open stream could still give one that sorts
    before it.  The bytes are those :func:`write_flexmux` writes for the same units in interleave order.

    ``writer`` has written the preamble; the units go through it, and :meth:`close` closes it.
    """

    def __init__(self, writer: FlexMuxWriter) -> None:
        self._writer = writer
        self._queues: dict[str, list[AccessUnit]] = {kind: [] for kind in writer._streams}
        self._bound: dict[str, Fraction] = {kind: Fraction(0) for kind in writer._streams}  # no unit before
        self._open = set(self._queues)
        self.written = 0

    def push(self, au: AccessUnit) -> None:
        """Hand over the next unit of its stream (units of one stream in decoding order).

        Raises:
            UsageError: an unknown or finished stream, a unit before the stream's last unit or bound.
        """
        stream = au.stream
        if stream not in self._open:
            raise UsageError(f"no open {stream!r} stream in this FlexMux stream")
        if au.dts_seconds < self._bound[stream]:
            raise UsageError(f"{stream} access unit at {au.dts_seconds} s comes before the stream's last one")
        self._bound[stream] = au.dts_seconds
        self._queues[stream].append(au)
        self._drain()

    def advance(self, stream: str, seconds: Fraction) -> None:
        """Promise that ``stream`` has no more units with a dts before ``seconds``."""
        if stream in self._open and seconds > self._bound[stream]:
            self._bound[stream] = seconds
            self._drain()

    def finish(self, stream: str) -> None:
        """``stream`` has no more units."""
        self._open.discard(stream)
        self._drain()

    def close(self) -> None:
        """Every stream is done: write what is waiting and the end message."""
        self._open.clear()
        self._drain()
        self._writer.close()

    def _drain(self) -> None:
        queues, bound = self._queues, self._bound
        while True:
            heads = [(q[0].dts_seconds, kind) for kind, q in queues.items() if q]
            if not heads:
                return
            head = min(heads)
            for kind in self._open:  # an open stream with nothing queued may still give an earlier unit
                if not queues[kind] and (bound[kind], kind) < head:
                    return
            self._writer.write_au(queues[head[1]].pop(0))
            self.written += 1

    def __enter__(self) -> StreamingFlexMux:  # noqa: PYI034 (typing.Self needs 3.11)
        return self

    def __exit__(self, exc_type: object, exc: object, tb: object) -> None:
        if exc_type is None:
            self._open.clear()
            self._drain()
        self._writer.__exit__(exc_type, exc, tb)  # the end message only when no exception left the block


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
