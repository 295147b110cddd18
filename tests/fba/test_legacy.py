"""Reference-derived decoders and the segment ends they misread (issue 18; spec_notes "Legacy decoders").

The model (:mod:`mpeg4fa.codecs.fba.legacy`) against the reference routines it models, the other flush the
encoder writes against the exact-fraction coder (it decodes the same symbols, exactly when the bits after
the segment are within the slack), the encoder on random tables, the all-I stream of the issue, the
start-code fallback, the session hook and every conformance vector.
"""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpeg4fa.bits import BitReader, BitWriter
from mpeg4fa.codecs.fba import EncoderOptions, decode, encode_stream
from mpeg4fa.codecs.fba import encoder as fba_encoder
from mpeg4fa.codecs.fba.arith import ArithDecoder, StuffingError, decode_segment, encode_segment
from mpeg4fa.codecs.fba.constants import LOOKAHEAD_BITS, Q3, TOP, ZERO_RUN_LIMIT
from mpeg4fa.codecs.fba.encoder import EncodeResult
from mpeg4fa.codecs.fba.legacy import LegacyStop, check_stream, legacy_stop, stream_segments
from mpeg4fa.codecs.fba.models import FenwickModel, Model, PlainModel
from mpeg4fa.errors import InputError
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.vtts.decoder import demux
from tests.hypothesis_profiles import examples

from . import legacy_hook
from .fba_exact_coder import as_fraction, exact_decode, exact_encode, unstuff
from .fba_strategies import encoder_options, fba_tables

SUITES = Path(__file__).resolve().parents[2] / "conformance" / "suites"


def _bits(value: int, count: int) -> list[int]:
    return [(value >> (count - 1 - i)) & 1 for i in range(count)]


def _uniform(n: int) -> list[int]:
    return [n - j for j in range(n + 1)]


def _unprotected(table: FapTable, options: EncoderOptions) -> EncodeResult:
    """The stream as the encoder wrote it before issue 18: the flush of [VE], the framing asked for."""
    encode = getattr(fba_encoder._encode_stream, "__wrapped__", fba_encoder._encode_stream)
    saved = fba_encoder._legacy_safe
    fba_encoder._legacy_safe = lambda data, spans: (data, [])
    try:
        return encode(table, options, None)
    finally:
        fba_encoder._legacy_safe = saved


# Segments of uniform models that end in 9..18 zeros (found by a random search), and random segments.
_ZERO_TAILS = [
    ([3721], [1627]),
    ([127, 61], [119, 3]),
    ([721, 61, 5, 3721], [298, 23, 3, 689]),
    ([61, 127], [15, 31]),
    ([15, 2, 29, 3721], [5, 1, 25, 308]),
    ([127, 7, 15, 3721], [3, 3, 1, 703]),
    ([3, 5, 3721, 3], [0, 4, 2557, 1]),
    ([121, 15, 127, 121], [21, 0, 59, 101]),
    ([121, 7, 3721, 29], [101, 5, 3693, 4]),
]
_segments = st.one_of(
    st.sampled_from(_ZERO_TAILS),
    st.lists(st.tuples(st.integers(1, 3721), st.integers(0, 10**6)), min_size=1, max_size=6).map(
        lambda items: ([n for n, _ in items], [p % n for n, p in items])
    ),
)


@settings(max_examples=examples(300), deadline=None)
@given(_segments, st.integers(-3, 3), st.integers(0, 2**20 - 1))
def test_model_is_what_the_reference_routines_do(segment: tuple[list[int], list[int]], delta: int, tail: int) -> None:
    """The rule against [VD]/[VB] themselves (ArithDecoder): a segment, then 22 - z + delta zero bits
    (z the zeros it ends with), then random bits starting with a '1'."""
    sizes, symbols = segment
    value, count = encode_segment(list(sizes), symbols)
    zeros = (value & -value).bit_length() - 1 if value else count
    w = BitWriter()
    w.write_u(value, count)
    w.write_u(0, max(ZERO_RUN_LIMIT - zeros + delta, 0))
    w.write_u(tail | 1 << 19, 20)
    w.write_u(0xFFFF, 16)
    data = w.getvalue()
    stop = legacy_stop(data, 0, count)
    reader = BitReader(data)
    ref = ArithDecoder(reader)
    try:
        ref.reset()
        got = [ref.decode(_uniform(n)) for n in sizes]
    except StuffingError as e:
        assert stop is not None and not stop.misread and stop.bit == e.bit
        return
    assert got == symbols
    ref.adjust_bits()
    if stop is None:
        assert reader.tell() == count
    else:
        assert stop.misread and reader.tell() == count + 1  # the '1' it dropped
        assert stop.bit == count + ZERO_RUN_LIMIT - stop.zeros and 9 <= stop.zeros <= ZERO_RUN_LIMIT
    # The project's decoder reads every case right.
    assert decode_segment(data, len(data) * 8, 0, list(sizes)) == (symbols, count)


