"""Access units: the unit every container in :mod:`mpeg4fa.systems` stores and every codec produces.

An access unit (ISO/IEC 14496-1 §3 "access unit": the smallest individually accessible part of an
elementary stream with a time stamp) is one TTS_Sentence of a TTSI stream, one fba_object_plane of an FBA
stream or one sentence's speech timeline of mpeg4fa's private timeline stream.  Time stamps are integers on
the stream's time base; :meth:`AccessUnit.rescale` moves them to another time base only when that is exact,
so no container conversion rounds a time stamp silently.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from fractions import Fraction
from typing import Literal

from ..errors import UsageError

__all__ = ["STREAM_KINDS", "AccessUnit", "StreamKind", "interleave"]

StreamKind = Literal["ttsi", "fba", "timeline"]
STREAM_KINDS: tuple[StreamKind, ...] = ("ttsi", "fba", "timeline")


@dataclass(frozen=True, slots=True)
class AccessUnit:
    """One access unit.

    Attributes:
        stream: ``"ttsi"``, ``"fba"`` or ``"timeline"`` (a user-private stream: the exact phoneme, bookmark
            and word times of one sentence, so that a decoder can reproduce the encoder's face).
        dts: decoding time stamp, in ticks of ``time_base``.
        cts: composition time stamp, in ticks of ``time_base``.
        duration: in ticks of ``time_base`` (0 is allowed).
        time_base: seconds per tick, e.g. ``Fraction(1, 1000)`` for TTSI and the timeline,
            ``Fraction(1001, 30000)`` for an FBA stream at 29.97 frames per second with one tick per frame.
        random_access: the unit can be decoded without any earlier one (an FBA I plane; every TTS_Sentence).
        payload: the access unit's bytes, exactly as the codec wrote them.
    """

    stream: StreamKind
    dts: int
    cts: int
    duration: int
    time_base: Fraction
    random_access: bool
    payload: bytes

    def __post_init__(self) -> None:
        if self.stream not in STREAM_KINDS:
            raise UsageError(f"stream must be one of {STREAM_KINDS}, not {self.stream!r}")
        for name in ("dts", "cts", "duration"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 0:
                raise UsageError(f"{name} must be an int >= 0, not {value!r}")
        if not isinstance(self.time_base, Fraction) or self.time_base.numerator <= 0:  # (a Fraction's sign)
            raise UsageError(f"time_base must be a positive Fraction, not {self.time_base!r}")
        if not isinstance(self.payload, bytes):
            if isinstance(self.payload, (bytearray, memoryview)):
                object.__setattr__(self, "payload", bytes(self.payload))  # frozen: normalise once here
            else:
                raise UsageError(f"payload must be bytes, not {type(self.payload).__name__}")

    @property
    def dts_seconds(self) -> Fraction:
        return self.dts * self.time_base

    @property
    def cts_seconds(self) -> Fraction:
        return self.cts * self.time_base

    @property
    def duration_seconds(self) -> Fraction:
        return self.duration * self.time_base

    def rescale(self, time_base: Fraction) -> AccessUnit:
        """The same unit with its time stamps on ``time_base``.

        Raises:
            UsageError: a time stamp or the duration is not a whole number of ticks of ``time_base``.
        """
        if time_base == self.time_base:
            return self
        ratio = self.time_base / time_base
        values = []
        for name in ("dts", "cts", "duration"):
            scaled = getattr(self, name) * ratio
            if scaled.denominator != 1:
                raise UsageError(
                    f"{self.stream} {name} {getattr(self, name)} x {self.time_base} s is not a "
                    f"whole number of {time_base} s ticks"
                )
            values.append(int(scaled))
        return AccessUnit(self.stream, values[0], values[1], values[2], time_base, self.random_access, self.payload)


def interleave(tracks: Iterable[Iterable[AccessUnit]]) -> list[AccessUnit]:
    """All units of all ``tracks`` in decoding order: by (dts in seconds, stream name), exactly.

    Fractions make the order exact across time bases (a ms TTSI clock against a 30000/1001 FBA clock);
    the stable sort keeps units of one stream with equal keys in their given order.  At one time the names
    put ``fba`` first, then ``timeline``, then ``ttsi``: a sentence's timeline comes before the sentence, so a
    streaming decoder has it when the sentence arrives.
    """
    units = [au for track in tracks for au in track]
    return sorted(units, key=lambda au: (au.dts_seconds, au.stream))
