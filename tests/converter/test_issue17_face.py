"""Issue 17, "The face": the overshoot limit of interrupted Hermite transitions and FAP 2's fading slots.

- ``overshoot="limit"``: a Hermite segment stays within [min(a_s, a) - M, max(a_s, a) + M], M the documented
  margin (curves.overshoot_margin), and the curve stays C1 (the inherited slope is kept at the junction);
- ``expression_slots="fade"``: an expression entering or leaving FAP 2's two slots changes its shown
  intensity per frame by at most max(its track's change, the fade step);
- the old rules (``allow``, ``rank``) give the old output; streaming equals batch under both.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.cli.options import add_converter_args, converter_options, refuse_converter_options
from mpeg4fa.converter import ConverterOptions, Transition, convert
from mpeg4fa.converter.convert import ExpressionSlots, expression_rows, fade_step
from mpeg4fa.converter.curves import ONE, Segment, brake_span, evaluate, overshoot_margin, start_state
from mpeg4fa.converter.streaming import StreamingConverter
from mpeg4fa.converter.tracks import build_tracks, track_values
from mpeg4fa.converter.visemes import TickClock
from mpeg4fa.errors import InputError, UsageError
from mpeg4fa.script import parse_script
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.table.io import read_table
from mpeg4fa.timing import BookmarkTiming, Timeline
from mpeg4fa.vtts.params import VttsParams
from tests.cli_run import run_mpeg4fa_text
from tests.converter.test_convert import _timelines
from tests.hypothesis_profiles import examples

H = Transition.HERMITE
LAM = Fraction(1)
ROOT = Path(__file__).resolve().parents[2]


def _track(spec: list[tuple[int, int, int]], limit: bool) -> list[Segment]:
    return build_tracks(_events(spec), H, LAM, limit=limit)[(31, 0)]


def _events(spec: list[tuple[int, int, int]]) -> list[tuple[tuple[int, int], int, int, int, int]]:
    """(gap, T, a) per bookmark of FAP 31 to build_tracks' events."""
    t, events = 0, []
    for i, (gap, duration, target) in enumerate(spec):
        t += gap
        events.append(((31, 0), t, duration, target, i))
    return events


def _values(track: list[Segment]) -> np.ndarray:  # type: ignore[type-arg]
    end = track[-1].t0 + max(s.duration for s in track) + 5
    return track_values(track, TickClock(Fraction(1000)), 0, end, H, LAM, -(10**7), 10**7)


def _limited_reference(seg: Segment, tau: Fraction) -> tuple[Fraction, Fraction]:
    """Value and slope per unit tau of the limited curve, in FAPU, written out on its own: the paper's (4)
    with the g_s basis t (1 - t)^2 replaced by eps (t/eps) (1 - t/eps)^2 on [0, eps] and 0 after.

    Exact (fractions), in factored form, the same polynomials in fewer operations (the tests call it some
    50,000 times): (2t^3 - 3t^2 + 1) a_s + (-2t^3 + 3t^2) a = a_s + t^2 (3 - 2t) (a - a_s), its derivative
    6t (1 - t) (a - a_s); x^3 - 2x^2 + x = x (x - 1)^2, its derivative 3x^2 - 4x + 1 = (3x - 1)(x - 1)."""
    a_s, g, a, eps = Fraction(seg.a_s, ONE), Fraction(seg.g_s, ONE), Fraction(seg.target), seg.brake
    rise = a - a_s
    value = a_s + tau * tau * (3 - 2 * tau) * rise
    slope = 6 * tau * (1 - tau) * rise
    if tau < eps:
        x = tau / eps
        value += g * eps * x * (x - 1) ** 2
        slope += g * (3 * x - 1) * (x - 1)
    return value, slope


