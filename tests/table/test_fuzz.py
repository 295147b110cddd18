"""Arbitrary input never escapes as anything but InputError."""

from __future__ import annotations

import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpeg4fa.errors import InputError
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.table.io import FORMATS, read_table_bytes, table_to_bytes
from tests.hypothesis_profiles import examples

from .fap_strategies import fap_tables


def read_or_input_error(data: bytes, fmt: str) -> None:
    try:
        loaded = read_table_bytes(data, fmt, "<fuzz>")
    except InputError as e:
        assert e.source == "<fuzz>"
        str(e)  # formatting the report must not fail either
        return
    assert isinstance(loaded.table, FapTable)


@pytest.mark.parametrize("fmt", FORMATS)
@settings(max_examples=examples(150), deadline=None)
@given(data=st.binary(max_size=400))
def test_arbitrary_bytes(fmt: str, data: bytes) -> None:
    read_or_input_error(data, fmt)


# .fap-shaped noise reaches the header, mask and value logic, not just the first token.
FAP_TOKENS = st.sampled_from(
    [
        "0",
        "1",
        "2.1",
        "2.0",
        "25",
        "29.97",
        "-3",
        "1.5",
        "#",
        "# fps=30000/1001",
        "x",
        "15",
        "63",
        "1000",
        "40",
        "\t",
        " ",
        "\r",
        "99999999999",
        "1e5",
        ".5",
    ]
)


@st.composite
def fap_like(draw: st.DrawFn) -> bytes:
    lines = []
    for _ in range(draw(st.integers(0, 8))):
        kind = draw(st.integers(0, 2))
        if kind == 0:
            flags = draw(st.lists(st.sampled_from(["0", "1"]), min_size=66, max_size=70))
            lines.append(" ".join(flags))
        else:
            lines.append(" ".join(draw(st.lists(FAP_TOKENS, max_size=12))))
    return ("\n".join(lines)).encode()


@settings(max_examples=examples(300), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=fap_like())
def test_fap_like_noise(data: bytes) -> None:
    read_or_input_error(data, "fap")


@pytest.mark.parametrize("fmt", FORMATS)
@settings(max_examples=examples(100), deadline=None)
@given(table=fap_tables(max_frames=2), position=st.integers(0, 10**6), byte=st.integers(0, 255))
def test_one_corrupted_byte(fmt: str, table: FapTable, position: int, byte: int) -> None:
    data = bytearray(table_to_bytes(table, fmt))
    data[position % len(data)] = byte
    read_or_input_error(bytes(data), fmt)


JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers(-(2**40), 2**40) | st.floats() | st.text(max_size=12),
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.dictionaries(
            st.sampled_from(
                [
                    "format",
                    "version",
                    "fps",
                    "num_frames",
                    "frames",
                    "viseme",
                    "open_jaw",
                    "viseme_select1",
                    "expression",
                    "x",
                ]
            ),
            inner,
            max_size=5,
        )
    ),
    max_leaves=20,
)


@settings(max_examples=examples(300), deadline=None)
@given(frames=st.lists(JSON_VALUES, max_size=3), fps=JSON_VALUES, num=JSON_VALUES)
def test_json_shaped_noise(frames: list[object], fps: object, num: object) -> None:
    doc = {"format": "mpeg4fa-fap-table", "version": 1, "fps": fps, "num_frames": num, "frames": frames}
    read_or_input_error(json.dumps(doc).encode(), "json")
    doc["num_frames"] = len(frames)
    read_or_input_error(json.dumps(doc).encode(), "json")
