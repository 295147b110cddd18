"""Reading a script as it arrives: each sentence as soon as the parser's decision about it is fixed.

:class:`SentenceReader` is fed script text in chunks of any size (a chunk may end inside a bookmark or an
escape) and gives back the sentences that are complete, equal to those of :func:`parse_script` of the
whole text: the same text, offsets, words, bookmarks (index, word, line, column) and global indices.

**When a sentence is complete.**  The parser (spec_notes "Script language") ends a sentence at ``. ! ?
…`` (closing quotes or brackets after them) before whitespace, at a blank line and at a ``<PAUSE T>``; a
bookmark touching a sentence's end closes it, one in the whitespace after it opens the next sentence,
and one with no sentence after it joins the last sentence (``Hello. <FAP 3 100 200>`` at the end of the
script is Hello's).  So a sentence's end is fixed one character after its punctuation (the whitespace),
but its bookmarks only once the next sentence is known to exist: when the first letter or digit of
the next sentence has been read (or at the end of the input).  That is the rule here, and it is
the earliest one the parser allows: until then a bookmark followed by the end of input would still
join the sentence.  A pause is complete once the next text sentence is known to start after it.  The
look-ahead is therefore the whitespace after the sentence end and up to the next word character, never
more; a bookmark or pause tag is read when its ``>`` (or what ends it as an error) arrives, an escape
when the character after the backslash does.

**Errors.**  The batch parser reports every error of the whole text (counted, the first ones kept with
line and column).  The reader stops giving sentences at the first problem it sees (a lexical error, a
cap passed) and raises, at :meth:`SentenceReader.close`, exactly the :class:`~mpeg4fa.errors.ScriptError`
:func:`parse_script` gives for the whole input: the sentences given before stay given, as a stream must.
"""

from __future__ import annotations

import bisect
import codecs
import re
from collections.abc import Iterable, Iterator
from dataclasses import replace
from typing import BinaryIO, TextIO

from ..errors import ScriptError, UsageError
from .bookmark import Bookmark
from .limits import MAX_BOOKMARKS, MAX_SENTENCES, MAX_WORDS, max_duration_in_force
from .parser import (
    _ABBREVIATION_WINDOW,
    _ABBREVIATIONS,
    _END_RE,
    _PLAIN_RUN,
    _RUN_BEFORE,
    _TAG_STOP,
    Script,
    Sentence,
    Word,
    _lex,
    _Lines,
    _structure,
    parse_script,
    parse_script_bytes,
)

__all__ = ["SentenceReader", "iter_sentences", "read_sentences", "read_sentences_binary"]

_WORD_CHAR = re.compile(r"\w")
_NON_WORD_CHAR = re.compile(r"\W")
_READ_SIZE = 4096
_END_OVERLAP = 64  # characters scanned again for a sentence end that began before the last scan's end


class _PlacedLines(_Lines):
    """Line and column of a piece of the source that starts at (``line0``, ``column0``), both 0-based."""

    def __init__(self, text: str, source: str, line0: int, column0: int) -> None:
        super().__init__(text, source)
        self._line0 = line0
        self._column0 = column0

    def position(self, offset: int) -> tuple[int, int]:
        line, column = super().position(offset)
        return line + self._line0, column + (self._column0 if line == 1 else 0)


def _decided(text: str, searched: int = 0) -> int:
    """The length of the longest prefix of ``text`` (starting at a token boundary) that the lexer reads the
    same whatever follows: all but a trailing backslash or a ``<`` whose tag has not ended yet.

    ``searched``: a ``<`` at the start of ``text`` is known to have no end of its tag before this offset (the
    rest of an earlier call), so that a tag left open over many chunks is searched once, not again each time.
    """
    i, n = 0, len(text)
    while i < n:
        run = _PLAIN_RUN.match(text, i)
        if run is not None:
            i = run.end()
        elif text[i] == "\\":
            if i + 1 == n:
                return i
            i += 2 if text[i + 1] in "<\\" else 1
        elif text[i] == "<":
            found = _TAG_STOP.search(text, max(i + 1, searched) if i == 0 else i + 1)
            if found is None:
                return i
            i = found.start() + 1 if text[found.start()] == ">" else i + 1  # an unterminated tag: '<' alone
        else:
            i += 1
    return n


def _rebased(s: Sentence, offset: int, sentence: int, word: int, bookmark: int) -> Sentence:
    """``s`` of a window of the script moved to the window's place in the whole script."""
    words = tuple(
        Word(w.text, w.start + offset, w.end + offset, w.index + word, w.sentence + sentence) for w in s.words
    )
    marks = tuple(
        replace(
            b,
            index=b.index + bookmark,
            offset=b.offset + offset,
            sentence=b.sentence + sentence,
            word=None if b.word is None else b.word + word,
        )
        for b in s.bookmarks
    )
    return Sentence(s.index + sentence, s.text, s.start + offset, s.end + offset, words, marks, s.pause_ms)


