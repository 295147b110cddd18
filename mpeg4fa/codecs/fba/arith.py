"""The FBA adaptive arithmetic coder (fba.md s7): H.263 Annex E style, 16-bit registers.

Two implementations of one algorithm:

* :class:`ArithEncoder` / :class:`ArithDecoder` transcribe the reference routines ([VE] AR_Encode,
  bit_opp_bits, bit_in_psc_layer, encoder_flush; [VD] decoder_reset, decode_a_symbol, bit_out_psc_layer;
  [VB] adjust_bits) one bit at a time through the bit I/O facade.  They are the plain reference, including
  the reference decoder's blind 14-bit rewind.
* :func:`encode_segment` / :func:`decode_segment` code a whole segment (reset, symbols, flush) with local
  integers and raw bytes.  They are what the codec uses; tests check them against the reference and
  against an exact-fraction coder.  :func:`decode_segment` also finds the true end of the segment when a
  stuffed bit falls inside the 14 look-ahead bits, which the reference routines get wrong.

Register invariants (before and after each symbol, on both sides)::

    0 <= low <= high <= TOP (65535)
    after renormalisation: low < Q2 <= high and not (Q1 <= low and high < Q3), so high - low >= Q1
    decoder: low <= code <= high, for any input bits (so the symbol search always succeeds)

Since the model total never exceeds MAX_FREQUENCY (16383) and the register length exceeds Q1 (16384),
every symbol keeps a non-empty interval; ``length * cumul`` stays below 2**30.
"""

from __future__ import annotations

from bisect import bisect_left
from collections.abc import Sequence
from typing import Protocol

from ...bits import EndOfStream
from ...errors import InputError, UsageError
from .constants import LOOKAHEAD_BITS, MAX_FREQUENCY, Q1, Q2, Q3, TOP, ZERO_RUN_LIMIT
from .models import Model

__all__ = ["ArithDecoder", "ArithEncoder", "StuffingError", "decode_segment", "encode_segment", "flush_slack"]


class StuffingError(InputError):
    """A stuffed '1' was expected after 22 consecutive zeros of arithmetic-coded data, but a '0' came."""


class _BitSink(Protocol):
    def write_u(self, value: int, nbits: int) -> None: ...


class _BitSource(Protocol):
    def read_flag(self) -> bool: ...

    def tell(self) -> int: ...

    def seek(self, pos: int) -> None: ...


class ArithEncoder:
    """(fba.md s7 [VE] AR_Encode / bit_opp_bits / bit_in_psc_layer / encoder_flush) bit-serial reference."""

    def __init__(self, out: _BitSink) -> None:
        self.out = out
        self.low = 0
        self.high = TOP
        self.opposite_bits = 0
        self.zerorun = 0

    def encode(self, symbol: int, cumul: Sequence[int]) -> None:
        """Code ``symbol`` with the descending cumulative table ``cumul`` (``cumul[0]`` = total)."""
        length = self.high - self.low + 1
        self.high = self.low - 1 + (length * cumul[symbol]) // cumul[0]
        self.low += (length * cumul[symbol + 1]) // cumul[0]
        while True:
            if self.high < Q2:
                self._bit_opp_bits(0)
            elif self.low >= Q2:
                self._bit_opp_bits(1)
                self.low -= Q2
                self.high -= Q2
            elif self.low >= Q1 and self.high < Q3:
                self.opposite_bits += 1
                self.low -= Q1
                self.high -= Q1
            else:
                break
            self.low *= 2
            self.high = 2 * self.high + 1

    def flush(self) -> None:
        """End the segment: two more bits pin the final interval down; registers restart."""
        self.opposite_bits += 1
        self._bit_opp_bits(0 if self.low < Q1 else 1)
        self.low = 0
        self.high = TOP
        self.zerorun = 0

    def _bit_opp_bits(self, bit: int) -> None:
        self._bit_in_psc_layer(bit)
        while self.opposite_bits > 0:
            self._bit_in_psc_layer(1 - bit)
            self.opposite_bits -= 1

    def _bit_in_psc_layer(self, bit: int) -> None:
        # Start-code emulation prevention: never 23 zeros in a row inside coded data.
        if self.zerorun == ZERO_RUN_LIMIT:
            self.out.write_u(1, 1)
            self.zerorun = 0
        self.out.write_u(bit, 1)
        self.zerorun = 0 if bit else self.zerorun + 1


