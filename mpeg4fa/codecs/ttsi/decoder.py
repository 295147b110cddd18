"""TTSI decoder: access units back to the Script (and, from mpeg4fa 0.1's prosody coding, its timeline).

Consecutive access units with the same TTS_Sentence_ID are one sentence (see encoder.py); IDs must go up by
one (modulo 1024) from one sentence to the next, so a lost sentence is an error, not a silent shift.  The
text is untrusted: it is decoded as strict UTF-8 and parsed by the script parser, so only ``<FAP ...>``
bookmarks are markup and everything else stays text.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from ...errors import InputError, ScriptError
from ...script import Script, parse_sentence_texts
from ...script.limits import duration_text, max_duration_in_force, over_duration_message
from ...timing.timeline import BookmarkTiming, PhonemeTiming, SentenceTiming, Timeline, WordTiming
from .language import unpack_language
from .prosody import parse_symbols
from .syntax import AudioSpecificConfig, TtsSentence, read_audio_specific_config, read_tts_sentence

__all__ = ["PROSODY_ENGINE", "DecodedTtsi", "TtsiDecoder", "decode_ttsi"]

PROSODY_ENGINE = {"name": "ttsi-prosody"}
"""The ``engine`` of a timeline rebuilt from transmitted prosody."""


@dataclass(frozen=True)
class DecodedTtsi:
    config: AudioSpecificConfig
    language: str
    sentences: tuple[tuple[TtsSentence, ...], ...]  # the access units of each script sentence
    script: Script
    timeline: Timeline | None  # only from mpeg4fa 0.1's prosody coding (bookmark times in it): else None
    notes: tuple[str, ...] = ()  # what a decoder should say (a Language_Code it does not know)

    def prosody_phonemes(self) -> tuple[PhonemeTiming, ...] | None:
        """The phonemes the prosody sends (symbol, and the start and duration that Dur_each_Phoneme gives, from
        the stream's start; a silence sentence one pause), or None without prosody durations.  They carry no
        bookmark time: mpeg4fa's VTTS path times bookmarks from the timeline stream or its own TTS.

        Raises:
            InputError: malformed Phoneme_Symbols.
        """
        if not self.config.tts_sequence.prosody_enable:
            return None
        out: list[PhonemeTiming] = []
        clock = 0
        for k, parts in enumerate(self.sentences):
            if parts[0].silence:
                pause = sum(p.silence_duration for p in parts)
                out.append(PhonemeTiming("", clock, pause))
                clock += pause
                continue
            for part in parts:
                if not part.dur_enable:
                    return None
                where = f"{self.script.source} sentence {k}"
                symbols = parse_symbols(part.phoneme_symbols, len(part.phonemes), where, ["TTS_Sentence", "prosody"])
                for symbol, p in zip(symbols.symbols, part.phonemes):
                    out.append(PhonemeTiming(symbol, clock, p.duration or 0))
                    clock += p.duration or 0
        return tuple(out)

    @property
    def lip_shapes(self) -> tuple[tuple[tuple[int, int], ...], ...]:
        """Per sentence the (position ms, viseme) pairs sent, if Lip_Shape_Enable."""
        return tuple(tuple(shape for au in parts for shape in au.lip_shapes) for parts in self.sentences)


class TtsiDecoder:
    """Incremental decoding: feed access units; :meth:`finish` gives the :class:`DecodedTtsi`."""

    def __init__(self, config: bytes, source: str = "<ttsi>") -> None:
        self.source = source
        self.config = read_audio_specific_config(config, f"{source} (decoder configuration)")
        self.sequence = self.config.tts_sequence
        language = unpack_language(self.sequence.language_code)
        self.notes: list[str] = []
        if language is None:  # every 18-bit value is legal: one mpeg4fa cannot read names no language
            self.notes.append(
                f"Language_Code 0x{self.sequence.language_code:05X} is not a packing mpeg4fa knows (three 6-bit "
                "letters a-z, spec_notes.md): language undetermined, the default voice used (--voice chooses one)"
            )
        self.language = language or "und"
        self.groups: list[list[TtsSentence]] = []
        self.count = 0
        self.nbytes = len(config)  # the stream's size: the converter's frame budget for its timeline

    def push(self, payload: bytes) -> None:
        self.nbytes += len(payload)
        where = f"{self.source} access unit {self.count}"
        sentence = read_tts_sentence(payload, self.sequence, where)
        if self.groups and self.groups[-1][0].tts_sentence_id == sentence.tts_sentence_id:
            if self.groups[-1][0].silence != sentence.silence:
                raise InputError(
                    "a sentence continues with a different kind (silence / text)",
                    source=where,
                    path=["TTS_Sentence", "Silence"],
                )
            self.groups[-1].append(sentence)
        else:
            if self.groups:
                expected = (self.groups[-1][0].tts_sentence_id + 1) % 1024
                if sentence.tts_sentence_id != expected:
                    raise InputError(
                        f"TTS_Sentence_ID {sentence.tts_sentence_id} follows "
                        f"{self.groups[-1][0].tts_sentence_id}: a sentence is missing or out of order",
                        source=where,
                        path=["TTS_Sentence", "TTS_Sentence_ID"],
                    )
            self.groups.append([sentence])
        self.count += 1

    def finish(self) -> DecodedTtsi:
        items: list[str | int] = []
        for k, parts in enumerate(self.groups):
            if parts[0].silence:
                total = sum(p.silence_duration for p in parts)
                if total == 0:
                    raise InputError(
                        f"sentence {k} is a silence of 0 ms",
                        source=self.source,
                        path=["TTS_Sentence", "Silence_Duration"],
                    )
                items.append(total)
                continue
            raw = b"".join(p.text for p in parts)
            try:
                items.append(raw.decode("utf-8"))
            except UnicodeDecodeError as e:
                raise InputError(
                    f"TTS_Text of sentence {k} is not UTF-8 (byte {e.start} of its text)",
                    source=self.source,
                    path=["TTS_Sentence", "TTS_Text"],
                ) from None
        try:
            script = parse_sentence_texts(items, self.source)
        except ScriptError as e:
            raise InputError(f"TTS_Text: {e}", source=self.source, path=["TTS_Sentence", "TTS_Text"]) from None
        timeline = self._timeline(script) if self.sequence.prosody_enable else None
        groups = tuple(tuple(g) for g in self.groups)
        return DecodedTtsi(self.config, self.language, groups, script, timeline, tuple(self.notes))

    def _timeline(self, script: Script) -> Timeline | None:
        """The exact timeline of mpeg4fa 0.1's prosody coding (bookmark and word times in Phoneme_Symbols), or
        None: the standard coding carries phoneme symbols and durations only, no bookmark times."""
        if any(not p.dur_enable for parts in self.groups for p in parts if not p.silence):
            return None
        parsed = [
            [
                parse_symbols(
                    p.phoneme_symbols, len(p.phonemes), f"{self.source} sentence {k}", ["TTS_Sentence", "prosody"]
                )
                for p in parts
                if not p.silence
            ]
            for k, parts in enumerate(self.groups)
        ]
        coded = [part.legacy for parts in parsed for part in parts]
        if not coded or not all(coded):
            return None
        self.notes.append(
            "the TTSI prosody is in mpeg4fa 0.1's coding (bookmark and word times in Phoneme_Symbols): its "
            "timeline is used as transmitted"
        )
        phonemes: list[PhonemeTiming] = []
        words: list[WordTiming] = []
        bookmarks: list[BookmarkTiming] = []
        sentences: list[SentenceTiming] = []
        clock = 0
        cap = max_duration_in_force()  # --max-duration: the speech and pauses a stream may make
        for k, (parts, sentence) in enumerate(zip(self.groups, script.sentences)):
            start = clock
            if sentence.pause_ms is not None:
                phonemes.append(PhonemeTiming("", clock, sentence.pause_ms))
                clock += sentence.pause_ms
                sentences.append(SentenceTiming(k, start, clock))
                continue
            marks: list[int] = []
            spans: list[tuple[int, int]] = []
            for part, prosody in zip(parts, parsed[k]):
                for symbol, p in zip(prosody.symbols, part.phonemes):
                    phonemes.append(PhonemeTiming(symbol, clock, p.duration or 0))
                    clock += p.duration or 0
                if clock > cap:  # the prosody's durations, as the silence sentences, count against the cap
                    raise InputError(
                        over_duration_message(
                            f"the prosody's durations reach {duration_text(clock)} at sentence {k}", cap
                        ),
                        source=self.source,
                        path=["TTS_Sentence", "prosody", "Dur_each_Phoneme"],
                    )
                marks += prosody.bookmarks_ms
                spans += prosody.words_ms
            if len(marks) != len(sentence.bookmarks):
                raise InputError(
                    f"sentence {k} has {len(sentence.bookmarks)} bookmark(s) but its prosody times {len(marks)}",
                    source=self.source,
                    path=["TTS_Sentence", "prosody"],
                )
            if spans and len(spans) != len(sentence.words):
                raise InputError(
                    f"sentence {k} has {len(sentence.words)} word(s) but its prosody times {len(spans)}",
                    source=self.source,
                    path=["TTS_Sentence", "prosody"],
                )
            length = clock - start
            if any(t > length for t in marks) or any(b > length for _, b in spans):
                raise InputError(
                    f"sentence {k}: a bookmark or word time is past its {length} ms",
                    source=self.source,
                    path=["TTS_Sentence", "prosody"],
                )
            bookmarks += [BookmarkTiming(b.index, start + t) for b, t in zip(sentence.bookmarks, marks)]
            words += [WordTiming(w.text, start + a, start + b) for w, (a, b) in zip(sentence.words, spans)]
            sentences.append(SentenceTiming(k, start, clock))
        return Timeline(
            clock,
            tuple(phonemes),
            tuple(words),
            tuple(bookmarks),
            tuple(sentences),
            dict(PROSODY_ENGINE),
            self.source,
            self.nbytes,
        )


def decode_ttsi(config: bytes, payloads: Iterable[bytes], source: str = "<ttsi>") -> DecodedTtsi:
    """Decode a whole TTSI stream (decoder configuration + access unit payloads in order).

    Raises:
        InputError: malformed configuration or access units, a missing sentence, text that is not UTF-8 or
            not a valid script sentence, prosody that does not fit its sentence.
    """
    decoder = TtsiDecoder(config, source)
    for payload in payloads:
        decoder.push(payload)
    return decoder.finish()
