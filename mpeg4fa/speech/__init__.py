"""Speech: espeak-ng as the embedded TTS, with its second output interface (phonemes, words, bookmarks).

``synthesize(script)`` gives a :class:`Synthesis`: the :class:`~mpeg4fa.timing.Timeline` and the audio
(16-bit mono PCM) on one sample clock.  The engine runs in worker processes (``worker.py``); nothing in
this package loads the library into the calling process.
"""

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
