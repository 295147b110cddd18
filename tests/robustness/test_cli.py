"""The commands on bad input: exit code 1, a one-line (or caret) report on stderr, never a traceback; an
existing output file is untouched and no temporary file is left, also on Ctrl-C."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time
from functools import cache
from pathlib import Path

import pytest

from mpeg4fa.cli import main
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.table.io import table_to_bytes
from mpeg4fa.timing.timeline import timeline_to_json
from tests.cli_run import run_mpeg4fa, run_mpeg4fa_text

from .readers import SCRIPT_TEXT, seeds, small_timeline

OLD = b"the previous output, which a failing run must not touch\n"


def _files(tmp_path: Path) -> dict[str, bytes]:
    """Inputs, good and bad, for every reader command."""
    mp4 = seeds("mp4")[0]
    fba = seeds("fba")[0]
    return {
        "cut.mp4": mp4[: len(mp4) // 2],
        "flipped.mp4": mp4[:40] + bytes([mp4[40] ^ 0xFF]) + mp4[41:],
        "cut.m4fx": seeds("flexmux")[0][:-20],
        "cut.fba": fba[: len(fba) - 30],
        "bad.ttsi": seeds("ttsi")[0][:9] + b"\xff" * 8,
        "noise.bin": b"\x00\x00\x01\xb0" + bytes(range(256)),
        "bad.fap": b"2.1 x 25 2\n0 1 0\n",
        "bad.csv": b"frame,open_jaw\n0,1\n",
        "bad.json": b'{"format": "mpeg4fa-fap-table", "version": 1, "fps": "25", "num_frames": 1, "frames": [',
        "bad.npz": seeds("npz")[0][:300],
        "bad.txt": b"Hello <FAP 2 1 40 500 world.\n<speak>hi</speak> &amp; <FAP 99 1 1>\n",
        "good.txt": SCRIPT_TEXT.encode(),
        "bad.timing.json": timeline_to_json(small_timeline()).replace('"version": 1', '"version": 7').encode(),
        "truncated.timing.json": timeline_to_json(small_timeline()).encode()[:200],
        "binary.txt": b"Hi \xff\xfe there.",
    }


# (command line, the output it would write); {d} is the folder
COMMANDS = [
    ("decode {d}/cut.mp4 -o {d}/out.fap", "out.fap"),
    ("decode {d}/flipped.mp4 -o {d}/out.fap", "out.fap"),
    ("decode {d}/cut.m4fx -o {d}/out.fap", "out.fap"),
    ("decode {d}/cut.fba -o {d}/out.csv", "out.csv"),
    ("decode {d}/bad.ttsi --path vtts --no-speech -o {d}/out.json", "out.json"),
    ("decode {d}/noise.bin -o {d}/out.fap", "out.fap"),
    ("decode {d}/cut.mp4 --path vtts --no-speech -o {d}/out.fap", "out.fap"),
    ("inspect {d}/cut.mp4", None),
    ("inspect {d}/cut.fba --json", None),
    ("inspect {d}/bad.ttsi", None),
    ("convert {d}/bad.fap -o {d}/out.csv", "out.csv"),
    ("convert {d}/bad.csv -o {d}/out.fap", "out.fap"),
    ("convert {d}/bad.json -o {d}/out.npz", "out.npz"),
    ("convert {d}/bad.npz -o {d}/out.json", "out.json"),
    ("check {d}/bad.txt", None),
    ("check {d}/binary.txt", None),
    ("animate {d}/good.txt --timing {d}/bad.timing.json -o {d}/out.fap", "out.fap"),
    ("animate {d}/good.txt --timing {d}/truncated.timing.json -o {d}/out.fap", "out.fap"),
    ("animate {d}/bad.txt --timing {d}/bad.timing.json -o {d}/out.fap", "out.fap"),
    ("encode {d}/bad.fap -o {d}/out.mp4", "out.mp4"),
    ("encode {d}/bad.csv -o {d}/out.fba", "out.fba"),
    ("encode {d}/good.txt --timing {d}/bad.timing.json -o {d}/out.mp4", "out.mp4"),
]


def _prepare(tmp_path: Path, output: str | None) -> None:
    for name, data in _files(tmp_path).items():
        (tmp_path / name).write_bytes(data)
    if output is not None:
        (tmp_path / output).write_bytes(OLD)


def _check_report(stderr: str) -> None:
    """``mpeg4fa: <location>: <message>``; further lines only indented (excerpt, caret, hint) or further
    diagnostics of a script and their count."""
    assert "Traceback" not in stderr, stderr
    lines = stderr.rstrip("\n").splitlines()
    assert lines and lines[0].startswith("mpeg4fa: "), stderr
    for line in lines[1:]:
        assert line.startswith("    ") or line.endswith(" errors") or ":" in line.split(" ")[0], stderr


def _check_outputs(tmp_path: Path, output: str | None) -> None:
    if output is not None:
        assert (tmp_path / output).read_bytes() == OLD
    expected = set(_files(tmp_path)) | ({output} if output else set())
    assert {p.name for p in tmp_path.iterdir()} == expected  # no temporary file left


@pytest.mark.parametrize(
    ("command", "output"), COMMANDS, ids=[c.split(" {d}/")[0] + " " + c.split("/")[1].split()[0] for c, _ in COMMANDS]
)
def test_bad_input_in_process(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str, output: str | None
) -> None:
    _prepare(tmp_path, output)
    assert main(command.format(d=tmp_path).split()) == 1
    _check_report(capsys.readouterr().err)
    _check_outputs(tmp_path, output)


@pytest.mark.parametrize(("command", "output"), COMMANDS[::4])
def test_bad_input_in_a_subprocess(tmp_path: Path, command: str, output: str | None) -> None:
    _prepare(tmp_path, output)
    run = run_mpeg4fa_text(*command.format(d=tmp_path).split(), timeout=120)
    assert run.returncode == 1, run.stderr
    _check_report(run.stderr)
    _check_outputs(tmp_path, output)


def test_bad_input_on_stdin(tmp_path: Path) -> None:
    run = run_mpeg4fa("decode", "-", "-o", "-", stdin=seeds("mp4")[0][:500], timeout=120)
    assert run.returncode == 1 and run.stdout == b""
    _check_report(run.stderr.decode())


@cache
def _big_table_bytes(frames: int) -> bytes:
    """A .fap file of ``frames`` frames (made once per process: 60 000 frames take seconds)."""
    table = FapTable.from_frames(25, [{3: k % 500, 19: k % 40, 48: 7 * k} for k in range(frames)])
    return table_to_bytes(table, "fap")


def _big_table(tmp_path: Path, frames: int = 60_000) -> Path:
    path = tmp_path / "big.fap"
    path.write_bytes(_big_table_bytes(frames))
    return path


# A run started in the background (`make test &`, nohup) hands its children SIGINT ignored, and Python then
# installs no KeyboardInterrupt handler: the child scripts put Ctrl-C's usual meaning back first.
_SIGINT_NOTE = "Ctrl-C raises KeyboardInterrupt, also when the test run ignores SIGINT"


def test_ctrl_c_while_the_output_is_written(tmp_path: Path) -> None:
    """SIGINT after the temporary file is full but before the rename: it goes, the old file stays."""
    source = _big_table(tmp_path, 5000)
    out = tmp_path / "out.csv"
    out.write_bytes(OLD)
    # Slow down only the fsync of the output, so that the interrupt lands inside write_output_bytes.
    script = textwrap.dedent(f"""
        import os, signal, sys, time
        signal.signal(signal.SIGINT, signal.default_int_handler)  # {_SIGINT_NOTE}
        from mpeg4fa.cli import main
        def slow_fsync(fd):
            print("writing", file=sys.stderr, flush=True)
            time.sleep(60)
        os.fsync = slow_fsync
        sys.exit(main(["convert", {str(source)!r}, "-o", {str(out)!r}]))
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    assert proc.stderr.readline().strip() == "writing"
    assert any(p.name.endswith(".part") for p in tmp_path.iterdir())  # the write is under way
    proc.send_signal(signal.SIGINT)
    rest = proc.stderr.read()
    assert proc.wait(timeout=30) == 130
    assert "interrupted" in rest and "Traceback" not in rest
    assert out.read_bytes() == OLD
    assert {p.name for p in tmp_path.iterdir()} == {"big.fap", "out.csv"}


