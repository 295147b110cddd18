"""Huge declared lengths, counts, frame numbers and durations fail fast, without allocating.

The cases run in a subprocess whose address space is capped (``memory_probe.py``), each under tracemalloc.
The probe prints each case's time too; it is not asserted (speed belongs to ``make bench``), a hang would
end the subprocess at its timeout.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from .memory_probe import CASES

ROOT = Path(__file__).resolve().parents[2]
# One probe run (a subprocess, seconds) for all the cases: under xdist's loadgroup they run on one worker.
pytestmark = pytest.mark.xdist_group("memory_probe")
PEAK = 32 << 20  # bytes: the largest seed decodes in well under 1 MB
# Cases that are not errors: the declared value is used for nothing that allocates.
ACCEPTED = {
    "mp4 m4fa user data size 2^32-1",  # a malformed udta is another writer's: ignored, defaults used
    "ttsi duration_ms 2^32-1",  # a record's duration is informative
    "fba resync on a time code 16 h later",  # the time code is not trusted beyond what the lost bits code
    "fap header frame count 2^31",  # the header's count is only compared with the frames there
}


@pytest.fixture(scope="module")
def results() -> dict[str, dict[str, object]]:
    run = subprocess.run(
        [sys.executable, "-m", "tests.robustness.memory_probe"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    rows = [json.loads(line) for line in run.stdout.splitlines() if line.startswith("{")]
    return {str(r["case"]): r for r in rows}


@pytest.mark.parametrize("case", list(CASES))
def test_declared_sizes_are_checked_before_allocating(results: dict[str, dict[str, object]], case: str) -> None:
    r = results[case]
    expected = ("ok",) if case in ACCEPTED else ("rejected", "unpositioned")
    assert r["outcome"] in expected, r
    assert int(r["peak"]) < PEAK, r  # type: ignore[call-overload]
