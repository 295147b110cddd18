"""The registry of every reader, shared by the robustness tests and ``tools/fuzz.py``.

Each reader is a callable taking the raw bytes of one input; it either returns (the input decoded) or
raises an :class:`~mpeg4fa.errors.Mpeg4faError`.  Anything else is a bug.  Seeds are small valid inputs,
made here from code so that a fresh clone needs no data files and no speech engine.
"""

from __future__ import annotations

import argparse
import io
import itertools
import json
import os
import re
import shutil
import signal
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from functools import cache
from pathlib import Path
from types import FrameType

from mpeg4fa.bits.listing import DEFAULT_MAX_ELEMENTS
from mpeg4fa.codecs.fba import EncoderOptions, decode, encode_stream, inspect
from mpeg4fa.codecs.fba.decoder import IncrementalDecoder
from mpeg4fa.codecs.ttsi import TtsiOptions, decode_ttsi, encode_ttsi
from mpeg4fa.codecs.ttsi.inspect import inspect_ttsi
from mpeg4fa.codecs.ttsi.rawfile import read_ttsi_file, write_ttsi_file
from mpeg4fa.errors import InputError, Mpeg4faError
from mpeg4fa.script import Script, parse_script, parse_script_bytes
from mpeg4fa.systems import iter_flexmux, read_flexmux, read_mp4
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.table.io import read_table_bytes, table_to_bytes
from mpeg4fa.timing.timeline import (
    BookmarkTiming,
    PhonemeTiming,
    SentenceTiming,
    Timeline,
    WordTiming,
    timeline_from_json,
    timeline_to_json,
)
from mpeg4fa.vtts.decoder import demux, fap_path, vtts_path
from mpeg4fa.vtts.encoder import VttsOptions, encode_script, flexmux_bytes, mp4_bytes
from mpeg4fa.vtts.params import VttsParams
from mpeg4fa.vtts.streaming import stream_fap_path

__all__ = [
    "CLI",
    "EXTRA_READERS",
    "READERS",
    "Hang",
    "Reader",
    "cli_input",
    "length_fields",
    "located",
    "on_alarm",
    "positioned",
    "reader",
    "run_one",
    "seeds",
    "small_script",
    "small_table",
    "small_timeline",
    "vectors",
]

SOURCE = "<fuzz>"

FBA_OBJECT_START = b"\x00\x00\x01\xba"
FBA_PLANE_START = b"\x00\x00\x01\xbb"
FBA_END_CODE = b"\x00\x00\x01\xb1"


@dataclass(frozen=True)
class Reader:
    name: str
    read: Callable[[bytes], object]
    seeds: Callable[[], list[bytes]]
    kind: str  # "bits" (bit/byte offsets expected) or "text" (line:column expected)


# -- small valid inputs --------------------------------------------------------------------------------------
SCRIPT_TEXT = "Hello <FAP 2 1 40 200>world. <PAUSE 120>Eyebrows <FAP 31 180 100>up!\n"


def small_script() -> Script:
    return parse_script(SCRIPT_TEXT, "<seed>")


