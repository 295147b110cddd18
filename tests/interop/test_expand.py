"""FAP 1 / FAP 2 expanded to low-level FAPs: tables, blend and intensity, adding, clamping, masks."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.face.tables import FAPS, fap
from mpeg4fa.interop.expand import EXPRESSION_FAPS, VISEME_FAPS, expand_expressions, expand_visemes
from mpeg4fa.table.fap_table import FapTable
from tests.hypothesis_profiles import examples

N = {f.name: f.number for f in FAPS}


def _table(frames: list[dict[int, int | tuple[int, ...]]]) -> FapTable:
    return FapTable.from_frames(25, frames)


def test_viseme_table_shapes_follow_the_fap_directions() -> None:
    pp, aa, ou, ih, ff = (VISEME_FAPS[v] for v in (1, 10, 14, 12, 2))
    assert VISEME_FAPS[0] == {}
    assert set(pp) | set(aa) | set(ou) <= set(range(3, 19)) | set(range(51, 61))
    assert pp.get(N["open_jaw"], 0) == 0 and pp[N["lower_t_midlip"]] > 0 and pp[N["raise_b_midlip"]] > 0  # closed
    assert 400 <= aa[N["open_jaw"]] <= 600 and aa[N["lower_t_midlip"]] < 0  # jaw about half an MNS0
    assert max(VISEME_FAPS[v].get(N["open_jaw"], 0) for v in range(15)) == aa[N["open_jaw"]]
    assert ou[N["push_t_lip"]] > 0 and ou[N["push_b_lip"]] > 0 and ou[N["stretch_l_cornerlip"]] < 0  # rounded
    assert ih[N["stretch_l_cornerlip"]] > 0 and ih[N["stretch_r_cornerlip"]] > 0  # spread
    assert ff[N["push_b_lip"]] < 0 and ff[N["raise_b_midlip"]] > 0  # lower lip under the upper teeth
    for v in range(15):  # symmetric
        pose = VISEME_FAPS[v]
        assert pose.get(6, 0) == pose.get(7, 0) and pose.get(12, 0) == pose.get(13, 0)


def test_expression_table_shapes() -> None:
    joy, sad, anger, surprise = (EXPRESSION_FAPS[e] for e in (1, 2, 3, 6))
    assert EXPRESSION_FAPS[0] == {}
    assert all(joy[n] > 0 for n in (12, 13, 59, 60, 41, 42))  # corners and cheeks up
    assert all(surprise[n] > 0 for n in range(31, 37)) and surprise[3] > 0 and surprise[19] < 0
    assert sad[31] > 0 and sad[35] < 0 and sad[12] < 0
    assert anger[31] < 0 and anger[37] > 0 and anger[38] > 0  # lowered and squeezed together


def test_expand_visemes_blends_and_drops_fap1() -> None:
    table = _table([{1: (10, 1, 63, 0)}, {1: (10, 1, 21, 0)}, {1: (0, 0, 63, 0)}, {}])
    out = expand_visemes(table)
    jaw = out.column("open_jaw")
    assert jaw.tolist() == [520, round(520 * 21 / 63), 0, 0]
    lower = out.column("lower_t_midlip")
    assert lower[1] == round((-80 * 21 + 60 * 42) / 63)  # aa and PP mixed by the blend
    assert not out.mask[:, 0].any()
    assert out.mask[:3, N["push_t_lip"] - 1].all() and not out.mask[3].any()  # frames without FAP 1 unchanged
    kept = expand_visemes(table, keep=True)
    assert kept.mask[:3, 0].all() and (kept.column("open_jaw") == jaw).all()


def test_expand_adds_to_low_level_values_and_clamps() -> None:
    table = _table([{1: (10, 0, 63, 0), 3: 100}, {1: (10, 0, 63, 0), 3: 4300}, {3: 77}])
    jaw = expand_visemes(table).column("open_jaw")
    assert jaw.tolist() == [620, fap(3).value_range()[1], 77]


def test_expand_expressions_by_intensity() -> None:
    table = _table([{2: (1, 63, 0, 0, 0, 0)}, {2: (1, 21, 6, 42, 0, 0)}, {2: (0, 0, 0, 0, 0, 0)}])
    out = expand_expressions(table)
    corner = out.column("raise_l_cornerlip")
    assert corner[0] == EXPRESSION_FAPS[1][12]
    assert corner[1] == round(EXPRESSION_FAPS[1][12] * 21 / 63)
    brow = out.column("raise_l_i_eyebrow")
    assert brow[1] == round(EXPRESSION_FAPS[6][31] * 42 / 63) and brow[2] == 0
    assert not out.mask[:, 1].any()


def test_expansions_compose_in_the_cli_order() -> None:
    table = _table([{1: (10, 0, 63, 0), 2: (6, 63, 0, 0, 0, 0)}])
    out = expand_expressions(expand_visemes(table))
    assert out.column("open_jaw")[0] == 520 + 480
    assert out.used_faps() and 1 not in out.used_faps() and 2 not in out.used_faps()


@settings(max_examples=examples(60), deadline=None)
@given(
    st.lists(
        st.tuples(
            st.integers(0, 14),
            st.integers(0, 14),
            st.integers(0, 63),
            st.integers(0, 6),
            st.integers(0, 63),
            st.integers(0, 6),
            st.integers(0, 63),
            st.integers(-(2**31), 2**31 - 1),
        ),
        min_size=1,
        max_size=6,
    )
)
def test_expanded_values_are_always_legal(rows: list[tuple[int, ...]]) -> None:
    table = _table([{1: (a, b, c, 0), 2: (d, e, f, g, 0, 0), 16: h} for a, b, c, d, e, f, g, h in rows])
    out = expand_expressions(expand_visemes(table))
    for number in out.used_faps():
        lo, hi = fap(number).value_range()
        col = out.fap_values(number)
        assert ((col >= lo) & (col <= hi)).all()
    assert np.array_equal(out.mask[:, 15], table.mask[:, 15])
