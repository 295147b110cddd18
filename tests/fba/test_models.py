"""The Fenwick model against the spec's plain cumul/freq tables (fba.md s7 [VE] update)."""

from __future__ import annotations

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.codecs.fba.constants import MAX_FREQUENCY
from mpeg4fa.codecs.fba.models import FenwickModel, PlainModel, uniform_bounds
from tests.hypothesis_profiles import examples


def _same(fast: FenwickModel, plain: PlainModel) -> None:
    assert fast.cumul_list() == plain.cumul_list()
    assert fast.total == plain.total
    for s in range(plain.n):
        assert fast.bounds(s) == plain.bounds(s)


def test_uniform_start() -> None:
    for n in (1, 2, 3, 15, 29, 721):
        plain = PlainModel(n)
        assert plain.cumul == [n - j for j in range(n + 1)]
        _same(FenwickModel(n), plain)
        assert all(uniform_bounds(n, s) == plain.bounds(s) for s in range(n))


@pytest.mark.parametrize("n", [1, 2, 5, 64, 721])
def test_updates_and_halving_agree(n: int) -> None:
    rng = random.Random(n)
    fast, plain = FenwickModel(n), PlainModel(n)
    halvings = 0
    for step in range(3 * MAX_FREQUENCY):
        s = min(int(rng.expovariate(0.3)), n - 1) if rng.random() < 0.8 else rng.randrange(n)
        before = plain.total
        fast.update(s)
        plain.update(s)
        halvings += plain.total < before
        assert fast.total == plain.total <= MAX_FREQUENCY
        if step % 997 == 0 or plain.total < before:
            _same(fast, plain)
    assert halvings >= 2  # the halving path really ran
    _same(fast, plain)


@pytest.mark.parametrize("n", [1, 3, 17, 100])
def test_find_agrees_for_every_cum(n: int) -> None:
    rng = random.Random(7)
    fast, plain = FenwickModel(n), PlainModel(n)
    for _ in range(200):
        s = rng.randrange(n)
        fast.update(s)
        plain.update(s)
    for cum in range(plain.total):
        s = plain.find(cum)
        lo, hi = plain.bounds(s)
        assert lo <= cum < hi
        assert fast.find(cum) == s


@settings(max_examples=examples(60), deadline=None)
@given(st.integers(1, 300), st.lists(st.integers(0, 10**6), max_size=400))
def test_random_update_sequences(n: int, picks: list[int]) -> None:
    fast, plain = FenwickModel(n), PlainModel(n)
    for p in picks:
        fast.update(p % n)
        plain.update(p % n)
    _same(fast, plain)


def test_halving_rule_by_hand() -> None:
    # freq = (freq + 1) // 2 when the total reaches 16383, before the increment.
    plain = PlainModel(3)
    plain.freq = [16000, 380, 3]
    plain.cumul = [16383, 383, 3, 0]
    fast = FenwickModel(3)
    for s, f in enumerate(plain.freq):
        for _ in range(f - 1):
            fast.update(s)
    assert fast.cumul_list() == plain.cumul
    plain.update(1)
    fast.update(1)
    assert plain.freq == [8000, 191, 2]
    assert plain.cumul == [8193, 193, 2, 0]
    assert fast.cumul_list() == plain.cumul
