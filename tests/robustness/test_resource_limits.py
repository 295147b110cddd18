"""Crafted expanding inputs: a few bytes that declare or imply huge sizes end within fixed resource limits.

Each case is a small input (at most 100 KB) built here: exponent numbers (``1e100000000``, ``1e-5000``) in
the number fields read from text, jumping frame numbers, long skip runs, repeated pauses and bookmarks,
deep nesting of MP4 boxes and JSON, lines of ``<`` for the error report, repeated access units.  It runs
through its reader (``readers.py``, and the command line as the ``cli`` reader) in a forked child
(``memory_probe.run_limited``, one probe server per test process) with ``RLIMIT_AS`` = the address space
in use + ``LIMITS.memory``, a CPU-time guard (``ITIMER_PROF`` then ``RLIMIT_CPU``) and an output cap
(``RLIMIT_FSIZE``).  It must end with the reader's own error (an ``Mpeg4faError`` with a location; for the
command line an exit code of 0, 1 or 2) or with success, within the limits, its error report and its
stdout + stderr bounded.  Nothing is timed: the guard is CPU time, the judgement the outcome.

A case that fails today because its fix (issue 16) has not landed is a strict xfail naming the defect: it
turns into a failure when the fix lands, and is then un-marked.
"""

from __future__ import annotations

import functools
import io
import json
import struct
import zipfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace

import numpy as np
import pytest

from mpeg4fa.bits.listing import DEFAULT_MAX_ELEMENTS
from mpeg4fa.table.fap_table import MAX_FRAMES

from .memory_probe import GOOD, Limits, Server
from .readers import EXTRA_READERS, INSPECT_LISTING_BYTES, READERS, cli_input, seeds, small_script, small_timeline

MAX_INPUT = 100_000  # bytes: every crafted input is at most this long
LIMITS = Limits(memory=256 << 20, cpu=6.0, message=16 << 10)  # output: see _limits


LISTING_BYTES = INSPECT_LISTING_BYTES  # what inspect may print beyond that (readers.py)
assert INSPECT_LISTING_BYTES == 3 * DEFAULT_MAX_ELEMENTS * 512


def _limits(data: bytes, reader: str) -> Limits:
    """The case's limits: stdout + stderr (and files written) at most 64 KB + 8 bytes per input byte (an
    error report may not grow with the input: ``message`` caps that), plus a listing's bounded size."""
    return replace(LIMITS, output=(64 << 10) + 8 * len(data) + (LISTING_BYTES if reader == "inspect" else 0))


HUGE = "1e100000000"  # 10^(10^8): an exact reader would compute a 332-million-bit integer
TINY = "1e-5000"
NEG = "-1e100000000"

# A case that fails because its fix has not landed names the defect (Case.defect, e.g. "issue 16: frame
# cap: ..."): a strict xfail, un-marked when the fix lands.  Every issue-16 case passes today.


@dataclass(frozen=True)
class Case:
    id: str
    reader: str
    make: Callable[[], bytes]
    defect: str | None = None  # the issue-16 defect that makes it fail today (strict xfail)


def _sub(data: bytes, old: bytes, new: bytes) -> bytes:
    assert old in data, (old, data[:120])
    return data.replace(old, new, 1)


# -- builders ------------------------------------------------------------------------------------------------
def _fap(numbers: tuple[int, ...]) -> bytes:
    """A .fap table of FAP 3 only, one record per frame number."""
    mask = b"0 0 1 " + b"0 " * 64 + b"0\n"
    return b"2.1 x 25 %d\n" % len(numbers) + b"".join(mask + b"%d 5\n" % n for n in numbers)


def _csv_rows(numbers: tuple[int, ...]) -> bytes:
    lines = seeds("csv")[1].split(b"\n")
    row = lines[2].split(b",")
    return b"\n".join([*lines[:2], *(b",".join([b"%d" % n, *row[1:]]) for n in numbers)]) + b"\n"


def _csv_value(x: str) -> bytes:
    """The csv seed with frame 0's open_jaw (column 11) set to ``x``."""
    lines = seeds("csv")[1].split(b"\n")
    row = lines[2].split(b",")
    row[11] = x.encode()
    return b"\n".join([*lines[:2], b",".join(row), *lines[3:]])


