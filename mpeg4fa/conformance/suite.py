"""Conformance suites (fluster-shaped JSON) and their runner.

A suite file: ``{"name", "description", "codec", "test_method": "md5", "test_vectors": [...]}``; each vector:
``{"name", "description", "input_file" (relative to the suite file), "input_md5", "result": {"fap": md5,
"vtts": md5 or null, "vtts_tts": md5 or null}, "features": [...], "clauses": [...], "speech": {engine,
version, voice} or null, "needs_speech": bool, "reject": null or {"error": class name, "path": syntax
element}}``.  ``result`` holds the MD5 of each path's canonical output (compare.py): ``fap`` the FAP stream,
``vtts`` the VTTS path timed as the container allows (its timeline stream, else the decoder's TTS),
``vtts_tts`` the VTTS path timed by the decoder's own TTS (the paper's receiver).  A vector passes when its
input is unchanged, every path's MD5 is the expected one and the paths' tables are identical.  A negative
vector (``reject``) passes when the decoder refuses it with that error (a subclass counts), at a location
whose syntax path names that element.  Expected results change only through :func:`update_suite` (``mpeg4fa conform
--update`` / ``tools/update_results.py``), which says what it changes; tests never rewrite them.
"""

from __future__ import annotations

import enum
import fnmatch
import json
import time
from dataclasses import dataclass, field, replace
from fractions import Fraction
from pathlib import Path
from typing import Any

from ..bits import EndOfStream
from ..errors import InputError, Mpeg4faError, UnsupportedError
from ..fileio import read_input_bytes, write_output_bytes
from ..numtext import NumberError, load_json, shown
from ..strictjson import DuplicateKey, lone_surrogate, unique_keys
from ..table.fap_table import FapTable
from .compare import Comparison, canonical_md5, compare_tables, md5_of

__all__ = [
    "PATHS",
    "Result",
    "Suite",
    "Vector",
    "VectorOutcome",
    "decode_paths",
    "load_suite",
    "run_suite",
    "run_vector",
    "save_suite",
    "update_suite",
]


PATHS = ("fap", "vtts", "vtts_tts")
"""The decoding paths a vector's ``result`` names (module docstring)."""
_ERRORS = {cls.__name__: cls for cls in (Mpeg4faError, InputError, UnsupportedError, EndOfStream)}
"""The errors a negative vector may expect (a subclass of the one named counts)."""


class Result(enum.Enum):
    PASS = "pass"
    FAIL = "fail"
    ERROR = "error"
    NOT_SUPPORTED = "not supported"


@dataclass(frozen=True)
class Vector:
    name: str
    description: str
    input_file: str
    input_md5: str
    result: dict[str, str | None]
    features: tuple[str, ...] = ()
    clauses: tuple[str, ...] = ()
    speech: dict[str, str] | None = None
    needs_speech: bool = False
    reject: dict[str, str] | None = None  # a negative vector: the error ("error") and its syntax element ("path")

    def to_json(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "description": self.description,
            "input_file": self.input_file,
            "input_md5": self.input_md5,
            "result": dict(self.result),
            "features": list(self.features),
            "clauses": list(self.clauses),
            "speech": self.speech,
            "needs_speech": self.needs_speech,
            "reject": self.reject,
        }


@dataclass(frozen=True)
class Suite:
    name: str
    description: str
    vectors: tuple[Vector, ...]
    path: Path = field(default=Path("."), compare=False)
    codec: str = "MPEG-4 FBA + TTSI (VTTS)"
    test_method: str = "md5"

    def to_json(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "codec": self.codec,
            "description": self.description,
            "test_method": self.test_method,
            "test_vectors": [v.to_json() for v in self.vectors],
        }

    def input_path(self, vector: Vector) -> Path:
        return (self.path.parent / vector.input_file).resolve()


def load_suite(path: str | Path) -> Suite:
    """Read a suite file, checking every key's type where it is (errors give the file and the JSON path).

    Raises:
        InputError: not UTF-8 JSON with unique keys, nested too deeply, a missing key, a value of the wrong
            type, a lone surrogate in a string, or a test method other than md5.
    """
    p = Path(path)
    source = str(p)
    data = read_input_bytes(p)
    try:
        doc = load_json(data.decode("utf-8"), object_pairs_hook=unique_keys)
    except UnicodeDecodeError as e:
        raise InputError(
            f"not a conformance suite: expected UTF-8, found byte 0x{data[e.start]:02x} at byte {e.start}",
            source=source,
            bit=8 * e.start,
        ) from None
    except json.JSONDecodeError as e:
        raise InputError(f"not a conformance suite: {e.msg}", source=source, line=e.lineno, column=e.colno) from None
    except NumberError as e:
        raise InputError(
            f"not a conformance suite: the number {shown(e.text)}: {e.reason}",
            source=source,
            line=e.line,
            column=e.column,
        ) from None
    except DuplicateKey as e:
        raise InputError(
            f"not a conformance suite: expected each key once in an object, found {shown(e.key)} twice",
            source=source,
        ) from None
    except RecursionError:
        raise InputError("not a conformance suite: JSON nested too deeply", source=source) from None
    return _SuiteReader(source).suite(doc, p)


