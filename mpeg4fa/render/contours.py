"""Smooth contours of a :class:`~.deform.Pose`: the curves the drawing fills and strokes.

Curves are uniform Catmull-Rom splines through the projected points (they pass through every point and
are linear in them, so splining the projected points equals projecting the splined 3-D curve).  Lips and
eyes are two open curves joined at the corners, which keeps the corners sharp.  Everything is in the view's
millimetres (x = the face's left = the viewer's right, y up); the geometry tests measure these arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .deform import Pose

__all__ = ["Contours", "face_contours", "polygon_area", "spline"]

Array = npt.NDArray[np.float64]

SAMPLES = 10
"""Samples per spline span: enough for a smooth 2048 px supersampled curve of a few hundred points."""
TEETH_REACH = 1.1
"""Half-width of the drawn tooth rows as a share of the neutral lip corner's x: out to the premolars, so a
mouth stretched wide (joy, E, ih) shows teeth to its corners, not a dark gap beside the front teeth."""


def _basis(samples: int) -> Array:
    t = np.arange(samples) / samples
    # uniform Catmull-Rom (tension 1/2) weights of p0..p3 at t
    return 0.5 * np.stack(
        [-(t**3) + 2 * t**2 - t, 3 * t**3 - 5 * t**2 + 2, -3 * t**3 + 4 * t**2 + t, t**3 - t**2], axis=1
    )


_BASIS = _basis(SAMPLES)


def spline(points: Array, closed: bool = False) -> Array:
    """A Catmull-Rom curve through ``points`` (k, 2); open curves get mirrored end points, so that they
    leave their ends heading at their neighbours."""
    p: Array = np.asarray(points, dtype=np.float64)
    if len(p) < 2:
        single: Array = p.copy()
        return single
    if closed:
        ext = np.vstack([p[-1:], p, p[:2]])
        spans = len(p)
    else:
        ext = np.vstack([2 * p[:1] - p[1:2], p, 2 * p[-1:] - p[-2:-1]])
        spans = len(p) - 1
    windows = np.stack([ext[i : i + 4] for i in range(spans)])  # (spans, 4, 2)
    curve: Array = np.einsum("sk,nkc->nsc", _BASIS, windows).reshape(-1, 2)
    out: Array = curve if closed else np.vstack([curve, p[-1:]])
    return out


def polygon_area(polygon: Array) -> float:
    """Absolute area of a closed polygon (shoelace)."""
    x, y = polygon[:, 0], polygon[:, 1]
    return abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))) / 2


def _join(first: Array, second: Array) -> Array:
    """Two open curves that share their end points as one closed polygon."""
    return np.vstack([first, second[1:-1]])


def _brow(centre: Array) -> Array:
    """A tapered eyebrow around its centre line: thick at the inner end, thin at the outer end."""
    s = np.linspace(0, 1, len(centre))
    width = 4.2 * (1 - s) + 1.4 * s + 1.0 * np.sin(np.pi * s)
    tangent = np.gradient(centre, axis=0)
    normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-9)
    half = (width / 2)[:, None] * normal
    return np.vstack([centre + half, (centre - half)[::-1]])


@dataclass(frozen=True, eq=False)
class Contours:
    """The face's curves in view millimetres; pairs are (the face's left, the face's right)."""

    outline: Array
    hair: Array
    hair_shine: Array  # open stroke: a lighter band that gives the hair some volume
    ears: tuple[Array, Array]
    ear_folds: tuple[Array, Array]
    neck: Array
    shirt: Array
    brows: tuple[Array, Array]
    eyes: tuple[Array, Array]  # the opening between the lids (closed polygon)
    upper_lids: tuple[Array, Array]
    lower_lids: tuple[Array, Array]
    creases: tuple[Array, Array]
    irises: Array  # (2, 2) centres
    iris_radius: float
    pupil_radii: tuple[float, float]
    nose: tuple[Array, ...]  # open strokes
    nostrils: Array  # (2, 2) centres
    nose_tip: Array  # (2,)
    lips: Array  # outer lip contour (closed)
    upper_lip: Array  # the upper lip's area (closed)
    inner_upper: Array  # open, corner to corner
    inner_lower: Array
    inner_mouth: Array  # the mouth opening (closed)
    upper_teeth: Array
    lower_teeth: Array
    tooth_gaps: tuple[Array, ...]
    tongue: Array
    cheeks: Array  # (2, 2) blush centres
    tongue_out: bool = False  # the tongue tip is in front of the lower incisors (drawn over them: TH)


