"""The benchmark's own machinery, on tiny inputs (``make bench`` itself is not run by the suite): what it
times must be what the codec does."""

from __future__ import annotations

import pytest

from mpeg4fa.codecs.fba import core, encode_stream
from tools.bench.corpus import dense_table
from tools.bench.fapcore import _coder, _record_segments


@pytest.mark.parametrize("kind", ["pure", "compiled"])
def test_the_fap_core_section_replays_the_segments_the_encoder_codes(kind: str) -> None:
    """The recorded segments are the encoder's (symbols after their offsets, within their models), and each
    replays through the core to the same bits and decodes back to its end (``_coder`` checks that)."""
    if kind == "compiled" and not core.compiled_available():
        pytest.skip("the compiled FAP core is not built")
    table = dense_table(2, seed=1)  # 50 frames, 66 FAPs
    with core.using("pure"):
        record = _record_segments(table)
    assert len(record) >= table.num_frames
    for models, symbols in record:
        assert len(models) == len(symbols)
        assert all(0 <= s < (m if isinstance(m, int) else m.n) for m, s in zip(models, symbols))
    with core.using(kind):
        _coder(record, 1)
    assert sum(len(s) for _, s in record) >= encode_stream(table).symbols
