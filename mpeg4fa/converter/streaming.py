"""The streaming converter: the paper's option 2, no look-ahead into later bookmarks.

Timeline events are pushed in time order (phonemes by start, bookmarks by time); each call returns the
frames that can no longer change, as a FapTable chunk.  A frame at time t is final when

- every bookmark at or before t is known: some event later than t has arrived (events come in time order);
- every viseme segment that reaches t is final: t is earlier than the start of the first segment that may
  still grow (the last one, which can merge with the next phoneme, and transparent parts waiting for the
  next viseme) minus the dominance reach (anticipation + half the minimum hold, at least one frame).

So the look-ahead is one phoneme plus the anticipation window (80 ms + 30 ms by default).  The
concatenated chunks equal :func:`~mpeg4fa.converter.convert` on the same timeline whenever the timeline
gives every bookmark a time (here a bookmark never pushed takes the end of speech).
"""

from __future__ import annotations

import bisect
from collections.abc import Sequence

import numpy as np

from ..errors import InputError, UsageError
from ..face.tables import NUM_FAPS
from ..script import Bookmark, Script, Sentence
from ..table.fap_table import NUM_FIELDS, FapTable
from ..timing.timeline import PhonemeTiming, WordTiming
from .convert import (
    ConverterOptions,
    ExpressionSlots,
    _fill,
    check_bookmark_order,
    derived_bookmark_time,
    fade_step,
    frame_count,
    viseme_rows,
)
from .curves import Segment
from .tracks import TrackKey, append_bookmark
from .visemes import PP, Dominance, TickClock, VisemeSegment, closure_frame, visemes_of_phonemes

__all__ = ["BookmarkClock", "StreamingConverter"]

_TRANSPARENT = -1


class BookmarkClock:
    """Bookmark times as they become known, in script order: the rules of
    :func:`~mpeg4fa.converter.resolve_bookmark_times` one sentence at a time (a receiver's, a streaming
    encoder's).  A bookmark without a time that its words cannot give takes the end of speech: it, and
    every bookmark after it, waits for :meth:`finish`.

    Raises (resolve, finish):
        InputError: a reported time before the previous bookmark's.
    """

    def __init__(self, source: str | None) -> None:
        self.source = source
        self.previous, self.previous_index = 0, -1
        self.deferred: list[tuple[int, int | None]] = []  # (index, reported time or None), script order
        self.notes: list[str] = []

    def resolve(
        self, sentence: Sentence, reported: dict[int, int | None], words: dict[int, WordTiming] | None
    ) -> list[tuple[int, int]]:
        """The (index, ms) of ``sentence``'s bookmarks that are known now (``words``: its words' times by
        global index when the timeline's words match the script's, else None)."""
        out = []
        for b in sentence.bookmarks:
            t = reported.get(b.index)
            if not self.deferred and t is None:
                derived = derived_bookmark_time(b, sentence, words)
                if derived is not None:
                    t = max(derived[0], self.previous)
                    self.notes.append(f"bookmark {b.index} has no time in the timeline: {t} ms ({derived[1]})")
                else:
                    self.deferred.append((b.index, None))
                    continue
            elif self.deferred:
                self.deferred.append((b.index, t))
                continue
            assert t is not None
            check_bookmark_order(b.index, t, self.previous_index, self.previous, self.source)
            out.append((b.index, t))
            self.previous, self.previous_index = t, b.index
        return out

    def finish(self, duration_ms: int) -> list[tuple[int, int]]:
        """The bookmarks that waited for the end of speech (``duration_ms``), with their times."""
        out = []
        for index, t in self.deferred:
            if t is None:
                t = max(duration_ms, self.previous)
                self.notes.append(f"bookmark {index} has no time in the timeline: {t} ms (end of speech)")
            else:
                check_bookmark_order(index, t, self.previous_index, self.previous, self.source)
            out.append((index, t))
            self.previous, self.previous_index = t, index
        self.deferred = []
        return out


