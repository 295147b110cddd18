"""The MPEG-4 face vocabulary, loaded from the cited CSV files in ``face/data``.

Each CSV starts with a ``#`` line naming its source; ``spec_notes.md`` maps every table to its source and
records where sources disagree.  Everything here is immutable and built once at import time.
"""

from __future__ import annotations

import csv
import enum
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from types import MappingProxyType

__all__ = [
    "EXPRESSIONS",
    "EXPRESSION_FIELDS",
    "FAPS",
    "FAPU_DEFINITIONS",
    "FAP_BY_BIFS_NAME",
    "FAP_BY_NAME",
    "FAP_GROUP_SIZES",
    "FEATURE_POINTS",
    "HIGH_LEVEL_FIELDS",
    "LR_PAIRS",
    "NUM_FAPS",
    "VISEMES",
    "VISEME_FIELDS",
    "Expression",
    "FapInfo",
    "FapuDefinition",
    "FapuKind",
    "FeaturePoint",
    "HighLevelField",
    "Viseme",
    "fap",
]

NUM_FAPS = 68


class FapuKind(enum.Enum):
    """The unit a FAP is measured in (fba.md s2)."""

    IRISD = "IRISD"
    ES = "ES"
    ENS = "ENS"
    MNS = "MNS"
    MW = "MW"
    AU = "AU"


@dataclass(frozen=True, slots=True)
class FapInfo:
    """One row of the FAP table (fba.md s3).

    ``i_min``..``p_max`` are in quantised units (FAP value / quant_step at fap_quant = 1); they are ``None``
    for the high-level FAPs 1 and 2, whose fields have their own ranges (:data:`HIGH_LEVEL_FIELDS`).
    """

    number: int
    name: str
    unit: FapuKind | None
    bidirectional: bool | None
    motion: str | None
    group: int
    feature_point: str | None
    quant_step: int
    i_min: int | None
    i_max: int | None
    p_min: int | None
    p_max: int | None
    bifs_name: str

    @property
    def high_level(self) -> bool:
        return self.number <= 2

    @property
    def unidirectional(self) -> bool:
        return self.bidirectional is False

    def value_range(self) -> tuple[int, int]:
        """The I-frame range in FAPU (quantised range x quant_step); for U FAPs the lower bound is 0."""
        if self.i_min is None or self.i_max is None:
            raise ValueError(f"FAP {self.number} ({self.name}) has per-field ranges, not one range")
        low = 0 if self.unidirectional else self.i_min * self.quant_step
        return low, self.i_max * self.quant_step


@dataclass(frozen=True, slots=True)
class HighLevelField:
    """A field of FAP 1 or FAP 2, in table order (fba.md s4)."""

    fap: int
    name: str
    symbol: int | None  # arithmetic-coded symbol index, None for the 1-bit fields
    i_min: int
    i_max: int
    p_min: int | None
    p_max: int | None
    quantised: bool


@dataclass(frozen=True, slots=True)
class FeaturePoint:
    id: str  # "group.index", e.g. "2.10"
    group: int
    index: int
    name: str


@dataclass(frozen=True, slots=True)
class Viseme:
    number: int
    name: str
    phonemes: tuple[str, ...]  # the paper's Table 1 symbols
    examples: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class Expression:
    number: int
    name: str
    description: str


@dataclass(frozen=True, slots=True)
class FapuDefinition:
    kind: FapuKind
    definition: str
    neutral_distance: str | None  # e.g. "MNS0"
    fp_a: str | None  # distance = fp_a.axis - fp_b.axis on the neutral face
    fp_b: str | None
    axis: str | None
    divisor: int | None


def _rows(filename: str) -> list[dict[str, str]]:
    text = resources.files("mpeg4fa.face").joinpath("data").joinpath(filename).read_text(encoding="utf-8")
    lines = [line for line in text.splitlines() if not line.startswith("#")]
    return list(csv.DictReader(lines))


def _opt_int(text: str) -> int | None:
    return int(text) if text else None


