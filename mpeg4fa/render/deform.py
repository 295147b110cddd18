"""One frame of low-level FAPs -> the deformed, rotated and projected feature points (a :class:`Pose`).

The steps (spec_notes.md, "Face renderer"), in the head frame (mm, x = the face's left, y up, z forward):

1. inner/outer lip partners fill each other in where one is 0 (fba.md s8, Xface ``adjustFAPs``);
2. every FAP of :data:`~.model.POINT_FAPS` moves its feature point by value x FAPU along its direction
   (fba.md s3); the jaw FAPs move every point by its ``jaw`` share; followers add their share of their
   neighbours' own motion (``follow.csv``); the lip pushes also evert the outer lip.  All of this is
   linear in the FAP values;
3. contact rules keep the lips and lids from passing through each other (PP presses the lips together,
   a closing lid stops at the lower one, a lower lip drawn back stops at the upper teeth);
4. the eyeball FAPs place the irises and size the pupils;
5. head pitch, yaw and roll rotate the head about 7.1; the view is orthographic along z.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache

import numpy as np
import numpy.typing as npt

from ..face.tables import FAPS, NUM_FAPS, FapuKind
from ..interop.expand import expand_expressions, expand_visemes
from ..table.fap_table import FapTable
from .model import (
    EYEBALL_RADIUS,
    IRIS_SHARE,
    JAW_FAPS,
    MOTION_VECTORS,
    POINT_FAPS,
    PUPIL_SHARE,
    FaceModel,
    face_model,
)

__all__ = ["LIP_PARTNERS", "MAX_HEAD_ANGLE", "Pose", "deform", "fap_vector", "low_level_faps"]

Array = npt.NDArray[np.float64]

MAX_HEAD_ANGLE = math.pi / 4
"""Head rotations are drawn up to 45 degrees: past that a front-view drawing would need hidden-surface
removal (the far eye would be drawn over the cheek)."""
MAX_EYE_ANGLE = 0.6
"""Eyeball rotations beyond about 34 degrees would put the iris outside the eye."""
LIP_PARTNERS: tuple[tuple[int, int, bool], ...] = (
    (4, 51, True),
    (5, 52, True),
    (8, 55, True),
    (9, 56, True),
    (10, 57, True),
    (11, 58, True),
    (6, 53, True),
    (7, 54, True),
    (12, 59, False),
    (13, 60, False),
)
"""(inner, outer, both ways): a lip FAP that is 0 takes its partner's value (fba.md s8, Xface)."""
MIN_LIP = 2.0
"""mm: the thinnest a lip gets (outer contour over the inner one)."""
MIN_CORNER = 3.0
"""mm: the closest an inner lip corner comes to the face's midline (a mouth narrowed past that would turn
inside out)."""
EVERSION = 0.3
"""Share of push_t_lip / push_b_lip that turns the outer lip outward: up for the upper, down for the lower."""
TONGUE_ROLL_REACH = 8.0
"""mm: how far tongue_roll at 90 degrees lifts the tongue borders 6.3/6.4."""

_INNER_PAIRS = (("2.2", "2.3"), ("2.6", "2.8"), ("2.7", "2.9"))  # upper, lower inner lip
_OUTER_UPPER = (("8.1", "2.2"), ("8.5", "2.6"), ("8.6", "2.7"))
_OUTER_LOWER = (("8.2", "2.3"), ("8.7", "2.8"), ("8.8", "2.9"))
_OUTER_UPPER_ALL = ("8.1", "8.5", "8.6", "8.9", "8.10")
_OUTER_LOWER_ALL = ("8.2", "8.7", "8.8")
_LIDS = (("3.1", "3.3", "3.13", "3.9"), ("3.2", "3.4", "3.14", "3.10"))  # upper, lower, crease, lower fold


def fap_vector(values: Mapping[int, float]) -> Array:
    """``{FAP number: value}`` (low-level FAPs 3..68) as the vector :func:`deform` takes (index = number)."""
    v = np.zeros(NUM_FAPS + 1)
    for number, value in values.items():
        if not 3 <= number <= NUM_FAPS:
            raise ValueError(f"FAP {number} is not a low-level FAP (3..{NUM_FAPS})")
        v[number] = value
    return v


def low_level_faps(table: FapTable) -> Array:
    """Per frame the low-level FAP values, (frames, 69) indexed by FAP number, after FAP 1 and FAP 2
    are written out through the interop tables (``expand_visemes``, ``expand_expressions``).

    FAPs masked off in a frame are 0 (the table stores 0 there), i.e. at their neutral position.
    """
    expanded = expand_expressions(expand_visemes(table))
    out = np.zeros((table.num_frames, NUM_FAPS + 1))
    out[:, 3:] = expanded.values[:, 10:]
    return out


