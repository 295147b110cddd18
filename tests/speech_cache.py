"""A cache of synthesised speech: espeak-ng's timeline and audio for a script, once per text and options.

The ``speech`` fixture of ``tests/conftest.py`` is one per process (each pytest-xdist worker has its own).
It is for tests whose subject is what is done with speech; tests of the synthesis itself (determinism,
workers, timeouts, faults) call the engine.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from mpeg4fa.speech import Synthesis

__all__ = ["SpeechCache"]


class SpeechCache:
    """:func:`mpeg4fa.speech.synthesize` of a script text, once per (text, voice, rate, pitch)."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self._spoken: dict[tuple[str, str, int, int], Synthesis] = {}
        self._files: dict[tuple[str, str, int, int], Path] = {}

    @staticmethod
    def _key(text: str, voice: str | None, rate: int | None, pitch: int | None) -> tuple[str, str, int, int]:
        from mpeg4fa.speech import DEFAULT_PITCH, DEFAULT_RATE, DEFAULT_VOICE

        return (
            text,
            DEFAULT_VOICE if voice is None else voice,
            DEFAULT_RATE if rate is None else rate,
            DEFAULT_PITCH if pitch is None else pitch,
        )

    def synthesis(
        self, text: str, *, voice: str | None = None, rate: int | None = None, pitch: int | None = None
    ) -> Synthesis:
        """What ``synthesize(parse_script(text), voice=..., rate=..., pitch=...)`` gives (None: the default)."""
        from mpeg4fa.script import parse_script
        from mpeg4fa.speech import synthesize

        key = self._key(text, voice, rate, pitch)
        if key not in self._spoken:
            self._spoken[key] = synthesize(parse_script(text), voice=key[1], rate=key[2], pitch=key[3])
        return self._spoken[key]

    def timing_file(
        self, text: str, *, voice: str | None = None, rate: int | None = None, pitch: int | None = None
    ) -> Path:
        """The timeline as ``mpeg4fa speak SCRIPT -o TIMING.json`` writes it: a file of the cache's, to read."""
        from mpeg4fa.timing import timeline_to_json

        key = self._key(text, voice, rate, pitch)
        if key not in self._files:
            spoken = self.synthesis(text, voice=voice, rate=rate, pitch=pitch)
            path = self.folder / f"timing-{len(self._files)}.json"
            path.write_text(timeline_to_json(spoken.timeline), encoding="utf-8")
            self._files[key] = path
        return self._files[key]
