"""What every table reader returns, and the arguments they share; below :mod:`.io` and the format modules.

:mod:`.io` picks a format module by name and re-exports these; the format modules (:mod:`.fapfile`,
:mod:`.csvio`, :mod:`.jsonio`, :mod:`.npzio`) import them from here, never from :mod:`.io`.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from ..errors import UsageError
from .fap_table import FapTable

__all__ = ["FRAME_NUMBER_MODES", "FpsLike", "LoadedTable", "check_frame_numbers"]

FRAME_NUMBER_MODES: tuple[str, ...] = ("auto", "index0", "index1", "ms")

FpsLike = Fraction | int | str


@dataclass(frozen=True)
class LoadedTable:
    """A table read from a file, with the reader's interpretations and the .fap header name (if any)."""

    table: FapTable
    notes: tuple[str, ...] = ()
    name: str | None = None


def check_frame_numbers(frame_numbers: str) -> None:
    """Raise UsageError unless ``frame_numbers`` is one of :data:`FRAME_NUMBER_MODES`."""
    if frame_numbers not in FRAME_NUMBER_MODES:
        raise UsageError(f"frame_numbers must be one of {', '.join(FRAME_NUMBER_MODES)}, got {frame_numbers!r}")
