"""What the FBA decoder keeps per plane, and the frame grid made from it (fba.md s8).

:class:`PlaneInfo` describes one decoded plane; :class:`Rows` holds, per plane, its frame, the frames it
covers, the FAPs it sends and the decoder state after it.  :func:`frames_from_planes` expands the rows to
one row per frame: plane ``i`` codes frame ``plane_frames[i]``, and the frames it skips repeat it.

FAPs not sent in a frame: ``unsent="hold"`` (the default) keeps the last value of every FAP sent before, as
a player's state does; ``"drop"`` gives exactly the FAPs each plane sends (what an encoder's input must
equal for a lossless round trip).  ``lr_copy=True`` first gives an unsent FAP the value of its sent
left/right partner ([VF] interpolateLR).
"""

from __future__ import annotations

import struct
from array import array
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Literal, NamedTuple, overload

import numpy as np

import mpeg4fa.codecs.fba.core as _core  # a module reference: core.select() rebinds its functions

from ...errors import InputError, UsageError
from ...face.tables import LR_PAIRS, NUM_FAPS
from ...table.fap_table import MAX_FRAMES, NUM_FIELDS, FapTable, field_slice, frame_limit_hint
from .packed import PackedSequence

__all__ = ["PlaneInfo", "PlaneRecords", "Rows", "Unsent", "frames_from_planes", "too_many_frames"]

Unsent = Literal["hold", "drop"]
_FIELD_FAP = np.array([1] * 4 + [2] * 6 + list(range(3, NUM_FAPS + 1)))
# viseme_blend, expression_intensity1/2.  Policy (issue 18; spec_notes "FAPs not sent"): at fap_quant >= 2 a
# dequantised level can pass 63 (63 -> level 32 at fap_quant 2 -> 64; up to 75 at fap_quant 25), and
# reference-derived decoders output it as it is.  Here the output is clamped to the fields' range 0..63 by
# default, so that every table stays within FapTable's and the .fap format's ranges; the decoder state
# stays unclamped, as the encoder's closed loop predicts from it.  clamp_fap12=False gives the dequantised
# value (in a table made with unclamped_fap12=True).
_CLAMPED = (2, 5, 7)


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


_RECORD = 8  # int64s a plane in PlaneRecords: the PlaneInfo fields but its time code (_fbacore.c RECORD_FIELDS)


