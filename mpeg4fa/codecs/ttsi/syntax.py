"""TTSI syntax (ISO/IEC 14496-3 subpart 6): AudioSpecificConfig with TTSSpecificConfig, and TTS_Sentence.

Verified (ttsi.md s1.1-1.2): AudioSpecificConfig's audioObjectType (12 = TTSI), samplingFrequencyIndex,
channelConfiguration; TTS_Sequence (Table 6.1); TTS_Sentence up to TTS_Text, then Dur_Enable and
F0_Contour_Enable.  **Everything after that is UNVERIFIED**: the layout of the prosody, video and lip-shape
blocks is the likely one given in the issue from memory of the standard; it lives in
:func:`_tts_sentence_tail` alone so that it can be corrected in one place (spec_notes.md, "TTSI").

Each function is run for reading or writing through :class:`~mpeg4fa.bits.syntax_io.SyntaxIO`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from ...bits import BitReader, BitWriter
from ...bits.syntax_io import ElementSink, SyntaxIO, SyntaxReader, SyntaxWriter, need_bits
from ...errors import InputError, UnsupportedError

__all__ = [
    "MAX_LIP_SHAPES",
    "MAX_PHONEMES",
    "MAX_PHONEME_DURATION",
    "MAX_PHONEME_SYMBOL_BYTES",
    "MAX_SILENCE_DURATION",
    "MAX_TEXT_BYTES",
    "SAMPLING_FREQUENCIES",
    "TTSI_OBJECT_TYPE",
    "AudioSpecificConfig",
    "PhonemeProsody",
    "TtsSentence",
    "TtsSequence",
    "audio_specific_config",
    "read_audio_specific_config",
    "read_tts_sentence",
    "tts_sentence",
    "tts_sequence",
    "write_audio_specific_config",
    "write_tts_sentence",
]

TTSI_OBJECT_TYPE = 12
SAMPLING_FREQUENCIES = (96000, 88200, 64000, 48000, 44100, 32000, 24000, 22050, 16000, 12000, 11025, 8000, 7350)
"""samplingFrequencyIndex 0..12 (14496-3 Table 1.18); 15 = an explicit 24-bit frequency follows."""

MAX_TEXT_BYTES = (1 << 12) - 1  # Length_of_Text, 12 bits
MAX_PHONEMES = (1 << 10) - 1  # Number_of_Phonemes, 10 bits (UNVERIFIED width)
MAX_PHONEME_SYMBOL_BYTES = (1 << 13) - 1  # Phoneme_Symbols_Length, 13 bits (UNVERIFIED width)
MAX_PHONEME_DURATION = (1 << 12) - 1  # Dur_each_Phoneme, 12 bits (UNVERIFIED width)
MAX_SILENCE_DURATION = (1 << 12) - 1  # Silence_Duration, 12 bits
MAX_LIP_SHAPES = (1 << 10) - 1  # Number_of_Lip_Shape, 10 bits (UNVERIFIED width)


@dataclass(frozen=True, slots=True)
class TtsSequence:
    """TTS_Sequence() (Table 6.1; ttsi.md s1.1): the stream's configuration, 30 bits."""

    tts_sequence_id: int = 0
    language_code: int = 0  # 18 bits; see language.py for the packing
    gender_enable: bool = False
    age_enable: bool = False
    speech_rate_enable: bool = False
    prosody_enable: bool = False
    video_enable: bool = False
    lip_shape_enable: bool = False
    trick_mode_enable: bool = False


@dataclass(frozen=True, slots=True)
class AudioSpecificConfig:
    """AudioSpecificConfig() for TTSI (14496-3 s1.6.2.1; ttsi.md s1.1), then byte alignment."""

    tts_sequence: TtsSequence = field(default_factory=TtsSequence)
    audio_object_type: int = TTSI_OBJECT_TYPE
    sampling_frequency_index: int = 7  # 22050 Hz, espeak-ng's rate (its meaning for TTSI is unknown)
    sampling_frequency: int | None = None  # only with index 15
    channel_configuration: int = 1


@dataclass(frozen=True, slots=True)
class PhonemeProsody:
    """Per-phoneme prosody fields (UNVERIFIED layout)."""

    duration: int | None = None  # Dur_each_Phoneme, ms
    f0: tuple[tuple[int, int], ...] = ()  # (F0_Contour_each_Phoneme, F0_Contour_each_Phoneme_Time)
    energy: tuple[int, int, int] | None = None  # Energy_Contour_each_Phoneme x 3


