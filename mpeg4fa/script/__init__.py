"""The script language: text with ``<FAP n (s) a T>`` bookmarks (the paper, section 3)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_exports

if TYPE_CHECKING:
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

# name -> the module it is re-exported from, imported on first use
__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "MAX_INTENSITY": ".bookmark",
        "MAX_TRANSITION_MS": ".bookmark",
        "Bookmark": ".bookmark",
        "validate_bookmark": ".bookmark",
        "Script": ".parser",
        "ScriptBuilder": ".parser",
        "Sentence": ".parser",
        "Word": ".parser",
        "collapse_whitespace": ".parser",
        "parse_script": ".parser",
        "parse_script_bytes": ".parser",
        "parse_sentence_texts": ".parser",
        "read_script": ".parser",
    },
)
