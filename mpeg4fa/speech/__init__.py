"""Speech: espeak-ng as the embedded TTS, with its second output interface (phonemes, words, bookmarks).

``synthesize(script)`` gives a :class:`Synthesis`: the :class:`~mpeg4fa.timing.Timeline` and the audio
(16-bit mono PCM) on one sample clock.  The engine runs in worker processes (``worker.py``); nothing in
this package loads the library into the calling process.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_exports

if TYPE_CHECKING:
    from .engine import (
        DEFAULT_PITCH,
        DEFAULT_RATE,
        DEFAULT_TIMEOUT_S,
        DEFAULT_VOICE,
        ENGINE_NAME,
        MAX_WORKERS,
        PITCH_RANGE,
        RATE_RANGE,
        EngineInfo,
        Progress,
        Synthesis,
        VoiceInfo,
        engine_info,
        list_voices,
        synthesize,
    )
    from .ssml import build_document, escape_text
    from .wav import samples_to_ms, wav_bytes

__all__ = [
    "DEFAULT_PITCH",
    "DEFAULT_RATE",
    "DEFAULT_TIMEOUT_S",
    "DEFAULT_VOICE",
    "ENGINE_NAME",
    "MAX_WORKERS",
    "PITCH_RANGE",
    "RATE_RANGE",
    "EngineInfo",
    "Progress",
    "Synthesis",
    "VoiceInfo",
    "build_document",
    "engine_info",
    "escape_text",
    "list_voices",
    "samples_to_ms",
    "synthesize",
    "wav_bytes",
]

# name -> the module it is re-exported from, imported on first use
__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "DEFAULT_PITCH": ".engine",
        "DEFAULT_RATE": ".engine",
        "DEFAULT_TIMEOUT_S": ".engine",
        "DEFAULT_VOICE": ".engine",
        "ENGINE_NAME": ".engine",
        "MAX_WORKERS": ".engine",
        "PITCH_RANGE": ".engine",
        "RATE_RANGE": ".engine",
        "EngineInfo": ".engine",
        "Progress": ".engine",
        "Synthesis": ".engine",
        "VoiceInfo": ".engine",
        "engine_info": ".engine",
        "list_voices": ".engine",
        "synthesize": ".engine",
        "build_document": ".ssml",
        "escape_text": ".ssml",
        "samples_to_ms": ".wav",
        "wav_bytes": ".wav",
    },
)
