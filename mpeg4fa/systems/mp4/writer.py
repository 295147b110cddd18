"""Writing an MP4 file: :func:`write_mp4`, deterministic to the byte.

Writing lays the file out as ``ftyp``, ``moov``, ``mdat``: the movie box comes first so that a reader can
start before it has the media data, and its chunk offsets are computed after the movie box has been sized.
Samples are interleaved in ``mdat`` by decoding time; a chunk is a run of consecutive samples of one track.

Per track: ``tkhd``, ``mdia`` (``mdhd``, ``hdlr``, ``minf`` with ``smhd``/``vmhd``/``nmhd``, ``dinf``/``dref``
and ``stbl``: ``stsd``, ``stts``, ``ctts`` when a composition time differs from the decoding time, ``stss``
when some sample is not a random access point, ``stsc``, ``stsz``, ``stco`` or ``co64`` when an offset
reaches 2^32).  TTSI: handler ``soun``, ``mp4a`` AudioSampleEntry + ``esds`` (OTI 0x40, streamType 0x05).  FBA:
handler ``vide``, ``mp4v`` VisualSampleEntry + ``esds`` (OTI 0x20, streamType 0x04).  Timeline (mpeg4fa's
private stream): handler ``gesm``, the one the MP4 registration authority gives private MPEG-4 streams,
media header ``nmhd`` (14496-12 §8.4.5.2: streams other than visual and audio), ``mp4s`` MpegSampleEntry
(14496-14 §5.6: every stream that is neither visual nor audio) + ``esds`` (OTI 0xC0, streamType 0x20, both
user private).  All with SLConfigDescriptor predefined 0x02 and ES_ID 0, as 14496-14 §3.1.2 requires of a
stored ES_Descriptor.  The iods lists the TTSI and FBA tracks only: a timeline track changes neither it nor
the profiles (an MPEG-4 terminal has no decoder for a private stream and is not asked to open one).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction

from ...errors import UsageError
from ..access_unit import STREAM_KINDS, AccessUnit, StreamKind
from ..descriptors import DecoderConfigDescriptor, ESDescriptor, InitialObjectDescriptor, SLConfigDescriptor
from ..kinds import STREAM_IDS, audio_sampling_frequency, stream_kind
from ._boxes import (
    AUDIO_SAMPLE_ENTRY,
    BOX_HEADER,
    CO64,
    CTTS_V0,
    CTTS_V1,
    DREF_HEAD,
    FTYP,
    FULL_BOX,
    HDLR,
    LARGE_SIZE,
    MDHD,
    MVHD,
    NMHD,
    SAMPLE_ENTRY_HEAD,
    SMHD,
    STCO,
    STSC,
    STSD_HEAD,
    STSS,
    STSZ,
    STTS,
    TKHD,
    VISUAL_SAMPLE_ENTRY,
    VMHD,
)
from .model import COMPATIBLE_BRANDS, KIND_NAMES, MAJOR_BRAND, MOVIE_TIMESCALE, TrackSpec

__all__ = ["write_mp4"]

_FIXED_TIME = 0  # creation/modification time (seconds since 1904): fixed so that output is byte-deterministic
_UNITY_MATRIX = (0x00010000, 0, 0, 0, 0x00010000, 0, 0, 0, 0x40000000)
_TKHD_FLAGS = 0x000007  # enabled | in_movie | in_preview: 14496-14 §5.3 wants the last two set to 1
_HANDLERS: dict[StreamKind, tuple[bytes, str, bytes]] = {
    # kind: (handler_type, handler name, sample entry)
    "ttsi": (b"soun", "MPEG-4 TTSI", b"mp4a"),
    "fba": (b"vide", "MPEG-4 FBA", b"mp4v"),
    "timeline": (b"gesm", "mpeg4fa timeline", b"mp4s"),
}
_IN_IODS: tuple[StreamKind, ...] = ("ttsi", "fba")  # the streams an MPEG-4 terminal is asked to open
_U32 = 1 << 32


def _box(fourcc: bytes, *parts: bytes) -> bytes:
    body = b"".join(parts)
    header: bytes = BOX_HEADER.build({"size": 8 + len(body), "type": fourcc})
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
    name = KIND_NAMES[spec.kind]
    if not 1 <= spec.track_id < _U32 or spec.track_id in used_ids:
        raise UsageError(f"{name} track_id {spec.track_id} must be 1..2^32-1 and unique")
    used_ids.add(spec.track_id)
    kind, why = stream_kind(*STREAM_IDS[spec.kind], spec.decoder_specific_info)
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
    oti, stream_type = STREAM_IDS[spec.kind]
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
    esds = _box(b"esds", FULL_BOX.build({"version": 0, "flags": 0}), es.to_bytes())
    if spec.kind == "ttsi":
        rate = (
            spec.sample_rate
            if spec.sample_rate is not None
            else (audio_sampling_frequency(spec.decoder_specific_info) or 0)
        )
        if not 0 <= spec.channel_count < 1 << 16 or rate < 0:
            raise UsageError(f"TTSI channel_count {spec.channel_count} / sample_rate {rate} out of range")
        fixed = AUDIO_SAMPLE_ENTRY.build(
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
    if spec.kind == "timeline" or spec.visual_entry == "mp4s":  # MpegSampleEntry (14496-14 s5.6)
        return _box(b"mp4s", SAMPLE_ENTRY_HEAD.build({"reserved": bytes(6), "data_reference_index": 1}), esds)
    if not (0 <= spec.width < 1 << 16 and 0 <= spec.height < 1 << 16):
        raise UsageError(f"FBA width/height {spec.width}x{spec.height} out of range")
    fixed = VISUAL_SAMPLE_ENTRY.build(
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
    stsd = _box(b"stsd", STSD_HEAD.build({"version": 0, "flags": 0, "entry_count": 1}), _sample_entry(plan))
    deltas = _runs(au.duration for au in units)
    stts = _box(
        b"stts",
        STTS.build(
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
        struct = CTTS_V1 if signed else CTTS_V0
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
        parts.append(_box(b"stss", STSS.build({"version": 0, "flags": 0, "entry_count": len(sync), "table": sync})))
    stsc_rows: list[int] = []
    previous = None
    for number, (_, count) in enumerate(plan.chunks, 1):
        if count != previous:
            stsc_rows += [number, count, 1]
            previous = count
    parts.append(
        _box(
            b"stsc",
            STSC.build({"version": 0, "flags": 0, "entry_count": len(stsc_rows) // 3, "table": stsc_rows}),
        )
    )
    sizes = [len(au.payload) for au in units]
    if sizes and min(sizes) == max(sizes) > 0:
        stsz = STSZ.build(
            {"version": 0, "flags": 0, "sample_size": sizes[0], "sample_count": len(sizes), "entries": None}
        )
    else:
        stsz = STSZ.build({"version": 0, "flags": 0, "sample_size": 0, "sample_count": len(sizes), "entries": sizes})
    parts.append(_box(b"stsz", stsz))
    absolute = [base + off for off in plan.chunk_offsets]
    table_type, table = (b"co64", CO64) if co64 else (b"stco", STCO)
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
        TKHD.build(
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
        MDHD.build(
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
        HDLR.build(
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
        media_header = _box(b"smhd", SMHD.build({"version": 0, "flags": 0, "balance": 0, "reserved": 0}))
    elif spec.kind == "fba":
        media_header = _box(b"vmhd", VMHD.build({"version": 0, "flags": 1, "graphicsmode": 0, "opcolor": [0, 0, 0]}))
    else:
        media_header = _box(b"nmhd", NMHD.build({"version": 0, "flags": 0}))
    dinf = _box(
        b"dinf",
        _box(
            b"dref",
            DREF_HEAD.build({"version": 0, "flags": 0, "entry_count": 1}),
            _box(b"url ", FULL_BOX.build({"version": 0, "flags": 1})),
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
        MVHD.build(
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
    incs = tuple(p.spec.track_id for p in plans if p.spec.kind in _IN_IODS)
    iod = InitialObjectDescriptor(1, 0xFF, 0xFF, audio, visual, 0xFF, es_id_incs=incs)
    iods = _box(b"iods", FULL_BOX.build({"version": 0, "flags": 0}), iod.to_bytes())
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
        BOX_HEADER.build({"size": 1, "type": b"mdat"}) + LARGE_SIZE.build(16 + payload_size)
        if large
        else BOX_HEADER.build({"size": 8 + payload_size, "type": b"mdat"})
    )
    ftyp = _box(
        b"ftyp",
        FTYP.build({"major_brand": MAJOR_BRAND, "minor_version": 0, "compatible_brands": list(COMPATIBLE_BRANDS)}),
    )
    # The moov size depends only on stco-vs-co64, so: size it, choose, then build it with real offsets.
    co64 = force_co64
    base = len(ftyp) + len(_moov(plans, 0, co64, user_data)) + len(mdat_header)
    if not co64 and base + payload_size >= _U32:
        co64 = True
        base = len(ftyp) + len(_moov(plans, 0, co64, user_data)) + len(mdat_header)
    return b"".join([ftyp, _moov(plans, base, co64, user_data), mdat_header, *pieces])
