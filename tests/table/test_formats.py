"""CSV, JSON and NPZ: exact layouts for a hand-written table, and their errors."""

from __future__ import annotations

import io
import json
import zipfile
from fractions import Fraction

import numpy as np
import pytest

from mpeg4fa.errors import InputError
from mpeg4fa.table.fap_table import FIELD_NAMES, MAX_FRAMES, FapTable, frame_cap
from mpeg4fa.table.io import LoadedTable, read_table_bytes, table_to_bytes

TABLE = FapTable.from_frames(
    Fraction(30000, 1001),
    [{1: (3, 0, 63, 0), 3: 120}, {}, {2: (1, 63, 0, 0, 0, 0), 68: -5}],
)


def read(data: bytes | str, fmt: str, **kwargs: object) -> LoadedTable:
    raw = data.encode() if isinstance(data, str) else data
    return read_table_bytes(raw, fmt, "t." + fmt, **kwargs)  # type: ignore[arg-type]


def error_of(data: bytes | str, fmt: str) -> InputError:
    with pytest.raises(InputError) as info:
        read(data, fmt)
    assert info.value.source == "t." + fmt
    return info.value


# -- CSV -----------------------------------------------------------------------------------------------


def csv_row(frame: int, cells: dict[int, int]) -> str:
    row = [""] * 76
    for column, value in cells.items():
        row[column] = str(value)
    return ",".join([str(frame), *row])


CSV_HEADER = "frame," + ",".join(FIELD_NAMES)
CSV_EXPECTED = (
    "\n".join(
        [
            "# mpeg4fa fap table, fps=30000/1001",
            CSV_HEADER,
            csv_row(0, {0: 3, 1: 0, 2: 63, 3: 0, 10: 120}),
            csv_row(1, {}),
            csv_row(2, {4: 1, 5: 63, 6: 0, 7: 0, 8: 0, 9: 0, 75: -5}),
        ]
    )
    + "\n"
)


def test_csv_layout() -> None:
    assert CSV_HEADER.startswith("frame,viseme_select1,viseme_select2,viseme_blend,viseme_def,expression_select1,")
    assert CSV_HEADER.endswith(",init_face,expression_def,open_jaw,lower_t_midlip," + CSV_HEADER.split(",", 13)[-1])
    assert CSV_HEADER.endswith(",pull_l_ear,pull_r_ear")
    assert table_to_bytes(TABLE, "csv").decode() == CSV_EXPECTED


def test_csv_read_exact_and_reordered_columns() -> None:
    loaded = read(CSV_EXPECTED, "csv")
    assert loaded.table == TABLE and loaded.notes == ()
    # Columns in another order, CRLF, spaces around cells, no fps comment.
    names = ["open_jaw", "frame", *[n for n in FIELD_NAMES if n != "open_jaw"]]
    rows = [",".join(names), " 7 , 0 ," + ",".join([""] * 75)]
    loaded = read("\r\n".join(rows) + "\r\n", "csv", default_fps=10)
    assert loaded.table == FapTable.from_frames(10, [{3: 7}])
    assert loaded.notes == ("no 'fps=' comment: frame rate 10 assumed",)


