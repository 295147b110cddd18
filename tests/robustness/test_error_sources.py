"""Every InputError names its file when the file is known: the table readers, the timeline and its engine,
the converter's errors about a timeline, the ``m4fa`` parameters, the suites.

Found by this audit: the converter's errors (a timeline too long for its frame budget, a bookmark the
script lacks, bookmark times going back) said ``<input>``; a timeline engine the decoder would refuse was
reported by the encoder as ``<m4fa>``, not as the timeline file.
"""

from __future__ import annotations

import io
from contextlib import redirect_stderr
from pathlib import Path

import pytest

from mpeg4fa.cli import main
from mpeg4fa.converter import convert
from mpeg4fa.errors import InputError
from mpeg4fa.script import parse_script
from mpeg4fa.table.io import read_table
from mpeg4fa.timing.timeline import BookmarkTiming, read_timeline, timeline_from_json, timeline_to_json

from .readers import SCRIPT_TEXT, small_script, small_timeline


@pytest.mark.parametrize(
    ("name", "data"),
    [
        ("t.fap", b"2.1 x 1e99 1\n"),
        ("t.csv", b"# fps=1e99\nframe\n"),
        ("t.json", b'{"format": "mpeg4fa-fap-table", "version": 1, "fps": 1e99, "num_frames": 0, "frames": []}'),
        ("t.json", b'{"format": "mpeg4fa-fap-table", "version": 1, "num_frames": 9999999, "frames": []}'),
        ("t.npz", b"PK\x05\x06" + bytes(18)),
        ("t.fap", b"\xc3\x28"),
    ],
)
def test_a_table_error_names_the_file(tmp_path: Path, name: str, data: bytes) -> None:
    path = tmp_path / name
    path.write_bytes(data)
    with pytest.raises(InputError) as info:
        read_table(path)
    assert info.value.source == str(path), info.value


def test_a_timeline_error_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "t.json"
    path.write_text('{"format": "mpeg4fa-timing", "version": 1, "duration_ms": -1}')
    with pytest.raises(InputError) as info:
        read_timeline(str(path))
    assert info.value.source == str(path)
    path.write_bytes(b'{"format": "\xff"}')
    with pytest.raises(InputError) as info:
        read_timeline(str(path))
    assert (info.value.source, info.value.byte) == (str(path), 12)


def test_the_converter_names_the_timeline_it_was_given() -> None:
    script = small_script()
    text = timeline_to_json(small_timeline(script))
    timeline = timeline_from_json(text, "t.json")
    assert timeline.source == "t.json" and timeline == timeline_from_json(text)  # not part of its value
    extra = timeline.__class__(**{**_fields(timeline), "bookmarks": (BookmarkTiming(99, 0),)})
    with pytest.raises(InputError, match="timeline has bookmark 99") as info:
        convert(script, extra)
    assert info.value.source == "t.json"
    backwards = timeline.__class__(
        **{**_fields(timeline), "bookmarks": (BookmarkTiming(0, 500), BookmarkTiming(1, 100))}
    )
    with pytest.raises(InputError, match="comes before bookmark 0") as info:
        convert(script, backwards)
    assert info.value.source == "t.json"
    long = timeline_from_json('{"format": "mpeg4fa-timing", "version": 1, "duration_ms": 86400000}', "long.json")
    with pytest.raises(InputError, match="frames; the limit is") as info:
        convert(parse_script("Hi."), long)
    assert info.value.source == "long.json"


def _fields(timeline: object) -> dict[str, object]:
    return {name: getattr(timeline, name) for name in timeline.__slots__}  # type: ignore[attr-defined]


def test_a_timeline_engine_the_decoder_would_refuse_names_the_timeline(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The engine travels as the m4fa speech parameters; the encoder refuses what the decoder would, naming
    # the timeline file and key (it said "<m4fa>: m4fa -> speech -> rate").
    monkeypatch.chdir(tmp_path)
    Path("s.txt").write_text(SCRIPT_TEXT, encoding="utf-8")
    text = timeline_to_json(small_timeline())
    assert '"voice": "en"' in text
    Path("t.json").write_text(text.replace('"voice": "en"', '"voice": "en", "rate": "fast"'), encoding="utf-8")
    err = io.StringIO()
    with redirect_stderr(err):
        code = main(["encode", "s.txt", "--timing", "t.json", "-o", "o.mp4"])
    assert code == 1, err.getvalue()
    assert err.getvalue().startswith("mpeg4fa: t.json: $.engine -> rate: the timeline's engine"), err.getvalue()
    assert not Path("o.mp4").exists()
