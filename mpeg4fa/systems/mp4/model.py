"""The public types of :mod:`mpeg4fa.systems.mp4`: what :func:`~.writer.write_mp4` takes and
:func:`~.reader.read_mp4` gives, and the constants both sides share."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import NamedTuple

from ...errors import InputError, UnsupportedError
from ..access_unit import AccessUnit, StreamKind, interleave
from ..descriptors import ESDescriptor, InitialObjectDescriptor

__all__ = [
    "COMPATIBLE_BRANDS",
    "KIND_NAMES",
    "MAJOR_BRAND",
    "MOVIE_TIMESCALE",
    "BoxInfo",
    "IgnoredTrack",
    "Mp4File",
    "Mp4Track",
    "TrackSpec",
]

MOVIE_TIMESCALE = 1000
"""mvhd/tkhd durations are in ms; each track keeps its own exact media timescale in mdhd."""

MAJOR_BRAND = b"mp42"
COMPATIBLE_BRANDS = (b"isom", b"mp42")
"""'mp42' = MP4 version 2 (14496-14); 'isom' lets plain ISO base media readers in."""

KIND_NAMES = {"ttsi": "TTSI", "fba": "FBA", "timeline": "timeline"}


@dataclass(frozen=True, slots=True)
class TrackSpec:
    """One track to write.

    Attributes:
        kind: ``"ttsi"``, ``"fba"`` or ``"timeline"``.
        track_id: tkhd track_ID (>= 1, unique in the file).
        decoder_specific_info: TTSI: the AudioSpecificConfig (AOT 12 + TTSSpecificConfig); FBA: the visual
            object sequence / visual object headers (visual_object_type 4); timeline: ``m4ft`` and the
            timeline codec's bytes.  Stored verbatim in ``esds``.
        access_units: in decoding order; the first at dts 0 and each next one at the previous dts plus its
            duration (an MP4 sample table has no gaps).
        timescale: the media clock in Hz; by default the denominator of the units' time base, so
            ``Fraction(1001, 30000)`` gives timescale 30000 with sample deltas of 1001.
        language: ISO-639-2/T code for mdhd.
        sample_rate: TTSI AudioSampleEntry samplerate; by default the one the AudioSpecificConfig names.
        channel_count: TTSI AudioSampleEntry channelcount.
        width, height: FBA VisualSampleEntry and tkhd size (an FBA stream has no picture size; 0 by default).
        profile_level: this stream's audio/visual profile-level byte in the iods.  By default: for FBA the
            profile_and_level_indication of the visual object sequence header in the decoder specific
            info (mediainfo then names the profile, e.g. "Simple Face Animation" for 0x61), for TTSI 0xFE
            ("not specified": which audio profile level a TTSI stream needs is not known here).  A timeline
            track has none: it is not in the iods (see :mod:`.writer`).
    """

    kind: StreamKind
    track_id: int
    decoder_specific_info: bytes
    access_units: Sequence[AccessUnit]
    timescale: int | None = None
    language: str = "und"
    sample_rate: int | None = None
    channel_count: int = 1
    width: int = 0
    height: int = 0
    profile_level: int | None = None
    visual_entry: str = "mp4v"  # the FBA sample entry: "mp4v" (VisualSampleEntry) or "mp4s" (MpegSampleEntry)


class BoxInfo(NamedTuple):
    """One box as found in the file: ``size`` includes the header; ``path`` joins the names with ``->``.

    A named tuple rather than a frozen dataclass: the reader makes one for every box of a file, and a tuple
    is made in a fraction of the time.
    """

    offset: int
    size: int
    path: str
    type: str
    header_size: int = 8


@dataclass(frozen=True, slots=True)
class Mp4Track:
    """A TTSI, FBA or timeline track read from a file; ``access_units`` are on ``Fraction(1, timescale)``."""

    kind: StreamKind
    track_id: int
    timescale: int
    duration: int
    language: str
    handler_type: str
    handler_name: str
    sample_entry: str
    es_descriptor: ESDescriptor
    access_units: tuple[AccessUnit, ...]
    sample_rate: int = 0
    channel_count: int = 0
    width: int = 0
    height: int = 0

    @property
    def decoder_specific_info(self) -> bytes:
        return self.es_descriptor.decoder_config.decoder_specific_info

    @property
    def time_base(self) -> Fraction:
        return Fraction(1, self.timescale)


@dataclass(frozen=True, slots=True)
class IgnoredTrack:
    """A track that is none of TTSI, FBA and timeline, and why."""

    track_id: int
    handler_type: str
    sample_entry: str
    reason: str


@dataclass(frozen=True, slots=True)
class Mp4File:
    """What :func:`read_mp4` found."""

    major_brand: str
    minor_version: int
    compatible_brands: tuple[str, ...]
    timescale: int
    duration: int
    tracks: tuple[Mp4Track, ...]
    ignored_tracks: tuple[IgnoredTrack, ...]
    iod: InitialObjectDescriptor | None
    boxes: tuple[BoxInfo, ...]
    source: str | None = None
    user_data: tuple[tuple[str, bytes], ...] = ()  # the boxes of moov/udta: (type, payload)

    def user_data_box(self, key: str) -> bytes | None:
        return next((value for k, value in self.user_data if k == key), None)

    def track(self, kind: StreamKind) -> Mp4Track:
        """The one track of ``kind``.

        Raises:
            InputError: there is no such track.
            UnsupportedError: there are several.
        """
        found = [t for t in self.tracks if t.kind == kind]
        if len(found) == 1:
            return found[0]
        name = KIND_NAMES.get(kind, kind)
        if not found:
            have = [f"track {t.track_id}: {KIND_NAMES[t.kind]}" for t in self.tracks]
            have += [f"track {t.track_id}: {t.reason}" for t in self.ignored_tracks]
            raise InputError(
                f"the file has no {name} track",
                source=self.source,
                path=("moov",),
                hint="tracks found: " + ("; ".join(have) if have else "none"),
            )
        ids = ", ".join(str(t.track_id) for t in found)
        raise UnsupportedError(
            f"the file has {len(found)} {name} tracks ({ids}); mpeg4fa reads one",
            source=self.source,
            path=("moov",),
        )

    def access_units(self) -> list[AccessUnit]:
        """The units of every recognised track, interleaved by decoding time."""
        return interleave(t.access_units for t in self.tracks)
