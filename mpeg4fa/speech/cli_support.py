"""Command-line glue for the speech engine, shared by ``mpeg4fa speak`` and ``mpeg4fa animate``.

``add_speech_args`` adds --voice, --rate, --pitch and --timeout; ``synthesize_for_cli`` reads them
(the defaults when a command did not add them), shows "sentence k/n" progress on stderr for scripts of
more than a few sentences and a summary with the real-time factor, both silenced by ``args.quiet``.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable

from ..progress import CountProgress
from ..script import Script
from ..timing.timeline import Timeline
from .engine import (
    DEFAULT_PITCH,
    DEFAULT_RATE,
    DEFAULT_TIMEOUT_S,
    DEFAULT_VOICE,
    PITCH_RANGE,
    RATE_RANGE,
    Synthesis,
    synthesize,
)

__all__ = [
    "PROGRESS_MIN_SENTENCES",
    "StderrProgress",
    "add_speech_args",
    "speak_for_cli",
    "synthesize_for_cli",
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
            raise argparse.ArgumentTypeError(f"expected an integer, found {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected {low}..{high}, found {value}")
        return value

    return parse


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, found {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, found {text!r}")
    return value


def add_speech_args(p: argparse.ArgumentParser) -> None:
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


def synthesize_for_cli(script: Script, args: argparse.Namespace) -> Synthesis:
    """Speak ``script`` with the options in ``args``, with progress and a summary on stderr."""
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
        factor = f", real-time factor {elapsed / audio:.4f}" if audio > 0 else ""
        engine = result.timeline.engine
        print(
            f"speech: {count} sentence(s), {len(script.words)} word(s), {audio:.2f} s of speech in "
            f"{elapsed:.2f} s{factor} ({engine.get('name')} {engine.get('version')}, voice {voice})",
            file=sys.stderr,
        )
    return result


def speak_for_cli(script: Script, args: argparse.Namespace) -> Timeline:
    """:func:`synthesize_for_cli`, the timeline only (``mpeg4fa animate`` without --timing)."""
    return synthesize_for_cli(script, args).timeline
