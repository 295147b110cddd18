"""Naming the input in errors raised below the decoder (its own module: the streaming decoder needs it too)."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from ..errors import InputError

__all__ = ["named"]


@contextmanager
def named(source: str) -> Iterator[None]:
    """An :class:`InputError` raised inside without a source gets ``source``: the stages below the decoder
    (the converter, the coding loop) do not know which file they work on, the decoder does."""
    try:
        yield
    except InputError as e:
        if e.source is None:
            e.source = source
        raise
