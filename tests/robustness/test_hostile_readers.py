"""Readers that let a foreign exception through, or an error that does not name its file.

- NPZ: a malformed ``.npy`` header raised ``tokenize.TokenError`` (numpy's header parser), and a version 2.0
  header's length (up to 4 GiB) was read before it was checked.
- A lone surrogate (``"\\ud800"``) in a timeline was accepted and then broke ``encode --timing`` with a
  UnicodeEncodeError traceback; the importers, the ``m4fa`` user data and the suites take strings too.
- The suite loader let ValueError and RecursionError through (deep nesting, wrong types).
- Every InputError of these readers names the file it is about.
"""

from __future__ import annotations

import io
import json
import struct
import tracemalloc
import zipfile
from contextlib import redirect_stderr
from pathlib import Path
from typing import Any

import pytest

from mpeg4fa.cli import main
from mpeg4fa.conformance import load_suite
from mpeg4fa.errors import InputError
from mpeg4fa.interop.importers import import_timing
from mpeg4fa.table.io import read_table_bytes, table_to_bytes
from mpeg4fa.table.npzio import MAX_HEADER_BYTES
from mpeg4fa.timing.timeline import timeline_from_json, timeline_to_json
from mpeg4fa.vtts.params import MP4_LOCATION, VttsParams

from .readers import SCRIPT_TEXT, small_table, small_timeline

SURROGATE = "\\ud800"  # as JSON writes it


def _cli(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with redirect_stderr(err):
        code = main(argv)
    return code, err.getvalue()


# -- NPZ headers ---------------------------------------------------------------------------------------

GOOD_NPZ = table_to_bytes(small_table(3), "npz")


def _npz_with(member: str, body: bytes, *, deflate: bool = True) -> bytes:
    src = zipfile.ZipFile(io.BytesIO(GOOD_NPZ))
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED if deflate else zipfile.ZIP_STORED) as z:
        for info in src.infolist():
            z.writestr(info.filename, body if info.filename == member else src.read(info))
    return out.getvalue()


def _npy(header: bytes, version: int = 1) -> bytes:
    length = struct.pack("<H", len(header)) if version == 1 else struct.pack("<I", len(header))
    return b"\x93NUMPY" + bytes([version, 0]) + length + header


@pytest.mark.parametrize(
    ("body", "message"),
    [
        (_npy(b"{'descr': '<i4', 'fortran_order': False, 'shape': (3, 76)"), "TokenError"),  # no closing brace
        (_npy(b"{'descr': '''"), "TokenError"),  # an unclosed string
        (_npy(b"{'descr': '<i4', 'fortran_order': False, 'shape': (\n"), "TokenError"),
        (_npy(b"{'descr': '<i4', 'fortran_order': False, 'shape': (1,) + (2,)}\n"), "expected a .npy header"),
        (_npy(b"\x00\xff"), "expected a .npy header numpy reads"),
        (_npy(b"{1: 2}\n"), "expected a .npy header numpy reads"),
        (_npy(b"(" * (MAX_HEADER_BYTES + 1)), f"at most {MAX_HEADER_BYTES} bytes"),
        (_npy(b"{}", version=3), "version 1.0 or 2.0, found 3.0"),
        (b"\x93NUM", "expected a .npy array"),
        (b"PK\x03\x04....", "expected a .npy array"),
        (b"\x93NUMPY\x01\x00\x10", "expected the length of the .npy header"),
        (b"\x93NUMPY\x01\x00\xff\x00{'descr'", "expected a .npy header of 255 bytes, found 8"),
    ],
)
def test_a_malformed_npy_header_is_an_input_error(body: bytes, message: str) -> None:
    with pytest.raises(InputError) as info:
        read_table_bytes(_npz_with("values.npy", body), "npz", "t.npz")
    e = info.value
    assert e.source == "t.npz" and e.message.startswith("values.npy: "), e
    assert message in e.message, e


def test_a_huge_declared_npy_header_is_not_read() -> None:
    # A version 2.0 header declares 4 GiB; the member inflates to 64 MiB of it from 64 KB.
    body = b"\x93NUMPY\x02\x00" + struct.pack("<I", 0xFFFFFFFF) + bytes(64 << 20)
    data = _npz_with("mask.npy", body)
    assert len(data) < 200_000
    tracemalloc.start()
    try:
        with pytest.raises(InputError, match="at most 4096 bytes, found a length of 4294967295") as info:
            read_table_bytes(data, "npz", "t.npz")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert info.value.source == "t.npz"
    assert peak < 4 << 20, peak  # numpy's reader would have inflated the 64 MiB to read the "header"


def test_every_header_damage_is_an_input_error() -> None:
    # Each byte of a real header replaced by each of a few bytes that upset a parser: nothing else escapes.
    header = zipfile.ZipFile(io.BytesIO(GOOD_NPZ)).read("values.npy")[:128]
    rest = zipfile.ZipFile(io.BytesIO(GOOD_NPZ)).read("values.npy")[128:]
    for k in range(8, 128):
        for byte in b"\x00'([{\\\n":
            body = header[:k] + bytes([byte]) + header[k + 1 :] + rest
            try:
                read_table_bytes(_npz_with("values.npy", body), "npz", "t.npz")
            except InputError as e:
                assert e.source == "t.npz"


