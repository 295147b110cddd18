"""espeak-ng synthesis with the real engine: timing rules, bookmarks, escaping, languages."""

from __future__ import annotations

import io
import itertools
import wave
from collections.abc import Callable

import pytest

from mpeg4fa.errors import SpeechError, UsageError
from mpeg4fa.script import Script, parse_script, parse_sentence_texts
from mpeg4fa.speech import Synthesis, engine_info, list_voices, synthesize
from mpeg4fa.timing import Timeline, timeline_from_json, timeline_to_json

MAIN = (
    "<FAP 2 1 40 500>Hello world, <FAP 31 100 300>this is a te<FAP 32 50 200>st.<FAP 2 1 0 400>\n"
    "<FAP 33 20 100>Second sentence here! Is it <FAP 34 10 100><FAP 35 10 100>working?\n"
    "Yes, it works.<FAP 36 5 100>"
)


@pytest.fixture(scope="module")
def main_script() -> Script:
    return parse_script(MAIN)


@pytest.fixture(scope="module")
def spoken(main_script: Script) -> Synthesis:
    return synthesize(main_script)


def wav_info(data: bytes) -> tuple[int, int]:
    with wave.open(io.BytesIO(data), "rb") as w:
        assert (w.getnchannels(), w.getsampwidth()) == (1, 2)
        return w.getnframes(), w.getframerate()


def test_same_script_twice_in_one_process_is_byte_identical(main_script: Script, spoken: Synthesis) -> None:
    again = synthesize(main_script)
    assert timeline_to_json(again.timeline) == timeline_to_json(spoken.timeline)
    assert again.wav() == spoken.wav()


def test_timeline_duration_is_the_wav_duration(spoken: Synthesis) -> None:
    frames, rate = wav_info(spoken.wav())
    assert rate == spoken.sample_rate == 22050
    assert frames == spoken.samples > 0
    assert spoken.timeline.duration_ms == frames * 1000 // rate
    assert spoken.timeline.sentences[-1].end_ms == spoken.timeline.duration_ms


def test_phonemes_tile_the_timeline(spoken: Synthesis) -> None:
    phonemes = spoken.timeline.phonemes
    assert phonemes[0].start_ms == 0
    for before, after in itertools.pairwise(phonemes):
        assert after.start_ms == before.end_ms
    assert phonemes[-1].end_ms == spoken.timeline.duration_ms
    for p in phonemes:
        assert p.mnemonic
        # A pause is explicit: IPA "" and a pause mnemonic (_ _: ...); nothing else has an empty symbol.
        assert (p.symbol == "") == p.mnemonic.startswith("_"), p
        assert not p.symbol.startswith("(")
    assert {"h", "ə", "l", "ˈoʊ"} <= {p.symbol for p in phonemes}  # "Hello", IPA with stress marks kept
    assert any(p.mnemonic == "'oU" for p in phonemes)


def test_sentences_follow_each_other_on_one_clock(main_script: Script, spoken: Synthesis) -> None:
    sentences = spoken.timeline.sentences
    assert [s.index for s in sentences] == list(range(len(main_script.sentences))) == [0, 1, 2, 3]
    assert sentences[0].start_ms == 0
    for before, after in itertools.pairwise(sentences):
        assert after.start_ms == before.end_ms > before.start_ms


def test_words_are_the_script_words_in_order(main_script: Script, spoken: Synthesis) -> None:
    words = spoken.timeline.words
    assert [w.text for w in words] == [w.text for w in main_script.words]
    for before, after in itertools.pairwise(words):
        assert before.start_ms < before.end_ms <= after.start_ms


def test_every_bookmark_gets_a_time_at_a_word_boundary(main_script: Script, spoken: Synthesis) -> None:
    timeline = spoken.timeline
    marks = main_script.bookmarks
    assert [b.index for b in timeline.bookmarks] == [b.index for b in marks] == list(range(8))
    times = [b.time_ms for b in timeline.bookmarks]
    assert all(t is not None for t in times)
    assert times == sorted(times)  # type: ignore[type-var]
    sentence_words = {s.index: [w.index for w in s.words] for s in main_script.sentences}
    for b, t in zip(marks, times):
        if b.word is None:
            # The sentence's speech end: where its last word ends.
            assert t == timeline.words[sentence_words[b.sentence][-1]].end_ms
        else:
            assert t == timeline.words[b.word].start_ms
    assert spoken.unreported_bookmarks == ()


def test_sentence_initial_and_final_bookmarks_are_kept(main_script: Script, spoken: Synthesis) -> None:
    timeline = spoken.timeline
    by_sentence = {s.index: s for s in timeline.sentences}
    first_in = {s.index: s.bookmarks[0] for s in main_script.sentences if s.bookmarks}
    # Bookmarks 0 and 4 open sentences 0 and 1 (bookmark 4 stands in the gap before sentence 1).
    for index, sentence in ((0, 0), (4, 1)):
        assert first_in[sentence].index == index
        assert timeline.bookmark_time(index) == by_sentence[sentence].start_ms
    # Bookmarks 3 and 7 close sentences 0 and 3: at the speech end, before the sentence's final pause.
    for index, sentence in ((3, 0), (7, 3)):
        t = timeline.bookmark_time(index)
        assert t is not None and by_sentence[sentence].start_ms < t < by_sentence[sentence].end_ms


