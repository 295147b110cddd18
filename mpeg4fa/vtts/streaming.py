"""Streaming decode: a FlexMux stream from a pipe, frames out as the access units arrive.

Along the VTTS path (:func:`stream_vtts_path`) the receiver (:mod:`.receiver`) writes each sentence's
frames, and its speech, as soon as the sentence is complete.

The FAP path decodes each FBA access unit as soon as the FlexMux reader has it
(:class:`~mpeg4fa.codecs.fba.decoder.IncrementalDecoder`) and writes its frames at once, so memory stays
flat and the first frames appear before the input ends.  A streamed ``.fap`` has 0 as the frame count of
its header (the count is not known when the header is written; every reader of ours notes the difference
and uses the frames that are there).
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from fractions import Fraction
from typing import BinaryIO, TextIO

from ..codecs.fba.decoder import FrameRun, IncrementalDecoder
from ..errors import InputError, UsageError
from ..speech.wav import streaming_wav_header, wav_header
from ..systems import AccessUnit, FlexMuxHeader, iter_flexmux
from ..table.fap_table import FapTable
from ..table.fapfile import fap_frame_text, fap_header_lines, fap_run_lines
from .naming import named
from .receiver import Audio, receive

__all__ = ["AUDIO_FORMATS", "AudioSink", "Pacing", "iter_fap_frames", "stream_fap_path", "stream_vtts_path"]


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


AUDIO_FORMATS = ("wav", "s16le")
"""``--audio-format``: a WAV file (its header fixed up at the end when the file is seekable), or raw 16-bit
mono little-endian PCM for pipes."""


class AudioSink:
    """The receiver's speech written as it comes: a WAV that grows, or raw PCM.

    The file is written in place (a player can follow it); a run that fails removes what it wrote to a
    regular file, so no partial output is left.
    """

    def __init__(self, path: str, audio_format: str = "wav") -> None:
        if audio_format not in AUDIO_FORMATS:
            raise UsageError(f"audio format must be one of {', '.join(AUDIO_FORMATS)}, not {audio_format!r}")
        if path == "-":
            raise UsageError("the streamed audio needs a file or a named pipe, not - (stdout has the frames)")
        self.path, self.format = path, audio_format
        try:
            self._f: BinaryIO = open(path, "wb")  # noqa: SIM115 - closed by close()
        except OSError as e:
            raise InputError(f"cannot write the audio: {e.strerror}", source=path) from None
        self._regular = os.path.isfile(path)
        self.samples = 0
        self.sample_rate = 0

    def write(self, audio: Audio) -> None:
        if not self.sample_rate:
            self.sample_rate = audio.sample_rate
            if self.format == "wav":
                self._f.write(streaming_wav_header(audio.sample_rate))
        self._f.write(audio.data())
        self._f.flush()
        self.samples += audio.samples

    def close(self, ok: bool) -> None:
        """Finish the file (``ok``) or remove it (a failed run)."""
        try:
            if ok:
                if self.format == "wav":
                    if not self.sample_rate:  # nothing was spoken: an empty WAV at the engine's rate
                        from ..speech import engine_info

                        self._f.write(wav_header(0, engine_info().sample_rate))
                    elif self._f.seekable():
                        self._f.seek(0)
                        self._f.write(wav_header(self.samples, self.sample_rate))
                self._f.close()
                return
            self._f.close()
        except OSError as e:
            ok = False
            raise InputError(f"cannot write the audio: {e.strerror}", source=self.path) from None
        finally:
            if not ok and self._regular:
                with contextlib.suppress(OSError):
                    os.unlink(self.path)


@dataclass
class Pacing:
    """``--realtime``: each frame is written at its presentation time, the first frame's write being time 0;
    ``late_ms`` gathers how late each write was (the drift the run reports)."""

    fps: Fraction | None = None
    start: float | None = None
    late_ms: list[float] = field(default_factory=list)

    def wait(self, frame: int, fps: Fraction) -> None:
        now = time.monotonic()
        if self.start is None:
            self.start, self.fps = now, fps
        due = self.start + float(frame / fps)
        if due > now:
            time.sleep(due - now)
            now = time.monotonic()
        self.late_ms.append(max(now - due, 0.0) * 1000)

    def report(self) -> str:
        if not self.late_ms:
            return "realtime: no frames"
        late = sorted(self.late_ms)
        median = late[len(late) // 2]
        return (
            f"realtime: {len(late)} frame(s) at {self.fps} fps, late by {median:.1f} ms (median), "
            f"{late[-1]:.1f} ms (most)"
        )


def stream_vtts_path(
    stream: BinaryIO,
    out: TextIO,
    source: str = "<stdin>",
    name: str | None = None,
    *,
    audio: AudioSink | None = None,
    realtime: bool = False,
    notes: list[str] | None = None,
    **options: object,
) -> int:
    """Decode ``stream`` along the VTTS path as it arrives (:class:`~.receiver.VttsReceiver`, ``options``
    its own) and write a .fap table to ``out`` sentence by sentence (the header says 0 frames), the speech
    to ``audio``; ``realtime`` paces the frames to the wall clock.  Returns the frame count; ``notes``
    receives the receiver's notes (and the drift with ``realtime``)."""
    written = 0
    pacing = Pacing() if realtime else None
    ok = False
    receiver_notes: list[str] = []
    try:
        with named(source):
            for event in receive(stream, source, notes=receiver_notes, audio=audio is not None, **options):
                if isinstance(event, Audio):
                    if audio is not None:
                        audio.write(event)
                    continue
                table = event.table
                if not len(table):
                    continue
                if written == 0:
                    out.write("\n".join(fap_header_lines(table.fps, 0, name or "mpeg4fa")) + "\n")
                if pacing is None:
                    out.write(fap_frame_text(table, written) + "\n")
                else:
                    for k in range(len(table)):
                        pacing.wait(written + k, table.fps)
                        out.write(fap_frame_text(table[k : k + 1], written + k) + "\n")
                        out.flush()
                out.flush()
                written += len(table)
        ok = True
    finally:
        if audio is not None:
            audio.close(ok)
    if notes is not None:
        notes += receiver_notes
        if pacing is not None:
            notes.append(pacing.report())
    return written
