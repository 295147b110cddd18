"""The end-to-end encoder and decoder: containers, both decoding paths, determinism, streaming, bad input."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import threading
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.cli import main
from mpeg4fa.codecs.fba import EncoderOptions, decode, encode_stream
from mpeg4fa.codecs.fba.decoder import IncrementalDecoder
from mpeg4fa.codecs.ttsi.syntax import read_audio_specific_config, read_tts_sentence
from mpeg4fa.errors import InputError
from mpeg4fa.script import parse_script
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.table.io import read_table
from mpeg4fa.vtts.decoder import demux, fap_path, vtts_path
from mpeg4fa.vtts.encoder import VttsOptions, encode_script, encode_table, flexmux_bytes, join_fba, mp4_bytes, split_fba
from tests.hypothesis_profiles import examples
from tests.speech_cache import SpeechCache

ROOT = Path(__file__).resolve().parents[2]
HELLO = ROOT / "examples" / "hello.txt"
CLI = [sys.executable, "-m", "mpeg4fa"]


@st.composite
def _tables(draw):  # type: ignore[no-untyped-def]
    n = draw(st.integers(1, 60))
    fps = draw(st.sampled_from([Fraction(25), Fraction(30000, 1001), Fraction(10)]))
    frames = []
    for k in range(n):
        frame = {1: (draw(st.integers(0, 14)), draw(st.integers(0, 14)), draw(st.integers(0, 63)), 0)}
        if draw(st.booleans()):
            frame[3] = draw(st.integers(0, 800))
        frame[48] = draw(st.integers(-5000, 5000))
        frames.append(frame)
    return FapTable.from_frames(fps, frames)


@settings(max_examples=examples(60), deadline=None)
@given(_tables(), st.integers(1, 3), st.booleans())
def test_carriage_splits_and_joins_exactly_and_both_containers_round_trip(table, quant, skip) -> None:  # type: ignore[no-untyped-def]
    encoded = encode_table(table, EncoderOptions(fap_quant=quant, skip_frames=skip, intra_period=17))
    assert join_fba(encoded.fba_config, [u.payload for u in encoded.fba_units]) == encoded.fba.data
    assert sum(u.duration for u in encoded.fba_units) == table.num_frames
    expected = decode(encoded.fba.data).table
    for data in (mp4_bytes(encoded), flexmux_bytes(encoded)):
        demuxed = demux(data)
        assert demuxed.ttsi_config is None
        assert fap_path(demuxed).table == expected
    # the incremental decoder gives the same frames, unit by unit
    inc = IncrementalDecoder(encoded.fba_config)
    chunks = [inc.push(u.payload, i) for i, u in enumerate(encoded.fba_units)]
    assert FapTable.concat(chunks) == expected


def test_split_needs_a_start_code_on_every_plane() -> None:
    table = FapTable.from_frames(25, [{3: k} for k in range(5)])
    with pytest.raises(Exception, match="start code on every plane"):
        split_fba(encode_stream(table, EncoderOptions(plane_start_codes="intra")).data)


def _hello_timing(speech: SpeechCache) -> Path:
    """HELLO's timeline from the session's speech cache (for tests whose subject is not the speaking)."""
    return speech.timing_file(HELLO.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def hello(tmp_path_factory):  # type: ignore[no-untyped-def]
    folder = tmp_path_factory.mktemp("hello")
    out = folder / "hello.mp4"
    assert main(["encode", str(HELLO), "-o", str(out), "-q"]) == 0
    return out


def test_both_paths_agree_bit_for_bit_without_the_speech_engine(hello: Path) -> None:
    demuxed = demux(hello.read_bytes(), str(hello))
    fap = fap_path(demuxed)
    vtts = vtts_path(demuxed, fap=fap, speech=False)  # prosody only: espeak-ng is never started
    assert vtts.table == fap.table
    # the converter's raw output is within half a quantisation step of the FAP path (fap_quant 1: QP/2)
    from mpeg4fa.face import FAPS
    from mpeg4fa.table.fap_table import field_fap

    steps = np.array([FAPS[field_fap(c) - 1].quant_step if field_fap(c) > 2 else 1 for c in range(76)])
    deviation = np.abs(vtts.raw.values.astype(np.int64) - fap.table.values.astype(np.int64))
    assert (deviation * 2 <= steps[None, :]).all()


def test_ttsi_only_carriage_is_the_papers_transmission(hello: Path, tmp_path: Path, speech: SpeechCache) -> None:
    """--no-fap-stream: only the TTSI track travels; the VTTS path gives the converter's own table."""
    both = demux(hello.read_bytes(), str(hello))
    timing = _hello_timing(speech)  # what `mpeg4fa speak HELLO -o timing.json` writes
    for name in ("tts.mp4", "tts.m4fx"):
        out = tmp_path / name
        assert main(["encode", str(HELLO), "--timing", str(timing), "--no-fap-stream", "-o", str(out), "-q"]) == 0
        alone = demux(out.read_bytes(), str(out))
        assert alone.fba_config is None and alone.fba_units == ()
        assert [u.payload for u in alone.ttsi_units] == [u.payload for u in both.ttsi_units]
        assert len(out.read_bytes()) < len(hello.read_bytes()) // 2
        with pytest.raises(InputError, match="no FAP"):
            fap_path(alone)
        assert vtts_path(alone, speech=False).table == vtts_path(both, speech=False).raw
        assert main(["decode", str(out), "--path", "fap", "-o", str(tmp_path / "x.fap")]) == 1  # no FAP path
        assert not (tmp_path / "x.fap").exists()
        assert main(["decode", str(out), "--path", "vtts", "-o", str(tmp_path / "y.fap")]) == 0
        assert main(["decode", str(out), "-o", str(tmp_path / "auto.fap")]) == 0  # no --path: the VTTS path
        assert (tmp_path / "auto.fap").read_bytes() == (tmp_path / "y.fap").read_bytes()
    table = tmp_path / "t.fap"
    assert main(["decode", str(hello), "-o", str(table)]) == 0
    assert main(["encode", str(table), "--no-fap-stream", "-o", str(tmp_path / "z.mp4"), "-q"]) == 2
    assert not (tmp_path / "z.mp4").exists()


