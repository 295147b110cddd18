"""What a process pays before its command runs: ``import mpeg4fa`` imports neither numpy nor the tables (the
re-exports are resolved on first use), and the command line starts numpy with one BLAS thread without
changing the environment its children see (``mpeg4fa/__main__.py``)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import mpeg4fa
import mpeg4fa.face
import mpeg4fa.table.fap_table

ROOT = Path(__file__).resolve().parents[1]


def _python(code: str, env: dict[str, str] | None = None) -> str:
    run = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False, env=env, cwd=ROOT
    )
    assert run.returncode == 0, run.stderr
    return run.stdout


def test_import_mpeg4fa_imports_no_numpy() -> None:
    out = _python("import sys, mpeg4fa; print(sorted(m for m in sys.modules if m.split('.')[0] == 'numpy'))")
    assert out == "[]\n"


def test_every_re_export_is_the_object_of_its_module() -> None:
    for name in mpeg4fa.__all__:
        value = getattr(mpeg4fa, name)
        home = next(
            (m for m in (mpeg4fa.face, mpeg4fa.table.fap_table, mpeg4fa.errors) if name in vars(m)),
            mpeg4fa,
        )
        assert value is vars(home)[name], name
    assert set(mpeg4fa.__all__) <= set(dir(mpeg4fa))
    with pytest.raises(AttributeError, match="no attribute 'FapTabel'"):
        _ = mpeg4fa.FapTabel  # type: ignore[attr-defined]
    # a fresh interpreter: the star import resolves every lazy name
    assert _python("from mpeg4fa import *; print(FapTable.__name__, len(FAPS))") == "FapTable 68\n"


# The command line run as `python -m mpeg4fa` does, then: the threads of the process, and the variable.
_AFTER_A_COMMAND = """
import os, runpy, sys
sys.argv = ["mpeg4fa", "tables", "faps", "--json"]
sys.stdout = open(os.devnull, "w")
try:
    runpy.run_module("mpeg4fa", run_name="__main__", alter_sys=True)
except SystemExit as e:
    assert e.code == 0, e.code
sys.stdout = sys.__stdout__
import numpy
print(len(os.listdir("/proc/self/task")), os.environ.get("OPENBLAS_NUM_THREADS"))
"""


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="counts threads in /proc")
@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="OpenBLAS starts no thread pool on one CPU")
def test_the_command_line_starts_no_blas_threads_and_leaves_the_environment() -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    assert _python(_AFTER_A_COMMAND, env) == "1 None\n"
    # what the user set is kept (and OpenBLAS then starts its pool: the check above can fail)
    assert _python(_AFTER_A_COMMAND, {**env, "OPENBLAS_NUM_THREADS": "2"}) == "2 2\n"


# A command run in the process, then the modules it loaded that a FAP-stream decode has no use for.
_MODULES_OF_A_DECODE = """
import os, runpy, sys
sys.argv = ["mpeg4fa", "decode", sys.argv[1], "-o", sys.argv[2], "-q"]
try:
    runpy.run_module("mpeg4fa", run_name="__main__", alter_sys=True)
except SystemExit as e:
    assert e.code == 0, e.code
heavy = ("mpeg4fa.converter", "mpeg4fa.speech.engine", "mpeg4fa.script.parser", "mpeg4fa.interop.importers",
         "mpeg4fa.systems.mp4", "mpeg4fa.systems.flexmux", "mpeg4fa.vtts", "construct", "bitstring")
print(sorted(m for m in sys.modules if m in heavy))
"""


def test_decoding_a_fap_stream_loads_neither_the_converter_nor_speech_nor_containers(tmp_path: Path) -> None:
    """``mpeg4fa decode x.fba``: the script parser, converter, speech engine, importers and container modules
    are imported by the commands and options that use them (their package names are resolved on first use,
    mpeg4fa/_lazy.py); they were a third of this command's start-up.  bitstring is imported by the reference
    bit readers and writers only (30 ms)."""
    stream = next((ROOT / "conformance" / "vectors").glob("*.fba"))
    out = tmp_path / "out.fap"
    run = subprocess.run(
        [sys.executable, "-c", _MODULES_OF_A_DECODE, str(stream), str(out)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
        cwd=ROOT,
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout == "[]\n"
    assert out.read_text().startswith("2.1")  # a .fap was written


_MODULES_OF_VERSION = """
import runpy, sys
sys.argv = ["mpeg4fa", "--version"]
try:
    runpy.run_module("mpeg4fa", run_name="__main__", alter_sys=True)
except SystemExit as e:
    assert e.code == 0, e.code
print(sorted(m for m in sys.modules if m.startswith("mpeg4fa.cli.cmd_")))
"""


def test_version_imports_no_command() -> None:
    """``mpeg4fa --version`` exits while its line is parsed: it imports no command's module (it imported them
    all, and took longer than a decode; ``make bench`` times start-up with it)."""
    out = _python(_MODULES_OF_VERSION)
    assert out.splitlines()[-1] == "[]"
    assert out.startswith("mpeg4fa ")
