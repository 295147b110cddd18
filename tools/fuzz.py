#!/usr/bin/env python3
"""Mutation fuzzer over every mpeg4fa reader: ``python tools/fuzz.py --seconds 30``.

Each input is a seed (a small valid file made by ``tests/robustness/readers.py``, or a file of the
regression corpus) with 1..8 random mutations: bit flips, boundary values (0, 1, 0x7F, 0xFF, 0xFFFF,
0xFFFFFFFF, ...) written over length fields, inserted / deleted / duplicated bytes, truncation, splices of
another seed, and for text formats inserted tokens.  A reader must return or raise an ``Mpeg4faError``
with a location; any other exception, a hang past ``--timeout`` or a ``MemoryError`` under the address
space limit is a finding: the input goes to ``tests/data/regressions/<reader>/<sha1>.bin`` with the
traceback in a ``.txt`` beside it.  Counts per reader are printed at the end.

``--mode crafted`` mutates structure instead of bytes, to find inputs that expand: numbers (a digit run
becomes ``1e100000000``, ``1e-5000``, NaN, Infinity, a negative, 2^31, 2^63, the frame cap, 10^k digits),
nesting (an MP4 box inside itself, a JSON value in [[[...]]] or {"a": ...}, an esds descriptor in
itself, a script tag in itself) and repetition (a line, token, box, .ttsi access unit or FlexMux packet
repeated N times, a count or length field raised); MP4 box sizes and chunk offsets are fixed up after an
edit.  Each input runs in a forked child under its own limits (``--memory-mb`` of address space beyond the
fuzzer's own, 256 by default; ``--timeout`` seconds of CPU; output capped), so that an input that eats
memory is a finding ("memory") like a hang.  Inputs stay under 100 KB.

The FAP-stream readers run on the core ``mpeg4fa --version`` names: the compiled one (``_fbacore``) where it
was built.  ``--core pure`` (or ``MPEG4FA_PURE=1``) fuzzes the pure-Python core instead; tests/fba/test_core.py
checks that the two give the same results and errors.

``--engine atheris`` runs coverage-guided fuzzing with atheris (``pip install atheris``) instead; findings
are saved the same way.  The default engine needs nothing beyond the project and is deterministic with
``--seed`` (for a count budget).
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import os
import random
import re
import resource
import signal
import struct
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for _path in (ROOT,):  # runs from a fresh clone, installed or not
    if str(_path) not in sys.path:
        sys.path.insert(0, str(_path))
for _name, _value in (("OPENBLAS_NUM_THREADS", "1"), ("OMP_NUM_THREADS", "1"), ("MKL_NUM_THREADS", "1")):
    os.environ.setdefault(_name, _value)  # before numpy is imported: --mode crafted forks, one thread only

# after the sys.path setup
from tests.robustness.memory_probe import Limits, preload, run_limited
from tests.robustness.readers import (
    EXTRA_READERS,
    INSPECT_LISTING_BYTES,
    READERS,
    Hang,
    Reader,
    length_fields,
    on_alarm,
    run_one,
    vectors,
)
from tests.robustness.readers import reader as find_reader

CORPUS = ROOT / "tests" / "data" / "regressions"
BOUNDARY_INTS = (0, 1, 2, 0x7F, 0x80, 0xFF, 0x100, 0x7FFF, 0xFFFF, 0x10000, 0x7FFFFFFF, 0xFFFFFFFF)
TEXT_TOKENS = (
    b"0",
    b"-1",
    b"1",
    b"63",
    b"64",
    b"99999999999999999999",
    b"1e309",
    b"NaN",
    b"-0",
    b"0x10",
    b"2.1",
    b"<FAP 2 1 40 500>",
    b"<FAP 48 20000 600>",
    b"<FAP",
    b"<PAUSE 60001>",
    b"<",
    b"\\<",
    b"\\",
    b">",
    b"\n",
    b"\r\n",
    b"\n\n",
    b"\t",
    b" ",
    b",",
    b";",
    b'"',
    b"'",
    b"#",
    b"# fps=30000/1001",
    b".",
    b"!",
    b"{",
    b"}",
    b"[",
    b"]",
    b":",
    b"null",
    b"true",
    b'"frames"',
    b'"fps"',
    b'"format"',
    b'"version"',
    b'"duration_ms"',
    b"[" * 50,
    b"\xef\xbb\xbf",
    b"\xff",
    b"\xc3",
    b"\x00",
    b"\x01",
    "…".encode(),
    b"Infinity",
    b"-Infinity",
    b"NaN",
    b"1e400",
    b"9" * 5000,
    b"-" + b"9" * 19,
)


@dataclass
class Counts:
    inputs: int = 0
    ok: int = 0
    rejected: int = 0  # Mpeg4faError with a location
    unpositioned: int = 0  # of the rejected: an InputError without a bit or line (source / path only)
    failures: int = 0
    hangs: int = 0
    memory: int = 0  # crafted mode: past the address space limit (MemoryError, or killed)
    seconds: float = 0.0


@dataclass
class Finding:
    reader: str
    kind: str  # the outcome: "failure", "hang", "unlocated"; crafted mode also "memory", "output", "crash"
    signature: str
    path: Path | None
    summary: str
    size: int = 0  # bytes of the first input that showed it


@dataclass
class Report:
    counts: dict[str, Counts] = field(default_factory=dict)
    findings: list[Finding] = field(default_factory=list)

    @property
    def total(self) -> int:
        return sum(c.inputs for c in self.counts.values())

    def table(self) -> str:
        lines = [
            (
                f"{'reader':<16} {'inputs':>9} {'ok':>8} {'rejected':>9} {'no bit/line':>11} {'failures':>8} "
                f"{'hangs':>6} {'memory':>6} {'per s':>7}"
            )
        ]
        for name, c in self.counts.items():
            rate = c.inputs / c.seconds if c.seconds else 0.0
            lines.append(
                f"{name:<16} {c.inputs:>9} {c.ok:>8} {c.rejected:>9} {c.unpositioned:>11} {c.failures:>8} "
                f"{c.hangs:>6} {c.memory:>6} {rate:>7.0f}"
            )
        t = self.total
        lines.append(
            f"{'total':<16} {t:>9} {sum(c.ok for c in self.counts.values()):>8} "
            f"{sum(c.rejected for c in self.counts.values()):>9} "
            f"{sum(c.unpositioned for c in self.counts.values()):>11} "
            f"{sum(c.failures for c in self.counts.values()):>8} "
            f"{sum(c.hangs for c in self.counts.values()):>6} "
            f"{sum(c.memory for c in self.counts.values()):>6}"
        )
        return "\n".join(lines)


# -- mutations -----------------------------------------------------------------------------------------------
def _flip(rng: random.Random, data: bytearray, pool: Sequence[bytes], text: bool) -> None:
    if data:
        bit = rng.randrange(8 * len(data))
        data[bit >> 3] ^= 0x80 >> (bit & 7)


def _set_byte(rng: random.Random, data: bytearray, pool: Sequence[bytes], text: bool) -> None:
    if data:
        data[rng.randrange(len(data))] = rng.choice((0, 1, 0x7F, 0x80, 0xFF, rng.randrange(256)))


def _boundary(rng: random.Random, data: bytearray, pool: Sequence[bytes], text: bool) -> None:
    """A boundary value as a big- or little-endian integer of 1, 2, 3 or 4 bytes (a length field)."""
    width = rng.choice((1, 2, 3, 4))
    value = rng.choice(BOUNDARY_INTS + (len(data), len(data) + 1, rng.randrange(1 << 32)))
    raw = (value & ((1 << (8 * width)) - 1)).to_bytes(width, rng.choice(("big", "little")))
    at = rng.randrange(len(data) + 1)
    data[at : at + width] = raw


def _insert(rng: random.Random, data: bytearray, pool: Sequence[bytes], text: bool) -> None:
    at = rng.randrange(len(data) + 1)
    if text and rng.random() < 0.7:
        data[at:at] = rng.choice(TEXT_TOKENS)
    else:
        data[at:at] = bytes(rng.randrange(256) for _ in range(rng.choice((1, 1, 2, 4, 8, 32))))


def _delete(rng: random.Random, data: bytearray, pool: Sequence[bytes], text: bool) -> None:
    if data:
        at = rng.randrange(len(data))
        del data[at : at + rng.choice((1, 1, 2, 4, 16, 64))]


def _truncate(rng: random.Random, data: bytearray, pool: Sequence[bytes], text: bool) -> None:
    if data:
        del data[rng.randrange(len(data)) :]


def _duplicate(rng: random.Random, data: bytearray, pool: Sequence[bytes], text: bool) -> None:
    if data:
        a = rng.randrange(len(data))
        chunk = data[a : a + rng.choice((1, 4, 16, 64, 256))]
        at = rng.randrange(len(data) + 1)
        data[at:at] = chunk * rng.choice((1, 1, 2, 8))


def _splice(rng: random.Random, data: bytearray, pool: Sequence[bytes], text: bool) -> None:
    other = rng.choice(pool)
    if other:
        a = rng.randrange(len(other))
        at = rng.randrange(len(data) + 1)
        data[at:] = other[a:]


def _swap_digit(rng: random.Random, data: bytearray, pool: Sequence[bytes], text: bool) -> None:
    """Text: a digit becomes another or a long number (numbers are the text formats' length fields)."""
    digits = [i for i, b in enumerate(data) if 0x30 <= b <= 0x39]
    if digits:
        at = rng.choice(digits)
        data[at : at + 1] = rng.choice((b"0", b"9", b"-", b"99999999999", str(rng.randrange(10)).encode()))


MUTATIONS: tuple[Callable[[random.Random, bytearray, Sequence[bytes], bool], None], ...] = (
    _flip,
    _flip,
    _flip,
    _set_byte,
    _boundary,
    _boundary,
    _insert,
    _delete,
    _truncate,
    _duplicate,
    _splice,
    _swap_digit,
)


def mutate(rng: random.Random, seed: bytes, pool: Sequence[bytes], text: bool, max_size: int = 1 << 16) -> bytes:
    data = bytearray(seed)
    for _ in range(rng.randint(1, 8)):
        rng.choice(MUTATIONS)(rng, data, pool, text)
    return bytes(data[:max_size])


# -- crafted mutations: numbers, nesting, repetition ---------------------------------------------------------
MAX_CRAFTED = 100_000  # bytes: a crafted input stays small; what it declares or implies may not
MAX_FRAMES = 1 << 21  # the frame cap (mpeg4fa.table.fap_table.MAX_FRAMES), as a number worth trying
HUGE_NUMBERS = (
    b"1e100000000",
    b"-1e100000000",
    b"1e-5000",
    b"1E+999999999",
    b"1e309",
    b"1e-400",
    b"NaN",
    b"Infinity",
    b"-Infinity",
    b"-0",
    b"-1",
    b"0",
    b"2147483648",
    b"4294967295",
    b"9223372036854775808",
    b"%d" % (MAX_FRAMES - 1),
    b"%d" % MAX_FRAMES,
    b"1e18",
    b"0.0000001",
    b"1_000",
    "١٢٣".encode(),  # Arabic-Indic digits: int() takes them
)
_NUMBER = re.compile(rb"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
_MP4_CONTAINERS = {b"moov", b"trak", b"mdia", b"minf", b"stbl", b"dinf", b"udta", b"edts", b"mvex", b"moof", b"traf"}


def _big_number(rng: random.Random) -> bytes:
    """A number from HUGE_NUMBERS, or 10^k (k up to 18: a size worth allocating), or 10^k / k nines as
    digits (k up to 20 000: past int()'s 4300-digit limit)."""
    roll = rng.random()
    if roll < 0.5:
        return rng.choice(HUGE_NUMBERS)
    if roll < 0.75:
        return b"1" + b"0" * rng.choice((6, 7, 8, 9, 10, 12, 15, 18))
    k = rng.choice((19, 20, 64, 400, 4300, 4301, 5000, 20_000))
    return rng.choice((b"1" + b"0" * k, b"9" * k))


# An edit as (offset, bytes removed, bytes inserted): the MP4 fix-up needs to know where the size changed.
Edit = tuple[int, int, bytes]


def _numbers(rng: random.Random, data: bytes, unit: _Units) -> Edit | None:
    """A digit run (text numbers; in a container, its JSON user data) becomes a huge / tiny / odd one."""
    found = [m.span() for m in _NUMBER.finditer(data[: 1 << 16])]
    if not found:
        return None
    a, b = rng.choice(found)
    return a, b - a, _big_number(rng)


def _count_field(rng: random.Random, data: bytes, unit: _Units) -> Edit | None:
    """A length or count field (readers.length_fields) raised: to the frame cap, 2^31, 2^32-1, or k x."""
    fields = unit.fields
    if not fields:
        return None
    at, width = rng.choice(fields)
    old = int.from_bytes(data[at : at + width], "big")
    value = rng.choice((MAX_FRAMES - 1, MAX_FRAMES, 1 << 31, (1 << 32) - 1, old * 2, old * 1000, old + 1, 0))
    return at, width, (value & ((1 << (8 * width)) - 1)).to_bytes(width, "big")


def _matching(data: bytes, at: int) -> int | None:
    """The index of the bracket closing the one at ``at`` (strings skipped), or None."""
    open_, close = data[at : at + 1], {b"[": b"]", b"{": b"}"}[data[at : at + 1]]
    depth, k, in_string = 0, at, False
    while k < len(data):
        c = data[k : k + 1]
        if in_string:
            if c == b"\\":
                k += 1
            elif c == b'"':
                in_string = False
        elif c == b'"':
            in_string = True
        elif c == open_:
            depth += 1
        elif c == close:
            depth -= 1
            if depth == 0:
                return k
        k += 1
    return None


def _depth(rng: random.Random) -> int:
    return rng.choice((2, 3, 10, 32, 33, 100, 1000, 5000, 20_000))


def _nest(rng: random.Random, data: bytes, unit: _Units) -> Edit | None:
    """A structure inside itself, ``k`` deep: a box in a box of its type, a JSON value in [[...]] or
    {"a": {"a": ...}}, a descriptor in a descriptor, a script tag in a tag."""
    k = _depth(rng)
    if unit.boxes and rng.random() < 0.8:
        offset, size, fourcc = rng.choice(unit.boxes)
        if fourcc not in _MP4_CONTAINERS and rng.random() < 0.7:
            containers = [b for b in unit.boxes if b[2] in _MP4_CONTAINERS]
            offset, size, fourcc = rng.choice(containers or unit.boxes)
        if fourcc == b"esds" and rng.random() < 0.5:  # the descriptor after the full-box header, in itself
            body = data[offset + 12 : offset + size]
            if body:
                k = min(k, (MAX_CRAFTED - len(data)) // 5)
                nested = body
                for _ in range(max(k, 1)):
                    n = len(nested)
                    size_bytes = bytes(
                        [0x80 | (n >> 21) & 0x7F, 0x80 | (n >> 14) & 0x7F, 0x80 | (n >> 7) & 0x7F, n & 0x7F]
                    )
                    nested = body[:1] + size_bytes + nested
                return offset + 12, size - 12, nested
        k = min(k, (MAX_CRAFTED - len(data)) // 8)
        out = data[offset : offset + size]
        for _ in range(max(k, 1)):
            out = struct.pack(">I", len(out) + 8) + fourcc + out
        return offset, size, out
    brackets = [m.start() for m in re.finditer(rb"[\[{]", data[: 1 << 16])]
    if brackets:
        at = rng.choice(brackets)
        end = _matching(data, at)
        if end is not None:
            value = data[at : end + 1]
            wrap = rng.choice(((b"[", b"]"), (b'{"a":', b"}"), (b"[0,", b"]")))
            k = min(k, (MAX_CRAFTED - len(data)) // (len(wrap[0]) + len(wrap[1])))
            return at, len(value), wrap[0] * k + value + wrap[1] * k
    tags = [m.span() for m in re.finditer(rb"<[^<>\n]{0,80}>", data[: 1 << 16])]
    if tags:
        a, b = rng.choice(tags)
        k = min(k, (MAX_CRAFTED - len(data)) // max(b - a, 1))
        return a, b - a, data[a : b - 1] * k + data[a:b] + b">" * (k - 1)
    return None


def _repeat(rng: random.Random, data: bytes, unit: _Units) -> Edit | None:
    """A unit (box, access unit, packet, line, token) repeated N times, up to the size cap."""
    units = unit.units
    choice = rng.random()
    if units and choice < 0.6:
        a, b = rng.choice(units)
    elif choice < 0.85 and b"\n" in data:
        starts = [0, *(m.end() for m in re.finditer(rb"\n", data[: 1 << 16]))]
        a = rng.choice(starts[:-1] or starts)
        b = data.find(b"\n", a)
        b = len(data) if b < 0 else b + 1
    else:
        tokens = [m.span() for m in re.finditer(rb"<[^<>\n]{0,80}>|[^\s<]{1,100}\s?", data[: 1 << 16])]
        if not tokens:
            return None
        a, b = rng.choice(tokens)
    piece = data[a:b]
    if not piece:
        return None
    n = min(rng.choice((2, 10, 100, 1000, 10_000, 100_000)), (MAX_CRAFTED - len(data)) // len(piece))
    return (b, 0, piece * n) if n > 0 else None


CRAFTED: tuple[Callable[[random.Random, bytes, _Units], Edit | None], ...] = (
    _numbers,
    _numbers,
    _nest,
    _repeat,
    _repeat,
    _count_field,
)


def _mp4_boxes(data: bytes) -> list[tuple[int, int, bytes]]:
    """(offset, size, type) of every box read_mp4 walks (32-bit sizes only)."""
    from mpeg4fa.systems import read_mp4

    out = []
    for box in read_mp4(data).boxes:
        if box.header_size == 8 and box.offset + box.size <= len(data):
            out.append((box.offset, box.size, box.type.encode("latin-1")))
    return out


def _ttsi_units(data: bytes) -> list[tuple[int, int]]:
    from mpeg4fa.codecs.ttsi.rawfile import RECORD_HEADER, read_ttsi_file

    raw = read_ttsi_file(data)
    return [(o - RECORD_HEADER, o + len(u.payload)) for o, u in zip(raw.au_offsets, raw.access_units, strict=True)]


def _flexmux_units(data: bytes) -> list[tuple[int, int]]:
    out, pos = [], 0
    while pos + 2 <= len(data) and pos + 2 + data[pos + 1] <= len(data):
        out.append((pos, pos + 2 + data[pos + 1]))
        pos += 2 + data[pos + 1]
    return out


@dataclass
class _Units:
    """What the crafted mutations know of one seed: boxes, units (access units, packets, boxes), fields."""

    boxes: list[tuple[int, int, bytes]] = field(default_factory=list)
    units: list[tuple[int, int]] = field(default_factory=list)
    fields: list[tuple[int, int]] = field(default_factory=list)


def units_of(name: str, data: bytes) -> _Units:
    """The structure of a (valid) seed of reader ``name``; empty where the reader is not a container."""
    found = _Units()
    try:
        found.fields = length_fields(name, data) if name in READERS else []
    except Exception:  # noqa: BLE001  (a corpus file need not parse)
        found.fields = []
    try:
        if data[4:8] == b"ftyp":
            found.boxes = _mp4_boxes(data)
            found.units = [(o, o + s) for o, s, _ in found.boxes]
        elif data[:4] == b"TTSI":
            found.units = _ttsi_units(data)
        elif name.startswith("flexmux") or (name in ("vtts", "inspect") and data[:1] == b"\x00"):
            found.units = _flexmux_units(data)
    except Exception:  # noqa: BLE001  (a corpus file need not parse: then it has no known structure)
        found.units = []
    return found


def _fix_mp4(data: bytearray, boxes: list[tuple[int, int, bytes]], at: int, removed: int, delta: int) -> None:
    """After ``removed`` bytes at ``at`` became ``removed + delta``: the sizes of the boxes around the edit
    and the chunk offsets (stco) that point past it follow."""
    if not delta:
        return
    for offset, size, _ in boxes:
        if offset < at and at + removed <= offset + size:  # an enclosing box (its header is before the edit)
            struct.pack_into(">I", data, offset, (size + delta) & 0xFFFFFFFF)
    for offset, size, fourcc in boxes:
        if fourcc != b"stco":
            continue
        o = offset + (delta if offset >= at + removed else 0)
        if o + 16 > len(data):
            continue
        count = struct.unpack_from(">I", data, o + 12)[0]
        for i in range(min(count, (len(data) - o - 16) // 4)):
            value = struct.unpack_from(">I", data, o + 16 + 4 * i)[0]
            if value >= at + removed:
                struct.pack_into(">I", data, o + 16 + 4 * i, (value + delta) & 0xFFFFFFFF)


def craft(rng: random.Random, seed: bytes, unit: _Units, pool: Sequence[bytes], text: bool) -> bytes:
    """1..3 crafted edits of ``seed`` (box sizes fixed after each), sometimes one byte mutation on top."""
    data = bytearray(seed)
    boxes = list(unit.boxes)
    for _ in range(rng.choice((1, 1, 1, 2, 3))):
        edit = rng.choice(CRAFTED)(rng, bytes(data), unit)
        if edit is None:
            continue
        at, removed, new = edit
        data[at : at + removed] = new
        _fix_mp4(data, boxes, at, removed, len(new) - removed)
        boxes = []  # the structure has changed: further edits are not fixed up
        unit = _Units(fields=[], units=[], boxes=[])
    if rng.random() < 0.15:
        rng.choice(MUTATIONS)(rng, data, pool, text)
    return bytes(data[:MAX_CRAFTED])


# -- running one input ---------------------------------------------------------------------------------------
def _signature(exc: BaseException) -> str:
    """Exception type and the innermost project frame: one bug, however many inputs show it."""
    frames = traceback.extract_tb(exc.__traceback__)
    ours = [f for f in frames if "mpeg4fa" in f.filename] or frames
    where = f"{Path(ours[-1].filename).name}:{ours[-1].lineno}" if ours else "?"
    return f"{type(exc).__name__} at {where}"


def save_finding(corpus: Path, reader: str, data: bytes, text: str) -> Path:
    folder = corpus / reader
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{hashlib.sha1(data).hexdigest()}.bin"
    path.write_bytes(data)
    path.with_suffix(".txt").write_text(text, encoding="utf-8")
    return path


def corpus_inputs(corpus: Path, reader: str) -> list[bytes]:
    folder = corpus / reader
    return [p.read_bytes() for p in sorted(folder.glob("*.bin"))] if folder.is_dir() else []


MODES = ("mutate", "crafted")


def crafted_limits(timeout: float, memory: int) -> Limits:
    """The limits of one crafted input: ``memory`` bytes of address space beyond the fuzzer's, ``timeout``
    seconds of CPU, 1 MiB of output, a 64 K-character error report."""
    return Limits(memory=memory, cpu=timeout, wall=max(30.0, 10 * timeout), output=1 << 20, message=64 << 10)


def _run_crafted(reader: Reader, data: bytes, limits: Limits) -> tuple[str, str | None, str]:
    """(outcome, signature of a finding, its note) of one input in a forked child under ``limits`` (the
    inspect reader's output may add its bounded listing, ``INSPECT_LISTING_BYTES``)."""
    if reader.name == "inspect":
        limits = dataclasses.replace(limits, output=limits.output + INSPECT_LISTING_BYTES)
    r = run_limited(reader, data, limits)
    outcome = str(r["outcome"])
    if outcome == "ok" and r.get("exit") in (1, 2, 3):  # the cli reader: the command refused its input
        outcome = "rejected"
    if outcome in ("ok", "rejected", "unpositioned"):
        return outcome, None, ""
    where = r.get("frame") or "?"
    if outcome == "hang":  # one signature per reader: where the CPU alarm caught it is in the note
        sig = f"hang past {limits.cpu:g} s of CPU"
    elif outcome == "memory":
        sig = f"memory past {limits.memory >> 20} MiB: {r.get('error') or r.get('signal')} at {where}"
    elif outcome == "output":
        sig = f"output past the limit ({r.get('output_bytes')} bytes, report {r.get('message_chars')} chars)"
    elif outcome == "unlocated":
        sig = "InputError without source or path"
    else:
        sig = f"{r.get('error') or r.get('signal') or outcome} at {where}"
    shown = {k: v for k, v in r.items() if k != "traceback"}
    return outcome, sig, f"{shown}\n\n{r.get('traceback') or ''}"


def fuzz(
    readers: Iterable[str] | None = None,
    *,
    seconds: float | None = None,
    count: int | None = None,
    seed: int = 0,
    corpus: Path | None = CORPUS,
    timeout: float = 2.0,
    per_signature: int = 2,
    progress: Callable[[Report], None] | None = None,
    mode: str = "mutate",
    memory: int = 256 << 20,
) -> Report:
    """Fuzz ``readers`` (default all) until ``seconds`` pass or ``count`` inputs ran.

    Seeds are the registry's, the conformance vectors and ``corpus``, where findings are saved (None:
    nowhere).  At most ``per_signature`` inputs are saved per distinct bug (exception type and innermost
    project frame).  ``mode`` "mutate" runs byte mutations in this process (``timeout``: wall-clock
    seconds); "crafted" runs :func:`craft`'s structural mutations, each input in a forked child with
    ``memory`` bytes of address space beyond this process's and ``timeout`` seconds of CPU.
    """
    if mode not in MODES:
        raise ValueError(f"mode {mode!r}: one of {', '.join(MODES)}")
    names = list(readers or READERS)
    rng = random.Random(seed)
    pools = {
        n: [*find_reader(n).seeds(), *(v for _, v in vectors(n)), *(corpus_inputs(corpus, n) if corpus else [])]
        for n in names
    }
    structure: dict[tuple[str, int], _Units] = {}
    limits = crafted_limits(timeout, memory)
    if mode == "crafted":
        preload()  # the children fork from this snapshot of the package
    report = Report({n: Counts() for n in names})
    seen: dict[tuple[str, str], int] = {}
    old = signal.signal(signal.SIGALRM, on_alarm) if timeout > 0 and mode == "mutate" else None
    start = time.monotonic()
    last_progress = start
    try:
        while True:
            if count is not None and report.total >= count:
                break
            if seconds is not None and time.monotonic() - start >= seconds:
                break
            name = rng.choice(names)
            reader = find_reader(name)
            pool = pools[name]
            k = rng.randrange(len(pool))
            t0 = time.perf_counter()
            if mode == "crafted":
                if (name, k) not in structure:
                    structure[name, k] = units_of(name, pool[k])
                data = craft(rng, pool[k], structure[name, k], pool, reader.kind == "text")
                outcome, sig, note = _run_crafted(reader, data, limits)
            else:
                data = mutate(rng, pool[k], pool, reader.kind == "text")
                try:
                    outcome, exc = run_one(reader, data, timeout)
                except Hang as e:  # the alarm went off just as the reader returned
                    outcome, exc = "hang", e
                sig = None
                if outcome == "hang":
                    sig = f"hang past {timeout:g} s"
                elif outcome == "unlocated":
                    sig = "InputError without source or path"
                elif outcome not in ("ok", "rejected", "unpositioned"):
                    sig = _signature(exc) if exc is not None else "?"
                note = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__) if exc else [])
            c = report.counts[name]
            c.seconds += time.perf_counter() - t0
            c.inputs += 1
            if outcome == "ok":
                c.ok += 1
            elif outcome in ("rejected", "unpositioned"):
                c.rejected += 1
                c.unpositioned += outcome == "unpositioned"
            else:
                c.hangs += outcome == "hang"
                c.memory += outcome == "memory"
                c.failures += outcome not in ("hang", "memory")
                sig = sig or outcome
                key = (name, sig)
                seen[key] = seen.get(key, 0) + 1
                path = None
                text = f"reader: {name}\nfinding: {sig}\ninput: {len(data)} bytes\n\n{note}"
                if seen[key] <= per_signature and corpus is not None:
                    path = save_finding(corpus, name, data, text)
                if seen[key] == 1:
                    last = note.strip().splitlines()[-1] if note.strip() else ""
                    report.findings.append(Finding(name, outcome, sig, path, last, len(data)))
            if progress is not None and time.monotonic() - last_progress >= 60:
                last_progress = time.monotonic()
                progress(report)
    finally:
        if old is not None:
            signal.signal(signal.SIGALRM, old)
    return report


# -- atheris (coverage-guided), optional ---------------------------------------------------------------------
def fuzz_atheris(
    names: list[str], seconds: float | None, count: int | None, seed: int, corpus: Path, timeout: float
) -> Report:
    """One process, coverage-guided: the first byte of each input picks the reader."""
    import tempfile

    import atheris  # type: ignore[import-not-found,import-untyped,unused-ignore]

    atheris.instrument_all()  # mpeg4fa is imported already: instrument the loaded code for coverage
    report = Report({n: Counts() for n in names})
    seeds_dir = Path(tempfile.mkdtemp(prefix="mpeg4fa-atheris-"))
    for k, name in enumerate(names):
        for j, s in enumerate([*READERS[name].seeds(), *(v for _, v in vectors(name)), *corpus_inputs(corpus, name)]):
            (seeds_dir / f"{name}-{j}").write_bytes(bytes([k]) + s)
    start = time.monotonic()
    seen: set[tuple[str, str]] = set()
    signal.signal(signal.SIGALRM, on_alarm)

    def target(raw: bytes) -> None:
        if not raw:
            return
        name = names[raw[0] % len(names)]
        data = raw[1:]
        t0 = time.perf_counter()
        outcome, exc = run_one(READERS[name], data, timeout)
        c = report.counts[name]
        c.seconds += time.perf_counter() - t0
        c.inputs += 1
        c.ok += outcome == "ok"
        c.rejected += outcome in ("rejected", "unpositioned")
        c.unpositioned += outcome == "unpositioned"
        if outcome in ("failure", "hang", "unlocated"):
            c.failures += outcome != "hang"
            c.hangs += outcome == "hang"
            sig = _signature(exc) if exc is not None and outcome == "failure" else outcome
            if (name, sig) not in seen:
                seen.add((name, sig))
                text = f"reader: {name}\nfinding: {sig}\n\n" + "".join(
                    traceback.format_exception(type(exc), exc, exc.__traceback__) if exc else []
                )
                path = save_finding(corpus, name, data, text)
                report.findings.append(Finding(name, outcome, sig, path, text.splitlines()[-1]))
                print(f"finding: {name}: {sig} -> {path}", file=sys.stderr, flush=True)
        total = report.total
        done = (count is not None and total >= count) or (seconds is not None and time.monotonic() - start >= seconds)
        if done or total % 1_000_000 == 0:
            print(report.table(), flush=True)
        if done:
            _print_findings(report)
            os._exit(1 if report.findings else 0)  # libFuzzer never returns

    args = [
        sys.argv[0],
        f"-seed={seed}",
        f"-timeout={max(int(timeout) + 5, 10)}",
        "-rss_limit_mb=4096",
        "-max_len=65536",
        str(seeds_dir),
    ]
    atheris.Setup(args, target)
    atheris.Fuzz()
    return report  # not reached


def replay(folder: Path, limits: Limits) -> int:
    """Each saved input of ``folder/<reader>/`` once more, in a forked child under ``limits``."""
    still = 0
    for path in sorted(folder.glob("*/*.bin")):
        name = path.parent.name
        if name not in READERS and name not in EXTRA_READERS:
            print(f"{path}: no reader {name!r}")
            continue
        outcome, sig, _ = _run_crafted(find_reader(name), path.read_bytes(), limits)
        still += sig is not None
        print(f"{name:<16} {path.stem[:12]} {path.stat().st_size:>7} bytes  {outcome:<12} {sig or ''}")
    return 1 if still else 0


# -- command line --------------------------------------------------------------------------------------------
def _print_findings(report: Report) -> None:
    if not report.findings:
        print("no findings")
    for f in report.findings:
        size = f" ({f.size} bytes)" if f.size else ""
        print(f"FINDING {f.reader}{size}: {f.signature}: {f.summary}" + (f" -> {f.path}" if f.path else ""))


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--seconds", type=float, help="time budget (default 30 s when --count is not given)")
    p.add_argument("--count", type=int, help="count budget: this many inputs in total")
    p.add_argument(
        "--reader",
        action="append",
        choices=sorted({*READERS, *EXTRA_READERS}),
        help="fuzz only these readers (repeat; default: every reader of READERS)",
    )
    p.add_argument(
        "--mode",
        choices=MODES,
        default="mutate",
        help="mutate: byte mutations, in-process; crafted: numbers, nesting, repetition, each input in a "
        "forked child under --memory-mb / --timeout (CPU)",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--corpus", type=Path, default=CORPUS, help=f"findings go here (default {CORPUS})")
    p.add_argument(
        "--timeout",
        type=float,
        help="seconds per input before it counts as a hang (mutate: wall-clock, default 2; crafted: CPU, default 5)",
    )
    p.add_argument(
        "--memory-mb",
        type=int,
        help="mutate: the address space limit of the fuzzer (0 = none; default 4096); crafted: the address "
        "space each input may use beyond the fuzzer's (default 256)",
    )
    p.add_argument(
        "--replay",
        type=Path,
        metavar="DIR",
        help="run every DIR/<reader>/*.bin through its reader under the crafted mode's limits, print each "
        "outcome, exit 1 if any is still a finding",
    )
    p.add_argument("--engine", choices=("mutate", "atheris"), default="mutate")
    p.add_argument(
        "--core",
        choices=("compiled", "pure"),
        help="the FAP-stream core to fuzz (default: the compiled one where it is built; MPEG4FA_PURE=1 also "
        "selects the pure-Python one)",
    )
    p.add_argument("--list", action="store_true", help="list the readers and exit")
    args = p.parse_args(argv)
    from mpeg4fa.codecs.fba import core

    if args.core is not None:
        core.select(args.core)
    print(f"FAP core: {core.CORE_NAME}", flush=True)
    if args.list:
        for name, r in READERS.items():
            print(f"{name:<16} {r.kind:<5} {len(r.seeds())} seed(s)")
        return 0
    crafted = args.mode == "crafted"
    timeout = args.timeout if args.timeout is not None else 5.0 if crafted else 2.0
    memory_mb = args.memory_mb if args.memory_mb is not None else 256 if crafted else 4096
    if memory_mb and not crafted:
        limit = memory_mb << 20
        resource.setrlimit(resource.RLIMIT_AS, (limit, resource.getrlimit(resource.RLIMIT_AS)[1]))
    if args.replay is not None:
        preload()
        return replay(args.replay, crafted_limits(timeout, (memory_mb << 20) or (1 << 44)))
    seconds = args.seconds if args.seconds is not None or args.count is not None else 30.0
    names = args.reader or list(READERS)
    if args.engine == "atheris":
        fuzz_atheris(names, seconds, args.count, args.seed, args.corpus, timeout)
    began = time.monotonic()

    def progress(r: Report) -> None:
        print(f"[{time.monotonic() - began:.0f} s] {r.total} inputs, {len(r.findings)} finding(s)", flush=True)

    report = fuzz(
        names,
        seconds=seconds,
        count=args.count,
        seed=args.seed,
        corpus=args.corpus,
        timeout=timeout,
        progress=progress,
        mode=args.mode,
        memory=(memory_mb << 20) or (1 << 44),  # 0: no limit
    )
    print(report.table())
    _print_findings(report)
    return 1 if report.findings else 0


if __name__ == "__main__":
    sys.exit(main())
