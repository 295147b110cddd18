"""The ``mpeg4fa`` command line run as a user runs it: a fresh process, its exit code and both streams."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

__all__ = ["ROOT", "run_mpeg4fa", "run_mpeg4fa_text"]

ROOT = Path(__file__).resolve().parents[1]


def run_mpeg4fa(
    *args: str | Path, cwd: Path = ROOT, stdin: bytes | None = None, timeout: float = 300
) -> subprocess.CompletedProcess[bytes]:
    """``python -m mpeg4fa ARGS`` in ``cwd``, stdout and stderr as bytes (never raises for an exit code)."""
    return subprocess.run(
        [sys.executable, "-m", "mpeg4fa", *map(str, args)],
        cwd=cwd,
        input=stdin,
        capture_output=True,
        timeout=timeout,
        check=False,
    )


def run_mpeg4fa_text(*args: str | Path, cwd: Path = ROOT, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    """:func:`run_mpeg4fa` with stdout and stderr decoded (UTF-8)."""
    run = run_mpeg4fa(*args, cwd=cwd, timeout=timeout)
    return subprocess.CompletedProcess(run.args, run.returncode, run.stdout.decode(), run.stderr.decode())
