"""The report: the table of target against measured (PASS / MISS), its formatting, progress messages."""

from __future__ import annotations

import json
import statistics
import sys
from typing import Any

from .corpus import REFERENCE
from .measuring import Timing


class Report:
    def __init__(self) -> None:
        self.rows: list[tuple[str, str, str, str]] = []  # (what, target, measured, verdict)
        self.data: dict[str, Any] = {}

    def section(self, title: str) -> None:
        self.rows.append((title, "", "", "#"))

    def line(self, what: str, measured: str, target: str = "", ok: bool | None = None) -> None:
        self.rows.append((what, target, measured, "" if ok is None else ("PASS" if ok else "MISS")))

    def render(self) -> str:
        body = [r for r in self.rows if r[3] != "#"]
        width = max(len(r[0]) for r in body) + 2
        twidth = max(len(r[1]) for r in body) + 2
        mwidth = max(len(r[2]) for r in body if r[3]) + 2  # the width of the lines with a verdict
        out = []
        for what, target, measured, verdict in self.rows:
            if verdict == "#":
                out.append(f"\n{what}")
                out.append(f"  {'':<{width}}{'target':<{twidth}}{'measured':<{mwidth}}")
            else:
                out.append(f"  {what:<{width}}{target:<{twidth}}{measured:<{mwidth}}{verdict}".rstrip())
        return "\n".join(out)


def against_reference(calibration: list[float]) -> str:
    """How fast this machine ran against the run in bench/reference.json (when it has a calibration)."""
    try:
        ref = json.loads(REFERENCE.read_text(encoding="utf-8"))["machine"]["calibration_s"]
    except (OSError, ValueError, KeyError, TypeError):
        return ""
    ratio = statistics.median(ref) / statistics.median(calibration)
    return f"; the reference run's took {statistics.median(ref):.3f} s: this machine ran at {ratio:.0%} of its speed"


def fmt_time(t: Timing, media_s: float | None = None) -> str:
    text = f"{t.median:.3f} s [{min(t.cpu):.3f}-{max(t.cpu):.3f}]"
    if media_s is not None:
        text += f"  {media_s / t.median:,.0f}x"
    return text


def progress(message: str) -> None:
    print(f"bench: {message}", file=sys.stderr, flush=True)
