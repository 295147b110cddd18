"""The codec's fast paths against the plain reference implementations they replace.

P planes are quantised, written and read without the generic syntax machinery (encoder.FAST_P_PLANES,
stream_decoder.FAST_P_PLANES), an I plane's header and data up to its segments are read by the compiled core
(stream_decoder.FAST_I_PLANES), its range lists are read in one go (syntax.FAST_RANGE_LISTS), and
the adaptive models skip their Fenwick tree while a symbol repeats.  Every
output must equal the reference's bit for bit, errors included (message, bit offset, syntax path).
"""

from __future__ import annotations

import copy
import random
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.bits import BitWriter
from mpeg4fa.bits.syntax_io import SyntaxElement
from mpeg4fa.codecs.fba import EncoderOptions, decode, encode_stream, reconstruct
from mpeg4fa.codecs.fba import core as fba_core
from mpeg4fa.codecs.fba import encoder as fba_encoder
from mpeg4fa.codecs.fba import stream_decoder as fba_decoder
from mpeg4fa.codecs.fba import syntax as fba_syntax
from mpeg4fa.codecs.fba.arith import ArithEncoder, decode_segment, encode_segment
from mpeg4fa.codecs.fba.constants import MAX_FREQUENCY
from mpeg4fa.codecs.fba.decoder import IncrementalDecoder
from mpeg4fa.codecs.fba.layout import ReconstructionError, apply_levels, apply_p_levels, layout_for
from mpeg4fa.codecs.fba.models import FenwickModel, PlainModel
from mpeg4fa.errors import InputError, UsageError
from mpeg4fa.table.fap_table import NUM_FIELDS, FapTable
from mpeg4fa.vtts.encoder import split_encoded, split_fba
from tests.hypothesis_profiles import examples, exhaustive

from .fba_strategies import encoder_options, fba_tables

_FAST_SWITCHES = (
    (fba_encoder, "FAST_P_PLANES"),
    (fba_encoder, "FAST_I_PLANES"),
    (fba_decoder, "FAST_P_PLANES"),
    (fba_decoder, "FAST_I_PLANES"),
    (fba_syntax, "FAST_RANGE_LISTS"),
)


@contextmanager
def reference_paths() -> Iterator[None]:
    saved = [getattr(owner, name) for owner, name in _FAST_SWITCHES]
    for owner, name in _FAST_SWITCHES:
        setattr(owner, name, False)
    try:
        yield
    finally:
        for (owner, name), value in zip(_FAST_SWITCHES, saved):
            setattr(owner, name, value)


def outcome(fn: Callable[[], Any]) -> Any:
    """What ``fn`` gives: its value, or its error as (type, message, bit, path)."""
    try:
        return fn()
    except (InputError, UsageError) as e:
        return type(e).__name__, str(e), getattr(e, "bit", None), tuple(getattr(e, "path", None) or ())


def decoded(data: bytes, **kwargs: Any) -> Any:
    def run() -> Any:
        r = decode(data, **kwargs)
        return r.table, r.params, r.planes, r.lost, r.warnings, r.header

    return outcome(run)


def both(fn: Callable[[], Any]) -> tuple[Any, Any]:
    fast = outcome(fn)
    with reference_paths():
        ref = outcome(fn)
    return fast, ref


@settings(max_examples=examples(150), deadline=None)
@given(fba_tables(max_frames=40), encoder_options)
def test_encoder_fast_path_writes_the_reference_bytes(table: Any, options: EncoderOptions) -> None:
    fast, ref = both(lambda: encode_stream(table, options))
    assert fast == ref
    if not isinstance(fast, tuple):
        params = fast.params
        fast_p, ref_p = both(lambda: encode_stream(table, options, pattern=params).data)
        assert fast_p == ref_p
        fast_r, ref_r = both(lambda: reconstruct(table, params))
        assert fast_r == ref_r


@settings(max_examples=examples(150), deadline=None)
@given(fba_tables(max_frames=40), encoder_options, st.sampled_from(("hold", "drop")), st.booleans())
def test_decoder_fast_path_reads_what_the_reference_reads(
    table: Any, options: EncoderOptions, unsent: str, lr_copy: bool
) -> None:
    data = encode_stream(table, options).data
    fast, ref = both(lambda: decoded(data, unsent=unsent, lr_copy=lr_copy))
    assert fast == ref


