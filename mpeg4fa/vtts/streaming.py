"""Streaming decode: a FlexMux stream from a pipe, frames out as the FAP stream's access units arrive.

The FAP path decodes each FBA access unit as soon as the FlexMux reader has it
(:class:`~mpeg4fa.codecs.fba.decoder.IncrementalDecoder`) and writes its frames at once, so memory stays
flat and the first frames appear before the input ends.  A streamed ``.fap`` has 0 as the frame count of
its header (the count is not known when the header is written; every reader of ours notes the difference
and uses the frames that are there).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import BinaryIO, TextIO

from ..codecs.fba.decoder import FrameRun, IncrementalDecoder
from ..errors import InputError, UsageError
from ..systems import AccessUnit, FlexMuxHeader, iter_flexmux
from ..table.fap_table import FapTable
from ..table.fapfile import fap_header_lines, fap_run_lines
from .naming import named

__all__ = ["iter_fap_frames", "stream_fap_path"]


def iter_fap_frames(
    stream: BinaryIO,
    source: str = "<stdin>",
    *,
    unsent: str = "hold",
    lr_copy: bool = False,
    clamp_fap12: bool = True,
) -> Iterator[FapTable]:
    """Chunks of decoded frames (FAP path), one per FBA access unit, as the FlexMux input arrives
    (``unsent``, ``lr_copy``, ``clamp_fap12`` as in :func:`~mpeg4fa.codecs.fba.decode`).

    Raises:
        InputError: a malformed stream, or one without a FAP stream.
    """
    with named(source):
        for run in _fap_runs(stream, source, unsent, lr_copy, clamp_fap12):
            yield run.table()


def _fap_runs(stream: BinaryIO, source: str, unsent: str, lr_copy: bool, clamp_fap12: bool) -> Iterator[FrameRun]:
    decoder: IncrementalDecoder | None = None
    index = 0
    for event in iter_flexmux(stream, source):
        if isinstance(event, FlexMuxHeader):
            kinds = {s.kind: s for s in event.streams}
            if "fba" not in kinds:
                raise InputError("the FlexMux stream has no FAP (FBA) stream", source=source)
            decoder = IncrementalDecoder(
                kinds["fba"].decoder_specific_info,
                unsent=unsent,  # type: ignore[arg-type]
                lr_copy=lr_copy,
                source=f"{source} (FAP stream)",
                clamp_fap12=clamp_fap12,
            )
            continue
        assert isinstance(event, AccessUnit)
        if event.stream != "fba":
            continue
        if decoder is None:
            raise InputError("an access unit before the stream header", source=source)
        yield decoder.push_run(event.payload, index)
        index += 1


def stream_fap_path(
    stream: BinaryIO,
    out: TextIO,
    target: str,
    source: str = "<stdin>",
    name: str | None = None,
    *,
    unsent: str = "hold",
    lr_copy: bool = False,
    clamp_fap12: bool = True,
) -> int:
    """Decode ``stream`` and write a .fap table to ``out`` frame by frame; returns the frame count (the
    options as in :func:`iter_fap_frames`)."""
    if target != "fap":
        raise UsageError("streamed decoding writes .fap text")
    written = 0
    with named(source):
        for run in _fap_runs(stream, source, unsent, lr_copy, clamp_fap12):
            if written == 0 and run.count:
                out.write("\n".join(fap_header_lines(run.fps, 0, name or "mpeg4fa")) + "\n")
            if run.count:
                out.write("\n".join(fap_run_lines(run.mask, run.values, run.count, written)) + "\n")
                out.flush()
            written += run.count
    return written
