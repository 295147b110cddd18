"""The SSML document for one sentence: the text escaped, the bookmarks as ``<mark name="bN"/>``.

The script's text is untrusted: only the marks inserted here are markup.  Every ``&`` and ``<`` of the
text is written as an entity, so text such as ``<audio src="x.wav"/>`` or ``&amp;`` is spoken literally,
never interpreted (espeak-ng parses SSML, including ``audio`` and ``voice``: ttsi.md 4.1).  Those two are
all that XML character data needs; quotes and ``>`` stay as they are on purpose: espeak-ng decides
whether punctuation ends a clause by the raw character after it, so ``Stop!&quot;`` is read as "Stop
exclamation mark" where ``Stop!"`` is not (observed, 1.52.0).

Rules (ttsi.md 3.3, 4.3):

- mark names in double quotes (single-quoted names come back with a stray quote, espeak-ng #921);
- a bookmark inside a word goes before that word (a mark inside a word splits it and changes the
  pronunciation), i.e. it is snapped to the word's start;
- a bookmark with nothing after it in its sentence goes at the end of the sentence text;
- one sentence per document, so a sentence-initial mark is at the very start of the text, where
  espeak-ng reports it (at t=0) instead of dropping it after a sentence end (#920).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..script import Script, Sentence

__all__ = ["SentenceDocument", "build_document", "escape_text", "mark_name"]

_ENTITIES = {"&": "&amp;", "<": "&lt;"}
_HEAD = "<speak>"
_TAIL = "</speak>"


def escape_text(text: str) -> str:
    """``text`` as SSML character data: ``&`` and ``<`` as entities, control characters as spaces.

    Control characters never reach the engine: espeak-ng reads U+0001 as the start of an embedded
    command.  (The script parser refuses them anyway.)
    """
    return "".join(_escape_char(c) for c in text)


def _escape_char(c: str) -> str:
    if c in _ENTITIES:
        return _ENTITIES[c]
    code = ord(c)
    if code < 0x20 or 0x7F <= code < 0xA0:
        return " "
    return c


def mark_name(index: int) -> str:
    """The mark name of the script's bookmark ``index``."""
    return f"b{index}"


@dataclass(frozen=True, slots=True)
class SentenceDocument:
    """One sentence as SSML, with where each of its words is in the document.

    ``word_spans[k]`` is the half-open range of document characters (code points, 0-based) that spell the
    sentence's k-th word; espeak-ng reports a word's ``text_position`` as a 1-based index into the same
    characters, markup included (for a word that starts with an entity it points at the entity's ``;``).
    """

    sentence: int
    ssml: str
    word_spans: tuple[tuple[int, int], ...]
    marks: tuple[int, ...]  # the bookmark indices, in document order
    spoken: bool  # False when there is no text to speak (a script of bookmarks only)


def build_document(script: Script, sentence: Sentence) -> SentenceDocument:
    """The SSML document of ``sentence`` (whitespace collapsed, as :attr:`Sentence.normalized_text`).

    Linear in the sentence's characters, words and bookmarks (each bookmark's word is found in the
    sentence's own words by its index, not in the whole script's).
    """
    words = sentence.words
    first = words[0].index if words else 0
    at: dict[int, list[int]] = {}
    for b in sentence.bookmarks:
        # Inside-word bookmarks snap to the word's start; end-of-sentence ones go after the last character.
        if b.word is None:
            where = sentence.end
        else:
            k = b.word - first
            word = words[k] if 0 <= k < len(words) and words[k].index == b.word else script.words[b.word]
            where = word.start
        at.setdefault(where, []).append(b.index)
    starts = {w.start: k for k, w in enumerate(words)}
    ends = {w.end: k for k, w in enumerate(words)}
    span_start: list[int] = [0] * len(words)
    span_end: list[int] = [0] * len(words)
    parts = [_HEAD]
    size = len(_HEAD)
    pending_space = False
    text = sentence.text
    base = sentence.start
    for i, c in enumerate(text + "\0"):
        offset = base + i
        if offset in ends:
            span_end[ends[offset]] = size
        if i == len(text):
            pending_space = False  # no trailing space before the end marks
        elif c.isspace():  # the same characters as the regular expression \s
            pending_space = size > len(_HEAD)
            continue
        if pending_space:
            parts.append(" ")
            size += 1
            pending_space = False
        if offset in at:
            for index in at[offset]:
                mark = f'<mark name="{mark_name(index)}"/>'
                parts.append(mark)
                size += len(mark)
        if i == len(text):
            break
        if offset in starts:
            span_start[starts[offset]] = size
        piece = _escape_char(c)
        parts.append(piece)
        size += len(piece)
    parts.append(_TAIL)
    marks = tuple(i for _, group in sorted(at.items()) for i in group)
    return SentenceDocument(sentence.index, "".join(parts), tuple(zip(span_start, span_end)), marks, bool(text.strip()))
