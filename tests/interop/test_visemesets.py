"""The viseme-set tables, per-frame weights in each set, and the ARKit-style mapping."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.converter import phoneme_visemes
from mpeg4fa.errors import UsageError
from mpeg4fa.face.tables import VISEMES
from mpeg4fa.interop._data import citation
from mpeg4fa.interop.arkit import ARKIT_SHAPES, ARKIT_TERMS, arkit_numerators
from mpeg4fa.interop.phonesets import ARPABET, SAMPA, to_ipa
from mpeg4fa.interop.visemesets import VISEME_SETS, WEIGHT_SETS, viseme_weights, weights_csv_bytes
from mpeg4fa.table.fap_table import FapTable
from tests.hypothesis_profiles import examples


@pytest.mark.parametrize(
    "name",
    [
        "oculus.csv",
        "sapi.csv",
        "polly.csv",
        "rhubarb.csv",
        "mpeg4_to_sets.csv",
        "sampa.csv",
        "arpabet.csv",
        "viseme_faps.csv",
        "expression_faps.csv",
        "arkit.csv",
        "arkit_shapes.csv",
    ],
)
def test_every_table_cites_its_source(name: str) -> None:
    assert len(citation(name)) > 60


def test_oculus_is_the_mpeg4_set_with_names() -> None:
    oculus = VISEME_SETS["oculus"]
    assert [oculus.to_mpeg4[i] for i in oculus.ids] == list(range(15))
    assert oculus.from_mpeg4 == tuple(range(15))
    assert [c.removeprefix("viseme_") for c in oculus.columns[:11]] == [v.name for v in VISEMES[:11]]
    assert oculus.columns[-1] == "viseme_U"


@pytest.mark.parametrize("set_name", list(VISEME_SETS))
def test_representative_ipa_gives_the_tabled_viseme(set_name: str) -> None:
    vset = VISEME_SETS[set_name]
    for ident in vset.ids:
        visemes, unknown = phoneme_visemes(vset.ipa[ident])
        assert unknown == ()
        assert visemes[0] == vset.to_mpeg4[ident], (set_name, ident)  # the first part for diphthongs


@pytest.mark.parametrize("set_name", list(VISEME_SETS))
def test_round_trip_mpeg4_to_set_and_back(set_name: str) -> None:
    vset = VISEME_SETS[set_name]
    back = [vset.to_mpeg4[vset.ids[vset.from_mpeg4[v]]] for v in range(15)]
    if set_name == "oculus":
        assert back == list(range(15))
    # many-to-one sets keep the class where they can: sil, PP, FF, TH (where it exists), aa, ou
    for v in (0, 1, 10, 14):
        assert back[v] == v
    assert back[2] == 2 and (set_name == "rhubarb" or back[3] == 3)


def test_sapi_table_is_microsofts() -> None:
    sapi = VISEME_SETS["sapi"]
    assert len(sapi.ids) == 22 and sapi.phonemes["0"] == "silence" and sapi.phonemes["21"] == "p b m"
    assert sapi.phonemes["19"] == "d t n" and sapi.to_mpeg4["12"] == -1  # h is transparent
    assert phoneme_visemes(sapi.ipa["9"])[0] == (10, 14)  # aw: aa then ou


def test_polly_table_has_the_en_us_letters() -> None:
    assert {"p", "t", "S", "T", "f", "k", "i", "r", "s", "u", "@", "a", "e", "E", "o", "O", "sil"} <= set(
        VISEME_SETS["polly"].ids
    )


def test_phone_sets_cover_the_converter_table() -> None:
    for table in (SAMPA, ARPABET):
        for ipa in table.values():
            assert phoneme_visemes(ipa)[1] == (), ipa
    assert to_ipa("tS", "sampa") == ("tʃ", ()) and to_ipa("AY1", "arpabet") == ("aɪ", ())
    with pytest.raises(UsageError):
        to_ipa("a", "x")


def _table(frames: list[dict[int, int | tuple[int, ...]]], fps: int = 25) -> FapTable:
    return FapTable.from_frames(fps, frames)


def test_weights_follow_the_blend() -> None:
    table = _table([{1: (10, 1, 42, 0)}, {1: (4, 8, 63, 0)}, {}, {1: (7, 7, 20, 0)}])
    names, w = viseme_weights(table, "oculus")
    assert w.shape == (4, 15)
    assert w[0, 10] == pytest.approx(42 / 63) and w[0, 1] == pytest.approx(21 / 63)
    assert w[1, 4] == 1 and w[1, 8] == 0
    assert w[2, 0] == 1  # no FAP 1: neutral
    assert w[3, 7] == 1
    assert np.allclose(w.sum(axis=1), 1)
    # SAPI: DD and nn both go to id 19 (many-to-one)
    names, w = viseme_weights(_table([{1: (4, 8, 40, 0)}]), "sapi")
    assert names[19] == "SP_VISEME_19" and w[0, 19] == 1


@settings(max_examples=examples(80), deadline=None)
@given(
    st.lists(st.tuples(st.integers(0, 14), st.integers(0, 14), st.integers(0, 63)), min_size=1, max_size=8),
    st.sampled_from(list(VISEME_SETS)),
)
def test_weights_sum_to_one_in_every_set(rows: list[tuple[int, int, int]], set_name: str) -> None:
    table = _table([{1: (a, b, c, 0)} for a, b, c in rows])
    _, w = viseme_weights(table, set_name)
    assert np.allclose(w.sum(axis=1), 1) and (w >= 0).all()


def test_weights_csv_is_exact_and_deterministic() -> None:
    table = _table([{1: (10, 1, 42, 0)}, {1: (1, 0, 63, 0)}], fps=Fraction(30000, 1001))  # type: ignore[arg-type]
    data = weights_csv_bytes(table, "rhubarb")
    lines = data.decode().splitlines()
    assert lines[0] == "frame,time_s,X,A,B,C,D,E,F,G,H"
    assert lines[1] == "0,0.000000,0.0000,0.3333,0.0000,0.0000,0.6667,0.0000,0.0000,0.0000,0.0000"
    assert lines[2].startswith("1,0.033367,0.0000,1.0000,")
    assert data == weights_csv_bytes(table, "rhubarb") and data.endswith(b"\n")
    assert weights_csv_bytes(FapTable.empty(25), "polly").count(b"\n") == 1
    with pytest.raises(UsageError):
        weights_csv_bytes(table, "disney")


def test_arkit_shapes_and_terms() -> None:
    assert len(ARKIT_SHAPES) == 52 and len(set(ARKIT_SHAPES)) == 52
    assert {
        "jawOpen",
        "mouthClose",
        "mouthFunnel",
        "mouthPucker",
        "mouthSmileLeft",
        "mouthSmileRight",
        "mouthFrownLeft",
        "mouthFrownRight",
        "browInnerUp",
        "browDownLeft",
        "browDownRight",
        "eyeBlinkLeft",
        "eyeBlinkRight",
    } <= set(ARKIT_SHAPES)
    assert ARKIT_TERMS[(3, "jawOpen")] == 1024


def _arkit(frames: list[dict[int, int | tuple[int, ...]]]) -> dict[str, list[float]]:
    names, w = viseme_weights(_table(frames), "arkit")
    return {name: w[:, i].tolist() for i, name in enumerate(names)}


def test_arkit_from_visemes_expressions_and_low_level_faps() -> None:
    w = _arkit(
        [
            {1: (10, 0, 63, 0)},  # aa
            {1: (14, 10, 63, 0)},  # ou
            {1: (1, 0, 63, 0)},  # PP
            {2: (1, 63, 0, 0, 0, 0)},  # joy
            {2: (6, 63, 0, 0, 0, 0)},  # surprise
            {3: 512, 19: 1024, 20: 2048, 31: 400, 32: 400},  # low-level
            {3: 1024, 1: (10, 0, 63, 0)},  # clamped at 1
            {12: -300, 59: -300},  # corner down: frown
        ]
    )
    assert w["jawOpen"][0] == pytest.approx(0.5)
    assert w["mouthPucker"][1] == pytest.approx(0.8) and w["mouthFunnel"][1] == pytest.approx(0.3)
    assert w["mouthPressLeft"][2] == pytest.approx(0.4) and w["jawOpen"][2] == 0
    assert w["mouthSmileLeft"][3] == pytest.approx(0.8) == w["mouthSmileRight"][3]
    assert w["browInnerUp"][4] == pytest.approx(0.8) and w["eyeWideLeft"][4] == pytest.approx(0.7)
    assert w["jawOpen"][5] == pytest.approx(0.5) and w["eyeBlinkLeft"][5] == 1 and w["eyeBlinkRight"][5] == 1
    assert w["browInnerUp"][5] == pytest.approx(1.0)
    assert w["jawOpen"][6] == 1
    assert w["mouthFrownLeft"][7] == pytest.approx(1.0) and w["mouthSmileLeft"][7] == 0
    _names, num, _den = arkit_numerators(_table([{48: 9000}]))
    assert not num.any()  # head rotation has no blend shape


def test_arkit_blend_and_intensity_scale_linearly() -> None:
    w = _arkit([{1: (10, 0, 21, 0)}, {2: (1, 21, 6, 42, 0, 0)}])
    assert w["jawOpen"][0] == pytest.approx(0.5 * 21 / 63)
    assert w["mouthSmileLeft"][1] == pytest.approx(0.8 * 21 / 63)
    assert w["eyeWideLeft"][1] == pytest.approx(0.7 * 42 / 63)


@settings(max_examples=examples(60), deadline=None)
@given(
    st.lists(
        st.dictionaries(
            st.sampled_from([3, 4, 5, 6, 12, 19, 23, 25, 31, 35, 39, 41, 61, 63]),
            st.integers(-(2**31), 2**31 - 1),
            max_size=6,
        ),
        min_size=1,
        max_size=5,
    )
)
def test_arkit_weights_stay_in_0_1_for_any_values(frames: list[dict[int, int]]) -> None:
    _, w = viseme_weights(_table(frames), "arkit")  # type: ignore[arg-type]
    assert ((w >= 0) & (w <= 1)).all()


def test_weight_sets_are_the_documented_ones() -> None:
    assert WEIGHT_SETS == ("oculus", "sapi", "polly", "rhubarb", "arkit")
