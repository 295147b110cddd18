"""The analyser listing that ``mpeg4fa inspect`` prints: one layout for every kind of stream.

A listing has a head (what the input is: its kind, boxes, access units, decoder configurations), then
the syntax elements in stream order grouped under their syntax path, then a tail (the summary, or the
first error).  Its size is bounded whatever the input holds: the elements come through an
:class:`~.syntax_io.ElementWindow` and each list of the head is cut at the same limit, with the number
left out said (issue 16: a valid 100 KB FAP stream holds millions of arithmetic-coded symbols).
The text and JSON forms are written line by line, never built whole.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any, TextIO

from ..errors import InputError
from .syntax_io import ElementWindow, SyntaxElement

__all__ = [
    "DEFAULT_MAX_ELEMENTS",
    "MAX_ELEMENTS",
    "Listing",
    "Row",
    "capped",
    "value_text",
    "write_json",
    "write_text",
]

DEFAULT_MAX_ELEMENTS = 10_000  # rows listed unless --max-elements says otherwise (about 0.8 MB of text)
MAX_ELEMENTS = 1_000_000  # the most --max-elements accepts: a few hundred MB of memory, never more


@dataclass(frozen=True, slots=True)
class Row:
    """An element with what the listing derives for it."""

    element: SyntaxElement
    note: str = ""
    frame: int | None = None  # the frame of the FBA object plane the element belongs to


@dataclass
class Listing:
    source: str
    kind: str  # "raw FAP stream", "raw TTSI stream", "MP4 file", "FlexMux stream"
    head: list[tuple[str, str | list[str]]] = field(default_factory=list)
    rows: list[Row] = field(default_factory=list)
    window: ElementWindow = field(default_factory=ElementWindow)  # its counts of elements left out
    error: InputError | None = None
    summary: str | None = None  # the last line when there is no error ("ok: ...")
    summary_json: dict[str, Any] | None = None


def value_text(element: SyntaxElement) -> str:
    """The value as an analyser shows it: start codes in hex, stuffing as bits, text quoted."""
    value, name = element.value, element.name
    if isinstance(value, int):
        if name.endswith(("start_code", "end_code")):
            return f"0x{value:08X}"
        if name == "stuffing" and element.nbits:
            return f"{value:0{element.nbits}b}"
        if name == "profile_and_level_indication":
            return f"0x{value:02X}"
    return str(value)


def capped(items: Iterable[str], limit: int | None, what: str) -> list[str]:
    """The first ``limit`` items, then a line that says how many more there were."""
    out: list[str] = []
    more = 0
    for item in items:
        if limit is None or len(out) < limit:
            out.append(item)
        else:
            more += 1
    if more:
        out.append(f"... and {more:,} more {what} (--max-elements)")
    return out


def _left_out(listing: Listing) -> list[str]:
    w = listing.window
    lines = []
    if w.before:
        lines.append(f"({w.before:,} element(s) ending at or before bit {w.first_bit:,} not listed: --offset)")
    if w.stopped_at is not None:
        lines.append(
            f"(... --max-elements {w.limit:,} reached: the listing stops at bit {w.stopped_at:,}, at least "
            f"{w.after:,} more element(s) not listed; the rest was decoded. Raise it, or start later with --offset)"
        )
    elif w.after:
        lines.append(
            f"(... and {w.after:,} more element(s) not listed: --max-elements {w.limit:,} reached; "
            "raise it or start later with --offset)"
        )
    return lines


def _error_json(e: InputError) -> dict[str, Any]:
    return {
        "message": e.message,
        "source": e.source,
        "bit": e.bit,
        "byte": e.byte,
        "path": list(e.path),
        "type": type(e).__name__,
        "text": str(e),
    }


def _text_lines(listing: Listing) -> Iterator[str]:
    yield f"file: {listing.source}"
    yield f"kind: {listing.kind}"
    for key, value in listing.head:
        if isinstance(value, list):
            yield f"{key}:"
            yield from (f"  {item}" for item in value)
        else:
            yield f"{key}: {value}"
    yield f"{'bit':>9} {'byte.bit':>10} {'len':>4}  element = value"
    current = None
    for row in listing.rows:
        e = row.element
        if e.path != current:
            current = e.path
            yield (e.path or "(stream)") + ("" if row.frame is None else f"    [frame {row.frame}]")
        size = "-" if e.nbits is None else str(e.nbits)
        text = f"{e.bit:>9} {e.bit // 8:>8}.{e.bit % 8} {size:>4}  {e.name} = {value_text(e)}"
        yield text + (f"    ({row.note})" if row.note else "")
    yield from _left_out(listing)
    if listing.error is not None:
        yield f"error: {listing.error}"
    elif listing.summary is not None:
        yield listing.summary


def write_text(listing: Listing, out: TextIO) -> None:
    out.writelines(line + "\n" for line in _text_lines(listing))


def _row_json(row: Row) -> dict[str, Any]:
    e = row.element
    return {
        "bit": e.bit,
        "byte": e.bit // 8,
        "nbits": e.nbits,
        "path": e.path,
        "name": e.name,
        "value": e.value,
        "text": value_text(e),
        "note": row.note,
        "frame": row.frame,
    }


def write_json(listing: Listing, out: TextIO) -> None:
    """One JSON document, an element per line: ``{"file", "kind", <head>, "elements", "not_listed",
    "error", "summary"}``."""
    dumps = json.JSONEncoder(ensure_ascii=False).encode
    out.write("{" + f'"file": {dumps(listing.source)}, "kind": {dumps(listing.kind)}')
    out.writelines(f",\n{dumps(key)}: {dumps(value)}" for key, value in listing.head)
    out.write(',\n"elements": [')
    out.writelines(("\n" if k == 0 else ",\n") + dumps(_row_json(row)) for k, row in enumerate(listing.rows))
    w = listing.window
    left_out = {"before_offset": w.before, "past_limit": w.after, "stopped_at_bit": w.stopped_at}
    out.write(f'\n],\n"not_listed": {dumps(left_out)}')
    out.write(f',\n"error": {dumps(None if listing.error is None else _error_json(listing.error))}')
    out.write(f',\n"summary": {dumps(listing.summary_json)}' + "}\n")
