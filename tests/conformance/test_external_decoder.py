"""``conform --suite S --decoder 'CMD {input} {output}'``: the suite run on another decoder, as fluster does.

The decoder here is mpeg4fa's own command line behind a wrapper (the suites must pass, the negative one
by rejecting every vector), and wrappers that are wrong on purpose: a changed value, non-canonical text, a
failure, no output, a hang, a decoder that accepts damaged streams.
"""

from __future__ import annotations

import shlex
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from mpeg4fa.conformance import load_suite
from tests.cli_run import ROOT, run_mpeg4fa_text

from .decode_server import decode_server

FAP_SUITE = ROOT / "conformance" / "suites" / "mpeg4fa-fap.json"
VTTS_SUITE = ROOT / "conformance" / "suites" / "mpeg4fa-vtts.json"
NEGATIVE_SUITE = ROOT / "conformance" / "suites" / "mpeg4fa-negative.json"
DECODE = f"{shlex.quote(sys.executable)} -m mpeg4fa decode {{input}} -o {{output}} -q"


def _wrapper(tmp_path: Path, body: str, decode: str) -> str:
    """A decoder command: a Python script that decodes with mpeg4fa into ``text`` (the .fap text that
    ``mpeg4fa decode SOURCE -o OUT.fap -q`` writes, through ``decode``: decode_server's command, mpeg4fa's
    command line without an interpreter start) and then runs ``body``."""
    script = tmp_path / "wrapper.py"
    script.write_text(
        "import os, shlex, subprocess, sys\n"
        "source, target = sys.argv[1], sys.argv[2]\n"
        "decoded = target + '.mpeg4fa.fap'\n"
        f"argv = [{{'{{input}}': source, '{{output}}': decoded}}.get(a, a) for a in shlex.split({decode!r})]\n"
        "subprocess.run(argv, check=True)\n"
        "with open(decoded, 'rb') as f:\n"
        "    text = f.read().decode()\n"
        "os.remove(decoded)\n" + body
    )
    return f"{shlex.quote(sys.executable)} {shlex.quote(str(script))} {{input}} {{output}}"


def test_mpeg4fa_behind_a_wrapper_passes_the_suites(served: dict[str, str]) -> None:
    run = run_mpeg4fa_text("conform", "--suite", FAP_SUITE, "--decoder", served["decode"])
    assert run.returncode == 0, run.stdout + run.stderr
    assert run.stdout.rstrip().endswith(f"{len(load_suite(FAP_SUITE).vectors)} pass"), run.stdout
    run = run_mpeg4fa_text("conform", "--suite", VTTS_SUITE, "-k", "fps", "--decoder", served["both"])
    assert run.returncode == 0 and run.stdout.rstrip().endswith("4 pass"), run.stdout + run.stderr
    # and as a user runs it: a process of its own per vector
    run = run_mpeg4fa_text("conform", "--suite", FAP_SUITE, "-k", "all_66_faps", "--decoder", DECODE)
    assert run.returncode == 0 and run.stdout.rstrip().endswith("2 pass"), run.stdout + run.stderr
    vtts = DECODE.replace("decode {input}", "decode {input} --path vtts")
    run = run_mpeg4fa_text(
        "conform", "--suite", VTTS_SUITE, "-k", "hermite", "--decoder", vtts, "--decoder-path", "vtts"
    )
    assert run.returncode == 0 and " pass" in run.stdout, run.stdout + run.stderr


def test_a_wrong_value_fails_with_the_first_difference(tmp_path: Path, served: dict[str, str]) -> None:
    changed = _wrapper(
        tmp_path,
        "lines = text.split('\\n')\n"
        "values = lines[8].split()\n"  # frame 3's value line: its first value, one more
        "values[1] = str(int(values[1]) + 1)\n"
        "lines[8] = ' '.join(values)\n"
        "open(target, 'w').write('\\n'.join(lines))\n",
        served["decode"],
    )
    run = run_mpeg4fa_text("conform", "--suite", FAP_SUITE, "-k", "masks_skips", "--decoder", changed)
    assert run.returncode == 3, run.stdout + run.stderr
    assert "fail" in run.stdout and "the tables differ" in run.stdout and "frame 3" in run.stdout, run.stdout


