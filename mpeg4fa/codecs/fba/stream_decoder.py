"""FBA elementary stream -> FapTable (fba.md s1, s5-s8).

The stream may start with a visual object sequence header (0x000001B0), a visual object header
(0x000001B5), or directly with the fba_object start code (0x000001BA, as Visage writes it).  Planes may or
may not carry plane start codes.  The decoded table has one row per frame: plane ``i`` codes frame
``plane_frames[i]``, and the frames it skips repeat it.

FAPs not sent in a frame (fba.md s8): ``unsent="hold"`` (the default) keeps the last value of every FAP sent
before, as a player's state does; ``"drop"`` gives exactly the FAPs each plane sends (what an encoder's
input must equal for a lossless round trip).  ``lr_copy=True`` first gives an unsent FAP the value of its
sent left/right partner ([VF] interpolateLR).
"""

from __future__ import annotations

import math
from array import array
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Literal, NamedTuple, NoReturn

import numpy as np

from ...bits import BitReader
from ...errors import InputError, UnsupportedError, UsageError
from ...face.tables import LR_PAIRS, NUM_FAPS
from ...table.fap_table import MAX_FRAMES, NUM_FIELDS, FapTable, field_slice
from .arith import decode_segment
from .constants import (
    FACE_ANIMATION_PROFILES,
    FAP_PARAMSET_MASK,
    FBA_OBJECT_PLANE_START_CODE,
    FBA_OBJECT_START_CODE,
    VISUAL_OBJECT_SEQUENCE_END_CODE,
    VISUAL_OBJECT_SEQUENCE_START_CODE,
    VISUAL_OBJECT_START_CODE,
)
from .layout import INT32, ReconstructionError, apply_levels
from .params import LostRange, StreamParams
from .syntax import (
    CodingState,
    FbaPlane,
    StreamHeader,
    SyntaxElement,
    SyntaxReader,
    fba_object_plane,
    next_start_code,
    visual_object,
    visual_object_sequence_start,
)
from .temporal import fps_from_fields, time_code_seconds

__all__ = [
    "DecodeResult",
    "PlaneInfo",
    "Unsent",
    "decode",
    "decode_table",
    "frames_from_planes",
    "reconstruct",
]

Unsent = Literal["hold", "drop"]
_FIELD_FAP = np.array([1] * 4 + [2] * 6 + list(range(3, NUM_FAPS + 1)))
_CLAMPED = (2, 5, 7)  # viseme_blend, expression_intensity1/2: dequantised levels may pass 0..63
_KNOWN_CODES = {
    VISUAL_OBJECT_SEQUENCE_END_CODE: "visual_object_sequence_end_code",
    VISUAL_OBJECT_SEQUENCE_START_CODE: "visual_object_sequence_start_code",
    VISUAL_OBJECT_START_CODE: "visual_object_start_code",
    FBA_OBJECT_START_CODE: "fba_object_start_code",
}


class PlaneInfo(NamedTuple):
    """One decoded plane: where it is, what it codes (a NamedTuple: one is made per frame)."""

    plane: int  # its number in the stream
    frame: int
    bit: int
    end: int
    is_intra: bool
    fap_quant: int
    skip: int
    has_start_code: bool
    time_code: tuple[int, int, int] | None


@dataclass(frozen=True)
class DecodeResult:
    """A decoded stream: the table and everything known about how it was coded."""

    table: FapTable
    params: StreamParams
    header: StreamHeader
    planes: tuple[PlaneInfo, ...]
    lost: tuple[LostRange, ...] = ()
    warnings: tuple[str, ...] = ()

    @property
    def frames_lost(self) -> int:
        return sum(r.num_frames for r in self.lost)


@dataclass(slots=True)
class _Rows:
    """Per plane: its frame, the frames it covers, the FAPs it sends and the state after it.

    The states are one flat int64 array, NUM_FIELDS values a plane, rather than a list per plane: a long
    stream then holds 8 bytes a value instead of a list and an int object each, which kept the decoder's
    time per plane growing with the stream's length (bench: "10x input").
    """

    frames: list[int] = field(default_factory=list)
    counts: list[int] = field(default_factory=list)
    masks: list[tuple[bool, ...]] = field(default_factory=list)
    values: array[int] = field(default_factory=lambda: array("q"))

    def add(self, frame: int, count: int, mask: tuple[bool, ...], state: list[int]) -> None:
        self.frames.append(frame)
        self.counts.append(count)
        self.masks.append(mask)
        self.values.fromlist(state)  # twice as fast as extend()

    def state(self, index: int) -> list[int]:
        """The decoder state after plane ``index`` (negative counts from the end)."""
        start = (index % len(self.frames)) * NUM_FIELDS
        return self.values[start : start + NUM_FIELDS].tolist()

    def keep_last(self) -> None:
        """Forget every plane but the last (streaming: memory stays flat)."""
        del self.frames[:-1], self.counts[:-1], self.masks[:-1], self.values[:-NUM_FIELDS]


