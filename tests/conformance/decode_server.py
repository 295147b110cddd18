"""A decoder command for ``conform --decoder`` that costs no interpreter start per vector.

``conform --decoder`` starts the command once per vector; ``python -m mpeg4fa decode`` costs more than a
second to start (numpy, the package), so a suite of 40 vectors would spend most of a minute starting
interpreters.  Here one server process imports mpeg4fa's command line once and forks a child per request,
which runs ``mpeg4fa.cli.main`` (the command line itself, not a library call) and answers with its exit
status and stderr; the command the runner starts is a small client that imports nothing of mpeg4fa.

Modes: ``decode`` runs ``mpeg4fa decode INPUT -o OUTPUT -q`` (the FAP path when there is one, else the VTTS
path); ``both`` decodes every path the input has (``--path fap``, then ``--path vtts``) and fails, leaving no
output, when either fails for any reason but a missing stream.
"""

from __future__ import annotations

import shlex
import subprocess
import sys
import textwrap
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from tests.cli_run import ROOT

__all__ = ["decode_server"]

_SERVER = textwrap.dedent(
    """
    import contextlib, io, json, os, socket, sys
    import mpeg4fa.cli.commands
    mpeg4fa.cli.commands.load_all()
    from mpeg4fa.cli import main

    MISSING = ("has no FAP stream", "has no TTSI stream")

    def decode(source, out, *path):
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            code = main(["decode", source, "-o", out, *path, "-q"])
        return code, err.getvalue()

    def both(source, target):
        runs = [decode(source, target, "--path", "fap"), decode(source, target + ".vtts.fap", "--path", "vtts")]
        bad = [e for code, e in runs if code and not any(m in e for m in MISSING)]
        if bad or all(code for code, _ in runs):
            for name in (target, target + ".vtts.fap"):
                if os.path.exists(name):
                    os.remove(name)
            return 1, (bad or [runs[0][1]])[0]
        if runs[0][0]:
            os.replace(target + ".vtts.fap", target)
        elif os.path.exists(target + ".vtts.fap"):
            os.remove(target + ".vtts.fap")
        return 0, ""

    listener = socket.socket(socket.AF_UNIX)
    listener.bind(sys.argv[1])
    listener.listen()
    print("ready", flush=True)
    while True:
        conn, _ = listener.accept()
        job = json.loads(conn.makefile().readline())
        pid = os.fork()
        if pid == 0:
            listener.close()
            try:
                code, err = (both if job["mode"] == "both" else decode)(job["input"], job["output"])
            except BaseException as e:  # the reply must come
                code, err = 1, repr(e)
            conn.sendall(json.dumps({"exit": code, "stderr": err}).encode() + b"\\n")
            os._exit(0)
        os.waitpid(pid, 0)
        conn.close()
    """
)

_CLIENT = textwrap.dedent(
    """
    import json, socket, sys
    socket_path, mode, source, target = sys.argv[1:]
    conn = socket.socket(socket.AF_UNIX)
    conn.connect(socket_path)
    conn.sendall(json.dumps({"mode": mode, "input": source, "output": target}).encode() + b"\\n")
    reply = json.loads(conn.makefile().readline())
    sys.stderr.write(reply["stderr"])
    sys.exit(reply["exit"])
    """
)


@contextmanager
def decode_server(folder: Path) -> Iterator[dict[str, str]]:
    """Start the server in ``folder``; yields the decoder command of each mode (``{input} {output}`` in it)."""
    socket_path = folder / "decode.sock"
    client = folder / "client.py"
    client.write_text(_CLIENT)
    server = subprocess.Popen(
        [sys.executable, "-c", _SERVER, str(socket_path)], cwd=ROOT, stdout=subprocess.PIPE, text=True
    )
    try:
        assert server.stdout is not None and server.stdout.readline().strip() == "ready"
        base = f"{shlex.quote(sys.executable)} -S {shlex.quote(str(client))} {shlex.quote(str(socket_path))}"
        yield {mode: f"{base} {mode} {{input}} {{output}}" for mode in ("decode", "both")}
    finally:
        server.kill()
        server.wait(timeout=30)
