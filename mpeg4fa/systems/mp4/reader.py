"""MP4 files (ISO/IEC 14496-12 base media file format, ISO/IEC 14496-14 MP4) with a TTSI and an FBA track.

Writing lays the file out as ``ftyp``, ``moov``, ``mdat``: the movie box comes first so that a reader can
start before it has the media data, and its chunk offsets are computed after the movie box has been sized.
Samples are interleaved in ``mdat`` by decoding time; a chunk is a run of consecutive samples of one track.

Per track: ``tkhd``, ``mdia`` (``mdhd``, ``hdlr``, ``minf`` with ``smhd``/``vmhd``, ``dinf``/``dref`` and
``stbl``: ``stsd``, ``stts``, ``ctts`` when a composition time differs from the decoding time, ``stss`` when
some sample is not a random access point, ``stsc``, ``stsz``, ``stco`` or ``co64`` when an offset reaches
2^32).  TTSI: handler ``soun``, ``mp4a`` AudioSampleEntry + ``esds`` (OTI 0x40, streamType 0x05).  FBA:
handler ``vide``, ``mp4v`` VisualSampleEntry + ``esds`` (OTI 0x20, streamType 0x04).  Both with
SLConfigDescriptor predefined 0x02 and ES_ID 0, as 14496-14 §3.1.2 requires of a stored ES_Descriptor.

Reading parses every box it needs with construct, checks every declared size against its parent before
anything is read from it, checks that the sample tables agree and that every sample lies inside an ``mdat``,
and returns typed objects; unknown boxes are listed and skipped.  Errors are
:class:`~mpeg4fa.errors.InputError` with ``bit = byte offset * 8`` and a box path such as
``moov -> trak[1] -> mdia -> minf -> stbl -> stsz`` (``trak`` is always indexed, from 0; another box type
only from its second occurrence in one parent on).

Not covered: fragmented files (``moof``), edit lists (read: ignored; write: timelines start at 0), several
sample descriptions in one track, ``stz2``, external data references.
"""

from __future__ import annotations

import io
from bisect import bisect_right
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction

import construct as cs

from ...errors import InputError, UnsupportedError, UsageError
from ..access_unit import STREAM_KINDS, AccessUnit, StreamKind, interleave
from ..descriptors import (
    OTI_MPEG4_AUDIO,
    OTI_MPEG4_VISUAL,
    STREAM_TYPE_AUDIO,
    STREAM_TYPE_VISUAL,
    DecoderConfigDescriptor,
    ESDescriptor,
    InitialObjectDescriptor,
    ParseContext,
    SLConfigDescriptor,
    audio_sampling_frequency,
    parse_es_descriptor,
    parse_initial_object_descriptor,
    stream_kind,
)
from . import _boxes as bx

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

MOVIE_TIMESCALE = 1000
"""mvhd/tkhd durations are in ms; each track keeps its own exact media timescale in mdhd."""

MAJOR_BRAND = b"mp42"
COMPATIBLE_BRANDS = (b"isom", b"mp42")
"""'mp42' = MP4 version 2 (14496-14); 'isom' lets plain ISO base media readers in."""

_FIXED_TIME = 0  # creation/modification time (seconds since 1904): fixed so that output is byte-deterministic
_UNITY_MATRIX = (0x00010000, 0, 0, 0, 0x00010000, 0, 0, 0, 0x40000000)
_TKHD_FLAGS = 0x000007  # enabled | in_movie | in_preview: 14496-14 §5.3 wants the last two set to 1
_HANDLERS: dict[StreamKind, tuple[bytes, str, bytes]] = {
    # kind: (handler_type, handler name, sample entry)
    "ttsi": (b"soun", "MPEG-4 TTSI", b"mp4a"),
    "fba": (b"vide", "MPEG-4 FBA", b"mp4v"),
}
_NAMES = {"ttsi": "TTSI", "fba": "FBA"}
_CONTAINERS = frozenset({"moov", "trak", "mdia", "minf", "dinf", "stbl", "edts"})
_U32 = 1 << 32


# --------------------------------------------------------------------------------------------------------
# Public types


