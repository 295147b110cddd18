"""FapTable -> FBA elementary stream (predictive coding mode, fba.md s5-s7).

Two passes.  :func:`plan` runs the closed coding loop over the frames: it decides I planes, P planes and
skipped frames and computes the quantised levels, reconstructing exactly as the decoder will.  Then the
range codes of each run of planes (an I plane and its P planes) are chosen from the levels, so that no
value can fall outside its coded range, and the planes are written.  The same input and options always
give the same bytes.
"""

from __future__ import annotations

from array import array
from bisect import bisect_left
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from functools import lru_cache
from itertools import chain, repeat
from typing import TypeAlias, overload

import numpy as np

import mpeg4fa.codecs.fba.core as _core  # a module reference: core.select() rebinds its functions

from ...bits import BitWriter
from ...errors import InputError, UsageError
from ...face.tables import FAPS, NUM_FAPS
from ...table.fap_table import MAX_FRAMES, NUM_FIELDS, FapTable, field_fap
from .constants import (
    DEFAULT_RANGE_CODES,
    FAP_PARAMSET_MASK,
    FBA_OBJECT_PLANE_START_CODE,
    FBA_OBJECT_START_CODE,
    GROUP_BOUNDS,
    LOOKAHEAD_BITS,
    NUM_GROUPS,
    START_CODE_PREFIX,
    VISUAL_OBJECT_SEQUENCE_END_CODE,
    ZERO_RUN_LIMIT,
)
from .layout import Layout, ReconstructionError, apply_levels, apply_p_levels, layout_for
from .legacy import MIN_ZEROS, LegacyStop, legacy_stop, peek_bits
from .packed import PackedSequence
from .params import EncoderOptions, StreamParams
from .quant import (
    codes_for_ranges,
    fap_step,
    high_level_ranges,
    max_level,
    quant,
    range_bounds,
    suggest_fap_quant,
)
from .syntax import (
    CodingState,
    FbaPlane,
    StreamHeader,
    SyntaxWriter,
    _high_level_lists,
    fba_object_plane,
    next_start_code,
    pack_range_list,
    store_range_list,
    visual_object,
    visual_object_sequence_start,
)
from .temporal import TimeCode, fields_from_fps, time_code_for

__all__ = [
    "EncodeResult",
    "PatternPlanner",
    "PlannedPlane",
    "SegmentSpans",
    "encode",
    "encode_stream",
    "plan",
    "signatures",
]

FAST_P_PLANES = True
"""Quantise and write P planes through the fast paths (False: the generic syntax path, the reference)."""
FAST_I_PLANES = True
"""Write I planes through :func:`_i_payload` (False: the generic syntax writer, the reference)."""


@dataclass(slots=True)
class PlannedPlane:
    """One plane as the closed loop decided it: its frame, type and quantised levels."""

    frame: int
    is_intra: bool
    layout: Layout
    viseme: list[int]
    expression: list[int]
    defs: tuple[int, int, int]
    faps: list[int]
    skip: int = 0


@dataclass(slots=True)
class _PRun:
    """P planes that the compiled planner planned in one run (``plan_p_run``), their levels kept in one buffer
    rather than a list per plane: what :func:`_encode_stream` codes (``encode_p_run`` reads the buffer) and
    :meth:`planes` turns into the :class:`PlannedPlane` records :func:`plan` returns."""

    layout: Layout
    frames: list[int]
    skips: list[int]
    levels: bytes  # int64, per plane: its viseme, expression and low-level levels
    defs: bytes  # int64, per plane: viseme_def, init_face, expression_def (x[3], x[8], x[9])
    highs: list[int]  # each low-level FAP's largest and smallest level over the run
    lows: list[int]

    @property
    def symbols_per_plane(self) -> int:
        layout = self.layout
        return len(layout.viseme_cols) + len(layout.expression_cols) + len(layout.low_cols)

    def planes(self) -> list[PlannedPlane]:
        layout = self.layout
        nvis, nexpr = len(layout.viseme_cols), len(layout.expression_cols)
        nsym = self.symbols_per_plane
        levels = array("q", self.levels).tolist()
        defs = array("q", self.defs).tolist()
        out = []
        for i, (frame, skip) in enumerate(zip(self.frames, self.skips)):
            row = levels[i * nsym : (i + 1) * nsym]
            d = defs[3 * i : 3 * i + 3]
            out.append(
                PlannedPlane(
                    frame,
                    False,
                    layout,
                    row[:nvis],
                    row[nvis : nvis + nexpr],
                    (d[0], d[1], d[2]),
                    row[nvis + nexpr :],
                    skip,
                )
            )
        return out


_Planned = list[PlannedPlane | _PRun]


def _add_skip(planned: _Planned, count: int) -> None:
    """``count`` more skipped frames after the last plane planned."""
    last = planned[-1]
    if isinstance(last, _PRun):
        last.skips[-1] += count
    else:
        last.skip += count


def _flatten(planned: _Planned) -> list[PlannedPlane]:
    out: list[PlannedPlane] = []
    for item in planned:
        if isinstance(item, _PRun):
            out += item.planes()
        else:
            out.append(item)
    return out


class SegmentSpans(PackedSequence[tuple[int, int]]):
    """Where a stream's arithmetic-coded segments are: their (start, end) bit offsets in the stream, in order.

    Kept as one int64 array of (start, end, flush slack) rather than a tuple a segment: a typical VTTS stream
    has three segments a frame, and making, scanning (the cycle collector) and freeing a tuple each cost
    more than coding them.  A sequence of pairs that compares and hashes as the tuple of them it replaced
    (equal to that tuple and to other SegmentSpans of the same pairs, whatever their slack).
    """

    __slots__ = ("_flat",)

    def __init__(self, flat: array[int] | None = None) -> None:
        if flat is not None and (not isinstance(flat, array) or flat.typecode != "q" or len(flat) % 3):
            raise UsageError("SegmentSpans takes an int64 array of (start, end, flush slack) triples")
        self._flat = array("q") if flat is None else array("q", flat)  # its own copy: an EncodeResult is frozen

    def __len__(self) -> int:
        return len(self._flat) // 3

    @overload
    def __getitem__(self, index: int) -> tuple[int, int]: ...

    @overload
    def __getitem__(self, index: slice) -> tuple[tuple[int, int], ...]: ...

    def __getitem__(self, index: int | slice) -> tuple[int, int] | tuple[tuple[int, int], ...]:
        if isinstance(index, slice):
            return tuple(self)[index]
        k = range(len(self))[index]  # negative indices, and the IndexError
        return self._flat[3 * k], self._flat[3 * k + 1]

    def __iter__(self) -> Iterator[tuple[int, int]]:
        flat = iter(self._flat)
        return ((start, end) for start, end, _ in zip(flat, flat, flat))

    def _same(self, other: PackedSequence[tuple[int, int]]) -> bool:
        assert isinstance(other, SegmentSpans)
        return self._flat[0::3] == other._flat[0::3] and self._flat[1::3] == other._flat[1::3]


