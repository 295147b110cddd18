"""Phone-level inputs: MBROLA ``.pho`` and label files of segment end times (MaryTTS, Festival).

MBROLA ``.pho`` (one phoneme per line: ``name duration_ms [position% pitch_Hz]...``):

- ``;`` starts a comment to the end of the line; blank lines are skipped; spaces and tabs separate; a line
  that is only ``#`` (MBROLA's flush command) is skipped;
- the duration is a plain decimal >= 0 in ms; pitch pairs are (position 0..100 % of the duration, pitch
  > 0 Hz), decimals allowed; they are checked and not used (FAP animation ignores F0);
- start times are the running sum of the exact durations, each boundary rounded half up to a ms, so
  decimal durations never drift.

Segment end-time label files (MaryTTS ``REALISED_DURATIONS``, Festival ``utt.save.segs``):

- an optional header up to a line that is only ``#``; then per phone ``end_seconds [colour] label``, e.g.
  ``0.075 125 _``; a ``;`` field after the label (xlabel extra fields) is ignored;
- end times must not go back; a phone lasts from the previous end (0 for the first) to its own;
- MaryTTS >= 5.2 reports a ~2 s pause that is not in the audio (peers.md s1, marytts #1032): pauses
  longer than ``drop_pauses_over_ms`` are removed and later times moved earlier; without the option a
  pause of 1.5 s or more gets a note.

Phone names go to IPA through a phone set (``phonesets``): SAMPA for MBROLA and MaryTTS, ARPAbet for
Festival, unless the options say otherwise.  None of these formats has words or marks.
"""

from __future__ import annotations

from fractions import Fraction

from ...numtext import shown
from ...script import Script
from ...timing.timeline import MAX_DURATION_MS, PhonemeTiming, Timeline
from ..phonesets import to_ipa
from ._common import (
    ImportOptions,
    ImportResult,
    TextSpot,
    check_count,
    decimal_token,
    resolve_duration,
    seconds_to_ms,
    split_lines,
    tokens,
)

__all__ = ["LONG_PAUSE_MS", "import_festival", "import_marytts", "import_mbrola"]

LONG_PAUSE_MS = 1500
"""A pause this long in a label file gets a note (the MaryTTS phantom pause is ~2 s)."""

# (name as written, IPA, start ms, end ms)
_Phone = tuple[str, str, int, int]


def _no_marks(script: Script | None, what: str) -> list[str]:
    if script is not None and script.bookmarks:
        return [
            f"{what} carries no words or marks: the script's {len(script.bookmarks)} bookmark(s) take the end of speech"
        ]
    return []


def _finish(
    phones: list[_Phone],
    phone_set: str,
    source: str,
    script: Script | None,
    options: ImportOptions,
    what: str,
    engine: str,
    notes: list[str],
) -> ImportResult:
    unknown: set[str] = set()
    out: list[PhonemeTiming] = []
    for name, ipa, start, end in phones:
        out.append(PhonemeTiming(ipa, start, end - start, name))
    for name, _, _, _ in phones:
        unknown.update(to_ipa(name, phone_set)[1])
    last = phones[-1][3] if phones else 0
    duration, more = resolve_duration(last, options, source, has_end=True, what=what)
    notes = notes + more
    if unknown:
        shown = " ".join(sorted(unknown)[:12])
        notes.append(f"symbols not in the {phone_set} table kept as they are: {shown}")
    notes += _no_marks(script, what)
    timeline = Timeline(duration, tuple(out), engine={"name": engine, "imported_from": what})
    return ImportResult(timeline, tuple(notes))


def _ipa(name: str, phone_set: str) -> str:
    return to_ipa(name, phone_set)[0]


