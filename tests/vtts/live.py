"""``python -m mpeg4fa`` as a live process with pipes (the streaming tests feed it and read it as it runs,
which the fork server's run-to-completion calls cannot do)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import IO

ROOT = Path(__file__).resolve().parents[2]


def popen_mpeg4fa(*args: str, cwd: Path, stdin: int | IO[bytes] = subprocess.PIPE) -> subprocess.Popen[bytes]:
    """``python -m mpeg4fa ARGS`` started in ``cwd`` with the checkout importable, stdout a pipe."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(
        [sys.executable, "-m", "mpeg4fa", *args], stdin=stdin, stdout=subprocess.PIPE, cwd=cwd, env=env
    )
