"""The visemes read on the contact sheet: measured on its pixels, not eyeballed (spec_notes.md, "Face renderer",
"Visemes and expressions on the sheet").

Every cell is drawn by :func:`~mpeg4fa.render.sheet.sheet_cells`, the code path of ``mpeg4fa render --sheet``
(FAP 1 at full weight, written out through ``interop/data/viseme_faps.csv``), at the sheet's default 256 px.
Measurements are on the mouth crop: x within +-32 mm of the midline, y from 90 to 48 mm below the pupils (the
lips, teeth and chin boss of every viseme; 98 x 64 px).
"""

from __future__ import annotations

import itertools
from functools import cache

import numpy as np
import numpy.typing as npt
import pytest

pytest.importorskip("PIL")

from mpeg4fa.face.tables import VISEMES
from mpeg4fa.render import animate
from mpeg4fa.render.deform import deform
from mpeg4fa.render.draw import STYLE, View, draw_pose
from mpeg4fa.render.model import face_model
from mpeg4fa.render.sheet import SHEET_VIEWS, contact_sheet, sheet_cells
from tests.render.support import high_level_pose, pose, y

Pixels = npt.NDArray[np.int64]

CELL = 256
"""The sheet's default cell (``mpeg4fa render --sheet visemes``)."""
CHANGED = 32
"""A pixel differs when a channel changes by more than 32 of 255: more than the anti-aliasing ripple of an
unchanged edge, less than any step between the mouth's colours that a viewer tells apart (lip to skin,
teeth, interior or tongue; the two lip colours differ by 20, so recolouring the lips alone does not count)."""
MOUTH_MM = (-32.0, 32.0, -90.0, -48.0)
"""x0, x1, y0, y1 of the mouth crop, in the face's mm."""
SHADE = 6
"""A pixel is of a palette colour when every channel is within 6 of it (the flat interior of a shape)."""
NAMES = [v.name for v in VISEMES]


def _scale(view: View) -> float:
    return CELL / view.span


def _mm_to_px(view: View, x: float, y_mm: float) -> tuple[float, float]:
    s = _scale(view)
    return (x - (view.cx - view.span / 2)) * s, (view.cy + view.span / 2 - y_mm) * s


def _crop_box(view: View, mm: tuple[float, float, float, float] = MOUTH_MM) -> tuple[int, int, int, int]:
    x0, x1, y0, y1 = mm
    left, top = _mm_to_px(view, x0, y1)
    right, bottom = _mm_to_px(view, x1, y0)
    return int(left), int(top), int(np.ceil(right)), int(np.ceil(bottom))


def min_changed_pixels(view: View) -> int:
    """N: the pixels of a band 3 mm high across the neutral mouth width MW0 (50 mm), at the sheet's scale.

    3 mm is the smallest change that one sees at 256 px as a different mouth: a lip rising or falling by
    about a third of its thickness, or a row of teeth appearing. At 170 mm per 256 px this is 340 px, 5.4 % of
    the 98 x 64 px crop.  With the tables before issue 17 (drawn the same way) kk/nn differed by 94, TH/DD by
    130, sil/PP by 204, DD/nn by 288 pixels; now the closest pair (TH/kk) differs by 582."""
    return int(3.0 * face_model().fapu.mw0 * _scale(view) ** 2)


@cache
def _mouths() -> tuple[Pixels, ...]:
    box = _crop_box(SHEET_VIEWS["visemes"])
    return tuple(np.asarray(cell.crop(box)).astype(np.int64) for cell in sheet_cells("visemes", CELL))


def _mouth(name: str) -> Pixels:
    return _mouths()[NAMES.index(name)]


def _is(pixels: Pixels, colour: tuple[int, int, int]) -> npt.NDArray[np.bool_]:
    if colour == STYLE.teeth:  # teeth and the lines between them: the only near-white in the mouth (skin's blue is 176)
        white: npt.NDArray[np.bool_] = pixels.min(axis=-1) >= 195
        return white
    out: npt.NDArray[np.bool_] = (np.abs(pixels - np.array(colour)) <= SHADE).all(axis=-1)
    return out


