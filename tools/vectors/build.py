"""Building, checking and writing the vectors and suites, and the README table (see tools/gen_vectors.py)."""

from __future__ import annotations

import sys
from pathlib import Path

from mpeg4fa.codecs.fba.inspect import inspect
from mpeg4fa.conformance import Result, Suite, Vector, compare_tables, decode_paths, md5_of, run_suite, save_suite
from mpeg4fa.conformance.suite import PATHS
from mpeg4fa.systems import container_kind
from mpeg4fa.table.fap_table import FapTable, field_slice
from mpeg4fa.vtts.decoder import demux

from . import fap_vectors, negative_vectors, vtts_vectors  # noqa: F401  (the generators register themselves)
from .common import (
    CONF,
    CONTAINER_FEATURES,
    FAP,
    FEATURES,
    NEGATIVE,
    NEGATIVES,
    RAW_TTSI,
    README,
    SUITES,
    TABLES,
    VECTORS,
    VTTS,
    Generator,
    Made,
    vocabulary,
)


# -- building, checking and writing -------------------------------------------------------------------------
def _fba_stream(data: bytes) -> bytes | None:
    if container_kind(data) is None:
        return data if data[:4] != b"TTSI" else None
    return demux(data, "vector").fba_stream


def _check(name: str, made: Made, table: FapTable | None) -> list[str]:
    """Tags checked against the stream: why each one is wrong (empty when all hold)."""
    wrong: list[str] = []
    tags = set(made.features)
    stream = _fba_stream(made.data)
    values: dict[str, set[int | str]] = {}
    if stream is not None:
        for e in inspect(stream).elements:
            values.setdefault(e.name, set()).add(e.value)
    syntax = {
        "time codes": ("is_time_code", 1),
        "skip frames": ("skip_frames", 1),
        "long skip run": ("number_of_frames_to_skip", 15),
        **{f"fap_mask_type {n}": ("fap_mask_type", n) for n in range(4)},
        **{f"fap_quant {n}": ("fap_quant", n) for n in (0, 1, 2, 5, 8, 31)},
    }
    for tag, (element, value) in syntax.items():
        if tag in tags and value not in values.get(element, set()):
            wrong.append(f"{tag}: no {element} = {value} in the FAP stream")
    if "no skip frames" in tags and 1 in values.get("skip_frames", set()):
        wrong.append("no skip frames: a plane skips frames")
    if "intra period 1" in tags and 0 in values.get("is_intra", set()):
        wrong.append("intra period 1: a P plane")
    if table is not None:
        sent = [set(table.values[table.mask[:, n - 1], field_slice(n).start].tolist()) for n in range(3, 69)]
        if "66 low-level FAPs" in tags and not all(len(v) > 1 for v in sent):
            wrong.append("66 low-level FAPs: a FAP does not move")
        fields = {"viseme_select1": (1, 0), "viseme_select2": (1, 1), "viseme_blend": (1, 2), "viseme_def": (1, 3)}
        fields |= {
            "expression_select1": (2, 0),
            "expression_intensity1": (2, 1),
            "expression_select2": (2, 2),
            "expression_intensity2": (2, 3),
            "init_face": (2, 4),
            "expression_def": (2, 5),
        }
        for tag, (n, k) in fields.items():
            column = table.values[table.mask[:, n - 1], field_slice(n).start + k]
            if tag in tags and len(set(column.tolist())) < 2:
                wrong.append(f"{tag}: takes one value only")
        if "lossless" in tags and (made.table is None or not compare_tables(made.table, table).identical):
            wrong.append("lossless: the decoded table is not the coded one")
    return [f"{name}: {w}" for w in wrong]


def _auto_features(made: Made, table: FapTable | None, carried: bool, known: dict[str, str]) -> list[str]:
    """The features a vector has without asking: its container, its frame rate, its timeline stream."""
    extra = [CONTAINER_FEATURES[made.suffix]]
    if carried and "0.1 prosody coding" not in made.features:
        extra.append("timeline stream")
    if table is not None:
        fps = table.fps if table.fps.denominator in (1, 1001) else f"{float(table.fps):g}"  # 12.5, 30000/1001
        if f"{fps} fps" in known:
            extra.append(f"{fps} fps")
    return [f for f in extra if f not in made.features]


def _vector(name: str, made: Made, result: dict[str, str | None], features: list[str], path: Path) -> Vector:
    doc = " ".join((made_doc(name) + " " + made.detail).split())
    return Vector(
        name,
        doc,
        f"../{path.parent.name}/{path.name}",
        md5_of(made.data),
        result,
        tuple(features),
        tuple(made.clauses),
        made.speech,
        made.needs_speech,
        made.reject,
    )


def made_doc(name: str) -> str:
    gen = {**VTTS, **FAP, **NEGATIVE}[name]
    return (gen.__doc__ or "").strip()


