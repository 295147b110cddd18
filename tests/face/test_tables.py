"""Spot checks of the face tables against shared/reference/fba.md (values typed in here from the reference)."""

from __future__ import annotations

import json

import pytest

from mpeg4fa.cli import main
from mpeg4fa.face import (
    EXPRESSIONS,
    FAP_BY_BIFS_NAME,
    FAP_GROUP_SIZES,
    FAPS,
    FEATURE_POINTS,
    LR_PAIRS,
    VISEMES,
    Fapu,
    FapuKind,
    fap,
)


def test_group_sizes_match_fba_md_section_3() -> None:
    assert FAP_GROUP_SIZES == (2, 16, 12, 8, 4, 5, 3, 10, 4, 4)
    assert len(FAPS) == 68


@pytest.mark.parametrize(
    "number,name,unit,qp,i_max,p_max,group,fp",
    [
        (3, "open_jaw", FapuKind.MNS, 4, 1080, 360, 2, "2.1"),
        (5, "raise_b_midlip", FapuKind.MNS, 2, 1860, 600, 2, "2.3"),
        (19, "close_t_l_eyelid", FapuKind.IRISD, 1, 1080, 600, 3, "3.1"),
        (23, "yaw_l_eyeball", FapuKind.AU, 128, 1200, 420, 3, "3.5"),
        (41, "lift_l_cheek", FapuKind.ENS, 2, 600, 180, 5, "5.3"),
        (47, "tongue_roll", FapuKind.AU, 512, 1080, 420, 6, "6.3"),
        (48, "head_pitch", FapuKind.AU, 170, 1860, 600, 7, "7.1"),
        (63, "raise_nose", FapuKind.ENS, 1, 680, 180, 9, "9.3"),
        (68, "pull_r_ear", FapuKind.ENS, 1, 900, 300, 10, "10.4"),
    ],
)
def test_fap_rows(number: int, name: str, unit: FapuKind, qp: int, i_max: int, p_max: int, group: int, fp: str) -> None:
    info = fap(number)
    assert (info.name, info.unit, info.quant_step, info.i_max, info.p_max, info.group, info.feature_point) == (
        name,
        unit,
        qp,
        i_max,
        p_max,
        group,
        fp,
    )
    assert info.i_min == -i_max and info.p_min == -p_max
    assert fap(name) is info


def test_unidirectional_faps() -> None:
    assert {f.number for f in FAPS if f.unidirectional} == {3, 14, 41, 42, 47}
    assert fap(3).value_range() == (0, 1080 * 4)
    assert fap(48).value_range() == (-1860 * 170, 1860 * 170)


def test_bifs_aliases_resolve() -> None:
    assert fap("stretch_l_corner").number == 6
    assert fap("lower_b_lip_lm").number == 10
    # "stretch_l_cornerlip" is FAP 6 by table name but FAP 53 by BIFS field name: table names win in fap().
    assert fap("stretch_l_cornerlip").number == 6
    assert FAP_BY_BIFS_NAME["stretch_l_cornerlip"].number == 53
    assert FAP_BY_BIFS_NAME["stretch_l_corner"].number == 6
    with pytest.raises(KeyError):
        fap(69)


def test_feature_points_are_84_in_groups() -> None:
    assert len(FEATURE_POINTS) == 84
    sizes = {g: sum(1 for p in FEATURE_POINTS if p.group == g) for g in range(2, 12)}
    assert sizes == {2: 14, 3: 14, 4: 6, 5: 4, 6: 4, 7: 1, 8: 10, 9: 15, 10: 10, 11: 6}
    ids = {p.id for p in FEATURE_POINTS}
    assert {f.feature_point for f in FAPS if f.feature_point} <= ids


def test_visemes_follow_table_1() -> None:
    assert len(VISEMES) == 15
    assert [v.name for v in VISEMES] == [
        "sil",
        "PP",
        "FF",
        "TH",
        "DD",
        "kk",
        "CH",
        "SS",
        "nn",
        "RR",
        "aa",
        "E",
        "ih",
        "oh",
        "ou",
    ]
    assert VISEMES[1].phonemes == ("p", "b", "m")
    assert VISEMES[6].phonemes == ("tS", "dZ", "S")


def test_expressions_and_pairs() -> None:
    assert [e.name for e in EXPRESSIONS] == ["neutral", "joy", "sadness", "anger", "fear", "disgust", "surprise"]
    assert len(LR_PAIRS) == 23
    for left, right in LR_PAIRS:
        name = fap(left).name
        assert name.replace("_l_", "_r_").replace("_lm", "_rm") == fap(right).name
        assert fap(left).group == fap(right).group


def test_fapu_from_feature_points() -> None:
    points = {
        "3.1": (0.0, 10.0),
        "3.3": (0.0, 9.0),
        "3.5": (3.0, 9.5),
        "3.6": (-3.0, 9.5),
        "9.15": (0.0, 4.0),
        "2.2": (0.0, 2.0),
        "8.3": (2.5, 2.0),
        "8.4": (-2.5, 2.0),
    }
    fapu = Fapu.from_feature_points(points)
    assert (fapu.irisd0, fapu.es0, fapu.ens0, fapu.mns0, fapu.mw0) == (1.0, 6.0, 5.5, 2.0, 5.0)
    assert fapu.unit(FapuKind.MNS) == 2.0 / 1024
    assert fapu.displacement(3, 512) == 1.0  # open_jaw 512 MNS = half the mouth-nose distance
    assert fapu.unit(FapuKind.AU) == 1e-5


def test_tables_cli_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["tables", "faps", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == 68
    jaw = rows[2]
    assert {
        k: jaw[k] for k in ("number", "name", "unit", "group", "quant_step", "i_min", "i_max", "p_min", "p_max")
    } == {
        "number": 3,
        "name": "open_jaw",
        "unit": "MNS",
        "group": 2,
        "quant_step": 4,
        "i_min": -1080,
        "i_max": 1080,
        "p_min": -360,
        "p_max": 360,
    }
    for table in ("fapu", "visemes", "expressions", "feature-points"):
        assert main(["tables", table]) == 0
    assert "bottom of the chin" in capsys.readouterr().out
