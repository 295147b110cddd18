"""The timeline: what a TTS reports through the paper's "second output interface" (section 3).

Phonemes with start and duration, words with start and end, the time of every bookmark and the total
duration, all in integer milliseconds from the start of the audio.  Its JSON form (``mpeg4fa-timing``,
version 1) is written by ``mpeg4fa speak`` and read by ``mpeg4fa animate --timing``; spec_notes.md
("Timeline") documents it.  Extra keys are allowed and ignored.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..errors import InputError
from ..fileio import display_name, read_input_bytes
from ..numtext import NumberError, load_json, shown
from ..strictjson import lone_surrogate

__all__ = [
    "MAX_DURATION_MS",
    "MAX_EVENTS",
    "MAX_TIMELINE_BYTES",
    "TIMELINE_FORMAT",
    "TIMELINE_VERSION",
    "BookmarkTiming",
    "PhonemeTiming",
    "SentenceTiming",
    "Timeline",
    "WordTiming",
    "read_timeline",
    "timeline_from_json",
    "timeline_to_json",
]

TIMELINE_FORMAT = "mpeg4fa-timing"
TIMELINE_VERSION = 1
MAX_DURATION_MS = 24 * 3600 * 1000
"""Timelines longer than 24 hours are refused."""
MAX_EVENTS = 5_000_000
"""At most this many phonemes (or words, or bookmarks) in one timeline."""
MAX_TIMELINE_BYTES = 512 << 20
"""Timeline files larger than 512 MiB are refused before they are read."""


@dataclass(frozen=True, slots=True)
class PhonemeTiming:
    """One phoneme: IPA symbol ("" for a pause), start and duration in ms, the engine's own mnemonic."""

    symbol: str
    start_ms: int
    duration_ms: int
    mnemonic: str | None = None

    @property
    def end_ms(self) -> int:
        return self.start_ms + self.duration_ms


@dataclass(frozen=True, slots=True)
class WordTiming:
    text: str
    start_ms: int
    end_ms: int


@dataclass(frozen=True, slots=True)
class BookmarkTiming:
    """The time of the script's bookmark number ``index`` (0-based, script order); None = not reported."""

    index: int
    time_ms: int | None


@dataclass(frozen=True, slots=True)
class SentenceTiming:
    """Where the script's sentence ``index`` starts and ends in the audio."""

    index: int
    start_ms: int
    end_ms: int


@dataclass(frozen=True, slots=True)
class Timeline:
    duration_ms: int
    phonemes: tuple[PhonemeTiming, ...] = ()
    words: tuple[WordTiming, ...] = ()
    bookmarks: tuple[BookmarkTiming, ...] = ()
    sentences: tuple[SentenceTiming, ...] = ()
    engine: Mapping[str, str] = field(default_factory=dict)
    """Who produced it: at least ``name``, ``version`` and ``voice`` for a real TTS."""
    source: str | None = field(default=None, compare=False)
    """The input it was read from (a timeline file, a TTSI stream, an imported file), or None (the speech
    engine's): the converter's errors name it."""
    source_bytes: int | None = field(default=None, compare=False)
    """That input's size: the converter makes at most its frame budget of frames (``fap_table.frame_limit``).
    ``source`` and ``source_bytes`` are not part of the timeline's value: equality and the JSON leave them out."""

    def transmitted(self) -> Timeline:
        """What a container carries of this timeline (the timeline stream, 0.1's TTSI prosody): no mnemonics, no
        engine details."""
        from dataclasses import replace

        return replace(self, phonemes=tuple(replace(p, mnemonic=None) for p in self.phonemes), engine={})

    def phonemes_by_sentence(self) -> list[list[PhonemeTiming]]:
        """Each sentence's phonemes, in order: a phoneme belongs to the sentence it starts in (before the next
        sentence's start; one before the first sentence, to the first)."""
        groups: list[list[PhonemeTiming]] = [[] for _ in self.sentences]
        k = 0
        for p in self.phonemes:
            while k + 1 < len(self.sentences) and p.start_ms >= self.sentences[k + 1].start_ms:
                k += 1
            groups[k].append(p)
        return groups

    def bookmark_time(self, index: int) -> int | None:
        for b in self.bookmarks:
            if b.index == index:
                return b.time_ms
        return None


