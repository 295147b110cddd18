"""Which of mpeg4fa's streams a DecoderConfigDescriptor describes: just enough of the decoder specific info.

The objectTypeIndication and streamType values of MPEG-4 audio and visual streams and of mpeg4fa's private
timeline stream, and the few generic header fields of a decoder specific info that tell TTSI
(audioObjectType 12) and FBA (visual_object_type 4) from other MPEG-4 audio and visual streams, and the
timeline stream (its ``m4ft`` magic) from other user-private streams, plus the audio sample rate.
:mod:`.descriptors` re-exports every name.
"""

from __future__ import annotations

from ..bits import BitReader, EndOfStream
from .access_unit import StreamKind

__all__ = [
    "AOT_TTSI",
    "OTI_MPEG4_AUDIO",
    "OTI_MPEG4_VISUAL",
    "OTI_USER_PRIVATE",
    "STREAM_IDS",
    "STREAM_TYPE_AUDIO",
    "STREAM_TYPE_USER_PRIVATE",
    "STREAM_TYPE_VISUAL",
    "TIMELINE_DSI_MAGIC",
    "VISUAL_OBJECT_TYPE_FBA",
    "audio_object_type",
    "audio_sampling_frequency",
    "stream_kind",
    "visual_object_type",
]

# objectTypeIndication and streamType values (14496-1 §7.2.6.6.2 Tables 5 and 6; ttsi.md §2.1).
OTI_MPEG4_VISUAL = 0x20
OTI_MPEG4_AUDIO = 0x40
STREAM_TYPE_VISUAL = 0x04
STREAM_TYPE_AUDIO = 0x05
# The timeline stream is no MPEG-4 stream type: the first user-private values of both tables (14496-1
# §7.2.6.6.2 Tables 5 and 6: objectTypeIndication 0xC0-0xFE and streamType 0x20-0x3F "user private", as
# public implementations quote them and the MP4 registration authority lists them (it now has 0xE1, 13K
# Voice, in the middle of the OTI range); spec_notes.md, "Systems layer").
OTI_USER_PRIVATE = 0xC0
STREAM_TYPE_USER_PRIVATE = 0x20
# User-private values are anyone's: the decoder specific info of mpeg4fa's timeline starts with this magic
# (then the codec's own bytes, e.g. a version), so another private stream is never taken for it.
TIMELINE_DSI_MAGIC = b"m4ft"

STREAM_IDS: dict[StreamKind, tuple[int, int]] = {
    "ttsi": (OTI_MPEG4_AUDIO, STREAM_TYPE_AUDIO),
    "fba": (OTI_MPEG4_VISUAL, STREAM_TYPE_VISUAL),
    "timeline": (OTI_USER_PRIVATE, STREAM_TYPE_USER_PRIVATE),
}
"""(objectTypeIndication, streamType) that every container writes for each stream kind."""

AOT_TTSI = 12  # audioObjectType of TTSI (ttsi.md §1.1)
VISUAL_OBJECT_TYPE_FBA = 4  # visual_object_type '0100' (fba.md §1)

_SAMPLING_FREQUENCIES = (
    96000,
    88200,
    64000,
    48000,
    44100,
    32000,
    24000,
    22050,
    16000,
    12000,
    11025,
    8000,
    7350,
)


def audio_object_type(dsi: bytes) -> int | None:
    """audioObjectType of an AudioSpecificConfig (5 bits; 31 escapes to 32 + 6 bits), or None if too short."""
    r = BitReader(dsi)
    try:
        aot = r.read_u(5)
        return 32 + r.read_u(6) if aot == 31 else aot
    except EndOfStream:
        return None


def audio_sampling_frequency(dsi: bytes) -> int | None:
    """The sampling frequency an AudioSpecificConfig names (samplingFrequencyIndex, 0xF = 24-bit value)."""
    r = BitReader(dsi)
    try:
        if r.read_u(5) == 31:
            r.read_u(6)
        index = r.read_u(4)
        if index == 0xF:
            return r.read_u(24)
    except EndOfStream:
        return None
    return _SAMPLING_FREQUENCIES[index] if index < len(_SAMPLING_FREQUENCIES) else None


def visual_object_type(dsi: bytes) -> int | None:
    """visual_object_type of the first VisualObject header (start code 00 00 01 B5) in ``dsi``, or None.

    After the start code: is_visual_object_identifier (1) [visual_object_verid (4), priority (3)],
    visual_object_type (4) (14496-2 §6.2.2, as in fba.md §1).
    """
    at = dsi.find(b"\x00\x00\x01\xb5")
    if at < 0:
        return None
    r = BitReader(dsi[at + 4 :])
    try:
        if r.read_flag():
            r.read_u(7)
        return r.read_u(4)
    except EndOfStream:
        return None


def stream_kind(object_type_indication: int, stream_type: int, dsi: bytes) -> tuple[StreamKind | None, str]:
    """Which of mpeg4fa's streams a DecoderConfigDescriptor describes, and a reason when it is none of them.

    TTSI: OTI 0x40, streamType 0x05, audioObjectType 12.  FBA: OTI 0x20, streamType 0x04 and a VisualObject
    header with visual_object_type 4 (an MPEG-4 video track has the same OTI and streamType).  Timeline:
    OTI 0xC0, streamType 0x20 and a decoder specific info starting with ``m4ft``.
    """
    if object_type_indication == OTI_MPEG4_AUDIO and stream_type == STREAM_TYPE_AUDIO:
        aot = audio_object_type(dsi)
        if aot == AOT_TTSI:
            return "ttsi", ""
        return None, f"MPEG-4 audio with audioObjectType {aot}, not TTSI ({AOT_TTSI})"
    if object_type_indication == OTI_MPEG4_VISUAL and stream_type == STREAM_TYPE_VISUAL:
        vot = visual_object_type(dsi)
        if vot == VISUAL_OBJECT_TYPE_FBA:
            return "fba", ""
        if vot is None:
            return None, "MPEG-4 visual without a visual object header (00 00 01 B5) in its decoder config"
        return None, f"MPEG-4 visual with visual_object_type {vot}, not FBA ({VISUAL_OBJECT_TYPE_FBA})"
    if object_type_indication == OTI_USER_PRIVATE and stream_type == STREAM_TYPE_USER_PRIVATE:
        if dsi.startswith(TIMELINE_DSI_MAGIC):
            return "timeline", ""
        return None, (
            f"a user-private stream (objectTypeIndication 0x{object_type_indication:02x}, streamType "
            f"0x{stream_type:02x}) whose decoder specific info does not start with {TIMELINE_DSI_MAGIC!r} "
            f"(it starts {dsi[:4]!r}): not mpeg4fa's timeline"
        )
    return None, f"objectTypeIndication 0x{object_type_indication:02x}, streamType 0x{stream_type:02x}"