def _stack_masks(masks: list[tuple[bool, ...]]) -> np.ndarray:
    """np.array(masks, bool), converting each distinct tuple object once (a run of planes shares one)."""
    first: dict[int, int] = {}
    distinct: list[tuple[bool, ...]] = []
    index = []
    for m in masks:
        j = first.get(id(m))
        if j is None:
            j = first[id(m)] = len(distinct)
            distinct.append(m)
        index.append(j)
    if not distinct:
        return np.zeros((0, NUM_FAPS), bool)
    return np.array(distinct, dtype=bool)[index]


def frames_from_planes(fps: Fraction, rows: _Rows, num_frames: int, unsent: Unsent, lr_copy: bool) -> FapTable:
    """Expand per-plane states to the frame grid, applying the unsent-FAP policy."""
    if unsent not in ("hold", "drop"):
        raise UsageError(f"unsent must be 'hold' or 'drop', got {unsent!r}")
    if not rows.values:
        return FapTable.empty(fps, num_frames)
    vals = np.frombuffer(rows.values, dtype=np.int64).reshape(-1, NUM_FIELDS).copy()
    sent = _stack_masks(rows.masks)
    vals[:, _CLAMPED] = np.clip(vals[:, _CLAMPED], 0, 63)
    if lr_copy:
        got = sent.copy()
        for left, right in LR_PAIRS:
            lc, rc = field_slice(left).start, field_slice(right).start
            to_right = sent[:, left - 1] & ~sent[:, right - 1]
            to_left = sent[:, right - 1] & ~sent[:, left - 1]
            vals[to_right, rc] = vals[to_right, lc]
            vals[to_left, lc] = vals[to_left, rc]
            got[:, right - 1] |= to_right
            got[:, left - 1] |= to_left
        sent = got
    if unsent == "hold":
        # Forward-fill each column from the last plane that sent (or copied) it.
        cols = sent[:, _FIELD_FAP - 1]
        index = np.where(cols, np.arange(len(vals))[:, None], -1)
        index = np.maximum.accumulate(index, axis=0)
        held = index >= 0
        vals = np.where(held, vals[np.maximum(index, 0), np.arange(NUM_FIELDS)[None, :]], 0)
        sent = np.logical_or.accumulate(sent, axis=0)
    counts = np.array(rows.counts)
    return FapTable(fps, np.repeat(sent, counts, axis=0), np.repeat(vals.astype(np.int32), counts, axis=0))


FAST_P_PLANES = True
"""Decode P planes through :meth:`_Decoder._fast_p_plane` (False: the generic syntax path, the reference)."""


class _EndOfPlane(Exception):
    """A 1-bit field of a P plane lies past the end of the data (the fast path's signal)."""


def _peek(data: bytes, pos: int, count: int) -> int:
    """``count`` bits from bit ``pos`` (which the caller has checked are there)."""
    last = (pos + count + 7) >> 3
    return (int.from_bytes(data[pos >> 3 : last], "big") >> ((last << 3) - pos - count)) & ((1 << count) - 1)


