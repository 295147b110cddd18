"""Phonemes to visemes (FAP 1), with coarticulation through viseme_select1/2 and viseme_blend.

1. Each phoneme's IPA name is split into base symbols (``ipa_visemes.csv``) by longest match after
   stripping stress, length and diacritics; each part gets an equal share of the phoneme's time, so a
   diphthong becomes two visemes.  A pause ("" name) is viseme 0.  Transparent parts (h, glottal stop) take
   the viseme of the next part.  Neighbouring parts with the same viseme merge into one segment.
2. Each segment has a *core*: its own time span, widened around its centre to at least ``min_hold_ms``
   (the minimum hold against jitter).  Its dominance (Cohen & Massaro, the paper's ref. [7]) is
   ``weight * 1`` inside the core and falls as ``weight * (1 - (d / r)^2)^2`` at distance d before the core
   (r = anticipation) or after it (r = carry-over), reaching 0 at r: a smooth bump with bounded support,
   which bounds the look-ahead of the streaming converter.
3. Per frame the two visemes with the largest summed dominance become viseme_select1/2 and
   viseme_blend = round(63 * D1 / (D1 + D2)).
4. Every PP segment (p, b, m) forces a full closure, viseme_select1 = 1 with blend 63, in the frame nearest
   its centre, however short it is.

All of it is integer arithmetic on a time base of ticks of 1 / (2 fps_numerator) ms, in which both the
frame times and the millisecond event times are integers.
"""

from __future__ import annotations

import csv
import functools
import unicodedata
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from importlib import resources

from ..timing.timeline import PhonemeTiming

__all__ = [
    "IPA_VISEMES",
    "MAX_REACH_MS",
    "MAX_WEIGHT",
    "PP",
    "VISEME_WEIGHTS",
    "Coarticulation",
    "Dominance",
    "TickClock",
    "VisemeSegment",
    "build_segments",
    "closure_frame",
    "phoneme_visemes",
    "viseme_frame",
    "visemes_of_phonemes",
]

PP = 1
_TRANSPARENT = -1
MAX_REACH_MS = 1000
"""The longest dominance reach and minimum hold (anticipation, carry-over, min hold): a second is already far
past what coarticulation spans, and a longer reach makes every frame weigh every segment (project decision)."""
MAX_WEIGHT = 1000
"""The largest dominance weight (the table's are 1..8)."""


def _rows(name: str) -> list[dict[str, str]]:
    text = resources.files("mpeg4fa.converter").joinpath("data").joinpath(name).read_text(encoding="utf-8")
    return list(csv.DictReader(line for line in text.splitlines() if not line.startswith("#")))


IPA_VISEMES: Mapping[str, int] = {
    r["symbol"]: (_TRANSPARENT if r["viseme"] == "-" else int(r["viseme"])) for r in _rows("ipa_visemes.csv")
}
"""Base IPA symbol -> viseme (-1 = transparent)."""

VISEME_WEIGHTS: tuple[int, ...] = tuple(int(r["weight"]) for r in _rows("viseme_weights.csv"))

_LONGEST = max(len(s) for s in IPA_VISEMES)
# Stress, length, tie bars, r-colouring hooks and the French schwa's "-" carry no mouth shape of their own.
_STRIP = set("ˈˌːˑ˞‿-'ʰʲʷˠˤ̃")


def _base(name: str) -> str:
    decomposed = unicodedata.normalize("NFD", name)
    return "".join(ch for ch in decomposed if ch not in _STRIP and not unicodedata.combining(ch))


@functools.lru_cache(maxsize=4096)  # a timeline repeats a few dozen names thousands of times
def phoneme_visemes(name: str) -> tuple[tuple[int, ...], tuple[str, ...]]:
    """The visemes of one phoneme name, in order, and the characters no table entry covered.

    ``""`` (a pause) is (0,).  Language-switch markers such as ``(en)`` give () — no mouth shape.
    Unknown characters count as transparent and are returned so that callers can report them.
    """
    if name == "":
        return (0,), ()
    if name.startswith("(") and name.endswith(")"):
        return (), ()
    text = _base(name)
    out: list[int] = []
    unknown: list[str] = []
    i = 0
    while i < len(text):
        for size in range(min(_LONGEST, len(text) - i), 0, -1):
            viseme = IPA_VISEMES.get(text[i : i + size])
            if viseme is not None:
                out.append(viseme)
                i += size
                break
        else:
            unknown.append(text[i])
            out.append(_TRANSPARENT)
            i += 1
    return tuple(out), tuple(unknown)


@dataclass(frozen=True, slots=True)
class VisemeSegment:
    """A stretch of one viseme, in ticks."""

    start: int
    end: int
    viseme: int


@dataclass(frozen=True, slots=True)
class Coarticulation:
    """Parameters of the dominance model (spec_notes.md, "Coarticulation")."""

    anticipation_ms: int = 80
    carryover_ms: int = 60
    min_hold_ms: int = 60
    weights: tuple[int, ...] = VISEME_WEIGHTS

    def __post_init__(self) -> None:
        reach = (self.anticipation_ms, self.carryover_ms)
        if min(reach) < 1 or max(reach) > MAX_REACH_MS or not 0 <= self.min_hold_ms <= MAX_REACH_MS:
            raise ValueError(f"anticipation and carry-over must be 1..{MAX_REACH_MS} ms, min hold 0..{MAX_REACH_MS} ms")
        if len(self.weights) != 15 or min(self.weights) < 1 or max(self.weights) > MAX_WEIGHT:
            raise ValueError(f"weights must be 15 integers 1..{MAX_WEIGHT}, one per viseme 0..14")


