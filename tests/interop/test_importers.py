"""Each importer on hand-written samples of its format: values, documented edge cases, typed errors."""

from __future__ import annotations

import pytest

from mpeg4fa.errors import InputError, UsageError
from mpeg4fa.interop.importers import ImportOptions, import_timing
from mpeg4fa.script import parse_script
from mpeg4fa.timing import BookmarkTiming, PhonemeTiming, timeline_from_json, timeline_to_json

from .support import hello_script, load


def _phones(result_phonemes: tuple[PhonemeTiming, ...]) -> list[tuple[str, int, int]]:
    return [(p.symbol, p.start_ms, p.duration_ms) for p in result_phonemes]


def _error(format: str, text: str, **kwargs: object) -> InputError:
    with pytest.raises(InputError) as info:
        import_timing(format, text, source="in.txt", **kwargs)  # type: ignore[arg-type]
    assert info.value.source == "in.txt"
    str(info.value)
    return info.value


# -- Polly ---------------------------------------------------------------------------------------------


def test_polly_sample_gives_visemes_words_sentences_and_bookmarks() -> None:
    result = load("polly", "hello.polly.marks", hello_script())
    t = result.timeline
    assert t.duration_ms == 1600 + 200  # last mark + the documented tail
    assert _phones(t.phonemes)[:3] == [("k", 6, 54), ("ɛ", 60, 70), ("t", 130, 60)]
    assert t.phonemes[-1] == PhonemeTiming("", 1600, 200, "sil")
    assert [p.mnemonic for p in t.phonemes][:4] == ["k", "E", "t", "o"]
    # words end at the next word or at the next silence viseme
    assert [(w.text, w.start_ms, w.end_ms) for w in t.words] == [
        ("Hello", 6, 330),
        ("big", 330, 520),
        ("world", 520, 860),
        ("Good", 1106, 1320),
        ("bye", 1320, 1600),
    ]
    assert [(s.index, s.start_ms, s.end_ms) for s in t.sentences] == [(0, 0, 1100), (1, 1100, 1800)]
    assert t.bookmarks == (BookmarkTiming(0, 330), BookmarkTiming(1, 1100))
    assert any("start times only" in n for n in result.notes)


def test_polly_audio_duration_ends_the_last_viseme() -> None:
    t = load("polly", "hello.polly.marks", duration_ms=2000).timeline
    assert t.duration_ms == 2000 and t.phonemes[-1].end_ms == 2000
    with pytest.raises(InputError, match="before the file's last time"):
        load("polly", "hello.polly.marks", duration_ms=1500)


def test_polly_json_array_form_and_the_timeline_round_trip() -> None:
    lines = '{"time":0,"type":"viseme","value":"p"}\n\n{"time":90,"type":"viseme","value":"a"}\r\n'
    as_array = "[" + ",".join(line for line in lines.split() if line) + "]"
    a = import_timing("polly", lines).timeline
    b = import_timing("polly", as_array).timeline
    assert a == b and _phones(a.phonemes) == [("p", 0, 90), ("ɑ", 90, 200)]
    assert timeline_from_json(timeline_to_json(a)) == a


def test_polly_marks_pairing_rules() -> None:
    script = parse_script("One <FAP 31 10 0>two <FAP 31 20 0>three <FAP 31 0 0>four.")
    marks = (
        '{"time":0,"type":"ssml","value":"intro"}\n{"time":100,"type":"ssml","value":"b0"}\n'
        '{"time":300,"type":"ssml","value":"b2"}\n'
    )
    result = import_timing("polly", marks, script=script)
    assert result.timeline.bookmarks == (BookmarkTiming(0, 100), BookmarkTiming(1, None), BookmarkTiming(2, 300))
    assert any("not named b<N> ignored: 'intro'" in n for n in result.notes)
    assert any("1 bookmark(s) without a mark" in n for n in result.notes)
    # without a script the names are taken as they are
    assert import_timing("polly", marks).timeline.bookmarks == (BookmarkTiming(0, 100), BookmarkTiming(2, 300))
    e = _error("polly", '{"time":5,"type":"ssml","value":"b3"}', script=script)
    assert (e.line, e.column) == (1, 33) and "script has 3 bookmark(s)" in e.message
    e = _error("polly", '{"time":5,"type":"ssml","value":"b0"}\n{"time":6,"type":"ssml","value":"b0"}')
    assert (e.line, e.column) == (2, 33) and "appears twice" in e.message
    e = _error("polly", '{"time":50,"type":"ssml","value":"b1"}\n{"time":60,"type":"ssml","value":"b0"}')
    assert (e.line, e.column) == (1, 9) and "comes before" in e.message  # b1 at 50 ms is earlier than b0 at 60 ms


