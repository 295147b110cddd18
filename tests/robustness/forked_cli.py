"""Many ``mpeg4fa`` command lines, each in a process of its own, for the price of one interpreter start-up.

A command line runs as a user runs it, ``python -m mpeg4fa ...`` in its own process: one runner process
imports mpeg4fa once and forks a child per command line, which runs ``mpeg4fa/__main__.py`` (``runpy``, as
``python -m`` does) with its own stdout and stderr and exits with the command's exit status.  What a
command line gives is that status and its stderr.  Starting ``python -m mpeg4fa`` itself (the interpreter
and numpy, about a second) is what ``test_cli_options`` and ``test_cli`` still do in plain subprocesses.

``run_many(..., python=..., checkout=False)`` runs them with another interpreter and without the checkout
on ``sys.path`` (``tests/test_packaging.py``: the mpeg4fa of a fresh venv's installed wheel); the runner
loads ``tests/cli_child.py`` by its path.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

__all__ = ["ROOT", "run_many", "run_script"]

ROOT = Path(__file__).resolve().parents[2]

_RUNNER = textwrap.dedent(
    """
    import json, os, runpy, sys
    run_as_main = runpy.run_path(os.environ["MPEG4FA_CLI_CHILD"])["run_as_main"]  # tests/cli_child.py
    import mpeg4fa.cli.commands  # imported once; each command line runs in a forked child
    mpeg4fa.cli.commands.load_all()  # every command's modules (main() imports only its command's)
    argvs = json.loads(sys.argv[1])
    try:  # the plot and render extras, as slow to import as mpeg4fa itself: once, when a command line needs them
        if any(argv[:1] == ["plot"] for argv in argvs):
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot
        if any(argv[:1] == ["render"] for argv in argvs):
            import PIL.Image
    except ImportError:
        pass

    for argv in argvs:
        err = os.open("stderr.txt", os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
        pid = os.fork()
        if pid == 0:
            os.dup2(err, 2)
            out = os.open(os.devnull, os.O_WRONLY)
            os.dup2(out, 1)
            os._exit(run_as_main(argv))
        os.close(err)
        _, status = os.waitpid(pid, 0)
        with open("stderr.txt", encoding="utf-8", errors="replace") as f:
            stderr = f.read()
        print(json.dumps({"exit": os.waitstatus_to_exitcode(status), "stderr": stderr}), flush=True)
    """
)


def run_script(
    script: str,
    argvs: list[list[str]],
    cwd: Path,
    timeout: float = 600,
    python: str | Path = sys.executable,
    checkout: bool = True,
) -> list[dict[str, object]]:
    """``python -c SCRIPT JSON(argvs)`` in ``cwd``: the JSON line it prints for each command line, in order.

    ``checkout``: the checkout is the script's ``PYTHONPATH`` (its mpeg4fa and ``tests``); without it the
    script gets this process's environment less ``PYTHONPATH``, and imports the mpeg4fa ``python`` has."""
    env = {"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"}
    if not checkout:
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["MPEG4FA_CLI_CHILD"] = str(ROOT / "tests" / "cli_child.py")
    run = subprocess.run(
        [str(python), "-c", script, json.dumps(argvs)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
        env=env,
    )
    rows = [json.loads(line) for line in run.stdout.splitlines() if line.startswith("{")]
    assert len(rows) == len(argvs), (run.returncode, run.stderr[-3000:], rows[-1:])
    return rows


def run_many(
    argvs: list[list[str]], cwd: Path, python: str | Path = sys.executable, checkout: bool = True
) -> list[dict[str, object]]:
    """Each command line's ``{"exit": status, "stderr": text}``, run in ``cwd`` (which gets a ``stderr.txt``)
    one after another (``python`` and ``checkout``: see :func:`run_script`)."""
    return run_script(_RUNNER, argvs, cwd, python=python, checkout=checkout)
