"""The script language: text with ``<FAP n (s) a T>`` bookmarks (the paper, section 3)."""

from .bookmark import MAX_INTENSITY, MAX_TRANSITION_MS, Bookmark, validate_bookmark
from .parser import (
    Script,
    ScriptBuilder,
    Sentence,
    Word,
    collapse_whitespace,
    parse_script,
    parse_script_bytes,
    parse_sentence_texts,
    read_script,
)

__all__ = [
    "MAX_INTENSITY",
    "MAX_TRANSITION_MS",
    "Bookmark",
    "Script",
    "ScriptBuilder",
    "Sentence",
    "Word",
    "collapse_whitespace",
    "parse_script",
    "parse_script_bytes",
    "parse_sentence_texts",
    "read_script",
    "validate_bookmark",
]