class PlaneRecords(PackedSequence[PlaneInfo]):
    """The decoded planes' records, in order: a sequence of :class:`PlaneInfo` made when one is asked for.

    Kept as one int64 array, :data:`_RECORD` values a plane, and the time codes by position, rather than a
    record a plane: the compiled core decodes a P plane in about as long as it took to make, scan (the cycle
    collector) and free its tuple.  Equal to another PlaneRecords, or to the tuple of PlaneInfo it replaced,
    of the same records (and hashing as that tuple).  The decoder fills it (``append``, ``extend_packed``,
    ``replace_last``, ``clear``); a :class:`~.stream_decoder.DecodeResult` holds a copy of its own.
    """

    __slots__ = ("_flat", "_time_codes")

    def __init__(self, infos: Iterable[PlaneInfo] = ()) -> None:
        self._flat: array[int] = array("q")
        self._time_codes: dict[int, tuple[int, int, int]] = {}  # position -> (hours, minutes, seconds)
        for info in infos:
            self.append(info)

    def __len__(self) -> int:
        return len(self._flat) // _RECORD

    def _at(self, k: int) -> PlaneInfo:
        f = self._flat[_RECORD * k : _RECORD * (k + 1)]
        return PlaneInfo(f[0], f[1], f[2], f[3], bool(f[4]), f[5], f[6], bool(f[7]), self._time_codes.get(k))

    @overload
    def __getitem__(self, index: int) -> PlaneInfo: ...

    @overload
    def __getitem__(self, index: slice) -> tuple[PlaneInfo, ...]: ...

    def __getitem__(self, index: int | slice) -> PlaneInfo | tuple[PlaneInfo, ...]:
        if isinstance(index, slice):
            return tuple(map(self._at, range(len(self))[index]))
        return self._at(range(len(self))[index])  # negative indices, and the IndexError

    def __iter__(self) -> Iterator[PlaneInfo]:
        return map(self._at, range(len(self)))

    def column(self, name: str) -> tuple[Any, ...]:
        """One field of every record (a PlaneInfo field name), at once."""
        if name == "time_code":
            return tuple(map(self._time_codes.get, range(len(self))))
        values = self._flat[PlaneInfo._fields.index(name) :: _RECORD]
        if name in ("is_intra", "has_start_code"):  # numpy makes the bools (3x faster than map(bool, ...))
            return tuple(np.frombuffer(values, dtype=np.int64).astype(bool).tolist())
        return tuple(values.tolist())

    def has_time_codes(self) -> bool:
        return bool(self._time_codes)

    def append(self, info: PlaneInfo) -> None:
        if info.time_code is not None:
            self._time_codes[len(self)] = info.time_code
        p = info
        self._flat.extend((p.plane, p.frame, p.bit, p.end, p.is_intra, p.fap_quant, p.skip, p.has_start_code))

    def extend_packed(self, records: bytes) -> None:
        """Records as the compiled core packs them (int64s, :data:`_RECORD` a plane; no time codes)."""
        if len(records) % (8 * _RECORD):
            raise UsageError("packed plane records are 8 int64s a plane")
        self._flat.frombytes(records)

    def replace_last(self, info: PlaneInfo) -> None:
        last = len(self) - 1
        if last < 0:
            raise UsageError("no plane record to replace")
        del self._flat[_RECORD * last :]
        self._time_codes.pop(last, None)
        self.append(info)

    def clear(self) -> None:
        del self._flat[:]
        self._time_codes.clear()

    def copy(self) -> PlaneRecords:
        out = PlaneRecords()
        out._flat = array("q", self._flat)
        out._time_codes = dict(self._time_codes)
        return out

    def _same(self, other: PackedSequence[PlaneInfo]) -> bool:
        assert isinstance(other, PlaneRecords)
        return self._flat == other._flat and self._time_codes == other._time_codes


@dataclass(slots=True)
class Rows:
    """Per plane: its frame, the frames it covers, the FAPs it sends and the state after it.

    The states are one flat buffer of native int64s, NUM_FIELDS values a plane, rather than a list per plane:
    a long stream then holds 8 bytes a value instead of a list and an int object each, which kept the
    decoder's time per plane growing with the stream's length (bench: "10x input").  A bytearray, which the
    compiled P runs extend in place (an array.array cannot be resized from C: its rows were copied twice).
    """

    frames: list[int] = field(default_factory=list)
    counts: list[int] = field(default_factory=list)
    masks: list[tuple[bool, ...]] = field(default_factory=list)
    values: bytearray = field(default_factory=bytearray)

    def add(self, frame: int, count: int, mask: tuple[bool, ...], state: list[int]) -> None:
        self.frames.append(frame)
        self.counts.append(count)
        self.masks.append(mask)
        self.values += _STATE.pack(*state)

    def state(self, index: int) -> list[int]:
        """The decoder state after plane ``index`` (negative counts from the end)."""
        return list(_STATE.unpack_from(self.values, (index % len(self.frames)) * _STATE.size))

    def keep_last(self) -> None:
        """Forget every plane but the last (streaming: memory stays flat)."""
        del self.frames[:-1], self.counts[:-1], self.masks[:-1], self.values[: -_STATE.size]


_STATE = struct.Struct(f"{NUM_FIELDS}q")  # one plane's state in Rows.values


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