@dataclass(frozen=True, slots=True)
class TtsSentence:
    """TTS_Sentence(): one access unit.  Fields not sent are None / empty."""

    tts_sentence_id: int = 0
    silence: bool = False
    silence_duration: int = 0
    gender: int | None = None
    age: int | None = None
    speech_rate: int | None = None
    text: bytes = b""  # TTS_Text
    # prosody (if Prosody_Enable)
    dur_enable: bool = False
    f0_contour_enable: bool = False
    energy_contour_enable: bool = False
    phoneme_symbols: bytes = b""
    phonemes: tuple[PhonemeProsody, ...] = ()
    # video (if Video_Enable)
    sentence_duration: int | None = None
    position_in_sentence: int | None = None
    offset: int | None = None
    # lip shapes (if Lip_Shape_Enable): (Lip_Shape_in_Sentence, Lip_Shape)
    lip_shapes: tuple[tuple[int, int], ...] = ()


def audio_specific_config(io: SyntaxIO, asc: AudioSpecificConfig) -> AudioSpecificConfig:
    """(14496-3 s1.6.2.1 AudioSpecificConfig(); ttsi.md s1.1) Only the TTSI branch is supported."""
    io.path.append("AudioSpecificConfig")
    aot = io.u("audioObjectType", 5, min(31, asc.audio_object_type))
    if aot == 31:
        aot = 32 + io.u("audioObjectTypeExt", 6, asc.audio_object_type - 32)
    sfi = io.u("samplingFrequencyIndex", 4, asc.sampling_frequency_index)
    freq = io.u("samplingFrequency", 24, asc.sampling_frequency or 0) if sfi == 15 else None
    if sfi in (13, 14):
        raise io.error(f"samplingFrequencyIndex {sfi} is reserved", bit=io.tell() - 4, name="samplingFrequencyIndex")
    ch = io.u("channelConfiguration", 4, asc.channel_configuration)
    if aot != TTSI_OBJECT_TYPE:
        raise io.error(
            f"audioObjectType {aot} is not TTSI ({TTSI_OBJECT_TYPE})",
            bit=0,
            name="audioObjectType",
            cls=UnsupportedError,
        )
    io.path.append("TTSSpecificConfig")
    seq = tts_sequence(io, asc.tts_sequence)
    io.path.pop()
    io.align_zero("byte_alignment")
    io.path.pop()
    return AudioSpecificConfig(seq, aot, sfi, freq, ch)


def tts_sequence(io: SyntaxIO, seq: TtsSequence) -> TtsSequence:
    """(14496-3 Table 6.1 TTS_Sequence(); ttsi.md s1.1) 30 bits."""
    io.path.append("TTS_Sequence")
    out = TtsSequence(
        tts_sequence_id=io.u("TTS_Sequence_ID", 5, seq.tts_sequence_id),
        language_code=io.u("Language_Code", 18, seq.language_code),
        gender_enable=io.flag("Gender_Enable", seq.gender_enable),
        age_enable=io.flag("Age_Enable", seq.age_enable),
        speech_rate_enable=io.flag("Speech_Rate_Enable", seq.speech_rate_enable),
        prosody_enable=io.flag("Prosody_Enable", seq.prosody_enable),
        video_enable=io.flag("Video_Enable", seq.video_enable),
        lip_shape_enable=io.flag("Lip_Shape_Enable", seq.lip_shape_enable),
        trick_mode_enable=io.flag("Trick_Mode_Enable", seq.trick_mode_enable),
    )
    io.path.pop()
    return out


def tts_sentence(io: SyntaxIO, seq: TtsSequence, s: TtsSentence) -> TtsSentence:
    """(14496-3 Table 6.2 TTS_Sentence(); ttsi.md s1.2) One access unit, byte-aligned with zero bits."""
    io.path.append("TTS_Sentence")
    sentence_id = io.u("TTS_Sentence_ID", 10, s.tts_sentence_id)
    silence = io.flag("Silence", s.silence)
    if silence:
        out = TtsSentence(sentence_id, True, io.u("Silence_Duration", 12, s.silence_duration))
    else:
        gender = io.u("Gender", 1, s.gender or 0) if seq.gender_enable else None
        age = io.u("Age", 3, s.age or 0) if seq.age_enable else None
        rate = io.u("Speech_Rate", 4, s.speech_rate or 0) if (not seq.video_enable and seq.speech_rate_enable) else None
        length = io.u("Length_of_Text", 12, len(s.text))
        need_bits(io, length, 8, "Length_of_Text")
        text = io.bytes_("TTS_Text", length, s.text)
        out = _tts_sentence_tail(io, seq, s, TtsSentence(sentence_id, False, 0, gender, age, rate, text))
    io.align_zero("byte_alignment")
    io.path.pop()
    return out