def test_polly_unknown_letters_are_dropped_with_a_note() -> None:
    result = import_timing(
        "polly",
        '{"time":0,"type":"viseme","value":"p"}\n{"time":50,"type":"viseme","value":"Q"}\n'
        '{"time":100,"type":"viseme","value":"a"}',
    )
    assert _phones(result.timeline.phonemes) == [("p", 0, 100), ("ɑ", 100, 200)]
    assert any("'Q' x1" in n for n in result.notes)


@pytest.mark.parametrize(
    "line,column,text",
    [
        ('{"time":"6","type":"viseme","value":"p"}', 9, "expected a time in integer ms"),
        ('{"time":6.5,"type":"viseme","value":"p"}', 9, "expected a time in integer ms"),
        ('{"time":-1,"type":"viseme","value":"p"}', 9, "in 0.."),
        ('{"time":6,"type":"phoneme","value":"p"}', 18, "expected a speech-mark type"),
        ('{"time":6,"type":"viseme"}', 1, "missing key 'value'"),
        ('{"time":6,"type":"word","start":9,"end":3,"value":"x"}', 41, "expected end >= start"),
        ('{"time":6,"type":"word","start":true,"end":3,"value":"x"}', 33, "expected a text offset"),
        ("[1, 2]", 1, "expected a speech-mark object"),
        ('{"time":6,"time":7,"type":"viseme","value":"p"}', None, "duplicate key"),
        ('{"time":6,"type":"viseme","value":"p"', 38, "not JSON"),
        ('{"time":NaN,"type":"viseme","value":"p"}', 9, "not acceptable JSON"),
    ],
)
def test_polly_errors_point_at_the_line_and_value(line: str, column: int | None, text: str) -> None:
    e = _error("polly", '{"time":0,"type":"viseme","value":"sil"}\n' + line)
    assert e.line == 2 and e.column == column and text in e.message


def test_polly_times_must_not_go_back_per_type() -> None:
    e = _error("polly", '{"time":90,"type":"viseme","value":"p"}\n{"time":10,"type":"viseme","value":"a"}')
    assert e.line == 2 and "in time order" in e.message
    ok = import_timing("polly", '{"time":90,"type":"viseme","value":"p"}\n{"time":10,"type":"word","value":"a"}')
    assert ok.timeline.words[0].start_ms == 10


def test_polly_array_errors_name_the_json_path() -> None:
    e = _error("polly", '[{"time":0,"type":"viseme","value":"p"}, {"time":"x","type":"viseme","value":"p"}]')
    assert e.line is None and e.message.startswith("$[1].time: ")


def test_polly_sentence_count_mismatch_is_noted() -> None:
    result = import_timing("polly", '{"time":0,"type":"sentence","value":"a b"}', script=hello_script())
    assert result.timeline.sentences == () and any("sentence times left out" in n for n in result.notes)


# -- Azure ---------------------------------------------------------------------------------------------


def test_azure_sample_ticks_ids_and_bookmarks() -> None:
    result = load("azure", "hello.azure.json", hello_script())
    t = result.timeline
    assert _phones(t.phonemes)[:3] == [("", 50, 10), ("h", 60, 50), ("ɛ", 110, 70)]
    assert [p.mnemonic for p in t.phonemes][:3] == ["0", "12", "4"]
    assert t.bookmarks == (BookmarkTiming(0, 385), BookmarkTiming(1, 1100))  # 11000004 ticks rounds to 1100 ms
    assert t.duration_ms == 1600 + 200
    assert not any("Animation" in n for n in result.notes)  # an empty Animation is no payload