def test_csv_errors() -> None:
    lines = CSV_EXPECTED.split("\n")
    e = error_of("\n".join([lines[0], lines[1].replace("open_jaw", "open_jaws"), *lines[2:]]), "csv")
    assert (e.line, e.column, e.message) == (
        2,
        lines[1].index("open_jaw") + 1,
        "expected a column name (frame or a field name), found 'open_jaws'",
    )
    e = error_of("\n".join([lines[0], lines[1].replace(",pull_r_ear", "")]), "csv")
    assert (e.line, e.column, e.message) == (2, 1, "expected a column 'pull_r_ear', found none")
    e = error_of("\n".join([lines[0], lines[1], lines[3]]), "csv")
    assert (e.line, e.column, e.message) == (
        3,
        1,
        "expected frame 0 (rows are numbered 0, 1, 2, ... in order), found '1'",
    )
    bad = csv_row(0, {10: 120}).replace("120", "12x")
    e = error_of("\n".join([lines[0], lines[1], bad]), "csv")
    assert (e.line, e.column, e.message) == (
        3,
        bad.index("12x") + 1,
        "expected an integer or an empty cell for open_jaw, found '12x'",
    )
    partial = csv_row(0, {0: 3, 2: 63, 3: 0})
    e = error_of("\n".join([lines[0], lines[1], partial]), "csv")
    assert (e.line, e.column, e.message) == (
        3,
        5,
        "expected all fields of FAP 1 filled or all empty, found viseme_select2 empty but viseme_select1 not",
    )
    e = error_of("\n".join([lines[0], lines[1], csv_row(0, {0: 15, 1: 0, 2: 0, 3: 0})]), "csv")
    assert (e.line, e.column, e.message) == (
        3,
        3,
        "expected a legal value: viseme_select1 must be in 0..14, found 15",
    )
    e = error_of("\n".join([lines[0], lines[1], "0,1,2"]), "csv")
    assert (e.line, e.column, e.message) == (3, 6, "expected 77 cells, found 3")
    e = error_of("\n".join([lines[0], lines[1], lines[2] + ",9"]), "csv")
    assert (e.line, e.column, e.message) == (3, len(lines[2]) + 2, "expected 77 cells, found 78")
    e = error_of("\n".join([lines[0], lines[1], '0,"1']), "csv")
    assert (e.line, e.column) == (3, 1) and e.message.startswith("expected a CSV record")
    e = error_of("# fps=0\n" + lines[1], "csv")
    assert (e.line, e.column) == (1, 7) and e.message.startswith("expected a frame rate after 'fps='")
    assert error_of("# only a comment\n", "csv").message.startswith("expected a header row")


# -- JSON ----------------------------------------------------------------------------------------------

JSON_EXPECTED = """\
{
 "format": "mpeg4fa-fap-table",
 "version": 1,
 "fps": "30000/1001",
 "num_frames": 3,
 "frames": [
  {"viseme": {"viseme_select1": 3, "viseme_select2": 0, "viseme_blend": 63, "viseme_def": 0}, "open_jaw": 120},
  {},
  {"expression": {"expression_select1": 1, "expression_intensity1": 63, "expression_select2": 0, \
"expression_intensity2": 0, "init_face": 0, "expression_def": 0}, "pull_r_ear": -5}
 ]
}
"""


def test_json_layout() -> None:
    assert table_to_bytes(TABLE, "json").decode() == JSON_EXPECTED
    assert table_to_bytes(FapTable.empty(25), "json").decode() == (
        '{\n "format": "mpeg4fa-fap-table",\n "version": 1,\n "fps": "25",\n "num_frames": 0,\n "frames": []\n}\n'
    )


def test_json_read() -> None:
    assert read(JSON_EXPECTED, "json").table == TABLE
    compact = json.dumps({"format": "mpeg4fa-fap-table", "version": 1, "num_frames": 1, "frames": [{"open_jaw": 5}]})
    loaded = read(compact, "json")
    assert loaded.table == FapTable.from_frames(25, [{3: 5}])
    assert loaded.notes == ("no fps key: frame rate 25 assumed",)
    assert read(compact.replace('"version"', '"fps": 29.97, "version"'), "json").table.fps == Fraction(30000, 1001)


