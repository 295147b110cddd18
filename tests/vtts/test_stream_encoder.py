"""The streaming encoder (issue 19): a script encoded sentence by sentence as it arrives.

Its TTSI and timeline units, converter table and m4fa parameters must be the batch encoder's; its FAP
stream differs only in the plane pattern, so the decoder's VTTS path must equal its FAP path bit for bit;
through pipes it must emit a sentence's units before its input ends.
"""

from __future__ import annotations

import io
import threading
from pathlib import Path

import pytest

from mpeg4fa.codecs.fba import EncoderOptions
from mpeg4fa.converter import ConverterOptions
from mpeg4fa.errors import InputError, ScriptError, UsageError
from mpeg4fa.script import parse_script
from mpeg4fa.systems import AccessUnit, FlexMuxHeader, iter_flexmux
from mpeg4fa.vtts.decoder import demux, fap_path, vtts_path
from mpeg4fa.vtts.encoder import VttsOptions, encode_script, flexmux_bytes
from mpeg4fa.vtts.stream_encoder import encode_streaming
from tests.cli_run import run_mpeg4fa
from tests.vtts.live import popen_mpeg4fa

SCRIPTS = [
    "Hello <FAP 2 1 40 300> there. How are <FAP 31 120 200> you today? <PAUSE 250> Fine, thanks!",
    "One sentence only, with a bookmark at its end. <FAP 2 3 63 400>",
    "Bonjour <FAP 2 1 40 300> tout le monde. Comment allez-vous?",
]


def _streamed(text: str, options: VttsOptions | None = None, *, fap_stream: bool = True) -> bytes:
    out = io.BytesIO()
    encode_streaming(io.BytesIO(text.encode()), out, options, fap_stream=fap_stream)
    return out.getvalue()


@pytest.mark.parametrize("text", SCRIPTS, ids=["english", "trailing-bookmark", "french"])
def test_streamed_encode_carries_what_the_batch_encoder_carries(text: str) -> None:
    options = VttsOptions(voice="fr" if text.startswith("Bonjour") else "en-us")
    streamed = demux(_streamed(text, options))
    batch_encoded = encode_script(parse_script(text), options)
    batch = demux(flexmux_bytes(batch_encoded))
    assert [u.payload for u in streamed.ttsi_units] == [u.payload for u in batch.ttsi_units]
    assert [(u.dts, u.duration) for u in streamed.ttsi_units] == [(u.dts, u.duration) for u in batch.ttsi_units]
    assert [u.payload for u in streamed.timeline_units] == [u.payload for u in batch.timeline_units]
    assert streamed.params == batch.params
    fap = fap_path(streamed)
    vtts = vtts_path(streamed, fap=fap)
    assert vtts.raw == batch_encoded.table  # the converter's table: the batch encoder's
    assert vtts.table == fap.table  # both decoding paths agree on the streamed FAP stream
    assert vtts_path(streamed, fap=fap, timing="tts").table == fap.table
    assert sum(u.random_access for u in streamed.fba_units) >= len(parse_script(text).sentences) - 1


def test_without_the_fap_stream_or_the_timeline() -> None:
    text = SCRIPTS[0]
    ttsi_only = demux(_streamed(text, VttsOptions(timeline=False), fap_stream=False))
    assert ttsi_only.fba_config is None and ttsi_only.timeline_config is None
    batch = encode_script(parse_script(text), VttsOptions(timeline=False))
    assert vtts_path(ttsi_only).table == vtts_path(demux(flexmux_bytes(batch, fap_stream=False))).table


def test_options_the_stream_cannot_follow_and_scripts_without_speech() -> None:
    with pytest.raises(InputError, match="no words to speak"):
        _streamed("")
    with pytest.raises(ScriptError, match="FAP numbers"):
        _streamed("Hello <FAP 99 1 40 300> there.")
    out = io.BytesIO()
    with pytest.raises(UsageError):
        encode_streaming(io.BytesIO(b"Hi."), out, VttsOptions(fba=EncoderOptions(time_codes=True)))
    assert out.getvalue() == b""  # refused before anything was written
    out = io.BytesIO()
    with pytest.raises(UsageError, match="presence"):  # 0.1.0's rule needs the whole script first
        encode_streaming(
            io.BytesIO(b"Hi. <FAP 2 1 40 300> Ho."), out, VttsOptions(converter=ConverterOptions(presence="script"))
        )
    assert out.getvalue() == b""