def _centre_column(pixels: Pixels) -> Pixels:
    """The crop's column 5 mm beside the midline, top to bottom: through the middle of a front tooth (the
    gaps between the teeth are at 0 and 10.6 mm)."""
    view = SHEET_VIEWS["visemes"]
    left = _crop_box(view)[0]
    col = int(_mm_to_px(view, 5.0, 0.0)[0]) - left
    out: Pixels = pixels[:, col]
    return out


def _rows(column: Pixels, colour: tuple[int, int, int]) -> npt.NDArray[np.intp]:
    return np.flatnonzero(_is(column, colour))


def test_every_pair_of_visemes_differs_in_the_mouth() -> None:
    need = min_changed_pixels(SHEET_VIEWS["visemes"])
    assert need == 340  # the number the docstring justifies
    mouths = _mouths()
    assert mouths[0].shape[:2] == (64, 98)
    close = []
    for i, j in itertools.combinations(range(len(mouths)), 2):
        changed = int((np.abs(mouths[i] - mouths[j]).max(axis=-1) > CHANGED).sum())
        if changed < need:
            close.append((NAMES[i], NAMES[j], changed))
    assert not close, f"viseme pairs that differ by fewer than {need} mouth pixels: {close}"


def test_pp_presses_the_lips_together_and_rolls_them_in() -> None:
    pp, sil = _mouth("PP"), _mouth("sil")
    for colour in (STYLE.mouth, STYLE.teeth, STYLE.tongue):  # no gap anywhere between the lips
        assert not _is(pp, colour).any()
    lips = (STYLE.upper_lip, STYLE.lower_lip)
    red_pp = sum(int(_is(pp, c).sum()) for c in lips)
    red_sil = sum(int(_is(sil, c).sum()) for c in lips)
    assert red_pp < 0.6 * red_sil  # rolled in: less of the lips' red shows than at rest
    column = _centre_column(pp)
    red = np.flatnonzero(_is(column, STYLE.upper_lip) | _is(column, STYLE.lower_lip) | _is(column, STYLE.lip_line))
    assert len(red) >= 4 and red[-1] - red[0] + 1 - len(red) <= 2  # one band of lip down the midline, no gap rows


def test_ff_tucks_the_lower_lip_under_the_upper_teeth() -> None:
    ff = high_level_pose({1: (2, 0, 63, 0)})
    assert y(ff, "2.3") <= y(ff, "9.10") + 1e-9 and y(ff, "2.2") - y(ff, "9.10") >= 3.0  # teeth show 3 mm
    column = _centre_column(_mouth("FF"))
    teeth, lower = _rows(column, STYLE.teeth), _rows(column, STYLE.lower_lip)
    assert len(teeth) >= 3 and len(lower) >= 3
    assert not _is(column, STYLE.mouth).any() and not _is(column, STYLE.tongue).any()  # no gap under the teeth
    assert 0 < lower[0] - teeth[-1] <= 3  # the lower lip starts right at the teeth's edge
    assert int(_is(_mouth("FF"), STYLE.mouth).sum()) <= 20  # a sliver at the corners at most


def test_th_shows_the_tongue_tip_between_the_teeth() -> None:
    th = high_level_pose({1: (3, 0, 63, 0)})
    assert y(th, "9.11") < y(th, "6.1") < y(th, "9.10")  # the tip between the teeth's edges
    assert th.local[th.model.index["6.1"], 2] > th.local[th.model.index["9.11"], 2]  # and in front of them
    column = _centre_column(_mouth("TH"))
    teeth, tongue, lower = _rows(column, STYLE.teeth), _rows(column, STYLE.tongue), _rows(column, STYLE.lower_lip)
    assert len(teeth) >= 2 and len(tongue) >= 3
    assert teeth[-1] < tongue[0] <= teeth[-1] + 3  # the tongue right under the upper teeth ...
    assert not any(tongue[-1] < r < lower[0] for r in teeth)  # ... lying over the lower ones, down to the lip
    assert int(_is(_mouth("TH"), STYLE.tongue).sum()) >= 120


