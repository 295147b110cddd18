"""Every option of every command is validated when the command line is parsed: a bad value is exit 2 with one
``error:`` line naming the option (after argparse's usage), never a traceback, and nothing is read or written.

The command lines run as a user runs them: ``python -m mpeg4fa ...`` in its own process.  So that a hundred
of them do not each pay the interpreter's and numpy's start-up, one runner process imports mpeg4fa once and
forks a child per command line (``forked_cli.run_many``), which runs ``mpeg4fa/__main__.py`` (``runpy``, as
``python -m`` does) with its own stdout and stderr and exits with the command's exit status.  The cases the
issue names also run in plain subprocesses.  The bad values' tests are one xdist group: their command lines
run once, in one worker.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

from mpeg4fa.bits.listing import MAX_ELEMENTS
from mpeg4fa.cli import build_parser
from mpeg4fa.fileio import MAX_INPUT_BYTES
from mpeg4fa.table.fap_table import MAX_FRAMES
from mpeg4fa.table.io import table_to_bytes
from mpeg4fa.timing.timeline import MAX_DURATION_MS, timeline_to_json

from .forked_cli import ROOT, run_many
from .readers import SCRIPT_TEXT, mp4_seeds, small_table, small_timeline

LONG = "9" * 5000  # past int()'s 4300 digits
BIG_EXPONENT = "1e100000000"  # a 10^8-digit integer if anything converted it exactly

# The command lines, with inputs in the test's folder: each option is added to one of them.
BASES: dict[str, list[str]] = {
    "plot": ["plot", "t.fap", "-o", "o.png"],
    "speak": ["speak", "s.txt", "-o", "o.json", "-q"],
    "animate": ["animate", "s.txt", "--timing", "s.timing.json", "-o", "o.fap", "-q"],
    "encode": ["encode", "s.txt", "--timing", "s.timing.json", "-o", "o.mp4", "-q"],
    "decode": ["decode", "v.mp4", "-o", "o.fap", "-q"],
    "inspect": ["inspect", "v.mp4"],
    "conform": ["conform", "v.mp4", "--no-speech"],
    "render": ["render", "t.fap", "-o", "o.png", "-q"],
    "convert": ["convert", "t.fap", "-o", "o.csv"],
    "import": ["import", "rhubarb", "s.timing.json", "-o", "o.json"],
}

NUMBERS = ["x", "", "1.5", LONG, BIG_EXPONENT, "nan", "inf"]  # not whole numbers, for every integer option
BAD: list[tuple[str, str, list[str]]] = [
    # (base, option, bad values)
    ("plot", "--fap", ["999", "0", "-1", "69", *NUMBERS]),
    ("plot", "--expression", ["9", "0", "-1", "7", *NUMBERS]),
    ("speak", "--timeout", ["1e10", "inf", "nan", "0", "-1", "3601", "x", LONG]),
    ("animate", "--timeout", ["1e10", "-inf"]),
    ("encode", "--timeout", ["1e400"]),
    ("speak", "--rate", ["79", "451", "x"]),
    ("speak", "--pitch", ["-1", "101", "x"]),
    ("encode", "--fap-quant", ["32", "-1", *NUMBERS]),
    ("encode", "--intra-period", ["-1", str(MAX_FRAMES + 1), "1e10", *NUMBERS]),
    ("encode", "--mask-type", ["0", "3", "x"]),
    ("encode", "--gender", ["2", "-1", "x"]),
    ("encode", "--age", ["8", "-1", "x"]),
    ("encode", "--speech-rate", ["16", "-1", "x"]),
    ("encode", "--language", ["", "12", "engl", "e n", "x" * 5000]),
    ("inspect", "--offset", ["-1", str(8 * MAX_INPUT_BYTES + 1), *NUMBERS]),
    ("inspect", "--max-elements", ["0", "-1", str(MAX_ELEMENTS + 1), *NUMBERS]),
    ("conform", "--decoder-timeout", ["0", "-1", "3601", *NUMBERS]),
    ("conform", "--tolerance", ["-1", str((1 << 32) + 1), *NUMBERS]),
    ("render", "--size", ["15", "4097", "0", "-512", *NUMBERS]),
    ("render", "--frame", ["-1", str(MAX_FRAMES), *NUMBERS]),
    ("render", "--max-fps", ["0", "-1", "1e10", "x", BIG_EXPONENT]),
    ("animate", "--to", ["bmp", ""]),
    ("animate", "--audio-duration-ms", ["-1", str(MAX_DURATION_MS + 1), "x"]),
    ("animate", "--tail-ms", ["-1", "60001", "x"]),
    ("animate", "--drop-pauses-over-ms", ["0", "-1", "x"]),
    ("import", "--tail-ms", ["-1", LONG]),
    ("decode", "--unsent", ["x"]),
    ("decode", "--format", ["wav"]),
    ("decode", "--path", ["both"]),
    ("decode", "--to", ["txt"]),
    ("convert", "--frame-numbers", ["x"]),
    ("convert", "--visemes", ["x"]),
    ("convert", "--fap-dialect", ["x"]),
    ("encode", "--container", ["avi"]),
    ("encode", "--start-codes", ["x"]),
    ("encode", "--header", ["x"]),
    ("encode", "--ranges", ["x"]),
    ("encode", "--fba-sample-entry", ["x"]),
    ("encode", "--transition", ["x"]),
    ("render", "--sheet", ["x"]),
    ("render", "--to", ["bmp"]),
    ("render", "--path", ["x"]),
]
CASES = [(base, option, value) for base, option, values in BAD for value in values]


def _argv(base: str, option: str, value: str) -> list[str]:
    return [*BASES[base], f"{option}={value}"]  # --opt=value: a value that starts with '-' stays a value


@pytest.fixture(scope="module")
def inputs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("options")
    (folder / "t.fap").write_bytes(table_to_bytes(small_table(), "fap"))
    (folder / "s.txt").write_text(SCRIPT_TEXT)
    (folder / "s.timing.json").write_text(timeline_to_json(small_timeline()))
    (folder / "v.mp4").write_bytes(mp4_seeds()[0])
    return folder


def assert_usage_error(code: object, stderr: str, option: str) -> None:
    """Exit 2; argparse's usage lines, then one ``error:`` line naming the option; no traceback."""
    assert code == 2, (code, stderr)
    assert "Traceback" not in stderr, stderr
    lines = stderr.rstrip("\n").splitlines()
    errors = [line for line in lines if ": error: " in line]
    assert len(errors) == 1 and errors[0] == lines[-1], stderr
    assert f"error: argument {option}" in errors[0], stderr
    assert lines[0].startswith("usage: mpeg4fa ") and all(line.startswith(" ") for line in lines[1:-1]), stderr
    assert len(errors[0]) < 400, errors[0]  # a hostile value is not echoed whole


