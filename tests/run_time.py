"""The last line of a parallel run (``make test``): how long it took, and how fast the host was meanwhile.

This VM's host runs the same code at up to half its usual speed when it is busy, so a wall time alone does
not tell whether the suite got slower.  The line gives three readings:

- the wall time, from when pytest loaded ``tests/conftest.py`` to the end of the last worker;
- the CPU time of the workers and of every process they started (``getrusage`` of this process's
  children, which pytest-xdist has reaped by then), per core: what the wall time would be if the run had
  the cores to itself and its work were evenly spread; and that as a share of the wall time, well under
  100 % when other work shared the cores (the wall time then says more about the machine than the suite);
- the benchmark's calibration loop (``tools/bench/measuring.calibration_s``: a fixed pure-Python loop, no
  mpeg4fa code), run once the wall time is read, against the median of ``bench/reference.json``'s, and both
  times scaled by their ratio: what they would be on the reference host at its speed.

It is printed by the controller only (never by a pytest-xdist worker), and only under pytest-xdist: the
loop costs 7 of its own times (0.4-2 s), after the wall time is read, which a single-file run need not pay.
``tests/conftest.py`` registers this module as a plugin.
"""

from __future__ import annotations

import json
import os
import resource
import statistics
import time
from pathlib import Path

import pytest

__all__ = ["pytest_terminal_summary", "reference_calibration", "run_time_line"]

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "bench" / "reference.json"
STARTED = time.monotonic()  # when tests/conftest.py imported this module


def reference_calibration(path: Path = REFERENCE) -> float | None:
    """The median calibration loop time of the reference benchmark run (None when the file has none)."""
    try:
        return float(statistics.median(json.loads(path.read_text(encoding="utf-8"))["machine"]["calibration_s"]))
    except (OSError, ValueError, KeyError, TypeError, statistics.StatisticsError):
        return None


def _minutes(seconds: float) -> str:
    whole = round(seconds)
    return f"{whole // 60} min {whole % 60:02d} s" if whole >= 60 else f"{whole} s"


def run_time_line(wall_s: float, cpu_s: float, cores: int, calibration_s: float, reference_s: float | None) -> str:
    """The summary line: the wall time, the CPU time per core (what the wall time would be with the cores to
    the run alone and its work evenly spread), the share of the cores the run had, the host's calibration,
    and both times at the reference host's speed (left out without a reference)."""
    per_core = cpu_s / cores
    line = (
        f"run time: {_minutes(wall_s)} wall, {_minutes(per_core)} of CPU per core ({cpu_s:,.0f} s in the "
        f"workers and the processes they started, {per_core / wall_s:.0%} of what {cores} cores give in that "
        f"time); calibration loop {calibration_s:.3f} s"
    )
    if reference_s is None:
        return line
    scale = reference_s / calibration_s
    return (
        f"{line}, reference host {reference_s:.3f} s: {_minutes(wall_s * scale)} wall, "
        f"{_minutes(per_core * scale)} per core at its speed"
    )


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter, exitstatus: int, config: pytest.Config) -> None:
    if hasattr(config, "workerinput") or not config.pluginmanager.hasplugin("dsession"):
        return
    wall = time.monotonic() - STARTED
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime
    from tools.bench.measuring import calibration_s

    terminalreporter.write_line(
        run_time_line(wall, cpu, len(os.sched_getaffinity(0)), calibration_s(), reference_calibration()), bold=True
    )
