#!/usr/bin/env python3
"""Mutation fuzzer over every mpeg4fa reader: ``python tools/fuzz.py --seconds 30``.

Each input is a seed (a small valid file made by ``tests/robustness/readers.py``, or a file of the
regression corpus) with 1..8 random mutations: bit flips, boundary values (0, 1, 0x7F, 0xFF, 0xFFFF,
0xFFFFFFFF, ...) written over length fields, inserted / deleted / duplicated bytes, truncation, splices of
another seed, and for text formats inserted tokens.  A reader must return or raise an ``Mpeg4faError``
with a location; any other exception, a hang past ``--timeout`` or a ``MemoryError`` under the address
space limit is a finding: the input goes to ``tests/data/regressions/<reader>/<sha1>.bin`` with the
traceback in a ``.txt`` beside it.  Counts per reader are printed at the end.

``--engine atheris`` runs coverage-guided fuzzing with atheris (``pip install atheris``) instead; findings
are saved the same way.  The default engine needs nothing beyond the project and is deterministic with
``--seed`` (for a count budget).
"""

from __future__ import annotations

import argparse
import hashlib
import os
import random
import resource
import signal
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

from tests.robustness.readers import READERS, Hang, on_alarm, run_one, vectors  # after the sys.path setup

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
    seconds: float = 0.0


@dataclass
class Finding:
    reader: str
    kind: str  # "exception", "hang", "unlocated"
    signature: str
    path: Path | None
    summary: str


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
                f"{'hangs':>6} {'per s':>7}"
            )
        ]
        for name, c in self.counts.items():
            rate = c.inputs / c.seconds if c.seconds else 0.0
            lines.append(
                f"{name:<16} {c.inputs:>9} {c.ok:>8} {c.rejected:>9} {c.unpositioned:>11} {c.failures:>8} "
                f"{c.hangs:>6} {rate:>7.0f}"
            )
        t = self.total
        lines.append(
            f"{'total':<16} {t:>9} {sum(c.ok for c in self.counts.values()):>8} "
            f"{sum(c.rejected for c in self.counts.values()):>9} "
            f"{sum(c.unpositioned for c in self.counts.values()):>11} "
            f"{sum(c.failures for c in self.counts.values()):>8} "
            f"{sum(c.hangs for c in self.counts.values()):>6}"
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
) -> Report:
    """Fuzz ``readers`` (default all) until ``seconds`` pass or ``count`` inputs ran.

    Seeds are the registry's, the conformance vectors and ``corpus``, where findings are saved (None:
    nowhere).  At most
    ``per_signature`` inputs are saved per distinct bug (exception type and innermost project frame).
    """
    names = list(readers or READERS)
    rng = random.Random(seed)
    pools = {
        n: [*READERS[n].seeds(), *(v for _, v in vectors(n)), *(corpus_inputs(corpus, n) if corpus else [])]
        for n in names
    }
    report = Report({n: Counts() for n in names})
    seen: dict[tuple[str, str], int] = {}
    old = signal.signal(signal.SIGALRM, on_alarm) if timeout > 0 else None
    start = time.monotonic()
    last_progress = start
    try:
        while True:
            if count is not None and report.total >= count:
                break
            if seconds is not None and time.monotonic() - start >= seconds:
                break
            name = rng.choice(names)
            reader = READERS[name]
            pool = pools[name]
            data = mutate(rng, rng.choice(pool), pool, reader.kind == "text")
            t0 = time.perf_counter()
            try:
                outcome, exc = run_one(reader, data, timeout)
            except Hang as e:  # the alarm went off just as the reader returned
                outcome, exc = "hang", e
            c = report.counts[name]
            c.seconds += time.perf_counter() - t0
            c.inputs += 1
            if outcome == "ok":
                c.ok += 1
            elif outcome in ("rejected", "unpositioned"):
                c.rejected += 1
                c.unpositioned += outcome == "unpositioned"
            else:
                if outcome == "hang":
                    c.hangs += 1
                    sig = f"hang past {timeout:g} s"
                else:
                    c.failures += 1
                    sig = (
                        "InputError without source or path"
                        if outcome == "unlocated"
                        else _signature(exc)
                        if exc is not None
                        else "?"
                    )
                key = (name, sig)
                seen[key] = seen.get(key, 0) + 1
                path = None
                text = f"reader: {name}\nfinding: {sig}\n\n" + "".join(
                    traceback.format_exception(type(exc), exc, exc.__traceback__) if exc else []
                )
                if seen[key] <= per_signature and corpus is not None:
                    path = save_finding(corpus, name, data, text)
                if seen[key] == 1:
                    report.findings.append(Finding(name, outcome, sig, path, text.splitlines()[-1] if text else ""))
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


# -- command line --------------------------------------------------------------------------------------------
def _print_findings(report: Report) -> None:
    if not report.findings:
        print("no findings")
    for f in report.findings:
        print(f"FINDING {f.reader}: {f.signature}: {f.summary}" + (f" -> {f.path}" if f.path else ""))


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--seconds", type=float, help="time budget (default 30 s when --count is not given)")
    p.add_argument("--count", type=int, help="count budget: this many inputs in total")
    p.add_argument("--reader", action="append", choices=sorted(READERS), help="fuzz only these readers (repeat)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--corpus", type=Path, default=CORPUS, help=f"findings go here (default {CORPUS})")
    p.add_argument("--timeout", type=float, default=2.0, help="seconds per input before it counts as a hang")
    p.add_argument(
        "--memory-mb",
        type=int,
        default=4096,
        help="address space limit, so that a blow-up is a MemoryError (0 = none; default 4096)",
    )
    p.add_argument("--engine", choices=("mutate", "atheris"), default="mutate")
    p.add_argument("--list", action="store_true", help="list the readers and exit")
    args = p.parse_args(argv)
    if args.list:
        for name, r in READERS.items():
            print(f"{name:<16} {r.kind:<5} {len(r.seeds())} seed(s)")
        return 0
    if args.memory_mb:
        limit = args.memory_mb << 20
        resource.setrlimit(resource.RLIMIT_AS, (limit, resource.getrlimit(resource.RLIMIT_AS)[1]))
    seconds = args.seconds if args.seconds is not None or args.count is not None else 30.0
    names = args.reader or list(READERS)
    if args.engine == "atheris":
        fuzz_atheris(names, seconds, args.count, args.seed, args.corpus, args.timeout)
    began = time.monotonic()

    def progress(r: Report) -> None:
        print(f"[{time.monotonic() - began:.0f} s] {r.total} inputs, {len(r.findings)} finding(s)", flush=True)

    report = fuzz(
        names,
        seconds=seconds,
        count=args.count,
        seed=args.seed,
        corpus=args.corpus,
        timeout=args.timeout,
        progress=progress,
    )
    print(report.table())
    _print_findings(report)
    return 1 if report.findings else 0


if __name__ == "__main__":
    sys.exit(main())