class StreamingConverter:
    """Incremental phoneme/bookmark-to-FAP conversion; see the module docstring."""

    def __init__(self, script: Script, options: ConverterOptions | None = None) -> None:
        self.options = options or ConverterOptions()
        self.clock = TickClock(self.options.fps)
        self.dominance = Dominance(self.options.coarticulation, self.clock)
        self._bookmarks: dict[int, Bookmark] = {b.index: b for b in script.bookmarks}  # not pushed yet
        self._count = len(self._bookmarks)  # bookmarks known
        self._next_bookmark = 0
        self._tracks: dict[TrackKey, list[Segment]] = {b.track: [] for b in script.bookmarks}
        self._watermark = 0  # ms: no future event is earlier
        self._segments: list[VisemeSegment] = []  # final, still able to reach unemitted frames
        self._pending: VisemeSegment | None = None  # the last segment: may merge with what comes next
        self._unresolved: list[VisemeSegment] = []  # transparent parts waiting for the next viseme
        self._closures: set[int] = set()
        self._next_frame = 0
        self._finished = False
        self.unknown_phonemes: set[str] = set()
        self._slots = ExpressionSlots(fade_step(self.options.fps))  # FAP 2's slots, across chunks
        self._present_from: dict[int, int] = {}  # the first-use rule's first frame of each FAP (not trimmed)

    def add_bookmarks(self, bookmarks: Sequence[Bookmark]) -> None:
        """Take the next bookmarks of a script that grows sentence by sentence (a receiver's), in script
        order; a bookmark is forgotten once pushed, so memory stays flat however long the script.

        Raises:
            UsageError: a bookmark out of order, or under the ``script`` presence rule one that drives a
                FAP not yet present after frames went out (that rule needs the whole script first).
        """
        for b in bookmarks:
            if b.index != self._count:
                raise UsageError(f"bookmark {b.index} added, bookmark {self._count} expected")
            if b.track not in self._tracks:
                if self.options.presence == "script" and self._next_frame:
                    raise UsageError(
                        f"FAP {b.fap} first appears after frames went out: the 'script' presence rule needs "
                        "the whole script before the first frame"
                    )
                self._tracks[b.track] = []
            self._bookmarks[b.index] = b
            self._count += 1

    # -- events ---------------------------------------------------------------------------------------
    def _advance(self, time_ms: int, what: str) -> None:
        if self._finished:
            raise UsageError("the converter is finished")
        if time_ms < self._watermark:
            raise InputError(
                f"{what} at {time_ms} ms arrives after an event at {self._watermark} ms",
                hint="push timeline events in time order",
            )
        self._watermark = time_ms

    def push_phoneme(self, phoneme: PhonemeTiming) -> FapTable:
        self._take_phoneme(phoneme)
        return self._emit()

    def push_bookmark(self, index: int, time_ms: int) -> FapTable:
        self._take_bookmark(index, time_ms)
        return self._emit()

    def _take_phoneme(self, phoneme: PhonemeTiming) -> None:
        self._advance(phoneme.start_ms, "phoneme")
        if self.options.visemes:
            for part in visemes_of_phonemes([phoneme], self.clock, self.unknown_phonemes):
                self._add_part(part)

    def _take_bookmark(self, index: int, time_ms: int) -> None:
        if index != self._next_bookmark:
            raise InputError(
                f"bookmark {index} arrives, expected bookmark {self._next_bookmark}",
                hint="bookmarks are reported in script order",
            )
        if index >= self._count:
            raise InputError(f"bookmark {index} does not exist: the script has {self._count}")
        self._advance(time_ms, f"bookmark {index}")
        self._add_bookmark(index, time_ms)

    def push_events(self, phonemes: Sequence[PhonemeTiming], bookmarks: Sequence[tuple[int, int]]) -> FapTable:
        """Push ``phonemes`` and ``bookmarks`` ((index, ms), script order) merged in time order (a phoneme
        before a bookmark at the same ms); returns the frames they made final, as one table (a frame that is
        final does not change with later events, so making them once after all the events gives the frames
        that pushing one event at a time gives)."""
        events = sorted(
            [(p.start_ms, 0, j) for j, p in enumerate(phonemes)] + [(t, 1, j) for j, (_, t) in enumerate(bookmarks)]
        )
        for ms, kind, j in events:
            if kind == 0:
                self._take_phoneme(phonemes[j])
            else:
                self._take_bookmark(bookmarks[j][0], ms)
        return self._emit()

    def finish(self, duration_ms: int) -> FapTable:
        """No more events: the speech lasted ``duration_ms``; returns the remaining frames."""
        self._advance(duration_ms, "the end of speech")
        while self._next_bookmark < self._count:
            self._add_bookmark(self._next_bookmark, duration_ms)  # never reported: end of speech
        for part in self._unresolved:
            self._merge(VisemeSegment(part.start, part.end, 0))
        self._unresolved = []
        if self._pending is not None:
            self._finalise(self._pending)
            self._pending = None
        n = frame_count(duration_ms, self.options.fps)
        if any(c >= n for c in self._closures) and n:
            self._closures.add(n - 1)
        self._finished = True
        return self._frames(n)

    # -- state ----------------------------------------------------------------------------------------
    def _add_bookmark(self, index: int, time_ms: int) -> None:
        b = self._bookmarks.pop(index)
        if b.fap not in self._present_from:  # bookmarks arrive in time order: this is the FAP's first
            self._present_from[b.fap] = self.clock.first_frame_at_or_after(self.clock.ms(time_ms))
        append_bookmark(
            self._tracks[b.track],
            time_ms,
            b.transition_ms,
            b.amplitude,
            self.options.transition,
            self.options.effective_lambda,
            index,
            self.options.overshoot == "limit",
        )
        self._next_bookmark += 1

    def _add_part(self, part: VisemeSegment) -> None:
        if part.viseme == _TRANSPARENT:
            self._unresolved.append(part)
            return
        for waiting in self._unresolved:
            self._merge(VisemeSegment(waiting.start, waiting.end, part.viseme))
        self._unresolved = []
        self._merge(part)

    def _merge(self, seg: VisemeSegment) -> None:
        p = self._pending
        if p is not None and p.viseme == seg.viseme and p.end == seg.start:
            self._pending = VisemeSegment(p.start, seg.end, seg.viseme)
            return
        if p is not None:
            self._finalise(p)
        self._pending = seg

    def _finalise(self, seg: VisemeSegment) -> None:
        self._segments.append(seg)
        if seg.viseme == PP:
            self._closures.add(closure_frame(seg, self.clock))

    # -- output ---------------------------------------------------------------------------------------
    def _safe_frames(self) -> int:
        """How many frames (from 0) are final now."""
        horizon = self.clock.ms(self._watermark)  # frames strictly before the latest event
        open_starts = [s.start for s in ([self._pending] if self._pending else []) + self._unresolved]
        if self.options.visemes:
            reach = max(self.dominance.reach_before, self.clock.frame_period)
            horizon = min(horizon, (min(open_starts) if open_starts else horizon) - reach)
        return max(self.clock.first_frame_at_or_after(horizon), 0)

    def _emit(self) -> FapTable:
        return self._frames(self._safe_frames())

    def _frames(self, upto: int) -> FapTable:
        k0, k1 = self._next_frame, max(upto, self._next_frame)
        mask = np.zeros((k1 - k0, NUM_FAPS), bool)
        values = np.zeros((k1 - k0, NUM_FIELDS), np.int64)
        if k1 > k0:
            if self.options.visemes:
                self._drop_spent_segments(k0)
                mask[:, 0] = True
                values[:, 0:3] = viseme_rows(self._segments, self.clock, self.dominance, k0, k1, self._closures)
            tracks = {key: self._trim(track, k0) for key, track in self._tracks.items() if track}
            _fill(mask, values, tracks, self.clock, k0, k1, self.options, self._slots, self._present_from)
            if self.options.presence == "script":  # a track with no bookmark yet is still present, at 0
                for key in self._tracks:
                    mask[:, 1 if key[0] == 2 else key[0] - 1] = True
        self._next_frame = k1
        return FapTable(self.options.fps, mask, values)

    def _drop_spent_segments(self, k0: int) -> None:
        t = self.clock.frame(k0)
        slack = self.dominance.half_hold + self.dominance.rc
        keep = 0
        while keep < len(self._segments) and self._segments[keep].end + slack < t:
            keep += 1
        del self._segments[:keep]

    def _trim(self, track: list[Segment], k0: int) -> list[Segment]:
        """Drop the segments that are over before frame k0 (keeping the last for its start state)."""
        t = self.clock.frame(k0)
        starts = [self.clock.ms(s.t0) for s in track]
        first = max(bisect.bisect_right(starts, t) - 1, 0)
        if first:
            del track[:first]
        return track
