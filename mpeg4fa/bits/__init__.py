"""Bit-level I/O: the only package that touches ``bitstring``.

:class:`BitReader` and :class:`BitWriter` are the fast MSB-first implementations the codecs use (plain
ints and bytes, so that hot loops never go through bitstring bit by bit).  :class:`BitstringReader` and
:class:`BitstringWriter` offer the same interface on top of bitstring; they are the reference the fast
ones are tested against, and the place where bitstring's exceptions become mpeg4fa's.
"""

from .reader import BitReader, BitstringReader, EndOfStream
from .writer import BitstringWriter, BitWriter

__all__ = ["BitReader", "BitWriter", "BitstringReader", "BitstringWriter", "EndOfStream"]
