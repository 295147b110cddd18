"""Shared helpers for the speech tests: they run the real espeak-ng (no mocks)."""

from __future__ import annotations

import os
import time
from collections.abc import Callable

import pytest

from tests.cli_run import server_pids


def _processes() -> dict[int, tuple[int, int, str]]:
    """pid -> (parent pid, process group, state) of every live process, read from /proc."""
    found: dict[int, tuple[int, int, str]] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", "rb") as f:
                stat = f.read().decode("utf-8", "replace")
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()  # after "pid (comm) "
        found[int(entry)] = (int(fields[1]), int(fields[2]), fields[0])
    return found


@pytest.fixture
def leftover_processes() -> Callable[[set[int]], list[int]]:
    """A function: the live (non-zombie) children of this process, or members of the given process groups.

    It waits up to 3 s for killed processes to disappear before answering.
    """

    def check(groups: set[int]) -> list[int]:
        me = os.getpid()
        ours = server_pids()  # tests/cli_run.py's fork server, a child of this process between tests
        deadline = time.monotonic() + 3
        while True:
            left = [
                pid
                for pid, (ppid, pgid, state) in _processes().items()
                if state != "Z" and pid != me and pid not in ours and (ppid == me or pgid in groups)
            ]
            if not left or time.monotonic() > deadline:
                return left
            time.sleep(0.05)

    return check
