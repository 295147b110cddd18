"""FBA elementary stream -> FapTable: the decoder's public names (the decoder is in :mod:`.stream_decoder`)."""

from .stream_decoder import (
    DecodeResult,
    IncrementalDecoder,
    PlaneInfo,
    Unsent,
    decode,
    decode_table,
    frames_from_planes,
    reconstruct,
)

__all__ = [
    "DecodeResult",
    "IncrementalDecoder",
    "PlaneInfo",
    "Unsent",
    "decode",
    "decode_table",
    "frames_from_planes",
    "reconstruct",
]
