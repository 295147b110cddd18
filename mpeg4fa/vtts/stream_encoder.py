"""Building blocks of the streaming encoder (issue 19): the FlexMux stream set up before any unit exists.

:func:`encoder.write_flexmux_stream` describes each stream from its finished units
(:meth:`FlexMuxStream.for_units`); a streaming encoder writes the stream header first, so it describes
them from their clocks alone (:meth:`FlexMuxStream.for_clock`) and hands the units to a
:class:`~mpeg4fa.systems.flexmux.StreamingFlexMux`, which writes each one as soon as the decoding order
(:func:`~mpeg4fa.systems.interleave`) allows.  The FlexMux indices are the batch encoder's: TTSI 1, then
the FAP stream (if carried), then the timeline (if carried).
"""

from __future__ import annotations

from fractions import Fraction
from typing import BinaryIO

from ..codecs.timeline.syntax import write_timeline_config
from ..systems import FlexMuxStream
from ..systems.flexmux import FlexMuxWriter, StreamingFlexMux
from .encoder import MS
from .params import USER_DATA_KEY, VttsParams

__all__ = ["open_streaming_flexmux", "streaming_descriptions"]


def streaming_descriptions(
    fps: Fraction, ttsi_config: bytes, fba_config: bytes | None = None, *, timeline: bool = True
) -> list[FlexMuxStream]:
    """The stream descriptions of a VTTS FlexMux stream from the frame rate and the decoder configurations.

    TTSI and the timeline run on the 1 ms clock with no usual duration (a unit lasts its sentence); the
    FAP stream on the 1/fps clock with a usual duration of one frame (a plane without skipped frames).
    ``fba_config`` None: no FAP stream (the paper's TTSI-only transmission).
    """
    streams = [FlexMuxStream.for_clock("ttsi", 1, ttsi_config, MS)]
    if fba_config is not None:
        tick = Fraction(fps.denominator, fps.numerator)
        streams.append(FlexMuxStream.for_clock("fba", len(streams) + 1, fba_config, tick, usual_duration=1))
    if timeline:
        streams.append(FlexMuxStream.for_clock("timeline", len(streams) + 1, write_timeline_config(), MS))
    return streams


def open_streaming_flexmux(
    out: BinaryIO,
    params: VttsParams,
    ttsi_config: bytes,
    fba_config: bytes | None = None,
    *,
    timeline: bool = True,
    flush: bool = True,
) -> StreamingFlexMux:
    """A :class:`StreamingFlexMux` on ``out`` with the header written: the streams of
    :func:`streaming_descriptions` at ``params``' frame rate, and ``params`` as the ``m4fa`` user data.

    Raises:
        UsageError: as :class:`~mpeg4fa.systems.flexmux.FlexMuxWriter`.
    """
    streams = streaming_descriptions(params.converter.fps, ttsi_config, fba_config, timeline=timeline)
    return StreamingFlexMux(FlexMuxWriter(out, streams, flush=flush, user_data=[(USER_DATA_KEY, params.to_bytes())]))