# -- lone surrogates -------------------------------------------------------------------------------------


def _timeline_text() -> str:
    return timeline_to_json(small_timeline())


@pytest.mark.parametrize(
    ("old", "new", "where"),
    [
        ('"symbol": "ə"', f'"symbol": "{SURROGATE}"', "$.phonemes[1].symbol"),
        ('"text": "Hello"', f'"text": "Hel{SURROGATE}lo"', "$.words[0].text"),
        ('"voice": "en"', f'"voice": "en{SURROGATE}"', "$.engine.voice"),
        ('"voice": "en"', f'"voice": "en", "{SURROGATE}": "x"', "$.engine"),
        ('"duration_ms": 120}', f'"duration_ms": 120, "mnemonic": "{SURROGATE}"}}', ".mnemonic"),
    ],
)
def test_a_lone_surrogate_in_a_timeline_is_refused_where_it_is(old: str, new: str, where: str) -> None:
    text = _timeline_text()
    assert old in text
    with pytest.raises(InputError, match="lone surrogate U\\+D800") as info:
        timeline_from_json(text.replace(old, new, 1), "t.json")
    assert info.value.source == "t.json" and where in info.value.message, info.value


def test_a_surrogate_pair_is_one_character_and_reads() -> None:
    text = _timeline_text().replace('"text": "Hello"', '"text": "Hello\\ud83d\\ude00"', 1)
    assert timeline_from_json(text).words[0].text == "Hello\U0001f600"


def test_encode_timing_with_a_lone_surrogate(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Before: UnicodeEncodeError: 'utf-8' codec can't encode character '\ud800' (a traceback, in the TTSI encoder).
    monkeypatch.chdir(tmp_path)
    Path("s.txt").write_text(SCRIPT_TEXT, encoding="utf-8")
    Path("t.json").write_text(_timeline_text().replace('"symbol": "ə"', f'"symbol": "{SURROGATE}"', 1))
    code, err = _cli(["encode", "s.txt", "--timing", "t.json", "-o", "o.mp4"])
    assert code == 1, err
    assert err.startswith("mpeg4fa: t.json: $.phonemes[1].symbol: expected text, found a lone surrogate"), err
    assert not Path("o.mp4").exists()
    Path("t.json").write_text(_timeline_text())  # the same timeline without it encodes
    assert _cli(["encode", "s.txt", "--timing", "t.json", "-o", "o.mp4"])[0] == 0


@pytest.mark.parametrize(
    ("fmt", "doc", "line"),
    [
        ("polly", f'{{"time":0,"type":"viseme","value":"p"}}\n{{"time":5,"type":"viseme","value":"{SURROGATE}"}}', 2),
        ("rhubarb", f'{{"mouthCues": [{{"start": 0, "end": 0.2, "value": "{SURROGATE}"}}]}}', None),
    ],
)
def test_a_lone_surrogate_in_an_imported_timing(fmt: str, doc: str, line: int | None) -> None:
    with pytest.raises(InputError, match="lone surrogate") as info:
        import_timing(fmt, doc, source=f"x.{fmt}")
    assert (info.value.source, info.value.line) == (f"x.{fmt}", line)


def test_a_lone_surrogate_in_the_m4fa_speech() -> None:
    doc = json.loads(VttsParams().to_bytes())
    doc["speech"] = {"voice": "en\ud800"}
    with pytest.raises(InputError, match="lone surrogate") as info:
        VttsParams.from_bytes(json.dumps(doc).encode(), "f.mp4", MP4_LOCATION)
    assert info.value.path == (*MP4_LOCATION, "speech", "voice")


# -- the suite loader -----------------------------------------------------------------------------------

VECTOR: dict[str, Any] = {
    "name": "v",
    "description": "",
    "input_file": "v.fba",
    "input_md5": "0" * 32,
    "result": {"fap": "0" * 32, "vtts": None},
    "features": ["a"],
    "clauses": [],
    "speech": None,
    "needs_speech": False,
    "reject": None,
}


def _suite(tmp_path: Path, doc: Any = None, text: str | None = None) -> Path:
    path = tmp_path / "s.json"
    path.write_text(text if text is not None else json.dumps(doc), encoding="utf-8")
    return path


def _with(key: str, value: Any) -> dict[str, Any]:
    return {"name": "s", "test_vectors": [{**VECTOR, key: value}]}


@pytest.mark.parametrize(
    ("doc", "where"),
    [
        ([1], "$: expected an object"),
        ({"name": "s"}, "$: missing key 'test_vectors'"),
        ({"name": "s", "test_vectors": 5}, "$.test_vectors: expected a list"),
        ({"name": 5, "test_vectors": []}, "$.name: expected a string"),
        ({"name": "s", "test_method": "sha1", "test_vectors": []}, "$.test_method: expected 'md5'"),
        ({"name": "s", "test_vectors": [7]}, "$.test_vectors[0]: expected an object"),
        (_with("result", ["abc"]), "$.test_vectors[0].result: expected an object"),  # dict() raised ValueError
        (_with("result", {"fap": 5}), "$.test_vectors[0].result.fap: expected a string"),
        (_with("result", {"other": None}), "$.test_vectors[0].result: expected the paths fap, vtts, vtts_tts"),
        (_with("features", "ab"), "$.test_vectors[0].features: expected a list of strings"),
        (_with("clauses", [1]), "$.test_vectors[0].clauses[0]: expected a string"),
        (_with("speech", {"engine": 1}), "$.test_vectors[0].speech.engine: expected a string"),
        (_with("speech", []), "$.test_vectors[0].speech: expected an object"),
        (_with("needs_speech", "yes"), "$.test_vectors[0].needs_speech: expected true or false"),
        (_with("input_md5", None), "$.test_vectors[0].input_md5: expected a string"),
        (_with("name", "a\ud800"), "$.test_vectors[0].name: expected text, found a lone surrogate"),
        (_with("input_file", "a\x00b"), "$.test_vectors[0].input_file: expected a file name"),
    ],
)
def test_a_suite_of_the_wrong_shape(tmp_path: Path, doc: Any, where: str) -> None:
    path = _suite(tmp_path, doc)
    with pytest.raises(InputError) as info:
        load_suite(path)
    assert info.value.source == str(path)
    assert info.value.message.startswith(f"not a conformance suite: {where}"), info.value


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[" * 100_000, "nested too deeply"),
        ('{"name": "s", "name": "t", "test_vectors": []}', "found 'name' twice"),
        ('{"name": "s",\n "test_vectors": [}', "Expecting value"),
        ('{"name": "s", "test_vectors": [], "x": NaN}', "NaN"),
    ],
)
def test_a_suite_that_is_not_json_mpeg4fa_reads(tmp_path: Path, text: str, message: str) -> None:
    path = _suite(tmp_path, text=text)
    with pytest.raises(InputError, match=message) as info:
        load_suite(path)
    assert info.value.source == str(path)


