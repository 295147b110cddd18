"""Which table columns a plane codes, with which steps, and how levels become values (fba.md s4, s5).

Encoder and decoder both reconstruct through :func:`apply_levels`, so the encoder's prediction is exactly
the decoder's state (closed loop, no drift).
"""

from __future__ import annotations

from array import array
from collections.abc import Sequence
from dataclasses import dataclass, field

import mpeg4fa.codecs.fba.core as _core  # a module reference: core.select() rebinds its functions

from ...face.tables import HIGH_LEVEL_FIELDS, NUM_FAPS
from ...table.fap_table import field_slice
from .constants import LOW_LEVEL_FAPS
from .quant import dequant, fap_step, field_step

__all__ = ["INT32", "Layout", "ReconstructionError", "apply_levels", "apply_p_levels", "layout_for"]

INT32 = (-(2**31), 2**31 - 1)
_SELECT_RANGES = {i: (f.i_min, f.i_max) for i, f in enumerate(HIGH_LEVEL_FIELDS) if not f.quantised}


class ReconstructionError(ValueError):
    """A decoded value is impossible (a select out of range, a FAP beyond 32 bits); ``column`` says which."""

    def __init__(self, message: str, column: int) -> None:
        super().__init__(message)
        self.column = column


@dataclass(frozen=True, slots=True)
class Layout:
    """The coded fields of the planes from one I plane to the next."""

    fap_quant: int
    mask: tuple[bool, ...]
    viseme_cols: tuple[int, ...]  # (0, 1, 2) when FAP 1 is masked
    viseme_steps: tuple[int, ...]
    expression_cols: tuple[int, ...]  # (4, 5, 6, 7) when FAP 2 is masked
    expression_steps: tuple[int, ...]
    low_faps: tuple[int, ...]
    low_cols: tuple[int, ...]
    low_steps: tuple[int, ...]
    # Derived once per layout for the P-plane fast path: per high-level column (column, multiplier,
    # select bounds or None) and the low-level multipliers (the step, or 1 when lossless).
    p_high: tuple[tuple[int, int, tuple[int, int] | None], ...] = field(default=(), compare=False, repr=False)
    low_mults: tuple[int, ...] = field(default=(), compare=False, repr=False)
    # The same, flattened for the compiled core (_fbacore.apply_p_levels): (column, multiplier, 0, has bounds,
    # min, max) per high-level column, (column, multiplier, 0) per low-level one.
    p_tables: tuple[list[int], list[int]] = field(default=((), ()), compare=False, repr=False)  # type: ignore[assignment]
    # The mask as 68 bytes 0/1, as a numpy bool row's buffer (the compiled planner compares frames with it).
    mask_bytes: bytes = field(default=b"", compare=False, repr=False)
    # For the compiled I planes (_fbacore.i_plane_body and encode_i_plane), int64s: the viseme and expression
    # symbols' counts and the low-level FAPs', then (column, step) per high-level symbol and (FAP number,
    # column, step) per FAP.
    i_table: bytes = field(default=b"", compare=False, repr=False)
    # The I-plane quantiser's tables for the compiled core (_fbacore.p_levels with a zero state): (column, step,
    # no range) per high-level field, (column, step, step >> 1) per low-level FAP, and the viseme's count.
    i_quant: tuple[list[int], list[int], int] = field(default=((), (), 0), compare=False, repr=False)  # type: ignore[assignment]


_LAYOUTS: dict[tuple[tuple[bool, ...] | bytes, int], Layout] = {}


def layout_for(mask: Sequence[bool], fap_quant: int) -> Layout:
    """The layout of a run of planes with this mask (68 FAPs) and fap_quant (cached: one per I plane).

    ``mask`` may be the 68 bytes 0/1 of the compiled I-plane header, cached as they are."""
    key = (
        (mask, fap_quant)
        if type(mask) is bytes and len(mask) == NUM_FAPS
        else (tuple(map(bool, mask[:NUM_FAPS])), fap_quant)
    )
    layout = _LAYOUTS.get(key)
    if layout is None:
        layout = _make_layout(mask, fap_quant)
        if len(_LAYOUTS) >= 1024:  # bounded; the oldest goes, so that a long process still shares new ones
            del _LAYOUTS[next(iter(_LAYOUTS))]
        _LAYOUTS[key] = layout
    return layout


def _make_layout(mask: Sequence[bool], fap_quant: int) -> Layout:
    viseme_cols = (0, 1, 2) if mask[0] else ()
    expression_cols = (4, 5, 6, 7) if mask[1] else ()
    low = tuple(n for n in LOW_LEVEL_FAPS if mask[n - 1])
    low_steps = tuple(fap_step(n, fap_quant) for n in low)
    high_cols = viseme_cols + expression_cols
    low_cols = tuple(field_slice(n).start for n in low)
    p_high = tuple((c, field_step(c, fap_quant) or 1, _SELECT_RANGES.get(c)) for c in high_cols)
    low_mults = tuple(step or 1 for step in low_steps)
    return Layout(
        fap_quant=fap_quant,
        mask=tuple(bool(m) for m in mask[:NUM_FAPS]),
        viseme_cols=viseme_cols,
        viseme_steps=tuple(field_step(c, fap_quant) for c in viseme_cols),
        expression_cols=expression_cols,
        expression_steps=tuple(field_step(c, fap_quant) for c in expression_cols),
        low_faps=low,
        low_cols=low_cols,
        low_steps=low_steps,
        p_high=p_high,
        low_mults=low_mults,
        p_tables=_flat_tables(p_high, low_cols, low_mults),
        mask_bytes=bytes(bool(m) for m in mask[:NUM_FAPS]),
        i_table=_i_table(len(viseme_cols), high_cols, fap_quant, low, low_cols, low_steps),
        i_quant=(
            [v for c in high_cols for v in (c, field_step(c, fap_quant), -_UNLIMITED, _UNLIMITED)],
            [v for c, step in zip(low_cols, low_steps) for v in (c, step, step >> 1)],
            len(viseme_cols),
        ),
    )


