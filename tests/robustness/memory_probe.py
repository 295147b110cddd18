"""Inputs that declare huge lengths, counts, frame numbers or durations in a few bytes.

Run as ``python -m tests.robustness.memory_probe`` (from the repository root): it caps its own address
space (``RLIMIT_AS``) a little above what the interpreter already uses, runs every case through its
reader with tracemalloc on, and prints one JSON line per case (outcome, seconds, peak bytes).  A reader
that believed a declared size would die of MemoryError here, or show a large peak.

A case that runs longer than ``CPU_LIMIT_S`` seconds of this process's CPU time is a hang.  CPU time, not
wall-clock time: the test suite runs this beside other work (pytest-xdist), and tracemalloc makes the
longest legal case (a skip count of MAX_FRAMES, 140 000 four-bit chunks) take about 4 s of CPU by itself.

:func:`run_limited` runs one input of one reader in a forked child under its own limits (address space,
CPU time, output size) and reports what happened, also when the child is killed; ``python -m
tests.robustness.memory_probe --serve`` does it for inputs sent on stdin, one JSON request per line (the
resource test's server, so that each case is one fork, not one interpreter).  ``tools/fuzz.py --mode
crafted`` runs each input through :func:`run_limited`.
"""

from __future__ import annotations

import base64
import faulthandler
import io
import json
import math
import os
import re
import resource
import select
import signal
import struct
import sys
import tempfile
import time
import traceback
import tracemalloc
import zipfile
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .readers import READERS, Hang, Reader, on_alarm, run_one, seeds
from .readers import reader as find_reader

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


# -- one input in a forked child, under limits ---------------------------------------------------------------
@dataclass(frozen=True)
class Limits:
    """What one input may cost in the child that runs it."""

    memory: int = 256 << 20  # bytes of address space beyond the parent's (RLIMIT_AS = VmSize + memory)
    cpu: float = 10.0  # CPU seconds: then Hang is raised (ITIMER_PROF); RLIMIT_CPU kills 2-3 s later
    wall: float = 120.0  # wall-clock seconds before the parent kills the child (a child stuck sleeping)
    output: int = 1 << 20  # bytes the child may write to stdout + stderr, or to any file (RLIMIT_FSIZE)
    message: int = 64 << 10  # characters the error report (str(exc)) may have; longer is outcome "output"
    trace: bool = False  # tracemalloc on in the child: "peak" is the traced peak (slower)


# Outcomes: those of run_one ("ok", "rejected", "unpositioned", "unlocated", "failure", "hang") and
# "memory" (MemoryError, or killed at the address space limit), "output" (the report or the child's
# stdout/stderr past the limit), "crash" (killed by another signal, or died without a report).
GOOD = ("ok", "rejected", "unpositioned")
# A process that forks must be single-threaded: OpenBLAS (numpy) starts a thread pool at import otherwise.
SINGLE_THREADED = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def vm_size() -> int:
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) << 10 for line in f if line.startswith("VmSize"))


def innermost(tb: list[traceback.FrameSummary]) -> str:
    """The innermost project frame (``file.py:line in function``), else the innermost frame."""
    ours = [f for f in tb if "mpeg4fa" in f.filename and "/tests/" not in f.filename] or tb
    if not ours:
        return "?"
    f = ours[-1]
    return f"{Path(f.filename).name}:{f.lineno} in {f.name}"


_DUMP_FRAME = re.compile(r'File "([^"]+)", line (\d+) in (\S+)')


def _frame_from_dump(text: str) -> str:
    """The innermost project frame of a faulthandler dump (most recent call first)."""
    frames = _DUMP_FRAME.findall(text)
    ours = [f for f in frames if "mpeg4fa" in f[0] and "/tests/" not in f[0]] or frames
    return f"{Path(ours[0][0]).name}:{ours[0][1]} in {ours[0][2]}" if ours else "?"


