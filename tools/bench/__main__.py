#!/usr/bin/env python3
"""``make bench``: how fast and how compact mpeg4fa is, measured on the committed benchmark corpus.

    .venv/bin/python -m tools.bench [--runs 5] [--quick] [--json bench/results.json] [--no-json]

The corpus (bench/corpus/): nine scripts of prose in English, German and French (about 11.5 minutes of
speech, a bookmark group every 7 to 11 words: expressions and low-level FAPs, see mark.py), and the
FAP-table corpus of fap_tables.py (all 66 low-level FAPs moving, generated from a seed).

Everything runs on one core (this process and its speech workers are pinned to the first CPU it may use;
espeak-ng gets one worker).  Times are CPU seconds of this process plus its finished child processes,
which a busy shared machine disturbs less than wall time (though a neighbour on the same physical core
still slows it: the same code ran up to 45 % slower at busy times here, which the calibration loop shows);
the median of ``--runs`` runs is shown with the min and max (JSON also has the wall times).  The real-time factor (RTF) is media duration / time.
Memory is measured in child processes (peak RSS, and the peak of Python allocations by tracemalloc).

The table prints target against measured with PASS / MISS; bench/results.json receives every number
(untracked; bench/reference.json is the run the README quotes, copied from it).
"""

from __future__ import annotations

import argparse
import dataclasses
import gzip
import io
import json
import lzma
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ParamSpec, TypeVar

ROOT = Path(__file__).resolve().parents[2]
CORPUS = ROOT / "bench" / "corpus"
RESULTS = ROOT / "bench" / "results.json"
REFERENCE = ROOT / "bench" / "reference.json"
sys.path.insert(0, str(CORPUS))
try:
    import mpeg4fa  # noqa: F401  (the installed package, or the one PYTHONPATH names)
except ImportError:
    sys.path.insert(0, str(ROOT))

import numpy as np
from fap_tables import dense_table

from mpeg4fa.codecs.fba import EncoderOptions, decode, encode_stream
from mpeg4fa.codecs.fba import encoder as fba_encoder
from mpeg4fa.codecs.fba import syntax as fba_syntax
from mpeg4fa.codecs.fba.constants import Q1, Q2, Q3, QP, TOP, ZERO_RUN_LIMIT
from mpeg4fa.codecs.fba.decoder import IncrementalDecoder
from mpeg4fa.codecs.fba.models import FenwickModel
from mpeg4fa.codecs.fba.quant import quant
from mpeg4fa.codecs.ttsi import TtsiOptions, decode_ttsi, encode_ttsi
from mpeg4fa.converter import convert
from mpeg4fa.errors import InputError
from mpeg4fa.face.tables import HIGH_LEVEL_FIELDS
from mpeg4fa.script import Script, parse_script
from mpeg4fa.speech import engine_info, synthesize
from mpeg4fa.systems import AccessUnit, FlexMuxHeader, iter_flexmux
from mpeg4fa.table.fap_table import FapTable, field_fap
from mpeg4fa.table.fapfile import fap_frame_lines
from mpeg4fa.timing import (
    BookmarkTiming,
    SentenceTiming,
    Timeline,
    WordTiming,
    read_timeline,
    timeline_to_json,
)
from mpeg4fa.vtts.decoder import demux, fap_path, vtts_path
from mpeg4fa.vtts.encoder import VttsOptions, encode_script, flexmux_bytes, mp4_bytes, write_flexmux_stream
from mpeg4fa.vtts.streaming import stream_fap_path

T = TypeVar("T")
P = ParamSpec("P")
VOICES = {"en": "en-us", "de": "de", "fr": "fr"}
FPS = 25
DENSE_SECONDS = 300


# -- measuring --------------------------------------------------------------------------------------------
def cpu_seconds() -> float:
    """CPU time of this process (to the microsecond) and of its children that have finished (the speech
    workers, to the clock tick: os.times is the only portable source of children's time)."""
    t = os.times()
    return time.process_time() + t.children_user + t.children_system


@dataclass
class Timing:
    cpu: list[float]
    wall: list[float]

    @property
    def median(self) -> float:
        return statistics.median(self.cpu)

    def as_json(self, media_s: float | None = None) -> dict[str, Any]:
        out: dict[str, Any] = {
            "median_s": round(self.median, 4),
            "min_s": round(min(self.cpu), 4),
            "max_s": round(max(self.cpu), 4),
            "cpu_s": [round(x, 4) for x in self.cpu],
            "wall_s": [round(x, 4) for x in self.wall],
        }
        if media_s is not None:
            out["rtf"] = round(media_s / self.median, 1)
        return out


def measure(fn: Callable[[], T], runs: int) -> tuple[Timing, T]:
    timing = Timing([], [])
    result: T
    for _ in range(runs):
        c0, w0 = cpu_seconds(), time.perf_counter()
        result = fn()
        timing.cpu.append(cpu_seconds() - c0)
        timing.wall.append(time.perf_counter() - w0)
    return timing, result


def pin_one_core() -> int:
    """Run this process (and the workers it starts, which inherit it) on one CPU."""
    cpu = min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpu})
    return cpu