class _Decoder:
    def __init__(self, data: bytes, source: str, resync: bool, trace: list[SyntaxElement] | None) -> None:
        self.bits = BitReader(data, source)
        self.io = SyntaxReader(self.bits, trace)
        self.resync = resync
        self.header = StreamHeader()
        self.st = CodingState()
        self.recon = [0] * NUM_FIELDS
        self.rows = _Rows()
        self.infos: list[PlaneInfo] = []
        self.infos_dropped = 0  # planes before infos[0] (a streaming decoder keeps no history)
        self.lost: list[LostRange] = []
        self.warnings: list[str] = []
        self.fps: Fraction | None = None
        self.next_frame = 0
        self.first_time_code: tuple[int, int] | None = None  # (frame, seconds)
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
            code = io.next_bytealigned_code()
            if code is not None and code != FBA_OBJECT_PLANE_START_CODE:
                self._end(code)
                return
            rest = bits.remaining()
            if code is None and rest <= 8:
                # Zero padding or next_start_code() stuffing, and no end code: no plane fits in there.
                # (Anything else is tried as a plane: a P plane can be 6 bits long.)
                value = bits.peek_u(rest)
                if value == 0 or (rest and value == (1 << (rest - 1)) - 1):
                    self.warnings.append("the stream ends without visual_object_sequence_end_code")
                    return
            try:
                self._next_plane(code == FBA_OBJECT_PLANE_START_CODE)
            except UnsupportedError:
                raise
            except InputError as e:
                if not self.resync:
                    raise
                if not self._resynchronise(boundary, e):
                    return

    def _next_plane(self, start_code_seen: bool) -> None:
        """Decode the plane at the current position (the caller has looked for its start code)."""
        if not (FAST_P_PLANES and self._fast_p_plane(start_code_seen)):
            self._plane(FbaPlane(index=self.infos_dropped + len(self.infos), start_code_seen=start_code_seen))

    def _fast_p_plane(self, start_code_seen: bool) -> bool:
        """A P plane, decoded without the generic syntax machinery; False (nothing read) if it is not one.

        The same steps as :meth:`_plane` for a P plane, in the same order, with the same results and errors:
        the header is parsed first and anything unusual in it (an I plane, a BAP or reserved mask, bad
        stuffing, too few bits) hands the plane to the reference path before any state has changed; errors
        in the segments and after them are raised with the reference's messages, bit offsets and paths.
        """
        st, bits, io = self.st, self.bits, self.io
        if io.trace is not None or not st.intra_seen:
            return False
        data, nbits = bits.data, bits.nbits
        start = pos = bits.tell()
        if start_code_seen:
            count = 8 - (pos & 7)
            if pos + count + 36 > nbits or _peek(data, pos, count) != (1 << (count - 1)) - 1:
                return False
            pos += count + 32  # the start code itself was seen by the caller, as in the reference
        elif pos + 4 > nbits:
            return False
        head = _peek(data, pos, 4)  # is_intra, fba_object_mask (2), skip_frames
        if head & 0b1110 != FAP_PARAMSET_MASK << 1:
            return False
        pos += 4
        skip = 0
        if head & 1:
            while True:
                if pos + 4 > nbits:
                    return False
                chunk = _peek(data, pos, 4)
                pos += 4
                skip += chunk
                if chunk != 15:
                    break
                if skip > MAX_FRAMES:
                    return False
        index = self.infos_dropped + len(self.infos)
        layout = st.layout
        recon = self.recon
        run = self._fast_run
        if run is None or run[0] is not st.low_p_min:
            run = self._fast_tables()
        vis: list[int] = []  # the viseme and expression symbols
        expr: list[int] = []
        viseme_def = init_face = expression_def = 0
        segment: tuple[str, str] | None = None  # where an error happens: (structure, element) in the reference
        at = pos
        try:
            if layout.viseme_cols:
                segment = ("decode_viseme", "viseme_segment")
                vis, pos = decode_segment(data, nbits, pos, st.viseme_p[0])
                segment, at = ("decode_viseme", "viseme_def"), pos
                if pos >= nbits:
                    raise _EndOfPlane
                viseme_def = (data[pos >> 3] >> (7 - (pos & 7))) & 1
                pos += 1
            if layout.expression_cols:
                segment, at = ("decode_expression", "expression_segment"), pos
                expr, pos = decode_segment(data, nbits, pos, st.expression_p[0])
                segment, at = ("decode_expression", "init_face"), pos
                if pos + 2 > nbits:
                    if pos < nbits:
                        at = pos + 1
                        segment = ("decode_expression", "expression_def")
                    raise _EndOfPlane
                pair = _peek(data, pos, 2)
                init_face, expression_def = pair >> 1, pair & 1
                pos += 2
            segment, at = None, pos
            got, pos = decode_segment(data, nbits, pos, st.low_p_models)
        except (InputError, _EndOfPlane) as e:
            self._fast_error(e, index, segment, at)
        bits.seek(pos)
        # apply_levels for a P plane, inlined for the common case (every check passes); else the reference.
        ok = True
        high = [recon[col] + s * mult + base for (col, mult, base, _), s in zip(run[1], vis + expr)]
        for (_, _, _, bounds), value in zip(run[1], high):
            if bounds is not None and not bounds[0] <= value <= bounds[1]:
                ok = False
        low = [recon[col] + s * mult + base for (col, mult, base), s in zip(run[2], got)]
        if low and (min(low) < INT32[0] or max(low) > INT32[1]):
            ok = False
        if ok:
            for (col, _, _, _), value in zip(run[1], high):
                recon[col] = value
            if layout.viseme_cols:
                recon[3] = viseme_def
            if layout.expression_cols:
                recon[8] = init_face
                recon[9] = expression_def
            for col, value in zip(layout.low_cols, low):
                recon[col] = value
        else:
            vis = [s + m for s, m in zip(vis, st.viseme_p[1])]
            expr = [s + m for s, m in zip(expr, st.expression_p[1])]
            levels = [s + m for s, m in zip(got, st.low_p_min)]
            try:
                apply_levels(layout, False, vis, expr, (viseme_def, init_face, expression_def), levels, recon)
            except ReconstructionError as e:
                raise InputError(
                    f"{e} (frame {self.next_frame})",
                    source=bits.source,
                    bit=start,
                    path=[*io.path, f"fba_object_plane[{index}]"],
                ) from None
        frame = self.next_frame
        self.next_frame = frame + skip + 1
        if self.next_frame > MAX_FRAMES:
            raise InputError(
                f"the stream codes more than {MAX_FRAMES} frames",
                source=bits.source,
                bit=start,
                path=["fba_object", f"fba_object_plane[{index}]"],
            )
        self.rows.add(frame, skip + 1, layout.mask, recon)
        self.infos.append(PlaneInfo(index, frame, start, pos, False, layout.fap_quant, skip, start_code_seen, None))
        return True

    def _fast_tables(self) -> tuple[object, list[list[Any]], list[list[int]]]:
        """Per run of P planes: (column, multiplier, level offset x multiplier[, select bounds]) per symbol.

        A symbol s of a column with range minimum m and step k reconstructs to recon + (s + m) k; keyed on
        the CodingState's P minima, which every I plane replaces.
        """
        st = self.st
        layout = st.layout
        mins = [*st.viseme_p[1], *st.expression_p[1]] if layout.viseme_cols else list(st.expression_p[1])
        # Lists, not tuples: tuples of a few items are kept on Python's free lists when released, which a
        # long stream would fill at every I plane.
        high = [[col, mult, m * mult, bounds] for (col, mult, bounds), m in zip(layout.p_high, mins)]
        low = [[col, mult, m * mult] for col, mult, m in zip(layout.low_cols, layout.low_mults, st.low_p_min)]
        self._fast_run = (st.low_p_min, high, low)
        return self._fast_run

    def _fast_error(self, error: Exception, index: int, where: tuple[str, str] | None, at: int) -> NoReturn:
        """Raise what the reference syntax raises for an error of the fast P-plane path at bit ``at``."""
        io = self.io
        depth = len(io.path)
        io.path += [f"fba_object_plane[{index}]", "fba_object_plane_data", "decode_pfap"]
        if where is not None:
            io.path.append(where[0])
        name = "fap_segment" if where is None else where[1]
        self.bits.seek(at)
        try:
            if isinstance(error, InputError):
                raise io.error(error.message, bit=error.bit, name=name, cls=type(error)) from None
            io.u(name, 1)  # past the end: the reference's EndOfStream
            raise AssertionError("unreachable: a bit past the end was read")
        finally:
            del io.path[depth:]

    def _plane(self, plane: FbaPlane) -> None:
        io = self.io
        depth = len(io.path)
        try:
            fba_object_plane(io, self.st, plane)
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
                    path=[*io.path, f"fba_object_plane[{plane.index}]"],
                ) from None
        finally:
            del io.path[depth:]
        self._accept(plane)

    def _accept(self, plane: FbaPlane) -> None:
        time_code = None
        if plane.is_intra:
            if not self.partial_mask_type:
                self.partial_mask_type = next((t for t in plane.fap_mask_type if t in (1, 2)), 0)
            if plane.is_frame_rate:
                rate = fps_from_fields(plane.frame_rate, plane.seconds, plane.frequency_offset)
                if self.fps is None:
                    self.fps = rate
                elif rate != self.fps:
                    raise UnsupportedError(
                        f"the frame rate changes from {self.fps} to {rate} fps at plane {plane.index}: "
                        f"a decoded table has one frame rate",
                        source=self.bits.source,
                        bit=plane.bit,
                        path=["fba_object", f"fba_object_plane[{plane.index}]", "decode_frame_rate"],
                    )
            if plane.is_time_code:
                time_code = (plane.time_code_hours, plane.time_code_minutes, plane.time_code_seconds)
                seconds = time_code_seconds(time_code)
                if self.first_time_code is None:
                    self.first_time_code = (self.next_frame, seconds)
                elif self.fps is not None:
                    f0, s0 = self.first_time_code
                    expected = (self.next_frame - f0) / self.fps
                    if abs(seconds - s0 - expected) >= 1:
                        self.warnings.append(
                            f"plane {plane.index}: time code {seconds - s0} s after the first disagrees "
                            f"with its frame time {float(expected):.3f} s"
                        )
        frame = self.next_frame
        skip = plane.number_of_frames_to_skip
        self.next_frame = frame + skip + 1
        if self.next_frame > MAX_FRAMES:
            raise InputError(
                f"the stream codes more than {MAX_FRAMES} frames",
                source=self.bits.source,
                bit=plane.bit,
                path=["fba_object", f"fba_object_plane[{plane.index}]"],
            )
        self.rows.add(frame, skip + 1, self.st.mask, self.recon)
        self.infos.append(
            PlaneInfo(
                plane.index,
                frame,
                plane.bit,
                plane.end,
                plane.is_intra,
                plane.fap_quant,
                skip,
                plane.has_start_code,
                time_code,
            )
        )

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
                self._plane(FbaPlane(index=len(self.infos), at_start_code=True))
            except UnsupportedError:
                raise
            except InputError:
                self.st, self.recon = saved_st, saved_recon
                passed += 1
                continue
            info = self.infos[-1]
            lost = self._lose(first_lost, passed + 1, boundary, pos, error, info.time_code)
            if first_lost + lost != info.frame:
                self._move_last_plane(first_lost + lost)
            self._fill_loss(first_lost, lost)
            return True

    def _own_start_code(self, boundary: int) -> int | None:
        aligned = boundary + 8 - (boundary & 7)
        return aligned if self.bits.peek_u(32, aligned) == FBA_OBJECT_PLANE_START_CODE else None

    def _lose(
        self,
        first: int,
        planes: int,
        start: int,
        end: int,
        error: InputError,
        time_code: tuple[int, int, int] | None,
    ) -> int:
        count = max(planes, 1)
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
        self.infos[-1] = PlaneInfo(
            info.plane,
            frame,
            info.bit,
            info.end,
            info.is_intra,
            info.fap_quant,
            info.skip,
            info.has_start_code,
            info.time_code,
        )
        self.rows.frames[-1] = frame
        self.next_frame = frame + info.skip + 1
        if self.next_frame > MAX_FRAMES:
            raise InputError(
                f"the stream codes more than {MAX_FRAMES} frames",
                source=self.bits.source,
                bit=info.bit,
                path=["fba_object", f"fba_object_plane[{info.plane}]"],
            )

    def _fill_loss(self, first: int, count: int) -> None:
        """Lost frames repeat the last good frame (or are empty before any)."""
        if count <= 0:
            return
        position = len(self.rows.frames) - 1  # the resynchronised plane
        if position == 0:
            self.rows.frames.insert(0, first)
            self.rows.counts.insert(0, count)
            self.rows.masks.insert(0, (False,) * NUM_FAPS)
            self.rows.values[0:0] = array("q", bytes(8 * NUM_FIELDS))
        else:
            self.rows.counts[position - 1] += count

    # -- results -------------------------------------------------------------------------------------------
    def result(self, fps: Fraction | None, unsent: Unsent, lr_copy: bool) -> DecodeResult:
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
        table = frames_from_planes(rate, self.rows, num_frames, unsent, lr_copy)
        starts = tuple(i.has_start_code for i in self.infos)
        params = (
            StreamParams(
                fps=rate,
                num_frames=num_frames,
                plane_frames=tuple(i.frame for i in self.infos),
                intra=tuple(i.is_intra for i in self.infos),
                fap_quant=tuple(i.fap_quant for i in self.infos),
                header=self.header.style,  # type: ignore[arg-type]
                plane_start_codes=starts,
                time_codes=any(i.time_code is not None for i in self.infos),
                profile_and_level_indication=self.header.profile_and_level_indication,
                partial_mask_type=self.partial_mask_type or 1,
            )
            if not self.lost or _valid_pattern(self.infos)
            else _loose_params(rate, num_frames, self)
        )
        return DecodeResult(table, params, self.header, tuple(self.infos), tuple(self.lost), tuple(self.warnings))


