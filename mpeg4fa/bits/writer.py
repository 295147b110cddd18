"""MSB-first bit writers.

:class:`BitWriter` keeps whole bytes in a ``bytearray`` and the last few bits in a small int, so that
appending a field costs a couple of integer operations however long the stream is.  A field may be
hundreds of bits long (an arithmetic-coded segment is appended as one value).  :class:`BitstringWriter`
is the same interface on ``bitstring.BitStream`` (the tests' reference).
"""

from __future__ import annotations

from ..errors import UsageError

# bitstring is imported where the reference writer uses it (as in reader.py: start-up).

__all__ = ["BitWriter", "BitstringWriter"]

_FLUSH_AT = 256  # pending bits kept in the int before whole bytes move to the bytearray


def _check_value(value: int, nbits: int) -> None:
    if nbits < 0 or value < 0 or value >> nbits:
        raise UsageError(f"value {value} does not fit in {nbits} unsigned bit(s)")


class BitWriter:
    """Appends unsigned MSB-first fields; :meth:`tell` is the number of bits written so far."""

    __slots__ = ("_acc", "_buf", "_nacc")

    def __init__(self) -> None:
        self._buf = bytearray()
        self._acc = 0  # the last _nacc bits, not yet in _buf
        self._nacc = 0

    def tell(self) -> int:
        return len(self._buf) * 8 + self._nacc

    def is_aligned(self) -> bool:
        return self._nacc & 7 == 0

    def write_u(self, value: int, nbits: int) -> None:
        """Append ``value`` as ``nbits`` bits (``0 <= value < 2**nbits``)."""
        if value < 0 or value >> nbits:
            _check_value(value, nbits)
        self._acc = (self._acc << nbits) | value
        self._nacc += nbits
        if self._nacc >= _FLUSH_AT:
            self._flush()

    def write_flag(self, flag: bool | int) -> None:
        self.write_u(1 if flag else 0, 1)

    def write_bytes(self, data: bytes, nbits: int) -> None:
        """Append the first ``nbits`` bits of ``data`` (MSB first; ``nbits <= 8 * len(data)``).  At a byte
        boundary the whole bytes are appended as they are, without a conversion to one int and back."""
        if not 0 <= nbits <= 8 * len(data):
            raise UsageError(f"{nbits} bit(s) asked of {len(data)} byte(s)")
        if self._nacc & 7:
            self.write_u(int.from_bytes(data[: (nbits + 7) >> 3], "big") >> (-nbits % 8), nbits)
            return
        self._flush()  # nothing is left in the int at a byte boundary
        whole, keep = nbits >> 3, nbits & 7
        self._buf += data[:whole]
        if keep:
            self.write_u(data[whole] >> (8 - keep), keep)

    def _flush(self) -> None:
        keep = self._nacc & 7
        whole = self._nacc >> 3
        if whole:
            self._buf += (self._acc >> keep).to_bytes(whole, "big")
            self._acc &= (1 << keep) - 1
            self._nacc = keep

    def truncate(self, pos: int) -> None:
        """Drop every bit from bit ``pos`` on."""
        if not 0 <= pos <= self.tell():
            raise UsageError(f"cannot truncate to bit {pos}: {self.tell()} bits written")
        self._flush()
        whole, keep = divmod(pos, 8)
        if whole < len(self._buf):
            tail = self._buf[whole] if keep else 0
            del self._buf[whole:]
            self._acc = tail >> (8 - keep)
            self._nacc = keep
        else:
            drop = self.tell() - pos
            self._acc >>= drop
            self._nacc -= drop

    def bits_from(self, pos: int) -> tuple[int, int]:
        """The bits written from bit ``pos`` on, as ``(value, count)``."""
        count = self.tell() - pos
        if count < 0 or pos < 0:
            raise UsageError(f"no bits from bit {pos}: {self.tell()} bits written")
        head = int.from_bytes(self._buf[pos >> 3 :], "big")  # only the bytes that hold the tail
        return ((head << self._nacc) | self._acc) & ((1 << count) - 1), count

    def getvalue(self) -> bytes:
        """The bytes written; a partial last byte is padded with zero bits."""
        self._flush()
        if self._nacc:
            return bytes(self._buf) + bytes([(self._acc << (8 - self._nacc)) & 0xFF])
        return bytes(self._buf)


class BitstringWriter:
    """The :class:`BitWriter` interface on ``bitstring.BitStream`` (slow; the tests' reference)."""

    __slots__ = ("_stream",)

    def __init__(self) -> None:
        import bitstring

        self._stream = bitstring.BitStream()

    def tell(self) -> int:
        return len(self._stream)

    def is_aligned(self) -> bool:
        return len(self._stream) % 8 == 0

    def write_u(self, value: int, nbits: int) -> None:
        _check_value(value, nbits)
        if nbits:
            import bitstring

            self._stream.append(bitstring.Bits(uint=value, length=nbits))

    def write_flag(self, flag: bool | int) -> None:
        self.write_u(1 if flag else 0, 1)

    def write_bytes(self, data: bytes, nbits: int) -> None:
        if not 0 <= nbits <= 8 * len(data):
            raise UsageError(f"{nbits} bit(s) asked of {len(data)} byte(s)")
        self.write_u(int.from_bytes(data, "big") >> (8 * len(data) - nbits), nbits)

    def truncate(self, pos: int) -> None:
        if not 0 <= pos <= self.tell():
            raise UsageError(f"cannot truncate to bit {pos}: {self.tell()} bits written")
        del self._stream[pos:]

    def bits_from(self, pos: int) -> tuple[int, int]:
        tail = self._stream[pos:]
        return (int(tail.uint) if len(tail) else 0), len(tail)

    def getvalue(self) -> bytes:
        return bytes(self._stream.tobytes())