def test_inside_word_bookmark_snaps_without_changing_speech(main_script: Script, spoken: Synthesis) -> None:
    inside = [b for b in main_script.bookmarks if b.inside_word]
    assert [b.index for b in inside] == [2]
    word = main_script.words[inside[0].word or 0]
    assert word.text == "test"
    assert spoken.timeline.bookmark_time(2) == spoken.timeline.words[word.index].start_ms
    # A mark inside the word would split it ("te" + "st"); snapped to the boundary, marks do not touch
    # the audio at all: the script without any bookmark sounds exactly the same.
    plain = synthesize(parse_script(main_script.text))
    assert plain.pcm == spoken.pcm


HOSTILE = [
    ('Say \\<audio src="secret.wav"/> now.', ["audio", "src", "secret", "wav"]),
    ('Say \\<voice name="x"> now.', ["voice", "name", "x"]),
    ("Say &amp; now.", ["amp"]),
    ('Say \\<mark name="b0"/> now.', ["mark", "name", "b0"]),
    ('Say \\<mark name="b7"/> \\<break time="5s"/> now.', ["mark", "name", "b7", "break", "time", "5s"]),
]


@pytest.mark.parametrize("text, words", HOSTILE)
def test_markup_in_the_text_is_spoken_never_interpreted(text: str, words: list[str]) -> None:
    script = parse_script(f"<FAP 3 10 100>{text}<FAP 4 10 100>")
    result = synthesize(script)  # a foreign mark or an audio event would be a SpeechError
    timeline = result.timeline
    assert [w.text for w in timeline.words] == ["Say", *words, "now"]
    for w in timeline.words:
        assert w.end_ms > w.start_ms, f"{w.text!r} was not spoken"
    assert [b.index for b in timeline.bookmarks] == [0, 1]
    assert timeline.bookmark_time(0) == 0
    assert result.unreported_bookmarks == ()
    # No break, voice change or audio: the same words as plain text sound the same.
    same = synthesize(parse_script(" ".join(w.text for w in timeline.words) + "."))
    assert abs(same.timeline.duration_ms - timeline.duration_ms) < 3000


LANGUAGES = {
    "en-us": "The quick brown fox <FAP 3 10 100>jumps over the lazy dog.",
    "de": "Zwölf Boxkämpfer jagen <FAP 3 10 100>Viktor quer über den großen Sylter Deich.",
    "fr": "Portez ce vieux whisky <FAP 3 10 100>au juge blond qui fume.",
    "es": "El veloz murciélago hindú <FAP 3 10 100>comía feliz cardillo y kiwi.",
}


@pytest.mark.parametrize("voice", sorted(LANGUAGES))
def test_languages_give_phonemes_words_and_bookmarks(voice: str) -> None:
    script = parse_script(LANGUAGES[voice])
    result = synthesize(script, voice=voice)
    timeline = result.timeline
    assert timeline.engine["voice"] == voice
    sounds = [p for p in timeline.phonemes if p.symbol]
    assert len(sounds) >= 2 * len(script.words)
    assert all(p.mnemonic for p in timeline.phonemes)
    assert [w.text for w in timeline.words] == [w.text for w in script.words]
    assert all(w.end_ms > w.start_ms for w in timeline.words)
    word = script.bookmarks[0].word
    assert word is not None and timeline.bookmark_time(0) == timeline.words[word].start_ms > 0
    assert timeline.duration_ms == result.samples * 1000 // result.sample_rate


def test_long_sentences_and_odd_tokens_keep_every_word() -> None:
    # Text positions far into one sentence, and tokens that are no script words ("&"), one script word
    # spoken as several ("1,000.5"), a quote kept raw ("it's").
    text = " ".join(["Tom & Jerry paid 1,000.5 dollars, it's true, for R&D in Zürich"] * 40) + "."
    script = parse_script(text)
    assert len(script.text) > 2500 and len(script.sentences) == 1
    result = synthesize(script)
    words = result.timeline.words
    assert len(words) == len(script.words)
    for before, after in itertools.pairwise(words):
        assert before.start_ms < before.end_ms <= after.start_ms, (before, after)


def test_language_switch_markers_are_not_phonemes() -> None:
    # French espeak-ng says "weekend" in English and reports (en) ... (fr) around it.
    result = synthesize(parse_script("Le weekend, je regarde un film."), voice="fr")
    mnemonics = [p.mnemonic or "" for p in result.timeline.phonemes]
    assert "w" in mnemonics
    assert not any(m.startswith("(") for m in mnemonics)