class ArithDecoder:
    """(fba.md s7 [VD] decoder_reset / decode_a_symbol / bit_out_psc_layer, [VB] adjust_bits) reference."""

    def __init__(self, source: _BitSource) -> None:
        self.source = source
        self.low = 0
        self.high = TOP
        self.code_value = 0
        self.zerorun = 0
        self.bit = 0

    def reset(self) -> None:
        """decoder_reset(): fill the 16-bit code register at the start of a segment."""
        self.zerorun = 0
        self.code_value = 0
        self.low = 0
        self.high = TOP
        for _ in range(16):
            self._bit_out_psc_layer()
            self.code_value = 2 * self.code_value + self.bit

    def decode(self, cumul: Sequence[int]) -> int:
        """decode_a_symbol(cumul)."""
        length = self.high - self.low + 1
        cum = ((self.code_value - self.low + 1) * cumul[0] - 1) // length
        k = 1
        while cumul[k] > cum:
            k += 1
        symbol = k - 1
        self.high = self.low - 1 + (length * cumul[symbol]) // cumul[0]
        self.low += (length * cumul[symbol + 1]) // cumul[0]
        while True:
            if self.high < Q2:
                pass
            elif self.low >= Q2:
                self.code_value -= Q2
                self.low -= Q2
                self.high -= Q2
            elif self.low >= Q1 and self.high < Q3:
                self.code_value -= Q1
                self.low -= Q1
                self.high -= Q1
            else:
                break
            self.low *= 2
            self.high = 2 * self.high + 1
            self._bit_out_psc_layer()
            self.code_value = 2 * self.code_value + self.bit
        return symbol

    def adjust_bits(self) -> None:
        """The reference resynchronisation: step back the 14 bits read ahead (ignores stuffing)."""
        self.source.seek(self.source.tell() - LOOKAHEAD_BITS)

    def _bit_out_psc_layer(self) -> None:
        self.bit = int(self.source.read_flag())
        if self.zerorun == ZERO_RUN_LIMIT:
            if not self.bit:
                raise StuffingError("expected a stuffed '1' after 22 zeros, found '0'", bit=self.source.tell() - 1)
            self.bit = int(self.source.read_flag())
            self.zerorun = 0 if self.bit else 1
            return
        self.zerorun = 0 if self.bit else self.zerorun + 1


MAX_UNIFORM = Q1
"""The most symbols a uniform (I-plane) model may have: its total must not exceed the shortest interval the
registers can hold (Q1 + 1), or a symbol's interval could be empty (an I range has at most 3,721 symbols)."""


# The encoder's refusal of a symbol whose interval is empty (the compiled coder raises the same words): no
# stream the codec makes has such a model (an I range has at most 3,721 symbols), but Model(16383) can be
# built, and its total grows past 16,383 after its halving ([VE] update halves only at equality).
_EMPTY_INTERVAL = "a symbol's interval is empty: its model's total ({total}) exceeds the coder's length ({length})"


def _uniform_error(model: int) -> UsageError:
    return UsageError(f"a uniform model has 1..{MAX_UNIFORM} symbols, got {model!r}")


def _check_symbol(model: Model, symbol: int) -> None:
    if isinstance(model, int) and not 1 <= model <= MAX_UNIFORM:
        raise _uniform_error(model)
    n = model if isinstance(model, int) else model.n
    if not 0 <= symbol < n:
        raise UsageError(f"symbol {symbol} outside its model's 0..{n - 1}")


def _emit_slow(acc: int, nbits: int, zerorun: int, chunk: int, count: int) -> tuple[int, int, int]:
    """Append ``count`` bits of ``chunk`` one by one, stuffing a '1' after every 22 zeros."""
    for i in range(count - 1, -1, -1):
        if zerorun == ZERO_RUN_LIMIT:
            acc = (acc << 1) | 1
            nbits += 1
            zerorun = 0
        bit = (chunk >> i) & 1
        acc = (acc << 1) | bit
        nbits += 1
        zerorun = 0 if bit else zerorun + 1
    return acc, nbits, zerorun


