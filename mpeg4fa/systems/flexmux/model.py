"""Constants, control messages and stream descriptions of mpeg4fa's FlexMux streams.

The format is described in :mod:`mpeg4fa.systems.flexmux`; :mod:`.writer` and :mod:`.reader` share these.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import construct as cs

from ...errors import InputError, UsageError
from ..access_unit import AccessUnit, StreamKind
from ..descriptors import DecoderConfigDescriptor, ESDescriptor, SLConfigDescriptor
from ..kinds import STREAM_IDS

__all__ = [
    "AU_SEQ_NUM_LENGTH",
    "CONTROL",
    "CONTROL_INDEX",
    "CONTROL_SL",
    "MAGIC",
    "MAX_AU_BYTES",
    "MAX_INDEX",
    "MAX_USER_DATA_BYTES",
    "MSG_DURATION",
    "MSG_END",
    "MSG_HEADER",
    "MSG_STREAM",
    "MSG_USER_DATA",
    "PACKET",
    "STREAM_IDS",
    "TIME_STAMP_LENGTH",
    "VERSION",
    "FlexMuxEvent",
    "FlexMuxHeader",
    "FlexMuxStream",
]

CONTROL_INDEX = 0
MAX_INDEX = 237
"""Media streams use FlexMux indices 1..237; 240..255 select MuxCode mode and 238/239 are left alone."""

MAX_AU_BYTES = 1 << 24
"""A reader refuses an access unit larger than this (16 MiB), so a bad stream cannot exhaust memory."""

MAX_USER_DATA_BYTES = 1 << 20
"""A reader refuses user data messages of more than this (1 MiB) in all: they are kept until the stream
header is complete, and a stream from a pipe has no length to bound them by (a project cap; mpeg4fa
writes one message of about 500 bytes, the VTTS parameters)."""

TIME_STAMP_LENGTH = 32
AU_SEQ_NUM_LENGTH = 8
MAGIC = b"M4FX"
VERSION = 1
MSG_HEADER, MSG_STREAM, MSG_DURATION, MSG_END, MSG_USER_DATA = 0x01, 0x02, 0x03, 0x04, 0x05

PACKET = cs.Struct("index" / cs.Int8ub, "payload" / cs.Prefixed(cs.Int8ub, cs.GreedyBytes))
CONTROL = cs.Struct(
    "type" / cs.Int8ub,
    "body"
    / cs.Switch(
        cs.this.type,
        {
            MSG_HEADER: cs.Struct(
                "magic" / cs.Const(MAGIC), "version" / cs.Int8ub, "stream_count" / cs.Int8ub, cs.Terminated
            ),
            MSG_STREAM: cs.Struct("index" / cs.Int8ub, "es_descriptor" / cs.GreedyBytes),
            MSG_DURATION: cs.Struct("index" / cs.Int8ub, "duration" / cs.Int32ub, cs.Terminated),
            MSG_END: cs.Struct(cs.Terminated),
            MSG_USER_DATA: cs.Struct("key" / cs.Bytes(4), "payload" / cs.GreedyBytes),
        },
        default=cs.Error,
    ),
)
CONTROL_SL = SLConfigDescriptor(0, use_access_unit_start_flag=True, use_access_unit_end_flag=True)
"""The fixed, never transmitted SL configuration of index 0: start and end flags only (a 1-byte header)."""


@dataclass(frozen=True, slots=True)
class FlexMuxStream:
    """One elementary stream of a FlexMux stream.

    Attributes:
        kind: ``"ttsi"``, ``"fba"`` or ``"timeline"`` (one stream of each kind at most).
        index: its FlexMux channel, 1..237.
        timescale: timeStampResolution in Hz; access units are read back on ``Fraction(1, timescale)``.
        decoder_specific_info: as for MP4 (AudioSpecificConfig; VOS/VO headers; ``m4ft`` + the timeline
            codec's bytes).
        default_duration: the duration most units have (ticks, < 2^16), sent once in the SLConfigDescriptor;
            units with another duration get a duration message.  None: every unit gets one.
    """

    kind: StreamKind
    index: int
    timescale: int
    decoder_specific_info: bytes
    default_duration: int | None = None

    @property
    def time_base(self) -> Fraction:
        return Fraction(1, self.timescale)

    @classmethod
    def for_units(
        cls,
        kind: StreamKind,
        index: int,
        decoder_specific_info: bytes,
        units: Sequence[AccessUnit],
        timescale: int | None = None,
    ) -> FlexMuxStream:
        """A description fitted to ``units``: their time base's clock, their commonest duration."""
        if timescale is None:
            if not units:
                raise UsageError(f"no {kind} access units to take a timescale from: give it")
            timescale = units[0].time_base.denominator
        tick = Fraction(1, timescale)
        counts: dict[int, int] = {}
        for au in units:
            d = au.rescale(tick).duration
            counts[d] = counts.get(d, 0) + 1
        common = sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))
        default = common[0][0] if common and common[0][0] < 1 << 16 else None
        return cls(kind, index, timescale, decoder_specific_info, default)

    @classmethod
    def for_clock(
        cls,
        kind: StreamKind,
        index: int,
        decoder_specific_info: bytes,
        time_base: Fraction,
        usual_duration: int | None = None,
    ) -> FlexMuxStream:
        """A description made before any unit exists (a streaming encoder writes the header first).

        Args:
            time_base: the units' clock in seconds per tick: 1/1000 for TTSI and the timeline, 1/fps for FBA.
                The stream's timescale is its denominator, as :meth:`for_units` takes it from the units.
            usual_duration: the duration, in ``time_base`` ticks, most units will have, sent once in the
                SLConfigDescriptor (FBA: 1, one frame); None: every unit gets a duration message (TTSI and
                the timeline, whose units last a sentence).
        """
        default = None if usual_duration is None else usual_duration * time_base.numerator
        if default is not None and default >= 1 << 16:
            default = None
        return cls(kind, index, time_base.denominator, decoder_specific_info, default)

    def sl_config(self) -> SLConfigDescriptor:
        """The custom SLConfigDescriptor of this stream's SL packet headers (see :mod:`mpeg4fa.systems.flexmux`)."""
        has_default = self.default_duration is not None
        return SLConfigDescriptor(
            0,
            use_access_unit_start_flag=True,
            use_access_unit_end_flag=True,
            use_random_access_point_flag=True,
            use_time_stamps_flag=True,
            duration_flag=has_default,
            time_stamp_resolution=self.timescale,
            time_stamp_length=TIME_STAMP_LENGTH,
            au_seq_num_length=AU_SEQ_NUM_LENGTH,
            time_scale=self.timescale if has_default else 0,
            access_unit_duration=self.default_duration or 0,
            composition_unit_duration=self.default_duration or 0,
        )

    def es_descriptor(self) -> ESDescriptor:
        oti, stream_type = STREAM_IDS[self.kind]
        return ESDescriptor(
            self.index,
            DecoderConfigDescriptor(oti, stream_type, self.decoder_specific_info),
            self.sl_config(),
        )


@dataclass(frozen=True, slots=True)
class FlexMuxHeader:
    """The first event of :func:`iter_flexmux`: every stream the FlexMux stream carries."""

    streams: tuple[FlexMuxStream, ...]
    source: str | None = None
    user_data: tuple[tuple[str, bytes], ...] = ()

    def stream(self, kind: StreamKind) -> FlexMuxStream:
        """The stream of ``kind``.

        Raises:
            InputError: there is none.
        """
        for s in self.streams:
            if s.kind == kind:
                return s
        have = ", ".join(f"{s.kind} on index {s.index}" for s in self.streams) or "none"
        raise InputError(
            f"the FlexMux stream has no {kind} stream",
            source=self.source,
            path=("flexmux",),
            hint=f"streams: {have}",
        )


FlexMuxEvent = FlexMuxHeader | AccessUnit