def test_the_engine_is_recorded_in_the_timeline(spoken: Synthesis) -> None:
    info = engine_info()
    assert info.name == "espeak-ng" and info.version.startswith("1.52")
    assert dict(spoken.timeline.engine) == {
        "name": "espeak-ng",
        "version": info.version,
        "voice": "en-us",
        "rate": "175",
        "pitch": "50",
        "sample_rate": "22050",
        "espeakng_loader": info.loader_version,
    }


def test_rate_and_pitch_change_the_speech(main_script: Script, spoken: Synthesis) -> None:
    fast = synthesize(main_script, rate=300, pitch=70)
    assert fast.timeline.engine["rate"] == "300" and fast.timeline.engine["pitch"] == "70"
    assert fast.timeline.duration_ms < spoken.timeline.duration_ms * 0.8


def test_voices_are_listed() -> None:
    voices = list_voices()
    names = {v.name for v in voices}
    assert {"en-us", "de", "fr", "es", "+f3"} <= names
    en = next(v for v in voices if v.name == "en-us")
    assert "en-us" in en.languages and en.gender in ("male", "female", "unspecified") and not en.variant
    assert next(v for v in voices if v.name == "+f3").gender == "female"


def test_a_variant_voice_is_deterministic_too() -> None:
    script = parse_script("Breathy words, twice.")
    first, second = synthesize(script, voice="en-us+f3"), synthesize(script, voice="en-us+f3")
    assert first.pcm == second.pcm


def test_bad_options_are_usage_errors(main_script: Script) -> None:
    with pytest.raises(UsageError, match="no voice 'xx-nope'"):
        synthesize(main_script, voice="xx-nope")
    for options in ({"rate": 10}, {"pitch": 101}, {"voice": ""}, {"voice": "a\nb"}, {"timeout_s": 0}, {"workers": 0}):
        with pytest.raises(UsageError):
            synthesize(main_script, **options)


def test_scripts_without_speech() -> None:
    empty = synthesize(parse_script(""))
    assert empty.timeline == Timeline(0, engine=empty.timeline.engine) and empty.pcm == b""
    marks_only = synthesize(parse_script("<FAP 3 10 100><FAP 4 10 100>"))
    assert [(b.index, b.time_ms) for b in marks_only.timeline.bookmarks] == [(0, 0), (1, 0)]
    assert marks_only.timeline.duration_ms == 0


def test_a_sentence_sounds_the_same_alone(main_script: Script, spoken: Synthesis) -> None:
    # The decoder re-synthesises sentence by sentence: sentence 2 alone must give the same samples.
    sentence = main_script.sentences[2]
    alone = synthesize(parse_sentence_texts([sentence.marked_text()]))
    start = 2 * sum(spoken.sentence_samples[:2])
    assert len(alone.pcm) == 2 * spoken.sentence_samples[2]
    assert spoken.pcm[start : start + len(alone.pcm)] == alone.pcm
    span = spoken.timeline.sentences[2]
    assert [p.symbol for p in alone.timeline.phonemes if p.symbol] == [
        p.symbol for p in spoken.timeline.phonemes if p.symbol and span.start_ms <= p.start_ms < span.end_ms
    ]


def test_timeline_json_round_trip(spoken: Synthesis) -> None:
    text = timeline_to_json(spoken.timeline)
    back = timeline_from_json(text)
    assert back == spoken.timeline
    assert timeline_to_json(back) == text


def test_progress_reports_each_sentence_in_order(main_script: Script) -> None:
    seen: list[tuple[int, int]] = []
    synthesize(main_script, progress=lambda done, total: seen.append((done, total)))
    assert seen == [(k, 4) for k in range(1, 5)]


def test_an_interrupt_stops_cleanly(main_script: Script, leftover_processes: Callable[[set[int]], list[int]]) -> None:
    def stop(done: int, total: int) -> None:
        raise KeyboardInterrupt  # as Ctrl-C would, while the next sentences are being synthesised

    with pytest.raises(KeyboardInterrupt):
        synthesize(main_script, progress=stop)
    assert leftover_processes(set()) == []
    assert synthesize(parse_script("Still fine.")).samples > 0


def test_speech_error_is_an_mpeg4fa_error() -> None:
    from mpeg4fa.errors import Mpeg4faError

    assert issubclass(SpeechError, Mpeg4faError)


def test_pause_sentence_is_exact_silence() -> None:
    from mpeg4fa.script import parse_script as _parse
    from mpeg4fa.speech import synthesize as _synthesize

    syn = _synthesize(_parse("Hello there. <PAUSE 500> Again."))
    _one, pause, _two = syn.timeline.sentences
    assert pause.end_ms - pause.start_ms == 500
    assert [(p.symbol, p.duration_ms) for p in syn.timeline.phonemes if p.start_ms == pause.start_ms] == [("", 500)]
    first, count = pause.start_ms * syn.sample_rate // 1000, 500 * syn.sample_rate // 1000
    assert syn.pcm[2 * first : 2 * (first + count)] == bytes(2 * count)
    assert all(p.duration_ms > 0 for p in syn.timeline.phonemes)