@cache
def _linear(model: FaceModel) -> Array:
    """(n, 3, 69): displacement of each point per unit of each FAP (steps 2 of the module notes)."""
    n = len(model.ids)
    own = np.zeros((n, 3, NUM_FAPS + 1))
    for number in POINT_FAPS:
        info = FAPS[number - 1]
        assert info.unit is not None and info.motion is not None and info.feature_point is not None
        own[model.index[info.feature_point], :, number] += np.array(MOTION_VECTORS[info.motion]) * model.fapu.unit(
            info.unit
        )
    total: Array = own + np.einsum("pq,qcf->pcf", model.follow, own)
    for number, points, sense in ((17, _OUTER_UPPER_ALL, 1.0), (16, _OUTER_LOWER_ALL, -1.0)):
        push = model.fapu.unit(FAPS[number - 1].unit or FapuKind.MNS)
        for point in points:  # a push forward, unseen from the front, shows as a fuller (everted) lip
            total[model.index[point], 1, number] += sense * EVERSION * push
    jaw = np.zeros((3, NUM_FAPS + 1))
    for number in JAW_FAPS:
        info = FAPS[number - 1]
        assert info.unit is not None and info.motion is not None
        jaw[:, number] = np.array(MOTION_VECTORS[info.motion]) * model.fapu.unit(info.unit)
    total += model.jaw[:, None, None] * jaw[None, :, :]
    total.flags.writeable = False
    return total


def rotation(pitch: float, yaw: float, roll: float) -> Array:
    """The head rotation: roll (positive: the top toward the face's right), then pitch (positive: the
    face down), then yaw (positive: the face turns to its left), in the head frame."""
    cp, sp, cy, sy, cr, sr = (
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
        math.cos(roll),
        math.sin(roll),
    )
    r_roll = np.array([[cr, -sr, 0.0], [sr, cr, 0.0], [0.0, 0.0, 1.0]])
    r_pitch = np.array([[1.0, 0.0, 0.0], [0.0, cp, -sp], [0.0, sp, cp]])
    r_yaw = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    out: Array = r_yaw @ r_pitch @ r_roll
    return out


@dataclass(frozen=True, eq=False)
class Pose:
    """A deformed face: points in the head frame and projected to the view.

    Attributes:
        model: the face model.
        local: (n, 3) deformed points in the head frame, before the head rotation.
        points: (n, 3) after the head rotation; x, y are the view, z the depth.
        irises: (2, 3) iris centres in the head frame, left eye first.
        iris_radius: mm.
        pupil_radii: (left, right) in mm.
        angles: (pitch, yaw, roll) of the head, in radians, as drawn.
    """

    model: FaceModel
    local: Array
    points: Array
    irises: Array
    iris_radius: float
    pupil_radii: tuple[float, float]
    angles: tuple[float, float, float]

    def xy(self, *ids: str) -> Array:
        """Projected (x, y) of the points ``ids``, shape (len(ids), 2)."""
        index = self.model.index
        return self.points[[index[i] for i in ids], :2]

    def project(self, local: Array) -> Array:
        """Head-frame points (k, 3) through this pose's head rotation -> (k, 2) in the view."""
        pivot = self.model.neutral[self.model.index["7.1"]]
        rot = rotation(*self.angles)
        out: Array = ((local - pivot) @ rot.T + pivot)[:, :2]
        return out


def _meet(p: Array, upper: int, lower: int) -> None:
    """An upper contour point below its lower partner: both go to where they meet."""
    if p[upper, 1] < p[lower, 1]:
        p[upper, 1] = p[lower, 1] = (p[upper, 1] + p[lower, 1]) / 2


