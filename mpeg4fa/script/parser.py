"""The script language: UTF-8 text with ``<FAP n (s) a T>`` bookmarks (the paper, section 3).

Grammar (spec_notes.md, "Script language"):

- ``<FAP n a T>`` for FAPs 3..68 and ``<FAP 2 s a T>`` or ``<FAP 2 (s) a T>`` for expressions; numbers are
  decimal integers, a may carry a sign; ``FAP`` is case-insensitive; whitespace is free inside the tag.
- ``<PAUSE T>`` is an explicit pause of T ms (1..60000): a sentence of its own, carried as a TTSI
  silence sentence.
- Every other ``<`` must be escaped as ``\\<``; ``\\\\`` is a literal backslash.  Nothing else is markup,
  so text can never smuggle SSML or other tags to the speech engine.
- Control characters other than tab, CR and LF are errors.
- Sentences end at ``. ! ? …`` (and CJK ``。！？``), optionally followed by closing quotes or brackets, before
  whitespace or the end; a blank line also ends one.  A few English abbreviations (Mr. Dr. ...) do not.

The parser reports every error it finds, each with line, column, the source line and a caret.
"""

from __future__ import annotations

import bisect
import heapq
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace
from itertools import islice

from ..errors import MAX_REPORTED_ERRORS, Diagnostic, ScriptError, UsageError, excerpt_around
from ..fileio import display_name, read_input_bytes
from .bookmark import Bookmark, validate_bookmark
from .limits import MAX_BOOKMARKS, MAX_SENTENCES, MAX_WORDS, duration_text, max_duration_in_force, over_duration_message

__all__ = [
    "Script",
    "ScriptBuilder",
    "Sentence",
    "Word",
    "collapse_whitespace",
    "parse_script",
    "parse_script_bytes",
    "parse_sentence_texts",
    "read_script",
]

_WORD_RE = re.compile(r"\d+(?:[.,]\d+)+|\w+(?:['’\-]\w+)*")
_END_RE = re.compile(r"[.!?…。！？]+[\"'”’»)\]]*(?=\s|$)|\n[ \t]*\n")
_ABBREVIATIONS = frozenset({"mr", "mrs", "ms", "dr", "prof", "st", "jr", "sr", "vs", "e.g", "i.e", "cf"})
_ABBREVIATION_WINDOW = max(map(len, _ABBREVIATIONS)) + 1
_RUN_BEFORE = re.compile(r"([\w.]+)$")
_TAG_RE = re.compile(r"\s*FAP(?![A-Za-z0-9_])", re.IGNORECASE)
_PAUSE_RE = re.compile(r"\s*PAUSE\s+([+-]?\d+)\s*$", re.IGNORECASE)
MAX_PAUSE_MS = 60_000
_ARG_RE = re.compile(r"\(\s*([+-]?\d+)\s*\)|([+-]?\d+)(?![^\s(])|(\S+)")
_SPACE_RE = re.compile(r"\s+")


def collapse_whitespace(text: str) -> str:
    """Runs of whitespace (newlines included) become one space; leading whitespace goes."""
    return _SPACE_RE.sub(" ", text).lstrip()


@dataclass(frozen=True, slots=True)
class Word:
    text: str
    start: int  # offsets in Script.text
    end: int
    index: int  # among the script's words
    sentence: int


@dataclass(frozen=True, slots=True)
class Sentence:
    """A sentence: the unit of one TTSI access unit (TTS_Sentence) and of one synthesis job."""

    index: int
    text: str  # exactly Script.text[start:end]
    start: int
    end: int
    words: tuple[Word, ...]
    bookmarks: tuple[Bookmark, ...]
    pause_ms: int | None = None  # an explicit <PAUSE T>: no text, T ms of silence

    @property
    def normalized_text(self) -> str:
        """The text with whitespace collapsed: what is spoken."""
        return collapse_whitespace(self.text).rstrip()

    def marked_text(self) -> str:
        """The normalised text with every bookmark in canonical form at its place (escapes applied).

        Parsing this again gives one sentence with the same words and the same bookmark positions.
        A pause sentence has no text (it is carried as a TTSI silence sentence).
        """
        out: list[str] = []
        cursor = 0
        for b in self.bookmarks:
            local = min(max(b.offset - self.start, 0), len(self.text))
            out.append(_escape(self.text[cursor:local]))
            out.append(b.canonical())
            cursor = local
        out.append(_escape(self.text[cursor:]))
        return collapse_whitespace("".join(out)).rstrip()


