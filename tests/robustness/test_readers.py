"""Every reader, on arbitrary and on damaged input: it decodes, or raises an Mpeg4faError with a location.

Nothing else may escape (no IndexError, struct.error, MemoryError ...), and no input may take longer than
``TIMEOUT`` seconds of CPU time (``WALL_TIMEOUT`` seconds of wall-clock time, for a reader that would block).
CPU time: the suite runs beside other work (pytest-xdist), which stretches wall-clock time, not the
reader's own.  The per-package tests probe each format's own syntax; this layer runs the same generic
damage over all readers from one registry (``readers.py``, shared with ``tools/fuzz.py``).
"""

from __future__ import annotations

import signal
import traceback
from collections.abc import Iterator
from functools import cache

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.hypothesis_profiles import examples, exhaustive

from .readers import READERS, Hang, length_fields, on_alarm, run_one, seeds

# CPU seconds of this process (ITIMER_PROF) per input: a hang guard, not a speed test. The slowest input (the
# VTTS path of the 89 KB long_sentence.mp4) takes 0.6 s alone; 2 s tripped once in CI on a 2-core VM whose
# host ran it at a quarter of its speed, with the other worker and its subprocesses busy.
TIMEOUT = 5.0
WALL_TIMEOUT = 60.0  # wall-clock seconds (ITIMER_REAL, run_one's alarm) per input
NAMES = sorted(READERS)
BOUNDARY = (0, 1, 0x7F, 0x80, 0xFF, 0xFFFF, 0xFFFFFFFF)
SLOW = {"inspect"}  # every 2nd cut, every 3rd field only
# every 3rd field only: the VTTS decoder behind the MP4 and FlexMux readers, which take every field themselves
SLOW_FIELDS = SLOW | {"vtts"}
FULL = exhaustive()  # every cut of every seed and vector (``cuts``), every field of every seed
START_CODED = {"fba", "fba_inspect", "fba_resync", "fba_incremental"}  # raw FAP streams: start codes
START_CODE = b"\x00\x00\x01"


MAX_START_CODES = 32
"""Start codes cut at by default (evenly spaced, the first and last among them): a stream with a start code
on every plane has hundreds, all written by the same code."""


def _start_codes(data: bytes, every: int = 1) -> set[int]:
    """The offsets of each start code's 4 bytes and of the byte after it (a plane's or object's header); of
    the 1st, (every+1)th, ... start code only when ``every`` > 1, and of at most :data:`MAX_START_CODES` of
    them unless ``exhaustive()``."""
    starts = []
    at = data.find(START_CODE)
    while at != -1:
        starts.append(at)
        at = data.find(START_CODE, at + 1)
    starts = starts[::every]
    if not FULL and len(starts) > MAX_START_CODES:
        picks = {round(k * (len(starts) - 1) / (MAX_START_CODES - 1)) for k in range(MAX_START_CODES)}
        starts = [starts[k] for k in sorted(picks)]
    return {k for at in starts for k in range(at, min(at + 5, len(data)))}


def cuts(
    data: bytes, structure: bool, head: int = 256, tail: int = 32, between: int = 60, codes_every: int = 1
) -> list[int]:
    """Where to cut ``data``: at every byte of its first ``head`` and last ``tail`` bytes, of each start
    code when ``structure`` (a raw FAP stream; of every ``codes_every``-th one), and at ``between`` evenly
    spaced places in between; at every byte when it is not longer than those together, or under
    ``exhaustive()``.  A cut costs about what reading the prefix does: the full loop's cost was mostly the
    cuts near the end of long inputs."""
    size = len(data)
    if FULL or size <= head + tail + between:
        return list(range(size))
    middle = range(head, size - tail, max(1, (size - head - tail) // between))
    codes = _start_codes(data, codes_every) if structure else set()
    return sorted({*range(head), *middle, *codes, *range(size - tail, size)})


@cache
def _seeds(name: str) -> tuple[bytes, ...]:
    """``seeds(name)``, made once per process: the table formats' seeds are written anew on every call
    (milliseconds), and the hypothesis tests draw from them in every example."""
    return tuple(seeds(name))


@pytest.fixture(autouse=True)
def _alarm() -> Iterator[None]:
    old = signal.signal(signal.SIGALRM, on_alarm)
    yield
    signal.setitimer(signal.ITIMER_REAL, 0)
    signal.signal(signal.SIGALRM, old)


def check(name: str, data: bytes) -> str:
    """Run reader ``name``; fail the test on anything but success or a located Mpeg4faError.

    SIGALRM must raise Hang (the ``_alarm`` fixtures); check sets SIGPROF's handler itself.
    """
    old = signal.signal(signal.SIGPROF, on_alarm)
    signal.setitimer(signal.ITIMER_PROF, TIMEOUT)
    try:
        outcome, exc = run_one(READERS[name], data, WALL_TIMEOUT)
    except Hang as e:  # the CPU alarm just after the reader returned
        outcome, exc = "hang", e
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0)
        signal.signal(signal.SIGPROF, old)
    if outcome not in ("ok", "rejected", "unpositioned"):
        detail = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__)) if exc else ""
        pytest.fail(f"{name}: {outcome} on {len(data)} bytes {data[:64]!r}...\n{detail}")
    return outcome


