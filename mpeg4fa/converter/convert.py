"""The phoneme/bookmark-to-FAP converter (the paper, Figure 5): a script and its timeline to a FapTable.

Frame k is at exactly k / fps; the table has ceil(duration * fps) frames.  FAP 1 comes from the phonemes
(:mod:`.visemes`), FAP 2 and FAPs 3..68 from the bookmarks (:mod:`.tracks`).  FAP 1 (unless visemes are
off) and every FAP a bookmark drives are present in every frame (0 before a track's first bookmark; the
neutral viseme where no phoneme reaches), so the mask is constant.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import numpy.typing as npt

from ..errors import InputError, UsageError
from ..face.tables import NUM_FAPS, fap
from ..script import MAX_INTENSITY, Script
from ..table.fap_table import NUM_FIELDS, FapTable, field_slice, frame_limit, frame_limit_hint, parse_fps
from ..timing.timeline import Timeline
from .curves import DEFAULT_LAMBDA, Segment, Transition
from .tracks import TrackKey, build_tracks, track_values
from .visemes import (
    PP,
    Coarticulation,
    Dominance,
    TickClock,
    VisemeSegment,
    build_segments,
    closure_frame,
    viseme_frame,
    visemes_of_phonemes,
)

__all__ = [
    "MAX_LAMBDA",
    "MIN_LAMBDA",
    "Conversion",
    "ConverterOptions",
    "convert",
    "expression_rows",
    "frame_count",
    "resolve_bookmark_times",
    "track_range",
    "viseme_rows",
]


MIN_LAMBDA = Fraction(1, 1000)
MAX_LAMBDA = Fraction(1000)
"""lambda's range: flatter than 1/1000 is a straight line and steeper than 1000 a step at 1 ms, and out of
it the 34-digit ``exp`` of the curves overflows or divides by zero (project decision, spec_notes.md)."""


@dataclass(frozen=True)
class ConverterOptions:
    """How the converter samples and shapes the animation.

    Args:
        fps: frame rate, exact.
        transition: the bookmark transition function, (4) Hermite by default.
        lam: lambda of the exponential/logistic forms (None: their defaults).
        coarticulation: the viseme dominance model's parameters.
        visemes: drive FAP 1 from the phonemes (off gives bookmark FAPs only).
    """

    fps: Fraction = Fraction(25)
    transition: Transition = Transition.HERMITE
    lam: Fraction | None = None
    coarticulation: Coarticulation = field(default_factory=Coarticulation)
    visemes: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "fps", parse_fps(self.fps))
        if self.lam is not None and not MIN_LAMBDA <= Fraction(self.lam) <= MAX_LAMBDA:
            raise UsageError(f"lambda must be in {MIN_LAMBDA}..{MAX_LAMBDA}, got {self.lam}")

    @property
    def effective_lambda(self) -> Fraction:
        return Fraction(self.lam) if self.lam is not None else DEFAULT_LAMBDA.get(self.transition, Fraction(1))


@dataclass(frozen=True)
class Conversion:
    table: FapTable
    bookmark_times: tuple[int, ...]
    notes: tuple[str, ...] = ()


def frame_count(
    duration_ms: int,
    fps: Fraction,
    limit: int | None = None,
    source_bytes: int | None = None,
    source: str | None = None,
) -> int:
    """ceil(duration * fps): the frames k with k / fps < duration.

    Raises:
        InputError: more than ``limit`` frames (None: the cap in force, else MAX_FRAMES); ``source`` and
            ``source_bytes`` are the input the duration came from, for the message.
    """
    n = -(-duration_ms * fps.numerator // (1000 * fps.denominator))
    limit = frame_limit(None) if limit is None else limit
    if n > limit:
        raise InputError(
            f"{duration_ms} ms at {fps} fps is {n} frames; the limit is {limit}",
            source=source,
            hint=frame_limit_hint(limit, source_bytes),
        )
    return n


def resolve_bookmark_times(script: Script, timeline: Timeline) -> tuple[list[int], list[str]]:
    """Each script bookmark's time in ms, in script order.

    A bookmark without a time in the timeline takes the start of the word it precedes, or for one at a
    sentence end the end of that sentence's last word, when the timeline's words match the script's one
    to one; otherwise the end of speech.  A derived time is never earlier than the previous bookmark's.

    Raises:
        InputError: the timeline names a bookmark the script does not have, or reported times go back.
    """
    count = len(script.bookmarks)
    given: dict[int, int] = {}
    for reported in timeline.bookmarks:
        if reported.index >= count:
            raise InputError(
                f"timeline has bookmark {reported.index} but the script has {count} bookmark(s)",
                source=timeline.source,
                hint="pair the timeline with the script it was made from",
            )
        if reported.time_ms is not None:
            given[reported.index] = reported.time_ms
    aligned = len(timeline.words) == len(script.words)
    times: list[int] = []
    notes: list[str] = []
    previous, previous_index = 0, -1
    for b in script.bookmarks:
        t = given.get(b.index)
        if t is None:
            sentence = script.sentences[b.sentence]
            if aligned and b.word is not None:
                t, rule = timeline.words[b.word].start_ms, "start of the word it precedes"
            elif aligned and b.word is None and sentence.words:
                t, rule = timeline.words[sentence.words[-1].index].end_ms, "end of its sentence"
            else:
                t, rule = timeline.duration_ms, "end of speech"
            t = max(t, previous)
            notes.append(f"bookmark {b.index} has no time in the timeline: {t} ms ({rule})")
        elif t < previous:
            raise InputError(
                f"bookmark {b.index} at {t} ms comes before bookmark {previous_index} at {previous} ms",
                source=timeline.source,
                hint="bookmark times must follow script order",
            )
        times.append(t)
        previous, previous_index = t, b.index
    return times, notes


def viseme_rows(
    segments: Sequence[VisemeSegment],
    clock: TickClock,
    dominance: Dominance,
    k_start: int,
    k_end: int,
    closures: set[int],
) -> npt.NDArray[np.int64]:
    """(k_end - k_start, 3) viseme_select1, viseme_select2, viseme_blend from time-ordered segments.

    :func:`viseme_frame` per frame, with each segment's core, reach and weighted dominance constants
    worked out once instead of at every frame it reaches (the same integers, so the same rows; tested
    against :func:`_viseme_rows_reference`).
    """
    ra, rc = dominance.ra, dominance.rc
    ra2, rc2, ra4, rc4 = ra * ra, rc * rc, ra**4, rc**4
    weights = dominance.params.weights
    slack = dominance.half_hold + dominance.rc  # a segment reaches at most this far past its end
    reach = dominance.reach_before
    spans = []  # per segment: from, until (ticks it can reach), core, viseme, the three dominance factors
    for seg in segments:
        lo, hi = dominance.core(seg)
        w = weights[seg.viseme]
        spans.append((seg.start - reach, seg.end + slack, lo, hi, seg.viseme, w * dominance.plateau, w * rc4, w * ra4))
    rows: list[tuple[int, int, int]] = []
    first = last = 0  # the window of segments that can reach the frame: spans[first:last]
    count = len(spans)
    for k in range(k_start, k_end):
        t = clock.frame(k)
        while first < count and spans[first][1] < t:
            first += 1
        last = max(last, first)
        while last < count and spans[last][0] <= t:
            last += 1
        totals: dict[int, int] = {}
        for _, _, lo, hi, viseme, plateau, before, after in spans[first:last]:
            if lo <= t <= hi:
                d = plateau
            elif t < lo:
                gap = lo - t
                d = before * (ra2 - gap * gap) ** 2 if gap < ra else 0
            else:
                gap = t - hi
                d = after * (rc2 - gap * gap) ** 2 if gap < rc else 0
            if d:
                totals[viseme] = totals.get(viseme, 0) + d
        if k in closures:
            totals.pop(PP, None)
            other = min(totals.items(), key=lambda kv: (-kv[1], kv[0]))[0] if totals else 0
            rows.append((PP, other, 63))
        elif not totals:
            rows.append((0, 0, 63))
        else:
            # The two largest totals, ties to the lower viseme: viseme_frame's ranking without a sort.
            v1 = v2 = -1
            d1 = d2 = 0
            for v, d in totals.items():
                if d > d1 or (d == d1 and v < v1):
                    v2, d2, v1, d1 = v1, d1, v, d
                elif v2 < 0 or d > d2 or (d == d2 and v < v2):
                    v2, d2 = v, d
            if v2 < 0:
                v2, d2 = 0, 0
            rows.append((v1, v2, (126 * d1 + d1 + d2) // (2 * (d1 + d2))))
    return np.array(rows, np.int64).reshape(k_end - k_start, 3)


def _viseme_rows_reference(
    segments: Sequence[VisemeSegment],
    clock: TickClock,
    dominance: Dominance,
    k_start: int,
    k_end: int,
    closures: set[int],
) -> npt.NDArray[np.int64]:
    """:func:`viseme_rows` the plain way: :func:`viseme_frame` on each frame's window (the tests' reference)."""
    rows = np.zeros((k_end - k_start, 3), np.int64)
    slack = dominance.half_hold + dominance.rc
    lo = 0
    for k in range(k_start, k_end):
        t = clock.frame(k)
        while lo < len(segments) and segments[lo].end + slack < t:
            lo += 1
        hi = lo
        window = []
        while hi < len(segments) and segments[hi].start - dominance.reach_before <= t:
            window.append(segments[hi])
            hi += 1
        rows[k - k_start] = viseme_frame(t, window, dominance, k in closures)
    return rows


def expression_rows(amplitudes: npt.NDArray[np.int64]) -> npt.NDArray[np.int64]:
    """FAP 2's six fields per frame from the (frames, 7) expression amplitudes (column s = expression s).

    The two strongest non-zero expressions become select1/intensity1 and select2/intensity2; ties go to
    the lower expression number.  No expression: all zero.
    """
    frames = amplitudes.shape[0]
    s = np.arange(7)
    key = amplitudes * 8 + (7 - s)  # higher amplitude first, then the lower expression number
    key[:, 0] = -1
    order = np.argsort(-key, axis=1, kind="stable")[:, :2]
    out = np.zeros((frames, 6), np.int64)
    for slot in range(2):
        chosen = order[:, slot]
        amp = amplitudes[np.arange(frames), chosen]
        active = amp > 0
        out[:, 2 * slot] = np.where(active, chosen, 0)
        out[:, 2 * slot + 1] = np.where(active, amp, 0)
    return out


def track_range(key: TrackKey) -> tuple[int, int]:
    """The legal values of a track: expression intensities 0..63, else the FAP's range."""
    return (0, MAX_INTENSITY) if key[0] == 2 else fap(key[0]).value_range()


