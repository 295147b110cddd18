"""Frame rate and time code of the face temporal header (fba.md s6 [VD] decode_frame_rate, PTS).

``rate = frame_rate + seconds / 16``, times 1000/1001 when ``frequency_offset`` is 1, computed with exact
fractions (the reference decoder's ``(1000 / 1001)`` is integer division and yields 0: not copied).
"""

from __future__ import annotations

from fractions import Fraction
from functools import lru_cache

from ...errors import InputError

__all__ = ["TimeCode", "fields_from_fps", "fps_from_fields", "time_code_for", "time_code_seconds"]

_NTSC = Fraction(1000, 1001)

TimeCode = tuple[int, int, int]
"""(time_code_hours, time_code_minutes, time_code_seconds)."""


@lru_cache(maxsize=256, typed=True)  # every I plane sends its rate: the same Fraction, made once
def fps_from_fields(frame_rate: int, seconds: int, frequency_offset: int) -> Fraction:
    """The exact rate that ``frame_rate``/``seconds``/``frequency_offset`` encode (may be 0)."""
    rate = frame_rate + Fraction(seconds, 16)
    return rate * _NTSC if frequency_offset else rate


def fields_from_fps(fps: Fraction) -> tuple[int, int, int]:
    """``(frame_rate, seconds, frequency_offset)`` for ``fps``; the offset form only when needed.

    Raises:
        InputError: the rate is not ``(F + S/16)`` or ``(F + S/16) * 1000/1001`` with F 0..255, S 0..15.
    """
    for offset, base in ((0, fps), (1, fps / _NTSC)):
        sixteenths = base * 16
        if sixteenths.denominator == 1 and 0 < sixteenths <= 255 * 16 + 15:
            whole, frac = divmod(int(sixteenths), 16)
            return whole, frac, offset
    raise InputError(
        f"the FBA frame-rate syntax cannot express {fps} fps: it codes (F + S/16) fps, optionally "
        f"x 1000/1001, with F 0..255 and S 0..15",
        hint="resample the table to a rate such as 25, 30000/1001 or 12.5 (convert --fps)",
    )


def time_code_for(seconds: Fraction) -> TimeCode:
    """The time code (whole seconds, truncated) of a presentation time.

    Raises:
        InputError: the time is not below 24 hours.
    """
    total = int(seconds)  # times are >= 0, so int() truncates toward the earlier second
    if total >= 24 * 3600:
        raise InputError(f"a time code cannot express {seconds} s (24 hours or more)")
    return total // 3600, total // 60 % 60, total % 60


def time_code_seconds(tc: TimeCode) -> int:
    hours, minutes, secs = tc
    return hours * 3600 + minutes * 60 + secs