class SentenceReader:
    """Script text in, complete sentences out (see the module docstring for when a sentence is complete).

    :meth:`feed` takes the next chunk of text and returns the sentences it completed; :meth:`close` ends the
    input and returns the rest; :meth:`script` is then the whole script, equal to :func:`parse_script`'s.

    The reader keeps a window of the plain text from the start of the first sentence not yet given: the
    parser's sentence splitting, bookmark placement and word finding are run on that window (cut after its
    last word character), never on the whole text again, so the cost is linear in the input but for the
    window's length.
    """

    def __init__(self, source: str = "<script>", *, max_duration_ms: int | None = None) -> None:
        self.source = source
        self._max_duration_ms = max_duration_ms
        self._cap = max_duration_ms or max_duration_in_force()
        self._chunks: list[str] = []  # the whole input, for the batch parser's error report
        self._pending = ""  # source text not lexed yet (a tag or escape still open)
        self._searched = 0  # _pending holds no end of its open tag before this offset
        self._line0 = self._column0 = 0  # where _pending starts in the source (0-based)
        self._done_plain: list[str] = []  # plain text before the window
        self._plain = ""  # the window: plain text from self._offset on
        self._marks: list[tuple[int, Bookmark]] = []  # offsets in the window (below 0: in the gap before it)
        self._pauses: list[tuple[int, int]] = []
        self._offset = 0  # the window's start in the script's plain text
        self._last_word = -1  # the last word character in the window
        self._changed_at: int | None = None  # the first non-word character or pause since the last look
        self._scanned = 0  # the window before this offset holds no sentence end (see _end_before)
        self._given: list[Sentence] = []
        self._words = 0
        self._bookmarks = 0  # given with sentences
        self._bookmarks_read = self._pauses_read = self._paused = 0
        self._failed = False
        self._closed = False

    def feed(self, chunk: str) -> list[Sentence]:
        """The sentences that ``chunk`` (the next piece of the script) completes, in order.

        Raises:
            UsageError: after :meth:`close`.
        """
        if self._closed:
            raise UsageError("feed() after close()")
        self._chunks.append(chunk)
        if self._failed:
            return []
        self._pending += chunk
        self._lex(_decided(self._pending, self._searched))
        self._searched = len(self._pending)  # what is left is undecided: an open tag (or escape) and no end
        return [] if self._failed else self._give(final=False)

    def close(self) -> list[Sentence]:
        """End of input: the sentences not given yet.

        Raises:
            ScriptError: the script has errors: exactly the error :func:`parse_script` gives for the whole
                input (sentences before the first error have been given already).
        """
        if self._closed:
            return []
        self._closed = True
        if not self._failed:
            self._lex(len(self._pending))
        out = [] if self._failed else self._give(final=True)
        if self._failed:
            parse_script("".join(self._chunks), self.source, max_duration_ms=self._max_duration_ms)
            raise UsageError("internal error: the sentence reader saw an error the script parser does not")
        return out

    def script(self) -> Script:
        """The script of the sentences given so far (after :meth:`close`: :func:`parse_script`'s)."""
        return Script("".join(self._done_plain) + self._plain, tuple(self._given), self.source)

    def _lex(self, n: int) -> None:
        if n == 0:
            return
        piece, self._pending = self._pending[:n], self._pending[n:]
        lines = _PlacedLines(piece, self.source, self._line0, self._column0)
        plain, marks, pauses = _lex(piece, lines, self._cap)
        newlines = piece.count("\n")
        if newlines:
            self._line0 += newlines
            self._column0 = n - piece.rfind("\n") - 1
        else:
            self._column0 += n
        self._bookmarks_read += len(marks)
        self._pauses_read += len(pauses)
        self._paused += sum(ms for _, ms in pauses)
        if (
            lines.count
            or self._bookmarks_read > MAX_BOOKMARKS
            or self._pauses_read > MAX_SENTENCES
            or self._paused > self._cap
        ):
            self._failed = True  # the batch parser reports it, with everything else wrong in the text
            return
        at = len(self._plain)
        self._marks += [(at + o, b) for o, b in marks]
        self._pauses += [(at + p, ms) for p, ms in pauses]
        found = None
        for found in _WORD_CHAR.finditer(plain):
            pass
        if found is not None:
            self._last_word = at + found.start()
        changes = [at + p for p, _ in pauses[:1]]
        if (other := _NON_WORD_CHAR.search(plain)) is not None:
            changes.append(at + other.start())
        if changes and self._changed_at is None:
            self._changed_at = min(changes)
        self._plain += plain

    def _give(self, final: bool) -> list[Sentence]:
        """The sentences of the window that are complete; the window then starts at the first one that is not."""
        if final:
            plain, marks, pauses = self._plain, self._marks, self._pauses
        else:
            w = self._last_word
            if w < 0 or self._changed_at is None or self._changed_at > w or not self._end_before(w):
                return []  # no sentence can have ended before the last word character
            plain = self._plain[: w + 1]
            marks = [m for m in self._marks if m[0] <= w]
            pauses = [p for p in self._pauses if p[0] <= w]
        # What lies after the last word character has not been looked at yet: a sentence end there (the
        # "." of "there. " before the next word) counts at the next look.
        self._changed_at = None if final else self._change_after(self._last_word)
        try:
            part = _structure(plain, marks, pauses, _Lines(plain, self.source))
        except ScriptError:  # a cap passed within the window
            self._failed = True
            return []
        done = part.sentences
        if not final:  # the sentence holding the last word character is not complete, nor what follows it
            last = max(k for k, s in enumerate(done) if s.pause_ms is None)
            done = done[:last]
            cut = part.sentences[last].start
        base = len(self._given)
        out = [_rebased(s, self._offset, base, self._words, self._bookmarks) for s in done]
        words = sum(len(s.words) for s in out)
        given_marks = sum(len(s.bookmarks) for s in out)
        if self._words + words > MAX_WORDS or base + len(out) > MAX_SENTENCES:
            self._failed = True
            return []
        self._given += out
        self._words += words
        self._bookmarks += given_marks
        if not final and out:
            # the rest of the script is split, and its bookmarks placed, as if it started at ``cut``: the
            # parser's sentence end before it is behind, and only whitespace lies between (spec_notes)
            self._done_plain.append(self._plain[:cut])
            self._plain = self._plain[cut:]
            self._offset += cut
            self._marks = [(o - cut, b) for o, b in self._marks[given_marks:]]
            self._pauses = [(p - cut, ms) for p, ms in self._pauses if p > cut]
            self._last_word -= cut
            self._scanned = max(self._scanned - cut, 0)
            if self._changed_at is not None:
                self._changed_at -= cut
        return out

    def _end_before(self, w: int) -> bool:
        """Whether the window has a sentence end (the parser's ``_END_RE``, abbreviations aside) or a pause
        before offset ``w``.  Only text not scanned before is searched (with a little overlap for a match
        that began there), so that a long sentence, whose window grows with each chunk, costs linear time:
        the parser's structure is run on the window only when a sentence can have ended."""
        if self._pauses and self._pauses[0][0] <= w:  # they are in order: the first is the earliest
            return True
        plain = self._plain
        for m in _END_RE.finditer(plain, max(self._scanned - _END_OVERLAP, 0), w + 1):
            if m.end() > w:
                break
            group = m.group()
            if group.startswith(".") and len(group) == 1:
                before = _RUN_BEFORE.search(plain, max(m.start() - _ABBREVIATION_WINDOW, 0), m.start())
                if before and before.group(1).lower() in _ABBREVIATIONS:
                    continue
            return True
        self._scanned = w + 1
        return False

    def _change_after(self, w: int) -> int | None:
        """The first non-word character or pause of the window after offset ``w``, or None."""
        after = bisect.bisect_right(self._pauses, w, key=lambda pause: pause[0])  # in order, as above
        changes = [self._pauses[after][0]] if after < len(self._pauses) else []
        if (other := _NON_WORD_CHAR.search(self._plain, w + 1)) is not None:
            changes.append(other.start())
        return min(changes) if changes else None


