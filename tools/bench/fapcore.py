"""The two FAP cores side by side (issue 21): the compiled one (``_fbacore``, C) and the pure-Python one.

Measured on the 66-FAP table corpus (all 66 low-level FAPs moving, fap_quant 1, default options):

* the arithmetic coder alone: every segment the encoder writes for the 300-second table (7,500 frames),
  replayed through ``core.encode_segment`` / ``core.decode_segment`` with fresh models of each core, one call
  per segment as the codec makes them (symbols per CPU second);
* FAP encode and decode in process (``encode_stream``, ``decode``), the same table, and the part of that
  decode spent in the compiled P-plane runs (``core.decode_p_run``, timed call by call);
* whole-process ``mpeg4fa decode`` of the .fba stream to a .fap table, a fresh interpreter each run (the
  child's CPU seconds, and wall seconds; median of 3): the 300-second stream, the one the issue timed a C++
  decoder derived from the MPEG-4 reference software on (0.40 s, whole process, built at -O1), and a
  20-minute one (30,000 frames), against that decoder's 0.40 s per 7,500 frames.  ``MPEG4FA_PURE=1`` selects
  the Python core; ``mpeg4fa --version`` alone shows what start-up costs.
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from mpeg4fa.codecs.fba import core, decode, encode_stream
from mpeg4fa.codecs.fba import encoder as fba_encoder
from mpeg4fa.codecs.fba import stream_decoder as fba_stream_decoder
from mpeg4fa.table.fap_table import FapTable

from .corpus import FPS, ROOT, dense_table
from .measuring import Timing, calibration_s, measure
from .report import Report, against_reference, fmt_time, progress

CXX_SECONDS = 0.40  # the C++ reference-derived decoder: whole process, the 7,500-frame stream
CXX_FRAMES = 7_500
LONG_SECONDS = 1_200  # the 20-minute stream

Recorded = list[tuple[list[Any], list[int]]]  # per segment: its models (ints, or shared adaptive ones), symbols


def _record_segments(table: FapTable) -> Recorded:
    """Every segment the encoder writes for ``table``: its models and symbols (the models stay referenced,
    so that one model object is one model across its run of P planes)."""
    record: Recorded = []
    real = core.encode_segment

    def spy(
        models: Sequence[Any],
        symbols: Sequence[int],
        slack: list[int] | None = None,
        offsets: Sequence[int] | None = None,
    ) -> tuple[int, int]:
        coded = list(symbols) if offsets is None else [s - o for s, o in zip(symbols, offsets)]
        record.append((list(models), coded))
        return real(models, symbols, slack, offsets)

    core.encode_segment = spy
    try:
        encode_stream(table)
    finally:
        core.encode_segment = real
    return record


def _fresh(record: Recorded) -> list[list[Any]]:
    """The segments' models, made anew by the core in use (adaptive ones shared as in ``record``)."""
    made: dict[int, Any] = {}
    out = []
    for models, _ in record:
        row = []
        for m in models:
            if isinstance(m, int):
                row.append(m)
            else:
                if id(m) not in made:
                    made[id(m)] = core.new_model(m.n)
                row.append(made[id(m)])
        out.append(row)
    return out