def test_non_canonical_text_fails_and_says_so(tmp_path: Path, served: dict[str, str]) -> None:
    body = "open(target, 'w', newline='').write(text.replace('\\n', '\\r\\n'))\n"
    crlf = _wrapper(tmp_path, body, served["decode"])
    run = run_mpeg4fa_text("conform", "--suite", FAP_SUITE, "-k", "masks_skips", "--decoder", crlf)
    assert run.returncode == 3 and "not written as canonical .fap text" in run.stdout, run.stdout


def test_a_failing_silent_or_hanging_decoder_is_an_error(tmp_path: Path, served: dict[str, str]) -> None:
    for body, needle, extra in (
        ("sys.stderr.write('bad stream\\n'); sys.exit(4)\n", "the decoder exited 4: bad stream", []),
        ("pass\n", "the decoder wrote no {output} file", []),
        ("import time; time.sleep(30)\n", "did not finish within 1 s", ["--decoder-timeout", "1"]),
    ):
        run = run_mpeg4fa_text(
            "conform",
            "--suite",
            FAP_SUITE,
            "-k",
            "masks_skips",
            "--decoder",
            _wrapper(tmp_path, body, served["decode"]),
            *extra,
        )
        assert run.returncode == 3 and "error" in run.stdout and needle in run.stdout, (body, run.stdout)


def test_the_command_is_checked_before_any_vector() -> None:
    for command, needle in (
        ("mydec {input}", "must name {output}"),
        ("mydec 'unclosed {input} {output}", "No closing quotation"),
    ):
        run = run_mpeg4fa_text("conform", "--suite", FAP_SUITE, "--decoder", command)
        assert run.returncode == 2 and needle in run.stderr, run.stderr
    run = run_mpeg4fa_text("conform", "--suite", FAP_SUITE, "--decoder", DECODE, "--update")
    assert run.returncode == 2 and "not with --decoder" in run.stderr


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, str]]:
    """The decoder commands of decode_server: mpeg4fa's command line without an interpreter start per vector."""
    with decode_server(tmp_path_factory.mktemp("decode-server")) as commands:
        yield commands


def test_mpeg4fa_behind_a_wrapper_rejects_the_negative_suite(served: dict[str, str]) -> None:
    count = len(load_suite(NEGATIVE_SUITE).vectors)
    run = run_mpeg4fa_text("conform", "--suite", NEGATIVE_SUITE, "--decoder", served["both"])
    assert run.returncode == 0, run.stdout + run.stderr
    assert run.stdout.rstrip().endswith(f"{count} pass") and run.stdout.count("rejected: ") == count, run.stdout


def test_a_decoder_that_accepts_damaged_streams_fails_the_negative_suite(tmp_path: Path) -> None:
    count = len(load_suite(NEGATIVE_SUITE).vectors)
    accepts = tmp_path / "accepts.py"
    accepts.write_text("import sys\nopen(sys.argv[2], 'w').write('2.1 x 25 0\\n')\n")
    command = f"{shlex.quote(sys.executable)} {shlex.quote(str(accepts))} {{input}} {{output}}"
    run = run_mpeg4fa_text("conform", "--suite", NEGATIVE_SUITE, "--decoder", command)
    assert run.returncode == 3 and run.stdout.count("should be rejected (exit status 0") == count, run.stdout
    # a non-zero exit status is not enough: the decoder must not have written its output either
    partial = tmp_path / "partial.py"
    partial.write_text("import sys\nopen(sys.argv[2], 'w').write('2.1 x 25 0\\n')\nsys.exit(1)\n")
    command = f"{shlex.quote(sys.executable)} {shlex.quote(str(partial))} {{input}} {{output}}"
    run = run_mpeg4fa_text("conform", "--suite", NEGATIVE_SUITE, "-k", "marker_bit", "--decoder", command)
    assert run.returncode == 3 and "should be rejected (exit status 1, output written: True)" in run.stdout, run.stdout
