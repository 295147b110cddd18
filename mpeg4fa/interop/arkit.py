"""FAPs to ARKit-style face blend-shape weights (0..1), for avatar pipelines.

A documented linear mapping (``interop/data/arkit.csv``, project-designed) with clamping:

    weight(shape) = clamp( sum over the two visemes   pose_v(shape) * share_v
                         + sum over the two expressions pose_e(shape) * intensity_e / 63
                         + sum over low-level FAPs      value_f / full_f(shape), 0, 1 )

where share is viseme_blend / 63 for viseme_select1 and 1 - viseme_blend / 63 for viseme_select2
(fba.md s4).  Low-level values are first clamped to the FAP's range.  Everything is integer arithmetic
over one common denominator, so the weights are exact and the same on every platform.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from decimal import Decimal
from types import MappingProxyType

import numpy as np
import numpy.typing as npt

from ..face.tables import EXPRESSIONS, FAPS, NUM_FAPS, VISEMES, fap
from ..table.fap_table import FapTable
from ._data import rows

__all__ = ["ARKIT_SHAPES", "ARKIT_TERMS", "arkit_numerators"]

ARKIT_SHAPES: tuple[str, ...] = tuple(r["shape"] for r in rows("arkit_shapes.csv"))

_CENTS = 100  # pose weights are given in hundredths
_FULL = 63

_by_viseme = {v.name: v.number for v in VISEMES}
_by_expression = {e.name: e.number for e in EXPRESSIONS}


def _load() -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64], dict[tuple[int, int], int], int]:
    shape_index = {s: i for i, s in enumerate(ARKIT_SHAPES)}
    vis = np.zeros((len(VISEMES), len(ARKIT_SHAPES)), np.int64)
    exp = np.zeros((len(EXPRESSIONS), len(ARKIT_SHAPES)), np.int64)
    fulls: dict[tuple[int, int], int] = {}
    for r in rows("arkit.csv"):
        s = shape_index[r["shape"]]
        if r["source"] == "fap":
            full = int(r["value"])
            if full == 0:
                raise RuntimeError(f"arkit.csv: full value 0 for {r['key']}")
            fulls[(fap(r["key"]).number, s)] = full
            continue
        cents = Decimal(r["value"]) * _CENTS
        if cents != cents.to_integral_value() or not 0 <= cents <= _CENTS:
            raise RuntimeError(f"arkit.csv: weight {r['value']} must be 0..1 in hundredths")
        target = vis[_by_viseme[r["key"]]] if r["source"] == "viseme" else exp[_by_expression[r["key"]]]
        target[s] = int(cents)
    lcm = 1
    for full in fulls.values():
        lcm = lcm * abs(full) // math.gcd(lcm, abs(full))
    return vis, exp, fulls, lcm


_VIS, _EXP, _FULLS, _LCM = _load()
DENOMINATOR = _FULL * _CENTS * _LCM
"""Common denominator of all weights."""

ARKIT_TERMS: Mapping[tuple[int, str], int] = MappingProxyType(
    {(number, ARKIT_SHAPES[s]): full for (number, s), full in _FULLS.items()}
)
"""(FAP number, shape) -> the FAP value that alone gives weight 1."""

# Per-FAP integer factors so that value * factor is the term's numerator over DENOMINATOR.
_FACTORS = np.zeros((NUM_FAPS + 1, len(ARKIT_SHAPES)), np.int64)
for (_number, _s), _full in _FULLS.items():
    _FACTORS[_number, _s] = DENOMINATOR // _full
_USED = sorted({number for number, _ in _FULLS})
_RANGES = {number: FAPS[number - 1].value_range() for number in _USED}
# The sum of all terms must fit int64 for every legal value (checked once, here, not per frame).
if max(max(abs(lo), abs(hi)) for lo, hi in _RANGES.values()) * int(np.abs(_FACTORS).max()) * (len(_FULLS) + 4) >= 2**63:
    raise RuntimeError("arkit.csv: full values make the common denominator too large for int64")


def arkit_numerators(table: FapTable) -> tuple[tuple[str, ...], npt.NDArray[np.int64], int]:
    """ARKit weights of every frame: shape names, numerators (frames, 52) in 0..DENOMINATOR, DENOMINATOR."""
    n = table.num_frames
    values = table.values.astype(np.int64)
    mask = table.mask
    acc = np.zeros((n, len(ARKIT_SHAPES)), np.int64)
    scale = _LCM  # pose cents * share(63rds) * scale is over DENOMINATOR
    has1 = mask[:, 0]
    v1, v2, blend = values[:, 0], values[:, 1], values[:, 2]
    acc += np.where(has1[:, None], _VIS[v1] * blend[:, None] + _VIS[v2] * (_FULL - blend)[:, None], 0) * scale
    has2 = mask[:, 1]
    e1, i1, e2, i2 = values[:, 4], values[:, 5], values[:, 6], values[:, 7]
    acc += np.where(has2[:, None], _EXP[e1] * i1[:, None] + _EXP[e2] * i2[:, None], 0) * scale
    for number in _USED:
        lo, hi = _RANGES[number]
        column = np.where(mask[:, number - 1], np.clip(values[:, number + 7], lo, hi), 0)
        acc += column[:, None] * _FACTORS[number][None, :]
    np.clip(acc, 0, DENOMINATOR, out=acc)
    return ARKIT_SHAPES, acc, DENOMINATOR
