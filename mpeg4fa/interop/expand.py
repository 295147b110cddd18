"""High-level FAPs to low-level FAPs, for players that ignore FAP 1 (viseme) and FAP 2 (expression).

Tables (project-designed, ``interop/data/viseme_faps.csv`` and ``expression_faps.csv``): per viseme the
values of FAPs 3-18, 51-60 and the tongue's 44-46 at full weight; per expression a set of low-level FAPs at
intensity 63.

- visemes: ``pose(select1) * blend / 63 + pose(select2) * (63 - blend) / 63`` (fba.md s4);
- expressions: ``pose(select1) * intensity1 / 63 + pose(select2) * intensity2 / 63`` (fba.md s4);
- each result is rounded half away from zero, **added** to the low-level value already in the frame (0 if
  the FAP was absent), and clamped to the FAP's range (``FapInfo.value_range``);
- every FAP of the table's union becomes present in each frame that had FAP 1 (FAP 2), so masks stay
  constant where they were; frames without the high-level FAP are unchanged;
- the expanded FAP 1 / FAP 2 is removed (``keep=False``, the default), so a player that does read it does
  not apply the shape twice.

The same tables serve a 2D renderer later, so they are sized in FAPU like real faces move.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

import numpy as np
import numpy.typing as npt

from ..face.tables import EXPRESSIONS, FAPS, VISEMES, fap
from ..table.fap_table import FapTable, field_slice
from ._data import rows

__all__ = ["EXPRESSION_FAPS", "VISEME_FAPS", "expand_expressions", "expand_visemes"]

_FULL = 63


def _load(name: str, key: str, count: int) -> tuple[tuple[int, ...], npt.NDArray[np.int64]]:
    table = rows(name)
    if [int(r[key]) for r in table] != list(range(count)):
        raise RuntimeError(f"interop/data/{name} must list {key}s 0..{count - 1} in order")
    columns = [c for c in table[0] if c not in (key, "name")]
    numbers = tuple(fap(c).number for c in columns)
    if any(n < 3 for n in numbers):
        raise RuntimeError(f"interop/data/{name}: only low-level FAPs (3..68)")
    poses = np.array([[int(r[c]) for c in columns] for r in table], np.int64)
    for j, number in enumerate(numbers):
        lo, hi = FAPS[number - 1].value_range()
        if poses[:, j].min() < lo or poses[:, j].max() > hi:
            raise RuntimeError(f"interop/data/{name}: {columns[j]} outside {lo}..{hi}")
    return numbers, poses


_VIS_FAPS, _VIS_POSES = _load("viseme_faps.csv", "viseme", len(VISEMES))
_EXP_FAPS, _EXP_POSES = _load("expression_faps.csv", "expression", len(EXPRESSIONS))

VISEME_FAPS: Mapping[int, Mapping[int, int]] = MappingProxyType(
    {v: MappingProxyType({n: int(x) for n, x in zip(_VIS_FAPS, _VIS_POSES[v]) if x}) for v in range(len(VISEMES))}
)
"""viseme -> {FAP number: value at full weight} (zeros left out)."""

EXPRESSION_FAPS: Mapping[int, Mapping[int, int]] = MappingProxyType(
    {e: MappingProxyType({n: int(x) for n, x in zip(_EXP_FAPS, _EXP_POSES[e]) if x}) for e in range(len(EXPRESSIONS))}
)
"""expression -> {FAP number: value at intensity 63} (zeros left out)."""


def _round63(num: npt.NDArray[np.int64]) -> npt.NDArray[np.int64]:
    """num / 63 rounded half away from zero."""
    magnitude = (np.abs(num) * 2 + _FULL) // (2 * _FULL)
    return np.where(num < 0, -magnitude, magnitude)


def _apply(table: FapTable, high: int, numbers: tuple[int, ...], add: npt.NDArray[np.int64], keep: bool) -> FapTable:
    mask = table.mask.copy()
    values = table.values.astype(np.int64)
    rows_ = mask[:, high - 1]
    for j, number in enumerate(numbers):
        col = field_slice(number).start
        lo, hi = FAPS[number - 1].value_range()
        old = np.where(mask[:, number - 1], values[:, col], 0)
        values[:, col] = np.where(rows_, np.clip(old + add[:, j], lo, hi), values[:, col])
        mask[:, number - 1] |= rows_
    if not keep:
        mask[:, high - 1] = False
    return FapTable(table.fps, mask, values)


def expand_visemes(table: FapTable, *, keep: bool = False) -> FapTable:
    """FAP 1 written out as FAPs 3-18, 51-60 and 44-46 (see the module notes); FAP 1 dropped unless ``keep``."""
    v = table.values.astype(np.int64)
    blend = v[:, 2:3]
    add = _round63(_VIS_POSES[v[:, 0]] * blend + _VIS_POSES[v[:, 1]] * (_FULL - blend))
    return _apply(table, 1, _VIS_FAPS, add, keep)


def expand_expressions(table: FapTable, *, keep: bool = False) -> FapTable:
    """FAP 2 written out as low-level FAPs (see the module notes); FAP 2 dropped unless ``keep``."""
    v = table.values.astype(np.int64)
    add = _round63(_EXP_POSES[v[:, 4]] * v[:, 5:6] + _EXP_POSES[v[:, 6]] * v[:, 7:8])
    return _apply(table, 2, _EXP_FAPS, add, keep)