def calibration_s() -> float:
    """Median CPU time of a fixed pure-Python loop that uses no mpeg4fa code (integer and list work like
    the coders'), so that runs at different times can be compared: on a shared VM the same code runs up to
    40 % slower when a neighbour is busy."""

    def loop() -> int:
        acc, low, high = 0, 0, 65535
        table = list(range(64))
        for i in range(300_000):
            length = high - low + 1
            low = (low + length * table[i & 63] // 97) & 0x7FFF
            high = low + 16384 + (i & 4095)
            acc ^= (low ^ high).bit_length()
        return acc

    times = []
    for _ in range(7):
        t0 = time.process_time()
        loop()
        times.append(time.process_time() - t0)
    return statistics.median(times)


def machine() -> dict[str, Any]:
    model = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    info = engine_info()
    return {
        "cpu_model": model,
        "nproc": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "platform": platform.platform(),
        "espeak_ng": info.version,
        "espeakng_loader": info.loader_version,
    }


# -- the corpus -------------------------------------------------------------------------------------------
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


# -- compression ------------------------------------------------------------------------------------------
def field_steps(fap_quant: int) -> list[int]:
    """The quantisation step of each of the 76 table columns (1 where a field is sent as it is)."""
    steps = []
    for c in range(76):
        if c < len(HIGH_LEVEL_FIELDS):
            steps.append(fap_quant if HIGH_LEVEL_FIELDS[c].quantised and fap_quant else 1)
        else:
            steps.append(QP[field_fap(c) - 1] * fap_quant or 1)
    return steps


def quantised_levels(table: FapTable, fap_quant: int) -> np.ndarray:
    """The documented binary form's content: (frames, fields) levels of the coded fields.

    Fields: every column of the FAPs present in the table (FAP 1: select1, select2, blend, viseme_def;
    FAP 2: select1, intensity1, select2, intensity2, init_face, expression_def; FAPs 3..68 one each), in
    column order; level = quant(value, step) with the FAP coder's step, so the decoded table's values are
    exact multiples of it (a clamped intensity rounds to its level).
    """
    cols = [c for c in range(76) if table.mask[:, field_fap(c) - 1].any()]
    steps = field_steps(fap_quant)
    values = table.values[:, cols].tolist()
    return np.array([[quant(v, steps[c]) for v, c in zip(row, cols)] for row in values], dtype=np.int64)


def delta_entropy_bits(levels: np.ndarray) -> float:
    """Order-0 entropy of each field's frame-to-frame deltas over the whole table, summed (bits).

    What a coder of P levels that knew each field's delta distribution in advance, and coded every frame
    at no other cost, would need: a floor for the FAP coder's per-FAP adaptive models.
    """
    deltas = np.diff(levels, axis=0)
    total = 0.0
    for column in deltas.T:
        _, counts = np.unique(column, return_counts=True)
        p = counts / counts.sum()
        total += float(-(counts * np.log2(p)).sum())
    return total


def general_purpose(levels: np.ndarray) -> dict[str, int]:
    """Bytes of xz -9 and gzip -9 of the levels (int16 LE, frame-major) and of their frame-to-frame deltas."""
    if levels.size and (levels.min() < -32768 or levels.max() > 32767):
        raise AssertionError("a level does not fit int16")
    absolute = levels.astype("<i2").tobytes()
    deltas = np.diff(levels, axis=0, prepend=np.zeros((1, levels.shape[1]), np.int64)).astype("<i2").tobytes()
    return {
        "raw": len(absolute),
        "xz_levels": len(lzma.compress(absolute, preset=9)),
        "xz_deltas": len(lzma.compress(deltas, preset=9)),
        "gzip_levels": len(gzip.compress(absolute, compresslevel=9, mtime=0)),
        "gzip_deltas": len(gzip.compress(deltas, compresslevel=9, mtime=0)),
    }


@dataclass
class CoderAccount:
    segments: int = 0
    symbols: int = 0
    bits: int = 0  # as written, stuffing included
    stuffing: int = 0
    ideal: float = 0.0  # sum of -log2 p under the same adaptive models
    coded: float = 0.0  # -log2 of the final interval: what the integer coder spent before its flush
    flush: float = 0.0  # bits written minus stuffing minus coded: the termination
    by_field: dict[str, float] = dataclasses.field(default_factory=dict)  # ideal bits per coded field


_HIGH_LEVEL_SEGMENTS = {
    3: ("viseme_select1", "viseme_select2", "viseme_blend"),
    4: ("expression_select1", "intensity1", "expression_select2", "intensity2"),
}


def _field_name(models: Sequence[Any], position: int) -> str:
    """The field a symbol codes: FAP 1 and FAP 2 segments have 3 and 4 symbols, a low-level one (in the
    benchmark's tables) more; its FAPs are named by position, as the layout differs between scripts."""
    names = _HIGH_LEVEL_SEGMENTS.get(len(models))
    kind = "I" if isinstance(models[position], int) else "P"
    return f"{kind} {names[position]}" if names else f"{kind} low-level FAP #{position + 1} of the plane"


@contextmanager
def account_arithmetic_coding(account: CoderAccount) -> Iterator[None]:
    """Count, for every segment the FBA encoder writes, its bits against the ideal adaptive code length.

    Every adaptive model gets a replica (a fresh models.FenwickModel, as the encoder's own models start)
    that sees the same symbols, so -log2 p is taken under exactly the counts the coder used.  The coder
    itself is replayed with the reference renormalisation (its bits and stuffed '1's included) to count its
    interval doublings D: a segment is D + 2 data bits plus stuffing, which must equal what encode_segment
    wrote; D + log2(65536 / final width) of them are the code and the rest is the flush.
    """
    real = fba_syntax.encode_segment
    replicas: dict[int, tuple[object, FenwickModel]] = {}  # keeps the models alive: ids stay unique

    def counted(models: Sequence[Any], symbols: Sequence[int]) -> tuple[int, int]:
        value, nbits = real(models, symbols)
        low, high, doublings, pending, ideal = 0, TOP, 0, 0, 0.0
        stuffing = zeros = 0  # the replay's own count of stuffed '1's, from the bits it emits

        def emit(bit: int, count: int = 1) -> None:
            nonlocal stuffing, zeros
            for _ in range(count):
                if zeros == ZERO_RUN_LIMIT:
                    stuffing, zeros = stuffing + 1, 0
                zeros = 0 if bit else zeros + 1

        for position, (model, s) in enumerate(zip(models, symbols)):
            before = ideal
            if isinstance(model, int):
                total, c_low, c_high = model, model - s - 1, model - s
            else:
                entry = replicas.get(id(model))
                if entry is None:
                    entry = replicas[id(model)] = (model, FenwickModel(model.n))
                replica = entry[1]
                total = replica.total
                c_low, c_high = replica.code(s)
            ideal -= math.log2((c_high - c_low) / total)
            name = _field_name(models, position)
            account.by_field[name] = account.by_field.get(name, 0.0) + ideal - before
            length = high - low + 1
            high = low - 1 + length * c_high // total
            low += length * c_low // total
            while True:
                if high < Q2:
                    emit(0)
                    emit(1, pending)
                    pending = 0
                elif low >= Q2:
                    emit(1)
                    emit(0, pending)
                    pending = 0
                    low, high = low - Q2, high - Q2
                elif low >= Q1 and high < Q3:
                    pending += 1
                    low, high = low - Q1, high - Q1
                else:
                    break
                low, high = 2 * low, 2 * high + 1
                doublings += 1
        bit = 0 if low < Q1 else 1  # encoder_flush: one more pending bit, then the quarter's bit
        emit(bit)
        emit(1 - bit, pending + 1)
        if nbits != doublings + 2 + stuffing:
            raise AssertionError(f"the replayed coder wrote {doublings + 2 + stuffing} bits, encode_segment {nbits}")
        coded = doublings + math.log2((TOP + 1) / (high - low + 1))
        account.segments += 1
        account.symbols += len(symbols)
        account.bits += nbits
        account.stuffing += stuffing
        account.ideal += ideal
        account.coded += coded
        account.flush += doublings + 2 - coded
        return value, nbits

    users = (fba_syntax, fba_encoder)  # the modules that call it: the syntax writer and the P-plane fast path
    for module in users:
        module.encode_segment = counted  # type: ignore[attr-defined]
    try:
        yield
    finally:
        for module in users:
            module.encode_segment = real  # type: ignore[attr-defined]


# -- child processes: scaling and streaming memory ----------------------------------------------------------
def peak_rss_kb() -> int:
    """This process's peak resident set size since it started (VmHWM).

    Not ru_maxrss: a child started by a large parent inherits the parent's high-water mark through exec.
    """
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1])
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def child_scale(factor: int, work: Path) -> dict[str, Any]:
    """The whole toolkit minus speech on the corpus said ``factor`` times: time and peak memory.

    Each script's repeated input is made just before its turn and dropped after it, outside the timing:
    a long document is processed one at a time, and holding all nine would only load the heap (and every
    garbage collection) with objects that no stage is working on.
    """
    items = load_corpus()
    timelines = [read_timeline(str(work / f"{it.name}.json")) for it in items]
    base_rss = peak_rss_kb()
    longest = max(range(len(items)), key=lambda i: timelines[i].duration_ms)
    media = factor * sum(tl.duration_ms for tl in timelines) / 1000
    stages: dict[str, float] = {}

    def stage(name: str, fn: Callable[P, T], *args: P.args, **kwargs: P.kwargs) -> T:
        """``fn(*args, **kwargs)``, its CPU time added to the stage's: the arguments are bound here, not
        looked up by a closure when it runs (the loop below rebinds and deletes them)."""
        c0 = cpu_seconds()
        out = fn(*args, **kwargs)
        stages[name] = stages.get(name, 0.0) + cpu_seconds() - c0
        return out

    def receive(mp4: bytes) -> object:
        return vtts_path(demux(mp4), speech=False)

    for index, (item, timeline_1x) in enumerate(zip(items, timelines)):
        script, timeline = repeat(item, timeline_1x, factor)
        options = VttsOptions(voice=item.voice)
        encoded = stage("encode (convert, FAP + TTSI streams)", encode_script, script, options, timeline=timeline)
        mp4 = stage("mp4 mux", mp4_bytes, encoded)
        demuxed = stage("mp4 demux", demux, mp4)
        stage("FAP path decode", fap_path, demuxed)
        tts_only = mp4_bytes(encoded, fap_stream=False)  # what the paper transmits (made outside the timing)
        stage("VTTS receiver decode", receive, tts_only)
        if index == longest:  # the streaming input for the memory test (not timed)
            with open(work / f"stream_{factor}x.m4fx", "wb") as out:
                write_flexmux_stream(encoded, out)
        del script, timeline, encoded, mp4, demuxed, tts_only
    return {
        "factor": factor,
        "media_s": media,
        "cpu_s": round(sum(stages.values()), 3),
        "stages": {k: round(v, 4) for k, v in stages.items()},
        "peak_rss_kb": peak_rss_kb(),
        "rss_after_imports_kb": base_rss,
    }


