"""Syntax structures written once, run in both directions (style.md practice 2, vc2_conformance's SerDes).

A syntax function receives a :class:`SyntaxIO` and calls ``io.u(name, nbits, value)`` for each element:
a :class:`SyntaxReader` reads the element and returns it, a :class:`SyntaxWriter` writes ``value`` and
returns it.  ``io.path`` is the stack of enclosing structures, used by errors and by the element trace
that ``inspect`` prints (bit offset, width, path, name, value).
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

from ..errors import InputError, UsageError
from .reader import BitReader, EndOfStream
from .writer import BitWriter

__all__ = [
    "ElementSink",
    "ElementWindow",
    "SyntaxElement",
    "SyntaxIO",
    "SyntaxReader",
    "SyntaxWriter",
    "bytes_text",
    "need_bits",
]


class SyntaxElement(NamedTuple):
    """One element as an analyser shows it: where it is, what it is, what it holds.

    A named tuple, not a frozen dataclass: a trace makes one per element read, and a frozen dataclass took
    3-4 times as long to make (its fields are set one by one through ``object.__setattr__``); the inspect
    reader's sweep of a FAP vector ran 27 % faster with the change."""

    bit: int
    nbits: int | None  # None for arithmetic-coded symbols (their bits are shared)
    path: str
    name: str
    value: int | str
    note: str = ""

    def under(self, label: str, bit_offset: int = 0) -> SyntaxElement:
        """The element as a listing of the whole shows it: its path below ``label``, its offset moved by
        ``bit_offset`` (``dataclasses.replace`` did this ten times slower, for every element listed)."""
        path = f"{label} -> {self.path}" if self.path else label
        return SyntaxElement(self.bit + bit_offset, self.nbits, path, self.name, self.value, self.note)


class ElementSink(Protocol):
    """Where a syntax function's trace goes: a plain list, or an :class:`ElementWindow`."""

    def append(self, element: SyntaxElement, /) -> None: ...


class ElementWindow:
    """A trace that keeps what a listing shows: the elements that end after bit ``first_bit``, at most
    ``limit`` of them (``None``: all), and counts the others.

    Its memory is bounded by ``limit`` whatever the stream holds: arithmetic-coded symbols of a highly
    probable value take a fraction of a bit each, so a 100 KB FAP stream can hold millions of them.
    """

    def __init__(self, first_bit: int = 0, limit: int | None = None) -> None:
        self.first_bit = first_bit
        self.limit = limit
        self.elements: list[SyntaxElement] = []
        self.before = 0  # elements that end at or before first_bit
        self.after = 0  # elements past the limit
        self.stopped_at: int | None = None  # the bit where a reader stopped tracing, the window being full

    @property
    def full(self) -> bool:
        return self.limit is not None and len(self.elements) >= self.limit

    def stop(self, bit: int) -> None:
        """Note that the reader stops tracing at ``bit`` (it goes on reading; ``after`` is then a lower
        bound).  A long stream's listing thus costs its window, not a trace of every element."""
        self.stopped_at = bit

    def append(self, element: SyntaxElement, /) -> None:
        if element.bit + (element.nbits or 1) <= self.first_bit:
            self.before += 1
        elif self.limit is not None and len(self.elements) >= self.limit:
            self.after += 1
        else:
            self.elements.append(element)


TEXT_SHOWN = 256  # bytes of a byte string (TTS_Text, Phoneme_Symbols) shown in a listing


def bytes_text(data: bytes, limit: int = TEXT_SHOWN) -> str:
    """A byte string as a listing shows it: its UTF-8 text in quotes, bytes that are not UTF-8 as ``\\xNN``
    and unprintable characters escaped (a stream's text must not drive the terminal), cut after ``limit``
    bytes with the full length."""
    return (
        '"'
        + "".join(map(_shown, data[:limit].decode("utf-8", "surrogateescape")))
        + '"'
        + ("" if len(data) <= limit else f"... ({len(data)} bytes)")
    )


def _shown(c: str) -> str:
    if "\udc80" <= c <= "\udcff":  # a byte that is not UTF-8 (surrogateescape)
        return f"\\x{ord(c) - 0xDC00:02x}"
    if c in '"\\':
        return "\\" + c
    return c if c.isprintable() else c.encode("unicode_escape").decode("ascii")


