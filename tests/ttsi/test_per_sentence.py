"""One sentence at a time: encode_ttsi_sentence gives the batch encoder's bytes (pinned from the encoder
before it became a loop over it) with sentences as the streaming reader gives them."""

from __future__ import annotations

import pytest

from mpeg4fa.codecs.ttsi import TtsiOptions, decode_ttsi, encode_ttsi, encode_ttsi_sentence, ttsi_config
from mpeg4fa.codecs.ttsi.syntax import write_audio_specific_config
from mpeg4fa.errors import UsageError
from mpeg4fa.script import Script, Sentence, parse_script
from mpeg4fa.script.incremental import iter_sentences
from mpeg4fa.timing import PhonemeTiming, Timeline
from tests.ttsi.test_ttsi import _timeline

TEXT = "Hello <FAP 3 100 200> world. <PAUSE 300> Two <FAP 2 (1) 40 500>words!"
OPTIONS = TtsiOptions(prosody=True, lip_shapes=True, gender=1, age=3, speech_rate=4)
# written by encode_ttsi before it was rewritten as a loop over encode_ttsi_sentence (voice "de")
CONFIG = "638804155f40"
UNITS = [
    (
        (
            "0016803890cad8d8de40788c82a0406640626060406460607c40eedee4d8c85d005006e5c43090369065c4309036902f81400f01"
            "780f03200a000014005002008c1400ea02012600"
        ),
        0,
        247,
    ),
    ("006258", 247, 300),
    (
        (
            "00968034a8eede40788c82a040644062406860406a60607ceedee4c8e643005006e5c43090369065c4309036902f81b00f01e80f"
            "03200a000014006c0200a814012202015e00"
        ),
        547,
        275,
    ),
]


def streamed_example() -> tuple[Script, Timeline, list[list[PhonemeTiming]], list[Sentence]]:
    """TEXT parsed, a timeline for it, its phonemes by sentence, and the sentences as the streaming reader
    gives them fed a character at a time."""
    script = parse_script(TEXT)
    timeline = _timeline(script)
    return script, timeline, timeline.phonemes_by_sentence(), list(iter_sentences(list(TEXT)))


def test_each_sentence_alone_gives_the_pinned_units() -> None:
    script, timeline, groups, sentences = streamed_example()
    config = ttsi_config(OPTIONS, voice="de")
    assert write_audio_specific_config(config).hex() == CONFIG
    got = []
    for sentence in sentences:
        timing = timeline.sentences[sentence.index]
        units = encode_ttsi_sentence(
            config, sentence, (timing.start_ms, timing.end_ms), groups[sentence.index], OPTIONS
        )
        got += [(u.payload.hex(), u.start_ms, u.duration_ms) for u in units]
    assert got == UNITS
    batch = encode_ttsi(script, timeline, OPTIONS)
    assert [(u.payload.hex(), u.start_ms, u.duration_ms) for u in batch.access_units] == UNITS


def test_units_of_sentences_encoded_apart_decode_as_the_script() -> None:
    script = parse_script("One <FAP 3 10 0>. " + "long words here " * 400 + "end. <PAUSE 5000> Last.")
    config = ttsi_config()
    units = [u for s in script.sentences for u in encode_ttsi_sentence(config, s)]
    assert len(units) > len(script.sentences)  # a text over 4095 bytes and a pause over 4095 ms were split
    decoded = decode_ttsi(write_audio_specific_config(config), [u.payload for u in units])
    assert [(s.marked_text(), s.pause_ms) for s in decoded.script.sentences] == [
        (s.marked_text(), s.pause_ms) for s in script.sentences
    ]


def test_prosody_needs_the_timing() -> None:
    sentence = parse_script("Hi.").sentences[0]
    with pytest.raises(UsageError, match="need the timeline"):
        encode_ttsi_sentence(ttsi_config(OPTIONS), sentence, None, (), OPTIONS)
