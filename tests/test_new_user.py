"""Issue 17, "wrong results, late failures": the command line as a new user meets it, through subprocess.

Each case was a wrong result with exit 0, or a failure found only after all the work: a table piped into
``render -`` spoken as a script, outputs checked only at the end, an output that overwrote its input, a
``.fap`` on stdout whose header said 0 frames, ``conform`` printing ``md5 None``, a TTSI-only input
refused by ``decode`` without ``--path``, options that silently did not apply.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.table.io import read_table_bytes, sniff_table, table_to_bytes
from tests.cli_run import run_mpeg4fa as cli
from tests.speech_cache import SpeechCache

SCRIPT = "Hello <FAP 2 1 40 300> there.\n"


@pytest.fixture(scope="module")
def work(tmp_path_factory: pytest.TempPathFactory, speech: SpeechCache) -> Path:
    """A folder with a script, its timing, a table, an MP4 with both streams and one with TTSI only."""
    folder = tmp_path_factory.mktemp("user")
    (folder / "s.txt").write_text(SCRIPT, encoding="utf-8")
    (folder / "s.timing.json").write_text(speech.timing_file(SCRIPT).read_text(encoding="utf-8"))
    table = FapTable.from_frames(25, [{3: 10 * k, 31: 50} for k in range(20)])
    (folder / "t.fap").write_bytes(table_to_bytes(table, "fap"))
    for name, extra in (("both.mp4", ()), ("ttsi.mp4", ("--no-fap-stream",)), ("s.ttsi", ())):
        run = cli("encode", "s.txt", "--timing", "s.timing.json", *extra, "-o", name, "-q", cwd=folder)
        assert run.returncode == 0, run.stderr
    return folder


def test_a_table_on_stdin_is_read_as_a_table(work: Path) -> None:
    fap = (work / "t.fap").read_bytes()
    run = cli("render", "-", "--frame", "3", "-o", "frame.png", "-q", cwd=work, stdin=fap)
    assert run.returncode == 0 and b"speech:" not in run.stderr, run.stderr
    assert (work / "frame.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    run = cli("plot", "-", "-o", "stdin.png", cwd=work, stdin=fap)
    assert run.returncode == 0 and (work / "stdin.png").exists(), run.stderr
    csv = table_to_bytes(read_table_bytes(fap, "fap").table, "csv")
    assert [sniff_table(fap), sniff_table(csv), sniff_table(b"Hello there, 2 words.\n")] == ["fap", "csv", None]


def test_a_script_of_numbers_is_spoken_with_a_warning(work: Path) -> None:
    run = cli("animate", "-", "-o", "numbers.fap", "-q", cwd=work, stdin=b"2.1 x 25 3\n1 0 0 1 0 0 0 5 6 7\n")
    assert run.returncode == 0, run.stderr
    assert b"the script's words are numbers: is it a FAP table?" in run.stderr


def test_the_output_place_is_checked_before_any_work(work: Path) -> None:
    for argv in (
        ["render", "s.txt", "-o", "nosuchdir/x.gif"],
        ["encode", "s.txt", "-o", "nosuchdir/x.mp4"],
        ["speak", "s.txt", "-o", "x.json", "--audio", "nosuchdir/x.wav"],
    ):
        run = cli(*argv, cwd=work)
        assert run.returncode == 1, (argv, run.stderr)
        assert b"cannot write: there is no folder 'nosuchdir'" in run.stderr and b"speech:" not in run.stderr
    run = cli("decode", "both.mp4", "-o", work, cwd=work)
    assert run.returncode == 1 and b"it is a folder" in run.stderr


def test_an_output_that_is_an_input_is_refused(work: Path) -> None:
    before = (work / "s.txt").read_bytes()
    os.link(work / "s.txt", work / "link.txt")  # the same file under another name
    try:
        for argv in (["encode", "s.txt", "-o", "s.txt", "--container", "mp4"], ["animate", "s.txt", "-o", "link.txt"]):
            run = cli(*argv, cwd=work)
            assert run.returncode == 2 and b"the output is also an input" in run.stderr, (argv, run.stderr)
    finally:
        os.unlink(work / "link.txt")
    assert (work / "s.txt").read_bytes() == before
    run = cli("speak", "s.txt", "-o", "same.json", "--audio", "same.json", cwd=work)
    assert run.returncode == 2 and b"named for two outputs" in run.stderr and not (work / "same.json").exists()


def test_fap_text_on_stdout_has_its_frame_count(work: Path) -> None:
    stream = cli("encode", "t.fap", "--container", "flexmux", "-o", "-", "-q", cwd=work).stdout
    whole = cli("decode", "-", "-o", "-", "-q", cwd=work, stdin=stream)
    assert whole.returncode == 0 and whole.stdout.split(b"\n", 1)[0].split()[-1] == b"20"
    streamed = cli("decode", "-", "-o", "-", "--stream", "-q", cwd=work, stdin=stream)
    assert streamed.stdout.split(b"\n", 1)[0].split()[-1] == b"0"
    assert streamed.stdout.split(b"\n", 1)[1] == whole.stdout.split(b"\n", 1)[1]
    run = cli("decode", "both.mp4", "-o", "x.fap", "--stream", cwd=work)
    assert run.returncode == 2 and b"--stream decodes a FlexMux stream from a pipe" in run.stderr


def test_a_bad_audio_file_is_refused_before_drawing(work: Path) -> None:
    run = cli("render", "t.fap", "-o", "x.mp4", "--audio", "s.txt", cwd=work)
    assert run.returncode == 1 and b"s.txt" in run.stderr and b"not a WAV file" in run.stderr, run.stderr
    assert b"frame" not in run.stderr.split(b"not a WAV")[0] and not (work / "x.mp4").exists()


def test_plot_writes_the_format_its_extension_names(work: Path) -> None:
    for name, magic in (("p.svg", b"<?xml"), ("p.pdf", b"%PDF"), ("p.png", b"\x89PNG")):
        assert cli("plot", "t.fap", "-o", name, cwd=work).returncode == 0
        first = (work / name).read_bytes()
        assert first.startswith(magic), name
        assert cli("plot", "t.fap", "-o", name, cwd=work).returncode == 0
        assert (work / name).read_bytes() == first, f"{name}: the same input gives the same bytes"
    run = cli("plot", "t.fap", "-o", "p.jpg", cwd=work)
    assert run.returncode == 2 and b"plot writes .png, .svg or .pdf" in run.stderr and not (work / "p.jpg").exists()


def test_options_that_do_not_apply_are_refused(work: Path) -> None:
    for argv, needle in (
        (["plot", "t.fap", "-o", "p.png", "--fps", "7"], b"--fps: IN is a FAP table"),
        (["render", "t.fap", "-o", "r.gif", "--transition", "linear"], b"--transition: IN is a FAP table"),
        (["encode", "t.fap", "--timing", "s.timing.json", "-o", "t.mp4"], b"--timing times a script"),
        (["plot", "both.mp4", "-o", "p.png", "--min-hold-ms", "10"], b"IN is a stream"),
    ):
        run = cli(*argv, cwd=work)
        assert run.returncode == 2 and needle in run.stderr, (argv, run.stderr)


def test_plot_of_a_stream_marks_the_bookmarks_of_its_ttsi(work: Path) -> None:
    run = cli("plot", "both.mp4", "-o", "stream.png", "--fap", "2", cwd=work)
    assert run.returncode == 0, run.stderr
    assert (work / "stream.png").read_bytes()[:4] == b"\x89PNG"
    from mpeg4fa.cli import build_parser
    from mpeg4fa.cli.cmd_plot import _load

    table, script, times = _load(build_parser().parse_args(["plot", str(work / "both.mp4"), "-o", "x.png"]))
    assert script is not None and script.text.startswith("Hello") and table.num_frames > 0
    assert len(times) == len(script.bookmarks) == 1 and 0 < times[0] < table.num_frames * 40  # ms


def test_conform_needs_both_paths(work: Path) -> None:
    run = cli("conform", "ttsi.mp4", cwd=work)
    assert run.returncode == 1 and b"ttsi.mp4" in run.stderr and b"no FAP (FBA) stream" in run.stderr
    assert b"None" not in run.stdout


def test_decode_takes_the_vtts_path_when_there_is_no_fap_stream(work: Path) -> None:
    outputs = []
    for name in ("ttsi.mp4", "s.ttsi"):
        run = cli("decode", name, "-o", "-", cwd=work)
        assert run.returncode == 0 and b"decoded along the VTTS path" in run.stderr, run.stderr
        outputs.append(run.stdout)
    assert outputs[0] == outputs[1]  # a raw .ttsi and a TTSI-only MP4 behave the same
    fap = cli("decode", "both.mp4", "-o", "-", cwd=work)
    assert fap.returncode == 0 and b"VTTS" not in fap.stderr


def test_an_empty_script_is_named_and_said_so(work: Path) -> None:
    (work / "empty.txt").write_text("\n  \n<FAP 3 100 200>\n")
    for command in ("encode", "animate", "render"):
        out = {"encode": "e.mp4", "animate": "e.fap", "render": "e.gif"}[command]
        run = cli(command, "empty.txt", "-o", out, cwd=work)
        assert run.returncode == 1, (command, run.stderr)
        assert b"empty.txt: the script has no words to speak" in run.stderr and b"<input>" not in run.stderr


def test_a_language_name_picks_its_voice(work: Path) -> None:
    run = cli("speak", "s.txt", "--voice", "en-gb", "-o", "gb.json", cwd=work)
    assert run.returncode == 0, run.stderr
    assert json.loads((work / "gb.json").read_text())["engine"]["voice"] == "en"
    assert b"voice en for --voice en-gb" in run.stderr and b"x real time" in run.stderr
    run = cli("speak", "s.txt", "--voice", "xx-none", "-o", "none.json", cwd=work)
    assert run.returncode == 2 and b"no voice 'xx-none'" in run.stderr


def test_the_encoder_reports_the_stream_as_the_demo_counts_it(work: Path) -> None:
    """One definition of a FAP stream's size: its decoder configuration and access units (as carried)."""
    import re

    from mpeg4fa.vtts.decoder import demux

    run = cli("encode", "s.txt", "--timing", "s.timing.json", "-o", "report.mp4", cwd=work)
    assert run.returncode == 0, run.stderr
    demuxed = demux((work / "report.mp4").read_bytes())
    carried = len(demuxed.fba_config or b"") + sum(len(u.payload) for u in demuxed.fba_units)
    ttsi = sum(len(u.payload) for u in demuxed.ttsi_units)
    timeline = len(demuxed.timeline_config or b"") + sum(len(u.payload) for u in demuxed.timeline_units)
    frames = sum(u.duration for u in demuxed.fba_units)
    speech_ms = sum(u.duration for u in demuxed.ttsi_units)
    pattern = rb"TTSI (\d+) bytes, (\d+) bit/s; timeline (\d+) bytes, (\d+) bit/s; FAP (\d+) bytes, (\d+) bit/s"
    match = re.search(pattern, run.stderr)
    assert match is not None, run.stderr
    assert [int(x) for x in match.groups()] == [
        ttsi,
        round(ttsi * 8 * 1000 / speech_ms),
        timeline,
        round(timeline * 8 * 1000 / speech_ms),
        carried,
        round(carried * 8 * 25 / frames),
    ]
