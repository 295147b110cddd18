"""The systems layer: access units of the TTSI, FBA and (private) timeline elementary streams in real containers.

* :mod:`.access_unit`: :class:`AccessUnit` and :func:`interleave` (decoding order across streams).
* :mod:`.descriptors`: ISO/IEC 14496-1 ES_Descriptor, DecoderConfigDescriptor, DecoderSpecificInfo,
  SLConfigDescriptor and the initial object descriptor.
* :mod:`.kinds`: which stream a decoder configuration describes (:func:`~.kinds.stream_kind`).
* :mod:`.mp4`: MP4 files (ISO/IEC 14496-12/-14), :func:`write_mp4` and :func:`read_mp4`.
* :mod:`.flexmux`: FlexMux streams of SL packets (ISO/IEC 14496-1), for pipes: :class:`FlexMuxWriter`,
  :func:`write_flexmux`, :func:`iter_flexmux`, :func:`read_flexmux`.

This layer never looks inside an access unit; of a decoder specific info it reads only the generic header
fields that say which stream it is (audioObjectType, samplingFrequencyIndex, visual_object_type and the
visual profile_and_level_indication, the timeline's ``m4ft`` magic).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_exports

if TYPE_CHECKING:
    from .access_unit import STREAM_KINDS, AccessUnit, StreamKind, interleave
    from .flexmux import (
        FlexMuxEvent,
        FlexMuxHeader,
        FlexMuxStream,
        FlexMuxWriter,
        iter_flexmux,
        read_flexmux,
        write_flexmux,
    )
    from .mp4 import BoxInfo, IgnoredTrack, Mp4File, Mp4Track, TrackSpec, read_mp4, write_mp4


def container_kind(data: bytes) -> str | None:
    """``"mp4"`` or ``"flexmux"`` when the first bytes of ``data`` are those of one (an MP4 file's ``ftyp``
    box, the FlexMux header message with its magic), else None."""
    if data[4:8] == b"ftyp":
        return "mp4"
    if data[:1] == b"\x00" and b"M4FX" in data[:16]:
        return "flexmux"
    return None


__all__ = [
    "STREAM_KINDS",
    "AccessUnit",
    "BoxInfo",
    "FlexMuxEvent",
    "FlexMuxHeader",
    "FlexMuxStream",
    "FlexMuxWriter",
    "IgnoredTrack",
    "Mp4File",
    "Mp4Track",
    "StreamKind",
    "TrackSpec",
    "container_kind",
    "interleave",
    "iter_flexmux",
    "read_flexmux",
    "read_mp4",
    "write_flexmux",
    "write_mp4",
]

# name -> the module it is re-exported from, imported on first use
__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "STREAM_KINDS": ".access_unit",
        "AccessUnit": ".access_unit",
        "StreamKind": ".access_unit",
        "interleave": ".access_unit",
        "FlexMuxEvent": ".flexmux",
        "FlexMuxHeader": ".flexmux",
        "FlexMuxStream": ".flexmux",
        "FlexMuxWriter": ".flexmux",
        "iter_flexmux": ".flexmux",
        "read_flexmux": ".flexmux",
        "write_flexmux": ".flexmux",
        "BoxInfo": ".mp4",
        "IgnoredTrack": ".mp4",
        "Mp4File": ".mp4",
        "Mp4Track": ".mp4",
        "TrackSpec": ".mp4",
        "read_mp4": ".mp4",
        "write_mp4": ".mp4",
    },
)
