"""The ``m4fa`` user data: every field is checked for type and range where it is read, and an error names
the file, the container location (MP4 ``moov/udta/m4fa`` or the FlexMux user-data message) and the field.

A speech ``rate`` of ``"12.5"`` used to pass the reader and raise ValueError in the VTTS decoder (``int()``)
when it had to speak; ``"visemes": "no"`` was taken as true and a weight of ``3.9`` as 3.
"""

from __future__ import annotations

import io
import json
from contextlib import redirect_stderr
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from mpeg4fa.cli import main
from mpeg4fa.codecs.ttsi import TtsiOptions
from mpeg4fa.errors import InputError
from mpeg4fa.vtts.decoder import demux
from mpeg4fa.vtts.encoder import VttsOptions, encode_script, flexmux_bytes, mp4_bytes
from mpeg4fa.vtts.params import FLEXMUX_LOCATION, MP4_LOCATION, VttsParams

from .readers import small_script, small_timeline

GOOD: dict[str, Any] = json.loads(
    VttsParams(speech={"name": "espeak-ng", "voice": "en-us", "rate": "175", "pitch": "50"}).to_bytes()
)


def doc(*where: str, value: Any = None, drop: bool = False) -> bytes:
    """The good document with the field at ``where`` set to ``value`` (or removed)."""
    out = json.loads(json.dumps(GOOD))
    parent = out
    for key in where[:-1]:
        parent = parent[key]
    if drop:
        del parent[where[-1]]
    else:
        parent[where[-1]] = value
    return json.dumps(out).encode()


def test_the_good_document_reads_back() -> None:
    params = VttsParams.from_bytes(json.dumps(GOOD).encode(), "f.mp4", MP4_LOCATION)
    assert params.to_bytes() == json.dumps(GOOD, sort_keys=True, separators=(",", ":")).encode()


BAD_FIELDS: list[tuple[tuple[str, ...], Any, str]] = [
    (("format",), "other", "expected 'mpeg4fa-vtts'"),
    (("version",), True, "expected 1"),
    (("version",), 2, "expected 1"),
    (("converter",), [], "expected an object"),
    (("converter", "fps"), [25], "expected a number"),
    (("converter", "fps"), "0", "frame rate"),
    (("converter", "fps"), "25 fps", "frame rate"),
    (("converter", "transition"), "cubic", "expected one of linear, exponential, logistic, hermite"),
    (("converter", "transition"), 4, "expected one of"),
    (("converter", "lambda"), "x", "expected a number"),
    (("converter", "lambda"), "0", "1/1000..1000"),
    (("converter", "lambda"), {"a": 1}, "expected a number"),
    (("converter", "anticipation_ms"), "80", "expected an integer 1..1000"),
    (("converter", "anticipation_ms"), 80.5, "expected an integer 1..1000"),
    (("converter", "anticipation_ms"), 0, "expected an integer 1..1000"),
    (("converter", "carryover_ms"), 10**12, "expected an integer 1..1000"),
    (("converter", "min_hold_ms"), -1, "expected an integer 0..1000"),
    (("converter", "min_hold_ms"), True, "expected an integer 0..1000"),
    (("converter", "weights"), [1] * 14, "expected a list of 15 weights"),
    (("converter", "weights"), "3,8", "expected a list of 15 weights"),
    (("converter", "visemes"), "no", "expected true or false"),
    (("converter", "visemes"), 0, "expected true or false"),
    (("speech",), "espeak-ng", "expected an object"),
    (("speech", "rate"), "12.5", "expected a whole number 80..450"),
    (("speech", "rate"), "fast", "expected a whole number 80..450"),
    (("speech", "rate"), "9999", "expected a whole number 80..450"),
    (("speech", "rate"), 1.5, "expected a string"),
    (("speech", "pitch"), "-1", "expected a whole number 0..100"),
    (("speech", "pitch"), [50], "expected a string"),
    (("speech", "sample_rate"), "22050 Hz", "expected a whole number"),
    (("speech", "voice"), "en\x1b[31m", "expected a voice name"),
    (("speech", "voice"), "", "expected a voice name"),
    (("speech", "version"), None, "expected a string"),
    (("speech", "name"), "x" * 300, "at most 256 characters"),
]


