"""The SSML document of a sentence: escaping and mark placement (no engine needed)."""

from __future__ import annotations

import re

from mpeg4fa.script import parse_script
from mpeg4fa.speech import build_document, escape_text

_TAG = re.compile(r"<[^>]*>")


def documents(text: str) -> list[str]:
    script = parse_script(text)
    return [build_document(script, s).ssml for s in script.sentences]


def test_escape_only_what_xml_needs() -> None:
    assert escape_text("a & b < c > d \"e\" 'f'") == "a &amp; b &lt; c > d \"e\" 'f'"
    assert escape_text("&amp;") == "&amp;amp;"
    assert escape_text("x\x01y\x7fz\x85") == "x y z "  # U+0001 would start an espeak-ng embedded command


def test_hostile_text_is_never_markup() -> None:
    text = (
        'Say \\<audio src="secret.wav"/> and \\<voice name="x"> or &amp; or \\<mark name="b0"/> '
        'or \\<break time="3s"/> now.<FAP 3 10 100>'
    )
    (doc,) = documents(text)
    assert _TAG.findall(doc) == ["<speak>", '<mark name="b0"/>', "</speak>"]
    assert '&lt;audio src="secret.wav"/>' in doc
    assert "&amp;amp;" in doc


def test_marks_at_word_boundaries() -> None:
    script = parse_script(
        "<FAP 3 10 100>Hello wo<FAP 4 10 100>rld, <FAP 5 1 1><FAP 6 1 1>again.<FAP 7 1 1> <FAP 8 1 1>Next one."
    )
    first, second = (build_document(script, s) for s in script.sentences)
    assert first.ssml == (
        '<speak><mark name="b0"/>Hello <mark name="b1"/>world, <mark name="b2"/>'
        '<mark name="b3"/>again.<mark name="b4"/></speak>'
    )
    assert first.marks == (0, 1, 2, 3, 4)
    # A bookmark in the gap between sentences opens the next one, at its very start.
    assert second.ssml == '<speak><mark name="b5"/>Next one.</speak>'


def test_word_spans_and_whitespace() -> None:
    script = parse_script("  It's\n a\t\tR&D  <FAP 3 1 1>test.  ")
    (sentence,) = script.sentences
    doc = build_document(script, sentence)
    assert doc.ssml == '<speak>It\'s a R&amp;D <mark name="b0"/>test.</speak>'
    assert [doc.ssml[a:b] for a, b in doc.word_spans] == ["It's", "a", "R", "D", "test"]
    assert doc.spoken


def test_bookmarks_only() -> None:
    script = parse_script("<FAP 3 1 1>")
    (sentence,) = script.sentences
    doc = build_document(script, sentence)
    assert not doc.spoken
    assert doc.marks == (0,)
