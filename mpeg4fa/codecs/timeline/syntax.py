"""The timeline stream's syntax: a private elementary stream of mpeg4fa (project decision, spec_notes.md
"Timeline stream").

The default TTSI stream carries only the verified syntax (text with bookmarks).  What a decoder needs to
reproduce the encoder's face without the encoder's TTS (phoneme, word and bookmark times) travels here, one
access unit per script sentence beside the TTSI access unit of that sentence, where a standard TTSI decoder
never looks (objectTypeIndication 0xC0 / streamType 0x20: user private, ``systems/kinds.py``)::

    Timeline_Config() {                 the decoder specific info
        magic                  32       'm4ft'
        version                 8       1
    }
    Timeline_Sentence() {               one access unit
        TTS_Sentence_ID        10       the TTSI sentence it times
        Phonemes_Tile           1       1: each phoneme starts where the one before ends (the first at
                                        Sentence_Start), and Phoneme_Start is not sent
        Short_Times             1       1: every time within the sentence is below 0xFFFF, and T = 16; else 24
        reserved                4       0
        Sentence_Start         32       ms from the start of the speech
        Sentence_Duration      32       ms
        Gap_After              32       ms from the sentence's end to the next one's start (after the last
                                        sentence: to the end of the speech)
        Number_of_Phonemes     16
        for each phoneme:
            Phoneme_Start       T       ms from Sentence_Start (only if !Phonemes_Tile)
            Phoneme_Duration    T       ms
            Symbol_Length       8
            Phoneme_Symbol     8 x Symbol_Length   IPA, UTF-8; empty for a pause
        Number_of_Words        16       0, or the sentence's words in order
        for each word:
            Word_Start          T       ms from Sentence_Start
            Word_End            T
        Number_of_Bookmarks    16       the sentence's bookmarks in order
        for each bookmark:
            Bookmark_Time       T       ms from Sentence_Start; all ones (2^T - 1): the TTS reported none
    }

All fields are byte multiples, so every access unit is whole bytes.  The encoder sets both flags whenever
the sentence allows (espeak-ng's phonemes tile every sentence), which halves the stream.  Each function runs for reading and for
writing through :class:`~mpeg4fa.bits.syntax_io.SyntaxIO`, as the TTSI and FBA syntax does.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...bits import BitReader, BitWriter
from ...bits.syntax_io import ElementSink, SyntaxIO, SyntaxReader, SyntaxWriter, need_bits
from ...errors import InputError

__all__ = [
    "LONG_BITS",
    "MAGIC",
    "MAX_COUNT",
    "MAX_OFFSET",
    "MAX_SENTENCE_MS",
    "MAX_SYMBOL_BYTES",
    "SHORT_BITS",
    "UNREPORTED",
    "VERSION",
    "PhonemeSpan",
    "TimelineSentence",
    "read_timeline_config",
    "read_timeline_sentence",
    "timeline_config",
    "timeline_sentence",
    "write_timeline_config",
    "write_timeline_sentence",
]

MAGIC = b"m4ft"
VERSION = 1
MAX_COUNT = (1 << 16) - 1  # Number_of_Phonemes / _Words / _Bookmarks
MAX_OFFSET = (1 << 24) - 2  # a time within a sentence: 4 h 39 min (0xFFFFFF is UNREPORTED)
SHORT_BITS, LONG_BITS = 16, 24  # T with Short_Times 1 / 0
MAX_SENTENCE_MS = (1 << 32) - 1
MAX_SYMBOL_BYTES = (1 << 8) - 1
UNREPORTED = (1 << 24) - 1


@dataclass(frozen=True, slots=True)
class PhonemeSpan:
    symbol: str  # IPA; "" for a pause
    start_ms: int  # from the sentence's start
    duration_ms: int


@dataclass(frozen=True, slots=True)
class TimelineSentence:
    """Timeline_Sentence(): the times of one script sentence, relative to its start."""

    tts_sentence_id: int = 0
    start_ms: int = 0
    duration_ms: int = 0
    gap_after_ms: int = 0
    phonemes: tuple[PhonemeSpan, ...] = ()
    words: tuple[tuple[int, int], ...] = ()  # (start, end)
    bookmarks: tuple[int | None, ...] = ()  # None: not reported

    @property
    def phonemes_tile(self) -> bool:
        """Each phoneme starts where the one before ends, the first at the sentence's start."""
        clock = 0
        for p in self.phonemes:
            if p.start_ms != clock:
                return False
            clock += p.duration_ms
        return True

    @property
    def short_times(self) -> bool:
        """Every time sent fits 16 bits below the unreported value (Short_Times)."""
        times = [t for p in self.phonemes for t in (p.start_ms, p.duration_ms)]
        times += [t for w in self.words for t in w] + [t for t in self.bookmarks if t is not None]
        return all(t < (1 << SHORT_BITS) - 1 for t in times)


