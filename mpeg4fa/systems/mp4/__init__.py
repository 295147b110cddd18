"""MP4 files (ISO/IEC 14496-12 base media file format, ISO/IEC 14496-14 MP4) with TTSI, FBA and timeline tracks.

* :mod:`.model`: the public types, :class:`TrackSpec` (what the writer takes) and :class:`Mp4File`,
  :class:`Mp4Track`, :class:`IgnoredTrack`, :class:`BoxInfo` (what the reader gives).
* :mod:`.writer`: :func:`write_mp4`, the box layout written (``ftyp``, ``moov``, ``mdat``).
* :mod:`.reader`: :func:`read_mp4`, every size and sample table checked.
* :mod:`._boxes`: the construct layouts of the box bodies, with their clauses (private).

Not covered: fragmented files (``moof``), edit lists (read: ignored; write: timelines start at 0), several
sample descriptions in one track, ``stz2``, external data references.
"""

from .model import COMPATIBLE_BRANDS, MAJOR_BRAND, MOVIE_TIMESCALE, BoxInfo, IgnoredTrack, Mp4File, Mp4Track, TrackSpec
from .reader import read_mp4
from .writer import write_mp4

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
