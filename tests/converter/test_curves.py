"""Equations (1)-(5) of the paper against values computed by hand, and the tracks built from them."""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.converter.curves import DEFAULT_LAMBDA, ONE, Segment, Transition, evaluate, round_div, start_state
from mpeg4fa.converter.tracks import build_tracks, track_values
from mpeg4fa.converter.visemes import TickClock
from tests.hypothesis_profiles import examples

H, L = Transition.HERMITE, Transition.LINEAR


def test_round_div_halves_away_from_zero() -> None:
    assert [round_div(n, 2) for n in (-3, -1, 1, 3, 4)] == [-2, -1, 1, 2, 2]


def test_equation_1_linear() -> None:
    seg = Segment(0, 100, 50, a_s=10 * ONE)
    assert evaluate(seg, L, Fraction(1), 25, 100) == 20  # 10 + 40 * 0.25


def test_equation_4_hermite() -> None:
    assert evaluate(Segment(0, 100, 40), H, Fraction(1), 50, 100) == 20  # 40 * (3/4 - 2/8)
    assert evaluate(Segment(0, 100, 40), H, Fraction(1), 25, 100) == 6  # 40 * (3/16 - 2/64) = 6.25
    # a_s = 10, a = 30, g_s = 20 at t = 1/2: 10/2 + 30/2 + 20 * (1/8 - 1/2 + 1/2) = 22.5 -> 23
    assert evaluate(Segment(0, 100, 30, a_s=10 * ONE, g_s=20 * ONE), H, Fraction(1), 50, 100) == 23


def test_equation_5_gradient_rescaled_to_the_next_segment() -> None:
    prev = Segment(0, 100, 40)
    # at t = 1/2: g = (6/4 - 3)(0 - 40) = 60 per unit of the old T = 0.6 FAPU/ms = 120 per unit of T = 200 ms
    assert start_state(prev, H, Fraction(1), 50, 200) == (20 * ONE, 120 * ONE)
    # finished transitions give (a, 0), also exactly at t0 + T
    assert start_state(prev, H, Fraction(1), 100, 200) == (40 * ONE, 0)
    assert start_state(prev, L, Fraction(1), 30, 200) == (12 * ONE, 0)


def test_equations_2_and_3_normalised() -> None:
    exp, log = Transition.EXPONENTIAL, Transition.LOGISTIC
    # (1 - e^-0.5) / (1 - e^-1) = 0.62246 -> 62
    assert evaluate(Segment(0, 100, 100), exp, DEFAULT_LAMBDA[exp], 50, 100) == 62
    # logistic lambda 10: symmetric about t = 1/2; at t = 1/4: (s(-2.5) - s(-5)) / (s(5) - s(-5)) = 0.0701
    assert evaluate(Segment(0, 100, 100), log, DEFAULT_LAMBDA[log], 50, 100) == 50
    assert evaluate(Segment(0, 100, 100), log, DEFAULT_LAMBDA[log], 25, 100) == 7
    for transition in Transition:
        lam = DEFAULT_LAMBDA.get(transition, Fraction(1))
        assert evaluate(Segment(0, 1000, 1000, a_s=-200 * ONE), transition, lam, 0, 1000) == -200
        assert evaluate(Segment(0, 1000, 1000, a_s=-200 * ONE), transition, lam, 999, 1000) >= 990


def _reference_hermite(a_s: Fraction, g_s: Fraction, a: int, tau: Fraction) -> tuple[Fraction, Fraction]:
    """Value and slope (per unit tau) of equation (4), written out independently with Fractions."""
    h00, h01, h10 = 2 * tau**3 - 3 * tau**2 + 1, -2 * tau**3 + 3 * tau**2, tau**3 - 2 * tau**2 + tau
    d00, d01, d10 = 6 * tau**2 - 6 * tau, -6 * tau**2 + 6 * tau, 3 * tau**2 - 4 * tau + 1
    return h00 * a_s + h01 * a + h10 * g_s, d00 * a_s + d01 * a + d10 * g_s


_bookmarks = st.lists(
    st.tuples(st.integers(0, 800), st.integers(0, 1500), st.integers(-500, 500)), min_size=1, max_size=8
)