@pytest.mark.parametrize("name", NAMES)
def test_seeds_decode(name: str) -> None:
    for data in _seeds(name):
        assert check(name, data) == "ok"


@pytest.mark.parametrize("name", NAMES)
@settings(max_examples=examples(60), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_arbitrary_bytes(name: str, data: st.DataObject) -> None:
    # Pure noise stops at the magic; noise behind a seed's first bytes gets into the syntax.
    head = data.draw(st.sampled_from([b"", *(s[:n] for s in _seeds(name) for n in (4, 8, 16, 40))]))
    check(name, head + data.draw(st.binary(max_size=600)))


@st.composite
def mutated(draw: st.DrawFn, name: str) -> bytes:
    """A seed with 1..6 damages: bit flips, cuts, inserted / deleted bytes, boundary values anywhere."""
    data = bytearray(draw(st.sampled_from(_seeds(name))))
    for _ in range(draw(st.integers(1, 6))):
        kind = draw(st.sampled_from(["flip", "cut", "insert", "delete", "boundary"]))
        at = draw(st.integers(0, max(len(data) - 1, 0)))
        if kind == "flip" and data:
            data[at] ^= 1 << draw(st.integers(0, 7))
        elif kind == "cut":
            del data[at:]
        elif kind == "insert":
            data[at:at] = draw(st.binary(min_size=1, max_size=16))
        elif kind == "delete":
            del data[at : at + draw(st.integers(1, 16))]
        else:
            width = draw(st.sampled_from([1, 2, 4]))
            value = draw(st.sampled_from(BOUNDARY)) & ((1 << (8 * width)) - 1)
            data[at : at + width] = value.to_bytes(width, draw(st.sampled_from(["big", "little"])))
    return bytes(data)


@pytest.mark.parametrize("name", NAMES)
@settings(max_examples=examples(120), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_mutated_seeds(name: str, data: st.DataObject) -> None:
    check(name, data.draw(mutated(name)))


@pytest.mark.parametrize("name", NAMES)
def test_truncation_at_every_byte(name: str) -> None:
    """Each seed cut at every byte (``cuts``: for a seed longer than 348 bytes, every byte of its head, tail
    and start codes and 60 between, every byte under ``exhaustive()``); every 2nd cut for ``SLOW``.  A
    prefix two seeds share is read once."""
    step = 2 if name in SLOW and not FULL else 1
    done: set[bytes] = set()
    for seed in _seeds(name):
        for cut in cuts(seed, name in START_CODED)[::step]:
            if seed[:cut] not in done:
                done.add(seed[:cut])
                check(name, seed[:cut])


@pytest.mark.parametrize("name", [n for n in NAMES if any(length_fields(n, s) for s in _seeds(n))])
def test_boundary_values_in_every_length_field(name: str) -> None:
    """0, 1, 0x7F, 0xFF, 0xFFFF, 0xFFFFFFFF (cut to the field's width) in each length and count field
    (every 3rd for ``SLOW_FIELDS``, each under ``exhaustive()``).

    A value the field's width makes equal to another (0xFFFF in one byte is 0xFF), or the seed's own value
    (the seed itself, read by ``test_seeds_decode``), gives an input read already: it is not read again.
    """
    step = 3 if name in SLOW_FIELDS and not FULL else 1
    done = set(_seeds(name))
    for seed in _seeds(name):
        for offset, width in length_fields(name, seed)[::step]:
            for value in BOUNDARY:
                damaged = bytearray(seed)
                damaged[offset : offset + width] = (value & ((1 << (8 * width)) - 1)).to_bytes(width, "big")
                if bytes(damaged) not in done:
                    done.add(bytes(damaged))
                    check(name, bytes(damaged))
