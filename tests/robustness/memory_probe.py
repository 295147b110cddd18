"""Inputs that declare huge lengths, counts, frame numbers or durations in a few bytes.

Run as ``python -m tests.robustness.memory_probe`` (from the repository root): it caps its own address
space (``RLIMIT_AS``) a little above what the interpreter already uses, runs every case through its
reader with tracemalloc on, and prints one JSON line per case (outcome, seconds, peak bytes).  A reader
that believed a declared size would die of MemoryError here, or show a large peak.

A case that runs longer than ``CPU_LIMIT_S`` seconds of this process's CPU time is a hang.  CPU time, not
wall-clock time: the test suite runs this beside other work (pytest-xdist), and tracemalloc makes the
longest legal case (a skip count of MAX_FRAMES, 140 000 four-bit chunks) take about 4 s of CPU by itself.
"""

from __future__ import annotations

import io
import json
import resource
import signal
import struct
import sys
import time
import tracemalloc
import zipfile
from collections.abc import Callable

import numpy as np

from .readers import READERS, Hang, on_alarm, run_one, seeds

HEADROOM = 512 << 20  # bytes of address space allowed beyond the interpreter's own
CPU_LIMIT_S = 10.0  # CPU seconds per case (ITIMER_PROF): more is a hang


def _patch(data: bytes, offset: int, raw: bytes) -> bytes:
    return data[:offset] + raw + data[offset + len(raw) :]


def _box(data: bytes, fourcc: str, k: int = 0) -> int:
    from mpeg4fa.systems import read_mp4

    return [b.offset for b in read_mp4(data).boxes if b.type == fourcc][k]


def _mp4(fourcc: str, field: int, value: int, k: int = 0, width: int = 4) -> Callable[[], bytes]:
    def make() -> bytes:
        data = seeds("mp4")[0]
        return _patch(data, _box(data, fourcc, k) + field, value.to_bytes(width, "big"))

    return make


def _largesize() -> bytes:
    data = seeds("mp4")[0]
    at = _box(data, "mdat")
    return data[:at] + struct.pack(">I4sQ", 1, b"mdat", 1 << 62) + data[at + 8 :]


def _ttsi(offset_from_unit: int | None, value: int, width: int = 4) -> Callable[[], bytes]:
    def make() -> bytes:
        from mpeg4fa.codecs.ttsi.rawfile import read_ttsi_file

        data = seeds("ttsi")[0]
        at = 5 if offset_from_unit is None else read_ttsi_file(data).au_offsets[0] + offset_from_unit
        return _patch(data, at, value.to_bytes(width, "big"))

    return make


def _npz_shape() -> bytes:
    """A valid archive whose values.npy header declares 2^40 rows (and holds none)."""
    src = zipfile.ZipFile(io.BytesIO(seeds("npz")[0]))
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as z:
        for info in src.infolist():
            body = src.read(info)
            if info.filename in ("values.npy", "mask.npy"):
                buf = io.BytesIO()
                width = 76 if info.filename == "values.npy" else 68
                dtype = "<i4" if width == 76 else "|b1"
                np.lib.format.write_array_header_1_0(
                    buf, {"descr": dtype, "fortran_order": False, "shape": (1 << 40, width)}
                )
                body = buf.getvalue()
            z.writestr(info.filename, body, compress_type=zipfile.ZIP_DEFLATED)
    return out.getvalue()


def _flexmux_last_packet() -> bytes:
    data = seeds("flexmux")[0]
    return data[:-3] + bytes([1, 255])  # before the end message: a packet announcing 255 bytes, none there


def _skip_count() -> bytes:
    from mpeg4fa.bits import BitWriter
    from mpeg4fa.codecs.fba.syntax import CodingState, FbaPlane, SyntaxWriter, fba_object_plane
    from mpeg4fa.table.fap_table import MAX_FRAMES

    w = BitWriter()
    w.write_u(0x000001BA, 32)
    plane = FbaPlane(is_frame_rate=True, frame_rate=25, fap_quant=1, skip_frames=True)
    plane.number_of_frames_to_skip = MAX_FRAMES
    fba_object_plane(SyntaxWriter(w), CodingState(), plane)
    return w.getvalue()


def _regression(reader: str, sha: str) -> Callable[[], bytes]:
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "data" / "regressions" / reader / f"{sha}.bin"
    return path.read_bytes