def _fill(
    mask: npt.NDArray[np.bool_],
    values: npt.NDArray[np.int64],
    tracks: dict[TrackKey, list[Segment]],
    clock: TickClock,
    k_start: int,
    k_end: int,
    options: ConverterOptions,
) -> None:
    """Write the bookmark-driven FAPs of frames k_start..k_end-1 into rows 0.. of mask/values."""
    lam = options.effective_lambda
    amplitudes = np.zeros((k_end - k_start, 7), np.int64)
    for key, segments in tracks.items():
        low, high = track_range(key)
        column = track_values(segments, clock, k_start, k_end, options.transition, lam, low, high)
        if key[0] == 2:
            amplitudes[:, key[1]] = column
        else:
            mask[:, key[0] - 1] = True
            values[:, field_slice(key[0]).start] = column
    if any(key[0] == 2 for key in tracks):
        mask[:, 1] = True
        values[:, field_slice(2)] = expression_rows(amplitudes)


def convert(
    script: Script, timeline: Timeline, options: ConverterOptions | None = None, *, max_frames: int | None = None
) -> Conversion:
    """Turn a script and its timeline into per-frame FAPs (batch).

    ``max_frames``: the most frames (None: the cap in force, else the budget of the input the timeline was
    read from, ``timeline.source_bytes``; a timeline from the speech engine may make MAX_FRAMES).

    Raises:
        InputError: the timeline does not fit the script (see :func:`resolve_bookmark_times`) or is too long.
    """
    options = options or ConverterOptions()
    clock = TickClock(options.fps)
    limit = frame_limit(timeline.source_bytes, max_frames)
    n = frame_count(timeline.duration_ms, options.fps, limit, timeline.source_bytes, timeline.source)
    times, notes = resolve_bookmark_times(script, timeline)
    order = sorted(range(len(times)), key=lambda i: (times[i], i))
    bms = script.bookmarks
    tracks = build_tracks(
        ((bms[i].track, times[i], bms[i].transition_ms, bms[i].amplitude, i) for i in order),
        options.transition,
        options.effective_lambda,
    )
    mask = np.zeros((n, NUM_FAPS), bool)
    values = np.zeros((n, NUM_FIELDS), np.int64)
    if options.visemes:
        unknown: set[str] = set()
        segments = build_segments(visemes_of_phonemes(timeline.phonemes, clock, unknown))
        if unknown:
            notes.append("phoneme characters without a viseme (treated as transparent): " + " ".join(sorted(unknown)))
        dominance = Dominance(options.coarticulation, clock)
        closures = {min(closure_frame(s, clock), n - 1) for s in segments if s.viseme == PP}
        mask[:, 0] = True
        values[:, 0:3] = viseme_rows(segments, clock, dominance, 0, n, closures)
    _fill(mask, values, tracks, clock, 0, n, options)
    return Conversion(FapTable(options.fps, mask, values), tuple(times), tuple(notes))
