"""Measuring: CPU time of a run and of repeated runs, the one core, the calibration loop, the machine, and
the child processes that the memory measures run in."""

from __future__ import annotations

import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from mpeg4fa.speech import engine_info

from .corpus import ROOT

T = TypeVar("T")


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


def peak_rss_kb() -> int:
    """This process's peak resident set size since it started (VmHWM).

    Not ru_maxrss: a child started by a large parent inherits the parent's high-water mark through exec.
    """
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1])
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def run_child(*args: str) -> dict[str, Any]:
    """``python -m tools.bench --child ARGS`` (a fresh process: its memory is its own), and the JSON it prints."""
    done = subprocess.run(
        [sys.executable, "-m", "tools.bench", "--child", *args], cwd=ROOT, capture_output=True, text=True, check=False
    )
    if done.returncode:
        raise RuntimeError(f"bench child {args} failed:\n{done.stderr}")
    result: dict[str, Any] = json.loads(done.stdout)
    return result