def iter_sentences(
    chunks: Iterable[str], source: str = "<script>", *, max_duration_ms: int | None = None
) -> Iterator[Sentence]:
    """Each sentence of the script made of ``chunks`` as soon as it is complete (see :class:`SentenceReader`).

    Raises:
        ScriptError: as :meth:`SentenceReader.close`, once the chunks are exhausted.
    """
    reader = SentenceReader(source, max_duration_ms=max_duration_ms)
    for chunk in chunks:
        yield from reader.feed(chunk)
    yield from reader.close()


def read_sentences(
    stream: TextIO, source: str = "<stdin>", *, max_duration_ms: int | None = None
) -> Iterator[Sentence]:
    """:func:`iter_sentences` of a text stream, read a line at a time (a pipe's lines as they arrive)."""
    return iter_sentences(iter(stream.readline, ""), source, max_duration_ms=max_duration_ms)


def read_sentences_binary(
    stream: BinaryIO, source: str = "<stdin>", *, max_duration_ms: int | None = None
) -> Iterator[Sentence]:
    """:func:`iter_sentences` of a UTF-8 byte stream (a leading BOM skipped, as :func:`parse_script_bytes`),
    read with ``read1`` where the stream has it, so that a pipe's bytes are used as they arrive.

    Raises:
        ScriptError: invalid UTF-8 (as soon as it is read: exactly :func:`parse_script_bytes`'s error, which
            depends on the bytes up to the bad one), or as :meth:`SentenceReader.close`.
    """
    read = getattr(stream, "read1", stream.read)
    decoder = codecs.getincrementaldecoder("utf-8")()
    reader = SentenceReader(source, max_duration_ms=max_duration_ms)
    seen: list[bytes] = []  # for the UTF-8 error report
    started = False
    while True:
        data = read(_READ_SIZE)
        seen.append(data)
        try:
            text = decoder.decode(data, final=not data)
        except UnicodeDecodeError:
            parse_script_bytes(b"".join(seen), source, max_duration_ms=max_duration_ms)
            raise UsageError("internal error: the UTF-8 decoders disagree") from None
        if text and not started:
            started = True
            text = text.removeprefix("\ufeff")
        yield from reader.feed(text)
        if not data:
            break
    yield from reader.close()
