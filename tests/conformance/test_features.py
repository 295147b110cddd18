"""The suites cover the feature vocabulary (conformance/features.csv), hold enough vectors, and the README's
table of vectors is the suites'; negative vectors are rejected, and a runner that is given a wrong rejection
fails."""

from __future__ import annotations

import csv
import importlib.util
import sys
from dataclasses import replace
from pathlib import Path
from types import ModuleType

import pytest

from mpeg4fa.conformance import Result, Suite, load_suite, run_suite

ROOT = Path(__file__).resolve().parents[2]
SUITES = ROOT / "conformance" / "suites"
FEATURES = ROOT / "conformance" / "features.csv"
GROUPS = {"fba", "converter", "ttsi", "systems", "negative"}


def _vocabulary() -> dict[str, dict[str, str]]:
    lines = [line for line in FEATURES.read_text(encoding="utf-8").splitlines() if not line.startswith("#")]
    rows = list(csv.DictReader(lines))
    assert rows and all(set(r) == {"feature", "group", "meaning", "source"} for r in rows), "a row of the wrong shape"
    assert all(r["feature"] and r["meaning"] and r["source"] for r in rows), "an empty cell"
    vocabulary = {r["feature"]: r for r in rows}
    assert len(vocabulary) == len(rows), "a feature named twice"
    return vocabulary


def _suites() -> list[Suite]:
    return [load_suite(p) for p in sorted(SUITES.glob("*.json"))]


def test_the_vocabulary_is_a_cited_table() -> None:
    vocabulary = _vocabulary()
    assert {r["group"] for r in vocabulary.values()} == GROUPS
    assert FEATURES.read_text(encoding="utf-8").startswith("# "), "the table's first line says what it is"


def test_every_feature_is_covered_and_every_tag_is_in_the_vocabulary() -> None:
    vocabulary = _vocabulary()
    vectors = [v for suite in _suites() for v in suite.vectors]
    positive = [v for v in vectors if v.reject is None]
    rejected = [v for v in vectors if v.reject is not None]
    for v in vectors:
        unknown = [f for f in v.features if f not in vocabulary]
        assert not unknown, (v.name, unknown)
        negative_tags = [f for f in v.features if vocabulary[f]["group"] == "negative"]
        assert bool(negative_tags) == (v.reject is not None), (v.name, v.features)
        assert v.features, v.name
    covered = {f for v in positive for f in v.features} | {f for v in rejected for f in v.features}
    missing = sorted(set(vocabulary) - covered)
    assert not missing, f"features no vector covers: {missing}"
    for feature, row in vocabulary.items():  # a negative feature by a negative vector, the others by a positive one
        by = rejected if row["group"] == "negative" else positive
        assert any(feature in v.features for v in by), feature


def test_the_suites_hold_at_least_40_positive_and_8_negative_vectors() -> None:
    vectors = [v for suite in _suites() for v in suite.vectors]
    positive = [v for v in vectors if v.reject is None]
    rejected = [v for v in vectors if v.reject is not None]
    assert len(positive) >= 40 and len(rejected) >= 8, (len(positive), len(rejected))
    assert len({v.name for v in vectors}) == len(vectors), "a vector name used twice"
    for v in rejected:
        assert v.result == {} and v.reject is not None and set(v.reject) == {"error", "path"}, v.name
        assert v.reject["path"] and v.description, v.name
    for v in positive:
        assert any(v.result.values()), v.name


def _gen_vectors() -> ModuleType:
    spec = importlib.util.spec_from_file_location("gen_vectors", ROOT / "tools" / "gen_vectors.py")
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    sys.modules["gen_vectors"] = module
    spec.loader.exec_module(module)
    return module


def test_the_readme_lists_every_vector_with_its_features() -> None:
    gen = _gen_vectors()
    suites = {s.name: s for s in _suites()}
    table = gen.vector_table([suites["mpeg4fa-vtts"], suites["mpeg4fa-fap"], suites["mpeg4fa-negative"]])
    readme = (ROOT / "conformance" / "README.md").read_text(encoding="utf-8")
    assert f"{gen.TABLE_START}\n{table}\n{gen.TABLE_END}" in readme, "run tools/gen_vectors.py: the table is stale"
    assert set(gen.vocabulary()) == set(_vocabulary())
    for suite in suites.values():  # the "What is here" table counts them
        assert f"| `suites/{suite.path.name}` | {len(suite.vectors)} " in readme, suite.name


def test_the_negative_suite_is_rejected_with_the_errors_it_names() -> None:
    suite = load_suite(SUITES / "mpeg4fa-negative.json")
    outcomes = run_suite(suite)
    assert len(outcomes) >= 8
    for o in outcomes:
        assert o.result is Result.PASS and o.message.startswith("rejected: "), (o.vector.name, o.message)
        assert o.vector.reject is not None and o.vector.reject["path"] in o.message, (o.vector.name, o.message)


def test_a_wrong_rejection_or_an_accepted_stream_fails() -> None:
    suite = load_suite(SUITES / "mpeg4fa-negative.json")
    marker = next(v for v in suite.vectors if v.name == "fba_marker_bit_zero")
    wrong_error = replace(marker, name="wrong_error", reject={"error": "EndOfStream", "path": "marker_bit"})
    wrong_place = replace(marker, name="wrong_place", reject={"error": "InputError", "path": "fap_quant"})
    fap = load_suite(SUITES / "mpeg4fa-fap.json")
    valid = next(v for v in fap.vectors if v.name == "fap_masks_skips")
    accepted = replace(valid, name="accepted", result={}, reject={"error": "InputError", "path": "marker_bit"})
    outcomes = {o.vector.name: o for o in run_suite(replace(suite, vectors=(wrong_error, wrong_place, accepted)))}
    assert all(o.result is Result.FAIL for o in outcomes.values()), outcomes
    assert "rejected with InputError, expected EndOfStream" in outcomes["wrong_error"].message
    assert "expected at fap_quant" in outcomes["wrong_place"].message
    assert "decoded, but should be rejected" in outcomes["accepted"].message


@pytest.mark.parametrize(
    "name,suffix",
    [("fba_missing_stuffing", ".fba"), ("ttsi_bookmark_no_such_fap", ".mp4"), ("raw_ttsi_record_past_end", ".ttsi")],
)
def test_negative_vectors_are_reproducible(name: str, suffix: str) -> None:
    gen = _gen_vectors()
    made = gen.NEGATIVE[name]()
    assert made.data == (ROOT / "conformance" / "negative" / f"{name}{suffix}").read_bytes()