@dataclass(frozen=True, slots=True)
class EncodeResult:
    data: bytes
    params: StreamParams
    planes: int
    intra_planes: int
    symbols: int  # arithmetic-coded symbols
    plane_bits: tuple[int, ...] = ()  # where each plane starts in ``data`` (bit offset, stuffing included)
    legacy_stops: tuple[LegacyStop, ...] = ()  # where a reference-derived decoder still stops (see _assemble)
    segments: SegmentSpans = field(default_factory=SegmentSpans)  # every arithmetic-coded segment in ``data``


@dataclass(frozen=True, slots=True)
class PackedPlanes:
    """P planes the compiled core coded in one call (``encode_p_run``): their bits one after another, where
    each plane ends in them and where their segments are, as int64 bytes rather than Python objects a plane.
    ``join_planes`` reads them; :meth:`planes` gives the Python loop its per-plane form."""

    bits: bytes
    ends: bytes  # int64, a value a plane
    segments: bytes  # int64 (start, end, flush slack) in ``bits``, the same number of segments a plane

    def __len__(self) -> int:
        return len(self.ends) // 8

    def planes(self) -> list[tuple[tuple[int, int], _Segments]]:
        """Per plane: (value, nbits) and its segments from its first bit, as :func:`_p_payload` gives them.

        Raises:
            UsageError: the parts disagree (join_planes' checks: ends ascending within the bits, the same
                number of segments a plane, each inside its plane); checked here, not at construction, so
                that the encoder's runs cost no Python step a plane.
        """
        if len(self.ends) % 8 or len(self.segments) % 24:
            raise UsageError("PackedPlanes: ends and segments must be whole int64s and triples")
        ends, segs = array("q", self.ends), array("q", self.segments)
        per, extra = divmod(len(segs) // 3, len(ends)) if ends else (0, len(segs) // 3)
        if extra:
            raise UsageError("PackedPlanes: the segments are not the same number a plane")
        out = []
        start = 0
        for i, end in enumerate(ends):
            first = 3 * per * i
            plane_segs = [(segs[k] - start, segs[k + 1] - start, segs[k + 2]) for k in range(first, first + 3 * per, 3)]
            if not start <= end <= 8 * len(self.bits) or not all(0 <= a <= b <= end - start for a, b, _ in plane_segs):
                raise UsageError(f"PackedPlanes: plane {i}'s end or segments do not fit its bits")
            chunk = int.from_bytes(self.bits[start >> 3 : (end + 7) >> 3], "big") >> (-end % 8)
            out.append(((chunk & ((1 << (end - start)) - 1), end - start), plane_segs))
            start = end
        return out


def _frame_error(k: int, col: int, value: int, fap_quant: int, table: FapTable) -> InputError:
    number = field_fap(col)
    info = FAPS[number - 1]
    limit = max_level(fap_quant)
    step = fap_step(number, fap_quant)
    extremes: dict[int, tuple[int, int]] = {}
    mask, values = table.mask, table.values
    for n in range(3, NUM_FAPS + 1):
        present = mask[:, n - 1]
        if present.any():
            column = values[present, n + 7]
            extremes[n] = (int(column.min()), int(column.max()))
    best = suggest_fap_quant(extremes)
    if best is None:
        hint = "no fap_quant can code every value of this table; scale or clip the values"
    else:
        hint = f"fap_quant {best} codes every value of this table (--fap-quant {best})"
    return InputError(
        f"frame {k}, FAP {number} ({info.name}) = {value}: at fap_quant {fap_quant} its level "
        f"{quant(value, step)} is outside the largest coded range +-{limit} (31 x 60 / fap_quant in levels)",
        hint=hint,
    )


def _packed_masks(mask: np.ndarray) -> np.ndarray:
    """Each frame's 68 mask bits in 9 bytes."""
    return np.packbits(mask, axis=1) if mask.size else np.zeros((mask.shape[0], 9), np.uint8)


def signatures(mask: np.ndarray) -> list[bytes]:
    return [row.tobytes() for row in _packed_masks(mask)]


def plan(
    table: FapTable, options: EncoderOptions, pattern: StreamParams | None = None, states: array[int] | None = None
) -> list[PlannedPlane]:
    """Run the encoder's closed loop: plane types, levels and reconstructed values, frame by frame.

    With ``pattern`` the plane types, frames and fap_quant values are taken from it instead of decided.
    ``states``, if given, receives the decoder state after each plane (76 values a plane, in plane order).
    In a P plane, a FAP of the I plane's mask that the table lacks at that frame is held (level 0) and a
    FAP the table has beyond that mask is not sent.

    Raises:
        InputError: a value cannot be coded (naming frame and FAP, suggesting a fap_quant), or the
            pattern does not fit the table.
    """
    n = table.num_frames
    if pattern is not None:
        if pattern.num_frames != n:
            raise UsageError(f"the pattern has {pattern.num_frames} frames, the table {n}")
        planner = PatternPlanner(states)
        return planner.feed(table, 0, pattern.frame_types(), dict(zip(pattern.plane_frames, pattern.fap_quant)))
    return _flatten(_plan(table, options, states))


def _plan(table: FapTable, options: EncoderOptions, states: array[int] | None = None) -> _Planned:
    """:func:`plan` without a pattern, the compiled planner's runs of P planes kept as :class:`_PRun`."""
    n = table.num_frames
    values = table.values  # a row at a time: a whole long table as lists would cost more than it saves
    tmask = table.mask
    # Each frame's mask as bytes, made for the frames the Python loop below decides (the compiled runs
    # compare the masks themselves): a bytes object per frame was a tenth of a typical encode.
    packed = _packed_masks(tmask)
    planes: _Planned = []
    recon = [0] * 76
    layout: Layout | None = None
    sig = b""
    last_intra = 0
    fq = options.fap_quant
    limit = max_level(fq)
    hl_inter = high_level_ranges(fq)[1]
    fast = FAST_P_PLANES
    quantiser = _PLevels() if fast else None
    p_levels = _p_levels if quantiser is None else quantiser
    run_p = _core.plan_p_run if quantiser is not None and states is None else None
    k = 0
    while k < n:
        if run_p is not None and quantiser is not None and layout is not None:
            # A run of P frames in one call: it stops before the first frame that is anything else, which
            # the loop below then decides (the same steps, one frame at a time).
            qhigh, qlow, nvis = quantiser.tables(layout, hl_inter)
            got = run_p(
                values,
                tmask,
                k,
                layout.mask_bytes,
                recon,
                qhigh,
                qlow,
                limit,
                nvis,
                *layout.p_tables,
                bool(layout.viseme_cols),
                bool(layout.expression_cols),
                options.skip_frames,
                last_intra + options.intra_period if options.intra_period else n,
            )
            if got is not NotImplemented:
                k, skipped, frames, skips, levels, defs, highs, lows = got
                _add_skip(planes, skipped)
                if frames:
                    planes.append(_PRun(layout, frames, skips, levels, defs, highs, lows))
                if k >= n:
                    break
        x = values[k].tolist()
        mask_changed = layout is None or packed[k].tobytes() != sig
        if not mask_changed:
            assert layout is not None
            levels = p_levels(layout, x, recon, limit, hl_inter)
            if levels is not None:
                if options.skip_frames and planes and _holds(layout, levels, x, recon):
                    _add_skip(planes, 1)
                    k += 1
                    continue
                if not (options.intra_period and k - last_intra >= options.intra_period):
                    planes.append(_plane(k, False, layout, levels, x, recon, fast, states))
                    k += 1
                    continue
        layout = layout_for(tmask[k].tolist(), fq)
        sig = packed[k].tobytes()
        last_intra = k
        planes.append(_plane(k, True, layout, _i_levels(layout, x, limit, k, table), x, recon, False, states))
        k += 1
    return planes


class PatternPlanner:
    """:func:`plan` with a given plane pattern, fed frame by frame across calls: the closed loop of a
    receiver that codes its own table like the FAP stream as that stream's planes arrive.

    The state (the decoder's reconstruction, the I plane's layout, the last plane for frames it skips)
    carries from one :meth:`feed` to the next, so feeding a table in pieces plans what :func:`plan` plans
    for the whole (tested).
    """

    def __init__(self, states: array[int] | None = None) -> None:
        self.states = states  # receives the decoder state after each plane, as plan()'s ``states``
        self.recon = [0] * 76
        self.layout: Layout | None = None
        self.sig = b""
        self.last: PlannedPlane | None = None
        self._p_levels = _PLevels() if FAST_P_PLANES else _p_levels

    def feed(self, table: FapTable, first: int, kinds: str, quants: dict[int, int]) -> list[PlannedPlane]:
        """Plan the frames ``first .. first + len(table) - 1``, ``kinds`` giving their types (``I``, ``P`` or
        ``-``, :meth:`StreamParams.frame_types`) and ``quants`` the fap_quant of each plane's frame.

        A skipped frame (``-``) adds to the last plane's skip, also to one returned by an earlier call.

        Raises:
            InputError: a value that the pattern's plane type and fap_quant cannot code.
            UsageError: a pattern that does not start with an I plane.
        """
        values, tmask = table.values, table.mask
        sigs = signatures(tmask)
        planes: list[PlannedPlane] = []
        for j, kind in enumerate(kinds):
            k = first + j
            if kind == "-":  # a skipped frame: its row is not needed
                if self.last is None:
                    raise UsageError(f"frame {k} is skipped before any plane")
                self.last.skip += 1
                continue
            planes.append(self.plane(values[j].tolist(), tmask[j], sigs[j], k, kind == "I", quants[k], table))
        return planes

    def plane(
        self, x: list[int], present: np.ndarray, sig: bytes, k: int, intra: bool, fq: int, table: FapTable | None = None
    ) -> PlannedPlane:
        """Plan frame ``k`` (fields ``x``, FAPs ``present``, their :func:`signatures` row ``sig``) as the
        pattern's plane, I or P at fap_quant ``fq``: one step of :meth:`feed` (a receiver's, a plane at a
        time).  ``table``: the table the frame is from, for an error's hint (None: the frame alone)."""
        recon = self.recon
        limit = max_level(fq)
        if intra:
            new = self.layout = layout_for(present.tolist(), fq)
            self.sig = sig
            plane = _plane(k, True, new, _i_levels(new, x, limit, k, table), x, recon, False, self.states)
        else:
            layout = self.layout
            if layout is None:
                raise UsageError(f"frame {k}: a P plane before the first I plane")
            if sig != self.sig:  # hold what the table lacks, drop what the mask does not send
                x = [x[c] if present[field_fap(c) - 1] else recon[c] for c in range(76)]
            levels = self._p_levels(layout, x, recon, limit, high_level_ranges(fq)[1])
            if levels is None:
                raise InputError(
                    f"frame {k}: the pattern codes it as a P plane but a change exceeds the P range at fap_quant {fq}"
                )
            plane = _plane(k, False, layout, levels, x, recon, FAST_P_PLANES, self.states)
        self.last = plane
        return plane


_Levels = tuple[list[int], list[int], list[int]]


_ZERO_STATE = [0] * NUM_FIELDS


def _i_levels(layout: Layout, x: list[int], limit: int, k: int, table: FapTable | None) -> _Levels:
    """The I-plane levels of frame ``k`` (fields ``x``); ``table``: the table it is from, for an error's hint
    (None: the frame alone).  On the compiled core, the P-plane quantiser from a zero state, without ranges for
    the high-level fields (None where a level passes ``limit``: the code below raises the error)."""
    compiled = _core.p_levels
    if compiled is not None:
        high, low, nvis = layout.i_quant
        got = compiled(x, _ZERO_STATE, high, low, limit, nvis)
        if got is not None and got is not NotImplemented:
            return got  # type: ignore[no-any-return]
    viseme = [quant(x[c], s) for c, s in zip(layout.viseme_cols, layout.viseme_steps)]
    expression = [quant(x[c], s) for c, s in zip(layout.expression_cols, layout.expression_steps)]
    faps = []
    for col, step in zip(layout.low_cols, layout.low_steps):
        q = quant(x[col], step)
        if q > limit or q < -limit:
            if table is None:  # the frame alone (a receiver plans a plane at a time)
                table = FapTable(Fraction(25), np.array([layout.mask]), np.array([x]))
            raise _frame_error(k, col, x[col], layout.fap_quant, table)
        faps.append(q)
    return viseme, expression, faps


def _p_levels(
    layout: Layout, x: list[int], recon: list[int], limit: int, hl_inter: tuple[tuple[int, int], ...]
) -> _Levels | None:
    """The P-plane levels of frame ``x``, or None when one does not fit its range (an I plane is due)."""
    viseme = []
    for (col, step), (low, high) in zip(zip(layout.viseme_cols, layout.viseme_steps), hl_inter[:3]):
        q = quant(x[col] - recon[col], step)
        if not low <= q <= high:
            return None
        viseme.append(q)
    expression = []
    for (col, step), (low, high) in zip(zip(layout.expression_cols, layout.expression_steps), hl_inter[3:]):
        q = quant(x[col] - recon[col], step)
        if not low <= q <= high:
            return None
        expression.append(q)
    faps = []
    for col, step in zip(layout.low_cols, layout.low_steps):
        d = x[col] - recon[col]
        if step:
            a = -d if d < 0 else d
            q = 0 if a <= step >> 1 else (a + (step >> 1)) // step
            if d < 0:
                q = -q
        else:
            q = d
        if q > limit or q < -limit:
            return None
        faps.append(q)
    return viseme, expression, faps


class _PLevels:
    """:func:`_p_levels` with the per-column tables built once per run of planes (same results)."""

    def __init__(self) -> None:
        self._key: tuple[Layout, tuple[tuple[int, int], ...]] | None = None
        self._high: tuple[tuple[int, int, int, int], ...] = ()
        self._low: tuple[tuple[int, int, int], ...] = ()
        self._nvis = 0
        self._flat: tuple[list[int], list[int]] = ([], [])  # _high and _low flattened (the compiled core's)

    def tables(self, layout: Layout, hl_inter: tuple[tuple[int, int], ...]) -> tuple[list[int], list[int], int]:
        """The tables flattened for the compiled core: (column, step, min, max) per high-level field, (column,
        step, step >> 1) per low-level FAP, and how many of the high-level fields are the viseme's."""
        key = self._key
        if key is None or key[0] is not layout or key[1] is not hl_inter:
            self._key = (layout, hl_inter)
            vis = tuple(zip(layout.viseme_cols, layout.viseme_steps, hl_inter[:3]))
            expr = tuple(zip(layout.expression_cols, layout.expression_steps, hl_inter[3:]))
            self._high = tuple((c, s, lo, hi) for c, s, (lo, hi) in vis + expr)
            self._nvis = len(vis)
            self._low = tuple((c, s, s >> 1) for c, s in zip(layout.low_cols, layout.low_steps))
            self._flat = ([v for row in self._high for v in row], [v for row in self._low for v in row])
        return self._flat[0], self._flat[1], self._nvis

    def __call__(
        self, layout: Layout, x: list[int], recon: list[int], limit: int, hl_inter: tuple[tuple[int, int], ...]
    ) -> _Levels | None:
        self.tables(layout, hl_inter)
        compiled = _core.p_levels
        if compiled is not None:
            got = compiled(x, recon, self._flat[0], self._flat[1], limit, self._nvis)
            if got is not NotImplemented:
                return got  # type: ignore[no-any-return]
        high = []
        for col, step, low, top in self._high:
            q = quant(x[col] - recon[col], step)
            if not low <= q <= top:
                return None
            high.append(q)
        faps = []
        for col, step, half in self._low:
            d = x[col] - recon[col]
            if step:
                if d < 0:
                    q = 0 if -d <= half else -((half - d) // step)
                else:
                    q = 0 if d <= half else (d + half) // step
            else:
                q = d
            if q > limit or q < -limit:
                return None
            faps.append(q)
        nvis = self._nvis
        return high[:nvis], high[nvis:], faps


def _holds(layout: Layout, levels: _Levels, x: list[int], recon: list[int]) -> bool:
    """Whether a P plane with these levels would reproduce the previous frame exactly."""
    viseme, expression, faps = levels
    if any(viseme) or any(expression) or any(faps):
        return False
    if layout.viseme_cols and x[3] != recon[3]:
        return False
    return not (layout.expression_cols and (x[8] != recon[8] or x[9] != recon[9]))


def _plane(
    k: int,
    intra: bool,
    layout: Layout,
    levels: _Levels,
    x: list[int],
    recon: list[int],
    fast: bool = False,
    states: array[int] | None = None,
) -> PlannedPlane:
    viseme, expression, faps = levels
    defs = (x[3], x[8], x[9])
    try:
        if fast and not intra:
            apply_p_levels(layout, viseme, expression, defs, faps, recon)
        else:
            apply_levels(layout, intra, viseme, expression, defs, faps, recon)
    except ReconstructionError as e:  # cannot happen for a valid FapTable: the loop checks the ranges
        raise UsageError(f"frame {k}: {e}") from None
    if states is not None:
        states.fromlist(recon)
    return PlannedPlane(k, intra, layout, viseme, expression, defs, faps)


# -- range codes --------------------------------------------------------------------------------------------
def _range_codes(planned: _Planned, options: EncoderOptions) -> dict[int, dict[int, tuple[int, int, int, int]]]:
    """Range codes (i_max, i_min, p_max, p_min) per I plane index and FAP, from the levels they must hold."""
    out: dict[int, dict[int, tuple[int, int, int, int]]] = {}
    start = index = 0  # the I plane's item and its plane number
    while start < len(planned):
        head = planned[start]
        assert isinstance(head, PlannedPlane) and head.is_intra  # the loop plans an I plane first, then its P planes
        stop, count, rows, runs = start + 1, 1, [], []
        while stop < len(planned):
            item = planned[stop]
            if isinstance(item, _PRun):
                runs.append(item)
                count += len(item.frames)
            elif item.is_intra:
                break
            else:
                rows.append(item.faps)
                count += 1
            stop += 1
        fq = head.layout.fap_quant
        # (0 for a run without P planes: only the positive part of each bound is needed below)
        highs, lows = _level_bounds(rows, len(head.layout.low_faps))
        for run in runs:
            highs, lows = list(map(max, highs, run.highs)), list(map(min, lows, run.lows))
        numbers = head.layout.low_faps
        defaults = [DEFAULT_RANGE_CODES[number] for number in numbers] if options.ranges == "default" else None
        compiled = _core.range_codes
        chosen = NotImplemented if compiled is None else compiled(head.faps, highs, lows, fq, defaults)
        if chosen is NotImplemented:
            chosen = _range_codes_of(head.faps, highs, lows, fq, defaults)
        out[index] = dict(zip(numbers, chosen))
        start, index = stop, index + count
    return out


def _range_codes_of(
    faps: list[int], highs: list[int], lows: list[int], fap_quant: int, defaults: Sequence[tuple[int, ...]] | None
) -> list[tuple[int, int, int, int]]:
    """Per FAP (i_max, i_min, p_max, p_min): the smallest code whose range holds the I plane's level, and the
    P planes' largest and smallest; each at least its default code where ``defaults`` are given."""
    # Per slot, the magnitude each FAP's bound must reach; conditional expressions, not max(q, 0): a call
    # per FAP and slot was 3 % of the 66-FAP encode.
    needed = (
        [q if q > 0 else 0 for q in faps],  # noqa: FURB136
        [-q if q < 0 else 0 for q in faps],
        [h if h > 0 else 0 for h in highs],  # noqa: FURB136
        [-lo if lo < 0 else 0 for lo in lows],
    )
    # (the loop keeps every level within max_level(fap_quant): codes_for_ranges finds a code for each)
    chosen = list(zip(*(codes_for_ranges(levels, fap_quant) for levels in needed)))
    if defaults is not None:
        chosen = [tuple(map(max, c, d)) for c, d in zip(chosen, defaults)]
    return [(c[0], c[1], c[2], c[3]) for c in chosen]


def _level_bounds(rows: list[list[int]], width: int) -> tuple[list[int], list[int]]:
    """The largest and the smallest level of each of ``width`` FAPs over ``rows`` (0 and 0 without rows)."""
    compiled = _core.level_bounds
    if compiled is not None:
        got = compiled(rows, width)
        if got is not NotImplemented:
            return got  # type: ignore[no-any-return]
    if not rows:
        return [0] * width, [0] * width
    columns = list(zip(*rows))  # per FAP, its levels
    return [max(c) for c in columns], [min(c) for c in columns]


# -- writing ------------------------------------------------------------------------------------------------
def _mask_types(mask: tuple[bool, ...], partial: int) -> list[int]:
    types = []
    for g in range(NUM_GROUPS):
        group = mask[GROUP_BOUNDS[g] : GROUP_BOUNDS[g + 1]]
        types.append(3 if all(group) else 0 if not any(group) else partial)
    return types


def _has_partial_group(mask: tuple[bool, ...]) -> bool:
    return any(t in (1, 2) for t in _mask_types(mask, 1))


def _syntax_plane(
    index: int,
    pp: PlannedPlane,
    fps_fields: tuple[int, int, int],
    time_code: TimeCode | None,
    codes: dict[int, tuple[int, int, int, int]] | None,
    options: EncoderOptions,
) -> FbaPlane:
    plane = FbaPlane(index=index, is_intra=pp.is_intra)
    plane.skip_frames = pp.skip > 0
    plane.number_of_frames_to_skip = pp.skip
    plane.viseme, plane.expression, plane.faps = pp.viseme, pp.expression, pp.faps
    plane.viseme_def, plane.init_face, plane.expression_def = pp.defs
    if pp.is_intra:
        assert codes is not None
        plane.is_frame_rate = True
        plane.frame_rate, plane.seconds, plane.frequency_offset = fps_fields
        if time_code is not None:
            plane.is_time_code = True
            plane.time_code_hours, plane.time_code_minutes, plane.time_code_seconds = time_code
        plane.fap_quant = pp.layout.fap_quant
        plane.fap_mask = list(pp.layout.mask)
        plane.fap_mask_type = _mask_types(pp.layout.mask, options.partial_mask_type)
        for number, (i_max, i_min, p_max, p_min) in codes.items():
            plane.i_new_max[number] = i_max
            plane.i_new_min[number] = i_min
            plane.p_new_max[number] = p_max
            plane.p_new_min[number] = p_min
    return plane


_Segments = list[tuple[int, int, int]]  # (start, end, flush_slack) of each segment, from the payload's start
_Payload = tuple[int, int] | PackedPlanes  # a plane's (value, nbits), or a compiled run's planes
_Spans: TypeAlias = "array[int]"  # int64 (start, end, flush slack) of each segment, three values a segment


def _p_payload(pp: PlannedPlane, st: CodingState) -> tuple[int, int, _Segments] | None:
    """The bits of P plane ``pp`` as :func:`fba_object_plane` writes them, without the syntax machinery,
    and where its segments are.

    None when the plane needs the reference path (it would raise there: no I plane yet, a 1-bit field
    that is not 0 or 1); the segments raise what the reference raises.
    """
    if not st.intra_seen or any(d not in (0, 1) for d in pp.defs):
        return None
    # fba_object_plane_header: is_intra 0, fba_object_mask, skip_frames [, number_of_frames_to_skip chunks]
    skip = pp.skip
    if skip > MAX_FRAMES:
        return None
    acc, count = (FAP_PARAMSET_MASK << 1) | (skip > 0), 4
    if skip:
        while True:
            chunk = min(skip, 15)
            acc, count = (acc << 4) | chunk, count + 4
            skip -= chunk
            if chunk != 15:
                break
    layout = st.layout
    slack: list[int] = []
    segments: _Segments = []
    if layout.viseme_cols:
        models, mins = st.viseme_p
        value, nbits = _core.encode_segment(models, pp.viseme, slack, mins)
        segments.append((count, count + nbits, slack[-1]))
        acc, count = (((acc << nbits) | value) << 1) | pp.defs[0], count + nbits + 1
    if layout.expression_cols:
        models, mins = st.expression_p
        value, nbits = _core.encode_segment(models, pp.expression, slack, mins)
        segments.append((count, count + nbits, slack[-1]))
        acc, count = (((acc << nbits) | value) << 2) | (pp.defs[1] << 1) | pp.defs[2], count + nbits + 2
    value, nbits = _core.encode_segment(st.low_p_models, pp.faps, slack, st.low_p_min)
    segments.append((count, count + nbits, slack[-1]))
    return (acc << nbits) | value, count + nbits, segments


def _i_payload(plane: FbaPlane, st: CodingState) -> tuple[int, int, _Segments] | None:
    """The bits of I plane ``plane`` as :func:`fba_object_plane` writes them (its start code is the assembler's),
    without the syntax machinery, and where its segments are; the same changes to ``plane`` and ``st``.

    None, with nothing changed, where the reference path must write it because it raises there: a field that
    does not fit its bits, a BAP or empty fba_object_mask, 0 fps, a reserved time code, a skip count past the
    plane's limit, DCT coding, a 1-bit field that is not 0 or 1.  The segments raise what the reference raises.
    """
    p = plane
    defs = (p.viseme_def, p.init_face, p.expression_def)
    if p.fba_object_mask != FAP_PARAMSET_MASK or p.coding_type or any(d not in (0, 1) for d in defs):
        return None
    if len(p.fap_mask_type) != NUM_GROUPS or len(p.fap_mask) != NUM_FAPS or any(m not in (0, 1) for m in p.fap_mask):
        return None
    # (value, bits) of fba_object_plane_header, then of fba_object_plane_data up to its segments
    fields = [(1, 1), (FAP_PARAMSET_MASK, 2), (int(p.is_frame_rate), 1)]
    if p.is_frame_rate:
        if p.frame_rate == 0 and p.seconds == 0:
            return None
        fields += [(p.frame_rate, 8), (p.seconds, 4), (p.frequency_offset, 1)]
    fields.append((int(p.is_time_code), 1))
    if p.is_time_code:
        if p.time_code_hours > 23 or p.time_code_minutes > 59 or p.time_code_seconds > 59:
            return None
        fields += [(p.time_code_hours, 5), (p.time_code_minutes, 6), (1, 1), (p.time_code_seconds, 6)]
    fields.append((int(p.skip_frames), 1))
    skip = p.number_of_frames_to_skip if p.skip_frames else 0
    total = 0
    while p.skip_frames:  # decode_skip_frames' chunks
        chunk = min(skip - total, 15)
        fields.append((chunk, 4))
        total += chunk
        if chunk != 15:
            break
        if total > p.skip_limit:
            return None
    fields.append((p.fap_quant, 5))
    mask = list(p.fap_mask)
    for g in range(NUM_GROUPS):
        kind = p.fap_mask_type[g]
        fields += [(1, 1), (kind, 2)]
        first, stop = GROUP_BOUNDS[g], GROUP_BOUNDS[g + 1]
        if kind in (1, 2):
            mask[first:stop] = group = [bool(m) for m in mask[first:stop]]
            fields += [(int(m), 1) for m in group]
        elif any(bool(m) != (kind == 3) for m in mask[first:stop]):
            return None  # the reference writer would overwrite the group (the encoder's types follow its masks)
    fields += [(p.suggested_gender, 1), (0, 1)]
    fields += [(int(flag), 1) for flag, _, _ in p.new_ranges()]
    ranges = [codes for flag, codes, _ in p.new_ranges() if flag]
    for codes in ranges:
        packed = pack_range_list(tuple(mask), codes)
        if packed is None:
            return None
        fields.append(packed)
    acc = count = 0
    for value, nbits in fields:
        if value < 0 or value >> nbits:
            return None
        acc, count = (acc << nbits) | value, count + nbits
    # One level per model in each segment (the writer's zip would drop extra ones silently)
    if len(p.faps) != sum(mask[2:]) or (mask[0] and len(p.viseme) != 3) or (mask[1] and len(p.expression) != 4):
        return None
    # What the reference's writer leaves in the plane, then begin_intra and decode_ifap
    p.number_of_frames_to_skip = skip
    p.fap_mask[:] = mask
    for codes in ranges:
        store_range_list(tuple(mask), codes)
    st.begin_intra(p)
    slack: list[int] = []
    segments: _Segments = []
    if mask[0]:
        models, mins = st.viseme_i
        value, nbits = _core.encode_segment(models, p.viseme, slack, mins)
        segments.append((count, count + nbits, slack[-1]))
        acc, count = (((acc << nbits) | value) << 1) | p.viseme_def, count + nbits + 1
    if mask[1]:
        models, mins = st.expression_i
        value, nbits = _core.encode_segment(models, p.expression, slack, mins)
        segments.append((count, count + nbits, slack[-1]))
        acc, count = (((acc << nbits) | value) << 2) | (p.init_face << 1) | p.expression_def, count + nbits + 2
    value, nbits = _core.encode_segment(st.low_i_sizes, p.faps, slack, st.low_i_min)
    segments.append((count, count + nbits, slack[-1]))
    p.end = count + nbits  # as fba_object_plane sets it, the plane written from bit 0
    return (acc << nbits) | value, count + nbits, segments


def _compiled_i_payload(
    pp: PlannedPlane,
    st: CodingState,
    fps_fields: tuple[int, int, int],
    time_code: TimeCode | None,
    codes: dict[int, tuple[int, int, int, int]] | None,
    options: EncoderOptions,
) -> PackedPlanes | None:
    """:func:`_i_payload` for the planned I plane ``pp`` by the compiled core (``_fbacore.encode_i_plane``),
    without its FbaPlane: its bits and segments as a run of one plane, and the same changes to ``st``.  None,
    with nothing changed, where the Python path must write it (what _i_payload refuses; range codes that are
    not the layout's FAPs in order)."""
    layout = pp.layout
    if codes is None or tuple(codes) != layout.low_faps:
        return None
    fq = layout.fap_quant
    header = array("q", (*fps_fields, time_code is not None, *(time_code or (0, 0, 0)), pp.skip, MAX_FRAMES))
    got = _core.encode_i_plane(  # type: ignore[misc]  # the caller checked that the compiled core is in use
        header.tobytes(),
        fq,
        _mask_type_bytes(layout.mask, options.partial_mask_type),
        layout.mask_bytes,
        bytes(chain.from_iterable(codes.values())),
        st.codes,
        layout.i_table,
        range_bounds(fq),
        _high_level_lists(fq),
        pp.viseme,
        pp.expression,
        pp.faps,
        pp.defs,
    )
    if got is None:
        return None
    bits, ends, segs, i_max, i_min, p_max, p_min, i_sizes, low_models, high_models = got
    st.set_intra(layout, i_max, i_min, p_max, p_min, i_sizes, low_models, high_models)
    return PackedPlanes(bits, ends, segs)


@lru_cache(maxsize=256)
def _mask_type_bytes(mask: tuple[bool, ...], partial: int) -> bytes:
    return bytes(_mask_types(mask, partial))


def _p_run_payloads(
    run: list[PlannedPlane] | _PRun, st: CodingState, payloads: list[_Payload], segments: list[_Segments | None]
) -> int:
    """:func:`_p_payload` for the P planes ``run`` (records, or a compiled run's buffer) in one call of the
    compiled core (``encode_p_run``), appended to ``payloads`` as one :class:`PackedPlanes` (its segments
    inside: None in ``segments``); returns how many it coded (from the first: it stops before a plane that
    the Python path must code)."""
    layout = st.layout
    vis, vis_min = st.viseme_p if layout.viseme_cols else ([], [])
    expr, expr_min = st.expression_p if layout.expression_cols else ([], [])
    if isinstance(run, _PRun):
        levels: tuple[object, ...] = (run.levels, None, None, run.defs, run.skips)
    else:
        levels = (
            [p.viseme for p in run],
            [p.expression for p in run],
            [p.faps for p in run],
            [p.defs for p in run],
            [p.skip for p in run],
        )
    count, bits, ends, segs = _core.encode_p_run(  # type: ignore[misc]
        vis,
        vis_min,
        expr,
        expr_min,
        st.low_p_models,
        st.low_p_min,
        bool(layout.viseme_cols),
        bool(layout.expression_cols),
        *levels,
        MAX_FRAMES,
    )
    if count:
        payloads.append(PackedPlanes(bits, ends, segs))
        segments.append(None)
    return count


def encode_stream(
    table: FapTable,
    options: EncoderOptions | None = None,
    pattern: StreamParams | None = None,
    source: str | None = None,
) -> EncodeResult:
    """Encode ``table``; see :func:`encode`.  Also returns the stream's parameters and counts."""
    try:
        return _encode_stream(table, options or EncoderOptions(), pattern)
    except InputError as e:
        if e.source is None:
            e.source = source  # name the table in the message
        raise


def _encode_stream(table: FapTable, options: EncoderOptions, pattern: StreamParams | None) -> EncodeResult:
    if table.num_frames == 0:
        raise InputError("an empty table cannot be coded: the frame rate travels in the I planes")
    fps_fields = fields_from_fps(table.fps)
    planned: _Planned = _plan(table, options) if pattern is None else list(plan(table, options, pattern))
    codes = _range_codes(planned, options)
    st = CodingState()
    payloads: list[_Payload] = []
    segments: list[_Segments | None] = []
    i = index = 0  # the item of ``planned`` and the number of its first plane
    fast_runs = FAST_P_PLANES and _core.encode_p_run is not None
    while i < len(planned):
        item = planned[i]
        if isinstance(item, _PRun):
            # The run in one call; it stops before a plane that _p_payload or the syntax path must code:
            # the rest of the run then goes plane by plane, through the code below.
            done = _p_run_payloads(item, st, payloads, segments) if fast_runs and st.intra_seen else 0
            if done == len(item.frames):
                i, index = i + 1, index + done
                continue
            planned[i : i + 1] = item.planes()
            i, index = i + done, index + done
            item = planned[i]
        pp = item
        assert isinstance(pp, PlannedPlane)
        if fast_runs and not pp.is_intra and st.intra_seen:
            # The P planes up to the next I plane or run in one call, as above.
            records, stop = [pp], i + 1
            while stop < len(planned):
                later = planned[stop]
                if not isinstance(later, PlannedPlane) or later.is_intra:
                    break
                records.append(later)
                stop += 1
            done = _p_run_payloads(records, st, payloads, segments)
            i, index = i + done, index + done
            if i == stop:
                continue
            pp = records[done]
        time_code = time_code_for(Fraction(pp.frame) / table.fps) if options.time_codes and pp.is_intra else None
        if pp.is_intra and FAST_I_PLANES and _core.encode_i_plane is not None:
            packed = _compiled_i_payload(pp, st, fps_fields, time_code, codes.get(index), options)
            if packed is not None:
                payloads.append(packed)
                segments.append(None)
                i, index = i + 1, index + 1
                continue
        fast = _p_payload(pp, st) if FAST_P_PLANES and not pp.is_intra else None
        if fast is None:
            plane = _syntax_plane(index, pp, fps_fields, time_code, codes.get(index), options)
            fast = _i_payload(plane, st) if FAST_I_PLANES and pp.is_intra else None
        if fast is None:
            writer = BitWriter()
            io = SyntaxWriter(writer)
            io.segments = []
            fba_object_plane(io, st, plane)
            payloads.append(writer.bits_from(0))
            segments.append(io.segments)
        else:
            payloads.append(fast[:2])
            segments.append(fast[2])
        i, index = i + 1, index + 1
    # Per plane: a compiled run's planes at once (a stream has thousands of planes).
    frames: list[int] = []
    intra_list: list[bool] = []
    fap_quants: list[int] = []
    symbols = 0
    for item in planned:
        if isinstance(item, _PRun):
            count, layout = len(item.frames), item.layout
            frames += item.frames
            intra_list += repeat(False, count)
            fap_quants += repeat(layout.fap_quant, count)
            symbols += count * item.symbols_per_plane
        else:
            frames.append(item.frame)
            intra_list.append(item.is_intra)
            fap_quants.append(item.layout.fap_quant)
            symbols += len(item.faps) + len(item.viseme) + len(item.expression)
    intra_flags = tuple(intra_list)
    starts = [options.plane_start_codes == "all"] * len(frames)
    if options.plane_start_codes == "intra":
        starts = list(intra_flags)
    boundaries: list[int] = []
    stops: list[LegacyStop] = []
    spans: _Spans = array("q")
    data = _assemble(payloads, starts, options, boundaries, segments, stops, spans)
    # Each layout once (planes share their I plane's layout object): checking every plane's mask was a
    # seventh of a long stream's encode.
    distinct_masks = [layout.mask for layout in {id(p.layout): p.layout for p in planned}.values()]
    params = StreamParams(
        fps=table.fps,
        num_frames=table.num_frames,
        plane_frames=tuple(frames),
        intra=intra_flags,
        fap_quant=tuple(fap_quants),
        header=options.header,
        plane_start_codes=tuple(starts),
        time_codes=options.time_codes,
        profile_and_level_indication=options.profile_and_level_indication if options.header == "vos" else None,
        partial_mask_type=options.partial_mask_type if any(_has_partial_group(m) for m in distinct_masks) else 1,
    )
    intra = sum(intra_flags)
    return EncodeResult(data, params, len(frames), intra, symbols, tuple(boundaries), tuple(stops), SegmentSpans(spans))


def encode(
    table: FapTable,
    options: EncoderOptions | None = None,
    pattern: StreamParams | None = None,
    source: str | None = None,
) -> bytes:
    """(fba.md s5-s7) The FBA elementary stream (.fba) of ``table``.

    Args:
        table: the frames to code; its frame rate must be expressible (F + S/16, optionally x 1000/1001).
        options: see :class:`EncoderOptions`.
        pattern: code with this plane pattern (from a decoded stream's ``params``) instead of choosing.
        source: the table's name, for error messages.

    Raises:
        InputError: a value that no coded range can hold (naming frame and FAP, suggesting a fap_quant),
            an inexpressible frame rate, an empty table, or a pattern that does not fit.
    """
    return encode_stream(table, options, pattern, source).data


def _assemble(
    payloads: list[_Payload],
    starts: list[bool],
    options: EncoderOptions,
    plane_bits: list[int] | None = None,
    segments: list[_Segments | None] | None = None,
    stops: list[LegacyStop] | None = None,
    spans_out: _Spans | None = None,
) -> bytes:
    """Headers, planes with the chosen start codes, end code (``starts``: one a plane, a :class:`PackedPlanes`
    counting its planes; ``plane_bits`` receives where each plane starts, ``spans_out`` where each segment is
    in the result).

    A plane without a start code whose first bits would read as a start-code prefix at the decoder's
    byte-aligned check gets a start code after all (the syntax allows one before any plane).

    With ``segments`` (each payload's segments), no segment end is left where a reference-derived decoder
    would stop (:mod:`.legacy`) if a legal choice avoids it: first the other flush (:func:`_legacy_safe`),
    else, at the end of a plane whose successor has a start code only by the "intra" policy, that start
    code is left out (the plane header's is_intra '1' then ends the zero run).  ``stops`` receives those
    that remain (spec_notes "Legacy decoders": when no legal choice exists).
    """
    forced: set[int] = set()  # planes whose start code prevents an emulation: never left out
    dropped: set[int] = set()  # planes whose start code was left out: never added back for a legacy stop
    while True:
        out = BitWriter()
        io = SyntaxWriter(out)
        header = StreamHeader(style=options.header, profile_and_level_indication=options.profile_and_level_indication)
        if options.header == "vos":
            visual_object_sequence_start(io, header)
        if options.header in ("vos", "vo"):
            visual_object(io, header)
        io.path.append("fba_object")
        io.u("fba_object_start_code", 32, FBA_OBJECT_START_CODE)
        boundaries, spans = _write_planes(out, payloads, starts, segments)
        next_start_code(io)
        io.u("visual_object_sequence_end_code", 32, VISUAL_OBJECT_SEQUENCE_END_CODE)
        data = out.getvalue()
        emulated = _first_emulation(data, boundaries, starts)
        if emulated is not None:
            starts[emulated] = True
            forced.add(emulated)
            continue
        left: list[LegacyStop] = []
        if len(spans):
            data, left = _legacy_safe(data, spans)
            plane_at = {pos: i for i, pos in enumerate(boundaries)} if left else {}  # rarely any stops
            optional = [
                plane_at[s.end]
                for s in left
                if s.end in plane_at
                and s.zeros < ZERO_RUN_LIMIT  # 22 zeros: the very next bit is checked, whatever it is
                and options.plane_start_codes == "intra"
                and starts[plane_at[s.end]]
                and plane_at[s.end] not in forced | dropped
            ]
            if optional:
                starts[optional[0]] = False
                dropped.add(optional[0])
                continue
        if plane_bits is not None:
            plane_bits[:] = boundaries
        if stops is not None:
            stops[:] = left
        if spans_out is not None:
            spans_out[:] = spans
        return data


def _write_planes(
    out: BitWriter, payloads: list[_Payload], starts: list[bool], segments: list[_Segments | None] | None
) -> tuple[list[int], _Spans]:
    """The planes after what ``out`` holds, each after its start code if ``starts`` says so; returns where each
    plane starts and where each segment is (empty without ``segments``).  On the compiled core one call joins
    them (``join_planes``), where the planes start at a byte boundary, as they do after fba_object_start_code."""
    compiled = _core.join_planes
    base = out.tell()
    if compiled is not None and base % 8 == 0:
        got = compiled(payloads, starts, segments, base)
        if got is not NotImplemented:
            data, nbits, joined_boundaries, joined_spans = got
            out.write_bytes(data, nbits)
            return joined_boundaries, array("q", joined_spans)
    boundaries = []
    spans: _Spans = array("q")
    plane = 0
    for index, item in enumerate(payloads):
        if isinstance(item, PackedPlanes):
            planes = item.planes()
        elif segments is None:
            planes = [(item, [])]
        else:
            plane_segs = segments[index]
            if plane_segs is None:  # only a PackedPlanes holds its own
                raise UsageError(f"payload {index}: a plane without its segments")
            planes = [(item, plane_segs)]
        for payload, plane_segments in planes:
            boundaries.append(out.tell())
            if starts[plane]:  # next_start_code() stuffing (a 0, then 1s to the byte boundary) and the start code
                count = 8 - (out.tell() & 7)
                out.write_u((((1 << (count - 1)) - 1) << 32) | FBA_OBJECT_PLANE_START_CODE, count + 32)
            plane += 1
            if segments is not None:
                at = out.tell()
                for a, b, slack in plane_segments:
                    spans.extend((at + a, at + b, slack))
            out.write_u(*payload)
    return boundaries, spans


def _first_emulation(data: bytes, boundaries: list[int], starts: list[bool]) -> int | None:
    """The first plane without a start code whose first bits read as a start-code prefix at the decoder's
    byte-aligned check, or None: the decoder looks for the prefix 0x000001 at the byte boundary after the
    plane's first bit (``nextbits_bytealigned()``).  Found from the prefixes in ``data``, which are few (the
    start codes themselves), rather than by looking at every plane."""
    prefix = START_CODE_PREFIX.to_bytes(3, "big")
    prefixes = set()  # the bytes at which a start-code prefix begins
    at = data.find(prefix)
    while at >= 0:
        prefixes.add(at)
        at = data.find(prefix, at + 1)
    # The planes whose check reads from byte p start in byte p - 1: bits 8 (p - 1) .. 8 p - 1 (boundaries ascend).
    found = [
        i
        for p in prefixes
        for i in range(bisect_left(boundaries, 8 * (p - 1)), bisect_left(boundaries, 8 * p))
        if not starts[i]
    ]
    return min(found, default=None)


def _legacy_safe(data: bytes, spans: _Spans) -> tuple[bytes, list[LegacyStop]]:
    """``data`` with the other legal flush at every segment end where a reference-derived decoder would
    stop, and the stops no flush avoids.

    The flush "1 0...0" becomes "1 0...01" (:func:`.arith.flush_slack`): the same length and stuffing,
    the symbols decode as before when the 14 bits after the segment, as a number, are at most the slack,
    and the segment now ends in a '1', so no decoder's zero run can reach 22 in its look-ahead.  Segments
    are taken last first, so that the bits after each one are final when its flush is chosen (a short
    segment may lie within the look-ahead of the one before it); a '1' more never makes a stop elsewhere,
    nor a start-code prefix (the changed bit has at most 22 zeros before it).
    """
    out: bytearray | None = None
    left: list[LegacyStop] = []
    screen = _core.zero_tails
    # Only a segment ending in MIN_ZEROS zeros can be reported, and a segment's own bits never change here
    # (a flush changed is a later segment's): the compiled core screens them all at once.
    candidates = None if screen is None else screen(data, spans, MIN_ZEROS)
    if candidates is None or candidates is NotImplemented:
        candidates = range(len(spans) // 3)
    for start, end, slack in reversed([(spans[3 * i], spans[3 * i + 1], spans[3 * i + 2]) for i in candidates]):
        if slack < 0:  # the flush "0 1...1" ends in a '1'
            continue
        buf = data if out is None else out
        stop = legacy_stop(buf, start, end)
        if stop is None:
            continue
        if peek_bits(buf, end, LOOKAHEAD_BITS) <= slack:
            if out is None:
                out = bytearray(data)
            out[(end - 1) >> 3] |= 0x80 >> ((end - 1) & 7)
        else:
            left.append(stop)
    left.reverse()
    return (data if out is None else bytes(out)), left