@dataclass(frozen=True, slots=True)
class TrackSpec:
    """One track to write.

    Attributes:
        kind: ``"ttsi"`` or ``"fba"``.
        track_id: tkhd track_ID (>= 1, unique in the file).
        decoder_specific_info: TTSI: the AudioSpecificConfig (AOT 12 + TTSSpecificConfig); FBA: the visual
            object sequence / visual object headers (visual_object_type 4).  Stored verbatim in ``esds``.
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
            ("not specified": which audio profile level a TTSI stream needs is not known here).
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


@dataclass(frozen=True, slots=True)
class BoxInfo:
    """One box as found in the file: ``size`` includes the header; ``path`` joins the names with ``->``."""

    offset: int
    size: int
    path: str
    type: str
    header_size: int = 8


@dataclass(frozen=True, slots=True)
class Mp4Track:
    """A TTSI or FBA track read from a file; ``access_units`` are on ``Fraction(1, timescale)``."""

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
    """A track that is neither TTSI nor FBA, and why."""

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
        name = _NAMES.get(kind, kind)
        if not found:
            have = [f"track {t.track_id}: {_NAMES[t.kind]}" for t in self.tracks]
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


# --------------------------------------------------------------------------------------------------------
# Writing


def _box(fourcc: bytes, *parts: bytes) -> bytes:
    body = b"".join(parts)
    header: bytes = bx.BOX_HEADER.build({"size": 8 + len(body), "type": fourcc})
    return header + body


def _round_half_up(value: Fraction) -> int:
    return int((value + Fraction(1, 2)) // 1)


def _language_code(language: str) -> list[int]:
    if len(language) != 3 or not all("a" <= c <= "z" for c in language):
        raise UsageError(f"language must be a 3-letter lower-case ISO-639-2/T code, not {language!r}")
    return [ord(c) - 0x60 for c in language]


@dataclass
class _Plan:
    spec: TrackSpec
    timescale: int
    units: list[AccessUnit]  # on Fraction(1, timescale)
    duration: int
    chunks: list[tuple[int, int]] = field(default_factory=list)  # (first sample, count)
    chunk_offsets: list[int] = field(default_factory=list)  # relative to the mdat payload


def _plan(spec: TrackSpec, used_ids: set[int]) -> _Plan:
    if spec.kind not in STREAM_KINDS:
        raise UsageError(f"track kind must be one of {STREAM_KINDS}, not {spec.kind!r}")
    name = _NAMES[spec.kind]
    if not 1 <= spec.track_id < _U32 or spec.track_id in used_ids:
        raise UsageError(f"{name} track_id {spec.track_id} must be 1..2^32-1 and unique")
    used_ids.add(spec.track_id)
    kind, why = stream_kind(
        OTI_MPEG4_AUDIO if spec.kind == "ttsi" else OTI_MPEG4_VISUAL,
        STREAM_TYPE_AUDIO if spec.kind == "ttsi" else STREAM_TYPE_VISUAL,
        spec.decoder_specific_info,
    )
    if kind != spec.kind:
        raise UsageError(f"{name} track {spec.track_id}: decoder_specific_info does not describe {name}: {why}")
    units = list(spec.access_units)
    timescale = spec.timescale
    if timescale is None:
        if not units:
            raise UsageError(f"{name} track {spec.track_id} has no access units: give its timescale")
        timescale = units[0].time_base.denominator
    if not 1 <= timescale < _U32:
        raise UsageError(f"{name} timescale must be 1..2^32-1, not {timescale}")
    tick = Fraction(1, timescale)
    rescaled: list[AccessUnit] = []
    next_dts = 0
    for i, au in enumerate(units):
        if au.stream != spec.kind:
            raise UsageError(f"{name} track {spec.track_id}: access unit {i} belongs to stream {au.stream!r}")
        au = au.rescale(tick)
        if au.dts != next_dts:
            raise UsageError(
                f"{name} track {spec.track_id}: access unit {i} has dts {au.dts}, expected {next_dts} "
                f"(ticks of 1/{timescale} s): an MP4 sample table needs units back to back from 0; "
                "lengthen the previous unit's duration (or insert a silence sentence) to fill a gap"
            )
        if len(au.payload) >= _U32:
            raise UsageError(f"{name} access unit {i} is larger than 4 GiB")
        next_dts = au.dts + au.duration
        rescaled.append(au)
    _language_code(spec.language)
    return _Plan(spec, timescale, rescaled, next_dts)


def _runs(values: Iterable[int]) -> list[tuple[int, int]]:
    """(count, value) runs of equal consecutive values."""
    out: list[tuple[int, int]] = []
    for v in values:
        if out and out[-1][1] == v:
            out[-1] = (out[-1][0] + 1, v)
        else:
            out.append((1, v))
    return out


def _bitrates(plan: _Plan) -> tuple[int, int, int]:
    """(bufferSizeDB, maxBitrate, avgBitrate) for the DecoderConfigDescriptor.

    bufferSizeDB: the largest access unit; maxBitrate: the most bits in any one-second window starting at
    a sample's dts (14496-1 §7.2.6.6.2: "in any time window of one second duration"); avgBitrate: over the
    track's duration.
    """
    units = plan.units
    sizes = [len(au.payload) for au in units]
    if not units:
        return 0, 0, 0
    total = sum(sizes)
    avg = total * 8 * plan.timescale // plan.duration if plan.duration else 0
    best = window = 0
    j = 0
    for i, au in enumerate(units):
        while j < len(units) and units[j].dts < au.dts + plan.timescale:
            window += sizes[j]
            j += 1
        best = max(best, window)
        window -= sizes[i]
    return min(max(sizes), (1 << 24) - 1), min(best * 8, _U32 - 1), min(avg, _U32 - 1)


def _sample_entry(plan: _Plan) -> bytes:
    spec = plan.spec
    buffer_size, max_rate, avg_rate = _bitrates(plan)
    oti, stream_type = (
        (OTI_MPEG4_AUDIO, STREAM_TYPE_AUDIO) if spec.kind == "ttsi" else (OTI_MPEG4_VISUAL, STREAM_TYPE_VISUAL)
    )
    es = ESDescriptor(
        0,
        DecoderConfigDescriptor(
            oti,
            stream_type,
            spec.decoder_specific_info,
            buffer_size_db=buffer_size,
            max_bitrate=max_rate,
            avg_bitrate=avg_rate,
        ),
        SLConfigDescriptor(0x02),
    )
    esds = _box(b"esds", bx.FULL_BOX.build({"version": 0, "flags": 0}), es.to_bytes())
    if spec.kind == "ttsi":
        rate = (
            spec.sample_rate
            if spec.sample_rate is not None
            else (audio_sampling_frequency(spec.decoder_specific_info) or 0)
        )
        if not 0 <= spec.channel_count < 1 << 16 or rate < 0:
            raise UsageError(f"TTSI channel_count {spec.channel_count} / sample_rate {rate} out of range")
        fixed = bx.AUDIO_SAMPLE_ENTRY.build(
            {
                "reserved": bytes(6),
                "data_reference_index": 1,
                "reserved2": bytes(8),
                "channelcount": spec.channel_count,
                "samplesize": 16,
                "pre_defined": 0,
                "reserved3": 0,
                "samplerate": (rate << 16) if rate < 1 << 16 else 0,
            }
        )
        return _box(b"mp4a", fixed, esds)
    if spec.visual_entry == "mp4s":  # MpegSampleEntry: the generic MPEG-4 stream entry (14496-14 s5.6)
        return _box(b"mp4s", bx.SAMPLE_ENTRY_HEAD.build({"reserved": bytes(6), "data_reference_index": 1}), esds)
    if not (0 <= spec.width < 1 << 16 and 0 <= spec.height < 1 << 16):
        raise UsageError(f"FBA width/height {spec.width}x{spec.height} out of range")
    fixed = bx.VISUAL_SAMPLE_ENTRY.build(
        {
            "reserved": bytes(6),
            "data_reference_index": 1,
            "pre_defined": 0,
            "reserved2": 0,
            "pre_defined2": bytes(12),
            "width": spec.width,
            "height": spec.height,
            "horizresolution": 0x00480000,
            "vertresolution": 0x00480000,
            "reserved3": 0,
            "frame_count": 1,
            "compressorname": bytes(32),
            "depth": 0x0018,
            "pre_defined3": -1,
        }
    )
    return _box(b"mp4v", fixed, esds)


def _version_for(*values: int) -> int:
    return 1 if any(v >= _U32 for v in values) else 0


def _stbl(plan: _Plan, base: int, co64: bool) -> bytes:
    units = plan.units
    stsd = _box(b"stsd", bx.STSD_HEAD.build({"version": 0, "flags": 0, "entry_count": 1}), _sample_entry(plan))
    deltas = _runs(au.duration for au in units)
    stts = _box(
        b"stts",
        bx.STTS.build(
            {
                "version": 0,
                "flags": 0,
                "entry_count": len(deltas),
                "table": [x for run in deltas for x in run],
            }
        ),
    )
    parts = [stsd, stts]
    offsets = [au.cts - au.dts for au in units]
    if any(offsets):
        signed = any(o < 0 for o in offsets)
        runs = _runs(offsets)
        struct = bx.CTTS_V1 if signed else bx.CTTS_V0
        parts.append(
            _box(
                b"ctts",
                struct.build(
                    {
                        "version": int(signed),
                        "flags": 0,
                        "entry_count": len(runs),
                        "table": [x for run in runs for x in run],
                    }
                ),
            )
        )
    if not all(au.random_access for au in units):  # no stss = every sample is a sync sample
        sync = [i + 1 for i, au in enumerate(units) if au.random_access]
        parts.append(_box(b"stss", bx.STSS.build({"version": 0, "flags": 0, "entry_count": len(sync), "table": sync})))
    stsc_rows: list[int] = []
    previous = None
    for number, (_, count) in enumerate(plan.chunks, 1):
        if count != previous:
            stsc_rows += [number, count, 1]
            previous = count
    parts.append(
        _box(
            b"stsc",
            bx.STSC.build({"version": 0, "flags": 0, "entry_count": len(stsc_rows) // 3, "table": stsc_rows}),
        )
    )
    sizes = [len(au.payload) for au in units]
    if sizes and min(sizes) == max(sizes) > 0:
        stsz = bx.STSZ.build(
            {"version": 0, "flags": 0, "sample_size": sizes[0], "sample_count": len(sizes), "entries": None}
        )
    else:
        stsz = bx.STSZ.build({"version": 0, "flags": 0, "sample_size": 0, "sample_count": len(sizes), "entries": sizes})
    parts.append(_box(b"stsz", stsz))
    absolute = [base + off for off in plan.chunk_offsets]
    table_type, table = (b"co64", bx.CO64) if co64 else (b"stco", bx.STCO)
    parts.append(
        _box(
            table_type,
            table.build({"version": 0, "flags": 0, "entry_count": len(absolute), "table": absolute}),
        )
    )
    return _box(b"stbl", *parts)


def _trak(plan: _Plan, base: int, co64: bool) -> bytes:
    spec = plan.spec
    handler_type, handler_name, _ = _HANDLERS[spec.kind]
    movie_duration = _round_half_up(Fraction(plan.duration * MOVIE_TIMESCALE, plan.timescale))
    version = _version_for(movie_duration)
    tkhd = _box(
        b"tkhd",
        bx.TKHD.build(
            {
                "version": version,
                "flags": _TKHD_FLAGS,
                "times": {"creation_time": _FIXED_TIME, "modification_time": _FIXED_TIME},
                "track_id": spec.track_id,
                "reserved1": 0,
                "duration": movie_duration,
                "reserved2": bytes(8),
                "layer": 0,
                "alternate_group": 0,
                "volume": 0x0100 if spec.kind == "ttsi" else 0,
                "reserved3": 0,
                "matrix": list(_UNITY_MATRIX),
                "width": spec.width << 16 if spec.kind == "fba" else 0,
                "height": spec.height << 16 if spec.kind == "fba" else 0,
            }
        ),
    )
    version = _version_for(plan.duration)
    mdhd = _box(
        b"mdhd",
        bx.MDHD.build(
            {
                "version": version,
                "flags": 0,
                "times": {"creation_time": _FIXED_TIME, "modification_time": _FIXED_TIME},
                "timescale": plan.timescale,
                "duration": plan.duration,
                "language": {"pad": 0, "letters": _language_code(spec.language)},
                "pre_defined": 0,
            }
        ),
    )
    hdlr = _box(
        b"hdlr",
        bx.HDLR.build(
            {
                "version": 0,
                "flags": 0,
                "pre_defined": 0,
                "handler_type": handler_type,
                "reserved": bytes(12),
                "name": handler_name.encode() + b"\0",
            }
        ),
    )
    if spec.kind == "ttsi":
        media_header = _box(b"smhd", bx.SMHD.build({"version": 0, "flags": 0, "balance": 0, "reserved": 0}))
    else:
        media_header = _box(b"vmhd", bx.VMHD.build({"version": 0, "flags": 1, "graphicsmode": 0, "opcolor": [0, 0, 0]}))
    dinf = _box(
        b"dinf",
        _box(
            b"dref",
            bx.DREF_HEAD.build({"version": 0, "flags": 0, "entry_count": 1}),
            _box(b"url ", bx.FULL_BOX.build({"version": 0, "flags": 1})),
        ),
    )
    minf = _box(b"minf", media_header, dinf, _stbl(plan, base, co64))
    return _box(b"trak", tkhd, _box(b"mdia", mdhd, hdlr, minf))


def _profile_level(spec: TrackSpec) -> int:
    if spec.profile_level is not None:
        if not 0 <= spec.profile_level <= 0xFF:
            raise UsageError(f"profile_level must be one byte, not {spec.profile_level}")
        return spec.profile_level
    if spec.kind == "fba":
        at = spec.decoder_specific_info.find(b"\x00\x00\x01\xb0")  # visual_object_sequence_start_code
        if 0 <= at <= len(spec.decoder_specific_info) - 5:
            return spec.decoder_specific_info[at + 4]
    return 0xFE


def _moov(plans: list[_Plan], base: int, co64: bool, user_data: Sequence[tuple[str, bytes]] = ()) -> bytes:
    movie_duration = max(
        (_round_half_up(Fraction(p.duration * MOVIE_TIMESCALE, p.timescale)) for p in plans), default=0
    )
    version = _version_for(movie_duration)
    mvhd = _box(
        b"mvhd",
        bx.MVHD.build(
            {
                "version": version,
                "flags": 0,
                "times": {"creation_time": _FIXED_TIME, "modification_time": _FIXED_TIME},
                "timescale": MOVIE_TIMESCALE,
                "duration": movie_duration,
                "rate": 0x00010000,
                "volume": 0x0100,
                "reserved": bytes(10),
                "matrix": list(_UNITY_MATRIX),
                "pre_defined": bytes(24),
                "next_track_id": max(p.spec.track_id for p in plans) + 1,
            }
        ),
    )
    audio = next((_profile_level(p.spec) for p in plans if p.spec.kind == "ttsi"), 0xFF)  # 0xFF: none needed
    visual = next((_profile_level(p.spec) for p in plans if p.spec.kind == "fba"), 0xFF)
    iod = InitialObjectDescriptor(1, 0xFF, 0xFF, audio, visual, 0xFF, es_id_incs=tuple(p.spec.track_id for p in plans))
    iods = _box(b"iods", bx.FULL_BOX.build({"version": 0, "flags": 0}), iod.to_bytes())
    udta = [_box(b"udta", *(_box(key.encode("latin-1"), value) for key, value in user_data))] if user_data else []
    return _box(b"moov", mvhd, iods, *(_trak(p, base, co64) for p in plans), *udta)


def _layout(plans: list[_Plan]) -> list[bytes]:
    """Fill each plan's chunks and relative chunk offsets; return the mdat payload pieces in file order."""
    # The order of interleave(): by exact decoding time, then stream name (then track, then sample).
    order = sorted((au.dts_seconds, p.spec.kind, t, i) for t, p in enumerate(plans) for i, au in enumerate(p.units))
    pieces: list[bytes] = []
    position = 0
    last_track = -1
    for _, _, t, i in order:
        plan = plans[t]
        if t != last_track:
            plan.chunks.append((i, 0))
            plan.chunk_offsets.append(position)
            last_track = t
        first, count = plan.chunks[-1]
        plan.chunks[-1] = (first, count + 1)
        payload = plan.units[i].payload
        pieces.append(payload)
        position += len(payload)
    return pieces


