"""Loading the cited CSV tables of ``interop/data``.

Each file's first line is a ``#`` comment citing its source (the practice of ``face/data``).  Only that
first line is skipped: in the phone-set tables ``#`` is also a phone name.
"""

from __future__ import annotations

import csv
from importlib import resources

__all__ = ["citation", "rows"]


def _text(name: str) -> str:
    return resources.files("mpeg4fa.interop").joinpath("data").joinpath(name).read_text(encoding="utf-8")


def citation(name: str) -> str:
    """The source line of a data file, without its ``#``."""
    first = _text(name).split("\n", 1)[0]
    return first.removeprefix("#").strip()


def rows(name: str) -> list[dict[str, str]]:
    lines = _text(name).splitlines()
    if not lines or not lines[0].startswith("#"):
        raise RuntimeError(f"interop/data/{name} must start with a '#' line citing its source")
    return list(csv.DictReader(lines[1:]))