def encode_segment(
    models: Sequence[Model],
    symbols: Sequence[int],
    slack: list[int] | None = None,
    offsets: Sequence[int] | None = None,
) -> tuple[int, int]:
    """Code one segment (registers reset, ``symbols[i]`` with ``models[i]``, flush); with ``offsets``, the
    symbols are ``symbols[i] - offsets[i]`` (the encoder's levels and their range minima).

    Adaptive models are updated after each symbol.  The :class:`~.models.FenwickModel` operations are
    inlined here (they dominate the cost); a :class:`~.models.PlainModel` is not accepted.
    Returns the segment's bits, stuffing included, as
    ``(value, count)``, MSB first.  If ``slack`` is a list, :func:`flush_slack` of the final registers is
    appended to it: how far the segment's last bit may be set to 1 (:mod:`.legacy`).

    The spec renormalises one bit at a time; this does the same steps in two batches per symbol.  The k1
    leading bits that ``low`` and ``high`` share are settled (E1/E2 steps: shift them out); after them the
    interval straddles the middle, and each following position where ``low`` has a 1 and ``high`` a 0 is a
    middle-straddling doubling (E3: drop that bit, one more pending opposite bit).  E1/E2 cannot follow an
    E3, so nothing else can happen.
    """
    if len(models) != len(symbols):
        raise UsageError(f"{len(models)} models for {len(symbols)} symbols")
    if offsets is not None:
        if len(offsets) != len(symbols):
            raise UsageError(f"{len(offsets)} offsets for {len(symbols)} symbols")
        symbols = [s - o for s, o in zip(symbols, offsets)]
    low, high, pending = 0, TOP, 0
    acc = nbits = zerorun = 0
    for model, symbol in zip(models, symbols):
        length = high - low + 1
        if model.__class__ is int:
            if not 0 <= symbol < model <= MAX_UNIFORM:
                _check_symbol(model, symbol)
            total = model
            c_high = model - symbol
            c_low = c_high - 1
        else:
            if not 0 <= symbol < model.n:  # type: ignore[union-attr]
                _check_symbol(model, symbol)
            # FenwickModel.code(symbol), inlined: bounds from a prefix sum (or the repeat cache), then the
            # update, whose tree increments wait in model.pend while the same symbol repeats.
            total = model.total  # type: ignore[union-attr]
            freq = model.freq  # type: ignore[union-attr]
            if symbol == model.hit:  # type: ignore[union-attr]
                below = model.hit_below  # type: ignore[union-attr]
            else:
                tree = model.tree  # type: ignore[union-attr]
                pend = model.pend  # type: ignore[union-attr]
                if pend:
                    n = model.n  # type: ignore[union-attr]
                    i = model.hit + 1  # type: ignore[union-attr]
                    while i <= n:
                        tree[i] += pend
                        i += i & -i
                    model.pend = 0  # type: ignore[union-attr]
                below = 0
                i = symbol
                while i:
                    below += tree[i]
                    i &= i - 1
                model.hit = symbol  # type: ignore[union-attr]
                model.hit_below = below  # type: ignore[union-attr]
            c_high = total - below
            c_low = c_high - freq[symbol]
            if total == MAX_FREQUENCY:
                model.update(symbol)  # type: ignore[union-attr]
            else:
                freq[symbol] += 1
                model.total = total + 1  # type: ignore[union-attr]
                model.pend += 1  # type: ignore[union-attr]
        high = low - 1 + (length * c_high) // total
        low += (length * c_low) // total
        if high < low:  # only a model of MAX_FREQUENCY symbols past its halving, whose total outgrows length
            raise UsageError(_EMPTY_INTERVAL.format(total=total, length=length))
        k1 = 16 - (low ^ high).bit_length()
        if k1:
            top = low >> (16 - k1)
            if pending:
                # The first settled bit releases the pending bits, all its opposite.
                rest = k1 - 1
                first = top >> rest
                chunk = (((first << pending) | (0 if first else (1 << pending) - 1)) << rest) | (
                    top & ((1 << rest) - 1)
                )
                count = k1 + pending
                pending = 0
            else:
                chunk, count = top, k1
            if zerorun + count <= ZERO_RUN_LIMIT:  # no run of 22 zeros can complete inside the chunk
                acc = (acc << count) | chunk
                nbits += count
                zerorun = (chunk & -chunk).bit_length() - 1 if chunk else zerorun + count
            else:
                acc, nbits, zerorun = _emit_slow(acc, nbits, zerorun, chunk, count)
            low = (low << k1) & TOP
            high = ((high << k1) & TOP) | ((1 << k1) - 1)
        # Now low < Q2 <= high, and the straddle case applies at least once iff low >= Q1 and high < Q3.
        if low >= Q1 and high < Q3:
            k3 = 15 - (~low & 0x7FFF).bit_length()  # leading 1s of low below its top bit ...
            zeros = 15 - (high & 0x7FFF).bit_length()  # ... and leading 0s of high below its top bit
            k3 = min(k3, zeros)
            pending += k3
            low = (low & Q2) | ((low << k3) & 0x7FFF)
            high = (high & Q2) | ((high << k3) & 0x7FFF) | ((1 << k3) - 1)
    # encoder_flush(): one more pending bit, then the bit that selects the quarter holding the interval.
    if slack is not None:
        slack.append(flush_slack(low, high))
    pending += 1
    first = 0 if low < Q1 else 1
    chunk = (first << pending) | (0 if first else (1 << pending) - 1)
    if zerorun + pending + 1 <= ZERO_RUN_LIMIT:  # no stuffing can fall among these bits
        return (acc << (pending + 1)) | chunk, nbits + pending + 1
    acc, nbits, zerorun = _emit_slow(acc, nbits, zerorun, chunk, pending + 1)
    return acc, nbits


