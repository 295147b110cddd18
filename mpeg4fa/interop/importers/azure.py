"""Azure Speech SDK viseme and bookmark events, saved as JSON (peers.md s1).

The SDK delivers events, not a file; this is the documented form mpeg4fa reads (spec_notes.md,
"Interoperability"): a JSON array (or JSON lines) of objects, one per event, with the SDK's property
names in any of its spellings (C# ``AudioOffset``, JavaScript ``audioOffset``, Python ``audio_offset``):

- ``VisemeReceived``: ``AudioOffset`` (ticks of 100 ns) and ``VisemeId`` 0..21; ``Animation`` is ignored
  (noted);
- ``BookmarkReached``: ``AudioOffset`` and ``Text`` (the mark name, ``b<N>`` = the script's bookmark N);
- the event type comes from a ``Type`` (or ``type``/``event``) key, ``VisemeReceived``/``viseme`` or
  ``BookmarkReached``/``bookmark`` in any case; without one it is inferred from ``VisemeId``/``Text``;
  other types are ignored with a note.

Ticks become ms rounded half up.  Viseme offsets must not go back.  VisemeId goes through the SAPI table
(``data/sapi.csv``: Azure's en-US ids are SAPI's) to a representative IPA symbol; a viseme lasts until the
next one, the last one until the end: the given audio duration, else the last event + the tail.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ...script import Script
from ...timing.timeline import MAX_DURATION_MS, Timeline
from ..visemesets import VISEME_SETS
from ._common import (
    ImportOptions,
    ImportResult,
    JsonSpot,
    Mark,
    json_int,
    json_records,
    json_str,
    pair_marks,
    phonemes_from_starts,
    resolve_duration,
)

__all__ = ["TICKS_PER_MS", "import_azure"]

TICKS_PER_MS = 10_000
_SAPI = VISEME_SETS["sapi"]
_OFFSET_KEYS = ("AudioOffset", "audioOffset", "audio_offset")
_VISEME_KEYS = ("VisemeId", "visemeId", "viseme_id")
_TEXT_KEYS = ("Text", "text")
_ANIMATION_KEYS = ("Animation", "animation")
_TYPE_KEYS = ("Type", "type", "event", "Event")
_TYPES = {"visemereceived": "viseme", "viseme": "viseme", "bookmarkreached": "bookmark", "bookmark": "bookmark"}


def _key(record: Mapping[str, Any], names: tuple[str, ...]) -> str | None:
    return next((name for name in names if name in record), None)


def import_azure(text: str, source: str, script: Script | None, options: ImportOptions) -> ImportResult:
    visemes: list[tuple[int, str, str]] = []
    marks: list[Mark] = []
    ignored: dict[str, int] = {}
    animations = 0
    last = 0
    for spot, record in json_records(text, source, "events"):
        if not isinstance(record, dict):
            raise spot.error("expected an event object with AudioOffset and VisemeId or Text")
        kind = _kind(record, spot)
        if kind is None:
            continue
        if kind not in ("viseme", "bookmark"):
            ignored[kind] = ignored.get(kind, 0) + 1
            continue
        offset_key = _key(record, _OFFSET_KEYS)
        if offset_key is None:
            raise spot.error("missing key 'AudioOffset' (ticks of 100 ns)")
        ticks = json_int(
            record, offset_key, spot, 0, MAX_DURATION_MS * TICKS_PER_MS, what="an offset in ticks of 100 ns"
        )
        assert ticks is not None
        ms = (ticks + TICKS_PER_MS // 2) // TICKS_PER_MS
        last = max(last, ms)
        if kind == "viseme":
            viseme_key = _key(record, _VISEME_KEYS)
            if viseme_key is None:
                raise spot.error("missing key 'VisemeId'")
            viseme = json_int(record, viseme_key, spot, 0, len(_SAPI.ids) - 1, what="a viseme id")
            assert viseme is not None
            if visemes and ms < visemes[-1][0]:
                raise spot.error(
                    f"expected viseme events in time order, found {ms} ms after {visemes[-1][0]} ms", offset_key
                )
            ident = str(viseme)
            visemes.append((ms, _SAPI.ipa[ident], ident))
            animation_key = _key(record, _ANIMATION_KEYS)
            if animation_key is not None and record[animation_key] not in ("", None):
                animations += 1
        else:
            text_key = _key(record, _TEXT_KEYS) or "Text"
            name = json_str(record, text_key, spot)
            assert name is not None
            marks.append(Mark(name, ms, spot, text_key, offset_key))
    notes: list[str] = []
    duration, more = resolve_duration(last, options, source, has_end=False, what="Azure events")
    notes += more
    if animations:
        notes.append(f"{animations} Animation payload(s) (SVG or blend shapes) ignored: FAP 1 comes from VisemeId")
    if ignored:
        notes.append("events ignored: " + ", ".join(f"{k} x{n}" for k, n in sorted(ignored.items())[:8]))
    if not visemes:
        notes.append("no VisemeReceived events: FAP 1 stays neutral")
    bookmarks, more = pair_marks(marks, script)
    notes += more
    timeline = Timeline(
        duration,
        phonemes_from_starts(visemes, duration),
        (),
        bookmarks,
        (),
        {"name": "azure-speech", "imported_from": "azure viseme/bookmark events"},
    )
    return ImportResult(timeline, tuple(notes))


def _kind(record: Mapping[str, Any], spot: JsonSpot) -> str | None:
    type_key = _key(record, _TYPE_KEYS)
    if type_key is not None:
        value = json_str(record, type_key, spot)
        assert value is not None
        return _TYPES.get(value.strip().lower(), value)
    if _key(record, _VISEME_KEYS) is not None:
        return "viseme"
    if _key(record, _TEXT_KEYS) is not None:
        return "bookmark"
    raise spot.error(
        "cannot tell the event type: expected a 'Type' key, or VisemeId (VisemeReceived) or Text (BookmarkReached)"
    )
