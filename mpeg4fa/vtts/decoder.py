"""The end-to-end decoder: demultiplex, then the FAP path (decode the FAP stream) and the VTTS path (decode
TTSI -> timing -> converter -> the FAP stream's coding loop).

The VTTS path's timing comes, in ``timing="auto"``, from the timeline stream when the container carries one
(exact: the encoder's own timeline), else from mpeg4fa 0.1's TTSI prosody coding, else from the decoder's own
TTS (espeak-ng: the paper's receiver, where only text and bookmarks are sent).  ``"carried"`` insists on the
first two, ``"tts"`` on the last; the result says which it used.

Both paths give FapTables on the same frame grid.  The VTTS table goes through the same closed coding
loop as the encoder (the fap_quant and I/P plane pattern read from the FAP stream), because P planes code
the difference from the previous *reconstructed* value: plain quantisation of the converter's output is
not what the FAP path decodes.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field, replace
from fractions import Fraction

import numpy as np

from ..codecs.fba import DecodeResult, decode, reconstruct
from ..codecs.timeline import decode_timeline
from ..codecs.ttsi import DecodedTtsi, decode_ttsi, speech_rate_wpm, voice_of_language
from ..converter import convert
from ..errors import InputError, UsageError
from ..script import Script
from ..speech import Synthesis, synthesize
from ..systems import AccessUnit, FlexMuxHeader, container_kind, read_flexmux, read_mp4
from ..table.fap_table import FapTable
from ..timing.sources import ProsodySource
from ..timing.timeline import Timeline
from .encoder import FBA_PLANE_START, join_fba
from .naming import named
from .params import FLEXMUX_LOCATION, MP4_LOCATION, USER_DATA_KEY, VttsParams

__all__ = [
    "TIMING_MODES",
    "Demuxed",
    "VttsResult",
    "demux",
    "demux_flexmux",
    "fap_path",
    "named",
    "vtts_path",
]

TIMING_MODES = ("auto", "carried", "tts")
"""Where the VTTS path takes its timing from (module docstring)."""


@dataclass(frozen=True)
class Demuxed:
    container: str  # "mp4" | "flexmux"
    source: str
    fba_config: bytes | None = None
    fba_units: tuple[AccessUnit, ...] = ()
    ttsi_config: bytes | None = None
    ttsi_units: tuple[AccessUnit, ...] = ()
    params: VttsParams | None = None
    timeline_config: bytes | None = None
    timeline_units: tuple[AccessUnit, ...] = ()

    @property
    def fba_stream(self) -> bytes | None:
        """The raw FBA elementary stream, or None without a FAP track."""
        if self.fba_config is None:
            return None
        return join_fba(self.fba_config, [u.payload for u in self.fba_units])


@dataclass(frozen=True)
class VttsResult:
    table: FapTable  # after the FAP stream's coding loop (when there is a FAP stream)
    raw: FapTable  # the converter's output
    script: Script
    timeline: Timeline
    ttsi: DecodedTtsi
    synthesis: Synthesis | None = None
    notes: tuple[str, ...] = field(default=())
    timing: str = "tts"  # what timed it: "timeline" (the timeline stream), "prosody" (0.1's coding), "tts"


def _check_order(units: tuple[AccessUnit, ...], what: str, source: str) -> None:
    for a, b in itertools.pairwise(units):
        if b.dts < a.dts:
            raise InputError(f"{what} access units out of order: dts {b.dts} after {a.dts}", source=source)


def demux(data: bytes, source: str = "<input>") -> Demuxed:
    """Split an MP4 file or a FlexMux stream into its FAP and TTSI streams and the VTTS parameters.

    Raises:
        InputError: not a container mpeg4fa reads, a malformed one, or one with neither stream.
    """
    with named(source):
        return _demux(data, source)


def _demux(data: bytes, source: str) -> Demuxed:
    kind = container_kind(data)
    if kind == "mp4":
        f = read_mp4(data, source)
        found = {t.kind: t for t in f.tracks}
        raw_params = f.user_data_box(USER_DATA_KEY)
        fba, ttsi, times = found.get("fba"), found.get("ttsi"), found.get("timeline")
        out = Demuxed(
            "mp4",
            source,
            fba.decoder_specific_info if fba else None,
            tuple(fba.access_units) if fba else (),
            ttsi.decoder_specific_info if ttsi else None,
            tuple(ttsi.access_units) if ttsi else (),
            VttsParams.from_bytes(raw_params, source, MP4_LOCATION) if raw_params is not None else None,
            times.decoder_specific_info if times else None,
            tuple(times.access_units) if times else (),
        )
    elif kind == "flexmux":
        header, units = read_flexmux(data, source)
        out = demux_flexmux(header, units, source)
    else:
        raise InputError(
            "not an MP4 file or an mpeg4fa FlexMux stream",
            source=source,
            bit=0,
            hint="raw .fba and .ttsi streams are read by their own decoders",
        )
    if out.fba_config is None and out.ttsi_config is None:
        raise InputError("the container has neither a FAP (FBA) nor a TTSI stream", source=source)
    _check_order(out.fba_units, "FAP", source)
    _check_order(out.ttsi_units, "TTSI", source)
    _check_order(out.timeline_units, "timeline", source)
    return out


def demux_flexmux(header: FlexMuxHeader, units: list[AccessUnit], source: str) -> Demuxed:
    """:func:`demux` of a FlexMux stream already read (its header and access units)."""
    by_kind = {s.kind: s for s in header.streams}
    raw_params = next((v for k, v in header.user_data if k == USER_DATA_KEY), None)
    fba, ttsi, times = by_kind.get("fba"), by_kind.get("ttsi"), by_kind.get("timeline")
    return Demuxed(
        "flexmux",
        source,
        fba.decoder_specific_info if fba else None,
        tuple(u for u in units if u.stream == "fba"),
        ttsi.decoder_specific_info if ttsi else None,
        tuple(u for u in units if u.stream == "ttsi"),
        VttsParams.from_bytes(raw_params, source, FLEXMUX_LOCATION) if raw_params is not None else None,
        times.decoder_specific_info if times else None,
        tuple(u for u in units if u.stream == "timeline"),
    )


def fap_path(
    demuxed: Demuxed, *, unsent: str = "hold", lr_copy: bool = False, resync: bool = False, clamp_fap12: bool = True
) -> DecodeResult:
    """Decode the transmitted FAP stream (``clamp_fap12`` as in :func:`~mpeg4fa.codecs.fba.decode`).

    Raises:
        InputError: no FAP stream, or a malformed one.
    """
    stream = demuxed.fba_stream
    if stream is None:
        raise InputError("the container has no FAP (FBA) stream: use the VTTS path", source=demuxed.source)
    with named(demuxed.source):
        return decode(
            stream,
            source=f"{demuxed.source} (FAP stream)",
            unsent=unsent,  # type: ignore[arg-type]
            lr_copy=lr_copy,
            resync=resync,
            plane_times=plane_times(demuxed) if resync else None,
            clamp_fap12=clamp_fap12,
        )


def plane_times(demuxed: Demuxed) -> dict[int, Fraction]:
    """Where each access unit's plane start code is in the reassembled FAP stream (byte offset), and its
    presentation time in seconds from the first unit's: resynchronisation keeps a lost span in time by it
    (each unit holds one plane behind its start code; the first one after the fba_object start code)."""
    times: dict[int, Fraction] = {}
    if demuxed.fba_config is None or not demuxed.fba_units:
        return times
    at = len(demuxed.fba_config)
    first = demuxed.fba_units[0]
    for unit in demuxed.fba_units:
        code = unit.payload.find(FBA_PLANE_START)
        if code >= 0:
            times[at + code] = unit.cts * unit.time_base - first.cts * first.time_base
        at += len(unit.payload)
    return times


def _fit(table: FapTable, frames: int) -> FapTable:
    """Trim, or extend by holding the last frame, to ``frames`` frames (for a TTS whose timing differs)."""
    if table.num_frames >= frames:
        return table[:frames]
    if table.num_frames == 0:
        return FapTable.empty(table.fps, frames)
    extra = frames - table.num_frames
    mask = np.concatenate([table.mask, np.repeat(table.mask[-1:], extra, axis=0)])
    values = np.concatenate([table.values, np.repeat(table.values[-1:], extra, axis=0)])
    return FapTable(table.fps, mask, values)


def vtts_path(
    demuxed: Demuxed,
    *,
    fap: DecodeResult | None = None,
    voice: str | None = None,
    speech: bool = True,
    audio: bool = False,
    unsent: str = "hold",
    lr_copy: bool = False,
    resync: bool = False,
    timing: str = "auto",
    clamp_fap12: bool = True,
) -> VttsResult:
    """Run the VTTS path: decode TTSI, time it, convert, and code it like the FAP stream.

    A FAP stream decoded with resynchronisation (``resync``, or a ``fap`` decoded so) gives the plane
    pattern that survived: frames it lost hold in the VTTS table as on the FAP path.  When the loss leaves
    no pattern (the stream's first I plane lost, or every plane), the table is the converter's own, not
    coded; on the stream's frame grid when some plane survived (its frame rate and frame count), else on the
    encoder's (the container's parameters).  A note says which.

    Args:
        fap: the FAP path's result if already decoded (its plane pattern and frame count are used).
        voice: the espeak-ng voice when the timing must come from speech (default: the encoder's, else by
            the stream's language).
        speech: allow running espeak-ng; with False a stream without a carried timeline is an error.
        audio: synthesise the speech even when a carried timeline gives the timing (for ``--audio``).
        resync: decode the FAP stream (when ``fap`` is not given) past bad data, at the next I plane.
        timing: one of :data:`TIMING_MODES` (module docstring).
        clamp_fap12: the coding loop clamps viseme_blend and the intensities to 0..63, as the FAP path does
            by default; False keeps them as dequantised (the FAP path's ``clamp_fap12=False``).

    Raises:
        InputError: no TTSI stream, malformed data, no carried timeline with ``timing="carried"``, or none
            with ``speech`` off.
        UsageError: an unknown ``timing``.
    """
    if timing not in TIMING_MODES:
        raise UsageError(f"timing must be one of {', '.join(TIMING_MODES)}, not {timing!r}")
    if demuxed.ttsi_config is None:
        raise InputError("the container has no TTSI stream: only the FAP path can be decoded", source=demuxed.source)
    with named(demuxed.source):
        return _vtts_path(demuxed, fap, voice, speech, audio, unsent, lr_copy, resync, timing, clamp_fap12)


def _vtts_path(
    demuxed: Demuxed,
    fap: DecodeResult | None,
    voice: str | None,
    speech: bool,
    audio: bool,
    unsent: str,
    lr_copy: bool,
    resync: bool,
    timing: str,
    clamp_fap12: bool,
) -> VttsResult:
    assert demuxed.ttsi_config is not None
    ttsi = decode_ttsi(demuxed.ttsi_config, [u.payload for u in demuxed.ttsi_units], f"{demuxed.source} (TTSI)")
    params = demuxed.params or VttsParams()
    notes: list[str] = [*ttsi.notes]
    if demuxed.params is None:
        notes.append("no m4fa parameters in the container: default converter options")
    options = params.converter
    if fap is None and demuxed.fba_config is not None:
        fap = fap_path(demuxed, unsent=unsent, lr_copy=lr_copy, resync=resync, clamp_fap12=clamp_fap12)
    grid, pattern = fap, fap  # the FAP stream whose frame grid / plane pattern the VTTS table takes
    if fap is not None and fap.lost:
        lost = f"{'' if all(r.exact for r in fap.lost) else 'at least '}{sum(r.num_frames for r in fap.lost)}"
        if fap.params.num_planes:
            notes.append(
                f"the FAP stream lost {lost} frame(s): the VTTS table is coded with the plane pattern that "
                "survived (lost frames hold, as on the FAP path)"
            )
        else:  # a loss at the start: no pattern (StreamParams) begins with an I plane at frame 0
            pattern = None
            what = "its first I plane" if fap.planes else "every plane"
            if not fap.planes:
                grid = None  # nothing decoded: its frame rate was assumed, its frame count is a guess
            notes.append(
                f"the FAP stream lost {what} ({lost} frame(s)): the VTTS table is the converter's, not "
                f"coded with a plane pattern, on {'the stream' if grid else 'the encoder'}'s frame grid"
            )
    if grid is not None and grid.params.fps != options.fps:
        options = replace(options, fps=grid.params.fps)  # every other option (the rules included) kept
    carried, what = _carried_timeline(demuxed, ttsi, timing)
    if carried is None and not speech:
        raise InputError(no_speech_message(timing), source=demuxed.source)
    synthesis = None
    if carried is None or audio:
        chosen = voice or params.speech.get("voice") or voice_of_language(ttsi.language)
        rate = int(params.speech.get("rate", 0) or 0) or _stream_rate(ttsi) or 175
        pitch = int(params.speech.get("pitch", 0) or 0) or 50
        synthesis = synthesize(ttsi.script, voice=chosen, rate=rate, pitch=pitch)
        if carried is None:
            notes.append(f"timing from the decoder's TTS, espeak-ng voice {chosen} ({what})")
    if carried is not None:
        timeline, used = carried
    else:
        assert synthesis is not None
        timeline, used = synthesis.timeline, "tts"
    raw = convert(ttsi.script, timeline, options).table
    if grid is not None and raw.num_frames != grid.params.num_frames:
        notes.append(
            f"the VTTS timing gives {raw.num_frames} frames, the FAP stream {grid.params.num_frames}: "
            "fitted to the FAP stream's grid"
        )
        raw = _fit(raw, grid.params.num_frames)
    table = raw
    if pattern is not None:
        table = reconstruct(raw, pattern.params, unsent=unsent, lr_copy=lr_copy, clamp_fap12=clamp_fap12)  # type: ignore[arg-type]
    return VttsResult(table, raw, ttsi.script, timeline, ttsi, synthesis, tuple(notes), used)


def _carried_timeline(demuxed: Demuxed, ttsi: DecodedTtsi, timing: str) -> tuple[tuple[Timeline, str] | None, str]:
    """The timeline the container carries, as ``(timeline, "timeline" | "prosody")``, or None; and what it is
    (or why there is none) for the notes.

    Raises:
        InputError: a malformed timeline stream, or none with ``timing="carried"``.
    """
    if timing == "tts":
        return None, "asked for"
    if demuxed.timeline_config is not None:
        source = f"{demuxed.source} (timeline stream)"
        payloads = [u.payload for u in demuxed.timeline_units]
        timeline = decode_timeline(demuxed.timeline_config, payloads, ttsi.script, source)
        return (timeline, "timeline"), "the timeline stream"
    if ttsi.timeline is not None:
        return (ProsodySource(ttsi.timeline, demuxed.source).timeline(ttsi.script), "prosody"), "the TTSI prosody"
    if timing == "carried":
        raise InputError(
            "the container carries no timeline (no timeline stream, no mpeg4fa 0.1 TTSI prosody)",
            source=demuxed.source,
            hint="--timing-from tts (or auto) times the text with the decoder's own TTS",
        )
    return None, "no timeline stream, no mpeg4fa 0.1 TTSI prosody"


def no_speech_message(timing: str) -> str:
    """The error of a VTTS decode that needs the decoder's TTS with the speech engine switched off."""
    if timing == "tts":
        return "--timing-from tts times the text with the decoder's TTS, and speech is switched off"
    return (
        "the container carries no timeline (no timeline stream, no mpeg4fa 0.1 TTSI prosody) and speech is switched off"
    )


def _stream_rate(ttsi: DecodedTtsi) -> int | None:
    rates = [au.speech_rate for parts in ttsi.sentences for au in parts if au.speech_rate is not None]
    return speech_rate_wpm(rates[0]) if rates else None
