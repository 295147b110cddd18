"""docs/formats.md says what the code does: its examples are what the writers write and the readers read,
the spec_notes sections it cites exist, the caps it names have the values it gives, and every option it
names for a command is one of that command's options."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import pytest

from mpeg4fa.cli import build_parser
from mpeg4fa.codecs.ttsi import rawfile
from mpeg4fa.speech import wav
from mpeg4fa.systems.flexmux import model as flexmux
from mpeg4fa.systems.mp4 import reader as mp4
from mpeg4fa.table import npzio
from mpeg4fa.table.fapfile import read_fap_text, write_fap_text
from mpeg4fa.table.jsonio import read_json_text, write_json_text
from mpeg4fa.timing import timeline
from mpeg4fa.vtts.params import VttsParams

ROOT = Path(__file__).resolve().parents[1]
DOC = (ROOT / "docs" / "formats.md").read_text(encoding="utf-8")


def _section(heading: str) -> str:
    return DOC.split(f"\n## {heading}\n", 1)[1].split("\n## ", 1)[0]


def _blocks(heading: str) -> list[str]:
    return re.findall(r"^ *```\w*\n(.*?)^ *```$", _section(heading), re.MULTILINE | re.DOTALL)


def _dedent(block: str) -> str:
    return "".join(line.removeprefix("  ") for line in block.splitlines(keepends=True))


def test_the_table_examples_are_one_table_as_the_writers_write_it() -> None:
    (fap_text,) = _blocks("`.fap` (ASCII FAP table)")
    (json_text,) = (_dedent(b) for b in _blocks("CSV, JSON and NPZ FAP tables"))
    from_json = read_json_text(json_text, "formats.md")
    from_fap = read_fap_text(fap_text, "formats.md")
    assert from_json.notes == () and from_fap.notes == ()  # the writers' own forms read back quietly
    assert write_fap_text(from_json.table) == fap_text
    assert write_json_text(from_fap.table) == json_text


def test_the_m4fa_example_is_valid_user_data() -> None:
    (doc,) = _blocks("The `m4fa` user data")
    params = VttsParams.from_bytes(doc.strip().encode("utf-8"), "formats.md")
    assert params.to_bytes() == doc.strip().encode("utf-8")  # compact, sorted keys: what encode writes


def test_the_ttsi_framing_matches_the_reader() -> None:
    (framing,) = _blocks("`.ttsi` (raw TTSI stream)")
    assert '"TTSI" | version u8 = 1 | config_length u16' in framing
    assert (rawfile.MAGIC, rawfile.HEADER_SIZE, rawfile.RECORD_HEADER) == (b"TTSI", 4 + 1 + 2, 3 * 4)


@pytest.mark.parametrize(
    ("phrase", "value", "expected"),
    [
        ("512 MiB per file (`MAX_TIMELINE_BYTES`)", timeline.MAX_TIMELINE_BYTES, 512 << 20),
        ("24 h (`MAX_DURATION_MS`)", timeline.MAX_DURATION_MS, 24 * 3600 * 1000),
        ("5,000,000 events\nper list (`MAX_EVENTS`)", timeline.MAX_EVENTS, 5_000_000),
        ("an access unit is\nat most 1 MiB", rawfile.MAX_AU_BYTES, 1 << 20),
        ("16 MiB per access unit (`MAX_AU_BYTES`)", flexmux.MAX_AU_BYTES, 16 << 20),
        ("1 MiB of user data (`MAX_USER_DATA_BYTES`)", flexmux.MAX_USER_DATA_BYTES, 1 << 20),
        ("32\nlevels of box nesting (`MAX_BOX_DEPTH`)", mp4.MAX_BOX_DEPTH, 32),
        ("100,000 boxes (`MAX_BOXES`)", mp4.MAX_BOXES, 100_000),
        ("(at most 4,096\n  bytes)", npzio.MAX_HEADER_BYTES, 4096),
        ("the\nRIFF size field's 4 GiB", wav.MAX_WAV_DATA_BYTES + 36, 0xFFFFFFFF),
    ],
)
def test_the_caps_it_names(phrase: str, value: int, expected: int) -> None:
    assert " ".join(phrase.split()) in " ".join(DOC.split()), phrase
    assert value == expected


def _spec_headings() -> list[str]:
    text = (ROOT / "spec_notes.md").read_text(encoding="utf-8")
    return [m.group(1) for m in re.finditer(r"^#{2,4} (.+)$", text, re.MULTILINE)]


def test_every_cited_spec_notes_section_exists() -> None:
    flat = " ".join(DOC.split())
    # Each citation runs from "spec_notes.md," to the end of its sentence; every quoted name in it is a heading.
    sentences = re.findall(r"spec_notes\.md(?:\]\([^)]*\))?,(.*?)(?:\. |\.$)", flat)
    names = [name for sentence in sentences for name in re.findall(r'"([^"]+)"', sentence)]
    assert len(names) >= 25, names
    headings = _spec_headings()
    missing = [name for name in names if not any(h == name or h.startswith(name + " ") for h in headings)]
    assert not missing, missing


def _options_of() -> dict[str, set[str]]:
    parser = build_parser()
    (sub,) = (a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {name: set(p._option_string_actions) for name, p in sub.choices.items()}


def test_every_command_and_option_it_names_exists() -> None:
    options = _options_of()
    flat = " ".join(DOC.split())
    spans = re.findall(r"`([a-z]+)((?: [^`]*)?)`", flat)
    named = [(cmd, rest) for cmd, rest in spans if cmd in options]
    assert len(named) >= 30, named
    unknown = [
        (cmd, option)
        for cmd, rest in named
        for option in re.findall(r"(?<![\w-])(--?[a-z][\w-]*)", rest)
        if option not in options[cmd]
    ]
    assert not unknown, unknown