@settings(max_examples=examples(120), deadline=None)
@given(fba_tables(max_frames=30), encoder_options, st.integers(0, 2**32 - 1), st.booleans())
def test_decoder_fast_path_fails_like_the_reference(
    table: Any, options: EncoderOptions, seed: int, resync: bool
) -> None:
    data = bytearray(encode_stream(table, options).data)
    rng = random.Random(seed)
    if rng.random() < 0.5:
        for _ in range(rng.randint(1, 4)):
            data[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
        bad = bytes(data)
    else:
        bad = bytes(data[: rng.randrange(len(data) + 1)])
    fast, ref = both(lambda: decoded(bad, resync=resync))
    assert fast == ref


def _vtts_like_table(seed: int, n: int = 30) -> FapTable:
    """Visemes, an expression and a few low-level FAPs wandering: the planes the fast paths take."""
    rng = np.random.default_rng(seed)
    mask = np.zeros((n, 68), bool)
    mask[:, [0, 1, 2, 18, 19, 30, 47]] = True
    values = np.zeros((n, 76), np.int64)
    values[:, 0], values[:, 1] = rng.integers(0, 15, n), rng.integers(0, 15, n)
    values[:, 2], values[:, 4], values[:, 5] = rng.integers(0, 64, n), rng.integers(0, 7, n), rng.integers(0, 64, n)
    for c in (10, 11, 28, 29, 40, 57):
        values[:, c] = np.cumsum(rng.integers(-40, 41, n))
    return FapTable(25, mask, values)


def test_every_truncation_and_bit_flip_of_one_stream() -> None:
    """Three streams of one layout (30 frames, a start code every plane), cut and bit-flipped.

    Every 3rd cut and every 7th bit of the layout (every bit position of a byte, in turn), each on one of
    the three streams: stream k takes the cuts 3k, 3k + 9, ... and the bits 7k, 7k + 21, ...  Under the
    ``nightly`` profile or ``MPEG4FA_FULL_ROBUSTNESS=1`` (``exhaustive()``) every stream is cut at every byte
    and has every bit flipped.
    """
    full = exhaustive()
    for seed in range(3):
        data = encode_stream(_vtts_like_table(seed), EncoderOptions(plane_start_codes="all")).data
        for cut in range(len(data) + 1) if full else range(3 * seed, len(data) + 1, 9):
            fast, ref = both(lambda data=data, cut=cut: decoded(data[:cut], resync=True))
            assert fast == ref
        for bit in range(len(data) * 8) if full else range(7 * seed, len(data) * 8, 21):
            bad = bytearray(data)
            bad[bit >> 3] ^= 0x80 >> (bit & 7)
            fast, ref = both(lambda bad=bad: decoded(bytes(bad)))
            assert fast == ref


def test_every_bit_of_the_first_i_planes_flipped(monkeypatch: pytest.MonkeyPatch) -> None:
    """The compiled reader of an I plane's header and data up to its segments (``_fbacore.i_plane_head``), and
    of the rest (``i_plane_body``: begin_intra, the segments, the levels), take only what they read as the
    reference does and leave the rest to it: every bit of the first 1,200 of a
    stream with an I plane every 2nd frame, time codes, partial masks (fap_mask_type 1 and 2) and a plane start
    code before each I plane, flipped in turn, and every cut there, decode as on the reference path (value,
    or error with its message, bit and path)."""
    data = encode_stream(
        _vtts_like_table(5, n=8), EncoderOptions(plane_start_codes="intra", time_codes=True, intra_period=2)
    ).data
    taken: list[Any] = []
    bodies: list[Any] = []
    real, real_body = fba_core.i_plane_head, fba_core.i_plane_body
    if real is not None and real_body is not None:  # the compiled core: the fast paths must be the ones tried
        monkeypatch.setattr(fba_core, "i_plane_head", lambda *a: taken.append(real(*a)) or taken[-1])
        monkeypatch.setattr(fba_core, "i_plane_body", lambda *a: bodies.append(real_body(*a)) or bodies[-1])
    fast, ref = both(lambda: decoded(data))
    assert fast == ref and not isinstance(fast[0], str)
    if real is not None:  # the stream's four I planes, each read by both compiled functions
        assert sum(t is not None for t in taken) == 4 and len(bodies) == 4 and None not in bodies
    bodies.clear()
    for bit in range(min(len(data) * 8, 1200)):
        bad = bytearray(data)
        bad[bit >> 3] ^= 0x80 >> (bit & 7)
        fast, ref = both(lambda bad=bad: decoded(bytes(bad)))
        assert fast == ref, bit
    if real is not None:  # flips in the I planes' data: uniform models decode any bits, so all were taken
        assert sum(b is not None for b in bodies) > 1000
    bodies.clear()
    for cut in range(min(len(data), 150) + 1):
        fast, ref = both(lambda cut=cut: decoded(data[:cut], resync=True))
        assert fast == ref, cut
    if real is not None:  # cuts in an I plane's segments: the body refused them (the reference raised)
        assert None in bodies and any(b is not None for b in bodies)
    # Each fixed-length element of the I planes' headers and data set to 0 and to all ones (a reserved time
    # code, a BAP or empty fba_object_mask, DCT coding, a marker bit 0, a huge skip: values one flip cannot
    # make), and the frame rate's fields all 0 at once (0 fps).
    trace: list[SyntaxElement] = []
    decode(data, trace=trace)
    head = [e for e in trace if e.nbits and "decode_ifap" not in e.path and "decode_pfap" not in e.path]
    assert {"time_code_hours", "coding_type", "fap_mask_type", "marker_bit"} <= {e.name for e in head}
    cases = [[(e, value)] for e in head for value in (0, (1 << e.nbits) - 1)]
    cases += [[(e, 0) for e in head if "decode_frame_rate" in e.path and e.bit < 300]]
    for case in cases:
        bad = data
        for e, value in case:
            bad = _with_bits(bad, e.bit, e.nbits, value)
        fast, ref = both(lambda bad=bad: decoded(bad, resync=True))
        assert fast == ref, case


def _with_bits(data: bytes, bit: int, nbits: int, value: int) -> bytes:
    """``data`` with the ``nbits`` bits from ``bit`` replaced by ``value``."""
    whole = int.from_bytes(data, "big")
    shift = len(data) * 8 - bit - nbits
    whole = (whole & ~(((1 << nbits) - 1) << shift)) | (value << shift)
    return whole.to_bytes(len(data), "big")


def test_an_i_plane_the_writer_must_handle_is_left_to_it(monkeypatch: pytest.MonkeyPatch) -> None:
    """encoder._i_payload returns None, changing neither the plane nor the coding state, for planes the writer
    raises on or treats otherwise: too few mask types, a mask entry that is not 0 or 1, a level more than its
    segment's models, a reserved time code, a BAP mask; for the plane as the encoder made it, it writes."""
    seen: list[tuple[Any, Any]] = []
    real = fba_encoder._i_payload

    def spy(plane: Any, st: Any) -> Any:
        seen.append((copy.deepcopy(plane), copy.deepcopy(st)))
        return real(plane, st)

    monkeypatch.setattr(fba_encoder, "_i_payload", spy)
    monkeypatch.setattr(fba_core, "encode_i_plane", None)  # the compiled I planes come first: the Python path
    encode_stream(_vtts_like_table(3, n=4), EncoderOptions(time_codes=True))
    plane, st = seen[0]
    assert real(copy.deepcopy(plane), copy.deepcopy(st)) is not None
    changes: list[Callable[[Any], None]] = [
        lambda p: p.fap_mask_type.pop(),
        lambda p: p.fap_mask.__setitem__(18, 2),
        lambda p: p.faps.append(0),
        lambda p: p.viseme.append(0),
        lambda p: setattr(p, "time_code_hours", 24),
        lambda p: setattr(p, "fba_object_mask", 3),
        lambda p: setattr(p, "viseme_def", 2),
    ]
    for change in changes:
        bad, state = copy.deepcopy(plane), copy.deepcopy(st)
        change(bad)
        before = copy.deepcopy(bad)
        assert real(bad, state) is None
        assert bad == before and state.codes == st.codes and state.layout == st.layout


@pytest.mark.skipif(fba_core.COMPILED is None, reason="the compiled core is not built")
def test_the_compiled_i_planes_write_what_i_payload_writes(monkeypatch: pytest.MonkeyPatch) -> None:
    """encoder._compiled_i_payload (``_fbacore.encode_i_plane``) writes every I plane of streams with time codes,
    partial masks, skips, start codes and both range styles as _i_payload does (the same bytes, segments and
    legacy stops), and leaves what it refuses, with nothing changed, to the Python path."""
    assert fba_core.COMPILED is not None
    real = fba_core.COMPILED.encode_i_plane
    calls: list[tuple[Any, ...]] = []
    taken: list[Any] = []
    monkeypatch.setattr(
        fba_core, "encode_i_plane", lambda *a: calls.append(copy.deepcopy(a)) or taken.append(real(*a)) or taken[-1]
    )
    rng = random.Random(4)
    for seed in range(6):
        table = _vtts_like_table(seed, n=60)
        sent = table.mask.copy()
        sent[rng.randrange(10, 50) :, rng.choice((18, 19, 30, 47))] = False  # a mask change: another I plane
        table = FapTable(table.fps, sent, table.values * sent[:, fba_syntax_fields()])
        options = EncoderOptions(
            time_codes=seed % 2 == 0,
            plane_start_codes=("intra", "all", "none")[seed % 3],
            partial_mask_type=1 + seed % 2,
            ranges=("default", "tight")[seed % 2],
            fap_quant=(1, 0, 5)[seed % 3],
            intra_period=(10, 25, 0)[seed % 3],
        )
        calls.clear()
        taken.clear()
        compiled = encode_stream(table, options)
        with monkeypatch.context() as m:
            m.setattr(fba_core, "encode_i_plane", None)
            python = encode_stream(table, options)
        assert compiled.data == python.data and compiled.segments == python.segments
        assert compiled.legacy_stops == python.legacy_stops and compiled.plane_bits == python.plane_bits
        assert len(taken) == compiled.intra_planes >= 2 and None not in taken  # each I plane written in C
    args = calls[0]
    assert real(*copy.deepcopy(args)) is not None
    for position, bad in (
        (2, bytes([3] * 10)),  # every group full by its type: the mask says otherwise
        (3, bytes(68)),  # another mask than the layout's
        (4, bytes([32]) * len(args[4])),  # range codes past 5 bits
        (11, [*args[11][:-1], 10**6]),  # a level outside its I range
        (12, (2, 0, 0)),  # a 1-bit field of 2
    ):
        changed = list(copy.deepcopy(args))
        changed[position] = bad
        codes = copy.deepcopy(changed[5])
        assert real(*changed) is None, position
        assert changed[5] == codes  # the codes in force unchanged
    for position, bad in ((0, bytes(16)), (4, bytes(3)), (6, bytes(16))):
        changed = list(copy.deepcopy(args))
        changed[position] = bad
        with pytest.raises(UsageError):
            real(*changed)


def fba_syntax_fields() -> Any:
    """Each table field's FAP (0-based): a FAP mask to field columns."""
    from mpeg4fa.table.fap_table import field_fap

    return np.array([field_fap(c) - 1 for c in range(NUM_FIELDS)])


def test_range_lists_missing_codes_are_written_as_the_element_loop_writes_them() -> None:
    """A hand-made I plane whose range lists lack some masked FAPs: the one-go writer (syntax.pack_range_list,
    store_range_list) writes the same bits as the element-by-element loop and leaves the same codes (0 for the
    missing ones) in the plane; the encoder itself always gives every code."""

    def written(fast: bool) -> tuple[int, int, dict[int, int], dict[int, int]]:
        plane = fba_syntax.FbaPlane(fap_quant=2, is_frame_rate=True, frame_rate=25)
        plane.fap_mask = [n % 3 == 0 for n in range(68)]
        plane.fap_mask_type = [1] * 10
        plane.faps = [0] * sum(plane.fap_mask[2:])
        plane.viseme = [0, 0, 0]
        plane.i_new_max = {n: 7 for n in range(3, 69, 2) if plane.fap_mask[n - 1]}
        plane.p_new_min = {4: 9}
        writer = BitWriter()
        saved = fba_syntax.FAST_RANGE_LISTS
        fba_syntax.FAST_RANGE_LISTS = fast
        try:
            fba_syntax.fba_object_plane(fba_syntax.SyntaxWriter(writer), fba_syntax.CodingState(), plane)
        finally:
            fba_syntax.FAST_RANGE_LISTS = saved
        value, nbits = writer.bits_from(0)
        return value, nbits, plane.i_new_max, plane.p_new_min

    fast, ref = written(True), written(False)
    assert fast == ref
    assert 0 in fast[2].values() and fast[3][4] == 9 and len(fast[3]) > 1


def test_range_codes_for_no_low_level_fap_are_refused() -> None:
    """begin_intra keeps the range codes in lists indexed by FAP number: a code for a number outside 3..68 (a
    hand-made plane) is a UsageError, not a silent write to another FAP's code."""
    plane = fba_syntax.FbaPlane()
    plane.i_new_max = {-1: 31}
    with pytest.raises(UsageError, match="FAPs 3..68"):
        fba_syntax.CodingState().begin_intra(plane)


@settings(max_examples=examples(60), deadline=None)
@given(fba_tables(max_frames=30))
def test_incremental_decoder_fast_path(table: Any) -> None:
    data = encode_stream(table, EncoderOptions(plane_start_codes="all")).data
    config, units = split_fba(data)

    def run() -> list[Any]:
        dec = IncrementalDecoder(config)
        return [dec.push(payload, k) for k, (payload, *_rest) in enumerate(units)]

    fast, ref = both(run)
    assert fast == ref


@settings(max_examples=examples(80), deadline=None)
@given(fba_tables(max_frames=40), encoder_options)
def test_splitting_by_the_encoders_plane_offsets_equals_splitting_by_decoding(
    table: FapTable, options: EncoderOptions
) -> None:
    from dataclasses import replace

    carriage = replace(options, header="vos", plane_start_codes="all")
    result = encode_stream(table, carriage)
    assert split_encoded(result) == split_fba(result.data)


def test_incremental_decoder_keeps_no_plane_history() -> None:
    table = _vtts_like_table(7, n=400)
    config, units = split_fba(encode_stream(table, EncoderOptions(plane_start_codes="all")).data)
    dec = IncrementalDecoder(config)
    frames = sum(dec.push(payload, k).num_frames for k, (payload, *_rest) in enumerate(units))
    assert frames == table.num_frames
    assert len(dec._dec.infos) == 0 and dec._dec.infos_dropped == len(units)
    assert len(dec._dec.rows.frames) == 1 and len(dec._dec.rows.values) == 8 * NUM_FIELDS


def test_plane_records_are_the_sequence_of_plane_infos_they_replaced() -> None:
    """DecodeResult.planes (PlaneRecords: one int64 array and the time codes) reads, compares and hashes as
    the tuple of PlaneInfo it was before session 13, whether the compiled P runs packed its records or the
    reference path appended them one by one."""
    import pickle

    from mpeg4fa.codecs.fba import PlaneInfo, PlaneRecords

    a = PlaneInfo(0, 0, 40, 900, True, 1, 0, True, (0, 0, 1))
    b = PlaneInfo(1, 1, 900, 1000, False, 1, 2, False, None)
    records = PlaneRecords([a, b])
    assert len(records) == 2 and tuple(records) == (a, b) and records[0] == a and records[-1] == b
    assert records[::-1] == (b, a) and records[5:] == ()
    for index in (2, -3):
        with pytest.raises(IndexError):
            records[index]
    assert type(records[0].is_intra) is bool and type(records[1].has_start_code) is bool
    assert records.column("frame") == (0, 1) and records.column("is_intra") == (True, False)
    assert records.column("time_code") == ((0, 0, 1), None) and records.has_time_codes()
    assert records == (a, b) and (a, b) == records and hash(records) == hash((a, b))
    assert records != [a, b] and records != (a,) and records != (a, b._replace(skip=3))
    copied = records.copy()
    records.replace_last(b._replace(frame=7, time_code=(0, 0, 2)))
    assert records[1].frame == 7 and records[1].time_code == (0, 0, 2) and copied == (a, b)
    assert pickle.loads(pickle.dumps(records)) == records
    records.clear()
    assert len(records) == 0 and records == () and not records.has_time_codes()
    with pytest.raises(UsageError, match="8 int64s"):
        records.extend_packed(bytes(63))
    with pytest.raises(UsageError, match="no plane record"):
        records.replace_last(a)
    table = _vtts_like_table(3, n=60)
    data = encode_stream(table, EncoderOptions(intra_period=25, time_codes=True)).data
    compiled = decode(data).planes
    with fba_core.using("pure"):
        pure = decode(data).planes
    with reference_paths():
        reference = decode(data).planes
    assert len(compiled) == 60 and sum(p.is_intra for p in compiled) == 3 and compiled.has_time_codes()
    assert [p.time_code is not None for p in compiled] == [p.is_intra for p in compiled]
    assert compiled == pure == reference and tuple(compiled) == tuple(reference)
    assert [p.frame for p in compiled] == list(range(60)) and compiled[-1].end == compiled.column("end")[-1]


def test_apply_p_levels_matches_apply_levels() -> None:
    rng = random.Random(9)
    for _ in range(300):
        mask = [rng.random() < 0.4 for _ in range(68)]
        layout = layout_for(mask, rng.choice([0, 1, 2, 7]))
        recon = [rng.randrange(-5, 6) for _ in range(76)]
        recon[0], recon[1], recon[4], recon[6] = (
            rng.randrange(15),
            rng.randrange(15),
            rng.randrange(7),
            rng.randrange(7),
        )
        viseme = [rng.randrange(-16, 17) for _ in layout.viseme_cols]
        expression = [rng.randrange(-8, 9) for _ in layout.expression_cols]
        faps = [rng.choice([rng.randrange(-3, 4), 2**31 // max(s, 1)]) for s in layout.low_steps]
        defs = (rng.randrange(2), rng.randrange(2), rng.randrange(2))
        a, b = list(recon), list(recon)
        errors = []
        for fn, state in ((apply_p_levels, a), (lambda *args: apply_levels(args[0], False, *args[1:]), b)):
            try:
                fn(layout, viseme, expression, defs, faps, state)
                errors.append(None)
            except ReconstructionError as e:
                errors.append((str(e), e.column))
        assert errors[0] == errors[1]
        assert a == b


def test_layouts_are_shared_and_equal_to_fresh_ones() -> None:
    mask = [i % 3 == 0 for i in range(68)]
    first, again = layout_for(mask, 2), layout_for(list(mask), 2)
    assert first is again
    assert layout_for(mask, 3) is not first
    assert first.low_mults == tuple(s or 1 for s in first.low_steps)


def test_the_layout_cache_keeps_sharing_once_full() -> None:
    """The cache is bounded (1,024 layouts): past that the oldest go, and a new layout is still shared
    (it was once left out for good, which made the test above depend on what ran before it)."""
    for fap_quant in range(1, 1200):
        layout_for([True] * 68, fap_quant)
    mask = [i % 5 == 0 for i in range(68)]
    assert layout_for(mask, 4) is layout_for(list(mask), 4)


@pytest.mark.parametrize("n", [1, 2, 13, 127, 721])
def test_repeat_cache_through_halvings_matches_the_plain_model(n: int) -> None:
    """Long runs of one symbol (the cache), switches, and totals reaching MAX_FREQUENCY (halving)."""
    rng = random.Random(n)
    symbols: list[int] = []
    while len(symbols) < 3 * MAX_FREQUENCY:
        symbols += [rng.randrange(n)] * rng.choice([1, 1, 2, 5, 40, 400])
    fast = [FenwickModel(n)]
    plain = PlainModel(n)
    ref = BitWriter()
    coder = ArithEncoder(ref)
    out = BitWriter()
    for start in range(0, len(symbols), 997):  # segments of up to 997 symbols on one model
        part = symbols[start : start + 997]
        out.write_u(*encode_segment(fast * len(part), part))
        for s in part:
            coder.encode(s, plain.cumul)
            plain.update(s)
        coder.flush()
    assert out.getvalue() == ref.getvalue()
    assert fast[0].cumul_list() == plain.cumul_list() and fast[0].total == plain.total
    assert [fast[0].bounds(s) for s in range(n)] == [plain.bounds(s) for s in range(n)]
    data = out.getvalue() + b"\xff\xff\xff"
    model = [FenwickModel(n)]
    pos, got = 0, []
    for start in range(0, len(symbols), 997):
        part, pos = decode_segment(data, len(data) * 8, pos, model * len(symbols[start : start + 997]))
        got += part
    assert got == symbols
    assert model[0].cumul_list() == plain.cumul_list()
