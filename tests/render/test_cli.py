"""``mpeg4fa render``: every input kind, every output kind, the errors that are usage errors."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

pytest.importorskip("PIL")

from mpeg4fa.cli import EXIT_INPUT, EXIT_OK, EXIT_USAGE, main
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.table.io import write_table

ROOT = Path(__file__).resolve().parents[2]
SCRIPT, TIMING = ROOT / "examples" / "figure6.txt", ROOT / "examples" / "figure6.timing.json"


@pytest.fixture()
def table_file(tmp_path: Path) -> Path:
    table = FapTable.from_frames(25, [{1: (10 if k % 4 else 1, 0, 63, 0), 48: 1000 * k} for k in range(8)])
    path = tmp_path / "t.fap"
    write_table(table, path)
    return path


def test_table_to_gif_apng_and_png(table_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    gif, apng, png = tmp_path / "a.gif", tmp_path / "a.apng", tmp_path / "a.png"
    assert main(["render", str(table_file), "-o", str(gif), "--size", "48"]) == EXIT_OK
    assert "frame 8/8" in capsys.readouterr().err
    assert gif.read_bytes()[:6] == b"GIF89a"
    assert main(["render", str(table_file), "-o", str(apng), "--size", "48", "-q"]) == EXIT_OK
    assert b"acTL" in apng.read_bytes()
    assert main(["render", str(table_file), "-o", str(png), "--size", "48", "--frame", "3", "-q"]) == EXIT_OK
    assert b"acTL" not in png.read_bytes() and png.read_bytes()[:4] == b"\x89PNG"
    first = png.read_bytes()
    assert main(["render", str(table_file), "-o", str(png), "--size", "48", "--frame", "3", "-q"]) == EXIT_OK
    assert png.read_bytes() == first


def test_script_with_timing(tmp_path: Path) -> None:
    out = tmp_path / "f6.gif"
    args = ["render", str(SCRIPT), "--timing", str(TIMING), "-o", str(out), "--size", "32", "--max-fps", "5", "-q"]
    assert main(args) == EXIT_OK
    assert out.stat().st_size > 0


def test_streams(table_file: Path, tmp_path: Path) -> None:
    mp4, fba = tmp_path / "t.mp4", tmp_path / "t.fba"
    assert main(["encode", str(table_file), "-o", str(mp4), "-q"]) == EXIT_OK
    assert main(["encode", str(table_file), "-o", str(fba), "-q"]) == EXIT_OK
    for source in (mp4, fba):
        out = tmp_path / f"{source.suffix[1:]}.png"
        assert main(["render", str(source), "-o", str(out), "--size", "32", "--frame", "2", "-q"]) == EXIT_OK
        assert out.exists()
    assert main(["render", str(fba), "--path", "vtts", "-o", str(tmp_path / "x.png"), "-q"]) == EXIT_INPUT  # no TTSI
    assert main(["render", str(mp4), "--path", "vtts", "-o", str(tmp_path / "x.png"), "-q"]) != EXIT_OK  # no TTSI


def test_sheets(tmp_path: Path) -> None:
    out = tmp_path / "s.png"
    assert main(["render", "--sheet", "expressions", "-o", str(out), "--size", "64"]) == EXIT_OK
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert main(["render", "--sheet", "visemes", "-o", str(tmp_path / "s.gif")]) == EXIT_USAGE
    assert main(["render", str(SCRIPT), "--sheet", "visemes", "-o", str(out)]) == EXIT_USAGE


@pytest.mark.parametrize(
    "extra",
    [
        ["-o", "x.bmp"],  # unknown picture kind
        ["--size", "8", "-o", "x.png"],  # too small
        ["--path", "fap", "-o", "x.png"],  # --path for a table
    ],
)
def test_usage_errors(table_file: Path, tmp_path: Path, extra: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    extra = [str(tmp_path / e) if e.startswith("x.") else e for e in extra]
    assert main(["render", str(table_file), *extra, "-q"]) == EXIT_USAGE
    err = capsys.readouterr().err  # the command's report, or argparse's for an option's value (--size)
    assert err.startswith("mpeg4fa: ") or err.splitlines()[-1].startswith("mpeg4fa render: error: argument --")


def test_frame_past_the_end(table_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Only the table says how many frames it has: a --frame past its end is bad input (exit 1), named."""
    assert main(["render", str(table_file), "--frame", "99", "-o", str(tmp_path / "x.png"), "-q"]) == EXIT_INPUT
    assert capsys.readouterr().err.startswith(f"mpeg4fa: {table_file}: --frame 99 is past")


def test_no_input(tmp_path: Path) -> None:
    assert main(["render", "-o", str(tmp_path / "x.png")]) == EXIT_USAGE


def test_mp4_needs_ffmpeg(
    table_file: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(shutil, "which", lambda name, *a, **k: None)
    assert main(["render", str(table_file), "-o", str(tmp_path / "x.mp4")]) == EXIT_USAGE
    assert "needs ffmpeg" in capsys.readouterr().err
    assert not (tmp_path / "x.mp4").exists()


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="needs ffmpeg")
def test_table_to_mp4_with_a_wav(table_file: Path, tmp_path: Path) -> None:
    from mpeg4fa.speech import wav_bytes

    wav = tmp_path / "s.wav"
    wav.write_bytes(wav_bytes(bytes(2 * 8000), 16000))
    out = tmp_path / "t.mp4"
    assert main(["render", str(table_file), "-o", str(out), "--size", "32", "--audio", str(wav), "-q"]) == EXIT_OK
    data = out.read_bytes()
    assert data[4:8] == b"ftyp" and b"soun" in data
    assert main(["render", str(table_file), "-o", str(out), "--size", "33", "-q"]) == EXIT_USAGE  # odd size


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="needs ffmpeg")
def test_a_script_is_spoken_into_the_mp4(tmp_path: Path) -> None:
    script, out = tmp_path / "s.txt", tmp_path / "s.mp4"
    script.write_text("Hi <FAP 2 1 63 200>there.\n", encoding="utf-8")
    assert main(["render", str(script), "-o", str(out), "--size", "32", "--max-fps", "10", "-q"]) == EXIT_OK
    data = out.read_bytes()
    assert data[4:8] == b"ftyp" and b"soun" in data and b"vide" in data