def small_timeline(script: Script | None = None) -> Timeline:
    """A hand-made timeline for :func:`small_script`: 40 ms per phoneme, two per letter pair."""
    script = script or small_script()
    phonemes: list[PhonemeTiming] = []
    words: list[WordTiming] = []
    sentences: list[SentenceTiming] = []
    symbols = ["h", "ə", "l", "oʊ", "w", "ɜː", "l", "d", "b", "r"]
    clock = 0
    word_start: dict[int, int] = {}
    for s in script.sentences:
        start = clock
        if s.pause_ms is not None:
            phonemes.append(PhonemeTiming("", clock, s.pause_ms))
            clock += s.pause_ms
        for w in s.words:
            word_start[w.index] = clock
            begin = clock
            for k in range(max(1, len(w.text) // 2)):
                phonemes.append(PhonemeTiming(symbols[(w.index + k) % len(symbols)], clock, 40))
                clock += 40
            words.append(WordTiming(w.text, begin, clock))
        sentences.append(SentenceTiming(s.index, start, clock))
    bookmarks = tuple(
        BookmarkTiming(b.index, word_start.get(b.word, clock) if b.word is not None else clock)
        for b in script.bookmarks
    )
    return Timeline(
        clock + 80,
        tuple(phonemes),
        tuple(words),
        bookmarks,
        tuple(sentences),
        {"name": "hand-made", "version": "1", "voice": "en"},
    )


def small_table(frames: int = 12) -> FapTable:
    return FapTable.from_frames(
        25,
        [
            {1: (k % 15, (k + 3) % 15, (5 * k) % 64, 0), 3: (7 * k) % 300, 19: k % 50, 48: 10 * k - 40}
            if k % 4
            else {2: (1, 30, 2, 5, 0, 0), 3: 2 * k, 31: 100 - k}
            for k in range(frames)
        ],
    )


@cache
def _encoded_script(prosody: bool) -> bytes:
    script = small_script()
    options = VttsOptions(ttsi=TtsiOptions(prosody=prosody, lip_shapes=prosody))
    return mp4_bytes(encode_script(script, options, timeline=small_timeline(script)))


@cache
def _flexmux_seed() -> bytes:
    script = small_script()
    return flexmux_bytes(encode_script(script, VttsOptions(), timeline=small_timeline(script)))


@cache
def fba_seeds() -> list[bytes]:
    table = small_table()
    return [
        encode_stream(table, EncoderOptions(fap_quant=1, intra_period=4, time_codes=True)).data,
        encode_stream(
            table,
            EncoderOptions(fap_quant=0, header="vo", plane_start_codes="all", partial_mask_type=2, ranges="default"),
        ).data,
        encode_stream(table, EncoderOptions(fap_quant=3, header="none", plane_start_codes="none")).data,
    ]


@cache
def ttsi_seeds() -> list[bytes]:
    script = small_script()
    timeline = small_timeline(script)
    return [
        write_ttsi_file(encode_ttsi(script, timeline, TtsiOptions(lip_shapes=True, gender=1, age=3, speech_rate=4))),
        write_ttsi_file(encode_ttsi(script, None, TtsiOptions(prosody=False, language="eng"))),
    ]


def mp4_seeds() -> list[bytes]:
    return [_encoded_script(True), _encoded_script(False)]


def container_seeds() -> list[bytes]:
    return [*mp4_seeds(), _flexmux_seed()]


def flexmux_seeds() -> list[bytes]:
    return [_flexmux_seed()]


def table_seeds(fmt: str) -> Callable[[], list[bytes]]:
    def make() -> list[bytes]:
        return [table_to_bytes(small_table(), fmt, "seed"), table_to_bytes(small_table(3), fmt)]

    return make


def script_seeds() -> list[bytes]:
    return [SCRIPT_TEXT.encode(), "Ein <FAP 48 -200 300>Satz, \\<kein Tag\\>. Ja?\n\nNein…".encode()]


def timeline_seeds() -> list[bytes]:
    return [timeline_to_json(small_timeline()).encode()]


def params_seeds() -> list[bytes]:
    return [VttsParams().to_bytes()]


# -- the readers ---------------------------------------------------------------------------------------------
def read_fba_incremental(data: bytes) -> object:
    """A raw stream cut at its start codes, pushed access unit by access unit (as carried in a container)."""
    first = data.find(FBA_OBJECT_START)
    if first < 0:
        first = len(data)
    decoder = IncrementalDecoder(data[:first], source=SOURCE, fps=Fraction(25))
    end = len(data) - 4 if data.endswith(FBA_END_CODE) else len(data)
    cuts = [first]
    at = data.find(FBA_PLANE_START, first + 8, end)  # the first plane's start code is in the first unit
    while at >= 0:
        cuts.append(at)
        at = data.find(FBA_PLANE_START, at + 4, end)
    cuts.append(end)
    for k, (a, b) in enumerate(itertools.pairwise(cuts)):
        decoder.push(data[a:b], k)
    return decoder


def read_ttsi(data: bytes) -> object:
    raw = read_ttsi_file(data, SOURCE)
    return decode_ttsi(raw.config, [u.payload for u in raw.access_units], SOURCE)


def timeline_unit_seeds() -> list[bytes]:
    """The Timeline_Sentence access units of the small script (a pause, bookmarks, words)."""
    from mpeg4fa.codecs.timeline import encode_timeline

    script = small_script()
    return [u.payload for u in encode_timeline(script, small_timeline(script)).access_units]


def read_timeline_unit(data: bytes) -> object:
    """One Timeline_Sentence (the timeline stream's access unit; whole streams go through ``vtts``)."""
    from mpeg4fa.codecs.timeline import read_timeline_sentence

    return read_timeline_sentence(data, SOURCE)


def read_vtts(data: bytes) -> object:
    """demux, then both decoding paths without the speech engine."""
    demuxed = demux(data, SOURCE)
    fap = fap_path(demuxed) if demuxed.fba_config is not None else None
    if demuxed.ttsi_config is not None:
        try:
            return vtts_path(demuxed, fap=fap, speech=False)
        except InputError as e:
            if "speech is switched off" not in e.message:
                raise
    return fap


def read_flexmux_stream(data: bytes) -> object:
    """The pipe decoder: FlexMux read as it arrives, frames written as .fap text."""
    out = io.StringIO()
    return stream_fap_path(io.BytesIO(data), out, "fap", SOURCE)


def read_vtts_receiver(data: bytes) -> object:
    """The VTTS receiver (``decode - --path vtts``): FlexMux read as it arrives, without the speech engine."""
    from mpeg4fa.vtts.receiver import receive

    try:
        return sum(1 for _ in receive(io.BytesIO(data), SOURCE, speech=False))
    except InputError as e:  # a FAP-only stream has no VTTS path (read_vtts takes its FAP path instead)
        if "speech is switched off" not in e.message and "has no TTSI stream" not in e.message:
            raise
    return None


def read_script_stream(data: bytes) -> object:
    """A script read as it arrives (``encode -``), in 7-byte pieces."""
    from mpeg4fa.script.incremental import read_sentences_binary

    class Trickle(io.BytesIO):
        def read1(self, size: int = -1) -> bytes:
            return super().read1(min(size, 7) if size > 0 else 7)

    return sum(1 for _ in read_sentences_binary(Trickle(data), SOURCE))


def read_flexmux_events(data: bytes) -> object:
    return sum(1 for _ in iter_flexmux(io.BytesIO(data), SOURCE))


# What the inspect reader may print beyond an error report: its listing in both forms, three lists
# (elements, boxes, access units) of at most DEFAULT_MAX_ELEMENTS rows each, 512 bytes a row for the text
# and JSON together (the fuzzer's and test_resource_limits' output allowance for it).
INSPECT_LISTING_BYTES = 3 * 10_000 * 512


def read_inspect(data: bytes) -> object:
    """``mpeg4fa inspect`` in-process, both forms written to stdout: whatever it decoded, then the first error."""
    from mpeg4fa.bits.listing import DEFAULT_MAX_ELEMENTS, write_json, write_text
    from mpeg4fa.cli.cmd_decode import input_kind
    from mpeg4fa.cli.cmd_inspect import INSPECTORS

    kind = input_kind(data, SOURCE, None)
    args = argparse.Namespace(offset=0, resync=True, max_elements=DEFAULT_MAX_ELEMENTS)
    for write in (write_text, write_json):
        write(INSPECTORS[kind](data, SOURCE, args), sys.stdout)
    return kind


def read_timeline_bytes(data: bytes) -> object:
    """What :func:`mpeg4fa.timing.read_timeline` does after reading the file."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise InputError(f"invalid UTF-8 at byte {e.start}", source=SOURCE, bit=e.start * 8) from None
    return timeline_from_json(text, SOURCE)


def _table(fmt: str) -> Callable[[bytes], object]:
    def read(data: bytes) -> object:
        return read_table_bytes(data, fmt, SOURCE)

    return read


# The importers' formats, each as a small file of our own for "Hello <FAP 31 200 0>big world." (the
# interop tests' files are added as vectors when the checkout has them).
IMPORT_SCRIPT = "Hello <FAP 31 200 0>big world. <FAP 2 1 63 0>Good bye."
IMPORT_SEEDS: dict[str, list[bytes]] = {
    "polly": [
        (
            b'{"time":0,"type":"sentence","start":0,"end":16,"value":"Hello big world."}\n'
            b'{"time":6,"type":"word","start":0,"end":5,"value":"Hello"}\n{"time":6,"type":"viseme","value":"k"}\n'
            b'{"time":60,"type":"viseme","value":"E"}\n{"time":330,"type":"ssml","start":6,"end":20,"value":"b0"}\n'
            b'{"time":330,"type":"word","start":6,"end":9,"value":"big"}\n{"time":330,"type":"viseme","value":"p"}\n'
            b'{"time":600,"type":"ssml","start":21,"end":30,"value":"b1"}\n'
            b'{"time":700,"type":"viseme","value":"sil"}\n'
        )
    ],
    "azure": [
        (
            b'[{"Type": "VisemeReceived", "AudioOffset": 500000, "VisemeId": 0},\n'
            b' {"Type": "VisemeReceived", "AudioOffset": 600000, "VisemeId": 12},\n'
            b' {"Type": "BookmarkReached", "AudioOffset": 3300000, "Text": "b0"},\n'
            b' {"Type": "VisemeReceived", "AudioOffset": 3400000, "VisemeId": 21},\n'
            b' {"Type": "BookmarkReached", "AudioOffset": 6000000, "Text": "b1"},\n'
            b' {"Type": "VisemeReceived", "AudioOffset": 9000000, "VisemeId": 0}]\n'
        )
    ],
    "mbrola": [
        (b"; test\n_\t60\nh\t55\t50 120\n@\t60\t0 125.5 100 130\nl\t70\n@U\t140\n#\nb\t65\nI\t70\n_\t200 ; end\n")
    ],
    "marytts": [b"#\n0.06 125 _\n0.115 125 h\n0.175 125 @\n0.245 125 l\n0.385 125 @U\n0.45 125 b\n1.085 125 _\n"],
    "festival": [
        (
            b"separator ;\nnfields 1\n#\n    0.0600 125 pau\n    0.1150 125 hh\n    0.1750 125 ax\n"
            b"    0.3850 125 ow\n    1.0850 125 pau\n"
        )
    ],
    "rhubarb": [
        b"0.00\tX\n0.06\tB\n0.18\tC\n0.25\tH\n0.39\tA\n0.89\tX\n",
        (
            b'{"metadata": {"soundFile": "a.wav", "duration": 1.10}, "mouthCues": [\n'
            b' {"start": 0.00, "end": 0.06, "value": "X"}, {"start": 0.06, "end": 0.18, "value": "B"},\n'
            b' {"start": 0.18, "end": 1.10, "value": "G"}]}\n'
        ),
    ],
}


def _importer(fmt: str) -> Callable[[bytes], object]:
    def read(data: bytes) -> object:
        from mpeg4fa.interop.importers import import_timing

        import_timing(fmt, data, source=SOURCE)
        return import_timing(fmt, data, source=SOURCE, script=parse_script(IMPORT_SCRIPT))  # pairs the marks

    return read


def _importer_seeds(fmt: str) -> Callable[[], list[bytes]]:
    return lambda: list(IMPORT_SEEDS[fmt])


def read_suite(data: bytes) -> object:
    """``load_suite`` (the conformance runner's suite JSON), on a file in a temporary folder."""
    from mpeg4fa.conformance import load_suite

    folder = tempfile.mkdtemp(prefix="mpeg4fa-suite-")
    try:
        path = Path(folder) / "suite.json"
        path.write_bytes(data)
        return load_suite(path)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def suite_seeds() -> list[bytes]:
    vector = {
        "name": "v1",
        "description": "a vector",
        "input_file": "../vectors/v1.fba",
        "input_md5": "9af15d7ef4855d0362f5b1a4fa48fcfb",
        "result": {"fap": "2a6cb1ceacfd912bb7d495a471cde672", "vtts": None, "vtts_tts": None},
        "features": ["FAP-only", "skip frames"],
        "clauses": ["fba.md s5"],
        "speech": None,
        "needs_speech": False,
    }
    doc = {
        "name": "seed",
        "codec": "MPEG-4 FBA + TTSI (VTTS)",
        "description": "one vector",
        "test_method": "md5",
        "test_vectors": [
            vector,
            {**vector, "name": "v2", "speech": {"engine": "espeak-ng", "voice": "en"}},
            {**vector, "name": "v3", "result": {}, "reject": {"error": "InputError", "path": "TTS_Text"}},
        ],
    }
    return [json.dumps(doc, indent=1).encode()]


CLI = "cli"
"""The command line as a reader (:data:`EXTRA_READERS`): an input is :func:`cli_input` (arguments + a file)."""


def cli_input(args: list[str], data: bytes = b"", files: dict[str, bytes] | None = None) -> bytes:
    """The input of the ``cli`` reader: ``mpeg4fa ARGS`` in a temporary folder, where ``@IN.ext`` is a file
    holding ``data``, ``@NAME.ext`` one holding ``files[NAME]`` and ``@OUT.ext`` a file not yet there."""
    out = "\0".join(args).encode() + b"\0\0"
    for name, body in {"IN": data, **(files or {})}.items():
        out += name.encode() + b"\0" + str(len(body)).encode() + b"\0" + body
    return out


_PLACEHOLDER = re.compile(r"@([A-Z][A-Z0-9_]{0,15})((?:\.[A-Za-z0-9]{1,8})?)")


def read_cli(data: bytes) -> object:
    """``mpeg4fa.cli.main`` on :func:`cli_input`'s arguments; returns the exit code, raises AssertionError
    when it is none of 0 (done), 1 (bad input), 2 (usage), 3 (mismatch)."""
    from mpeg4fa.cli import main

    head, _, rest = data.partition(b"\0\0")
    files: dict[str, bytes] = {}
    while rest:
        name, _, rest = rest.partition(b"\0")
        size, _, rest = rest.partition(b"\0")
        n = int(size) if size.isdigit() and len(size) < 9 else len(rest)
        files[name.decode("ascii", "replace")] = rest[:n]
        rest = rest[n:]
    folder = tempfile.mkdtemp(prefix="mpeg4fa-cli-")
    try:
        argv = []
        for arg in head.decode("utf-8", "surrogateescape").split("\0"):
            placeholder = _PLACEHOLDER.fullmatch(arg)
            if placeholder:  # anything else (a damaged one too) is passed as it is
                stem, ext = placeholder.groups()
                path = os.path.join(folder, stem.lower() + ext)
                if stem in files:
                    Path(path).write_bytes(files[stem])
                arg = path
            argv.append(arg)
        code = main(argv)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    if code not in (0, 1, 2, 3):
        raise AssertionError(f"mpeg4fa exited {code}")
    return code


def cli_seeds() -> list[bytes]:
    csv = table_seeds("csv")()[1]
    return [
        cli_input(["convert", "@IN.fap", "-o", "@OUT.csv"], table_seeds("fap")()[1]),
        cli_input(["convert", "@IN.csv", "-o", "@OUT.json", "--fps", "30000/1001"], csv[csv.index(b"\n") + 1 :]),
        cli_input(["check", "@IN.txt"], SCRIPT_TEXT.encode()),
        cli_input(["decode", "@IN.mp4", "-o", "@OUT.fap"], mp4_seeds()[1]),
        cli_input(["decode", "@IN.mp4", "--resync", "--path", "vtts", "-o", "@OUT.csv"], mp4_seeds()[0]),
        cli_input(["decode", "@IN.ttsi", "--path", "vtts", "-o", "@OUT.fap"], ttsi_seeds()[0]),
        cli_input(["inspect", "@IN.m4fx", "--json"], flexmux_seeds()[0]),
        cli_input(["import", "polly", "@IN.marks", "-o", "@OUT.json"], IMPORT_SEEDS["polly"][0]),
        cli_input(
            ["animate", "@IN.txt", "--timing", "@TIMING.json", "-o", "@OUT.fap"],
            SCRIPT_TEXT.encode(),
            {"TIMING": timeline_seeds()[0]},
        ),
    ]


def _has_importers() -> bool:
    try:
        import mpeg4fa.interop.importers  # noqa: F401
    except ImportError:
        return False
    return True


READERS: dict[str, Reader] = {
    r.name: r
    for r in [
        Reader("fba", lambda d: decode(d, source=SOURCE), fba_seeds, "bits"),
        Reader(
            "fba_resync",
            lambda d: decode(d, source=SOURCE, resync=True, unsent="drop", lr_copy=True),
            fba_seeds,
            "bits",
        ),
        Reader("fba_incremental", read_fba_incremental, lambda: fba_seeds()[1:2], "bits"),  # start code on every plane
        # as `mpeg4fa inspect` runs it: the listing's window (a full trace costs ~50 us per input byte, linear)
        Reader(
            "fba_inspect",
            lambda d: inspect(d, SOURCE, resync=True, limit=DEFAULT_MAX_ELEMENTS),
            fba_seeds,
            "bits",
        ),
        Reader("ttsi", read_ttsi, ttsi_seeds, "bits"),
        Reader("ttsi_inspect", lambda d: inspect_ttsi(d, SOURCE), ttsi_seeds, "bits"),
        Reader("timeline_unit", read_timeline_unit, timeline_unit_seeds, "bits"),
        Reader("mp4", lambda d: read_mp4(d, SOURCE), mp4_seeds, "bits"),
        Reader("flexmux", lambda d: read_flexmux(d, SOURCE), flexmux_seeds, "bits"),
        Reader("flexmux_iter", read_flexmux_events, flexmux_seeds, "bits"),
        Reader("flexmux_stream", read_flexmux_stream, flexmux_seeds, "bits"),
        Reader("vtts_receiver", read_vtts_receiver, flexmux_seeds, "bits"),
        Reader("vtts", read_vtts, container_seeds, "bits"),
        Reader("inspect", read_inspect, lambda: [*container_seeds(), *fba_seeds()[:1], *ttsi_seeds()[:1]], "bits"),
        Reader("fap", _table("fap"), table_seeds("fap"), "text"),
        Reader("csv", _table("csv"), table_seeds("csv"), "text"),
        Reader("json", _table("json"), table_seeds("json"), "text"),
        Reader("npz", _table("npz"), table_seeds("npz"), "bits"),
        Reader("script", lambda d: parse_script_bytes(d, SOURCE), script_seeds, "text"),
        Reader("script_stream", read_script_stream, script_seeds, "text"),
        Reader("timeline", read_timeline_bytes, timeline_seeds, "text"),
        Reader("params", lambda d: VttsParams.from_bytes(d, SOURCE), params_seeds, "text"),
        Reader("suite", read_suite, suite_seeds, "text"),
        *(
            [Reader(f"import_{fmt}", _importer(fmt), _importer_seeds(fmt), "text") for fmt in IMPORT_SEEDS]
            if _has_importers()
            else []
        ),
    ]
}


# Readers the generic tests (test_readers, test_fuzzer's default run) leave out: the command line costs a
# parse and temporary files per input; the resource test and ``tools/fuzz.py --reader cli`` use it.
EXTRA_READERS: dict[str, Reader] = {CLI: Reader(CLI, read_cli, cli_seeds, "text")}


def reader(name: str) -> Reader:
    """A reader of :data:`READERS` or :data:`EXTRA_READERS` by name."""
    return READERS[name] if name in READERS else EXTRA_READERS[name]


def seeds(name: str) -> list[bytes]:
    return reader(name).seeds()


# -- the conformance vectors (when the checkout has them) ----------------------------------------------------
CONFORMANCE = Path(__file__).resolve().parents[2] / "conformance"
_VECTOR_KINDS = {
    "fba": (".fba",),
    "fba_resync": (".fba",),
    "fba_inspect": (".fba",),
    "mp4": (".mp4",),
    "flexmux": (".m4fx",),
    "flexmux_iter": (".m4fx",),
    "flexmux_stream": (".m4fx",),
    "vtts_receiver": (".m4fx",),
    "vtts": (".mp4", ".m4fx"),
    "fap": (".fap",),
    "script": (".txt",),  # (inspect renders everything twice: too slow for big vectors)
}
_INTEROP = Path(__file__).resolve().parents[1] / "data" / "interop"
_INTEROP_KINDS = {
    "import_polly": ".marks",
    "import_azure": ".azure.json",
    "import_mbrola": ".pho",
    "import_marytts": ".marytts.txt",
    "import_festival": ".segs",
    "import_rhubarb": ".rhubarb.",
}


def vectors(name: str) -> list[tuple[str, bytes]]:
    """(file name, bytes) of the conformance vectors, tables and scripts that reader ``name`` reads."""
    suffixes = _VECTOR_KINDS.get(name, ())
    found = []
    if name in _INTEROP_KINDS and _INTEROP.is_dir():
        found += [
            (f"interop/{p.name}", p.read_bytes())
            for p in sorted(_INTEROP.iterdir())
            if _INTEROP_KINDS[name] in p.name
            or (name == "import_azure" and p.name.startswith("azure_"))
            or (name == "import_polly" and p.name.startswith("polly_"))
            or (name == "import_rhubarb" and p.name.startswith("rhubarb_"))
        ]
    for folder in ("vectors", "tables", "scripts"):
        for path in sorted((CONFORMANCE / folder).glob("*")) if (CONFORMANCE / folder).is_dir() else []:
            if path.suffix in suffixes:
                found.append((f"{folder}/{path.name}", path.read_bytes()))
    return found


# -- judging one input ---------------------------------------------------------------------------------------
class Hang(BaseException):
    """Raised by the alarm: a BaseException, so that no reader's ``except Exception`` swallows it."""


def on_alarm(signum: int, frame: FrameType | None) -> None:
    raise Hang()


def located(error: Mpeg4faError) -> bool:
    """An InputError must say where: a source name or a syntax path (and its report must format)."""
    str(error)
    if isinstance(error, InputError):
        return bool(error.source or error.path)
    return True


def positioned(error: Mpeg4faError) -> bool:
    """A bit offset or a line: what most errors give (a JSON path or a zip member name is the rest)."""
    return not isinstance(error, InputError) or error.bit is not None or error.line is not None


def run_one(reader: Reader, data: bytes, timeout: float = 2.0) -> tuple[str, BaseException | None]:
    """Run ``reader`` on ``data`` under a ``timeout`` alarm (0 = none; SIGALRM must be :func:`on_alarm`).

    Returns ("ok" | "rejected" | "unpositioned" | "unlocated" | "failure" | "hang", the exception):
    "rejected" and "unpositioned" are the good failures (an Mpeg4faError with a location).
    """
    if timeout > 0:
        signal.setitimer(signal.ITIMER_REAL, timeout)
    try:
        reader.read(data)
        return "ok", None
    except Hang as e:
        return "hang", e
    except Mpeg4faError as e:
        try:
            if not located(e):
                return "unlocated", e
        except Exception as inner:  # noqa: BLE001  (formatting the report failed)
            return "failure", inner
        return ("rejected" if positioned(e) else "unpositioned"), e
    except (Exception, RecursionError, MemoryError) as e:  # noqa: BLE001  (what the fuzzer looks for)
        return "failure", e
    finally:
        if timeout > 0:
            signal.setitimer(signal.ITIMER_REAL, 0)


# -- where the length and count fields are -------------------------------------------------------------------
def _mp4_fields(data: bytes) -> list[tuple[int, int]]:
    """Every box's size, and the first two 32-bit fields after a full box header (counts, sample sizes)."""
    out: list[tuple[int, int]] = []
    for box in read_mp4(data).boxes:
        out += [(box.offset, 4), (box.offset + 12, 4), (box.offset + 16, 4)]
    return [(o, w) for o, w in out if o + w <= len(data)]


def _ttsi_fields(data: bytes) -> list[tuple[int, int]]:
    raw = read_ttsi_file(data)
    out = [(5, 2)]
    for offset in raw.au_offsets:
        out += [(offset - 12, 4), (offset - 8, 4), (offset - 4, 4), (offset, 2)]  # + the sentence's first bits
    return out


def _flexmux_fields(data: bytes) -> list[tuple[int, int]]:
    """The length byte of every FlexMux packet, and the first byte of its SL packet."""
    out: list[tuple[int, int]] = []
    pos = 0
    while pos + 2 <= len(data):
        out += [(pos + 1, 1), (pos + 2, 1)]
        pos += 2 + data[pos + 1]
    return [(o, w) for o, w in out if o + w <= len(data)]


def _npz_fields(data: bytes) -> list[tuple[int, int]]:
    """Sizes and name / extra lengths of every local zip header."""
    import zipfile

    out: list[tuple[int, int]] = []
    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        for info in archive.infolist():
            h = info.header_offset
            out += [(h + 18, 4), (h + 22, 4), (h + 26, 2), (h + 28, 2)]
    end = data.rfind(b"PK\x05\x06")
    out += [(end + 10, 2), (end + 12, 4), (end + 16, 4)]  # the central directory's count, size and offset
    return out


def length_fields(name: str, data: bytes) -> list[tuple[int, int]]:
    """(byte offset, width) of the length and count fields of a valid input of reader ``name``."""
    finders: dict[str, Callable[[bytes], list[tuple[int, int]]]] = {
        "mp4": _mp4_fields,
        "ttsi": _ttsi_fields,
        "ttsi_inspect": _ttsi_fields,
        "flexmux": _flexmux_fields,
        "flexmux_iter": _flexmux_fields,
        "flexmux_stream": _flexmux_fields,
        "vtts_receiver": _flexmux_fields,
        "npz": _npz_fields,
    }
    finder: Callable[[bytes], list[tuple[int, int]]] | None = finders.get(name)
    if name in ("vtts", "inspect"):
        finder = _mp4_fields if data[4:8] == b"ftyp" else _flexmux_fields if data[:1] == b"\x00" else None
    return finder(data) if finder else []
