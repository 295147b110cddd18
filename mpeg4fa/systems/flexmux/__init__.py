"""FlexMux streams (ISO/IEC 14496-1 FlexMux tool, simple mode) of SL packets, for pipes and sockets."""

from .reader import (
    CONTROL_INDEX,
    MAX_AU_BYTES,
    MAX_INDEX,
    TIME_STAMP_LENGTH,
    FlexMuxEvent,
    FlexMuxHeader,
    FlexMuxStream,
    FlexMuxWriter,
    iter_flexmux,
    read_flexmux,
    write_flexmux,
)

__all__ = [
    "CONTROL_INDEX",
    "MAX_AU_BYTES",
    "MAX_INDEX",
    "TIME_STAMP_LENGTH",
    "FlexMuxEvent",
    "FlexMuxHeader",
    "FlexMuxStream",
    "FlexMuxWriter",
    "iter_flexmux",
    "read_flexmux",
    "write_flexmux",
]