def _valid_pattern(infos: Sequence[PlaneInfo]) -> bool:
    return bool(infos) and infos[0].frame == 0 and infos[0].is_intra


def _loose_params(rate: Fraction, num_frames: int, dec: _Decoder) -> StreamParams:
    # After a loss at the very start the first plane is not at frame 0: report the surviving planes only.
    return StreamParams(rate, num_frames, (), (), (), header=dec.header.style)  # type: ignore[arg-type]


def decode(
    data: bytes,
    *,
    unsent: Unsent = "hold",
    lr_copy: bool = False,
    resync: bool = False,
    fps: Fraction | None = None,
    source: str = "<bytes>",
    trace: list[SyntaxElement] | None = None,
) -> DecodeResult:
    """(14496-2 §6.2.10, reconstructed: fba.md s1, s5-s8) Decode a raw FBA elementary stream.

    Args:
        unsent: "hold" (default) keeps FAPs not sent at their last value; "drop" leaves them out.
        lr_copy: copy a sent FAP's value to its unsent left/right partner first.
        resync: on bad data, continue at the next I plane that has a start code; the frames lost are in
            ``result.lost`` (filled with the last good frame) and ``result.warnings``.
        fps: the frame rate to assume if the stream never sends one.
        trace: a list that receives every syntax element read (see :mod:`.inspect`).

    Raises:
        InputError: malformed data, with bit offset and syntax path (``EndOfStream`` when truncated).
        UnsupportedError: DCT coding, body animation planes, a second FBA object, a frame-rate change.
    """
    dec = _Decoder(data, source, resync, trace)
    dec.run()
    return dec.result(fps, unsent, lr_copy)


