"""16-bit mono PCM as WAV: the canonical 44-byte header (RIFF, ``fmt `` PCM, ``data``), no timestamps, so
the bytes are stable; the same bytes as the standard library's ``wave`` module writes (tested).

Audio can be written piece by piece (:func:`write_wav`): a segment is PCM or a number of silent samples,
made 64 KiB at a time, so an hour of pauses costs no hour of samples in memory.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Sequence
from typing import BinaryIO

from ..errors import InputError, UsageError

__all__ = [
    "MAX_WAV_DATA_BYTES",
    "Segment",
    "check_wav",
    "samples_to_ms",
    "segment_samples",
    "streaming_wav_header",
    "wav_bytes",
    "wav_header",
    "write_wav",
]

Segment = bytes | int
"""Audio: 16-bit mono little-endian PCM, or (an int) that many samples of digital silence."""

MAX_WAV_DATA_BYTES = 0xFFFFFFFF - 36
"""The RIFF size field is 32 bits: about 27 hours of 22050 Hz 16-bit mono."""

_ZEROS = bytes(1 << 16)


def samples_to_ms(samples: int, sample_rate: int) -> int:
    """Sample position to ms, rounded down (exact integer arithmetic).

    Rounding down everywhere keeps every time at or before the end of the audio, and makes the last
    phoneme end exactly at the WAV's duration to the millisecond (``frames * 1000 // rate``).
    """
    return samples * 1000 // sample_rate


def segment_samples(segments: Iterable[Segment]) -> int:
    """How many samples ``segments`` hold."""
    return sum(len(s) // 2 if isinstance(s, bytes) else s for s in segments)


def wav_header(samples: int, sample_rate: int) -> bytes:
    """The 44-byte header of a WAV of ``samples`` 16-bit mono samples at ``sample_rate`` Hz."""
    if sample_rate <= 0:
        raise UsageError(f"sample rate must be positive, found {sample_rate}")
    data = 2 * samples
    if not 0 <= data <= MAX_WAV_DATA_BYTES:
        raise UsageError(f"{samples} samples do not fit in a WAV file (at most {MAX_WAV_DATA_BYTES // 2})")
    return struct.pack(
        "<4sI4s4sIHHIIHH4sI", b"RIFF", 36 + data, b"WAVE", b"fmt ", 16, 1, 1, sample_rate, 2 * sample_rate, 2, 16,
        b"data", data,
    )  # fmt: skip


def streaming_wav_header(sample_rate: int) -> bytes:
    """A WAV header for audio whose length is not known yet (a pipe's): the sizes say 0xFFFFFFFF, as
    streaming writers do; a seekable file gets :func:`wav_header` written over it at the end."""
    header = bytearray(wav_header(0, sample_rate))
    header[4:8] = header[40:44] = b"\xff\xff\xff\xff"
    return bytes(header)


def write_wav(f: BinaryIO, segments: Sequence[Segment], sample_rate: int) -> None:
    """Write a WAV of ``segments`` to ``f``, one segment (or 64 KiB of silence) at a time."""
    for s in segments:
        if isinstance(s, bytes) and len(s) % 2:
            raise UsageError(f"16-bit PCM needs an even number of bytes, found {len(s)}")
    f.write(wav_header(segment_samples(segments), sample_rate))
    for s in segments:
        if isinstance(s, bytes):
            f.write(s)
            continue
        left = 2 * s
        while left > 0:
            piece = min(left, len(_ZEROS))
            f.write(_ZEROS if piece == len(_ZEROS) else _ZEROS[:piece])
            left -= piece


def wav_bytes(pcm: bytes, sample_rate: int) -> bytes:
    """A WAV file of 16-bit mono little-endian ``pcm``."""
    if len(pcm) % 2:
        raise UsageError(f"16-bit PCM needs an even number of bytes, found {len(pcm)}")
    return wav_header(len(pcm) // 2, sample_rate) + pcm


def check_wav(data: bytes, source: str) -> None:
    """That ``data`` is a WAV file (RIFF ``WAVE`` with a ``fmt `` and a ``data`` chunk), before any work is
    done with it (``render --audio``: ffmpeg would otherwise fail at the end, naming a temporary file).

    Raises:
        InputError: naming ``source``, at the byte where the file stops being a WAV file.
    """
    if len(data) < 12 or data[:4] != b"RIFF" or data[8:12] != b"WAVE":
        raise InputError("not a WAV file: expected 'RIFF' and 'WAVE' in its first 12 bytes", source=source, bit=0)
    pos, found = 12, set[bytes]()
    while pos + 8 <= len(data) and not {b"fmt ", b"data"} <= found:
        kind, size = data[pos : pos + 4], struct.unpack_from("<I", data, pos + 4)[0]
        if kind == b"fmt " and size < 16:
            raise InputError(f"a 'fmt ' chunk of {size} bytes: at least 16 expected", source=source, bit=8 * pos)
        found.add(kind)
        pos += 8 + size + (size & 1)  # chunks are padded to an even size
    for kind in (b"fmt ", b"data"):
        if kind not in found:
            raise InputError(f"not a WAV file: no {kind.decode()!r} chunk", source=source, bit=8 * min(pos, len(data)))
