"""Quantisation and coded ranges of the predictive FAP coding mode (fba.md s5 [VE] quant/dequant,
[VD] decode_new_minmax, decode_viseme/decode_expression).

All ranges here are in the *quantised* domain (the integers the arithmetic coder sees).  A low-level FAP
``n`` is quantised with step ``QP[n] * fap_quant``; the quantised high-level fields (viseme_blend and the
two expression intensities) with step ``fap_quant``; a step of 0 means lossless (``fap_quant = 0``).
"""

from __future__ import annotations

from functools import cache

from ...face.tables import HIGH_LEVEL_FIELDS
from .constants import MAX_RANGE_CODE, QP, RANGE_DELTA

__all__ = [
    "code_for_range",
    "codes_for_ranges",
    "dequant",
    "fap_step",
    "field_step",
    "fits_at",
    "high_level_ranges",
    "max_level",
    "quant",
    "range_bounds",
    "range_from_code",
    "suggest_fap_quant",
]


def quant(x: int, qstep: int) -> int:
    """(fba.md s5 [VE] quant) Round ``x / qstep`` half toward zero at ``|x| <= qstep // 2``, else up."""
    if not qstep:
        return x
    a = -x if x < 0 else x
    level = 0 if a <= qstep >> 1 else (a + (qstep >> 1)) // qstep
    return -level if x < 0 else level


def dequant(q: int, qstep: int) -> int:
    """(fba.md s5 [VD] dequant)."""
    return q * qstep if qstep else q


def fap_step(fap_number: int, fap_quant: int) -> int:
    """The quantisation step of low-level FAP ``fap_number`` (3..68)."""
    return QP[fap_number - 1] * fap_quant


def field_step(column: int, fap_quant: int) -> int:
    """The step of high-level table column ``column`` (0..9): ``fap_quant`` if quantised, else 0."""
    return fap_quant if HIGH_LEVEL_FIELDS[column].quantised else 0


def _divisor(fap_quant: int) -> int:
    return fap_quant if fap_quant else 1  # [VD] scaler: fap_quant = 0 divides by 1


def range_from_code(code: int, fap_quant: int) -> int:
    """(fba.md s5 [VD] decode_new_minmax) The magnitude of a range bound: ``code * 60 / fap_quant``."""
    return code * RANGE_DELTA // _divisor(fap_quant)


@cache
def range_bounds(fap_quant: int) -> tuple[int, ...]:
    """:func:`range_from_code` of every 5-bit code at ``fap_quant`` (an I plane looks up four per FAP)."""
    return tuple(range_from_code(code, fap_quant) for code in range(MAX_RANGE_CODE + 1))


def code_for_range(level: int, fap_quant: int) -> int | None:
    """The smallest 5-bit range code whose bound is at least ``level`` (>= 0), or None if none is."""
    code = -(-level * _divisor(fap_quant) // RANGE_DELTA)
    return code if code <= MAX_RANGE_CODE else None


def codes_for_ranges(levels: list[int], fap_quant: int) -> list[int]:
    """:func:`code_for_range` of each of ``levels`` (each >= 0) at once (an I plane needs four per FAP).

    Raises :class:`ValueError` for a level that no code reaches (past :func:`max_level`)."""
    divisor = _divisor(fap_quant)
    codes = [-(-level * divisor // RANGE_DELTA) for level in levels]
    if codes and max(codes) > MAX_RANGE_CODE:
        raise ValueError(f"a level of {max(levels)} has no range code at fap_quant {fap_quant}")
    return codes


def max_level(fap_quant: int) -> int:
    """The largest magnitude any low-level range can reach at this ``fap_quant`` (range code 31)."""
    return range_from_code(MAX_RANGE_CODE, fap_quant)


@cache  # 32 fap_quant values: one result each, the same object (the P-level tables are keyed on it)
def high_level_ranges(fap_quant: int) -> tuple[tuple[tuple[int, int], ...], tuple[tuple[int, int], ...]]:
    """I-plane and P-plane ranges of the 7 coded high-level symbols (fba.md s4 [VD] init()/plane_data).

    The select fields are not quantised: I 0..14 / 0..6, P -14..14 / -6..6.  The quantised fields (blend,
    intensities) span ``R = (63 + fap_quant // 2) // fap_quant`` levels, or 63 when ``fap_quant = 0``.
    """
    intra: list[tuple[int, int]] = []
    inter: list[tuple[int, int]] = []
    for f in HIGH_LEVEL_FIELDS:
        if f.symbol is None:
            continue
        assert f.p_min is not None and f.p_max is not None
        if f.quantised and fap_quant:
            r = (f.i_max + fap_quant // 2) // fap_quant
            intra.append((0, r))
            inter.append((-r, r))
        else:
            intra.append((f.i_min, f.i_max))
            inter.append((f.p_min, f.p_max))
    return tuple(intra), tuple(inter)


def fits_at(values: dict[int, tuple[int, int]], fap_quant: int) -> bool:
    """Whether every low-level FAP value range ``{fap: (min, max)}`` can be sent in an I plane."""
    limit = max_level(fap_quant)
    for number, (low, high) in values.items():
        step = fap_step(number, fap_quant)
        if abs(quant(low, step)) > limit or abs(quant(high, step)) > limit:
            return False
    return True


def suggest_fap_quant(values: dict[int, tuple[int, int]]) -> int | None:
    """The smallest fap_quant (0..31) at which all values fit an I plane's range syntax, if any."""
    for fap_quant in range(MAX_RANGE_CODE + 1):
        if fits_at(values, fap_quant):
            return fap_quant
    return None
