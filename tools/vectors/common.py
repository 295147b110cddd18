"""What the vector generators share: paths, the registries, the vocabulary, script encoding (tools/gen_vectors.py)."""

from __future__ import annotations

import csv
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from mpeg4fa.codecs.fba import EncoderOptions
from mpeg4fa.codecs.ttsi import TtsiOptions
from mpeg4fa.converter import ConverterOptions
from mpeg4fa.script import read_script
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.vtts.encoder import Encoded, VttsOptions, encode_script, flexmux_bytes, mp4_bytes

ROOT = Path(__file__).resolve().parents[2]
CONF = ROOT / "conformance"
SCRIPTS, VECTORS, TABLES, SUITES = CONF / "scripts", CONF / "vectors", CONF / "tables", CONF / "suites"
NEGATIVES, RAW_TTSI = CONF / "negative", CONF / "ttsi"
"""Negative vectors and raw .ttsi vectors live apart from vectors/, whose every file holds a valid FAP stream
(other tests read them all as such)."""
FEATURES, README = CONF / "features.csv", CONF / "README.md"
CONTAINER_FEATURES = {".mp4": "MP4", ".m4fx": "FlexMux", ".fba": "raw .fba", ".ttsi": "raw .ttsi"}
"""The systems feature each input kind gets without asking."""


def vocabulary() -> dict[str, str]:
    """conformance/features.csv: feature -> group (the lines starting with # are comments)."""
    lines = [line for line in FEATURES.read_text(encoding="utf-8").splitlines() if not line.startswith("#")]
    return {row["feature"]: row["group"] for row in csv.DictReader(lines)}


@dataclass
class Made:
    data: bytes
    suffix: str
    features: list[str]
    clauses: list[str]
    speech: dict[str, str] | None = None
    needs_speech: bool = False
    extra: dict[str, str] = field(default_factory=dict)
    table: FapTable | None = None  # what a lossless vector must decode to
    reject: dict[str, str] | None = None  # a negative vector: the error and the syntax element
    detail: str = ""  # appended to the description: the exact change of a negative vector


Generator = Callable[[], Made]
VTTS: dict[str, Generator] = {}
FAP: dict[str, Generator] = {}
NEGATIVE: dict[str, Generator] = {}


def vtts(fn: Generator) -> Generator:
    VTTS[fn.__name__] = fn
    return fn


def fap(fn: Generator) -> Generator:
    FAP[fn.__name__] = fn
    return fn


def negative(fn: Generator) -> Generator:
    NEGATIVE[fn.__name__] = fn
    return fn


def _encoded(name: str, options: VttsOptions | None = None) -> Encoded:
    return encode_script(read_script(str(SCRIPTS / name)), options or VttsOptions())


def _speech(encoded: Encoded) -> dict[str, str]:
    assert encoded.timeline is not None
    engine = encoded.timeline.engine
    return {"engine": engine["name"], "version": engine["version"], "voice": engine["voice"]}


def _script(
    name: str, options: VttsOptions | None = None, container: str = "mp4", fba_entry: str = "mp4v"
) -> tuple[bytes, dict[str, str]]:
    encoded = _encoded(name, options)
    data = mp4_bytes(encoded, fba_entry) if container == "mp4" else flexmux_bytes(encoded)
    return data, _speech(encoded)


def _options(**kw: object) -> VttsOptions:
    conv = {k: kw.pop(k) for k in ("fps", "transition", "lam") if k in kw}
    fba = {
        k: kw.pop(k)
        for k in list(kw)
        if k in ("fap_quant", "intra_period", "skip_frames", "time_codes", "partial_mask_type")
    }
    ttsi = {
        k: kw.pop(k) for k in list(kw) if k in ("prosody", "lip_shapes", "language", "gender", "age", "speech_rate")
    }
    return VttsOptions(converter=ConverterOptions(**conv), fba=EncoderOptions(**fba), ttsi=TtsiOptions(**ttsi), **kw)  # type: ignore[arg-type]
