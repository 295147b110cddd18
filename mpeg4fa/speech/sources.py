"""espeak-ng as a timing source (:class:`~mpeg4fa.timing.sources.TimingSource`): it gives the audio too.

The other sources need no speech engine and live below this package, in :mod:`mpeg4fa.timing.sources`.
"""

from __future__ import annotations

from ..script import Script
from ..timing.timeline import Timeline
from .engine import DEFAULT_PITCH, DEFAULT_RATE, DEFAULT_TIMEOUT_S, DEFAULT_VOICE, Progress, Synthesis, synthesize

__all__ = ["EspeakSource"]


class EspeakSource:
    """espeak-ng: the timeline, and with :meth:`synthesize` the audio on the same sample clock."""

    def __init__(
        self,
        *,
        voice: str = DEFAULT_VOICE,
        rate: int = DEFAULT_RATE,
        pitch: int = DEFAULT_PITCH,
        timeout_s: float = DEFAULT_TIMEOUT_S,
        progress: Progress | None = None,
    ) -> None:
        self.voice = voice
        self.rate = rate
        self.pitch = pitch
        self.timeout_s = timeout_s
        self.progress = progress

    def synthesize(self, script: Script) -> Synthesis:
        return synthesize(
            script, voice=self.voice, rate=self.rate, pitch=self.pitch, timeout_s=self.timeout_s, progress=self.progress
        )

    def timeline(self, script: Script) -> Timeline:
        return self.synthesize(script).timeline
