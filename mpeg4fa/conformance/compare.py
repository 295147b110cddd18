"""Comparing decoded FAP tables: the canonical bytes an MD5 is taken of, exact and tolerant comparison.

The canonical decoded output of a path is the strict ``.fap`` text of its table (spec_notes.md,
"Conformance"): header ``2.1 mpeg4fa <fps> <frames>`` (plus ``# fps=N/D`` for non-integral rates), per
frame the 68 mask flags and the frame index with the present values, single spaces, LF, a final newline,
ASCII.  Its MD5 identifies a decoded table exactly.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..table.fap_table import FIELD_NAMES, FapTable, field_fap
from ..table.fapfile import write_fap_text

__all__ = ["Comparison", "Mismatch", "canonical_bytes", "canonical_md5", "compare_tables", "md5_of"]

MAX_LAG_FRAMES = 25


def canonical_bytes(table: FapTable) -> bytes:
    return write_fap_text(table, "mpeg4fa").encode("ascii")


def md5_of(data: bytes) -> str:
    return hashlib.md5(data).hexdigest()


def canonical_md5(table: FapTable) -> str:
    return md5_of(canonical_bytes(table))


@dataclass(frozen=True, slots=True)
class Mismatch:
    frame: int
    time_ms: float
    fap: int
    field: str
    expected: int | None  # None: the FAP is absent in that frame
    actual: int | None

    def __str__(self) -> str:
        expected = "absent" if self.expected is None else str(self.expected)
        actual = "absent" if self.actual is None else str(self.actual)
        return f"frame {self.frame} ({self.time_ms:.1f} ms): FAP {self.fap} {self.field}: {expected} vs {actual}"


@dataclass(frozen=True)
class Comparison:
    """How two tables differ.  ``identical`` is the bit-exact verdict."""

    identical: bool
    frames: tuple[int, int]
    mismatches: tuple[Mismatch, ...]  # the first ones, at most ``limit``
    mismatch_count: int
    max_value_error: int
    max_timing_offset_ms: float

    def report(self) -> str:
        if self.identical:
            return f"identical: {self.frames[0]} frames"
        lines = [
            (
                f"{self.mismatch_count} field mismatch(es); frames {self.frames[0]} vs {self.frames[1]}; largest "
                f"value error {self.max_value_error}; largest timing offset {self.max_timing_offset_ms:.1f} ms"
            )
        ]
        lines += [f"  {m}" for m in self.mismatches]
        return "\n".join(lines)


def _lag(a: np.ndarray, b: np.ndarray) -> int:
    """The shift of ``b`` (in frames, |shift| <= MAX_LAG_FRAMES) that best matches ``a`` (least L1)."""
    best, best_cost = 0, None
    n = min(len(a), len(b))
    for lag in range(-MAX_LAG_FRAMES, MAX_LAG_FRAMES + 1):
        lo, hi = max(0, lag), min(n, n + lag)
        if hi - lo < 2:
            continue
        cost = int(np.abs(a[lo:hi] - b[lo - lag : hi - lag]).sum())
        if best_cost is None or cost < best_cost or (cost == best_cost and abs(lag) < abs(best)):
            best, best_cost = lag, cost
    return best


def compare_tables(expected: FapTable, actual: FapTable, limit: int = 10) -> Comparison:
    """Every frame and every FAP field of two tables.

    The largest value error is over the frames both have, for fields present in both.  The largest
    timing offset is, over the fields that move, the shift (up to one second of frames) that best aligns
    the two curves, in ms: what a decoder whose TTS times the speech differently shows.
    """
    fps = expected.fps
    n = min(expected.num_frames, actual.num_frames)
    em, am = expected.mask[:n], actual.mask[:n]
    ev, av = expected.values[:n].astype(np.int64), actual.values[:n].astype(np.int64)
    cols = np.array([field_fap(c) - 1 for c in range(len(FIELD_NAMES))])
    e_has, a_has = em[:, cols], am[:, cols]
    differ = (e_has != a_has) | (e_has & (ev != av))
    count = int(differ.sum()) + abs(expected.num_frames - actual.num_frames) * len(FIELD_NAMES)
    found: list[Mismatch] = []
    for k, c in zip(*np.nonzero(differ)):
        if len(found) >= limit:
            break
        found.append(
            Mismatch(
                int(k),
                float(Fraction(1000 * int(k)) / fps),
                field_fap(int(c)),
                FIELD_NAMES[c],
                int(ev[k, c]) if e_has[k, c] else None,
                int(av[k, c]) if a_has[k, c] else None,
            )
        )
    both = e_has & a_has
    value_error = int(np.abs(ev - av)[both].max()) if both.any() else 0
    lags = [_lag(ev[:, c], av[:, c]) for c in range(ev.shape[1]) if both[:, c].any() and np.ptp(ev[:, c]) > 0]
    offset = max((abs(x) for x in lags), default=0) * 1000 / float(fps)
    identical = count == 0 and expected.fps == actual.fps
    return Comparison(identical, (expected.num_frames, actual.num_frames), tuple(found), count, value_error, offset)