def frames_from_planes(
    fps: Fraction, rows: Rows, num_frames: int, unsent: Unsent, lr_copy: bool, clamp_fap12: bool = True
) -> FapTable:
    """Expand per-plane states to the frame grid, applying the unsent-FAP policy (and the clamp of the
    blend and intensities to 0..63 unless ``clamp_fap12`` is False; see ``_CLAMPED``).

    On the compiled core, one pass in C (``_fbacore.frames_from_rows``) where it takes the rows; the numpy
    code below is the reference, and what runs otherwise (tests/fba/test_core.py compares the two)."""
    if unsent not in ("hold", "drop"):
        raise UsageError(f"unsent must be 'hold' or 'drop', got {unsent!r}")
    if not rows.values:
        return FapTable(fps, *_empty(num_frames), unclamped_fap12=not clamp_fap12)
    compiled = _core.frames_from_rows
    if compiled is not None:
        out = compiled(
            rows.values, rows.masks, rows.counts, *_C_TABLES, unsent == "hold", lr_copy, clamp_fap12, MAX_FRAMES
        )
        if out is not NotImplemented:
            mask, values = out
            return FapTable._unchecked(
                fps,
                np.frombuffer(mask, dtype=bool).reshape(-1, NUM_FAPS),
                np.frombuffer(values, dtype=np.int32).reshape(-1, NUM_FIELDS),
                not clamp_fap12,
            )
    # The reference (and the pure core's path): the same steps as whole-array operations.
    vals = np.frombuffer(rows.values, dtype=np.int64).reshape(-1, NUM_FIELDS).copy()
    sent = _stack_masks(rows.masks)
    if clamp_fap12:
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
    return FapTable(
        fps,
        np.repeat(sent, counts, axis=0),
        np.repeat(vals.astype(np.int32), counts, axis=0),
        unclamped_fap12=not clamp_fap12,
    )


# The compiled core's copy of the tables above: each field's FAP (0-based), the LR pairs as (left FAP, right
# FAP, left field, right field), the clamped columns.
_C_TABLES = (
    bytes(int(f) - 1 for f in _FIELD_FAP),
    bytes(
        x for left, right in LR_PAIRS for x in (left - 1, right - 1, field_slice(left).start, field_slice(right).start)
    ),
    bytes(_CLAMPED),
)


def _empty(num_frames: int) -> tuple[np.ndarray, np.ndarray]:
    return np.zeros((num_frames, NUM_FAPS), bool), np.zeros((num_frames, NUM_FIELDS), np.int32)


# The fields of each FAP (index FAP number - 1), for the per-plane path below.
_FAP_FIELDS = tuple(tuple(range(field_slice(n).start, field_slice(n).stop)) for n in range(1, NUM_FAPS + 1))
_LR_COLUMNS = tuple(
    (left - 1, right - 1, field_slice(left).start, field_slice(right).start) for left, right in LR_PAIRS
)


def next_row(
    last: tuple[tuple[bool, ...], list[int]] | None,
    mask: tuple[bool, ...],
    state: list[int],
    unsent: Unsent,
    lr_copy: bool,
    clamp_fap12: bool = True,
) -> tuple[tuple[bool, ...], list[int]]:
    """The output frame of one plane after the output frame ``last`` (None: the first): what
    :func:`frames_from_planes` gives for it, in plain Python for a single plane (the streaming decoder's
    path, where numpy's set-up per call costs more than the work).  Fields of absent FAPs are 0, as in
    :class:`~mpeg4fa.table.fap_table.FapTable`."""
    vals = list(state)
    if clamp_fap12:
        for c in _CLAMPED:
            vals[c] = min(max(vals[c], 0), 63)
    sent = list(mask)
    if lr_copy:
        for li, ri, lc, rc in _LR_COLUMNS:  # the pairs are disjoint: one pass equals the array form
            if sent[li] and not sent[ri]:
                vals[rc], sent[ri] = vals[lc], True
            elif sent[ri] and not sent[li]:
                vals[lc], sent[li] = vals[rc], True
    if unsent == "hold" and last is not None:
        held_mask, held = last
        for f, fields in enumerate(_FAP_FIELDS):
            if not sent[f] and held_mask[f]:
                sent[f] = True
                for c in fields:
                    vals[c] = held[c]
    for f, fields in enumerate(_FAP_FIELDS):
        if not sent[f]:
            for c in fields:
                vals[c] = 0
    return tuple(sent), vals


def too_many_frames(
    source: str, bit: int, plane: int, limit: int = MAX_FRAMES, input_bytes: int | None = None
) -> InputError:
    """The error for plane number ``plane`` (at ``bit``) taking the stream past ``limit`` frames (the
    stream's frame budget or the cap in force, :func:`~mpeg4fa.table.fap_table.frame_limit`)."""
    return InputError(
        f"the stream codes more than {limit} frames",
        source=source,
        bit=bit,
        path=["fba_object", f"fba_object_plane[{plane}]"],
        hint=frame_limit_hint(limit, input_bytes),
    )