def _teeth(pose: Pose, edge: str, root: str, lower: bool) -> tuple[Array, tuple[Array, ...]]:
    """A row of front teeth in the head frame, edge (biting line) to root, arched toward the corners."""
    ix = pose.model.index
    e, r = pose.local[ix[edge]], pose.local[ix[root]]
    half = TEETH_REACH * abs(pose.model.neutral[ix["2.4"], 0])
    arch = 1.0 if lower else -1.0  # the biting line curves away from the other row at the sides
    xs = np.linspace(-half, half, 9)
    rim = np.stack([e[0] + xs, e[1] + arch * 2.2 * (xs / half) ** 2, np.full_like(xs, e[2])], axis=1)
    base = np.array([[e[0] + half, r[1], r[2]], [e[0] - half, r[1], r[2]]])
    outline = pose.project(np.vstack([rim, base]))
    gaps = tuple(
        pose.project(np.array([[e[0] + x, e[1] + arch * 2.2 * (x / half) ** 2, e[2]], [e[0] + x, r[1], r[2]]]))
        for x in (-0.75 * half, -0.42 * half, 0.0, 0.42 * half, 0.75 * half)
    )
    return outline, gaps


def face_contours(pose: Pose) -> Contours:
    """The contours of ``pose`` (see the module notes)."""
    p = pose.xy

    def lerp(a: str, b: str, t: float) -> Array:
        pa, pb = p(a, b)
        out: Array = pa + t * (pb - pa)
        return out

    outline = spline(
        p(
            "2.1",
            "2.11",
            "m.jaw_l",
            "2.13",
            "m.cheek_l",
            "10.7",
            "10.9",
            "m.temple_l",
            "m.crown_l",
            "11.4",
            "m.crown_r",
            "m.temple_r",
            "10.10",
            "10.8",
            "m.cheek_r",
            "2.14",
            "m.jaw_r",
            "2.12",
        ),
        closed=True,
    )
    hair_outer = spline(
        p(
            "m.hair_side_l",
            "m.hair_temple_l",
            "m.hair_crown_l",
            "11.5",
            "m.hair_crown_r",
            "m.hair_temple_r",
            "m.hair_side_r",
        )
    )
    hair = _join(
        hair_outer, spline(p("m.hair_side_r", "m.hairline_r", "11.2", "11.1", "11.3", "m.hairline_l", "m.hair_side_l"))
    )
    # the shine: the outer hair curve from the top toward the face's right temple, shrunk toward the middle
    # of the hair (affine in the points, so it turns with the head)
    middle = p("11.1", "11.5").mean(axis=0)
    hair_shine = middle + 0.84 * (hair_outer[3 * SAMPLES + 2 : 4 * SAMPLES + 6] - middle)
    ears: list[Array] = []
    folds: list[Array] = []
    for crest, back, lobe, low, high in (
        ("10.1", "10.3", "10.5", "10.7", "10.9"),
        ("10.2", "10.4", "10.6", "10.8", "10.10"),
    ):
        ears.append(spline(p(high, crest, back, lobe, low), closed=True))
        centre = p(high, low).mean(axis=0)
        rim = p(crest, back, lobe)
        folds.append(spline(centre + 0.6 * (rim - centre)))
    neckline = spline(p("m.neck_l", "m.collar", "m.neck_r"))
    neck = np.vstack([p("m.neck_top_l"), neckline, p("m.neck_top_r")])
    shirt = np.vstack(
        [
            spline(p("m.neck_l", "m.shoulder_l", "m.arm_l", "m.base_l")),
            spline(p("m.base_r", "m.arm_r", "m.shoulder_r", "m.neck_r")),
            neckline[::-1][1:-1],
        ]
    )
    brows = (_brow(spline(p("4.1", "4.3", "4.5"))), _brow(spline(p("4.2", "4.4", "4.6"))))

    eyes: list[Array] = []
    uppers: list[Array] = []
    lowers: list[Array] = []
    creases: list[Array] = []
    for inner, upper, outer, lower, crease in (
        ("3.11", "3.1", "3.7", "3.3", "3.13"),
        ("3.8", "3.2", "3.12", "3.4", "3.14"),
    ):
        top = spline(p(inner, upper, outer))
        bottom = spline(p(outer, lower, inner))
        eyes.append(_join(top, bottom))
        uppers.append(top)
        lowers.append(bottom)
        creases.append(spline(np.vstack([lerp(inner, crease, 0.3), p(crease), lerp(outer, crease, 0.25)])))
    irises = pose.project(pose.irises)

    nose = (
        spline(np.vstack([lerp("9.13", "9.1", 0.55), p("9.1", "9.5")])),
        spline(np.vstack([lerp("9.14", "9.2", 0.55), p("9.2", "9.4")])),
        spline(p("9.5", "9.15", "9.4")),
        spline(np.vstack([p("9.6", "9.14"), lerp("9.14", "9.2", 0.45)])),
    )
    nostrils = np.vstack(
        [0.5 * p("9.5") + 0.2 * p("9.1") + 0.3 * p("9.3"), 0.5 * p("9.4") + 0.2 * p("9.2") + 0.3 * p("9.3")]
    )

    outer_upper = spline(p("8.3", "8.5", "8.10", "8.1", "8.9", "8.6", "8.4"))
    outer_lower = spline(p("8.4", "8.8", "8.2", "8.7", "8.3"))
    inner_upper = spline(p("2.4", "2.6", "2.2", "2.7", "2.5"))
    inner_lower = spline(p("2.5", "2.9", "2.3", "2.8", "2.4"))
    upper_teeth, upper_gaps = _teeth(pose, "9.10", "9.8", lower=False)
    lower_teeth, lower_gaps = _teeth(pose, "9.11", "9.9", lower=True)
    ix = pose.model.index
    tongue_local = pose.local[[ix["6.3"], ix["6.1"], ix["6.4"], ix["6.4"], ix["6.3"]]].copy()
    tongue_local[3:, 1] -= 16.0  # the tongue's body reaches down behind the lower teeth
    tongue_local[3:, 0] *= 1.25
    return Contours(
        outline=outline,
        hair=hair,
        hair_shine=hair_shine,
        ears=(ears[0], ears[1]),
        ear_folds=(folds[0], folds[1]),
        neck=neck,
        shirt=shirt,
        brows=brows,
        eyes=(eyes[0], eyes[1]),
        upper_lids=(uppers[0], uppers[1]),
        lower_lids=(lowers[0], lowers[1]),
        creases=(creases[0], creases[1]),
        irises=irises,
        iris_radius=pose.iris_radius,
        pupil_radii=pose.pupil_radii,
        nose=nose,
        nostrils=nostrils,
        nose_tip=p("9.3")[0],
        lips=_join(outer_upper, outer_lower),
        upper_lip=np.vstack([outer_upper, inner_upper[::-1]]),
        inner_upper=inner_upper,
        inner_lower=inner_lower,
        inner_mouth=_join(inner_upper, inner_lower),
        upper_teeth=upper_teeth,
        lower_teeth=lower_teeth,
        tooth_gaps=upper_gaps + lower_gaps,
        tongue=spline(pose.project(tongue_local), closed=True),
        cheeks=p("5.1", "5.2"),
        # thrust_tongue_tip (FAP 45) moves 6.1 forward; past the lower teeth's edge 9.11 the tip lies over them
        tongue_out=bool(pose.local[ix["6.1"], 2] > pose.local[ix["9.11"], 2]),
    )
