"""The script language: bookmarks, sentences, words, positions and error reports."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.cli import main
from mpeg4fa.errors import ScriptError
from mpeg4fa.script import Bookmark, parse_script, parse_script_bytes, parse_sentence_texts
from tests.hypothesis_profiles import examples


def test_both_expression_spellings_give_one_canonical_form() -> None:
    a = parse_script("Hello <FAP 2 1 40 500> world.").bookmarks[0]
    b = parse_script("Hello <FAP 2 (1) 40 500> world.").bookmarks[0]
    c = parse_script("Hello <fap  2 ( 1 )\t40 500 > world.").bookmarks[0]
    assert a == b == c
    assert (a.fap, a.expression, a.amplitude, a.transition_ms) == (2, 1, 40, 500)
    assert a.canonical() == "<FAP 2 1 40 500>"
    assert parse_script("x <FAP 31 -120 300> y").bookmarks[0].canonical() == "<FAP 31 -120 300>"


def test_positions_words_and_sentences() -> None:
    script = parse_script(
        "Hello <FAP 2 1 40 500> world, this is a test.<FAP 2 1 0 300>\nDr. Smith <FAP 48 1000 400>nods.  Fine!"
    )
    assert [s.normalized_text for s in script.sentences] == ["Hello world, this is a test.", "Dr. Smith nods.", "Fine!"]
    assert [w.text for w in script.words][:6] == ["Hello", "world", "this", "is", "a", "test"]
    b0, b1, b2 = script.bookmarks
    assert (b0.index, b0.sentence, b0.word, b0.offset, b0.line, b0.column) == (0, 0, 1, 6, 1, 7)
    assert (b1.index, b1.sentence, b1.word, b1.line, b1.column) == (1, 0, None, 1, 46)
    assert (b2.index, b2.sentence, b2.line, b2.column) == (2, 1, 2, 11)
    assert script.words[b2.word or 0].text == "nods"
    assert script.text.startswith("Hello  world,")


def test_bookmark_between_sentences_opens_the_next_one() -> None:
    script = parse_script("One. <FAP 2 6 50 200> Two.")
    assert script.bookmarks[0].sentence == 1
    assert script.bookmarks[0].word == 1
    end = parse_script("One.<FAP 2 6 50 200> Two.")
    assert end.bookmarks[0].sentence == 0 and end.bookmarks[0].word is None


def test_bookmark_inside_word_is_flagged() -> None:
    b = parse_script("Hel<FAP 3 100 0>lo there.").bookmarks[0]
    assert b.inside_word and b.word == 0


def test_blank_line_ends_a_sentence_and_bookmark_only_script() -> None:
    script = parse_script("no stop here\n\nnext one")
    assert [s.normalized_text for s in script.sentences] == ["no stop here", "next one"]
    only = parse_script("<FAP 2 1 63 100>")
    assert len(only.sentences) == 1 and only.sentences[0].words == () and len(only.bookmarks) == 1
    assert parse_script("").sentences == ()


def test_escapes() -> None:
    script = parse_script(r"a \<b> c \\ d <FAP 2 1 1 1>e.")
    assert script.text == r"a <b> c \ d e."
    assert script.canonical_text() == r"a \<b> c \\ d <FAP 2 1 1 1>e."
    assert parse_script(script.canonical_text()) == script


def test_marked_text_round_trips_through_the_parser() -> None:
    script = parse_script("  Hello\n <FAP 2 (1) 40 500>   world,\tthis <FAP 31 100 0>is.<FAP 2 1 0 10>")
    (sentence,) = script.sentences
    marked = sentence.marked_text()
    assert marked == "Hello <FAP 2 1 40 500> world, this <FAP 31 100 0>is.<FAP 2 1 0 10>"
    again = parse_script(marked).sentences[0]
    assert again.normalized_text == sentence.normalized_text
    assert [(b.canonical(), b.word) for b in again.bookmarks] == [(b.canonical(), b.word) for b in sentence.bookmarks]


def test_sentence_texts_keep_their_grouping() -> None:
    script = parse_sentence_texts(["One. Still one <FAP 2 1 9 9>.", "<FAP 3 10 0>Two"])
    assert len(script.sentences) == 2
    assert [b.sentence for b in script.bookmarks] == [0, 1]
    assert [b.index for b in script.bookmarks] == [0, 1]
    assert script.bookmarks[1].word == 3
    assert script.words[3].text == "Two"


def _errors(text: str) -> list[tuple[int, int, str]]:
    with pytest.raises(ScriptError) as info:
        parse_script(text, "s.txt")
    return [(d.line, d.column, d.message) for d in info.value.diagnostics]


def test_all_errors_are_reported_with_exact_positions() -> None:
    errors = _errors("ok <FAP 1 1 1> <voice x>\nline two <FAP 2 7 64 5> <FAP 3 -5 10> <FAP 70 1 1>")
    assert [(line, col) for line, col, _ in errors] == [(1, 9), (1, 16), (2, 17), (2, 19), (2, 32), (2, 44)]
    assert "FAP 1 (viseme) is driven by the speech" in errors[0][2]
    assert "unknown tag" in errors[1][2]
    assert "expression must be 1..6" in errors[2][2]
    assert "intensity must be 0..63, found 64" in errors[3][2]
    assert "open_jaw, unidirectional) amplitude must be 0..4320, found -5" in errors[4][2]
    assert "no FAP 70" in errors[5][2]


@pytest.mark.parametrize(
    "text,column,needle",
    [
        ("a <FAP 2 40 500> b", 8, "FAP 2 needs an expression"),
        ("a <FAP 31 (2) 40 500> b", 11, "only FAP 2 takes an expression"),
        ("a <FAP 31 (40) 500> b", 11, "only the expression s"),
        ("a <FAP 31 4.5 500> b", 11, "expected an integer, found '4.5'"),
        ("a <FAP 31 40> b", 3, "found 2 number(s)"),
        ("a <FAP 31 40 60001> b", 14, "transition time must be 0..60000 ms"),
        ("a <FAP 31 40 5\nb", 3, "unterminated tag"),
        ("a \x07 b", 3, "control character U+0007"),
        ("a <b> c", 3, "unknown tag '<b>'"),
    ],
)
def test_single_errors(text: str, column: int, needle: str) -> None:
    ((line, col, message),) = _errors(text)
    assert (line, col) == (1, column)
    assert needle in message


def test_error_report_has_excerpt_and_caret() -> None:
    with pytest.raises(ScriptError) as info:
        parse_script("first\nsay <FAP 2 9 1 1> it", "demo.txt")
    assert str(info.value) == (
        "demo.txt:2:12: expression must be 1..6 (1 joy .. 6 surprise), found 9\n"
        "    say <FAP 2 9 1 1> it\n"
        "               ^"
    )


def test_invalid_utf8_is_located() -> None:
    with pytest.raises(ScriptError) as info:
        parse_script_bytes(b"ok\nab\xffc", "bad.txt")
    d = info.value.diagnostics[0]
    assert (d.line, d.column) == (2, 3) and "invalid UTF-8 at byte 5" in d.message


_words = st.text(alphabet="abcdeéxyzß", min_size=1, max_size=6)
_bookmarks = st.one_of(
    st.builds(lambda s, a, t: Bookmark(2, a, t, s), st.integers(1, 6), st.integers(0, 63), st.integers(0, 60000)),
    st.builds(lambda a, t: Bookmark(31, a, t), st.integers(-1800, 1800), st.integers(0, 60000)),
)


@settings(max_examples=examples(150), deadline=None)
@given(st.lists(st.one_of(_words, _bookmarks, st.sampled_from([". ", "! ", ", ", "\n\n", "<", "\\"])), max_size=30))
def test_canonical_text_round_trips(pieces: list[object]) -> None:
    source = "".join(
        p.canonical() if isinstance(p, Bookmark) else (" " + str(p).replace("\\", "\\\\").replace("<", "\\<"))
        for p in pieces
    )
    script = parse_script(source)
    assert [b.canonical() for b in script.bookmarks] == [p.canonical() for p in pieces if isinstance(p, Bookmark)]
    again = parse_script(script.canonical_text())
    assert again == script
    for sentence in script.sentences:
        single = parse_sentence_texts([sentence.marked_text()])
        assert single.sentences[0].normalized_text == sentence.normalized_text
        assert [b.canonical() for b in single.bookmarks] == [b.canonical() for b in sentence.bookmarks]


def test_check_cli(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:  # type: ignore[no-untyped-def]
    good = tmp_path / "good.txt"
    good.write_text("Hello <FAP 2 1 40 500> world. Hel<FAP 3 100 0>lo.\n", encoding="utf-8")
    assert main(["check", str(good)]) == 0
    out = capsys.readouterr().out
    assert "2 sentence(s), 3 word(s), 2 bookmark(s)" in out
    assert "bookmark 0 <FAP 2 1 40 500> before word 1 'world'" in out
    assert "is inside the word 'Hello'" in out
    assert main(["check", "--json", str(good)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["sentences"][1]["bookmarks"][0]["inside_word"] is True
    bad = tmp_path / "bad.txt"
    bad.write_text("x <FAP 2 1 99 1> <FAP 99 1 1>\n", encoding="utf-8")
    assert main(["check", str(bad)]) == 1
    err = capsys.readouterr().err
    assert f"{bad}:1:12: expression intensity" in err and f"{bad}:1:23: no FAP 99" in err and "2 errors" in err
    assert main(["check", str(tmp_path / "missing.txt")]) == 1


def test_pause_sentences() -> None:
    script = parse_script("One. <FAP 2 1 3 4><PAUSE 500> Two <PAUSE 300>three.<PAUSE 200>")
    assert [(s.normalized_text, s.pause_ms) for s in script.sentences] == [
        ("One.", None),
        ("", 500),
        ("Two", None),
        ("", 300),
        ("three.", None),
        ("", 200),
    ]
    # a bookmark never lands in a pause: this one opens the next text sentence
    assert script.bookmarks[0].sentence == 2 and script.bookmarks[0].word == 1
    assert script.canonical_text() == "One. <PAUSE 500><FAP 2 1 3 4> Two <PAUSE 300>three.<PAUSE 200>"
    assert parse_script(script.canonical_text()) == script
    assert parse_sentence_texts(["One.", 500, "<FAP 2 1 3 4>Two"]).sentences[1].pause_ms == 500
    ((_, column, message),) = _errors("a <PAUSE 0> b")
    assert column == 10 and "pause must be 1..60000 ms" in message
