"""Hostile text: every script, TTSI text and text table has a bounded cost, whatever is in it.

Each test builds its own small reproducer.  Memory is judged by tracemalloc peaks in-process, or in a
subprocess that runs the real command line (``mpeg4fa.cli.main``) under an address-space cap
(``RLIMIT_AS``) a fixed headroom above what the interpreter already uses; nothing is timed.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import textwrap
import tracemalloc
from collections.abc import Callable
from pathlib import Path
from types import FrameType

import pytest

from mpeg4fa.errors import EXCERPT_RADIUS, MAX_REPORTED_ERRORS, InputError, ScriptError
from mpeg4fa.script import parse_script, parse_script_bytes
from tests.cli_run import run_mpeg4fa, run_mpeg4fa_text

ROOT = Path(__file__).resolve().parents[2]

# Runs ``main(argv)`` under RLIMIT_AS = the address space in use + HEADROOM; prints the exit code last.
_CAPPED_MAIN = textwrap.dedent(
    """
    import resource, sys
    from mpeg4fa.cli import main
    import mpeg4fa.cli.commands, mpeg4fa.codecs.ttsi, mpeg4fa.vtts.decoder  # imported before the cap
    mpeg4fa.cli.commands.load_all()  # every command's modules too (main() imports only its command's)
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
    """A tag of 100,000 numbers: one error with the count."""
    tracemalloc.start()
    try:
        with pytest.raises(ScriptError) as info:
            parse_script("a <FAP" + " 1" * 100_000 + "> b")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert info.value.count == 1 and "found 100000 number(s)" in info.value.message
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
    run = run_mpeg4fa_text("check", "--json", str(script))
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


# --- 2. durations: a cap on speech and pauses, silence never held as samples -------------------------------


def test_pauses_over_the_cap_are_refused_when_the_script_is_read(tmp_path: Path) -> None:
    """384 x <PAUSE 60000> (5 KB; 6.4 h of silence, which was a 1 GB WAV): refused at the pause that passes
    1 h, naming the cap and the option; --max-duration raises it, up to 24 h."""
    from mpeg4fa.script.limits import DEFAULT_MAX_DURATION_MS

    text = "<PAUSE 60000>" * 384
    assert DEFAULT_MAX_DURATION_MS == 3_600_000
    with pytest.raises(ScriptError) as info:
        parse_script(text, "p.txt")
    assert info.value.count == 1
    d = info.value.diagnostics[0]
    assert (d.line, d.column) == (1, 60 * 13 + 8)  # the number of the 61st pause
    assert "the pauses add up to 1 h 1 min here, more than the cap of 1 h (--max-duration raises it" in d.message
    assert len(parse_script(text, max_duration_ms=7 * 3_600_000).sentences) == 384

    script = tmp_path / "p.txt"
    script.write_text(text, encoding="utf-8")
    from mpeg4fa.cli import main

    assert main(["check", str(script)]) == 1
    assert main(["check", str(script), "--max-duration", "7h"]) == 0
    assert main(["check", str(script), "--max-duration", "6h"]) == 1
    assert main(["check", str(script), "--max-duration", "25h"]) == 2  # over what a timeline may hold
    assert main(["check", str(script), "--max-duration", "0"]) == 2


@pytest.mark.parametrize(
    "text,ms", [("90", 90_000), ("90s", 90_000), ("30min", 1_800_000), ("30m", 1_800_000), ("1.5h", 5_400_000)]
)
def test_max_duration_values(text: str, ms: int) -> None:
    from mpeg4fa.speech.cli_support import parse_duration

    assert parse_duration(text) == ms


def test_caps_agree_with_the_timeline_reader() -> None:
    """The highest --max-duration is the longest timeline the reader accepts, and the script's counts fit
    in its lists: what speak writes, mpeg4fa reads."""
    from mpeg4fa.script import limits
    from mpeg4fa.timing import timeline

    assert limits.MAX_DURATION_LIMIT_MS == timeline.MAX_DURATION_MS
    assert max(limits.MAX_WORDS, limits.MAX_BOOKMARKS, limits.MAX_SENTENCES) <= timeline.MAX_EVENTS


