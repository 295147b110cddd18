"""The coding of Phoneme_Symbols: how phonemes, bookmark times and word times travel in TTSI prosody.

The standard says phonemes are "international phonetic symbols" but its coding table is not in our sources
(ttsi.md s1.2, unknown).  Project decision, so that the decoder recovers exactly the timeline the encoder's
TTS produced without running a TTS:

    Phoneme_Symbols := PHONEMES "|" BOOKMARKS "|" WORDS    (UTF-8 tokens, each pair separated by one space)
    PHONEMES  := IPA names as the timeline has them, the pause "" written "_"   (Number_of_Phonemes tokens;
                 their durations are Dur_each_Phoneme)
    BOOKMARKS := one time in ms per bookmark of the sentence, in order
    WORDS     := "start-end" in ms per word of the sentence, in order

Times are relative to the start of the sentence.  A sentence too long for one access unit is split over
several with the same TTS_Sentence_ID: the decoder concatenates their texts, phonemes, bookmarks and words.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ...errors import InputError, UsageError

__all__ = ["PAUSE_TOKEN", "SEPARATOR", "ProsodyPart", "format_symbols", "parse_symbols"]

PAUSE_TOKEN = "_"
SEPARATOR = "|"
_NUMBER = re.compile(r"^\d{1,9}$")
_SPAN = re.compile(r"^(\d{1,9})-(\d{1,9})$")


@dataclass(frozen=True, slots=True)
class ProsodyPart:
    """What one access unit's Phoneme_Symbols carries (its share of a sentence)."""

    symbols: tuple[str, ...] = ()
    bookmarks_ms: tuple[int, ...] = ()
    words_ms: tuple[tuple[int, int], ...] = ()


def _token(symbol: str) -> str:
    if symbol == "":
        return PAUSE_TOKEN
    if symbol in (PAUSE_TOKEN, SEPARATOR) or any(c.isspace() for c in symbol):
        raise UsageError(f"phoneme symbol {symbol!r} cannot be carried in TTSI (space, '_' or '|')")
    return symbol


def format_symbols(part: ProsodyPart) -> bytes:
    tokens = [_token(s) for s in part.symbols] + [SEPARATOR] + [str(t) for t in part.bookmarks_ms]
    tokens += [SEPARATOR] + [f"{a}-{b}" for a, b in part.words_ms]
    return " ".join(tokens).encode("utf-8")


def parse_symbols(data: bytes, count: int, source: str, path: list[str]) -> ProsodyPart:
    """Parse one Phoneme_Symbols field holding ``count`` phonemes.

    Raises:
        InputError: not UTF-8, not three sections, a phoneme count that differs from Number_of_Phonemes,
            malformed times.
    """

    def fail(message: str) -> InputError:
        return InputError(message, source=source, path=[*path, "Phoneme_Symbols"])

    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise fail(f"not UTF-8 at byte {e.start} of Phoneme_Symbols") from None
    tokens = text.split(" ") if text else []
    seps = [i for i, t in enumerate(tokens) if t == SEPARATOR]
    if len(seps) != 2:
        raise fail(f"expected 'phonemes | bookmarks | words', found {len(seps)} separator(s)")
    phon, marks, words = tokens[: seps[0]], tokens[seps[0] + 1 : seps[1]], tokens[seps[1] + 1 :]
    if len(phon) != count:
        raise fail(f"Number_of_Phonemes is {count} but Phoneme_Symbols lists {len(phon)}")
    if any(t == "" for t in phon):
        raise fail("an empty phoneme symbol (the pause is written '_')")
    symbols = tuple("" if t == PAUSE_TOKEN else t for t in phon)
    bad = next((t for t in marks if not _NUMBER.match(t)), None)
    if bad is not None:
        raise fail(f"bookmark time must be a number of ms, found {bad[:20]!r}")
    spans = []
    for t in words:
        m = _SPAN.match(t)
        if m is None or int(m.group(1)) > int(m.group(2)):
            raise fail(f"word time must be 'start-end' in ms, found {t[:20]!r}")
        spans.append((int(m.group(1)), int(m.group(2))))
    return ProsodyPart(symbols, tuple(int(t) for t in marks), tuple(spans))
