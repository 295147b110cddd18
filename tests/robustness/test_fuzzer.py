"""``tools/fuzz.py``: a short bounded run over every reader finds nothing, and the tool itself works."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path
from types import ModuleType

from .readers import READERS, Reader

ROOT = Path(__file__).resolve().parents[2]


def _fuzz_module() -> ModuleType:
    spec = importlib.util.spec_from_file_location("mpeg4fa_fuzz_tool", ROOT / "tools" / "fuzz.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def test_a_short_run_over_every_reader_finds_nothing(tmp_path: Path) -> None:
    fuzz = _fuzz_module()
    report = fuzz.fuzz(count=2000, seed=12345, corpus=tmp_path)
    assert report.total == 2000
    assert set(report.counts) == set(fuzz.READERS)
    assert all(c.inputs > 0 for c in report.counts.values())
    assert not report.findings, "\n".join(f"{f.reader}: {f.signature} -> {f.path}" for f in report.findings)
    assert not list(tmp_path.iterdir())


def test_runs_are_deterministic_for_a_count_budget(tmp_path: Path) -> None:
    fuzz = _fuzz_module()
    a = fuzz.fuzz(["script", "timeline"], count=300, seed=7, corpus=None)
    b = fuzz.fuzz(["script", "timeline"], count=300, seed=7, corpus=None)
    assert [(c.inputs, c.ok, c.rejected) for c in a.counts.values()] == [
        (c.inputs, c.ok, c.rejected) for c in b.counts.values()
    ]


def test_findings_are_saved_with_their_traceback(tmp_path: Path) -> None:
    fuzz = _fuzz_module()
    READERS["broken"] = Reader("broken", lambda data: data[len(data)], lambda: [b"abcdef"], "bits")  # IndexError
    try:
        report = fuzz.fuzz(["broken"], count=20, seed=1, corpus=tmp_path)
    finally:
        del READERS["broken"]
    assert [f.signature.split()[0] for f in report.findings] == ["IndexError"]
    inputs = sorted((tmp_path / "broken").glob("*.bin"))
    assert 1 <= len(inputs) <= 2  # at most two inputs per distinct bug
    for path in inputs:
        assert "IndexError" in path.with_suffix(".txt").read_text()


def test_command_line_from_a_fresh_checkout(tmp_path: Path) -> None:
    run = subprocess.run(
        [
            sys.executable,
            str(ROOT / "tools" / "fuzz.py"),
            "--count",
            "200",
            "--reader",
            "fba",
            "--reader",
            "script",
            "--corpus",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        check=False,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    assert "no findings" in run.stdout
    lines = {line.split()[0]: line.split() for line in run.stdout.splitlines() if line.strip()}
    assert int(lines["total"][1]) == 200 and {"fba", "script"} <= set(lines)