def write_mp4(
    tracks: Sequence[TrackSpec], *, force_co64: bool = False, user_data: Sequence[tuple[str, bytes]] = ()
) -> bytes:
    """An MP4 file holding ``tracks`` (written in track_id order), deterministic to the byte.

    Args:
        tracks: one :class:`TrackSpec` per track (at least one).
        force_co64: write 64-bit chunk offsets even for a small file (to test readers).
        user_data: (four-character type, payload) boxes written in ``moov/udta`` (14496-12 s8.10.1), e.g.
            mpeg4fa's ``m4fa`` box with the encoder's VTTS parameters.

    Raises:
        UsageError: no tracks, a bad track_id, language or size, units of another stream, a time stamp that
            is not a whole number of media ticks, a gap or overlap in a track's timeline, a decoder
            specific info that does not describe the track's kind.
    """
    if not tracks:
        raise UsageError("an MP4 file needs at least one track")
    for key, _ in user_data:
        if len(key.encode("latin-1")) != 4 or key == "meta":
            raise UsageError(f"user data box type {key!r} must be 4 characters (and not 'meta')")
    used: set[int] = set()
    plans = [_plan(spec, used) for spec in sorted(tracks, key=lambda s: s.track_id)]
    pieces = _layout(plans)
    payload_size = sum(len(p) for p in pieces)
    large = 8 + payload_size >= _U32
    mdat_header = (
        bx.BOX_HEADER.build({"size": 1, "type": b"mdat"}) + bx.LARGE_SIZE.build(16 + payload_size)
        if large
        else bx.BOX_HEADER.build({"size": 8 + payload_size, "type": b"mdat"})
    )
    ftyp = _box(
        b"ftyp",
        bx.FTYP.build({"major_brand": MAJOR_BRAND, "minor_version": 0, "compatible_brands": list(COMPATIBLE_BRANDS)}),
    )
    # The moov size depends only on stco-vs-co64, so: size it, choose, then build it with real offsets.
    co64 = force_co64
    base = len(ftyp) + len(_moov(plans, 0, co64, user_data)) + len(mdat_header)
    if not co64 and base + payload_size >= _U32:
        co64 = True
        base = len(ftyp) + len(_moov(plans, 0, co64, user_data)) + len(mdat_header)
    return b"".join([ftyp, _moov(plans, base, co64, user_data), mdat_header, *pieces])


