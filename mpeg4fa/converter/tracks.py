"""Bookmarks to amplitude tracks (the paper, section 4): one track per FAP n, per expression s for FAP 2.

A bookmark at t0 starts a transition from (a_s, g_s) to ``a`` over T ms; ``a`` then holds until the next
bookmark of the same track; a = 0 resets.  Before a track's first bookmark its value is 0.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from fractions import Fraction

import numpy as np
import numpy.typing as npt

from .curves import Segment, Transition, brake_span, evaluate, start_state
from .visemes import TickClock

__all__ = ["TrackKey", "append_bookmark", "build_tracks", "track_values"]

TrackKey = tuple[int, int]
"""(FAP number, expression) with expression 0 for FAPs other than 2."""


def append_bookmark(
    track: list[Segment],
    t0: int,
    duration: int,
    target: int,
    transition: Transition,
    lam: Fraction,
    bookmark: int = -1,
    limit: bool = False,
) -> Segment:
    """Add the next bookmark of a track, with its start state from the paper's three cases.

    ``limit``: the overshoot limit (``ConverterOptions.overshoot == "limit"``): a Hermite segment whose
    curve (4) would leave its start-to-target range by more than the margin gets a brake (:func:`brake_span`).
    """
    if not track:
        a_s, g_s = 0, 0  # the first bookmark of this FAP starts from 0
    else:
        a_s, g_s = start_state(track[-1], transition, lam, t0, duration)
    brake = brake_span(a_s, g_s, target) if limit and transition is Transition.HERMITE and duration else Fraction(1)
    seg = Segment(t0, duration, target, a_s, g_s, bookmark, brake)
    track.append(seg)
    return seg


def build_tracks(
    events: Iterable[tuple[TrackKey, int, int, int, int]],
    transition: Transition,
    lam: Fraction,
    *,
    limit: bool = False,
) -> dict[TrackKey, list[Segment]]:
    """Tracks from (key, t0, T, a, bookmark index) in time order (``limit``: see :func:`append_bookmark`)."""
    tracks: dict[TrackKey, list[Segment]] = {}
    for key, t0, duration, target, index in events:
        append_bookmark(tracks.setdefault(key, []), t0, duration, target, transition, lam, index, limit)
    return tracks


def track_values(
    segments: Sequence[Segment],
    clock: TickClock,
    k_start: int,
    k_end: int,
    transition: Transition,
    lam: Fraction,
    low: int,
    high: int,
) -> npt.NDArray[np.int64]:
    """The track's values for frames k_start..k_end-1, clamped to [low, high].

    Hermite with g_s != 0 can overshoot its end points (by at most the margin with the overshoot limit);
    the clamp keeps every value legal for its FAP.
    """
    out = np.zeros(k_end - k_start, np.int64)
    for i, seg in enumerate(segments):
        first = max(clock.first_frame_at_or_after(clock.ms(seg.t0)), k_start)
        stop = (
            k_end if i + 1 == len(segments) else min(clock.first_frame_at_or_after(clock.ms(segments[i + 1].t0)), k_end)
        )
        if first >= stop:
            continue
        settled = max(min(clock.first_frame_at_or_after(clock.ms(seg.t0 + seg.duration)), stop), first)
        w = clock.ms(seg.duration)
        base = clock.ms(seg.t0)
        for k in range(first, settled):
            out[k - k_start] = evaluate(seg, transition, lam, clock.frame(k) - base, w)
        out[settled - k_start : stop - k_start] = seg.target
    np.clip(out, low, high, out=out)
    return out
