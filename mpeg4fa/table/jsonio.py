"""FAP tables as JSON.

Layout (one frame per line, so diffs show changed frames; keys always in this order)::

    {
     "format": "mpeg4fa-fap-table",
     "version": 1,
     "fps": "30000/1001",
     "num_frames": 2,
     "frames": [
      {"viseme": {"viseme_select1": 3, ..., "viseme_def": 0}, "open_jaw": 120},
      {}
     ]
    }

A frame holds only its present FAPs, keyed by FAP name in FAP order; FAP 1 (``viseme``) and FAP 2
(``expression``) are objects with all their fields.  The reader checks every key and type and reports
the JSON path of a problem (``frames[3].open_jaw: expected an integer, found "x"``).
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from ..errors import InputError, UsageError
from ..face.tables import EXPRESSION_FIELDS, FAPS, NUM_FAPS, VISEME_FIELDS
from ..numtext import NumberError, load_json, shown
from ..strictjson import DuplicateKey, unique_keys
from .fap_table import (
    NUM_FIELDS,
    UNCLAMPED_NOTE,
    FapTable,
    beyond_clamp,
    check_field_value,
    field_slice,
    format_fps,
    frame_limit,
    frame_limit_hint,
    parse_fps,
)
from .loaded import FpsLike, LoadedTable

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "read_json_text", "write_json_text"]

FORMAT_NAME = "mpeg4fa-fap-table"
FORMAT_VERSION = 1
_FAP_NUMBER = {f.name: f.number for f in FAPS}
_SUBFIELDS = {1: VISEME_FIELDS, 2: EXPRESSION_FIELDS}
_TOP_KEYS = ("format", "version", "fps", "num_frames", "frames")


def _frame_object(present: Any, row: list[int]) -> dict[str, Any]:
    frame: dict[str, Any] = {}
    for index in np.flatnonzero(present).tolist():
        fap = FAPS[index]
        cols = field_slice(fap.number)
        if fap.number in _SUBFIELDS:
            frame[fap.name] = dict(zip(_SUBFIELDS[fap.number], row[cols]))
        else:
            frame[fap.name] = row[cols.start]
    return frame


def write_json_text(table: FapTable) -> str:
    """The JSON text of ``table`` (deterministic: fixed key order, one frame per line, final newline)."""
    dump = json.dumps
    head = [
        f' "format": {dump(FORMAT_NAME)},',
        f' "version": {FORMAT_VERSION},',
        f' "fps": {dump(format_fps(table.fps))},',
        f' "num_frames": {table.num_frames},',
    ]
    frames = [
        "  " + dump(_frame_object(table.mask[k], table.values[k].tolist()), ensure_ascii=True)
        for k in range(table.num_frames)
    ]
    body = ' "frames": [\n' + ",\n".join(frames) + "\n ]" if frames else ' "frames": []'
    return "{\n" + "\n".join(head) + "\n" + body + "\n}\n"


def _shown(value: Any) -> str:
    try:
        text = json.dumps(value)
    except (TypeError, ValueError):  # pragma: no cover - parsed JSON always dumps
        text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def read_json_text(
    text: str, source: str = "<input>", *, default_fps: FpsLike = 25, max_frames: int | None = None
) -> LoadedTable:
    """Parse the JSON written by :func:`write_json_text`.

    ``max_frames``: the most frames (None: the cap in force, else the text's budget, ``frame_limit``).

    Raises:
        InputError: invalid JSON (with line:column) or a wrong key, type or value (with its JSON path).
    """
    text = text.removeprefix("\ufeff")

    def fail(path: str, message: str) -> InputError:
        return InputError(f"{path}: {message}" if path else message, source=source)

    try:
        doc = load_json(text, object_pairs_hook=unique_keys)
    except json.JSONDecodeError as e:
        raise InputError(
            f"expected JSON: {e.msg}",
            source=source,
            line=e.lineno,
            column=e.colno,
            excerpt=_line_of(text, e.lineno),
        ) from None
    except DuplicateKey as e:
        raise fail("", f"expected each key once in an object, found {shown(e.key)} twice") from None
    except NumberError as e:  # an exponent out of range, too many digits, NaN or Infinity
        raise InputError(
            f"expected JSON the reader can hold: the number {shown(e.text)}: {e.reason}",
            source=source,
            line=e.line,
            column=e.column,
            excerpt=None if e.line is None else _line_of(text, e.line),
        ) from None
    except RecursionError:
        raise fail("", "expected JSON the reader can hold: nested too deeply") from None
    if not isinstance(doc, dict):
        raise fail("", f'expected an object {{"format": {json.dumps(FORMAT_NAME)}, ...}}, found {_shown(doc)}')
    for key in doc:
        if key not in _TOP_KEYS:
            raise fail("", f"expected only the keys {', '.join(_TOP_KEYS)}, found {key!r}")
    for key in ("format", "version", "num_frames", "frames"):
        if key not in doc:
            raise fail("", f"expected a key {key!r}, found none")
    if doc["format"] != FORMAT_NAME:
        raise fail("format", f"expected {json.dumps(FORMAT_NAME)}, found {_shown(doc['format'])}")
    if not _is_int(doc["version"]) or doc["version"] != FORMAT_VERSION:
        raise fail("version", f"expected {FORMAT_VERSION}, found {_shown(doc['version'])}")
    notes: list[str] = []
    unclamped = False  # a viseme_blend or intensity past 63 was read (beyond_clamp)
    if "fps" in doc:
        raw = doc["fps"]
        if isinstance(raw, bool) or not isinstance(raw, (int, float, str)):
            raise fail("fps", f'expected a frame rate such as "30000/1001" or 25, found {_shown(raw)}')
        try:
            fps = parse_fps(raw)
        except UsageError as e:
            raise fail("fps", f'expected a frame rate such as "30000/1001" or 25, found {_shown(raw)} ({e})') from None
    else:
        fps = parse_fps(default_fps)
        notes.append(f"no fps key: frame rate {format_fps(fps)} assumed")
    count = doc["num_frames"]
    limit = frame_limit(len(text), max_frames)
    if not _is_int(count) or not 0 <= count <= limit:
        error = fail("num_frames", f"expected an integer in 0..{limit}, found {_shown(count)}")
        error.hint = frame_limit_hint(limit, len(text)) if _is_int(count) and count > limit else None
        raise error
    frames = doc["frames"]
    if not isinstance(frames, list):
        raise fail("frames", f"expected a list of frames, found {_shown(frames)}")
    if len(frames) != count:
        raise fail("frames", f"expected {count} frames (num_frames), found {len(frames)}")
    mask = np.zeros((count, NUM_FAPS), dtype=bool)
    values = np.zeros((count, NUM_FIELDS), dtype=np.int32)
    for k, frame in enumerate(frames):
        where = f"frames[{k}]"
        if not isinstance(frame, dict):
            raise fail(where, f"expected an object of FAP values, found {_shown(frame)}")
        for name, value in frame.items():
            number = _FAP_NUMBER.get(name)
            if number is None:
                raise fail(where, f"expected a FAP name such as open_jaw, found {json.dumps(name)}")
            path = f"{where}.{name}"
            cols = field_slice(number)
            if number in _SUBFIELDS:
                names = _SUBFIELDS[number]
                if not isinstance(value, dict):
                    raise fail(path, f"expected an object with the fields {', '.join(names)}, found {_shown(value)}")
                for sub in value:
                    if sub not in names:
                        raise fail(path, f"expected only the fields {', '.join(names)}, found {json.dumps(sub)}")
                items = []
                for sub in names:
                    if sub not in value:
                        raise fail(path, f"expected a field {sub!r}, found none")
                    items.append((f"{path}.{sub}", value[sub]))
            else:
                items = [(path, value)]
            for column, (item_path, item) in enumerate(items, cols.start):
                if not _is_int(item):
                    raise fail(item_path, f"expected an integer, found {_shown(item)}")
                problem = check_field_value(column, item)
                if problem is not None:
                    if not beyond_clamp(column, item):
                        raise fail(item_path, f"expected a legal value: {problem}")
                    unclamped = True
                values[k, column] = item
            mask[k, number - 1] = True
    if unclamped:
        notes.append(UNCLAMPED_NOTE)
    return LoadedTable(FapTable(fps, mask, values, unclamped_fap12=unclamped), tuple(notes))


def _line_of(text: str, line: int) -> str | None:
    """Line ``line`` (1-based) for the excerpt of an error (InputError cuts it to a window around the column)."""
    start = 0
    for _ in range(line - 1):
        start = text.find("\n", start) + 1
        if start == 0:
            return None
    end = text.find("\n", start)
    return text[start : len(text) if end < 0 else end].rstrip("\r").replace("\t", " ")