class _SuiteReader:
    """Typed access to a parsed suite, with the JSON path in every error."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, where: str, message: str) -> InputError:
        return InputError(f"not a conformance suite: {where}: {message}", source=self.source)

    def obj(self, value: Any, where: str) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(where, f"expected an object, found {_kind(value)}")
        return value

    def text(self, value: Any, where: str) -> str:
        if not isinstance(value, str):
            raise self.fail(where, f"expected a string, found {_kind(value)}")
        bad = lone_surrogate(value)
        if bad is not None:
            raise self.fail(where, f"expected text, found a lone surrogate U+{ord(value[bad]):04X} at character {bad}")
        return value

    def key(self, obj: dict[str, Any], key: str, where: str) -> Any:
        if key not in obj:
            raise self.fail(where, f"missing key {key!r}")
        return obj[key]

    def texts(self, value: Any, where: str) -> tuple[str, ...]:
        if not isinstance(value, list):
            raise self.fail(where, f"expected a list of strings, found {_kind(value)}")
        return tuple(self.text(item, f"{where}[{k}]") for k, item in enumerate(value))

    def suite(self, doc: Any, path: Path) -> Suite:
        top = self.obj(doc, "$")
        method = self.text(top.get("test_method", "md5"), "$.test_method")
        if method != "md5":
            raise self.fail("$.test_method", f"expected 'md5' (this runner compares md5), found {shown(method)}")
        rows = self.key(top, "test_vectors", "$")
        if not isinstance(rows, list):
            raise self.fail("$.test_vectors", f"expected a list of vectors, found {_kind(rows)}")
        vectors = tuple(self.vector(self.obj(v, f"$.test_vectors[{k}]"), k) for k, v in enumerate(rows))
        return Suite(
            self.text(self.key(top, "name", "$"), "$.name"),
            self.text(top.get("description", ""), "$.description"),
            vectors,
            path,
            self.text(top.get("codec", ""), "$.codec"),
            "md5",
        )

    def vector(self, v: dict[str, Any], k: int) -> Vector:
        where = f"$.test_vectors[{k}]"
        result = self.obj(self.key(v, "result", where), f"{where}.result")
        for name, md5 in result.items():
            if name not in PATHS:
                raise self.fail(f"{where}.result", f"expected the paths {', '.join(PATHS)}, found {shown(name)}")
            if md5 is not None:
                self.text(md5, f"{where}.result.{name}")
        speech = v.get("speech")
        if speech is not None:
            speech = {
                self.text(key, f"{where}.speech"): self.text(value, f"{where}.speech.{key}")
                for key, value in self.obj(speech, f"{where}.speech").items()
            }
        needs_speech = v.get("needs_speech", False)
        if not isinstance(needs_speech, bool):
            raise self.fail(f"{where}.needs_speech", f"expected true or false, found {_kind(needs_speech)}")
        reject = v.get("reject")
        if reject is not None:
            reject = {
                self.text(key, f"{where}.reject"): self.text(value, f"{where}.reject.{key}")
                for key, value in self.obj(reject, f"{where}.reject").items()
            }
            if reject.get("error") not in _ERRORS:
                raise self.fail(
                    f"{where}.reject.error",
                    f"expected one of {', '.join(_ERRORS)}, found {shown(str(reject.get('error')))}",
                )
        input_file = self.text(self.key(v, "input_file", where), f"{where}.input_file")
        if not input_file or "\x00" in input_file:  # open() raises ValueError on a NUL
            raise self.fail(f"{where}.input_file", f"expected a file name, found {shown(input_file)}")
        return Vector(
            self.text(self.key(v, "name", where), f"{where}.name"),
            self.text(v.get("description", ""), f"{where}.description"),
            input_file,
            self.text(self.key(v, "input_md5", where), f"{where}.input_md5"),
            dict(result),
            self.texts(v.get("features", []), f"{where}.features"),
            self.texts(v.get("clauses", []), f"{where}.clauses"),
            speech,
            needs_speech,
            reject,
        )


def _kind(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return f"a string {shown(value)}"
    return "an object" if isinstance(value, dict) else "a list"


def save_suite(suite: Suite, path: str | Path | None = None) -> None:
    data = json.dumps(suite.to_json(), indent=1, ensure_ascii=False) + "\n"
    write_output_bytes(path or suite.path, data.encode("utf-8"))


@dataclass(frozen=True)
class Decoded:
    fap_md5: str | None
    vtts_md5: str | None
    comparison: Comparison | None  # fap vs vtts, when both exist
    notes: tuple[str, ...] = ()
    fap_table: FapTable | None = field(default=None, compare=False)
    vtts_table: FapTable | None = field(default=None, compare=False)
    vtts_tts_md5: str | None = None
    vtts_tts_table: FapTable | None = field(default=None, compare=False)
    carried: bool = False  # the VTTS path's timing came from the container (its timeline stream, 0.1 prosody)

    def md5(self, path: str) -> str | None:
        return {"fap": self.fap_md5, "vtts": self.vtts_md5, "vtts_tts": self.vtts_tts_md5}[path]

    def table(self, path: str) -> FapTable | None:
        return {"fap": self.fap_table, "vtts": self.vtts_table, "vtts_tts": self.vtts_tts_table}[path]


def decode_paths(data: bytes, source: str, *, speech: bool = True) -> Decoded:
    """Decode an input (an MP4 file, a FlexMux stream, a raw .fba or a raw .ttsi) along every path it has and
    take the canonical MD5s (``vtts_tts`` only with ``speech``; when the input carries no timeline it is the
    ``vtts`` path itself).

    Raises:
        Mpeg4faError: the input does not decode.
    """
    from ..codecs import sniff
    from ..codecs.fba import decode
    from ..systems import container_kind
    from ..vtts.decoder import demux, fap_path, vtts_path

    if container_kind(data) is None:
        kind = sniff(data)
        if kind == "ttsi":
            return _decode_raw_ttsi(data, source, speech=speech)
        if kind != "fba":
            raise InputError(
                "a conformance input is an MP4 file, a FlexMux stream, a raw .fba stream or a raw .ttsi file",
                source=source,
            )
        table = decode(data, source=source).table
        return Decoded(canonical_md5(table), None, None, fap_table=table)
    demuxed = demux(data, source)
    fap = fap_path(demuxed) if demuxed.fba_config is not None else None
    if demuxed.ttsi_config is None:
        assert fap is not None
        return Decoded(canonical_md5(fap.table), None, None, fap_table=fap.table)
    vtts = vtts_path(demuxed, fap=fap, speech=speech)
    carried = vtts.timing != "tts"
    own = vtts_path(demuxed, fap=fap, timing="tts") if speech and carried else (None if carried else vtts)
    comparison = compare_tables(fap.table, vtts.table) if fap is not None else None
    fap_md5 = canonical_md5(fap.table) if fap else None
    return Decoded(
        fap_md5,
        canonical_md5(vtts.table),
        comparison,
        (*vtts.notes, *(own.notes if own is not None and own is not vtts else ())),
        fap.table if fap else None,
        vtts.table,
        canonical_md5(own.table) if own is not None else None,
        own.table if own is not None else None,
        carried,
    )


def _decode_raw_ttsi(data: bytes, source: str, *, speech: bool) -> Decoded:
    """The VTTS path of a raw ``.ttsi`` file, as ``mpeg4fa decode`` takes it: no FAP stream, no timeline, no
    encoder parameters, so the decoder's TTS times it and the converter runs with its defaults at 25 fps.

    Raises:
        InputError: a malformed file, or ``speech`` off (nothing else can time the text).
    """
    from ..codecs.ttsi.rawfile import read_ttsi_file
    from ..converter import ConverterOptions
    from ..systems import AccessUnit
    from ..vtts.decoder import Demuxed, vtts_path
    from ..vtts.params import VttsParams

    raw = read_ttsi_file(data, source)
    units = tuple(
        AccessUnit("ttsi", u.start_ms, u.start_ms, u.duration_ms, Fraction(1, 1000), True, u.payload)
        for u in raw.access_units
    )
    demuxed = Demuxed(
        "ttsi", source, ttsi_config=raw.config, ttsi_units=units, params=VttsParams(ConverterOptions(fps=Fraction(25)))
    )
    vtts = vtts_path(demuxed, speech=speech)
    md5 = canonical_md5(vtts.table)
    return Decoded(None, md5, None, tuple(vtts.notes), None, vtts.table, md5, vtts.table)


@dataclass(frozen=True)
class VectorOutcome:
    vector: Vector
    result: Result
    seconds: float
    message: str = ""
    decoded: Decoded | None = None


def _engine_ok(vector: Vector) -> str | None:
    """Why this machine cannot reproduce a vector that needs the encoder's TTS, or None."""
    if not vector.needs_speech or vector.speech is None:
        return None
    from ..speech import engine_info

    info = engine_info()
    if (vector.speech.get("engine"), vector.speech.get("version")) != (info.name, info.version):
        return (
            f"needs {vector.speech.get('engine')} {vector.speech.get('version')} (voice "
            f"{vector.speech.get('voice')}); this machine has {info.name} {info.version}"
        )
    return None