@dataclass(frozen=True, slots=True)
class Script:
    """A parsed script.  ``text`` is the plain text: bookmarks removed, escapes resolved."""

    text: str
    sentences: tuple[Sentence, ...]
    source: str = "<script>"

    @property
    def words(self) -> tuple[Word, ...]:
        return tuple(w for s in self.sentences for w in s.words)

    @property
    def bookmarks(self) -> tuple[Bookmark, ...]:
        return tuple(b for s in self.sentences for b in s.bookmarks)

    def canonical_text(self) -> str:
        """The script again, with every bookmark and pause in canonical form and all other text as it was."""
        items: list[tuple[int, int, str]] = [(b.offset, 1, b.canonical()) for b in self.bookmarks]
        items += [(s.start, 0, f"<PAUSE {s.pause_ms}>") for s in self.sentences if s.pause_ms is not None]
        items.sort(key=lambda item: (item[0], item[1]))  # a pause before bookmarks at the same offset
        out: list[str] = []
        cursor = 0
        for offset, _, tag in items:
            out.append(_escape(self.text[cursor:offset]))
            out.append(tag)
            cursor = offset
        out.append(_escape(self.text[cursor:]))
        return "".join(out)


def _escape(text: str) -> str:
    return text.replace("\\", "\\\\").replace("<", "\\<")


class _Lines:
    """Offsets to 1-based line and column, and the errors found in the source text.

    Positions are asked for in (nearly) increasing order, so the line is counted on from the last one
    asked: linear in the text, with no table of line starts.  Errors are all counted; the first
    :data:`MAX_REPORTED_ERRORS` are kept, each with a window of its line around the column (never the
    whole line), so the report has a bounded size whatever the input.
    """

    def __init__(self, text: str, source: str) -> None:
        self.text = text
        self.source = source
        self._at = 0  # an offset whose line is known
        self._line = 0  # its 0-based line
        self._start = 0  # where that line starts
        self.errors: list[Diagnostic] = []
        self.count = 0

    def _locate(self, offset: int) -> tuple[int, int]:
        """(0-based line, offset of its start) of ``offset``."""
        text, at = self.text, self._at
        if offset >= at:
            newlines = text.count("\n", at, offset)
            if newlines:
                self._line += newlines
                self._start = text.rfind("\n", at, offset) + 1
        elif offset < self._start:  # back over a line end (tags hold none, so this is rare)
            self._line -= text.count("\n", offset, at)
            self._start = text.rfind("\n", 0, offset) + 1
        self._at = offset
        return self._line, self._start

    def position(self, offset: int) -> tuple[int, int]:
        line, start = self._locate(offset)
        return line + 1, offset - start + 1

    def error(self, offset: int, message: str, hint: str | None = None, excerpt: bool = True) -> None:
        self.count += 1
        if len(self.errors) < MAX_REPORTED_ERRORS:
            line, start = self._locate(offset)
            shown, caret = excerpt_around(self.text, offset, start) if excerpt else (None, None)
            self.errors.append(Diagnostic(message, line + 1, offset - start + 1, self.source, shown, hint, caret))

    def raise_errors(self) -> None:
        if self.count:
            raise ScriptError(self.errors, self.count)


_SHOWN_TOKEN = 30  # characters of a token quoted in a message


def _token(text: str) -> str:
    return repr(text if len(text) <= _SHOWN_TOKEN else text[:_SHOWN_TOKEN] + "…")


_LITERAL_HINT = "write \\< for a literal '<'"


_PLAIN_RUN = re.compile(r"[^\\<\x00-\x08\x0b\x0c\x0e-\x1f\x7f]+")  # text with nothing to look at
_TAG_STOP = re.compile(r"[>\n<]")


