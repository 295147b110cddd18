"""``mpeg4fa inspect``: one layout for every stream, text shown as text, and a listing bounded by its window.

A valid 100 KB FAP stream holds millions of arithmetic-coded symbols; the listing keeps at most
``--max-elements`` of them (default DEFAULT_MAX_ELEMENTS), says how many it left out and where it stopped,
and still decodes the whole stream for its summary.  Run as a user runs it: the real command line.
"""

from __future__ import annotations

import itertools
import json
import subprocess
from pathlib import Path

import pytest

from mpeg4fa.bits.listing import DEFAULT_MAX_ELEMENTS
from mpeg4fa.bits.syntax_io import bytes_text
from mpeg4fa.codecs.fba import EncoderOptions, decode, encode_stream
from mpeg4fa.codecs.ttsi import TtsiOptions, encode_ttsi
from mpeg4fa.codecs.ttsi.inspect import inspect_ttsi
from mpeg4fa.codecs.ttsi.rawfile import write_ttsi_file
from mpeg4fa.script import parse_script
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.table.io import write_table
from tests.cli_run import run_mpeg4fa_text

from .readers import FBA_END_CODE, FBA_PLANE_START

HEADER = f"{'bit':>9} {'byte.bit':>10} {'len':>4}  element = value"


def inspect_cli(*args: str | Path) -> subprocess.CompletedProcess[str]:
    return run_mpeg4fa_text("inspect", *args)


@pytest.fixture(scope="module")
def streams(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A long raw FAP stream (a still face, every plane behind a start code) and a raw TTSI stream."""
    folder = tmp_path_factory.mktemp("inspect")
    table = FapTable.from_frames(25, [{3: 100, 4: -40, 31: k % 7} for k in range(400)])
    seed = encode_stream(table, EncoderOptions(plane_start_codes="all", intra_period=0)).data
    a = seed.index(FBA_PLANE_START)
    b = len(seed) - len(FBA_END_CODE)
    long = seed[:a] + seed[a:b] * 6 + seed[b:]  # the planes again (from the I plane): valid, 2,400 frames
    paths = {"fba": folder / "long.fba", "ttsi": folder / "t.ttsi"}
    paths["fba"].write_bytes(long)
    script = parse_script('Say "hi"#[31m <FAP 2 1 40 500> there.', "t.txt")
    paths["ttsi"].write_bytes(_with_escape(write_ttsi_file(encode_ttsi(script, options=TtsiOptions(prosody=False)))))
    return paths


def _with_escape(data: bytes) -> bytes:
    """The stream with the ``#`` of its text made ESC (a script may not hold one; a stream can)."""
    text = next(e for e in inspect_ttsi(data) if e.name == "TTS_Text")
    at = text.bit + 8 * len('Say "hi"')
    whole = int.from_bytes(data, "big")
    shift = 8 * len(data) - at - 8
    assert (whole >> shift) & 0xFF == ord("#")
    return (whole ^ ((ord("#") ^ 0x1B) << shift)).to_bytes(len(data), "big")


def test_a_long_stream_is_listed_up_to_the_window_and_decoded_whole(streams: dict[str, Path]) -> None:
    frames = decode(streams["fba"].read_bytes()).params.num_frames
    run = inspect_cli(streams["fba"], "--max-elements", "500")
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    listed = [line for line in lines if line[:9].strip().isdigit()]
    assert len(listed) == 500
    assert "--max-elements 500 reached: the listing stops at bit" in run.stdout
    assert lines[-1].startswith("ok: ") and f"{frames} frame(s)" in lines[-1]  # the whole stream, decoded
    doc = json.loads(inspect_cli(streams["fba"], "--json", "--max-elements", "500").stdout)
    assert len(doc["elements"]) == 500 and doc["summary"]["frames"] == frames
    left_out = doc["not_listed"]
    assert left_out["stopped_at_bit"] > doc["elements"][-1]["bit"] and left_out["past_limit"] > 0


def test_the_default_window_bounds_the_output(streams: dict[str, Path]) -> None:
    run = inspect_cli(streams["fba"], "--json")
    doc = json.loads(run.stdout)
    assert len(doc["elements"]) == DEFAULT_MAX_ELEMENTS < len(decode(streams["fba"].read_bytes()).planes) * 10
    assert len(run.stdout) < 400 * DEFAULT_MAX_ELEMENTS


def test_offset_and_window_together(streams: dict[str, Path]) -> None:
    doc = json.loads(inspect_cli(streams["fba"], "--json", "--offset", "5000", "--max-elements", "20").stdout)
    rows = doc["elements"]
    assert len(rows) == 20 and all(r["bit"] + (r["nbits"] or 1) > 5000 for r in rows)
    assert doc["not_listed"]["before_offset"] > 0
    text = inspect_cli(streams["fba"], "--offset", "5000", "--max-elements", "20").stdout
    assert "not listed: --offset" in text


def test_raw_ttsi_text_is_shown_as_text_with_the_terminal_codes_escaped(streams: dict[str, Path]) -> None:
    run = inspect_cli(streams["ttsi"])
    assert run.returncode == 0, run.stderr
    assert 'TTS_Text = "Say \\"hi\\"\\x1b[31m <FAP 2 1 40 500> there."' in run.stdout
    assert "\x1b" not in run.stdout
    doc = json.loads(inspect_cli(streams["ttsi"], "--json").stdout)
    text = next(r for r in doc["elements"] if r["name"] == "TTS_Text")
    assert text["text"].startswith('"Say') and doc["error"] is None and doc["kind"].startswith("raw TTSI")


def test_one_layout_for_raw_streams_and_containers(tmp_path: Path, streams: dict[str, Path]) -> None:
    table = FapTable.from_frames(25, [{3: k} for k in range(10)])
    mp4 = tmp_path / "t.mp4"
    source = tmp_path / "t.fap"
    write_table(table, source)
    encoded = run_mpeg4fa_text("encode", source, "-o", mp4, "-q")
    assert encoded.returncode == 0, encoded.stderr
    for path in (streams["fba"], streams["ttsi"], mp4):
        lines = inspect_cli(path, "--max-elements", "50").stdout.splitlines()
        assert lines[0] == f"file: {path}" and lines[1].startswith("kind: ") and HEADER in lines, path
    mp4_text = inspect_cli(mp4).stdout
    assert "fba (reassembled stream) -> fba_object\n" in mp4_text
    assert (
        "fba_object_start_code = 0x000001BA" in mp4_text and "visual_object_sequence_end_code = 0x000001B1" in mp4_text
    )


def test_a_damaged_stream_lists_up_to_its_error(streams: dict[str, Path], tmp_path: Path) -> None:
    cut = tmp_path / "cut.fba"
    data = streams["fba"].read_bytes()
    starts = [k for k in range(len(data) - 3) if data[k : k + 3] == b"\x00\x00\x01"]
    gap, at = max((b - a, a) for a, b in itertools.pairwise(starts))  # the longest plane: cut in its middle
    cut.write_bytes(data[: at + gap // 2])
    run = inspect_cli(cut)
    assert run.returncode == 1 and run.stdout.splitlines()[-1].startswith("error: ")
    doc = json.loads(inspect_cli(cut, "--json").stdout)
    assert doc["error"]["bit"] is not None and doc["error"]["type"] and doc["summary"] is None
    assert doc["elements"]


def test_bytes_text() -> None:
    assert bytes_text(b'a"b\\c') == '"a\\"b\\\\c"'
    assert bytes_text("é\u202e".encode() + b"\xff") == '"é\\u202e\\xff"'
    assert bytes_text(b"x" * 300, 4) == '"xxxx"... (300 bytes)'
