"""``mpeg4fa convert``, in-process and once in a process of its own (forked: tests/cli_run.py; the console
script itself is run by tests/test_packaging.py)."""

from __future__ import annotations

import io
import json
import sys
from pathlib import Path

import pytest

from mpeg4fa.cli import main
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.table.io import read_table
from tests.cli_run import run_mpeg4fa

DATA = Path(__file__).resolve().parent.parent / "data" / "fap"
CANONICAL = DATA / "canonical.fap"


def test_chain_through_every_format_gives_back_the_canonical_bytes(tmp_path: Path) -> None:
    current = CANONICAL
    for fmt in ("csv", "json", "npz", "fap"):
        out = tmp_path / f"step.{fmt}"
        assert main(["convert", str(current), "-o", str(out)]) == 0
        current = out
    # The name survives only through .fap, so it is given back explicitly.
    final = tmp_path / "final.fap"
    assert main(["convert", str(current), "-o", str(final), "--name", "canonical"]) == 0
    assert final.read_bytes() == CANONICAL.read_bytes()


def test_fap_to_fap_keeps_the_header_name(tmp_path: Path) -> None:
    out = tmp_path / "out.fap"
    assert main(["convert", str(CANONICAL), "-o", str(out)]) == 0
    assert out.read_bytes() == CANONICAL.read_bytes()


def test_notes_go_to_stderr(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out.json"
    assert main(["convert", str(DATA / "no_header.fap"), "-o", str(out), "--fps", "30000/1001"]) == 0
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err == "mpeg4fa: note: no header: frame rate 30000/1001 assumed\n"
    assert json.loads(out.read_text())["fps"] == "30000/1001"
    assert read_table(out).table == FapTable.from_frames("30000/1001", [{3: 10}, {3: 20}])


def test_stdin_to_stdout_in_process(
    monkeypatch: pytest.MonkeyPatch, capsysbinary: pytest.CaptureFixture[bytes]
) -> None:
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(CANONICAL.read_bytes())))
    assert main(["convert", "-", "--from", "fap", "--to", "csv", "-o", "-"]) == 0
    out = capsysbinary.readouterr().out
    assert out.startswith(b"# mpeg4fa fap table, fps=25\nframe,viseme_select1,")
    assert out.count(b"\n") == 5


def test_frame_numbers_option(tmp_path: Path) -> None:
    out = tmp_path / "out.json"
    assert main(["convert", str(DATA / "milliseconds.fap"), "-o", str(out), "--frame-numbers", "index0"]) == 0
    assert json.loads(out.read_text())["num_frames"] == 161


@pytest.mark.parametrize(
    ("argv", "code", "message"),
    [
        (["convert", "-", "-o", "x.json"], 2, "the format must be given for -"),
        (["convert", "in.txt", "-o", "x.json"], 2, "cannot tell the table format of 'in.txt'"),
        (["convert", "IN.fap", "-o", "x.json", "--fps", "fast"], 2, "not a frame rate"),
        (
            ["convert", "x.json", "-o", "y.fap", "--frame-numbers", "ms"],
            2,
            "--frame-numbers applies to .fap input only",
        ),
        (["convert", "missing.fap", "-o", "x.json"], 1, "missing.fap: cannot read"),
    ],
)
def test_errors(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    argv: list[str],
    code: int,
    message: str,
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(argv) == code
    assert message in capsys.readouterr().err
    assert not list(tmp_path.iterdir())  # nothing written


def test_bad_input_reports_position_and_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.fap"
    bad.write_text("2.1 x 25 1\n" + "0 " * 67 + "2\n0\n")
    out = tmp_path / "out.csv"
    assert main(["convert", str(bad), "-o", str(out)]) == 1
    assert f"{bad}:2:135: expected a mask flag 0 or 1, found '2'" in capsys.readouterr().err
    assert not out.exists()


def test_subprocess_stdin_to_stdout() -> None:
    result = run_mpeg4fa(
        "convert", "-", "--from", "fap", "--to", "json", "-o", "-", stdin=(DATA / "single_values.fap").read_bytes()
    )
    assert result.returncode == 0, result.stderr
    doc = json.loads(result.stdout)
    assert doc["fps"] == "10" and doc["num_frames"] == 3
    assert doc["frames"][1] == {
        "viseme": {"viseme_select1": 9, "viseme_select2": 0, "viseme_blend": 63, "viseme_def": 0}
    }
    assert result.stderr.decode().startswith("mpeg4fa: note: FAP 1 given as a single value in 2 frames")