def test_a_suite_that_is_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "s.json"
    path.write_bytes(b'{"name": "\xff"}')
    with pytest.raises(InputError, match="expected UTF-8, found byte 0xff at byte 10") as info:
        load_suite(path)
    assert (info.value.source, info.value.byte) == (str(path), 10)


def test_conform_suite_on_bad_suites(tmp_path: Path) -> None:
    for name, text in [
        ("deep.json", "[" * 100_000),
        ("types.json", json.dumps(_with("result", ["abc"]))),
        ("nul.json", json.dumps(_with("input_file", "a\x00b"))),
    ]:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        code, err = _cli(["conform", "--suite", str(path)])
        assert code == 1, err
        assert err.startswith(f"mpeg4fa: {path}: not a conformance suite: "), err
        assert "Traceback" not in err


def test_a_good_suite_still_loads(tmp_path: Path) -> None:
    suite = load_suite(_suite(tmp_path, {"name": "s", "test_vectors": [VECTOR]}))
    assert suite.vectors[0].to_json() == VECTOR


# -- every error names its file -----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("fmt", "data"),
    [
        ("fap", b"2.1 x 25 1\nbad\n"),
        ("fap", b"\xff"),
        ("csv", b"frame,nope\n"),
        ("json", b'{"format": "mpeg4fa-fap-table", "version": 1, "num_frames": 1, "frames": [{"x": 1}]}'),
        ("json", b"{"),
        ("npz", b"PK not a zip"),
        ("npz", _npz_with("values.npy", _npy(b"{'descr': '''"))),
    ],
)
def test_table_errors_name_their_file(tmp_path: Path, fmt: str, data: bytes) -> None:
    path = tmp_path / f"t.{fmt}"
    path.write_bytes(data)
    code, err = _cli(["convert", str(path), "-o", str(tmp_path / "o.csv")])
    assert code == 1 and err.startswith(f"mpeg4fa: {path}"), err


def test_reader_errors_name_their_file(tmp_path: Path) -> None:
    timeline = tmp_path / "t.json"
    timeline.write_text('{"format": "mpeg4fa-timing", "version": 1, "duration_ms": "x"}')
    script = tmp_path / "s.txt"
    script.write_text("Hi.")
    code, err = _cli(["animate", str(script), "--timing", str(timeline), "-o", str(tmp_path / "o.fap")])
    assert code == 1 and err.startswith(f"mpeg4fa: {timeline}: $.duration_ms: "), err
    # a frame budget error of the converter names the timeline file
    timeline.write_text('{"format": "mpeg4fa-timing", "version": 1, "duration_ms": 86400000}')
    code, err = _cli(["animate", str(script), "--timing", str(timeline), "-o", str(tmp_path / "o.fap")])
    assert code == 1 and err.startswith(f"mpeg4fa: {timeline}: 86400000 ms at 25 fps"), err
    with pytest.raises(InputError) as info:
        VttsParams.from_bytes(b"{}", "f.mp4", MP4_LOCATION)
    assert info.value.source == "f.mp4"
