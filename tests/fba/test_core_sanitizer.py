"""The compiled FAP core and .fap writer built with -fsanitize=address,undefined: the cross-checks, run under it.

The extension is compiled into tmp_path with gcc (AddressSanitizer and UndefinedBehaviorSanitizer, every
report fatal), loaded in a child Python that preloads libasan (the interpreter itself is not
instrumented), and made to decode and encode conformance vectors, damaged copies of them, random bytes
and random segments, and encode random tables with random options (the compiled planner, P-plane writer and
joiner), each compared with the pure-Python core; the writer (``table/_fapformat.c``) writes
the decoded tables and random ones, compared with the Python writer, and is given mismatched buffers.  A read past a buffer, a use after free, a
signed overflow or a shift out of range ends the child with the sanitizer's report.  Skipped where gcc,
the Python headers or libasan are missing.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SOURCE = ROOT / "mpeg4fa" / "codecs" / "fba" / "_fbacore.c"
WRITER = ROOT / "mpeg4fa" / "table" / "_fapformat.c"

CHILD = r"""
import importlib.util, random, sys
from pathlib import Path

spec = importlib.util.spec_from_file_location("mpeg4fa.codecs.fba._fbacore", sys.argv[1])
module = importlib.util.module_from_spec(spec)
spec.loader.exec_module(module)
sys.modules["mpeg4fa.codecs.fba._fbacore"] = module  # core.py imports this one
spec = importlib.util.spec_from_file_location("mpeg4fa.table._fapformat", sys.argv[3])
writer = importlib.util.module_from_spec(spec)
spec.loader.exec_module(writer)
sys.modules["mpeg4fa.table._fapformat"] = writer  # table/fapfile.py imports this one

from mpeg4fa.codecs.fba import arith, core, decode, encode_stream, models
from mpeg4fa.errors import Mpeg4faError
from mpeg4fa.table import fapfile
from mpeg4fa.table.fap_table import FapTable

assert core.COMPILED is module and core.current() == "compiled", core.CORE_NAME
assert fapfile.COMPILED_FRAME_LINES is writer.frame_lines


def same_text(table, first=0):
    assert fapfile.fap_frame_text(table, first) == fapfile.fap_frame_text(table, first, compiled=False)


def outcome(run):
    try:
        r = run()
        return ("ok", r.table, r.planes, r.warnings, r.lost)
    except Mpeg4faError as e:
        return ("error", type(e), str(e), e.bit)


def both(data, **kw):
    with core.using("pure"):
        pure = outcome(lambda: decode(data, fps=25, **kw))
    compiled = outcome(lambda: decode(data, fps=25, **kw))
    assert pure == compiled, (pure[:2], compiled[:2])
    return pure