def _rejected(vector: Vector, error: Mpeg4faError) -> str | None:
    """Why ``error`` is not the rejection ``vector`` expects, or None."""
    assert vector.reject is not None
    want = _ERRORS[vector.reject["error"]]
    if not isinstance(error, want):
        return f"rejected with {type(error).__name__}, expected {want.__name__}: {str(error).splitlines()[0]}"
    element = vector.reject.get("path")
    where = " -> ".join(getattr(error, "path", None) or [])
    if element and element not in where:
        return f"rejected at {where or 'no syntax path'}, expected at {element}: {str(error).splitlines()[0]}"
    return None


def run_vector(suite: Suite, vector: Vector, *, speech: bool = True) -> VectorOutcome:
    started = time.perf_counter()

    def done(result: Result, message: str = "", decoded: Decoded | None = None) -> VectorOutcome:
        return VectorOutcome(vector, result, time.perf_counter() - started, message, decoded)

    if vector.needs_speech and not speech:
        return done(Result.NOT_SUPPORTED, "needs the speech engine (the container carries no timeline)")
    why = _engine_ok(vector)
    if why and vector.needs_speech:
        return done(Result.NOT_SUPPORTED, why)
    own = speech and not why  # the decoder's own TTS can reproduce the encoder's
    try:
        data = read_input_bytes(suite.input_path(vector))
        if md5_of(data) != vector.input_md5:
            return done(Result.FAIL, f"input MD5 {md5_of(data)} differs from the suite's {vector.input_md5}")
        decoded = decode_paths(data, vector.input_file, speech=own)
    except Mpeg4faError as e:
        if vector.reject is not None:
            wrong = _rejected(vector, e)
            return done(Result.FAIL if wrong else Result.PASS, wrong or f"rejected: {str(e).splitlines()[0]}")
        return done(Result.ERROR, str(e).splitlines()[0])
    if vector.reject is not None:
        return done(Result.FAIL, f"decoded, but should be rejected with {vector.reject['error']}", decoded)
    problems, skipped = [], []
    for path in PATHS:
        want, got = vector.result.get(path), decoded.md5(path)
        if path == "vtts_tts" and got is None and want is not None:
            skipped.append(f"vtts_tts not checked ({why or 'speech is off'})")
        elif want != got:
            problems.append(f"{path} MD5 {got} expected {want}")
    if decoded.comparison is not None and not decoded.comparison.identical:
        problems.append("the paths differ: " + decoded.comparison.report())
    if decoded.fap_table is not None and decoded.vtts_tts_table is not None:
        own_comparison = compare_tables(decoded.fap_table, decoded.vtts_tts_table)
        if not own_comparison.identical:
            problems.append("the FAP path and the decoder's own TTS differ: " + own_comparison.report())
    return done(Result.FAIL if problems else Result.PASS, "; ".join(problems or skipped), decoded)


def run_suite(suite: Suite, pattern: str | None = None, *, speech: bool = True) -> list[VectorOutcome]:
    chosen = [v for v in suite.vectors if pattern is None or fnmatch.fnmatch(v.name, f"*{pattern}*")]
    return [run_vector(suite, v, speech=speech) for v in chosen]


def update_suite(suite: Suite, *, speech: bool = True, log: list[str] | None = None) -> Suite:
    """Recompute every vector's input MD5 and expected results from this decoder; say each change."""
    log = log if log is not None else []
    vectors = []
    for v in suite.vectors:
        data = read_input_bytes(suite.input_path(v))
        if v.reject is not None:
            new = replace(v, input_md5=md5_of(data))
        else:
            decoded = decode_paths(data, v.input_file, speech=speech)
            new = replace(v, input_md5=md5_of(data), result={p: decoded.md5(p) for p in PATHS})
        if new != v:
            log.append(f"{v.name}: input {v.input_md5} -> {new.input_md5}; result {v.result} -> {new.result}")
        vectors.append(new)
    return replace(suite, vectors=tuple(vectors))