def child_espeak(requests_file: Path, ipa: bool) -> dict[str, Any]:
    """espeak-ng's own work: every sentence of one voice through one engine, one pass, CPU seconds.

    ``synthesize`` runs each sentence in a fresh worker process (the IPA pass with the audio, and a forked
    mnemonic pass), for determinism; this is the same engine calls with none of that process overhead: the
    engine is initialised once (its start-up is timed apart) and the sentences follow one another.
    """
    import marshal

    from mpeg4fa.speech import _espeak

    requests = marshal.loads(requests_file.read_bytes())
    first = requests[0]
    c0 = time.process_time()
    engine = _espeak.Espeak(str(first["library"]), str(first["data"]), phoneme_events=True, ipa=ipa, seed=1)
    engine.set_voice(str(first["voice"]))
    engine.set_prosody(int(first["rate"]), int(first["pitch"]))
    c1 = time.process_time()
    for request in requests:
        engine.synthesize(str(request["ssml"]), audio=ipa)
    return {"init_s": c1 - c0, "synth_s": time.process_time() - c1, "sentences": len(requests)}


def espeak_engine_seconds(items: list[Item], runs: int) -> Timing:
    """CPU seconds espeak-ng itself spends on the corpus: both passes, engine start-ups included."""
    import marshal

    from mpeg4fa.speech.engine import DEFAULT_PITCH, DEFAULT_RATE, DEFAULT_TIMEOUT_S, _request
    from mpeg4fa.speech.ssml import build_document

    timing = Timing([], [])
    with tempfile.TemporaryDirectory() as tmp:
        files = []
        for voice in sorted({it.voice for it in items}):
            requests = []
            for it in items:
                if it.voice != voice:
                    continue
                for sentence in it.script.sentences:
                    doc = build_document(it.script, sentence)
                    if doc.spoken and not sentence.pause_ms:
                        requests.append(
                            marshal.loads(_request(doc, voice, DEFAULT_RATE, DEFAULT_PITCH, DEFAULT_TIMEOUT_S))
                        )
            path = Path(tmp) / f"{voice}.marshal"
            path.write_bytes(marshal.dumps(requests))
            files.append(path)
        for _ in range(runs):
            w0 = time.perf_counter()
            total = 0.0
            for path in files:
                for ipa in (True, False):
                    r = run_child("espeak", str(path), "ipa" if ipa else "mnemonic")
                    total += r["init_s"] + r["synth_s"]
            timing.cpu.append(total)
            timing.wall.append(time.perf_counter() - w0)
    return timing


