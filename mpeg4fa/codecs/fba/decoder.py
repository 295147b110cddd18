"""FBA elementary stream -> FapTable (fba.md s1, s5-s8).

The stream may start with a visual object sequence header (0x000001B0), a visual object header
(0x000001B5), or directly with the fba_object start code (0x000001BA, as Visage writes it).  Planes may or
may not carry plane start codes.  The decoded table has one row per frame: plane ``i`` codes frame
``plane_frames[i]``, and the frames it skips repeat it.

FAPs not sent in a frame (fba.md s8): ``unsent="hold"`` (the default) keeps the last value of every FAP sent
before, as a player's state does; ``"drop"`` gives exactly the FAPs each plane sends (what an encoder's
input must equal for a lossless round trip).  ``lr_copy=True`` first gives an unsent FAP the value of its
sent left/right partner ([VF] interpolateLR).

Here are the entry points: :func:`decode`, :func:`decode_table`, :func:`reconstruct` and the streaming
:class:`IncrementalDecoder`.  The stream decoder itself is :mod:`.stream_decoder` (its P-plane fast path
:mod:`.fast_planes`), the per-plane records and the frame grid :mod:`.planes`.
"""

from __future__ import annotations

from array import array
from collections.abc import Mapping
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ...bits import BitReader
from ...bits.syntax_io import ElementSink
from ...errors import InputError, UsageError
from ...table.fap_table import FapTable, frame_limit
from .constants import (
    FBA_OBJECT_PLANE_START_CODE,
    FBA_OBJECT_START_CODE,
    VISUAL_OBJECT_SEQUENCE_START_CODE,
    VISUAL_OBJECT_START_CODE,
)
from .params import StreamParams
from .planes import PlaneInfo, PlaneRecords, Rows, Unsent, frames_from_planes, next_row
from .stream_decoder import DecodeResult, StreamDecoder
from .syntax import SyntaxReader, visual_object, visual_object_sequence_start

__all__ = [
    "DecodeResult",
    "IncrementalDecoder",
    "PlaneInfo",
    "PlaneRecords",
    "Unsent",
    "decode",
    "decode_table",
    "frames_from_planes",
    "reconstruct",
]


def decode(
    data: bytes,
    *,
    unsent: Unsent = "hold",
    lr_copy: bool = False,
    resync: bool = False,
    fps: Fraction | None = None,
    source: str = "<bytes>",
    trace: ElementSink | None = None,
    max_frames: int | None = None,
    plane_times: Mapping[int, Fraction] | None = None,
    clamp_fap12: bool = True,
) -> DecodeResult:
    """(14496-2 §6.2.10, reconstructed: fba.md s1, s5-s8) Decode a raw FBA elementary stream.

    Args:
        unsent: "hold" (default) keeps FAPs not sent at their last value; "drop" leaves them out.
        lr_copy: copy a sent FAP's value to its unsent left/right partner first.
        resync: on bad data, continue at the next I plane that has a start code; the frames lost are in
            ``result.lost`` (filled with the last good frame) and ``result.warnings``.
        fps: the frame rate to assume if the stream never sends one.
        trace: a list that receives every syntax element read (see :mod:`.inspect`).
        max_frames: the most frames the stream may code (None: the cap in force, else the stream's budget,
            65,536 + 1 per byte: :func:`~mpeg4fa.table.fap_table.frame_limit`).
        plane_times: a container's time stamps: the presentation time (seconds from the first plane) of
            the plane whose start code is at each byte offset; resynchronisation then keeps the lost span in
            time, its frame count exact (without them, or time codes, the count is a lower bound).
        clamp_fap12: clamp viseme_blend and the expression intensities to 0..63 (the default); False gives
            the dequantised values as reference-derived decoders output them (64 for a 63 coded at
            fap_quant 2), in a table made with ``unclamped_fap12=True``.

    Raises:
        InputError: malformed data, with bit offset and syntax path (``EndOfStream`` when truncated), or
            more frames than ``max_frames``.
        UnsupportedError: DCT coding, body animation planes, a second FBA object, a frame-rate change.
    """
    dec = StreamDecoder(data, source, resync, trace, max_frames)
    dec.plane_times = plane_times or {}
    dec.run()
    return dec.result(fps, unsent, lr_copy, clamp_fap12)


