"""One sentence at a time: encode_timeline_sentence gives the batch encoder's bytes (pinned from the encoder
before it became a loop over it); a unit needs the start of the sentence after it (Gap_After)."""

from __future__ import annotations

import pytest

from mpeg4fa.codecs.timeline import TimelineDecoder, encode_timeline, encode_timeline_sentence
from mpeg4fa.codecs.timeline.syntax import write_timeline_config
from mpeg4fa.errors import InputError, UsageError
from mpeg4fa.script import parse_script
from mpeg4fa.timing import SentenceTiming
from tests.ttsi.test_per_sentence import streamed_example

# TEXT of tests/ttsi/test_per_sentence.py, written by encode_timeline before it was rewritten as a loop over encode_timeline_sentence
UNITS = [
    (
        "003000000000000000f7000000000005002803cb8861001e016d002f03cb8861001e016d0064000002000000460046009300010046",
        0,
        247,
    ),
    ("0070000000f70000012c000000000001012c0000000000", 247, 300),
    (
        "00b00000022300000113000000000005003603cb8861001e016d003d03cb8861001e016d006400000200000054005400af00010054",
        547,
        275,
    ),
]


def test_each_sentence_alone_gives_the_pinned_units() -> None:
    script, timeline, groups, sentences = streamed_example()
    marks = {b.index: b.time_ms for b in timeline.bookmarks}
    got = []
    decoder = TimelineDecoder(write_timeline_config())
    for s in sentences:
        following = timeline.sentences[s.index + 1].start_ms if s.index + 1 < 3 else timeline.duration_ms
        words = [timeline.words[w.index] for w in s.words]
        unit = encode_timeline_sentence(s, timeline.sentences[s.index], groups[s.index], words, marks, following)
        decoder.push(unit.payload)  # the streaming decoder's checks: order, continuity
        got.append((unit.payload.hex(), unit.start_ms, unit.duration_ms))
    assert got == UNITS
    assert [
        (u.payload.hex(), u.start_ms, u.duration_ms) for u in encode_timeline(script, timeline).access_units
    ] == UNITS
    assert decoder.timeline(script).phonemes == timeline.phonemes


def test_gap_after_is_where_the_next_sentence_starts() -> None:
    """A unit cannot be written before the next sentence's start is known: a wrong guess breaks the chain."""
    script = parse_script("One. Two.")
    one, two = script.sentences
    decoder = TimelineDecoder(write_timeline_config())
    decoder.push(encode_timeline_sentence(one, SentenceTiming(0, 0, 100), (), None, {}, 100).payload)
    later = encode_timeline_sentence(two, SentenceTiming(1, 130, 200), (), None, {}, 200)
    with pytest.raises(InputError, match="previous one and its gap end at 100 ms"):
        decoder.push(later.payload)
    decoder = TimelineDecoder(write_timeline_config())
    decoder.push(encode_timeline_sentence(one, SentenceTiming(0, 0, 100), (), None, {}, 130).payload)
    decoder.push(later.payload)  # a gap of 30 ms, told with the first unit
    with pytest.raises(UsageError, match="gap after the sentence"):
        encode_timeline_sentence(one, SentenceTiming(0, 0, 100), (), None, {}, 90)
