"""The benchmark's FAP-table corpus: long tables with all 66 low-level FAPs moving, generated from a seed.

Committed as this generator rather than as files: the same seed gives the same table on every machine
(numpy's PCG64 stream and integer rounding only).  Each FAP follows its own smooth path, the way captured
or animated faces move: random key poses at random intervals (0.15..1.5 s), joined by cubic ease
curves, about a third of them a return to rest, plus a slow sway and a little measurement noise
(sub-quantum jitter).  Every frame differs from every other one (checked), so a general-purpose
compressor finds no repeated frames to exploit that the FAP coder's frame skipping could not use too.

    from fap_tables import dense_table
    table = dense_table(seconds=300, seed=1)            # realistic ranges
    small = dense_table(seconds=300, seed=2, limit=1860)  # codable at fap_quant 0
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from mpeg4fa.face.tables import FAPS
from mpeg4fa.table.fap_table import NUM_FIELDS, FapTable

__all__ = ["LOW_LEVEL", "dense_table"]

LOW_LEVEL = tuple(range(3, 69))


def _path(
    rng: np.random.Generator, n: int, fps: float, low: int, high: int, quantum: int, amplitude: float
) -> np.ndarray:
    """One FAP's values for n frames within [low, high]; key poses within +-amplitude/2 of the range."""
    t = np.arange(n) / fps
    keys_t = [0.0]
    while keys_t[-1] < t[-1] + 2:
        keys_t.append(keys_t[-1] + float(rng.uniform(0.15, 1.5)))
    span = amplitude * (high - low)
    centre = 0.0 if low < 0 else 0.1 * high
    keys_v = np.where(rng.random(len(keys_t)) < 0.35, centre, rng.uniform(-0.5, 0.5, len(keys_t)) * span + centre)
    kt = np.array(keys_t)
    i = np.searchsorted(kt, t, side="right") - 1
    u = (t - kt[i]) / (kt[i + 1] - kt[i])
    ease = u * u * (3 - 2 * u)  # zero slope at each key pose
    x = keys_v[i] + (keys_v[i + 1] - keys_v[i]) * ease
    x += 0.05 * span * np.sin(2 * np.pi * float(rng.uniform(0.05, 0.2)) * t + float(rng.uniform(0, 6.3)))
    x += rng.normal(0.0, 0.4 * quantum, n)
    return np.clip(np.rint(x), low, high).astype(np.int64)


def dense_table(
    seconds: float = 300, seed: int = 1, fps: int = 25, limit: int | None = None, amplitude: float = 0.4
) -> FapTable:
    """A table of ``seconds`` at ``fps`` with FAPs 3..68 all present and moving (FAPs 1, 2 absent).

    ``limit`` narrows every FAP's range to +-limit: 1860 makes a table that fap_quant 0 (lossless) can code,
    whose range syntax reaches only 31 x 60 raw units (head and eyeball rotations then move by about 1 degree).
    ``amplitude`` is the key poses' spread as a fraction of each FAP's range (0.4: within +-20 %).  No frame
    repeats, neither as values nor quantised with each FAP's QP (what fap_quant 1 codes): checked.
    """
    n = int(seconds * fps)
    rng = np.random.default_rng(seed)
    mask = np.zeros((n, 68), bool)
    values = np.zeros((n, NUM_FIELDS), np.int64)
    for number in LOW_LEVEL:
        info = FAPS[number - 1]
        low, high = info.value_range()
        if limit is not None:
            low, high = max(low, -limit), min(high, limit)
        mask[:, number - 1] = True
        values[:, number + 7] = _path(rng, n, fps, low, high, info.quant_step, amplitude)
    steps = np.array([FAPS[number - 1].quant_step for number in LOW_LEVEL])
    levels = np.floor_divide(values[:, 10:76] + steps // 2, steps)  # rounding to the nearest level
    if len(np.unique(values, axis=0)) != n or len(np.unique(levels, axis=0)) != n:
        raise AssertionError("the generated table repeats a frame")
    return FapTable(Fraction(fps), mask, values)