@pytest.mark.xdist_group("big_table")  # under xdist's loadgroup: one worker, one _big_table_bytes()
@pytest.mark.parametrize("delay", [0.05, 0.4, 1.0])
def test_ctrl_c_at_any_moment_leaves_nothing_partial(tmp_path: Path, delay: float) -> None:
    """A big conversion interrupted at some moment: either it finished whole, or the old file is intact."""
    source = _big_table(tmp_path)
    out = tmp_path / "out.json"
    out.write_bytes(OLD)
    # Timed from main(): an interrupt while Python itself starts up is no concern of mpeg4fa's.
    script = f"""import signal, sys\nsignal.signal(signal.SIGINT, signal.default_int_handler)  # {_SIGINT_NOTE}
from mpeg4fa.cli import main\nprint("ready", file=sys.stderr, flush=True)
sys.exit(main(["convert", {str(source)!r}, "-o", {str(out)!r}]))"""
    proc = subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    assert proc.stderr.readline().strip() == "ready"
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert "Traceback" not in err
    assert proc.returncode in (0, 130), err
    if proc.returncode == 130:
        assert out.read_bytes() == OLD
    else:
        assert out.read_bytes().startswith(b"{")
    assert {p.name for p in tmp_path.iterdir()} == {"big.fap", "out.json"}


def test_output_folder_that_cannot_be_written(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _prepare(tmp_path, None)
    (tmp_path / "good.fap").write_bytes(table_to_bytes(FapTable.from_frames(25, [{3: 1}]), "fap"))
    target = tmp_path / "missing" / "out.csv"
    assert main(["convert", str(tmp_path / "good.fap"), "-o", str(target)]) == 1
    _check_report(capsys.readouterr().err)
    assert not target.parent.exists()
