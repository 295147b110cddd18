"""The TTSI elementary stream (ISO/IEC 14496-3 subpart 6) with the paper's bookmarks in TTS_Text."""

from .decoder import PROSODY_ENGINE, DecodedTtsi, TtsiDecoder, decode_ttsi
from .encoder import (
    TtsiAccessUnit,
    TtsiOptions,
    TtsiStream,
    encode_ttsi,
    encode_ttsi_sentence,
    speech_rate_code,
    speech_rate_wpm,
    ttsi_config,
)
from .language import language_of_voice, pack_language, unpack_language, voice_of_language
from .syntax import AudioSpecificConfig, TtsSentence, TtsSequence

__all__ = [
    "PROSODY_ENGINE",
    "AudioSpecificConfig",
    "DecodedTtsi",
    "TtsSentence",
    "TtsSequence",
    "TtsiAccessUnit",
    "TtsiDecoder",
    "TtsiOptions",
    "TtsiStream",
    "decode_ttsi",
    "encode_ttsi",
    "encode_ttsi_sentence",
    "language_of_voice",
    "pack_language",
    "speech_rate_code",
    "speech_rate_wpm",
    "ttsi_config",
    "unpack_language",
    "voice_of_language",
]