def test_issue_17_overshoot_reproduced_and_limited() -> None:
    # FAP 31 rising to 1400 over 600 ms, interrupted at 350 ms (at 873.4, 3.40 FAPU/ms) by 820 over 1000 ms:
    # the inherited slope carried the paper's curve to 1364 (the issue's numbers).
    spec = [(0, 600, 1400), (350, 1000, 820)]
    old, new = _track(spec, limit=False), _track(spec, limit=True)
    assert int(_values(old).max()) == 1364 and old[1].brake == 1
    seg = new[1]
    assert (seg.a_s, seg.g_s) == (old[1].a_s, old[1].g_s)  # the same start state: C1 at the junction
    bound = max(Fraction(seg.a_s, ONE), Fraction(seg.target)) + overshoot_margin(seg.a_s, seg.target)
    assert bound == Fraction(seg.a_s, ONE) * 9 / 8  # M = |a_s| / 8 = 109.2
    peak = int(_values(new).max())
    assert peak == 982 and peak <= bound
    assert 0 < seg.brake < 1 and seg.brake == 27 * overshoot_margin(seg.a_s, seg.target) / (4 * Fraction(seg.g_s, ONE))


_spec = st.lists(st.tuples(st.integers(0, 900), st.integers(1, 2000), st.integers(-2000, 2000)), min_size=2, max_size=6)


