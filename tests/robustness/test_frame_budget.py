"""Frames follow what an input holds: at most 65,536 + 1 per input byte, unless ``--max-frames`` says otherwise.

Before the budget, the 2^21-frame cap let tiny inputs allocate 1.9-3.3 GB: a 300-byte ``.fap`` whose frame
numbers jump, a 70 KB ``.fba`` of long skips, a 70 KB ``.ttsi`` of long prosody durations, a 759 KB ``.npz`` of
zeros.  Each reproducer is built here; the command-line cases run in a subprocess whose address space is
capped a little above what the interpreter uses (``RLIMIT_AS``), with its CPU time capped (``RLIMIT_CPU``),
and report tracemalloc's peak; nothing is timed.
"""

from __future__ import annotations

import io
import json
import textwrap
import tracemalloc
import zipfile
import zlib
from collections.abc import Callable
from dataclasses import replace
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from mpeg4fa.bits import BitWriter
from mpeg4fa.codecs.fba import decode
from mpeg4fa.codecs.fba.decoder import IncrementalDecoder
from mpeg4fa.codecs.fba.syntax import CodingState, FbaPlane, SyntaxWriter, fba_object_plane
from mpeg4fa.codecs.ttsi import TtsiOptions, TtsiStream, encode_ttsi
from mpeg4fa.codecs.ttsi.rawfile import read_ttsi_file, write_ttsi_file
from mpeg4fa.codecs.ttsi.syntax import read_audio_specific_config, read_tts_sentence, write_tts_sentence
from mpeg4fa.converter import convert
from mpeg4fa.errors import InputError, UsageError
from mpeg4fa.face.tables import NUM_FAPS
from mpeg4fa.interop.importers import import_timing
from mpeg4fa.script import parse_script
from mpeg4fa.table.fap_table import (
    FRAME_BUDGET_BASE,
    FRAMES_PER_INPUT_BYTE,
    MAX_FRAMES,
    NUM_FIELDS,
    frame_cap,
    frame_limit,
)
from mpeg4fa.table.io import read_table_bytes
from mpeg4fa.timing.timeline import PhonemeTiming, SentenceTiming, Timeline, WordTiming, timeline_from_json

from .forked_cli import run_script

MASK_3 = " ".join(["0", "0", "1"] + ["0"] * 65)  # FAP 3 only


def budget(nbytes: int) -> int:
    return min(MAX_FRAMES, FRAME_BUDGET_BASE + FRAMES_PER_INPUT_BYTE * nbytes)


# -- the reproducers -------------------------------------------------------------------------------------
# (made once per process and argument, @cache: several tests read the same 70 KB inputs, seconds to build)


def jump_fap(last: int = MAX_FRAMES - 1) -> bytes:
    """Two frames, numbered 0 and ``last``: the frames between hold the first."""
    return f"2.1 jump 25 2\n{MASK_3}\n0 5\n{MASK_3}\n{last} 5\n".encode()


@cache
def skip_fba(skip: int = MAX_FRAMES - 2) -> bytes:
    """One I plane that skips ``skip`` frames (4 bits per 15 frames: 70 KB for 2^21)."""
    w = BitWriter()
    w.write_u(0x000001BA, 32)
    plane = FbaPlane(is_frame_rate=True, frame_rate=25, fap_quant=1, skip_frames=True)
    plane.number_of_frames_to_skip = skip
    fba_object_plane(SyntaxWriter(w), CodingState(), plane)
    return w.getvalue()


