"""The decoder's fast path for P planes: the same results and errors as the generic syntax path, faster.

:class:`FastPPlanes` is a base class of :class:`~.stream_decoder.StreamDecoder` and works on its state;
``stream_decoder.FAST_P_PLANES = False`` turns it off (the generic path is the reference, and
tests/fba/test_fast_paths.py compares the two).
"""

from __future__ import annotations

from typing import Any, NoReturn

from ...bits import BitReader
from ...errors import InputError
from . import core as _core
from .constants import FAP_PARAMSET_MASK
from .layout import INT32, ReconstructionError, apply_levels
from .planes import PlaneInfo, Rows, too_many_frames
from .syntax import CodingState, SyntaxReader

__all__ = ["FastPPlanes"]


class _EndOfPlane(Exception):
    """A 1-bit field of a P plane lies past the end of the data (the fast path's signal)."""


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
    infos: list[PlaneInfo]
    infos_dropped: int
    next_frame: int
    max_frames: int
    input_bytes: int
    _fast_run: tuple[object, list[list[Any]], list[list[int]]] | None  # see _fast_tables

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
