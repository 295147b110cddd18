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


def test_the_fap_core_sections_timers_count_what_the_codec_does() -> None:
    """The P runs' symbol count (the decoded P planes times their models) and the stage profile: each stage is
    timed where the codec calls it (a stage renamed or bypassed shows as 0 s), and nothing is left patched."""
    if not core.compiled_available():
        pytest.skip("the compiled FAP core is not built")
    from mpeg4fa.codecs.fba import decode
    from tools.bench.fapcore import DECODE_STAGES, ENCODE_STAGES, _p_runs_alone, _stages

    table = dense_table(2, seed=1)  # 50 frames, 66 FAPs: one I plane, 49 P planes
    with core.using("compiled"):
        result = encode_stream(table)
        _, symbols = _p_runs_alone(result.data, 1)
        assert symbols == (result.planes - result.intra_planes) * 66
        for fn, stages in ((lambda: decode(result.data), DECODE_STAGES), (lambda: encode_stream(table), ENCODE_STAGES)):
            before = [getattr(owner, name) for _, owner, name in stages]
            total, parts = _stages(fn, stages, 1)
            assert all(seconds > 0 for _, seconds in parts), parts
            assert sum(s for label, s in parts if not label.startswith("  ")) <= total
            assert [getattr(owner, name) for _, owner, name in stages] == before


@pytest.mark.parametrize("kind", ["pure", "compiled"])
def test_the_coder_account_sees_every_segment_the_encoder_writes(kind: str) -> None:
    """The compression section's account wraps the segment coder wherever the encoder calls it (the I-plane
    writer passes levels with their minima; it took three arguments and broke `make bench`): every segment
    counted, its bits those in the stream; on the compiled core too, whose P runs bypass the segment coder."""
    if kind == "compiled" and not core.compiled_available():
        pytest.skip("the compiled FAP core is not built")
    from tools.bench.coder import CoderAccount, account_arithmetic_coding
    from tools.bench.coder import account as coder_account

    table = dense_table(2, seed=1)  # 50 frames, 66 FAPs: I and P planes
    account = CoderAccount()
    with core.using("pure"), account_arithmetic_coding(account):
        result = encode_stream(table)
    assert account.segments == len(result.segments) == table.num_frames
    assert account.bits == sum(end - start for start, end in result.segments)
    assert account.symbols == result.symbols
    with core.using(kind):  # the section's own call, whatever core is selected, counts every symbol
        accounts = coder_account([table], table)
    assert accounts["66 FAPs"][0].symbols == accounts["typical VTTS"][0].symbols == result.symbols
