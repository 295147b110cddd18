"""FAP tables as CSV: one row per frame, one column per field, empty cells for absent FAPs.

Layout::

    # mpeg4fa fap table, fps=30000/1001
    frame,viseme_select1,...,pull_r_ear        (the 76 FIELD_NAMES)
    0,3,0,63,0,,,,,,,120,...

A FAP is present in a frame exactly when its cells are filled; FAP 1 and FAP 2 fill all their fields or
none.  The reader takes the columns in any order, but each field exactly once.
"""

from __future__ import annotations

import csv
import io
import re
from fractions import Fraction

import numpy as np

from ..errors import InputError, UsageError
from ..face.tables import NUM_FAPS
from ..numtext import shown
from .fap_table import (
    FIELD_NAMES,
    NUM_FIELDS,
    UNCLAMPED_NOTE,
    FapTable,
    beyond_clamp,
    check_field_value,
    field_fap,
    format_fps,
    frame_limit,
    frame_limit_hint,
    parse_fps,
)
from .loaded import FpsLike, LoadedTable

__all__ = ["read_csv_text", "write_csv_text"]

_INT_RE = re.compile(r"[+-]?[0-9]{1,12}")
_FPS_RE = re.compile(r"fps[ \t]*=[ \t]*([^\s,;]+)")
_FIELD_FAPS = [field_fap(c) for c in range(NUM_FIELDS)]


def write_csv_text(table: FapTable) -> str:
    """The CSV text of ``table`` (LF line endings, final newline)."""
    out = io.StringIO()
    out.write(f"# mpeg4fa fap table, fps={format_fps(table.fps)}\n")
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(("frame", *FIELD_NAMES))
    present = table.mask[:, [f - 1 for f in _FIELD_FAPS]]
    for k in range(table.num_frames):
        cells = [str(v) if p else "" for v, p in zip(table.values[k].tolist(), present[k].tolist())]
        writer.writerow((str(k), *cells))
    return out.getvalue()


def _cell_columns(line: str, count: int) -> list[int]:
    """The 1-based character column where each of the ``count`` cells of ``line`` starts.

    Follows the csv module's dialect (a quote is special only at the start of a cell, ``""`` inside
    quotes is a literal quote); padded with the last start, so error reporting can never fail.
    """
    starts = [1]
    i, n = 0, len(line)
    while i < n:
        if line[i] == '"' and i + 1 == starts[-1]:
            i += 1
            while i < n:
                if line[i] == '"':
                    if i + 1 < n and line[i + 1] == '"':
                        i += 2
                        continue
                    break
                i += 1
        elif line[i] == ",":
            starts.append(i + 2)
        i += 1
    return (starts + [starts[-1]] * count)[: max(count, 1)]


