"""TTSI encoder: a Script (and its timeline) to the decoder configuration and one TTS_Sentence per access unit.

- TTS_Text is the sentence's marked text (whitespace collapsed, bookmarks in canonical form), UTF-8.
- A sentence whose text exceeds Length_of_Text's 4095 bytes, or whose prosody exceeds Number_of_Phonemes
  (1023) or Phoneme_Symbols_Length (8191), is split over several access units with the same
  TTS_Sentence_ID; text splits at a space outside bookmarks where possible, never inside a bookmark, an
  escape or a UTF-8 sequence; the decoder concatenates the parts.
- ``<PAUSE T>`` sentences become silence sentences (Silence_Duration <= 4095 ms each, split likewise).
- By default only the verified syntax is written: text with bookmarks, no prosody.  With ``prosody`` every
  phoneme's IPA name and duration is sent (prosody.py; the fields after F0_Contour_Enable are UNVERIFIED).
  The exact timeline for the VTTS path travels in the timeline stream (``codecs/timeline``), not here.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

from ...errors import UsageError
from ...script import Script, Sentence
from ...timing.timeline import PhonemeTiming, Timeline
from .language import language_of_voice, pack_language
from .prosody import format_symbols, symbol_size
from .syntax import (
    MAX_LIP_SHAPES,
    MAX_PHONEME_DURATION,
    MAX_PHONEME_SYMBOL_BYTES,
    MAX_PHONEMES,
    MAX_SILENCE_DURATION,
    MAX_TEXT_BYTES,
    AudioSpecificConfig,
    PhonemeProsody,
    TtsSentence,
    TtsSequence,
    write_audio_specific_config,
    write_tts_sentence,
)

__all__ = [
    "TtsiAccessUnit",
    "TtsiOptions",
    "TtsiStream",
    "encode_ttsi",
    "encode_ttsi_sentence",
    "speech_rate_code",
    "speech_rate_wpm",
    "split_marked_text",
    "ttsi_config",
]


@dataclass(frozen=True)
class TtsiOptions:
    """Encoder options.

    Args:
        prosody: send each phoneme's symbol and duration (needs the timeline): the reconstructed prosody
            syntax (syntax.py), so off by default.
        lip_shapes: send the MPEG-4 viseme of each phoneme part with its position (needs the timeline).
        language: ISO 639 code; default from the timeline's voice ("en-us" -> "eng").
        gender, age, speech_rate: send these fields (Gender 0/1, Age 0..7, Speech_Rate code 0..15, see
            :func:`speech_rate_code`); None leaves them out.
        sample_rate_index: samplingFrequencyIndex (7 = 22050 Hz, espeak-ng's rate).
    """

    prosody: bool = False
    lip_shapes: bool = False
    language: str | None = None
    gender: int | None = None
    age: int | None = None
    speech_rate: int | None = None
    sequence_id: int = 0
    sample_rate_index: int = 7


@dataclass(frozen=True, slots=True)
class TtsiAccessUnit:
    payload: bytes
    start_ms: int
    duration_ms: int
    sentence: int  # index of the script sentence it carries (part of)


@dataclass(frozen=True)
class TtsiStream:
    config: AudioSpecificConfig
    config_bytes: bytes
    access_units: tuple[TtsiAccessUnit, ...]


def speech_rate_code(wpm: int) -> int:
    """Speech_Rate (4 bits; semantics unknown, ttsi.md s1.2): project mapping wpm = 100 + 25 x code."""
    return min(max(round((wpm - 100) / 25), 0), 15)


def speech_rate_wpm(code: int) -> int:
    """The inverse of :func:`speech_rate_code`, clamped to espeak-ng's 80..450 wpm (code 3 = 175)."""
    return min(100 + 25 * code, 450)


def _protected(text: str) -> list[bool]:
    """inside[i]: a split before character i would cut a bookmark tag or an escape."""
    inside = [False] * (len(text) + 1)
    i = 0
    while i < len(text):
        if text[i] == "\\" and i + 1 < len(text):
            inside[i + 1] = True
            i += 2
        elif text[i] == "<":
            end = text.find(">", i)
            end = len(text) - 1 if end < 0 else end
            for k in range(i + 1, end + 1):
                inside[k] = True
            i = end + 1
        else:
            i += 1
    return inside


def split_marked_text(text: str, limit: int = MAX_TEXT_BYTES) -> list[str]:
    """Parts of at most ``limit`` UTF-8 bytes whose concatenation is ``text``.

    A part ends after a space outside any tag where one fits, else at a character boundary outside tags.
    """
    sizes = [len(c.encode("utf-8")) for c in text]
    inside = _protected(text)
    parts: list[str] = []
    start = 0
    while start < len(text):
        total, end, best_space, best_any = 0, start, -1, -1
        while end < len(text) and total + sizes[end] <= limit:
            total += sizes[end]
            end += 1
            if not inside[end]:
                best_any = end
                if text[end - 1] == " ":
                    best_space = end
        if end == len(text):
            cut = end
        else:
            cut = best_space if best_space > start else best_any
            if cut <= start:
                raise UsageError(f"cannot split the sentence text into parts of {limit} bytes")
        parts.append(text[start:cut])
        start = cut
    return parts or [""]


def _lip_shapes(phonemes: Sequence[PhonemeTiming], start: int) -> list[tuple[int, int]]:
    from ...converter.visemes import phoneme_visemes  # the encoder's converter decides the visemes

    shapes = []
    for p in phonemes:
        visemes, _ = phoneme_visemes(p.symbol)
        for j, v in enumerate(visemes):
            if v >= 0:
                shapes.append((p.start_ms - start + j * p.duration_ms // len(visemes), v))
    return shapes


def _pack(
    sentence_id: int,
    text_parts: list[str],
    symbols: list[str],
    durations: list[int],
    shapes: list[tuple[int, int]],
    prosody: bool,
    fields: dict[str, int | None],
) -> list[TtsSentence]:
    """Distribute one sentence over as many TTS_Sentences as the field widths need."""
    out: list[TtsSentence] = []
    texts = list(text_parts)
    i_ph = i_ls = 0
    while True:
        text = texts.pop(0).encode("utf-8") if texts else b""
        part = TtsSentence(sentence_id, text=text, **fields)  # type: ignore[arg-type]
        if prosody:
            budget, take = MAX_PHONEME_SYMBOL_BYTES + 1, 0  # each symbol costs its bytes and one space
            while i_ph + take < len(symbols) and take < MAX_PHONEMES:
                cost = symbol_size(symbols[i_ph + take]) + 1
                if cost > budget:
                    break
                budget -= cost
                take += 1
            if take == 0 and i_ph < len(symbols):
                raise UsageError(f"a phoneme symbol of {symbol_size(symbols[i_ph])} bytes does not fit Phoneme_Symbols")
            part = TtsSentence(
                sentence_id,
                text=text,
                dur_enable=True,
                phoneme_symbols=format_symbols(symbols[i_ph : i_ph + take]),
                phonemes=tuple(PhonemeProsody(d) for d in durations[i_ph : i_ph + take]),
                **fields,  # type: ignore[arg-type]
            )
            i_ph += take
        if shapes:
            chunk_shapes = tuple(shapes[i_ls : i_ls + MAX_LIP_SHAPES])
            part = replace(part, lip_shapes=chunk_shapes)
            i_ls += len(chunk_shapes)
        out.append(part)
        if not texts and i_ph == len(symbols) and i_ls >= len(shapes):
            return out


def ttsi_config(options: TtsiOptions | None = None, voice: str = "") -> AudioSpecificConfig:
    """The decoder configuration (AudioSpecificConfig with TTS_Sequence, 14496-3 s1.6.2.1) for ``options``;
    the language, unless given, comes from the espeak-ng ``voice`` ("und" without one).  Nothing in it
    depends on the sentences, so a streaming encoder writes it before the first one."""
    options = options or TtsiOptions()
    language = options.language or (language_of_voice(voice) if voice else "und")
    seq = TtsSequence(
        tts_sequence_id=options.sequence_id,
        language_code=pack_language(language),
        gender_enable=options.gender is not None,
        age_enable=options.age is not None,
        speech_rate_enable=options.speech_rate is not None,
        prosody_enable=options.prosody,
        lip_shape_enable=options.lip_shapes,
    )
    return AudioSpecificConfig(seq, sampling_frequency_index=options.sample_rate_index)


def encode_ttsi_sentence(
    config: AudioSpecificConfig,
    sentence: Sentence,
    timing: tuple[int, int] | None = None,
    phonemes: Sequence[PhonemeTiming] = (),
    options: TtsiOptions | None = None,
) -> list[TtsiAccessUnit]:
    """The access units of one sentence (one TTS_Sentence each, ttsi.md s1.2): all a sentence needs is
    itself, its (start, end) in ms and, for prosody or lip shapes, its phonemes (those starting in it).

    ``sentence.index`` gives TTS_Sentence_ID (mod 1024); ``config`` is :func:`ttsi_config`'s, with the same
    ``options``.  :func:`encode_ttsi` is this for each sentence in turn.

    Raises:
        UsageError: prosody or lip shapes asked for without ``timing``, phonemes that do not tile the
            sentence (prosody), a phoneme longer than 4095 ms, a position past 65535 ms.
    """
    options = options or TtsiOptions()
    if (options.prosody or options.lip_shapes) and timing is None:
        raise UsageError("TTSI prosody and lip shapes need the timeline of the speech")
    fields: dict[str, int | None] = {"gender": options.gender, "age": options.age, "speech_rate": options.speech_rate}
    k = sentence.index
    sid = k % 1024
    start, end = timing if timing is not None else (0, 0)
    if sentence.pause_ms is not None:
        parts = _silence_parts(sid, sentence.pause_ms)
    else:
        parts = _text_parts(sid, sentence, list(phonemes), start, end, timing is not None, options, fields)
    return _timed(config.tts_sequence, parts, k, start, end - start)


def encode_ttsi(script: Script, timeline: Timeline | None = None, options: TtsiOptions | None = None) -> TtsiStream:
    """Encode a script as a TTSI stream.

    Raises:
        UsageError: prosody or lip shapes asked for without a timeline, a timeline that does not fit the
            script, a phoneme longer than 4095 ms, a position past 65535 ms.
    """
    options = options or TtsiOptions()
    if (options.prosody or options.lip_shapes) and timeline is None:
        raise UsageError("TTSI prosody and lip shapes need the timeline of the speech")
    asc = ttsi_config(options, timeline.engine.get("voice", "") if timeline else "")
    if timeline is not None and len(timeline.sentences) != len(script.sentences):
        raise UsageError(f"the timeline has {len(timeline.sentences)} sentence(s), the script {len(script.sentences)}")
    groups = timeline.phonemes_by_sentence() if timeline else [[] for _ in script.sentences]
    units: list[TtsiAccessUnit] = []
    for k, sentence in enumerate(script.sentences):
        timing = (timeline.sentences[k].start_ms, timeline.sentences[k].end_ms) if timeline else None
        units += encode_ttsi_sentence(asc, sentence, timing, groups[k], options)
    return TtsiStream(asc, write_audio_specific_config(asc), tuple(units))


def _silence_parts(sid: int, pause_ms: int) -> list[TtsSentence]:
    parts = []
    left = pause_ms
    while left > 0:
        chunk = min(left, MAX_SILENCE_DURATION)
        parts.append(TtsSentence(sid, silence=True, silence_duration=chunk))
        left -= chunk
    return parts


def _text_parts(
    sid: int,
    sentence: Sentence,
    phonemes: list[PhonemeTiming],
    start: int,
    end: int,
    timed: bool,
    options: TtsiOptions,
    fields: dict[str, int | None],
) -> list[TtsSentence]:
    text_parts = split_marked_text(sentence.marked_text())
    symbols, durations, shapes = [], [], []
    if options.prosody and timed:
        clock = start
        for p in phonemes:
            if p.start_ms != clock:
                raise UsageError(
                    f"sentence {sentence.index}: phonemes must tile the sentence for TTSI prosody "
                    f"(a phoneme starts at {p.start_ms} ms, expected {clock} ms)"
                )
            if p.duration_ms > MAX_PHONEME_DURATION:
                raise UsageError(
                    f"sentence {sentence.index}: a phoneme of {p.duration_ms} ms is longer than "
                    f"Dur_each_Phoneme's {MAX_PHONEME_DURATION} ms; encode without prosody"
                )
            symbols.append(p.symbol)
            durations.append(p.duration_ms)
            clock += p.duration_ms
        if clock != end:
            raise UsageError(f"sentence {sentence.index}: phonemes end at {clock} ms, the sentence at {end} ms")
    if options.lip_shapes and timed:
        shapes = _lip_shapes(phonemes, start)
        if any(pos > 0xFFFF for pos, _ in shapes):
            raise UsageError(f"sentence {sentence.index} is longer than Lip_Shape_in_Sentence's 65535 ms")
    return _pack(sid, text_parts, symbols, durations, shapes, options.prosody, fields)


def _timed(seq: TtsSequence, parts: list[TtsSentence], k: int, start: int, duration: int) -> list[TtsiAccessUnit]:
    """Access units of one sentence, one after the other from its start: every part but the last 1 ms, the
    last the rest of the sentence (0 ms each when the sentence is shorter than its parts).  So all of a
    long sentence's text is there at its start, when a receiver's TTS must speak it (spec_notes "TTSI
    carriage"), and the durations add up to the sentence's."""
    m = len(parts)
    short = duration < m
    out = []
    t = start
    for j, part in enumerate(parts):
        d = 0 if short else (1 if j < m - 1 else duration - (m - 1))
        out.append(TtsiAccessUnit(write_tts_sentence(seq, part), t, d, k))
        t += d
    return out
