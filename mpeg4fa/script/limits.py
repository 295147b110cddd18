"""How much a script may ask for: the cap on its duration, and on its words, bookmarks and sentences.

The duration cap (default 1 hour) bounds the speech and silence that a script, a TTSI stream or a synthesis
makes: explicit pauses are added up when the script is parsed (``parse_script``, and the silence sentences
of a TTSI stream in ``parse_sentence_texts``), the speech as it is synthesised (``mpeg4fa.speech``).
The commands raise it with ``--max-duration`` up to :data:`MAX_DURATION_LIMIT_MS` (24 hours: the longest
timeline the timeline reader accepts, so that ``mpeg4fa speak`` never writes a timeline it would refuse).
A caller sets it for a block with :func:`duration_cap` (the command line does, around each command); a
function that takes ``max_duration_ms=None`` uses the current one.

The counts are fixed: no script that can be spoken within 24 hours comes near them, and they keep a
timeline within the reader's 5,000,000 events per list (spec_notes.md, "Hostile input, round two").
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar

__all__ = [
    "DEFAULT_MAX_DURATION_MS",
    "MAX_BOOKMARKS",
    "MAX_DURATION_LIMIT_MS",
    "MAX_SENTENCES",
    "MAX_WORDS",
    "duration_cap",
    "duration_text",
    "max_duration_in_force",
    "over_duration_message",
]

DEFAULT_MAX_DURATION_MS = 3_600_000
"""One hour of speech and pauses, unless ``--max-duration`` (or :func:`duration_cap`) says otherwise."""

MAX_DURATION_LIMIT_MS = 24 * 3_600_000
"""The highest cap ``--max-duration`` accepts: 24 hours, the timeline reader's ``MAX_DURATION_MS``."""

MAX_WORDS = 1_000_000
"""Words in one script (24 hours at espeak-ng's fastest rate, 450 words a minute, are 648,000)."""

MAX_BOOKMARKS = 1_000_000
"""Bookmarks in one script."""

MAX_SENTENCES = 1_000_000
"""Sentences (text and pauses) in one script."""

_cap: ContextVar[int] = ContextVar("mpeg4fa_max_duration_ms", default=DEFAULT_MAX_DURATION_MS)


def max_duration_in_force() -> int:
    """The duration cap in force (ms)."""
    return _cap.get()


@contextmanager
def duration_cap(ms: int | None) -> Iterator[None]:
    """Make ``ms`` the duration cap within the block (None: leave the current one)."""
    if ms is None:
        yield
        return
    if isinstance(ms, bool) or not isinstance(ms, int) or ms <= 0:
        from ..errors import UsageError

        raise UsageError(f"the duration cap must be a positive number of ms, found {ms!r}")
    token = _cap.set(ms)
    try:
        yield
    finally:
        _cap.reset(token)


def duration_text(ms: int) -> str:
    """``3600000`` -> ``1 h``, ``5400000`` -> ``1 h 30 min``, ``90500`` -> ``1 min 30.5 s``."""
    hours, rest = divmod(ms, 3_600_000)
    minutes, rest = divmod(rest, 60_000)
    parts = [f"{hours} h"] if hours else []
    if minutes:
        parts.append(f"{minutes} min")
    if rest or not parts:
        parts.append(f"{rest / 1000:g} s")
    return " ".join(parts)


def over_duration_message(what: str, cap: int) -> str:
    """The error text for ``what`` (e.g. "the pauses add up to 1 h 0.5 s") over ``cap``."""
    raise_it = (
        f"--max-duration raises it, up to {duration_text(MAX_DURATION_LIMIT_MS)}"
        if cap < MAX_DURATION_LIMIT_MS
        else "the highest cap there is"
    )
    return f"{what}, more than the cap of {duration_text(cap)} ({raise_it})"
