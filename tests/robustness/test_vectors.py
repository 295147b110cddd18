"""The conformance vectors, damaged: truncated, bit-flipped, with bytes inserted and deleted.

By default each vector is cut at every byte of its first 256 bytes (the headers: MP4's boxes up to the
first samples, the FBA object and plane headers of the first frames, a table's header lines) and of its
last 32, at every byte of every start code of a raw FAP stream (cut inside and just after each plane's or
object's header) and at about 60 evenly spaced places in between (fewer for the ``SLOW`` readers).  A cut costs about what decoding the
prefix does, so the cuts near the end were most of the time (``test_readers.cuts``).  Under the ``nightly``
hypothesis profile or with ``MPEG4FA_FULL_ROBUSTNESS=1`` (``tests/hypothesis_profiles.exhaustive``) every
vector is cut at every byte (minutes).

By default a reader with more than :data:`PER_READER` vectors truncates an evenly spaced choice of them (its
first and last among them): the 40 conformance vectors come from the same few writers, so 28 MP4 files cut at
every box are mostly the same test, and they were a fifth of the suite's time.  ``exhaustive()`` takes every
one; the damage test below draws from all of them in any case.
"""

from __future__ import annotations

import signal
from collections.abc import Iterator
from functools import cache

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.hypothesis_profiles import examples, exhaustive

from .readers import READERS, on_alarm, vectors
from .test_readers import BOUNDARY, START_CODED, check, cuts

PER_READER = 6


def _chosen(labels: list[str]) -> list[str]:
    """At most :data:`PER_READER` of ``labels``, evenly spaced, the first and the last included."""
    if exhaustive() or len(labels) <= PER_READER:
        return labels
    picks = {round(k * (len(labels) - 1) / (PER_READER - 1)) for k in range(PER_READER)}
    return [labels[k] for k in sorted(picks)]


CASES = [(name, label) for name in sorted(READERS) for label in _chosen([label for label, _ in vectors(name)])]
pytestmark = pytest.mark.skipif(not CASES, reason="no conformance vectors in this checkout")


@pytest.fixture(autouse=True)
def _alarm() -> Iterator[None]:
    old = signal.signal(signal.SIGALRM, on_alarm)
    yield
    signal.setitimer(signal.ITIMER_REAL, 0)
    signal.signal(signal.SIGALRM, old)


@cache
def _vectors(name: str) -> tuple[tuple[str, bytes], ...]:
    """``vectors(name)``, read once per process (the damage tests draw from them in every example)."""
    return tuple(vectors(name))


def _vector(name: str, label: str) -> bytes:
    return dict(_vectors(name))[label]


# Decode and render everything up to the cut: a third of the cuts, and every byte of every third start code
# (fba and fba_resync, the same decoder without the listing, cut at every byte of every start code).
SLOW = {"flexmux_stream", "fba_inspect"}


@pytest.mark.parametrize(("name", "label"), CASES)
def test_vector_decodes_and_every_truncation_is_clean(name: str, label: str) -> None:
    """The vector decodes; each cut of it (``cuts``: all of them under ``exhaustive()``) is clean."""
    data = _vector(name, label)
    assert check(name, data) == "ok"
    for cut in cuts(data, name in START_CODED, *((96, 32, 30, 3) if name in SLOW else ())):
        check(name, data[:cut])


@pytest.mark.parametrize("name", sorted({n for n, _ in CASES}))
@settings(max_examples=examples(80), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_damaged_vectors(name: str, data: st.DataObject) -> None:
    raw = bytearray(data.draw(st.sampled_from([v for _, v in _vectors(name)])))
    for _ in range(data.draw(st.integers(1, 4))):
        at = data.draw(st.integers(0, len(raw) - 1)) if raw else 0
        kind = data.draw(st.sampled_from(["flip", "insert", "delete", "boundary"]))
        if kind == "flip" and raw:
            raw[at] ^= 1 << data.draw(st.integers(0, 7))
        elif kind == "insert":
            raw[at:at] = data.draw(st.binary(min_size=1, max_size=8))
        elif kind == "delete":
            del raw[at : at + data.draw(st.integers(1, 8))]
        else:
            width = data.draw(st.sampled_from([1, 2, 4]))
            value = data.draw(st.sampled_from(BOUNDARY)) & ((1 << (8 * width)) - 1)
            raw[at : at + width] = value.to_bytes(width, "big")
    check(name, bytes(raw))
