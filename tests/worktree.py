"""The suite must leave the working tree as it found it: hooks that fail the session when it did not.

``pytest_sessionstart`` records ``git status --porcelain --untracked-files=all`` of the checkout the tests
run in (nothing when it is not a git checkout); ``pytest_sessionfinish`` runs it again and fails the session
(exit status 1, the paths listed in the summary) when a path that was clean at the start is now new or
changed.  Paths already untracked or modified at the start are left out: someone may be editing them while
the tests run.  Ignored paths (``.hypothesis/``, ``__pycache__/``...) are not looked at.
``MPEG4FA_ALLOW_DIRTY=1`` switches the check off.  Under pytest-xdist only the controller checks.

``tests/conftest.py`` imports the hooks; ``tests/test_worktree.py`` runs them on a temporary repository.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

__all__ = [
    "ALLOW_DIRTY",
    "changed_paths",
    "pytest_sessionfinish",
    "pytest_sessionstart",
    "pytest_terminal_summary",
    "status",
]

ALLOW_DIRTY = "MPEG4FA_ALLOW_DIRTY"

_START = pytest.StashKey[tuple[Path, dict[str, str]]]()
_CHANGED = pytest.StashKey[list[tuple[str, str]]]()


def status(root: Path) -> dict[str, str] | None:
    """path (relative to the checkout's top) -> its two-letter porcelain status; None outside a git checkout."""
    if shutil.which("git") is None:
        return None
    try:
        run = subprocess.run(
            ["git", "status", "--porcelain=v1", "-z", "--untracked-files=all", "--no-renames"],
            cwd=root,
            capture_output=True,
            check=False,
            timeout=60,
        )
    except (OSError, subprocess.TimeoutExpired):
        return None
    if run.returncode != 0:
        return None
    found: dict[str, str] = {}
    for entry in run.stdout.decode("utf-8", "surrogateescape").split("\0"):
        if entry:
            found[entry[3:]] = entry[:2]
    return found


def _top(path: Path) -> Path | None:
    try:
        run = subprocess.run(
            ["git", "rev-parse", "--show-toplevel"], cwd=path, capture_output=True, text=True, check=False, timeout=60
        )
    except (OSError, subprocess.TimeoutExpired):
        return None
    return Path(run.stdout.strip()) if run.returncode == 0 and run.stdout.strip() else None


def changed_paths(before: dict[str, str], after: dict[str, str]) -> list[tuple[str, str]]:
    """(status, path) of the paths of ``after`` that were clean in ``before``: new untracked files, files
    newly changed or deleted."""
    return sorted((code, path) for path, code in after.items() if path not in before)


def _active(config: pytest.Config) -> bool:
    return not hasattr(config, "workerinput") and os.environ.get(ALLOW_DIRTY) != "1"


def pytest_sessionstart(session: pytest.Session) -> None:
    config = session.config
    if not _active(config) or shutil.which("git") is None:
        return
    top = _top(config.rootpath)
    if top is None:
        return
    before = status(top)
    if before is not None:
        config.stash[_START] = (top, before)


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    config = session.config
    start = config.stash.get(_START, None)
    if start is None:
        return
    top, before = start
    after = status(top)
    if after is None:
        return
    changed = changed_paths(before, after)
    if changed:
        config.stash[_CHANGED] = changed
        if session.exitstatus == pytest.ExitCode.OK:
            session.exitstatus = pytest.ExitCode.TESTS_FAILED


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter, exitstatus: int, config: pytest.Config) -> None:
    changed = config.stash.get(_CHANGED, None)
    if not changed:
        return
    top, _ = config.stash[_START]
    terminalreporter.section("the tests changed the working tree", sep="=", red=True, bold=True)
    terminalreporter.write_line(
        f"These paths under {top} were clean when the session started and are new or changed now "
        f"(tests must write into tmp_path; {ALLOW_DIRTY}=1 switches this check off):",
        red=True,
    )
    for code, path in changed:
        terminalreporter.write_line(f"    {code} {path}", red=True)