class SyntaxIO:
    """The element operations of a syntax function; see the module docstring."""

    writing: bool = False

    def __init__(self, source: str = "<bytes>", trace: ElementSink | None = None) -> None:
        self.source = source
        self.path: list[str] = []
        self.trace = trace

    def tell(self) -> int:
        raise NotImplementedError

    def error(
        self,
        message: str,
        bit: int | None = None,
        name: str | None = None,
        hint: str | None = None,
        cls: type[InputError] = InputError,
    ) -> InputError:
        path = [*self.path, name] if name else list(self.path)
        return cls(message, source=self.source, bit=self.tell() if bit is None else bit, path=path, hint=hint)

    def record(self, bit: int, nbits: int | None, name: str, value: int | str, note: str = "") -> None:
        """Add an element to the trace (when tracing)."""
        if self.trace is not None:
            self.trace.append(SyntaxElement(bit, nbits, " -> ".join(self.path), name, value, note))

    def u(self, name: str, nbits: int, value: int = 0) -> int:
        """An unsigned ``nbits``-bit field (uimsbf/bslbf): read it, or write ``value``; returns the value."""
        raise NotImplementedError

    def flag(self, name: str, value: bool = False) -> bool:
        return bool(self.u(name, 1, int(value)))

    def marker_bit(self, name: str = "marker_bit") -> None:
        if self.u(name, 1, 1) != 1:
            raise self.error("marker_bit must be 1, found 0", bit=self.tell() - 1, name=name)

    def bytes_(self, name: str, length: int, value: bytes = b"") -> bytes:
        """``length`` bytes as one element (8 x length bits, e.g. TTS_Text)."""
        raise NotImplementedError

    def align_zero(self, name: str = "byte_align") -> None:
        """Zero bits up to the next byte boundary (checked when reading)."""
        count = -self.tell() % 8
        if count and self.u(name, count, 0) != 0:
            raise self.error(f"{name}: padding bits must be 0", bit=self.tell() - count, name=name)


class SyntaxReader(SyntaxIO):
    """Reads syntax elements from a :class:`~mpeg4fa.bits.BitReader`."""

    writing = False

    def __init__(self, bits: BitReader, trace: ElementSink | None = None) -> None:
        super().__init__(bits.source, trace)
        self.bits = bits

    def tell(self) -> int:
        return self.bits.tell()

    # u, flag and marker_bit test self.trace themselves: they run for every element of an I plane, and
    # record()'s call alone cost a tenth of the syntax path when nothing is traced.
    def u(self, name: str, nbits: int, value: int = 0) -> int:
        try:
            got = self.bits.read_u(nbits)
        except EndOfStream as e:
            raise self.error(e.message, bit=e.bit, name=name, cls=EndOfStream) from None
        if self.trace is not None:
            self.record(self.bits.tell() - nbits, nbits, name, got)
        return got

    def flag(self, name: str, value: bool = False) -> bool:
        try:
            got = self.bits.read_flag()  # the common 1-bit case without the generic shift arithmetic
        except EndOfStream as e:
            raise self.error(e.message, bit=e.bit, name=name, cls=EndOfStream) from None
        if self.trace is not None:
            self.record(self.bits.tell() - 1, 1, name, int(got))
        return got

    def marker_bit(self, name: str = "marker_bit") -> None:
        if not self.flag(name):
            raise self.error("marker_bit must be 1, found 0", bit=self.tell() - 1, name=name)

    def bytes_(self, name: str, length: int, value: bytes = b"") -> bytes:
        start = self.bits.tell()
        if self.bits.remaining() < 8 * length:
            raise self.error(
                f"expected {length} byte(s), found {self.bits.remaining() // 8}", name=name, cls=EndOfStream
            )
        if start % 8 == 0:
            got = self.bits.data[start // 8 : start // 8 + length]
            self.bits.seek(start + 8 * length)
        else:  # all the bits at once (the count was checked above)
            got = self.bits.read_u(8 * length).to_bytes(length, "big")
        self.record(start, 8 * length, name, bytes_text(got))
        return got


class SyntaxWriter(SyntaxIO):
    """Writes syntax elements to a :class:`~mpeg4fa.bits.BitWriter`."""

    writing = True

    def __init__(self, bits: BitWriter, trace: ElementSink | None = None) -> None:
        super().__init__("<encoder>", trace)
        self.bits = bits

    def tell(self) -> int:
        return self.bits.tell()

    def u(self, name: str, nbits: int, value: int = 0) -> int:
        if value < 0 or value >> nbits:
            raise UsageError(f"{' -> '.join([*self.path, name])}: {value} does not fit in {nbits} bit(s)")
        self.record(self.bits.tell(), nbits, name, value)
        self.bits.write_u(value, nbits)
        return value

    def bytes_(self, name: str, length: int, value: bytes = b"") -> bytes:
        if len(value) != length:
            raise UsageError(f"{name}: {len(value)} bytes given, {length} declared")
        self.record(self.bits.tell(), 8 * length, name, bytes_text(value))
        if length:
            self.bits.write_u(int.from_bytes(value, "big"), 8 * length)
        return value


def need_bits(io: SyntaxIO, count: int, bits_each: int, name: str) -> None:
    """Refuse a declared count whose data cannot be there, before anything is allocated for it (reading only:
    ``count`` items of at least ``bits_each`` bits each must fit in the bits left)."""
    if isinstance(io, SyntaxReader) and count * bits_each > io.bits.remaining():
        raise io.error(
            f"{name} = {count} needs at least {count * bits_each} bits, only {io.bits.remaining()} are left", name=name
        )
