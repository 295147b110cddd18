"""The conventional FAP stream: MPEG-4 FBA (ISO/IEC 14496-2 face object) elementary streams (.fba).

Syntax, quantisation and the adaptive arithmetic coder are reconstructed from public implementations
derived from the MPEG-4 reference software (shared/reference/fba.md); where that reconstruction is
unverified against the standard, spec_notes.md ("FAP elementary stream (FBA)") says so.
Only the predictive coding mode exists here: DCT coding (coding_type 1) and body animation planes are
rejected as unsupported.
"""

from .decoder import DecodeResult, PlaneInfo, PlaneRecords, decode, decode_table, reconstruct
from .encoder import EncodeResult, SegmentSpans, encode, encode_stream
from .inspect import Inspection, inspect
from .params import EncoderOptions, LostRange, StreamParams
from .syntax import SyntaxElement

__all__ = [
    "DecodeResult",
    "EncodeResult",
    "EncoderOptions",
    "Inspection",
    "LostRange",
    "PlaneInfo",
    "PlaneRecords",
    "SegmentSpans",
    "StreamParams",
    "SyntaxElement",
    "decode",
    "decode_table",
    "encode",
    "encode_stream",
    "inspect",
    "reconstruct",
]