@cache
def zeros_npz(frames: int) -> bytes:
    """A valid .npz of ``frames`` empty frames, deflated as it is written (the zeros are never held)."""
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:

        def member(name: str, array: np.ndarray, rows: int = 0, row_bytes: int = 0) -> None:
            with z.open(f"{name}.npy", "w", force_zip64=True) as f:
                header = {"descr": array.dtype.str, "fortran_order": False, "shape": (rows, *array.shape)}
                if rows:
                    np.lib.format.write_array_header_1_0(f, header)
                else:
                    np.lib.format.write_array(f, array)
                chunk = bytes(row_bytes * 4096)
                for start in range(0, rows, 4096):
                    f.write(chunk[: row_bytes * min(4096, rows - start)])

        member("format", np.array("mpeg4fa-fap-table"))
        member("version", np.array(1, np.int64))
        member("fps_num", np.array(25, np.int64))
        member("fps_den", np.array(1, np.int64))
        member("mask", np.zeros(NUM_FAPS, bool), frames, NUM_FAPS)
        member("values", np.zeros(NUM_FIELDS, "<i4"), frames, 4 * NUM_FIELDS)
    return out.getvalue()


def as_legacy_prosody(ttsi_file: bytes) -> bytes:
    """The same .ttsi file with its prosody in mpeg4fa 0.1's coding (``phonemes | bookmarks | words``, no
    bookmark or word times here), the coding whose timeline the decoder uses as transmitted."""
    raw = read_ttsi_file(ttsi_file)
    sequence = raw.config and read_audio_specific_config(raw.config).tts_sequence
    assert sequence and sequence.prosody_enable
    units = []
    for u in raw.access_units:
        sentence = read_tts_sentence(u.payload, sequence)
        legacy = replace(sentence, phoneme_symbols=sentence.phoneme_symbols + b" | |")
        units.append(replace(u, payload=write_tts_sentence(sequence, legacy)))
    stream = TtsiStream(read_audio_specific_config(raw.config), raw.config, tuple(units))
    return write_ttsi_file(stream)


@cache
def long_ttsi(phonemes: int = 20_000) -> bytes:
    """One sentence whose prosody (0.1's coding) gives ``phonemes`` phonemes of 4095 ms (20,000: 22.75 h,
    70 KB)."""
    end = 4095 * phonemes
    timeline = Timeline(
        end,
        tuple(PhonemeTiming("a", 4095 * k, 4095) for k in range(phonemes)),
        (WordTiming("a", 0, end),),
        (),
        (SentenceTiming(0, 0, end),),
    )
    return as_legacy_prosody(write_ttsi_file(encode_ttsi(parse_script("a."), timeline, TtsiOptions(prosody=True))))


def test_the_reproducers_are_what_the_issue_measured() -> None:
    assert len(jump_fap()) < 400
    assert 60_000 < len(skip_fba()) < 80_000
    assert 60_000 < len(long_ttsi()) < 80_000
    assert zlib.crc32(zeros_npz(10)) == zlib.crc32(zeros_npz(10))  # deterministic
    with frame_cap(MAX_FRAMES):  # the highest cap: each is legal there, so only the budget refuses them
        assert read_table_bytes(jump_fap(77), "fap").table.num_frames == 78
        assert decode(skip_fba(77)).table.num_frames == 78
        assert read_table_bytes(zeros_npz(7), "npz").table.num_frames == 7


# -- the budget ------------------------------------------------------------------------------------------


def test_frame_limit() -> None:
    assert frame_limit(0) == FRAME_BUDGET_BASE
    assert frame_limit(300) == FRAME_BUDGET_BASE + 300 * FRAMES_PER_INPUT_BYTE
    assert frame_limit(1 << 30) == MAX_FRAMES
    assert frame_limit(None) == MAX_FRAMES  # an input of unknown size (the speech engine's timeline)
    assert frame_limit(300, 7) == 7
    with frame_cap(1000):
        assert frame_limit(300) == frame_limit(None) == 1000
        assert frame_limit(300, 5) == 5  # an explicit argument wins over the cap in force
        with frame_cap(None):
            assert frame_limit(300) == 1000
    assert frame_limit(300) == budget(300)
    for bad in (0, -1, MAX_FRAMES + 1, True, 2.5):
        with pytest.raises(UsageError, match="frame cap"):
            frame_limit(1, bad)  # type: ignore[arg-type]
        with pytest.raises(UsageError), frame_cap(bad):  # type: ignore[arg-type]
            pass