def _lex(text: str, lines: _Lines, max_duration: int) -> tuple[str, list[tuple[int, Bookmark]], list[tuple[int, int]]]:
    """Split the source into plain text, bookmarks and pauses: (plain, [(offset, bookmark)], [(offset, ms)]);
    errors go to ``lines``.  The pauses may add up to ``max_duration`` ms; bookmarks and pauses are counted
    against their caps (and no longer kept once over one)."""
    plain: list[str] = []
    size = 0  # characters in plain
    marks: list[tuple[int, Bookmark]] = []
    pauses: list[tuple[int, int]] = []
    paused = 0  # ms
    i, n = 0, len(text)
    while i < n:
        run = _PLAIN_RUN.match(text, i)
        if run is not None:
            plain.append(run.group())
            size += run.end() - i
            i = run.end()
            continue
        c = text[i]
        if c == "\\" and i + 1 < n and text[i + 1] in "<\\":
            plain.append(text[i + 1])
            size += 1
            i += 2
            continue
        if c == "<":
            found = _TAG_STOP.search(text, i + 1)
            stop = n if found is None else found.start()
            if stop >= n or text[stop] != ">":
                lines.error(i, "unterminated tag: expected '>' on the same line", _LITERAL_HINT)
                i += 1
                continue
            pause = _PAUSE_RE.match(text, i + 1, stop)
            if pause is not None:
                ms = _integer(pause.group(1), pause.start(1), lines)
                if ms is None:
                    pass
                elif 1 <= ms <= MAX_PAUSE_MS:
                    if paused <= max_duration < paused + ms:
                        what = f"the pauses add up to {duration_text(paused + ms)} here"
                        lines.error(pause.start(1), over_duration_message(what, max_duration))
                    paused += ms
                    if len(pauses) == MAX_SENTENCES:
                        lines.error(i, f"more than {MAX_SENTENCES:,} pauses (the cap of a script's sentences)")
                    if len(pauses) < MAX_SENTENCES:
                        pauses.append((size, ms))
                else:
                    lines.error(pause.start(1), f"pause must be 1..{MAX_PAUSE_MS} ms, found {ms}")
            else:
                bookmark = _bookmark(text, i, stop, lines)
                if bookmark is not None and len(marks) < MAX_BOOKMARKS:
                    marks.append((size, bookmark))
                elif bookmark is not None and len(marks) == MAX_BOOKMARKS:
                    lines.error(i, f"more than {MAX_BOOKMARKS:,} bookmarks (the cap of a script)")
                    marks.append((size, bookmark))  # one over: the error is reported once
            i = stop + 1
            continue
        if (ord(c) < 32 and c not in "\t\n\r") or c == "\x7f":
            lines.error(i, f"control character U+{ord(c):04X} is not allowed in a script")
        else:
            plain.append(c)
            size += 1
        i += 1
    return "".join(plain), marks, pauses


_MAX_DIGITS = 18  # longer numbers are out of every range; int() of thousands of digits is slow or refused


def _integer(digits: str, at: int, lines: _Lines) -> int | None:
    """``digits`` as an int, or None (and an error) when it has more than _MAX_DIGITS digits."""
    count = len(digits) - (digits[:1] in ("+", "-"))
    if count > _MAX_DIGITS:
        lines.error(at, f"expected a number of at most {_MAX_DIGITS} digits, found {count} digits")
        return None
    return int(digits)


def _bookmark(text: str, start: int, stop: int, lines: _Lines) -> Bookmark | None:
    """Parse the tag text[start:stop + 1] (``<`` .. ``>``); None (and errors reported) when it is bad."""
    tag = _TAG_RE.match(text, start + 1, stop)
    if tag is None:
        shown = text[start : min(stop + 1, start + 30)]
        lines.error(
            start, f"unknown tag {shown!r}: only <FAP n (s) a T> bookmarks and <PAUSE T> are markup", _LITERAL_HINT
        )
        return None
    args: list[tuple[int, int, bool]] = []  # (value, offset, in parentheses): the first 4
    count = 0
    ok = True
    for m in _ARG_RE.finditer(text, tag.end(), stop):
        count += 1
        if m.group(3) is not None:
            lines.error(m.start(), f"expected an integer, found {_token(m.group(3))}")
            ok = False
        elif (value := _integer(m.group(1) or m.group(2), m.start(), lines)) is None:
            ok = False
        elif count <= 4:  # beyond that only the count is reported
            args.append((value, m.start(), m.group(1) is not None))
    if not ok:
        return None
    if count not in (3, 4):
        lines.error(start, f"expected <FAP n a T> or <FAP 2 s a T>, found {count} number(s)")
        return None
    if any(paren for k, (_, _, paren) in enumerate(args) if not (len(args) == 4 and k == 1)):
        bad = next(off for k, (_, off, paren) in enumerate(args) if paren and not (len(args) == 4 and k == 1))
        lines.error(bad, "only the expression s of <FAP 2 (s) a T> may be in parentheses")
        return None
    values = [v for v, _, _ in args]
    if len(values) == 4:
        n, s, a, t = values
        offsets = [off for _, off, _ in args]
    else:
        n, a, t = values
        s = None
        offsets = [args[0][1], args[0][1], args[1][1], args[2][1]]
    problems = validate_bookmark(n, s, a, t)
    for position, message in problems:
        lines.error(offsets[position], message)
    if problems:
        return None
    line, column = lines.position(start)
    return Bookmark(fap=n, expression=s, amplitude=a, transition_ms=t, line=line, column=column)