def test_ss_shows_the_teeth_close_together() -> None:
    ss = high_level_pose({1: (7, 0, 63, 0)})
    assert y(ss, "9.10") - y(ss, "9.11") <= 1.0  # the jaw almost closed
    assert y(ss, "2.2") - y(ss, "9.10") >= 3.0 and y(ss, "9.11") - y(ss, "2.3") >= 3.0  # lips apart from both rows
    column = _centre_column(_mouth("SS"))
    white = np.flatnonzero(_is(column, STYLE.teeth))
    assert len(white) >= 8 and white[-1] - white[0] + 1 - len(white) <= 2  # one block of teeth, the bite line
    assert int(_is(_mouth("SS"), STYLE.teeth).sum()) >= 450


@pytest.mark.parametrize("name", ["DD", "kk", "nn"])
def test_dd_kk_nn_open_the_jaw_a_little_and_hint_the_tongue(name: str) -> None:
    number = NAMES.index(name)
    p, aa = high_level_pose({1: (number, 0, 63, 0)}), high_level_pose({1: (10, 0, 63, 0)})
    neutral = pose()
    drop = y(neutral, "2.1") - y(p, "2.1")
    assert 2.5 <= drop < 0.7 * (y(neutral, "2.1") - y(aa, "2.1"))  # slightly open, well short of aa
    mouth = _mouth(name)
    assert int(_is(mouth, STYLE.tongue).sum()) >= 20  # some tongue shows
    assert int(_is(mouth, STYLE.teeth).sum()) >= 80  # and the teeth
    assert int(_is(mouth, STYLE.mouth).sum()) >= 15  # between open lips


def test_joy_and_disgust_read_at_full_intensity() -> None:
    neutral = pose()
    joy = high_level_pose({2: (1, 63, 0, 0, 0, 0)})
    for corner in ("2.4", "2.5", "8.3", "8.4"):
        assert y(joy, corner) - y(neutral, corner) >= 5.0  # a broad smile
    assert y(joy, "2.2") - y(joy, "9.10") >= 2.0 and y(joy, "3.3") - y(neutral, "3.3") >= 3.0  # teeth, eyes
    disgust = high_level_pose({2: (5, 63, 0, 0, 0, 0)})
    assert y(disgust, "2.2") - y(neutral, "2.2") >= 5.0 and y(disgust, "9.3") > y(neutral, "9.3")  # lip, nose up
    assert y(disgust, "2.4") < y(neutral, "2.4") and y(disgust, "4.1") < y(neutral, "4.1")  # corners, brows down
    cells = sheet_cells("expressions", CELL)
    view = SHEET_VIEWS["expressions"]
    box = _crop_box(view, (-40.0, 40.0, -95.0, -40.0))  # the mouth and chin of the whole-head view
    neutral_mouth = np.asarray(draw_pose(deform({}), CELL, view=view).crop(box)).astype(np.int64)
    for k in (0, 4):  # joy, disgust: teeth show and the mouth changes over a large area
        mouth = np.asarray(cells[k].crop(box)).astype(np.int64)
        assert int(_is(mouth, STYLE.teeth).sum()) >= 60
        assert int((np.abs(mouth - neutral_mouth).max(axis=-1) > CHANGED).sum()) >= 2 * min_changed_pixels(view)


def test_the_viseme_sheet_is_deterministic() -> None:
    first = animate.png_bytes(contact_sheet("visemes", 96))
    assert first == animate.png_bytes(contact_sheet("visemes", 96))