@pytest.mark.parametrize(
    ("name", "make", "fmt"),
    [
        ("fap", jump_fap, "fap"),
        ("npz", lambda: zeros_npz(200_000), "npz"),  # 200,000 frames deflate to about 72 KB
    ],
)
def test_a_table_that_asks_for_more_than_its_budget(name: str, make: Callable[[], bytes], fmt: str) -> None:
    data = make()
    tracemalloc.start()
    try:
        with pytest.raises(InputError) as info:
            read_table_bytes(data, fmt, f"t.{fmt}")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    e = info.value
    assert e.source == f"t.{fmt}" and f"{budget(len(data))}" in e.message, e
    assert e.hint is not None and "--max-frames" in e.hint and f"{len(data):,}-byte input" in e.hint
    assert peak < 4 << 20, peak  # nothing sized by the declared frames was allocated


def test_the_budget_boundary_is_exact() -> None:
    with frame_cap(10):
        assert read_table_bytes(jump_fap(9), "fap").table.num_frames == 10
        with pytest.raises(InputError, match="expected at most 10 frames, found frame number 10"):
            read_table_bytes(jump_fap(10), "fap")
        assert decode(skip_fba(9)).table.num_frames == 10  # the plane's frame and the 9 it skips
        with pytest.raises(InputError, match="more than 10 frames"):
            decode(skip_fba(10))
        with pytest.raises(InputError, match="number_of_frames_to_skip exceeds 9"):
            decode(skip_fba(15))  # past the budget within the skip chunks: read no further
        assert read_table_bytes(zeros_npz(10), "npz").table.num_frames == 10
        with pytest.raises(InputError, match=r"n <= 10, found \(11, 68\)"):
            read_table_bytes(zeros_npz(11), "npz")
    # an explicit max_frames, not the budget, when given
    assert read_table_bytes(jump_fap(99_999), "fap", max_frames=100_000).table.num_frames == 100_000
    with pytest.raises(InputError):
        read_table_bytes(jump_fap(99_999), "fap")  # over the 300-byte text's budget