def _sentence_spans(plain: str, cuts: Sequence[int] = ()) -> Iterator[tuple[int, int]]:
    """(start, end) of each stretch of text between sentence ends (and ``cuts``), trimmed, words or not;
    found as they are asked for."""
    cursor = 0
    found = ((m.start(), m.end(), m.group()) for m in _END_RE.finditer(plain))
    ends = heapq.merge(found, ((c, c, "\n") for c in cuts), key=lambda e: e[0])  # stable, as a sort
    for m_start, m_end, group in ends:
        if m_start < cursor:
            continue
        if group.startswith(".") and len(group) == 1:
            # the letters and dots before the full stop; a run longer than every abbreviation is none, so a
            # short window does (a slice from the cursor made "Mr. Mr. Mr. ..." quadratic)
            before = _RUN_BEFORE.search(plain, max(cursor, m_start - _ABBREVIATION_WINDOW), m_start)
            if before and before.group(1).lower() in _ABBREVIATIONS:
                continue
        end = m_end if not group.startswith("\n") else m_start
        yield from _trimmed(plain, cursor, end)
        cursor = m_end
    yield from _trimmed(plain, cursor, len(plain))


def _trimmed(plain: str, a: int, b: int) -> Iterator[tuple[int, int]]:
    segment = plain[a:b]
    lead = len(segment) - len(segment.lstrip())
    trail = len(segment) - len(segment.rstrip())
    if b - trail > a + lead:
        yield (a + lead, b - trail)


def _structure(plain: str, marks: list[tuple[int, Bookmark]], pauses: list[tuple[int, int]], lines: _Lines) -> Script:
    cuts = [p for p, _ in pauses]
    spans: list[tuple[int, int, list[tuple[int, int, str]]]] = []
    words_left = MAX_WORDS
    for a, b in _sentence_spans(plain, cuts):
        # at most one word over the cap is looked at, so a huge script costs no memory before its error
        found = [(m.start(), m.end(), m.group()) for m in islice(_WORD_RE.finditer(plain, a, b), words_left + 1)]
        if not found:
            continue  # stretches without a word ("...") are not sentences
        if len(found) > words_left:
            lines.error(
                _source_offset(lines.text, found[-1][0]), f"more than {MAX_WORDS:,} words (the cap of a script)"
            )
            lines.raise_errors()
        words_left -= len(found)
        spans.append((a, b, found))
        if len(spans) + len(pauses) > MAX_SENTENCES:
            lines.error(_source_offset(lines.text, a), f"more than {MAX_SENTENCES:,} sentences (the cap of a script)")
            lines.raise_errors()
    if not spans and marks:
        spans = [(marks[0][0], marks[0][0], [])]
    # Bookmarks go to text sentences only (a pause has no text to carry them): one in the gap before a
    # sentence opens it, one touching a sentence's end closes it.
    starts = [a for a, _, _ in spans]
    assigned: list[list[tuple[int, int, Bookmark]]] = [[] for _ in spans]
    for number, (offset, bookmark) in enumerate(marks):
        k = max(bisect.bisect_right(starts, offset) - 1, 0)
        if offset > spans[k][1] and k + 1 < len(spans):
            k += 1
        assigned[k].append((number, offset, bookmark))
    entries: list[tuple[int, int, int]] = [(a, 1, k) for k, (a, _, _) in enumerate(spans)]
    entries += [(p, 0, j) for j, (p, _) in enumerate(pauses)]
    entries.sort()  # a pause comes before a text sentence starting at the same offset
    sentences: list[Sentence] = []
    word_index = 0
    for index, (_, kind, j) in enumerate(entries):
        if kind == 0:
            p, ms = pauses[j]
            sentences.append(Sentence(index, "", p, p, (), (), pause_ms=ms))
            continue
        a, b, found = spans[j]
        words = tuple(Word(t, ws, we, word_index + n, index) for n, (ws, we, t) in enumerate(found))
        word_ends = [w.end for w in words]
        placed = []
        for number, offset, bm in assigned[j]:
            k = bisect.bisect_right(word_ends, offset)  # the first word that ends after the bookmark
            following = words[k] if k < len(words) else None
            placed.append(
                Bookmark(
                    bm.fap,
                    bm.amplitude,
                    bm.transition_ms,
                    bm.expression,
                    index=number,
                    offset=offset,
                    sentence=index,
                    word=None if following is None else following.index,
                    inside_word=following is not None and following.start < offset,
                    line=bm.line,
                    column=bm.column,
                )
            )
        sentences.append(Sentence(index, plain[a:b], a, b, words, tuple(placed)))
        word_index += len(words)
    return Script(plain, tuple(sentences), lines.source)


