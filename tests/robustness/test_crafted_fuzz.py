"""``tools/fuzz.py --mode crafted``: the mode runs, finds nothing on a reader that is fixed, and does find
planted defects: a reader that allocates what a number in its input declares (a "memory" finding under
the per-input address space limit) and one that recurses once per bracket (RecursionError).

The planted readers exist only in a child process (they are registered there, so the forked inputs see
them); the findings go to a temporary corpus.  Counts, not times, are asserted.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

_RUN = textwrap.dedent(
    """
    import importlib.util, json, re, sys
    from pathlib import Path

    sys.path.insert(0, sys.argv[1])
    spec = importlib.util.spec_from_file_location("mpeg4fa_fuzz_tool", Path(sys.argv[1]) / "tools" / "fuzz.py")
    fuzz = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = fuzz
    spec.loader.exec_module(fuzz)
    from mpeg4fa.errors import InputError
    from tests.robustness.readers import READERS, Reader

    def declared_size(data):  # planted: believes the size it is given
        m = re.search(rb"size (\\d{1,400})", data)
        if m is None or len(m.group(1)) > 18:
            raise InputError("expected 'size N'", source="<planted>", line=1, column=1)
        return bytearray(int(m.group(1)))

    def nested(data):  # planted: one Python frame per bracket
        def walk(k):
            while k < len(data):
                c = data[k : k + 1]
                k += 1
                if c == b"[":
                    k = walk(k)
                elif c == b"]":
                    return k
            return k
        if not data.startswith(b"["):
            raise InputError("expected '['", source="<planted>", line=1, column=1)
        return walk(0)

    READERS["planted_size"] = Reader("planted_size", declared_size, lambda: [b"size 12\\n"], "text")
    READERS["planted_nesting"] = Reader("planted_nesting", nested, lambda: [b"[1, [2, 3], []]\\n"], "text")
    report = fuzz.fuzz(
        ["planted_size", "planted_nesting", "timeline"],
        count=int(sys.argv[3]),
        seed=5,
        corpus=Path(sys.argv[2]),
        mode="crafted",
        timeout=3.0,
        memory=128 << 20,
    )
    print(json.dumps({
        "counts": {n: vars(c) for n, c in report.counts.items()},
        "findings": [[f.reader, f.kind, f.signature] for f in report.findings],
    }))
    """
)


def test_crafted_mode_finds_planted_defects_and_nothing_on_a_fixed_reader(tmp_path: Path) -> None:
    run = subprocess.run(
        [sys.executable, "-c", _RUN, str(ROOT), str(tmp_path), "120"],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
        env={**os.environ, "OPENBLAS_NUM_THREADS": "1"},
    )
    assert run.returncode == 0, run.stderr[-3000:]
    result = json.loads(run.stdout.strip().splitlines()[-1])
    counts, findings = result["counts"], result["findings"]
    assert sum(c["inputs"] for c in counts.values()) == 120
    for name, c in counts.items():
        assert c["inputs"] > 0, name
        assert c["ok"] + c["rejected"] + c["failures"] + c["hangs"] + c["memory"] == c["inputs"], (name, c)
    by_reader = {reader: [(kind, sig) for r, kind, sig in findings if r == reader] for reader in counts}
    assert not by_reader["timeline"], by_reader["timeline"]
    assert counts["timeline"]["failures"] == counts["timeline"]["hangs"] == counts["timeline"]["memory"] == 0
    assert counts["planted_size"]["memory"] > 0, counts["planted_size"]
    assert any(kind == "memory" and "MemoryError" in sig for kind, sig in by_reader["planted_size"]), by_reader[
        "planted_size"
    ]
    assert any("RecursionError" in sig for _, sig in by_reader["planted_nesting"]), by_reader["planted_nesting"]
    saved = sorted(p.parent.name for p in tmp_path.glob("*/*.bin"))
    assert set(saved) == {"planted_size", "planted_nesting"}, saved
    for path in tmp_path.glob("*/*.bin"):
        note = path.with_suffix(".txt").read_text()
        assert note.startswith(f"reader: {path.parent.name}\nfinding: "), note[:200]
        assert len(path.read_bytes()) <= 100_000


def test_command_line_crafted_mode(tmp_path: Path) -> None:
    run = subprocess.run(
        [
            sys.executable,
            str(ROOT / "tools" / "fuzz.py"),
            "--mode",
            "crafted",
            "--count",
            "20",
            "--reader",
            "import_marytts",
            "--corpus",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=tmp_path,
        check=False,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    assert "no findings" in run.stdout
    rows = {line.split()[0]: line.split() for line in run.stdout.splitlines() if line.strip()}
    assert "memory" in rows["reader"]
    assert int(rows["total"][1]) == 20 and int(rows["total"][-1]) == 0  # inputs, memory findings
    assert not list(tmp_path.iterdir())
