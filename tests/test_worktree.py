"""The working-tree check of ``tests/worktree.py`` fails a session that leaves files in the checkout.

Each case runs pytest in a subprocess on a made-up git repository in tmp_path, with the hooks as its
conftest: a test that writes into the checkout fails the session (also under pytest-xdist), a clean one
passes, files that were already untracked or modified at the start are not reported, and
MPEG4FA_ALLOW_DIRTY=1 switches the check off.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.worktree import ALLOW_DIRTY, changed_paths

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.skipif(shutil.which("git") is None, reason="git missing")

TEST = """\
import os
from pathlib import Path

HERE = Path(__file__).parent


def test_maybe_writes_into_the_checkout():
    if os.environ.get("WRITE_INTO_CHECKOUT") == "1":
        (HERE / "left_behind.txt").write_text("new")
        (HERE / "tracked.txt").write_text("changed")
        (HERE / "edited.txt").write_text("changed again")  # already modified at the start
        (HERE / "untracked.txt").write_text("changed")  # already untracked at the start
"""


def _git(repo: Path, *args: str) -> None:
    subprocess.run(
        ["git", "-c", "user.name=t", "-c", "user.email=t@example.org", *args],
        cwd=repo,
        check=True,
        capture_output=True,
    )


@pytest.fixture
def repo(tmp_path: Path) -> Path:
    repo = tmp_path / "repo"
    repo.mkdir()
    (repo / "conftest.py").write_text(
        "from tests.worktree import pytest_sessionfinish, pytest_sessionstart, pytest_terminal_summary\n"
    )
    (repo / "test_it.py").write_text(TEST)
    (repo / ".gitignore").write_text("__pycache__/\n.pytest_cache/\n")
    for name in ("tracked.txt", "edited.txt"):
        (repo / name).write_text("committed")
    _git(repo, "init", "-q")
    _git(repo, "add", ".")
    _git(repo, "commit", "-q", "-m", "start")
    (repo / "edited.txt").write_text("edited before the session")
    (repo / "untracked.txt").write_text("there before the session")
    return repo


def _pytest(repo: Path, *args: str, write: bool, allow: bool = False) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTEST_", "MPEG4FA_"))}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    env["WRITE_INTO_CHECKOUT"] = "1" if write else "0"
    env["PYTEST_DISABLE_PLUGIN_AUTOLOAD"] = "1"  # no hypothesis etc. to import: xdist is asked for by -p
    if allow:
        env[ALLOW_DIRTY] = "1"
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *args],
        cwd=repo,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def test_a_session_that_writes_into_the_checkout_fails_and_names_the_paths(repo: Path) -> None:
    run = _pytest(repo, "-p", "xdist.plugin", "-n", "2", write=True)  # under xdist: the controller checks, once
    assert run.returncode == 1, run.stdout + run.stderr
    assert "1 passed" in run.stdout  # the test itself passed: the session failed
    assert run.stdout.count("the tests changed the working tree") == 1, run.stdout
    reported = [line.strip() for line in run.stdout.splitlines() if line.startswith("    ")]
    assert reported == ["M tracked.txt", "?? left_behind.txt"], run.stdout


def test_a_clean_session_passes_and_the_variable_switches_the_check_off(repo: Path) -> None:
    run = _pytest(repo, write=False)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "working tree" not in run.stdout
    run = _pytest(repo, write=True, allow=True)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "working tree" not in run.stdout


def test_only_paths_clean_at_the_start_are_compared() -> None:
    before = {"edited.txt": " M", "untracked.txt": "??"}
    after = {"edited.txt": " M", "untracked.txt": "??", "tracked.txt": " M", "gone.txt": " D", "new.txt": "??"}
    assert changed_paths(before, after) == [(" D", "gone.txt"), (" M", "tracked.txt"), ("??", "new.txt")]