# --------------------------------------------------------------------------------------------------------
# Reading


def _fourcc(raw: bytes) -> str:
    return raw.decode("latin-1") if all(0x20 <= b < 0x7F for b in raw) else "0x" + raw.hex()


@dataclass(frozen=True, slots=True)
class _Box:
    type: str
    offset: int
    header: int
    end: int
    path: tuple[str, ...]

    @property
    def body(self) -> int:
        return self.offset + self.header

    @property
    def size(self) -> int:
        return self.end - self.offset


class _Reader:
    def __init__(self, data: bytes, source: str | None) -> None:
        self.data = data
        self.source = source
        self.boxes: list[BoxInfo] = []
        self.tree: dict[int, list[_Box]] = {}  # container offset -> its children, from the one walk

    # -- errors and framing ------------------------------------------------------------------------------

    def error(
        self,
        message: str,
        offset: int,
        path: tuple[str, ...],
        cls: type[InputError] = InputError,
        hint: str | None = None,
    ) -> InputError:
        return cls(message, source=self.source, bit=offset * 8, path=path, hint=hint)

    def children(self, start: int, end: int, path: tuple[str, ...]) -> list[_Box]:
        """The boxes in ``data[start:end]``, each checked to fit inside it."""
        out: list[_Box] = []
        seen: dict[str, int] = {}
        pos = start
        while pos < end:
            if end - pos < 8:
                raise self.error(
                    f"expected a box header (8 bytes), found {end - pos} byte(s) before the end "
                    f"of {'the file' if not path else repr(path[-1])}",
                    pos,
                    path,
                )
            head = bx.BOX_HEADER.parse(self.data[pos : pos + 8])
            kind = _fourcc(head.type)
            count = seen.get(kind, 0)
            seen[kind] = count + 1
            name = f"{kind}[{count}]" if kind == "trak" or count else kind
            here = (*path, name)
            header = 8
            size = head.size
            if size == 1:
                if end - pos < 16:
                    raise self.error("the 64-bit box size is cut off", pos + 8, here)
                size = bx.LARGE_SIZE.parse(self.data[pos + 8 : pos + 16])
                header = 16
            elif size == 0:
                size = end - pos  # "extends to the end of the file" (here: of the enclosing box)
            if kind == "uuid":
                header += 16
            if size < header:
                raise self.error(f"box '{kind}' declares {size} bytes, less than its {header}-byte header", pos, here)
            if size > end - pos:
                where = "the file" if not path else f"'{path[-1]}'"
                raise self.error(
                    f"box '{kind}' declares {size} bytes but only {end - pos} remain in {where}",
                    pos,
                    here,
                    hint="the file is truncated or the box size is wrong",
                )
            box = _Box(kind, pos, header, pos + size, here)
            out.append(box)
            self.boxes.append(BoxInfo(pos, size, " -> ".join(here), kind, header))
            if kind in _CONTAINERS:
                self.tree[pos] = self.children(box.body, box.end, here)
            pos += size
        return out

    def kids(self, box: _Box) -> list[_Box]:
        """The children of a container box (walked, checked and listed with the file's first walk)."""
        return self.tree[box.offset]

    def one(self, boxes: list[_Box], kind: str, parent: _Box, required: bool = True) -> _Box | None:
        found = [b for b in boxes if b.type == kind]
        if len(found) > 1:
            raise self.error(f"more than one '{kind}' box", found[1].offset, found[1].path)
        if not found and required:
            raise self.error(f"'{parent.type}' has no '{kind}' box", parent.offset, parent.path)
        return found[0] if found else None

    def need(self, boxes: list[_Box], kind: str, parent: _Box) -> _Box:
        box = self.one(boxes, kind, parent)
        assert box is not None  # one() raised otherwise
        return box

    def parse(self, struct: cs.Construct, box: _Box, start: int | None = None) -> tuple[cs.Container, int]:
        """``struct`` over the box body (from ``start``); construct errors become InputError at their byte."""
        begin = box.body if start is None else start
        stream = io.BytesIO(self.data[begin : box.end])
        try:
            return struct.parse_stream(stream), begin + stream.tell()
        except cs.ConstructError as e:
            detail = str(e).splitlines()[-1].strip() if str(e) else type(e).__name__
            raise self.error(f"malformed '{box.type}' box: {detail}", begin + stream.tell(), box.path) from None

    def table(self, struct: cs.Construct, box: _Box, per_entry: int, entry_bytes: int) -> tuple[int, list[int]]:
        """(version, flat values) of a FullBox table, its entry_count checked against the box first."""
        head, _ = self.parse(bx.TABLE_HEAD, box)
        room = box.end - box.body - 8
        if head.entry_count * entry_bytes > room:
            raise self.error(
                f"'{box.type}' declares {head.entry_count} entries ({head.entry_count * entry_bytes} "
                f"bytes) but the box holds {room} bytes",
                box.body + 4,
                box.path,
            )
        parsed, _ = self.parse(struct, box)
        values = list(parsed.table)
        assert len(values) == head.entry_count * per_entry
        return head.version, values


