"""Sequences the codec keeps packed (int64 arrays) in place of a tuple of small records.

A stream has thousands of planes and segments; a tuple a record cost more to make, scan (the cycle collector)
and free than the compiled core took to code them.  :class:`PackedSequence` gives such a sequence the
equality and hash of the tuple it replaced, so that code comparing results is unchanged.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TypeVar

__all__ = ["PackedSequence"]

T = TypeVar("T")


class PackedSequence(Sequence[T]):
    """Equal to another of its class with the same items (:meth:`_same`, without making them) and to the
    tuple of its items, not to lists (as that tuple was); hashing as that tuple."""

    __slots__ = ()

    def _same(self, other: PackedSequence[T]) -> bool:
        """Whether ``other``, of the same class, holds the same items (compared in their packed form)."""
        raise NotImplementedError

    def __eq__(self, other: object) -> bool:
        if isinstance(other, type(self)):
            return self._same(other)
        if isinstance(other, tuple):
            return tuple(self) == other
        return NotImplemented

    def __hash__(self) -> int:
        return hash(tuple(self))

    def __repr__(self) -> str:
        return f"{type(self).__name__}({list(self)!r})"