@pytest.fixture(scope="module")
def results(inputs: Path) -> dict[tuple[str, str, str], dict[str, object]]:
    rows = run_many([_argv(*case) for case in CASES], inputs)
    return dict(zip(CASES, rows))


@pytest.mark.xdist_group("cli_options_bad_values")
@pytest.mark.parametrize(("base", "option", "value"), CASES, ids=[f"{c[1]}={c[2][:12]}" for c in CASES])
def test_a_bad_option_value_is_a_usage_error(
    results: dict[tuple[str, str, str], dict[str, object]], inputs: Path, base: str, option: str, value: str
) -> None:
    row = results[(base, option, value)]
    assert_usage_error(row["exit"], str(row["stderr"]), option)


@pytest.mark.xdist_group("cli_options_bad_values")
def test_nothing_was_written(results: dict[tuple[str, str, str], dict[str, object]], inputs: Path) -> None:
    assert results  # every case has run
    assert sorted(p.name for p in inputs.iterdir()) == ["s.timing.json", "s.txt", "stderr.txt", "t.fap", "v.mp4"]


def test_good_values_still_pass(inputs: Path, tmp_path: Path) -> None:
    """The bounds are not off by one: the extreme good values are accepted (commands that do not speak)."""
    for path in inputs.iterdir():
        (tmp_path / path.name).write_bytes(path.read_bytes())
    argvs = [
        [*BASES["plot"], "--fap", "3"],
        ["plot", "s.txt", "--timing", "s.timing.json", "-o", "o.png", "--fap", "2", "--expression", "1"],
        ["plot", "s.txt", "--timing", "s.timing.json", "-o", "o.png", "--fap", "2", "--expression", "6"],
        [*BASES["encode"], "--fap-quant", "31", "--intra-period", "0", "--age", "7", "--speech-rate", "15"],
        [*BASES["encode"], "--fap-quant", "0", "--mask-type", "2", "--gender", "1", "--language", "deu"],
        [*BASES["encode"], "--timeout", "3600", "--language", "en"],
        [*BASES["inspect"], "--offset", str(8 * MAX_INPUT_BYTES)],
        [*BASES["inspect"], "--max-elements", "1"],
        [*BASES["inspect"], "--max-elements", str(MAX_ELEMENTS)],
        [*BASES["render"], "--size", "16", "--frame", "11"],
        [*BASES["animate"], "--tail-ms", "60000", "--audio-duration-ms", "0", "--drop-pauses-over-ms", "1"],
        [*BASES["animate"], "--to", "csv"],
    ]
    for argv, row in zip(argvs, run_many(argvs, tmp_path)):
        assert row["exit"] == 0, (argv, row)


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (["plot", "t.fap", "-o", "o.png", "--fap", "999"], "--fap"),
        (["plot", "t.fap", "-o", "o.png", "--fap", "0"], "--fap"),
        (["plot", "t.fap", "-o", "o.png", "--fap=-1"], "--fap"),
        (
            ["plot", "s.txt", "--timing", "s.timing.json", "-o", "o.png", "--fap", "2", "--expression", "9"],
            "--expression",
        ),
        (["speak", "s.txt", "-o", "o.json", "--timeout", "1e10"], "--timeout"),
    ],
)
def test_the_named_cases_in_a_plain_subprocess(inputs: Path, argv: list[str], option: str) -> None:
    run = subprocess.run(
        [sys.executable, "-m", "mpeg4fa", *argv],
        cwd=inputs,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )
    assert_usage_error(run.returncode, run.stderr, option)
    assert not (inputs / "o.png").exists() and not (inputs / "o.json").exists()