def read_mp4(data: bytes, source: str | None = None, *, require: Iterable[StreamKind] = ()) -> Mp4File:
    """Parse an MP4 file held in memory.

    Args:
        data: the whole file.
        source: its name, for error messages.
        require: stream kinds that must be present (else :class:`InputError`).

    Raises:
        InputError: a malformed or truncated file, sizes past their parent, sample tables that disagree,
            samples outside ``mdat``, a required track missing.
        UnsupportedError: well-formed features mpeg4fa does not read (several sample descriptions).
    """
    r = _Reader(bytes(data), source)
    top = r.children(0, len(r.data), ())
    if not top:
        raise r.error("the file is empty: expected an 'ftyp' box", 0, ())
    if top[0].type != "ftyp":
        raise r.error(
            f"expected an 'ftyp' box first, found '{top[0].type}'",
            0,
            top[0].path,
            hint="this is not an MP4 / ISO base media file",
        )
    ftyp, _ = r.parse(bx.FTYP, top[0])
    moovs = [b for b in top if b.type == "moov"]
    if len(moovs) != 1:
        raise r.error(
            "no 'moov' box" if not moovs else "more than one 'moov' box",
            moovs[1].offset if moovs else 0,
            moovs[1].path if moovs else (),
        )
    moov = moovs[0]
    mdats = sorted((b.body, b.end) for b in top if b.type == "mdat")
    moov_kids = r.kids(moov)
    mvhd, _ = r.parse(bx.MVHD, r.need(moov_kids, "mvhd", moov))
    if mvhd.timescale == 0:
        raise r.error("mvhd timescale is 0", r.need(moov_kids, "mvhd", moov).body + 12, (*moov.path, "mvhd"))
    iod = None
    iods_box = r.one(moov_kids, "iods", moov, required=False)
    if iods_box is not None:
        iod = parse_initial_object_descriptor(
            r.data, iods_box.body + 4, iods_box.end, ParseContext(0, source, iods_box.path)
        )
    tracks: list[Mp4Track] = []
    ignored: list[IgnoredTrack] = []
    ids: set[int] = set()
    for trak in (b for b in moov_kids if b.type == "trak"):
        track = _read_trak(r, trak, mdats)
        if track.track_id in ids:
            raise r.error(f"track_ID {track.track_id} is used twice", trak.offset, trak.path)
        ids.add(track.track_id)
        (tracks if isinstance(track, Mp4Track) else ignored).append(track)  # type: ignore[arg-type]
    user_data: list[tuple[str, bytes]] = []
    udta = r.one(moov_kids, "udta", moov, required=False)
    if udta is not None:
        try:  # other writers' udta may hold non-box data (a QuickTime 0 terminator): then it is not ours
            children = r.children(udta.body, udta.end, udta.path)
        except InputError:
            children = []
        user_data = [(child.type, r.data[child.body : child.end]) for child in children]
    result = Mp4File(
        user_data=tuple(user_data),
        major_brand=_fourcc(ftyp.major_brand),
        minor_version=ftyp.minor_version,
        compatible_brands=tuple(_fourcc(b) for b in ftyp.compatible_brands),
        timescale=mvhd.timescale,
        duration=mvhd.duration,
        tracks=tuple(tracks),
        ignored_tracks=tuple(ignored),
        iod=iod,
        boxes=tuple(sorted(r.boxes, key=lambda b: b.offset)),
        source=source,
    )
    for kind in require:
        result.track(kind)
    return result


