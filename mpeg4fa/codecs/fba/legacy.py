"""What decoders derived from the MPEG-4 reference software make of a stream's segment ends (issue 18).

Such a decoder ([VD] decoder_reset / bit_out_psc_layer, [VB] adjust_bits; fba.md s7) fills its 16-bit code
register at the start of each arithmetic-coded segment and reads one bit per renormalisation, so at the end
of the segment it has read 14 bits past it, which it then gives back (adjust_bits).  It reads those 14
look-ahead bits through the same stuffing check as the segment's own bits: its zero run (reset at
decoder_reset, broken by every '1', stuffed or not) goes on counting into them.  A segment that ends with
``z`` zeros, followed by ``22 - z`` more zeros within the look-ahead (9 <= z <= 22), makes it take the next
bit for a stuffed '1':

* a '0' there: it stops with a stuffing error ("marker bit stuffing error") in a valid stream;
* a '1' there: it drops it, and its 14-bit rewind lands one bit late: what follows is misread.

Neither happens in this project's decoder (those bits are not the segment's, spec_notes "Look-ahead edge
case").  :func:`legacy_stops` applies the rule to given segments; :func:`stream_segments` finds the
segments of a stream by decoding it; :func:`check_stream` does both.  The encoder avoids the pattern where
it can (:func:`~.encoder.encode_stream`, spec_notes "Legacy decoders").
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from .constants import LOOKAHEAD_BITS, ZERO_RUN_LIMIT
from .stream_decoder import StreamDecoder

__all__ = [
    "MIN_ZEROS",
    "LegacyStop",
    "check_stream",
    "legacy_stop",
    "legacy_stops",
    "peek_bits",
    "stream_segments",
]

MIN_ZEROS = ZERO_RUN_LIMIT - LOOKAHEAD_BITS + 1
"""9: the fewest zeros a segment can end with for the run to reach 22 within the 14 look-ahead bits."""


@dataclass(frozen=True, slots=True)
class LegacyStop:
    """A segment end where a reference-derived decoder fails on a valid stream."""

    start: int  # the segment's first bit
    end: int  # the bit after the segment
    zeros: int  # the zeros it ends with (its zero run at the end, 9..22)
    bit: int  # the bit that decoder takes for a stuffed '1': end + 22 - zeros
    misread: bool  # that bit is a '1': dropped, the decoder lands one bit late; else a false stuffing error

    def __str__(self) -> str:
        what = "drops a '1' there and lands one bit late" if self.misread else "reports a false stuffing error"
        return (
            f"segment at bits {self.start}..{self.end} ends with {self.zeros} zeros and {ZERO_RUN_LIMIT - self.zeros} "
            f"more follow: a reference-derived decoder counts 22 in its look-ahead and {what} (bit {self.bit})"
        )


def peek_bits(data: bytes | bytearray, pos: int, count: int) -> int:
    """``count`` bits of ``data`` from bit ``pos``, MSB first; bits past the end read as 0 (as the decoders)."""
    if count <= 0:
        return 0
    first, last = pos >> 3, (pos + count + 7) >> 3
    chunk = data[first:last].ljust(last - first, b"\0")
    return (int.from_bytes(chunk, "big") >> ((last << 3) - pos - count)) & ((1 << count) - 1)


def legacy_stop(data: bytes | bytearray, start: int, end: int) -> LegacyStop | None:
    """The failure of a reference-derived decoder at the end of the segment ``[start, end)``, if any.

    The rule: let ``z`` be the number of 0 bits the segment ends with (after its last '1', within the
    segment: the zero run restarts at each segment).  With 9 <= z <= 22 and the ``22 - z`` bits after the
    segment all 0, the bit at ``end + 22 - z`` is read as a stuffing position (it is within the 14
    look-ahead bits because z >= 9).  A segment with more than 22 zeros at its end lacks a stuffed bit
    itself (every decoder fails inside it), so none is reported for it here.
    """
    width = min(end - start, ZERO_RUN_LIMIT + 1)
    tail = peek_bits(data, end - width, width)
    zeros = (tail & -tail).bit_length() - 1 if tail else width
    if not MIN_ZEROS <= zeros <= ZERO_RUN_LIMIT:
        return None
    more = ZERO_RUN_LIMIT - zeros
    after = peek_bits(data, end, more + 1)
    if after >> 1:  # a '1' among the next 22 - z bits: the run ends before 22
        return None
    return LegacyStop(start, end, zeros, end + more, bool(after & 1))


def legacy_stops(data: bytes, segments: Iterable[tuple[int, int]]) -> list[LegacyStop]:
    """:func:`legacy_stop` of every segment ``(start, end)`` (bit positions in ``data``), in their order."""
    out = []
    for start, end in segments:
        stop = legacy_stop(data, start, end)
        if stop is not None:
            out.append(stop)
    return out


def stream_segments(data: bytes, source: str = "<bytes>") -> list[tuple[int, int]]:
    """Every arithmetic-coded segment of the raw FBA stream ``data`` as ``(start, end)`` bits, found by
    decoding it (strictly: an :class:`~mpeg4fa.errors.InputError` for a bad stream).  P planes then take
    the decoder's generic path (a few times slower than its fast one), no table is built."""
    dec = StreamDecoder(data, source, False, None)
    segments: list[tuple[int, int]] = []
    dec.io.segments = segments
    dec.run()
    return segments


def check_stream(data: bytes, source: str = "<bytes>") -> list[LegacyStop]:
    """Where a reference-derived decoder fails on the raw FBA stream ``data`` (empty: nowhere)."""
    return legacy_stops(data, stream_segments(data, source))
