"""``decode --resync`` keeps a lost span in time, and resynchronises past a mask that reads "body animation".

Without time codes a raw stream cannot say how many frames a damaged stretch held (the count is a lower
bound: the face then runs ahead of the speech). In MP4 and FlexMux every access unit has its time stamp:
the plane that resynchronises is put at its own frame, the frames before it hold the last good one, and the
report gives the frames and milliseconds lost.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from mpeg4fa.codecs.fba import EncoderOptions, decode, inspect
from mpeg4fa.errors import UnsupportedError
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.vtts.decoder import Demuxed, demux, fap_path
from mpeg4fa.vtts.encoder import encode_table, flexmux_bytes, join_fba, mp4_bytes
from tests.cli_run import run_mpeg4fa_text

TABLE = FapTable.from_frames(25, [{3: 5 * k, 19: 40 - k, 31: (k * 7) % 90} for k in range(80)])
OPTIONS = EncoderOptions(intra_period=20)  # an I plane every 20 frames: resynchronisation points


def _damaged(demuxed: Demuxed, units: range) -> Demuxed:
    """The FAP access units ``units`` with a byte in their middle inverted (their planes lost)."""
    out = list(demuxed.fba_units)
    for k in units:
        payload = bytearray(out[k].payload)
        payload[len(payload) // 2] ^= 0xFF
        out[k] = dataclasses.replace(out[k], payload=bytes(payload))
    return dataclasses.replace(demuxed, fba_units=tuple(out))


@pytest.mark.parametrize("container", ["mp4", "flexmux"])
def test_a_lost_span_is_kept_in_time_by_the_time_stamps(container: str) -> None:
    encoded = encode_table(TABLE, OPTIONS)
    data = mp4_bytes(encoded) if container == "mp4" else flexmux_bytes(encoded)
    clean = demux(data)
    good = fap_path(clean).table
    hit = range(23, 31)  # P planes after the I plane at frame 20: lost up to the I plane at frame 40
    result = fap_path(_damaged(clean, hit), resync=True)
    assert result.table.num_frames == good.num_frames == TABLE.num_frames
    (lost,) = result.lost
    assert lost.exact and lost.first_frame <= hit.start and lost.first_frame + lost.num_frames == 40
    assert result.table[40:] == good[40:]  # in time: the frames after the loss are the clean ones
    held = result.table[lost.first_frame : 40]
    assert all(held[k] == held[0] for k in range(len(held)))  # the last good frame, held
    # the same stream raw, without time codes: only a lower bound, and the face runs ahead
    raw = decode(join_fba(clean.fba_config or b"", [u.payload for u in _damaged(clean, hit).fba_units]), resync=True)
    (bound,) = raw.lost
    assert not bound.exact and bound.num_frames < lost.num_frames and raw.table.num_frames < good.num_frames


def test_the_cli_reports_frames_and_milliseconds(tmp_path: Path) -> None:
    encoded = encode_table(TABLE, OPTIONS)
    clean = demux(mp4_bytes(encoded))
    damaged = _damaged(clean, range(23, 31))
    path = tmp_path / "damaged.mp4"
    path.write_bytes(mp4_bytes(dataclasses.replace(encoded, fba_units=damaged.fba_units)))
    run = run_mpeg4fa_text("decode", path, "--resync", "-o", tmp_path / "out.fap")
    assert run.returncode == 0, run.stderr
    (lost,) = fap_path(damaged, resync=True).lost
    ms = lost.num_frames * 1000 // 25
    assert f"lost {lost.num_frames} frame(s), {ms} ms from frame {lost.first_frame}" in run.stderr, run.stderr
    assert "in time by the container's time stamps" in run.stderr and "at least" not in run.stderr
    assert (tmp_path / "out.fap").read_text().split("\n", 1)[0].split()[-1] == str(TABLE.num_frames)


def _with_body_mask(data: bytes, plane: int) -> bytes:
    """``data`` with plane ``plane``'s fba_object_mask made 3 (FAPs and BAPs): one flipped bit."""
    mask = next(
        e for e in inspect(data).elements if e.name == "fba_object_mask" and f"fba_object_plane[{plane}]" in e.path
    )
    assert mask.value == 1 and mask.nbits == 2
    out = bytearray(data)
    out[mask.bit // 8] ^= 0x80 >> (mask.bit % 8)  # the mask's first bit: 01 -> 11
    return bytes(out)


def test_a_body_animation_mask_mid_stream_is_resynchronised_past() -> None:
    from mpeg4fa.codecs.fba import encode_stream

    data = encode_stream(TABLE, EncoderOptions(intra_period=20, plane_start_codes="all")).data
    bad = _with_body_mask(data, 25)
    with pytest.raises(UnsupportedError, match="body animation"):
        decode(bad)
    result = decode(bad, resync=True)
    assert result.lost and result.lost[0].first_frame == 25
    assert result.table[40:] == decode(data).table[40:]  # start codes on every plane: the count is exact
    first = _with_body_mask(data, 0)
    with pytest.raises(UnsupportedError):  # the first plane: a body stream, not damage
        decode(first, resync=True)


def test_a_warning_every_plane_gives_is_reported_once_with_a_count() -> None:
    """Time codes that all say 0 s (found by the crafted fuzzer: one warning per plane, a line of output per
    input byte or more): the first MAX_REPORTED_ERRORS, then how many more."""
    from mpeg4fa.codecs.fba import encode_stream
    from mpeg4fa.errors import MAX_REPORTED_ERRORS

    table = FapTable.from_frames(25, [{3: 10 * k} for k in range(100)])
    options = EncoderOptions(intra_period=1, time_codes=True, skip_frames=False)
    data = bytearray(encode_stream(table, options).data)
    fields = [e for e in inspect(bytes(data)).elements if e.name == "time_code_seconds"]
    for e in fields:  # each 6-bit field to 0
        for b in range(e.bit, e.bit + 6):
            data[b // 8] &= ~(0x80 >> (b % 8))
    warnings = decode(bytes(data)).warnings
    said = sum("disagrees with its frame time" in w for w in warnings)
    assert len(fields) == 100
    assert said + int(warnings[-1].split()[2].replace(",", "")) == 100 - 25  # frames 25.. are past 1 s
    assert len(warnings) == MAX_REPORTED_ERRORS + 1 and warnings[-1].endswith("more warning(s)")