def flush_slack(low: int, high: int) -> int:
    """How far the last bit of a segment flushed from registers ``low``/``high`` may be set to 1, or -1.

    The flush ([VE] encoder_flush) writes the quarter "10" (low >= Q1, so high >= Q3) or "01" of the
    final interval, the pending opposite bits between them: "1 0...0" or "0 1...1".  The decoder's code
    register then holds those 2 bits and the 14 bits that follow the segment, L; every symbol decodes as
    coded exactly when low <= code <= high.  Setting the last bit of "1 0...0" to 1 writes the quarter
    "11" instead: code = Q3 + L, inside the interval whenever L <= high - Q3, the number returned.  (The
    segment keeps its length and its stuffing: the bit before which a '1' is stuffed stays where it is.)
    After "01" (ending in a 1, nothing to change) it is -1.
    """
    return high - Q3 if low >= Q1 else -1


def _read_slow(
    data: bytes,
    nbits: int,
    p: int,
    nread: int,
    zerorun: int,
    count: int,
    stuffed: list[int],
    missing: list[tuple[int, int]],
) -> tuple[int, int, int, int]:
    """Read ``count`` data bits one by one, dropping stuffed '1's (bits past the end read as 0)."""
    value = 0
    for _ in range(count):
        if zerorun == ZERO_RUN_LIMIT:
            if p < nbits and (data[p >> 3] >> (7 - (p & 7))) & 1:
                stuffed.append(nread)
                p += 1
            else:
                missing.append((nread, p))
            zerorun = 0
        bit = (data[p >> 3] >> (7 - (p & 7))) & 1 if p < nbits else 0
        p += 1
        nread += 1
        zerorun = 0 if bit else zerorun + 1
        value = (value << 1) | bit
    return value, p, nread, zerorun


