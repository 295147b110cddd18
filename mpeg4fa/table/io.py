"""Reading and writing FAP tables in every supported file format, chosen by extension or by name.

Formats (spec_notes.md, "FAP table file formats"):

- ``fap``: the ASCII .fap format (fba.md s9); tolerant reader, one strict canonical writer.
- ``csv``: one row per frame, one column per field, empty cells for absent FAPs.
- ``json``: ``{"format": "mpeg4fa-fap-table", ...}`` with per-frame objects keyed by FAP name.
- ``npz``: numpy arrays ``mask`` (n, 68) and ``values`` (n, 76) plus the exact frame rate.

Readers return a :class:`LoadedTable` whose ``notes`` list every interpretation they made, so that a
caller can show the user what was guessed.
"""

from __future__ import annotations

import os
import re

from ..errors import InputError, UsageError
from ..fileio import display_name, read_input_bytes, write_output_bytes
from .csvio import read_csv_text, write_csv_text
from .fap_table import FapTable
from .fapfile import read_fap_text, write_fap_text
from .jsonio import read_json_text, write_json_text
from .loaded import FRAME_NUMBER_MODES, FpsLike, LoadedTable, check_frame_numbers
from .npzio import read_npz_bytes, write_npz_bytes

__all__ = [
    "FORMATS",
    "FRAME_NUMBER_MODES",
    "FpsLike",
    "LoadedTable",
    "decode_text",
    "format_for",
    "read_table",
    "read_table_bytes",
    "sniff_table",
    "table_to_bytes",
    "write_table",
]

FORMATS: tuple[str, ...] = ("fap", "csv", "json", "npz")


def format_for(path: str | os.PathLike[str], format: str | None) -> str:
    """The format name for ``path``: ``format`` if given, else from the extension.

    Raises:
        UsageError: unknown format, or none given for ``-`` or an unknown extension.
    """
    if format is not None:
        fmt = format.lower().lstrip(".")
        if fmt not in FORMATS:
            raise UsageError(f"unknown table format {format!r} (expected one of {', '.join(FORMATS)})")
        return fmt
    text = str(path)
    if text == "-":
        raise UsageError("the format must be given for - (stdin/stdout): one of " + ", ".join(FORMATS))
    ext = os.path.splitext(text)[1].lower().lstrip(".")
    if ext not in FORMATS:
        raise UsageError(
            f"cannot tell the table format of {text!r} from its extension "
            f"(expected .fap, .csv, .json or .npz, or give the format explicitly)"
        )
    return ext


_FAP_HEADER = re.compile(rb"\s*\d+(?:\.\d+)?[ \t]+\S+[ \t]+\d+(?:\.\d+)?(?:/\d+)?[ \t]+\d+[ \t]*\r?\n")


def sniff_table(data: bytes) -> str | None:
    """The table format ``data`` starts like (stdin has no extension), or None: a zip (``.npz``), JSON
    naming the table format, the CSV header of :mod:`.csvio`, a ``.fap`` header line (version, name, fps,
    frame count).  A script never starts like one of them: a sentence is not four such tokens."""
    head = data[:4096]
    if head.startswith(b"PK\x03\x04"):
        return "npz"
    stripped = head.lstrip()
    if stripped.startswith(b"{") and b'"mpeg4fa-fap-table"' in head:
        return "json"
    if stripped.startswith((b"# mpeg4fa fap table", b"frame,")):
        return "csv"
    if _FAP_HEADER.match(head):
        return "fap"
    return None


def decode_text(data: bytes, source: str) -> str:
    """``data`` as UTF-8 without a BOM.

    Raises:
        InputError: not valid UTF-8; gives the byte offset and the line:column it falls on.
    """
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        offset = e.start
        line_start = data.rfind(b"\n", 0, offset) + 1
        line = data.count(b"\n", 0, offset) + 1
        # The prefix of the line is valid UTF-8 (the error is the first one), so its length is the column.
        column = len(data[line_start:offset].decode("utf-8", errors="replace")) + 1
        raise InputError(
            f"expected UTF-8 text, found byte 0x{data[offset]:02x} at byte offset {offset}",
            source=source,
            line=line,
            column=column,
        ) from None
    return text.removeprefix("\ufeff")


def read_table_bytes(
    data: bytes,
    format: str,
    source: str = "<bytes>",
    *,
    default_fps: FpsLike = 25,
    frame_numbers: str = "auto",
    max_frames: int | None = None,
) -> LoadedTable:
    """Parse a table held in memory.

    Args:
        default_fps: the frame rate for inputs that do not give one (a note says so when it is used).
        frame_numbers: how .fap frame numbers are read (auto, index0, index1, ms); .fap only.
        max_frames: the most frames the table may have; None: the cap in force (``frame_cap``,
            ``--max-frames``), else the input's budget, 65,536 + 1 per byte (``fap_table.frame_limit``).

    Raises:
        InputError: malformed data (with source and position).
        UsageError: bad arguments.
    """
    fmt = format_for("-", format)
    check_frame_numbers(frame_numbers)
    if frame_numbers != "auto" and fmt != "fap":
        raise UsageError("frame_numbers applies to .fap input only")
    if fmt == "npz":
        return read_npz_bytes(data, source, max_frames=max_frames)
    text = decode_text(data, source)
    if fmt == "fap":
        return read_fap_text(text, source, default_fps=default_fps, frame_numbers=frame_numbers, max_frames=max_frames)
    if fmt == "csv":
        return read_csv_text(text, source, default_fps=default_fps, max_frames=max_frames)
    return read_json_text(text, source, default_fps=default_fps, max_frames=max_frames)


def table_to_bytes(table: FapTable, format: str, name: str | None = None) -> bytes:
    """The file contents of ``table`` in ``format``; ``name`` goes into the .fap header only."""
    fmt = format_for("-", format)
    if fmt == "npz":
        return write_npz_bytes(table)
    if fmt == "fap":
        text = write_fap_text(table, name if name is not None else "mpeg4fa")
    elif fmt == "csv":
        text = write_csv_text(table)
    else:
        text = write_json_text(table)
    return text.encode("utf-8")


def read_table(
    path: str | os.PathLike[str],
    format: str | None = None,
    *,
    default_fps: FpsLike = 25,
    frame_numbers: str = "auto",
    max_frames: int | None = None,
) -> LoadedTable:
    """Read a table from ``path`` (``-`` = stdin, then ``format`` is required)."""
    fmt = format_for(path, format)
    data = read_input_bytes(path)
    return read_table_bytes(
        data, fmt, display_name(path), default_fps=default_fps, frame_numbers=frame_numbers, max_frames=max_frames
    )


def write_table(
    table: FapTable,
    path: str | os.PathLike[str],
    format: str | None = None,
    *,
    name: str | None = None,
) -> None:
    """Write ``table`` to ``path`` atomically (``-`` = stdout, then ``format`` is required)."""
    fmt = format_for(path, format)
    write_output_bytes(path, table_to_bytes(table, fmt, name))
