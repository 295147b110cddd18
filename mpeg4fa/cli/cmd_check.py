"""``mpeg4fa check SCRIPT``: validate a script and list its sentences and bookmarks."""

from __future__ import annotations

import argparse
import json
import sys

from ..face.tables import EXPRESSIONS, fap
from ..script import Bookmark, Script, read_script
from ..speech.cli_support import add_max_duration_arg


def _describe(b: Bookmark) -> str:
    if b.fap == 2:
        assert b.expression is not None
        return f"expression {EXPRESSIONS[b.expression].name} to {b.amplitude} in {b.transition_ms} ms"
    return f"{fap(b.fap).name} to {b.amplitude} in {b.transition_ms} ms"


def _report(script: Script) -> str:
    words = script.words
    lines = [
        (
            f"{script.source}: {len(script.sentences)} sentence(s), {len(words)} word(s), "
            f"{len(script.bookmarks)} bookmark(s)"
        )
    ]
    for s in script.sentences:
        if s.pause_ms is not None:
            lines.append(f"sentence {s.index}: <PAUSE {s.pause_ms}> ({s.pause_ms} ms of silence)")
            continue
        lines.append(f"sentence {s.index}: {s.normalized_text}")
        for b in s.bookmarks:
            where = (
                "at the end of the sentence"
                if b.word is None
                else (f"{'inside' if b.inside_word else 'before'} word {b.word} {words[b.word].text!r}")
            )
            lines.append(
                f"  bookmark {b.index} {b.canonical()} {where} (line {b.line}, column {b.column}): {_describe(b)}"
            )
    warnings = [b for b in script.bookmarks if b.inside_word]
    for b in warnings:
        lines.append(
            f"warning: {script.source}:{b.line}:{b.column}: bookmark {b.index} is inside the word "
            f"{words[b.word or 0].text!r}; it will take effect at the word's start"
        )
    return "\n".join(lines) + "\n"


def _json(script: Script) -> str:
    doc = {
        "source": script.source,
        "sentences": [
            {
                "index": s.index,
                "text": s.normalized_text,
                "marked_text": s.marked_text(),
                "pause_ms": s.pause_ms,
                "words": [w.text for w in s.words],
                "bookmarks": [
                    {
                        "index": b.index,
                        "canonical": b.canonical(),
                        "fap": b.fap,
                        "expression": b.expression,
                        "amplitude": b.amplitude,
                        "transition_ms": b.transition_ms,
                        "word": b.word,
                        "inside_word": b.inside_word,
                        "offset": b.offset,
                        "line": b.line,
                        "column": b.column,
                    }
                    for b in s.bookmarks
                ],
            }
            for s in script.sentences
        ],
    }
    return json.dumps(doc, indent=2, ensure_ascii=False) + "\n"


def run(args: argparse.Namespace) -> int:
    script = read_script(args.script)
    sys.stdout.write(_json(script) if args.json else _report(script))
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "check",
        help="validate a script and list its sentences and bookmarks",
        description="Validate a script (text with <FAP n (s) a T> bookmarks). All errors are reported, "
        "each as file:line:column with the line and a caret; the exit code is then 1.",
    )
    p.add_argument("script", help="script file (UTF-8), - for stdin")
    p.add_argument("--json", action="store_true", help="machine-readable listing")
    add_max_duration_arg(p)
    p.set_defaults(run=run)
