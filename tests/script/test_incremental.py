"""The incremental sentence reader against the batch parser, and the incremental script builder."""

from __future__ import annotations

import io
import itertools

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.errors import ScriptError
from mpeg4fa.script import ScriptBuilder, parse_script, parse_script_bytes, parse_sentence_texts
from mpeg4fa.script.incremental import SentenceReader, iter_sentences, read_sentences, read_sentences_binary
from mpeg4fa.script.parser import _source_offset
from tests.hypothesis_profiles import examples

TOKENS = st.sampled_from(
    [
        "Hello",
        "world",
        "a",
        "3.14",
        "it's",
        "Mr.",
        "e.g.",
        "Dr",
        ".",
        ". ",
        "!",
        "?",
        "...",
        "…",
        "。",
        '"',
        ")",
        "”",
        ",",
        " ",
        "  ",
        "\t",
        "\n",
        "\n\n",
        "\n \n",
        "\r\n",
        "\u00a0",
        "<FAP 3 100 200>",
        "<FAP 2 (1) 40 500>",
        "<fap 48 -120 0>",
        "<PAUSE 250>",
        "<pause 1>",
        "\\<",
        "\\\\",
        "\\",
        "x\\y",
        "_",
    ]
)
WORDS = st.sampled_from(["word ", "more ", "x", " ", "text, "])
BAD_TOKENS = st.sampled_from(["<FAP 1 0 0>", "<", "<FAP 3 1>", "<b>", "<PAUSE 0>", "\x01", "<FAP 3 1 1\n>"])


@st.composite
def scripts(draw: st.DrawFn, bad: bool = False) -> str:
    # words weigh more in long scripts, so that sentences are long too
    tokens = st.one_of(TOKENS, *[WORDS] * 6) if draw(st.booleans()) else TOKENS
    parts = draw(st.lists(tokens, max_size=draw(st.sampled_from((40, 150)))))
    if bad:
        for _ in range(draw(st.integers(1, 2))):
            parts.insert(draw(st.integers(0, len(parts))), draw(BAD_TOKENS))
    return "".join(parts)


@st.composite
def chunkings(draw: st.DrawFn, text: str) -> list[str]:
    cuts = sorted(draw(st.lists(st.integers(0, len(text)), max_size=12)))
    bounds = [0, *cuts, len(text)]
    return [text[a:b] for a, b in itertools.pairwise(bounds)]


def _read(chunks: list[str]) -> tuple[list[tuple[int, int]], SentenceReader]:
    """(source characters fed, sentence index) for every sentence the reader gives, and the reader."""
    reader = SentenceReader()
    fed = 0
    given = []
    for chunk in chunks:
        fed += len(chunk)
        given += [(fed, s.index) for s in reader.feed(chunk)]
    given += [(fed + 1, s.index) for s in reader.close()]  # fed + 1: at the end of input
    return given, reader


def _same_as_batch(text: str, chunks: list[str]) -> None:
    try:
        expected = parse_script(text)
    except ScriptError as e:
        with pytest.raises(ScriptError) as got:
            _read(chunks)
        assert str(got.value) == str(e) and got.value.diagnostics == e.diagnostics and got.value.count == e.count
        return
    given, reader = _read(chunks)
    assert reader.script() == expected
    assert [k for _, k in given] == list(range(len(expected.sentences)))


@given(st.data())
@settings(max_examples=examples(300), deadline=None)
def test_chunked_reading_gives_the_batch_sentences(data: st.DataObject) -> None:
    text = data.draw(scripts())
    _same_as_batch(text, data.draw(chunkings(text)))


@given(st.data())
@settings(max_examples=examples(150), deadline=None)
def test_errors_are_the_batch_errors(data: st.DataObject) -> None:
    text = data.draw(scripts(bad=True))
    _same_as_batch(text, data.draw(chunkings(text)))


