"""Progress of long jobs on stderr: "unit k/n", rewritten in place on a terminal, else about every tenth."""

from __future__ import annotations

from typing import TextIO

__all__ = ["CountProgress"]


class CountProgress:
    unit = "item"

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.tty = stream.isatty()
        self.shown = 0

    def __call__(self, done: int, total: int) -> None:
        if self.tty:
            self.stream.write(f"\r{self.unit} {done}/{total}" + ("\n" if done == total else ""))
        elif done == total or done * 10 // total > self.shown * 10 // total:
            self.stream.write(f"{self.unit} {done}/{total}\n")
            self.shown = done
        self.stream.flush()