@settings(max_examples=examples(150), deadline=None)
@given(_spec)
def test_limited_segments_stay_within_start_target_and_margin(spec: list[tuple[int, int, int]]) -> None:
    track = _track(spec, limit=True)
    values = _values(track)
    for i, seg in enumerate(track):
        nxt = track[i + 1].t0 if i + 1 < len(track) else len(values)
        a0 = Fraction(seg.a_s, ONE)
        margin = overshoot_margin(seg.a_s, seg.target)
        low, high = min(a0, seg.target) - margin, max(a0, seg.target) + margin
        shown = values[seg.t0 : min(nxt, seg.t0 + seg.duration)]
        # every frame (one per ms), rounded to integers: within the bounds +- 1/2
        assert (shown >= math.ceil(low - Fraction(1, 2))).all() and (shown <= math.floor(high + Fraction(1, 2))).all()
        # the exact curve on a grid finer where the compressed g_s term lives, and the integers there
        taus = {Fraction(j, 64) for j in range(64)} | {seg.brake * Fraction(j, 16) for j in range(16)}
        for tau in sorted(t for t in taus if t < 1):
            assert low <= _limited_reference(seg, tau)[0] <= high
        for ms in range(seg.t0, seg.t0 + len(shown), max(1, len(shown) // 16)):
            assert evaluate(seg, H, LAM, ms - seg.t0, seg.duration) == values[ms]
        # ends at a with a horizontal tangent, as the paper's curve
        assert _limited_reference(seg, Fraction(1)) == (seg.target, 0)


@settings(max_examples=examples(300), deadline=None)
@given(_spec)
def test_limited_curve_is_c1_at_junctions_and_at_the_brake(spec: list[tuple[int, int, int]]) -> None:
    track = _track(spec, limit=True)
    for prev, seg in itertools.pairwise(track):
        elapsed = seg.t0 - prev.t0
        if elapsed >= prev.duration:
            assert (seg.a_s, seg.g_s) == (prev.target * ONE, 0)
            continue
        value, slope = _limited_reference(prev, Fraction(elapsed, prev.duration))
        assert abs(Fraction(seg.a_s, ONE) - value) <= Fraction(1, ONE)
        # FAPU per ms on both sides of the junction, within the 2^-32 rounding of the start state
        assert abs(Fraction(seg.g_s, ONE) / seg.duration - slope / prev.duration) <= Fraction(1, ONE)
        assert _limited_reference(seg, Fraction(0))[1] == Fraction(seg.g_s, ONE)  # the segment starts with it
    for seg in track:
        if seg.brake < 1:  # the compressed g_s term ends with value 0 and slope 0: C1 at eps too
            left_value, left_slope = _limited_reference(seg, seg.brake * (1 - Fraction(1, 10**12)))
            value, slope = _limited_reference(seg, seg.brake)
            assert abs(left_value - value) < Fraction(1, 10**6) and abs(left_slope - slope) < Fraction(1, 10**6)


@settings(max_examples=examples(200), deadline=None)
@given(st.integers(-3000, 3000), st.integers(-3000, 3000), st.integers(-(10**5), 10**5))
def test_brake_only_where_the_paper_curve_leaves_the_bounds(a_s: int, a: int, g: int) -> None:
    seg = Segment(0, 1000, a, a_s * ONE, g * ONE)
    margin = overshoot_margin(seg.a_s, a)
    grid = [Fraction(u, 200) for u in range(201)]
    exact = [_limited_reference(seg, tau)[0] for tau in grid]  # the paper's curve (eps 1)
    inside = all(min(a_s, a) - margin <= v <= max(a_s, a) + margin for v in exact)
    eps = brake_span(seg.a_s, seg.g_s, a)
    if eps == 1:
        assert inside
    else:
        assert eps == 27 * margin / (4 * abs(Fraction(g)))
        limited = Segment(0, 1000, a, a_s * ONE, g * ONE, brake=eps)
        taus = grid + [eps * Fraction(j, 32) for j in range(32)]
        assert all(min(a_s, a) - margin <= _limited_reference(limited, t)[0] <= max(a_s, a) + margin for t in taus)


def test_target_equal_to_start() -> None:
    # d = 0: the paper's curve is a_s + g t (1 - t)^2, peak 4 g / 27 at t = 1/3; M = |a_s| / 8 (at least 1)
    assert brake_span(800 * ONE, 100 * ONE, 800) == 1  # 14.8 <= 100
    assert brake_span(800 * ONE, 1000 * ONE, 800) == Fraction(27 * 100, 4 * 1000)  # 148 > 100
    assert overshoot_margin(0, 0) == 1 and brake_span(0, 100 * ONE, 0) == Fraction(27, 400)


def test_old_rule_is_the_paper_curve_bit_for_bit() -> None:
    spec = [(0, 600, 1400), (350, 1000, 820), (300, 400, -200), (100, 800, 500)]
    old = _track(spec, limit=False)
    assert all(seg.brake == 1 for seg in old)
    # the default of build_tracks is the old rule: the values of the paper's (4) and (5) as before issue 17
    assert np.array_equal(_values(old), _values(build_tracks(_events(spec), H, LAM)[(31, 0)]))
    assert start_state(old[0], H, LAM, 350, 1000) == (old[1].a_s, old[1].g_s)


# -- FAP 2 ------------------------------------------------------------------------------------------------


def _shown(rows: np.ndarray) -> np.ndarray:  # type: ignore[type-arg]
    """(frames, 7): each expression's intensity as FAP 2 shows it (0 when it holds no slot)."""
    out = np.zeros((rows.shape[0], 7), np.int64)
    for k, (s1, i1, s2, i2, _, _) in enumerate(rows.tolist()):
        if i1:
            out[k, s1] = i1
        if i2:
            out[k, s2] = i2
    return out


THREE = "<FAP 2 1 50 400>a <FAP 2 6 40 400>b <FAP 2 3 45 600>c <FAP 2 6 0 800>d <FAP 2 3 0 300>e."
THREE_TIMES = (0, 300, 800, 1400, 2600)


def _three(**rules: str) -> FapTable:
    timeline = Timeline(3000, (), (), tuple(BookmarkTiming(i, t) for i, t in enumerate(THREE_TIMES)))
    return convert(parse_script(THREE), timeline, ConverterOptions(visemes=False, **rules)).table


def test_three_expressions_fade_in_and_out_of_the_slots() -> None:
    step = fade_step(Fraction(25))
    assert step == 13  # 63 over 200 ms at 40 ms a frame, rounded up
    old, new = _shown(_three(expression_slots="rank").fap_values(2)), _shown(_three().fap_values(2))
    # the old rule: anger (45) takes surprise's (40) slot at once, both jump by 40
    assert np.abs(np.diff(old, axis=0)).max() == 40
    # the fade: surprise leaves 40, 27, 14, 1, 0 and anger enters 13, 26, 39, 45
    assert np.abs(np.diff(new, axis=0)).max() <= step
    assert new[31:39, 6].tolist() == [40, 27, 14, 1, 0, 0, 0, 0] and new[31:39, 3].tolist() == [
        0,
        0,
        0,
        0,
        13,
        26,
        39,
        45,
    ]
    assert (new[:, 1] == old[:, 1]).all()  # joy keeps its slot
    assert ((new > 0).sum(axis=1) <= 2).all()


_amps = st.lists(st.lists(st.integers(0, 63), min_size=6, max_size=6).map(lambda r: [0, *r]), min_size=1, max_size=40)


@settings(max_examples=examples(300), deadline=None)
@given(_amps, st.sampled_from([1, 6, 13, 63]))
def test_fade_bounds_every_change_by_the_tracks_or_the_step(amps: list[list[int]], step: int) -> None:
    amplitudes = np.array(amps, np.int64)
    rows = ExpressionSlots(step).rows(amplitudes)
    shown = _shown(rows)
    assert (shown <= amplitudes).all() and ((shown > 0).sum(axis=1) <= 2).all()
    previous_amp, previous_shown = np.zeros(7, np.int64), np.zeros(7, np.int64)
    for amp, now in zip(amplitudes, shown, strict=True):
        assert (np.abs(now - previous_shown) <= np.maximum(np.abs(amp - previous_amp), step)).all()
        previous_amp, previous_shown = amp, now
    # select1 carries the larger intensity (ties: the lower number), as under "rank"
    for s1, i1, s2, i2, _, _ in rows.tolist():
        assert i1 > i2 or (i1 == i2 and (i1 == 0 or s1 < s2))
    # chunked (the streaming converter) equals one call
    slots = ExpressionSlots(step)
    chunks = [slots.rows(amplitudes[i : i + 3]) for i in range(0, len(amps), 3)]
    assert np.array_equal(np.concatenate(chunks), rows)


@settings(max_examples=examples(200), deadline=None)
@given(_amps)
def test_fade_equals_rank_while_at_most_two_expressions_are_active(amps: list[list[int]]) -> None:
    amplitudes = np.array(amps, np.int64)
    for k, weaker in enumerate(np.argsort(-amplitudes[:, 1:], axis=1, kind="stable")[:, 2:] + 1):
        amplitudes[k, weaker] = 0  # at most two expressions non-zero in any frame: none ever waits for a slot
    assert np.array_equal(ExpressionSlots(13).rows(amplitudes), expression_rows(amplitudes))


# -- options, streaming, m4fa, CLI --------------------------------------------------------------------------


@settings(max_examples=examples(100), deadline=None)
@given(
    _timelines(),
    st.sampled_from([Fraction(25), Fraction(30000, 1001)]),
    st.sampled_from([("limit", "fade"), ("allow", "rank")]),
)
def test_streaming_equals_batch_under_both_rules(case, fps: Fraction, rules: tuple[str, str]) -> None:  # type: ignore[no-untyped-def]
    script, timeline = case
    options = ConverterOptions(fps=fps, visemes=False, overshoot=rules[0], expression_slots=rules[1])
    batch = convert(script, timeline, options).table
    stream = StreamingConverter(script, options)
    chunks = [stream.push_bookmark(b.index, b.time_ms or 0) for b in timeline.bookmarks]
    chunks.append(stream.finish(timeline.duration_ms))
    assert FapTable.concat(chunks) == batch


def test_options_check_the_rule_names() -> None:
    assert (ConverterOptions().overshoot, ConverterOptions().expression_slots) == ("limit", "fade")
    with pytest.raises(UsageError, match="overshoot must be one of allow, limit"):
        ConverterOptions(overshoot="clip")
    with pytest.raises(UsageError, match="expression_slots must be one of rank, fade"):
        ConverterOptions(expression_slots="sum")


def test_m4fa_carries_the_rules_and_old_documents_mean_the_old_rules() -> None:
    new = VttsParams(ConverterOptions())
    doc = json.loads(new.to_bytes())
    assert doc["converter"]["overshoot"] == "limit" and doc["converter"]["expression_slots"] == "fade"
    assert VttsParams.from_bytes(new.to_bytes()) == new
    mixed = VttsParams(ConverterOptions(overshoot="allow"))
    assert "overshoot" not in json.loads(mixed.to_bytes())["converter"]
    assert VttsParams.from_bytes(mixed.to_bytes()) == mixed
    del doc["converter"]["overshoot"], doc["converter"]["expression_slots"]  # a 0.1.0 encoder's document
    old = VttsParams.from_bytes(json.dumps(doc, sort_keys=True, separators=(",", ":")).encode())
    assert (old.converter.overshoot, old.converter.expression_slots) == ("allow", "rank")
    assert old.to_bytes() == json.dumps(doc, sort_keys=True, separators=(",", ":")).encode()  # 0.1.0's bytes
    doc["converter"]["overshoot"] = "clip"
    with pytest.raises(InputError, match="expected one of allow, limit") as e:
        VttsParams.from_bytes(json.dumps(doc).encode(), "x.mp4", ("moov", "udta", "m4fa"))
    assert "converter -> overshoot" in str(e.value)


def test_cli_options_default_to_the_new_rules() -> None:
    p = argparse.ArgumentParser()
    add_converter_args(p)
    default = converter_options(p.parse_args([]))
    assert (default.overshoot, default.expression_slots) == ("limit", "fade")
    old = p.parse_args(["--overshoot", "allow", "--expression-slots", "rank"])
    assert (converter_options(old).overshoot, converter_options(old).expression_slots) == ("allow", "rank")
    with pytest.raises(UsageError, match="--overshoot, --expression-slots: a table"):
        refuse_converter_options(old, "a table")


def test_cli_convert_overshoot_option(tmp_path: Path) -> None:
    script = tmp_path / "brows.txt"
    script.write_text("Up <FAP 31 1400 600>they go <FAP 31 820 1000>and settle.\n")
    timing = tmp_path / "brows.timing.json"
    timing.write_text(
        json.dumps(
            {
                "format": "mpeg4fa-timing",
                "version": 1,
                "duration_ms": 1500,
                "engine": {"name": "hand-written", "version": "1", "voice": "none"},
                "phonemes": [],
                "words": [],
                "bookmarks": [{"index": 0, "time_ms": 0}, {"index": 1, "time_ms": 350}],
            }
        )
    )
    peaks = {}
    for rule in ("allow", "limit", None):
        out = tmp_path / f"{rule}.json"
        args = ["animate", str(script), "--timing", str(timing), "--fps", "1000", "--no-visemes", "-o", str(out)]
        args += ["--overshoot", rule] if rule else []
        done = run_mpeg4fa_text(*args)
        assert done.returncode == 0, done.stderr
        peaks[rule] = int(read_table(out).table.column("raise_l_i_eyebrow").max())
    assert peaks == {"allow": 1364, "limit": 982, None: 982}


@settings(max_examples=examples(150), deadline=None)
@given(
    st.lists(
        # two in three 0: frames of at most two expressions (steady runs) and of three or more alternate
        st.lists(st.just(0) | st.just(0) | st.integers(1, 63), min_size=6, max_size=6).map(lambda r: [0, *r]),
        min_size=1,
        max_size=60,
    ),
    st.integers(1, 20),
    st.integers(1, 63),
)
def test_skipping_steady_runs_equals_the_frame_by_frame_slots(rows: list[list[int]], cut: int, step: int) -> None:
    """ExpressionSlots.rows (rank's rows over steady runs) equals the plain per-frame loop, in one call or
    cut into two (the state carried), whatever the expressions do."""
    amplitudes = np.array(rows, np.int64)
    expected = ExpressionSlots(step).rows_by_frame(amplitudes)
    assert (ExpressionSlots(step).rows(amplitudes) == expected).all()
    slots = ExpressionSlots(step)
    halves = [slots.rows(amplitudes[:cut]), slots.rows(amplitudes[cut:])]
    assert (np.concatenate(halves) == expected).all()
