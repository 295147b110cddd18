"""The end-to-end encoder: script -> speech timeline -> converter -> FAP stream, script -> TTSI stream (text
with bookmarks), timeline -> timeline stream, all as access units on one clock, muxed into MP4 or FlexMux.

FAP stream carriage: one access unit per FBA plane.  Planes are bit-packed in a raw stream, so for
carriage every plane gets a plane start code (byte-aligned) and the stream the VOS + VO headers; the
decoder specific info is those headers, the first access unit starts with the fba_object start code, and
concatenating DSI + access units + the end code gives back the raw stream exactly (spec_notes.md, "VTTS").
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from fractions import Fraction
from typing import BinaryIO

from ..codecs.fba import EncodeResult, EncoderOptions, decode, encode_stream
from ..codecs.timeline import TimelineStream, encode_timeline
from ..codecs.ttsi import TtsiOptions, TtsiStream, encode_ttsi
from ..converter import Conversion, ConverterOptions, convert
from ..errors import UsageError
from ..script import Script
from ..speech import DEFAULT_PITCH, DEFAULT_RATE, DEFAULT_VOICE, Synthesis, synthesize
from ..systems import AccessUnit, FlexMuxStream, FlexMuxWriter, TrackSpec, interleave, write_mp4
from ..table.fap_table import FapTable
from ..timing.timeline import Timeline
from .params import USER_DATA_KEY, VttsParams

__all__ = [
    "FBA_END_CODE",
    "Encoded",
    "VttsOptions",
    "encode_script",
    "encode_table",
    "flexmux_bytes",
    "join_fba",
    "mp4_bytes",
    "split_encoded",
    "split_fba",
    "write_flexmux_stream",
]

FBA_OBJECT_START = b"\x00\x00\x01\xba"
FBA_PLANE_START = b"\x00\x00\x01\xbb"
FBA_END_CODE = b"\x00\x00\x01\xb1"
MS = Fraction(1, 1000)


@dataclass(frozen=True)
class VttsOptions:
    converter: ConverterOptions = field(default_factory=ConverterOptions)
    fba: EncoderOptions = field(default_factory=EncoderOptions)
    ttsi: TtsiOptions = field(default_factory=TtsiOptions)
    voice: str = DEFAULT_VOICE
    rate: int = DEFAULT_RATE
    pitch: int = DEFAULT_PITCH
    timeline: bool = True
    """Carry the timeline stream (the exact phoneme, word and bookmark times) beside the TTSI stream; without
    it a decoder times the text with its own TTS (the paper's receiver)."""


@dataclass(frozen=True)
class Encoded:
    """Everything one encode made: the intermediate results and the access units of both streams."""

    fps: Fraction
    fba: EncodeResult
    fba_config: bytes
    fba_units: tuple[AccessUnit, ...]
    params: VttsParams
    script: Script | None = None
    timeline: Timeline | None = None
    synthesis: Synthesis | None = None
    conversion: Conversion | None = None
    ttsi: TtsiStream | None = None
    ttsi_units: tuple[AccessUnit, ...] = ()
    timeline_stream: TimelineStream | None = None
    timeline_units: tuple[AccessUnit, ...] = ()

    @property
    def table(self) -> FapTable | None:
        return self.conversion.table if self.conversion else None


def _carriage(options: EncoderOptions) -> EncoderOptions:
    """FBA options for container carriage: VOS + VO headers, a start code before every plane."""
    return replace(options, header="vos", plane_start_codes="all")


def split_fba(data: bytes, source: str = "<fba>") -> tuple[bytes, list[tuple[bytes, int, int, bool]]]:
    """A raw FBA stream with a start code on every plane -> (DSI, [(payload, frame, frames, is_intra)]).

    Raises:
        UsageError: a plane without a start code (the stream was not made for carriage).
    """
    result = decode(data, unsent="drop", source=source)
    first = data.find(FBA_OBJECT_START)
    starts: list[int] = []
    for plane in result.planes:
        if not plane.has_start_code:
            raise UsageError("FBA carriage needs a plane start code on every plane (plane_start_codes='all')")
        at = plane.bit // 8 + 1  # the stuffing before a start code is 1..8 bits and ends on a byte boundary
        if data[at : at + 4] != FBA_PLANE_START:
            raise UsageError(f"no plane start code where plane {plane.plane} begins (byte {at})")
        starts.append(at)
    if not data.endswith(FBA_END_CODE):
        raise UsageError("the FBA stream does not end with visual_object_sequence_end_code")
    bounds = [first] + starts[1:] + [len(data) - len(FBA_END_CODE)]
    units = [(data[bounds[i] : bounds[i + 1]], p.frame, p.skip + 1, p.is_intra) for i, p in enumerate(result.planes)]
    return data[:first], units


def join_fba(config: bytes, payloads: list[bytes]) -> bytes:
    """The raw FBA stream back from the decoder specific info and the access units."""
    return config + b"".join(payloads) + FBA_END_CODE


def split_encoded(result: EncodeResult) -> tuple[bytes, list[tuple[bytes, int, int, bool]]]:
    """:func:`split_fba` of a stream the encoder has just made, from where it put the planes (no decode).

    Raises:
        UsageError: as :func:`split_fba`.
    """
    data, params = result.data, result.params
    if len(result.plane_bits) != len(params.plane_frames):
        return split_fba(data)
    if not all(params.plane_start_codes):
        raise UsageError("FBA carriage needs a plane start code on every plane (plane_start_codes='all')")
    starts = []
    for index, bit in enumerate(result.plane_bits):
        at = bit // 8 + 1  # the stuffing before a start code is 1..8 bits and ends on a byte boundary
        if data[at : at + 4] != FBA_PLANE_START:
            raise UsageError(f"no plane start code where plane {index} begins (byte {at})")
        starts.append(at)
    if not data.endswith(FBA_END_CODE):
        raise UsageError("the FBA stream does not end with visual_object_sequence_end_code")
    first = data.find(FBA_OBJECT_START)
    bounds = [first] + starts[1:] + [len(data) - len(FBA_END_CODE)]
    frames = [*params.plane_frames, params.num_frames]
    units = [
        (data[bounds[i] : bounds[i + 1]], frames[i], frames[i + 1] - frames[i], params.intra[i])
        for i in range(len(starts))
    ]
    return data[:first], units


def _fba_units(result: EncodeResult, fps: Fraction) -> tuple[bytes, tuple[AccessUnit, ...]]:
    config, parts = split_encoded(result)
    tick = Fraction(fps.denominator, fps.numerator)
    units = tuple(
        AccessUnit("fba", frame, frame, frames, tick, intra, payload) for payload, frame, frames, intra in parts
    )
    return config, units


def _ttsi_units(stream: TtsiStream) -> tuple[AccessUnit, ...]:
    return tuple(
        AccessUnit("ttsi", au.start_ms, au.start_ms, au.duration_ms, MS, True, au.payload) for au in stream.access_units
    )


def _timeline_units(stream: TimelineStream) -> tuple[AccessUnit, ...]:
    return tuple(
        AccessUnit("timeline", au.start_ms, au.start_ms, au.duration_ms, MS, True, au.payload)
        for au in stream.access_units
    )


def encode_table(table: FapTable, fba: EncoderOptions | None = None) -> Encoded:
    """A FAP table alone: the FAP stream, no TTSI."""
    result = encode_stream(table, _carriage(fba or EncoderOptions()))
    config, units = _fba_units(result, table.fps)
    return Encoded(table.fps, result, config, units, VttsParams(ConverterOptions(fps=table.fps)))


def encode_script(
    script: Script,
    options: VttsOptions | None = None,
    timeline: Timeline | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Encoded:
    """Speak (unless ``timeline`` is given), convert, and code both streams.

    Raises:
        SpeechError, InputError, UsageError: from the stages.
    """
    options = options or VttsOptions()
    synthesis = None
    if timeline is None:
        synthesis = synthesize(script, voice=options.voice, rate=options.rate, pitch=options.pitch, progress=progress)
        timeline = synthesis.timeline
    conversion = convert(script, timeline, options.converter)
    result = encode_stream(conversion.table, _carriage(options.fba))
    config, fba_units = _fba_units(result, options.converter.fps)
    ttsi = encode_ttsi(script, timeline, options.ttsi)
    carried = encode_timeline(script, timeline) if options.timeline else None
    params = VttsParams.for_timeline(options.converter, timeline)  # an error names the timeline's file
    return Encoded(
        options.converter.fps,
        result,
        config,
        fba_units,
        params,
        script,
        timeline,
        synthesis,
        conversion,
        ttsi,
        _ttsi_units(ttsi),
        carried,
        _timeline_units(carried) if carried else (),
    )


def _tracks(encoded: Encoded, fba_entry: str = "mp4v", fap_stream: bool = True) -> list[TrackSpec]:
    tracks = []
    if encoded.ttsi is not None:
        tracks.append(
            TrackSpec("ttsi", 1, encoded.ttsi.config_bytes, list(encoded.ttsi_units), language="und", sample_rate=22050)
        )
    elif not fap_stream:
        raise UsageError("without its FAP stream the container would be empty: a FAP table has no TTSI stream")
    if fap_stream:
        tracks.append(TrackSpec("fba", 2, encoded.fba_config, list(encoded.fba_units), visual_entry=fba_entry))
    if encoded.timeline_stream is not None:
        tracks.append(TrackSpec("timeline", 3, encoded.timeline_stream.config_bytes, list(encoded.timeline_units)))
    return tracks


def mp4_bytes(encoded: Encoded, fba_entry: str = "mp4v", *, fap_stream: bool = True) -> bytes:
    """The MP4 file: a TTSI track (if any) and the FAP track, with the VTTS parameters in moov/udta.

    ``fba_entry`` is the FAP track's sample entry: ``mp4v`` (a VisualSampleEntry: mediainfo decodes its FBA
    visual object) or ``mp4s`` (an MpegSampleEntry: ffmpeg copies its access units with ``-f data``).
    ``fap_stream=False`` leaves the FAP track out: the paper's transmission, where the TTSI stream alone
    drives the face (the decoder has only its VTTS path).

    Raises:
        UsageError: ``fap_stream=False`` for an encoding without a TTSI stream.
    """
    return write_mp4(_tracks(encoded, fba_entry, fap_stream), user_data=[(USER_DATA_KEY, encoded.params.to_bytes())])


def _streams(encoded: Encoded, fap_stream: bool = True) -> list[FlexMuxStream]:
    return [
        FlexMuxStream.for_units(t.kind, i + 1, t.decoder_specific_info, t.access_units)
        for i, t in enumerate(_tracks(encoded, fap_stream=fap_stream))
    ]


def write_flexmux_stream(encoded: Encoded, out: BinaryIO, *, fap_stream: bool = True) -> None:
    """Write the FlexMux stream to ``out``, flushing after every access unit (for pipes).

    Raises:
        UsageError: as :func:`mp4_bytes`.
    """
    streams = _streams(encoded, fap_stream)
    with FlexMuxWriter(out, streams, user_data=[(USER_DATA_KEY, encoded.params.to_bytes())]) as w:
        for unit in interleave([encoded.ttsi_units, encoded.timeline_units, encoded.fba_units if fap_stream else ()]):
            w.write_au(unit)


def flexmux_bytes(encoded: Encoded, *, fap_stream: bool = True) -> bytes:
    out = io.BytesIO()
    write_flexmux_stream(encoded, out, fap_stream=fap_stream)
    return out.getvalue()