def _coder(record: Recorded, runs: int) -> tuple[Timing, Timing]:
    """(encode, decode) of every recorded segment on the core in use."""
    symbols = [s for _, s in record]
    model_sets = [_fresh(record) for _ in range(runs)]
    encode_runs = iter(model_sets)

    def encode_all() -> list[tuple[int, int]]:
        enc = core.encode_segment
        return [enc(models, syms) for models, syms in zip(next(encode_runs), symbols)]

    t_enc, coded = measure(encode_all, runs)
    datas = []
    for value, nbits in coded:
        pad = -nbits % 8
        datas.append(((value << pad).to_bytes((nbits + pad) // 8, "big") + bytes(2), nbits))
    decode_sets = iter([_fresh(record) for _ in range(runs)])

    def decode_all() -> int:
        dec = core.decode_segment
        n = 0
        for (data, nbits), models in zip(datas, next(decode_sets)):
            out, end = dec(data, len(data) * 8, 0, models)
            if end != nbits:
                raise AssertionError("a replayed segment did not decode to its end")
            n += len(out)
        return n

    t_dec, _ = measure(decode_all, runs)
    return t_enc, t_dec


def _child(cmd: list[str], env: dict[str, str] | None = None) -> tuple[float, float]:
    """(CPU, wall) seconds of one command: the child's user + system time, which a busy machine disturbs less
    than the wall time (the process is single-threaded: on an idle machine the two agree)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, cwd=ROOT, capture_output=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime, wall


def _whole_process(stream: Path, pure: bool, runs: int) -> Timing:
    """``mpeg4fa decode stream -o x.fap``, a fresh interpreter each run."""
    env = {k: v for k, v in os.environ.items() if k != "MPEG4FA_PURE"}
    if pure:
        env["MPEG4FA_PURE"] = "1"
    out = stream.with_suffix(".pure.fap" if pure else ".fap")
    timing = Timing([], [])
    for _ in range(runs):
        cpu, wall = _child([sys.executable, "-m", "mpeg4fa", "decode", str(stream), "-o", str(out), "-q"], env)
        timing.cpu.append(cpu)
        timing.wall.append(wall)
    return timing


def _startup(runs: int) -> Timing:
    timing = Timing([], [])
    for _ in range(runs):
        cpu, wall = _child([sys.executable, "-m", "mpeg4fa", "--version"])
        timing.cpu.append(cpu)
        timing.wall.append(wall)
    return timing


def _p_runs_alone(data: bytes, runs: int) -> tuple[float, int]:
    """CPU seconds spent inside the compiled P-plane runs (``core.decode_p_run``: headers, segments, levels,
    rows) while ``decode(data)`` runs, and the symbols they decoded (median run)."""
    real = core.decode_p_run
    assert real is not None
    spent: list[float] = []
    symbols = [0]

    def timed(*args: Any) -> Any:
        t0 = time.process_time()
        out = real(*args)
        spent[-1] += time.process_time() - t0
        symbols[0] += len(out[2]) * (len(args[4]) + len(args[5]) + len(args[6]))  # planes (frames) x models
        return out

    core.decode_p_run = timed
    try:
        for _ in range(runs):
            spent.append(0.0)
            symbols[0] = 0
            decode(data)
    finally:
        core.decode_p_run = real
    return statistics.median(spent), symbols[0]


# Where the in-process time goes (the profile that explains a miss of the 20 M symbols/s target): each stage's
# CPU seconds, timed call by call around the functions that do it (inclusive: a stage's C part is inside it).
DECODE_STAGES = (
    ("P-plane runs (C: headers, segments, levels, state rows)", core, "decode_p_run"),
    ("I planes (C: header; then begin_intra, segments, levels)", fba_stream_decoder.StreamDecoder, "_fast_i_plane"),
    ("frame grid and table checks (C grid, FapTable)", fba_stream_decoder, "frames_from_planes"),
)
ENCODE_STAGES = (
    ("planner, whole (closed loop)", fba_encoder, "_plan"),
    ("  of it, the P-frame runs (C)", core, "plan_p_run"),
    ("range codes (C: level bounds and codes)", fba_encoder, "_range_codes"),
    ("P-plane payloads (C)", core, "encode_p_run"),
    ("I planes (C: fields, range lists, begin_intra, segments)", fba_encoder, "_compiled_i_payload"),
    ("assembly (joining: C; start codes, legacy checks)", fba_encoder, "_assemble"),
)


def _stages(
    fn: Callable[[], object], stages: Sequence[tuple[str, Any, str]], runs: int
) -> tuple[float, list[tuple[str, float]]]:
    """The median whole time of ``fn`` (CPU seconds) and each stage's time in the run of median length."""
    spent: dict[str, float] = {}
    saved = [(owner, name, getattr(owner, name)) for _, owner, name in stages]

    def timed(label: str, real: Callable[..., Any]) -> Callable[..., Any]:
        def call(*args: Any, **kwargs: Any) -> Any:
            t0 = time.process_time()
            try:
                return real(*args, **kwargs)
            finally:
                spent[label] = spent.get(label, 0.0) + time.process_time() - t0

        return call

    for (label, owner, name), (_, _, real) in zip(stages, saved):
        setattr(owner, name, timed(label, real))
    whole = []
    try:
        for _ in range(runs):
            spent.clear()
            t0 = time.process_time()
            fn()
            whole.append((time.process_time() - t0, dict(spent)))
    finally:
        for owner, name, real in saved:
            setattr(owner, name, real)
    whole.sort(key=lambda run: run[0])
    total, parts = whole[len(whole) // 2]
    return total, [(label, parts.get(label, 0.0)) for label, _, _ in stages]


def _profile_lines(report: Report, what: str, total: float, parts: list[tuple[str, float]], nsym: int) -> None:
    report.line(f"  where {what} goes (CPU, timed call by call)", f"{total * 1e3:.0f} ms in all")
    top = 0.0
    for label, seconds in parts:
        if not label.startswith("  "):
            top += seconds
        report.line(
            f"    {label}", f"{seconds * 1e3:.1f} ms ({seconds / total:.0%}), {seconds / nsym * 1e9:.0f} ns/symbol"
        )
    rest = total - top
    report.line("    the rest (Python around the stages)", f"{rest * 1e3:.1f} ms ({rest / total:.0%})")


def _in_process(table: FapTable, record: Recorded, runs: int) -> dict[str, Timing]:
    """The coder alone, encode_stream and decode, on the core in use."""
    t_cenc, t_cdec = _coder(record, runs)
    t_enc, result = measure(lambda: encode_stream(table), runs)
    t_dec, _ = measure(lambda: decode(result.data), runs)
    return {"coder_encode": t_cenc, "coder_decode": t_cdec, "encode": t_enc, "decode": t_dec}


def run(report: Report, dense: FapTable, runs: int) -> dict[str, Any]:
    """The FAP-core section: both cores, their ratio, and the whole-process decode against the C++ figure."""
    report.section(f"FAP core: compiled (C) against pure Python (issue 21; CPU s, median of {runs})")
    out: dict[str, Any] = {"compiled_available": core.compiled_available(), "calibration_s": [calibration_s()]}
    if not core.compiled_available():
        report.line("compiled core", "not built (no C compiler at install time): nothing to compare")
        return out
    with core.using("pure"):
        record = _record_segments(dense)
    nsym = sum(len(s) for _, s in record)
    dense_s = dense.num_frames / FPS
    progress("FAP core: the coder alone, encode and decode in process, both cores")
    figures: dict[str, dict[str, Timing]] = {}
    for kind in ("compiled", "pure"):
        with core.using(kind):
            figures[kind] = _in_process(dense, record, runs)
    labels = {
        "coder_encode": "arithmetic coder alone, encode (every segment, one call each)",
        "coder_decode": "arithmetic coder alone, decode",
        "encode": "FAP encode in process, 66 FAPs (encode_stream)",
        "decode": "FAP decode in process, 66 FAPs (decode)",
    }
    for key, label in labels.items():
        c, p = figures["compiled"][key], figures["pure"][key]
        rate_c, rate_p = nsym / c.median, nsym / p.median
        report.line(
            label,
            f"C {rate_c / 1e6:.2f} M sym/s ({fmt_time(c, dense_s)}); Python {rate_p / 1e6:.2f} M sym/s; "
            f"x{p.median / c.median:.1f}",
            ">= 20 M sym/s (C)",
            rate_c >= 20e6,
        )
        out[key] = {
            "symbols": nsym,
            "compiled": {**c.as_json(dense_s), "symbols_per_s": round(rate_c)},
            "pure": {**p.as_json(dense_s), "symbols_per_s": round(rate_p)},
            "ratio": round(p.median / c.median, 2),
        }
    with core.using("compiled"):
        data = encode_stream(dense).data
        alone, p_symbols = _p_runs_alone(data, runs)
        report.line(
            "  of the decode: the compiled P-plane runs alone (decode_p_run, C)",
            f"{p_symbols / alone / 1e6:.1f} M sym/s ({p_symbols:,} symbols in {alone:.3f} s)",
            ">= 20 M sym/s",
            p_symbols / alone >= 20e6,
        )
        out["p_runs_alone"] = {"cpu_s": round(alone, 4), "symbols": p_symbols}
        # The misses explained: the stages of each, and the floor (the coder alone, which needs no Python)
        floor = figures["compiled"]["coder_decode"].median / nsym
        report.line(
            "  the floor: the C decoder alone (coder alone, decode: one call a segment), per symbol",
            f"{floor * 1e9:.0f} ns; 20 M sym/s needs 50 ns for all the work",
            "<= 50 ns",
            floor <= 50e-9,
        )
        profile: dict[str, Any] = {}
        for what, fn, stages in (
            ("the decode", lambda: decode(data), DECODE_STAGES),
            ("the encode", lambda: encode_stream(dense), ENCODE_STAGES),
        ):
            total, parts = _stages(fn, stages, runs)
            _profile_lines(report, what, total, parts, nsym)
            profile[what.split()[-1]] = {"total_s": round(total, 4), **{k.strip(): round(v, 4) for k, v in parts}}
        out["profile"] = profile
    progress("FAP core: whole-process decode (3 runs each core, 300 s and 20-minute streams)")
    whole: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        long_table = dense_table(LONG_SECONDS, seed=1)
        streams = {}
        for name, table in (("7500_frames", dense), ("20_minutes", long_table)):
            path = Path(tmp) / f"{name}.fba"
            path.write_bytes(encode_stream(table).data)
            streams[name] = (path, table.num_frames)
        startup = _startup(3)
        cxx_rate = CXX_FRAMES / CXX_SECONDS
        for name, (path, frames) in streams.items():
            wc = _whole_process(path, False, 3)
            wp = _whole_process(path, True, 3)
            cxx = frames / cxx_rate  # the C++ figure at its frames per second
            report.line(
                f"whole-process `mpeg4fa decode` to .fap, {frames:,} frames (CPU; wall), median of 3",
                f"C {wc.median:.2f} s ({statistics.median(wc.wall):.2f} s); Python {wp.median:.2f} s "
                f"({statistics.median(wp.wall):.2f} s); x{wp.median / wc.median:.1f}; C++ {cxx:.2f} s",
                "< the C++ decoder",
                wc.median < cxx,
            )
            whole[name] = {
                "frames": frames,
                "compiled": wc.as_json(),
                "pure": wp.as_json(),
                "cxx_s_at_its_rate": round(cxx, 3),
            }
        report.line(
            "  start-up alone (`mpeg4fa --version`: interpreter, numpy, the CLI; CPU; wall)",
            f"{startup.median:.2f} s ({statistics.median(startup.wall):.2f} s)",
        )
        whole["startup"] = startup.as_json()
    out["calibration_s"].append(calibration_s())
    report.line(
        "  calibration loop (no mpeg4fa code) before / after this section",
        " / ".join(f"{c:.3f} s" for c in out["calibration_s"]) + against_reference(out["calibration_s"]),
    )
    out["whole_process"] = whole
    return out