@pytest.mark.parametrize(
    "events",
    [
        '[{"AudioOffset": 5000, "VisemeId": 21}, {"AudioOffset": 1000000, "VisemeId": 2}]',
        '[{"audioOffset": 5000, "visemeId": 21}, {"audioOffset": 1000000, "visemeId": 2}]',
        '{"audio_offset": 5000, "viseme_id": 21, "type": "viseme"}\n{"audio_offset": 1000000, "viseme_id": 2}',
        (
            '[{"Type": "visemereceived", "AudioOffset": 5000, "VisemeId": 21}, '
            '{"event": "VisemeReceived", "AudioOffset": 1000000, "VisemeId": 2}]'
        ),
    ],
)
def test_azure_accepts_every_sdk_spelling(events: str) -> None:
    t = import_timing("azure", events, options=ImportOptions(duration_ms=150)).timeline
    assert _phones(t.phonemes) == [("p", 1, 99), ("ɑ", 100, 50)]  # 5000 ticks = 0.5 ms rounds half up to 1


def test_azure_notes_animation_and_other_events() -> None:
    events = (
        '[{"Type": "VisemeReceived", "AudioOffset": 0, "VisemeId": 0, "Animation": "{\\"FrameIndex\\":0}"},'
        ' {"Type": "WordBoundary", "AudioOffset": 10, "Text": "x"}]'
    )
    notes = import_timing("azure", events).notes
    assert any("1 Animation payload(s)" in n for n in notes) and any("WordBoundary x1" in n for n in notes)


@pytest.mark.parametrize(
    "events,path",
    [
        ('[{"AudioOffset": 0, "VisemeId": 22}]', "$[0].VisemeId"),
        ('[{"AudioOffset": -5, "VisemeId": 2}]', "$[0].AudioOffset"),
        ('[{"VisemeId": 2}]', "$[0]: missing key 'AudioOffset'"),
        ('[{"AudioOffset": 0}]', "$[0]: cannot tell the event type"),
        ('[{"Type": "BookmarkReached", "AudioOffset": 0, "Text": 7}]', "$[0].Text"),
        ('[{"AudioOffset": 9000, "VisemeId": 1}, {"AudioOffset": 10, "VisemeId": 2}]', "$[1].AudioOffset"),
        ("[3]", "$[0]: expected an event object"),
        ('[{"Type": 3, "AudioOffset": 0}]', "$[0].Type"),
    ],
)
def test_azure_errors_name_the_json_path(events: str, path: str) -> None:
    assert _error("azure", events).message.startswith(path)


# -- MBROLA --------------------------------------------------------------------------------------------


def test_mbrola_sample_comments_tabs_blank_lines_decimal_pitch() -> None:
    result = load("mbrola", "hello.pho", hello_script())
    t = result.timeline
    assert _phones(t.phonemes)[:5] == [("", 0, 60), ("h", 60, 55), ("ə", 115, 60), ("l", 175, 70), ("əʊ", 245, 140)]
    assert t.phonemes[-1] == PhonemeTiming("", 885, 200, "_") and t.duration_ms == 1085
    assert [p.mnemonic for p in t.phonemes if p.mnemonic == "3:"] == ["3:"]
    assert any("no words or marks" in n for n in result.notes)


def test_mbrola_decimal_durations_do_not_drift() -> None:
    t = import_timing("mbrola", "a 33.4\nb 33.3\nc 33.3\n").timeline
    assert _phones(t.phonemes) == [("a", 0, 33), ("b", 33, 34), ("c", 67, 33)] and t.duration_ms == 100


