"""Geometry of the deformed face (not pixels): each FAP moves its point, the mouth, lids, visemes,
expressions and head rotations do what spec_notes.md "Face renderer" says."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.face import FAPS, fap
from mpeg4fa.render.contours import polygon_area, spline
from mpeg4fa.render.deform import MIN_LIP, deform, fap_vector
from mpeg4fa.render.model import HEAD_FAPS, JAW_FAPS, MOTION_VECTORS, POINT_FAPS, face_model
from tests.hypothesis_profiles import examples

from .support import contours, high_level_pose, inner_gaps, pose, x, y

MODEL = face_model()
IRISD0 = MODEL.fapu.irisd0
# FAPs whose positive motion closes the lips or the eyes: moved the other way, so no contact rule acts
CLOSING = {4, 5, 8, 9, 10, 11, 19, 20, 21, 22, 51, 52, 55, 56, 57, 58}


@pytest.mark.parametrize("number", [*POINT_FAPS, *JAW_FAPS])
def test_each_fap_moves_its_feature_point_by_value_times_fapu(number: int) -> None:
    info = fap(number)
    assert info.unit is not None and info.motion is not None and info.feature_point is not None
    value = -100 if number in CLOSING else 100
    moved = pose({number: value}).local[MODEL.index[info.feature_point]]
    expected = np.array(MOTION_VECTORS[info.motion]) * value * MODEL.fapu.unit(info.unit)
    assert moved - MODEL.neutral[MODEL.index[info.feature_point]] == pytest.approx(expected, abs=1e-9)


def test_inner_mouth_area_grows_with_open_jaw() -> None:
    areas = [polygon_area(contours({3: j}).inner_mouth) for j in (0, 128, 256, 512, 1024)]
    assert areas[0] == pytest.approx(0, abs=1e-9)
    assert all(a < b for a, b in pairwise(areas))
    # the chin drops by open_jaw x MNS
    assert y(pose({3: 1024}), "2.1") - y(pose(), "2.1") == pytest.approx(-MODEL.fapu.mns0)


def test_close_t_l_eyelid_closes_the_left_eye_only() -> None:
    gaps, areas, right = [], [], []
    for v in (0, 256, 512, 1024, 1080):
        p = pose({19: v})
        gaps.append(y(p, "3.1") - y(p, "3.3"))
        right.append(y(p, "3.2") - y(p, "3.4"))
        areas.append(polygon_area(contours({19: v}).eyes[0]))
    assert gaps[:4] == pytest.approx([IRISD0, IRISD0 * 0.75, IRISD0 * 0.5, 0.0])
    assert gaps[4] == pytest.approx(0.0)  # past closed the lid stops at the lower one
    assert all(a > b for a, b in pairwise(areas[:4])) and areas[3] == pytest.approx(0, abs=1e-9)
    assert right == pytest.approx([IRISD0] * 5)
    assert polygon_area(contours({19: 1024}).eyes[1]) == pytest.approx(areas[0])


def test_the_pp_viseme_closes_the_lips() -> None:
    pp = high_level_pose({1: (1, 0, 63, 0)})  # viseme_select1 = PP, blend 63
    assert max(abs(g) for g in inner_gaps(pp)) < 1e-9
    from mpeg4fa.render.contours import face_contours

    assert polygon_area(face_contours(pp).inner_mouth) < 1e-6
    aa = high_level_pose({1: (10, 0, 63, 0)})
    assert min(inner_gaps(aa)) > 5 and polygon_area(face_contours(aa).inner_mouth) > 100


def test_ff_tucks_the_lower_lip_under_the_upper_teeth() -> None:
    ff = high_level_pose({1: (2, 0, 63, 0)})
    assert y(ff, "2.3") <= y(ff, "9.10") < y(ff, "2.2")  # the upper teeth show, down to the lower lip


def test_joy_raises_the_lip_corners() -> None:
    joy, neutral = high_level_pose({2: (1, 63, 0, 0, 0, 0)}), pose()
    for corner in ("2.4", "2.5", "8.3", "8.4"):
        assert y(joy, corner) > y(neutral, corner) + 1.0
    # and pulls them back toward the ears
    assert x(joy, "8.3") > x(neutral, "8.3") and x(joy, "8.4") < x(neutral, "8.4")
    sadness = high_level_pose({2: (2, 63, 0, 0, 0, 0)})
    assert y(sadness, "8.3") < y(neutral, "8.3")


def test_half_intensity_is_about_half_the_motion() -> None:
    full = y(high_level_pose({2: (1, 63, 0, 0, 0, 0)}), "8.3") - y(pose(), "8.3")
    half = y(high_level_pose({2: (1, 32, 0, 0, 0, 0)}), "8.3") - y(pose(), "8.3")
    assert half == pytest.approx(full * 32 / 63, rel=0.05)


def _outline_sides(values: dict[int, float]) -> tuple[float, float]:
    """Distance from the nose tip to the outline's left (+x) and right (-x) extremes."""
    c = contours(values)
    nose = c.nose_tip[0]
    return float(c.outline[:, 0].max() - nose), float(nose - c.outline[:, 0].min())