def test_without_the_timeline_stream_the_decoder_speaks_and_still_agrees(tmp_path: Path) -> None:
    out = tmp_path / "np.mp4"
    assert main(["encode", str(HELLO), "--no-timeline", "-o", str(out), "-q"]) == 0
    demuxed = demux(out.read_bytes())
    assert demuxed.timeline_config is None and demuxed.ttsi_config is not None
    with pytest.raises(InputError, match="carries no timeline"):
        vtts_path(demuxed, speech=False)
    with pytest.raises(InputError, match="carries no timeline"):
        vtts_path(demuxed, timing="carried")
    result = vtts_path(demuxed)  # same engine, same voice (from the m4fa parameters): same face
    assert result.timing == "tts"
    assert result.table == fap_path(demuxed).table
    assert any("espeak-ng" in n for n in result.notes)


def test_the_default_ttsi_stream_is_standard_and_both_vtts_modes_agree(hello: Path) -> None:
    demuxed = demux(hello.read_bytes())
    config = read_audio_specific_config(demuxed.ttsi_config or b"")
    assert not config.tts_sequence.prosody_enable and not config.tts_sequence.lip_shape_enable
    for unit in demuxed.ttsi_units:  # text with bookmarks only: nothing after TTS_Text
        sentence = read_tts_sentence(unit.payload, config.tts_sequence)
        assert sentence.phoneme_symbols == b"" and sentence.phonemes == ()
    assert demuxed.timeline_config is not None and len(demuxed.timeline_units) == len(demuxed.ttsi_units)
    fap = fap_path(demuxed).table
    carried = vtts_path(demuxed, speech=False)  # the timeline stream: no TTS needed
    assert carried.timing == "timeline" and carried.synthesis is None
    own = vtts_path(demuxed, timing="tts")  # the paper's receiver: only text and bookmarks used
    assert own.timing == "tts" and own.synthesis is not None
    assert carried.table == fap and own.table == fap
    assert carried.timeline.phonemes == own.timeline.transmitted().phonemes


