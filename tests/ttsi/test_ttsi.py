"""TTSI: syntax round trips, splitting, exact prosody, the raw file, and hostile input."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.codecs.timeline import carried_view, decode_timeline, encode_timeline
from mpeg4fa.codecs.ttsi import TtsiOptions, decode_ttsi, encode_ttsi, pack_language, unpack_language
from mpeg4fa.codecs.ttsi.inspect import inspect_ttsi
from mpeg4fa.codecs.ttsi.rawfile import read_ttsi_file, write_ttsi_file
from mpeg4fa.codecs.ttsi.syntax import (
    AudioSpecificConfig,
    PhonemeProsody,
    TtsSentence,
    TtsSequence,
    read_audio_specific_config,
    read_tts_sentence,
    write_audio_specific_config,
    write_tts_sentence,
)
from mpeg4fa.errors import InputError, Mpeg4faError, UnsupportedError
from mpeg4fa.script import Script, parse_script
from mpeg4fa.timing import BookmarkTiming, PhonemeTiming, SentenceTiming, Timeline, WordTiming
from mpeg4fa.timing.sources import ProsodySource
from tests.hypothesis_profiles import examples


def test_config_matches_the_mediainfo_example_of_ttsi_md() -> None:
    # ttsi.md s1.1: 64 08 46 56 e0 00 = AOT 12, 16 kHz, mono, TTS_Sequence_ID 1, Language_Code 0x0656E
    asc = read_audio_specific_config(bytes.fromhex("640846 56e000"))
    assert (asc.audio_object_type, asc.sampling_frequency_index, asc.channel_configuration) == (12, 8, 1)
    assert asc.tts_sequence == TtsSequence(1, 0x0656E)
    assert write_audio_specific_config(asc) == bytes.fromhex("64084656e000")
    with pytest.raises(UnsupportedError, match="audioObjectType 2 is not TTSI"):
        read_audio_specific_config(bytes.fromhex("1208 0000 0000"))
    with pytest.raises(InputError, match="padding bits must be 0"):
        read_audio_specific_config(bytes.fromhex("64084656e001"))


def test_language_code_packing() -> None:
    assert pack_language("eng") == (5 << 12) | (14 << 6) | 7
    assert pack_language("de") == pack_language("deu")
    assert unpack_language(pack_language("fra")) == "fra"
    assert unpack_language(63 << 12) is None


_sequences = st.builds(TtsSequence, st.integers(0, 31), st.integers(0, (1 << 18) - 1), *([st.booleans()] * 7))


@st.composite
def _sentences(draw, seq: TtsSequence):  # type: ignore[no-untyped-def]
    if draw(st.booleans()):
        return TtsSentence(draw(st.integers(0, 1023)), silence=True, silence_duration=draw(st.integers(0, 4095)))
    s = TtsSentence(
        draw(st.integers(0, 1023)),
        text=draw(st.binary(max_size=60)),
        gender=draw(st.integers(0, 1)) if seq.gender_enable else None,
        age=draw(st.integers(0, 7)) if seq.age_enable else None,
        speech_rate=draw(st.integers(0, 15)) if (seq.speech_rate_enable and not seq.video_enable) else None,
    )
    if seq.prosody_enable:
        dur, f0, energy = draw(st.booleans()), draw(st.booleans()), draw(st.booleans())
        n = draw(st.integers(0, 6))
        phonemes = tuple(
            PhonemeProsody(
                draw(st.integers(0, 4095)) if dur else None,
                tuple(draw(st.lists(st.tuples(st.integers(0, 255), st.integers(0, 4095)), max_size=3))) if f0 else (),
                (draw(st.integers(0, 255)), 1, 2) if energy else None,
            )
            for _ in range(n)
        )
        s = replace(
            s,
            dur_enable=dur,
            f0_contour_enable=f0,
            energy_contour_enable=energy,
            phoneme_symbols=draw(st.binary(max_size=30)),
            phonemes=phonemes,
        )
    if seq.video_enable:
        s = replace(s, sentence_duration=draw(st.integers(0, 65535)), position_in_sentence=7, offset=1023)
    if seq.lip_shape_enable:
        s = replace(
            s, lip_shapes=tuple(draw(st.lists(st.tuples(st.integers(0, 65535), st.integers(0, 14)), max_size=4)))
        )
    return s


@settings(max_examples=examples(300), deadline=None)
@given(st.data())
def test_tts_sentence_round_trips_for_every_flag_combination(data) -> None:  # type: ignore[no-untyped-def]
    seq = data.draw(_sequences)
    sentence = data.draw(_sentences(seq))
    payload = write_tts_sentence(seq, sentence)
    assert read_tts_sentence(payload, seq) == sentence
    asc = AudioSpecificConfig(seq)
    assert read_audio_specific_config(write_audio_specific_config(asc)) == asc


def _timeline(script: Script, seed: int = 7) -> Timeline:
    """A tiling timeline: per word one 'a' phoneme and one 'm', a pause per sentence; bookmarks at words."""
    phonemes, words, sentences, t = [], [], [], 0
    for s in script.sentences:
        start = t
        if s.pause_ms is not None:
            phonemes.append(PhonemeTiming("", t, s.pause_ms))
            t += s.pause_ms
        else:
            for w in s.words:
                d = 40 + (w.index * seed) % 90
                phonemes += [PhonemeTiming("ˈa", t, d), PhonemeTiming("m", t + d, 30)]
                words.append(WordTiming(w.text, t, t + d + 30))
                t += d + 30
            phonemes.append(PhonemeTiming("", t, 100))
            t += 100
        sentences.append(SentenceTiming(s.index, start, t))
    marks = []
    for b in script.bookmarks:
        sentence = next(x for x in sentences if x.index == b.sentence)
        marks.append(BookmarkTiming(b.index, words[b.word].start_ms if b.word is not None else sentence.end_ms))
    return Timeline(t, tuple(phonemes), tuple(words), tuple(marks), tuple(sentences), {"name": "test", "voice": "de"})


_pieces = st.lists(
    st.one_of(
        st.text(alphabet="abcxyzéß", min_size=1, max_size=7),
        st.sampled_from([". ", "! ", "\\<", "<FAP 2 3 40 100>", "<FAP 31 -20 0>", "<PAUSE 700>", "<PAUSE 5000>"]),
    ),
    min_size=1,
    max_size=25,
)


def _structure(script: Script) -> list[tuple[str, int | None, list[tuple[str, int | None]]]]:
    return [(s.marked_text(), s.pause_ms, [(b.canonical(), b.word) for b in s.bookmarks]) for s in script.sentences]


@settings(max_examples=examples(150), deadline=None)
@given(_pieces, st.booleans(), st.booleans(), st.sampled_from([None, 0, 1]), st.sampled_from([None, 5]))
def test_scripts_round_trip_and_prosody_is_exact(
    pieces: list[str], prosody: bool, lips: bool, gender: int | None, rate: int | None
) -> None:
    script = parse_script(" ".join(pieces))
    timeline = _timeline(script)
    options = TtsiOptions(prosody=prosody, lip_shapes=lips, gender=gender, speech_rate=rate)
    stream = encode_ttsi(script, timeline, options)
    decoded = decode_ttsi(stream.config_bytes, [au.payload for au in stream.access_units])
    assert _structure(decoded.script) == _structure(script)
    assert decoded.language == "deu"
    assert decoded.timeline is None  # standard prosody has no bookmark times: no timeline of its own
    if prosody:
        assert decoded.prosody_phonemes() == timeline.transmitted().phonemes
    else:
        assert decoded.prosody_phonemes() is None
    assert [au.start_ms for au in stream.access_units] == sorted(au.start_ms for au in stream.access_units)
    assert sum(au.duration_ms for au in stream.access_units) == timeline.duration_ms


@settings(max_examples=examples(100), deadline=None)
@given(_pieces, st.integers(1, 50))
def test_the_timeline_stream_carries_the_timeline_exactly(pieces: list[str], seed: int) -> None:
    script = parse_script(" ".join(pieces))
    timeline = _timeline(script, seed)
    stream = encode_timeline(script, timeline)
    assert len(stream.access_units) == len(script.sentences)
    back = decode_timeline(stream.config_bytes, [au.payload for au in stream.access_units], script)
    assert back.phonemes == timeline.transmitted().phonemes
    assert (back.words, back.bookmarks, back.sentences) == (timeline.words, timeline.bookmarks, timeline.sentences)
    assert back.duration_ms == timeline.duration_ms


def test_long_sentences_split_and_join_again() -> None:
    words = [f"wörd{i}" + (f" <FAP 2 1 {i % 63} 10>" if i % 50 == 0 else "") for i in range(1400)]
    script = parse_script(" ".join(words) + ".")
    timeline = _timeline(script)
    stream = encode_ttsi(script, timeline, TtsiOptions(prosody=True))
    assert len(stream.access_units) >= 3  # > 4095 text bytes and > 1023 phonemes
    texts = []
    for au in stream.access_units:
        sentence = read_tts_sentence(au.payload, stream.config.tts_sequence)
        assert len(sentence.text) <= 4095 and len(sentence.phonemes) <= 1023
        assert sentence.tts_sentence_id == 0
        text = sentence.text.decode("utf-8")  # each part is whole UTF-8
        assert text.count("<") == text.count(">")  # never inside a bookmark
        texts.append(text)
    assert "".join(texts) == script.sentences[0].marked_text()
    decoded = decode_ttsi(stream.config_bytes, [au.payload for au in stream.access_units])
    assert decoded.prosody_phonemes() == timeline.transmitted().phonemes
    assert _structure(decoded.script) == _structure(script)
    carried = encode_timeline(script, timeline)
    assert len(carried.access_units) == 1  # a sentence is one timeline unit, however long
    back = decode_timeline(carried.config_bytes, [u.payload for u in carried.access_units], decoded.script)
    assert carried_view(back) == carried_view(timeline)


def test_prosody_source_and_the_real_engine(tmp_path: Path) -> None:
    from mpeg4fa.speech import synthesize

    script = parse_script("Hello <FAP 2 1 40 500>world. Ça va? <PAUSE 300><FAP 31 100 0>Yes!")
    synthesis = synthesize(script, voice="fr")
    stream = encode_ttsi(script, synthesis.timeline, TtsiOptions(prosody=True, lip_shapes=True))
    decoded = decode_ttsi(stream.config_bytes, [au.payload for au in stream.access_units])
    assert decoded.language == "fra"
    assert decoded.prosody_phonemes() == synthesis.timeline.transmitted().phonemes
    carried = encode_timeline(script, synthesis.timeline)
    back = decode_timeline(carried.config_bytes, [u.payload for u in carried.access_units], decoded.script)
    assert ProsodySource(back).timeline(decoded.script) == back  # every bookmark has its time
    assert carried_view(back) == carried_view(synthesis.timeline)
    assert all(0 <= v <= 14 for shapes in decoded.lip_shapes for _, v in shapes)
    assert sum(len(s) for s in decoded.lip_shapes) > 5
    with pytest.raises(InputError, match="carries no timeline"):
        ProsodySource(None).timeline(script)


def _stream_bytes() -> bytes:
    script = parse_script("Hi <FAP 2 1 40 500>there. <PAUSE 200> Again <FAP 48 100 10>now.")
    return write_ttsi_file(encode_ttsi(script, _timeline(script), TtsiOptions(lip_shapes=True, age=3)))


def test_raw_file_round_trip_and_inspect() -> None:
    data = _stream_bytes()
    raw = read_ttsi_file(data)
    decoded = decode_ttsi(raw.config, [au.payload for au in raw.access_units])
    assert [s.normalized_text for s in decoded.script.sentences] == ["Hi there.", "", "Again now."]
    elements = inspect_ttsi(data)
    names = [e.name for e in elements]
    assert names[:4] == ["magic", "version", "config_length", "audioObjectType"]
    text = next(e for e in elements if e.name == "TTS_Text")
    from mpeg4fa.bits import BitReader

    assert BitReader(data).peek_u(24, text.bit) == int.from_bytes(b"Hi ", "big")  # offsets are absolute
    assert "Lip_Shape" in names and "Age" in names and "Silence_Duration" in names


def test_every_truncation_and_bit_flip_raises_only_input_error() -> None:
    data = _stream_bytes()
    for cut in range(len(data)):
        try:
            raw = read_ttsi_file(data[:cut])
            decode_ttsi(raw.config, [au.payload for au in raw.access_units])
        except InputError:
            pass
    for bit in range(0, 8 * len(data), 3):
        flipped = bytearray(data)
        flipped[bit // 8] ^= 0x80 >> (bit % 8)
        try:
            raw = read_ttsi_file(bytes(flipped))
            decode_ttsi(raw.config, [au.payload for au in raw.access_units])
        except Mpeg4faError as e:
            assert isinstance(e, InputError)


@settings(max_examples=examples(300), deadline=None)
@given(st.binary(max_size=200))
def test_arbitrary_payloads_raise_only_input_error(payload: bytes) -> None:
    seq = TtsSequence(prosody_enable=True, lip_shape_enable=True, gender_enable=True)
    config = write_audio_specific_config(AudioSpecificConfig(seq))
    try:
        decode_ttsi(config, [payload])
    except InputError:
        pass


def test_untrusted_text_never_becomes_markup() -> None:
    seq = TtsSequence(language_code=pack_language("eng"))
    config = write_audio_specific_config(AudioSpecificConfig(seq))
    for evil in (
        b'<voice name="x">hi',
        b'<audio src="secret.wav"/>',
        b'<mark name="b0"/>',
        b"a\x01b",
        b"\xff\xfe",
        b"<FAP 1 1 1>",
    ):
        with pytest.raises(InputError):
            decode_ttsi(config, [write_tts_sentence(seq, TtsSentence(0, text=evil))])
    # escaped, the same characters are plain text
    ok = decode_ttsi(config, [write_tts_sentence(seq, TtsSentence(0, text=b'\\<audio src="secret.wav"/> &amp;'))])
    assert ok.script.text == '<audio src="secret.wav"/> &amp;' and ok.script.bookmarks == ()


def test_missing_sentence_and_bad_framing() -> None:
    seq = TtsSequence()
    config = write_audio_specific_config(AudioSpecificConfig(seq))
    aus = [write_tts_sentence(seq, TtsSentence(i, text=b"x.")) for i in (0, 2)]
    with pytest.raises(InputError, match="TTS_Sentence_ID 2 follows 0"):
        decode_ttsi(config, aus)
    data = _stream_bytes()
    with pytest.raises(InputError, match="magic"):
        read_ttsi_file(b"XXXX" + data[4:])
    grown = bytearray(data)
    grown[5:7] = (60000).to_bytes(2, "big")
    with pytest.raises(InputError, match="past the end"):
        read_ttsi_file(bytes(grown))


@pytest.mark.parametrize("code", [0x0656E, (1 << 18) - 1, 27 << 12])
def test_every_language_code_is_accepted_one_not_known_with_a_note(code: int) -> None:
    """Language_Code is 18 bits, uimsbf (ttsi.md s1.1): every value is legal. 0x0656E (ttsi.md's mediainfo
    example) is no packing of three 6-bit letters: decoded, language undetermined, with a note."""
    seq = TtsSequence(language_code=code)
    config = write_audio_specific_config(AudioSpecificConfig(seq))
    decoded = decode_ttsi(config, [write_tts_sentence(seq, TtsSentence(0, text=b"Hello there."))])
    assert decoded.language == "und" and decoded.script.text == "Hello there."
    (note,) = decoded.notes
    assert f"Language_Code 0x{code:05X} is not a packing mpeg4fa knows" in note and "--voice" in note
    known = TtsSequence(language_code=pack_language("deu"))
    config = write_audio_specific_config(AudioSpecificConfig(known))
    plain = decode_ttsi(config, [write_tts_sentence(known, TtsSentence(0, text=b"Hallo."))])
    assert plain.language == "deu" and plain.notes == ()
