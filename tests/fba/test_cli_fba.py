"""``mpeg4fa encode / decode / inspect`` in-process, plus one subprocess smoke test."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from mpeg4fa.cli import main
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.table.io import read_table, write_table


@pytest.fixture()
def table_file(tmp_path: Path) -> Path:
    table = FapTable.from_frames(25, [{1: (3, 7, k % 64, 0), 3: 10 * k, 19: -k, 48: 50 * k} for k in range(30)])
    path = tmp_path / "in.fap"
    write_table(table, path)
    return path


def test_encode_decode_round_trip(tmp_path: Path, table_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out.fba"
    assert main(["encode", str(table_file), "-o", str(out), "--fap-quant", "0", "--intra-period", "10"]) == 0
    assert "30 frame(s)" in capsys.readouterr().err
    assert out.read_bytes()[:4] == b"\x00\x00\x01\xb0"
    back = tmp_path / "back.fap"
    assert main(["decode", str(out), "-o", str(back)]) == 0
    assert read_table(back).table == read_table(table_file).table
    csv = tmp_path / "back.csv"
    assert main(["decode", str(out), "-o", str(csv), "--unsent", "drop", "--lr-copy"]) == 0
    assert csv.read_text().count("\n") >= 31


def test_encode_options(tmp_path: Path, table_file: Path) -> None:
    out = tmp_path / "v.fba"
    args = [
        "encode",
        str(table_file),
        "-o",
        str(out),
        "--header",
        "none",
        "--start-codes",
        "none",
        "--time-codes",
        "--no-skip",
        "--mask-type",
        "2",
        "--ranges",
        "default",
        "-q",
    ]
    assert main(args) == 0
    assert out.read_bytes()[:4] == b"\x00\x00\x01\xba"


def test_encode_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "big.fap"
    write_table(FapTable.from_frames(25, [{48: -7716}]), src)
    assert main(["encode", str(src), "-o", str(tmp_path / "x.fba"), "--fap-quant", "0"]) == 1
    err = capsys.readouterr().err
    assert "frame 0, FAP 48 (head_pitch)" in err and "--fap-quant 1" in err
    assert not (tmp_path / "x.fba").exists()
    assert main(["encode", str(src), "-o", str(tmp_path / "x.bin")]) == 2
    assert main(["encode", str(src), "-o", str(tmp_path / "x.fba"), "--fap-quant", "40"]) == 2


def test_decode_errors_and_resync(tmp_path: Path, table_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    stream = tmp_path / "s.fba"
    assert (
        main(
            [
                "encode",
                str(table_file),
                "-o",
                str(stream),
                "--fap-quant",
                "0",
                "--intra-period",
                "10",
                "--no-skip",
                "--start-codes",
                "all",
                "-q",
            ]
        )
        == 0
    )
    data = bytearray(stream.read_bytes())
    start = data.find(b"\x00\x00\x01\xbb\xb1")  # I planes start 1011 0001 (is_intra, mask, rates 25)
    start = data.find(b"\x00\x00\x01\xbb\xb1", start + 1)  # the second I plane
    data[start + 6] ^= 0xFF
    bad = tmp_path / "bad.fba"
    bad.write_bytes(bytes(data))
    capsys.readouterr()
    assert main(["decode", str(bad), "-o", str(tmp_path / "o.fap")]) == 1
    err = capsys.readouterr().err
    assert "bit " in err and "fba_object_plane[" in err
    assert main(["decode", str(bad), "-o", str(tmp_path / "o.fap"), "--resync"]) == 0
    assert "lost" in capsys.readouterr().err
    assert read_table(tmp_path / "o.fap").table.num_frames == 30
    junk = tmp_path / "junk.fba"
    junk.write_bytes(b"hello world")
    assert main(["decode", str(junk), "-o", str(tmp_path / "j.fap")]) == 1


def test_inspect(tmp_path: Path, table_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    stream = tmp_path / "s.fba"
    assert main(["encode", str(table_file), "-o", str(stream), "-q"]) == 0
    capsys.readouterr()
    assert main(["inspect", str(stream)]) == 0
    text = capsys.readouterr().out
    assert (
        "fba_object_start_code = 0x000001BA" in text
        and "open_jaw = " in text
        and text.rstrip().split("\n")[-1].startswith("ok:")
    )
    assert main(["inspect", str(stream), "--json", "--offset", "200"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["summary"]["frames"] == 30 and all(e["bit"] + (e["nbits"] or 1) > 200 for e in doc["elements"])
    assert any(e["nbits"] is None and e["name"] == "viseme_blend" for e in doc["elements"])
    truncated = tmp_path / "t.fba"
    truncated.write_bytes(stream.read_bytes()[:60])
    assert main(["inspect", str(truncated)]) == 1
    assert "error:" in capsys.readouterr().out


def test_subprocess_smoke(tmp_path: Path, table_file: Path) -> None:
    out = tmp_path / "s.fba"
    run = subprocess.run(
        [sys.executable, "-m", "mpeg4fa", "encode", str(table_file), "-o", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    run = subprocess.run(
        [sys.executable, "-m", "mpeg4fa", "decode", str(out), "-o", "-", "--to", "csv"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 0 and run.stdout.count("\n") >= 31
