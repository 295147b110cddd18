"""The ctypes binding to libespeak-ng: the only module that loads the library.

It uses the standard library only and no relative imports, so the worker process (``worker.py``) can load
it without importing the mpeg4fa package (and numpy); it avoids ``typing`` and ``dataclasses`` at run
time too, to keep the worker's start-up short.  API, event struct and observed behaviour:
ttsi.md section 4.  Call it only in a fresh process: espeak-ng drifts across syntheses in one process and
hangs when initialised again after ``espeak_Terminate`` (ttsi.md 4.2, 4.3).
"""

from __future__ import annotations

import ctypes

TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import Any

    RawEvent = tuple[int, int, int, int, Any]
    """One engine event: (type, sample, text_position, length, value).

    ``sample`` counts from the start of this synthesis; ``text_position`` is 1-based, in characters of
    the input, markup included; ``value`` is the word/sentence number, the mark name or the phoneme name.
    """

__all__ = [
    "EVENT_END",
    "EVENT_MARK",
    "EVENT_MSG_TERMINATED",
    "EVENT_PHONEME",
    "EVENT_PLAY",
    "EVENT_SAMPLERATE",
    "EVENT_SENTENCE",
    "EVENT_WORD",
    "Espeak",
    "EspeakFailure",
    "decode_phoneme_name",
]

# espeak_AUDIO_OUTPUT, espeak_Initialize options and espeak_Synth flags (speak_lib.h, ttsi.md 4.1).
_AUDIO_OUTPUT_SYNCHRONOUS = 2
_INITIALIZE_PHONEME_EVENTS = 0x0001
_INITIALIZE_PHONEME_IPA = 0x0002
_INITIALIZE_DONT_EXIT = 0x8000  # report errors instead of calling exit()
_CHARS_UTF8 = 1
_SSML = 0x10
_POS_CHARACTER = 1
_PARAM_RATE = 1
_PARAM_PITCH = 3

EVENT_LIST_TERMINATED = 0
EVENT_WORD = 1
EVENT_SENTENCE = 2
EVENT_MARK = 3
EVENT_PLAY = 4
EVENT_END = 5
EVENT_MSG_TERMINATED = 6
EVENT_PHONEME = 7
EVENT_SAMPLERATE = 8

_NAME_BYTES = 8  # the event's id.string member


class _EventId(ctypes.Union):
    # PHONEME events carry their name in `string`, which pyttsx3's binding lacks (ttsi.md 4.1).
    _fields_ = [("number", ctypes.c_int), ("name", ctypes.c_char_p), ("string", ctypes.c_char * _NAME_BYTES)]


class _Event(ctypes.Structure):
    _fields_ = [
        ("type", ctypes.c_int),
        ("unique_identifier", ctypes.c_uint),
        ("text_position", ctypes.c_int),
        ("length", ctypes.c_int),
        ("audio_position", ctypes.c_int),
        ("sample", ctypes.c_int),
        ("user_data", ctypes.c_void_p),
        ("id", _EventId),
    ]


class _Voice(ctypes.Structure):
    _fields_ = [
        ("name", ctypes.c_char_p),
        ("languages", ctypes.c_void_p),  # (priority byte, NUL-terminated name)*, then a 0 byte
        ("identifier", ctypes.c_char_p),
        ("gender", ctypes.c_ubyte),
        ("age", ctypes.c_ubyte),
        ("variant", ctypes.c_ubyte),
        ("xx1", ctypes.c_ubyte),
        ("score", ctypes.c_int),
        ("spare", ctypes.c_void_p),
    ]


_SynthCallback = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(ctypes.c_short), ctypes.c_int, ctypes.POINTER(_Event))


class EspeakFailure(Exception):
    """The library refused a call; ``kind`` is "voice" for an unknown voice, else "engine"."""

    def __init__(self, message: str, kind: str = "engine") -> None:
        super().__init__(message)
        self.kind = kind


def decode_phoneme_name(raw: bytes) -> str:
    """The phoneme name in ``id.string``: UTF-8, NUL-terminated unless all 8 bytes are used.

    A name longer than 8 bytes is cut by the engine, possibly inside a character; the incomplete
    character is dropped (ttsi.md 8).
    """
    raw = raw.split(b"\0", 1)[0]
    for cut in range(4):
        try:
            return raw[: len(raw) - cut].decode("utf-8")
        except UnicodeDecodeError:
            continue
    return raw.decode("utf-8", "replace")


