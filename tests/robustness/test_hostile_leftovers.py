"""The last of issue 16: the library's timeout cap, option errors of huge values, and --max-duration on the
commands that read scripts or TTSI streams without speaking them (plot, conform)."""

from __future__ import annotations

from pathlib import Path

import pytest

from mpeg4fa.errors import UsageError
from mpeg4fa.script import parse_script
from mpeg4fa.speech.engine import MAX_TIMEOUT_S, synthesize
from tests.cli_run import run_mpeg4fa_text as cli


@pytest.mark.parametrize("timeout", [1e10, float("inf"), float("nan"), 0, -1, MAX_TIMEOUT_S + 1, True])
def test_the_library_caps_the_timeout_as_the_command_line_does(timeout: float) -> None:
    with pytest.raises(UsageError, match="timeout_s must be more than 0 and at most 3600 s"):
        synthesize(parse_script("Hi.", "t.txt"), timeout_s=timeout)


def test_a_huge_option_value_is_not_echoed_whole(tmp_path: Path) -> None:
    script = tmp_path / "s.txt"
    script.write_text("Hi.\n")
    for option in ("--voice", "--max-duration", "--rate"):
        run = cli("speak", script, "-o", tmp_path / "t.json", option, "x" * 100_000)
        assert run.returncode == 2, run.stderr
        assert len(run.stderr) < 2000 and "(100000 characters)" in run.stderr, (option, run.stderr[:300])
        assert not (tmp_path / "t.json").exists()


def test_plot_and_conform_take_the_duration_cap(tmp_path: Path) -> None:
    script = tmp_path / "s.txt"
    script.write_text("Hi <PAUSE 3000> there.\n")
    timing = tmp_path / "s.timing.json"
    timing.write_text(
        '{"format": "mpeg4fa-timing", "version": 1, "duration_ms": 4000, "engine": {"name": "hand-written"}, '
        '"phonemes": [], "words": [], "bookmarks": []}'
    )
    run = cli("plot", script, "--timing", timing, "-o", tmp_path / "p.png", "--max-duration", "2s")
    assert run.returncode == 1 and "more than the cap of 2 s" in run.stderr, run.stderr
    assert not (tmp_path / "p.png").exists()
    stream = tmp_path / "s.m4fx"
    encoded = cli("encode", script, "-o", stream, "-q")  # spoken: the stream carries the pause as silence
    assert encoded.returncode == 0, encoded.stderr
    run = cli("conform", stream, "--max-duration", "2s")
    assert run.returncode == 1 and "cap of 2 s" in run.stderr and "s.m4fx" in run.stderr, run.stderr
    assert cli("conform", stream).returncode == 0
