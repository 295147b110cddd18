"""Imported timings through the converter: bookmarks at the marks' times, FAP 1 from foreign visemes."""

from __future__ import annotations

import json
from fractions import Fraction

import pytest

from mpeg4fa.converter import Coarticulation
from mpeg4fa.interop.importers import import_timing
from mpeg4fa.interop.ssml import script_ssml
from mpeg4fa.interop.visemesets import VISEME_SETS
from mpeg4fa.script import parse_script
from mpeg4fa.speech.ssml import mark_name

from .support import DATA, animate, hello_script, load


def _mark_times(path: str) -> dict[str, int]:
    out = {}
    for line in (DATA / path).read_text(encoding="utf-8").splitlines():
        record = json.loads(line)
        if record["type"] == "ssml":
            out[record["value"]] = record["time"]
    return out


def _first_frame_at_or_after(ms: int, fps: Fraction) -> int:
    return -(-ms * fps.numerator // (1000 * fps.denominator))


@pytest.mark.parametrize("fps", [Fraction(25), Fraction(30000, 1001), Fraction(100)])
def test_polly_marks_and_script_put_each_bookmark_at_its_mark(fps: Fraction) -> None:
    # hello.txt: <FAP 31 200 0> before "big" (b0), <FAP 2 1 63 0> before "Good" (b1): both steps
    script = hello_script()
    marks = _mark_times("hello.polly.marks")
    table = animate(script, load("polly", "hello.polly.marks", script), fps)
    brow = table.column("raise_l_i_eyebrow")
    joy = table.column("expression_intensity1")
    k0 = _first_frame_at_or_after(marks["b0"], fps)
    k1 = _first_frame_at_or_after(marks["b1"], fps)
    assert table.frame_time(k0 - 1) * 1000 < marks["b0"] <= table.frame_time(k0) * 1000
    assert (brow[:k0] == 0).all() and (brow[k0:] == 200).all()
    assert (joy[:k1] == 0).all() and (joy[k1:] == 63).all()
    assert (table.column("expression_select1")[k1:] == 1).all()


def test_polly_marks_start_transitions_at_the_marks() -> None:
    script = parse_script("Hello <FAP 31 200 300>big world. <FAP 2 1 63 200>Good bye.")
    marks = _mark_times("hello.polly.marks")
    table = animate(script, load("polly", "hello.polly.marks", script), 100)
    brow = table.column("raise_l_i_eyebrow")
    k0 = marks["b0"] // 10  # 100 fps: frame k at 10 k ms
    assert brow[k0] == 0 and 0 < brow[k0 + 5] < brow[k0 + 15] < 200 and brow[k0 + 30] == 200
    assert (brow[:k0] == 0).all()
    joy = table.column("expression_intensity1")
    k1 = marks["b1"] // 10
    assert (joy[: k1 + 1] == 0).all() and joy[k1 + 10] > 0 and joy[k1 + 20] == 63


def test_the_ssml_marks_are_the_names_the_importer_pairs() -> None:
    script = hello_script()
    ssml = script_ssml(script)
    assert ssml == '<speak>Hello <mark name="b0"/>big world. <mark name="b1"/>Good bye.</speak>'
    assert [mark_name(b.index) for b in script.bookmarks] == ["b0", "b1"]  # the speech layer's names
    assert '<bookmark mark="b1"/>' in script_ssml(script, "azure")


def _centre_visemes(table_v1: object, starts: list[int], length_ms: int) -> list[int]:
    column = list(table_v1)  # type: ignore[call-overload]
    return [int(column[(start + length_ms // 2) // 10]) for start in starts]


def test_polly_letters_drive_fap1_with_their_mpeg4_visemes() -> None:
    letters = [json.loads(line)["value"] for line in (DATA / "polly_all_letters.marks").read_text().splitlines()]
    result = load("polly", "polly_all_letters.marks")
    table = animate(parse_script("x"), result, 100)
    got = _centre_visemes(table.column("viseme_select1"), [200 * i for i in range(len(letters))], 200)
    assert got == [VISEME_SETS["polly"].to_mpeg4[letter] for letter in letters]
    assert got[:6] == [0, 1, 2, 3, 4, 5]  # sil p f T t k -> sil PP FF TH DD kk


def test_azure_ids_drive_fap1_diphthongs_split_h_transparent() -> None:
    result = load("azure", "azure_all_ids.json")
    table = animate(parse_script("x"), result, 100)
    v1 = table.column("viseme_select1")
    sapi = VISEME_SETS["sapi"]
    for i in range(22):
        centre = int(v1[(200 * i + 100) // 10])
        if i in (9, 10, 11):  # diphthongs: first half, second half
            first, second = int(v1[(200 * i + 50) // 10]), int(v1[(200 * i + 150) // 10])
            assert (first, second) == {9: (10, 14), 10: (13, 12), 11: (10, 12)}[i]
        elif i == 12:  # h takes the next viseme (13 = r -> RR)
            assert centre == 9
        else:
            assert centre == sapi.to_mpeg4[str(i)], i
    assert v1[-1] == 0


def test_rhubarb_shapes_drive_fap1() -> None:
    result = load("rhubarb", "rhubarb_all_shapes.tsv")
    table = animate(parse_script("x"), result, 100)
    got = _centre_visemes(table.column("viseme_select1"), [200 * i for i in range(9)], 200)
    assert got == [0, 1, 7, 11, 10, 13, 14, 2, 8]  # X A B C D E F G H


def test_a_short_polly_p_still_closes_the_lips() -> None:
    # the converter's bilabial closure applies to imported visemes unchanged
    marks = "\n".join(
        json.dumps({"time": t, "type": "viseme", "value": v})
        for t, v in [(0, "a"), (200, "p"), (230, "a"), (450, "sil")]
    )
    table = animate(
        parse_script("x"),
        import_timing("polly", marks),
        100,
        coarticulation=Coarticulation(anticipation_ms=80, carryover_ms=60, min_hold_ms=0),
    )
    assert 1 in table.column("viseme_select1")[20:24].tolist()
