"""The bugs the fuzzer and the memory probe found, each pinned to the behaviour of its fix."""

from __future__ import annotations

from pathlib import Path

import pytest

from mpeg4fa.codecs.fba import decode
from mpeg4fa.errors import InputError, ScriptError
from mpeg4fa.interop.importers import import_timing
from mpeg4fa.script import parse_script
from mpeg4fa.timing.timeline import timeline_from_json
from mpeg4fa.vtts.params import VttsParams

CORPUS = Path(__file__).resolve().parents[1] / "data" / "regressions"


def test_a_damaged_time_code_cannot_make_hours_of_lost_frames() -> None:
    # 233 bytes whose resynchronising plane has a time code 16 h after the first: it was taken as
    # 1.44 million lost frames (seconds and ~600 MB); the 293 lost bits can code a few hundred at most.
    data = (CORPUS / "fba_resync" / "bcd043c90cc694526b084d08053eec32266d73d7.bin").read_bytes()
    result = decode(data, resync=True)
    assert result.params.num_frames < 100 and result.frames_lost < 10
    assert any("time code" in w and "ignored" in w for w in result.warnings)


@pytest.mark.parametrize(
    ("text", "column"),
    [
        ("Hi <FAP 3 " + "9" * 4400 + " 10>.", 11),
        ("<PAUSE " + "1" * 5000 + ">", 8),
        ("a <FAP 2 (" + "1" * 19 + ") 3 10> b", 10),
    ],
)
def test_script_numbers_longer_than_18_digits(text: str, column: int) -> None:
    with pytest.raises(ScriptError, match="at most 18 digits") as info:
        parse_script(text)
    assert (info.value.line, info.value.column) == (1, column)


def test_script_numbers_of_18_digits_still_get_their_range_message() -> None:
    with pytest.raises(ScriptError, match="transition time must be 0..60000 ms, found 999999999999999999"):
        parse_script("Hi <FAP 3 10 " + "9" * 18 + ">.")


def test_timeline_with_an_integer_too_long_for_int() -> None:
    with pytest.raises(InputError, match="not JSON mpeg4fa reads") as info:
        timeline_from_json('{"format": "mpeg4fa-timing", "version": 1, "duration_ms": ' + "9" * 4400 + "}", "t.json")
    assert info.value.source == "t.json"


PARAMS = VttsParams().to_bytes()


@pytest.mark.parametrize(
    "doc",
    [
        b'{"format": "mpeg4fa-vtts", "version": ' + b"9" * 4400 + b"}",
        PARAMS.replace(b'"anticipation_ms":', b'"anticipation_ms":1e400,"x":'),
        PARAMS.replace(b'"weights":[', b'"weights":[Infinity,'),
    ],
)
def test_params_with_huge_numbers(doc: bytes) -> None:
    with pytest.raises(InputError, match="m4fa parameters") as info:
        VttsParams.from_bytes(doc, "f.mp4")
    assert info.value.path == ("m4fa",)


def test_importer_json_with_an_exponent_past_decimal_range() -> None:
    with pytest.raises(InputError, match="exponent is out of range") as info:
        import_timing("polly", b'{"time": 1e9999999999999999999, "type": "viseme", "value": "p"}\n', source="x.marks")
    assert (info.value.source, info.value.line) == ("x.marks", 1)
