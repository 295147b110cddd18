"""The forked child's part of the fork servers (``tests/cli_run.py``, ``tests/robustness/forked_cli.py``):
one command line run as ``python -m mpeg4fa`` runs it, its exit status as that process's would be."""

from __future__ import annotations

import runpy
import sys
import traceback

__all__ = ["run_as_main"]


def run_as_main(argv: list[str]) -> int:
    """Run ``mpeg4fa/__main__.py`` with ``argv`` (``runpy``, as ``python -m`` does); returns the exit status
    (SystemExit's code, 1 and a traceback on stderr for anything else), both streams flushed."""
    sys.argv = ["mpeg4fa", *argv]
    code = 0
    try:
        runpy.run_module("mpeg4fa", run_name="__main__", alter_sys=True)
    except SystemExit as e:
        code = 0 if e.code is None else e.code if isinstance(e.code, int) else 1
    except BaseException:  # noqa: BLE001 - as python -m: a traceback and exit status 1, whatever escapes
        traceback.print_exc()
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    return code
