"""Command-line glue for the speech engine, shared by ``mpeg4fa speak`` and ``mpeg4fa animate``.

``add_speech_args`` adds --voice, --rate, --pitch, --timeout and --max-duration; ``synthesize_for_cli``
reads them (the defaults when a command did not add them), shows "sentence k/n" progress on stderr for
scripts of more than a few sentences and a summary with the speed (N x real time), both silenced by
``args.quiet``.  ``--max-duration`` (``add_max_duration_arg``, also on commands that read a script or a
TTSI stream without speaking it) is applied by the command line around the whole command
(``mpeg4fa.script.limits.duration_cap``).  ``timeline_file_bytes`` is what ``speak`` writes: a timeline
the timeline reader accepts, or an error.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

from ..errors import InputError
from ..numtext import shown
from ..progress import CountProgress
from ..script.limits import DEFAULT_MAX_DURATION_MS, MAX_DURATION_LIMIT_MS, duration_text

if TYPE_CHECKING:
    from ..script import Script
    from ..timing.timeline import Timeline
    from .engine import Synthesis

# The engine's module (worker processes, the library's loader) and the timeline's are imported where they are
# used: every command that reads a script or a stream adds --max-duration from here, most never speak.

__all__ = [
    "PROGRESS_MIN_SENTENCES",
    "StderrProgress",
    "add_max_duration_arg",
    "add_speech_args",
    "parse_duration",
    "speak_for_cli",
    "synthesize_for_cli",
    "timeline_file_bytes",
]

PROGRESS_MIN_SENTENCES = 4
"""Scripts with fewer sentences finish too fast for progress to be worth printing."""


class StderrProgress(CountProgress):
    """ "sentence k/n" on a stream (see :class:`~mpeg4fa.progress.CountProgress`)."""

    unit = "sentence"


def _int_in(low: int, high: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, found {shown(text)}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected {low}..{high}, found {value}")
        return value

    return parse


def _seconds(text: str) -> float:
    from .engine import MAX_TIMEOUT_S

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, found {shown(text)}") from None
    if not 0 < value <= MAX_TIMEOUT_S:  # nan and inf fail too
        raise argparse.ArgumentTypeError(
            f"expected more than 0 and at most {MAX_TIMEOUT_S:g} seconds (MAX_TIMEOUT_S), found {shown(text)}"
        )
    return value


_DURATION = re.compile(r"\s*(\d+(?:\.\d+)?)\s*(ms|s|min|m|h)?\s*", re.IGNORECASE)
_UNIT_MS = {"ms": 1, "s": 1000, "m": 60_000, "min": 60_000, "h": 3_600_000}


def parse_duration(text: str) -> int:
    """``--max-duration``: ``90`` (seconds), ``90s``, ``30min`` / ``30m``, ``2h``, ``1.5h``, ``5000ms`` -> ms,
    more than 0 and at most 24 h."""
    found = _DURATION.fullmatch(text) if len(text) <= 40 else None
    if found is None:
        raise argparse.ArgumentTypeError(
            f"expected a duration such as 2h, 90min or 5400 (seconds), found {shown(text)}"
        )
    ms = round(float(found.group(1)) * _UNIT_MS[(found.group(2) or "s").lower()])
    if not 0 < ms <= MAX_DURATION_LIMIT_MS:
        raise argparse.ArgumentTypeError(
            f"expected more than 0 and at most {duration_text(MAX_DURATION_LIMIT_MS)} (the longest timeline "
            f"mpeg4fa reads), found {shown(text)}"
        )
    return ms


def add_max_duration_arg(p: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    p.add_argument(
        "--max-duration",
        type=parse_duration,
        metavar="DURATION",
        help=f"the longest speech and pauses a script or stream may make, e.g. 2h, 90min, 5400 (seconds); "
        f"default {duration_text(DEFAULT_MAX_DURATION_MS)}, at most {duration_text(MAX_DURATION_LIMIT_MS)}",
    )


def add_speech_args(p: argparse.ArgumentParser) -> None:
    from .engine import DEFAULT_PITCH, DEFAULT_RATE, DEFAULT_TIMEOUT_S, DEFAULT_VOICE, PITCH_RANGE, RATE_RANGE

    g = p.add_argument_group("speech (espeak-ng)")
    g.add_argument(
        "--voice",
        default=DEFAULT_VOICE,
        help=f"voice, e.g. de, fr, es, en-us+f3 (default {DEFAULT_VOICE}; `mpeg4fa voices` lists them)",
    )
    g.add_argument(
        "--rate",
        type=_int_in(*RATE_RANGE),
        default=DEFAULT_RATE,
        help=f"words per minute, {RATE_RANGE[0]}..{RATE_RANGE[1]} (default {DEFAULT_RATE})",
    )
    g.add_argument(
        "--pitch",
        type=_int_in(*PITCH_RANGE),
        default=DEFAULT_PITCH,
        help=f"{PITCH_RANGE[0]}..{PITCH_RANGE[1]} (default {DEFAULT_PITCH})",
    )
    g.add_argument(
        "--timeout",
        type=_seconds,
        default=DEFAULT_TIMEOUT_S,
        metavar="SECONDS",
        help=f"longest time one sentence may take (default {DEFAULT_TIMEOUT_S:g})",
    )
    add_max_duration_arg(g)


def synthesize_for_cli(script: Script, args: argparse.Namespace) -> Synthesis:
    """Speak ``script`` with the options in ``args``, with progress and a summary on stderr."""
    from .engine import DEFAULT_PITCH, DEFAULT_RATE, DEFAULT_TIMEOUT_S, DEFAULT_VOICE, synthesize

    quiet = bool(getattr(args, "quiet", False))
    voice = str(getattr(args, "voice", DEFAULT_VOICE))
    count = len(script.sentences)
    progress = StderrProgress(sys.stderr) if not quiet and count >= PROGRESS_MIN_SENTENCES else None
    started = time.perf_counter()
    result = synthesize(
        script,
        voice=voice,
        rate=int(getattr(args, "rate", DEFAULT_RATE)),
        pitch=int(getattr(args, "pitch", DEFAULT_PITCH)),
        timeout_s=float(getattr(args, "timeout", DEFAULT_TIMEOUT_S)),
        progress=progress,
    )
    elapsed = time.perf_counter() - started
    if not quiet:
        audio = result.audio_seconds
        # as the README and the benchmark define it: media time / processing time
        factor = f", {audio / elapsed:.0f}x real time" if audio > 0 and elapsed > 0 else ""
        engine = result.timeline.engine
        used = str(engine.get("voice"))
        named = used if used == voice else f"{used} for --voice {voice}"
        print(
            f"speech: {count} sentence(s), {len(script.words)} word(s), {audio:.2f} s of speech in "
            f"{elapsed:.2f} s{factor} ({engine.get('name')} {engine.get('version')}, voice {named})",
            file=sys.stderr,
        )
    return result


def speak_for_cli(script: Script, args: argparse.Namespace) -> Timeline:
    """:func:`synthesize_for_cli`, the timeline only (``mpeg4fa animate`` without --timing)."""
    return synthesize_for_cli(script, args).timeline


def timeline_file_bytes(timeline: Timeline, source: str) -> bytes:
    """The timeline JSON that ``mpeg4fa speak`` writes, checked against the caps of the timeline reader
    (:func:`~mpeg4fa.timing.read_timeline`): speak never writes a file that mpeg4fa would refuse to read.

    Raises:
        InputError: the timeline is longer than 24 h, has more than 5,000,000 events in a list, or its
            JSON would be larger than 512 MiB (named after ``source``, the script).
    """
    from ..timing.timeline import MAX_DURATION_MS, MAX_EVENTS, MAX_TIMELINE_BYTES, timeline_to_json

    if timeline.duration_ms > MAX_DURATION_MS:
        raise InputError(
            f"the timeline would last {duration_text(timeline.duration_ms)}, longer than the "
            f"{duration_text(MAX_DURATION_MS)} a timeline may have",
            source=source,
        )
    for name in ("phonemes", "words", "bookmarks", "sentences"):
        count = len(getattr(timeline, name))
        if count > MAX_EVENTS:
            raise InputError(
                f"the timeline would have {count:,} {name}, more than the {MAX_EVENTS:,} a timeline may have",
                source=source,
            )
    data = timeline_to_json(timeline).encode("utf-8")
    if len(data) > MAX_TIMELINE_BYTES:
        raise InputError(
            f"the timeline would be {len(data):,} bytes of JSON, more than the {MAX_TIMELINE_BYTES:,} a "
            "timeline file may have",
            source=source,
        )
    return data