# Options whose values are free text: paths, names, a voice (checked by the engine: exit 2), a pattern.
FREE_TEXT = {"input", "output", "script", "timing", "audio", "voice", "name", "file", "suite", "k", "decoder"}


def test_every_option_with_a_value_is_validated_by_argparse() -> None:
    """Walk every command's parser: an option that takes a value has choices or a type of its own (not int,
    float or str, which accept any size and, for float, inf and nan), or is free text."""
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    unchecked = [
        f"{name} {action.option_strings or action.dest}"
        for name, command in sub.choices.items()
        for action in command._actions
        if action.nargs != 0
        and not isinstance(action, argparse._HelpAction)
        and action.choices is None
        and action.type in (None, int, float, str)
        and action.dest not in FREE_TEXT
    ]
    assert unchecked == []
    covered = {option for _, option, _ in BAD}
    numeric = {
        s
        for command in sub.choices.values()
        for action in command._actions
        if action.nargs != 0 and action.type not in (None, str) and action.option_strings
        for s in action.option_strings[-1:]
    }
    others = {"--fps", "--lambda", "--max-frames", "--anticipation-ms", "--carryover-ms", "--min-hold-ms"}
    others |= {"--max-duration"}  # the other engineers' options, tested with their bounded parsers
    assert numeric - others - covered == set()
