"""FlexMux streams (ISO/IEC 14496-1 FlexMux tool, simple mode) of SL packets, for pipes and sockets.

A FlexMux packet in simple mode is ``index`` (8 bits), ``length`` (8 bits) and ``length`` bytes of payload,
here always one SL packet (14496-1 §7.3.2: SL packet = SL packet header + SL packet payload).  With at most
255 bytes per packet, an access unit is split over several SL packets marked with accessUnitStartFlag and
accessUnitEndFlag.

The SL packet header of every media stream follows one custom SLConfigDescriptor (predefined 0x00, chosen
here): useAccessUnitStartFlag, useAccessUnitEndFlag, useRandomAccessPointFlag, useTimeStampsFlag = 1,
timeStampResolution = the stream's clock (1000 Hz for TTSI and the timeline; e.g. 30000 Hz for FBA at
30000/1001 fps), timeStampLength 32, AU_seqNumLength 8 (so that a lost access unit is noticed), everything
else 0, and durationFlag = 1 with accessUnitDuration = the stream's usual duration when it has one below
2^16.  Each access unit carries its compositionTimeStamp, and its decodingTimeStamp only when that differs
(DTS = CTS when absent, §7.3.2.4 semantics).  A first SL packet header is 6 bytes (10 with a DTS), a
continuation 1.

Stream preamble and control channel (a project decision; MPEG-4 would carry the ES_Descriptors in an
object descriptor stream announced by an initial object descriptor, which a pipe has no room for):
FlexMux index 0 carries control messages, each an "access unit" of SL packets with only the start and end
flags (a 1-byte header).  A message is a type byte and a body:

* ``0x01`` header: ``"M4FX"``, version 1, the number of streams (1 byte).  It is the first message.
* ``0x02`` stream: its FlexMux index (1..237), then its ES_Descriptor (ES_ID = the index, OTI/streamType
  as in MP4, the decoder specific info, the custom SLConfigDescriptor above).  At most one stream of each
  kind: TTSI, FBA and the private timeline (OTI 0xC0, streamType 0x20, DSI starting ``m4ft``).  One per stream, right
  after the header message; the reader yields a :class:`FlexMuxHeader` after the last one.
* ``0x03`` duration: a FlexMux index and a 32-bit duration (stream ticks) for the *next* access unit on that
  index, sent only when it differs from the SLConfigDescriptor's accessUnitDuration (SL headers carry no
  per-unit duration).
* ``0x05`` user data: a 4-character key and bytes (e.g. ``m4fa``, the encoder's VTTS parameters), between
  the header message and the stream messages; the reader hands them over in :class:`FlexMuxHeader`.
* ``0x04`` end: the stream is complete.  A reader treats end of input without it as truncation, so every
  cut stream is an error (the units read before the cut have been yielded by then).

Access units of all streams are written in decoding order; the reader checks that order, the sequence
numbers, that the packets of one unit are not interrupted by the start of another, and that a unit does
not grow past :data:`MAX_AU_BYTES`.  It reads exactly the bytes of one FlexMux packet at a time and yields
each unit as soon as its last packet has arrived, so it works on a pipe while the writer is still writing.

* :mod:`.model`: the constants, the control messages and :class:`FlexMuxStream`, :class:`FlexMuxHeader`.
* :mod:`.sl`: SL packet headers and the FlexMux packets of one access unit.
* :mod:`.writer`: :class:`FlexMuxWriter`, :class:`StreamingFlexMux` (units in decoding order as they are
  made), :func:`write_flexmux`.
* :mod:`.reader`: :func:`iter_flexmux`, :func:`read_flexmux`.
"""

from .model import CONTROL_INDEX, MAX_AU_BYTES, MAX_INDEX, TIME_STAMP_LENGTH, FlexMuxEvent, FlexMuxHeader, FlexMuxStream
from .reader import iter_flexmux, read_flexmux
from .writer import FlexMuxWriter, StreamingFlexMux, write_flexmux

__all__ = [
    "CONTROL_INDEX",
    "MAX_AU_BYTES",
    "MAX_INDEX",
    "TIME_STAMP_LENGTH",
    "FlexMuxEvent",
    "FlexMuxHeader",
    "FlexMuxStream",
    "FlexMuxWriter",
    "StreamingFlexMux",
    "iter_flexmux",
    "read_flexmux",
    "write_flexmux",
]