def test_prosody_is_an_explicit_option_with_phoneme_symbols_only(tmp_path: Path) -> None:
    out = tmp_path / "p.m4fx"
    assert main(["encode", str(HELLO), "--prosody", "-o", str(out), "-q"]) == 0
    demuxed = demux(out.read_bytes())
    config = read_audio_specific_config(demuxed.ttsi_config or b"")
    assert config.tts_sequence.prosody_enable
    symbols = [read_tts_sentence(u.payload, config.tts_sequence).phoneme_symbols for u in demuxed.ttsi_units]
    assert all(s and b"|" not in s for s in symbols)  # no bookmark or word times in a standard field
    result = vtts_path(demuxed, speech=False)
    assert result.timing == "timeline" and result.table == fap_path(demuxed).table
    assert main(["encode", str(HELLO), "--prosody", "--no-prosody", "-o", str(tmp_path / "x.mp4"), "-q"]) == 2


def test_a_stream_of_mpeg4fa_0_1_still_decodes_exactly_without_speech() -> None:
    data = (ROOT / "conformance" / "frozen" / "legacy_prosody_0_1.mp4").read_bytes()
    demuxed = demux(data)
    assert demuxed.timeline_config is None
    result = vtts_path(demuxed, speech=False)
    assert result.timing == "prosody" and any("0.1" in n for n in result.notes)
    assert result.table == fap_path(demuxed).table


def test_encoder_is_deterministic_across_processes(hello: Path, tmp_path: Path) -> None:
    again = tmp_path / "again.mp4"
    subprocess.run([*CLI, "encode", str(HELLO), "-o", str(again), "-q"], check=True, cwd=ROOT)
    assert again.read_bytes() == hello.read_bytes()
    fm1, fm2 = tmp_path / "a.m4fx", tmp_path / "b.m4fx"
    assert main(["encode", str(HELLO), "-o", str(fm1), "-q"]) == 0
    subprocess.run([*CLI, "encode", str(HELLO), "-o", str(fm2), "-q"], check=True, cwd=ROOT)
    assert fm1.read_bytes() == fm2.read_bytes()


def test_cli_decode_paths_audio_and_formats(hello: Path, tmp_path: Path) -> None:
    fap, vtts, wav = tmp_path / "f.fap", tmp_path / "v.fap", tmp_path / "v.wav"
    assert main(["decode", str(hello), "-o", str(fap)]) == 0
    assert main(["decode", str(hello), "--path", "vtts", "--audio", str(wav), "-o", str(vtts)]) == 0
    assert fap.read_bytes() == vtts.read_bytes()
    assert wav.read_bytes()[:4] == b"RIFF"
    table = read_table(fap).table
    assert table.used_faps() == (1, 2, 31, 32, 48)
    assert main(["inspect", str(hello), "--json"]) == 0


