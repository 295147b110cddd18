"""The ``mpeg4fa`` command line run as a user runs it: a process of its own, its exit status and both streams.

Starting ``python -m mpeg4fa`` costs about a second (the interpreter, numpy, the package), most of a short
command's time. So one server process per test process imports mpeg4fa once and forks a child per command
line; the child changes to the folder asked for, takes the given stdin, stdout and stderr, and runs
``mpeg4fa/__main__.py`` as ``python -m`` does (``runpy``), exiting with the command's status. A command line
is still a process of its own with real file descriptors, exit status and signals (``tests/robustness/
forked_cli.py`` does the same for batches of command lines). Tests of the interpreter's start itself (the
wheel, Ctrl-C timing) start real subprocesses.
"""

from __future__ import annotations

import atexit
import json
import os
import subprocess
import sys
import tempfile
import textwrap
import threading
from pathlib import Path

__all__ = ["ROOT", "run_mpeg4fa", "run_mpeg4fa_text", "server_pids"]

ROOT = Path(__file__).resolve().parents[1]

_SERVER = textwrap.dedent(
    """
    import json, os, signal, sys, time
    from tests.cli_child import run_as_main
    import mpeg4fa.cli.commands  # once; every command line runs in a forked child
    mpeg4fa.cli.commands.load_all()  # every command's modules (main() imports only its command's)
    try:  # the plot and render extras, as slow to import as mpeg4fa itself
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot, PIL.Image
    except ImportError:
        pass

    for line in sys.stdin:
        job = json.loads(line)
        pid = os.fork()
        if pid == 0:
            os.chdir(job["cwd"])
            for fd, (path, mode) in enumerate([(job["stdin"], os.O_RDONLY),
                                               (job["stdout"], os.O_WRONLY | os.O_TRUNC),
                                               (job["stderr"], os.O_WRONLY | os.O_TRUNC)]):
                os.dup2(os.open(path, mode), fd)
            sys.stdin = open(0, "r", closefd=False)
            sys.stdout = open(1, "w", closefd=False)
            sys.stderr = open(2, "w", closefd=False)
            os.setpgid(0, 0)  # its own process group: a timeout kills what it started too
            os._exit(run_as_main(job["argv"]))
        deadline = time.monotonic() + job["timeout"]
        status = None
        while status is None:
            done, raw = os.waitpid(pid, os.WNOHANG)
            if done:
                status = os.waitstatus_to_exitcode(raw)
            elif time.monotonic() > deadline:
                os.killpg(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                status = "timeout"
            else:
                time.sleep(0.005)
        print(json.dumps({"exit": status}), flush=True)
    """
)


class _Server:
    """The fork server of this test process (started on first use, stopped at exit)."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.proc: subprocess.Popen[str] | None = None

    def start(self) -> subprocess.Popen[str]:
        if self.proc is None or self.proc.poll() is not None:
            self.proc = subprocess.Popen(
                [sys.executable, "-c", _SERVER],
                cwd=ROOT,
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                text=True,
            )
            atexit.register(self.stop)
        return self.proc

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            assert self.proc.stdin is not None
            self.proc.stdin.close()
            self.proc.wait(timeout=30)

    def run(self, argv: list[str], cwd: Path, stdin: bytes | None, timeout: float) -> tuple[int, bytes, bytes]:
        with self.lock, tempfile.TemporaryDirectory(prefix="mpeg4fa-cli-") as folder:
            files = {name: Path(folder) / name for name in ("stdin", "stdout", "stderr")}
            files["stdin"].write_bytes(stdin or b"")
            files["stdout"].touch()
            files["stderr"].touch()
            proc = self.start()
            assert proc.stdin is not None and proc.stdout is not None
            job = {"argv": argv, "cwd": str(cwd), "timeout": timeout, **{k: str(v) for k, v in files.items()}}
            proc.stdin.write(json.dumps(job) + "\n")
            proc.stdin.flush()
            reply = json.loads(proc.stdout.readline())
            if reply["exit"] == "timeout":
                raise subprocess.TimeoutExpired(["mpeg4fa", *argv], timeout)
            return int(reply["exit"]), files["stdout"].read_bytes(), files["stderr"].read_bytes()


_server = _Server()


def server_pids() -> set[int]:
    """The fork server's process id while it runs (a child of this process that tests of process hygiene,
    such as the speech engine's leftover check, must not count as theirs)."""
    proc = _server.proc
    return {proc.pid} if proc is not None and proc.poll() is None else set()


def run_mpeg4fa(
    *args: str | Path, cwd: Path = ROOT, stdin: bytes | None = None, timeout: float = 300
) -> subprocess.CompletedProcess[bytes]:
    """``python -m mpeg4fa ARGS`` in ``cwd`` (a forked process, see the module docstring); never raises for
    an exit status."""
    argv = [os.fspath(a) for a in args]
    code, out, err = _server.run(argv, cwd, stdin, timeout)
    return subprocess.CompletedProcess(["mpeg4fa", *argv], code, out, err)


def run_mpeg4fa_text(*args: str | Path, cwd: Path = ROOT, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    """:func:`run_mpeg4fa` with stdout and stderr decoded (UTF-8)."""
    run = run_mpeg4fa(*args, cwd=cwd, timeout=timeout)
    return subprocess.CompletedProcess(run.args, run.returncode, run.stdout.decode(), run.stderr.decode())
