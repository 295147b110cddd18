"""The system tools some tests need, and one line at the end of a run that says which are missing.

A test that needs a program skips when ``shutil.which`` does not find it (``tests/render``, ``tests/vtts``,
``tests/systems``).  At the end of the session, when some tests were skipped for a tool that is not on the
PATH, :func:`pytest_terminal_summary` prints one line naming those tools and how to install them, so a
skipped test is not mistaken for a passed one.  ``tests/conftest.py`` registers this module as a plugin.
"""

from __future__ import annotations

import re
import shutil
from collections.abc import Callable, Iterable

import pytest

__all__ = ["TOOLS", "missing_tools_line", "pytest_terminal_summary", "skip_reasons"]

TOOLS = {
    "ffmpeg": ("ffmpeg", "MP4 rendering and copying access units out of MP4"),
    "ffprobe": ("ffmpeg", "listing the MP4 tracks as FFmpeg sees them"),
    "mediainfo": ("mediainfo", "checking the MP4 output"),
    "git": ("git", "the packaging and clean-checkout tests"),
    "chromium": ("chromium", "the HTML player in a headless browser"),
    "gcc": ("gcc", "the compiled FAP core's sanitizer build (and pip's build of the extension)"),
}
"""Program -> (its Debian/Ubuntu package, what it is used for).  tests/test_system_tools.py checks that
every program a test looks up with ``shutil.which`` is here."""


def missing_tools_line(reasons: Iterable[str], which: Callable[[str], str | None] = shutil.which) -> str | None:
    """The summary line for these skip reasons, or None when no skip was for a tool that is missing."""
    counts = dict.fromkeys(TOOLS, 0)
    for reason in reasons:
        for tool in TOOLS:
            if re.search(rf"(?<![\w-]){re.escape(tool)}(?![\w-])", reason):
                counts[tool] += 1
    missing = [tool for tool, n in counts.items() if n and which(tool) is None]
    if not missing:
        return None
    listed = ", ".join(
        f"{tool} ({counts[tool]} test{'s' if counts[tool] != 1 else ''}: {TOOLS[tool][1]})" for tool in missing
    )
    packages = " ".join(TOOLS[tool][0] for tool in missing)
    return f"skipped for missing system tools: {listed}; install with: sudo apt-get install {packages}"


def skip_reasons(reports: Iterable[object]) -> list[str]:
    """The reasons of skipped test reports (``longrepr`` is ``(path, line, "Skipped: reason")`` for a skip)."""
    reasons = []
    for report in reports:
        longrepr = getattr(report, "longrepr", None)
        if isinstance(longrepr, tuple) and len(longrepr) == 3:
            reasons.append(str(longrepr[2]))
    return reasons


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter, exitstatus: int, config: pytest.Config) -> None:
    line = missing_tools_line(skip_reasons(terminalreporter.stats.get("skipped", [])))
    if line is not None:
        terminalreporter.write_line(line, yellow=True, bold=True)
