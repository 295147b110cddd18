"""The README's "Coming from ..." commands run as printed, through the real CLI, on the samples in
examples/coming_from/, and what they write is what the next step reads: a timeline the reader accepts
(with every bookmark timed where the input has marks), a FAP table with frames, SSML with the marks."""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from mpeg4fa.table.io import read_table
from mpeg4fa.timing import read_timeline
from tests.cli_run import run_mpeg4fa_text

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "examples" / "coming_from"


def readme_commands() -> list[str]:
    """The complete commands (no `|` alternatives, no `...`) in backticks under "## Coming from ...", in order."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("\n## Coming from ...\n", 1)[1].split("\n## ", 1)[0]
    spans = re.findall(r"`([^`]+)`", " ".join(section.split()))
    return [s for s in spans if s.startswith("mpeg4fa ") and "|" not in s and "..." not in s]


@pytest.fixture(scope="module")
def ran(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[tuple[str, subprocess.CompletedProcess[str]]]]:
    """Every command run in order in one folder with a copy of examples/ (later ones read out.fap)."""
    work = tmp_path_factory.mktemp("coming_from")
    shutil.copytree(ROOT / "examples", work / "examples", ignore=shutil.ignore_patterns("out"))
    runs = []
    for command in readme_commands():
        argv = shlex.split(command)
        runs.append((command, run_mpeg4fa_text(*argv[1:], cwd=work)))  # a process of its own, forked
    return work, runs


def _output(command: str) -> str:
    argv = shlex.split(command)
    return argv[argv.index("-o") + 1]


def test_every_command_exits_0(ran: tuple[Path, list[tuple[str, subprocess.CompletedProcess[str]]]]) -> None:
    _, runs = ran
    assert len(runs) >= 8, [c for c, _ in runs]
    failed = [(c, r.returncode, r.stderr) for c, r in runs if r.returncode != 0]
    assert not failed, failed
    assert not [c for c, r in runs if "Traceback" in r.stderr]


def test_every_sample_is_used_and_every_format_has_one(
    ran: tuple[Path, list[tuple[str, subprocess.CompletedProcess[str]]]],
) -> None:
    _, runs = ran
    used = " ".join(c for c, _ in runs)
    unused = [p.name for p in SAMPLES.iterdir() if f"examples/coming_from/{p.name}" not in used]
    assert not unused, unused
    for fmt in ("polly", "azure", "mbrola", "rhubarb"):
        assert re.search(rf"(import {fmt} |--timing-format {fmt}\b)", used), fmt
    assert "--for polly" in used and "--for azure" in used


def test_the_timelines_are_read_back(ran: tuple[Path, list[tuple[str, subprocess.CompletedProcess[str]]]]) -> None:
    work, runs = ran
    timelines = [c for c, _ in runs if _output(c).endswith(".timing.json")]
    assert len(timelines) >= 2
    for command in timelines:
        timeline = read_timeline(str(work / _output(command)))
        assert timeline.duration_ms > 0 and timeline.phonemes, command
        if " azure " in command or " polly " in command:  # inputs with marks: both bookmarks timed
            assert [b.index for b in timeline.bookmarks] == [0, 1], command
            assert all(b.time_ms is not None and 0 < b.time_ms < timeline.duration_ms for b in timeline.bookmarks)


def test_the_tables_and_weights_are_read_back(
    ran: tuple[Path, list[tuple[str, subprocess.CompletedProcess[str]]]],
) -> None:
    work, runs = ran
    tables = [c for c, _ in runs if _output(c).endswith(".fap")]
    assert len(tables) >= 3
    for command in tables:
        loaded = read_table(str(work / _output(command)))
        assert loaded.table.num_frames > 10, command
        if " animate " in f" {command} ":  # the visemes (FAP 1) move
            assert loaded.table.mask[:, 0].any(), command
    (weights,) = [c for c, _ in runs if _output(c).endswith(".csv")]
    header = (work / _output(weights)).read_text(encoding="utf-8").splitlines()[0]
    assert header.startswith("frame,time_s,viseme_sil,viseme_PP")


def test_the_ssml_has_the_marks(ran: tuple[Path, list[tuple[str, subprocess.CompletedProcess[str]]]]) -> None:
    work, runs = ran
    documents = {c.split("--for ")[1].split()[0]: work / _output(c) for c, _ in runs if " ssml " in f" {c} "}
    assert set(documents) == {"polly", "azure"}
    polly = ET.fromstring(documents["polly"].read_text(encoding="utf-8"))
    assert polly.tag == "speak" and [m.get("name") for m in polly.iter("mark")] == ["b0", "b1"]
    azure = ET.fromstring(documents["azure"].read_text(encoding="utf-8"))
    ns = "{http://www.w3.org/2001/10/synthesis}"
    assert azure.tag == f"{ns}speak" and [m.get("mark") for m in azure.iter(f"{ns}bookmark")] == ["b0", "b1"]
