#!/usr/bin/env python3
"""Speak a generated ~10-minute script with espeak-ng and report the time it takes.

Prints the wall time, the audio duration, the real-time factor (wall time / audio time), the time per
sentence, the worker start-up cost and the peak memory of this (the parent) process and of the largest
worker.  ``--out DIR`` also writes the timeline and the WAV.

    .venv/bin/python tools/speech_long.py [--words 1800] [--voice en-us] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import marshal
import random
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

from mpeg4fa.script import parse_script
from mpeg4fa.speech import build_document, engine, synthesize
from mpeg4fa.timing import timeline_to_json

_SUBJECTS = [
    "The old captain",
    "A young engineer",
    "My neighbour",
    "The committee",
    "Every student",
    "Our small team",
    "The river",
    "A quiet musician",
    "The city council",
    "Her grandmother",
]
_VERBS = [
    "carefully explained",
    "quickly rejected",
    "happily accepted",
    "slowly described",
    "never forgot",
    "proudly presented",
    "briefly mentioned",
    "loudly questioned",
    "gently repaired",
    "clearly remembered",
]
_OBJECTS = [
    "the strange proposal",
    "a long journey through the mountains",
    "the results of the experiment",
    "an unusual recipe for bread",
    "the history of the harbour",
    "three new ideas for the garden",
    "the broken clock in the hall",
    "a letter from nineteen fifty-two",
    "the rules of the game",
    "the sound of the distant train",
]
_TAILS = [
    "",
    ", and everyone agreed",
    " before the sun went down",
    ", although nobody listened",
    " with great patience",
    " in front of the whole village",
    ", which surprised us all",
    "",
]
_BOOKMARKS = [
    "<FAP 2 1 40 500>",
    "<FAP 2 1 0 400>",
    "<FAP 31 100 300>",
    "<FAP 32 100 300>",
    "<FAP 3 200 250>",
    "<FAP 19 50 200>",
]


def generate(words: int, seed: int = 7) -> str:
    """Deterministic varied sentences with a bookmark in most of them, ``words`` words in all."""
    rng = random.Random(seed)
    out: list[str] = []
    count = 0
    while count < words:
        sentence = f"{rng.choice(_SUBJECTS)} {rng.choice(_VERBS)} {rng.choice(_OBJECTS)}{rng.choice(_TAILS)}"
        end = rng.choice([".", ".", ".", "!", "?"])
        parts = sentence.split(" ")
        if rng.random() < 0.8:
            parts.insert(rng.randrange(len(parts) + 1), rng.choice(_BOOKMARKS))
        out.append(" ".join(parts) + end)
        count += len(sentence.split())
        if rng.random() < 0.15:
            out.append("\n\n")
    return " ".join(out).replace(" \n\n ", "\n\n")


def worker_startup_ms(runs: int = 10) -> tuple[float, float]:
    """Median ms for a worker that starts and exits at once, and for one that also initialises espeak-ng."""
    paths = engine._paths()
    worker = [sys.executable, "-I", "-S", str(engine._WORKER)]
    init = marshal.dumps({"op": "voices", "library": paths.library, "data": paths.data})

    def once(payload: bytes) -> float:
        started = time.perf_counter()
        subprocess.run(worker, input=payload, capture_output=True, check=False)
        return (time.perf_counter() - started) * 1000

    bare = statistics.median(once(b"") for _ in range(runs))
    initialised = statistics.median(once(init) for _ in range(runs))
    return bare, initialised


def worker_peak_rss_mb(payload: bytes) -> float:
    """Peak RSS of one worker (and its forked pass) for ``payload``, measured from a small helper process.

    From this process, RUSAGE_CHILDREN would count this (large) process's own pages in the child.
    """
    worker = [sys.executable, "-I", "-S", str(engine._WORKER)]
    probe = (
        "import resource, subprocess, sys; "
        f"subprocess.run({worker!r}, input=sys.stdin.buffer.read(), capture_output=True, check=True); "
        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)"
    )
    done = subprocess.run([sys.executable, "-I", "-S", "-c", probe], input=payload, capture_output=True, check=True)
    return int(done.stdout) / 1024


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--words", type=int, default=1800)
    parser.add_argument("--voice", default="en-us")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()

    script = parse_script(generate(args.words), "<generated>")
    sentences = len(script.sentences)
    print(
        f"script: {sentences} sentences, {len(script.words)} words, {len(script.bookmarks)} bookmarks", file=sys.stderr
    )
    bare, initialised = worker_startup_ms()

    last = [0]

    def progress(done: int, total: int) -> None:
        if done * 20 // total > last[0] * 20 // total or done == total:
            print(f"sentence {done}/{total}", file=sys.stderr)
            last[0] = done

    started = time.perf_counter()
    result = synthesize(script, voice=args.voice, progress=progress)
    wall = time.perf_counter() - started
    audio = result.audio_seconds
    parent_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    longest = max(script.sentences, key=lambda s: len(s.text))
    worker_mb = worker_peak_rss_mb(
        engine._request(build_document(script, longest), args.voice, engine.DEFAULT_RATE, engine.DEFAULT_PITCH, 60)
    )
    report = {
        "sentences": sentences,
        "words": len(script.words),
        "bookmarks": len(script.bookmarks),
        "phonemes": len(result.timeline.phonemes),
        "wall_s": round(wall, 2),
        "audio_s": round(audio, 1),
        "real_time_factor": round(wall / audio, 4),
        "ms_per_sentence": round(wall * 1000 / sentences, 1),
        "worker_start_ms": round(bare, 1),
        "worker_start_and_init_ms": round(initialised, 1),
        "parent_peak_rss_mb": round(parent_kb / 1024, 1),
        "worker_peak_rss_mb": round(worker_mb, 1),
        "pcm_mb": round(len(result.pcm) / 2**20, 1),
        "unreported_bookmarks": len(result.unreported_bookmarks),
    }
    print(json.dumps(report, indent=1))
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "long.json").write_text(timeline_to_json(result.timeline), encoding="utf-8")
        (args.out / "long.wav").write_bytes(result.wav())
    return 0


if __name__ == "__main__":
    sys.exit(main())