CASES: dict[str, tuple[str, Callable[[], bytes]]] = {
    "mp4 stsz sample_count 2^32-1": ("mp4", _mp4("stsz", 16, 0xFFFFFFFF, 1)),
    "mp4 stsz sample_size 2^32-1": ("mp4", _mp4("stsz", 12, 0xFFFFFFFF, 1)),
    "mp4 stts entry_count 2^32-1": ("mp4", _mp4("stts", 12, 0xFFFFFFFF)),
    "mp4 stts sample_count 2^32-1": ("vtts", _mp4("stts", 16, 0xFFFFFFFF, 1)),
    "mp4 stsc entry_count 2^32-1": ("mp4", _mp4("stsc", 12, 0xFFFFFFFF)),
    "mp4 stco entry_count 2^32-1": ("mp4", _mp4("stco", 12, 0xFFFFFFFF)),
    "mp4 mdat size 2^32-1": ("mp4", _mp4("mdat", 0, 0xFFFFFFFF)),
    "mp4 mdat largesize 2^62": ("mp4", _largesize),
    "mp4 moov size 2^32-1": ("mp4", _mp4("moov", 0, 0xFFFFFFFF)),
    "mp4 esds descriptor size 2^28-1": ("mp4", _mp4("esds", 13, 0xFFFFFF7F, 0)),
    "mp4 m4fa user data size 2^32-1": ("vtts", _mp4("m4fa", 0, 0xFFFFFFFF)),
    "ttsi config_length 65535": ("ttsi", _ttsi(None, 0xFFFF, 2)),
    "ttsi payload_length 2^32-1": ("ttsi", _ttsi(-12, 0xFFFFFFFF)),
    "ttsi payload_length 1 MiB - 1": ("ttsi", _ttsi(-12, (1 << 20) - 1)),
    "ttsi duration_ms 2^32-1": ("ttsi", _ttsi(-4, 0xFFFFFFFF)),
    "flexmux packet length 255, no bytes": ("flexmux", _flexmux_last_packet),
    "fba skip count MAX_FRAMES": ("fba", _skip_count),
    "fba resync on a time code 16 h later": (
        "fba_resync",
        _regression("fba_resync", "bcd043c90cc694526b084d08053eec32266d73d7"),
    ),
    "fap header frame count 2^31": ("fap", lambda: b"2.1 x 25 2147483648\n"),
    "fap frame number 2^31": ("fap", lambda: b"2.1 x 25 1\n" + b"0 " * 67 + b"1\n2147483647 5\n"),
    "fap frame number in ms, 10^12": (
        "fap",
        lambda: b"2.1 x 25 2\n" + b"0 " * 67 + b"1\n0 5\n" + b"0 " * 67 + b"1\n1000000000000 5\n",
    ),
    "csv frame number 2^31": ("csv", lambda: seeds("csv")[1].split(b"\n1,")[0] + b"\n2147483647" + b"," * 76 + b"\n"),
    "json num_frames 10^12": (
        "json",
        lambda: (
            b'{"format": "mpeg4fa-fap-table", "version": 1, "fps": "25", "num_frames": 1000000000000, "frames": []}'
        ),
    ),
    "json fps 10^300": (
        "json",
        lambda: b'{"format": "mpeg4fa-fap-table", "version": 1, "fps": "1e300", "num_frames": 0, "frames": []}',
    ),
    "npz shape 2^40 rows": ("npz", _npz_shape),
    "timeline duration 10^15 ms": (
        "timeline",
        lambda: b'{"format": "mpeg4fa-timing", "version": 1, "duration_ms": 1000000000000000}',
    ),
    "timeline nested 10^5 deep": ("timeline", lambda: b"[" * 100_000),
    "script pause 10^30 ms": ("script", lambda: b"Hi <PAUSE 1000000000000000000000000000000>."),
    "script transition 10^30 ms": ("script", lambda: b"Hi <FAP 2 1 40 1000000000000000000000000000000>."),
    "script 10^5 digits": ("script", lambda: b"<FAP 3 " + b"9" * 100_000 + b" 10>"),
    "timeline 10^5 digits": (
        "timeline",
        lambda: b'{"format": "mpeg4fa-timing", "version": 1, "duration_ms": ' + b"9" * 100_000 + b"}",
    ),
    "params 10^5 digits": ("params", lambda: b'{"format": "mpeg4fa-vtts", "version": ' + b"9" * 100_000 + b"}"),
    "params anticipation 1e400 ms": (
        "params",
        lambda: seeds("params")[0].replace(b'"anticipation_ms":', b'"anticipation_ms":1e400,"x":'),
    ),
    "params nested 10^5 deep": ("params", lambda: b"[" * 100_000),
}


def main() -> int:
    signal.signal(signal.SIGPROF, on_alarm)
    made = {name: make() for name, (_, make) in CASES.items()}  # before the cap: making is not judged
    with open("/proc/self/status") as f:
        used = next(int(line.split()[1]) << 10 for line in f if line.startswith("VmSize"))
    resource.setrlimit(resource.RLIMIT_AS, (used + HEADROOM, resource.getrlimit(resource.RLIMIT_AS)[1]))
    for name, (reader, _) in CASES.items():
        tracemalloc.start()
        t0 = time.perf_counter()
        signal.setitimer(signal.ITIMER_PROF, CPU_LIMIT_S)
        try:
            outcome, exc = run_one(READERS[reader], made[name], 0)  # 0: no wall-clock alarm, the CPU one
        except Hang as e:  # the CPU alarm right after the reader returned
            outcome, exc = "hang", e
        finally:
            signal.setitimer(signal.ITIMER_PROF, 0)
        seconds = time.perf_counter() - t0
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        print(
            json.dumps(
                {
                    "case": name,
                    "reader": reader,
                    "outcome": outcome,
                    "seconds": round(seconds, 3),
                    "peak": peak,
                    "error": f"{type(exc).__name__}: {exc}"[:300] if exc else None,
                }
            ),
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
