"""Every syntax element of a ``.ttsi`` file with its absolute bit offset, like a bitstream analyser."""

from __future__ import annotations

from ...bits.syntax_io import ElementSink, ElementWindow, SyntaxElement
from .rawfile import HEADER_SIZE, RECORD_HEADER, read_ttsi_file
from .syntax import read_audio_specific_config, read_tts_sentence

__all__ = ["RECONSTRUCTED", "inspect_ttsi", "marked"]

RECONSTRUCTED = 'reconstructed syntax: UNVERIFIED, spec_notes.md "TTSI"'
"""The note on the elements after F0_Contour_Enable: the layout of the prosody, video and lip-shape blocks."""
_BLOCKS = {"prosody", "video", "lip_shape"}
_VERIFIED = {"Dur_Enable", "F0_Contour_Enable"}  # the prosody block's first two elements are verified


def marked(e: SyntaxElement) -> SyntaxElement:
    """``e`` with the :data:`RECONSTRUCTED` note when it belongs to a reconstructed block."""
    if e.note or e.name in _VERIFIED or not _BLOCKS.intersection(e.path.split(" -> ")):
        return e
    return e._replace(note=RECONSTRUCTED)


def _shift(elements: list[SyntaxElement], byte_offset: int, prefix: str) -> list[SyntaxElement]:
    return [marked(e.under(prefix, 8 * byte_offset)) for e in elements]


def inspect_ttsi(data: bytes, source: str = "<ttsi>", window: ElementWindow | None = None) -> list[SyntaxElement]:
    """The elements of the file in order: framing, AudioSpecificConfig, then each TTS_Sentence; with a
    ``window``, those it keeps (it counts the others).

    Raises:
        InputError: as :func:`read_ttsi_file` and the syntax readers.
    """
    raw = read_ttsi_file(data, source)
    out = window if window is not None else ElementWindow()
    _add(
        out,
        [
            SyntaxElement(0, 32, "ttsi_file", "magic", "TTSI"),
            SyntaxElement(32, 8, "ttsi_file", "version", 1),
            SyntaxElement(40, 16, "ttsi_file", "config_length", len(raw.config)),
        ],
    )
    trace: list[SyntaxElement] = []  # one structure's elements: bounded by its syntax (text is one element)
    asc = read_audio_specific_config(raw.config, source, trace)
    _add(out, _shift(trace, HEADER_SIZE, "ttsi_file"))
    for k, (au, offset) in enumerate(zip(raw.access_units, raw.au_offsets)):
        record = offset - RECORD_HEADER
        prefix = f"access_unit[{k}]"
        _add(
            out,
            [
                SyntaxElement(8 * record, 32, prefix, "payload_length", len(au.payload)),
                SyntaxElement(8 * record + 32, 32, prefix, "start_ms", au.start_ms),
                SyntaxElement(8 * record + 64, 32, prefix, "duration_ms", au.duration_ms),
            ],
        )
        trace = []
        read_tts_sentence(au.payload, asc.tts_sequence, f"{source} {prefix}", trace)
        _add(out, _shift(trace, offset, prefix))
    return out.elements


def _add(sink: ElementSink, elements: list[SyntaxElement]) -> None:
    for e in elements:
        sink.append(e)
