"""MP4 files (ISO/IEC 14496-12 base media file format, ISO/IEC 14496-14 MP4) with a TTSI and an FBA track."""

from .reader import (
    COMPATIBLE_BRANDS,
    MAJOR_BRAND,
    MOVIE_TIMESCALE,
    BoxInfo,
    IgnoredTrack,
    Mp4File,
    Mp4Track,
    TrackSpec,
    read_mp4,
    write_mp4,
)

__all__ = [
    "COMPATIBLE_BRANDS",
    "MAJOR_BRAND",
    "MOVIE_TIMESCALE",
    "BoxInfo",
    "IgnoredTrack",
    "Mp4File",
    "Mp4Track",
    "TrackSpec",
    "read_mp4",
    "write_mp4",
]