def test_a_long_skip_stops_at_the_budget() -> None:
    data = skip_fba()
    tracemalloc.start()
    try:
        with pytest.raises(InputError) as info:
            decode(data, source="s.fba")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    e = info.value
    assert e.source == "s.fba" and e.bit is not None and e.path[-1] == "number_of_frames_to_skip", e
    assert str(budget(len(data)) - 1) in e.message and e.hint and "--max-frames" in e.hint
    # the chunks are read only up to the budget: the error is at the chunk that passes it
    assert e.bit < 32 + 40 + 4 * (budget(len(data)) // 15 + 2), e.bit
    assert peak < 1 << 20, peak


def test_a_streamed_fap_stream_pays_for_its_frames_as_it_goes() -> None:
    # IncrementalDecoder: the budget is that of the bytes pushed so far.  100,000 frames of a still face
    # code to one I plane of about 3.4 KB (a skip count); as one access unit, it asks for more than it pays.
    from mpeg4fa.codecs.fba import EncoderOptions, encode_stream
    from mpeg4fa.table.fap_table import FapTable
    from mpeg4fa.vtts.encoder import split_fba

    frames = 100_000
    mask = np.zeros((frames, NUM_FAPS), bool)
    mask[:, 2] = True
    values = np.zeros((frames, NUM_FIELDS), np.int32)
    values[:, 10] = 5
    with frame_cap(MAX_FRAMES):  # made as a legal stream
        data = encode_stream(FapTable(25, mask, values), EncoderOptions(plane_start_codes="all")).data
        config, units = split_fba(data)
    assert len(units) == 1 and len(data) < 8000
    decoder = IncrementalDecoder(config, source="s.m4fx")
    with pytest.raises(InputError, match="the frames the stream may still code") as info:
        decoder.push(units[0][0], 0)
    assert info.value.source == "s.m4fx access unit 0" and info.value.hint and "--max-frames" in info.value.hint
    assert IncrementalDecoder(config, max_frames=frames).push(units[0][0], 0).num_frames == frames


def _timeline_json(duration_ms: int) -> str:
    return json.dumps({"format": "mpeg4fa-timing", "version": 1, "duration_ms": duration_ms})


def test_a_tiny_timeline_file_cannot_ask_for_a_day_of_frames() -> None:
    script = parse_script("Hi.")
    text = _timeline_json(23 * 3600 * 1000)  # 68 bytes, 2,070,000 frames at 25 fps
    timeline = timeline_from_json(text, "t.json")
    assert timeline.source_bytes == len(text)
    with pytest.raises(InputError, match=f"the limit is {budget(len(text))}") as info:
        convert(script, timeline)
    assert info.value.hint and "--max-frames" in info.value.hint
    # the budget's edge, with a small explicit cap: 4000 ms at 25 fps are 100 frames
    assert convert(script, timeline_from_json(_timeline_json(4000)), max_frames=100).table.num_frames == 100
    with pytest.raises(InputError, match="is 101 frames; the limit is 100"):
        convert(script, timeline_from_json(_timeline_json(4001)), max_frames=100)


def test_an_imported_timing_has_its_file_budget() -> None:
    marks = '{"time": 0, "type": "viseme", "value": "p"}\n{"time": 82000000, "type": "viseme", "value": "sil"}\n'
    result = import_timing("polly", marks.encode(), source="x.marks")
    assert result.timeline.source_bytes == len(marks)
    with pytest.raises(InputError, match=f"the limit is {budget(len(marks))}"):
        convert(parse_script("Hi."), result.timeline)


def test_a_prosody_timeline_has_its_stream_budget() -> None:
    from mpeg4fa.codecs.ttsi import decode_ttsi
    from mpeg4fa.codecs.ttsi.rawfile import read_ttsi_file
    from mpeg4fa.script.limits import MAX_DURATION_LIMIT_MS, duration_cap

    raw = read_ttsi_file(long_ttsi(), "l.ttsi")
    payloads = [u.payload for u in raw.access_units]
    with pytest.raises(InputError, match="more than the cap of 1 h"):  # the duration cap comes first
        decode_ttsi(raw.config, payloads, "l.ttsi")
    with duration_cap(MAX_DURATION_LIMIT_MS):
        decoded = decode_ttsi(raw.config, payloads, "l.ttsi")
    assert decoded.timeline is not None
    stream_bytes = len(raw.config) + sum(map(len, payloads))
    assert decoded.timeline.source_bytes == stream_bytes
    with pytest.raises(InputError, match=f"the limit is {budget(stream_bytes)}"):
        convert(decoded.script, decoded.timeline)


# -- the command line ----------------------------------------------------------------------------------

_CAPPED = textwrap.dedent(
    """
    import io, json, resource, sys, tracemalloc
    from contextlib import redirect_stderr
    from mpeg4fa.cli import main
    import mpeg4fa.cli.commands, mpeg4fa.vtts.decoder, mpeg4fa.codecs.ttsi  # imported before the caps
    mpeg4fa.cli.commands.load_all()  # every command's modules too (main() imports only its command's)
    with open("/proc/self/status") as f:
        used = next(int(line.split()[1]) << 10 for line in f if line.startswith("VmSize"))
    resource.setrlimit(resource.RLIMIT_AS, (used + (384 << 20), resource.getrlimit(resource.RLIMIT_AS)[1]))
    resource.setrlimit(resource.RLIMIT_CPU, (120, 120))
    for argv in json.loads(sys.argv[1]):
        err = io.StringIO()
        tracemalloc.start()
        with redirect_stderr(err):
            try:
                code = main(argv)
            except BaseException as e:  # MemoryError under the cap: the failure this test is about
                code = f"escaped {type(e).__name__}: {e}"
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        print(json.dumps({"argv": argv, "exit": code, "stderr": err.getvalue(), "peak": peak}), flush=True)
    """
)


def run_capped(cases: list[list[str]], cwd: Path) -> list[dict[str, object]]:
    return run_script(_CAPPED, cases, cwd, timeout=900)


def test_the_reproducers_through_the_command_line(tmp_path: Path) -> None:
    (tmp_path / "jump.fap").write_bytes(jump_fap())
    (tmp_path / "skips.fba").write_bytes(skip_fba())
    (tmp_path / "zeros.npz").write_bytes(zeros_npz(200_000))
    (tmp_path / "long.ttsi").write_bytes(long_ttsi())
    (tmp_path / "near.fap").write_bytes(jump_fap(99_999))
    (tmp_path / "s.txt").write_text("Hi there.\n")
    (tmp_path / "t.json").write_text(_timeline_json(23 * 3600 * 1000))
    vtts = ["--path", "vtts", "--no-speech", "--max-duration", "24h"]
    cases: list[tuple[list[str], int, str]] = [
        (["convert", "jump.fap", "-o", "o.csv"], 1, "jump.fap:5:1: expected at most 65836 frames"),
        (["decode", "skips.fba", "-o", "o.fap"], 1, "skips.fba: bit "),
        (["convert", "zeros.npz", "-o", "o.csv"], 1, "zeros.npz: mask.npy: expected shape (n, 68)"),
        (["decode", "long.ttsi", "-o", "o.fap", *vtts], 1, "frames; the limit is"),
        (["decode", "long.ttsi", "-o", "o.fap", "--path", "vtts", "--no-speech"], 1, "more than the cap of 1 h"),
        (["animate", "s.txt", "--timing", "t.json", "-o", "o.fap"], 1, "t.json: 82800000 ms at 25 fps"),
        (["plot", "jump.fap", "-o", "o.png"], 1, "jump.fap:5:1: expected at most"),
        # --max-frames: raises the budget ...
        (["convert", "near.fap", "-o", "o.npz", "--max-frames", "100000"], 0, ""),
        # ... and also lowers it, and is checked like every number option (exit 2)
        (["convert", "near.fap", "-o", "o2.npz", "--max-frames", "99999"], 1, "expected at most 99999 frames"),
        (["convert", "near.fap", "-o", "o.npz", "--max-frames", "0"], 2, "--max-frames"),
        (["convert", "near.fap", "-o", "o.npz", "--max-frames", str(MAX_FRAMES + 1)], 2, "--max-frames"),
        (["decode", "skips.fba", "-o", "o.fap", "--max-frames", "1e6"], 2, "--max-frames"),
        (["conform", "--suite", "none.json", "--max-frames", "x"], 2, "--max-frames"),
    ]
    rows = run_capped([argv for argv, _, _ in cases], tmp_path)
    for (argv, code, where), row in zip(cases, rows):
        err = str(row["stderr"])
        assert row["exit"] == code, (argv, row)
        assert "Traceback" not in err, (argv, err)
        if code == 1:
            assert err.startswith("mpeg4fa: ") and where in err.splitlines()[0], (argv, err)
            assert int(row["peak"]) < 16 << 20, (argv, row["peak"])  # type: ignore[call-overload]
        elif code == 2:
            assert where in err.splitlines()[-1], (argv, err)
    assert (tmp_path / "o.npz").exists() and not (tmp_path / "o2.npz").exists()
    with frame_cap(100_000):
        assert read_table_bytes((tmp_path / "o.npz").read_bytes(), "npz").table.num_frames == 100_000


def test_every_command_that_reads_frames_has_the_option() -> None:
    from mpeg4fa.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    commands = sub.choices  # type: ignore[attr-defined]
    for name in ("decode", "convert", "plot", "conform", "animate", "encode", "render"):
        options = commands[name]._option_string_actions
        assert "--max-frames" in options, name