class _Sink(io.TextIOBase):
    def write(self, text: str) -> int:
        return len(text)


def child_stream(path: Path, trace: bool) -> dict[str, Any]:
    """Streaming FAP-path decode of a FlexMux file: peak memory (RSS, and Python allocations if ``trace``)."""
    if trace:
        tracemalloc.start()
    with open(path, "rb") as f:
        frames = stream_fap_path(f, _Sink(), "fap", str(path))  # type: ignore[arg-type]
    out: dict[str, Any] = {"frames": frames, "peak_rss_kb": peak_rss_kb()}
    if trace:
        out["python_peak_bytes"] = tracemalloc.get_traced_memory()[1]
    return out


def run_child(*args: str) -> dict[str, Any]:
    done = subprocess.run(
        [sys.executable, "-m", "tools.bench", "--child", *args], cwd=ROOT, capture_output=True, text=True, check=False
    )
    if done.returncode:
        raise RuntimeError(f"bench child {args} failed:\n{done.stderr}")
    result: dict[str, Any] = json.loads(done.stdout)
    return result


# -- the benchmark ----------------------------------------------------------------------------------------
class Report:
    def __init__(self) -> None:
        self.rows: list[tuple[str, str, str, str]] = []  # (what, target, measured, verdict)
        self.data: dict[str, Any] = {}

    def section(self, title: str) -> None:
        self.rows.append((title, "", "", "#"))

    def line(self, what: str, measured: str, target: str = "", ok: bool | None = None) -> None:
        self.rows.append((what, target, measured, "" if ok is None else ("PASS" if ok else "MISS")))

    def render(self) -> str:
        body = [r for r in self.rows if r[3] != "#"]
        width = max(len(r[0]) for r in body) + 2
        twidth = max(len(r[1]) for r in body) + 2
        mwidth = max(len(r[2]) for r in body if r[3]) + 2  # the width of the lines with a verdict
        out = []
        for what, target, measured, verdict in self.rows:
            if verdict == "#":
                out.append(f"\n{what}")
                out.append(f"  {'':<{width}}{'target':<{twidth}}{'measured':<{mwidth}}")
            else:
                out.append(f"  {what:<{width}}{target:<{twidth}}{measured:<{mwidth}}{verdict}".rstrip())
        return "\n".join(out)


def _against_reference(calibration: list[float]) -> str:
    """How fast this machine ran against the run in bench/reference.json (when it has a calibration)."""
    try:
        ref = json.loads(REFERENCE.read_text(encoding="utf-8"))["machine"]["calibration_s"]
    except (OSError, ValueError, KeyError, TypeError):
        return ""
    ratio = statistics.median(ref) / statistics.median(calibration)
    return f"; the reference run's took {statistics.median(ref):.3f} s: this machine ran at {ratio:.0%} of its speed"


def fmt_time(t: Timing, media_s: float | None = None) -> str:
    text = f"{t.median:.3f} s [{min(t.cpu):.3f}-{max(t.cpu):.3f}]"
    if media_s is not None:
        text += f"  {media_s / t.median:,.0f}x"
    return text