@given(scripts())
@settings(max_examples=examples(200), deadline=None)
def test_a_sentence_is_given_when_the_next_sentence_starts(text: str) -> None:
    """Fed a character at a time, a text sentence comes out with the first word character of the next text
    sentence (the parser's own decision point, see the module docstring), a pause with the next text
    sentence's first word character, and nothing waits for the end of input when another sentence follows."""
    try:
        script = parse_script(text)
    except ScriptError:
        return
    given, _ = _read(list(text))
    when = {k: fed for fed, k in given}
    texts = [s for s in script.sentences if s.pause_ms is None]
    for s in script.sentences:
        following = [t for t in texts if t.index > s.index]
        if not following:
            assert when[s.index] == len(text) + 1 or s.pause_ms is not None or not s.words
            continue
        first_char = _source_offset(text, following[0].words[0].start) if following[0].words else len(text)
        assert when[s.index] == first_char + 1


@given(scripts(), st.data())
@settings(max_examples=examples(200), deadline=None)
def test_in_chunks_a_sentence_is_given_with_the_next_sentences_first_word(text: str, data: st.DataObject) -> None:
    """As above, fed in random chunks: a sentence is given with the chunk that brings the next text
    sentence's first word character, even when its own full stop came after the last word of a chunk
    ("there." in one chunk, "Tea. " in the next: a reader that forgot the "." waited for the end)."""
    try:
        script = parse_script(text)
    except ScriptError:
        return
    cuts = sorted(data.draw(st.sets(st.integers(1, max(len(text) - 1, 1)), max_size=8)))
    chunks = [text[a:b] for a, b in itertools.pairwise([0, *cuts, len(text)]) if b > a]
    given, _ = _read(chunks)
    when = {k: fed for fed, k in given}
    ends = list(itertools.accumulate(len(c) for c in chunks))
    texts = [s for s in script.sentences if s.pause_ms is None and s.words]
    for s in script.sentences:
        following = [t for t in texts if t.index > s.index]
        if not following:
            continue
        first_char = _source_offset(text, following[0].words[0].start)
        chunk_end = next(e for e in ends if e > first_char)  # the chunk holding that character
        assert when[s.index] == chunk_end


def test_a_full_stop_at_a_chunk_end_is_not_forgotten() -> None:
    reader = SentenceReader()
    assert reader.feed("Hello there. ") == []
    assert [s.text for s in reader.feed("Tea. ")] == ["Hello there."]
    assert [s.text for s in reader.feed("Ten. More")] == ["Tea.", "Ten."]


@pytest.mark.parametrize("size", [1, 7, 64])
def test_long_sentences(size: int) -> None:
    text = ("word " * 30 + "<FAP 3 1 1>. next words here, and more\n\n" + "text <PAUSE 9> " * 5) * 3
    _same_as_batch(text, [text[k : k + size] for k in range(0, len(text), size)])


def test_the_bookmark_after_a_sentence_end() -> None:
    """``Hello. <FAP ...>`` : the bookmark opens the next sentence if there is one, else closes Hello."""
    reader = SentenceReader()
    assert reader.feed("Hello. <FAP 3 100 200>") == []  # it could still be Hello's
    (hello,) = reader.feed(" N")
    assert hello.bookmarks == ()
    (nxt,) = reader.feed("ext.") + reader.close()
    assert nxt.bookmarks[0].sentence == 1 and nxt.bookmarks[0].word == 1
    alone = list(iter_sentences(["Hello. <FAP 3 ", "100 200>"]))
    assert [len(s.bookmarks) for s in alone] == [1]
    touching = SentenceReader()
    touching.feed("Hello.<FAP 3 100 200> ")
    (first,) = touching.feed("N")
    assert len(first.bookmarks) == 1


def test_an_error_at_its_line_and_column_of_the_whole_input() -> None:
    text = "One. Two.\nThree <FAP 1 0 0> four.\n<b> five."
    with pytest.raises(ScriptError) as batch:
        parse_script(text)
    reader = SentenceReader()
    given = []
    for c in text:
        given += reader.feed(c)
    assert [s.normalized_text for s in given] == ["One.", "Two."]  # given before the error was read
    with pytest.raises(ScriptError) as got:
        reader.close()
    assert [(d.line, d.column) for d in got.value.diagnostics] == [(2, 12), (3, 1)]
    assert str(got.value) == str(batch.value)


