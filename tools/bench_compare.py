#!/usr/bin/env python3
"""Before/after of the optimisations: converter and FAP coder speed of other revisions on the bench corpus.

    .venv/bin/python tools/bench_compare.py [REV ...] [--runs 3]     # default: 4860596 HEAD

Each revision's package (``mpeg4fa/``, or ``src/`` before the move to the top level) is exported with ``git archive`` into a temporary folder (the work tree is not
touched) and timed in fresh processes, pinned to one CPU, on the same inputs: the corpus timelines that
this tree's espeak-ng synthesis gives (written once as timeline JSON), and the seeded 66-FAP table.  The
revisions take turns, one run each per round, so that a busy spell of a shared machine touches them alike;
the median CPU time of ``--runs`` rounds gives the real-time factor (media duration / time).  A fresh
process with a small heap runs faster than ``make bench``'s long one, so compare these figures with each
other, not with the benchmark's.  The stream sizes are printed too: an optimisation that changed them would
not be one.  4860596 is the last commit before the work of the benchmark issue.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tarfile
import tempfile
from io import BytesIO
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import glob, json, os, statistics, sys, time
tree, timelines, runs = sys.argv[1], sys.argv[2], int(sys.argv[3])
sys.path[:0] = [os.path.join(tree, "src"), tree, os.path.join(sys.argv[4], "bench", "corpus")]
import mpeg4fa
if not os.path.realpath(mpeg4fa.__file__).startswith(os.path.realpath(tree)):
    raise SystemExit(f"imported {mpeg4fa.__file__}, not the revision in {tree}")
from mpeg4fa.codecs.fba import EncoderOptions, decode, encode_stream
from mpeg4fa.converter import convert
from mpeg4fa.script import parse_script
from mpeg4fa.timing import read_timeline
from fap_tables import dense_table
os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
items = []
for path in sorted(glob.glob(os.path.join(sys.argv[4], "bench", "corpus", "*.txt"))):
    name = os.path.basename(path)[:-4]
    with open(path, encoding="utf-8") as f:
        items.append((parse_script(f.read(), path), read_timeline(os.path.join(timelines, name + ".json"))))
def median(fn):
    fn()  # warm-up (caches, first-call costs), not timed
    times = []
    for _ in range(runs):
        t0 = time.process_time()
        out = fn()
        times.append(time.process_time() - t0)
    return statistics.median(times), out
speech = sum(tl.duration_ms for _, tl in items) / 1000
t_conv, tables = median(lambda: [convert(s, tl).table for s, tl in items])
video = sum(t.num_frames for t in tables) / 25
t_enc, streams = median(lambda: [encode_stream(t, EncoderOptions()) for t in tables])
t_dec, _ = median(lambda: [decode(r.data) for r in streams])
dense = dense_table(300, seed=1)
t_denc, dense_stream = median(lambda: encode_stream(dense, EncoderOptions()))
t_ddec, _ = median(lambda: decode(dense_stream.data))
print(json.dumps({"converter": speech / t_conv, "fap_encode_typical": video / t_enc, "fap_decode_typical": video / t_dec,
                  "fap_encode_66": 300 / t_denc, "fap_decode_66": 300 / t_ddec,
                  "bytes_typical": sum(len(r.data) for r in streams), "bytes_66": len(dense_stream.data)}))
"""


def export(rev: str, into: Path) -> Path:
    """The revision's package, unpacked under ``into``: ``mpeg4fa/`` at the top, or ``src/`` before the move."""
    listed = subprocess.run(
        ["git", "-C", str(ROOT), "ls-tree", "--name-only", rev], check=True, capture_output=True, text=True
    ).stdout.split()
    folder = "mpeg4fa" if "mpeg4fa" in listed else "src"
    blob = subprocess.run(
        ["git", "-C", str(ROOT), "archive", "--format=tar", rev, folder], check=True, capture_output=True
    ).stdout
    with tarfile.open(fileobj=BytesIO(blob)) as tar:
        if hasattr(tarfile, "data_filter"):  # Python >= 3.10.12: refuse odd members
            tar.extractall(into, filter="data")
        else:
            tar.extractall(into)
    return into


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("revs", nargs="*", default=["4860596", "HEAD"])
    parser.add_argument("--runs", type=int, default=3, help="rounds (each revision once per round)")
    parser.add_argument("--json", type=Path, help="write every run and the medians here")
    args = parser.parse_args()
    sys.path[:0] = [str(ROOT)]
    from mpeg4fa.speech import synthesize
    from mpeg4fa.timing import timeline_to_json
    from tools.bench.corpus import load_corpus

    with tempfile.TemporaryDirectory() as tmp:
        timelines = Path(tmp) / "timelines"
        timelines.mkdir()
        for item in load_corpus():
            timeline = synthesize(item.script, voice=item.voice, workers=1).timeline
            (timelines / f"{item.name}.json").write_text(timeline_to_json(timeline), encoding="utf-8")
        trees = {rev: export(rev, Path(tmp) / rev.replace("/", "_")) for rev in args.revs}
        runs: dict[str, list[dict[str, float]]] = {rev: [] for rev in args.revs}
        for _ in range(args.runs):
            for rev, tree in trees.items():
                done = subprocess.run(
                    [sys.executable, "-c", CHILD, str(tree), str(timelines), "1", str(ROOT)],
                    capture_output=True,
                    text=True,
                    check=False,
                )
                if done.returncode:
                    print(f"{rev}: failed\n{done.stderr}", file=sys.stderr)
                    return 1
                runs[rev].append(json.loads(done.stdout))
    rows = {rev: {key: statistics.median(r[key] for r in rs) for key in rs[0]} for rev, rs in runs.items()}
    keys = ["converter", "fap_encode_typical", "fap_decode_typical", "fap_encode_66", "fap_decode_66"]
    print(f"{'real-time factor':<22}" + "".join(f"{rev:>12}" for rev in rows))
    for key in keys:
        print(f"{key:<22}" + "".join(f"{r[key]:>11,.0f}x" for r in rows.values()))
    for key in ("bytes_typical", "bytes_66"):
        print(f"{key:<22}" + "".join(f"{int(r[key]):>12,}" for r in rows.values()))
    if args.json:
        args.json.write_text(json.dumps({"runs": runs, "medians": rows}, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
