"""The fast bit reader/writer against their bitstring-backed reference implementations."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.bits import BitReader, BitstringReader, BitstringWriter, BitWriter, EndOfStream
from mpeg4fa.errors import InputError, UsageError
from tests.hypothesis_profiles import examples

_WIDTHS = st.sampled_from((0, 1, 2, 3, 5, 8, 13, 16, 32, 57, 100, 300))
_OPS = st.lists(
    st.one_of(
        st.tuples(st.just("w"), _WIDTHS, st.integers(0, 2**300)),
        st.tuples(st.just("t"), st.integers(0, 10**5), st.just(0)),
        st.tuples(st.just("b"), st.integers(0, 10**5), st.just(0)),
        st.tuples(st.just("y"), st.integers(0, 300), st.integers(0, 2**320)),
    ),
    max_size=60,
)


@settings(max_examples=examples(300), deadline=None)
@given(_OPS)
def test_writers_agree(ops: list[tuple[str, int, int]]) -> None:
    fast, ref = BitWriter(), BitstringWriter()
    for op, a, b in ops:
        if op == "w":
            value = b & ((1 << a) - 1)
            fast.write_u(value, a)
            ref.write_u(value, a)
        elif op == "y":  # write_bytes: a bytes object's first a bits (a byte boundary or not)
            data = (b % 2**320).to_bytes(40, "big")[: (a + 7) // 8 + b % 3]
            fast.write_bytes(data, a)
            ref.write_bytes(data, a)
        elif op == "t":
            pos = a % (fast.tell() + 1)
            fast.truncate(pos)
            ref.truncate(pos)
        else:
            pos = a % (fast.tell() + 1)
            assert fast.bits_from(pos) == ref.bits_from(pos)
        assert fast.tell() == ref.tell() and fast.is_aligned() == ref.is_aligned()
    assert fast.getvalue() == ref.getvalue()


@settings(max_examples=examples(300), deadline=None)
@given(
    st.binary(max_size=64),
    st.lists(st.sampled_from((0, 1, 2, 3, 7, 8, 9, 16, 31, 33)), max_size=40),
    st.integers(0, 600),
)
def test_readers_agree(data: bytes, widths: list[int], peek_at: int) -> None:
    fast, ref = BitReader(data), BitstringReader(data)
    assert fast.nbits == ref.nbits
    for n in widths:
        assert fast.peek_u(n) == ref.peek_u(n)
        assert fast.peek_u(n, peek_at) == ref.peek_u(n, peek_at)
        outcome = []
        for reader in (fast, ref):
            try:
                outcome.append(reader.read_u(n))
            except EndOfStream as e:
                outcome.append(("end", e.bit))
        assert outcome[0] == outcome[1]
        assert fast.tell() == ref.tell() and fast.remaining() == ref.remaining()
    for prefix in (b"\x00\x00\x01", b"\xff"):
        assert fast.find_bytealigned(prefix, peek_at) == ref.find_bytealigned(prefix, peek_at)
    fast.bytealign()
    ref.bytealign()
    assert fast.tell() == ref.tell()


def test_errors_are_mpeg4fa_errors() -> None:
    for reader in (BitReader(b"\xab", "x.fba"), BitstringReader(b"\xab", "x.fba")):
        reader.read_u(5)
        with pytest.raises(EndOfStream) as info:
            reader.read_u(4)
        assert isinstance(info.value, InputError) and info.value.bit == 5 and info.value.source == "x.fba"
        assert reader.tell() == 5  # unchanged by the failed read
        with pytest.raises(EndOfStream):
            reader.seek(9)
    for writer in (BitWriter(), BitstringWriter()):
        with pytest.raises(UsageError):
            writer.write_u(8, 3)
        with pytest.raises(UsageError):
            writer.write_u(-1, 3)
        with pytest.raises(UsageError):
            writer.truncate(1)
        with pytest.raises(UsageError):
            writer.write_bytes(b"\x00", 9)


def test_only_the_facade_imports_bitstring() -> None:
    import pathlib

    root = pathlib.Path(__import__("mpeg4fa").__file__).parent
    users = sorted(
        str(p.relative_to(root))
        for p in root.rglob("*.py")
        if "import bitstring" in p.read_text() or "from bitstring" in p.read_text()
    )
    assert users == ["bits/reader.py", "bits/writer.py"]