def test_model_counts_from_the_segment_start_and_through_stuffed_bits() -> None:
    # 22 zeros at the end: the very next bit is checked ('1': dropped, '0': an error) whatever follows.
    assert legacy_stop(bytes([0x80, 0, 1, 0]), 0, 23) == LegacyStop(0, 23, 22, 23, True)
    assert legacy_stop(bytes([0x80, 0, 0, 0]), 0, 23) == LegacyStop(0, 23, 22, 23, False)
    # A stuffed '1' ends the run like any '1'; the run never reaches back before the segment.
    run = "1" + "0" * 22 + "1" + "0" * 5  # 5 zeros after the stuffed bit: no stop
    data = int(run + "0" * 26, 2).to_bytes(7, "big")
    assert legacy_stop(data, 0, len(run)) is None
    data = bytes(8)
    assert legacy_stop(data, 40, 50) == LegacyStop(40, 50, 10, 62, False)  # 10, not the 50 zeros from bit 0
    assert legacy_stop(data, 20, 50) is None  # 30 zeros: a stuffed bit is missing inside, every decoder stops


def test_model_on_the_known_zero_tails() -> None:
    from .test_arith import _ZERO_TAILS as ARITH_TAILS

    for sizes, symbols in ARITH_TAILS + _ZERO_TAILS:
        value, count = encode_segment(list(sizes), symbols)
        zeros = len(_bits(value, count)) - len("".join(map(str, _bits(value, count))).rstrip("0"))
        for follow, misread in ((ZERO_RUN_LIMIT - zeros, True), (ZERO_RUN_LIMIT - zeros + 1, False)):
            w = BitWriter()
            w.write_u(value, count)
            w.write_u(1, follow + 1)
            data = w.getvalue()
            assert legacy_stop(data, 0, count) == LegacyStop(0, count, zeros, count + ZERO_RUN_LIMIT - zeros, misread)
        w = BitWriter()
        w.write_u(value, count)
        w.write_u(1, ZERO_RUN_LIMIT - zeros)  # one zero too few
        assert legacy_stop(w.getvalue(), 0, count) is None