def _child(reader: Reader, data: bytes, limits: Limits, result_fd: int, out_fd: int, dump_fd: int) -> None:
    """In the forked child: set the limits, run, write one JSON report to ``result_fd``, exit."""
    report: dict[str, object] = {}
    try:
        os.dup2(out_fd, 1)
        os.dup2(out_fd, 2)
        dump = os.fdopen(dump_fd, "w")
        faulthandler.enable(dump)  # SIGSEGV, SIGABRT ...: where it died
        faulthandler.register(signal.SIGXCPU, dump, chain=False)  # at the soft CPU limit: where it spun
        faulthandler.register(signal.SIGUSR1, dump, chain=False)  # the parent's wall-clock kill
        cpu = max(1, math.ceil(limits.cpu))
        resource.setrlimit(resource.RLIMIT_CPU, (cpu + 2, cpu + 3))
        resource.setrlimit(resource.RLIMIT_FSIZE, (limits.output + 1, limits.output + 1))  # one more: detected
        signal.signal(signal.SIGPROF, on_alarm)
        resource.setrlimit(resource.RLIMIT_AS, (vm_size() + limits.memory, resource.getrlimit(resource.RLIMIT_AS)[1]))
        if limits.trace:
            tracemalloc.start()
        returned: list[object] = []
        wrapped = Reader(reader.name, lambda d: returned.append(reader.read(d)), reader.seeds, reader.kind)
        signal.setitimer(signal.ITIMER_PROF, limits.cpu)
        try:
            outcome, exc = run_one(wrapped, data, 0)
        except Hang as e:  # the alarm just as the reader returned
            outcome, exc = "hang", e
        finally:
            signal.setitimer(signal.ITIMER_PROF, 0)
        peak = tracemalloc.get_traced_memory()[1] if limits.trace else None
        tracemalloc.stop()
        if isinstance(exc, MemoryError):
            outcome = "memory"
        report = {"outcome": outcome, "peak": peak}
        if returned and type(returned[0]) is int:  # the cli reader's exit code
            report["exit"] = returned[0]
        if exc is not None:
            tb = traceback.extract_tb(exc.__traceback__)
            try:
                message = str(exc)
            except Exception as e:  # noqa: BLE001  (a report that cannot be formatted is a failure)
                message, outcome = f"<str() failed: {type(e).__name__}: {e}>", "failure"
            if outcome in GOOD and len(message) > limits.message:
                outcome = "output"
            report |= {
                "outcome": outcome,
                "error": type(exc).__name__,
                "message": message[:500],
                "message_chars": len(message),
                "frame": innermost(tb),
                "traceback": "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))[-6000:],
            }
        sys.stdout.flush()
        sys.stderr.flush()
    except BaseException as e:  # noqa: BLE001  (the child reports whatever happened, then exits)
        report = {"outcome": "crash", "error": type(e).__name__, "message": str(e)[:500]}
    finally:
        try:
            os.write(result_fd, json.dumps(report).encode() + b"\n")
        finally:
            os._exit(0)


def preload() -> None:
    """Import every module of mpeg4fa now: the forked children then run the code as it was when the
    process started, not files edited since (readers import parts of the package lazily)."""
    import importlib
    import pkgutil

    import mpeg4fa

    for info in pkgutil.walk_packages(mpeg4fa.__path__, "mpeg4fa."):
        if info.name.endswith(".__main__"):  # runs the command line
            continue
        try:
            importlib.import_module(info.name)
        except Exception:  # noqa: BLE001, S112  (an optional extra, e.g. the plot module's matplotlib)
            continue


