"""The decoder's fast path for P planes: the same results and errors as the generic syntax path, faster.

:class:`FastPPlanes` is a base class of :class:`~.stream_decoder.StreamDecoder` and works on its state;
``stream_decoder.FAST_P_PLANES = False`` turns it off (the generic path is the reference, and
tests/fba/test_fast_paths.py compares the two).
"""

from __future__ import annotations

from itertools import repeat
from typing import Any, NoReturn

import mpeg4fa.codecs.fba.core as _core  # a module reference: core.select() rebinds its functions

from ...bits import BitReader
from ...errors import InputError
from .constants import FAP_PARAMSET_MASK
from .layout import INT32, ReconstructionError, apply_levels
from .planes import PlaneInfo, PlaneRecords, Rows, too_many_frames
from .syntax import CodingState, SyntaxReader

__all__ = ["FastPPlanes"]


class _EndOfPlane(Exception):
    """A 1-bit field of a P plane lies past the end of the data (the fast path's signal)."""


_PENDING_ERROR = 1  # the compiled core's hand-backs (_fbacore.c decode_p_run): an error in a plane's segments
_WHERE: tuple[tuple[str, str] | None, ...] = (  # _fbacore.c's AT_* codes: where, as in _fast_p_plane
    None,
    ("decode_viseme", "viseme_segment"),
    ("decode_viseme", "viseme_def"),
    ("decode_expression", "expression_segment"),
    ("decode_expression", "init_face"),
    ("decode_expression", "expression_def"),
)


def _peek(data: bytes, pos: int, count: int) -> int:
    """``count`` bits from bit ``pos`` (which the caller has checked are there)."""
    last = (pos + count + 7) >> 3
    return (int.from_bytes(data[pos >> 3 : last], "big") >> ((last << 3) - pos - count)) & ((1 << count) - 1)