def _language(letters: Sequence[int]) -> str:
    text = "".join(chr(v + 0x60) for v in letters)
    return text if all("a" <= c <= "z" for c in text) else "und"


def _read_trak(r: _Reader, trak: _Box, mdats: list[tuple[int, int]]) -> Mp4Track | IgnoredTrack:
    kids = r.kids(trak)
    tkhd, _ = r.parse(bx.TKHD, r.need(kids, "tkhd", trak))
    mdia = r.need(kids, "mdia", trak)
    mdia_kids = r.kids(mdia)
    mdhd_box = r.need(mdia_kids, "mdhd", mdia)
    mdhd, _ = r.parse(bx.MDHD, mdhd_box)
    if mdhd.timescale == 0:
        raise r.error("mdhd timescale is 0", mdhd_box.body + (20 if mdhd.version else 12), mdhd_box.path)
    hdlr, _ = r.parse(bx.HDLR, r.need(mdia_kids, "hdlr", mdia))
    minf = r.need(mdia_kids, "minf", mdia)
    stbl = r.need(r.kids(minf), "stbl", minf)
    stbl_kids = r.kids(stbl)
    handler = _fourcc(hdlr.handler_type)
    handler_name = bytes(hdlr.name).split(b"\0", 1)[0].decode("utf-8", "replace")

    # Sample description: exactly one entry is used.
    stsd = r.need(stbl_kids, "stsd", stbl)
    head, after = r.parse(bx.STSD_HEAD, stsd)
    entries = r.children(after, stsd.end, stsd.path)
    if head.entry_count != len(entries) or not entries:
        raise r.error(
            f"stsd declares {head.entry_count} sample entries and holds {len(entries)}",
            stsd.body + 4,
            stsd.path,
        )
    entry = entries[0]
    audio = visual = None
    if entry.type == "mp4a":
        audio, pos = r.parse(bx.AUDIO_SAMPLE_ENTRY, entry)
        pos += {1: 16, 2: 36}.get(int.from_bytes(audio.reserved2[:2], "big"), 0)  # QuickTime sound v1/v2
    elif entry.type == "mp4v":
        visual, pos = r.parse(bx.VISUAL_SAMPLE_ENTRY, entry)
    elif entry.type == "mp4s":
        _, pos = r.parse(bx.SAMPLE_ENTRY_HEAD, entry)
    else:
        pos = -1
    es: ESDescriptor | None = None
    if pos >= 0:
        if pos > entry.end:
            raise r.error(f"sample entry '{entry.type}' is shorter than its fixed fields", entry.offset, entry.path)
        esds = r.one(r.children(pos, entry.end, entry.path), "esds", entry, required=False)
        if esds is not None:
            _, start = r.parse(bx.FULL_BOX, esds)
            es, _ = parse_es_descriptor(r.data, start, esds.end, ParseContext(0, r.source, esds.path))

    units = _read_samples(r, stbl, stbl_kids, mdats, len(entries))
    if es is None:
        return IgnoredTrack(tkhd.track_id, handler, entry.type, f"sample entry '{entry.type}' without an esds")
    config = es.decoder_config
    kind, why = stream_kind(config.object_type_indication, config.stream_type, config.decoder_specific_info)
    if kind is None:
        return IgnoredTrack(tkhd.track_id, handler, entry.type, why)
    tick = Fraction(1, mdhd.timescale)
    aus = tuple(AccessUnit(kind, dts, cts, dur, tick, rap, payload) for dts, cts, dur, rap, payload in units)
    return Mp4Track(
        kind=kind,
        track_id=tkhd.track_id,
        timescale=mdhd.timescale,
        duration=mdhd.duration,
        language=_language(mdhd.language.letters),
        handler_type=handler,
        handler_name=handler_name,
        sample_entry=entry.type,
        es_descriptor=es,
        access_units=aus,
        sample_rate=audio.samplerate >> 16 if audio is not None else 0,
        channel_count=audio.channelcount if audio is not None else 0,
        width=visual.width if visual is not None else 0,
        height=visual.height if visual is not None else 0,
    )