def _tts_sentence_tail(io: SyntaxIO, seq: TtsSequence, s: TtsSentence, head: TtsSentence) -> TtsSentence:
    """The prosody, video and lip-shape blocks: **UNVERIFIED layout** (the issue's reconstruction)."""
    out = head
    if seq.prosody_enable:
        io.path.append("prosody")
        dur = io.flag("Dur_Enable", s.dur_enable)
        f0 = io.flag("F0_Contour_Enable", s.f0_contour_enable)
        energy = io.flag("Energy_Contour_Enable", s.energy_contour_enable)
        count = io.u("Number_of_Phonemes", 10, len(s.phonemes))
        symbols_length = io.u("Phoneme_Symbols_Length", 13, len(s.phoneme_symbols))
        need_bits(io, symbols_length, 8, "Phoneme_Symbols_Length")
        symbols = io.bytes_("Phoneme_Symbols", symbols_length, s.phoneme_symbols)
        need_bits(io, count, 12 * dur + 5 * f0 + 24 * energy, "Number_of_Phonemes")
        phonemes = []
        for k in range(count):
            given = s.phonemes[k] if io.writing else PhonemeProsody()
            io.path.append(f"phoneme[{k}]")
            duration = io.u("Dur_each_Phoneme", 12, given.duration or 0) if dur else None
            contour: list[tuple[int, int]] = []
            if f0:
                num = io.u("Num_F0", 5, len(given.f0))
                for j in range(num):
                    point = given.f0[j] if io.writing else (0, 0)
                    contour.append(
                        (
                            io.u("F0_Contour_each_Phoneme", 8, point[0]),
                            io.u("F0_Contour_each_Phoneme_Time", 12, point[1]),
                        )
                    )
            levels = None
            if energy:
                e = given.energy or (0, 0, 0)
                levels = (
                    io.u("Energy_Contour_each_Phoneme", 8, e[0]),
                    io.u("Energy_Contour_each_Phoneme", 8, e[1]),
                    io.u("Energy_Contour_each_Phoneme", 8, e[2]),
                )
            io.path.pop()
            phonemes.append(PhonemeProsody(duration, tuple(contour), levels))
        io.path.pop()
        out = replace(
            out,
            dur_enable=dur,
            f0_contour_enable=f0,
            energy_contour_enable=energy,
            phoneme_symbols=symbols,
            phonemes=tuple(phonemes),
        )
    if seq.video_enable:
        io.path.append("video")
        out = replace(
            out,
            sentence_duration=io.u("Sentence_Duration", 16, s.sentence_duration or 0),
            position_in_sentence=io.u("Position_in_Sentence", 16, s.position_in_sentence or 0),
            offset=io.u("Offset", 10, s.offset or 0),
        )
        io.path.pop()
    if seq.lip_shape_enable:
        io.path.append("lip_shape")
        count = io.u("Number_of_Lip_Shape", 10, len(s.lip_shapes))
        need_bits(io, count, 24, "Number_of_Lip_Shape")
        shapes = []
        for k in range(count):
            given_shape = s.lip_shapes[k] if io.writing else (0, 0)
            shapes.append((io.u("Lip_Shape_in_Sentence", 16, given_shape[0]), io.u("Lip_Shape", 8, given_shape[1])))
        io.path.pop()
        out = replace(out, lip_shapes=tuple(shapes))
    return out


def write_audio_specific_config(asc: AudioSpecificConfig) -> bytes:
    w = BitWriter()
    audio_specific_config(SyntaxWriter(w), asc)
    return w.getvalue()


def read_audio_specific_config(
    data: bytes, source: str = "<ttsi config>", trace: ElementSink | None = None
) -> AudioSpecificConfig:
    """Parse the decoder configuration.

    Raises:
        InputError: truncated or malformed; UnsupportedError for an audioObjectType other than TTSI.
    """
    reader = SyntaxReader(BitReader(data, source), trace)
    asc = audio_specific_config(reader, AudioSpecificConfig())
    if reader.bits.remaining():
        raise InputError(
            f"{reader.bits.remaining() // 8} byte(s) after the AudioSpecificConfig",
            source=source,
            bit=reader.tell(),
            path=["AudioSpecificConfig"],
        )
    return asc


def write_tts_sentence(seq: TtsSequence, sentence: TtsSentence) -> bytes:
    w = BitWriter()
    tts_sentence(SyntaxWriter(w), seq, sentence)
    return w.getvalue()


def read_tts_sentence(
    data: bytes, seq: TtsSequence, source: str = "<ttsi>", trace: ElementSink | None = None
) -> TtsSentence:
    """Parse one access unit.

    Raises:
        InputError: truncated, malformed, or followed by extra bytes.
    """
    reader = SyntaxReader(BitReader(data, source), trace)
    sentence = tts_sentence(reader, seq, TtsSentence())
    if reader.bits.remaining():
        raise InputError(
            f"{reader.bits.remaining() // 8} byte(s) after the TTS_Sentence",
            source=source,
            bit=reader.tell(),
            path=["TTS_Sentence"],
        )
    return sentence
