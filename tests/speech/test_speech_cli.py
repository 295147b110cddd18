"""``mpeg4fa speak`` and ``mpeg4fa voices``, run as fresh processes."""

from __future__ import annotations

import io
import json
import subprocess
import sys
import wave
from pathlib import Path

from mpeg4fa.script import parse_script
from mpeg4fa.speech import synthesize
from mpeg4fa.timing import read_timeline, timeline_to_json
from tests.cli_run import run_mpeg4fa

SCRIPT = (
    "<FAP 2 1 40 500>Good morning. The weather is <FAP 31 80 300>fine today!\n"
    "We will walk to the park, <FAP 2 1 0 400>and then home.<FAP 33 20 100>\n"
    "Does that sound good? I think so.\n"
)


def mpeg4fa(*args: str) -> subprocess.CompletedProcess[bytes]:
    """The command line in a process of its own (forked: tests/cli_run.py)."""
    return run_mpeg4fa(*args, timeout=120)


def fresh_mpeg4fa(*args: str) -> subprocess.CompletedProcess[bytes]:
    """The command line in a fresh interpreter (its own hash seed, nothing imported before)."""
    return subprocess.run([sys.executable, "-m", "mpeg4fa", *args], capture_output=True, timeout=120, check=False)


def test_two_fresh_processes_give_identical_bytes(tmp_path: Path) -> None:
    script = tmp_path / "s.txt"
    script.write_text(SCRIPT, encoding="utf-8")
    outputs = []
    for run in ("a", "b"):
        timing, audio = tmp_path / f"{run}.json", tmp_path / f"{run}.wav"
        done = fresh_mpeg4fa("speak", str(script), "-o", str(timing), "--audio", str(audio), "--quiet")
        assert done.returncode == 0, done.stderr
        assert done.stderr == b""
        outputs.append((timing.read_bytes(), audio.read_bytes()))
    assert outputs[0] == outputs[1]
    # ... and the same as synthesising in this process.
    here = synthesize(parse_script(SCRIPT))
    assert outputs[0] == (timeline_to_json(here.timeline).encode("utf-8"), here.wav())
    timeline = read_timeline(str(tmp_path / "a.json"))
    with wave.open(io.BytesIO(outputs[0][1]), "rb") as w:
        assert timeline.duration_ms == w.getnframes() * 1000 // w.getframerate()
    assert [b.index for b in timeline.bookmarks] == [0, 1, 2, 3]


def test_progress_and_summary_on_stderr(tmp_path: Path) -> None:
    script = tmp_path / "s.txt"
    script.write_text(SCRIPT, encoding="utf-8")
    done = mpeg4fa("speak", str(script), "-o", "-", "--voice", "de", "--rate", "200", "--pitch", "40")
    assert done.returncode == 0, done.stderr
    doc = json.loads(done.stdout)
    engine = doc["engine"]
    assert (engine["voice"], engine["rate"], engine["pitch"]) == ("de", "200", "40")
    err = done.stderr.decode()
    assert "sentence 1/5" in err and "sentence 5/5" in err
    assert "x real time" in err and "espeak-ng 1.52" in err and "voice de" in err


def test_speak_errors(tmp_path: Path) -> None:
    script = tmp_path / "s.txt"
    script.write_text("Hello.", encoding="utf-8")
    bad_voice = mpeg4fa("speak", str(script), "-o", str(tmp_path / "t.json"), "--voice", "xx-nope")
    assert bad_voice.returncode == 2 and b"no voice 'xx-nope'" in bad_voice.stderr
    assert not (tmp_path / "t.json").exists()
    assert mpeg4fa("speak", str(script), "-o", "x.json", "--rate", "5").returncode == 2
    assert mpeg4fa("speak", str(script), "-o", "-", "--audio", "-").returncode == 2
    bad_script = tmp_path / "bad.txt"
    bad_script.write_text("Hello <FAP 99 1 1>.", encoding="utf-8")
    assert mpeg4fa("speak", str(bad_script), "-o", str(tmp_path / "t.json")).returncode == 1


def test_voices() -> None:
    done = mpeg4fa("voices", "--json")
    assert done.returncode == 0, done.stderr
    doc = json.loads(done.stdout)
    assert doc["engine"]["name"] == "espeak-ng"
    names = {v["name"] for v in doc["voices"]}
    assert {"en-us", "de", "fr", "es"} <= names
    text = mpeg4fa("voices")
    assert text.returncode == 0
    assert b"English (America)" in text.stdout and b"--voice en-us+f3" in text.stdout


def test_speak_for_cli_takes_the_defaults_a_command_did_not_add() -> None:
    from argparse import Namespace

    from mpeg4fa.speech.cli_support import speak_for_cli

    script = parse_script(SCRIPT)
    assert speak_for_cli(script, Namespace(quiet=True)) == synthesize(script).timeline
