"""The conformance suites pass, the self-check suite fails, and the vectors are reproducible."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

from mpeg4fa.cli import main
from mpeg4fa.conformance import Result, compare_tables, load_suite, run_suite
from mpeg4fa.table.fap_table import FapTable

ROOT = Path(__file__).resolve().parents[2]
SUITES = sorted((ROOT / "conformance" / "suites").glob("*.json"))


@pytest.mark.parametrize("path", SUITES, ids=lambda p: p.stem)
def test_every_suite_passes(path: Path) -> None:
    outcomes = run_suite(load_suite(path))
    assert outcomes and all(o.result is Result.PASS for o in outcomes), [
        (o.vector.name, o.result, o.message) for o in outcomes if o.result is not Result.PASS
    ]


def test_vectors_with_a_carried_timeline_decode_bit_exactly_with_the_speech_engine_off(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from mpeg4fa.vtts import decoder

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("the speech engine was started")

    monkeypatch.setattr(decoder, "synthesize", refuse)  # a decoder that tried to speak would fail here
    suite = load_suite(ROOT / "conformance" / "suites" / "mpeg4fa-vtts.json")
    outcomes = run_suite(suite, speech=False)
    for o in outcomes:
        expected = Result.NOT_SUPPORTED if o.vector.needs_speech else Result.PASS
        assert o.result is expected, (o.vector.name, o.message)
        if o.result is Result.PASS:  # the decoder's own TTS is the one path it could not check
            assert o.message == "vtts_tts not checked (speech is off)", (o.vector.name, o.message)
    assert sum(o.result is Result.PASS for o in outcomes) >= 20
    assert {o.vector.name for o in outcomes if o.result is Result.NOT_SUPPORTED} == {"no_timeline", "raw_ttsi"}


def test_the_selfcheck_suite_fails(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["conform", "--suite", str(ROOT / "conformance" / "selfcheck" / "fail.json")]) == 3
    out = capsys.readouterr().out
    assert "expected 00000000000000000000000000000000" in out and "input MD5" in out


def _generator(name: str):  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("gen_vectors", ROOT / "tools" / "gen_vectors.py")
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    sys.modules["gen_vectors"] = module
    spec.loader.exec_module(module)
    return {**module.VTTS, **module.FAP}[name]


@pytest.mark.parametrize(
    "name,suffix",
    [
        ("transitions_hermite", ".mp4"),
        ("fap_masks_skips", ".fba"),
        ("lip_shapes_flexmux", ".m4fx"),
        ("fap_high_level_fields", ".mp4"),
        ("raw_ttsi", ".ttsi"),
    ],
)
def test_vectors_are_reproducible(name: str, suffix: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    gen = _generator(name)
    monkeypatch.setattr(sys.modules["tools.vectors.common"], "TABLES", tmp_path)  # not the committed tables
    folder = "ttsi" if suffix == ".ttsi" else "vectors"
    assert gen().data == (ROOT / "conformance" / folder / f"{name}{suffix}").read_bytes()


def test_conform_file_and_tolerance(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    vector = ROOT / "conformance" / "vectors" / "transitions_hermite.mp4"
    assert main(["conform", str(vector)]) == 0
    assert "identical" in capsys.readouterr().out
    fap_only = ROOT / "conformance" / "vectors" / "fap_ntsc_mp4.mp4"
    assert main(["conform", str(fap_only)]) == 1  # one path only: nothing to compare is an error, named
    err = capsys.readouterr()
    assert "no TTSI stream: no VTTS path" in err.err and "fap_ntsc_mp4.mp4" in err.err and "None" not in err.out


def test_compare_reports_mismatches_value_error_and_timing_offset() -> None:
    base = FapTable.from_frames(25, [{3: 0 if k < 10 else 100} for k in range(30)])
    late = FapTable.from_frames(25, [{3: 0 if k < 13 else 100} for k in range(30)])
    c = compare_tables(base, late)
    assert not c.identical and c.mismatch_count == 3 and c.max_value_error == 100
    assert c.max_timing_offset_ms == 120.0  # three frames at 25 fps
    assert str(c.mismatches[0]) == "frame 10 (400.0 ms): FAP 3 open_jaw: 100 vs 0"
    assert compare_tables(base, base).identical