def decode_table(
    data: bytes,
    *,
    unsent: Unsent = "hold",
    lr_copy: bool = False,
    resync: bool = False,
    fps: Fraction | None = None,
    source: str = "<bytes>",
    max_frames: int | None = None,
    clamp_fap12: bool = True,
) -> FapTable:
    """Just the table of :func:`decode`."""
    return decode(
        data,
        unsent=unsent,
        lr_copy=lr_copy,
        resync=resync,
        fps=fps,
        source=source,
        max_frames=max_frames,
        clamp_fap12=clamp_fap12,
    ).table


def reconstruct(
    table: FapTable,
    params: StreamParams,
    *,
    unsent: Unsent = "hold",
    lr_copy: bool = False,
    clamp_fap12: bool = True,
) -> FapTable:
    """The table a decoder gets from ``table`` coded with the plane pattern ``params`` (no bits involved).

    Equal to ``decode(encode(table, params.encoder_options(), pattern=params), ...).table`` with the same
    ``unsent``, ``lr_copy`` and ``clamp_fap12``.
    """
    from .encoder import plan

    states: array[int] = array("q")
    planned = plan(table, params.encoder_options(), params, states)
    masks = [p.layout.mask for p in planned]
    rows = Rows([p.frame for p in planned], [p.skip + 1 for p in planned], masks, bytearray(states))
    return frames_from_planes(params.fps, rows, table.num_frames, unsent, lr_copy, clamp_fap12)


@dataclass(frozen=True)
class FrameRun:
    """``count`` equal frames (FAPs ``mask``, fields ``values`` as in :class:`FapTable`) at ``fps``."""

    fps: Fraction
    mask: tuple[bool, ...]
    values: list[int]
    count: int
    unclamped_fap12: bool = False  # the blend and intensities as dequantised (decode's clamp_fap12=False)

    def table(self) -> FapTable:
        return FapTable(
            self.fps,
            np.tile(np.array(self.mask, bool), (self.count, 1)),
            np.tile(self.values, (self.count, 1)),
            unclamped_fap12=self.unclamped_fap12,
        )


