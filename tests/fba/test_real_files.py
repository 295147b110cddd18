"""Real and hand-made .fap files: lossless at fap_quant 0 wherever the values fit the range syntax (at
most 31 x 60 = 1860 coded levels); otherwise an error naming frame and FAP with a fap_quant that fits.
At fap_quant 1 every file codes within half a step.

Besides tests/data/fap, set MPEG4FA_REAL_FAP_DIR to a folder of third-party .fap files (e.g. vreng's
data/bap/*.fap or Greta's bin/faps/*.fap) to run the same checks on them.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from mpeg4fa.codecs.fba import EncoderOptions, decode, encode
from mpeg4fa.codecs.fba.quant import max_level
from mpeg4fa.errors import InputError
from mpeg4fa.table.io import read_table

from .fba_roundtrip_support import half_steps

HERE = Path(__file__).resolve().parent.parent / "data" / "fap"
FILES = sorted(HERE.glob("*.fap"))
if os.environ.get("MPEG4FA_REAL_FAP_DIR"):
    FILES += sorted(Path(os.environ["MPEG4FA_REAL_FAP_DIR"]).glob("*.fap"))


def _fits_lossless(values: np.ndarray, mask: np.ndarray) -> bool:
    low = values[:, 10:][mask[:, 2:]] if mask[:, 2:].any() else np.zeros(0)
    return bool(np.all(np.abs(low) <= max_level(0)))


@pytest.mark.parametrize("path", FILES, ids=[p.name for p in FILES])
def test_real_file(path: Path) -> None:
    try:
        table = read_table(path).table
    except InputError:
        pytest.skip("not readable as a table")
    if table.num_frames == 0:
        pytest.skip("empty")
    try:
        data0 = encode(table, EncoderOptions(fap_quant=0), source=str(path))
    except InputError as e:
        if "cannot express" in e.message:  # the frame rate, not the values
            pytest.skip(e.message)
        assert not _fits_lossless(table.values, table.mask)
        assert "frame " in e.message and "FAP " in e.message and e.hint and "fap_quant" in e.hint
    else:
        assert decode(data0, unsent="drop").table == table
    out = decode(encode(table, EncoderOptions(fap_quant=1)), unsent="drop").table
    assert (np.abs(out.values.astype(np.int64) - table.values) <= half_steps(1)).all()
