"""Running another decoder on a suite (``mpeg4fa conform --suite S --decoder 'CMD {input} {output}'``).

As fluster runs video decoders: for each vector, the command is run with ``{input}`` replaced by the
vector's input file and ``{output}`` by a file it must write, the decoded table as canonical ``.fap`` text
(compare.py; ``conformance/README.md`` says how to write a wrapper). The vector passes when the MD5 of those
bytes is the suite's expected MD5 for the path asked for (``fap`` by default).  A negative vector passes when
the command rejects it: a non-zero exit status and no (or an empty) output file. The command is split like a
shell would (``shlex``) but never run through one; it runs in a fresh temporary folder, with a timeout.
"""

from __future__ import annotations

import shlex
import subprocess
import tempfile
import time
from pathlib import Path

from ..errors import Mpeg4faError, UsageError
from ..fileio import read_input_bytes
from ..table.io import read_table_bytes
from .compare import canonical_bytes, compare_tables, md5_of
from .suite import Result, Suite, Vector, VectorOutcome

__all__ = ["DEFAULT_TIMEOUT_S", "decoder_command", "run_suite_with"]

DEFAULT_TIMEOUT_S = 120
_OUTPUT_NAME = "decoded.fap"


def decoder_command(template: str) -> list[str]:
    """The argument list of ``template``, checked: it names ``{input}`` and ``{output}``.

    Raises:
        UsageError: not splittable (an unclosed quote), empty, or without both placeholders.
    """
    try:
        words = shlex.split(template)
    except ValueError as e:
        raise UsageError(f"--decoder: {e} in {template!r}") from None
    if not words:
        raise UsageError("--decoder: an empty command")
    for name in ("{input}", "{output}"):
        if not any(name in w for w in words):
            raise UsageError(f"--decoder: the command must name {name} (e.g. 'mydec {{input}} -o {{output}}')")
    return words


def _tail(text: bytes) -> str:
    lines = text.decode("utf-8", "replace").strip().splitlines()
    return lines[-1][:300] if lines else ""


def run_vector_with(
    suite: Suite, vector: Vector, command: list[str], path: str = "fap", timeout: float = DEFAULT_TIMEOUT_S
) -> VectorOutcome:
    """One vector through the external decoder (see the module docstring)."""
    started = time.perf_counter()

    def done(result: Result, message: str = "") -> VectorOutcome:
        return VectorOutcome(vector, result, time.perf_counter() - started, message)

    want = vector.result.get(path)
    if want is None and vector.reject is None:
        return done(Result.NOT_SUPPORTED, f"the vector has no {path} path")
    source = suite.input_path(vector)
    try:
        data = read_input_bytes(source)
    except Mpeg4faError as e:
        return done(Result.ERROR, str(e).splitlines()[0])
    if md5_of(data) != vector.input_md5:
        return done(Result.FAIL, f"input MD5 {md5_of(data)} differs from the suite's {vector.input_md5}")
    with tempfile.TemporaryDirectory(prefix="mpeg4fa-conform-") as folder:
        output = Path(folder) / _OUTPUT_NAME
        argv = [w.replace("{input}", str(source)).replace("{output}", str(output)) for w in command]
        try:
            run = subprocess.run(argv, cwd=folder, capture_output=True, timeout=timeout, check=False)
        except FileNotFoundError:
            return done(Result.ERROR, f"no such program: {argv[0]}")
        except subprocess.TimeoutExpired:
            return done(Result.ERROR, f"the decoder did not finish within {timeout:g} s")
        written = output.is_file() and output.stat().st_size > 0
        if vector.reject is not None:  # rejecting: a non-zero exit status and no output
            if run.returncode != 0 and not written:
                return done(Result.PASS, f"rejected: {_tail(run.stderr)}")
            return done(Result.FAIL, f"should be rejected (exit status {run.returncode}, output written: {written})")
        if run.returncode != 0:
            return done(Result.ERROR, f"the decoder exited {run.returncode}: {_tail(run.stderr)}")
        if not output.is_file():
            return done(Result.ERROR, "the decoder wrote no {output} file")
        got = output.read_bytes()
    md5 = md5_of(got)
    if md5 == want:
        return done(Result.PASS)
    return done(Result.FAIL, f"{path} MD5 {md5} expected {want}; {_diagnosis(got, suite, vector, path)}")


def _diagnosis(got: bytes, suite: Suite, vector: Vector, path: str) -> str:
    """Why the bytes differ: not canonical text, or the first frame and field that differ from ours."""
    from .suite import decode_paths

    try:
        table = read_table_bytes(got, "fap", "the decoder's output").table
    except Mpeg4faError as e:
        return f"the output is not a .fap table: {str(e).splitlines()[0]}"
    try:
        decoded = decode_paths(read_input_bytes(suite.input_path(vector)), vector.input_file)
    except Mpeg4faError as e:
        return f"mpeg4fa cannot decode the vector either: {str(e).splitlines()[0]}"
    ours = decoded.table(path)
    if ours is None:
        return "no table of ours to compare with"
    if canonical_bytes(table) == canonical_bytes(ours):
        return "the same table, but not written as canonical .fap text (see conformance/README.md)"
    return "the tables differ: " + compare_tables(ours, table).report()


def run_suite_with(
    suite: Suite,
    command: list[str],
    pattern: str | None = None,
    path: str = "fap",
    timeout: float = DEFAULT_TIMEOUT_S,
) -> list[VectorOutcome]:
    """Every vector (whose name contains ``pattern``) through the external decoder."""
    import fnmatch

    chosen = [v for v in suite.vectors if pattern is None or fnmatch.fnmatch(v.name, f"*{pattern}*")]
    return [run_vector_with(suite, v, command, path, timeout) for v in chosen]
