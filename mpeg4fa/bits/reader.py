"""MSB-first bit readers over an immutable byte string.

:class:`BitReader` reads with integer shifts on slices of the underlying ``bytes``.  Arithmetic decoders
that must run bit by bit get the raw bytes from :attr:`BitReader.data` and keep their own position, then
hand the position back with :meth:`BitReader.seek`.  :class:`BitstringReader` is the same interface on
``bitstring.ConstBitStream`` (the reference implementation, used by the tests).
"""

from __future__ import annotations

from ..errors import InputError

# bitstring is imported where the reference reader uses it: the fast readers never need it, and its import
# was 30 ms of the command line's start-up (python -X importtime).

__all__ = ["BitReader", "BitstringReader", "EndOfStream"]


class EndOfStream(InputError):
    """The bitstream ended inside a syntax element (a truncated stream)."""


def _check_width(nbits: int) -> None:
    if nbits < 0:
        raise ValueError(f"cannot read {nbits} bits")


class BitReader:
    """Reads unsigned MSB-first fields from ``data``; :meth:`tell` is a bit offset from the start.

    Raises :class:`EndOfStream` (an :class:`InputError` carrying the bit offset) when a read would go past
    the end; the position is unchanged in that case.
    """

    __slots__ = ("_data", "_nbits", "_pos", "source")

    def __init__(self, data: bytes, source: str = "<bytes>") -> None:
        self._data = bytes(data)
        self._nbits = len(self._data) * 8
        self._pos = 0
        self.source = source

    @property
    def data(self) -> bytes:
        return self._data

    @property
    def nbits(self) -> int:
        """Total number of bits in the stream."""
        return self._nbits

    def tell(self) -> int:
        return self._pos

    def seek(self, pos: int) -> None:
        if not 0 <= pos <= self._nbits:
            raise EndOfStream(
                f"cannot seek to bit {pos}: the stream has {self._nbits} bits", source=self.source, bit=pos
            )
        self._pos = pos

    def remaining(self) -> int:
        return self._nbits - self._pos

    def is_aligned(self) -> bool:
        return self._pos & 7 == 0

    def peek_u(self, nbits: int, at: int | None = None) -> int | None:
        """The next ``nbits`` bits (from ``at`` if given) without moving, or None past the end."""
        start = self._pos if at is None else at
        end = start + nbits
        if start < 0 or end > self._nbits:
            return None
        b0 = start >> 3
        b1 = (end + 7) >> 3
        return (int.from_bytes(self._data[b0:b1], "big") >> ((b1 << 3) - end)) & ((1 << nbits) - 1)

    def read_u(self, nbits: int) -> int:
        """An ``nbits``-bit unsigned integer, MSB first."""
        pos = self._pos
        end = pos + nbits
        if end > self._nbits:
            _check_width(nbits)
            raise EndOfStream(f"expected {nbits} more bit(s), found {self._nbits - pos}", source=self.source, bit=pos)
        b0 = pos >> 3
        b1 = (end + 7) >> 3
        self._pos = end
        return (int.from_bytes(self._data[b0:b1], "big") >> ((b1 << 3) - end)) & ((1 << nbits) - 1)

    def read_flag(self) -> bool:
        pos = self._pos
        if pos >= self._nbits:
            raise EndOfStream("expected 1 more bit, found 0", source=self.source, bit=pos)
        self._pos = pos + 1
        return bool((self._data[pos >> 3] >> (7 - (pos & 7))) & 1)

    def bytealign(self) -> None:
        """Skip to the next byte boundary (no-op when aligned); the skipped bits are not checked."""
        self._pos = min((self._pos + 7) & ~7, self._nbits)

    def find_bytealigned(self, prefix: bytes, start: int | None = None) -> int | None:
        """Bit offset of the first byte-aligned occurrence of ``prefix`` at or after bit ``start``."""
        first = self._pos if start is None else start
        index = self._data.find(prefix, (first + 7) >> 3)
        return None if index < 0 else index * 8


class BitstringReader:
    """The :class:`BitReader` interface on ``bitstring.ConstBitStream`` (slow; the tests' reference)."""

    __slots__ = ("_stream", "source")

    def __init__(self, data: bytes, source: str = "<bytes>") -> None:
        import bitstring

        self._stream = bitstring.ConstBitStream(bytes(data))
        self.source = source

    @property
    def data(self) -> bytes:
        return self._stream.tobytes()

    @property
    def nbits(self) -> int:
        return len(self._stream)

    def tell(self) -> int:
        return int(self._stream.pos)

    def seek(self, pos: int) -> None:
        import bitstring

        try:
            self._stream.pos = pos
        except (bitstring.Error, ValueError):
            raise EndOfStream(
                f"cannot seek to bit {pos}: the stream has {self.nbits} bits", source=self.source, bit=pos
            ) from None

    def remaining(self) -> int:
        return self.nbits - self.tell()

    def is_aligned(self) -> bool:
        return self.tell() % 8 == 0

    def peek_u(self, nbits: int, at: int | None = None) -> int | None:
        start = self.tell() if at is None else at
        if start < 0 or start + nbits > self.nbits:
            return None
        return int(self._stream[start : start + nbits].uint) if nbits else 0

    def read_u(self, nbits: int) -> int:
        pos = self.tell()
        _check_width(nbits)
        if nbits == 0:
            return 0
        import bitstring

        try:
            return int(self._stream.read(f"uint:{nbits}"))
        except bitstring.ReadError:
            self._stream.pos = pos
            raise EndOfStream(
                f"expected {nbits} more bit(s), found {self.nbits - pos}", source=self.source, bit=pos
            ) from None

    def read_flag(self) -> bool:
        return bool(self.read_u(1))

    def bytealign(self) -> None:
        self._stream.bytealign()

    def find_bytealigned(self, prefix: bytes, start: int | None = None) -> int | None:
        first = self.tell() if start is None else start
        if first > self.nbits:
            return None
        import bitstring

        pos = self._stream.pos
        found = self._stream.find(bitstring.Bits(prefix), start=first, bytealigned=True)
        self._stream.pos = pos  # bitstring's find moves the position; this interface does not
        return int(found[0]) if found else None
