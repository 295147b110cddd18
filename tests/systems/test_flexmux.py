"""FlexMux streams of SL packets: round trips, packet layout, incremental reading from a pipe, bad input."""

from __future__ import annotations

import io
import os
import threading
from fractions import Fraction

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpeg4fa.bits import BitWriter
from mpeg4fa.errors import InputError, Mpeg4faError, UnsupportedError, UsageError
from mpeg4fa.systems import (
    AccessUnit,
    FlexMuxHeader,
    FlexMuxStream,
    FlexMuxWriter,
    interleave,
    iter_flexmux,
    read_flexmux,
    write_flexmux,
)
from mpeg4fa.systems.flexmux import reader as fmx_reader
from mpeg4fa.systems.flexmux.sl import packets as sl_packets
from tests.hypothesis_profiles import examples

from .support import (
    FBA_DSI,
    MS,
    NTSC_FRAME,
    NTSC_TICK,
    TIMELINE_DSI,
    TTSI_DSI,
    fba_units,
    timeline_units,
    ttsi_units,
    unit_lists,
)


def _streams(
    ttsi: list[AccessUnit], fba: list[AccessUnit], timeline: list[AccessUnit] | None = None
) -> list[FlexMuxStream]:
    streams = [
        FlexMuxStream.for_units("ttsi", 1, TTSI_DSI, ttsi, timescale=1000),
        FlexMuxStream.for_units("fba", 2, FBA_DSI, fba, timescale=30000),
    ]
    if timeline is not None:
        streams.append(FlexMuxStream.for_units("timeline", 3, TIMELINE_DSI, timeline, timescale=1000))
    return streams


def _on_clock(units: list[AccessUnit], tick: Fraction) -> list[AccessUnit]:
    return [au.rescale(tick) for au in units]


def _packets(data: bytes) -> list[tuple[int, bytes]]:
    out = []
    pos = 0
    while pos < len(data):
        out.append((data[pos], data[pos + 2 : pos + 2 + data[pos + 1]]))
        pos += 2 + data[pos + 1]
    return out


def _join(packets: list[tuple[int, bytes]]) -> bytes:
    return b"".join(bytes([i, len(p)]) + p for i, p in packets)


def _crafted(streams: list[FlexMuxStream], units: list[tuple[AccessUnit, int]]) -> bytes:
    """A stream whose units carry the given sequence numbers, bypassing the writer's order checks."""
    out = io.BytesIO()
    FlexMuxWriter(out, streams)  # the preamble only
    by_kind = {s.kind: s for s in streams}
    for au, seq in units:
        s = by_kind[au.stream]
        unit = au.rescale(s.time_base)
        if unit.duration != s.default_duration:
            out.write(FlexMuxWriter._control(bytes([3, s.index]) + unit.duration.to_bytes(4, "big")))
        out.write(sl_packets(s.index, s.sl_config(), unit.payload, unit, seq))
    out.write(FlexMuxWriter._control(b"\x04"))
    return out.getvalue()


def _error(data: bytes) -> InputError:
    with pytest.raises(InputError) as info:
        read_flexmux(data, "s.m4fx")
    return info.value


# ---------------------------------------------------------------------------------------------------------
# Round trips and layout


def test_round_trip_header_and_units() -> None:
    ttsi, fba = ttsi_units([1200, 800, 1500]), fba_units(105)
    streams = _streams(ttsi, fba)
    data = write_flexmux(streams, interleave([ttsi, fba]))
    header, units = read_flexmux(data, "s.m4fx")
    assert header.streams == tuple(streams) and header.stream("fba").default_duration == 1001
    assert units == interleave([ttsi, _on_clock(fba, NTSC_TICK)])
    assert [au.rescale(NTSC_FRAME) for au in units if au.stream == "fba"] == fba
    assert write_flexmux(streams, interleave([ttsi, fba])) == data  # deterministic


