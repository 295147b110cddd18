"""Timings from other speech engines and lip-sync tools, as mpeg4fa timelines.

Every importer takes the file's text, its name for messages, the script it belongs to (optional: it
pairs marks named ``b0``, ``b1``, ... with the script's bookmarks and checks counts) and
:class:`ImportOptions`, and returns an :class:`ImportResult` (timeline and notes).  Bad input is always an
:class:`~mpeg4fa.errors.InputError` with ``file:line:column`` or a JSON path.

Formats (spec_notes.md, "Interoperability"): ``polly`` (speech marks), ``azure`` (VisemeReceived /
BookmarkReached events), ``mbrola`` (.pho), ``marytts`` (REALISED_DURATIONS), ``festival`` (segment end
times), ``rhubarb`` (TSV or JSON mouth cues).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import replace

from ...errors import UsageError
from ...fileio import display_name, read_input_bytes
from ...script import Script
from ...table.io import decode_text
from ._common import DEFAULT_TAIL_MS, ImportOptions, ImportResult
from .azure import import_azure
from .phones import import_festival, import_marytts, import_mbrola
from .polly import import_polly
from .rhubarb import import_rhubarb

__all__ = [
    "DEFAULT_TAIL_MS",
    "IMPORTERS",
    "IMPORT_FORMATS",
    "ImportOptions",
    "ImportResult",
    "Importer",
    "import_timing",
    "read_timing",
]

Importer = Callable[[str, str, "Script | None", ImportOptions], ImportResult]

IMPORTERS: dict[str, Importer] = {
    "polly": import_polly,
    "azure": import_azure,
    "mbrola": import_mbrola,
    "marytts": import_marytts,
    "festival": import_festival,
    "rhubarb": import_rhubarb,
}
IMPORT_FORMATS: tuple[str, ...] = tuple(IMPORTERS)

_MAX_BYTES = 512 << 20


def import_timing(
    format: str,
    data: bytes | str,
    *,
    source: str = "<input>",
    script: Script | None = None,
    options: ImportOptions | None = None,
) -> ImportResult:
    """Import a foreign timing held in memory (bytes are decoded as UTF-8, a BOM is skipped).

    Raises:
        InputError: malformed input, or input that does not fit ``script``.
        UsageError: unknown format.
    """
    importer = IMPORTERS.get(format)
    if importer is None:
        raise UsageError(f"unknown timing format {format!r} (expected one of {', '.join(IMPORT_FORMATS)})")
    text = decode_text(data, source) if isinstance(data, bytes) else data.removeprefix("\ufeff")
    result = importer(text, source, script, options or ImportOptions())
    # The converter names the file and keeps to its frame budget (a 50-byte file must not ask for 23 hours).
    return replace(result, timeline=replace(result.timeline, source=source, source_bytes=len(data)))


def read_timing(
    path: str | os.PathLike[str],
    format: str,
    *,
    script: Script | None = None,
    options: ImportOptions | None = None,
) -> ImportResult:
    """Import a foreign timing file (``-`` = stdin)."""
    if format not in IMPORTERS:
        raise UsageError(f"unknown timing format {format!r} (expected one of {', '.join(IMPORT_FORMATS)})")
    data = read_input_bytes(path, limit=_MAX_BYTES)
    return import_timing(format, data, source=display_name(path), script=script, options=options)