def _build(generators: dict[str, Generator], suite_name: str, description: str, known: dict[str, str]) -> Suite:
    vectors = []
    for name, gen in generators.items():
        made = gen()
        unknown = [f for f in made.features if f not in known]
        if unknown:
            sys.exit(f"gen_vectors: {name}: features not in {FEATURES.name}: {unknown}")
        path = (NEGATIVES if made.reject else RAW_TTSI if made.suffix == ".ttsi" else VECTORS) / f"{name}{made.suffix}"
        if made.reject is not None:
            path.write_bytes(made.data)
            vectors.append(_vector(name, made, {}, [*made.features, CONTAINER_FEATURES[made.suffix]], path))
            print(f"{name:32} {len(made.data):7} bytes  reject {made.reject}")
            continue
        decoded = decode_paths(made.data, name, speech=True)
        if decoded.comparison is not None and not decoded.comparison.identical:
            sys.exit(f"gen_vectors: {name}: the paths differ:\n{decoded.comparison.report()}")
        if decoded.fap_table is not None and decoded.vtts_tts_table is not None:
            own = compare_tables(decoded.fap_table, decoded.vtts_tts_table)
            if not own.identical:
                sys.exit(f"gen_vectors: {name}: the decoder's own TTS differs:\n{own.report()}")
        carried = decoded.vtts_md5 is not None and not made.needs_speech  # a carried timeline: no TTS needed
        if carried and decode_paths(made.data, name, speech=False).vtts_md5 != decoded.vtts_md5:
            sys.exit(f"gen_vectors: {name}: the VTTS path needs the speech engine")
        if decoded.notes and any("fitted" in n for n in decoded.notes):
            sys.exit(f"gen_vectors: {name}: {decoded.notes}")
        table = decoded.fap_table if decoded.fap_table is not None else decoded.vtts_table
        wrong = _check(name, made, table)
        if wrong:
            sys.exit("gen_vectors: " + "; ".join(wrong))
        path.write_bytes(made.data)
        features = [*made.features, *_auto_features(made, table, decoded.carried, known)]
        vectors.append(_vector(name, made, {p: decoded.md5(p) for p in PATHS}, features, path))
        print(f"{name:32} {len(made.data):7} bytes  fap {decoded.fap_md5}  vtts {decoded.vtts_md5}")
    suite = Suite(suite_name, description, tuple(vectors), SUITES / f"{suite_name}.json")
    save_suite(suite)
    return suite


def _selfcheck(suite: Suite) -> None:
    """A suite that must fail: a wrong expected MD5, and an input whose MD5 does not match."""
    from dataclasses import replace

    first, second = suite.vectors[0], suite.vectors[1]
    wrong = replace(first, name=f"{first.name}_wrong_result", result={**first.result, "fap": "0" * 32})
    changed = replace(second, name=f"{second.name}_changed_input", input_md5="f" * 32)
    path = CONF / "selfcheck" / "fail.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    save_suite(Suite("selfcheck-fail", "Must fail: proves the runner can fail.", (wrong, changed), path))


TABLE_START, TABLE_END = "<!-- vectors: written by tools/gen_vectors.py -->", "<!-- /vectors -->"


def vector_table(suites: list[Suite]) -> str:
    """The README's table of vectors: suite, vector, input, paths with a result (or the error), features."""
    rows = ["| suite | vector | input | result | features |", "|---|---|---|---|---|"]
    for suite in suites:
        for v in suite.vectors:
            if v.reject is not None:
                result = f"reject: {v.reject['error']} at {v.reject['path']}"
            else:
                result = ", ".join(p for p in PATHS if v.result.get(p))
            rows.append(
                f"| {suite.name} | `{v.name}` | {Path(v.input_file).suffix} | {result} | {', '.join(v.features)} |"
            )
    return "\n".join(rows)


def _write_readme_table(suites: list[Suite]) -> None:
    text = README.read_text(encoding="utf-8")
    head, rest = text.split(TABLE_START, 1)
    _, tail = rest.split(TABLE_END, 1)
    README.write_text(f"{head}{TABLE_START}\n{vector_table(suites)}\n{TABLE_END}{tail}", encoding="utf-8")


def main() -> int:
    for folder in (VECTORS, TABLES, SUITES, NEGATIVES, RAW_TTSI):
        folder.mkdir(parents=True, exist_ok=True)
    known = vocabulary()
    vtts_suite = _build(
        VTTS,
        "mpeg4fa-vtts",
        "Scripts encoded to MP4/FlexMux (one raw .ttsi) with TTSI + FAP streams: the VTTS "
        "path (TTSI + converter) must equal the FAP path bit for bit.",
        known,
    )
    fap_suite = _build(
        FAP, "mpeg4fa-fap", "FAP-only streams made from FAP tables: FBA syntax and coder features.", known
    )
    negative_suite = _build(
        NEGATIVE,
        "mpeg4fa-negative",
        "Damaged or illegal streams (valid ones with the bytes each vector names changed): a decoder must "
        "reject every one (conformance/README.md, 'Negative vectors').",
        known,
    )
    bugs = [o for o in run_suite(negative_suite) if o.result is not Result.PASS]
    for o in bugs:
        print(f"gen_vectors: {o.vector.name}: NOT REJECTED AS EXPECTED (a decoder bug?): {o.result.value}: {o.message}")
    _selfcheck(vtts_suite)
    _write_readme_table([vtts_suite, fap_suite, negative_suite])
    return 1 if bugs else 0


if __name__ == "__main__":
    sys.exit(main())
