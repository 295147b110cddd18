"""The arithmetic coder: fast segment coder vs the bit-serial reference, vs an exact-fraction coder, round
trips, start-code emulation prevention and the stuffed-bit-in-the-look-ahead edge case (fba.md s7)."""

from __future__ import annotations

import random
from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.bits import BitReader, BitWriter, EndOfStream
from mpeg4fa.codecs.fba.arith import ArithDecoder, ArithEncoder, StuffingError, decode_segment, encode_segment
from mpeg4fa.codecs.fba.constants import ZERO_RUN_LIMIT
from mpeg4fa.codecs.fba.models import FenwickModel, Model, PlainModel
from tests.hypothesis_profiles import examples

from .fba_exact_coder import as_fraction, exact_decode, exact_encode, unstuff


def _bits(value: int, count: int) -> list[int]:
    return [(value >> (count - 1 - i)) & 1 for i in range(count)]


def _uniform_cumul(n: int) -> list[int]:
    return [n - j for j in range(n + 1)]


def _plan(rng: random.Random, segments: int) -> tuple[list[int], list[tuple[bool, list[int]]]]:
    """Model sizes and, per segment, (adaptive?, symbols), skewed so that the models learn."""
    sizes = [rng.choice([1, 2, 3, 7, 15, 29, 127, 721, 3721]) for _ in range(rng.randint(1, 6))]
    skew = rng.random()
    plan = []
    for _ in range(segments):
        adaptive = rng.random() < 0.7
        plan.append((adaptive, [n // 2 if rng.random() < skew else rng.randrange(n) for n in sizes]))
    return sizes, plan


def test_fast_encoder_matches_reference_bit_for_bit() -> None:
    rng = random.Random(11)
    for _ in range(400):
        sizes, plan = _plan(rng, rng.randint(1, 5))
        fast_models = [FenwickModel(n) for n in sizes]
        plain_models = [PlainModel(n) for n in sizes]
        fast, ref = BitWriter(), BitWriter()
        coder = ArithEncoder(ref)
        for adaptive, symbols in plan:
            models: list[Model] = list(fast_models) if adaptive else list(sizes)
            fast.write_u(*encode_segment(models, symbols))
            for n, model, s in zip(sizes, plain_models, symbols):
                if adaptive:
                    coder.encode(s, model.cumul)
                    model.update(s)
                else:
                    coder.encode(s, _uniform_cumul(n))
            coder.flush()
            fast.write_u(5, 3)
            ref.write_u(5, 3)
        assert fast.getvalue() == ref.getvalue()


def test_fast_decoder_matches_reference_decoder() -> None:
    rng = random.Random(12)
    checked = 0
    for _ in range(300):
        sizes, plan = _plan(rng, rng.randint(1, 4))
        enc_models = [FenwickModel(n) for n in sizes]
        w = BitWriter()
        for adaptive, symbols in plan:
            w.write_u(*encode_segment(list(enc_models) if adaptive else list(sizes), symbols))
            w.write_u(0b101, 3)
        w.write_u(0xFFFF, 16)  # room for the reference decoder's look-ahead
        data = w.getvalue()
        fast_models = [FenwickModel(n) for n in sizes]
        plain_models = [PlainModel(n) for n in sizes]
        reader = BitReader(data)
        ref = ArithDecoder(reader)
        pos = 0
        for adaptive, symbols in plan:
            got, end = decode_segment(data, len(data) * 8, pos, list(fast_models) if adaptive else list(sizes))
            ref.reset()
            ref_got = []
            for n, model in zip(sizes, plain_models):
                if adaptive:
                    s = ref.decode(model.cumul)
                    model.update(s)
                else:
                    s = ref.decode(_uniform_cumul(n))
                ref_got.append(s)
            ref.adjust_bits()
            assert got == ref_got == symbols
            assert reader.tell() == end
            assert reader.read_u(3) == 0b101
            pos = end + 3
            checked += 1
    assert checked > 300


def _steps(sizes: list[int], symbols: list[int], adaptive: bool) -> tuple[list[tuple[int, int, int]], list[list[int]]]:
    models = [PlainModel(n) for n in sizes]
    steps, tables = [], []
    for model, n, s in zip(models, sizes, symbols):
        cumul = model.cumul_list() if adaptive else _uniform_cumul(n)
        steps.append((cumul[s + 1], cumul[s], cumul[0]))
        tables.append(cumul)
        if adaptive:
            model.update(s)
    return steps, tables


@settings(max_examples=examples(300), deadline=None)
@given(st.lists(st.tuples(st.integers(1, 40), st.integers(0, 10**6)), min_size=1, max_size=25), st.booleans())
def test_against_exact_fraction_coder(items: list[tuple[int, int]], adaptive: bool) -> None:
    # Adaptive runs reuse one model per distinct size, so that counts accumulate.
    sizes = [n for n, _ in items]
    symbols = [p % n for n, p in items]
    shared: dict[int, PlainModel] = {}
    steps, tables = [], []
    for n, s in zip(sizes, symbols):
        model = shared.setdefault(n, PlainModel(n))
        cumul = model.cumul_list() if adaptive else _uniform_cumul(n)
        steps.append((cumul[s + 1], cumul[s], cumul[0]))
        tables.append(cumul)
        if adaptive:
            model.update(s)
    fast_shared: dict[int, FenwickModel] = {}
    models: list[Model] = [fast_shared.setdefault(n, FenwickModel(n)) if adaptive else n for n in sizes]
    value, count = encode_segment(models, symbols)
    bits = unstuff(_bits(value, count))
    exact = exact_encode(steps)
    # Whatever follows the segment, the code value stays inside the exact final interval.
    start = as_fraction(bits)
    width = Fraction(1, 1 << len(bits))
    assert exact.low <= start and start + width <= exact.high
    # The flush costs exactly two bits beyond the renormalisations.
    assert len(bits) == exact.doublings + 2
    # Decoding the interval exactly gives the symbols back.
    assert exact_decode(start, tables) == symbols
    assert exact_decode(start + width - Fraction(1, 1 << (len(bits) + 30)), tables) == symbols


@settings(max_examples=examples(200), deadline=None)
@given(
    st.lists(st.integers(1, 4000), min_size=1, max_size=8),
    st.lists(
        st.tuples(st.booleans(), st.lists(st.integers(0, 10**6), min_size=8, max_size=8)),
        min_size=1,
        max_size=6,
    ),
    st.integers(0, 7),
)
def test_round_trip_random_segments(sizes: list[int], segments: list[tuple[bool, list[int]]], gap: int) -> None:
    enc = [FenwickModel(n) for n in sizes]
    dec = [FenwickModel(n) for n in sizes]
    w = BitWriter()
    coded = []
    for adaptive, picks in segments:
        symbols = [p % n for p, n in zip(picks, sizes)]
        w.write_u(*encode_segment(list(enc) if adaptive else list(sizes), symbols))
        w.write_u((1 << gap) - 1, gap)  # a fixed-length field between segments
        coded.append((adaptive, symbols))
    data = w.getvalue()
    pos = 0
    for adaptive, symbols in coded:
        got, end = decode_segment(data, len(data) * 8, pos, list(dec) if adaptive else list(sizes))
        assert got == symbols
        r = BitReader(data)
        r.seek(end)
        assert r.read_u(gap) == (1 << gap) - 1
        pos = end + gap
    assert [m.cumul_list() for m in enc] == [m.cumul_list() for m in dec]


def test_long_zero_run_is_stuffed() -> None:
    # Symbol 1 of a uniform binary model owns the lower half: each one codes a '0'.
    value, count = encode_segment([2] * 60, [1] * 60)
    bits = _bits(value, count)
    run = 0
    stuffed = 0
    for b in bits:
        assert run <= ZERO_RUN_LIMIT
        if run == ZERO_RUN_LIMIT:
            assert b == 1
            stuffed += 1
            run = 0
            continue
        run = 0 if b else run + 1
    assert stuffed == 2  # 60 zeros: a stuffed '1' after the 22nd and the 44th
    w = BitWriter()
    w.write_u(value, count)
    w.write_u(0, 30)
    data = w.getvalue()
    assert decode_segment(data, len(data) * 8, 0, [2] * 60)[0] == [1] * 60
    # The reference routines agree.
    ref = BitWriter()
    coder = ArithEncoder(ref)
    for _ in range(60):
        coder.encode(1, _uniform_cumul(2))
    coder.flush()
    assert ref.bits_from(0) == (value, count)


def test_missing_stuffed_bit_is_an_error() -> None:
    value, count = encode_segment([2] * 30, [1] * 30)
    bits = _bits(value, count)
    where = bits.index(1, 20)  # the stuffed '1' after 22 zeros
    assert bits[:22] == [0] * 22 and where == 22
    bits[where] = 0
    w = BitWriter()
    for b in bits:
        w.write_u(b, 1)
    w.write_u(0xFFFF, 16)
    data = w.getvalue()
    with pytest.raises(StuffingError) as info:
        decode_segment(data, len(data) * 8, 0, [2] * 30)
    assert info.value.bit == 22


# Segments whose coded bits end with 9..14 zeros (found by a search over small uniform-model segments).
_ZERO_TAILS = [
    ([721, 721, 63], [8, 83, 11]),
    ([5, 721], [3, 540]),
    ([127, 127], [95, 31]),
    ([3, 3721, 3], [0, 2790, 1]),
]


@pytest.mark.parametrize("case", range(len(_ZERO_TAILS)))
@pytest.mark.parametrize("next_bit", [1, 0])
def test_stuffing_inside_the_lookahead(next_bit: int, case: int) -> None:
    """The edge case the reference decoders ignore: 22 zeros reached within the 14 bits read ahead.

    The segment ends with z zeros; the fixed-length field after it adds 22 - z zeros and then ``next_bit``.
    A decoder that treats look-ahead bits as coded data sees a stuffing position there: with a '1' it drops
    it and its 14-bit rewind lands one bit late; with a '0' it reports a stuffing error that is not one.
    """
    sizes, symbols = _ZERO_TAILS[case]
    models: list[Model] = list(sizes)
    value, count = encode_segment(models, symbols)
    bits = _bits(value, count)
    trailing = len(bits) - len("".join(map(str, bits)).rstrip("0"))
    assert trailing >= 9
    extra = ZERO_RUN_LIMIT - trailing
    assert 0 < extra < 14  # the run reaches 22 inside the look-ahead
    field_width = extra + 1 + 8
    field_value = (next_bit << 8) | 0xA5  # extra zeros, next_bit, then a marker byte
    w = BitWriter()
    w.write_u(value, count)
    w.write_u(field_value, field_width)
    w.write_u(0xFFFF, 16)
    data = w.getvalue()
    got, end = decode_segment(data, len(data) * 8, 0, list(models))
    assert got == symbols and end == count
    r = BitReader(data)
    r.seek(end)
    assert r.read_u(field_width) == field_value
    # The reference routines get it wrong.
    ref_reader = BitReader(data)
    ref = ArithDecoder(ref_reader)
    if next_bit:
        ref.reset()
        assert [ref.decode(_uniform_cumul(n)) for n in sizes] == symbols
        ref.adjust_bits()
        assert ref_reader.tell() == count + 1  # one bit too far
    else:
        with pytest.raises(StuffingError):
            ref.reset()
            for n in sizes:
                ref.decode(_uniform_cumul(n))


def test_segment_at_the_very_end_of_the_data() -> None:
    value, count = encode_segment([721, 15], [360, 3])
    w = BitWriter()
    w.write_u(value, count)
    data = w.getvalue()
    # The look-ahead runs past the data: that is fine, those bits never matter.
    got, end = decode_segment(data, len(data) * 8, 0, [721, 15])
    assert got == [360, 3] and end == count
    # A segment that needs more bits than there are is an error.  (A shorter cut may still decode,
    # to other symbols: truncation then shows up in the fixed-length fields that follow.)
    with pytest.raises(EndOfStream):
        decode_segment(data, 1, 0, [721, 15])


def test_empty_segment_costs_two_bits() -> None:
    assert encode_segment([], []) == (0b01, 2)
    data = bytes([0b01000000, 0, 0])
    assert decode_segment(data, 24, 0, []) == ([], 2)


def test_trace_offsets_increase() -> None:
    models: list[Model] = [721, 721, 721]
    value, count = encode_segment(models, [0, 360, 720])
    w = BitWriter()
    w.write_u(value, count)
    w.write_u(0, 16)
    data = w.getvalue()
    offsets: list[int] = []
    decode_segment(data, len(data) * 8, 0, models, offsets)
    assert offsets[0] == 0 and offsets == sorted(offsets) and offsets[-1] < count


@settings(max_examples=examples(300), deadline=None)
@given(st.binary(min_size=4, max_size=80), st.lists(st.integers(1, 800), min_size=1, max_size=12), st.booleans())
def test_fast_decoder_matches_reference_on_arbitrary_bits(data: bytes, sizes: list[int], adaptive: bool) -> None:
    """Any bits decode to the same symbols in the batched decoder and the bit-serial reference."""
    data = data + b"\xa5" * 40  # room for the reference to read all symbols and its look-ahead
    fast_models: list[Model] = [FenwickModel(n) for n in sizes] if adaptive else list(sizes)
    plain = [PlainModel(n) for n in sizes]
    ref = ArithDecoder(BitReader(data))
    try:
        ref.reset()
        expected = []
        for n, model in zip(sizes, plain):
            s = ref.decode(model.cumul if adaptive else _uniform_cumul(n))
            if adaptive:
                model.update(s)
            expected.append(s)
    except (StuffingError, EndOfStream):
        return  # the reference stops at any missing stuffed bit, even one in its look-ahead
    try:
        got, _ = decode_segment(data, len(data) * 8, 0, fast_models)
    except (StuffingError, EndOfStream):
        return
    assert got == expected


@settings(max_examples=examples(200), deadline=None)
@given(
    st.lists(st.tuples(st.sampled_from((2, 3, 5, 64, 721)), st.integers(0, 3)), min_size=1, max_size=120),
    st.integers(0, 40),
)
def test_zero_heavy_round_trips(items: list[tuple[int, int]], split: int) -> None:
    """Symbols at the bottom of their models code long zero runs: stuffing everywhere, across segments."""
    sizes = [n for n, _ in items]
    symbols = [n - 1 - min(k, n - 1) if k < 3 else n - 1 for n, k in items]
    cut = split % (len(items) + 1)
    w = BitWriter()
    parts = [(sizes[:cut], symbols[:cut]), (sizes[cut:], symbols[cut:])]
    for part_sizes, part_symbols in parts:
        w.write_u(*encode_segment(list(part_sizes), part_symbols))
        w.write_u(0, 5)  # zeros between segments too
    data = w.getvalue()
    pos = 0
    for part_sizes, part_symbols in parts:
        got, end = decode_segment(data, len(data) * 8, pos, list(part_sizes))
        assert got == part_symbols
        pos = end + 5