@pytest.mark.parametrize(
    "line,column,text",
    [
        ("a", 2, "expected a duration in ms"),
        ("a x", 3, "expected a duration in ms (a number >= 0)"),
        ("a -5", 3, "expected a duration"),
        ("a 50 10", 8, "expected a pitch value (Hz) after the position"),
        ("a 50 101 120", 6, "expected a position 0..100"),
        ("a\t50\t50\t0", 9, "expected a pitch in Hz"),
        ("a 50 50 1e3", 9, "expected a pitch in Hz"),
    ],
)
def test_mbrola_errors(line: str, column: int, text: str) -> None:
    e = _error("mbrola", "; header\n_ 10\n" + line)
    assert (e.line, e.column) == (3, column) and text in e.message


def test_mbrola_runs_of_carriage_returns_are_line_ends() -> None:
    """The numediart MBROLA voices' .pho files end lines with ``\r\r\r\r\r\n``: a line of CRs is blank."""
    crlf = import_timing("mbrola", "_ 50\r\r\r\r\r\na 40 50 120\r\r\n\r\r\r\r\nb 30\r\n").timeline
    assert crlf == import_timing("mbrola", "_ 50\na 40 50 120\n\nb 30\n").timeline


def test_mbrola_empty_and_unknown_symbols() -> None:
    assert "found none" in _error("mbrola", "; only a comment\n\n").message
    result = import_timing("mbrola", "a 10\nQ! 10\n")
    assert any("kept as they are: !" in n for n in result.notes)


# -- MaryTTS and Festival ------------------------------------------------------------------------------


def test_marytts_and_festival_samples_agree() -> None:
    mary = load("marytts", "hello.marytts.txt").timeline
    festival = load("festival", "hello.festival.segs").timeline
    assert [p.symbol for p in mary.phonemes] == ["", "h", "ə", "l", "əʊ", "b", "ɪ", "ɡ", "w", "ɚ", "l", "d", ""]
    assert [p.symbol for p in festival.phonemes][:5] == ["", "h", "ə", "l", "oʊ"]
    assert _phones(mary.phonemes)[:2] == _phones(festival.phonemes)[:2] == [("", 0, 60), ("h", 60, 55)]
    assert mary.duration_ms == festival.duration_ms == 1085


def test_label_files_without_header_and_with_other_phone_sets() -> None:
    t = import_timing("marytts", "0.1 125 p\n0.25 125 aa\n", options=ImportOptions(phone_set="arpabet")).timeline
    assert _phones(t.phonemes) == [("p", 0, 100), ("ɑ", 100, 150)]
    t = import_timing("festival", "#\n0.1 p ; extra fields\n0.2 a\n", options=ImportOptions(phone_set="ipa")).timeline
    assert _phones(t.phonemes) == [("p", 0, 100), ("a", 100, 100)]


def test_marytts_phantom_pause_note_and_drop() -> None:
    text = "#\n2.000 125 _\n2.100 125 h\n2.300 125 a\n2.400 125 _\n"
    result = import_timing("marytts", text)
    assert any("pause of 2000 ms" in n for n in result.notes)
    dropped = import_timing("marytts", text, options=ImportOptions(drop_pauses_over_ms=1000))
    assert _phones(dropped.timeline.phonemes) == [("h", 0, 100), ("a", 100, 200), ("", 300, 100)]
    assert dropped.timeline.duration_ms == 400 and any("dropped 1 pause(s)" in n for n in dropped.notes)


@pytest.mark.parametrize(
    "line,column,text",
    [
        ("0.1 125", None, None),  # two fields: end and label (no colour): accepted
        ("0.1 x p", 5, "expected a number (the label colour)"),
        ("x 125 p", 1, "expected an end time in seconds"),
        ("0.05 125 p", 1, "expected end times in order"),
        ("0.1 125 p q", 11, "2 or 3 fields"),
        ("0.1", 4, "2 or 3 fields"),
    ],
)
def test_label_file_errors(line: str, column: int | None, text: str | None) -> None:
    source = "#\n0.08 125 _\n" + line + "\n"
    if text is None:
        import_timing("marytts", source)
        return
    e = _error("marytts", source)
    assert (e.line, e.column) == (3, column) and text in e.message


# -- Rhubarb -------------------------------------------------------------------------------------------


