"""The timeline stream: mpeg4fa's private elementary stream of phoneme, word and bookmark times, one access
unit per sentence beside the TTSI stream (spec_notes.md, "Timeline stream")."""

from .stream import (
    TIMELINE_ENGINE,
    TimelineAccessUnit,
    TimelineDecoder,
    TimelineStream,
    carried_view,
    decode_timeline,
    encode_timeline,
    encode_timeline_sentence,
)
from .syntax import MAGIC, TimelineSentence, read_timeline_config, read_timeline_sentence

__all__ = [
    "MAGIC",
    "TIMELINE_ENGINE",
    "TimelineAccessUnit",
    "TimelineDecoder",
    "TimelineSentence",
    "TimelineStream",
    "carried_view",
    "decode_timeline",
    "encode_timeline",
    "encode_timeline_sentence",
    "read_timeline_config",
    "read_timeline_sentence",
]