def test_packet_layout() -> None:
    fba = [
        AccessUnit("fba", 0, 0, 1001, NTSC_TICK, True, b"\x00\x00\x01\xbb\x07"),
        AccessUnit("fba", 1001, 3003, 1001, NTSC_TICK, False, b"\x00\x00\x01\xbb\x08"),
    ]
    stream = FlexMuxStream("fba", 2, 30000, FBA_DSI, 1001)
    packets = _packets(write_flexmux([stream], fba))
    assert packets[0] == (0, bytes.fromhex("c0") + b"\x01M4FX\x01\x01")  # control: start+end, header message
    assert packets[1][0] == 0 and packets[1][1][:3] == b"\xc0\x02\x02"  # stream message for index 2
    assert packets[-1] == (0, b"\xc0\x04")  # end message
    first, second = packets[2], packets[3]
    # start 1, end 1, RAP 1, AU_seq 00000000, DTS flag 0, CTS flag 1, CTS (32 bits) = 0, 3 zero bits
    assert first == (2, bytes.fromhex("e0 08 00 00 00 00") + b"\x00\x00\x01\xbb\x07")
    # start 1, end 1, RAP 0, seq 1, DTS flag 1, CTS flag 1, DTS 1001, CTS 3003: a 10-byte header
    w = BitWriter()
    for value, bits in ((1, 1), (1, 1), (0, 1), (1, 8), (1, 1), (1, 1), (1001, 32), (3003, 32)):
        w.write_u(value, bits)
    assert second == (2, w.getvalue() + b"\x00\x00\x01\xbb\x08")
    assert len(packets) == 5  # no duration messages: both units have the default duration


def test_large_units_are_split_and_empty_ones_kept() -> None:
    big = AccessUnit("ttsi", 0, 0, 3000, MS, True, bytes(range(256)) * 8)  # 2048 bytes
    empty = AccessUnit("ttsi", 3000, 3000, 10, MS, True, b"")
    stream = FlexMuxStream("ttsi", 1, 1000, TTSI_DSI, None)
    data = write_flexmux([stream], [big, empty])
    media = [p for i, p in _packets(data) if i == 1]
    # a 6-byte first header leaves 249 payload bytes, a 1-byte continuation header 254
    assert [len(p) for p in media[:-1]] == [255] * 8 + [1 + 2048 - 249 - 7 * 254]
    assert [p[0] >> 6 for p in media[:-1]] == [0b10] + [0b00] * 7 + [0b01]  # start, middle ..., end
    w = BitWriter()
    for value, bits in ((1, 1), (1, 1), (1, 1), (1, 8), (0, 1), (1, 1), (3000, 32)):
        w.write_u(value, bits)
    assert media[-1] == w.getvalue()  # the empty sentence: one packet, header only
    controls = [p for i, p in _packets(data) if i == 0]
    assert sum(1 for p in controls if p[1] == 3) == 2  # no default duration: a duration message per unit
    assert read_flexmux(data)[1] == [big, empty]