def progress(message: str) -> None:
    print(f"bench: {message}", file=sys.stderr, flush=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=5, help="runs per measurement (median, min, max)")
    parser.add_argument("--quick", action="store_true", help="one run, no 10x scaling case (development)")
    parser.add_argument("--json", type=Path, default=RESULTS, help="where to write the results")
    parser.add_argument("--no-json", action="store_true", help="print only")
    parser.add_argument("--child", nargs="+", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        kind = args.child[0]
        if kind == "scale":
            print(json.dumps(child_scale(int(args.child[1]), Path(args.child[2]))))
        elif kind == "espeak":
            print(json.dumps(child_espeak(Path(args.child[1]), args.child[2] == "ipa")))
        else:
            print(json.dumps(child_stream(Path(args.child[1]), args.child[2] == "trace")))
        return 0
    runs = 1 if args.quick else max(args.runs, 1)
    cpu = pin_one_core()
    report = Report()
    data = report.data
    started = time.perf_counter()
    data["machine"] = {
        **machine(),
        "pinned_cpu": cpu,
        "timer": "CPU seconds of the process and its reaped children",
        "runs": runs,
        "calibration_s": [round(calibration_s(), 4)],
    }
    items = load_corpus()
    progress(f"corpus: {len(items)} scripts; speech synthesis x{runs}")

    # -- speed ------------------------------------------------------------------------------------------
    t_speech, syntheses = measure(lambda: [synthesize(it.script, voice=it.voice, workers=1) for it in items], runs)
    t_engine = espeak_engine_seconds(items, runs)
    timelines = [s.timeline for s in syntheses]
    speech_s = sum(tl.duration_ms for tl in timelines) / 1000
    words = sum(len(it.script.words) for it in items)
    bookmarks = sum(len(it.script.bookmarks) for it in items)
    languages = sorted({it.voice for it in items})
    data["corpus"] = {
        "scripts": [it.name for it in items],
        "voices": languages,
        "speech_s": speech_s,
        "words": words,
        "bookmarks": bookmarks,
        "sentences": sum(len(it.script.sentences) for it in items),
        "bookmark_every_s": round(speech_s / bookmarks, 2),
        "dense_fap_table": {"seconds": DENSE_SECONDS, "fps": FPS, "faps": 66, "seed": 1},
    }
    progress("converter, FAP coder, TTSI, systems")
    t_conv, tables = measure(lambda: [convert(it.script, tl).table for it, tl in zip(items, timelines)], runs)
    frames = sum(t.num_frames for t in tables)
    video_s = frames / FPS
    options = EncoderOptions()
    t_fenc, fap_streams = measure(lambda: [encode_stream(t, options) for t in tables], runs)
    t_fdec, _ = measure(lambda: [decode(r.data) for r in fap_streams], runs)
    typical_symbols = sum(r.symbols for r in fap_streams)
    dense = dense_table(DENSE_SECONDS, seed=1)
    dense_s = dense.num_frames / FPS
    t_denc, dense_stream = measure(lambda: encode_stream(dense, options), runs)
    t_ddec, _ = measure(lambda: decode(dense_stream.data), runs)
    t_tenc, ttsi = measure(lambda: [encode_ttsi(it.script, tl) for it, tl in zip(items, timelines)], runs)
    t_tdec, _ = measure(lambda: [decode_ttsi(s.config_bytes, [a.payload for a in s.access_units]) for s in ttsi], runs)
    encoded = [encode_script(it.script, VttsOptions(voice=it.voice), timeline=tl) for it, tl in zip(items, timelines)]
    t_mp4, mp4s = measure(lambda: [mp4_bytes(e) for e in encoded], runs)
    t_demux, _demuxed = measure(lambda: [demux(m) for m in mp4s], runs)
    t_fx, fxs = measure(lambda: [flexmux_bytes(e) for e in encoded], runs)
    t_fxdemux, _ = measure(lambda: [demux(f) for f in fxs], runs)
    progress(f"full encode x{runs} (speech included), full decode")

    def full_encode() -> list[bytes]:
        out = []
        for it in items:
            timeline = synthesize(it.script, voice=it.voice, workers=1).timeline
            out.append(mp4_bytes(encode_script(it.script, VttsOptions(voice=it.voice), timeline=timeline)))
        return out

    t_full_enc, _ = measure(full_encode, runs)
    t_dec_fap, _ = measure(lambda: [fap_path(demux(m)) for m in mp4s], runs)
    t_dec_vtts, _ = measure(lambda: [vtts_path(demux(m), speech=False) for m in mp4s], runs)

    tts_only = [mp4_bytes(e, fap_stream=False) for e in encoded]  # the paper's transmission: TTSI alone

    def receiver() -> list[Any]:
        # The VTTS decoder proper: the TTSI stream drives the converter; there is no FAP stream.
        return [vtts_path(demux(m), speech=False) for m in tts_only]

    t_rx, _ = measure(receiver, runs)

    report.section(f"Speed (one core; CPU s, median of {runs} [min-max]; RTF = media duration / time)")
    report.line("speech synthesis (espeak-ng, 1 worker)", fmt_time(t_speech, speech_s))
    report.line("  of which espeak-ng's own work (both passes, no process start-ups)", fmt_time(t_engine, speech_s))
    conv_rtf = speech_s / t_conv.median
    report.line("converter (timeline -> FAP table)", fmt_time(t_conv, speech_s), ">= 2000x", conv_rtf >= 2000)
    enc_rtf, dec_rtf = video_s / t_fenc.median, video_s / t_fdec.median
    report.line(
        "FAP encode, typical VTTS (converter output)",
        fmt_time(t_fenc, video_s) + f", {typical_symbols / t_fenc.median / 1000:.0f}k sym/s",
        ">= 1000x",
        enc_rtf >= 1000,
    )
    report.line(
        "FAP decode, typical VTTS (converter output)",
        fmt_time(t_fdec, video_s) + f", {typical_symbols / t_fdec.median / 1000:.0f}k sym/s",
        ">= 1000x",
        dec_rtf >= 1000,
    )
    report.line(
        "FAP encode, 66 FAPs (FAP-table corpus)",
        fmt_time(t_denc, dense_s) + f", {dense_stream.symbols / t_denc.median / 1000:.0f}k sym/s",
        ">= 200x",
        dense_s / t_denc.median >= 200,
    )
    report.line(
        "FAP decode, 66 FAPs (FAP-table corpus)",
        fmt_time(t_ddec, dense_s) + f", {dense_stream.symbols / t_ddec.median / 1000:.0f}k sym/s",
        ">= 200x",
        dense_s / t_ddec.median >= 200,
    )
    report.line("TTSI encode", fmt_time(t_tenc, speech_s))
    report.line("TTSI decode", fmt_time(t_tdec, speech_s))
    report.line("MP4 mux / demux", f"{fmt_time(t_mp4, speech_s)} / {fmt_time(t_demux, speech_s)}")
    report.line("FlexMux mux / demux", f"{fmt_time(t_fx, speech_s)} / {fmt_time(t_fxdemux, speech_s)}")
    report.line("full encode (speech + convert + both streams + MP4)", fmt_time(t_full_enc, speech_s))
    report.line("full decode, FAP path (MP4 -> table)", fmt_time(t_dec_fap, speech_s))
    report.line("full decode, VTTS path with the FAP stream's coding loop (no speech)", fmt_time(t_dec_vtts, speech_s))
    report.line("full decode, VTTS receiver (TTSI-only MP4 -> table, no speech)", fmt_time(t_rx, speech_s))
    animation = t_rx.median / t_speech.median
    strict = t_rx.median / t_engine.median
    report.line(
        "animation side of the VTTS decoder / synthesis as run", f"{animation:.1%}", "<= 10%", animation <= 0.10
    )
    report.line("animation side of the VTTS decoder / espeak-ng's own work", f"{strict:.1%}", "<= 10%", strict <= 0.10)
    report.line(
        "  (VTTS path with the FAP stream's coding loop / synthesis as run, / espeak-ng's own work)",
        f"{t_dec_vtts.median / t_speech.median:.1%}, {t_dec_vtts.median / t_engine.median:.1%}",
    )
    data["speed"] = {
        "speech_synthesis": t_speech.as_json(speech_s),
        "espeak_engine": t_engine.as_json(speech_s),
        "converter": t_conv.as_json(speech_s),
        "fap_encode_typical": {**t_fenc.as_json(video_s), "symbols": typical_symbols, "frames": frames},
        "fap_decode_typical": {**t_fdec.as_json(video_s), "symbols": typical_symbols, "frames": frames},
        "fap_encode_66": {**t_denc.as_json(dense_s), "symbols": dense_stream.symbols, "frames": dense.num_frames},
        "fap_decode_66": {**t_ddec.as_json(dense_s), "symbols": dense_stream.symbols, "frames": dense.num_frames},
        "ttsi_encode": t_tenc.as_json(speech_s),
        "ttsi_decode": t_tdec.as_json(speech_s),
        "mp4_mux": t_mp4.as_json(speech_s),
        "mp4_demux": t_demux.as_json(speech_s),
        "flexmux_mux": t_fx.as_json(speech_s),
        "flexmux_demux": t_fxdemux.as_json(speech_s),
        "full_encode": t_full_enc.as_json(speech_s),
        "full_decode_fap_path": t_dec_fap.as_json(speech_s),
        "full_decode_vtts_path": t_dec_vtts.as_json(speech_s),
        "vtts_receiver": t_rx.as_json(speech_s),
        "animation_over_synthesis": round(animation, 4),
        "animation_over_espeak_engine": round(strict, 4),
    }

    # -- compression ------------------------------------------------------------------------------------
    progress("compression")
    data["machine"]["calibration_s"].append(round(calibration_s(), 4))
    report.section("Compression (the raw FAP elementary stream, default options; bits per frame at 25 fps)")
    comp: dict[str, Any] = {}
    small = dense_table(DENSE_SECONDS, seed=2, limit=1860)
    corpora = {"typical VTTS": tables, "66 FAPs": [dense], "66 FAPs within +-1860": [small]}
    for name, tabs in corpora.items():
        n = sum(t.num_frames for t in tabs)
        for fq in (0, 1, 2):
            try:
                streams = [encode_stream(t, EncoderOptions(fap_quant=fq)) for t in tabs]
            except InputError as e:  # fap_quant 0 codes at most +-1860 raw units (range code 31 x 60)
                report.line(f"{name}, fap_quant {fq}", "n/a: values beyond the +-1860 that fap_quant 0 can code")
                comp[f"{name} fq{fq}"] = {"error": e.message}
                continue
            bits = sum(len(r.data) * 8 for r in streams)
            report.line(f"{name}, fap_quant {fq}", f"{bits / n:.1f} bits/frame, {bits / n * FPS / 1000:.2f} kbit/s")
            comp[f"{name} fq{fq}"] = {"bits_per_frame": round(bits / n, 2), "kbit_s": round(bits / n * FPS / 1000, 3)}
    # The coder's own account first: the floors of the comparison with xz need its flush and syntax bits.
    coder: dict[str, Any] = {}
    accounts: dict[str, tuple[CoderAccount, int, int]] = {}
    for name, tabs in (("typical VTTS", tables), ("66 FAPs", [dense])):
        account = CoderAccount()
        with account_arithmetic_coding(account):
            stream_bits = sum(len(encode_stream(t, EncoderOptions(fap_quant=1)).data) * 8 for t in tabs)
        accounts[name] = account, stream_bits, sum(t.num_frames for t in tabs)
    report.section("Against general-purpose compressors (the same quantised table, fap_quant 1; spec_notes: Benchmark)")
    versus: dict[str, Any] = {}
    for name, tabs in (("typical VTTS", tables), ("66 FAPs", [dense])):
        account, fba_bits, n = accounts[name]
        h0 = 0.0
        sizes: dict[str, int] = {}
        open_bits = 0  # intra_period 0: one I plane, no random access, the models never reset
        for t in tabs:
            r = encode_stream(t, EncoderOptions(fap_quant=1))
            levels = quantised_levels(decode(r.data, unsent="drop").table, 1)
            h0 += delta_entropy_bits(levels)
            for k, v in general_purpose(levels).items():
                sizes[k] = sizes.get(k, 0) + v
            open_bits += len(encode_stream(t, EncoderOptions(fap_quant=1, intra_period=0)).data) * 8
        fba = fba_bits / 8
        xz_bits = sizes["xz_levels"] * 8
        ratio = fba_bits / xz_bits
        overhead = account.flush + fba_bits - account.bits + account.stuffing  # the bits no symbol needs
        report.line(
            f"{name}: FAP stream / xz -9 (levels)",
            f"{fba_bits / n:.1f} vs {xz_bits / n:.1f} bits/frame = {ratio:.2f}",
            "<= 0.50",
            ratio <= 0.5,
        )
        report.line(
            f"{name}: ... / xz -9 (deltas), / gzip -9 (levels, deltas)",
            f"{fba / sizes['xz_deltas']:.2f}, {fba / sizes['gzip_levels']:.2f}, {fba / sizes['gzip_deltas']:.2f}",
        )
        report.line(f"{name}: ... with intra_period 0 (no random access)", f"{open_bits / xz_bits:.2f}")
        report.line(
            f"{name}: floor: flush + fixed syntax alone / xz -9",
            f"{overhead / n:.1f} bits/frame = {overhead / xz_bits:.2f}",
        )
        report.line(
            f"{name}: floor: + order-0 entropy of the deltas / xz -9",
            f"{(overhead + h0) / n:.1f} bits/frame = {(overhead + h0) / xz_bits:.2f}",
        )
        versus[name] = {
            "fap_stream_bytes": int(fba),
            "frames": n,
            **sizes,
            "delta_entropy_bits": round(h0),
            "syntax_overhead_bits": round(overhead),
            "intra_period_0_bytes": open_bits // 8,
            "ratio_xz_levels": round(ratio, 3),
            "ratio_xz_deltas": round(fba / sizes["xz_deltas"], 3),
            "ratio_floor": round((overhead + h0) / xz_bits, 3),
        }
    for amplitude in (0.1, 0.05):  # the stress corpus moves every FAP within +-20 % of its range; real faces less
        small = dense_table(120, seed=1, amplitude=amplitude)
        r = encode_stream(small, EncoderOptions(fap_quant=1))
        sizes = general_purpose(quantised_levels(decode(r.data, unsent="drop").table, 1))
        ratio = len(r.data) / sizes["xz_levels"]
        report.line(
            f"66 FAPs moving within +-{amplitude * 50:.1f} % (120 s): FAP stream / xz -9 (levels, deltas)",
            f"{ratio:.2f}, {len(r.data) / sizes['xz_deltas']:.2f}",
        )
        versus[f"66 FAPs amplitude {amplitude}"] = {
            "fap_stream_bytes": len(r.data),
            **sizes,
            "ratio_xz_levels": round(ratio, 3),
        }
    report.section("Arithmetic coder against the ideal adaptive code length (sum of -log2 p), fap_quant 1")
    for name, (account, stream_bits, n) in accounts.items():
        excess = account.coded / account.ideal - 1
        report.line(
            f"{name}: coder / ideal, flush aside",
            f"{excess:+.3%} ({account.coded:,.0f} vs {account.ideal:,.0f} bits)",
            "<= +1%",
            excess <= 0.01,
        )
        report.line(
            f"{name}: flush, stuffing",
            f"{account.flush:,.0f} bits ({account.flush / account.segments:.2f}"
            f" per segment, {account.flush / (account.bits - account.stuffing):.1%}), {account.stuffing} bits",
        )
        report.line(
            f"{name}: stream bits/frame: symbols + flush + other syntax",
            f"{account.coded / n:.1f} + {account.flush / n:.1f} + "
            f"{(stream_bits - account.bits + account.stuffing) / n:.1f} = {stream_bits / n:.1f}",
        )
        top = sorted(account.by_field.items(), key=lambda kv: -kv[1])[:6]
        report.line(
            f"{name}: ideal bits/frame of the costliest fields",
            ", ".join(
                f"{field.split(' ', 1)[1]} {bits / n:.1f}" + (" (I)" if field[0] == "I" else "") for field, bits in top
            ),
        )
        coder[name] = dataclasses.asdict(account) | {"excess": round(excess, 5)}
    report.section("VTTS: the TTSI stream against the FAP stream it replaces (as carried, per second of speech)")
    ttsi_bits = sum(len(a.payload) * 8 for s in ttsi for a in s.access_units)
    bare = [encode_ttsi(it.script, tl, TtsiOptions(prosody=False)) for it, tl in zip(items, timelines)]
    bare_bits = sum(len(a.payload) * 8 for s in bare for a in s.access_units)
    carried = sum(len(u.payload) * 8 for e in encoded for u in e.fba_units) + sum(
        len(e.fba_config) * 8 for e in encoded
    )
    raw_fap = sum(len(r.data) * 8 for r in fap_streams)
    ttsi_config = sum(len(s.config_bytes) * 8 for s in ttsi)  # decoder specific info, like the FAP stream's header
    report.line("TTSI, text + bookmarks + prosody", f"{ttsi_bits / speech_s:.0f} bit/s")
    report.line("TTSI, text + bookmarks", f"{bare_bits / speech_s:.0f} bit/s")
    report.line(
        "FAP stream, as carried (MP4: a start code on every plane) / raw stream",
        f"{carried / speech_s:.0f} / {raw_fap / speech_s:.0f} bit/s",
    )
    report.line(
        "TTSI (+ its config) / FAP stream carried, with and without prosody",
        f"{(ttsi_bits + ttsi_config) / carried:.2f}, {(bare_bits + ttsi_config) / carried:.2f}",
    )
    report.line(
        "TTSI (+ its config) / raw FAP stream, with and without prosody",
        f"{(ttsi_bits + ttsi_config) / raw_fap:.2f}, {(bare_bits + ttsi_config) / raw_fap:.2f}",
    )
    data["compression"] = {
        "fap_stream": comp,
        "versus_general_purpose": versus,
        "arithmetic_coder": coder,
        "vtts": {
            "ttsi_bit_s": round(ttsi_bits / speech_s, 1),
            "ttsi_no_prosody_bit_s": round(bare_bits / speech_s, 1),
            "fap_carried_bit_s": round(carried / speech_s, 1),
            "fap_raw_bit_s": round(raw_fap / speech_s, 1),
        },
    }

    # -- latency ----------------------------------------------------------------------------------------
    progress("streaming latency")
    data["machine"]["calibration_s"].append(round(calibration_s(), 4))
    delays: list[float] = []
    for blob in fxs:
        decoder: IncrementalDecoder | None = None
        index = written = 0
        events = iter_flexmux(io.BytesIO(blob), "bench")
        while True:
            arrived = time.perf_counter()  # the unit's bytes are there: demultiplexing it is timed too
            event = next(events, None)
            if event is None:
                break
            if isinstance(event, FlexMuxHeader):
                fba = next(s for s in event.streams if s.kind == "fba")
                decoder = IncrementalDecoder(fba.decoder_specific_info)
                continue
            assert isinstance(event, AccessUnit) and decoder is not None
            if event.stream != "fba":
                continue
            chunk = decoder.push(event.payload, index)
            text = "\n".join(fap_frame_lines(chunk, written))
            delays.append(time.perf_counter() - arrived)
            written += chunk.num_frames
            index += 1
            del text
    delays.sort()
    q = {p: delays[min(len(delays) - 1, int(p / 100 * len(delays)))] * 1000 for p in (50, 95, 99)}
    report.section(
        "Latency of streaming decode (FlexMux -> .fap text), per FAP access unit (one plane, 40 ms+), demux included"
    )
    report.line(
        "access unit in -> its frames out",
        f"median {q[50]:.3f} ms, p95 {q[95]:.3f} ms, p99 {q[99]:.3f} ms, max {delays[-1] * 1000:.3f} ms (wall)",
    )
    data["latency_ms"] = {
        "units": len(delays),
        "median": round(q[50], 4),
        "p95": round(q[95], 4),
        "p99": round(q[99], 4),
        "max": round(delays[-1] * 1000, 4),
    }

    # -- scaling ----------------------------------------------------------------------------------------
    report.section("Scaling (toolkit minus speech: encode, MP4, demux, FAP path, VTTS receiver; child processes)")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for it, tl in zip(items, timelines):
            (work / f"{it.name}.json").write_text(timeline_to_json(tl), encoding="utf-8")
        factors = (1,) if args.quick else (1, 10)
        scale: dict[int, list[dict[str, Any]]] = {}
        scale_runs = min(runs, 3)
        for run in range(scale_runs):  # 1x and 10x interleaved, so that a busy spell touches both alike
            for factor in factors:
                progress(f"scaling {factor}x ({run + 1}/{scale_runs})")
                scale.setdefault(factor, []).append(run_child("scale", str(factor), tmp))
        stream: dict[int, dict[str, Any]] = {}
        for factor in factors:
            progress(f"streaming memory {factor}x")
            rss = run_child("stream", str(work / f"stream_{factor}x.m4fx"), "rss")
            heap = run_child("stream", str(work / f"stream_{factor}x.m4fx"), "trace")
            stream[factor] = {
                "frames": rss["frames"],
                "peak_rss_kb": rss["peak_rss_kb"],
                "python_peak_bytes": heap["python_peak_bytes"],
                "input_bytes": (work / f"stream_{factor}x.m4fx").stat().st_size,
            }
    med = {f: statistics.median(r["cpu_s"] for r in rs) for f, rs in scale.items()}
    peak = {f: max(r["peak_rss_kb"] for r in rs) for f, rs in scale.items()}
    for f in factors:
        report.line(
            f"{f}x corpus ({scale[f][0]['media_s']:.0f} s of speech)",
            f"{med[f]:.2f} s [{min(r['cpu_s'] for r in scale[f]):.2f}-{max(r['cpu_s'] for r in scale[f]):.2f}]"
            f", peak RSS {peak[f] / 1024:.0f} MB",
        )
    if 10 in med:
        growth = med[10] / med[1]
        report.line("10x input: time", f"{growth:.2f}x", "<= 11x", growth <= 11)
    for f in factors:
        s = stream[f]
        report.line(
            f"streaming decode, {f}x ({s['input_bytes'] / 1e6:.1f} MB, {s['frames']} frames)",
            f"peak RSS {s['peak_rss_kb'] / 1024:.1f} MB, Python peak {s['python_peak_bytes'] / 1e6:.2f} MB",
        )
    if 10 in stream:
        rss_growth = stream[10]["peak_rss_kb"] / stream[1]["peak_rss_kb"]
        heap_growth = stream[10]["python_peak_bytes"] / stream[1]["python_peak_bytes"]
        # The verdict is the Python heap's: the RSS is mostly the interpreter and numpy (about 45 MB), in which
        # a growth of a few MB would hide.  Flat = less than 64 KiB more for 27 000 more frames (a leak of even
        # 3 bytes a frame would exceed it); the bounded caches (layouts, model step tables) fill a little more
        # on a longer, more varied stream.
        extra = stream[10]["python_peak_bytes"] - stream[1]["python_peak_bytes"]
        report.line(
            "streaming decode memory, 10x - 1x: Python heap peak (RSS ratio)",
            f"{extra / 1024:+.1f} KiB = {heap_growth:.2f}x ({rss_growth:.2f}x)",
            "flat (< 64 KiB)",
            extra < 64 * 1024,
        )
    data["scaling"] = {
        "runs": {str(f): rs for f, rs in scale.items()},
        "median_cpu_s": {str(f): v for f, v in med.items()},
        "streaming_decode": {str(f): v for f, v in stream.items()},
    }

    data["machine"]["calibration_s"].append(round(calibration_s(), 4))
    elapsed = time.perf_counter() - started
    data["elapsed_s"] = round(elapsed, 1)
    m = data["machine"]
    print(
        f"mpeg4fa benchmark: {m['cpu_model']} ({m['nproc']} CPUs, pinned to CPU {cpu}), Python {m['python']}, "
        f"numpy {m['numpy']}, espeak-ng {m['espeak_ng']}"
    )
    print(
        f"calibration loop (no mpeg4fa code): {' / '.join(f'{c:.3f}' for c in m['calibration_s'])} s at the "
        f"start, before the compression and the latency parts, and at the end" + _against_reference(m["calibration_s"])
    )
    print(
        f"corpus: {len(items)} scripts ({', '.join(languages)}), {speech_s:.1f} s of speech, {words} words, "
        f"{bookmarks} bookmarks (one every {speech_s / bookmarks:.1f} s), {frames} frames at {FPS} fps; "
        f"FAP tables: 66 FAPs x {dense.num_frames} frames (seed 1; and within +-1860, seed 2)"
    )
    print(report.render())
    verdicts = [(what, verdict) for what, _, _, verdict in report.rows if verdict in ("PASS", "MISS")]
    missed = [what.strip() for what, verdict in verdicts if verdict == "MISS"]
    print(
        f"\ntargets met: {len(verdicts) - len(missed)} of {len(verdicts)}"
        + (f"; missed: {'; '.join(missed)} (spec_notes.md, Benchmark, says why)" if missed else "")
    )
    data["targets"] = {"met": len(verdicts) - len(missed), "of": len(verdicts), "missed": missed}
    print(f"({elapsed:.0f} s)")
    data["table"] = report.rows
    if not args.no_json:
        args.json.write_text(json.dumps(data, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
        print(f"results: {args.json.relative_to(ROOT) if args.json.is_relative_to(ROOT) else args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
