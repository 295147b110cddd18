"""``mpeg4fa import``, ``animate --timing-format`` and ``convert``'s interop options on the real CLI."""

from __future__ import annotations

from pathlib import Path

import pytest

from mpeg4fa.cli import main
from mpeg4fa.interop.fapdialects import write_fap_dialect
from mpeg4fa.interop.visemesets import weights_csv_bytes
from mpeg4fa.table.io import read_table
from mpeg4fa.timing import read_timeline

from .support import DATA, HELLO


def test_import_writes_a_timeline_animate_reads(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    timing = tmp_path / "hello.timing.json"
    assert (
        main(
            [
                "import",
                "polly",
                str(DATA / "hello.polly.marks"),
                "--script",
                str(HELLO),
                "-o",
                str(timing),
                "--audio-duration-ms",
                "1700",
            ]
        )
        == 0
    )
    timeline = read_timeline(str(timing))
    assert timeline.duration_ms == 1700 and [b.time_ms for b in timeline.bookmarks] == [330, 1100]
    via_file = tmp_path / "a.json"
    direct = tmp_path / "b.json"
    assert main(["animate", str(HELLO), "--timing", str(timing), "-o", str(via_file)]) == 0
    assert (
        main(
            [
                "animate",
                str(HELLO),
                "--timing",
                str(DATA / "hello.polly.marks"),
                "--timing-format",
                "polly",
                "--audio-duration-ms",
                "1700",
                "-o",
                str(direct),
            ]
        )
        == 0
    )
    assert read_table(via_file).table == read_table(direct).table


@pytest.mark.parametrize(
    "fmt,name",
    [
        ("azure", "hello.azure.json"),
        ("mbrola", "hello.pho"),
        ("marytts", "hello.marytts.txt"),
        ("festival", "hello.festival.segs"),
        ("rhubarb", "hello.rhubarb.tsv"),
        ("rhubarb", "hello.rhubarb.json"),
    ],
)
def test_import_every_format(tmp_path: Path, fmt: str, name: str, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "t.json"
    assert main(["import", fmt, str(DATA / name), "-o", str(out)]) == 0
    assert read_timeline(str(out)).phonemes
    table = tmp_path / "t.fap"
    assert main(["animate", str(HELLO), "--timing", str(DATA / name), "--timing-format", fmt, "-o", str(table)]) == 0
    assert "mpeg4fa: note:" in capsys.readouterr().err


def test_import_errors_and_usage(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.marks"
    bad.write_text('{"time":0,"type":"viseme","value":"p"}\n{"time":"x","type":"viseme","value":"p"}\n')
    out = tmp_path / "t.json"
    assert main(["import", "polly", str(bad), "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert f"{bad}:2:9: $.time: expected a time in integer ms" in err and not out.exists()
    assert main(["import", "klingon", str(bad), "-o", str(out)]) == 2
    assert main(["import", "polly", str(bad), "-o", str(out), "--tail-ms", "-4"]) == 2
    assert "tail" in capsys.readouterr().err
    assert (
        main(
            [
                "import",
                "polly",
                str(DATA / "hello.polly.marks"),
                "--script",
                str(DATA / "hello.txt"),
                "--audio-duration-ms",
                "10",
                "-o",
                str(out),
            ]
        )
        == 1
    )


def test_import_refuses_marks_the_script_does_not_have(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    script = tmp_path / "s.txt"
    script.write_text("Hello <FAP 31 200 0>big world.\n")
    assert main(["import", "polly", str(DATA / "hello.polly.marks"), "--script", str(script), "-o", "-"]) == 1
    assert "names bookmark 1, but the script has 1 bookmark(s)" in capsys.readouterr().err


def test_convert_expand_dialect_and_weights(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    table_path = tmp_path / "hello.json"
    assert (
        main(
            [
                "animate",
                str(HELLO),
                "--timing",
                str(DATA / "hello.polly.marks"),
                "--timing-format",
                "polly",
                "-o",
                str(table_path),
            ]
        )
        == 0
    )
    table = read_table(table_path).table
    expanded = tmp_path / "x.fap"
    assert main(["convert", str(table_path), "-o", str(expanded), "--expand-visemes", "--expand-expressions"]) == 0
    got = read_table(expanded).table
    assert 1 not in got.used_faps() and 2 not in got.used_faps() and 3 in got.used_faps()
    greta = tmp_path / "g.fap"
    assert main(["convert", str(table_path), "-o", str(greta), "--fap-dialect", "greta", "--name", "hi"]) == 0
    assert greta.read_text() == write_fap_dialect(table, "greta", "hi")
    assert "Greta takes one viseme per frame" in capsys.readouterr().err
    weights = tmp_path / "w.csv"
    assert main(["convert", str(table_path), "--visemes", "arkit", "-o", str(weights)]) == 0
    assert weights.read_bytes() == weights_csv_bytes(table, "arkit")
    assert main(["convert", str(table_path), "--visemes", "oculus", "-o", "-"]) == 0
    assert capsys.readouterr().out.startswith("frame,time_s,viseme_sil,viseme_PP,")


def test_convert_interop_usage_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "t.fap"
    src.write_text("2.1 x 25 1\n" + " ".join(["0"] * 68) + "\n0\n")
    assert main(["convert", str(src), "-o", str(tmp_path / "o.csv"), "--fap-dialect", "xface"]) == 2
    assert "--fap-dialect applies to .fap output only" in capsys.readouterr().err
    assert main(["convert", str(src), "-o", str(tmp_path / "o.csv"), "--visemes", "nope"]) == 2