def decode_table(
    data: bytes,
    *,
    unsent: Unsent = "hold",
    lr_copy: bool = False,
    resync: bool = False,
    fps: Fraction | None = None,
    source: str = "<bytes>",
) -> FapTable:
    """Just the table of :func:`decode`."""
    return decode(data, unsent=unsent, lr_copy=lr_copy, resync=resync, fps=fps, source=source).table


def reconstruct(table: FapTable, params: StreamParams, *, unsent: Unsent = "hold", lr_copy: bool = False) -> FapTable:
    """The table a decoder gets from ``table`` coded with the plane pattern ``params`` (no bits involved).

    Equal to ``decode(encode(table, params.encoder_options(), pattern=params), ...).table`` with the same
    ``unsent`` and ``lr_copy``.
    """
    from .encoder import plan

    states: array[int] = array("q")
    planned = plan(table, params.encoder_options(), params, states)
    rows = _Rows([p.frame for p in planned], [p.skip + 1 for p in planned], [p.layout.mask for p in planned], states)
    return frames_from_planes(params.fps, rows, table.num_frames, unsent, lr_copy)


class IncrementalDecoder:
    """Decode a carried FAP stream access unit by access unit (streaming).

    The decoder configuration holds the VOS and VO headers; the first access unit starts with the
    fba_object start code, and every unit holds one plane behind its plane start code, followed by the
    next_start_code() stuffing of the next one (vtts/encoder.py, "FAP stream carriage").  :meth:`push`
    returns the frames a plane completes at once (the plane's frame and the frames it skips), exactly as
    :func:`decode` would give them for the whole stream.
    """

    def __init__(
        self,
        config: bytes,
        *,
        unsent: Unsent = "hold",
        lr_copy: bool = False,
        fps: Fraction | None = None,
        source: str = "<fba>",
    ) -> None:
        self.source = source
        self.unsent: Unsent = unsent
        self.lr_copy = lr_copy
        self._dec = _Decoder(config, f"{source} (decoder configuration)", False, None)
        self._header(config)
        self._carry = b""
        self._carry_bit = 0
        self._started = False
        self._fps = fps
        self._last: tuple[tuple[bool, ...], list[int]] | None = None  # the previous output frame's state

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
        dec = self._dec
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
        dec._next_plane(True)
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
        rows = _Rows()
        if self._last is not None:
            rows.add(0, 0, *self._last)  # the state before this plane: no frames of its own
        rows.add(dec.rows.frames[-1], dec.rows.counts[-1], dec.rows.masks[-1], dec.rows.state(-1))
        table = frames_from_planes(rate, rows, dec.rows.counts[-1], self.unsent, self.lr_copy)
        if table.num_frames:
            self._last = (tuple(bool(x) for x in table.mask[-1]), [int(x) for x in table.values[-1]])
        dec.rows.keep_last()
        return table
