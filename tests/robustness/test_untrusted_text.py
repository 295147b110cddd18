"""TTSI text is untrusted: SSML in TTS_Text is refused, and escaped it is spoken as words by the real
espeak-ng (no foreign marks, no audio, voice or break elements take effect)."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest

from mpeg4fa.cli import main
from mpeg4fa.codecs.ttsi import TtsiOptions
from mpeg4fa.codecs.ttsi.syntax import TtsSentence, read_audio_specific_config, write_tts_sentence
from mpeg4fa.errors import InputError
from mpeg4fa.script import parse_script
from mpeg4fa.speech.ssml import build_document
from mpeg4fa.systems import AccessUnit, TrackSpec, write_mp4
from mpeg4fa.vtts.decoder import demux, vtts_path
from mpeg4fa.vtts.encoder import VttsOptions, encode_script, mp4_bytes

from .readers import small_timeline

MARKUP = [
    b"<speak>hello</speak>",
    b'<audio src="/etc/passwd"/> hello',
    b'<voice name="de">hallo</voice>',
    b'hello <mark name="b0"/> there',
    b'<break time="5s"/> hello',
    b"<!DOCTYPE x [<!ENTITY e SYSTEM 'file:///etc/passwd'>]> &e;",
    b"<?xml version='1.0'?> hi",
    b"<![CDATA[x]]>",
]
ESCAPED = (
    'Say \\<speak> and \\<audio src="x.wav"/> then \\<voice name="de">, &amp; &lt; &#60; '
    '<FAP 2 1 40 200>then \\<mark name="b0"/> and \\<break time="3s"/> done.'
)


def _ttsi_only_mp4(text: bytes) -> bytes:
    script = parse_script("Hello there.")
    encoded = encode_script(script, VttsOptions(ttsi=TtsiOptions(prosody=False)), timeline=small_timeline(script))
    assert encoded.ttsi is not None
    config = encoded.ttsi.config_bytes
    payload = write_tts_sentence(read_audio_specific_config(config).tts_sequence, TtsSentence(0, text=text))
    unit = AccessUnit("ttsi", 0, 0, 1000, Fraction(1, 1000), True, payload)
    return write_mp4([TrackSpec("ttsi", 1, config, [unit], language="und", sample_rate=22050)])


@pytest.mark.parametrize("text", MARKUP, ids=[t[:14].decode() for t in MARKUP])
def test_markup_in_tts_text_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: bytes) -> None:
    data = _ttsi_only_mp4(text)
    with pytest.raises(InputError, match="TTS_Text"):
        vtts_path(demux(data), speech=True)  # refused before any speech is made
    (tmp_path / "evil.mp4").write_bytes(data)
    assert main(["decode", str(tmp_path / "evil.mp4"), "--path", "vtts", "-o", str(tmp_path / "out.fap")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("mpeg4fa: ") and "TTS_Text" in err and "Traceback" not in err
    assert not (tmp_path / "out.fap").exists()


def test_escaped_markup_is_spoken_literally_by_espeak_ng() -> None:
    script = parse_script(ESCAPED)
    for sentence in script.sentences:  # what reaches the engine: only our own mark is markup
        ssml = build_document(script, sentence).ssml
        assert ssml.count("<mark ") == len(sentence.bookmarks) and "<audio" not in ssml and "<voice" not in ssml
    encoded = encode_script(script, VttsOptions(timeline=False), timeline=small_timeline(script))
    result = vtts_path(demux(mp4_bytes(encoded)), speech=True)  # SpeechError on any foreign mark or audio
    assert result.ttsi.script.text == script.text
    assert result.synthesis is not None and not result.synthesis.unreported_bookmarks
    words = [w.text for w in result.timeline.words]
    assert words == [w.text for w in script.words]
    assert {"speak", "audio", "voice", "mark", "break", "amp", "lt"} <= set(words)
    assert [b.index for b in result.timeline.bookmarks] == [0]
    # the bookmark is where the script puts it, not at a smuggled <mark name="b0"/>
    then = script.words[script.bookmarks[0].word or 0]
    assert result.timeline.bookmarks[0].time_ms == result.timeline.words[then.index].start_ms
    # the smuggled <break time="3s"/> made no pause (espeak-ng reads "<", "/", "=" aloud, so no length check)
    assert max(p.duration_ms for p in result.timeline.phonemes if not p.symbol) < 1500
