"""Timing: the TTS's second output interface (phonemes, words, bookmarks with times)."""

from .timeline import (
    MAX_DURATION_MS,
    MAX_EVENTS,
    TIMELINE_FORMAT,
    TIMELINE_VERSION,
    BookmarkTiming,
    PhonemeTiming,
    SentenceTiming,
    Timeline,
    WordTiming,
    read_timeline,
    timeline_from_json,
    timeline_to_json,
)

__all__ = [
    "MAX_DURATION_MS",
    "MAX_EVENTS",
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
