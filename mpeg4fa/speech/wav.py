"""16-bit mono PCM as WAV, with the standard library's ``wave`` module (no timestamps: byte-stable)."""

from __future__ import annotations

import io
import sys
import wave
from array import array

from ..errors import UsageError

__all__ = ["samples_to_ms", "wav_bytes"]


def samples_to_ms(samples: int, sample_rate: int) -> int:
    """Sample position to ms, rounded down (exact integer arithmetic).

    Rounding down everywhere keeps every time at or before the end of the audio, and makes the last
    phoneme end exactly at the WAV's duration to the millisecond (``frames * 1000 // rate``).
    """
    return samples * 1000 // sample_rate


def wav_bytes(pcm: bytes, sample_rate: int) -> bytes:
    """A WAV file of 16-bit mono little-endian ``pcm``."""
    if len(pcm) % 2:
        raise UsageError(f"16-bit PCM needs an even number of bytes, found {len(pcm)}")
    if sample_rate <= 0:
        raise UsageError(f"sample rate must be positive, found {sample_rate}")
    if sys.byteorder == "big":  # wave swaps native-order frames to little-endian; give it native order
        samples = array("h", pcm)
        samples.byteswap()
        pcm = samples.tobytes()
    out = io.BytesIO()
    with wave.open(out, "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(sample_rate)
        w.writeframes(pcm)
    return out.getvalue()