@dataclass(frozen=True, slots=True)
class TickClock:
    """Ticks of 1 / (2 * fps.numerator) ms: frame k and every integer ms fall on whole ticks."""

    fps: Fraction

    @property
    def per_ms(self) -> int:
        return 2 * self.fps.numerator

    def ms(self, t_ms: int) -> int:
        return t_ms * self.per_ms

    def frame(self, k: int) -> int:
        return 2000 * k * self.fps.denominator

    @property
    def frame_period(self) -> int:
        return 2000 * self.fps.denominator

    def first_frame_at_or_after(self, ticks: int) -> int:
        return -(-ticks // self.frame_period)

    def nearest_frame(self, ticks: int) -> int:
        return (ticks + self.frame_period // 2) // self.frame_period


def visemes_of_phonemes(
    phonemes: Iterable[PhonemeTiming], clock: TickClock, unknown: set[str] | None = None
) -> list[VisemeSegment]:
    """Raw viseme parts in ticks (step 1 without the merging), transparent parts still marked -1."""
    parts: list[VisemeSegment] = []
    for p in phonemes:
        visemes, missing = phoneme_visemes(p.symbol)
        if unknown is not None:
            unknown.update(missing)
        if not visemes or p.duration_ms <= 0:
            continue
        start, length = clock.ms(p.start_ms), clock.ms(p.duration_ms)
        n = len(visemes)
        for j, v in enumerate(visemes):
            parts.append(VisemeSegment(start + j * length // n, start + (j + 1) * length // n, v))
    return parts


def build_segments(parts: Sequence[VisemeSegment]) -> list[VisemeSegment]:
    """Resolve transparent parts to the next viseme (0 at the end) and merge equal neighbours (batch).

    Only the merged segments are made as objects: a long timeline has hundreds of thousands of parts.
    """
    resolved = [0] * len(parts)  # each part's viseme, transparent ones taking the next real one
    following = 0
    for i in range(len(parts) - 1, -1, -1):
        viseme = parts[i].viseme
        if viseme != _TRANSPARENT:
            following = viseme
        resolved[i] = following
    merged: list[VisemeSegment] = []
    start = end = current = -1  # the open segment (none while start < 0)
    for part, viseme in zip(parts, resolved):
        if start >= 0 and viseme == current and part.start == end:
            end = part.end
            continue
        if start >= 0:
            merged.append(VisemeSegment(start, end, current))
        start, end, current = part.start, part.end, viseme
    if start >= 0:
        merged.append(VisemeSegment(start, end, current))
    return merged


class Dominance:
    """Integer dominance of a segment at a time, all in one common denominator (r_a^4 * r_c^4)."""

    def __init__(self, params: Coarticulation, clock: TickClock) -> None:
        self.params = params
        self.ra = clock.ms(params.anticipation_ms)
        self.rc = clock.ms(params.carryover_ms)
        self.half_hold = clock.ms(params.min_hold_ms) // 2
        self.plateau = self.ra**4 * self.rc**4
        self.reach_before = self.ra + self.half_hold  # how far before its start a segment can matter

    def core(self, seg: VisemeSegment) -> tuple[int, int]:
        if seg.end - seg.start >= 2 * self.half_hold:
            return seg.start, seg.end
        centre2 = seg.start + seg.end  # twice the centre, to stay in integers
        return (centre2 - 2 * self.half_hold) // 2, (centre2 + 2 * self.half_hold) // 2

    def support(self, seg: VisemeSegment) -> tuple[int, int]:
        lo, hi = self.core(seg)
        return lo - self.ra, hi + self.rc

    def at(self, seg: VisemeSegment, t: int) -> int:
        lo, hi = self.core(seg)
        weight = self.params.weights[seg.viseme]
        if lo <= t <= hi:
            return weight * self.plateau
        if t < lo:
            d = lo - t
            return weight * (self.ra**2 - d * d) ** 2 * self.rc**4 if d < self.ra else 0
        d = t - hi
        return weight * (self.rc**2 - d * d) ** 2 * self.ra**4 if d < self.rc else 0


def viseme_frame(
    t: int, segments: Sequence[VisemeSegment], dominance: Dominance, closure: bool
) -> tuple[int, int, int]:
    """(viseme_select1, viseme_select2, viseme_blend) at tick ``t`` from the segments that reach it.

    With ``closure`` the frame is a forced PP closure: select1 = 1, blend = 63, select2 the strongest other.
    """
    totals: dict[int, int] = {}
    for seg in segments:
        d = dominance.at(seg, t)
        if d:
            totals[seg.viseme] = totals.get(seg.viseme, 0) + d
    if closure:
        totals.pop(PP, None)
        other = min(totals.items(), key=lambda kv: (-kv[1], kv[0]))[0] if totals else 0
        return PP, other, 63
    if not totals:
        return 0, 0, 63
    ranked = sorted(totals.items(), key=lambda kv: (-kv[1], kv[0]))
    (v1, d1), (v2, d2) = ranked[0], (ranked[1] if len(ranked) > 1 else (0, 0))
    blend = (126 * d1 + d1 + d2) // (2 * (d1 + d2))
    return v1, v2, blend


def closure_frame(seg: VisemeSegment, clock: TickClock) -> int:
    """The frame nearest the centre of a PP segment (ties go to the later frame)."""
    return clock.nearest_frame((seg.start + seg.end) // 2)
