"""The converter's fast viseme rows against the plain per-frame reference (viseme_frame on each window)."""

from __future__ import annotations

import random
from fractions import Fraction

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.converter import Coarticulation
from mpeg4fa.converter.convert import _viseme_rows_reference, viseme_rows
from mpeg4fa.converter.visemes import (
    PP,
    Dominance,
    TickClock,
    VisemeSegment,
    build_segments,
    closure_frame,
    visemes_of_phonemes,
)
from mpeg4fa.timing import PhonemeTiming
from tests.hypothesis_profiles import examples

_SYMBOLS = ["", "p", "b", "m", "a", "aɪ", "h", "s", "ʃ", "u", "oʊ", "t", "f", "i", "ə"]


@settings(max_examples=examples(200), deadline=None)
@given(
    st.lists(st.tuples(st.sampled_from(_SYMBOLS), st.integers(0, 200)), max_size=60),
    st.sampled_from([Fraction(25), Fraction(30000, 1001), Fraction(60), Fraction(10)]),
    st.integers(1, 200),
    st.integers(1, 200),
    st.integers(0, 200),
    st.integers(0, 2**32 - 1),
)
def test_fast_viseme_rows_equal_the_reference(
    spec: list[tuple[str, int]], fps: Fraction, anticipation: int, carryover: int, hold: int, seed: int
) -> None:
    phonemes, t = [], 0
    for symbol, duration in spec:
        phonemes.append(PhonemeTiming(symbol, t, duration))
        t += duration
    clock = TickClock(fps)
    rng = random.Random(seed)
    weights = tuple(rng.choice([1, 1, 2, 3, 5, 8]) for _ in range(15))  # ties between visemes happen
    dominance = Dominance(Coarticulation(anticipation, carryover, hold, weights), clock)
    segments = build_segments(visemes_of_phonemes(phonemes, clock))
    n = -(-(t + 300) * fps.numerator // (1000 * fps.denominator))
    closures = {min(closure_frame(s, clock), max(n - 1, 0)) for s in segments if s.viseme == PP}
    for k0, k1 in ((0, n), (n // 3, n), (n // 2, n // 2)):
        fast = viseme_rows(segments, clock, dominance, k0, k1, closures)
        ref = _viseme_rows_reference(segments, clock, dominance, k0, k1, closures)
        assert fast.shape == ref.shape == (k1 - k0, 3)
        assert np.array_equal(fast, ref)


def _build_segments_reference(parts: list[VisemeSegment]) -> list[VisemeSegment]:
    """build_segments as first written: resolve every part to an object, then merge."""
    resolved, following = [], 0
    for part in reversed(parts):
        if part.viseme != -1:
            following = part.viseme
        resolved.append(VisemeSegment(part.start, part.end, following))
    resolved.reverse()
    merged: list[VisemeSegment] = []
    for seg in resolved:
        if merged and merged[-1].viseme == seg.viseme and merged[-1].end == seg.start:
            merged[-1] = VisemeSegment(merged[-1].start, seg.end, seg.viseme)
        else:
            merged.append(seg)
    return merged


@settings(max_examples=examples(300), deadline=None)
@given(st.lists(st.tuples(st.integers(-1, 14), st.integers(0, 40), st.integers(0, 3)), max_size=80))
def test_build_segments_equals_the_reference(spec: list[tuple[int, int, int]]) -> None:
    parts, t = [], 0
    for viseme, length, gap in spec:  # gaps and zero lengths too, as odd timelines give
        t += gap
        parts.append(VisemeSegment(t, t + length, viseme))
        t += length
    assert build_segments(parts) == _build_segments_reference(parts)