def test_the_pipeline_of_the_issue_through_pipes(tmp_path: Path) -> None:
    """printf 'Hello <FAP 2 1 40 300> there.\\n' | mpeg4fa encode - ... -o - | mpeg4fa decode - --path vtts ..."""
    encode = popen_mpeg4fa("encode", "-", "--container", "flexmux", "-o", "-", "-q", cwd=tmp_path)
    assert encode.stdin is not None and encode.stdout is not None
    decoder = popen_mpeg4fa(
        "decode", "-", "--path", "vtts", "-o", "-", "--audio", "a.wav", "-q", cwd=tmp_path, stdin=encode.stdout
    )
    encode.stdout.close()  # the decoder holds the pipe now
    encode.stdin.write(b"Hello <FAP 2 1 40 300> there.\n")
    encode.stdin.close()
    table_text, _ = decoder.communicate(timeout=120)
    assert encode.wait(60) == 0 and decoder.returncode == 0
    data = _streamed("Hello <FAP 2 1 40 300> there.\n")
    batch = vtts_path(demux(data), audio=True)
    lines = table_text.decode().splitlines()
    assert len(lines) == 1 + 2 * batch.table.num_frames and batch.table.num_frames > 20
    assert batch.synthesis is not None and (tmp_path / "a.wav").read_bytes() == batch.synthesis.wav()


def test_units_go_out_before_the_script_ends(tmp_path: Path) -> None:
    """Fed a sentence at a time, the encoder writes each sentence's access units while its input is open."""
    sentences = [b"One <FAP 2 1 40 300> two three. ", b"Four five six. ", b"Seven eight nine. ", b"Ten. "]
    proc = popen_mpeg4fa("encode", "-", "--container", "flexmux", "-o", "-", "-q", cwd=tmp_path)
    assert proc.stdin is not None and proc.stdout is not None
    units: list[AccessUnit] = []
    grew = threading.Condition()

    def read() -> None:
        assert proc.stdout is not None
        for event in iter_flexmux(proc.stdout, "<encoder>"):
            if isinstance(event, FlexMuxHeader):
                continue
            with grew:
                units.append(event)
                grew.notify_all()

    reader = threading.Thread(target=read)
    reader.start()
    try:
        proc.stdin.write(sentences[0])
        proc.stdin.flush()
        for piece in sentences[1:]:
            with grew:
                before = sum(u.stream == "ttsi" for u in units)
            proc.stdin.write(piece)  # the sentence before is complete once this one's first word is there
            proc.stdin.flush()
            with grew:
                more = grew.wait_for(lambda n=before: sum(u.stream == "ttsi" for u in units) > n, timeout=120)  # type: ignore[misc]
            assert more, "no sentence went out before the script ended"
    finally:
        proc.stdin.close()
        reader.join(120)
    assert proc.wait(60) == 0
    assert sum(u.stream == "ttsi" for u in units) == 4 and any(u.stream == "fba" for u in units)


def test_the_command_line_refuses_what_cannot_stream(tmp_path: Path) -> None:
    run = run_mpeg4fa("encode", "-", "--container", "flexmux", "-o", "-", "--time-codes", cwd=tmp_path, stdin=b"Hi.")
    assert run.returncode == 2 and b"--time-codes" in run.stderr and run.stdout == b""
    empty = run_mpeg4fa("encode", "-", "--container", "flexmux", "-o", "-", cwd=tmp_path, stdin=b"   ")
    assert empty.returncode == 1 and empty.stdout == b"" and b"no words to speak" in empty.stderr
    table = b"2.1 t 25 1\n" + b"1 " + b"0 " * 67 + b"\n0 3 4 50 1\n"
    as_table = run_mpeg4fa("encode", "-", "--container", "flexmux", "-o", "-", cwd=tmp_path, stdin=table)
    assert as_table.returncode == 0, as_table.stderr  # a table on stdin: the batch path, as before
    assert demux(as_table.stdout).ttsi_config is None