def parse_script(text: str, source: str = "<script>", *, max_duration_ms: int | None = None) -> Script:
    """Parse a script.

    Args:
        max_duration_ms: the most its pauses may add up to (None: the cap in force, see
            :mod:`mpeg4fa.script.limits`; 1 hour by default).

    Raises:
        ScriptError: with every error found (counted; the first ones kept), each at its line and column.
    """
    lines = _Lines(text, source)
    plain, marks, pauses = _lex(text, lines, max_duration_ms or max_duration_in_force())
    lines.raise_errors()
    return _structure(plain, marks, pauses, lines)


def parse_script_bytes(data: bytes, source: str = "<script>", *, max_duration_ms: int | None = None) -> Script:
    """Parse UTF-8 bytes (a leading BOM is ignored).

    Raises:
        ScriptError: invalid UTF-8 (at the line and column of the bad byte) or any script error.
    """
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        good = data[: e.start].decode("utf-8")
        lines = _Lines(good, source)
        lines.error(len(good), f"invalid UTF-8 at byte {e.start}: {e.reason}", excerpt=False)
        raise ScriptError(lines.errors) from None
    return parse_script(text, source, max_duration_ms=max_duration_ms)


def read_script(path: str, *, max_duration_ms: int | None = None) -> Script:
    """Read and parse a script file (``-`` = stdin)."""
    return parse_script_bytes(read_input_bytes(path), display_name(path), max_duration_ms=max_duration_ms)


def parse_sentence_texts(
    texts: Sequence[str | int], source: str = "<ttsi>", *, max_duration_ms: int | None = None
) -> Script:
    """A script whose sentences are exactly ``texts``: marked sentence texts (e.g. from TTSI) or, as an int,
    the duration in ms of a pause sentence.

    Each text becomes one sentence, even when it holds sentence-ending punctuation inside.  The pauses may
    add up to ``max_duration_ms`` (None: the cap in force); the words, bookmarks and sentences are counted
    against the caps of one script.
    """
    builder = ScriptBuilder(source, max_duration_ms=max_duration_ms)
    for item in texts:
        builder.add(item)
    return builder.script()