def timeline_config(io: SyntaxIO) -> int:
    """Timeline_Config(): the magic and the version; returns the version."""
    io.path.append("Timeline_Config")
    magic = io.bytes_("magic", 4, MAGIC)
    if magic != MAGIC:
        raise io.error(f"expected the magic 'm4ft', found {magic!r}", bit=io.tell() - 32, name="magic")
    version = io.u("version", 8, VERSION)
    if version != VERSION:
        raise io.error(f"version {version} is not one mpeg4fa reads (1)", bit=io.tell() - 8, name="version")
    io.path.pop()
    return version


def timeline_sentence(io: SyntaxIO, s: TimelineSentence) -> TimelineSentence:
    """Timeline_Sentence() (module docstring)."""
    io.path.append("Timeline_Sentence")
    sentence_id = io.u("TTS_Sentence_ID", 10, s.tts_sentence_id)
    tile = io.flag("Phonemes_Tile", io.writing and s.phonemes_tile)
    short = io.flag("Short_Times", io.writing and s.short_times)
    if io.u("reserved", 4, 0) != 0:
        raise io.error("reserved bits must be 0", bit=io.tell() - 4, name="reserved")
    width = SHORT_BITS if short else LONG_BITS
    unreported = (1 << width) - 1
    start = io.u("Sentence_Start", 32, s.start_ms)
    duration = io.u("Sentence_Duration", 32, s.duration_ms)
    gap = io.u("Gap_After", 32, s.gap_after_ms)
    count = io.u("Number_of_Phonemes", 16, len(s.phonemes))
    need_bits(io, count, width * (1 if tile else 2) + 8, "Number_of_Phonemes")
    phonemes = []
    clock = 0
    for k in range(count):
        given = s.phonemes[k] if io.writing else PhonemeSpan("", 0, 0)
        io.path.append(f"phoneme[{k}]")
        p_start = clock if tile else io.u("Phoneme_Start", width, given.start_ms)
        p_duration = io.u("Phoneme_Duration", width, given.duration_ms)
        clock = p_start + p_duration
        raw = given.symbol.encode("utf-8")
        length = io.u("Symbol_Length", 8, len(raw))
        need_bits(io, length, 8, "Symbol_Length")
        raw = io.bytes_("Phoneme_Symbol", length, raw)
        try:
            symbol = raw.decode("utf-8")
        except UnicodeDecodeError as e:
            raise io.error(f"not UTF-8 at byte {e.start} of the symbol", name="Phoneme_Symbol") from None
        if any(c.isspace() or c < " " for c in symbol):
            raise io.error("a phoneme symbol holds a space or a control character", name="Phoneme_Symbol")
        io.path.pop()
        phonemes.append(PhonemeSpan(symbol, p_start, p_duration))
    count = io.u("Number_of_Words", 16, len(s.words))
    need_bits(io, count, 2 * width, "Number_of_Words")
    words = []
    for k in range(count):
        span = s.words[k] if io.writing else (0, 0)
        io.path.append(f"word[{k}]")
        a, b = io.u("Word_Start", width, span[0]), io.u("Word_End", width, span[1])
        if a > b:
            raise io.error(
                f"the word ends at {b} ms, before its start at {a} ms", bit=io.tell() - width, name="Word_End"
            )
        io.path.pop()
        words.append((a, b))
    count = io.u("Number_of_Bookmarks", 16, len(s.bookmarks))
    need_bits(io, count, width, "Number_of_Bookmarks")
    marks: list[int | None] = []
    for k in range(count):
        given_mark = s.bookmarks[k] if io.writing else 0
        t = io.u(f"Bookmark_Time[{k}]", width, unreported if given_mark is None else given_mark)
        marks.append(None if t == unreported else t)
    io.path.pop()
    return TimelineSentence(sentence_id, start, duration, gap, tuple(phonemes), tuple(words), tuple(marks))


def write_timeline_config() -> bytes:
    w = BitWriter()
    timeline_config(SyntaxWriter(w))
    return w.getvalue()


def read_timeline_config(data: bytes, source: str = "<timeline config>", trace: ElementSink | None = None) -> int:
    """Parse the decoder specific info; returns its version.

    Raises:
        InputError: not the magic, another version, bytes after it.
    """
    reader = SyntaxReader(BitReader(data, source), trace)
    version = timeline_config(reader)
    _end(reader, "Timeline_Config")
    return version


def write_timeline_sentence(sentence: TimelineSentence) -> bytes:
    w = BitWriter()
    timeline_sentence(SyntaxWriter(w), sentence)
    return w.getvalue()


def read_timeline_sentence(
    data: bytes, source: str = "<timeline>", trace: ElementSink | None = None
) -> TimelineSentence:
    """Parse one access unit.

    Raises:
        InputError: truncated, malformed, or followed by extra bytes.
    """
    reader = SyntaxReader(BitReader(data, source), trace)
    sentence = timeline_sentence(reader, TimelineSentence())
    _end(reader, "Timeline_Sentence")
    return sentence


def _end(reader: SyntaxReader, what: str) -> None:
    if reader.bits.remaining():
        raise InputError(
            f"{reader.bits.remaining() // 8} byte(s) after the {what}",
            source=reader.source,
            bit=reader.tell(),
            path=[what],
        )
