"""A bitstream analyser view of an FBA stream: every syntax element with its bit offset, name and value.

Arithmetic-coded symbols are listed with the offset where their code starts (their bits are shared with
their neighbours, so they have no length) and their decoded level.  The listing stops at the first error,
which is reported with its offset and syntax path: inspection is lenient where decoding is strict.  The
elements are recorded through an :class:`~mpeg4fa.bits.syntax_io.ElementWindow`, so that what is kept is
bounded by the window, not by the stream.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from ...bits.listing import Listing, Row
from ...bits.syntax_io import ElementWindow
from ...errors import InputError
from .constants import FACE_ANIMATION_PROFILES
from .decoder import DecodeResult, decode
from .syntax import SyntaxElement
from .temporal import fps_from_fields

__all__ = ["Inspection", "fba_rows", "fba_summary", "inspect", "listing"]

_PLANE = re.compile(r"fba_object_plane\[(\d+)\]")


@dataclass(frozen=True)
class Inspection:
    elements: tuple[SyntaxElement, ...]
    result: DecodeResult | None
    error: InputError | None
    window: ElementWindow = field(default_factory=ElementWindow)  # how many elements were left out


def inspect(
    data: bytes,
    source: str = "<bytes>",
    *,
    resync: bool = False,
    first_bit: int = 0,
    limit: int | None = None,
) -> Inspection:
    """Decode ``data`` recording its elements (those ending after ``first_bit``, at most ``limit``; the
    others are counted); never raises for bad data (the error is returned)."""
    window = ElementWindow(first_bit, limit)
    try:
        result = decode(data, source=source, trace=window, resync=resync, unsent="drop")
    except InputError as e:
        return Inspection(tuple(window.elements), None, e, window)
    return Inspection(tuple(window.elements), result, None, window)


def _notes(elements: tuple[SyntaxElement, ...]) -> list[str]:
    """Derived meanings: profile names, frame rates (from the three fields), I/P of planes."""
    notes = [e.note for e in elements]
    for i, e in enumerate(elements):
        if e.name == "profile_and_level_indication" and isinstance(e.value, int):
            notes[i] = FACE_ANIMATION_PROFILES.get(e.value, "not a face animation profile")
        elif e.name == "frequency_offset" and i >= 2:
            rate, secs = elements[i - 2].value, elements[i - 1].value
            if isinstance(rate, int) and isinstance(secs, int) and isinstance(e.value, int):
                notes[i] = f"frame rate {fps_from_fields(rate, secs, e.value)} fps"
        elif e.name == "is_intra":
            notes[i] = "I plane" if e.value else "P plane"
    return notes


def _frames(inspection: Inspection) -> dict[int, int]:
    if inspection.result is None:
        return {}
    return {p.plane: p.frame for p in inspection.result.planes}


def fba_rows(inspection: Inspection) -> list[Row]:
    """The recorded elements with their derived notes and the frame of their plane."""
    frames = {} if inspection.result is None else {p.plane: p.frame for p in inspection.result.planes}
    rows = []
    for element, note in zip(inspection.elements, _notes(inspection.elements)):
        match = _PLANE.search(element.path)
        rows.append(Row(element, note, frames.get(int(match.group(1))) if match else None))
    return rows


def fba_summary(inspection: Inspection) -> tuple[str, dict[str, object]] | None:
    """The last line of a good stream's listing ("ok: ..."), and the same as JSON; None after an error."""
    result = inspection.result
    if result is None:
        return None
    params = result.params
    intra = sum(p.is_intra for p in result.planes)
    text = (
        f"ok: {len(result.planes)} plane(s) ({intra} I), {params.num_frames} frame(s) at {params.fps} fps, "
        f"header {params.header}"
    )
    text += "".join(f"\nwarning: {w}" for w in result.warnings)
    doc: dict[str, object] = {
        "planes": params.num_planes,
        "frames": params.num_frames,
        "fps": str(params.fps),
        "frame_types": params.frame_types(),
        "warnings": list(result.warnings),
    }
    return text, doc


def listing(inspection: Inspection, source: str) -> Listing:
    """The listing of a raw FAP stream (see :mod:`mpeg4fa.bits.listing`)."""
    summary = fba_summary(inspection)
    return Listing(
        source,
        "raw FAP stream (14496-2 FBA)",
        rows=fba_rows(inspection),
        window=inspection.window,
        error=inspection.error,
        summary=None if summary is None else summary[0],
        summary_json=None if summary is None else summary[1],
    )
