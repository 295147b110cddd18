"""The worker process: a crash, a hang, a timeout or garbage is a SpeechError, never a hung caller."""

from __future__ import annotations

import marshal
import os
import signal
import subprocess
import sys
import threading
from collections.abc import Callable
from pathlib import Path

import pytest

from mpeg4fa.errors import SpeechError
from mpeg4fa.script import parse_script
from mpeg4fa.speech import engine, synthesize

LONG = parse_script(" ".join(["one two three four five six seven eight nine ten"] * 300) + ".")  # ~1 s
SHORT = parse_script("Hello <FAP 3 10 100>again, world.")


def still_works() -> None:
    result = synthesize(SHORT)
    assert result.samples > 0 and result.timeline.bookmark_time(0)


def test_garbage_request_is_refused() -> None:
    for payload in (
        b"garbage",
        b"\xff\xfe",
        b"",
        marshal.dumps([1, 2]),
        marshal.dumps({"op": "synth"}),
        marshal.dumps({"op": "format c:"}),
    ):
        with pytest.raises(SpeechError, match="refused the job"):
            engine.WorkerPool(30).run(payload)
    still_works()


def test_worker_killed_by_a_signal(leftover_processes: Callable[[set[int]], list[int]]) -> None:
    groups: set[int] = set()

    def crash(pid: int) -> None:
        groups.add(pid)
        os.kill(pid, signal.SIGSEGV)

    with pytest.raises(SpeechError, match=r"crashed \(SIGSEGV\)"):
        synthesize(LONG, _started=crash)
    assert leftover_processes(groups) == []
    still_works()


def test_worker_killed_mid_synthesis(leftover_processes: Callable[[set[int]], list[int]]) -> None:
    groups: set[int] = set()

    def crash_later(pid: int) -> None:
        groups.add(pid)
        # By then the worker is synthesising (this sentence takes about a second) and has forked its
        # mnemonic pass, which must die with it.
        threading.Timer(0.3, os.kill, (pid, signal.SIGKILL)).start()

    with pytest.raises(SpeechError, match=r"crashed \(SIGKILL\)"):
        synthesize(LONG, _started=crash_later)
    assert leftover_processes(groups) == []
    still_works()


def test_hung_worker_times_out(leftover_processes: Callable[[set[int]], list[int]]) -> None:
    groups: set[int] = set()

    def hang(pid: int) -> None:
        groups.add(pid)
        os.killpg(pid, signal.SIGSTOP)  # the worker and its child stop: a hang

    with pytest.raises(SpeechError, match=r"did not finish within 1 s"):  # raised by the timeout, or never
        synthesize(SHORT, timeout_s=1, _started=hang)
    assert leftover_processes(groups) == []
    still_works()


def test_slow_sentence_times_out(leftover_processes: Callable[[set[int]], list[int]]) -> None:
    groups: set[int] = set()
    with pytest.raises(SpeechError, match="did not finish within"):
        synthesize(LONG, timeout_s=0.05, _started=groups.add)
    assert leftover_processes(groups) == []
    still_works()


def test_one_failure_stops_the_other_sentences(leftover_processes: Callable[[set[int]], list[int]]) -> None:
    groups: set[int] = set()
    script = parse_script(" ".join(f"Sentence number {k} is here." for k in range(12)))

    def crash_fourth(pid: int) -> None:
        groups.add(pid)
        if len(groups) == 4:
            os.kill(pid, signal.SIGKILL)

    with pytest.raises(SpeechError, match="crashed"):
        synthesize(script, _started=crash_fourth)
    assert len(groups) < 12  # the remaining jobs were cancelled
    assert leftover_processes(groups) == []


def test_worker_does_not_import_the_package() -> None:
    # Start-up stays cheap: no mpeg4fa, no numpy in the worker.
    worker = Path(engine.__file__).with_name("worker.py")
    probe = (
        "import runpy, sys; sys.argv = [sys.argv[0]]; "
        "sys.stdin = open('/dev/null'); "
        f"runpy.run_path({str(worker)!r}, run_name='not_main'); "
        "print(sorted(m for m in sys.modules if m.startswith(('mpeg4fa', 'numpy'))))"
    )
    out = subprocess.run([sys.executable, "-I", "-S", "-c", probe], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_phoneme_names_cut_at_eight_bytes() -> None:
    from mpeg4fa.speech._espeak import decode_phoneme_name

    assert decode_phoneme_name("ˈɔːɹ".encode()) == "ˈɔːɹ"  # exactly 8 bytes, no NUL
    assert decode_phoneme_name("aˈɔːɹ".encode()[:8]) == "aˈɔː"  # the cut character is dropped
    assert decode_phoneme_name(b"h\0\x01\x02") == "h"