def test_silence_is_written_piece_by_piece(tmp_path: Path) -> None:
    """30 minutes of <PAUSE> (79 MB of samples) and two words: the synthesis holds no sample of the silence
    and the WAV is written without it; the bytes are those of the whole audio."""
    import hashlib

    from mpeg4fa.speech import synthesize
    from mpeg4fa.speech.wav import wav_header

    script = parse_script("Hi. " + "<PAUSE 60000>" * 30 + " Bye.")
    tracemalloc.start()
    try:
        spoken = synthesize(script)
        path = tmp_path / "p.wav"
        with open(path, "wb") as f:
            spoken.write_wav(f)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    samples = spoken.samples
    assert samples > 30 * 60 * spoken.sample_rate
    assert path.stat().st_size == 44 + 2 * samples
    assert peak < 8 << 20, peak  # the silence alone is 79 MB
    # the same bytes as the whole WAV made at once (and as the standard library's wave module writes)
    import wave

    with wave.open(str(path), "rb") as w:
        assert (w.getnchannels(), w.getsampwidth(), w.getframerate(), w.getnframes()) == (
            1,
            2,
            spoken.sample_rate,
            samples,
        )
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        while chunk := f.read(1 << 20):
            digest.update(chunk)
    assert digest.hexdigest() == hashlib.sha256(spoken.wav()).hexdigest()
    assert spoken.wav()[:44] == wav_header(samples, spoken.sample_rate)