rng = random.Random(7)
streams = [p.read_bytes() for p in sorted(Path(sys.argv[2]).glob("*.fba"))]
for data in streams:
    assert both(data)[0] == "ok"
    both(data, resync=True)
    for _ in range(12):
        damaged = bytearray(data)
        for _ in range(rng.randint(1, 3)):
            damaged[rng.randrange(len(damaged))] ^= 1 << rng.randrange(8)
        both(bytes(damaged[: rng.randint(len(damaged) // 2, len(damaged))]), resync=rng.random() < 0.5)
    for cut in range(0, len(data), max(1, len(data) // 40)):
        both(data[:cut])
    table = decode(data, fps=25).table
    same_text(table, rng.choice((0, 5, 2**40)))
    with core.using("pure"):
        pure = encode_stream(table).data
    assert encode_stream(table).data == pure
for _ in range(300):
    both(bytes(rng.getrandbits(8) for _ in range(rng.randint(0, 80))))
for _ in range(300):
    sizes = [rng.randint(1, 400) for _ in range(rng.randint(0, 30))]
    data = bytes(rng.getrandbits(8) if rng.random() < 0.7 else 0 for _ in range(rng.randint(0, 40)))
    cm = [module.Model(n) for n in sizes]
    pm = [models.FenwickModel(n) for n in sizes]
    for pos in (0, min(3, len(data) * 8), len(data) * 8, len(data) * 8 + 5):
        try:
            py = arith.decode_segment(data, len(data) * 8, pos, pm, [])
        except Mpeg4faError as e:
            py = (type(e), e.bit)
        try:
            c = module.decode_segment(data, len(data) * 8, pos, cm, [])
        except Mpeg4faError as e:
            c = (type(e), e.bit)
        assert py == c
    symbols = [rng.randrange(n) for n in sizes]
    assert module.encode_segment(cm, symbols, []) == arith.encode_segment(pm, symbols, [])
    offsets = [rng.randint(-500, 500) for _ in symbols]
    levels = [s + o for s, o in zip(symbols, offsets)]
    assert module.encode_segment(cm, levels, [], offsets) == arith.encode_segment(pm, levels, [], offsets)
# a 16,383-symbol model past its halving: the empty interval is refused (it was a negative shift in C)
symbols = [rng.randrange(16383) for _ in range(20000)]
refused = []
for coder, m in ((module.encode_segment, module.Model(16383)), (arith.encode_segment, models.FenwickModel(16383))):
    try:
        coder([m] * len(symbols), symbols)
    except Mpeg4faError as e:
        refused.append((str(e), m.total))
assert len(refused) == 2 and refused[0] == refused[1], refused
# compact encode_p_run rows with levels at the int64 edge: refused before any arithmetic on them
import struct
for level in (-(2**63), 2**63 - 1, 2**40, -(2**40)):
    got = module.encode_p_run([], [], [], [], [module.Model(3)], [0], False, False, struct.pack("=q", level),
                              None, None, struct.pack("=3q", 0, 0, 0), [0], 10)
    assert got[0] == 0, got
import numpy as np
for _ in range(50):
    n = rng.randint(0, 60)
    nprng = np.random.default_rng(rng.getrandbits(32))
    mask = nprng.random((n, 68)) < 0.5
    values = np.zeros((n, 76), np.int64)
    values[:, 10:] = nprng.integers(-2**31, 2**31, size=(n, 66))
    same_text(FapTable(25, mask, values), rng.randint(0, 2**50))
from mpeg4fa.codecs.fba import EncoderOptions
for _ in range(40):  # the encoder's compiled runs (planner, writer, joiner) on random tables and options
    n = rng.randint(1, 150)
    nprng = np.random.default_rng(rng.getrandbits(32))
    mask = np.ones((n, 68), bool)
    mask[n // 2 :, rng.randrange(68)] = rng.random() < 0.5
    values = np.cumsum(nprng.integers(-6, 7, (n, 76)), axis=0)
    held = rng.randrange(n)
    values[held : held + 20] = values[held]
    values[:, :10] = 0
    values[:, 3] = nprng.random(n) < 0.1
    table = FapTable(25, mask, np.clip(values, -1800, 1800))
    opts = EncoderOptions(
        fap_quant=rng.choice((0, 1, 5)),
        skip_frames=rng.random() < 0.7,
        intra_period=rng.choice((0, 9, 250)),
        plane_start_codes=rng.choice(("none", "intra", "all")),
    )
    with core.using("pure"):
        pure = encode_stream(table, opts)
    assert encode_stream(table, opts) == pure
for start_codes in ("none", "intra", "all"):  # no FAP at all: P planes without a symbol
    empty = FapTable(25, np.zeros((12, 68), bool), np.zeros((12, 76), np.int64))
    opts = EncoderOptions(plane_start_codes=start_codes, skip_frames=False)
    with core.using("pure"):
        pure = encode_stream(empty, opts)
    assert encode_stream(empty, opts) == pure
for size in (16385, 70000, 2**31 - 1):  # uniform models the registers cannot code: refused
    for call in (lambda: module.encode_segment([size], [size - 1]), lambda: module.decode_segment(bytes(8), 64, 0, [size])):
        try:
            call()
        except Mpeg4faError:
            pass
        else:
            raise AssertionError(f"a uniform model of {size} symbols was taken")
for payloads, starts, base in (([(2**200, 201), (0, 0)], [True, False], 8), ([(8, 3)], [False], 0), ([(-1, 3)], [False], 0)):
    module.join_planes(payloads, starts, [[(0, 1, -1)], []] if len(payloads) == 2 else None, base)
from array import array
from mpeg4fa.codecs.fba.encoder import PackedPlanes
q = lambda *xs: array("q", xs).tobytes()
for ends, segs, starts in ((q(3, 17), q(0, 3, 0, 3, 17, 1), [True, False]), (q(3, 2), q(), [False, False]),
                           (q(3, 2**62), q(), [False, False]), (q(-5, 3), q(), [False, False]),
                           (q(3, 9), q(0, 3, 0, -9, 2**62, 0), [False, False]), (q(3), q(0, 3, 0)[:23], [False])):
    joined = module.join_planes([PackedPlanes(b"\xa5\x5a\xff", ends, segs)], starts, [None], 0)
    assert (joined is NotImplemented) == (ends != q(3, 17)), (ends, segs)  # only the first run's parts agree
for spans in (q(0, 24, 0, 20, 2**62, 1), q(-(2**62), 2**62, 0), q(-(2**63), 2**63 - 1, 0), q(1, 2)[:15], bytes(24)):
    module.zero_tails(b"\x00\x01", spans, 14)
for low in ([[1], [5]], [[1], [2**70]], [[1], ["x"]]):
    module.encode_p_run([], [], [], [], [module.Model(3)], [0], False, False, [[], []], [[], []], low,
                        [(0, 0, 0), (0, 0, 0)], [0, 0], 10)
from fractions import Fraction
from mpeg4fa.codecs.fba.planes import _C_TABLES, Rows, frames_from_planes
for _ in range(100):  # the frame grid of random rows on both cores (the decodes above cover real ones)
    rows, mask = Rows(), tuple(rng.random() < 0.5 for _ in range(68))
    for plane in range(rng.randint(1, 30)):
        mask = mask if rng.random() < 0.7 else tuple(rng.random() < 0.5 for _ in range(68))
        low = [rng.randint(-2**31, 2**31 - 1) if rng.random() < 0.999 else 2**33 for _ in range(66)]
        rows.add(plane, rng.randint(0, 3), mask, [0] * 10 + low)
    options = (rng.choice(("hold", "drop")), rng.random() < 0.5, rng.random() < 0.5)
    with core.using("pure"):
        pure = frames_from_planes(Fraction(25), rows, 0, *options)
    compiled = frames_from_planes(Fraction(25), rows, 0, *options)
    assert (pure.mask == compiled.mask).all() and (pure.values == compiled.values).all()
for masks, counts, values in (([(True,) * 67], [1], 76), ([(True,) * 68], [-1], 76), ([(True,) * 68], [1], 75)):
    try:
        module.frames_from_rows(array("q", [0] * values), masks, counts, *_C_TABLES, True, True, True, 10)
    except Mpeg4faError:
        pass
for frames, mask_len, values_len in ((2, 136, 607), (2, 135, 608), (3, 136, 608), (-1, 0, 0)):
    try:
        writer.frame_lines(bytes(mask_len), bytes(values_len), frames, 0, bytes(76))
    except ValueError:
        pass
    else:
        raise AssertionError("mismatched buffers were taken")
def with_changes(name, make, cases):  # _fbacore's `name` on a real call's arguments, each case's one changed
    calls, real = [], getattr(core, name)
    setattr(core, name, lambda *a: calls.append(a) or real(*a))
    make()
    setattr(core, name, real)
    for position, bad in cases(calls[0]):
        changed = list(calls[0])
        changed[position] = bad
        try:
            getattr(module, name)(*changed)
        except Mpeg4faError:
            pass


full = FapTable(25, [[True] * 68] * 3, [[0] * 10 + [7] * 66] * 3)
# the compiled I planes' rest, cut short and with tables cut; the I-plane writer, fields and levels at extremes
with_changes("i_plane_body", lambda: decode(encode_stream(full).data), lambda args: (
    (1, args[2]), (1, args[2] + 7), (1, args[2] + 40), (3, bytes(272)), (6, args[6][:-8]), (6, args[6][:24]),
    (9, [2**62] * 76), (10, [])))
big = array("q", [255, 15, 1, 1, 23, 59, 59, 2**24, 2**24]).tobytes()
with_changes("encode_i_plane", lambda: encode_stream(full), lambda args: (
    (0, big), (0, bytes(72)), (2, bytes([3] * 10)), (4, bytes([31]) * len(args[4])), (4, b""), (6, args[6][:24]),
    (9, [-(2**40)] * 3), (11, [2**62] * len(args[11])), (12, (1, 1))))
print("sanitized cross-check passed")
"""


def _asan_runtime() -> str | None:
    if shutil.which("gcc") is None:
        return None
    found = subprocess.run(
        ["gcc", "-print-file-name=libasan.so"], capture_output=True, text=True, check=False
    ).stdout.strip()
    return found if found and Path(found).is_file() else None


def _compile(source: Path, built: Path, include: str) -> None:
    cc = subprocess.run(
        [
            "gcc",
            "-shared",
            "-fPIC",
            "-O1",
            "-g",
            "-std=c11",
            "-fno-omit-frame-pointer",
            "-fsanitize=address,undefined",
            "-fno-sanitize-recover=all",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-Wno-missing-field-initializers",
            f"-I{include}",
            str(source),
            "-o",
            str(built),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert cc.returncode == 0, cc.stderr


@pytest.mark.xdist_group("sanitizer")
def test_the_compiled_core_is_clean_under_asan_and_ubsan(tmp_path: Path) -> None:
    include = sysconfig.get_paths()["include"]
    if not (Path(include) / "Python.h").is_file():
        pytest.skip(f"the Python headers are missing ({include}/Python.h): no extension can be built here")
    libasan = _asan_runtime()
    if libasan is None:
        pytest.skip("gcc or its AddressSanitizer runtime (libasan) is missing")
    suffix = sysconfig.get_config_var("EXT_SUFFIX") or ".so"
    built = {name: tmp_path / f"{name}{suffix}" for name in ("_fbacore", "_fapformat")}
    for source, name in ((SOURCE, "_fbacore"), (WRITER, "_fapformat")):
        _compile(source, built[name], include)
    vectors = tmp_path / "vectors"
    vectors.mkdir()
    for path in sorted((ROOT / "conformance" / "vectors").glob("*.fba"))[:6]:
        shutil.copy(path, vectors / path.name)
    env = {
        **os.environ,
        "LD_PRELOAD": libasan,
        # The interpreter's own allocations are not tracked, so its leaks are not the extension's.
        "ASAN_OPTIONS": "detect_leaks=0:abort_on_error=0:halt_on_error=1",
        "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1",
        "PYTHONPATH": str(ROOT),
    }
    env.pop("MPEG4FA_PURE", None)
    run = subprocess.run(
        [sys.executable, "-c", CHILD, str(built["_fbacore"]), str(vectors), str(built["_fapformat"])],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
        check=False,
        cwd=tmp_path,
    )
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-6000:]
    assert "sanitized cross-check passed" in run.stdout
    assert "runtime error" not in run.stderr  # UBSan's report, should one be non-fatal after all