class ScriptBuilder:
    """A script built one sentence at a time, as :func:`parse_sentence_texts` builds it from all of them.

    Each :meth:`add` parses one marked sentence text (or takes a pause's ms) and gives the sentence with
    the script-wide word, bookmark and sentence indices it has in the whole script; :meth:`script` is the
    script so far.  The caps of one script (sentences, words, bookmarks, the pauses' duration) are counted
    across the sentences added.
    """

    def __init__(self, source: str = "<ttsi>", *, max_duration_ms: int | None = None, keep: bool = True) -> None:
        self.source = source
        self._cap = max_duration_ms or max_duration_in_force()
        self.keep = keep  # False: sentences are given, not kept (a receiver's: memory stays flat)
        self._pieces: list[str] = []
        self._size = 0  # characters in the plain text so far
        self._sentences: list[Sentence] = []
        self.count = 0
        self._bookmarks = self._words = self._paused = 0

    @property
    def sentences(self) -> tuple[Sentence, ...]:
        return tuple(self._sentences)

    def add(self, item: str | int) -> Sentence:
        """Append one sentence: a marked text (one sentence even with sentence ends inside) or a pause in ms.

        Raises:
            ScriptError: the text has errors or a ``<PAUSE>``, a bad pause, or a cap of one script is passed.
        """
        k = self.count
        where = f"{self.source}[sentence {k}]"
        if k == MAX_SENTENCES:
            raise ScriptError([Diagnostic(f"more than {MAX_SENTENCES:,} sentences (the cap of a script)", 1, 1, where)])
        size = self._size
        if isinstance(item, int):
            if not 1 <= item <= MAX_PAUSE_MS:
                raise ScriptError([Diagnostic(f"pause must be 1..{MAX_PAUSE_MS} ms, found {item}", 1, 1, where)])
            self._paused += item
            if self._paused > self._cap:
                what = f"the silence sentences add up to {duration_text(self._paused)} here"
                raise ScriptError([Diagnostic(over_duration_message(what, self._cap), 1, 1, where)])
            pause = Sentence(k, "", size, size, (), (), pause_ms=item)
            self._keep(pause)
            return pause
        part = parse_script(item, where, max_duration_ms=self._cap)
        if any(s.pause_ms is not None for s in part.sentences):
            raise ScriptError([Diagnostic("a <PAUSE> cannot be inside a sentence text", 1, 1, part.source)])
        words_seen, bookmarks_seen = self._words, self._bookmarks
        if words_seen + len(part.words) > MAX_WORDS or bookmarks_seen + len(part.bookmarks) > MAX_BOOKMARKS:
            what = "words" if words_seen + len(part.words) > MAX_WORDS else "bookmarks"
            cap_of = MAX_WORDS if what == "words" else MAX_BOOKMARKS
            raise ScriptError([Diagnostic(f"more than {cap_of:,} {what} (the cap of a script)", 1, 1, where)])
        base = size + (1 if size else 0)
        if self.keep:
            self._pieces += [" ", part.text] if size else [part.text]
        self._size = base + len(part.text)
        words = tuple(Word(w.text, w.start + base, w.end + base, words_seen + j, k) for j, w in enumerate(part.words))
        marks = tuple(
            replace(
                b,
                index=bookmarks_seen + j,
                offset=b.offset + base,
                sentence=k,
                word=None if b.word is None else b.word + words_seen,
            )
            for j, b in enumerate(part.bookmarks)
        )
        start = part.sentences[0].start if part.sentences else 0
        end = part.sentences[-1].end if part.sentences else 0
        sentence = Sentence(k, part.text[start:end], base + start, base + end, words, marks)
        self._keep(sentence)
        self._bookmarks += len(marks)
        self._words += len(words)
        return sentence

    def _keep(self, sentence: Sentence) -> None:
        self.count += 1
        if self.keep:
            self._sentences.append(sentence)

    def script(self) -> Script:
        """The script of the sentences added so far.

        Raises:
            UsageError: a builder that does not keep its sentences.
        """
        if not self.keep:
            raise UsageError("this script builder keeps no sentences (keep=False)")
        return Script("".join(self._pieces), tuple(self._sentences), self.source)


def _source_offset(text: str, target: int) -> int:
    """The offset in the source ``text`` of plain-text offset ``target``: the inverse of :func:`_lex`'s
    offsets, for locating an error found in the plain text (a script without lexical errors)."""
    i, size, n = 0, 0, len(text)
    while i < n:
        run = _PLAIN_RUN.match(text, i)
        if run is not None:
            if size + run.end() - i > target:
                return i + target - size
            size += run.end() - i
            i = run.end()
        elif text[i] == "\\" and i + 1 < n and text[i + 1] in "<\\":
            if size == target:
                return i
            size += 1
            i += 2
        elif text[i] == "<":
            found = _TAG_STOP.search(text, i + 1)
            i = n if found is None else found.start() + 1
        else:
            if size == target:
                return i
            size += 1
            i += 1
    return n
