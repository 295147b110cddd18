"""Hypothesis strategies for FBA round trips: FapTables whose values every fap_quant can code."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import strategies as st

from mpeg4fa.codecs.fba import EncoderOptions
from mpeg4fa.face.tables import HIGH_LEVEL_FIELDS
from mpeg4fa.table.fap_table import NUM_FIELDS, FapTable

FPS = (
    Fraction(25),
    Fraction(30000, 1001),
    Fraction(24000, 1001),
    Fraction(10),
    Fraction(50),
    Fraction(25, 2),
)


@st.composite
def fba_tables(draw: st.DrawFn, max_frames: int = 12, limit: int = 1845) -> FapTable:
    """Tables with changing masks, repeated frames and extremes; |low-level values| <= ``limit``.

    1845 is the largest magnitude that every fap_quant can code for every FAP (1860 - 31 + 1 + 15).
    """
    fps = draw(st.sampled_from(FPS))
    n = draw(st.integers(1, max_frames))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    density = draw(st.sampled_from((0.03, 0.2, 0.6, 1.0)))
    masks = [rng.random(68) < density for _ in range(draw(st.integers(1, 3)))]
    mask = np.array(
        [masks[min(int(rng.integers(0, len(masks) + 2)), len(masks) - 1)] if k else masks[0] for k in range(n)]
    )
    values = np.zeros((n, NUM_FIELDS), np.int64)
    row = np.zeros(NUM_FIELDS, np.int64)
    spread = draw(st.sampled_from((3, 60, limit)))
    for k in range(n):
        if k == 0 or rng.random() < 0.6:  # else repeat the previous frame (skippable)
            change = rng.random(NUM_FIELDS) < 0.7
            step = rng.integers(-spread, spread + 1, NUM_FIELDS)
            row = np.where(change, row + step, row)
        row = np.clip(row, -limit, limit)
        for c, f in enumerate(HIGH_LEVEL_FIELDS):
            if rng.random() < 0.5:
                row[c] = rng.integers(f.i_min, f.i_max + 1)
            row[c] = min(max(row[c], f.i_min), f.i_max)
        values[k] = row
    for _ in range(draw(st.integers(0, 2))):  # extremes, so that shrinking can reach them
        k = draw(st.integers(0, n - 1))
        c = draw(st.integers(10, NUM_FIELDS - 1))
        values[k, c] = draw(st.sampled_from((-limit, limit, 0)))
    return FapTable(fps, mask, values)


encoder_options = st.builds(
    EncoderOptions,
    fap_quant=st.sampled_from((0, 0, 1, 2, 3, 7, 31)),
    intra_period=st.integers(0, 5),
    skip_frames=st.booleans(),
    time_codes=st.booleans(),
    plane_start_codes=st.sampled_from(("none", "intra", "all")),
    header=st.sampled_from(("vos", "vo", "none")),
    partial_mask_type=st.sampled_from((1, 2)),
    ranges=st.sampled_from(("tight", "default")),
)
