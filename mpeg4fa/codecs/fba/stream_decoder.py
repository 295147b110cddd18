"""The decoder of an FBA elementary stream, plane by plane (fba.md s1, s5-s8): :class:`StreamDecoder`.

The stream may start with a visual object sequence header (0x000001B0), a visual object header
(0x000001B5), or directly with the fba_object start code (0x000001BA, as Visage writes it).  Planes may or
may not carry plane start codes.  P planes go through the fast path (:mod:`.fast_planes`) unless
:data:`FAST_P_PLANES` is False; with ``resync`` a bad plane is skipped up to the next I plane with a start
code.  :mod:`.decoder` holds the public entry points.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import mpeg4fa.codecs.fba.core as _core  # a module reference: core.select() rebinds its functions

from ...bits import BitReader
from ...bits.syntax_io import ElementSink, ElementWindow
from ...errors import MAX_REPORTED_ERRORS, InputError, UnsupportedError
from ...face.tables import NUM_FAPS
from ...table.fap_table import NUM_FIELDS, FapTable, frame_limit, frame_limit_hint
from .constants import (
    FACE_ANIMATION_PROFILES,
    FBA_OBJECT_PLANE_START_CODE,
    FBA_OBJECT_START_CODE,
    LOW_LEVEL_FAPS,
    VISUAL_OBJECT_SEQUENCE_END_CODE,
    VISUAL_OBJECT_SEQUENCE_START_CODE,
    VISUAL_OBJECT_START_CODE,
)
from .fast_planes import FastPPlanes
from .layout import ReconstructionError, apply_levels, layout_for
from .params import LostRange, StreamParams
from .planes import PlaneInfo, PlaneRecords, Rows, Unsent, frames_from_planes, too_many_frames
from .quant import range_bounds
from .syntax import (
    CodingState,
    FbaPlane,
    StreamHeader,
    SyntaxReader,
    _high_level_lists,
    decode_ifap,
    fba_object_plane,
    next_start_code,
    visual_object,
    visual_object_sequence_start,
)
from .temporal import fps_from_fields, time_code_seconds

__all__ = ["FAST_I_PLANES", "FAST_P_PLANES", "DecodeResult", "StreamDecoder"]

_KNOWN_CODES = {
    VISUAL_OBJECT_SEQUENCE_END_CODE: "visual_object_sequence_end_code",
    VISUAL_OBJECT_SEQUENCE_START_CODE: "visual_object_sequence_start_code",
    VISUAL_OBJECT_START_CODE: "visual_object_start_code",
    FBA_OBJECT_START_CODE: "fba_object_start_code",
}


@dataclass(frozen=True)
class DecodeResult:
    """A decoded stream: the table and everything known about how it was coded."""

    table: FapTable
    params: StreamParams
    header: StreamHeader
    planes: PlaneRecords  # a sequence of PlaneInfo, equal to the tuple of them
    lost: tuple[LostRange, ...] = ()
    warnings: tuple[str, ...] = ()

    @property
    def frames_lost(self) -> int:
        return sum(r.num_frames for r in self.lost)


FAST_P_PLANES = True
"""Decode P planes through :meth:`~.fast_planes.FastPPlanes._fast_p_plane` (False: the generic syntax path,
the reference)."""
FAST_I_PLANES = True
"""Read an I plane's header and data up to its segments at once on the compiled core
(:meth:`StreamDecoder._fast_i_plane`; False: the generic syntax path, the reference)."""


class _Warnings(list[str]):
    """The decoder's warnings: the first MAX_REPORTED_ERRORS, then a count (a warning a plane can give, such as a
    time code off its frame time, would otherwise repeat for every plane: a line an input byte or more)."""

    def __init__(self) -> None:
        super().__init__()
        self.more = 0

    def append(self, text: str, /) -> None:
        if len(self) < MAX_REPORTED_ERRORS:
            super().append(text)
        else:
            self.more += 1

    def final(self) -> tuple[str, ...]:
        return (*self, f"... and {self.more:,} more warning(s)") if self.more else tuple(self)


class StreamDecoder(FastPPlanes):
    """The state of one stream's decoding: header, coding state, reconstructed values and per-plane rows."""

    def __init__(
        self,
        data: bytes,
        source: str,
        resync: bool,
        trace: ElementSink | None,
        max_frames: int | None = None,
    ) -> None:
        self.bits = BitReader(data, source)
        self.input_bytes = len(data)
        self.max_frames = frame_limit(len(data), max_frames)  # the stream's frame budget, or the cap given
        self.io = SyntaxReader(self.bits, trace)
        self.resync = resync
        self.header = StreamHeader()
        self.st = CodingState()
        self.recon = [0] * NUM_FIELDS
        self.rows = Rows()
        self.infos = PlaneRecords()
        self.infos_dropped = 0  # planes before infos[0] (a streaming decoder keeps no history)
        self.lost: list[LostRange] = []
        self.warnings = _Warnings()
        self.fps: Fraction | None = None
        self.next_frame = 0
        self.first_time_code: tuple[int, int] | None = None  # (frame, seconds)
        self.plane_times: Mapping[int, Fraction] = {}  # a container's: byte of a plane start code -> seconds
        self.partial_mask_type = 0  # the first fap_mask_type 1 or 2 seen
        self._fast_run: tuple[object, list[list[Any]], list[list[int]]] | None = None  # see _fast_tables

    # -- stream level -----------------------------------------------------------------------------------
    def run(self) -> None:
        """(14496-2 §6.2.2 VisualObjectSequence() / VisualObject() / §6.2.10 fba_object())"""
        bits, io = self.bits, self.io
        first = bits.peek_u(32)
        if first == VISUAL_OBJECT_SEQUENCE_START_CODE:
            self.header.style = "vos"
            visual_object_sequence_start(io, self.header)
            plc = self.header.profile_and_level_indication
            if plc not in FACE_ANIMATION_PROFILES:
                self.warnings.append(f"profile_and_level_indication 0x{plc:02X} is not a face animation profile")
            visual_object(io, self.header)
        elif first == VISUAL_OBJECT_START_CODE:
            self.header.style = "vo"
            visual_object(io, self.header)
        elif first == FBA_OBJECT_START_CODE:
            self.header.style = "none"
        else:
            shown = "fewer than 32 bits" if first is None else f"0x{first:08X}"
            raise InputError(
                f"not an FBA elementary stream: expected a start code 0x000001B0, 0x000001B5 or 0x000001BA, "
                f"found {shown}",
                source=bits.source,
                bit=0,
                path=["visual_object_sequence"],
            )
        io.path.append("fba_object")
        code = io.u("fba_object_start_code", 32)
        if code != FBA_OBJECT_START_CODE:
            raise io.error(f"expected fba_object_start_code 0x000001BA, found 0x{code:08X}", bit=bits.tell() - 32)
        self._planes()
        io.path.pop()

    def _planes(self) -> None:
        bits, io = self.bits, self.io
        while True:
            boundary = bits.tell()
            if isinstance(io.trace, ElementWindow) and io.trace.full:  # the rest decodes untraced (fast)
                io.trace.stop(boundary)
                io.trace = None
            code = io.next_bytealigned_code()
            if code is not None and code != FBA_OBJECT_PLANE_START_CODE:
                try:
                    self._end(code)
                    return
                except UnsupportedError:
                    raise
                except InputError as e:  # a start code no stream has here: damage, with --resync
                    if not (self.resync and self.infos):
                        raise
                    if not self._resynchronise(boundary, e):
                        return
                    continue
            rest = bits.remaining()
            cut = self._cut_start_code() if code is None else 0
            if cut:
                self.warnings.append(
                    f"the stream ends inside a start code ({cut} of its 4 bytes, after next_start_code() stuffing): "
                    "the end code, or the next plane's start code, cut short"
                )
                return
            if code is None and rest <= 8:
                # Zero padding or next_start_code() stuffing, and no end code: no plane fits in there.
                # (Anything else is tried as a plane: a P plane can be 6 bits long.)
                value = bits.peek_u(rest)
                if value == 0 or (rest and value == (1 << (rest - 1)) - 1):
                    self.warnings.append("the stream ends without visual_object_sequence_end_code")
                    return
            try:
                seen = code == FBA_OBJECT_PLANE_START_CODE
                if not (FAST_P_PLANES and self._compiled_p_run(seen)):  # a run of P planes in one call
                    self.next_plane(seen)
            except UnsupportedError as e:
                # Past the first plane, a mask that reads "body animation" is as likely damage as a body
                # stream: with --resync it is lost data like any other.
                if not (self.resync and self.infos):
                    raise
                if not self._resynchronise(boundary, e):
                    return
            except InputError as e:
                if not self.resync:
                    raise
                if not self._resynchronise(boundary, e):
                    return

    def _cut_start_code(self) -> int:
        """How many bytes of a start code prefix (00, 00 00, 00 00 01) end the stream here after
        next_start_code() stuffing (a 0, then 1s to the byte boundary), or 0.  No plane reads so: its
        fba_object_mask cannot be 00, and the encoder never lets a plane emulate 00 00 01."""
        bits = self.bits
        stuffing = 8 - bits.tell() % 8
        rest = bits.remaining()
        if not stuffing + 8 <= rest <= stuffing + 24 or (rest - stuffing) % 8:
            return 0
        value = bits.peek_u(rest)
        if value is None or value >> (rest - stuffing) != (1 << (stuffing - 1)) - 1:
            return 0
        count = (rest - stuffing) // 8
        tail = (value & ((1 << (rest - stuffing)) - 1)).to_bytes(count, "big")
        return count if tail == b"\x00\x00\x01"[:count] else 0

    def next_plane(self, start_code_seen: bool) -> None:
        """Decode the plane at the current position (the caller has looked for its start code)."""
        if FAST_P_PLANES and self._fast_p_plane(start_code_seen):
            return
        left = max(self.max_frames - self.next_frame - 1, 0)  # the plane's own frame, then its skips
        if not (FAST_I_PLANES and self._fast_i_plane(start_code_seen, left)):
            index = self.infos_dropped + len(self.infos)
            self._plane(FbaPlane(index=index, start_code_seen=start_code_seen, skip_limit=left))

    def _plane(self, plane: FbaPlane) -> None:
        io = self.io
        depth = len(io.path)
        try:
            try:
                fba_object_plane(io, self.st, plane)
            except InputError as e:
                if e.path[-1:] == ("number_of_frames_to_skip",):  # past plane.skip_limit: say where it comes from
                    e.hint = frame_limit_hint(self.max_frames, self.input_bytes)
                raise
            self._apply(plane)
        finally:
            del io.path[depth:]
        self._accept(plane)

    def _fast_i_plane(self, start_code_seen: bool, skip_limit: int) -> bool:
        """An I plane whose header and data up to the segments the compiled core reads at once
        (``_fbacore.i_plane_head``); False (nothing read) where it does not: the pure core, a trace, or anything
        the reference path must read (an error there, DCT coding).  The rest is the reference's: begin_intra,
        decode_ifap (its errors with the reference's paths), the levels applied, the plane recorded."""
        head, bits, io, st = _core.i_plane_head, self.bits, self.io, self.st
        if head is None or io.trace is not None or io.segments is not None:
            return False
        start = bits.tell()
        got = head(bits.data, bits.nbits, start, start_code_seen, skip_limit)
        if got is None:
            return False
        if _core.i_plane_body is not None and self._compiled_i_plane(start, got):
            return True
        index = self.infos_dropped + len(self.infos)
        plane = FbaPlane(index=index, skip_limit=skip_limit, bit=start, start_code_seen=start_code_seen)
        (
            end,
            plane.has_start_code,
            plane.fba_object_mask,
            plane.is_frame_rate,
            plane.frame_rate,
            plane.seconds,
            plane.frequency_offset,
            plane.is_time_code,
            plane.time_code_hours,
            plane.time_code_minutes,
            plane.time_code_seconds,
            plane.skip_frames,
            plane.number_of_frames_to_skip,
            plane.fap_quant,
            mask_types,
            mask,
            plane.suggested_gender,
            plane.coding_type,
            plane.is_i_new_max,
            plane.is_i_new_min,
            plane.is_p_new_max,
            plane.is_p_new_min,
            codes,
        ) = got
        plane.fap_mask_type = list(mask_types)
        plane.fap_mask = fap_mask = list(map(bool, mask))
        masked = [n for n in LOW_LEVEL_FAPS if fap_mask[n - 1]]
        for slot, (flag, table, _) in enumerate(plane.new_ranges()):
            if flag:
                base = slot * NUM_FAPS - 1
                table.update({n: codes[base + n] for n in masked})
        bits.seek(end)
        depth = len(io.path)
        io.path += [f"fba_object_plane[{index}]", "fba_object_plane_data"]
        try:
            st.begin_intra(plane)
            decode_ifap(io, st, plane)
            plane.end = bits.tell()
            del io.path[depth:]
            self._apply(plane)
        finally:
            del io.path[depth:]
        self._accept(plane)
        return True

    def _compiled_i_plane(self, start: int, head: tuple[Any, ...]) -> bool:
        """The rest of an I plane whose header ``_fbacore.i_plane_head`` read (``head``), by the compiled core:
        begin_intra, decode_ifap and the levels applied in one call (``_fbacore.i_plane_body``), then the plane
        recorded.  False, with nothing changed, where the reference path must read the plane (an error in
        its segments, which it raises with its own path)."""
        st, bits = self.st, self.bits
        end, seen, _, is_rate, frame_rate, seconds, offset, is_time_code, hours, minutes, tc_seconds = head[:11]
        skip, fap_quant, mask_types, mask, flags, codes = head[12], head[13], head[14], head[15], head[18:22], head[22]
        layout = layout_for(mask, fap_quant)
        high, low = layout.p_tables
        done = _core.i_plane_body(  # type: ignore[misc]  # the caller checked that the compiled core is in use
            bits.data,
            bits.nbits,
            end,
            codes,
            sum(bool(flag) << k for k, flag in enumerate(flags)),
            st.codes,
            layout.i_table,
            range_bounds(fap_quant),
            _high_level_lists(fap_quant),
            self.recon,
            high,
            low,
        )
        if done is None:
            return False
        end, i_max, i_min, p_max, p_min, i_sizes, low_models, high_models, p_high, p_low = done
        st.set_intra(layout, i_max, i_min, p_max, p_min, i_sizes, low_models, high_models)
        self._compiled_tables = (st.low_p_min, p_high, p_low)  # what _compiled_tables_for would make
        bits.seek(end)
        index = self.infos_dropped + len(self.infos)
        time_code = self._intra_header(
            index,
            start,
            mask_types,
            (frame_rate, seconds, offset) if is_rate else None,
            (hours, minutes, tc_seconds) if is_time_code else None,
        )
        self._record(index, start, end, True, fap_quant, skip, bool(seen), time_code)
        return True

    def _apply(self, plane: FbaPlane) -> None:
        """The plane's levels applied to the state (layout.apply_levels); a value out of its range is an
        InputError at the plane."""
        try:
            apply_levels(
                self.st.layout,
                plane.is_intra,
                plane.viseme,
                plane.expression,
                (plane.viseme_def, plane.init_face, plane.expression_def),
                plane.faps,
                self.recon,
            )
        except ReconstructionError as e:
            raise InputError(
                f"{e} (frame {self.next_frame})",
                source=self.bits.source,
                bit=plane.bit,
                path=[*self.io.path, f"fba_object_plane[{plane.index}]"],
            ) from None

    def _accept(self, plane: FbaPlane) -> None:
        time_code = None
        if plane.is_intra:
            time_code = self._intra_header(
                plane.index,
                plane.bit,
                plane.fap_mask_type,
                (plane.frame_rate, plane.seconds, plane.frequency_offset) if plane.is_frame_rate else None,
                (plane.time_code_hours, plane.time_code_minutes, plane.time_code_seconds)
                if plane.is_time_code
                else None,
            )
        self._record(
            plane.index,
            plane.bit,
            plane.end,
            plane.is_intra,
            plane.fap_quant,
            plane.number_of_frames_to_skip,
            plane.has_start_code,
            time_code,
        )

    def _intra_header(
        self,
        index: int,
        bit: int,
        mask_types: Sequence[int],
        rate: tuple[int, int, int] | None,
        time_code: tuple[int, int, int] | None,
    ) -> tuple[int, int, int] | None:
        """What an I plane's header tells the stream (the first partial mask type, the frame rate, the time
        code against the frame time); returns the time code."""
        if not self.partial_mask_type:
            self.partial_mask_type = next((t for t in mask_types if t in (1, 2)), 0)
        if rate is not None:
            fps = fps_from_fields(*rate)
            if self.fps is None:
                self.fps = fps
            elif fps is not self.fps and fps != self.fps:  # a rate sent again: the cached object
                raise UnsupportedError(
                    f"the frame rate changes from {self.fps} to {fps} fps at plane {index}: "
                    f"a decoded table has one frame rate",
                    source=self.bits.source,
                    bit=bit,
                    path=["fba_object", f"fba_object_plane[{index}]", "decode_frame_rate"],
                )
        if time_code is not None:
            seconds = time_code_seconds(time_code)
            if self.first_time_code is None:
                self.first_time_code = (self.next_frame, seconds)
            elif self.fps is not None:
                f0, s0 = self.first_time_code
                expected = (self.next_frame - f0) / self.fps
                if abs(seconds - s0 - expected) >= 1:
                    self.warnings.append(
                        f"plane {index}: time code {seconds - s0} s after the first disagrees "
                        f"with its frame time {float(expected):.3f} s"
                    )
        return time_code

    def _record(
        self,
        index: int,
        bit: int,
        end: int,
        is_intra: bool,
        fap_quant: int,
        skip: int,
        has_start_code: bool,
        time_code: tuple[int, int, int] | None,
    ) -> None:
        """The plane counted (its frame and the frames it skips), its state row and its record kept."""
        frame = self.next_frame
        self.next_frame = frame + skip + 1
        if self.next_frame > self.max_frames:
            raise too_many_frames(self.bits.source, bit, index, self.max_frames, self.input_bytes)
        self.rows.add(frame, skip + 1, self.st.mask, self.recon)
        self.infos.append(PlaneInfo(index, frame, bit, end, is_intra, fap_quant, skip, has_start_code, time_code))

    def _end(self, code: int) -> None:
        io = self.io
        next_start_code(io)
        got = io.u(_KNOWN_CODES.get(code, "start_code"), 32)
        if got == VISUAL_OBJECT_SEQUENCE_END_CODE:
            rest = self.bits.data[(self.bits.tell() + 7) >> 3 :]
            if rest.strip(b"\x00"):
                self.warnings.append(f"{len(rest)} byte(s) after visual_object_sequence_end_code ignored")
            return
        if got in _KNOWN_CODES:
            raise io.error(
                f"{_KNOWN_CODES[got]} 0x{got:08X} after an fba_object: one FBA object per stream is supported",
                bit=self.bits.tell() - 32,
                cls=UnsupportedError,
            )
        raise io.error(f"unexpected start code 0x{got:08X} inside an fba_object", bit=self.bits.tell() - 32)

    # -- resynchronisation ---------------------------------------------------------------------------------
    def _resynchronise(self, boundary: int, error: InputError) -> bool:
        """Continue at the next I plane with a start code after ``boundary``; False when there is none.

        The planes in between are lost.  Their number is a lower bound: one for the failed plane plus one
        per plane start code passed; a time code on the resynchronising plane can raise it.
        """
        bits = self.bits
        data = bits.data
        search = (boundary >> 3) + 1
        own = self._own_start_code(boundary)
        passed = 0  # undecodable planes with a start code, after the failed one
        first_lost = self.next_frame
        while True:
            index = data.find(b"\x00\x00\x01", search)
            if index < 0 or index + 4 > len(data):
                self._lose(first_lost, passed + 1, boundary, bits.nbits, error, None)
                self.warnings.append(f"no resynchronisation point after bit {boundary}: decoding stopped")
                return False
            code = data[index + 3]
            pos = index * 8
            search = index + 1
            if code == VISUAL_OBJECT_SEQUENCE_END_CODE & 0xFF:
                self._lose(first_lost, passed + 1, boundary, pos, error, None)
                self.warnings.append(f"no resynchronisation point between bit {boundary} and the end code")
                bits.seek(pos + 32)
                return False
            if code != FBA_OBJECT_PLANE_START_CODE & 0xFF:
                continue  # an emulated or foreign start code: keep looking
            if pos == own:
                continue  # the failed plane's own start code
            saved_st, saved_recon = self.st, list(self.recon)
            self.st = CodingState()
            self.next_frame = first_lost + passed + 1
            try:
                if bits.peek_u(1, pos + 32) != 1:  # only an I plane decodes without the lost state
                    raise InputError("not an I plane", bit=pos)
                bits.seek(pos)
                left = max(self.max_frames - self.next_frame - 1, 0)
                self._plane(FbaPlane(index=len(self.infos), at_start_code=True, skip_limit=left))
            except InputError:  # UnsupportedError included: a damaged candidate
                self.st, self.recon = saved_st, saved_recon
                passed += 1
                continue
            info = self.infos[-1]
            lost = self._lose(first_lost, passed + 1, boundary, pos, error, info.time_code, self._timed_frame(index))
            if first_lost + lost != info.frame:
                self._move_last_plane(first_lost + lost)
            self._fill_loss(first_lost, lost)
            return True

    def _own_start_code(self, boundary: int) -> int | None:
        aligned = boundary + 8 - (boundary & 7)
        return aligned if self.bits.peek_u(32, aligned) == FBA_OBJECT_PLANE_START_CODE else None

    def _timed_frame(self, byte: int) -> int | None:
        """The frame of the plane whose start code is at ``byte``, by the container's time stamps."""
        seconds = self.plane_times.get(byte)
        if seconds is None or self.fps is None:
            return None
        return math.floor(seconds * self.fps + Fraction(1, 2))

    def _lose(
        self,
        first: int,
        planes: int,
        start: int,
        end: int,
        error: InputError,
        time_code: tuple[int, int, int] | None,
        timed: int | None = None,
    ) -> int:
        count = max(planes, 1)
        if timed is not None:  # the container's time stamp of the plane that resynchronised: the lost span
            by_stamp = timed - first
            if by_stamp < count or by_stamp > count + 4 * (end - start):  # as for time codes, below
                self.warnings.append(
                    f"the container's time stamp after bit {start} implies {by_stamp} lost frames, which "
                    f"{end - start} lost bits cannot code: ignored"
                )
            else:
                self.lost.append(LostRange(first, by_stamp, True, start, end, str(error)))
                return by_stamp
        if time_code is not None and self.first_time_code is not None and self.fps is not None:
            f0, s0 = self.first_time_code
            by_time = f0 + math.ceil((time_code_seconds(time_code) - s0) * self.fps) - first
            # The time code is data too: trust it only as far as the lost bits could code that many frames
            # (a skip count costs 4 bits per 15 frames, a plane at least 6 bits), so that a damaged one
            # cannot make a few bytes decode to hours of frames.
            if by_time > count + 4 * (end - start):
                self.warnings.append(
                    f"time code {time_code} after bit {start} implies {by_time} lost frames, "
                    f"more than {end - start} lost bits can code: ignored"
                )
            else:
                count = max(count, by_time)
        self.lost.append(LostRange(first, count, False, start, end, str(error)))
        return count

    def _move_last_plane(self, frame: int) -> None:
        info = self.infos[-1]
        self.infos.replace_last(info._replace(frame=frame))
        self.rows.frames[-1] = frame
        self.next_frame = frame + info.skip + 1
        if self.next_frame > self.max_frames:
            raise too_many_frames(self.bits.source, info.bit, info.plane, self.max_frames, self.input_bytes)

    def _fill_loss(self, first: int, count: int) -> None:
        """Lost frames repeat the last good frame (or are empty before any)."""
        if count <= 0:
            return
        position = len(self.rows.frames) - 1  # the resynchronised plane
        if position == 0:
            self.rows.frames.insert(0, first)
            self.rows.counts.insert(0, count)
            self.rows.masks.insert(0, (False,) * NUM_FAPS)
            self.rows.values[0:0] = bytes(8 * NUM_FIELDS)
        else:
            self.rows.counts[position - 1] += count

    # -- results -------------------------------------------------------------------------------------------
    def result(self, fps: Fraction | None, unsent: Unsent, lr_copy: bool, clamp_fap12: bool = True) -> DecodeResult:
        rate = self.fps or fps
        if rate is None:
            if not self.infos:
                rate = Fraction(25)
                self.warnings.append("the stream has no planes; 25 fps assumed")
            else:
                raise InputError(
                    "the stream never sends a frame rate",
                    source=self.bits.source,
                    hint="give the frame rate (--fps)",
                )
        num_frames = self.next_frame
        table = frames_from_planes(rate, self.rows, num_frames, unsent, lr_copy, clamp_fap12)
        infos = self.infos
        params = (
            StreamParams(
                fps=rate,
                num_frames=num_frames,
                plane_frames=infos.column("frame"),
                intra=infos.column("is_intra"),
                fap_quant=infos.column("fap_quant"),
                header=self.header.style,  # type: ignore[arg-type]
                plane_start_codes=infos.column("has_start_code"),
                time_codes=infos.has_time_codes(),
                profile_and_level_indication=self.header.profile_and_level_indication,
                partial_mask_type=self.partial_mask_type or 1,
            )
            if not self.lost or _valid_pattern(self.infos)
            else _loose_params(rate, num_frames, self)
        )
        return DecodeResult(table, params, self.header, self.infos.copy(), tuple(self.lost), self.warnings.final())


def _valid_pattern(infos: Sequence[PlaneInfo]) -> bool:
    return bool(infos) and infos[0].frame == 0 and infos[0].is_intra


def _loose_params(rate: Fraction, num_frames: int, dec: StreamDecoder) -> StreamParams:
    # After a loss at the very start the first plane is not at frame 0: report the surviving planes only.
    return StreamParams(rate, num_frames, (), (), (), header=dec.header.style)  # type: ignore[arg-type]