def _contacts(model: FaceModel, p: Array, tucked: bool) -> None:
    ix = model.index
    teeth = p[ix["9.10"], 1]
    for upper, lower in _INNER_PAIRS:
        if tucked and p[ix[upper], 1] > teeth:
            # a lower lip drawn back further than the upper one (push_b_lip < push_t_lip, < 0: the FF
            # viseme) goes behind the upper teeth and stops at their edge, so the teeth show
            p[ix[lower], 1] = min(p[ix[lower], 1], teeth)
        else:
            _meet(p, ix[upper], ix[lower])
    for outer, inner in _OUTER_UPPER:
        p[ix[outer], 1] = max(p[ix[outer], 1], p[ix[inner], 1] + MIN_LIP)
    for outer, inner in _OUTER_LOWER:
        p[ix[outer], 1] = min(p[ix[outer], 1], p[ix[inner], 1] - MIN_LIP)
    for bow in ("8.9", "8.10"):  # the Cupid's bow stays on the upper lip
        p[ix[bow], 1] = max(p[ix[bow], 1], p[ix["2.2"], 1] + MIN_LIP)
    for side, inner, outer in ((1.0, "2.4", "8.3"), (-1.0, "2.5", "8.4")):
        # corners stay on their side of the face, the inner one inside the outer one
        p[ix[outer], 0] = side * max(side * p[ix[outer], 0], MIN_CORNER + 1.0)
        p[ix[inner], 0] = side * min(max(side * p[ix[inner], 0], MIN_CORNER), side * p[ix[outer], 0] - 1.0)
    for corner, between in (
        ("2.4", ("2.6", "2.8")),
        ("2.5", ("2.7", "2.9")),
        ("8.3", ("8.5", "8.7")),
        ("8.4", ("8.6", "8.8")),
    ):
        reach = p[ix[corner], 0]  # the mid-lateral points stay between the middle and their corner
        for point in between:
            p[ix[point], 0] = float(np.clip(p[ix[point], 0], *sorted((0.2 * reach, 0.8 * reach))))
    for upper, lower, crease, fold in _LIDS:
        _meet(p, ix[upper], ix[lower])
        p[ix[crease], 1] = max(p[ix[crease], 1], p[ix[upper], 1] + 1.5)
        p[ix[fold], 1] = min(p[ix[fold], 1], p[ix[lower], 1] - 1.5)


def deform(faps: Array | Mapping[int, float], model: FaceModel | None = None) -> Pose:
    """The face for one frame of low-level FAP values.

    Args:
        faps: a vector indexed by FAP number (length 69, see :func:`fap_vector`) or ``{number: value}``;
            FAPs 1 and 2 are ignored here (expand them first: :func:`low_level_faps`).
        model: the face model (default: the bundled one).
    """
    model = model or face_model()
    v = fap_vector(faps) if isinstance(faps, Mapping) else np.array(faps, dtype=np.float64)
    if v.shape != (NUM_FAPS + 1,):
        raise ValueError(f"expected {NUM_FAPS + 1} FAP values (index = FAP number), got shape {v.shape}")
    for inner, outer, both in LIP_PARTNERS:
        if v[outer] == 0:
            v[outer] = v[inner]
        elif both and v[inner] == 0:
            v[inner] = v[outer]
    v[3] = max(v[3], 0.0)  # open_jaw is unidirectional: a negative jaw would push the teeth together
    local = model.neutral + np.einsum("pcf,f->pc", _linear(model), v)
    ix = model.index
    roll_lift = TONGUE_ROLL_REACH * math.sin(max(-1.5, min(1.5, v[47] * 1e-5)))
    for border in ("6.3", "6.4"):
        local[ix[border], 1] += roll_lift
    _contacts(model, local, tucked=v[16] < min(v[17], 0.0))  # lower lip drawn back behind the upper one

    unit = model.fapu
    iris_radius = unit.irisd0 * IRIS_SHARE
    irises = np.zeros((2, 3))
    pupils: list[float] = []
    for k, (centre, yaw, pitch, dilate) in enumerate((("3.5", 23, 25, 29), ("3.6", 24, 26, 30))):
        a_yaw = max(-MAX_EYE_ANGLE, min(MAX_EYE_ANGLE, v[yaw] * 1e-5))
        a_pitch = max(-MAX_EYE_ANGLE, min(MAX_EYE_ANGLE, v[pitch] * 1e-5))
        irises[k] = local[ix[centre]] + EYEBALL_RADIUS * np.array([math.sin(a_yaw), -math.sin(a_pitch), 0.0])
        diameter = unit.irisd0 * PUPIL_SHARE + v[dilate] * unit.irisd0 / 1024
        pupils.append(min(max(diameter / 2, 0.1 * iris_radius), 0.9 * iris_radius))

    angles = tuple(max(-MAX_HEAD_ANGLE, min(MAX_HEAD_ANGLE, v[n] * 1e-5)) for n in (48, 49, 50))
    pitch, yaw, roll = angles
    pivot = model.neutral[ix["7.1"]]
    rot = rotation(pitch, yaw, roll)
    points = local.copy()
    head = model.head
    points[head] = (local[head] - pivot) @ rot.T + pivot
    return Pose(model, local, points, irises, iris_radius, (pupils[0], pupils[1]), (pitch, yaw, roll))