def test_wav_header_is_the_wave_modules() -> None:
    import io
    import wave

    from mpeg4fa.speech.wav import wav_bytes

    pcm = bytes(range(256)) * 3
    out = io.BytesIO()
    with wave.open(out, "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(22050)
        w.writeframes(pcm)
    assert wav_bytes(pcm, 22050) == out.getvalue()


def test_speech_over_the_cap_stops_at_that_sentence() -> None:
    """Speech that passes the cap is refused at the sentence that passes it, with the next few only queued:
    the workers started are counted, and none is left."""
    from mpeg4fa.speech import synthesize

    script = parse_script("This sentence takes more than a second to say. " * 40, "long.txt")
    started: list[int] = []
    with pytest.raises(InputError) as info:
        synthesize(script, max_duration_ms=2500, _started=started.append)
    message = str(info.value)
    assert message.startswith("long.txt: the speech reaches ") and "more than the cap of 2.5 s" in message
    assert "--max-duration raises it" in message
    assert len(started) <= 2 + 4, started  # the sentences spoken before the cap and the few queued behind
    for pid in started:
        assert not Path(f"/proc/{pid}").exists() or "Z" in Path(f"/proc/{pid}/stat").read_text().split(")")[-1][:3]


def test_speak_writes_a_timeline_its_reader_accepts_at_the_highest_cap(tmp_path: Path) -> None:
    """24 h of pauses with --max-duration 24h: the timeline is written and read back; one more second is
    refused before anything is written."""
    from mpeg4fa.cli import main
    from mpeg4fa.timing import read_timeline

    script = tmp_path / "day.txt"
    script.write_text("<PAUSE 60000>" * 1440, encoding="utf-8")
    out = tmp_path / "day.json"
    assert main(["speak", str(script), "-q", "-o", str(out), "--max-duration", "24h"]) == 0
    assert read_timeline(str(out)).duration_ms == 24 * 3_600_000
    script.write_text("<PAUSE 60000>" * 1440 + "<PAUSE 1000>", encoding="utf-8")
    out.unlink()
    assert main(["speak", str(script), "-q", "-o", str(out), "--max-duration", "24h"]) == 1
    assert not out.exists()


def test_the_timeline_writer_checks_the_readers_caps() -> None:
    from mpeg4fa.speech.cli_support import timeline_file_bytes
    from mpeg4fa.timing.timeline import MAX_DURATION_MS, MAX_EVENTS, BookmarkTiming, Timeline

    with pytest.raises(InputError, match="longer than the 24 h a timeline may have"):
        timeline_file_bytes(Timeline(MAX_DURATION_MS + 1), "s.txt")
    many = (BookmarkTiming(0, 0),) * (MAX_EVENTS + 1)  # the count is checked first: one object will do
    with pytest.raises(InputError, match="5,000,001 bookmarks, more than the 5,000,000"):
        timeline_file_bytes(Timeline(10, bookmarks=many), "s.txt")


def _pause_ttsi(count: int) -> bytes:
    """A raw .ttsi of ``count`` one-minute silence sentences, with prosody (no speech needed)."""
    from mpeg4fa.codecs.ttsi.encoder import encode_ttsi
    from mpeg4fa.codecs.ttsi.rawfile import write_ttsi_file
    from mpeg4fa.timing.timeline import PhonemeTiming, SentenceTiming, Timeline

    script = parse_script("<PAUSE 60000>" * count, max_duration_ms=count * 60_000)
    timeline = Timeline(
        count * 60_000,
        tuple(PhonemeTiming("", k * 60_000, 60_000, "_") for k in range(count)),
        sentences=tuple(SentenceTiming(k, k * 60_000, (k + 1) * 60_000) for k in range(count)),
        engine={"voice": "en-us"},
    )
    return write_ttsi_file(encode_ttsi(script, timeline))


def test_ttsi_silence_over_the_cap_is_refused(tmp_path: Path) -> None:
    """61 one-minute silence sentences in a TTSI stream: refused by the VTTS decoder unless --max-duration
    allows them."""
    from mpeg4fa.cli import main
    from mpeg4fa.script import parse_sentence_texts

    with pytest.raises(ScriptError, match=r"\[sentence 60\]:1:1: the silence sentences add up to 1 h 1 min here"):
        parse_sentence_texts([60_000] * 61)
    assert len(parse_sentence_texts([60_000] * 61, max_duration_ms=2 * 3_600_000).sentences) == 61
    stream = tmp_path / "quiet.ttsi"
    stream.write_bytes(_pause_ttsi(61))
    out = tmp_path / "quiet.csv"
    base = ["decode", str(stream), "--path", "vtts", "--fps", "1", "-q", "-o", str(out)]  # pauses: no engine run
    assert main(base) == 1 and not out.exists()
    assert main([*base, "--max-duration", "2h"]) == 0 and out.exists()


def test_words_bookmarks_and_sentences_are_capped(monkeypatch: pytest.MonkeyPatch) -> None:
    """The counts are checked as the script is read, each error at its place (caps lowered for the test)."""
    from mpeg4fa.script import parser

    monkeypatch.setattr(parser, "MAX_WORDS", 5)
    with pytest.raises(ScriptError) as info:
        parse_script("one two.\nthree \\<four five six seven", "w.txt")
    d = info.value.diagnostics[0]
    assert (d.line, d.column, d.message) == (2, 19, "more than 5 words (the cap of a script)")  # "six"
    monkeypatch.setattr(parser, "MAX_WORDS", 1000)
    monkeypatch.setattr(parser, "MAX_BOOKMARKS", 3)
    with pytest.raises(ScriptError) as info:
        parse_script("a <FAP 3 1 0> b <FAP 3 1 0>\nc <FAP 3 1 0> d <FAP 3 1 0> e <FAP 3 1 0>")
    assert [(x.line, x.column, x.message) for x in info.value.diagnostics] == [
        (2, 17, "more than 3 bookmarks (the cap of a script)")
    ]
    monkeypatch.setattr(parser, "MAX_SENTENCES", 4)
    with pytest.raises(ScriptError) as info:
        parse_script("One. Two. <PAUSE 5> Three. Four. Five.")
    assert info.value.diagnostics[0].column == 28 and "more than 4 sentences" in info.value.message  # "Four."
    with pytest.raises(ScriptError, match="more than 4 sentences"):
        parser.parse_sentence_texts(["a", "b", 5, "c", "d"])


# --- 3. preparing speech text: linear in bookmarks and words ------------------------------------------------


def _lines_run(work: Callable[[], object]) -> int:
    """How many lines of mpeg4fa code ``work()`` executes (generator resumptions included): an operation
    count that does not depend on the machine's speed."""
    package = str(ROOT / "mpeg4fa")
    count = 0

    def local(frame: FrameType, event: str, arg: object) -> Callable[..., object] | None:
        nonlocal count
        if event == "line":
            count += 1
        return local

    def calls(frame: FrameType, event: str, arg: object) -> Callable[..., object] | None:
        return local if frame.f_code.co_filename.startswith(package) else None

    sys.settrace(calls)
    try:
        work()
    finally:
        sys.settrace(None)
    return count


def _bookmarked(n: int, per_sentence: int) -> str:
    parts = []
    for k in range(n):
        parts.append(f"word <FAP 3 {k % 100} 0>")
        if (k + 1) % per_sentence == 0:
            parts.append(".\n")
    return " ".join(parts) + "."


@pytest.mark.parametrize("per_sentence", [10, 100_000], ids=["10-per-sentence", "one-sentence"])
def test_preparing_speech_is_linear_in_bookmarks(per_sentence: int) -> None:
    """Parsing a script and making its SSML documents executes 4x the lines for 4x the bookmarks and words
    (it was quadratic: every bookmark scanned the sentence's words, and its word was looked up in a tuple of
    the whole script's words, made anew for each one: 16,000 bookmarks took 27 s)."""
    from mpeg4fa.speech.ssml import build_document

    def prepare(n: int) -> Callable[[], object]:
        text = _bookmarked(n, per_sentence)
        return lambda: [build_document(s, x) for s in [parse_script(text)] for x in s.sentences]

    small, large = _lines_run(prepare(500)), _lines_run(prepare(2000))
    assert large < 4.4 * small, (small, large)


def test_prepared_documents_are_unchanged() -> None:
    """The SSML documents of the examples and the benchmark corpus, byte for byte as before the linear
    rewrite (the digest was made with the previous code)."""
    import hashlib

    from mpeg4fa.speech.ssml import build_document

    paths = sorted(ROOT.glob("examples/*.txt")) + sorted(p for p in ROOT.glob("bench/corpus/*.txt"))
    digest = hashlib.sha256()
    for path in paths:
        rel = str(path.relative_to(ROOT))
        script = parse_script(path.read_text(encoding="utf-8"), rel)
        for sentence in script.sentences:
            d = build_document(script, sentence)
            digest.update(repr((d.sentence, d.ssml, d.word_spans, d.marks, d.spoken)).encode())
    assert len(paths) == 11
    assert digest.hexdigest() == "d3a934afee9893fc765d099f045158528312c3a2add47c65fe4a02adfbe9f168"


_CPU_CAPPED = textwrap.dedent(
    """
    import resource, sys
    resource.setrlimit(resource.RLIMIT_CPU, (int(sys.argv[1]), int(sys.argv[1]) + 5))
    from mpeg4fa.script import parse_script
    from mpeg4fa.speech.ssml import build_document
    text = sys.stdin.read()
    script = parse_script(text, max_duration_ms=24 * 3600 * 1000)
    documents = [build_document(script, s) for s in script.sentences]
    print(len(script.sentences), len(script.bookmarks), sum(len(d.ssml) for d in documents))
    """
)


@pytest.mark.parametrize(
    "name,text,sentences,bookmarks",
    [
        ("16,000 bookmarks, 10 a sentence", _bookmarked(16_000, 10), 1600, 16_000),
        ("16,000 bookmarks in one sentence", _bookmarked(16_000, 100_000), 1, 16_000),
        ("200,000 x 'Mr.'", "Mr. " * 200_000 + "end.", 1, 0),
    ],
)
def test_prepared_under_a_cpu_limit(name: str, text: str, sentences: int, bookmarks: int) -> None:
    """The real scripts, parsed and prepared in a subprocess that the kernel stops after 60 s of CPU (they
    take about a second; the quadratic code needed 27 s for the first and hours for the abbreviations)."""
    run = subprocess.run(
        [sys.executable, "-c", _CPU_CAPPED, "60"],
        cwd=ROOT,
        input=text,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert run.returncode == 0, (name, run.returncode, run.stderr[-2000:])
    counts = run.stdout.split()
    assert (int(counts[0]), int(counts[1])) == (sentences, bookmarks)


# --- 4. animations written as they are drawn --------------------------------------------------------------


def _moving(frames: int) -> object:
    from mpeg4fa.table.fap_table import FapTable

    return FapTable.from_frames(25, [{3: 20 * k, 31: (7 * k) % 200, 49: 100 * k} for k in range(frames)])


_ANIMATIONS = {  # made with the code that kept every frame (Pillow's save_all of the whole list)
    "moving": (
        # re-pinned after issue 17's renderer change (0f4e627: wider tooth rows, the tongue drawn): the jaw
        # opens in "moving" and "holds"; "still" and "one" keep their bytes, so the writers did not change
        "cfbd8faf91c00ee13e9324c971373a29f9c908ae43ad62c0f62c2314aeccbe74",
        "202ebc47a16fd705c49fdc798b6568fa7af9876240fd3d7199f71cc78a0453ab",
    ),
    "still": (
        "aa11bef6870b383254cdc69e39ce93e24c2ec655722b81a49beea66459c9fca5",
        "6aaa1b623216d3d596ff8573157bea974f7473eced4796ee8a3f5b3e2dd05dec",
    ),
    "one": (
        "0a4b6feda090b54075c4cf0f8832f633d0ab9e5c481df7dae5a3e62a22873e66",
        "3c55f15f31072679eb6d7fc68d3e997453c0a516f7134f1ce612d14aebde622a",
    ),
    "holds": (
        "a564df45ef62ee2776f3786e031db83031842fb6b9dde26d4358b29736565c72",
        "b7197be6d2c943f7257712bdd3f849f7ab15938e9a4ff5aa632b3edd55bcf61d",
    ),
}


@pytest.mark.parametrize("name", list(_ANIMATIONS))
def test_animations_written_frame_by_frame_are_the_same_bytes(name: str) -> None:
    """GIF and APNG bytes as before: moving frames, a still (every frame equal), one frame, frames held."""
    import hashlib
    from fractions import Fraction

    pytest.importorskip("PIL")
    from mpeg4fa.render import animate
    from mpeg4fa.table.fap_table import FapTable

    tables = {
        "moving": (
            FapTable.from_frames(25, [{3: 40 * k, 19: 80 * k, 2: (1, min(63, 6 * k), 0, 0, 0, 0)} for k in range(12)]),
            64,
        ),
        "still": (FapTable.from_frames(25, [{3: 100}] * 30), 48),
        "one": (FapTable.from_frames(25, [{3: 0, 19: 0, 2: (1, 0, 0, 0, 0, 0)}]), 48),
        "holds": (FapTable.from_frames(25, [{3: 40 * (k // 5)} for k in range(40)]), 56),
    }
    table, size = tables[name]
    gif = animate.gif_bytes(table, size, Fraction(25))
    apng = animate.apng_bytes(table, size, Fraction(25))
    assert (hashlib.sha256(gif).hexdigest(), hashlib.sha256(apng).hexdigest()) == _ANIMATIONS[name]


class _Pipe:
    """A write-only stream that cannot seek, like stdout into a pipe."""

    def __init__(self) -> None:
        self.data = bytearray()

    def write(self, b: bytes) -> int:
        self.data += b
        return len(b)

    def seekable(self) -> bool:
        return False


def test_apng_into_a_stream_that_cannot_seek() -> None:
    from fractions import Fraction

    pytest.importorskip("PIL")
    from mpeg4fa.render import animate

    table = _moving(8)
    pipe = _Pipe()
    written = animate.write_apng(pipe, table, 40, Fraction(25))  # type: ignore[arg-type]
    assert bytes(pipe.data) == animate.apng_bytes(table, 40, Fraction(25)) and written == len(pipe.data)


def test_a_gif_still_longer_than_a_gif_delay() -> None:
    """A still of 1,600 s (a GIF delay holds 655.35 s; Pillow raised OverflowError): more frames of the same
    picture, the durations adding up exactly."""
    import io
    from fractions import Fraction

    pytest.importorskip("PIL")
    from PIL import Image

    from mpeg4fa.render import animate
    from mpeg4fa.table.fap_table import FapTable

    for table in (FapTable.from_frames(1, [{3: 0}] * 1600), FapTable.from_frames(1, [{3: 0}] * 1600 + [{3: 900}])):
        im = Image.open(io.BytesIO(animate.gif_bytes(table, 16, Fraction(25))))  # one frame a second
        pictures, total = set(), 0
        for k in range(im.n_frames):
            im.seek(k)
            total += im.info["duration"]
            pictures.add(im.convert("RGB").tobytes())
        assert total == 1000 * table.num_frames
        assert im.n_frames == (3 if table.num_frames == 1600 else 4)
        assert len(pictures) == (1 if table.num_frames == 1600 else 2)


_RENDER_RSS = textwrap.dedent(
    """
    import resource, sys
    from fractions import Fraction
    from mpeg4fa.render import animate
    from mpeg4fa.table.fap_table import FapTable
    kind, frames = sys.argv[1], int(sys.argv[2])
    table = FapTable.from_frames(25, [{3: 20 * k, 31: (7 * k) % 200, 49: 100 * k} for k in range(frames)])
    write = animate.write_gif if kind == "gif" else animate.write_apng
    with open(sys.argv[3], "wb") as f:
        write(f, table, 192, Fraction(25))
    print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
    """
)


@pytest.mark.parametrize("kind", ["gif", "apng"])
def test_animation_memory_does_not_grow_with_frames(kind: str, tmp_path: Path) -> None:
    """The peak resident memory (the kernel's count, in a subprocess) of 160 distinct frames is that of 20:
    with every frame kept, 140 more RGB frames of 192 x 192 px are 15.5 MB more (280 more were 31 MB;
    examples/hello.txt at 512 px: 718 MB for the APNG).  Without the leak the two peaks are within 2 MB
    (1, 40 and 200 frames: 47, 49, 49 MB for the GIF, 46, 47, 47 MB for the APNG), so the 8 MB bound tells
    the two apart with room on both sides; more frames would only take longer to render."""
    pytest.importorskip("PIL")

    def peak(frames: int) -> int:
        run = subprocess.run(
            [sys.executable, "-c", _RENDER_RSS, kind, str(frames), str(tmp_path / f"{frames}.{kind}")],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=600,
            check=False,
        )
        assert run.returncode == 0, run.stderr[-2000:]
        return int(run.stdout.split()[-1]) << 10

    few, many = peak(20), peak(160)
    assert many - few < 8 << 20, (few, many)


# --- 5. commands with two outputs: both or neither -----------------------------------------------------------

OLD_OUTPUT = b"an earlier output, which a failed command must leave as it was\n"


def _cli(*argv: str, cwd: Path) -> subprocess.CompletedProcess[bytes]:
    """``mpeg4fa ARGV`` as a user runs it: a process of its own (forked, tests/cli_run.py)."""
    return run_mpeg4fa(*argv, cwd=cwd)


def _main(*argv: str, cwd: Path) -> int:
    """``mpeg4fa ARGV`` in this process (``mpeg4fa.cli.main``, what ``python -m mpeg4fa`` runs), from ``cwd``."""
    from mpeg4fa.cli import main

    before = Path.cwd()
    os.chdir(cwd)
    try:
        return main(list(argv))
    finally:
        os.chdir(before)


def _no_temporary_files(folder: Path) -> None:
    assert not [p.name for p in folder.rglob("*.part")]


@pytest.fixture(scope="module")
def two_outputs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with a script, its MP4 (TTSI and FAP streams) and its TTSI-only MP4, made by the CLI (in
    this process: they are the tests' inputs)."""
    folder = tmp_path_factory.mktemp("two_outputs")
    (folder / "s.txt").write_text("Hello there. <FAP 2 1 40 500>A fine day.\n", encoding="utf-8")
    for extra, name in (((), "both.mp4"), (("--no-fap-stream",), "ttsi.mp4")):
        assert _main("encode", "s.txt", "-q", *extra, "-o", name, cwd=folder) == 0
    return folder


@pytest.mark.parametrize(
    "argv,code,outputs",
    [
        # the table's folder does not exist: the WAV was written first (decode writes it on the VTTS path)
        (("decode", "both.mp4", "--path", "vtts", "--audio", "a.wav", "-o", "missing/t.fap"), 1, ["a.wav"]),
        # a TTSI-only stream along the FAP path: was an AssertionError traceback after writing the WAV
        (("decode", "ttsi.mp4", "--path", "fap", "--audio", "a.wav", "-o", "t.fap"), 1, ["a.wav", "t.fap"]),
        # the WAV's target is a folder: the timeline was written first
        (("speak", "s.txt", "-q", "-o", "t.json", "--audio", "folder"), 1, ["t.json"]),
        # the table's format is unknown: found when it is written, after the WAV
        (("animate", "s.txt", "-q", "-o", "t.xyz", "--audio", "a.wav"), 2, ["a.wav"]),
        (("animate", "s.txt", "-q", "-o", "missing/t.fap", "--audio", "a.wav"), 1, ["a.wav"]),
        # both outputs the same file
        (("speak", "s.txt", "-q", "-o", "same.json", "--audio", "same.json"), 2, ["same.json"]),
    ],
)
def test_two_outputs_both_or_neither(
    two_outputs: Path,
    tmp_path: Path,
    capfd: pytest.CaptureFixture[str],
    argv: tuple[str, ...],
    code: int,
    outputs: list[str],
) -> None:
    """A command that fails after producing its first output leaves neither; an earlier file of that name is
    left as it was.  The command runs in this process (``mpeg4fa.cli.main``: the outputs are its work, not
    the process's; stdout as an output runs in a subprocess, below)."""
    for name in ("s.txt", "both.mp4", "ttsi.mp4"):
        (tmp_path / name).write_bytes((two_outputs / name).read_bytes())
    (tmp_path / "folder").mkdir()
    capfd.readouterr()
    assert _main(*argv, cwd=tmp_path) == code, capfd.readouterr().err
    stderr = capfd.readouterr().err
    assert "Traceback" not in stderr and stderr.startswith("mpeg4fa: "), stderr
    for name in outputs:
        assert not (tmp_path / name).exists(), name
    _no_temporary_files(tmp_path)
    for name in outputs:  # again, over existing files
        (tmp_path / name).write_bytes(OLD_OUTPUT)
    assert _main(*argv, cwd=tmp_path) == code, capfd.readouterr().err
    for name in outputs:
        assert (tmp_path / name).read_bytes() == OLD_OUTPUT, name
    _no_temporary_files(tmp_path)


def test_two_outputs_one_of_them_stdout(two_outputs: Path, tmp_path: Path) -> None:
    """stdout is one of the two: written only once the file is in place; nothing on it when the file fails."""
    (tmp_path / "s.txt").write_bytes((two_outputs / "s.txt").read_bytes())
    (tmp_path / "folder").mkdir()
    failed = _cli("speak", "s.txt", "-q", "-o", "-", "--audio", "folder", cwd=tmp_path)
    assert failed.returncode == 1 and failed.stdout == b""
    done = _cli("speak", "s.txt", "-q", "-o", "-", "--audio", "a.wav", cwd=tmp_path)
    assert done.returncode == 0 and done.stdout.startswith(b'{\n "format": "mpeg4fa-timing"')
    assert (tmp_path / "a.wav").read_bytes()[:4] == b"RIFF"
    both = _cli(
        "decode", str(two_outputs / "both.mp4"), "--path", "vtts", "-q", "--audio", "b.wav", "-o", "-", cwd=tmp_path
    )
    assert both.returncode == 0 and both.stdout.startswith(b"2.1 ") and (tmp_path / "b.wav").exists()
    _no_temporary_files(tmp_path)


# --- 6. SIGTERM like Ctrl-C; what SIGKILL leaves is removed by the next run ---------------------------------


def _marked_workers(mark: str) -> list[int]:
    """Live (non-zombie) espeak-ng workers whose environment holds ``MPEG4FA_TEST_MARK=mark``, from /proc."""
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/environ", "rb") as f:
                environ = f.read()
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                cmdline = f.read()
            with open(f"/proc/{entry}/stat", "rb") as f:
                state = f.read().rsplit(b")", 1)[1].split()[0]
        except OSError:
            continue
        ours = f"MPEG4FA_TEST_MARK={mark}".encode() in environ.split(b"\0") and b"worker.py" in cmdline
        if ours and state != b"Z":
            found.append(int(entry))
    return found


def _wait_for(condition: Callable[[], object], seconds: float = 60) -> object:
    import time

    deadline = time.monotonic() + seconds
    while not (value := condition()):
        assert time.monotonic() < deadline, "timed out waiting"
        time.sleep(0.02)
    return value


def _long_script(sentences: int = 300) -> str:
    import random

    r = random.Random(1)
    words = ["the", "quick", "brown", "fox", "jumps", "over", "a", "lazy", "dog", "while", "seven", "bakers", "sing"]
    return " ".join(" ".join(r.choice(words) for _ in range(12)) + "." for _ in range(sentences))


@pytest.mark.parametrize("command", ["speak", "encode"])
def test_sigterm_while_speaking(tmp_path: Path, command: str) -> None:
    """SIGTERM mid-synthesis: exit 143 with a message, every worker killed (by PID, from /proc), no output
    and no temporary file (before: killed at once, its workers speaking on)."""
    import signal
    import uuid

    (tmp_path / "long.txt").write_text(_long_script(), encoding="utf-8")
    mark = uuid.uuid4().hex
    outputs = ["-o", "t.json", "--audio", "a.wav"] if command == "speak" else ["-o", "t.mp4"]
    child = subprocess.Popen(
        [sys.executable, "-m", "mpeg4fa", command, "long.txt", *outputs],
        cwd=tmp_path,
        stderr=subprocess.PIPE,
        env={**os.environ, "MPEG4FA_TEST_MARK": mark},
    )
    try:
        assert child.stderr is not None
        first = child.stderr.readline()  # "sentence 30/300": the synthesis is under way
        assert first.startswith(b"sentence "), first
        seen = _wait_for(lambda: _marked_workers(mark))
        child.send_signal(signal.SIGTERM)
        err = first + child.stderr.read()
        assert child.wait(timeout=60) == 143, err
    finally:
        if child.poll() is None:
            child.kill()
    assert err.rstrip().endswith(b"mpeg4fa: terminated (SIGTERM)"), err
    assert seen and _wait_for(lambda: not _marked_workers(mark), 5)  # killed by the command, not by the alarm
    assert sorted(p.name for p in tmp_path.iterdir()) == ["long.txt"]


def _frames_table(path: Path, frames: int) -> None:
    from mpeg4fa.table.fap_table import FapTable
    from mpeg4fa.table.io import write_table

    write_table(FapTable.from_frames(25, [{3: 20 * k, 31: (7 * k) % 200} for k in range(frames)]), path)


def _render_until_written(tmp_path: Path) -> tuple[subprocess.Popen[bytes], str]:
    """``render`` of a long animation into out.gif (which holds an older file), once its temporary file is
    being written: (the process, the temporary file's name)."""
    _frames_table(tmp_path / "many.fap", 3000)
    (tmp_path / "out.gif").write_bytes(OLD_OUTPUT)
    child = subprocess.Popen(
        [sys.executable, "-m", "mpeg4fa", "render", "many.fap", "--size", "96", "-q", "-o", "out.gif"],
        cwd=tmp_path,
        stderr=subprocess.PIPE,
    )

    def part() -> str | None:
        names = [p.name for p in tmp_path.iterdir() if p.name.endswith(".part")]
        return names[0] if names and (tmp_path / names[0]).stat().st_size > 0 else None

    name = _wait_for(part)
    assert isinstance(name, str) and name.startswith(f".out.gif.{child.pid}.")  # the writer's PID in the name
    return child, name


def test_sigterm_while_writing_removes_the_temporary_file(tmp_path: Path) -> None:
    import signal

    child, name = _render_until_written(tmp_path)
    try:
        child.send_signal(signal.SIGTERM)
        assert child.wait(timeout=60) == 143
    finally:
        if child.poll() is None:
            child.kill()
    assert not (tmp_path / name).exists()
    assert (tmp_path / "out.gif").read_bytes() == OLD_OUTPUT
    assert sorted(p.name for p in tmp_path.iterdir()) == ["many.fap", "out.gif"]


def test_what_sigkill_leaves_the_next_run_removes(tmp_path: Path) -> None:
    """SIGKILL leaves the temporary file (nothing can run); the next command writing that output removes it,
    and only files of our exact naming whose process is gone."""
    import signal

    child, name = _render_until_written(tmp_path)
    child.send_signal(signal.SIGKILL)
    assert child.wait(timeout=60) == -signal.SIGKILL
    assert (tmp_path / name).exists()
    keep = [
        f".out.gif.{os.getpid()}.abcdefgh.part",  # a process that is alive (this one)
        ".out.gif.abcdefgh.part",  # the old naming, without a PID: whose it is cannot be told
        f".other.gif.{child.pid}.abcdefgh.part",  # another output's
        f".out.gif.{child.pid}.abcdefgh.partial",  # not our naming
        "out.gif.part",
    ]
    for other in keep:
        (tmp_path / other).write_bytes(b"x")
    _frames_table(tmp_path / "two.fap", 2)
    run = _cli("render", "two.fap", "--size", "32", "-q", "-o", "out.gif", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert not (tmp_path / name).exists()
    assert (tmp_path / "out.gif").read_bytes()[:6] == b"GIF89a"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["many.fap", "two.fap", "out.gif", *keep])


def test_stale_parts_only_of_dead_processes() -> None:
    import tempfile as tf

    from mpeg4fa.fileio import remove_stale_parts

    dead = subprocess.Popen(["true"])  # a process that has ended: its PID is free
    dead.wait()
    alive = subprocess.Popen(["sleep", "30"])
    try:
        with tf.TemporaryDirectory() as folder:
            names = [f".t.wav.{dead.pid}.abc_1234.part", f".t.wav.{alive.pid}.abc_1234.part", ".t.wav.0.abc_1234.part"]
            for n in names:
                Path(folder, n).write_bytes(b"")
            assert remove_stale_parts(Path(folder, "t.wav")) == [names[0]]
            assert sorted(os.listdir(folder)) == sorted(names[1:])
    finally:
        alive.kill()
        alive.wait()