class Espeak:
    """One initialised engine in this process (espeak-ng allows one per process)."""

    def __init__(
        self, library_path: str, data_path: str, *, phoneme_events: bool = True, ipa: bool = True, seed: int = 1
    ) -> None:
        try:
            lib = ctypes.CDLL(library_path)
        except OSError as e:
            raise EspeakFailure(f"cannot load {library_path}: {e}") from None
        lib.espeak_Initialize.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_char_p, ctypes.c_int]
        lib.espeak_Initialize.restype = ctypes.c_int
        lib.espeak_Info.argtypes = [ctypes.POINTER(ctypes.c_char_p)]
        lib.espeak_Info.restype = ctypes.c_char_p
        lib.espeak_SetSynthCallback.argtypes = [_SynthCallback]
        lib.espeak_SetSynthCallback.restype = None
        lib.espeak_SetVoiceByName.argtypes = [ctypes.c_char_p]
        lib.espeak_SetVoiceByName.restype = ctypes.c_int
        lib.espeak_SetParameter.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_int]
        lib.espeak_SetParameter.restype = ctypes.c_int
        lib.espeak_Synth.argtypes = [
            ctypes.c_void_p,
            ctypes.c_size_t,
            ctypes.c_uint,
            ctypes.c_int,
            ctypes.c_uint,
            ctypes.c_uint,
            ctypes.c_void_p,
            ctypes.c_void_p,
        ]
        lib.espeak_Synth.restype = ctypes.c_int
        lib.espeak_ListVoices.argtypes = [ctypes.c_void_p]
        lib.espeak_ListVoices.restype = ctypes.POINTER(ctypes.POINTER(_Voice))
        lib.espeak_ng_SetRandSeed.argtypes = [ctypes.c_long]
        lib.espeak_ng_SetRandSeed.restype = ctypes.c_int
        self._lib = lib
        options = _INITIALIZE_DONT_EXIT
        if phoneme_events:
            options |= _INITIALIZE_PHONEME_EVENTS | (_INITIALIZE_PHONEME_IPA if ipa else 0)
        rate = lib.espeak_Initialize(_AUDIO_OUTPUT_SYNCHRONOUS, 0, data_path.encode(), options)
        if rate <= 0:
            raise EspeakFailure(f"espeak_Initialize failed (data path {data_path})")
        self.sample_rate = rate
        # Initialisation seeds the noise generator (breath, klatt voices) with the clock; fix it.
        lib.espeak_ng_SetRandSeed(seed)
        self._pcm = bytearray()
        self._events: list[RawEvent] = []
        self._want_audio = True
        # Kept on self: ctypes frees a callback object that nothing references (ttsi.md 4.1).
        self._callback = _SynthCallback(self._on_synth)
        lib.espeak_SetSynthCallback(self._callback)

    def version(self) -> str:
        raw = self._lib.espeak_Info(None)
        return raw.decode("utf-8", "replace") if raw else ""

    def set_voice(self, name: str) -> None:
        if self._lib.espeak_SetVoiceByName(name.encode("utf-8")) != 0:
            raise EspeakFailure(f"espeak-ng has no voice {name!r}", kind="voice")

    def set_prosody(self, rate: int, pitch: int) -> None:
        for param, value in ((_PARAM_RATE, rate), (_PARAM_PITCH, pitch)):
            if self._lib.espeak_SetParameter(param, value, 0) != 0:
                raise EspeakFailure(f"espeak_SetParameter({param}, {value}) failed")

    def list_voices(self, variants: bool = False) -> list[dict[str, Any]]:
        """The voices, or with ``variants`` the variants (``+f3`` ...) that can be appended to one."""
        spec = None
        if variants:  # a voice_spec with languages "variant" lists the variants (speak_lib.h)
            language = ctypes.create_string_buffer(b"variant")
            spec = ctypes.pointer(_Voice(languages=ctypes.cast(language, ctypes.c_void_p).value))
        voices = self._lib.espeak_ListVoices(spec)
        out: list[dict[str, Any]] = []
        i = 0
        while voices[i]:
            v = voices[i].contents
            out.append(
                {
                    "name": (v.name or b"").decode("utf-8", "replace"),
                    "identifier": (v.identifier or b"").decode("utf-8", "replace"),
                    "languages": _languages(v.languages),
                    "gender": v.gender,
                    "age": v.age,
                }
            )
            i += 1
        return out

    def synthesize(self, ssml: str, *, audio: bool = True) -> tuple[list[RawEvent], bytes]:
        """Synthesise ``ssml`` (a ``<speak>`` document): its events and 16-bit mono PCM (native order)."""
        self._pcm = bytearray()
        self._events = []
        self._want_audio = audio
        data = ssml.encode("utf-8") + b"\0"
        flags = _CHARS_UTF8 | _SSML
        status = self._lib.espeak_Synth(data, len(data), 0, _POS_CHARACTER, 0, flags, None, None)
        if status != 0:
            raise EspeakFailure(f"espeak_Synth failed with status {status}")
        return self._events, bytes(self._pcm)

    def _on_synth(self, wav: Any, count: int, events: Any) -> int:
        if wav and count > 0 and self._want_audio:
            self._pcm += ctypes.string_at(wav, count * 2)
        i = 0
        while events[i].type != EVENT_LIST_TERMINATED:
            e = events[i]
            value: Any
            if e.type == EVENT_PHONEME:
                value = decode_phoneme_name(bytes(e.id.string))
            elif e.type in (EVENT_MARK, EVENT_PLAY):
                value = e.id.name.decode("utf-8", "replace") if e.id.name else ""
            else:
                value = e.id.number
            self._events.append((e.type, e.sample, e.text_position, e.length, value))
            i += 1
        return 0


def _languages(pointer: int | None) -> list[str]:
    """Decode espeak_VOICE.languages: a priority byte, a NUL-terminated name, repeated; a 0 byte ends it."""
    if not pointer:
        return []
    names: list[str] = []
    offset = 0
    while ctypes.string_at(pointer + offset, 1) != b"\0":
        name = ctypes.string_at(pointer + offset + 1)
        names.append(name.decode("utf-8", "replace"))
        offset += 2 + len(name)
    return names