@settings(max_examples=examples(60), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(unit_lists("ttsi"), unit_lists("fba"), unit_lists("timeline"), st.booleans())
def test_hypothesis_round_trip(
    ttsi: list[AccessUnit], fba: list[AccessUnit], timeline: list[AccessUnit], with_default: bool
) -> None:
    streams = _streams(ttsi, fba, timeline)
    if not with_default:
        streams = [FlexMuxStream(s.kind, s.index, s.timescale, s.decoder_specific_info) for s in streams]
    order = interleave([ttsi, fba, timeline])
    data = write_flexmux(streams, order)
    header, units = read_flexmux(data)
    assert header.streams == tuple(streams)
    assert units == order
    assert write_flexmux(streams, order) == data


def test_reader_reads_nothing_after_the_end_message() -> None:
    ttsi = ttsi_units([100, 100])
    data = write_flexmux([FlexMuxStream.for_units("ttsi", 1, TTSI_DSI, ttsi)], ttsi)
    source = io.BytesIO(data + b"\xff\xff trailing bytes that are not read")
    events = list(iter_flexmux(source))
    assert isinstance(events[0], FlexMuxHeader) and events[1:] == ttsi
    assert source.tell() == len(data)


# ---------------------------------------------------------------------------------------------------------
# Streaming through a pipe


@pytest.mark.parametrize("buffering", [0, -1])
def test_units_arrive_from_a_pipe_before_the_writer_finishes(buffering: int) -> None:
    """The writer sends unit k and then waits until the reader has yielded it: a reader that needed to
    read ahead (or to see the end of input) would stall, and the writer's wait would time out."""
    ttsi, fba = ttsi_units([700, 700]), fba_units(40, size=300)  # 300-byte planes: 2 SL packets each
    timeline = timeline_units([700, 700])
    order = interleave([ttsi, fba, timeline])
    read_fd, write_fd = os.pipe()
    received: list[threading.Event] = [threading.Event() for _ in order]
    writer_state = {"stalled": False, "closed": False}

    def produce() -> None:
        with os.fdopen(write_fd, "wb") as out:
            writer = FlexMuxWriter(out, _streams(ttsi, fba, timeline))
            for k, au in enumerate(order):
                writer.write_au(au)
                if not received[k].wait(timeout=10):
                    writer_state["stalled"] = True
                    return
            writer.close()
            writer_state["closed"] = True

    thread = threading.Thread(target=produce, daemon=True)
    thread.start()
    got = []
    closed_when_seen = []
    with os.fdopen(read_fd, "rb", buffering=buffering) as pipe:
        for event in iter_flexmux(pipe, "<pipe>"):
            if isinstance(event, AccessUnit):
                closed_when_seen.append(writer_state["closed"])
                received[len(got)].set()
                got.append(event)
    thread.join(timeout=10)
    assert not writer_state["stalled"]
    assert not any(closed_when_seen)  # every unit was in hand before the writer wrote its end message
    assert got == [au.rescale(Fraction(1, 30000)) if au.stream == "fba" else au for au in order]
    assert [au for au in got if au.stream == "timeline"] == timeline


def test_a_writer_that_fails_leaves_a_stream_that_reads_as_cut() -> None:
    out = io.BytesIO()
    ttsi = ttsi_units([100, 100])
    with (
        pytest.raises(RuntimeError),
        FlexMuxWriter(out, [FlexMuxStream.for_units("ttsi", 1, TTSI_DSI, ttsi)]) as w,
    ):
        w.write_au(ttsi[0])
        raise RuntimeError("the encoder failed")
    events = iter_flexmux(io.BytesIO(out.getvalue()))
    assert isinstance(next(events), FlexMuxHeader) and next(events) == ttsi[0]
    with pytest.raises(InputError, match="cut off .*no end message"):
        next(events)


# ---------------------------------------------------------------------------------------------------------
# Writer misuse


def test_writer_refuses_bad_streams_and_units() -> None:
    ttsi, fba = ttsi_units([100, 100]), fba_units(3)
    good = _streams(ttsi, fba)
    for streams, message in (
        ([], "needs 1.."),
        ([good[0], FlexMuxStream("ttsi", 3, 1000, TTSI_DSI)], "distinct"),
        ([good[0], FlexMuxStream("fba", 1, 30000, FBA_DSI)], "unique"),
        ([FlexMuxStream("ttsi", 0, 1000, TTSI_DSI)], "index 0"),
        ([FlexMuxStream("ttsi", 238, 1000, TTSI_DSI)], "index 238"),
        ([FlexMuxStream("ttsi", 1, 0, TTSI_DSI)], "timescale"),
        ([FlexMuxStream("ttsi", 1, 1000, TTSI_DSI, 70000)], "default_duration"),
        ([FlexMuxStream("fba", 1, 1000, TTSI_DSI)], "does not describe fba"),
    ):
        with pytest.raises(UsageError, match=message):
            FlexMuxWriter(io.BytesIO(), streams)
    writer = FlexMuxWriter(io.BytesIO(), good)
    writer.write_au(fba[1])
    with pytest.raises(UsageError, match="out of decoding order"):
        writer.write_au(ttsi[0])
    with pytest.raises(UsageError, match="whole number"):
        writer.write_au(AccessUnit("ttsi", 1, 1, 1, Fraction(1, 3000), True, b""))
    with pytest.raises(UsageError, match="does not fit 32 bits"):
        writer.write_au(AccessUnit("ttsi", 1 << 32, 1 << 32, 1, MS, True, b""))
    only_ttsi = FlexMuxWriter(io.BytesIO(), good[:1])
    with pytest.raises(UsageError, match="no 'fba' stream"):
        only_ttsi.write_au(fba[0])
    only_ttsi.close()
    only_ttsi.close()  # once only
    with pytest.raises(UsageError, match="after close"):
        only_ttsi.write_au(ttsi[0])


# ---------------------------------------------------------------------------------------------------------
# Bad streams


def _sample() -> tuple[bytes, list[FlexMuxStream], list[AccessUnit]]:
    ttsi, fba = ttsi_units([300, 200], sizes=[400, 10]), fba_units(8)
    streams = _streams(ttsi, fba)
    order = interleave([ttsi, fba])
    return write_flexmux(streams, order), streams, order


def test_truncation_at_every_byte_is_an_input_error() -> None:
    data, _, _ = _sample()
    assert "empty" in _error(b"").message
    for cut in range(1, len(data)):
        err = _error(data[:cut])
        assert err.hint == "the input is truncated" or "cut off" in err.message, (cut, err)


def test_unknown_index_and_packets_before_the_header() -> None:
    data, _, _ = _sample()
    packets = _packets(data)
    first_media = next(k for k, (i, _) in enumerate(packets) if i != 0)
    packets[first_media] = (9, packets[first_media][1])
    err = _error(_join(packets))
    assert "unknown FlexMux index 9" in err.message and err.hint == "declared indices: 1, 2"
    assert err.path == ("flexmux", f"packet[{first_media}]")
    early = _packets(data)
    err = _error(_join([early[0], early[first_media]] + early[1:]))
    assert "before the stream header" in (err.hint or "")


def test_units_out_of_order() -> None:
    ttsi, fba = ttsi_units([300, 200]), fba_units(20)
    streams = _streams(ttsi, fba)
    err = _error(_crafted(streams, [(fba[5], 0), (fba[3], 1)]))
    assert "goes back in decoding time" in err.message and err.hint == "access units are out of order"
    err = _error(_crafted(streams, [(ttsi[1], 0), (fba[3], 0)]))  # 0.3 s then 0.1 s, across streams
    assert "fba access unit at dts 3003 (0.100 s) goes back" in err.message


def test_lost_unit_is_noticed_by_its_sequence_number() -> None:
    fba = fba_units(5)
    streams = _streams([], fba)[1:]
    err = _error(_crafted(streams, [(fba[0], 7), (fba[1], 8), (fba[2], 10)]))
    assert "sequence number 10 on index 2, expected 9" in err.message and err.hint == "an access unit was lost"
    assert read_flexmux(_crafted(streams, [(fba[0], 255), (fba[1], 0)]))[1][1].dts == 1001  # wraps mod 256


def test_interrupted_units() -> None:
    data, _, _ = _sample()
    packets = _packets(data)
    big = [k for k, (i, p) in enumerate(packets) if i == 1 and p[0] >> 6 == 0b10]  # a start without end
    assert big
    cut = packets[: big[0] + 1] + packets[big[0] + 2 :]  # drop the end packet of the 400-byte sentence
    err = _error(_join(cut))
    assert "cut off" in err.message or "starts on index 1 before" in err.message
    restart = packets[: big[0] + 1] + packets[big[0] :]  # its start packet twice
    err = _error(_join(restart))
    assert "a new access unit starts on index 1 before the one started at byte" in err.message
    assert err.hint == "the SL packets of one access unit were interrupted"
    orphan = packets[: big[0]] + packets[big[0] + 1 :]  # the continuation without its start
    err = _error(_join(orphan))
    assert "never started" in err.message


def test_malformed_packets_and_messages() -> None:
    data, _, _ = _sample()
    packets = _packets(data)
    media = next(k for k, (i, _) in enumerate(packets) if i != 0)
    err = _error(_join(packets[:media] + [(packets[media][0], b"")] + packets[media + 1 :]))
    assert "SL packet header is cut off" in err.message and err.path[-1] == "SL_PacketHeader"
    bad_magic = [(0, b"\xc0\x01M4FY\x01\x02")] + packets[1:]
    err = _error(_join(bad_magic))
    assert "malformed control message" in err.message
    err = _error(_join([(0, b"\xc0\x01M4FX\x02\x02")] + packets[1:]))
    assert isinstance(err, UnsupportedError) and "version 2" in err.message
    err = _error(_join([(0, b"\xc0\x03\x01\x00\x00\x00\x01")] + packets))
    assert "expected the header message first" in err.message
    err = _error(_join(packets[:3] + [(0, b"\xc0\x03\x09\x00\x00\x00\x01")] + packets[3:]))
    assert "duration message for unknown FlexMux index 9" in err.message
    err = _error(_join(packets[:1] + packets[1:2] * 2 + packets[2:]))
    assert "expected a new index" in err.message
    not_ours = (
        FlexMuxStream("ttsi", 1, 1000, TTSI_DSI)
        .es_descriptor()
        .to_bytes()
        .replace(TTSI_DSI, b"\x12\x10\x00\x00\x00\x00")
    )
    err = _error(_join([packets[0], (0, b"\xc0\x02\x01" + not_ours)] + packets[2:]))
    assert isinstance(err, UnsupportedError) and "none of TTSI, FBA and timeline" in err.message


def _sample3() -> tuple[bytes, list[FlexMuxStream], list[AccessUnit]]:
    ttsi, fba, timeline = ttsi_units([300, 200], sizes=[400, 10]), fba_units(8), timeline_units([300, 200])
    streams = _streams(ttsi, fba, timeline)
    order = interleave([ttsi, fba, timeline])
    return write_flexmux(streams, order), streams, order


def test_truncation_of_three_streams_at_every_byte_is_an_input_error() -> None:
    data, _, _ = _sample3()
    for cut in range(1, len(data)):
        err = _error(data[:cut])
        assert err.hint == "the input is truncated" or "cut off" in err.message, (cut, err)


def test_oversized_unit(monkeypatch: pytest.MonkeyPatch) -> None:
    data, _, _ = _sample()
    monkeypatch.setattr(fmx_reader, "MAX_AU_BYTES", 300)
    assert "grows past 300 bytes" in _error(data).message


@settings(max_examples=examples(300), deadline=None)
@given(st.data())
def test_mangled_streams_raise_only_input_errors(data: st.DataObject) -> None:
    original, _, _ = _sample3()
    mangled = bytearray(original)
    for _ in range(data.draw(st.integers(1, 6))):
        mangled[data.draw(st.integers(0, len(mangled) - 1))] = data.draw(st.integers(0, 255))
    try:
        read_flexmux(bytes(mangled))
    except Mpeg4faError as e:
        assert isinstance(e, InputError)


def test_user_data_messages_reach_the_header() -> None:
    from mpeg4fa.systems.flexmux import FlexMuxHeader, read_flexmux

    from .support import fba_units, ttsi_units, two_tracks

    tracks = two_tracks(ttsi_units([400, 700, 300]), fba_units(20))
    streams = [
        FlexMuxStream.for_units(t.kind, i + 1, t.decoder_specific_info, t.access_units) for i, t in enumerate(tracks)
    ]
    aus = interleave([t.access_units for t in tracks])
    data = write_flexmux(streams, aus, user_data=[("m4fa", b"{}")])
    header = read_flexmux(data)[0]
    assert isinstance(header, FlexMuxHeader) and header.user_data == (("m4fa", b"{}"),)


# ---------------------------------------------------------------------------------------------------------
# The private timeline stream


def test_three_streams_round_trip() -> None:
    ttsi, fba, timeline = ttsi_units([1200, 800, 1500]), fba_units(105), timeline_units([1200, 800, 1500])
    streams = _streams(ttsi, fba, timeline)
    assert streams[2] == FlexMuxStream("timeline", 3, 1000, b"m4ft\x01", 800)  # a tie: the shortest duration
    data = write_flexmux(streams, interleave([ttsi, fba, timeline]))
    header, units = read_flexmux(data, "s.m4fx")
    assert header.streams == tuple(streams) and header.stream("timeline").decoder_specific_info == b"m4ft\x01"
    assert [au for au in units if au.stream == "timeline"] == timeline  # byte for byte, on 1 ms
    assert [au for au in units if au.stream == "ttsi"] == ttsi
    assert [au.rescale(NTSC_FRAME) for au in units if au.stream == "fba"] == fba
    assert [au.stream for au in units[:3]] == ["fba", "timeline", "ttsi"]  # all at 0 s
    # The stream message of index 3: ES_ID 3, DecoderConfigDescriptor with OTI 0xC0 and streamType 0x20
    # (0x20 << 2 | upStream 0 | reserved 1 = 0x81), DecoderSpecificInfo tag 5 of 5 bytes.
    messages = [p[1:] for i, p in _packets(data) if i == 0 and p[1:2] == b"\x02"]
    timeline_message = next(m for m in messages if m[1] == 3)
    assert timeline_message[2] == 0x03 and b"\xc0\x81" in timeline_message
    assert b"\x05\x05m4ft\x01" in timeline_message


def test_a_foreign_user_private_stream_is_refused() -> None:
    data, _, _ = _sample3()
    at = data.index(b"m4ft\x01")
    err = _error(data[:at] + b"abcd" + data[at + 4 :])
    assert isinstance(err, UnsupportedError)
    assert "stream on index 3 is none of TTSI, FBA and timeline" in err.message and "user-private" in err.message
    assert "'m4ft'" in err.message and err.path[-1] == "control"


def test_one_timeline_stream_at_most() -> None:
    timeline = timeline_units([100, 100])
    with pytest.raises(UsageError, match="distinct"):
        FlexMuxWriter(
            io.BytesIO(),
            [
                FlexMuxStream.for_units("timeline", 1, TIMELINE_DSI, timeline),
                FlexMuxStream.for_units("timeline", 2, TIMELINE_DSI, timeline),
            ],
        )
    with pytest.raises(UsageError, match="does not describe timeline"):
        FlexMuxWriter(io.BytesIO(), [FlexMuxStream("timeline", 1, 1000, TTSI_DSI)])
    data, _, _ = _sample3()
    packets = _packets(data)
    third = next(k for k, (i, p) in enumerate(packets) if i == 0 and p[1:3] == b"\x02\x03")
    again = packets[third][1][:2] + b"\x04" + packets[third][1][3:]  # the same stream on index 4
    assert packets[0] == (0, b"\xc0\x01M4FX\x01\x03")
    four = [(0, b"\xc0\x01M4FX\x01\x04")]  # the header announces 4 streams
    err = _error(_join(four + packets[1:third] + [(0, again)] + packets[third:]))
    assert isinstance(err, UnsupportedError) and "a second timeline stream (index 3)" in err.message