def doc(frames: list[object], **top: object) -> str:
    base: dict[str, object] = {
        "format": "mpeg4fa-fap-table",
        "version": 1,
        "fps": "25",
        "num_frames": len(frames),
        "frames": frames,
    }
    base.update(top)
    return json.dumps(base)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (doc([{}, {}, {}, {"open_jaw": "x"}]), 'frames[3].open_jaw: expected an integer, found "x"'),
        (doc([{"open_jaw": 1.5}]), "frames[0].open_jaw: expected an integer, found 1.5"),
        (doc([{"open_jaw": True}]), "frames[0].open_jaw: expected an integer, found true"),
        (doc([{"open_jaws": 1}]), 'frames[0]: expected a FAP name such as open_jaw, found "open_jaws"'),
        (
            doc([{"viseme": 3}]),
            (
                "frames[0].viseme: expected an object with the fields viseme_select1, viseme_select2, "
                "viseme_blend, viseme_def, found 3"
            ),
        ),
        (
            doc([{"viseme": {"viseme_select1": 3}}]),
            "frames[0].viseme: expected a field 'viseme_select2', found none",
        ),
        (
            doc([{"viseme": {"viseme_select1": 15, "viseme_select2": 0, "viseme_blend": 0, "viseme_def": 0}}]),
            "frames[0].viseme.viseme_select1: expected a legal value: viseme_select1 must be in 0..14, found 15",
        ),
        (
            doc([{"expression": {"expression_select1": 1, "bogus": 2}}]),
            (
                "frames[0].expression: expected only the fields expression_select1, expression_intensity1, "
                'expression_select2, expression_intensity2, init_face, expression_def, found "bogus"'
            ),
        ),
        (doc([{}], num_frames=2), "frames: expected 2 frames (num_frames), found 1"),
        (
            doc([], num_frames=MAX_FRAMES + 1),
            f"num_frames: expected an integer in 0..{MAX_FRAMES}, found {MAX_FRAMES + 1}",
        ),
        (doc([], format="other"), 'format: expected "mpeg4fa-fap-table", found "other"'),
        (doc([], version=2), "version: expected 1, found 2"),
        (
            doc([], fps="0"),
            (
                'fps: expected a frame rate such as "30000/1001" or 25, found "0" '
                "(frame rate must be in (0, 1000] fps, got 0)"
            ),
        ),
        (doc([], extra=1), "expected only the keys format, version, fps, num_frames, frames, found 'extra'"),
        (doc(["x"]), 'frames[0]: expected an object of FAP values, found "x"'),
        ('{"format": 1, "format": 2}', "expected each key once in an object, found 'format' twice"),
        ("[1]", 'expected an object {"format": "mpeg4fa-fap-table", ...}, found [1]'),
    ],
)
def test_json_errors(text: str, message: str) -> None:
    with frame_cap(MAX_FRAMES):  # the highest cap, not the text's budget (tests/robustness/test_frame_budget.py)
        assert error_of(text, "json").message == message


def test_json_syntax_error_position() -> None:
    e = error_of('{\n "format": ,\n}', "json")
    assert (e.line, e.column, e.message) == (2, 12, "expected JSON: Expecting value")
    assert e.excerpt == ' "format": ,'


def test_json_resource_limits() -> None:
    assert error_of("[" * 100000, "json").message.startswith("expected JSON the reader can hold")
    assert error_of(doc([{"open_jaw": 0}]).replace(": 0}", ": " + "9" * 5000 + "}"), "json").message.startswith(
        "expected JSON the reader can hold"
    )


# -- NPZ -----------------------------------------------------------------------------------------------


def test_npz_layout_and_determinism() -> None:
    data = table_to_bytes(TABLE, "npz")
    assert data == table_to_bytes(TABLE, "npz")
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        assert z.namelist() == [
            "format.npy",
            "version.npy",
            "fps_num.npy",
            "fps_den.npy",
            "mask.npy",
            "values.npy",
        ]
        assert {i.date_time for i in z.infolist()} == {(1980, 1, 1, 0, 0, 0)}
    with np.load(io.BytesIO(data), allow_pickle=False) as npz:
        assert str(npz["format"]) == "mpeg4fa-fap-table" and int(npz["version"]) == 1
        assert (int(npz["fps_num"]), int(npz["fps_den"])) == (30000, 1001)
        assert npz["mask"].dtype == np.bool_ and npz["mask"].shape == (3, 68)
        assert npz["values"].dtype == np.dtype("<i4") and npz["values"].shape == (3, 76)
        assert sorted(np.flatnonzero(npz["mask"][0]).tolist()) == [0, 2]
        assert npz["values"][0, :4].tolist() == [3, 0, 63, 0] and npz["values"][0, 10] == 120
        assert npz["values"][2, 75] == -5 and npz["values"][1].tolist() == [0] * 76


def savez(**arrays: object) -> bytes:
    base: dict[str, object] = {
        "format": "mpeg4fa-fap-table",
        "version": 1,
        "fps_num": 25,
        "fps_den": 1,
        "mask": np.zeros((1, 68), bool),
        "values": np.zeros((1, 76), np.int32),
    }
    base.update(arrays)
    buf = io.BytesIO()
    np.savez(buf, **{k: v for k, v in base.items() if v is not None})  # type: ignore[arg-type]
    return buf.getvalue()


def test_npz_from_numpy_savez() -> None:
    mask = np.zeros((2, 68), bool)
    mask[1, 2] = True
    values = np.zeros((2, 76), np.int64)
    values[1, 10] = 77
    values[0, 11] = 5  # a value of an absent FAP: ignored with a note
    loaded = read(savez(mask=mask, values=values, fps_num=24000, fps_den=1001), "npz")
    assert loaded.table == FapTable.from_frames(Fraction(24000, 1001), [{}, {3: 77}])
    assert loaded.notes == ("values.npy: 1 nonzero value(s) of absent FAPs ignored",)


