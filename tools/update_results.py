"""Recompute the expected results of conformance suites from this decoder, saying every change.

The one way expected MD5s change (tests never rewrite them):

    python tools/update_results.py                      # every suite in conformance/suites
    python tools/update_results.py conformance/suites/mpeg4fa-fap.json

It prints each vector whose input MD5 or result changed, and writes the suite back.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mpeg4fa.conformance import load_suite, save_suite
from mpeg4fa.conformance.suite import update_suite


def main(argv: list[str]) -> int:
    paths = [Path(p) for p in argv] or sorted((ROOT / "conformance" / "suites").glob("*.json"))
    for path in paths:
        suite = load_suite(path)
        log: list[str] = []
        save_suite(update_suite(suite, log=log))
        for line in log:
            print(f"UPDATED {path.name}: {line}")
        print(f"{path.name}: {len(log)} vector(s) changed")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