class IncrementalDecoder:
    """Decode a carried FAP stream access unit by access unit (streaming).

    The decoder configuration holds the VOS and VO headers; the first access unit starts with the
    fba_object start code, and every unit holds one plane behind its plane start code, followed by the
    next_start_code() stuffing of the next one (vtts/encoder.py, "FAP stream carriage").  :meth:`push`
    returns the frames a plane completes at once (the plane's frame and the frames it skips), exactly as
    :func:`decode` would give them for the whole stream.  The frame budget (``max_frames`` None) is that of
    the bytes pushed so far, so one access unit cannot make more frames than the stream has paid for.
    ``clamp_fap12`` as in :func:`decode`.
    """

    def __init__(
        self,
        config: bytes,
        *,
        unsent: Unsent = "hold",
        lr_copy: bool = False,
        fps: Fraction | None = None,
        source: str = "<fba>",
        max_frames: int | None = None,
        clamp_fap12: bool = True,
    ) -> None:
        self.source = source
        self.unsent: Unsent = unsent
        self.lr_copy = lr_copy
        self.clamp_fap12 = clamp_fap12
        self._max_frames = max_frames
        self._bytes = len(config)  # the stream so far: its frame budget grows with it
        self._dec = StreamDecoder(config, f"{source} (decoder configuration)", False, None, max_frames)
        self._header(config)
        self._carry = b""
        self._carry_bit = 0
        self._started = False
        self._fps = fps
        if unsent not in ("hold", "drop"):
            raise UsageError(f"unsent must be 'hold' or 'drop', got {unsent!r}")
        self._last: tuple[tuple[bool, ...], list[int]] | None = None  # the previous output frame

    def _header(self, config: bytes) -> None:
        dec = self._dec
        first = dec.bits.peek_u(32)
        if first == VISUAL_OBJECT_SEQUENCE_START_CODE:
            dec.header.style = "vos"
            visual_object_sequence_start(dec.io, dec.header)
            visual_object(dec.io, dec.header)
        elif first == VISUAL_OBJECT_START_CODE:
            dec.header.style = "vo"
            visual_object(dec.io, dec.header)
        elif config:
            raise InputError(
                "the FAP stream's decoder configuration is not a VOS / VO header",
                source=self.source,
                bit=0,
                path=["DecoderSpecificInfo"],
            )
        if dec.bits.remaining() >= 8:
            raise InputError(
                "bytes after the VOS / VO headers in the decoder configuration",
                source=self.source,
                bit=dec.bits.tell(),
                path=["DecoderSpecificInfo"],
            )

    @property
    def fps(self) -> Fraction | None:
        return self._dec.fps or self._fps

    def push(self, payload: bytes, index: int) -> FapTable:
        """Decode access unit ``index``; returns the frames it completes (possibly none).

        Raises:
            InputError: malformed data (bit offsets relative to this access unit).
        """
        return self.push_run(payload, index).table()

    def push_run(self, payload: bytes, index: int) -> FrameRun:
        """:meth:`push`, the frames as one frame and its count (a plane's frame and the frames it skips
        are the same frame): no table is built, so a long stream costs its planes' decoding only.

        Raises:
            InputError: malformed data (bit offsets relative to this access unit).
        """
        _, count, fps = self._plane(payload, index)
        rows = self._dec.rows
        self._last = next_row(self._last, rows.masks[-1], rows.state(-1), self.unsent, self.lr_copy, self.clamp_fap12)
        run = FrameRun(fps, *self._last, count, not self.clamp_fap12)
        rows.keep_last()
        return run

    def push_plane(self, payload: bytes, index: int) -> tuple[PlaneInfo, int, Fraction]:
        """Decode access unit ``index`` for its plane alone (a VTTS receiver codes its own table with the
        plane pattern): the plane, the frames it covers and the frame rate; no output frames are made.

        Raises:
            InputError: as :meth:`push_run`.
        """
        plane, count, fps = self._plane(payload, index)
        self._dec.rows.keep_last()
        if plane is None:  # next_plane() always records the plane it decodes: not reached
            raise InputError("an access unit without a plane", source=self.source, path=["fba_object_plane"])
        return plane, count, fps

    def _plane(self, payload: bytes, index: int) -> tuple[PlaneInfo | None, int, Fraction]:
        dec = self._dec
        self._bytes += len(payload)
        dec.max_frames = frame_limit(self._bytes, self._max_frames)
        dec.input_bytes = self._bytes
        data = self._carry + payload
        dec.bits = BitReader(data, f"{self.source} access unit {index}")
        dec.io = SyntaxReader(dec.bits, None)
        dec.bits.seek(self._carry_bit)
        if not self._started:
            code = dec.io.u("fba_object_start_code", 32)
            if code != FBA_OBJECT_START_CODE:
                raise dec.io.error(f"expected fba_object_start_code 0x000001BA, found 0x{code:08X}", bit=0)
            self._started = True
        plane_code = dec.io.next_bytealigned_code()
        if plane_code != FBA_OBJECT_PLANE_START_CODE:
            raise InputError(
                "an access unit must hold one plane behind its plane start code",
                source=dec.bits.source,
                bit=dec.bits.tell(),
                path=["fba_object_plane"],
            )
        dec.next_plane(True)
        plane = dec.infos[-1] if dec.infos else None
        dec.infos_dropped += len(dec.infos)  # memory stays flat however long the stream
        dec.infos.clear()
        pos = dec.bits.tell()
        if dec.bits.nbits - pos > 8:
            raise InputError(
                f"{(dec.bits.nbits - pos) // 8} byte(s) after the plane in one access unit",
                source=dec.bits.source,
                bit=pos,
                path=["fba_object_plane"],
            )
        self._carry, self._carry_bit = data[pos >> 3 :], pos & 7
        rate = self.fps
        if rate is None:
            raise InputError(
                "the FAP stream's first plane sends no frame rate",
                source=self.source,
                hint="give the frame rate (--fps)",
            )
        return plane, dec.rows.counts[-1], rate
