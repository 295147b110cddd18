"""What every importer shares: options, results, error locations, numbers, marks and durations.

Errors are :class:`~mpeg4fa.errors.InputError` with ``file:line:column`` for text formats and JSON lines,
or the JSON path (``$.mouthCues[3].start: ...``) for JSON documents; nothing else escapes an importer.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from decimal import ROUND_HALF_UP, Decimal, InvalidOperation, localcontext
from fractions import Fraction
from typing import Any

from ...errors import InputError, UsageError
from ...numtext import NumberError, parse_number, shown
from ...numtext import load_json as bounded_json
from ...script import Script
from ...strictjson import DuplicateKey, lone_surrogate, unique_keys
from ...timing.timeline import MAX_DURATION_MS, MAX_EVENTS, BookmarkTiming, PhonemeTiming, Timeline
from ..phonesets import PHONE_SETS

__all__ = [
    "DEFAULT_TAIL_MS",
    "MAX_TAIL_MS",
    "ImportOptions",
    "ImportResult",
    "JsonSpot",
    "Mark",
    "Spot",
    "TextSpot",
    "check_count",
    "decimal_token",
    "json_int",
    "json_records",
    "json_seconds_ms",
    "json_str",
    "load_json",
    "pair_marks",
    "phonemes_from_starts",
    "resolve_duration",
    "seconds_to_ms",
    "split_lines",
    "tokens",
]

DEFAULT_TAIL_MS = 200
"""How long the last event of a start-times-only file (Polly, Azure, Rhubarb TSV) lasts without a given
audio duration: a little longer than a typical phoneme, so the last viseme is seen and a final silence
mark settles (project decision; Azure's derived duration is known to fall short of the audio, peers.md s1)."""
MAX_TAIL_MS = 60_000

_TOKEN_RE = re.compile(r"[^ \t]+")
_MARK_RE = re.compile(r"b(0|[1-9][0-9]{0,8})")
_MAX_TOKEN = 40
_MAX_EXCERPT = 200


@dataclass(frozen=True)
class ImportOptions:
    """How an importer fills in what a foreign file does not say.

    Args:
        duration_ms: the audio's duration; without it a file with start times only ends ``tail_ms`` after
            its last event, and other files end at their last end time.
        tail_ms: see :data:`DEFAULT_TAIL_MS`.
        phone_set: ``sampa``, ``arpabet`` or ``ipa`` for phone-level inputs (None: the format's default).
        drop_pauses_over_ms: pauses longer than this are removed and later times moved earlier (MaryTTS
            >= 5.2 reports a ~2 s pause that is not in the audio, peers.md s1).
    """

    duration_ms: int | None = None
    tail_ms: int = DEFAULT_TAIL_MS
    phone_set: str | None = None
    drop_pauses_over_ms: int | None = None

    def __post_init__(self) -> None:
        if self.duration_ms is not None and not 0 <= self.duration_ms <= MAX_DURATION_MS:
            raise UsageError(f"audio duration must be 0..{MAX_DURATION_MS} ms, got {self.duration_ms}")
        if not 0 <= self.tail_ms <= MAX_TAIL_MS:
            raise UsageError(f"tail must be 0..{MAX_TAIL_MS} ms, got {self.tail_ms}")
        if self.phone_set is not None and self.phone_set not in PHONE_SETS:
            raise UsageError(f"unknown phone set {self.phone_set!r} (expected one of {', '.join(PHONE_SETS)})")
        if self.drop_pauses_over_ms is not None and self.drop_pauses_over_ms < 1:
            raise UsageError(f"drop_pauses_over_ms must be >= 1, got {self.drop_pauses_over_ms}")


@dataclass(frozen=True)
class ImportResult:
    """The imported timeline and every interpretation the importer made (for ``mpeg4fa: note:`` lines)."""

    timeline: Timeline
    notes: tuple[str, ...] = ()


# -- error locations ---------------------------------------------------------------------------------


class Spot:
    """Where an item of the input is; makes the InputError for a problem there."""

    def error(self, message: str, key: str | None = None, hint: str | None = None) -> InputError:
        raise NotImplementedError


def _excerpt(text: str) -> str | None:
    return text.replace("\t", " ") if len(text) <= _MAX_EXCERPT else None


@dataclass(frozen=True)
class TextSpot(Spot):
    """A token of a text line: ``file:line:column`` with the line and a caret."""

    source: str
    line: int
    column: int
    text: str

    def error(self, message: str, key: str | None = None, hint: str | None = None) -> InputError:
        excerpt = _excerpt(self.text)
        return InputError(
            message,
            source=self.source,
            line=self.line,
            column=self.column if excerpt is not None else None,
            excerpt=excerpt,
            hint=hint,
        )


@dataclass(frozen=True)
class JsonSpot(Spot):
    """A JSON value: its path, and for JSON lines also the line (the column of ``key``'s value)."""

    source: str
    path: str
    line: int | None = None
    text: str | None = None

    def child(self, key: str | int) -> JsonSpot:
        suffix = f"[{key}]" if isinstance(key, int) else f".{key}"
        return JsonSpot(self.source, self.path + suffix, self.line, self.text)

    def error(self, message: str, key: str | None = None, hint: str | None = None) -> InputError:
        where = self.path if key is None else f"{self.path}.{key}"
        if self.line is None or self.text is None:
            return InputError(f"{where}: {message}", source=self.source, hint=hint)
        column = 1
        if key is not None:
            found = re.search(r'"' + re.escape(key) + r'"\s*:\s*', self.text)
            column = found.end() + 1 if found else 1
        excerpt = _excerpt(self.text)
        return InputError(
            f"{where}: {message}",
            source=self.source,
            line=self.line,
            column=column if excerpt is not None else None,
            excerpt=excerpt,
            hint=hint,
        )


# -- text ------------------------------------------------------------------------------------------


def split_lines(text: str) -> Iterator[tuple[int, str]]:
    """(1-based number, line without CR/LF) for every line; a run of carriage returns before the LF is one
    line end (``\r\r\r\r\r\n`` in the numediart MBROLA voices' .pho files): a line of them is blank."""
    for number, raw in enumerate(text.split("\n"), 1):
        yield number, raw.rstrip("\r")


def tokens(line: str) -> list[tuple[int, str]]:
    """The space/tab-separated tokens of a line with their 1-based columns."""
    return [(m.start() + 1, m.group()) for m in _TOKEN_RE.finditer(line)]


def decimal_token(text: str) -> Fraction | None:
    """A plain decimal (numtext's grammar without an exponent, at most 40 characters) as an exact Fraction,
    else None."""
    if len(text) > _MAX_TOKEN:
        return None
    try:
        return parse_number(text, exponent=False)
    except NumberError:
        return None


def seconds_to_ms(seconds: Fraction) -> int:
    """Seconds to integer ms, rounded half up (seconds >= 0)."""
    return int(seconds * 1000 + Fraction(1, 2))


def check_count(count: int, spot: Spot, what: str) -> None:
    if count > MAX_EVENTS:
        raise spot.error(f"expected at most {MAX_EVENTS} {what}, found more")


# -- JSON ------------------------------------------------------------------------------------------


def load_json(text: str, source: str, line: int | None = None) -> Any:
    """Parse JSON with exact decimals (``Decimal``, through numtext's bounded grammar) and no duplicate keys;
    errors at line:column.

    ``line`` is the line number of a single JSON line inside a bigger file.
    """
    try:
        return bounded_json(text, floats="decimal", object_pairs_hook=unique_keys)
    except json.JSONDecodeError as e:
        at = e.lineno if line is None else line
        lines = text.split("\n")
        excerpt = _excerpt(lines[e.lineno - 1]) if e.lineno <= len(lines) else None
        raise InputError(
            f"not JSON: {e.msg}",
            source=source,
            line=at,
            column=e.colno if excerpt is not None else None,
            excerpt=excerpt,
        ) from None
    except DuplicateKey as e:
        raise InputError(f"duplicate key {shown(e.key)} in a JSON object", source=source, line=line) from None
    except RecursionError:
        raise InputError("JSON nested too deeply", source=source, line=line) from None
    except NumberError as e:  # NaN/Infinity, an exponent out of range, too many digits
        number_line = e.line if line is None else line
        lines = text.split("\n") if e.line is not None else []
        excerpt = _excerpt(lines[e.line - 1]) if e.line is not None and e.line <= len(lines) else None
        raise InputError(
            f"not acceptable JSON: the number {shown(e.text)}: {e.reason}",
            source=source,
            line=number_line,
            column=e.column if excerpt is not None else None,
            excerpt=excerpt,
        ) from None


def json_records(text: str, source: str, what: str) -> list[tuple[JsonSpot, Any]]:
    """The records of a JSON array (``[...]``) or of JSON lines (one value per non-blank line)."""
    stripped = text.lstrip(" \t\r\n")
    if stripped.startswith("["):
        doc = load_json(text, source)
        if not isinstance(doc, list):  # pragma: no cover - a text starting with "[" parses to a list
            raise InputError(f"$: expected a JSON array of {what}", source=source)
        if len(doc) > MAX_EVENTS:
            raise InputError(f"$: expected at most {MAX_EVENTS} {what}, found {len(doc)}", source=source)
        root = JsonSpot(source, "$")
        return [(root.child(i), item) for i, item in enumerate(doc)]
    records: list[tuple[JsonSpot, Any]] = []
    for number, line in split_lines(text):
        if not line.strip(" \t"):
            continue
        spot = JsonSpot(source, "$", number, line)
        check_count(len(records) + 1, spot, what)
        records.append((spot, load_json(line, source, number)))
    return records


def _type_name(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value[:40], ensure_ascii=False)
    if isinstance(value, (int, Decimal)):
        text = str(value)
        return text if len(text) <= 40 else text[:40] + "..."
    return "an object" if isinstance(value, dict) else "an array" if isinstance(value, list) else type(value).__name__


def json_int(
    obj: Mapping[str, Any],
    key: str,
    spot: JsonSpot,
    low: int,
    high: int,
    *,
    required: bool = True,
    what: str = "an integer",
) -> int | None:
    if key not in obj:
        if required:
            raise spot.error(f"missing key {shown(key)}")
        return None
    value = obj[key]
    if isinstance(value, bool) or not isinstance(value, int):
        raise spot.error(f"expected {what}, found {_type_name(value)}", key)
    if not low <= value <= high:
        raise spot.error(f"expected {what} in {low}..{high}, found {_type_name(value)}", key)
    return value


def json_str(obj: Mapping[str, Any], key: str, spot: JsonSpot, *, required: bool = True) -> str | None:
    if key not in obj:
        if required:
            raise spot.error(f"missing key {shown(key)}")
        return None
    value = obj[key]
    if not isinstance(value, str):
        raise spot.error(f"expected a string, found {_type_name(value)}", key)
    bad = lone_surrogate(value)
    if bad is not None:  # "\ud800": the timeline could not be written or carried
        raise spot.error(f"expected text, found a lone surrogate U+{ord(value[bad]):04X} at character {bad}", key)
    return value


def json_seconds_ms(obj: Mapping[str, Any], key: str, spot: JsonSpot, *, required: bool = True) -> int | None:
    """A JSON number of seconds (>= 0) as integer ms, rounded half up, computed exactly."""
    if key not in obj:
        if required:
            raise spot.error(f"missing key {shown(key)}")
        return None
    value = obj[key]
    if isinstance(value, bool) or not isinstance(value, (int, Decimal)):
        raise spot.error(f"expected a number of seconds, found {_type_name(value)}", key)
    limit = MAX_DURATION_MS // 1000
    number = Decimal(value)
    if not number.is_finite() or number < 0 or number > limit:
        raise spot.error(f"expected seconds in 0..{limit}, found {_type_name(value)}", key)
    try:
        with localcontext() as ctx:
            ctx.prec = 40
            return int((number * 1000).quantize(Decimal(1), rounding=ROUND_HALF_UP))
    except (InvalidOperation, ArithmeticError):
        raise spot.error(f"expected a plain number of seconds, found {_type_name(value)}", key) from None


# -- marks (bookmarks) ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Mark:
    """A named mark of the foreign file (Polly ``ssml``, Azure ``BookmarkReached``) and its time."""

    name: str
    time_ms: int
    spot: Spot = field(compare=False)
    name_key: str | None = None  # where the name and the time are, for the caret
    time_key: str | None = None


def pair_marks(marks: Sequence[Mark], script: Script | None) -> tuple[tuple[BookmarkTiming, ...], list[str]]:
    """Marks named ``b0``, ``b1``, ... are the script's bookmarks 0, 1, ... (script order).

    Other names are ignored with a note.  With a script: a name beyond its bookmarks, a repeated name or
    marks going back in time is an error; bookmarks without a mark get ``time_ms = None`` (the converter
    then places them by the words, else at the end of speech) and a note.
    """
    count = None if script is None else len(script.bookmarks)
    found: dict[int, Mark] = {}
    ignored: list[str] = []
    for mark in marks:
        match = _MARK_RE.fullmatch(mark.name)
        if match is None:
            ignored.append(mark.name)
            continue
        index = int(match.group(1))
        if count is not None and index >= count:
            raise mark.spot.error(
                f"mark {shown(mark.name)} names bookmark {index}, but the script has {count} bookmark(s)",
                mark.name_key,
                hint="mark names are b0, b1, ...: the script's bookmarks in order from 0; "
                "pair the file with the script it was made from",
            )
        if index in found:
            raise mark.spot.error(
                f"mark {shown(mark.name)} appears twice (first at {found[index].time_ms} ms)", mark.name_key
            )
        found[index] = mark
    previous: Mark | None = None
    for index in sorted(found):
        mark = found[index]
        if previous is not None and mark.time_ms < previous.time_ms:
            raise mark.spot.error(
                f"mark {shown(mark.name)} at {mark.time_ms} ms comes before {shown(previous.name)} at {previous.time_ms} ms",
                mark.time_key,
                hint="bookmarks follow script order, so their marks cannot go back in time",
            )
        previous = mark
    notes: list[str] = []
    if ignored:
        listed = ", ".join(shown(name) for name in ignored[:5]) + (", ..." if len(ignored) > 5 else "")
        notes.append(f"{len(ignored)} mark(s) not named b<N> ignored: {listed}")
    if count is None:
        return tuple(BookmarkTiming(i, found[i].time_ms) for i in sorted(found)), notes
    missing = [i for i in range(count) if i not in found]
    if missing:
        listed = ", ".join(map(str, missing[:10])) + (", ..." if len(missing) > 10 else "")
        notes.append(
            f"{len(missing)} bookmark(s) without a mark in the file ({listed}): the converter places "
            "them at their word when the words match the script, else at the end of speech"
        )
    return tuple(BookmarkTiming(i, found[i].time_ms if i in found else None) for i in range(count)), notes


# -- durations --------------------------------------------------------------------------------------


def resolve_duration(
    last_ms: int, options: ImportOptions, source: str, *, has_end: bool, what: str
) -> tuple[int, list[str]]:
    """The timeline's duration: the given audio duration, else ``last_ms`` (+ the tail when the file has
    start times only)."""
    if options.duration_ms is not None:
        if options.duration_ms < last_ms:
            raise InputError(
                f"the audio duration {options.duration_ms} ms is before the file's last time {last_ms} ms",
                source=source,
                hint="the audio duration must cover every event of the file",
            )
        return options.duration_ms, []
    if has_end:
        return last_ms, []
    duration = last_ms + options.tail_ms
    if duration > MAX_DURATION_MS:
        raise InputError(f"the file's events reach {last_ms} ms; the limit is {MAX_DURATION_MS} ms", source=source)
    return duration, [
        (
            f"{what}: start times only, so the last event lasts {options.tail_ms} ms (duration "
            f"{duration} ms); give the audio's duration for an exact end"
        )
    ]


def phonemes_from_starts(events: Sequence[tuple[int, str, str]], end_ms: int) -> tuple[PhonemeTiming, ...]:
    """(start ms, IPA, mnemonic) in time order -> phonemes lasting until the next start (the last to the end)."""
    out: list[PhonemeTiming] = []
    for i, (start, ipa, mnemonic) in enumerate(events):
        stop = events[i + 1][0] if i + 1 < len(events) else end_ms
        out.append(PhonemeTiming(ipa, start, stop - start, mnemonic))
    return tuple(out)