def _track(spec: list[tuple[int, int, int]], transition: Transition = H) -> list[Segment]:
    t, events = 0, []
    for i, (gap, duration, target) in enumerate(spec):
        t += gap
        events.append(((31, 0), t, duration, target, i))
    return build_tracks(events, transition, Fraction(1))[(31, 0)]


@settings(max_examples=examples(300), deadline=None)
@given(_bookmarks)
def test_value_and_slope_continuity_in_ms_at_every_interruption(spec: list[tuple[int, int, int]]) -> None:
    track = _track(spec)
    for prev, seg in itertools.pairwise(track):
        elapsed = seg.t0 - prev.t0
        if elapsed >= prev.duration:
            assert (seg.a_s, seg.g_s) == (prev.target * ONE, 0)
            continue
        tau = Fraction(elapsed, prev.duration)
        value, slope = _reference_hermite(Fraction(prev.a_s, ONE), Fraction(prev.g_s, ONE), prev.target, tau)
        assert abs(Fraction(seg.a_s, ONE) - value) <= Fraction(1, ONE)
        if seg.duration:
            # slope in FAPU per ms must be the same on both sides
            assert abs(Fraction(seg.g_s, ONE) / seg.duration - slope / prev.duration) <= Fraction(1, ONE)


@settings(max_examples=examples(200), deadline=None)
@given(_bookmarks, st.sampled_from(list(Transition)))
def test_target_is_reached_exactly_at_t0_plus_t_and_held(
    spec: list[tuple[int, int, int]], transition: Transition
) -> None:
    track = _track(spec, transition)
    clock = TickClock(Fraction(1000))  # one frame per ms: every t0 + T is a frame
    end = track[-1].t0 + track[-1].duration + 5
    values = track_values(track, clock, 0, end + 1, transition, Fraction(1), -(10**6), 10**6)
    for i, seg in enumerate(track):
        nxt = track[i + 1].t0 if i + 1 < len(track) else end + 1
        if seg.t0 + seg.duration < nxt:
            assert values[seg.t0 + seg.duration] == seg.target
            assert (values[seg.t0 + seg.duration : nxt] == seg.target).all()
        if seg.duration == 0 and seg.t0 < nxt:
            assert values[seg.t0] == seg.target  # T = 0 is a step
    assert (values[: track[0].t0] == 0).all()


@settings(max_examples=examples(200), deadline=None)
@given(st.integers(-1000, 1000), st.integers(-1000, 1000), st.integers(1, 3000))
def test_no_overshoot_for_hermite_when_gs_is_zero(a_s: int, a: int, duration: int) -> None:
    seg = Segment(0, duration, a, a_s=a_s * ONE)
    values = [evaluate(seg, H, Fraction(1), u, duration) for u in range(0, duration, max(1, duration // 97))]
    assert all(min(a_s, a) <= v <= max(a_s, a) for v in values)
    assert values == sorted(values) or values == sorted(values, reverse=True)


def test_reset_returns_to_zero() -> None:
    track = _track([(0, 200, 300), (400, 100, 0)])
    values = track_values(track, TickClock(Fraction(100)), 0, 100, H, Fraction(1), -999, 999)
    assert values[20] == 300 and values[50] == 0 and (values[50:] == 0).all()


def test_values_are_clamped_to_the_track_range() -> None:
    # a fast rise interrupted by a fall back: the inherited slope overshoots the old target
    track = _track([(0, 100, 60), (60, 400, 10)])
    raw = track_values(track, TickClock(Fraction(1000)), 0, 600, H, Fraction(1), -999, 999)
    clamped = track_values(track, TickClock(Fraction(1000)), 0, 600, H, Fraction(1), 0, 63)
    assert raw.max() > 63  # g_s = 0.864 FAPU/ms carried into the fall overshoots to about 83
    assert clamped.max() <= 63 and clamped.min() >= 0
    assert np.array_equal(clamped, np.clip(raw, 0, 63))


@pytest.mark.parametrize("fps", [Fraction(25), Fraction(30000, 1001)])
def test_frames_sample_exactly_k_over_fps(fps: Fraction) -> None:
    track = _track([(0, 1000, 1000)], L)
    clock = TickClock(fps)
    values = track_values(track, clock, 0, 40, L, Fraction(1), 0, 2000)
    for k in range(40):
        t_ms = Fraction(1000 * k) / fps
        expected = min(t_ms, 1000)
        assert values[k] == round_div(expected.numerator * 1, expected.denominator)
