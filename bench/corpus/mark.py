#!/usr/bin/env python3
"""Insert bookmarks into prose, deterministically: the benchmark's speech corpus is made with this.

    .venv/bin/python bench/corpus/mark.py FILE.txt [...]     # rewrites each file in place

Existing ``<FAP ...>`` bookmarks are removed first, so running it again gives the same files.  A bookmark
group goes before every 7th to 11th word (every 2 to 3 s of speech): an expression change
``<FAP 2 s a T>``, or low-level FAPs: eyebrows (31-36, mostly as left/right pairs), head pitch/yaw/roll
(48-50), a blink (eyelids 19-20, closed then opened a word later) or cheeks (39-42).  Returns to rest
(amplitude 0) keep the face from drifting.  The seed is the file name, so each file gets its own pattern.
"""

from __future__ import annotations

import random
import re
import sys
import zlib
from pathlib import Path

_TAG = re.compile(r"<FAP[^>]*>\s*")


def _low_level(rng: random.Random) -> list[str]:
    kind = rng.choice(["brows", "brows", "head", "head", "blink", "cheeks"])
    if kind == "brows":
        left, right = rng.choice([(31, 32), (33, 34), (35, 36)])
        a, t = rng.choice([0, 0, 60, 120, 180, 250, -80]), rng.randrange(200, 600, 50)
        if rng.random() < 0.8:
            return [f"<FAP {left} {a} {t}>", f"<FAP {right} {a} {t}>"]
        return [f"<FAP {rng.choice((left, right))} {a} {t}>"]
    if kind == "head":
        n = rng.choice([48, 49, 50])
        a = rng.choice([0, 0, rng.randrange(-40000, 40001, 500)])
        return [f"<FAP {n} {a} {rng.randrange(300, 1000, 50)}>"]
    if kind == "blink":
        return ["<FAP 19 900 100>", "<FAP 20 900 100>"]
    n = rng.choice([39, 40, 41, 42])
    amplitudes = [0, 150, 300, -150] if n < 41 else [0, 150, 300]  # lifting a cheek is one-way (0..)
    return [f"<FAP {n} {rng.choice(amplitudes)} {rng.randrange(200, 700, 50)}>"]


def mark(text: str, seed: int) -> str:
    """``text`` with bookmark groups before about every 9th word (paragraphs kept)."""
    rng = random.Random(seed)
    plain = _TAG.sub("", text)
    out: list[str] = []
    gap = rng.randint(3, 6)
    pending_open = False  # a blink closed the eyelids: open them before the next word
    for paragraph in plain.strip().split("\n\n"):
        words = paragraph.split()
        marked: list[str] = []
        for word in words:
            tags: list[str] = []
            if pending_open:
                tags += ["<FAP 19 0 150>", "<FAP 20 0 150>"]
                pending_open = False
            gap -= 1
            if gap <= 0:
                if rng.random() < 0.4:
                    s = rng.randint(1, 6)
                    a = rng.choice([0, 0, 20, 35, 50, 63])
                    tags.append(f"<FAP 2 {s} {a} {rng.randrange(300, 900, 50)}>")
                group = _low_level(rng)
                pending_open = group[0].startswith("<FAP 19 900")
                tags += group
                gap = rng.randint(7, 11)
            marked.append("".join(tags) + word)
        out.append(" ".join(marked))
    return "\n\n".join(out) + "\n"


def main(paths: list[str]) -> int:
    for name in paths:
        path = Path(name)
        path.write_text(mark(path.read_text(encoding="utf-8"), zlib.crc32(path.name.encode())), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
