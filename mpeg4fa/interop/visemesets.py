"""Viseme sets of other engines and SDKs, mapped to and from the MPEG-4 visemes (FAP 1).

Sets (``interop/data/<set>.csv``; spec_notes.md, "Interoperability"):

- ``oculus``: Meta/Oculus OVRLipSync, the same 15 visemes in the same order (names ``viseme_sil`` ...);
- ``sapi``: Microsoft SAPI 5 SPVISEMES = Azure VisemeId, 22 ids 0..21;
- ``polly``: Amazon Polly's viseme letters (``p t S T f k i r s u @ a e E o O sil`` and a few more);
- ``rhubarb``: Rhubarb Lip Sync mouth shapes A-H and X.

Into MPEG-4 (importers): each foreign id has a *representative IPA symbol*; the importer writes it as the
phoneme's symbol, so the converter's IPA table and coarticulation apply unchanged (a SAPI diphthong id
becomes two visemes, SAPI 12 "h" is transparent).  Out of MPEG-4 (:func:`viseme_weights`): each MPEG-4
viseme goes to one id of the set (``mpeg4_to_sets.csv``), and a frame's weights are FAP 1's blend,
``viseme_select1`` with ``viseme_blend / 63`` and ``viseme_select2`` with ``1 - viseme_blend / 63``
(fba.md s4), summed per target id.  ``arkit`` (:mod:`.arkit`) is the fifth weight set.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from fractions import Fraction
from types import MappingProxyType

import numpy as np
import numpy.typing as npt

from ..errors import UsageError
from ..face.tables import VISEMES
from ..table.fap_table import FapTable
from ._data import rows

__all__ = [
    "VISEME_SETS",
    "WEIGHT_SETS",
    "VisemeSet",
    "mpeg4_weights",
    "viseme_weights",
    "weight_numerators",
    "weights_csv_bytes",
]

NUM_VISEMES = len(VISEMES)
BLEND_FULL = 63


@dataclass(frozen=True)
class VisemeSet:
    """A foreign viseme set: its ids in file order, their column names and both mappings."""

    name: str
    ids: tuple[str, ...]
    columns: tuple[str, ...]
    phonemes: Mapping[str, str]
    to_mpeg4: Mapping[str, int]
    """Foreign id -> MPEG-4 viseme (-1 = transparent, takes the next viseme)."""
    ipa: Mapping[str, str]
    """Foreign id -> representative IPA symbol ("" = a pause) written into imported timelines."""
    from_mpeg4: tuple[int, ...]
    """MPEG-4 viseme v -> the index (into ids) of the id it is written as."""

    def column_of(self, viseme: int) -> str:
        return self.columns[self.from_mpeg4[viseme]]


def _load(name: str, reverse: list[dict[str, str]]) -> VisemeSet:
    table = rows(f"{name}.csv")
    ids = tuple(r["id"] for r in table)
    if len(set(ids)) != len(ids):
        raise RuntimeError(f"interop/data/{name}.csv: duplicate ids")
    targets = tuple(ids.index(r[name]) for r in reverse)
    return VisemeSet(
        name=name,
        ids=ids,
        columns=tuple(r["name"] for r in table),
        phonemes=MappingProxyType({r["id"]: r["phonemes"] for r in table}),
        to_mpeg4=MappingProxyType({r["id"]: int(r["mpeg4"]) for r in table}),
        ipa=MappingProxyType({r["id"]: r["ipa"] for r in table}),
        from_mpeg4=targets,
    )


_REVERSE = rows("mpeg4_to_sets.csv")
if [int(r["viseme"]) for r in _REVERSE] != list(range(NUM_VISEMES)):
    raise RuntimeError("interop/data/mpeg4_to_sets.csv must list visemes 0..14 in order")

VISEME_SETS: Mapping[str, VisemeSet] = MappingProxyType(
    {name: _load(name, _REVERSE) for name in ("oculus", "sapi", "polly", "rhubarb")}
)

WEIGHT_SETS: tuple[str, ...] = (*VISEME_SETS, "arkit")
"""The names ``viseme_weights`` accepts."""


def mpeg4_weights(table: FapTable) -> npt.NDArray[np.int64]:
    """(frames, 15) weights of the MPEG-4 visemes in 63rds, from FAP 1's two visemes and blend.

    A frame without FAP 1 is the neutral face: all weight on viseme 0 (sil).
    """
    n = table.num_frames
    out = np.zeros((n, NUM_VISEMES), np.int64)
    fap1 = table.values[:, 0:3].astype(np.int64)
    present = table.mask[:, 0]
    rows_ = np.arange(n)
    blend = np.where(present, fap1[:, 2], BLEND_FULL)
    v1 = np.where(present, fap1[:, 0], 0)
    v2 = np.where(present, fap1[:, 1], 0)
    np.add.at(out, (rows_, v1), blend)
    np.add.at(out, (rows_, v2), BLEND_FULL - blend)
    return out


def weight_numerators(table: FapTable, set_name: str) -> tuple[tuple[str, ...], npt.NDArray[np.int64], int]:
    """Exact per-frame weights of ``set_name``: column names, integer numerators (frames, k), denominator.

    Raises:
        UsageError: unknown set.
    """
    if set_name == "arkit":
        from .arkit import arkit_numerators

        return arkit_numerators(table)
    vset = VISEME_SETS.get(set_name)
    if vset is None:
        raise UsageError(f"unknown viseme set {set_name!r} (expected one of {', '.join(WEIGHT_SETS)})")
    source = mpeg4_weights(table)
    out = np.zeros((table.num_frames, len(vset.ids)), np.int64)
    for viseme, target in enumerate(vset.from_mpeg4):
        out[:, target] += source[:, viseme]
    return vset.columns, out, BLEND_FULL


def viseme_weights(table: FapTable, set_name: str) -> tuple[tuple[str, ...], npt.NDArray[np.float64]]:
    """Per-frame weights in 0..1 of the set ``set_name`` (oculus, sapi, polly, rhubarb, arkit).

    Returns the column names and a (frames, columns) float array (for engines and SDKs; the CSV of
    :func:`weights_csv_bytes` is computed exactly from the same integers).
    """
    names, num, den = weight_numerators(table, set_name)
    return names, num.astype(np.float64) / den


def _fixed(num: npt.NDArray[np.int64], den: int, digits: int) -> list[str]:
    """num/den (non-negative) as decimals with ``digits`` places, rounded half up, exactly."""
    scale = 10**digits
    q = (num * (2 * scale) + den) // (2 * den)
    whole, frac = np.divmod(q, scale)
    return [f"{w}.{f:0{digits}d}" for w, f in zip(whole.tolist(), frac.tolist())]


def weights_csv_bytes(table: FapTable, set_name: str) -> bytes:
    """The weights as CSV: ``frame,time_s,<columns>``, one row per frame, 4 decimals, LF.

    ``time_s`` is k / fps rounded half up to 6 decimals.  Deterministic (integer arithmetic only).
    """
    names, num, den = weight_numerators(table, set_name)
    fps = Fraction(table.fps)
    n = table.num_frames
    # time = k * den / num seconds; exact integers as long as k * 2e6 * den fits int64 (k < 2^21).
    k = np.arange(n, dtype=np.int64)
    times = _fixed(k * fps.denominator, fps.numerator, 6)
    cells = _fixed(num.reshape(-1), den, 4) if num.size else []
    width = len(names)
    lines = ["frame,time_s," + ",".join(names)]
    for i in range(n):
        lines.append(f"{i},{times[i]}," + ",".join(cells[i * width : (i + 1) * width]))
    return ("\n".join(lines) + "\n").encode("ascii")
