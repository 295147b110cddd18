#!/usr/bin/env python3
"""``make bench``: how fast and how compact mpeg4fa is, measured on the committed benchmark corpus.

    .venv/bin/python -m tools.bench [--runs 5] [--quick] [--json bench/results.json] [--no-json]

The corpus (bench/corpus/): nine scripts of prose in English, German and French (about 11.5 minutes of
speech, a bookmark group every 7 to 11 words: expressions and low-level FAPs, see mark.py), and the
FAP-table corpus of fap_tables.py (all 66 low-level FAPs moving, generated from a seed).

Everything runs on one core (this process and its speech workers are pinned to the first CPU it may use;
espeak-ng gets one worker).  Times are CPU seconds of this process plus its finished child processes,
which a busy shared machine disturbs less than wall time (though a neighbour on the same physical core
still slows it: the same code ran up to 45 % slower at busy times here, which the calibration loop shows);
the median of ``--runs`` runs is shown with the min and max (JSON also has the wall times).  The real-time factor (RTF) is media duration / time.
Memory is measured in child processes (peak RSS, and the peak of Python allocations by tracemalloc).

The table prints target against measured with PASS / MISS; bench/results.json receives every number
(untracked; bench/reference.json is the run the README quotes, copied from it).

One module per measure: speed (and espeak for espeak-ng's own work), fapcore (the compiled FAP core against
the pure-Python one), bitrate, compressors (against xz and
gzip), coder (the arithmetic coder's account), latency, scaling; corpus, measuring and report serve them.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from . import bitrate, coder, compressors, fapcore, latency, scaling, speed
from .corpus import FPS, RESULTS, ROOT, load_corpus
from .espeak import child_espeak
from .measuring import calibration_s, machine, pin_one_core
from .report import Report, against_reference, progress


def main() -> int:
    parser = argparse.ArgumentParser(
        prog="python -m tools.bench", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--runs", type=int, default=5, help="runs per measurement (median, min, max)")
    parser.add_argument("--quick", action="store_true", help="one run, no 10x scaling case (development)")
    parser.add_argument("--json", type=Path, default=RESULTS, help="where to write the results")
    parser.add_argument("--no-json", action="store_true", help="print only")
    parser.add_argument("--child", nargs="+", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        kind = args.child[0]
        if kind == "scale":
            print(json.dumps(scaling.child_scale(int(args.child[1]), Path(args.child[2]))))
        elif kind == "espeak":
            print(json.dumps(child_espeak(Path(args.child[1]), args.child[2] == "ipa")))
        else:
            print(json.dumps(scaling.child_stream(Path(args.child[1]), args.child[2] == "trace")))
        return 0
    runs = 1 if args.quick else max(args.runs, 1)
    cpu = pin_one_core()
    report = Report()
    data = report.data
    started = time.perf_counter()
    data["machine"] = {
        **machine(),
        "pinned_cpu": cpu,
        "timer": "CPU seconds of the process and its reaped children",
        "runs": runs,
        "calibration_s": [round(calibration_s(), 4)],
    }
    items = load_corpus()
    progress(f"corpus: {len(items)} scripts; speech synthesis x{runs}")

    measured, described, made = speed.run(report, items, runs)
    data["corpus"] = described
    data["speed"] = measured
    data["fap_core"] = fapcore.run(report, made.dense, runs)

    progress("compression")
    data["machine"]["calibration_s"].append(round(calibration_s(), 4))
    fap_stream = bitrate.fap_stream(report, made.tables, made.dense)
    # The coder's own account first: the floors of the comparison with xz need its flush and syntax bits.
    accounts = coder.account(made.tables, made.dense)
    versus = compressors.versus(report, made.tables, made.dense, accounts)
    arithmetic_coder = coder.report_coder(report, accounts)
    vtts = bitrate.vtts(report, items, made.timelines, made.ttsi, made.encoded, made.fap_streams, made.speech_s)
    data["compression"] = {
        "fap_stream": fap_stream,
        "versus_general_purpose": versus,
        "arithmetic_coder": arithmetic_coder,
        "vtts": vtts,
    }

    progress("streaming latency")
    data["machine"]["calibration_s"].append(round(calibration_s(), 4))
    data["latency_ms"] = latency.run(report, made.fxs)

    data["scaling"] = scaling.run(report, items, made.timelines, runs, args.quick)

    speech_s, dense = made.speech_s, made.dense
    languages, words, bookmarks = described["voices"], described["words"], described["bookmarks"]
    frames = sum(t.num_frames for t in made.tables)
    data["machine"]["calibration_s"].append(round(calibration_s(), 4))
    elapsed = time.perf_counter() - started
    data["elapsed_s"] = round(elapsed, 1)
    m = data["machine"]
    print(
        f"mpeg4fa benchmark: {m['cpu_model']} ({m['nproc']} CPUs, pinned to CPU {cpu}), Python {m['python']}, "
        f"numpy {m['numpy']}, espeak-ng {m['espeak_ng']}"
    )
    print(
        f"calibration loop (no mpeg4fa code): {' / '.join(f'{c:.3f}' for c in m['calibration_s'])} s at the "
        f"start, before the compression and the latency parts, and at the end" + against_reference(m["calibration_s"])
    )
    print(
        f"corpus: {len(items)} scripts ({', '.join(languages)}), {speech_s:.1f} s of speech, {words} words, "
        f"{bookmarks} bookmarks (one every {speech_s / bookmarks:.1f} s), {frames} frames at {FPS} fps; "
        f"FAP tables: 66 FAPs x {dense.num_frames} frames (seed 1; and within +-1860, seed 2)"
    )
    print(report.render())
    verdicts = [(what, verdict) for what, _, _, verdict in report.rows if verdict in ("PASS", "MISS")]
    missed = [what.strip() for what, verdict in verdicts if verdict == "MISS"]
    print(
        f"\ntargets met: {len(verdicts) - len(missed)} of {len(verdicts)}"
        + (f"; missed: {'; '.join(missed)} (spec_notes.md, Benchmark, says why)" if missed else "")
    )
    data["targets"] = {"met": len(verdicts) - len(missed), "of": len(verdicts), "missed": missed}
    print(f"({elapsed:.0f} s)")
    data["table"] = report.rows
    if not args.no_json:
        args.json.write_text(json.dumps(data, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
        print(f"results: {args.json.relative_to(ROOT) if args.json.is_relative_to(ROOT) else args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
