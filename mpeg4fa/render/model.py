"""The preview renderer's face model: a neutral face of MPEG-4 feature points and how FAPs move them.

A project decision, not the standard's (spec_notes.md, "Face renderer"): 14496-2 defines each FAP by
its feature point, unit and direction (fba.md s3) and leaves the rest of the face to the renderer's own
animation rules.  The neutral coordinates are ``render/data/neutral_face.csv``, the rules for the points
between the feature points ``render/data/follow.csv``; both files start with a line that cites them.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from importlib import resources
from types import MappingProxyType

import numpy as np
import numpy.typing as npt

from ..face.fapu import Fapu
from ..face.tables import FAPS, FEATURE_POINTS

__all__ = [
    "EYEBALL_FAPS",
    "EYEBALL_RADIUS",
    "HEAD_FAPS",
    "IRIS_SHARE",
    "JAW_FAPS",
    "MOTION_VECTORS",
    "POINT_FAPS",
    "PUPIL_SHARE",
    "FaceModel",
    "face_model",
]

Array = npt.NDArray[np.float64]

MOTION_VECTORS: Mapping[str, tuple[float, float, float]] = MappingProxyType(
    {
        "up": (0.0, 1.0, 0.0),
        "down": (0.0, -1.0, 0.0),
        "left": (1.0, 0.0, 0.0),
        "right": (-1.0, 0.0, 0.0),  # x is the face's own left (fba.md s3, [XF])
        "forward": (0.0, 0.0, 1.0),
    }
)
"""Unit vectors of the translating FAPs' positive motion (faps.csv ``motion``)."""

JAW_FAPS = (3, 14, 15)
"""open_jaw, thrust_jaw, shift_jaw: they move the whole jaw, each point by its ``jaw`` share."""
EYEBALL_FAPS = (23, 24, 25, 26, 29, 30)
"""Eyeball yaw/pitch and pupil dilation: they move the iris and pupil, not a contour point."""
HEAD_FAPS = (48, 49, 50)
"""head_pitch, head_yaw, head_roll: rotations of the head about 7.1."""
POINT_FAPS: tuple[int, ...] = tuple(
    f.number
    for f in FAPS
    if not f.high_level and f.number not in JAW_FAPS + EYEBALL_FAPS + HEAD_FAPS and f.motion in MOTION_VECTORS
)
"""FAPs that translate their own feature point along their direction (everything else is above, or
tongue_roll, which curls the tongue borders)."""

EYEBALL_RADIUS = 12.0
"""mm; an eyeball rotation by a moves the iris centre by EYEBALL_RADIUS * sin(a) in the image plane."""
IRIS_SHARE = 0.5
"""Iris radius as a share of IRISD0: the neutral eyelids are tangent to the iris ([VTTS] s2)."""
PUPIL_SHARE = 1 / 3
"""Pupil diameter as a share of IRISD0 on the neutral face ([VTTS] s2: one third of IRISD0)."""


def _text(name: str) -> str:
    return resources.files("mpeg4fa.render").joinpath("data").joinpath(name).read_text(encoding="utf-8")


def _rows(name: str) -> list[dict[str, str]]:
    lines = _text(name).splitlines()
    if not lines or not lines[0].startswith("#"):
        raise RuntimeError(f"render/data/{name} must start with a '#' line citing its source")
    return list(csv.DictReader(lines[1:]))


@dataclass(frozen=True, eq=False)
class FaceModel:
    """The neutral face and its animation rules.

    Attributes:
        ids: point ids in row order (feature points "2.1", model points "m.*").
        neutral: (n, 3) neutral coordinates in mm (x = the face's left, y up, z toward the viewer).
        jaw: (n,) share of the jaw motion each point takes.
        head: (n,) True where the point rotates with the head (False: neck and shirt).
        follow: (n, n) follower weights: row p gets ``follow[p] @ own`` of the FAP-moved points' own
            displacements ``own``.
        fapu: the FAPU measured from the neutral feature points (``Fapu.from_feature_points``).
    """

    ids: tuple[str, ...]
    neutral: Array
    jaw: Array
    head: npt.NDArray[np.bool_]
    follow: Array
    fapu: Fapu

    @property
    def index(self) -> Mapping[str, int]:
        return _index(self.ids)

    def neutral_points(self) -> dict[str, tuple[float, float]]:
        """``{id: (x, y)}`` of the neutral face (the input of ``Fapu.from_feature_points``)."""
        return {i: (float(p[0]), float(p[1])) for i, p in zip(self.ids, self.neutral)}


@cache
def _index(ids: tuple[str, ...]) -> Mapping[str, int]:
    return MappingProxyType({i: k for k, i in enumerate(ids)})


@cache
def face_model() -> FaceModel:
    """The bundled face model (loaded once).

    Raises:
        RuntimeError: the data files are inconsistent (a packaging error, never bad user input).
    """
    rows = _rows("neutral_face.csv")
    ids = tuple(r["id"] for r in rows)
    known = {p.id for p in FEATURE_POINTS}
    bad = [i for i in ids if i not in known and not i.startswith("m.")]
    if bad or len(set(ids)) != len(ids):
        raise RuntimeError(f"render/data/neutral_face.csv: unknown or repeated ids {bad}")
    moved = {f.feature_point for f in FAPS if f.feature_point}
    missing = sorted(p for p in moved if p not in ids)
    if missing:
        raise RuntimeError(f"render/data/neutral_face.csv lacks the FAP feature points {missing}")
    neutral = np.array([[float(r["x"]), float(r["y"]), float(r["z"])] for r in rows])
    jaw = np.array([float(r["jaw"]) for r in rows])
    head = np.array([r["part"] == "head" for r in rows])
    index = {i: k for k, i in enumerate(ids)}
    own = {FAPS[n - 1].feature_point for n in POINT_FAPS}
    follow = np.zeros((len(ids), len(ids)))
    for r in _rows("follow.csv"):
        if r["neighbour"] not in own or r["point"] not in index:
            raise RuntimeError(
                f"render/data/follow.csv: {r['point']} cannot follow {r['neighbour']} "
                "(a follower follows a point that a FAP moves)"
            )
        follow[index[r["point"]], index[r["neighbour"]]] += float(r["weight"])
    xy = {i: (float(p[0]), float(p[1])) for i, p in zip(ids, neutral)}
    for a in (neutral, jaw, head, follow):
        a.flags.writeable = False
    return FaceModel(ids, neutral, jaw, head, follow, Fapu.from_feature_points(xy))