_UNLIMITED = 1 << 40  # an I plane's high-level levels are not range-checked by its quantiser (_i_levels)


def _i_table(
    nvis: int,
    high_cols: tuple[int, ...],
    fap_quant: int,
    low: tuple[int, ...],
    low_cols: tuple[int, ...],
    steps: tuple[int, ...],
) -> bytes:
    table = [nvis, len(high_cols) - nvis, len(low)]
    table += [v for c in high_cols for v in (c, field_step(c, fap_quant))]
    table += [v for entry in zip(low, low_cols, steps) for v in entry]
    return array("q", table).tobytes()


def _flat_tables(
    p_high: tuple[tuple[int, int, tuple[int, int] | None], ...], low_cols: tuple[int, ...], low_mults: tuple[int, ...]
) -> tuple[list[int], list[int]]:
    high: list[int] = []
    for col, mult, bounds in p_high:
        high += (col, mult, 0, 1, *bounds) if bounds is not None else (col, mult, 0, 0, 0, 0)
    return high, [v for col, mult in zip(low_cols, low_mults) for v in (col, mult, 0)]


def apply_levels(
    layout: Layout,
    is_intra: bool,
    viseme: Sequence[int],
    expression: Sequence[int],
    defs: tuple[int, int, int],
    faps: Sequence[int],
    recon: list[int],
) -> None:
    """(fba.md s5 [VD] dequant/recon) Update the decoder state ``recon`` (76 columns) with one plane.

    I planes set ``dequant(q)``; P planes add it to the previous reconstructed value.  ``defs`` are
    viseme_def, init_face, expression_def (sent as is).

    Raises:
        ReconstructionError: a select field leaves its range, or a value leaves 32 bits.
    """
    for cols, steps, levels in (
        (layout.viseme_cols, layout.viseme_steps, viseme),
        (layout.expression_cols, layout.expression_steps, expression),
    ):
        for col, step, q in zip(cols, steps, levels):
            value = dequant(q, step) if is_intra else recon[col] + dequant(q, step)
            bounds = _SELECT_RANGES.get(col)
            if bounds is not None and not bounds[0] <= value <= bounds[1]:
                raise ReconstructionError(
                    f"{HIGH_LEVEL_FIELDS[col].name} reconstructs to {value}, outside {bounds[0]}..{bounds[1]}",
                    col,
                )
            recon[col] = value
    if layout.viseme_cols:
        recon[3] = defs[0]
    if layout.expression_cols:
        recon[8] = defs[1]
        recon[9] = defs[2]
    low, high = INT32
    if is_intra:
        for col, step, q in zip(layout.low_cols, layout.low_steps, faps):
            recon[col] = q * step if step else q
    else:
        for col, step, q in zip(layout.low_cols, layout.low_steps, faps):
            value = recon[col] + (q * step if step else q)
            if not low <= value <= high:
                raise ReconstructionError(f"the value reconstructs to {value}, beyond 32 bits", col)
            recon[col] = value


def apply_p_levels(
    layout: Layout,
    viseme: Sequence[int],
    expression: Sequence[int],
    defs: tuple[int, int, int],
    faps: Sequence[int],
    recon: list[int],
) -> None:
    """:func:`apply_levels` for a P plane, with the same result and the same errors, faster.

    Every new value is computed and checked before ``recon`` changes; when a check fails the reference
    :func:`apply_levels` runs instead, so the error (and the state it leaves) is the reference's.
    """
    compiled = _core.apply_p_levels
    if compiled is not None:
        high_table, low_table = layout.p_tables
        done = compiled(
            recon,
            high_table,
            low_table,
            viseme,
            expression,
            faps,
            defs,
            bool(layout.viseme_cols),
            bool(layout.expression_cols),
        )
        if done is not NotImplemented:
            if not done:  # a check failed: the reference raises its error
                apply_levels(layout, False, viseme, expression, defs, faps, recon)
            return
    high = [recon[col] + q * mult for (col, mult, _), q in zip(layout.p_high, (*viseme, *expression))]
    for (_, _, bounds), value in zip(layout.p_high, high):
        if bounds is not None and not bounds[0] <= value <= bounds[1]:
            apply_levels(layout, False, viseme, expression, defs, faps, recon)
            return
    low = [recon[col] + q * mult for col, mult, q in zip(layout.low_cols, layout.low_mults, faps)]
    if low and (min(low) < INT32[0] or max(low) > INT32[1]):
        apply_levels(layout, False, viseme, expression, defs, faps, recon)
        return
    for (col, _, _), value in zip(layout.p_high, high):
        recon[col] = value
    if layout.viseme_cols:
        recon[3] = defs[0]
    if layout.expression_cols:
        recon[8] = defs[1]
        recon[9] = defs[2]
    for col, value in zip(layout.low_cols, low):
        recon[col] = value