def test_head_yaw_turns_the_outline() -> None:
    left, right = _outline_sides({})
    assert left == pytest.approx(right)
    left, right = _outline_sides({49: 20000})  # 0.2 rad to the face's left
    assert left < right - 20
    c0, c1 = contours(), contours({49: 20000})
    assert c1.nose_tip[0] > c0.nose_tip[0] + 15
    assert c1.outline[:, 0].mean() > c0.outline[:, 0].mean()  # the outline shifts, less than the nose
    assert c1.outline[:, 0].mean() - c0.outline[:, 0].mean() < c1.nose_tip[0] - c0.nose_tip[0]
    mirrored = _outline_sides({49: -20000})
    assert mirrored == pytest.approx((right, left))


def test_head_pitch_and_roll() -> None:
    assert y(pose({48: 20000}), "9.3") < y(pose(), "9.3") - 15  # pitch down: the nose goes down
    assert x(pose({50: 20000}), "11.4") < -20  # roll right: the top of the head goes to the face's right
    assert np.array_equal(pose({48: 20000}).xy("m.collar"), pose().xy("m.collar"))  # the body stays


def test_eyeballs_and_pupils() -> None:
    p = pose({23: 20000, 25: 20000, 29: 200})
    iris = p.project(p.irises)
    assert iris[0, 0] > x(p, "3.5") and iris[0, 1] < y(p, "3.5")  # left eye looks left and down
    assert iris[1] == pytest.approx(pose().project(pose().irises)[1])  # the right eye did not move
    assert p.pupil_radii[0] > pose().pupil_radii[0] and p.pupil_radii[1] == pose().pupil_radii[1]


def test_followers_move_with_their_neighbours() -> None:
    base = pose()
    moved = pose({51: -200})  # outer upper midlip up
    lift = y(moved, "8.1") - y(base, "8.1")
    assert lift > 0
    assert y(moved, "8.10") - y(base, "8.10") == pytest.approx(0.6 * lift)
    assert y(moved, "8.9") - y(base, "8.9") == pytest.approx(0.6 * lift)


def test_inner_and_outer_lip_fill_each_other_in() -> None:
    assert y(pose({4: -200}), "8.1") == pytest.approx(y(pose({4: -200, 51: -200}), "8.1"))
    assert y(pose({59: 200}), "2.4") == pytest.approx(y(pose(), "2.4"))  # 12 -> 59 only, not back


def test_open_jaw_below_zero_is_closed() -> None:
    assert np.array_equal(pose({3: -500}).local, pose().local)


LIP_FAPS = [n for n in range(3, 19)] + [n for n in range(51, 61)] + [19, 20, 21, 22]


@settings(max_examples=examples(80), deadline=None)
@given(st.lists(st.integers(-1500, 1500), min_size=len(LIP_FAPS), max_size=len(LIP_FAPS)))
def test_lips_and_lids_never_pass_through_each_other(values: list[int]) -> None:
    p = pose(dict(zip(LIP_FAPS, values)))
    assert min(inner_gaps(p)) >= -1e-9
    for outer, inner in (("8.1", "2.2"), ("8.5", "2.6"), ("8.6", "2.7")):
        assert y(p, outer) >= y(p, inner) + MIN_LIP - 1e-9
    for outer, inner in (("8.2", "2.3"), ("8.7", "2.8"), ("8.8", "2.9")):
        assert y(p, outer) <= y(p, inner) - MIN_LIP + 1e-9
    for upper, lower in (("3.1", "3.3"), ("3.2", "3.4")):
        assert y(p, upper) >= y(p, lower) - 1e-9


def test_spline_passes_through_its_points() -> None:
    pts = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 1.0], [4.0, 4.0]])
    open_curve = spline(pts)
    assert open_curve[0] == pytest.approx(pts[0]) and open_curve[-1] == pytest.approx(pts[-1])
    for q in pts:
        assert np.min(np.linalg.norm(open_curve - q, axis=1)) < 1e-9
    closed = spline(pts, closed=True)
    for q in pts:
        assert np.min(np.linalg.norm(closed - q, axis=1)) < 1e-9


def test_fap_vector_rejects_high_level_faps() -> None:
    with pytest.raises(ValueError):
        fap_vector({1: 3})
    assert deform(fap_vector({3: 100})).local[MODEL.index["2.1"], 1] < MODEL.neutral[MODEL.index["2.1"], 1]


def test_point_faps_cover_every_translating_low_level_fap() -> None:
    translating = {f.number for f in FAPS if not f.high_level and f.motion in MOTION_VECTORS}
    rotations = {23, 24, 25, 26, *HEAD_FAPS}  # their "motion" is the sense of a rotation
    assert set(POINT_FAPS) | set(JAW_FAPS) | rotations == translating


def test_pushed_lips_look_fuller_and_pressed_lips_thinner() -> None:
    neutral = pose()
    assert y(pose({17: 200}), "8.1") > y(neutral, "8.1") and y(pose({16: 200}), "8.2") < y(neutral, "8.2")
    pp = high_level_pose({1: (1, 0, 63, 0)})  # PP pulls both lips back a little
    assert y(pp, "8.1") - y(pp, "2.2") < y(neutral, "8.1") - y(neutral, "2.2")


def test_a_narrowed_mouth_keeps_its_points_in_order() -> None:
    for value in (-280, -600, -2000):
        p = pose({6: value, 7: value, 53: value, 54: value})
        xs = [x(p, q) for q in ("2.4", "2.6", "2.2", "2.7", "2.5")]
        assert xs == sorted(xs, reverse=True) and x(p, "2.4") >= 3.0 - 1e-9
