"""The streaming FAP-path decoder (one access unit in, its frames out) equals the whole-stream decode.

Its per-plane path (``planes.next_row`` in plain Python) must give, for every unsent policy and with or
without the left/right copy, the frames that the array path (``frames_from_planes``) gives for the
whole stream; and the streamed ``.fap`` text must be the batch text but for the header's frame count.
"""

from __future__ import annotations

import io

from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.codecs.fba import EncoderOptions, decode, encode_stream
from mpeg4fa.codecs.fba.decoder import IncrementalDecoder
from mpeg4fa.face.tables import LR_PAIRS
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.table.fapfile import write_fap_text
from mpeg4fa.vtts.encoder import encode_table, flexmux_bytes, split_fba
from mpeg4fa.vtts.streaming import stream_fap_path
from tests.fba.fba_strategies import fba_tables
from tests.hypothesis_profiles import examples

_ONE_SIDED = FapTable.from_frames(
    25,
    [  # each frame sends one side of a left/right pair only, or both, or neither, with skipped frames
        {LR_PAIRS[0][0]: 40, 3: 10},
        {LR_PAIRS[0][1]: -25, 1: (3, 7, 40, 0)},
        {},
        {},
        {LR_PAIRS[1][0]: 5, LR_PAIRS[1][1]: 9, 2: (1, 60, 4, 3, 0, 0)},
        {LR_PAIRS[1][1]: 12},
    ],
)


def _check(table: FapTable, unsent: str, lr_copy: bool) -> None:
    data = encode_stream(table, EncoderOptions(plane_start_codes="all")).data
    config, units = split_fba(data)
    decoder = IncrementalDecoder(config, unsent=unsent, lr_copy=lr_copy)  # type: ignore[arg-type]
    chunks = [decoder.push(payload, k) for k, (payload, *_rest) in enumerate(units)]
    assert FapTable.concat(chunks) == decode(data, unsent=unsent, lr_copy=lr_copy).table  # type: ignore[arg-type]


def test_one_sided_pairs_and_skips_for_every_policy() -> None:
    for unsent in ("hold", "drop"):
        for lr_copy in (False, True):
            _check(_ONE_SIDED, unsent, lr_copy)


@settings(max_examples=examples(60), deadline=None)
@given(fba_tables(max_frames=30), st.sampled_from(["hold", "drop"]), st.booleans())
def test_incremental_decoder_equals_the_whole_stream_decode(table: FapTable, unsent: str, lr_copy: bool) -> None:
    _check(table, unsent, lr_copy)


@settings(max_examples=examples(30), deadline=None)
@given(fba_tables(max_frames=30))
def test_streamed_fap_text_is_the_batch_text(table: FapTable) -> None:
    encoded = encode_table(table, EncoderOptions())
    out = io.StringIO()
    frames = stream_fap_path(io.BytesIO(flexmux_bytes(encoded)), out, "fap")
    batch = write_fap_text(decode(encoded.fba.data).table)
    assert frames == table.num_frames
    streamed_head, _, streamed_frames = out.getvalue().partition("\n")
    batch_head, _, batch_frames = batch.partition("\n")
    assert streamed_frames == batch_frames
    assert streamed_head.split()[:3] == batch_head.split()[:3] and streamed_head.split()[3] == "0"