@pytest.mark.skipif(shutil.which("mediainfo") is None and not os.environ.get("CI"), reason="mediainfo missing")
def test_mediainfo_recognises_both_tracks(hello: Path) -> None:
    out = subprocess.run(["mediainfo", "--Output=JSON", str(hello)], check=True, capture_output=True, text=True)
    tracks = {t["@type"]: t for t in json.loads(out.stdout)["media"]["track"]}
    demuxed = demux(hello.read_bytes())
    assert tracks["Audio"]["Format"] == "TTSI"
    assert int(tracks["Audio"]["FrameCount"]) == len(demuxed.ttsi_units)
    assert tracks["Video"]["Format"] == "MPEG-4 Visual"
    assert int(tracks["Video"]["FrameCount"]) == len(demuxed.fba_units)
    frames = sum(u.duration for u in demuxed.fba_units)
    assert abs(float(tracks["Video"]["Duration"]) - frames / 25) < 0.01
    speech_ms = sum(u.duration for u in demuxed.ttsi_units)
    assert abs(float(tracks["Audio"]["Duration"]) - speech_ms / 1000) < 0.01


def test_flexmux_pipe_streams_frames_before_the_input_ends(tmp_path: Path, speech: SpeechCache) -> None:
    data = tmp_path / "h.m4fx"
    assert main(["encode", str(HELLO), "--timing", str(_hello_timing(speech)), "-o", str(data), "-q"]) == 0
    payload = data.read_bytes()
    proc = subprocess.Popen(
        [*CLI, "decode", "-", "-o", "-", "--stream", "-q"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, cwd=ROOT
    )
    assert proc.stdin is not None and proc.stdout is not None
    half = len(payload) // 2
    proc.stdin.write(payload[:half])
    proc.stdin.flush()
    got_early: list[bytes] = []

    def read_first_lines() -> None:
        got_early.append(proc.stdout.readline())  # type: ignore[union-attr]
        got_early.append(proc.stdout.readline())  # type: ignore[union-attr]

    reader = threading.Thread(target=read_first_lines)
    reader.start()
    reader.join(timeout=30)
    assert not reader.is_alive() and got_early[0].startswith(b"2.1 ")  # frames while half the input is unsent
    proc.stdin.write(payload[half:])
    proc.stdin.close()
    rest = proc.stdout.read()
    assert proc.wait(timeout=30) == 0
    streamed = read_table_bytes_fap(b"".join(got_early) + rest)
    assert streamed == fap_path(demux(payload)).table


def read_table_bytes_fap(data: bytes) -> FapTable:
    from mpeg4fa.table.io import read_table_bytes

    return read_table_bytes(data, "fap", "<stream>").table


def test_bad_containers_fail_cleanly_and_leave_no_output(hello: Path, tmp_path: Path) -> None:
    data = hello.read_bytes()
    out = tmp_path / "out.fap"
    broken = tmp_path / "broken.mp4"
    broken.write_bytes(data[: len(data) // 2])
    assert main(["decode", str(broken), "-o", str(out)]) == 1
    assert not out.exists() and not list(tmp_path.glob(".out.fap*"))
    fap_only = tmp_path / "t.mp4"
    table = tmp_path / "t.fap"
    table.write_text(
        "2.1 x 25 2\n" + ("1 " + "0 " * 67).strip() + "\n0 3 0 63 0\n" + ("1 " + "0 " * 67).strip() + "\n1 4 0 63 0\n"
    )
    assert main(["encode", str(table), "-o", str(fap_only), "-q"]) == 0
    assert main(["decode", str(fap_only), "--path", "vtts", "-o", str(out)]) == 1
    assert main(["decode", str(fap_only), "-o", str(out)]) == 0
    for cut in range(0, len(data), max(1, len(data) // 200)):
        try:
            demuxed = demux(data[:cut])
            fap_path(demuxed)
        except InputError:
            pass


def test_pauses_and_long_sentences_travel_end_to_end(tmp_path: Path) -> None:
    script = parse_script("Wait for it. <PAUSE 4500> " + " ".join(["very"] * 900) + " long <FAP 2 1 40 100>indeed.")
    encoded = encode_script(script, VttsOptions())
    demuxed = demux(mp4_bytes(encoded))
    assert len(demuxed.ttsi_units) > len(script.sentences)  # the pause and the long sentence were split
    assert vtts_path(demuxed, speech=False).table == fap_path(demuxed).table


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="ffmpeg missing")
def test_ffmpeg_copies_both_tracks_with_the_mp4s_entry(tmp_path: Path, speech: SpeechCache) -> None:
    out = tmp_path / "s.mp4"
    timing = str(_hello_timing(speech))
    assert main(["encode", str(HELLO), "--timing", timing, "--fba-sample-entry", "mp4s", "-o", str(out), "-q"]) == 0
    demuxed = demux(out.read_bytes())
    for index, units in ((0, demuxed.ttsi_units), (1, demuxed.fba_units)):
        copied = subprocess.run(
            ["ffmpeg", "-v", "error", "-i", str(out), "-map", f"0:{index}", "-c", "copy", "-f", "data", "-"],
            check=True,
            capture_output=True,
        ).stdout
        assert copied == b"".join(u.payload for u in units)
    assert fap_path(demuxed).table == vtts_path(demuxed, speech=False).table


def test_decode_writes_viseme_weights_expanded_faps_and_dialects(hello: Path, tmp_path: Path) -> None:
    weights = tmp_path / "w.csv"
    assert main(["decode", str(hello), "--visemes", "oculus", "-o", str(weights), "-q"]) == 0
    lines = weights.read_text().splitlines()
    assert lines[0].startswith("frame,time_s,") and len(lines) == 1 + 354
    expanded = tmp_path / "e.fap"
    assert (
        main(
            [
                "decode",
                str(hello),
                "--path",
                "vtts",
                "--expand-visemes",
                "--expand-expressions",
                "-o",
                str(expanded),
                "-q",
            ]
        )
        == 0
    )
    table = read_table(expanded).table
    assert 1 not in table.used_faps() and 2 not in table.used_faps() and 3 in table.used_faps()
    greta = tmp_path / "g.fap"
    assert main(["decode", str(hello), "--fap-dialect", "greta", "-o", str(greta), "-q"]) == 0
    assert len(greta.read_text().splitlines()[1].split()) == 69
    assert main(["decode", str(hello), "--fap-dialect", "greta", "-o", str(tmp_path / "g.csv"), "-q"]) == 2


def test_the_timing_options_are_refused_where_they_cannot_apply(hello: Path, tmp_path: Path) -> None:
    """Before any work where the command line alone tells (exit 2, no output); a note where only the file does."""
    from tests.cli_run import run_mpeg4fa_text

    out = tmp_path / "o.fap"
    script = ["encode", str(HELLO), "-q"]
    for argv, words in (
        ([*script, "--no-timeline", "-o", str(tmp_path / "x.ttsi")], "a raw .ttsi file never holds"),
        ([*script, "--no-timeline", "-o", str(tmp_path / "x.fba")], "does not apply to a .fba file"),
        ([*script, "--prosody", "--no-prosody", "-o", str(tmp_path / "x.mp4")], "contradict"),
        (["decode", str(hello), "--path", "fap", "--timing-from", "tts", "-o", str(out)], "not with --path fap"),
    ):
        run = run_mpeg4fa_text(*argv, cwd=tmp_path)
        assert run.returncode == 2 and words in run.stderr, (argv, run.stderr)
        assert "sentence 1/" not in run.stderr  # refused before speaking
    assert not any(tmp_path.iterdir())
    run = run_mpeg4fa_text("decode", str(hello), "--timing-from", "tts", "-o", str(out), cwd=tmp_path)
    assert run.returncode == 0 and "--timing-from applies to the VTTS path" in run.stderr
    no_timeline = tmp_path / "n.mp4"
    assert main(["encode", str(HELLO), "--no-timeline", "-o", str(no_timeline), "-q"]) == 0
    run = run_mpeg4fa_text("decode", str(no_timeline), "--path", "vtts", "--timing-from", "carried", "-o", str(out))
    assert run.returncode == 1 and "carries no timeline" in run.stderr and "--timing-from tts" in run.stderr
