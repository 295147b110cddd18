"""Elementary-stream codecs, and how to tell which one a file needs.

Each kind of stream has a short name (``"fba"`` for the raw FBA face animation stream, ``"ttsi"`` for the
raw TTSI text stream).  The CLI picks the
kind of an output from its extension and that of an input from its first bytes, then dispatches to the
codec; adding a kind means adding it here and to the commands' dispatch tables.
"""

from __future__ import annotations

import os

__all__ = ["EXTENSIONS", "kind_for_path", "sniff"]

EXTENSIONS: dict[str, str] = {".fba": "fba", ".ttsi": "ttsi"}
"""File extension -> stream kind."""

_FBA_FIRST_CODES = (b"\x00\x00\x01\xb0", b"\x00\x00\x01\xb5", b"\x00\x00\x01\xba")


def kind_for_path(path: str | os.PathLike[str]) -> str | None:
    """The stream kind that the extension of ``path`` names, if any."""
    return EXTENSIONS.get(os.path.splitext(str(path))[1].lower())


def sniff(data: bytes) -> str | None:
    """The stream kind of ``data`` from its first bytes, if recognised.

    An FBA stream starts with a visual object sequence, visual object or fba_object start code; a raw
    TTSI file with its magic ``TTSI`` (codecs/ttsi/rawfile.py).
    """
    if data[:4] in _FBA_FIRST_CODES:
        return "fba"
    if data[:4] == b"TTSI":
        return "ttsi"
    return None
