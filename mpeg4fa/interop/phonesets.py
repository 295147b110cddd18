"""Phone sets of other engines to IPA, so the converter's IPA viseme table applies to their phonemes.

- ``sampa`` (``data/sampa.csv``): SAMPA / X-SAMPA, split by longest match (``aI`` -> ``aɪ``, ``tS`` -> ``tʃ``,
  ``A:`` -> ``ɑː``); MBROLA voices and MaryTTS use SAMPA-like sets.
- ``arpabet`` (``data/arpabet.csv``): whole names, case-insensitive, stress digits stripped (``AY1`` ->
  ``aɪ``); Festival's radio/CMU set.
- ``ipa``: already IPA, passed through.

Pause names (``_``, ``pau``, ``sil``, ``h#`` ...) become ``""``, the timeline's pause.  Characters (SAMPA) or
names (ARPAbet) the table lacks are kept as they are and reported, so the caller can note them; the
converter then treats what it cannot read as transparent.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from ..errors import UsageError
from ._data import rows

__all__ = ["ARPABET", "PHONE_SETS", "SAMPA", "to_ipa"]

SAMPA: Mapping[str, str] = MappingProxyType({r["sampa"]: r["ipa"] for r in rows("sampa.csv")})
ARPABET: Mapping[str, str] = MappingProxyType({r["arpabet"]: r["ipa"] for r in rows("arpabet.csv")})
PHONE_SETS: tuple[str, ...] = ("sampa", "arpabet", "ipa")

_LONGEST = max(len(s) for s in SAMPA)
# Rows with an empty IPA are pauses, except the marks that merely carry no shape of their own.
_PAUSES = frozenset(r["sampa"] for r in rows("sampa.csv") if r["note"].startswith("pause"))


def _sampa(name: str) -> tuple[str, tuple[str, ...]]:
    if name in _PAUSES:
        return "", ()
    out: list[str] = []
    unknown: list[str] = []
    i = 0
    while i < len(name):
        for size in range(min(_LONGEST, len(name) - i), 0, -1):
            ipa = SAMPA.get(name[i : i + size])
            if ipa is not None:
                out.append(ipa)
                i += size
                break
        else:
            unknown.append(name[i])
            out.append(name[i])
            i += 1
    text = "".join(out)
    if not text:  # only stress or syllable marks: not a pause, and nothing to show
        return name, (name,)
    return text, tuple(unknown)


def _arpabet(name: str) -> tuple[str, tuple[str, ...]]:
    key = name.lower().rstrip("012")
    ipa = ARPABET.get(key)
    if ipa is None:
        return name, (name,)
    return ipa, ()


def to_ipa(name: str, phone_set: str) -> tuple[str, tuple[str, ...]]:
    """The IPA of one phone name and what the table did not cover ("" = a pause).

    Raises:
        UsageError: unknown phone set.
    """
    if phone_set == "sampa":
        return _sampa(name)
    if phone_set == "arpabet":
        return _arpabet(name)
    if phone_set == "ipa":
        return name, ()
    raise UsageError(f"unknown phone set {phone_set!r} (expected one of {', '.join(PHONE_SETS)})")
