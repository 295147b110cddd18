"""The phoneme/bookmark-to-FAP converter (the paper, Figure 5): a script and its timeline to a FapTable.

Frame k is at exactly k / fps; the table has ceil(duration * fps) frames.  FAP 1 comes from the phonemes
(:mod:`.visemes`), FAP 2 and FAPs 3..68 from the bookmarks (:mod:`.tracks`).  FAP 1 (unless visemes are
off) is present in every frame (the neutral viseme where no phoneme reaches); a FAP a bookmark drives is
present from its first bookmark's frame on (the ``first-use`` rule, :data:`PRESENCE_RULES`), or in every
frame, 0 before its first bookmark (the ``script`` rule of streams before issue 19).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import numpy.typing as npt

from ..errors import InputError, UsageError
from ..face.tables import NUM_FAPS, fap
from ..script import MAX_INTENSITY, Bookmark, Script, Sentence
from ..table.fap_table import NUM_FIELDS, FapTable, field_slice, frame_limit, frame_limit_hint, parse_fps
from ..timing.timeline import Timeline, WordTiming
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
    "EXPRESSION_FADE_MS",
    "EXPRESSION_SLOT_RULES",
    "MAX_LAMBDA",
    "MIN_LAMBDA",
    "OVERSHOOT_RULES",
    "PRESENCE_RULES",
    "Conversion",
    "ConverterOptions",
    "ExpressionSlots",
    "check_bookmark_order",
    "convert",
    "derived_bookmark_time",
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

OVERSHOOT_RULES = ("allow", "limit")
"""``allow``: the paper's (4) with the inherited g_s as it is (the rule before the limit, issue 17);
``limit``: a Hermite curve stays within its start-to-target range plus a margin (curves.brake_span)."""
EXPRESSION_SLOT_RULES = ("rank", "fade")
"""FAP 2's two slots. ``rank``: each frame's two strongest expressions (the rule before issue 17);
``fade``: expressions entering and leaving the slots fade (:class:`ExpressionSlots`)."""
PRESENCE_RULES = ("script", "first-use")
"""When a bookmark-driven FAP enters the table's mask. ``script``: every FAP the script's bookmarks drive is
present from frame 0 (the rule before issue 19; a receiver must know the whole script to follow it);
``first-use``: a FAP is present from the first frame at or after its first bookmark (FAP 2: the first
expression bookmark), which a receiver knows when that bookmark arrives (the paper's option 2, no
look-ahead).  Before that frame the value would be 0, the neutral face an absent FAP means too."""
EXPRESSION_FADE_MS = 200
"""How long a slot fade from intensity 63 to 0 (or back) takes at most."""


@dataclass(frozen=True)
class ConverterOptions:
    """How the converter samples and shapes the animation.

    Args:
        fps: frame rate, exact.
        transition: the bookmark transition function, (4) Hermite by default.
        lam: lambda of the exponential/logistic forms (None: their defaults).
        coarticulation: the viseme dominance model's parameters.
        visemes: drive FAP 1 from the phonemes (off gives bookmark FAPs only).
        overshoot: ``"limit"`` (default) or ``"allow"``, the rule before issue 17 (:data:`OVERSHOOT_RULES`).
        expression_slots: ``"fade"`` (default) or ``"rank"``, the rule before issue 17
            (:data:`EXPRESSION_SLOT_RULES`).
        presence: ``"first-use"`` (default) or ``"script"``, the rule before issue 19
            (:data:`PRESENCE_RULES`).
    """

    fps: Fraction = Fraction(25)
    transition: Transition = Transition.HERMITE
    lam: Fraction | None = None
    coarticulation: Coarticulation = field(default_factory=Coarticulation)
    visemes: bool = True
    overshoot: str = "limit"
    expression_slots: str = "fade"
    presence: str = "first-use"

    def __post_init__(self) -> None:
        object.__setattr__(self, "fps", parse_fps(self.fps))
        if self.overshoot not in OVERSHOOT_RULES:
            raise UsageError(f"overshoot must be one of {', '.join(OVERSHOOT_RULES)}, got {self.overshoot!r}")
        if self.expression_slots not in EXPRESSION_SLOT_RULES:
            raise UsageError(
                f"expression_slots must be one of {', '.join(EXPRESSION_SLOT_RULES)}, got {self.expression_slots!r}"
            )
        if self.presence not in PRESENCE_RULES:
            raise UsageError(f"presence must be one of {', '.join(PRESENCE_RULES)}, got {self.presence!r}")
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
            derived = derived_bookmark_time(b, script.sentences[b.sentence], timeline.words if aligned else None)
            t, rule = derived or (timeline.duration_ms, "end of speech")
            t = max(t, previous)
            notes.append(f"bookmark {b.index} has no time in the timeline: {t} ms ({rule})")
        else:
            check_bookmark_order(b.index, t, previous_index, previous, timeline.source)
        times.append(t)
        previous, previous_index = t, b.index
    return times, notes


def derived_bookmark_time(
    b: Bookmark, sentence: Sentence, words: Sequence[WordTiming] | Mapping[int, WordTiming] | None
) -> tuple[int, str] | None:
    """The time of a bookmark the timeline gives none, with the rule used: the start of the word it precedes,
    or at a sentence end the end of that sentence's last word, from ``words`` (by global word index: the
    timeline's words when they match the script's one to one, else None); None: the end of speech."""
    if words is not None and b.word is not None:
        return words[b.word].start_ms, "start of the word it precedes"
    if words is not None and b.word is None and sentence.words:
        return words[sentence.words[-1].index].end_ms, "end of its sentence"
    return None


def check_bookmark_order(index: int, t: int, previous_index: int, previous: int, source: str | None) -> None:
    """Raises InputError when bookmark ``index``'s reported time ``t`` comes before the previous bookmark's."""
    if t < previous:
        raise InputError(
            f"bookmark {index} at {t} ms comes before bookmark {previous_index} at {previous} ms",
            source=source,
            hint="bookmark times must follow script order",
        )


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


def fade_step(fps: Fraction) -> int:
    """The most a slot fade changes an expression's intensity per frame: 63 over EXPRESSION_FADE_MS, rounded
    up (13 at 25 fps, 11 at 30000/1001, 6 at 60)."""
    return max(1, -(-MAX_INTENSITY * 1000 * fps.denominator // (fps.numerator * EXPRESSION_FADE_MS)))


class ExpressionSlots:
    """FAP 2's two slots under the ``fade`` rule, frame by frame (state carries over between calls).

    Per frame, with amp[s] the expression tracks' values:

    1. the wanted expressions are the two strongest non-zero ones (ties: the lower number), as ``rank``;
    2. a held expression that is wanted raises its cap by ``step`` (up to 63); one that is not is leaving:
       its cap becomes (what it showed last frame) - step; at 0 its slot is free (in this frame already);
    3. a wanted expression without a slot takes a free one, in rank order: with cap 63 if its track was 0
       on the previous frame (it starts from 0 on its own), else with cap ``step`` (it was waiting);
    4. a held expression shows min(amp, cap); the held ones go to select1/intensity1 and select2/intensity2
       by what they show (larger first, ties: the lower number), as ``rank`` orders them.

    So a shown intensity changes per frame by at most max(its track's change, step), and with at most two
    expressions active at a time the output is ``rank``'s.  Integers only.
    """

    def __init__(self, step: int) -> None:
        self.step = step
        self.caps: dict[int, int] = {}  # held expression -> cap
        self.shown: dict[int, int] = {}  # held expression -> intensity shown on the last frame
        self.previous = [0] * 7  # the tracks' values on the last frame

    def frame(self, amp: Sequence[int]) -> tuple[int, int, int, int, int, int]:
        ranked = sorted((s for s in range(1, 7) if amp[s] > 0), key=lambda s: (-amp[s], s))
        wanted = ranked[:2]
        for s in list(self.caps):
            if s in wanted:
                self.caps[s] = min(MAX_INTENSITY, self.caps[s] + self.step)
            else:
                self.caps[s] = max(0, min(self.caps[s], self.shown[s]) - self.step)
            if self.caps[s] == 0 or amp[s] == 0:
                del self.caps[s], self.shown[s]
        for s in wanted:
            if s not in self.caps and len(self.caps) < 2:
                self.caps[s] = MAX_INTENSITY if self.previous[s] == 0 else self.step
        for s, cap in self.caps.items():
            self.shown[s] = min(amp[s], cap)
        self.previous = [int(v) for v in amp]
        held = sorted(self.caps, key=lambda s: (-self.shown[s], s))
        out = [0] * 6
        for slot, s in enumerate(held):
            out[2 * slot], out[2 * slot + 1] = s, self.shown[s]
        return out[0], out[1], out[2], out[3], out[4], out[5]

    def rows(self, amplitudes: npt.NDArray[np.int64]) -> npt.NDArray[np.int64]:
        """FAP 2's six fields for the next frames (the (frames, 7) expression amplitudes).

        ``rank``'s rows (vectorised) wherever :meth:`frame` would give them, and :meth:`frame` elsewhere.  In
        a full state (every held cap 63) a frame is ``rank``'s when its two strongest are the held ones, or
        when it has at most two expressions and every expression of the last frame is held (one that enters
        then starts from 0, cap 63); its state is then that of its rank.  ``rows_by_frame`` is the plain
        loop; tests compare the two.
        """
        out = expression_rows(amplitudes)
        pairs = np.sort(out[:, [0, 2]], axis=1)
        counts = (amplitudes[:, 1:] > 0).sum(axis=1)
        # After a frame given as rank's, the next one is too when its two strongest are the same, or when it
        # and the last have at most two expressions: the runs of such frames are skipped at once.
        follows = np.ones(len(out), bool)
        follows[1:] = (pairs[1:] == pairs[:-1]).all(axis=1) | ((counts[1:] <= 2) & (counts[:-1] <= 2))
        breaks = np.flatnonzero(~follows)
        tops = pairs.tolist()
        counts_list = counts.tolist()
        rows = amplitudes.tolist()
        k, n = 0, len(rows)
        while k < n:
            row, caps = rows[k], self.caps
            top = {s for s in tops[k] if s}
            if all(cap == MAX_INTENSITY for cap in caps.values()) and (
                top == caps.keys()
                or (counts_list[k] <= 2 and all(s in caps for s in range(1, 7) if self.previous[s] > 0))
            ):
                later = breaks[np.searchsorted(breaks, k, side="right") :]
                end = int(later[0]) if later.size else n  # frames k..end-1: rank's
                last = rows[end - 1]
                top = {s for s in tops[end - 1] if s}
                self.caps = dict.fromkeys(top, MAX_INTENSITY)
                self.shown = {s: last[s] for s in top}
                self.previous = last
                k = end
                continue
            out[k] = self.frame(row)
            k += 1
        return out

    def rows_by_frame(self, amplitudes: npt.NDArray[np.int64]) -> npt.NDArray[np.int64]:
        """:meth:`rows` as the plain per-frame loop (the reference of the fast one)."""
        out = [self.frame(row) for row in amplitudes.tolist()]
        return np.array(out, np.int64).reshape(amplitudes.shape[0], 6)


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
    slots: ExpressionSlots | None = None,
    present_from: Mapping[int, int] | None = None,
) -> None:
    """Write the bookmark-driven FAPs of frames k_start..k_end-1 into rows 0.. of mask/values.

    ``slots``: FAP 2's slot state under the ``fade`` rule, carried from the frames before k_start (None: a
    fresh one, for a conversion from frame 0).  ``present_from``: under the ``first-use`` presence rule, the
    first frame of each FAP in the mask (:func:`first_use_frames`); a FAP of ``tracks`` not in it, or any
    FAP under the ``script`` rule, is present in every frame."""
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
        if options.expression_slots == "rank":
            values[:, field_slice(2)] = expression_rows(amplitudes)
        else:
            slots = slots if slots is not None else ExpressionSlots(fade_step(options.fps))
            values[:, field_slice(2)] = slots.rows(amplitudes)
    if options.presence == "first-use" and present_from:
        for number, first in present_from.items():
            absent = min(max(first - k_start, 0), k_end - k_start)  # rows before the FAP's first bookmark
            if absent:
                mask[:absent, number - 1] = False
                values[:absent, field_slice(number)] = 0  # 0 there already: the track starts from 0


def first_use_frames(tracks: Mapping[TrackKey, Sequence[Segment]], clock: TickClock) -> dict[int, int]:
    """Each bookmark-driven FAP's first frame under the ``first-use`` presence rule: the first frame at or
    after its first bookmark (FAP 2: of its expression tracks, the earliest)."""
    out: dict[int, int] = {}
    for (number, _), segments in tracks.items():
        if segments:
            first = clock.first_frame_at_or_after(clock.ms(segments[0].t0))
            out[number] = min(first, out.get(number, first))
    return out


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
        limit=options.overshoot == "limit",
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
    _fill(mask, values, tracks, clock, 0, n, options, present_from=first_use_frames(tracks, clock))
    return Conversion(FapTable(options.fps, mask, values), tuple(times), tuple(notes))
