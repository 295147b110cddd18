"""What every table reader returns, and the arguments they share; below :mod:`.io` and the format modules.

:mod:`.io` picks a format module by name and re-exports these; the format modules (:mod:`.fapfile`,
:mod:`.csvio`, :mod:`.jsonio`, :mod:`.npzio`) import them from here, never from :mod:`.io`.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from .fap_table import FapTable

__all__ = ["FRAME_NUMBER_MODES", "FpsLike", "LoadedTable"]

FRAME_NUMBER_MODES: tuple[str, ...] = ("auto", "index0", "index1", "ms")

FpsLike = Fraction | int | str


@dataclass(frozen=True)
class LoadedTable:
    """A table read from a file, with the reader's interpretations and the .fap header name (if any)."""

    table: FapTable
    notes: tuple[str, ...] = ()
    name: str | None = None
