"""The end-of-run line naming the system tools whose absence skipped tests (tests/system_tools.py)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

from tests.system_tools import TOOLS, missing_tools_line, skip_reasons

ROOT = Path(__file__).resolve().parents[1]


def _only(*present: str) -> Callable[[str], str | None]:
    """A ``shutil.which`` that finds only these programs."""
    return lambda tool: f"/usr/bin/{tool}" if tool in present else None


def test_the_line_names_each_missing_tool_with_its_skips_and_the_install_command() -> None:
    reasons = ["Skipped: needs ffmpeg", "ffmpeg missing", "mediainfo missing", "Skipped: no network", "needs ffmpeg"]
    assert missing_tools_line(reasons, _only("git")) == (
        "skipped for missing system tools: ffmpeg (3 tests: MP4 rendering and copying access units out of MP4), "
        "mediainfo (1 test: checking the MP4 output); install with: sudo apt-get install ffmpeg mediainfo"
    )
    assert missing_tools_line(reasons, _only("mediainfo", "git")) == (
        "skipped for missing system tools: ffmpeg (3 tests: MP4 rendering and copying access units out of MP4); "
        "install with: sudo apt-get install ffmpeg"
    )


def test_no_line_when_nothing_was_skipped_for_a_missing_tool() -> None:
    assert missing_tools_line(["needs ffmpeg", "mediainfo missing"], _only("ffmpeg", "mediainfo")) is None
    assert missing_tools_line(["no network", "ffmpeg-python is not installed"], _only()) is None
    assert missing_tools_line([], _only()) is None


def test_skip_reasons_reads_the_reports_of_skips() -> None:
    class Report:
        def __init__(self, longrepr: object) -> None:
            self.longrepr = longrepr

    reports = [Report(("t.py", 3, "Skipped: needs ffmpeg")), Report(None), Report("a failure's text")]
    assert skip_reasons(reports) == ["Skipped: needs ffmpeg"]


def test_every_tool_a_test_looks_up_is_listed() -> None:
    looked_up = set()
    for path in (ROOT / "tests").rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        looked_up |= set(re.findall(r"""(?:shutil\.which|_tool)\(\s*["']([\w.-]+)["']""", text))
    assert looked_up >= {"ffmpeg", "mediainfo"}, looked_up
    assert looked_up <= set(TOOLS), looked_up - set(TOOLS)


def test_a_run_with_a_missing_tool_ends_with_the_line(tmp_path: Path) -> None:
    (tmp_path / "test_needs.py").write_text(
        "import shutil, pytest\n"
        "@pytest.mark.skipif(shutil.which('mediainfo') is None, reason='mediainfo missing')\n"
        "def test_a(): pass\n"
        "def test_b(): pytest.skip('needs mediainfo')\n"
        "def test_c(): pass\n",
        encoding="utf-8",
    )
    empty = tmp_path / "bin"
    empty.mkdir()
    env = {
        **os.environ,
        "PATH": str(empty),  # no system tool is found
        "PYTHONPATH": str(ROOT),
        "PYTEST_DISABLE_PLUGIN_AUTOLOAD": "1",
    }
    run = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "tests.system_tools", "test_needs.py"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    expected = (
        "skipped for missing system tools: mediainfo (2 tests: checking the MP4 output); "
        "install with: sudo apt-get install mediainfo"
    )
    assert expected in run.stdout.splitlines(), run.stdout