def run_limited(reader: Reader | str, data: bytes, limits: Limits | None = None) -> dict[str, object]:
    """Run ``reader`` on ``data`` in a forked child under ``limits``; the child's report, completed.

    Keys: ``outcome`` (see :data:`GOOD` and above), ``error``, ``message`` (its first 500 characters),
    ``message_chars``, ``frame`` (innermost project frame), ``traceback``, ``output_bytes`` (the child's
    stdout + stderr), ``maxrss`` (bytes), ``cpu`` (seconds), ``peak`` (tracemalloc, with ``trace``),
    ``signal`` (when the child was killed).  The parent must be single-threaded (it forks).
    """
    limits = limits or Limits()
    if isinstance(reader, str):
        reader = find_reader(reader)
    r, w = os.pipe()
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile("w+") as dump:
        pid = os.fork()
        if pid == 0:  # pragma: no cover  (the child)
            os.close(r)
            _child(reader, data, limits, w, out.fileno(), os.dup(dump.fileno()))
        os.close(w)
        chunks: list[bytes] = []
        deadline = time.monotonic() + limits.wall
        killed_by_wall = False
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                killed_by_wall = True
                os.kill(pid, signal.SIGUSR1)  # faulthandler: where it is
                time.sleep(0.2)
                os.kill(pid, signal.SIGKILL)
                break
            ready, _, _ = select.select([r], [], [], left)
            if ready:
                chunk = os.read(r, 1 << 16)
                if not chunk:
                    break
                chunks.append(chunk)
        os.close(r)
        _, status, usage = os.wait4(pid, 0)
        out.seek(0, os.SEEK_END)
        output_bytes = out.tell()
        dump.seek(0)
        dumped = dump.read(20000)
    raw = b"".join(chunks).strip()
    report: dict[str, object] = json.loads(raw) if raw else {}
    if os.WIFSIGNALED(status):
        sig = os.WTERMSIG(status)
        report["signal"] = signal.Signals(sig).name
        if killed_by_wall or sig in (signal.SIGXCPU, signal.SIGKILL):
            # SIGKILL without the wall clock: the hard CPU limit (after SIGXCPU was dumped), or the OOM killer
            outcome = "hang" if killed_by_wall or "SIGXCPU" in dumped or usage.ru_utime >= limits.cpu else "memory"
        elif sig == signal.SIGXFSZ:
            outcome = "output"
        else:
            outcome = "crash"
        report |= {"outcome": outcome, "frame": _frame_from_dump(dumped), "traceback": dumped[-6000:]}
    elif not report:
        report = {"outcome": "crash", "error": f"no report (exit {os.WEXITSTATUS(status)})"}
    if output_bytes > limits.output:
        report["outcome"] = "output"
    report |= {
        "output_bytes": output_bytes,
        "maxrss": usage.ru_maxrss << 10,
        "cpu": round(usage.ru_utime + usage.ru_stime, 3),
    }
    return report


def serve() -> int:
    """Requests on stdin, one JSON line each: ``{"reader", "data" (base64), "limits" ({...} of Limits)}``;
    one JSON report per line on stdout (:func:`run_limited`)."""
    preload()
    for line in sys.stdin:
        if not line.strip():
            continue
        request = json.loads(line)
        limits = Limits(**request.get("limits", {}))
        report = run_limited(request["reader"], base64.b64decode(request["data"]), limits)
        sys.stdout.write(json.dumps(report) + "\n")
        sys.stdout.flush()
    return 0


class Server:
    """``python -m tests.robustness.memory_probe --serve`` as a subprocess: :meth:`run` sends one input and
    returns the report of :func:`run_limited`.  One interpreter, one fork per input."""

    def __init__(self) -> None:
        import subprocess

        root = Path(__file__).resolve().parents[2]
        env = {**os.environ, **SINGLE_THREADED}
        self.process = subprocess.Popen(
            [sys.executable, "-m", "tests.robustness.memory_probe", "--serve"],
            cwd=root,
            env=env,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )

    def run(self, reader: str, data: bytes, limits: Limits | None = None) -> dict[str, object]:
        assert self.process.stdin is not None and self.process.stdout is not None
        request = {"reader": reader, "data": base64.b64encode(data).decode(), "limits": asdict(limits or Limits())}
        self.process.stdin.write(json.dumps(request) + "\n")
        self.process.stdin.flush()
        line = self.process.stdout.readline()
        if not line:
            raise RuntimeError(f"the probe server died (exit {self.process.wait()})")
        report: dict[str, object] = json.loads(line)
        return report

    def close(self) -> None:
        if self.process.stdin is not None:
            self.process.stdin.close()
        self.process.wait(timeout=60)


def main() -> int:
    if sys.argv[1:] == ["--serve"]:
        return serve()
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
