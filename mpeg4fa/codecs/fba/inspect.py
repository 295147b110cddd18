"""A bitstream analyser view of an FBA stream: every syntax element with its bit offset, name and value.

Arithmetic-coded symbols are listed with the offset where their code starts (their bits are shared with
their neighbours, so they have no length) and their decoded level.  The listing stops at the first error,
which is reported with its offset and syntax path: inspection is lenient where decoding is strict.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from typing import Any

from ...errors import InputError
from .constants import FACE_ANIMATION_PROFILES
from .decoder import DecodeResult, decode
from .syntax import SyntaxElement
from .temporal import fps_from_fields

__all__ = ["Inspection", "elements_to_json", "format_elements", "inspect"]

_PLANE = re.compile(r"fba_object_plane\[(\d+)\]")


@dataclass(frozen=True)
class Inspection:
    elements: tuple[SyntaxElement, ...]
    result: DecodeResult | None
    error: InputError | None


def inspect(data: bytes, source: str = "<bytes>", *, resync: bool = False) -> Inspection:
    """Decode ``data`` recording every element; never raises for bad data (the error is returned)."""
    trace: list[SyntaxElement] = []
    try:
        result = decode(data, source=source, trace=trace, resync=resync, unsent="drop")
    except InputError as e:
        return Inspection(tuple(trace), None, e)
    return Inspection(tuple(trace), result, None)


def _value_text(element: SyntaxElement) -> str:
    value = element.value
    if isinstance(value, int) and (
        element.name.endswith("start_code") or element.name.endswith("end_code") or element.name == "start_code"
    ):
        return f"0x{value:08X}"
    if isinstance(value, int) and element.name == "stuffing" and element.nbits:
        return f"{value:0{element.nbits}b}"
    if element.name == "profile_and_level_indication" and isinstance(value, int):
        return f"0x{value:02X}"
    return str(value)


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


def format_elements(inspection: Inspection, offset: int = 0) -> str:
    """The listing as text, from the element that holds bit ``offset`` on."""
    elements = inspection.elements
    notes = _notes(elements)
    frames = _frames(inspection)
    lines = [f"{'bit':>9} {'byte.bit':>10} {'len':>4}  element = value"]
    current = None
    for element, note in zip(elements, notes):
        end = element.bit + (element.nbits or 1)
        if end <= offset:
            continue
        if element.path != current:
            current = element.path
            header = element.path or "(stream)"
            match = _PLANE.search(element.path)
            if match and int(match.group(1)) in frames:
                header += f"    [frame {frames[int(match.group(1))]}]"
            lines.append(header)
        size = "-" if element.nbits is None else str(element.nbits)
        where = f"{element.bit:>9} {element.bit // 8:>8}.{element.bit % 8} {size:>4}"
        text = f"{where}  {element.name} = {_value_text(element)}"
        if note:
            text += f"    ({note})"
        lines.append(text)
    lines.append(_summary(inspection))
    return "\n".join(lines) + "\n"


def _summary(inspection: Inspection) -> str:
    if inspection.error is not None:
        return f"error: {inspection.error}"
    result = inspection.result
    assert result is not None
    params = result.params
    intra = sum(p.is_intra for p in result.planes)
    text = (
        f"ok: {len(result.planes)} plane(s) ({intra} I), {params.num_frames} frame(s) at {params.fps} fps, "
        f"header {params.header}"
    )
    for warning in result.warnings:
        text += f"\nwarning: {warning}"
    return text


def elements_to_json(inspection: Inspection, offset: int = 0) -> str:
    """The listing as JSON: ``{"elements": [...], "error": ..., "summary": ...}``."""
    notes = _notes(inspection.elements)
    frames = _frames(inspection)
    rows: list[dict[str, Any]] = []
    for element, note in zip(inspection.elements, notes):
        if element.bit + (element.nbits or 1) <= offset:
            continue
        match = _PLANE.search(element.path)
        rows.append(
            {
                "bit": element.bit,
                "byte": element.bit // 8,
                "nbits": element.nbits,
                "path": element.path,
                "name": element.name,
                "value": element.value,
                "text": _value_text(element),
                "note": note,
                "frame": frames.get(int(match.group(1))) if match else None,
            }
        )
    doc: dict[str, Any] = {"elements": rows}
    if inspection.error is not None:
        e = inspection.error
        doc["error"] = {"message": e.message, "bit": e.bit, "path": list(e.path), "type": type(e).__name__}
    if inspection.result is not None:
        p = inspection.result.params
        doc["summary"] = {
            "planes": p.num_planes,
            "frames": p.num_frames,
            "fps": str(p.fps),
            "frame_types": p.frame_types(),
            "warnings": list(inspection.result.warnings),
        }
    return json.dumps(doc, indent=1) + "\n"