def read_csv_text(
    text: str, source: str = "<input>", *, default_fps: FpsLike = 25, max_frames: int | None = None
) -> LoadedTable:
    """Parse the CSV written by :func:`write_csv_text` (columns may come in any order).

    ``max_frames``: the most rows (None: the cap in force, else the text's budget, ``frame_limit``).

    Raises:
        InputError: malformed input, at line:column of the offending cell.
    """
    text = text.removeprefix("\ufeff")
    limit = frame_limit(len(text), max_frames)
    notes: list[str] = []
    unclamped = [False]  # a viseme_blend or intensity past 63 was read (beyond_clamp)
    fps: Fraction | None = None
    header: list[int] | None = None  # for each CSV column, the field index (-1 = the frame column)
    frame_col = 0
    masks: list[list[bool]] = []
    rows: list[list[int]] = []

    def error(message: str, line_no: int, column: int, line: str, hint: str | None = None) -> InputError:
        excerpt = line.replace("\t", " ")
        return InputError(message, source=source, line=line_no, column=column, excerpt=excerpt, hint=hint)

    for line_no, raw in enumerate(text.split("\n"), 1):
        line = raw.removesuffix("\r")
        if not line.strip():
            continue
        if line.lstrip().startswith("#"):
            match = _FPS_RE.search(line)
            if header is None and fps is None and match is not None:
                try:
                    fps = parse_fps(match.group(1))
                except UsageError as e:
                    raise error(
                        f"expected a frame rate after 'fps=', found {shown(match.group(1))} ({e})",
                        line_no,
                        match.start(1) + 1,
                        line,
                    ) from None
            continue
        try:
            cells = next(csv.reader([line], strict=True))
        except csv.Error as e:
            raise error(f"expected a CSV record: {e}", line_no, 1, line) from None
        columns = _cell_columns(line, len(cells) + 1)
        cells = [c.strip() for c in cells]
        if header is None:
            header = []
            seen: dict[str, int] = {}
            for i, name in enumerate(cells):
                if name in seen:
                    raise error(f"expected each column once, found {shown(name)} again", line_no, columns[i], line)
                seen[name] = i
                if name == "frame":
                    header.append(-1)
                elif name in FIELD_NAMES:
                    header.append(FIELD_NAMES.index(name))
                else:
                    raise error(
                        f"expected a column name (frame or a field name), found {shown(name)}",
                        line_no,
                        columns[i],
                        line,
                    )
            for name in ("frame", *FIELD_NAMES):
                if name not in seen:
                    raise error(f"expected a column {name!r}, found none", line_no, 1, line)
            frame_col = seen["frame"]
            continue
        width = len(header)
        if len(cells) != width:
            at = columns[width] if len(cells) > width else len(line) + 1
            raise error(f"expected {width} cells, found {len(cells)}", line_no, at, line)
        k = len(rows)
        if k >= limit:
            raise error(
                f"expected at most {limit} frames, found more", line_no, 1, line, frame_limit_hint(limit, len(text))
            )
        if cells[frame_col] != str(k):
            raise error(
                f"expected frame {k} (rows are numbered 0, 1, 2, ... in order), found {shown(cells[frame_col])}",
                line_no,
                columns[frame_col],
                line,
            )
        values = [0] * NUM_FIELDS
        filled = [False] * NUM_FIELDS
        where = [0] * NUM_FIELDS
        for i, field in enumerate(header):
            if field < 0:
                continue
            cell = cells[i]
            where[field] = columns[i]
            if not cell:
                continue
            if not _INT_RE.fullmatch(cell):
                raise error(
                    f"expected an integer or an empty cell for {FIELD_NAMES[field]}, found {shown(cell)}",
                    line_no,
                    columns[i],
                    line,
                )
            value = int(cell)
            problem = check_field_value(field, value)
            if problem is not None:
                if not beyond_clamp(field, value):
                    raise error(f"expected a legal value: {problem}", line_no, columns[i], line)
                unclamped[0] = True
            values[field] = value
            filled[field] = True
        mask = [False] * NUM_FAPS
        for field in range(NUM_FIELDS):
            fap = _FIELD_FAPS[field]
            first = 0 if fap == 1 else 4 if fap == 2 else field
            if filled[field] != filled[first]:
                state = "filled" if filled[field] else "empty"
                raise error(
                    f"expected all fields of FAP {fap} filled or all empty, "
                    f"found {FIELD_NAMES[field]} {state} "
                    f"but {FIELD_NAMES[first]} not",
                    line_no,
                    where[field],
                    line,
                )
            mask[fap - 1] = filled[field]
        masks.append(mask)
        rows.append(values)
    if header is None:
        raise InputError(
            "expected a header row 'frame,viseme_select1,...', found none", source=source, line=1, column=1
        )
    if fps is None:
        fps = parse_fps(default_fps)
        notes.append(f"no 'fps=' comment: frame rate {format_fps(fps)} assumed")
    count = len(rows)
    if unclamped[0]:
        notes.append(UNCLAMPED_NOTE)
    table = FapTable(
        fps,
        np.array(masks, dtype=bool).reshape(count, NUM_FAPS),
        np.array(rows, dtype=np.int32).reshape(count, NUM_FIELDS),
        unclamped_fap12=unclamped[0],
    )
    return LoadedTable(table, tuple(notes))
