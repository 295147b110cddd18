"""Amazon Polly speech marks (peers.md s1): newline-delimited JSON ``{"time","type","start","end","value"}``.

Rules (spec_notes.md, "Interoperability"):

- one JSON object per non-blank line (a JSON array of the same objects is accepted too);
- ``time`` integer ms from the start of the audio; ``type`` one of sentence, word, viseme, ssml; ``value``
  a string; ``start``/``end`` (text offsets) optional non-negative integers with start <= end, not used;
  other keys are ignored;
- times of each type must not go back;
- ``viseme``: the letter's representative IPA symbol (``data/polly.csv``) becomes a phoneme lasting until
  the next viseme mark, the last one until the end; unknown letters are dropped with a note (the previous
  viseme holds);
- ``word``: a word from its mark to the next word or the next ``sil`` viseme, whichever is first;
- ``sentence``: from its mark to the next sentence mark; kept when there is no script, or when the script
  has as many (text) sentences, else dropped with a note;
- ``ssml``: marks named ``b<N>`` are the script's bookmark N (:func:`pair_marks`);
- no end time: the duration is the given audio duration, else the last mark + the tail.
"""

from __future__ import annotations

from typing import Any

from ...numtext import shown
from ...script import Script
from ...timing.timeline import MAX_DURATION_MS, SentenceTiming, Timeline, WordTiming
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

__all__ = ["POLLY_TYPES", "import_polly"]

POLLY_TYPES = ("sentence", "word", "viseme", "ssml")
_LETTERS = VISEME_SETS["polly"]


def import_polly(text: str, source: str, script: Script | None, options: ImportOptions) -> ImportResult:
    by_type: dict[str, list[tuple[int, str, JsonSpot]]] = {t: [] for t in POLLY_TYPES}
    last_time = 0
    for spot, record in json_records(text, source, "speech marks"):
        if not isinstance(record, dict):
            raise spot.error('expected a speech-mark object {"time", "type", "value", ...}')
        time = json_int(record, "time", spot, 0, MAX_DURATION_MS, what="a time in integer ms")
        kind = json_str(record, "type", spot)
        assert time is not None and kind is not None
        if kind not in POLLY_TYPES:
            raise spot.error(f"expected a speech-mark type ({', '.join(POLLY_TYPES)}), found {shown(kind)}", "type")
        value = json_str(record, "value", spot)
        assert value is not None
        start = json_int(record, "start", spot, 0, 2**62, required=False, what="a text offset")
        end = json_int(record, "end", spot, 0, 2**62, required=False, what="a text offset")
        if start is not None and end is not None and end < start:
            raise spot.error(f"expected end >= start ({start}), found {end}", "end")
        events = by_type[kind]
        if events and time < events[-1][0]:
            raise spot.error(f"expected {kind} marks in time order, found {time} ms after {events[-1][0]} ms", "time")
        events.append((time, value, spot))
        last_time = max(last_time, time)
    notes: list[str] = []
    duration, more = resolve_duration(last_time, options, source, has_end=False, what="Polly speech marks")
    notes += more

    visemes: list[tuple[int, str, str]] = []
    unknown: dict[str, int] = {}
    for time, letter, _ in by_type["viseme"]:
        if letter not in _LETTERS.ipa:
            unknown[letter] = unknown.get(letter, 0) + 1
            continue
        visemes.append((time, _LETTERS.ipa[letter], letter))
    if unknown:
        listed = ", ".join(f"{shown(k)} x{n}" for k, n in sorted(unknown.items())[:8])
        notes.append(f"viseme letters not in the Polly table dropped (the previous viseme holds): {listed}")
    if not by_type["viseme"]:
        notes.append("no viseme marks: FAP 1 stays neutral (request the 'viseme' speech-mark type)")
    phonemes = phonemes_from_starts(visemes, duration)

    silences = [time for time, letter, _ in by_type["viseme"] if letter == "sil"]
    words = _words(by_type["word"], silences, duration)
    sentences, more = _sentences(by_type["sentence"], script, duration)
    notes += more
    marks = [Mark(value, time, spot, "value", "time") for time, value, spot in by_type["ssml"]]
    bookmarks, more = pair_marks(marks, script)
    notes += more
    unplaced = any(b.time_ms is None for b in bookmarks)
    if script is not None and unplaced and len(words) != len(script.words):
        notes.append(
            f"the file has {len(words)} word mark(s), the script {len(script.words)} word(s): "
            "bookmarks without a mark cannot be placed by their word"
        )
    timeline = Timeline(
        duration, phonemes, words, bookmarks, sentences, {"name": "amazon-polly", "imported_from": "polly speech marks"}
    )
    return ImportResult(timeline, tuple(notes))


def _words(marks: list[tuple[int, str, Any]], silences: list[int], duration: int) -> tuple[WordTiming, ...]:
    out: list[WordTiming] = []
    s = 0
    for i, (time, text, _) in enumerate(marks):
        end = marks[i + 1][0] if i + 1 < len(marks) else duration
        while s < len(silences) and silences[s] <= time:
            s += 1
        if s < len(silences):
            end = min(end, silences[s])
        out.append(WordTiming(text, time, end))
    return tuple(out)


def _sentences(
    marks: list[tuple[int, str, Any]], script: Script | None, duration: int
) -> tuple[tuple[SentenceTiming, ...], list[str]]:
    indices = list(range(len(marks)))
    if script is not None:
        spoken = [s.index for s in script.sentences if s.pause_ms is None]
        if len(spoken) != len(marks):
            if not marks:
                return (), []
            return (), [
                (
                    f"the file has {len(marks)} sentence mark(s), the script {len(spoken)} sentence(s): "
                    "sentence times left out"
                )
            ]
        indices = spoken
    out = []
    for i, (time, _, _) in enumerate(marks):
        end = marks[i + 1][0] if i + 1 < len(marks) else duration
        out.append(SentenceTiming(indices[i], time, end))
    return tuple(out), []
