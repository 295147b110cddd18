"""The end-of-run time line of a parallel run (tests/run_time.py)."""

from __future__ import annotations

import json
import statistics
from pathlib import Path

from tests.run_time import REFERENCE, reference_calibration, run_time_line


def test_the_line_gives_the_cpu_per_core_and_scales_both_times_by_the_calibration_ratio() -> None:
    assert run_time_line(600.4, 480.0, 2, 0.25, 0.05) == (
        "run time: 10 min 00 s wall, 4 min 00 s of CPU per core (480 s in the workers and the processes they "
        "started, 40% of what 2 cores give in that time); calibration loop 0.250 s, reference host 0.050 s: "
        "2 min 00 s wall, 48 s per core at its speed"
    )
    # a host as fast as the reference: the scaled times are the measured ones
    assert run_time_line(59.6, 119.0, 2, 0.056, 0.056).endswith(": 1 min 00 s wall, 1 min 00 s per core at its speed")
    assert run_time_line(75, 300, 4, 0.1, None) == (
        "run time: 1 min 15 s wall, 1 min 15 s of CPU per core (300 s in the workers and the processes they "
        "started, 100% of what 4 cores give in that time); calibration loop 0.100 s"
    )


def test_the_reference_is_the_median_of_the_reference_runs_calibrations(tmp_path: Path) -> None:
    recorded = json.loads(REFERENCE.read_text(encoding="utf-8"))["machine"]["calibration_s"]
    assert reference_calibration() == statistics.median(recorded)
    assert reference_calibration(tmp_path / "missing.json") is None
    (tmp_path / "old.json").write_text('{"machine": {"cpu_model": "x"}}', encoding="utf-8")
    assert reference_calibration(tmp_path / "old.json") is None