def timeline_to_json(timeline: Timeline) -> str:
    """The JSON form: deterministic (fixed key order, one event per line, LF, final newline)."""

    def dump(obj: Any) -> str:
        return json.dumps(obj, ensure_ascii=False, separators=(", ", ": "))

    def block(name: str, rows: Sequence[dict[str, Any]]) -> str:
        if not rows:
            return f' "{name}": []'
        return f' "{name}": [\n' + ",\n".join("  " + dump(r) for r in rows) + "\n ]"

    head = {"format": TIMELINE_FORMAT, "version": TIMELINE_VERSION, "duration_ms": timeline.duration_ms}
    parts = [" " + dump(head)[1:-1]]
    parts.append(f' "engine": {dump(dict(timeline.engine))}')
    parts.append(
        block(
            "phonemes",
            [
                {
                    "symbol": p.symbol,
                    "start_ms": p.start_ms,
                    "duration_ms": p.duration_ms,
                    **({"mnemonic": p.mnemonic} if p.mnemonic is not None else {}),
                }
                for p in timeline.phonemes
            ],
        )
    )
    parts.append(block("words", [{"text": w.text, "start_ms": w.start_ms, "end_ms": w.end_ms} for w in timeline.words]))
    parts.append(block("bookmarks", [{"index": b.index, "time_ms": b.time_ms} for b in timeline.bookmarks]))
    parts.append(
        block("sentences", [{"index": s.index, "start_ms": s.start_ms, "end_ms": s.end_ms} for s in timeline.sentences])
    )
    return "{\n" + ",\n".join(parts) + "\n}\n"


