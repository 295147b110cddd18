#!/usr/bin/env python3
"""Before/after of the optimisations: converter and FAP coder speed of other revisions on the bench corpus.

    .venv/bin/python tools/bench_compare.py [REV ...] [--runs 3]     # default: 4860596 HEAD

Each revision's ``src/`` is exported with ``git archive`` into a temporary folder (the work tree is not
touched) and timed in its own process, pinned to one CPU, on the same inputs: the corpus timelines that
this tree's espeak-ng synthesis gives (written once as timeline JSON), and the seeded 66-FAP table.
Median CPU seconds of ``--runs`` runs; the real-time factor is media duration / time.  The stream sizes
are printed too: an optimisation that changed them would not be one.  4860596 is the last commit before
the work of the benchmark issue.
"""

from __future__ import annotations

import argparse
import json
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
sys.path[:0] = [os.path.join(tree, "src"), os.path.join(sys.argv[4], "bench", "corpus")]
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
    """The revision's src/ folder, unpacked under ``into``."""
    blob = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", rev, "src"], check=True,
                          capture_output=True).stdout
    with tarfile.open(fileobj=BytesIO(blob)) as tar:
        if hasattr(tarfile, "data_filter"):  # Python >= 3.10.12: refuse odd members
            tar.extractall(into, filter="data")
        else:
            tar.extractall(into)
    return into


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("revs", nargs="*", default=["4860596", "HEAD"])
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    sys.path[:0] = [str(ROOT / "src"), str(ROOT / "tools")]
    from bench import load_corpus  # noqa: PLC0415  (the corpus as make bench reads it)

    from mpeg4fa.speech import synthesize
    from mpeg4fa.timing import timeline_to_json

    with tempfile.TemporaryDirectory() as tmp:
        timelines = Path(tmp) / "timelines"
        timelines.mkdir()
        for item in load_corpus():
            timeline = synthesize(item.script, voice=item.voice, workers=1).timeline
            (timelines / f"{item.name}.json").write_text(timeline_to_json(timeline), encoding="utf-8")
        rows = {}
        for rev in args.revs:
            tree = export(rev, Path(tmp) / rev.replace("/", "_"))
            done = subprocess.run([sys.executable, "-c", CHILD, str(tree), str(timelines), str(args.runs), str(ROOT)],
                                  capture_output=True, text=True, check=False)
            if done.returncode:
                print(f"{rev}: failed\n{done.stderr}", file=sys.stderr)
                return 1
            rows[rev] = json.loads(done.stdout)
    keys = ["converter", "fap_encode_typical", "fap_decode_typical", "fap_encode_66", "fap_decode_66"]
    print(f"{'real-time factor':<22}" + "".join(f"{rev:>12}" for rev in rows))
    for key in keys:
        print(f"{key:<22}" + "".join(f"{r[key]:>11,.0f}x" for r in rows.values()))
    for key in ("bytes_typical", "bytes_66"):
        print(f"{key:<22}" + "".join(f"{r[key]:>12,}" for r in rows.values()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
