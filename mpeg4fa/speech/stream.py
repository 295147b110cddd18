"""The receiver's TTS: a script spoken one sentence at a time, on the sample clock :func:`synthesize` uses.

:func:`~.engine.synthesize` speaks every sentence on its own and puts them one after the other on one
sample clock, converting to milliseconds at the end; :class:`SpeechStream` does the same one sentence at a
time, so the events it gives for sentence k are, in ms, exactly those of the whole script's timeline: a
position is converted from its sample on the global clock, never by adding milliseconds.

A phoneme lasts until the next phoneme starts and never past its sentence's end, so a sentence's events
are complete as soon as it is spoken.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import UsageError
from ..script import Script, Sentence
from ..script.limits import max_duration_in_force
from ..timing.timeline import BookmarkTiming, PhonemeTiming, SentenceTiming, WordTiming
from .engine import (
    DEFAULT_PITCH,
    DEFAULT_RATE,
    DEFAULT_TIMEOUT_S,
    DEFAULT_VOICE,
    WorkerPool,
    check_options,
    engine_description,
    engine_info,
    over_cap,
    resolve_voice,
    same_engine,
    speak_document,
)
from .ssml import build_document
from .wav import Segment, samples_to_ms

__all__ = ["SpeechStream", "SpokenSentence"]


@dataclass(frozen=True)
class SpokenSentence:
    """One sentence's phonemes, words and bookmarks (ms on the whole script's clock), where it lies, and its
    audio."""

    index: int
    phonemes: tuple[PhonemeTiming, ...]
    words: tuple[WordTiming, ...]
    bookmarks: tuple[BookmarkTiming, ...]
    timing: SentenceTiming
    audio: Segment = field(repr=False)  # 16-bit mono PCM, or a pause's number of silent samples
    first_sample: int = 0
    unreported_bookmarks: tuple[int, ...] = ()


class SpeechStream:
    """Speak sentences in order with espeak-ng, each as soon as it is given (one worker process, kept).

    Use as a context manager, or call :meth:`close`.

    Raises (constructor):
        UsageError: bad options, or a voice espeak-ng does not have.
    """

    def __init__(
        self,
        *,
        voice: str = DEFAULT_VOICE,
        rate: int = DEFAULT_RATE,
        pitch: int = DEFAULT_PITCH,
        timeout_s: float = DEFAULT_TIMEOUT_S,
        max_duration_ms: int | None = None,
    ) -> None:
        check_options(voice, rate, pitch, timeout_s, 1)
        self.voice = resolve_voice(voice) if voice != DEFAULT_VOICE else voice
        self.rate, self.pitch, self.timeout_s = rate, pitch, timeout_s
        self.cap = max_duration_in_force() if max_duration_ms is None else max_duration_ms
        self._pool = WorkerPool(timeout_s)
        self.offset = 0  # samples so far
        self.sample_rate = 0  # of the speech so far (0 before any), as the batch builder keeps it
        self.version = ""
        self._engine_rate = 0
        self._count = 0

    @property
    def clock_rate(self) -> int:
        """The sample rate of the audio and of the positions' conversion to ms."""
        return self._clock_rate()

    def _clock_rate(self) -> int:
        """The rate positions convert at: the speech's (before any, the rate the engine says it uses)."""
        if self.sample_rate:
            return self.sample_rate
        if not self._engine_rate:
            self._engine_rate = engine_info().sample_rate
        return self._engine_rate

    def _ms(self, sample: int) -> int:
        return samples_to_ms(sample, self._clock_rate())

    def _phoneme(self, start: int, ipa: str, mnemonic: str, stop: int) -> PhonemeTiming | None:
        """The phoneme from ``start`` to ``stop`` (samples), or None if it takes no time in ms (as batch)."""
        a, b = self._ms(start), self._ms(stop)
        return PhonemeTiming(ipa, a, b - a, mnemonic) if b > a else None

    def speak(self, sentence: Sentence, source: str = "<script>") -> SpokenSentence:
        """Speak ``sentence`` (sentences must come in script order; ``source`` names the script in errors).

        Raises:
            InputError: the speech passes the duration cap.
            SpeechError: as :func:`~.engine.synthesize`.
        """
        index = sentence.index
        if index != self._count:
            raise UsageError(f"sentence {index} given, sentence {self._count} expected")
        doc = build_document(Script(sentence.text, (sentence,), source), sentence)  # it needs the sentence only
        pause_rate = self._clock_rate() if sentence.pause_ms else 0
        part = speak_document(sentence, doc, self._pool, self.voice, self.rate, self.pitch, self.timeout_s, pause_rate)
        self.sample_rate, self.version = same_engine(part, self.sample_rate, self.version)
        base = self.offset
        phonemes: list[PhonemeTiming] = []
        stops = [s for s, _, _ in part.phonemes[1:]] + [part.samples]
        for (start, ipa, mnemonic), stop in zip(part.phonemes, stops):
            done = self._phoneme(base + start, ipa, mnemonic, base + stop)
            if done is not None:
                phonemes.append(done)
        words = tuple(
            WordTiming(w.text, self._ms(base + a), self._ms(base + b)) for w, (a, b) in zip(sentence.words, part.words)
        )
        marks = tuple(BookmarkTiming(i, self._ms(base + s)) for i, s in sorted(part.bookmarks))
        self.offset += part.samples
        self._count += 1
        elapsed = self._ms(self.offset)
        if elapsed > self.cap:
            over_cap(sentence, source, elapsed, self.cap)
        timing = SentenceTiming(index, self._ms(base), elapsed)
        return SpokenSentence(index, tuple(phonemes), words, marks, timing, part.pcm, base, part.unreported)

    @property
    def engine(self) -> dict[str, str]:
        """The timeline's ``engine`` (the m4fa speech parameters), known before the first sentence: the
        version and rate the engine reports, which its speech then has (checked as it comes)."""
        info = engine_info()
        return engine_description(
            self.version or info.version, self.sample_rate or info.sample_rate, self.voice, self.rate, self.pitch
        )

    @property
    def duration_ms(self) -> int:
        """The speech so far, in ms."""
        return self._ms(self.offset)

    def close(self) -> None:
        self._pool.close()

    def __enter__(self) -> SpeechStream:  # noqa: PYI034 (typing.Self needs 3.11)
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