class FastPPlanes:
    """P planes decoded without the generic syntax machinery, on the state of the decoder it is a base of."""

    bits: BitReader
    io: SyntaxReader
    st: CodingState
    recon: list[int]
    rows: Rows
    infos: PlaneRecords
    infos_dropped: int
    next_frame: int
    max_frames: int
    input_bytes: int
    _fast_run: tuple[object, list[list[Any]], list[list[int]]] | None  # see _fast_tables
    _compiled_tables: tuple[object, list[int], list[int]] | None = None  # see _compiled_tables_for
    _pending: tuple[Any, ...] | None = None  # a plane the compiled core handed back (_compiled_p_run)

    def _fast_p_plane(self, start_code_seen: bool) -> bool:
        """A P plane, decoded without the generic syntax machinery; False (nothing read) if it is not one.

        The same steps as :meth:`~.stream_decoder.StreamDecoder._plane` for a P plane, in the same order, with
        the same results and errors: the header is parsed first and anything unusual in it (an I plane, a BAP or
        reserved mask, bad stuffing, too few bits) hands the plane to the reference path before any state has
        changed; errors in the segments and after them are raised with the reference's messages, bit offsets and
        paths.
        """
        st, bits, io = self.st, self.bits, self.io
        if io.trace is not None or io.segments is not None or not st.intra_seen:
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
                if skip > self.max_frames - self.next_frame - 1:  # the reference path raises its error
                    return False
        index = self.infos_dropped + len(self.infos)
        layout = st.layout
        vis: list[int] = []  # the viseme and expression symbols
        expr: list[int] = []
        viseme_def = init_face = expression_def = 0
        segment: tuple[str, str] | None = None  # where an error happens: (structure, element) in the reference
        at = pos
        try:
            if layout.viseme_cols:
                segment = ("decode_viseme", "viseme_segment")
                vis, pos = _core.decode_segment(data, nbits, pos, st.viseme_p[0])
                segment, at = ("decode_viseme", "viseme_def"), pos
                if pos >= nbits:
                    raise _EndOfPlane
                viseme_def = (data[pos >> 3] >> (7 - (pos & 7))) & 1
                pos += 1
            if layout.expression_cols:
                segment, at = ("decode_expression", "expression_segment"), pos
                expr, pos = _core.decode_segment(data, nbits, pos, st.expression_p[0])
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
            got, pos = _core.decode_segment(data, nbits, pos, st.low_p_models)
        except (InputError, _EndOfPlane) as e:
            self._fast_error(e, index, segment, at)
        self._fast_p_finish(start, pos, skip, vis, expr, got, (viseme_def, init_face, expression_def), start_code_seen)
        return True

    def _fast_p_finish(
        self,
        start: int,
        pos: int,
        skip: int,
        vis: list[int],
        expr: list[int],
        got: list[int],
        defs: tuple[int, int, int],
        start_code_seen: bool,
    ) -> None:
        """The rest of a P plane once its segments are read (from bit ``start`` to ``pos``): the levels applied
        to the state, the frame counted, the plane recorded."""
        st, bits, io = self.st, self.bits, self.io
        index = self.infos_dropped + len(self.infos)
        layout = st.layout
        recon = self.recon
        run = self._fast_run
        if run is None or run[0] is not st.low_p_min:
            run = self._fast_tables()
        viseme_def, init_face, expression_def = defs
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
        if self.next_frame > self.max_frames:
            raise too_many_frames(bits.source, start, index, self.max_frames, self.input_bytes)
        self.rows.add(frame, skip + 1, layout.mask, recon)
        self.infos.append(PlaneInfo(index, frame, start, pos, False, layout.fap_quant, skip, start_code_seen, None))

    def _compiled_p_run(self, start_code_seen: bool) -> bool:
        """A run of P planes from here, decoded by the compiled core in one call; False if it took none.

        The core stops before any plane it does not decode as :meth:`_fast_p_plane` would (I planes, other
        start codes, the end of the stream), and hands back a plane whose segments fail or whose levels need
        the reference checks (``pending``, with what it read).  Such a plane is finished here, by the same
        code as in :meth:`_fast_p_plane`, when the decoder reaches it: so its boundary (for ``--resync``),
        index, errors and state are the Python path's.
        """
        run_p = _core.decode_p_run
        st, bits, io = self.st, self.bits, self.io
        if run_p is None or io.trace is not None or io.segments is not None or not st.intra_seen:
            return False
        pending = self._pending
        if pending is not None:
            self._pending = None
            if pending[1] != bits.tell():  # the decoder comes here next, whatever the plane holds
                raise AssertionError(f"a plane handed back at bit {pending[1]} was not reached")
            self._finish_pending(pending)
            return True
        tables = self._compiled_tables
        if tables is None or tables[0] is not st.low_p_min:
            tables = self._compiled_tables_for()
        layout = st.layout
        vis_models = st.viseme_p[0] if layout.viseme_cols else []
        expr_models = st.expression_p[0] if layout.expression_cols else []
        rows, infos = self.rows, self.infos
        pos, records, frames, counts, pending, self.next_frame = run_p(
            bits.data,
            bits.nbits,
            bits.tell(),
            start_code_seen,
            vis_models,
            expr_models,
            st.low_p_models,
            tables[1],
            tables[2],
            self.recon,
            rows.values,  # the run's states are appended to it
            self.next_frame,
            self.max_frames,
            self.infos_dropped + len(infos),
            layout.fap_quant,
        )
        count = len(frames)
        if count:
            infos.extend_packed(records)
            rows.frames += frames
            rows.counts += counts
            rows.masks += repeat(layout.mask, count)
        bits.seek(pos)
        if pending is not None:
            if not count:
                self._finish_pending(pending)
                return True
            self._pending = pending  # the plane after those decoded: finished when the decoder gets there
        return count > 0

    def _finish_pending(self, pending: tuple[Any, ...]) -> None:
        """Finish the plane the compiled core handed back: raise its error, or apply its levels."""
        kind, start = pending[0], pending[1]
        if kind == _PENDING_ERROR:
            _, _, error, where, at, _seen = pending
            index = self.infos_dropped + len(self.infos)
            self._fast_error(_EndOfPlane() if error is None else error, index, _WHERE[where], at)
        _, _, end, skip, vis, expr, got, defs, seen = pending
        self._fast_p_finish(start, end, skip, vis, expr, got, defs, bool(seen))

    def _compiled_tables_for(self) -> tuple[object, list[int], list[int]]:
        """:meth:`_fast_tables` flattened for the compiled core: (column, multiplier, base, has bounds, min,
        max) per high-level symbol, (column, multiplier, base) per low-level one."""
        run = self._fast_run
        if run is None or run[0] is not self.st.low_p_min:
            run = self._fast_tables()
        high: list[int] = []
        for col, mult, base, bounds in run[1]:
            high += [col, mult, base, 1, *bounds] if bounds is not None else [col, mult, base, 0, 0, 0]
        low = [x for entry in run[2] for x in entry]
        self._compiled_tables = (run[0], high, low)
        return self._compiled_tables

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