class _Reader:
    """Typed access to parsed JSON with the JSON path in every error."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, path: str, message: str) -> InputError:
        return InputError(f"{path}: {message}", source=self.source)

    def obj(self, value: Any, path: str) -> Mapping[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(path, f"expected an object, found {type(value).__name__}")
        return value

    def list(self, value: Any, path: str) -> list[Any]:
        if not isinstance(value, list):
            raise self.fail(path, f"expected a list, found {type(value).__name__}")
        if len(value) > MAX_EVENTS:
            raise self.fail(path, f"more than {MAX_EVENTS} entries")
        return value

    def int(self, value: Any, path: str, low: int = 0, high: int = MAX_DURATION_MS) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(path, f"expected an integer, found {json.dumps(value)[:40]}")
        if not low <= value <= high:
            raise self.fail(path, f"expected {low}..{high}, found {value}")
        return value

    def str(self, value: Any, path: str) -> str:
        if not isinstance(value, str):
            raise self.fail(path, f"expected a string, found {json.dumps(value)[:40]}")
        bad = lone_surrogate(value)
        if bad is not None:  # "\ud800": no UTF-8 output (a TTSI stream, a timeline file) can hold it
            raise self.fail(path, f"expected text, found a lone surrogate U+{ord(value[bad]):04X} at character {bad}")
        return value


def timeline_from_json(text: str, source: str = "<timeline>") -> Timeline:
    """Parse and validate the JSON form.

    Raises:
        InputError: malformed JSON (at line:column), a wrong format/version, a missing key, a value of the
            wrong type or out of range, events out of time order, events past ``duration_ms``.
    """
    try:
        doc = load_json(text)
    except json.JSONDecodeError as e:
        raise InputError(f"not JSON: {e.msg}", source=source, line=e.lineno, column=e.colno) from None
    except RecursionError:
        raise InputError("JSON nested too deeply", source=source) from None
    except NumberError as e:  # an exponent out of range, more digits than int() reads, NaN, Infinity
        raise InputError(
            f"not JSON mpeg4fa reads: the number {shown(e.text)}: {e.reason}",
            source=source,
            line=e.line,
            column=e.column,
        ) from None
    r = _Reader(source)
    top = r.obj(doc, "$")
    if top.get("format") != TIMELINE_FORMAT:
        raise r.fail("$.format", f"expected {TIMELINE_FORMAT!r}, found {json.dumps(top.get('format'))[:40]}")
    if top.get("version") != TIMELINE_VERSION:
        raise r.fail("$.version", f"expected {TIMELINE_VERSION}, found {json.dumps(top.get('version'))[:40]}")
    if "duration_ms" not in top:
        raise r.fail("$", "missing key 'duration_ms'")
    duration = r.int(top["duration_ms"], "$.duration_ms")
    engine_raw = r.obj(top.get("engine", {}), "$.engine")
    engine = {r.str(k, "$.engine"): r.str(v, f"$.engine.{k}") for k, v in engine_raw.items() if isinstance(v, str)}

    def items(key: str) -> list[tuple[str, Mapping[str, Any]]]:
        rows = r.list(top.get(key, []), f"$.{key}")
        return [(f"$.{key}[{i}]", r.obj(row, f"$.{key}[{i}]")) for i, row in enumerate(rows)]

    def need(row: Mapping[str, Any], path: str, key: str) -> Any:
        if key not in row:
            raise r.fail(path, f"missing key {key!r}")
        return row[key]

    phonemes = []
    last = 0
    for path, row in items("phonemes"):
        start = r.int(need(row, path, "start_ms"), path + ".start_ms")
        dur = r.int(need(row, path, "duration_ms"), path + ".duration_ms")
        if start < last:
            raise r.fail(path + ".start_ms", f"phonemes must be in time order: {start} < {last}")
        if start + dur > duration:
            raise r.fail(path, f"ends at {start + dur} ms, after duration_ms {duration}")
        mnemonic = row.get("mnemonic")
        phonemes.append(
            PhonemeTiming(
                r.str(need(row, path, "symbol"), path + ".symbol"),
                start,
                dur,
                None if mnemonic is None else r.str(mnemonic, path + ".mnemonic"),
            )
        )
        last = start
    words = []
    for path, row in items("words"):
        start = r.int(need(row, path, "start_ms"), path + ".start_ms")
        end = r.int(need(row, path, "end_ms"), path + ".end_ms", start, duration)
        words.append(WordTiming(r.str(need(row, path, "text"), path + ".text"), start, end))
    bookmarks = []
    seen: set[int] = set()
    for path, row in items("bookmarks"):
        index = r.int(need(row, path, "index"), path + ".index", 0, MAX_EVENTS)
        if index in seen:
            raise r.fail(path + ".index", f"bookmark {index} appears twice")
        seen.add(index)
        raw_time = row.get("time_ms")
        time = None if raw_time is None else r.int(raw_time, path + ".time_ms", 0, duration)
        bookmarks.append(BookmarkTiming(index, time))
    sentences = []
    for path, row in items("sentences"):
        start = r.int(need(row, path, "start_ms"), path + ".start_ms", 0, duration)
        sentences.append(
            SentenceTiming(
                r.int(need(row, path, "index"), path + ".index", 0, MAX_EVENTS),
                start,
                r.int(need(row, path, "end_ms"), path + ".end_ms", start, duration),
            )
        )
    return Timeline(
        duration, tuple(phonemes), tuple(words), tuple(bookmarks), tuple(sentences), engine, source, len(text)
    )


def read_timeline(path: str) -> Timeline:
    """Read a timeline JSON file (``-`` = stdin)."""
    data = read_input_bytes(path, limit=MAX_TIMELINE_BYTES)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise InputError(f"invalid UTF-8 at byte {e.start}", source=display_name(path), bit=e.start * 8) from None
    return timeline_from_json(text, display_name(path))