def _npy(header: str) -> bytes:
    """A .npy member whose header is ``header`` (padded as numpy pads it), and no data."""
    raw = header.encode("latin-1")
    raw += b" " * (64 - (10 + len(raw) + 1) % 64) + b"\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(raw)) + raw


def _npz(members: dict[str, bytes], method: int = zipfile.ZIP_DEFLATED) -> bytes:
    """The small npz seed with ``members`` replaced (written with ``method``)."""
    src = zipfile.ZipFile(io.BytesIO(seeds("npz")[1]))
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as z:
        for info in src.infolist():
            if info.filename in members:
                z.writestr(info.filename, members[info.filename], compress_type=method)
            else:
                z.writestr(info.filename, src.read(info), compress_type=zipfile.ZIP_DEFLATED)
    return out.getvalue()


def _npz_header(shape: str, close: str = "}") -> bytes:
    return _npz({"values.npy": _npy("{'descr': '<i4', 'fortran_order': False, 'shape': " + shape + close)})


@functools.cache
def _npz_rows(rows: int) -> bytes:
    """A valid npz of ``rows`` all-zero frames, bzip2-compressed (~100 MB in a few KB at 2^18 rows)."""
    members = {}
    for name, descr, width, itemsize in (("values.npy", "<i4", 76, 4), ("mask.npy", "|b1", 68, 1)):
        head = io.BytesIO()
        np.lib.format.write_array_header_1_0(head, {"descr": descr, "fortran_order": False, "shape": (rows, width)})
        members[name] = head.getvalue() + bytes(rows * width * itemsize)
    return _npz(members, zipfile.ZIP_BZIP2)


@functools.cache
def _fba_skip(frames: int) -> bytes:
    """An object plane header and one plane that skips ``frames`` frames (4 bits per 15 frames; made once per
    process: the cap's 2^21 frames take a second, and four readers read them)."""
    from mpeg4fa.bits import BitWriter
    from mpeg4fa.codecs.fba.syntax import CodingState, FbaPlane, SyntaxWriter, fba_object_plane

    w = BitWriter()
    w.write_u(0x000001BA, 32)
    plane = FbaPlane(is_frame_rate=True, frame_rate=25, fap_quant=1, skip_frames=True)
    plane.number_of_frames_to_skip = frames
    fba_object_plane(SyntaxWriter(w), CodingState(), plane)
    return w.getvalue()


def _params(**converter: object) -> bytes:
    doc = json.loads(seeds("params")[0])
    doc["converter"].update(converter)
    return json.dumps(doc).encode()


@functools.cache
def _encoded() -> object:
    from mpeg4fa.codecs.ttsi import TtsiOptions
    from mpeg4fa.vtts.encoder import VttsOptions, encode_script

    script = small_script()
    return encode_script(script, VttsOptions(ttsi=TtsiOptions(prosody=True)), timeline=small_timeline(script))


class _RawParams:
    """Stands in for VttsParams in an encoding: its user data is ``raw``, whatever that is."""

    def __init__(self, raw: bytes) -> None:
        self.raw = raw

    def to_bytes(self) -> bytes:
        return self.raw


def _container_with_user_data(raw: bytes, kind: str) -> bytes:
    """The small MP4 or FlexMux seed with ``raw`` as its m4fa user data."""
    from mpeg4fa.vtts.encoder import flexmux_bytes, mp4_bytes

    encoded = replace(_encoded(), params=_RawParams(raw))  # type: ignore[type-var]
    return mp4_bytes(encoded) if kind == "mp4" else flexmux_bytes(encoded)  # type: ignore[arg-type]


def _box(fourcc: bytes, body: bytes = b"") -> bytes:
    return struct.pack(">I", 8 + len(body)) + fourcc + body


def _nested_boxes(fourcc: bytes, depth: int) -> bytes:
    """ftyp, then ``depth`` boxes of type ``fourcc``, each the only child of the one before."""
    out = b""
    for _ in range(depth):
        out = _box(fourcc, out)
    return seeds("mp4")[0][:24] + out


def _ttsi_units(start_ms: tuple[int, ...]) -> bytes:
    """The .ttsi seed's header and first access unit, repeated with these start times."""
    from mpeg4fa.codecs.ttsi.rawfile import RECORD_HEADER, read_ttsi_file

    data = seeds("ttsi")[0]
    raw = read_ttsi_file(data)
    first = raw.au_offsets[0] - RECORD_HEADER
    payload = raw.access_units[0].payload
    head = data[:first]
    return head + b"".join(struct.pack(">III", len(payload), t, 40) + payload for t in start_ms)