def import_mbrola(text: str, source: str, script: Script | None, options: ImportOptions) -> ImportResult:
    phone_set = options.phone_set or "sampa"
    phones: list[_Phone] = []
    total = Fraction(0)
    start = 0
    for number, raw in split_lines(text):
        line = raw.split(";", 1)[0]
        toks = tokens(line)
        if not toks or (len(toks) == 1 and toks[0][1] == "#"):
            continue
        if len(toks) < 2:
            raise TextSpot(source, number, len(line.rstrip(" \t")) + 1, raw).error(
                f"expected a duration in ms after the phoneme {shown(toks[0][1])}"
            )
        column, text_ = toks[1]
        duration = decimal_token(text_)
        if duration is None or duration < 0:
            raise TextSpot(source, number, column, raw).error(
                f"expected a duration in ms (a number >= 0), found {shown(text_)}"
            )
        pairs = toks[2:]
        if len(pairs) % 2:
            raise TextSpot(source, number, len(line.rstrip(" \t")) + 1, raw).error(
                f"expected a pitch value (Hz) after the position {shown(pairs[-1][1])}",
                hint="pitch targets come in pairs: position (% of the duration) and pitch (Hz)",
            )
        for i in range(0, len(pairs), 2):
            (pcol, ptext), (fcol, ftext) = pairs[i], pairs[i + 1]
            position = decimal_token(ptext)
            if position is None or not 0 <= position <= 100:
                raise TextSpot(source, number, pcol, raw).error(
                    f"expected a position 0..100 (% of the duration), found {shown(ptext)}"
                )
            pitch = decimal_token(ftext)
            if pitch is None or pitch <= 0:
                raise TextSpot(source, number, fcol, raw).error(f"expected a pitch in Hz (> 0), found {shown(ftext)}")
        total += duration
        if total > MAX_DURATION_MS:
            raise TextSpot(source, number, column, raw).error(
                f"expected at most {MAX_DURATION_MS} ms in total, found more"
            )
        end = int(total + Fraction(1, 2))
        name = toks[0][1]
        check_count(len(phones) + 1, TextSpot(source, number, 1, raw), "phonemes")
        phones.append((name, _ipa(name, phone_set), start, end))
        start = end
    if not phones:
        raise TextSpot(source, 1, 1, "").error("expected MBROLA phoneme lines '<phoneme> <ms> ...', found none")
    return _finish(phones, phone_set, source, script, options, "MBROLA .pho", "mbrola", [])


def _labels(
    text: str, source: str, phone_set: str, options: ImportOptions, what: str
) -> tuple[list[_Phone], list[str]]:
    lines = list(split_lines(text))
    first = next((i + 1 for i, (_, line) in enumerate(lines) if line.strip(" \t") == "#"), 0)
    phones: list[_Phone] = []
    previous = 0
    for number, line in lines[first:]:
        toks = tokens(line)
        if not toks:
            continue
        semicolon = next((i for i, (_, t) in enumerate(toks) if t.startswith(";")), len(toks))
        fields = toks[:semicolon]
        if len(fields) not in (2, 3):
            at = fields[3][0] if len(fields) > 3 else (toks[0][0] if not fields else len(line.rstrip(" \t")) + 1)
            raise TextSpot(source, number, at, line).error(
                f"expected '<end seconds> [colour] <phone>' (2 or 3 fields), found {len(fields)}"
            )
        column, end_text = fields[0]
        seconds = decimal_token(end_text)
        if seconds is None or seconds < 0 or seconds * 1000 > MAX_DURATION_MS:
            raise TextSpot(source, number, column, line).error(
                f"expected an end time in seconds (0 or more), found {shown(end_text)}"
            )
        if len(fields) == 3 and decimal_token(fields[1][1]) is None:
            raise TextSpot(source, number, fields[1][0], line).error(
                f"expected a number (the label colour) before the phone, found {shown(fields[1][1])}"
            )
        end = seconds_to_ms(seconds)
        if end < previous:
            raise TextSpot(source, number, column, line).error(
                f"expected end times in order, found {end} ms after {previous} ms"
            )
        name = fields[-1][1]
        check_count(len(phones) + 1, TextSpot(source, number, 1, line), "phones")
        phones.append((name, _ipa(name, phone_set), previous, end))
        previous = end
    if not phones:
        raise TextSpot(source, 1, 1, "").error(f"expected {what} lines '<end seconds> <colour> <phone>', found none")
    return _drop_pauses(phones, options, what)


def _drop_pauses(phones: list[_Phone], options: ImportOptions, what: str) -> tuple[list[_Phone], list[str]]:
    limit = options.drop_pauses_over_ms
    if limit is None:
        longest = max((end - start for _, ipa, start, end in phones if ipa == ""), default=0)
        if longest >= LONG_PAUSE_MS:
            return phones, [
                (
                    f"{what} has a pause of {longest} ms: if the audio has no such pause (MaryTTS >= 5.2), "
                    "drop it with the drop-pauses-over option"
                )
            ]
        return phones, []
    out: list[_Phone] = []
    shift = dropped = 0
    for name, ipa, start, end in phones:
        if ipa == "" and end - start > limit:
            shift += end - start
            dropped += 1
            continue
        out.append((name, ipa, start - shift, end - shift))
    notes = [f"dropped {dropped} pause(s) longer than {limit} ms ({shift} ms in all); later times moved earlier"]
    return out, notes if dropped else []


def import_marytts(text: str, source: str, script: Script | None, options: ImportOptions) -> ImportResult:
    phone_set = options.phone_set or "sampa"
    phones, notes = _labels(text, source, phone_set, options, "MaryTTS REALISED_DURATIONS")
    return _finish(phones, phone_set, source, script, options, "MaryTTS REALISED_DURATIONS", "marytts", notes)


def import_festival(text: str, source: str, script: Script | None, options: ImportOptions) -> ImportResult:
    phone_set = options.phone_set or "arpabet"
    phones, notes = _labels(text, source, phone_set, options, "Festival segments")
    return _finish(phones, phone_set, source, script, options, "Festival segments", "festival", notes)
