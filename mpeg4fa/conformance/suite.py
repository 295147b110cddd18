"""Conformance suites (fluster-shaped JSON) and their runner.

A suite file: ``{"name", "description", "codec", "test_method": "md5", "test_vectors": [...]}``; each vector:
``{"name", "description", "input_file" (relative to the suite file), "input_md5", "result": {"fap": md5,
"vtts": md5 or null}, "features": [...], "clauses": [...], "speech": {engine, version, voice} or null,
"needs_speech": bool}``.  ``result`` holds the MD5 of each path's canonical output (compare.py).  A vector
passes when its input is unchanged, every path's MD5 is the expected one and, for VTTS vectors, the two
paths' tables are identical.  Expected results change only through :func:`update_suite` (``mpeg4fa conform
--update`` / ``tools/update_results.py``), which says what it changes; tests never rewrite them.
"""

from __future__ import annotations

import enum
import fnmatch
import json
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ..errors import InputError, Mpeg4faError
from ..fileio import read_input_bytes, write_output_bytes
from ..numtext import NumberError, load_json, shown
from .compare import Comparison, canonical_md5, compare_tables, md5_of

__all__ = [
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
    """Read a suite file.

    Raises:
        InputError: not JSON, or a vector without its required keys.
    """
    p = Path(path)
    try:
        doc = load_json(read_input_bytes(p).decode("utf-8"))
        vectors = tuple(
            Vector(
                v["name"],
                v.get("description", ""),
                v["input_file"],
                v["input_md5"],
                dict(v["result"]),
                tuple(v.get("features", ())),
                tuple(v.get("clauses", ())),
                v.get("speech"),
                bool(v.get("needs_speech", False)),
            )
            for v in doc["test_vectors"]
        )
        if doc.get("test_method", "md5") != "md5":
            raise InputError(f"test_method {doc['test_method']!r}: this runner compares md5", source=str(p))
        return Suite(doc["name"], doc.get("description", ""), vectors, p, doc.get("codec", ""), "md5")
    except NumberError as e:
        raise InputError(
            f"not a conformance suite: the number {shown(e.text)}: {e.reason}",
            source=str(p),
            line=e.line,
            column=e.column,
        ) from None
    except (UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError, AttributeError) as e:
        raise InputError(f"not a conformance suite: {type(e).__name__}: {e}", source=str(p)) from None


def save_suite(suite: Suite, path: str | Path | None = None) -> None:
    data = json.dumps(suite.to_json(), indent=1, ensure_ascii=False) + "\n"
    write_output_bytes(path or suite.path, data.encode("utf-8"))


@dataclass(frozen=True)
class Decoded:
    fap_md5: str | None
    vtts_md5: str | None
    comparison: Comparison | None  # fap vs vtts, when both exist
    notes: tuple[str, ...] = ()


def decode_paths(data: bytes, source: str, *, speech: bool = True) -> Decoded:
    """Decode an input along every path it has and take the canonical MD5s.

    Raises:
        Mpeg4faError: the input does not decode.
    """
    from ..codecs import sniff
    from ..codecs.fba import decode
    from ..vtts.decoder import container_kind, demux, fap_path, vtts_path

    if container_kind(data) is None:
        if sniff(data) != "fba":
            raise InputError("a conformance input is an MP4 file, a FlexMux stream or a raw .fba stream", source=source)
        return Decoded(canonical_md5(decode(data, source=source).table), None, None)
    demuxed = demux(data, source)
    fap = fap_path(demuxed) if demuxed.fba_config is not None else None
    if demuxed.ttsi_config is None:
        assert fap is not None
        return Decoded(canonical_md5(fap.table), None, None)
    vtts = vtts_path(demuxed, fap=fap, speech=speech)
    comparison = compare_tables(fap.table, vtts.table) if fap is not None else None
    return Decoded(canonical_md5(fap.table) if fap else None, canonical_md5(vtts.table), comparison, vtts.notes)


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


def run_vector(suite: Suite, vector: Vector, *, speech: bool = True) -> VectorOutcome:
    started = time.perf_counter()

    def done(result: Result, message: str = "", decoded: Decoded | None = None) -> VectorOutcome:
        return VectorOutcome(vector, result, time.perf_counter() - started, message, decoded)

    if vector.needs_speech and not speech:
        return done(Result.NOT_SUPPORTED, "needs the speech engine (no prosody in the stream)")
    why = _engine_ok(vector)
    if why:
        return done(Result.NOT_SUPPORTED, why)
    try:
        data = read_input_bytes(suite.input_path(vector))
        if md5_of(data) != vector.input_md5:
            return done(Result.FAIL, f"input MD5 {md5_of(data)} differs from the suite's {vector.input_md5}")
        decoded = decode_paths(data, vector.input_file, speech=speech)
    except Mpeg4faError as e:
        return done(Result.ERROR, str(e).splitlines()[0])
    problems = []
    for path, got in (("fap", decoded.fap_md5), ("vtts", decoded.vtts_md5)):
        want = vector.result.get(path)
        if want != got:
            problems.append(f"{path} MD5 {got} expected {want}")
    if decoded.comparison is not None and not decoded.comparison.identical:
        problems.append("the paths differ: " + decoded.comparison.report())
    return done(Result.FAIL if problems else Result.PASS, "; ".join(problems), decoded)


def run_suite(suite: Suite, pattern: str | None = None, *, speech: bool = True) -> list[VectorOutcome]:
    chosen = [v for v in suite.vectors if pattern is None or fnmatch.fnmatch(v.name, f"*{pattern}*")]
    return [run_vector(suite, v, speech=speech) for v in chosen]


def update_suite(suite: Suite, *, speech: bool = True, log: list[str] | None = None) -> Suite:
    """Recompute every vector's input MD5 and expected results from this decoder; say each change."""
    log = log if log is not None else []
    vectors = []
    for v in suite.vectors:
        data = read_input_bytes(suite.input_path(v))
        decoded = decode_paths(data, v.input_file, speech=speech)
        new = replace(v, input_md5=md5_of(data), result={"fap": decoded.fap_md5, "vtts": decoded.vtts_md5})
        if new != v:
            log.append(f"{v.name}: input {v.input_md5} -> {new.input_md5}; result {v.result} -> {new.result}")
        vectors.append(new)
    return replace(suite, vectors=tuple(vectors))
