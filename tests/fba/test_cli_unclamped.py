"""``decode --unclamped-fap12``: viseme_blend and the intensities as dequantised (issue 18), through every
decoding path of the command line, and back through every table reader."""

from __future__ import annotations

from pathlib import Path

import pytest

from mpeg4fa.codecs.fba import EncoderOptions, encode_stream
from mpeg4fa.table.fap_table import UNCLAMPED_NOTE, FapTable
from mpeg4fa.table.io import read_table
from mpeg4fa.vtts.encoder import encode_table, flexmux_bytes, mp4_bytes
from tests.cli_run import run_mpeg4fa

# FAP 1 (viseme_select1, viseme_select2, viseme_blend, viseme_def) and FAP 2 (select1, intensity1, select2,
# intensity2, init_face, expression_def): blend and intensities at 63, the top of their range.
TABLE = FapTable.from_frames(25, [{1: (1, 2, 63, 0), 2: (1, 63, 3, 63, 0, 0)}] * 6)
# fap_quant 2: the step of FAP 1/2 is 2, so 63 is sent as level 32 and dequantised to 64 (fba.md s5).
WANT = {"viseme_blend": 64, "intensity1": 64, "intensity2": 64}


def _fields(table: FapTable) -> dict[str, int]:
    row = table.values[0]
    return {"viseme_blend": int(row[2]), "intensity1": int(row[5]), "intensity2": int(row[7])}


@pytest.mark.parametrize("kind", ["fba", "mp4", "m4fx"])
def test_decode_clamps_by_default_and_gives_the_dequantised_value_when_asked(tmp_path: Path, kind: str) -> None:
    options = EncoderOptions(fap_quant=2)
    data = {
        "fba": lambda: encode_stream(TABLE, options).data,
        "mp4": lambda: mp4_bytes(encode_table(TABLE, options)),
        "m4fx": lambda: flexmux_bytes(encode_table(TABLE, options)),
    }[kind]()
    stream = tmp_path / f"s.{kind}"
    stream.write_bytes(data)
    assert run_mpeg4fa("decode", str(stream), "-o", str(tmp_path / "c.fap"), "-q", cwd=tmp_path).returncode == 0
    assert _fields(read_table(tmp_path / "c.fap").table) == {k: 63 for k in WANT}
    for ext in ("fap", "csv", "json", "npz"):
        out = tmp_path / f"u.{ext}"
        run = run_mpeg4fa("decode", str(stream), "--unclamped-fap12", "-o", str(out), "-q", cwd=tmp_path)
        assert run.returncode == 0, run.stderr
        loaded = read_table(out)  # every reader takes what the decoder wrote, with a note
        assert _fields(loaded.table) == WANT and loaded.table.unclamped_fap12, ext
        assert UNCLAMPED_NOTE in loaded.notes, ext


def test_the_streamed_decoder_and_the_vtts_path_follow_the_option(tmp_path: Path) -> None:
    stream = tmp_path / "s.m4fx"
    stream.write_bytes(flexmux_bytes(encode_table(TABLE, EncoderOptions(fap_quant=2))))
    run = run_mpeg4fa("decode", "-", "--stream", "--unclamped-fap12", "-o", "-", stdin=stream.read_bytes())
    assert run.returncode == 0, run.stderr
    (tmp_path / "streamed.fap").write_bytes(run.stdout)
    assert _fields(read_table(tmp_path / "streamed.fap").table) == WANT
    run = run_mpeg4fa("decode", "-", "--stream", "--resync", "-o", "-", stdin=stream.read_bytes())
    assert run.returncode == 2 and b"--resync" in run.stderr


def test_a_strict_table_still_refuses_a_value_past_the_clamp() -> None:
    with pytest.raises(Exception, match="viseme_blend must be in 0..63"):
        FapTable.from_frames(25, [{1: (1, 2, 64, 0)}])
