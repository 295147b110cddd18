"""``--resync`` end to end: a damaged FAP stream (raw .fba and inside MP4) decodes past the damage, from the
next I plane on exactly as the undamaged stream, and the command reports the frames lost."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from mpeg4fa.cli import main
from mpeg4fa.codecs.fba import EncoderOptions, decode, encode_stream, inspect
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.table.io import read_table
from mpeg4fa.vtts.encoder import encode_table, mp4_bytes

FRAMES, PERIOD = 100, 25


def _table() -> FapTable:
    return FapTable.from_frames(25, [{3: (7 * k) % 300, 19: k % 50, 48: 10 * k} for k in range(FRAMES)])


def _damage(data: bytes, plane: int) -> tuple[bytes, int]:
    """``data`` with the first marker bit of ``plane`` cleared, and that bit's offset."""
    bit = next(
        e.bit for e in inspect(data).elements if e.name == "marker_bit" and f"fba_object_plane[{plane}]" in e.path
    )
    damaged = bytearray(data)
    damaged[bit // 8] &= ~(0x80 >> (bit % 8))
    return bytes(damaged), bit


def _lost(stderr: str) -> list[tuple[int, int]]:
    return [
        (int(first), int(n))
        for n, first in re.findall(
            r"lost (?:at least )?(\d+) frame\(s\), (?:at least )?\d+ ms from frame (\d+)", stderr
        )
    ]


def _check(out: Path, good: FapTable, lost: list[tuple[int, int]]) -> None:
    table = read_table(out).table
    assert table.num_frames == FRAMES
    [(first, count)] = lost
    assert first == PERIOD and count == PERIOD  # the damaged I plane and the P planes that lean on it
    assert table[:first] == good[:first]
    assert table[first + count :] == good[first + count :]  # from the next I plane on: exact
    assert (table.values[first : first + count] == good.values[first - 1]).all()  # lost frames hold the last good


def test_raw_stream(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = encode_stream(
        _table(), EncoderOptions(fap_quant=0, intra_period=PERIOD, skip_frames=False, plane_start_codes="all")
    ).data
    good = decode(data).table
    damaged, bit = _damage(data, PERIOD)
    (tmp_path / "damaged.fba").write_bytes(damaged)
    out = tmp_path / "out.fap"
    assert main(["decode", str(tmp_path / "damaged.fba"), "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert f"bit {bit} " in err and "marker_bit" in err and not out.exists()
    assert main(["decode", str(tmp_path / "damaged.fba"), "--resync", "-o", str(out)]) == 0
    _check(out, good, _lost(capsys.readouterr().err))


def test_inside_mp4(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    encoded = encode_table(_table(), EncoderOptions(fap_quant=0, intra_period=PERIOD, skip_frames=False))
    good = decode(encoded.fba.data).table
    damaged_stream, bit = _damage(encoded.fba.data, PERIOD)
    # Find the access unit holding the damaged byte and damage the same byte inside the MP4 file.
    byte = bit // 8
    at = len(encoded.fba_config)
    for unit in encoded.fba_units:
        if at <= byte < at + len(unit.payload):
            break
        at += len(unit.payload)
    mp4 = mp4_bytes(encoded)
    where = mp4.index(unit.payload) + byte - at
    damaged = bytearray(mp4)
    damaged[where] = damaged_stream[byte]
    (tmp_path / "damaged.mp4").write_bytes(bytes(damaged))
    out = tmp_path / "out.csv"
    assert main(["decode", str(tmp_path / "damaged.mp4"), "-o", str(out)]) == 1
    assert "marker_bit" in capsys.readouterr().err
    assert main(["decode", str(tmp_path / "damaged.mp4"), "--resync", "-o", str(out)]) == 0
    _check(out, good, _lost(capsys.readouterr().err))
