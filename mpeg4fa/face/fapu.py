"""FAPU values of a face model (fba.md s2): the neutral-face distances that give FAP values their size."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from ..errors import UsageError
from .tables import FAPU_DEFINITIONS, FapuKind, fap

__all__ = ["ANGLE_UNIT_RAD", "Fapu"]

ANGLE_UNIT_RAD = 1e-5
"""AU, the unit of the rotation FAPs: 1e-5 rad (fba.md s2; [VA] and [VN] agree)."""


@dataclass(frozen=True, slots=True)
class Fapu:
    """The five neutral-face distances of one face model, in the model's length unit.

    A FAP value v of a FAP measured in FAPU kind K moves its feature point by ``v * unit(K)``, where
    ``unit(K)`` is the distance divided by 1024 (AU is an angle: 1e-5 rad).
    """

    irisd0: float
    es0: float
    ens0: float
    mns0: float
    mw0: float

    def __post_init__(self) -> None:
        for name in ("irisd0", "es0", "ens0", "mns0", "mw0"):
            if not getattr(self, name) > 0:
                raise UsageError(f"Fapu.{name} must be a positive distance, got {getattr(self, name)!r}")

    def unit(self, kind: FapuKind) -> float:
        """The size of one unit of ``kind``: a length (distance/1024) or, for AU, radians."""
        if kind is FapuKind.AU:
            return ANGLE_UNIT_RAD
        distance = {
            FapuKind.IRISD: self.irisd0,
            FapuKind.ES: self.es0,
            FapuKind.ENS: self.ens0,
            FapuKind.MNS: self.mns0,
            FapuKind.MW: self.mw0,
        }[kind]
        return distance / 1024

    def displacement(self, fap_number: int, value: int) -> float:
        """How far FAP ``fap_number`` at ``value`` moves its feature point (length, or radians for AU)."""
        info = fap(fap_number)
        if info.unit is None:
            raise UsageError(f"FAP {fap_number} ({info.name}) is high-level and has no FAPU")
        return value * self.unit(info.unit)

    @classmethod
    def from_feature_points(cls, points: Mapping[str, tuple[float, float]]) -> Fapu:
        """Measure the FAPU of a neutral face from its feature points ``{"3.1": (x, y), ...}``.

        Uses the definitions in ``fapu.csv`` (e.g. MNS0 = 9.15.y - 2.2.y); y points up.
        """
        values: dict[str, float] = {}
        for d in FAPU_DEFINITIONS:
            if d.kind is FapuKind.AU:
                continue
            assert d.fp_a and d.fp_b and d.axis
            try:
                a, b = points[d.fp_a], points[d.fp_b]
            except KeyError as missing:
                raise UsageError(f"FAPU {d.kind.value} needs feature point {missing.args[0]}") from None
            axis = 0 if d.axis == "x" else 1
            values[d.kind.value.lower() + "0"] = a[axis] - b[axis]
        return cls(**values)
