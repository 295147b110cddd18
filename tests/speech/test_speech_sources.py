"""The timing sources: one interface for espeak-ng and timeline files."""

from __future__ import annotations

from pathlib import Path

import pytest

from mpeg4fa.errors import InputError
from mpeg4fa.script import parse_script
from mpeg4fa.speech.sources import EspeakSource
from mpeg4fa.timing import timeline_to_json
from mpeg4fa.timing.sources import TimelineFileSource, TimingSource, check_bookmarks

SCRIPT = parse_script("Hello <FAP 3 10 100>there. <FAP 4 10 100>Bye now.<FAP 5 10 100>")


def test_espeak_source(tmp_path: Path) -> None:
    source = EspeakSource(voice="es", rate=160)
    assert isinstance(source, TimingSource)
    synthesis = source.synthesize(SCRIPT)
    timeline = source.timeline(SCRIPT)
    assert timeline == synthesis.timeline
    assert timeline.engine["voice"] == "es" and timeline.engine["rate"] == "160"
    assert synthesis.samples > 0


def test_timeline_file_source(tmp_path: Path) -> None:
    timeline = EspeakSource().timeline(SCRIPT)
    path = tmp_path / "t.json"
    path.write_text(timeline_to_json(timeline), encoding="utf-8")
    source = TimelineFileSource(str(path))
    assert isinstance(source, TimingSource)
    assert source.timeline(SCRIPT) == timeline
    other = parse_script("Only <FAP 3 10 100>one bookmark.")
    with pytest.raises(InputError, match=r"bookmark\(s\) 1, 2 are not in the script") as caught:
        source.timeline(other)
    assert caught.value.source == str(path)


def test_check_bookmarks_names_what_is_missing() -> None:
    timeline = EspeakSource().timeline(parse_script("No bookmarks here."))
    with pytest.raises(InputError, match=r"no time for bookmark\(s\) 0, 1, 2"):
        check_bookmarks(SCRIPT, timeline)
