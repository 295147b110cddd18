"""Hostile text: every script, TTSI text and text table has a bounded cost, whatever is in it.

Each test builds its own small reproducer.  Memory is judged by tracemalloc peaks in-process, or in a
subprocess that runs the real command line (``mpeg4fa.cli.main``) under an address-space cap
(``RLIMIT_AS``) a fixed headroom above what the interpreter already uses; nothing is timed.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import textwrap
import tracemalloc
from pathlib import Path

import pytest

from mpeg4fa.errors import EXCERPT_RADIUS, MAX_REPORTED_ERRORS, InputError, ScriptError
from mpeg4fa.script import parse_script, parse_script_bytes

ROOT = Path(__file__).resolve().parents[2]

# Runs ``main(argv)`` under RLIMIT_AS = the address space in use + HEADROOM; prints the exit code last.
_CAPPED_MAIN = textwrap.dedent(
    """
    import resource, sys
    from mpeg4fa.cli import main
    import mpeg4fa.cli.commands, mpeg4fa.codecs.ttsi, mpeg4fa.vtts.decoder  # imported before the cap
    headroom = int(sys.argv[1])
    with open("/proc/self/status") as f:
        used = next(int(line.split()[1]) << 10 for line in f if line.startswith("VmSize"))
    resource.setrlimit(resource.RLIMIT_AS, (used + headroom, resource.getrlimit(resource.RLIMIT_AS)[1]))
    code = main(sys.argv[2:])
    sys.stderr.flush()
    print(f"exit {code}")
    """
)


def run_capped(argv: list[str], headroom: int = 256 << 20, timeout: float = 300) -> tuple[int, str]:
    """(exit code, stderr) of ``mpeg4fa ARGV`` in a subprocess with ``headroom`` bytes of address space to spare."""
    run = subprocess.run(
        [sys.executable, "-c", _CAPPED_MAIN, str(headroom), *argv],
        cwd=ROOT,
        capture_output=True,
        timeout=timeout,
        check=False,
    )
    out = run.stdout.decode("utf-8", "replace")
    err = run.stderr.decode("utf-8", "replace")
    assert "Traceback" not in err and "MemoryError" not in err, err[-3000:]
    found = re.search(r"exit (\d+)\s*$", out)
    assert found is not None, (run.returncode, out[-500:], err[-3000:])
    return int(found.group(1)), err


def _carets(report: str) -> list[tuple[str, int]]:
    """(excerpt, caret column 0-based) of every caret block of a report."""
    lines = report.splitlines()
    return [
        (lines[k - 1][4:], lines[k].index("^") - 4)
        for k in range(1, len(lines))
        if lines[k].strip() == "^" and lines[k].startswith("    ")
    ]


# --- 1. error reports: bounded excerpts, a bounded number of errors ---------------------------------------


def test_a_long_line_of_errors_gives_a_short_report(tmp_path: Path) -> None:
    """20 KB of '<' on one line: 20,000 errors.  The report lists 20 of them, each with a window of the line."""
    script = tmp_path / "lt.txt"
    script.write_text("<" * 20_000 + "\n", encoding="utf-8")
    code, err = run_capped(["check", str(script)])
    assert code == 1
    assert len(err) < 10_000, len(err)
    assert err.startswith(f"mpeg4fa: {script}:1:1: unterminated tag")
    assert f"... and {20_000 - MAX_REPORTED_ERRORS:,} more errors\n20,000 errors\n" in err
    blocks = _carets(err)
    assert len(blocks) == MAX_REPORTED_ERRORS
    for shown, caret in blocks:
        assert len(shown) <= 2 * EXCERPT_RADIUS + 3 and shown.endswith("…")
        assert shown[caret] == "<"


def test_the_excerpt_window_follows_the_column(tmp_path: Path) -> None:
    """An error in the middle of a 10,000-character line: ±60 characters, cut marks, the caret under it."""
    line = "x" * 5000 + "<voice>" + "y" * 5000
    with pytest.raises(ScriptError) as info:
        parse_script("first line\n" + line + "\nlast", "s.txt")
    report = str(info.value)
    assert report.startswith("s.txt:2:5001: unknown tag '<voice>'")
    ((shown, caret),) = _carets(report)
    assert shown == "…" + "x" * EXCERPT_RADIUS + "<voice>" + "y" * (EXCERPT_RADIUS - 6) + "…"
    assert shown[caret] == "<" and caret == EXCERPT_RADIUS + 1
    # near the start of the line: no cut mark on the left, the caret at the column
    with pytest.raises(ScriptError) as info:
        parse_script("ab <voice>" + "z" * 500)
    ((shown, caret),) = _carets(str(info.value))
    assert shown.startswith("ab <voice>") and shown.endswith("…") and caret == 3


def test_escape_sequences_never_reach_the_terminal() -> None:
    """The excerpt of a control-character error shows U+FFFD in its place, one for one."""
    with pytest.raises(ScriptError) as info:
        parse_script("red \x1b[31m alert \x9b2J and \u202eevil")
    report = str(info.value)
    assert "\x1b" not in report and "\x9b" not in report and "\u202e" not in report
    (shown, caret), *_ = _carets(report)
    assert shown[caret] == "\ufffd" and shown.startswith("red \ufffd[31m")


def test_script_errors_are_kept_in_bounded_memory() -> None:
    """Parsing 20 KB of '<' keeps 20 diagnostics with short excerpts (the old parser held 20,000 copies of
    the line: 400 MB)."""
    text = "<" * 20_000
    tracemalloc.start()
    try:
        with pytest.raises(ScriptError) as info:
            parse_script(text)
        report = str(info.value)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert info.value.count == 20_000 and len(info.value.diagnostics) == MAX_REPORTED_ERRORS
    assert len(report) < 10_000
    assert peak < 4 << 20, peak


def test_long_tokens_are_cut_in_messages() -> None:
    """A 100,000-character argument is quoted with its first 30 characters."""
    with pytest.raises(ScriptError) as info:
        parse_script("a <FAP 3 " + "q" * 100_000 + " 0> b")
    assert len(str(info.value)) < 500
    assert "expected an integer, found 'qqqqqqqqqqqqqqqqqqqqqqqqqqqqqq…'" in str(info.value)


def test_many_numbers_in_one_tag() -> None:
    """A tag of 200,000 numbers: one error with the count."""
    tracemalloc.start()
    try:
        with pytest.raises(ScriptError) as info:
            parse_script("a <FAP" + " 1" * 200_000 + "> b")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert info.value.count == 1 and "found 200000 number(s)" in info.value.message
    assert peak < 4 << 20, peak


def test_invalid_utf8_after_a_long_prefix() -> None:
    """The position of a bad byte after 100,000 lines, without a table of line starts."""
    with pytest.raises(ScriptError) as info:
        parse_script_bytes(b"ok\n" * 100_000 + b"ab\xffc")
    d = info.value.diagnostics[0]
    assert (d.line, d.column) == (100_001, 3) and d.excerpt is None


def _ttsi_of_text(text: bytes, units: int) -> bytes:
    """A raw .ttsi stream of ``units`` access units of one sentence, each with TTS_Text ``text``."""
    from mpeg4fa.codecs.ttsi.encoder import TtsiAccessUnit, TtsiOptions, TtsiStream, encode_ttsi
    from mpeg4fa.codecs.ttsi.rawfile import write_ttsi_file
    from mpeg4fa.codecs.ttsi.syntax import TtsSentence, write_tts_sentence

    base = encode_ttsi(parse_script("Hi."), None, TtsiOptions(prosody=False))
    seq = base.config.tts_sequence
    payload = write_tts_sentence(seq, TtsSentence(0, text=text))
    aus = tuple(TtsiAccessUnit(payload, k, 1, 0) for k in range(units))
    return write_ttsi_file(TtsiStream(base.config, base.config_bytes, aus))


def test_a_ttsi_text_of_errors_gives_a_short_report(tmp_path: Path) -> None:
    """263 KB of '<' as the TTS_Text of one sentence (64 access units): the old report ran out of memory."""
    stream = tmp_path / "lt.ttsi"
    stream.write_bytes(_ttsi_of_text(b"<" * 4095, 64))
    assert stream.stat().st_size > 260_000
    code, err = run_capped(["decode", str(stream), "--path", "vtts", "--no-speech", "-o", str(tmp_path / "x.fap")])
    assert code == 1
    assert len(err) < 10_000, len(err)
    assert err.startswith("mpeg4fa: ") and "TTS_Text" in err and f"{64 * 4095:,} errors" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lt.ttsi"]


def test_table_reader_excerpts_are_cut() -> None:
    """Readers that keep the whole line as the excerpt (here the .fap reader) print a window of it."""
    from mpeg4fa.table.io import read_table_bytes

    data = "2.1 t 25 2\n" + "1 " * 68 + "\n0 " + " ".join(["0"] * 5000) + " oops\n"
    with pytest.raises(InputError) as info:
        read_table_bytes(data.encode(), "fap", "t.fap")
    assert len(info.value.excerpt or "") > 10_000  # the reader keeps the whole line ...
    report = str(info.value)
    assert len(report) < 1000, len(report)  # ... the report shows a window of it
    ((shown, caret),) = _carets(report)
    assert len(shown) == 2 * EXCERPT_RADIUS + 3 and shown[0] == shown[-1] == "…"
    assert caret == EXCERPT_RADIUS + 1


def test_check_json_of_a_bad_script_is_bounded(tmp_path: Path) -> None:
    """``check --json`` of a bad script reports like ``check``: exit 1, a bounded report, nothing on stdout."""
    script = tmp_path / "bad.txt"
    script.write_text(("a <b> " * 5000 + "\n") * 4, encoding="utf-8")
    run = subprocess.run(
        [sys.executable, "-m", "mpeg4fa", "check", "--json", str(script)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert run.returncode == 1 and run.stdout == ""
    assert len(run.stderr) < 10_000 and "20,000 errors" in run.stderr
    with pytest.raises(json.JSONDecodeError):
        json.loads(run.stderr)


def test_reading_an_input_reserves_what_is_there(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A 10-byte input costs bytes, not the 1 GiB input limit (a buffered ``read(limit + 1)`` reserves it)."""
    import io
    import os

    from mpeg4fa.fileio import read_input_bytes

    small = tmp_path / "small.txt"
    small.write_bytes(b"Hello you.")
    read_fd, write_fd = os.pipe()
    os.write(write_fd, b"Hello pipe.")
    os.close(write_fd)
    with open(read_fd, "rb") as pipe:
        monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(pipe))
        tracemalloc.start()
        try:
            assert read_input_bytes(small) == b"Hello you."
            assert read_input_bytes("-") == b"Hello pipe."
            _, peak = tracemalloc.get_traced_memory()
        finally:
            tracemalloc.stop()
    assert peak < 4 << 20, peak