@settings(max_examples=examples(200), deadline=None)
@given(
    st.lists(st.tuples(st.integers(1, 3721), st.integers(-3, 3), st.booleans()), min_size=1, max_size=12),
    st.booleans(),
    st.integers(0, 2**14 - 1),
)
def test_the_other_flush_decodes_exactly_within_its_slack(
    items: list[tuple[int, int, bool]], adaptive: bool, pick: int
) -> None:
    """The proof of the encoder's choice: with the flush "1 0...0" ending in a '1' instead, the 16-bit code
    is Q3 + L (L the 14 bits after the segment), and the symbols decode as coded exactly when
    L <= flush_slack = high - Q3, for the exact-fraction coder as for the integer decoders."""
    sizes = [n for n, _, _ in items]
    symbols = [min(max(n // 2 + d, 0), n - 1) if near else (n * 7 + d) % n for n, d, near in items]
    shared: dict[int, PlainModel] = {}
    steps, tables = [], []
    for n, s in zip(sizes, symbols):
        model = shared.setdefault(n, PlainModel(n))
        cumul = model.cumul_list() if adaptive else _uniform(n)
        steps.append((cumul[s + 1], cumul[s], cumul[0]))
        tables.append(cumul)
        if adaptive:
            model.update(s)
    fenwick: dict[int, FenwickModel] = {}
    models: list[Model] = [fenwick.setdefault(n, FenwickModel(n)) if adaptive else n for n in sizes]
    slack: list[int] = []
    value, count = encode_segment(models, symbols, slack)
    bits = _bits(value, count)
    if slack[0] < 0:
        assert bits[-1] == 1  # the flush "0 1...1": nothing to change, no zero run at the end
        return
    assert bits[-1] == 0 and 0 <= slack[0] <= TOP - Q3
    other = [*bits[:-1], 1]
    exact = exact_encode(steps)
    data_bits = unstuff(other)
    assert len(data_bits) == exact.doublings + 2
    for follow in sorted({0, slack[0], min(slack[0] + 1, 2**14 - 1), pick}):
        start = as_fraction(data_bits + _bits(follow, LOOKAHEAD_BITS))
        width = Fraction(1, 1 << (len(data_bits) + LOOKAHEAD_BITS))
        inside = exact.low <= start and start + width <= exact.high
        assert inside == (follow <= slack[0]), (follow, slack[0])
        if not inside:
            continue
        if follow == slack[0]:  # the largest legal continuation (exact decoding costs O(model size) a symbol)
            assert exact_decode(start, tables) == symbols
        w = BitWriter()
        for b in other:
            w.write_u(b, 1)
        w.write_u(follow, LOOKAHEAD_BITS)
        w.write_u(0, 16)
        data = w.getvalue()
        fresh: dict[int, FenwickModel] = {}
        dec_models: list[Model] = [fresh.setdefault(n, FenwickModel(n)) if adaptive else n for n in sizes]
        assert decode_segment(data, len(data) * 8, 0, dec_models) == (symbols, count)
        reader = BitReader(data)
        ref = ArithDecoder(reader)
        ref.reset()
        plain: dict[int, PlainModel] = {}
        got = []
        for n in sizes:
            model = plain.setdefault(n, PlainModel(n))
            got.append(ref.decode(model.cumul if adaptive else _uniform(n)))
            if adaptive:
                model.update(got[-1])
        ref.adjust_bits()
        assert got == symbols and reader.tell() == count
        assert legacy_stop(data, 0, count) is None  # it ends in a '1'


ALL_INTRA = EncoderOptions(intra_period=1)
ALL_INTRA_STREAM = Path(__file__).resolve().parent / "data" / "hello_all_intra.fba"
"""The issue's all-I stream: examples/hello.txt's FAP table coded with intra period 1 (322 planes over 354
frames) by the encoder before issue 18."""


def _all_intra_table() -> FapTable:
    return decode(ALL_INTRA_STREAM.read_bytes(), unsent="drop").table


def test_the_all_intra_stream() -> None:
    old_data = ALL_INTRA_STREAM.read_bytes()
    table = _all_intra_table()
    before = _unprotected(table, ALL_INTRA)
    assert before.data == old_data  # the stored stream is what that encoder wrote
    after = encode_stream(table, ALL_INTRA)
    assert before.planes == after.planes == before.intra_planes == 322
    old, new = check_stream(before.data), check_stream(after.data)
    assert len(old) == 72 and not any(s.misread for s in old)
    assert new == [] and after.legacy_stops == ()
    # Only the last bit of each of those segments changed, from 0 to 1; the framing stayed.
    assert len(before.data) == len(after.data) and after.params == before.params
    changed = int.from_bytes(before.data, "big") ^ int.from_bytes(after.data, "big")
    size = len(after.data) * 8
    assert {size - 1 - k for k in range(changed.bit_length()) if changed >> k & 1} == {s.end - 1 for s in old}
    assert int.from_bytes(after.data, "big") & changed == changed
    assert decode(after.data, unsent="drop").table == table


def test_streams_without_a_stop_keep_their_bytes() -> None:
    table = _all_intra_table()[:40]
    for options in (EncoderOptions(), EncoderOptions(fap_quant=0), EncoderOptions(plane_start_codes="all")):
        before = _unprotected(table, options)
        if not check_stream(before.data):
            assert encode_stream(table, options).data == before.data


@settings(
    max_examples=examples(80), deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large]
)
@given(fba_tables(max_frames=20), encoder_options)
def test_random_tables(table: FapTable, options: EncoderOptions) -> None:
    """No stop where a legal choice avoids it; unchanged bytes where there was none; the same decode."""
    before = _unprotected(table, options)
    after = encode_stream(table, options)
    stops = check_stream(after.data)
    assert stops == list(after.legacy_stops)
    # the encoder's own account of its segments (the suite-wide hook checks with it) is the decoder's
    assert list(after.segments) == stream_segments(after.data)
    if not check_stream(before.data):
        assert after.data == before.data
    assert decode(after.data, unsent="drop").table == decode(before.data, unsent="drop").table
    plane_at = {bit: i for i, bit in enumerate(after.plane_bits)}
    for stop in stops:  # unavoidable: the other flush decodes something else, no start code can go
        flipped = bytearray(after.data)
        flipped[(stop.end - 1) >> 3] |= 0x80 >> ((stop.end - 1) & 7)
        assert bytes(flipped) == after.data or _decodes_otherwise(bytes(flipped), after.data)
        i = plane_at.get(stop.end)
        assert (
            not (options.plane_start_codes == "intra" and i is not None and after.params.plane_start_codes[i])
            or stop.zeros == ZERO_RUN_LIMIT
            or _start_code_needed(after, i)
        )


def _decodes_otherwise(data: bytes, good: bytes) -> bool:
    try:
        return decode(data, unsent="drop").table != decode(good, unsent="drop").table
    except InputError:
        return True


def _start_code_needed(result: EncodeResult, plane: int | None) -> bool:
    """Whether the plane's start code prevents a start-code emulation (the encoder then keeps it)."""
    assert plane is not None
    bit = result.plane_bits[plane]
    aligned = bit + 8 - (bit & 7)
    return True if result.data[aligned >> 3 : (aligned >> 3) + 3] == b"\0\0\x01" else plane == 0


def test_a_start_code_is_left_out_when_no_flush_can_end_the_run() -> None:
    """The fallback: a segment ending in 21 zeros (slack 0), then next_start_code()'s '0' and '1's: the
    '1' after the 22nd zero is checked; no flush fits the bits after it; under "intra" the start code of
    the next (I) plane goes, and its is_intra '1' ends the run; under "all" the stop is declared."""
    segment = (1 << 21, 22)  # '1' then 21 zeros
    first = (int("1" + "01" + "0" * 20, 2) << 22 | segment[0], 23 + 22)  # a header-like prefix, the segment
    second = (0b101 << 10 | 0x2AA, 13)  # an I plane: is_intra '1' ...
    segs = [[(23, 45, 0)], []]
    for style, dropped in (("intra", True), ("all", False)):
        options = EncoderOptions(header="none", plane_start_codes=style)  # type: ignore[arg-type]
        starts = [True, True]
        stops: list[LegacyStop] = []
        bounds: list[int] = []
        data = fba_encoder._assemble([first, second], starts, options, bounds, segs, stops)
        assert starts == [True, not dropped]
        end = bounds[0] + 32 + (8 - bounds[0] % 8) + 45  # plane 0's stuffing, start code, payload
        assert bounds[1] == end
        found = legacy_stop(data, end - 22, end)
        assert (found is None) == dropped
        assert stops == ([] if dropped else [found])


def test_the_hook_checks_every_stream(monkeypatch: pytest.MonkeyPatch) -> None:
    assert getattr(fba_encoder._encode_stream, "__wrapped__", None) is not None  # installed by tests/conftest.py
    seen = legacy_hook.checked[0]
    encode_stream(_all_intra_table()[:5])
    assert legacy_hook.checked[0] == seen + 1
    monkeypatch.setattr(fba_encoder, "_legacy_safe", lambda data, spans: (data, []))
    with pytest.raises(legacy_hook.LegacyDecoderStop, match="reference-derived decoder"):
        encode_stream(_all_intra_table(), ALL_INTRA)


def _vectors() -> list[Path]:
    """The inputs of every vector that decoders must accept (not the negative ones), from the suites."""
    paths = set()
    for suite in sorted(SUITES.glob("*.json")):
        for vector in json.loads(suite.read_text(encoding="utf-8"))["test_vectors"]:
            if not vector.get("reject"):
                paths.add((suite.parent / vector["input_file"]).resolve())
    return sorted(paths)


def _fba_stream(path: Path) -> bytes | None:
    data = path.read_bytes()
    if path.suffix == ".fba":
        return data
    if path.suffix not in (".mp4", ".m4fx"):
        return None  # a raw TTSI stream
    return demux(data, path.name).fba_stream


@pytest.mark.parametrize("path", _vectors(), ids=lambda p: p.name)
def test_conformance_vectors(path: Path) -> None:
    stream = _fba_stream(path)
    if stream is None:
        pytest.skip("no FAP stream")
    assert stream_segments(stream, path.name)
    assert check_stream(stream, path.name) == []


def test_stops_describe_themselves() -> None:
    stop = LegacyStop(0, 40, 12, 50, False)
    assert "12 zeros" in str(stop) and "false stuffing error" in str(stop) and "bit 50" in str(stop)
