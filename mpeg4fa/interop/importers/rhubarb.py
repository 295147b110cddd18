"""Rhubarb Lip Sync mouth cues (peers.md s2) as viseme input: its TSV and JSON outputs.

- TSV: one cue per line, ``<start seconds><TAB><shape>``; a cue lasts until the next one, the last one
  until the end (the given audio duration, else its start + the tail); blank lines are skipped; spaces
  are accepted as separators too.
- JSON: ``{"metadata": {"soundFile", "duration"}, "mouthCues": [{"start", "end", "value"}, ...]}`` with
  seconds; ``metadata`` is optional; cues must not overlap or go back; a gap between cues has no
  phoneme (the converter shows the neutral face there); the duration is the given audio duration, else
  ``metadata.duration``, else the last cue's end.
- Shapes A-H and X; each becomes its representative IPA symbol (``data/rhubarb.csv``), so FAP 1 comes
  out of the converter's coarticulation like speech phonemes.

The format is detected from the first character (``{`` = JSON).  Rhubarb gives no words or marks.
"""

from __future__ import annotations

from ...numtext import shown
from ...script import Script
from ...timing.timeline import MAX_DURATION_MS, PhonemeTiming, Timeline
from ..visemesets import VISEME_SETS
from ._common import (
    ImportOptions,
    ImportResult,
    JsonSpot,
    TextSpot,
    check_count,
    decimal_token,
    json_seconds_ms,
    json_str,
    load_json,
    phonemes_from_starts,
    resolve_duration,
    seconds_to_ms,
    split_lines,
    tokens,
)

__all__ = ["import_rhubarb"]

_SHAPES = VISEME_SETS["rhubarb"]
_ENGINE = {"name": "rhubarb-lip-sync", "imported_from": "rhubarb mouth cues"}


def import_rhubarb(text: str, source: str, script: Script | None, options: ImportOptions) -> ImportResult:
    if text.lstrip(" \t\r\n").startswith("{"):
        timeline, notes = _json(text, source, options)
    else:
        timeline, notes = _tsv(text, source, options)
    if script is not None and script.bookmarks:
        notes.append(
            f"Rhubarb cues carry no words or marks: the script's {len(script.bookmarks)} bookmark(s) "
            "take the end of speech"
        )
    return ImportResult(timeline, tuple(notes))


def _shape_error(found: str) -> str:
    return f"expected a mouth shape ({' '.join(_SHAPES.ids)}), found {shown(found)}"


def _tsv(text: str, source: str, options: ImportOptions) -> tuple[Timeline, list[str]]:
    cues: list[tuple[int, str, str]] = []
    for number, line in split_lines(text):
        toks = tokens(line)
        if not toks:
            continue
        spot = TextSpot(source, number, toks[0][0], line)
        if len(toks) != 2:
            at = toks[2][0] if len(toks) > 2 else len(line.rstrip(" \t")) + 1
            raise TextSpot(source, number, at, line).error(
                f"expected '<seconds> <shape>' (2 fields), found {len(toks)} field(s)"
            )
        seconds = decimal_token(toks[0][1])
        if seconds is None or seconds < 0 or seconds * 1000 > MAX_DURATION_MS:
            raise spot.error(f"expected a start time in seconds (0 or more), found {shown(toks[0][1])}")
        shape = toks[1][1]
        if shape not in _SHAPES.ipa:
            raise TextSpot(source, number, toks[1][0], line).error(_shape_error(shape))
        ms = seconds_to_ms(seconds)
        if cues and ms < cues[-1][0]:
            raise spot.error(f"expected cues in time order, found {ms} ms after {cues[-1][0]} ms")
        check_count(len(cues) + 1, spot, "cues")
        cues.append((ms, _SHAPES.ipa[shape], shape))
    if not cues:
        raise TextSpot(source, 1, 1, "").error("expected Rhubarb cues '<seconds> <shape>', found none")
    duration, notes = resolve_duration(cues[-1][0], options, source, has_end=False, what="Rhubarb TSV")
    return Timeline(duration, phonemes_from_starts(cues, duration), engine=_ENGINE), notes


def _json(text: str, source: str, options: ImportOptions) -> tuple[Timeline, list[str]]:
    doc = load_json(text, source)
    root = JsonSpot(source, "$")
    if not isinstance(doc, dict):
        raise root.error("expected an object with 'mouthCues'")
    meta_duration = None
    if "metadata" in doc:
        meta = doc["metadata"]
        spot = root.child("metadata")
        if not isinstance(meta, dict):
            raise spot.error("expected an object")
        meta_duration = json_seconds_ms(meta, "duration", spot, required=False)
    if "mouthCues" not in doc:
        raise root.error("missing key 'mouthCues'")
    raw = doc["mouthCues"]
    cues_spot = root.child("mouthCues")
    if not isinstance(raw, list):
        raise cues_spot.error("expected an array of cues")
    check_count(len(raw), cues_spot, "cues")
    phonemes: list[PhonemeTiming] = []
    end_last = 0
    for i, cue in enumerate(raw):
        spot = cues_spot.child(i)
        if not isinstance(cue, dict):
            raise spot.error('expected a cue object {"start", "end", "value"}')
        start = json_seconds_ms(cue, "start", spot)
        end = json_seconds_ms(cue, "end", spot)
        shape = json_str(cue, "value", spot)
        assert start is not None and end is not None and shape is not None
        if end < start:
            raise spot.error(f"expected end >= start ({start} ms), found {end} ms", "end")
        if start < end_last:
            raise spot.error(
                f"expected cues in order without overlap, found a start at {start} ms before the "
                f"previous end {end_last} ms",
                "start",
            )
        if shape not in _SHAPES.ipa:
            raise spot.error(_shape_error(shape), "value")
        phonemes.append(PhonemeTiming(_SHAPES.ipa[shape], start, end - start, shape))
        end_last = end
    notes: list[str] = []
    if options.duration_ms is None and meta_duration is not None:
        if meta_duration < end_last:
            raise root.child("metadata").error(
                f"expected a duration >= the last cue's end ({end_last} ms), found {meta_duration} ms", "duration"
            )
        duration = meta_duration
    else:
        duration, notes = resolve_duration(end_last, options, source, has_end=True, what="Rhubarb JSON")
    return Timeline(duration, tuple(phonemes), engine=_ENGINE), notes