def test_rhubarb_tsv_and_json_samples() -> None:
    tsv = load("rhubarb", "hello.rhubarb.tsv").timeline
    js = load("rhubarb", "hello.rhubarb.json").timeline
    assert [p.mnemonic for p in tsv.phonemes] == [p.mnemonic for p in js.phonemes]
    assert _phones(js.phonemes)[:3] == [("", 0, 60), ("s", 60, 120), ("ɛ", 180, 70)]
    assert js.duration_ms == 1100 and tsv.duration_ms == 890 + 200
    assert load("rhubarb", "hello.rhubarb.tsv", duration_ms=1100).timeline.phonemes == js.phonemes


def test_rhubarb_json_gap_and_metadata_optional() -> None:
    t = import_timing(
        "rhubarb", '{"mouthCues": [{"start": 0, "end": 0.1, "value": "A"}, {"start": 0.25, "end": 0.3, "value": "D"}]}'
    ).timeline
    assert _phones(t.phonemes) == [("p", 0, 100), ("ɑ", 250, 50)] and t.duration_ms == 300


@pytest.mark.parametrize(
    "doc,path",
    [
        ('{"mouthCues": [{"start": 0.2, "end": 0.1, "value": "A"}]}', "$.mouthCues[0].end"),
        ('{"mouthCues": [{"start": 0, "end": 0.1, "value": "Z"}]}', "$.mouthCues[0].value"),
        (
            '{"mouthCues": [{"start": 0, "end": 0.2, "value": "A"}, {"start": 0.1, "end": 0.3, "value": "B"}]}',
            "$.mouthCues[1].start",
        ),
        ('{"mouthCues": [{"start": "0", "end": 0.2, "value": "A"}]}', "$.mouthCues[0].start"),
        (
            '{"mouthCues": [{"start": 1e-999999999, "end": 1e99999, "value": "A"}]}',
            "not acceptable JSON: the number '1e-999999999': its exponent is out of range",
        ),
        (
            '{"metadata": {"duration": 0.1}, "mouthCues": [{"start": 0, "end": 0.2, "value": "A"}]}',
            "$.metadata.duration",
        ),
        ('{"metadata": [], "mouthCues": []}', "$.metadata"),
        ('{"mouthCues": {}}', "$.mouthCues"),
        ('{"cues": []}', "$: missing key 'mouthCues'"),
    ],
)
def test_rhubarb_json_errors(doc: str, path: str) -> None:
    assert _error("rhubarb", doc).message.startswith(path)


@pytest.mark.parametrize(
    "text,line,column,message",
    [
        ("0.00\tX\n0.10\tZ\n", 2, 6, "expected a mouth shape"),
        ("0.00\tX\n0.10\n", 2, 5, "2 fields"),
        ("0.00\tX\n-1\tA\n", 2, 1, "expected a start time"),
        ("0.20\tX\n0.10\tA\n", 2, 1, "in time order"),
        ("\n\n", 1, 1, "found none"),
    ],
)
def test_rhubarb_tsv_errors(text: str, line: int, column: int | None, message: str) -> None:
    e = _error("rhubarb", text)
    assert (e.line, e.column) == (line, column) and message in e.message


# -- common ----------------------------------------------------------------------------------------------


def test_bad_utf8_and_bad_options() -> None:
    with pytest.raises(InputError, match="expected UTF-8"):
        import_timing("polly", b'{"time":0}\xff')
    with pytest.raises(UsageError):
        import_timing("nope", "")
    with pytest.raises(UsageError):
        ImportOptions(tail_ms=-1)
    with pytest.raises(UsageError):
        ImportOptions(phone_set="klingon")


@pytest.mark.parametrize(
    "fmt,text",
    [
        ("festival", "#\n" + "9" * 100_000 + " 125 pau\n"),  # the crafted fuzzer's: a 99,763-character report
        ("mbrola", "a " + "x" * 100_000 + "\n"),
        ("marytts", "#\n0.1 125 " + "q" * 100_000 + "\n"),
    ],
)
def test_a_huge_token_is_cut_in_the_report(fmt: str, text: str) -> None:
    try:
        import_timing(fmt, text)
    except InputError as e:
        assert len(str(e)) < 2000, len(str(e))