def test_the_pauses_cap_is_the_batch_error() -> None:
    text = "<PAUSE 600> One. <PAUSE 600> Two. Three."
    with pytest.raises(ScriptError) as batch:
        parse_script(text, max_duration_ms=1000)
    reader = SentenceReader(max_duration_ms=1000)
    given = [s.pause_ms or s.normalized_text for c in text for s in reader.feed(c)]
    assert given == [600]  # "One." waits for the next sentence, and the second pause is over the cap
    with pytest.raises(ScriptError) as got:
        reader.close()
    assert str(got.value) == str(batch.value)


def test_bookmark_positions_across_chunks() -> None:
    text = "a.\n  b <FAP 3 10 0>c.\n\td <FAP 2 1 4 5>"
    chunks = ["a.\n  b <F", "AP 3 10 0>c", ".\n\td <FAP 2 1 4 5", ">"]
    got = list(iter_sentences(chunks))
    assert [(b.line, b.column) for s in got for b in s.bookmarks] == [(2, 5), (3, 4)]
    assert got == list(parse_script(text).sentences)


def test_an_escape_cut_between_chunks() -> None:
    text = "a \\\\<FAP 3 1 1>b. c \\<d. \\"
    for cut in range(len(text) + 1):
        assert list(iter_sentences([text[:cut], text[cut:]])) == list(parse_script(text).sentences)


def test_read_sentences_from_a_text_stream() -> None:
    stream = io.StringIO("First line. Second\nline.\n\nThird")
    assert [s.normalized_text for s in read_sentences(stream)] == ["First line.", "Second line.", "Third"]


def test_feed_after_close_is_refused() -> None:
    from mpeg4fa.errors import UsageError

    reader = SentenceReader()
    reader.close()
    with pytest.raises(UsageError):
        reader.feed("x")


@given(scripts())
@settings(max_examples=examples(150), deadline=None)
def test_the_builder_gives_the_batch_indices(text: str) -> None:
    """Built one marked text at a time, a script has the batch parse's words, bookmarks and indices."""
    try:
        script = parse_script(text)
    except ScriptError:
        return
    builder = ScriptBuilder()
    items: list[str | int] = [s.pause_ms if s.pause_ms is not None else s.marked_text() for s in script.sentences]
    added = [builder.add(item) for item in items]
    assert builder.script() == parse_sentence_texts(items)
    assert [(w.text, w.index, w.sentence) for s in added for w in s.words] == [
        (w.text, w.index, w.sentence) for w in script.words
    ]
    key = [(b.index, b.sentence, b.word, b.inside_word, b.canonical()) for b in script.bookmarks]
    assert [(b.index, b.sentence, b.word, b.inside_word, b.canonical()) for s in added for b in s.bookmarks] == key


def test_the_builder_counts_caps_across_sentences() -> None:
    builder = ScriptBuilder(max_duration_ms=100)
    builder.add(60)
    with pytest.raises(ScriptError, match="add up to"):
        builder.add(60)


class _Trickle(io.RawIOBase):
    """A byte stream that gives at most ``step`` bytes per read1 (a pipe's pieces)."""

    def __init__(self, data: bytes, step: int) -> None:
        self._data, self._step, self._at = data, step, 0

    def read1(self, size: int = -1) -> bytes:
        piece = self._data[self._at : self._at + min(self._step, size if size > 0 else self._step)]
        self._at += len(piece)
        return piece


@pytest.mark.parametrize("step", [1, 2, 3, 4096])
def test_a_byte_stream_in_pieces(step: int) -> None:
    text = "\ufeffÜber <FAP 3 1 1>alles. 日本語。 Fin"
    data = text.encode("utf-8")
    assert list(read_sentences_binary(_Trickle(data, step))) == list(parse_script_bytes(data).sentences)
    bad = "Eins. Zwei. ß".encode() + b"\xff drei."
    with pytest.raises(ScriptError) as batch:
        parse_script_bytes(bad, "<stdin>")
    got = []
    with pytest.raises(ScriptError) as streamed:
        for s in read_sentences_binary(_Trickle(bad, step)):
            got.append(s.normalized_text)
    assert str(streamed.value) == str(batch.value) and "invalid UTF-8 at byte 14" in str(batch.value)
    assert got == ["Eins.", "Zwei."][: len(got)]
