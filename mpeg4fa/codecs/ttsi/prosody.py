"""The coding of Phoneme_Symbols: the phoneme symbols of TTSI prosody.

The standard says phonemes are "international phonetic symbols" but its coding table is not in our sources
(ttsi.md s1.2, unknown), and the prosody fields' widths after F0_Contour_Enable are reconstructed, not
verified (syntax.py).  Prosody is therefore an explicit encoder option (``--prosody``), off by default.
Project decision for its symbols:

    Phoneme_Symbols := IPA names as the timeline has them, the pause "" written "_", separated by one space
                       (Number_of_Phonemes tokens; their durations are Dur_each_Phoneme)

Phoneme symbols only: the bookmark and word times that let the VTTS path reproduce the encoder's face
travel in the timeline stream (``codecs/timeline``), outside every standard field.

mpeg4fa 0.1 wrote ``PHONEMES "|" BOOKMARKS "|" WORDS`` here (bookmark times and "start-end" word spans in
ms from the sentence's start).  The decoder still reads that coding, recognised by its two ``|`` tokens (a
phoneme symbol never is ``|``), as the exact timeline it is, with a note.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ...errors import InputError, UsageError

__all__ = ["PAUSE_TOKEN", "SEPARATOR", "ProsodyPart", "format_symbols", "parse_symbols", "symbol_size"]

PAUSE_TOKEN = "_"
SEPARATOR = "|"
_NUMBER = re.compile(r"^\d{1,9}$")
_SPAN = re.compile(r"^(\d{1,9})-(\d{1,9})$")


@dataclass(frozen=True, slots=True)
class ProsodyPart:
    """What one access unit's Phoneme_Symbols carries (its share of a sentence)."""

    symbols: tuple[str, ...] = ()
    bookmarks_ms: tuple[int, ...] = ()  # the 0.1 coding only
    words_ms: tuple[tuple[int, int], ...] = ()  # the 0.1 coding only
    legacy: bool = False  # the 0.1 coding (phonemes | bookmarks | words)


def _token(symbol: str) -> str:
    if symbol == "":
        return PAUSE_TOKEN
    if symbol in (PAUSE_TOKEN, SEPARATOR) or any(c.isspace() for c in symbol):
        raise UsageError(f"phoneme symbol {symbol!r} cannot be carried in TTSI (space, '_' or '|')")
    return symbol


def format_symbols(symbols: tuple[str, ...] | list[str]) -> bytes:
    """Phoneme_Symbols of these phonemes."""
    return " ".join(_token(s) for s in symbols).encode("utf-8")


def symbol_size(symbol: str) -> int:
    """The bytes ``symbol`` takes in Phoneme_Symbols, without its separating space."""
    return len(_token(symbol).encode("utf-8"))


def parse_symbols(data: bytes, count: int, source: str, path: list[str]) -> ProsodyPart:
    """Parse one Phoneme_Symbols field holding ``count`` phonemes.

    Raises:
        InputError: not UTF-8, a phoneme count that differs from Number_of_Phonemes, an empty symbol; in the
            0.1 coding malformed times.
    """

    def fail(message: str) -> InputError:
        return InputError(message, source=source, path=[*path, "Phoneme_Symbols"])

    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise fail(f"not UTF-8 at byte {e.start} of Phoneme_Symbols") from None
    tokens = text.split(" ") if text else []
    seps = [i for i, t in enumerate(tokens) if t == SEPARATOR]
    if not seps:
        phon, marks, words = tokens, [], []
    elif len(seps) == 2:  # mpeg4fa 0.1
        phon, marks, words = tokens[: seps[0]], tokens[seps[0] + 1 : seps[1]], tokens[seps[1] + 1 :]
    else:
        raise fail(f"expected phoneme symbols (or 0.1's 'phonemes | bookmarks | words'), found {len(seps)} '|'")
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
    return ProsodyPart(symbols, tuple(int(t) for t in marks), tuple(spans), bool(seps))
