"""Scaling: the toolkit minus speech on the corpus said once and ten times (time and peak memory, child
processes), and the memory of the streaming FAP-path decode of the longest script's FlexMux stream."""

from __future__ import annotations

import io
import statistics
import tempfile
import tracemalloc
from collections.abc import Callable
from pathlib import Path
from typing import Any, ParamSpec, TypeVar

from mpeg4fa.timing import Timeline, read_timeline, timeline_to_json
from mpeg4fa.vtts.decoder import demux, fap_path, vtts_path
from mpeg4fa.vtts.encoder import VttsOptions, encode_script, mp4_bytes, write_flexmux_stream
from mpeg4fa.vtts.streaming import stream_fap_path

from .corpus import Item, load_corpus, repeat
from .measuring import cpu_seconds, peak_rss_kb, run_child
from .report import Report, progress

T = TypeVar("T")
P = ParamSpec("P")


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


def run(report: Report, items: list[Item], timelines: list[Timeline], runs: int, quick: bool) -> dict[str, Any]:
    """The 1x and 10x cases (1x alone if ``quick``), at most 3 runs each, and the streaming decode's memory."""
    report.section("Scaling (toolkit minus speech: encode, MP4, demux, FAP path, VTTS receiver; child processes)")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for it, tl in zip(items, timelines):
            (work / f"{it.name}.json").write_text(timeline_to_json(tl), encoding="utf-8")
        factors = (1,) if quick else (1, 10)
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
    return {
        "runs": {str(f): rs for f, rs in scale.items()},
        "median_cpu_s": {str(f): v for f, v in med.items()},
        "streaming_decode": {str(f): v for f, v in stream.items()},
    }