def _read_samples(
    r: _Reader,
    stbl: _Box,
    kids: list[_Box],
    mdats: list[tuple[int, int]],
    n_entries: int,
) -> list[tuple[int, int, int, bool, bytes]]:
    """(dts, cts, duration, random_access, payload) per sample, after checking that the tables agree.

    Every count is bounded by its box's size (or, for a constant sample size, by the file's size) before
    any list is expanded from it.
    """
    data = r.data
    stsz = r.need(kids, "stsz", stbl)
    head, _ = r.parse(bx.STSZ_HEAD, stsz)
    count = head.sample_count
    if head.sample_size == 0:
        room = stsz.end - stsz.body - 12
        if count * 4 > room:
            raise r.error(
                f"stsz declares {count} sample sizes ({count * 4} bytes) but holds {room} bytes",
                stsz.body + 8,
                stsz.path,
            )
        sizes = list(r.parse(bx.STSZ, stsz)[0].entries)
    else:
        if count * head.sample_size > len(data):
            raise r.error(
                f"stsz declares {count} samples of {head.sample_size} bytes, more than the {len(data)}-byte file holds",
                stsz.body + 4,
                stsz.path,
            )
        sizes = [head.sample_size] * count

    stts = r.need(kids, "stts", stbl)
    _, flat = r.table(bx.STTS, stts, 2, 8)
    total = sum(flat[0::2])
    if total != count:
        raise r.error(
            f"stts describes {total} samples but stsz has {count}",
            stts.body + 4,
            stts.path,
            hint="the sample tables disagree",
        )
    durations = [delta for n, delta in zip(flat[0::2], flat[1::2]) for _ in range(n)]

    offsets = [0] * count
    ctts = r.one(kids, "ctts", stbl, required=False)
    if ctts is not None:
        head_c, _ = r.parse(bx.TABLE_HEAD, ctts)
        _, flat = r.table(bx.CTTS_V1 if head_c.version == 1 else bx.CTTS_V0, ctts, 2, 8)
        total = sum(flat[0::2])
        if total != count:
            raise r.error(
                f"ctts describes {total} samples but stsz has {count}",
                ctts.body + 4,
                ctts.path,
                hint="the sample tables disagree",
            )
        offsets = [off for n, off in zip(flat[0::2], flat[1::2]) for _ in range(n)]

    sync: set[int] | None = None
    stss = r.one(kids, "stss", stbl, required=False)
    if stss is not None:
        _, numbers = r.table(bx.STSS, stss, 1, 4)
        for k, number in enumerate(numbers):
            if not 1 <= number <= count or (k and number <= numbers[k - 1]):
                raise r.error(
                    f"stss entry {k} is sample {number}: expected increasing numbers in 1..{count}",
                    stss.body + 8 + 4 * k,
                    stss.path,
                )
        sync = set(numbers)

    stco = r.one(kids, "stco", stbl, required=False)
    co64 = r.one(kids, "co64", stbl, required=False)
    if (stco is None) == (co64 is None):
        raise r.error("expected exactly one of 'stco' and 'co64'", stbl.offset, stbl.path)
    chunk_box = stco if stco is not None else co64
    assert chunk_box is not None
    _, chunk_offsets = r.table(bx.STCO if stco is not None else bx.CO64, chunk_box, 1, 4 if stco is not None else 8)

    stsc = r.need(kids, "stsc", stbl)
    _, flat = r.table(bx.STSC, stsc, 3, 12)
    rows = list(zip(flat[0::3], flat[1::3], flat[2::3]))
    n_chunks = len(chunk_offsets)
    described = 0
    for k, (first, per_chunk, description) in enumerate(rows):
        at = stsc.body + 8 + 12 * k
        previous = rows[k - 1][0] if k else 0
        if first <= previous or first > n_chunks:
            raise r.error(
                f"stsc entry {k}: first_chunk {first} must increase and be within 1..{n_chunks}",
                at,
                stsc.path,
                hint="the sample tables disagree",
            )
        if per_chunk == 0:
            raise r.error(f"stsc entry {k}: samples_per_chunk is 0", at + 4, stsc.path)
        if not 1 <= description <= n_entries:
            raise r.error(
                f"stsc entry {k}: sample_description_index {description} is not in 1..{n_entries}",
                at + 8,
                stsc.path,
            )
        if description != 1:
            raise r.error("samples use several sample descriptions", at + 8, stsc.path, UnsupportedError)
        last = rows[k + 1][0] if k + 1 < len(rows) else n_chunks + 1
        described += (last - first) * per_chunk
    if (rows and rows[0][0] != 1) or described != count or (n_chunks and not rows):
        raise r.error(
            f"stsc and {chunk_box.type} place {described} samples in {n_chunks} chunks, but stsz has {count}",
            stsc.offset,
            stsc.path,
            hint="the sample tables disagree",
        )

    # Slice the samples, each chunk checked to lie inside one mdat payload.
    starts = [start for start, _ in mdats]
    out: list[tuple[int, int, int, bool, bytes]] = []
    sample = 0
    dts = 0
    for k, (first, per_chunk, _) in enumerate(rows):
        last = rows[k + 1][0] if k + 1 < len(rows) else n_chunks + 1
        for chunk in range(first - 1, last - 1):
            position = chunk_offsets[chunk]
            length = sum(sizes[sample : sample + per_chunk])
            m = bisect_right(starts, position) - 1
            if m < 0 or position + length > mdats[m][1]:
                raise r.error(
                    f"chunk {chunk + 1} ({length} bytes at offset {position}) is not inside an 'mdat' box",
                    chunk_box.body + 8 + (4 if stco is not None else 8) * chunk,
                    chunk_box.path,
                    hint="the file is truncated or its chunk offsets are wrong",
                )
            for _ in range(per_chunk):
                size = sizes[sample]
                cts = dts + offsets[sample]
                if cts < 0:
                    raise r.error(
                        f"sample {sample + 1} has a negative composition time {cts}",
                        ctts.offset if ctts is not None else stbl.offset,
                        ctts.path if ctts is not None else stbl.path,
                    )
                out.append(
                    (
                        dts,
                        cts,
                        durations[sample],
                        sync is None or sample + 1 in sync,
                        data[position : position + size],
                    )
                )
                position += size
                dts += durations[sample]
                sample += 1
    return out