def crafted_member(header: bytes, payload: bytes = b"") -> bytes:
    """An npz whose values.npy has a hand-made header (80 bytes in all) claiming whatever we like."""
    good = zipfile.ZipFile(io.BytesIO(savez()))
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as z:
        for name in good.namelist():
            if name == "values.npy":
                pad = 16 - (10 + len(header) + 1) % 16
                body = header + b" " * pad + b"\n"
                z.writestr(name, b"\x93NUMPY\x01\x00" + len(body).to_bytes(2, "little") + body + payload)
            else:
                z.writestr(name, good.read(name))
    return out.getvalue()


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"not a zip", "expected a .npz archive of .npy arrays: BadZipFile: File is not a zip file"),
        (savez(values=None), "expected a member values.npy, found none"),
        (
            savez(extra=1),
            (
                "extra.npy: expected only the members format.npy, version.npy, fps_num.npy, fps_den.npy, "
                "mask.npy, values.npy"
            ),
        ),
        (savez(mask=np.zeros((1, 68), np.int8)), "mask.npy: unexpected dtype |i1"),
        (
            savez(values=np.zeros((1, 75), np.int32)),
            f"values.npy: expected shape (n, 76) with n <= {MAX_FRAMES}, found (1, 75)",
        ),
        (savez(values=np.zeros((2, 76), np.int32)), "values.npy: expected 1 rows like mask.npy, found 2"),
        (savez(values=np.full((1, 76), 1, np.int32)), None),  # absent fields only: a note, not an error
        (
            savez(mask=np.ones((1, 68), bool), values=np.full((1, 76), 99, np.int64)),
            "values.npy: frame 0: expected a legal value: viseme_select1 must be in 0..14, found 99",
        ),
        (
            savez(mask=np.ones((1, 68), bool), values=np.full((1, 76), 2**40, np.int64)),
            "values.npy: frame 0: expected a legal value: viseme_select1 must be in 0..14, found 1099511627776",
        ),
        (savez(version=2), "version.npy: expected 1, found 2"),
        (savez(format="other"), "format.npy: expected 'mpeg4fa-fap-table', found 'other'"),
        (savez(fps_num=0), "fps_num.npy: expected fps_num / fps_den to be a frame rate in (0, 1000]"),
        (savez(fps_den=0), "fps_num.npy: expected fps_num / fps_den to be a frame rate in (0, 1000]"),
        (savez(format=np.array(["a"] * 3)), "format.npy: expected 0 dimension(s), found shape (3,)"),
        (savez(format=np.array("x" * 100)), "format.npy: unexpected dtype <U100"),
        (savez(values=np.zeros((1, 76), object)), "values.npy: unexpected dtype |O"),
        (
            crafted_member(b"{'descr': '<i4', 'fortran_order': False, 'shape': (1000000000000, 76), }"),
            f"values.npy: expected shape (n, 76) with n <= {MAX_FRAMES}, found (1000000000000, 76)",
        ),
        (
            crafted_member(b"{'descr': '<i4', 'fortran_order': False, 'shape': (1, 76), }"),
            "values.npy: expected 384 bytes for shape (1, 76), found 80",
        ),
        (
            crafted_member(b"{'descr': '<i4', 'fortran_order': False, 'shape': (1, 76), }", b"\0" * 20000),
            "values.npy: expected 384 bytes for shape (1, 76), found 20080",
        ),
    ],
)
def test_npz_errors(data: bytes, message: str | None) -> None:
    with frame_cap(MAX_FRAMES):  # the highest cap, not the archive's budget (tests/robustness/test_frame_budget.py)
        if message is None:
            read(data, "npz")
            return
        assert error_of(data, "npz").message == message


def test_npz_corrupt_member_names_the_member() -> None:
    data = bytearray(table_to_bytes(TABLE, "npz"))
    with zipfile.ZipFile(io.BytesIO(bytes(data))) as z:
        info = z.getinfo("mask.npy")
    start = info.header_offset + 30 + len(info.filename) + len(info.extra) + 2
    data[start] ^= 0xFF
    e = error_of(bytes(data), "npz")
    assert e.message.startswith("mask.npy: expected a .npz archive of .npy arrays:")
