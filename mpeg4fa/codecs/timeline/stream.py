"""A timeline to the timeline stream's access units and back (syntax in ``syntax.py``).

The encoder writes one Timeline_Sentence per script sentence (silences too): a phoneme belongs to the
sentence it starts in, a word and a bookmark to their script sentence.  What travels is what the converter
uses (no engine details, no mnemonics); the encoder decodes what it wrote and refuses a timeline that would
not come back the same (an imported timeline whose events lie before their sentence, say), so a carried
timeline is always exact.  The decoder checks every unit against the script the TTSI stream gave.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace

from ...errors import InputError, UsageError
from ...script import Script, Sentence
from ...script.limits import duration_text, max_duration_in_force, over_duration_message
from ...timing.timeline import BookmarkTiming, PhonemeTiming, SentenceTiming, Timeline, WordTiming
from .syntax import (
    MAX_COUNT,
    MAX_OFFSET,
    MAX_SENTENCE_MS,
    MAX_SYMBOL_BYTES,
    PhonemeSpan,
    TimelineSentence,
    read_timeline_config,
    read_timeline_sentence,
    write_timeline_config,
    write_timeline_sentence,
)

__all__ = [
    "TIMELINE_ENGINE",
    "SentenceEvents",
    "TimelineAccessUnit",
    "TimelineDecoder",
    "TimelineStream",
    "carried_view",
    "decode_timeline",
    "encode_timeline",
    "sentence_events",
]

TIMELINE_ENGINE = {"name": "timeline-stream"}
"""The ``engine`` of a timeline rebuilt from the timeline stream."""


@dataclass(frozen=True, slots=True)
class TimelineAccessUnit:
    payload: bytes
    start_ms: int
    duration_ms: int
    sentence: int  # the script sentence it times


@dataclass(frozen=True)
class TimelineStream:
    config_bytes: bytes
    access_units: tuple[TimelineAccessUnit, ...]

    @property
    def nbytes(self) -> int:
        return len(self.config_bytes) + sum(len(u.payload) for u in self.access_units)


def _fits(value: int, high: int, what: str, k: int) -> int:
    if not 0 <= value <= high:
        raise UsageError(
            f"sentence {k}: {what} {value} ms cannot be carried in the timeline stream (0..{high}); "
            "encode without it (--no-timeline)"
        )
    return value


def encode_timeline_sentence(
    sentence: Sentence,
    timing: SentenceTiming,
    phonemes: Sequence[PhonemeTiming],
    words: Sequence[WordTiming] | None,
    bookmark_times: Mapping[int, int | None],
    following_ms: int,
) -> TimelineAccessUnit:
    """The Timeline_Sentence of one sentence (one access unit).

    Args:
        sentence: the script sentence (``index`` gives TTS_Sentence_ID mod 1024, its words and bookmarks
            the counts).
        timing: where it lies (ms on the whole script's clock).
        phonemes: the phonemes starting in it, each with its final duration (a phoneme lasts until the next
            one starts, which may be in a later sentence).
        words: the times of its words, one per word, or None to send no word times.
        bookmark_times: bookmark index -> time in ms (None or absent: not reported).
        following_ms: where the next sentence starts (the end of the speech for the last one): Gap_After
            is ``following_ms - timing.end_ms``, so the unit needs it.

    Raises:
        UsageError: a time the stream cannot carry (before the sentence, past 65,535 ms in it), more than
            65,535 events of a kind, a symbol over 255 bytes or with whitespace.
    """
    k = sentence.index
    start = _fits(timing.start_ms, MAX_SENTENCE_MS, "a sentence start of", k)
    duration = _fits(timing.end_ms - start, MAX_SENTENCE_MS, "a sentence length of", k)
    spans = []
    for p in phonemes:
        raw = p.symbol.encode("utf-8")
        if len(raw) > MAX_SYMBOL_BYTES or any(c.isspace() or c < " " for c in p.symbol):
            raise UsageError(f"sentence {k}: the phoneme symbol {p.symbol[:20]!r} cannot be carried")
        spans.append(
            PhonemeSpan(
                p.symbol,
                _fits(p.start_ms - start, MAX_OFFSET, "a phoneme at", k),
                _fits(p.duration_ms, MAX_OFFSET, "a phoneme of", k),
            )
        )
    pairs = [
        (_fits(t.start_ms - start, MAX_OFFSET, "a word at", k), _fits(t.end_ms - start, MAX_OFFSET, "a word end at", k))
        for t in words or ()
    ]
    times: list[int | None] = []
    for b in sentence.bookmarks:
        t_ms = bookmark_times.get(b.index)
        times.append(None if t_ms is None else _fits(t_ms - start, MAX_OFFSET, "a bookmark at", k))
    for what, n in (("phonemes", len(spans)), ("words", len(pairs)), ("bookmarks", len(times))):
        if n > MAX_COUNT:
            raise UsageError(f"sentence {k} has {n} {what}, more than the timeline stream's {MAX_COUNT}")
    gap = _fits(following_ms - timing.end_ms, MAX_SENTENCE_MS, "a gap after the sentence of", k)
    unit = TimelineSentence(k % 1024, start, duration, gap, tuple(spans), tuple(pairs), tuple(times))
    return TimelineAccessUnit(write_timeline_sentence(unit), start, duration, k)


def encode_timeline(script: Script, timeline: Timeline) -> TimelineStream:
    """The timeline stream of ``timeline`` (the speech of ``script``): :func:`encode_timeline_sentence` for
    each sentence, then the whole stream decoded again and compared with ``timeline``.

    Raises:
        UsageError: the timeline does not fit the script, or holds what the stream cannot carry exactly
            (times before their sentence, a sentence over 65,535 events, a symbol over 255 bytes).
    """
    if len(timeline.sentences) != len(script.sentences):
        raise UsageError(f"the timeline has {len(timeline.sentences)} sentence(s), the script {len(script.sentences)}")
    aligned = len(timeline.words) == len(script.words)
    marks = {b.index: b.time_ms for b in timeline.bookmarks}
    units = []
    for k, (sentence, timing, phonemes) in enumerate(
        zip(script.sentences, timeline.sentences, timeline.phonemes_by_sentence())
    ):
        words = [timeline.words[w.index] for w in sentence.words] if aligned else None
        following = timeline.sentences[k + 1].start_ms if k + 1 < len(timeline.sentences) else timeline.duration_ms
        units.append(encode_timeline_sentence(sentence, timing, phonemes, words, marks, following))
    stream = TimelineStream(write_timeline_config(), tuple(units))
    back = decode_timeline(stream.config_bytes, [u.payload for u in stream.access_units], script, "<encoder>")
    expected = carried_view(timeline) if aligned else replace(carried_view(timeline), words=())
    if carried_view(back) != expected:
        raise UsageError(
            "the timeline cannot be carried exactly (events outside their sentences, or a duration past the "
            "last event): encode without the timeline stream (--no-timeline)"
        )
    return stream


def carried_view(timeline: Timeline) -> Timeline:
    """What of a timeline the stream carries and the converter uses: no mnemonics and no engine, the bookmarks
    that have a time (in index order)."""
    return replace(
        timeline.transmitted(),
        bookmarks=tuple(sorted((b for b in timeline.bookmarks if b.time_ms is not None), key=lambda b: b.index)),
    )


class TimelineDecoder:
    """Incremental decoding: :meth:`push` each access unit, :meth:`timeline` with the TTSI stream's script."""

    def __init__(self, config: bytes, source: str = "<timeline>", *, keep: bool = True) -> None:
        self.source = source
        read_timeline_config(config, f"{source} (decoder configuration)")
        self.keep = keep  # False: a receiver, which uses each unit as it comes (memory stays flat)
        self.sentences: list[TimelineSentence] = []  # with keep
        self.count = 0
        self.nbytes = len(config)
        self.clock = 0  # the end of the last sentence
        self.cap = max_duration_in_force()

    def push(self, payload: bytes) -> TimelineSentence:
        where = f"{self.source} access unit {self.count}"
        s = read_timeline_sentence(payload, where)
        expected = self.count % 1024
        if s.tts_sentence_id != expected:
            raise InputError(
                f"TTS_Sentence_ID {s.tts_sentence_id} where sentence {self.count} ({expected}) was "
                "expected: a sentence is missing or out of order",
                source=where,
                bit=0,
                path=["Timeline_Sentence", "TTS_Sentence_ID"],
            )
        if self.count and s.start_ms != self.clock:
            raise InputError(
                f"the sentence starts at {s.start_ms} ms, where the previous one and its gap end at {self.clock} ms",
                source=where,
                bit=16,
                path=["Timeline_Sentence", "Sentence_Start"],
            )
        end = s.start_ms + max(
            [
                s.duration_ms + s.gap_after_ms,
                *(p.start_ms + p.duration_ms for p in s.phonemes),
                *(b for _, b in s.words),
            ]
        )
        if end > self.cap:
            raise InputError(
                over_duration_message(f"the timeline reaches {duration_text(end)} at sentence {self.count}", self.cap),
                source=where,
                bit=48,
                path=["Timeline_Sentence", "Sentence_Duration"],
            )
        self.clock = s.start_ms + s.duration_ms + s.gap_after_ms
        self.nbytes += len(payload)
        self.count += 1
        if self.keep:
            self.sentences.append(s)
        return s

    def timeline(self, script: Script) -> Timeline:
        """The timeline the units carried, checked against ``script`` (sentence, word and bookmark counts).

        Raises:
            InputError: the units do not fit the script.
            UsageError: a decoder that does not keep its units.
        """
        if not self.keep:
            raise UsageError("this timeline decoder keeps no units (keep=False)")
        if len(self.sentences) != len(script.sentences):
            raise InputError(
                f"the timeline stream times {len(self.sentences)} sentence(s), the TTSI stream has "
                f"{len(script.sentences)}",
                source=self.source,
                path=["Timeline_Sentence"],
            )
        with_words = any(s.words for s in self.sentences)
        phonemes: list[PhonemeTiming] = []
        words: list[WordTiming] = []
        bookmarks: list[BookmarkTiming] = []
        sentences: list[SentenceTiming] = []
        duration = 0
        for k, (s, sentence) in enumerate(zip(self.sentences, script.sentences)):
            events = sentence_events(s, sentence, with_words, phonemes[-1].start_ms if phonemes else 0, self.source)
            phonemes += events.phonemes
            words += events.words
            bookmarks += events.bookmarks
            sentences.append(events.timing)
            duration = max(duration, events.end_ms)
        return Timeline(
            duration,
            tuple(phonemes),
            tuple(words),
            tuple(bookmarks),
            tuple(sentences),
            dict(TIMELINE_ENGINE),
            self.source,
            self.nbytes,
        )


@dataclass(frozen=True)
class SentenceEvents:
    """One Timeline_Sentence's events against its script sentence, on the stream's clock."""

    phonemes: tuple[PhonemeTiming, ...]
    words: tuple[WordTiming, ...]  # empty when the unit carries no word times
    bookmarks: tuple[BookmarkTiming, ...]
    timing: SentenceTiming
    end_ms: int  # how far the sentence reaches: its duration and gap, or a later event


def sentence_events(
    s: TimelineSentence, sentence: Sentence, with_words: bool, last_phoneme_ms: int, source: str
) -> SentenceEvents:
    """The events of unit ``s`` for ``sentence`` (``with_words``: the stream carries word times;
    ``last_phoneme_ms``: the start of the phoneme before this unit's, 0 for the first).

    Raises:
        InputError: the unit does not fit the sentence (word or bookmark counts), or its phonemes go back.
    """
    k = sentence.index

    def fail(message: str, field: str) -> InputError:
        return InputError(f"sentence {k}: {message}", source=source, path=["Timeline_Sentence", field])

    if with_words and len(s.words) != len(sentence.words):
        raise fail(f"{len(s.words)} word time(s) for {len(sentence.words)} word(s)", "Number_of_Words")
    if len(s.bookmarks) != len(sentence.bookmarks):
        raise fail(
            f"{len(s.bookmarks)} bookmark time(s) for {len(sentence.bookmarks)} bookmark(s)", "Number_of_Bookmarks"
        )
    at = s.start_ms
    phonemes = []
    for p in s.phonemes:
        if at + p.start_ms < last_phoneme_ms:
            raise fail("the phonemes go back in time", "Phoneme_Start")
        last_phoneme_ms = at + p.start_ms
        phonemes.append(PhonemeTiming(p.symbol, at + p.start_ms, p.duration_ms))
    words = tuple(WordTiming(w.text, at + a, at + b) for w, (a, b) in zip(sentence.words, s.words))
    bookmarks = tuple(
        BookmarkTiming(b.index, None if t is None else at + t) for b, t in zip(sentence.bookmarks, s.bookmarks)
    )
    ends = [at + p.start_ms + p.duration_ms for p in s.phonemes] + [at + b for _, b in s.words]
    end = max([at + s.duration_ms + s.gap_after_ms, *ends])
    return SentenceEvents(tuple(phonemes), words, bookmarks, SentenceTiming(k, at, at + s.duration_ms), end)


def decode_timeline(config: bytes, payloads: Iterable[bytes], script: Script, source: str = "<timeline>") -> Timeline:
    """Decode a whole timeline stream against the TTSI stream's script.

    Raises:
        InputError: malformed units, a missing sentence, units that do not fit the script.
    """
    decoder = TimelineDecoder(config, source)
    for payload in payloads:
        decoder.push(payload)
    return decoder.timeline(script)
