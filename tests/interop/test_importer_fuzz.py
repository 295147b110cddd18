"""Arbitrary and format-shaped input never escapes an importer as anything but InputError."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.errors import InputError
from mpeg4fa.interop.importers import IMPORT_FORMATS, ImportOptions, import_timing
from mpeg4fa.script import parse_script
from mpeg4fa.timing import Timeline, timeline_from_json, timeline_to_json
from tests.hypothesis_profiles import examples

SCRIPT = parse_script("One <FAP 31 10 0>two <FAP 2 1 40 100>three.")


def check(format: str, text: str | bytes, with_script: bool = False) -> None:
    try:
        result = import_timing(
            format, text, source="<fuzz>", script=SCRIPT if with_script else None, options=ImportOptions()
        )
    except InputError as e:
        assert e.source == "<fuzz>"
        str(e)  # the report itself must not fail
        return
    assert isinstance(result.timeline, Timeline)
    # whatever an importer accepts is a valid timeline: it survives the project's own strict reader
    assert timeline_from_json(timeline_to_json(result.timeline)) == result.timeline


@pytest.mark.parametrize("format", IMPORT_FORMATS)
@settings(max_examples=examples(120), deadline=None)
@given(text=st.text(max_size=300))
def test_arbitrary_text(format: str, text: str) -> None:
    check(format, text)


@pytest.mark.parametrize("format", IMPORT_FORMATS)
@settings(max_examples=examples(60), deadline=None)
@given(data=st.binary(max_size=200))
def test_arbitrary_bytes(format: str, data: bytes) -> None:
    check(format, data)


_VALUES = st.one_of(
    st.integers(-5, 3_000_000_000_000),
    st.sampled_from([0, 1, 6, 90, 2**64, -(2**70)]),
    st.floats(allow_nan=False, allow_infinity=False),
    st.booleans(),
    st.none(),
    st.sampled_from(
        [
            "p",
            "a",
            "sil",
            "b0",
            "b1",
            "b7",
            "x",
            "viseme",
            "word",
            "ssml",
            "sentence",
            "VisemeReceived",
            "BookmarkReached",
            "A",
            "X",
            "Z",
            "",
        ]
    ),
    st.lists(st.integers(0, 3), max_size=2),
    st.dictionaries(st.sampled_from(["a"]), st.integers(), max_size=1),
)
_KEYS = st.sampled_from(
    [
        "time",
        "type",
        "value",
        "start",
        "end",
        "AudioOffset",
        "audioOffset",
        "VisemeId",
        "visemeId",
        "Text",
        "Type",
        "Animation",
        "event",
    ]
)
_RECORD = st.dictionaries(_KEYS, _VALUES, max_size=6)


@pytest.mark.parametrize("format", ["polly", "azure"])
@settings(max_examples=examples(200), deadline=None)
@given(records=st.lists(_RECORD, max_size=8), as_array=st.booleans(), with_script=st.booleans())
def test_json_shaped_events(format: str, records: list[dict[str, object]], as_array: bool, with_script: bool) -> None:
    if as_array:
        text = json.dumps(records)
    else:
        text = "\n".join(json.dumps(r) for r in records)
    check(format, text, with_script)


_CUE = st.dictionaries(st.sampled_from(["start", "end", "value"]), _VALUES, max_size=3)


@settings(max_examples=examples(150), deadline=None)
@given(
    cues=st.lists(_CUE, max_size=6),
    meta=st.one_of(st.none(), st.dictionaries(st.sampled_from(["duration", "soundFile"]), _VALUES, max_size=2)),
)
def test_rhubarb_json_shaped(cues: list[dict[str, object]], meta: dict[str, object] | None) -> None:
    doc: dict[str, object] = {"mouthCues": cues}
    if meta is not None:
        doc["metadata"] = meta
    check("rhubarb", json.dumps(doc))


_TOKENS = st.sampled_from(
    [
        "_",
        "a",
        "@U",
        "tS",
        "pau",
        "hh",
        "aa1",
        "X",
        "A",
        "B",
        "#",
        ";",
        ";;",
        "0",
        "0.06",
        "10",
        "50",
        "125",
        "100",
        "101",
        "-3",
        "1e5",
        ".5",
        "120.5",
        "x",
        "\t",
        " ",
    ]
)
_LINE = st.lists(_TOKENS, max_size=6).map(" ".join)


@pytest.mark.parametrize("format", ["mbrola", "marytts", "festival", "rhubarb"])
@settings(max_examples=examples(200), deadline=None)
@given(lines=st.lists(_LINE, max_size=10), with_script=st.booleans())
def test_line_shaped_text(format: str, lines: list[str], with_script: bool) -> None:
    check(format, "\n".join(lines), with_script)
