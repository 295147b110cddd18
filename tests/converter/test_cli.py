"""``mpeg4fa animate --timing`` and ``mpeg4fa plot`` on the real CLI."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mpeg4fa.cli import main
from mpeg4fa.table.io import read_table

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_animate_with_timing_reproduces_figure_6(tmp_path: Path) -> None:
    out = tmp_path / "f6.json"
    args = [
        "animate",
        str(EXAMPLES / "figure6.txt"),
        "--timing",
        str(EXAMPLES / "figure6.timing.json"),
        "--fps",
        "100",
        "--no-visemes",
        "-o",
        str(out),
    ]
    assert main(args) == 0
    table = read_table(out).table
    joy = table.fap_values(2)[:, 1]
    assert table.used_faps() == (2,)
    # first bookmark at 200 ms rises from 0 with g_s = 0 towards 40 over 500 ms
    assert joy[20] == 0 and joy[23] == 0 and joy[24] == 1  # 40 * (3 * 0.08^2 - 2 * 0.08^3) = 0.73
    # the second, at 450 ms, interrupts it at t = 1/2 (value 20) and reaches 63 at 1050 ms
    assert joy[45] == 20 and joy[105] == 63 and (joy[105:150] == 63).all()
    # the third starts from the held 63 (g_s = 0) and settles at 20 after 400 ms
    assert joy[150] == 63 and joy[190] == 20 and (joy[190:] == 20).all()
    # the interrupted curve is smooth: no kink at 450 ms
    assert abs((joy[46] - joy[45]) - (joy[45] - joy[44])) <= 1


@pytest.mark.parametrize("transition", ["linear", "exponential", "logistic", "hermite"])
def test_animate_transition_option(tmp_path: Path, transition: str) -> None:
    out = tmp_path / "t.json"
    assert (
        main(
            [
                "animate",
                str(EXAMPLES / "figure6.txt"),
                "--timing",
                str(EXAMPLES / "figure6.timing.json"),
                "--transition",
                transition,
                "--fps",
                "100",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    frames = json.loads(out.read_text())["frames"]
    assert frames[105]["expression"]["expression_intensity1"] == 63


def test_animate_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    script = EXAMPLES / "figure6.txt"
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "mpeg4fa-timing", "version": 1, "duration_ms": 10, "bookmarks": [{"index": 9}]}')
    assert main(["animate", str(script), "--timing", str(bad), "-o", str(tmp_path / "x.fap")]) == 1
    assert "timeline has bookmark 9" in capsys.readouterr().err
    assert not (tmp_path / "x.fap").exists()
    assert main(["animate", str(script), "--timing", str(bad), "--lambda", "x", "-o", "-"]) == 2
    assert "--lambda" in capsys.readouterr().err


def test_plot_writes_a_png(tmp_path: Path) -> None:
    out = tmp_path / "p.png"
    assert (
        main(
            [
                "plot",
                str(EXAMPLES / "figure6.txt"),
                "--timing",
                str(EXAMPLES / "figure6.timing.json"),
                "--fap",
                "2",
                "--expression",
                "1",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    assert out.read_bytes().startswith(b"\x89PNG\r\n\x1a\n")
    table = tmp_path / "t.fap"
    assert (
        main(
            [
                "animate",
                str(EXAMPLES / "figure6.txt"),
                "--timing",
                str(EXAMPLES / "figure6.timing.json"),
                "-o",
                str(table),
            ]
        )
        == 0
    )
    assert main(["plot", str(table), "-o", str(out)]) == 0
    assert main(["plot", str(table), "--fap", "48", "-o", str(out)]) == 1  # not in the table: what the file holds
