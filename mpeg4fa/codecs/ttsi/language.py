"""Language_Code of TTS_Sequence (18 bits): how a language name packs into it.

ttsi.md s1.1: the field is 18 bits, uimsbf; how an ISO 639 code maps into it is not in our sources.
Project decision: three 6-bit letters of the ISO 639-2/T code, a..z as 1..26 (0 = no letter), first letter
in the most significant bits; "eng" = (5, 14, 7).  Two-letter ISO 639-1 codes and espeak-ng voice names
("en-us") are mapped to 639-2 first; "und" (undetermined) when nothing is known.
"""

from __future__ import annotations

from ...errors import UsageError

__all__ = ["language_of_voice", "pack_language", "unpack_language", "voice_of_language"]

_ISO639_1_TO_2 = {
    "ar": "ara",
    "bg": "bul",
    "ca": "cat",
    "cs": "ces",
    "cy": "cym",
    "da": "dan",
    "de": "deu",
    "el": "ell",
    "en": "eng",
    "eo": "epo",
    "es": "spa",
    "et": "est",
    "eu": "eus",
    "fa": "fas",
    "fi": "fin",
    "fr": "fra",
    "ga": "gle",
    "he": "heb",
    "hi": "hin",
    "hr": "hrv",
    "hu": "hun",
    "id": "ind",
    "is": "isl",
    "it": "ita",
    "ja": "jpn",
    "ko": "kor",
    "la": "lat",
    "lt": "lit",
    "lv": "lav",
    "nb": "nob",
    "nl": "nld",
    "no": "nor",
    "pl": "pol",
    "pt": "por",
    "ro": "ron",
    "ru": "rus",
    "sk": "slk",
    "sl": "slv",
    "sr": "srp",
    "sv": "swe",
    "sw": "swa",
    "ta": "tam",
    "th": "tha",
    "tr": "tur",
    "uk": "ukr",
    "vi": "vie",
    "zh": "zho",
}
_ISO639_2_TO_1 = {v: k for k, v in _ISO639_1_TO_2.items()}
# The espeak-ng voice a decoder uses for a language when no voice is given.
_DEFAULT_VOICES = {"eng": "en-us", "deu": "de", "fra": "fr", "spa": "es"}


def pack_language(code: str) -> int:
    """The 18-bit Language_Code of an ISO 639-2 code (or a 639-1 code, mapped)."""
    code = _ISO639_1_TO_2.get(code.lower(), code.lower())
    if not (1 <= len(code) <= 3 and all("a" <= c <= "z" for c in code)):
        raise UsageError(f"not an ISO 639 language code: {code!r} (expected e.g. 'eng' or 'en')")
    value = 0
    for c in code.ljust(3, "\0"):
        value = (value << 6) | (0 if c == "\0" else ord(c) - 96)
    return value


def unpack_language(value: int) -> str | None:
    """The letters of an 18-bit Language_Code, or None when a 6-bit letter is not 0..26."""
    letters = []
    for shift in (12, 6, 0):
        n = (value >> shift) & 63
        if n > 26:
            return None
        if n:
            letters.append(chr(96 + n))
    return "".join(letters)


def language_of_voice(voice: str) -> str:
    """ISO 639-2 code of an espeak-ng voice name: "en-us" -> "eng", "de" -> "deu"; "und" if unknown."""
    base = voice.split("+", 1)[0].split("-", 1)[0].lower()
    if base in _ISO639_1_TO_2:
        return _ISO639_1_TO_2[base]
    return base if len(base) == 3 and base.isalpha() and base.isascii() else "und"


def voice_of_language(code: str) -> str:
    """The espeak-ng voice for a decoded language ("eng" -> "en-us"; a 639-1 code otherwise)."""
    return _DEFAULT_VOICES.get(code) or _ISO639_2_TO_1.get(code) or "en-us"