def _load_faps() -> tuple[FapInfo, ...]:
    faps = []
    for row in _rows("faps.csv"):
        high = row["unit"] == "-"
        faps.append(
            FapInfo(
                number=int(row["number"]),
                name=row["name"],
                unit=None if high else FapuKind(row["unit"]),
                bidirectional=None if high else row["direction"] == "B",
                motion=None if high else row["motion"],
                group=int(row["group"]),
                feature_point=None if high else row["feature_point"],
                quant_step=int(row["quant_step"]),
                i_min=_opt_int(row["i_min"]),
                i_max=_opt_int(row["i_max"]),
                p_min=_opt_int(row["p_min"]),
                p_max=_opt_int(row["p_max"]),
                bifs_name=row["bifs_name"] or row["name"],
            )
        )
    if [f.number for f in faps] != list(range(1, NUM_FAPS + 1)):
        raise RuntimeError("faps.csv must list FAPs 1..68 in order")
    return tuple(faps)


FAPS: tuple[FapInfo, ...] = _load_faps()
"""FAPS[n - 1] is FAP n."""

FAP_BY_BIFS_NAME: Mapping[str, FapInfo] = MappingProxyType({f.bifs_name: f for f in FAPS})
"""FAPs by their 14496-1 FAP node field name ("stretch_l_cornerlip" is FAP 53 there)."""

FAP_BY_NAME: Mapping[str, FapInfo] = MappingProxyType({**FAP_BY_BIFS_NAME, **{f.name: f for f in FAPS}})
"""FAPs by table name, and by BIFS field name where that is not also a table name (table names win)."""

FAP_GROUP_SIZES: tuple[int, ...] = tuple(sum(1 for f in FAPS if f.group == g) for g in range(1, 11))

HIGH_LEVEL_FIELDS: tuple[HighLevelField, ...] = tuple(
    HighLevelField(
        fap=int(r["fap"]),
        name=r["field"],
        symbol=_opt_int(r["symbol"]),
        i_min=int(r["i_min"]),
        i_max=int(r["i_max"]),
        p_min=_opt_int(r["p_min"]),
        p_max=_opt_int(r["p_max"]),
        quantised=r["quantised"] == "1",
    )
    for r in _rows("highlevel_fields.csv")
)
VISEME_FIELDS: tuple[str, ...] = tuple(f.name for f in HIGH_LEVEL_FIELDS if f.fap == 1)
EXPRESSION_FIELDS: tuple[str, ...] = tuple(f.name for f in HIGH_LEVEL_FIELDS if f.fap == 2)

FEATURE_POINTS: tuple[FeaturePoint, ...] = tuple(
    FeaturePoint(r["id"], int(r["group"]), int(r["index"]), r["name"]) for r in _rows("feature_points.csv")
)

VISEMES: tuple[Viseme, ...] = tuple(
    Viseme(int(r["number"]), r["name"], tuple(r["phonemes"].split()), tuple(r["examples"].split()))
    for r in _rows("visemes.csv")
)

EXPRESSIONS: tuple[Expression, ...] = tuple(
    Expression(int(r["number"]), r["name"], r["description"]) for r in _rows("expressions.csv")
)

FAPU_DEFINITIONS: tuple[FapuDefinition, ...] = tuple(
    FapuDefinition(
        kind=FapuKind(r["name"]),
        definition=r["definition"],
        neutral_distance=r["neutral_distance"] or None,
        fp_a=r["fp_a"] or None,
        fp_b=r["fp_b"] or None,
        axis=r["axis"] or None,
        divisor=_opt_int(r["divisor"]),
    )
    for r in _rows("fapu.csv")
)

LR_PAIRS: tuple[tuple[int, int], ...] = tuple((int(r["left"]), int(r["right"])) for r in _rows("lr_pairs.csv"))


def fap(key: int | str) -> FapInfo:
    """A FAP by number (1..68) or name (table or BIFS spelling).

    Raises:
        KeyError: no such FAP.
    """
    if isinstance(key, int):
        if 1 <= key <= NUM_FAPS:
            return FAPS[key - 1]
        raise KeyError(f"no FAP {key}: FAP numbers are 1..{NUM_FAPS}")
    try:
        return FAP_BY_NAME[key]
    except KeyError:
        raise KeyError(f"no FAP named {key!r}") from None
