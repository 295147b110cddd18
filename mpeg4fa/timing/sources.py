"""Where a timeline comes from: one interface, several sources.

1. :class:`~mpeg4fa.speech.sources.EspeakSource`: espeak-ng synthesises the script and gives the audio
   too; it lives in ``mpeg4fa.speech``, above this package (speech makes timelines, so timing cannot
   import it).
2. :class:`ProsodySource`: a timeline the container carries (the timeline stream, ``mpeg4fa.codecs.timeline``,
   or mpeg4fa 0.1's TTSI prosody coding, ``mpeg4fa.codecs.ttsi``): exact, no synthesis.
3. :class:`TimelineFileSource`: a timeline JSON file written earlier (``mpeg4fa speak -o``) or by
   another TTS.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from ..errors import InputError
from ..script import Script
from .timeline import Timeline, read_timeline

__all__ = ["ProsodySource", "TimelineFileSource", "TimingSource", "check_bookmarks"]


@runtime_checkable
class TimingSource(Protocol):
    """Anything that tells when the phonemes, words and bookmarks of a script are spoken."""

    def timeline(self, script: Script) -> Timeline:
        """The timeline of ``script``, with a time for every bookmark.

        Raises:
            InputError: the source does not fit the script.
            SpeechError: a synthesiser failed.
        """
        ...


class ProsodySource:
    """A timeline the container transmitted (``DecodedTtsi.timeline`` of a 0.1 stream), checked against the
    script."""

    def __init__(self, timeline: Timeline | None, source: str = "<ttsi>") -> None:
        self.transmitted = timeline
        self.source = source

    def timeline(self, script: Script) -> Timeline:
        if self.transmitted is None:
            raise InputError(
                "the stream carries no timeline (no timeline stream, no 0.1 TTSI prosody): "
                "a speech engine must speak the text",
                source=self.source,
            )
        check_bookmarks(script, self.transmitted, self.source)
        return self.transmitted


class TimelineFileSource:
    """A timeline JSON file (``-`` = stdin), checked against the script's bookmarks."""

    def __init__(self, path: str) -> None:
        self.path = path

    def timeline(self, script: Script) -> Timeline:
        timeline = read_timeline(self.path)
        check_bookmarks(script, timeline, "<stdin>" if self.path == "-" else self.path)
        return timeline


def check_bookmarks(script: Script, timeline: Timeline, source: str = "<timeline>") -> None:
    """Raise InputError unless ``timeline`` has a time for exactly the bookmarks of ``script``."""
    wanted = {b.index for b in script.bookmarks}
    times = {b.index: b.time_ms for b in timeline.bookmarks}
    missing = sorted(wanted - times.keys())
    extra = sorted(times.keys() - wanted)
    untimed = sorted(i for i in wanted & times.keys() if times[i] is None)
    problems = []
    if missing:
        problems.append(f"no time for bookmark(s) {_few(missing)}")
    if untimed:
        problems.append(f"bookmark(s) {_few(untimed)} have no time")
    if extra:
        problems.append(f"bookmark(s) {_few(extra)} are not in the script ({len(wanted)} bookmarks)")
    if problems:
        raise InputError("the timeline does not fit the script: " + "; ".join(problems), source=source)


def _few(items: list[int]) -> str:
    shown = ", ".join(str(i) for i in items[:10])
    return shown + (f" and {len(items) - 10} more" if len(items) > 10 else "")
