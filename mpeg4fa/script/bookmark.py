"""The bookmark ``<FAP n (s) a T>`` of the paper, section 3, and its validation rules.

FAP number n, expression s only when n = 2, amplitude a (target value, in the FAP's unit), transition time
T in ms.  Rules beyond the paper are project decisions recorded in spec_notes.md ("Script language").
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..face.tables import EXPRESSIONS, NUM_FAPS, fap

__all__ = ["MAX_INTENSITY", "MAX_TRANSITION_MS", "Bookmark", "validate_bookmark"]

MAX_TRANSITION_MS = 60_000
"""The longest transition a bookmark may ask for (one minute; the paper's are below 1 s)."""

MAX_INTENSITY = 63
"""FAP 2 expression intensity range 0..63 (fba.md s4)."""


@dataclass(frozen=True, slots=True)
class Bookmark:
    """One parsed bookmark and where it stands in the script.

    ``offset`` is in :attr:`Script.text` (bookmarks removed, escapes resolved); ``word`` is the global index
    of the word the bookmark precedes, or is inside when ``inside_word`` (the speech layer then snaps it to
    that word's start); None when nothing follows in its sentence.
    """

    fap: int
    amplitude: int
    transition_ms: int
    expression: int | None = None
    index: int = 0
    offset: int = 0
    sentence: int = 0
    word: int | None = None
    inside_word: bool = False
    line: int = field(default=0, compare=False)
    column: int = field(default=0, compare=False)

    @property
    def track(self) -> tuple[int, int]:
        """The amplitude track this bookmark drives: (FAP, expression) with expression 0 for n != 2."""
        return (self.fap, self.expression or 0)

    def canonical(self) -> str:
        """``<FAP 2 1 40 500>`` or ``<FAP 31 120 300>``: the one spelling mpeg4fa writes."""
        parts = [str(self.fap)]
        if self.expression is not None:
            parts.append(str(self.expression))
        parts += [str(self.amplitude), str(self.transition_ms)]
        return f"<FAP {' '.join(parts)}>"


def validate_bookmark(n: int, s: int | None, a: int, t: int) -> list[tuple[int, str]]:
    """The problems of bookmark (n, s, a, T) as (argument position 0..3, message) pairs; [] when valid.

    Position 0 is n, 1 is s, 2 is a, 3 is T, so a caller can point at the offending number.
    """
    problems: list[tuple[int, str]] = []
    if n == 1:
        return [(0, "FAP 1 (viseme) is driven by the speech, not by bookmarks; bookmarks take FAPs 2..68")]
    if not 2 <= n <= NUM_FAPS:
        return [(0, f"no FAP {n}: bookmarks take FAP numbers 2..{NUM_FAPS}")]
    if n == 2:
        if s is None:
            problems.append((1, "FAP 2 needs an expression: <FAP 2 s a T> with s in 1..6"))
        elif not 1 <= s <= len(EXPRESSIONS) - 1:
            problems.append((1, f"expression must be 1..{len(EXPRESSIONS) - 1} (1 joy .. 6 surprise), found {s}"))
        if not 0 <= a <= MAX_INTENSITY:
            problems.append((2, f"expression intensity must be 0..{MAX_INTENSITY}, found {a}"))
    else:
        if s is not None:
            problems.append((1, f"only FAP 2 takes an expression; write <FAP {n} a T>"))
        info = fap(n)
        low, high = info.value_range()
        if not low <= a <= high:
            kind = "unidirectional" if info.unidirectional else "bidirectional"
            problems.append((2, f"FAP {n} ({info.name}, {kind}) amplitude must be {low}..{high}, found {a}"))
    if not 0 <= t <= MAX_TRANSITION_MS:
        problems.append((3, f"transition time must be 0..{MAX_TRANSITION_MS} ms, found {t}"))
    return problems