def decode_segment(
    data: bytes,
    nbits: int,
    pos: int,
    models: Sequence[Model],
    offsets: list[int] | None = None,
) -> tuple[list[int], int]:
    """Decode one segment that starts at bit ``pos`` of ``data`` (``nbits`` bits in all).

    Returns the symbols and the bit position just after the segment.  The decoder reads 14 bits past the
    segment; those bits belong to what follows, so stuffing seen there is not stuffing: the end is placed
    after exactly ``shifts + 2`` data bits plus the stuffed bits among them.  Bits past the end of the data
    read as 0, so a segment that fits but whose look-ahead does not still decodes.  If ``offsets`` is a
    list, the bit offset where each symbol's code starts is appended to it.  Renormalisation is batched as
    in :func:`encode_segment`; ``code`` shares ``low``'s and ``high``'s settled bits, so it takes the same
    shifts.

    Raises:
        EndOfStream: the segment itself runs past the end of the data.
        StuffingError: a stuffed '1' is missing inside the segment.
    """
    stuffed: list[int] = []  # data-bit index before which a stuffed '1' was dropped
    missing: list[tuple[int, int]] = []  # (data-bit index, bit offset) where a stuffed '1' was absent
    if pos + 16 <= nbits:  # decoder_reset(): 16 bits, too few for a stuffed bit
        last = (pos + 23) >> 3
        code = (int.from_bytes(data[pos >> 3 : last], "big") >> ((last << 3) - pos - 16)) & TOP
        p, nread = pos + 16, 16
        zerorun = (code & -code).bit_length() - 1 if code else 16
    else:
        code, p, nread, zerorun = _read_slow(data, nbits, pos, 0, 0, 16, stuffed, missing)
    low, high = 0, TOP
    cache = buffered = 0  # the next `buffered` data bits from p, when no stuffing can intervene
    out: list[int] = []
    for model in models:
        if offsets is not None:
            shifts = nread - 16
            offsets.append(pos + shifts + bisect_left(stuffed, shifts + 1))
        length = high - low + 1
        if model.__class__ is int:
            if not 0 < model <= MAX_UNIFORM:
                raise _uniform_error(model)
            cum = ((code - low + 1) * model - 1) // length
            symbol = model - 1 - cum
            c_high = model - symbol
            c_low = c_high - 1
            total = model
        else:
            # FenwickModel.decode(cum), inlined: the symbol is the last one again when its count holds t
            # (the repeat cache), else one descent gives the symbol and its bounds; then the update, as
            # in encode_segment.
            total = model.total  # type: ignore[union-attr]
            t = total - ((code - low + 1) * total - 1) // length
            freq = model.freq  # type: ignore[union-attr]
            symbol = model.hit  # type: ignore[union-attr]
            below = model.hit_below  # type: ignore[union-attr]
            if symbol < 0 or not below < t <= below + freq[symbol]:
                tree = model.tree  # type: ignore[union-attr]
                pend = model.pend  # type: ignore[union-attr]
                if pend:
                    n = model.n  # type: ignore[union-attr]
                    i = symbol + 1
                    while i <= n:
                        tree[i] += pend
                        i += i & -i
                    model.pend = 0  # type: ignore[union-attr]
                symbol = below = 0
                for step in model.steps:  # type: ignore[union-attr]
                    width = below + tree[symbol + step]
                    if width < t:
                        symbol += step
                        below = width
                model.hit = symbol  # type: ignore[union-attr]
                model.hit_below = below  # type: ignore[union-attr]
            c_high = total - below
            c_low = c_high - freq[symbol]
            if total == MAX_FREQUENCY:
                model.update(symbol)  # type: ignore[union-attr]
            else:
                freq[symbol] += 1
                model.total = total + 1  # type: ignore[union-attr]
                model.pend += 1  # type: ignore[union-attr]
        high = low - 1 + (length * c_high) // total
        low += (length * c_low) // total
        # The renormalisation depends on low and high only, so both batches' bits are read at once.
        k1 = 16 - (low ^ high).bit_length()
        if k1:
            low = (low << k1) & TOP
            high = ((high << k1) & TOP) | ((1 << k1) - 1)
        if low >= Q1 and high < Q3:  # the straddle case, as in encode_segment
            k3 = 15 - (~low & 0x7FFF).bit_length()
            zeros = 15 - (high & 0x7FFF).bit_length()
            k3 = min(k3, zeros)
            low = (low & Q2) | ((low << k3) & 0x7FFF)
            high = (high & Q2) | ((high << k3) & 0x7FFF) | ((1 << k3) - 1)
        else:
            k3 = 0
        count = k1 + k3
        if count:
            if zerorun + count <= ZERO_RUN_LIMIT and count <= buffered:  # no stuffing possible: from the cache
                buffered -= count
                bits = (cache >> buffered) & ((1 << count) - 1)
                p += count
                nread += count
                zerorun = (bits & -bits).bit_length() - 1 if bits else zerorun + count
            else:
                if zerorun + count <= ZERO_RUN_LIMIT and p + 64 <= nbits:
                    # Refill the cache with the 64 bits from p (through its byte), then take from it.
                    first = p >> 3
                    buffered = 64 - (p & 7)
                    cache = int.from_bytes(data[first : first + 8], "big") & ((1 << buffered) - 1)
                    buffered -= count
                    bits = (cache >> buffered) & ((1 << count) - 1)
                    p += count
                    nread += count
                    zerorun = (bits & -bits).bit_length() - 1 if bits else zerorun + count
                else:
                    bits, p, nread, zerorun = _read_slow(data, nbits, p, nread, zerorun, count, stuffed, missing)
                    buffered = 0  # the cache no longer starts at p
            if k1:
                code = ((code << k1) & TOP) | (bits >> k3)
            if k3:
                code = (code & Q2) | ((code << k3) & 0x7FFF) | (bits & ((1 << k3) - 1))
        out.append(symbol)
    # The encoder wrote shifts + 2 data bits; the decoder read shifts + 16.
    data_bits = nread - LOOKAHEAD_BITS
    end = pos + data_bits + (bisect_left(stuffed, data_bits) if stuffed else 0)
    if end > nbits:
        raise EndOfStream(f"arithmetic-coded segment runs {end - nbits} bit(s) past the end of the stream", bit=nbits)
    for index, where in missing:
        if index < data_bits:
            raise StuffingError("expected a stuffed '1' after 22 zeros of arithmetic-coded data, found '0'", bit=where)
    return out, end