def _ttsi_repeated() -> bytes:
    from mpeg4fa.codecs.ttsi.rawfile import read_ttsi_file

    size = len(read_ttsi_file(seeds("ttsi")[0]).access_units[0].payload) + 12
    return _ttsi_units((0,) * ((MAX_INPUT - 64) // size))


def _flexmux_repeated() -> bytes:
    """The FlexMux seed with its packets after the first 64 bytes repeated up to ~100 KB (before the end)."""
    data = seeds("flexmux")[0]
    body = data[64:-3]
    return data[:64] + body * ((MAX_INPUT - 100) // len(body)) + data[-3:]


def _fba_planes() -> bytes:
    """A valid raw .fba of ~100 KB: the seed's planes (a start code on each) again and again."""
    from .readers import FBA_END_CODE, FBA_PLANE_START, fba_seeds

    seed = fba_seeds()[1]
    a = seed.index(FBA_PLANE_START)
    b = len(seed) - 4 if seed.endswith(FBA_END_CODE) else len(seed)
    return seed[:a] + seed[a:b] * ((MAX_INPUT - len(seed)) // (b - a)) + seed[b:]


def _import_cli(fmt: str, data: bytes) -> bytes:
    return cli_input(["import", fmt, "@IN.txt", "-o", "@OUT.json"], data)


LT_LINES = (b"<" * 99 + b"\n") * 990  # 990 lines of '<': each an error, each line long
LT_LINE = b"<" * 99_000


def _cases() -> Iterator[Case]:
    fap, csv, jsn = seeds("fap")[1], seeds("csv")[1], seeds("json")[1]
    tl, par, suite = seeds("timeline")[0], seeds("params")[0], seeds("suite")[0]
    imp = {name: seeds(name) for name in READERS if name.startswith("import_")}
    for label, x in (("huge", HUGE), ("tiny", TINY), ("neg", NEG)):
        b = x.encode()
        yield Case(f"fap-fps-{label}", "fap", lambda b=b: _sub(fap, b"mpeg4fa 25 3", b"mpeg4fa " + b + b" 3"))
        yield Case(f"fap-count-{label}", "fap", lambda b=b: _sub(fap, b"mpeg4fa 25 3", b"mpeg4fa 25 " + b))
        yield Case(f"fap-frame-{label}", "fap", lambda b=b: _sub(fap, b"\n1 1 4 5", b"\n" + b + b" 1 4 5"))
        yield Case(f"fap-value-{label}", "fap", lambda b=b: _sub(fap, b" 100\n", b" " + b + b"\n"))
        yield Case(f"fap-version-{label}", "fap", lambda b=b: _sub(fap, b"2.1 mpeg4fa", b + b" mpeg4fa"))
        yield Case(f"csv-fps-{label}", "csv", lambda b=b: _sub(csv, b"fps=25", b"fps=" + b))
        yield Case(f"csv-frame-{label}", "csv", lambda b=b: _sub(csv, b"\n1,", b"\n" + b + b","))
        yield Case(f"csv-value-{label}", "csv", lambda x=x: _csv_value(x))
        yield Case(f"json-fps-{label}", "json", lambda b=b: _sub(jsn, b'"fps": "25"', b'"fps": "' + b + b'"'))
        for key, old in (("fps", b'"fps": "25"'), ("num_frames", b'"num_frames": 3'), ("version", b'"version": 1')):
            yield Case(
                f"json-{key}-number-{label}", "json", lambda b=b, o=old: _sub(jsn, o, o.split(b":")[0] + b": " + b)
            )
        yield Case(f"json-value-{label}", "json", lambda b=b: _sub(jsn, b'"open_jaw": 7', b'"open_jaw": ' + b))
        for where, tag in (("pause", "<PAUSE {}>"), ("fap-value", "<FAP 3 {} 10>"), ("fap-ms", "<FAP 2 1 40 {}>")):
            yield Case(f"script-{where}-{label}", "script", lambda t=tag, x=x: ("Hi " + t.format(x) + ".").encode())
        for key, old in (
            ("duration", b'"duration_ms": 560'),
            ("start", b'"start_ms": 40'),
            ("phoneme-duration", b'"duration_ms": 40'),
            ("bookmark", b'"index": 1'),
            ("version", b'"version": 1'),
        ):
            yield Case(
                f"timeline-{key}-{label}", "timeline", lambda b=b, o=old: _sub(tl, o, o.split(b":")[0] + b": " + b)
            )
        yield Case(f"params-fps-{label}", "params", lambda x=x: _params(fps=x))
        yield Case(f"params-lambda-{label}", "params", lambda x=x: _params(**{"lambda": x}))
        for key, old in (
            ("fps-number", b'"fps":"25"'),
            ("lambda-number", b'"lambda":null'),
            ("anticipation", b'"anticipation_ms":80'),
            ("weight", b'"weights":[3'),
            ("version", b'"version":1'),
        ):
            new = old.split(b":")[0] + b":" + (b"[" if old.endswith(b"[3") else b"") + b
            yield Case(f"params-{key}-{label}", "params", lambda o=old, n=new: _sub(par, o, n))
        yield Case(
            f"suite-number-{label}", "suite", lambda b=b: _sub(suite, b'"needs_speech": false', b'"needs_speech": ' + b)
        )
        for reader, key, old, new in (
            ("import_polly", "time", b'"time":60,', b'"time":%s,'),
            ("import_azure", "offset", b"600000", b"%s"),
            ("import_mbrola", "duration", b"h\t55", b"h\t%s"),
            ("import_mbrola", "pitch", b"50 120", b"50 %s"),
            ("import_marytts", "time", b"0.115 ", b"%s "),
            ("import_festival", "time", b"0.1150", b"%s"),
            ("import_rhubarb", "time", b"0.18", b"%s"),
        ):
            yield Case(f"{reader}-{key}-{label}", reader, lambda r=reader, o=old, n=new, b=b: _sub(imp[r][0], o, n % b))
        for key, old in (("start", b'"start": 0.06'), ("duration", b'"duration": 1.10')):
            yield Case(
                f"import_rhubarb-json-{key}-{label}",
                "import_rhubarb",
                lambda b=b, o=old: _sub(imp["import_rhubarb"][1], o, o.split(b":")[0] + b": " + b),
            )
        for kind in ("mp4", "flexmux"):
            yield Case(
                f"{kind}-m4fa-fps-{label}",
                "vtts",
                lambda x=x, k=kind: _container_with_user_data(_params(fps=x), k),
            )
            yield Case(
                f"{kind}-m4fa-lambda-{label}",
                "vtts",
                lambda x=x, k=kind: _container_with_user_data(_params(**{"lambda": x}), k),
            )
        yield Case(
            f"cli-convert-fps-{label}",
            "cli",
            lambda x=x: cli_input(["convert", "@IN.csv", "-o", "@OUT.fap", f"--fps={x}"], csv.split(b"\n", 1)[1]),
        )
        yield Case(f"npz-shape-{label}", "npz", lambda x=x: _npz_header(f"({x}, 76), "))

    # long numbers, headers cut inside a bracket or a string
    yield Case("npz-shape-5000-digits", "npz", lambda: _npz_header("(" + "9" * 5000 + ", 76), "))
    yield Case("npz-header-open-bracket", "npz", lambda: _npz_header("(3, 76), ", ""))
    yield Case("npz-header-open-string", "npz", lambda: _npz_header("(3, 76), '''"))
    yield Case("npz-header-nested", "npz", lambda: _npz_header("(" * 3000 + ")" * 3000))
    yield Case("suite-5000-digits", "suite", lambda: _sub(seeds("suite")[0], b"false", b"9" * 5000))
    yield Case(
        "suite-result-list",
        "suite",
        lambda: _sub(seeds("suite")[0], b'"result": {', b'"result": ["abc"], "x": {'),
    )

    # frame numbers that jump, skip runs, rows: 2^17 frames must fit, 2^21 - 1 (the cap) is refused or fits
    big = 1 << 17
    yield Case("fap-frames-0-2^17", "fap", lambda: _fap((0, big)))
    yield Case("fap-frames-0-cap", "fap", lambda: _fap((0, MAX_FRAMES - 1)))
    yield Case("fap-frames-0-cap+1", "fap", lambda: _fap((0, MAX_FRAMES)))
    yield Case("fap-frames-ms-jump", "fap", lambda: _fap((0, 40, 10**12)))
    yield Case("csv-frames-0-cap", "csv", lambda: _csv_rows((0, MAX_FRAMES - 1)))
    yield Case("fba-skip-2^17", "fba", lambda: _fba_skip(big))
    for reader in ("fba", "fba_resync", "fba_inspect"):
        yield Case(f"{reader}-skip-cap", reader, lambda: _fba_skip(MAX_FRAMES - 2))
    yield Case("fba_incremental-skip-cap", "fba_incremental", lambda: _fba_skip(MAX_FRAMES - 2))
    yield Case("npz-rows-2^18", "npz", lambda: _npz_rows(1 << 18))
    yield Case("ttsi-start-jump", "ttsi", lambda: _ttsi_units((0, 80_000_000)))
    yield Case("ttsi-start-2^32-1", "ttsi", lambda: _ttsi_units((0, 0xFFFFFFFF)))
    yield Case(
        "cli-decode-ttsi-start-jump",
        "cli",
        lambda: cli_input(["decode", "@IN.ttsi", "--path", "vtts", "-o", "@OUT.fap"], _ttsi_units((0, 80_000_000))),
    )

    # the timeline stream's counts: declared past the unit, and 30,000 real phonemes in one unit
    unit = struct.pack(">HIII", 1 << 5 | 1 << 4, 0, 1000, 0)  # ID 0, Phonemes_Tile, Short_Times
    yield Case("timeline_unit-65535-declared", "timeline_unit", lambda u=unit: u + b"\xff\xff" + b"\x00" * 64)
    yield Case(
        "timeline_unit-24000-phonemes",
        "timeline_unit",
        lambda u=unit: u + struct.pack(">H", 24_000) + b"\x00\x28\x01a" * 24_000 + b"\x00\x00\x00\x00",
    )

    # repetition
    yield Case("ttsi-repeated-units", "ttsi", _ttsi_repeated)
    yield Case("ttsi_inspect-repeated-units", "ttsi_inspect", _ttsi_repeated)
    yield Case("flexmux-repeated-packets", "flexmux", _flexmux_repeated)
    yield Case("flexmux_stream-repeated-packets", "flexmux_stream", _flexmux_repeated)
    yield Case("flexmux_iter-repeated-packets", "flexmux_iter", _flexmux_repeated)
    yield Case("vtts-flexmux-repeated-packets", "vtts", _flexmux_repeated)
    yield Case("vtts_receiver-repeated-packets", "vtts_receiver", _flexmux_repeated)
    yield Case("script-7000-pauses", "script", lambda: b"<PAUSE 60000>" * 7000)
    yield Case("script_stream-7000-pauses", "script_stream", lambda: b"<PAUSE 60000>" * 7000)
    yield Case("script_stream-one-100k-sentence", "script_stream", lambda: b"e.g. " * 19_000)  # no sentence end
    yield Case("script_stream-7000-bookmarks", "script_stream", lambda: b"a <FAP 3 1 10>" * 7000)
    yield Case("script-6000-pause-sentences", "script", lambda: b"<PAUSE 60000>a. " * 6000)
    yield Case("script-7000-bookmarks", "script", lambda: b"a <FAP 3 1 10>" * 7000)
    yield Case("cli-check-7000-bookmarks", "cli", lambda: cli_input(["check", "@IN.txt"], b"a <FAP 3 1 10>" * 7000))
    yield Case(
        "timeline-1900-phonemes",
        "timeline",
        lambda: _sub(
            tl, b'"phonemes": [', b'"phonemes": [' + b'{"symbol": "h", "start_ms": 0, "duration_ms": 40},' * 1900
        ),
    )
    yield Case("mp4-12000-free-boxes", "mp4", lambda: seeds("mp4")[0] + _box(b"free") * 12_000)
    yield Case(
        "mp4-12000-free-boxes-in-moov", "mp4", lambda: seeds("mp4")[0][:24] + _box(b"moov", _box(b"free") * 12_000)
    )
    yield Case("inspect-12000-free-boxes", "inspect", lambda: seeds("mp4")[0] + _box(b"free") * 12_000)
    yield Case("fba-repeated-planes", "fba", _fba_planes)
    yield Case("inspect-fba-repeated-planes", "inspect", _fba_planes)

    # error reports of long lines and of many errors
    for reader in ("script", "fap", "csv"):
        head = {"script": b"", "fap": b"2.1 x 25 1\n", "csv": csv.split(b"\n")[0] + b"\n"}[reader]
        yield Case(f"{reader}-lines-of-lt", reader, lambda h=head: h + LT_LINES)
        yield Case(f"{reader}-line-of-lt", reader, lambda h=head: h + LT_LINE[: MAX_INPUT - len(h)])
    yield Case("fap-long-mask-line", "fap", lambda: b"2.1 x 25 1\n" + b"0 " * 49_000)
    yield Case("csv-long-row", "csv", lambda: csv.split(b"\n")[0] + b"\n" + b"0," * 49_000)
    yield Case("script-100k-digits", "script", lambda: b"<PAUSE " + b"9" * 99_000 + b">")
    yield Case("cli-check-lines-of-lt", "cli", lambda: cli_input(["check", "@IN.txt"], LT_LINES))
    yield Case("cli-check-line-of-lt", "cli", lambda: cli_input(["check", "@IN.txt"], LT_LINE))
    yield Case(
        "cli-convert-lines-of-lt",
        "cli",
        lambda: cli_input(["convert", "@IN.fap", "-o", "@OUT.csv"], b"2.1 x 25 1\n" + LT_LINES),
    )
    yield Case(
        "cli-convert-line-of-lt",
        "cli",
        lambda: cli_input(["convert", "@IN.fap", "-o", "@OUT.csv"], b"2.1 x 25 1\n" + LT_LINE),
    )

    # nesting
    for reader in ("json", "timeline", "params", "suite", "import_polly", "import_azure", "import_rhubarb"):
        yield Case(f"{reader}-nested-arrays", reader, lambda: b"[" * 50_000)
        yield Case(f"{reader}-nested-objects", reader, lambda: b'{"a":' * 20_000)
    for fourcc in (b"moov", b"trak", b"udta", b"mdia", b"stbl"):
        yield Case(f"mp4-nested-{fourcc.decode()}", "mp4", lambda f=fourcc: _nested_boxes(f, 12_000))
    yield Case("vtts-nested-moov", "vtts", lambda: _nested_boxes(b"moov", 12_000))
    yield Case("inspect-nested-moov", "inspect", lambda: _nested_boxes(b"moov", 12_000))

    # text the output is encoded from: lone surrogates
    for key, old in (("symbol", b'"symbol": "h"'), ("word", b'"text": "Hello"'), ("engine", b'"name": "hand-made"')):
        yield Case(
            f"timeline-lone-surrogate-{key}", "timeline", lambda o=old: _sub(tl, o, o.split(b":")[0] + b': "\\ud800"')
        )
    yield Case(
        "cli-import-polly-lone-surrogate",
        "cli",
        lambda: _import_cli("polly", _sub(imp["import_polly"][0], b'"value":"Hello"', b'"value":"\\ud800"')),
    )
    yield Case(
        "cli-import-rhubarb-lone-surrogate",
        "cli",
        lambda: _import_cli("rhubarb", _sub(imp["import_rhubarb"][1], b'"a.wav"', b'"\\udfff"')),
    )


CASES = list(_cases())
assert len({c.id for c in CASES}) == len(CASES), "case ids are unique"


@pytest.fixture(scope="module")
def server() -> Iterator[Server]:
    probe = Server()
    yield probe
    probe.close()


def _params_of(case: Case) -> object:
    marks = [pytest.mark.xfail(strict=True, reason=case.defect)] if case.defect else []
    return pytest.param(case, id=case.id, marks=marks)


def test_every_reader_has_cases() -> None:
    covered = {c.reader for c in CASES}
    assert set(READERS) | set(EXTRA_READERS) <= covered, set(READERS) - covered


@pytest.mark.parametrize("case", [_params_of(c) for c in CASES])
def test_crafted_input_ends_within_the_limits(server: Server, case: Case) -> None:
    data = case.make()
    assert len(data) <= MAX_INPUT, len(data)
    limits = _limits(data, case.reader)
    r = server.run(case.reader, data, limits)
    shown = {k: v for k, v in r.items() if k != "traceback"}
    detail = f"{case.reader}: {shown}\n{r.get('traceback', '')}"
    assert r["outcome"] in GOOD, detail
    assert int(r["output_bytes"]) <= limits.output, detail  # type: ignore[call-overload]
    assert int(r.get("message_chars", 0)) <= LIMITS.message, detail  # type: ignore[call-overload]
    if case.reader == "cli":
        assert r.get("exit") in (0, 1, 2), detail