@pytest.mark.parametrize(("where", "value", "message"), BAD_FIELDS, ids=lambda x: str(x)[:30])
def test_every_field_is_checked_where_it_is(where: tuple[str, ...], value: Any, message: str) -> None:
    with pytest.raises(InputError) as info:
        VttsParams.from_bytes(doc(*where, value=value), "f.mp4", MP4_LOCATION)
    e = info.value
    assert e.source == "f.mp4"
    assert e.path == (*MP4_LOCATION, *where), e
    assert message in e.message, e
    assert e.message.startswith("m4fa parameters: ")


def test_a_weight_is_checked_by_its_index() -> None:
    weights = list(GOOD["converter"]["weights"])
    weights[7] = 3.9
    with pytest.raises(InputError) as info:
        VttsParams.from_bytes(doc("converter", "weights", value=weights), "f.m4fx", FLEXMUX_LOCATION)
    assert info.value.path == (*FLEXMUX_LOCATION, "converter", "weights[7]")


@pytest.mark.parametrize("key", ["fps", "transition", "lambda", "anticipation_ms", "weights", "visemes"])
def test_a_missing_converter_key(key: str) -> None:
    with pytest.raises(InputError, match=f"expected a key '{key}'") as info:
        VttsParams.from_bytes(doc("converter", key, drop=True), "f.mp4", MP4_LOCATION)
    assert info.value.path == (*MP4_LOCATION, "converter")


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        (b"\xff{}", "expected UTF-8 JSON, found byte 0xff at byte 0"),
        (b'{"format": ', "expected JSON: Expecting value at line 1, column 12"),
        (b'{"format": "mpeg4fa-vtts", "format": "x"}', "found 'format' twice"),
        (b"[" * 100_000, "nested too deeply"),
        (b"[]", "expected an object, found []"),
    ],
)
def test_the_document_itself(raw: bytes, message: str) -> None:
    with pytest.raises(InputError, match="m4fa parameters") as info:
        VttsParams.from_bytes(raw, "f.mp4", MP4_LOCATION)
    assert message in info.value.message and info.value.path == MP4_LOCATION


def test_the_writer_refuses_what_the_reader_refuses() -> None:
    # A timeline's engine travels in the user data; the encoder must not write a rate its decoder refuses.
    with pytest.raises(InputError, match="speech -> rate|expected a whole number 80..450"):
        VttsParams(speech={"rate": "fast"})


class _RawParams:
    def __init__(self, raw: bytes) -> None:
        self.raw = raw

    def to_bytes(self) -> bytes:
        return self.raw


def _containers(raw: bytes, prosody: bool) -> dict[str, bytes]:
    script = small_script()
    options = VttsOptions(ttsi=TtsiOptions(prosody=prosody))
    encoded = replace(encode_script(script, options, timeline=small_timeline(script)), params=_RawParams(raw))
    return {"mp4": mp4_bytes(encoded), "m4fx": flexmux_bytes(encoded)}  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("where", "value"),
    [(("speech", "rate"), "12.5"), (("speech", "pitch"), "loud"), (("converter", "visemes"), "no")],
)
def test_the_containers_name_their_location(where: tuple[str, ...], value: Any) -> None:
    for ext, data in _containers(doc(*where, value=value), prosody=True).items():
        with pytest.raises(InputError) as info:
            demux(data, f"f.{ext}")
        location = MP4_LOCATION if ext == "mp4" else FLEXMUX_LOCATION
        assert (info.value.source, info.value.path) == (f"f.{ext}", (*location, *where))


def test_decode_vtts_with_a_bad_rate_is_an_input_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Without prosody the VTTS path must speak, with the rate from the user data: the old int("12.5") crash.
    monkeypatch.chdir(tmp_path)
    for ext, data in _containers(doc("speech", "rate", value="12.5"), prosody=False).items():
        Path(f"c.{ext}").write_bytes(data)
        err = io.StringIO()
        with redirect_stderr(err):
            code = main(["decode", f"c.{ext}", "--path", "vtts", "-o", "out.fap"])
        assert code == 1, err.getvalue()
        first = err.getvalue().splitlines()[0]
        location = "moov -> udta -> m4fa" if ext == "mp4" else "FlexMux user data -> m4fa"
        assert first.startswith(f"mpeg4fa: c.{ext}: {location} -> speech -> rate: m4fa parameters: "), first
        assert not Path("out.fap").exists()
