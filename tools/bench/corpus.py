"""The benchmark corpus (bench/corpus/): the nine scripts, said once or ``factor`` times in a row, and the
seeded FAP-table corpus of fap_tables.py."""

from __future__ import annotations

import dataclasses
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CORPUS = ROOT / "bench" / "corpus"
RESULTS = ROOT / "bench" / "results.json"
REFERENCE = ROOT / "bench" / "reference.json"
sys.path.insert(0, str(CORPUS))
try:
    import mpeg4fa  # noqa: F401  (the installed package, or the one PYTHONPATH names)
except ImportError:
    sys.path.insert(0, str(ROOT))

from fap_tables import dense_table

from mpeg4fa.script import Script, parse_script
from mpeg4fa.timing import BookmarkTiming, SentenceTiming, Timeline, WordTiming

__all__ = [
    "CORPUS",
    "DENSE_SECONDS",
    "FPS",
    "REFERENCE",
    "RESULTS",
    "ROOT",
    "VOICES",
    "Item",
    "dense_table",
    "load_corpus",
    "repeat",
]

VOICES = {"en": "en-us", "de": "de", "fr": "fr"}
FPS = 25
DENSE_SECONDS = 300


@dataclass
class Item:
    name: str
    voice: str
    text: str
    script: Script


def load_corpus() -> list[Item]:
    items = []
    for path in sorted(CORPUS.glob("*.txt")):
        text = path.read_text(encoding="utf-8")
        items.append(Item(path.stem, VOICES[path.name[:2]], text, parse_script(text, str(path))))
    return items


def repeat(item: Item, timeline: Timeline, factor: int) -> tuple[Script, Timeline]:
    """The script said ``factor`` times in a row, and its timeline: the same one, shifted each time.

    Exact for espeak-ng, whose sentences do not depend on each other, up to the millisecond rounding of
    sentence starts.
    """
    script = parse_script("\n\n".join([item.text.strip()] * factor), item.name)
    if len(script.sentences) != factor * len(item.script.sentences):
        raise AssertionError("repeating the script changed its sentences")
    d, nb, ns = timeline.duration_ms, len(item.script.bookmarks), len(item.script.sentences)
    shift = range(factor)
    return script, Timeline(
        d * factor,
        tuple(dataclasses.replace(p, start_ms=p.start_ms + r * d) for r in shift for p in timeline.phonemes),
        tuple(WordTiming(w.text, w.start_ms + r * d, w.end_ms + r * d) for r in shift for w in timeline.words),
        tuple(
            BookmarkTiming(b.index + r * nb, None if b.time_ms is None else b.time_ms + r * d)
            for r in shift
            for b in timeline.bookmarks
        ),
        tuple(
            SentenceTiming(s.index + r * ns, s.start_ms + r * d, s.end_ms + r * d)
            for r in shift
            for s in timeline.sentences
        ),
        timeline.engine,
    )
