"""MP4 writing and reading: round trips, layout, determinism, and bad files (typed errors, no allocation
from unchecked counts, never another exception)."""

from __future__ import annotations

import struct
from fractions import Fraction

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpeg4fa.errors import InputError, Mpeg4faError, UnsupportedError, UsageError
from mpeg4fa.systems import AccessUnit, BoxInfo, Mp4File, TrackSpec, read_mp4, write_mp4
from mpeg4fa.systems.mp4 import writer as mp4_writer
from tests.hypothesis_profiles import examples

from .support import (
    FBA_DSI,
    MS,
    NTSC_FRAME,
    NTSC_TICK,
    TIMELINE_DSI,
    TTSI_DSI,
    fba_units,
    three_tracks,
    timeline_units,
    ttsi_units,
    two_tracks,
    unit_lists,
)


def _sample_file(frames: int = 105) -> tuple[bytes, list[AccessUnit], list[AccessUnit]]:
    ttsi = ttsi_units([1200, 800, 1500])
    fba = fba_units(frames)
    return write_mp4(two_tracks(ttsi, fba)), ttsi, fba


def _three_track_file(frames: int = 105) -> tuple[bytes, list[AccessUnit], list[AccessUnit], list[AccessUnit]]:
    ttsi, timeline = ttsi_units([1200, 800, 1500]), timeline_units([1200, 800, 1500])
    fba = fba_units(frames)
    return write_mp4(three_tracks(ttsi, fba, timeline)), ttsi, fba, timeline


def _box(f: Mp4File, suffix: str, nth: int = 0) -> BoxInfo:
    found = [b for b in f.boxes if b.path.endswith(suffix)]
    return found[nth]


def _patch(data: bytes, offset: int, fmt: str, value: int) -> bytes:
    out = bytearray(data)
    struct.pack_into(fmt, out, offset, value)
    return bytes(out)


def _error(data: bytes) -> InputError:
    with pytest.raises(InputError) as info:
        read_mp4(data, "f.mp4")
    return info.value


# ---------------------------------------------------------------------------------------------------------
# Round trips and layout


def test_round_trip_and_track_fields() -> None:
    data, ttsi, fba = _sample_file()
    f = read_mp4(data, "f.mp4", require=("ttsi", "fba"))
    t, v = f.track("ttsi"), f.track("fba")
    assert [au.rescale(MS) for au in t.access_units] == ttsi
    assert [au.rescale(NTSC_FRAME) for au in v.access_units] == fba
    assert (t.timescale, t.duration, v.timescale, v.duration) == (1000, 3500, 30000, 105 * 1001)
    assert v.access_units[1].dts == 1001 and v.access_units[1].time_base == NTSC_TICK
    assert (t.sample_entry, t.handler_type, t.sample_rate, t.channel_count, t.language) == (
        "mp4a",
        "soun",
        16000,
        1,
        "und",
    )
    assert (v.sample_entry, v.handler_type, v.width, v.height) == ("mp4v", "vide", 0, 0)
    assert t.decoder_specific_info == TTSI_DSI and v.decoder_specific_info == FBA_DSI
    for track, oti, stream_type in ((t, 0x40, 5), (v, 0x20, 4)):
        es = track.es_descriptor
        assert (es.es_id, es.sl_config.predefined) == (
            0,
            2,
        )  # 14496-14 3.1.2: stored ES_ID 0, SL predefined 2
        assert (es.decoder_config.object_type_indication, es.decoder_config.stream_type) == (oti, stream_type)
    assert [au.random_access for au in v.access_units] == [k % 10 == 0 for k in range(105)]
    assert f.access_units()[:2] == [v.access_units[0], t.access_units[0]]  # 'fba' < 'ttsi' at equal times


def test_layout_brands_durations_and_iods() -> None:
    data, _, _ = _sample_file()
    f = read_mp4(data)
    top = [b.type for b in f.boxes if " -> " not in b.path]
    assert top == ["ftyp", "moov", "mdat"]  # moov first: readable progressively
    assert (f.major_brand, f.compatible_brands, f.minor_version) == ("mp42", ("isom", "mp42"), 0)
    assert (f.timescale, f.duration) == (1000, 3504)  # 105 x 1001 / 30000 s = 3.5035 s, rounded half up
    assert f.iod is not None and f.iod.es_id_incs == (1, 2) and f.iod.tag == 0x10
    assert (f.iod.audio_profile_level, f.iod.visual_profile_level) == (0xFE, 0x61)  # 0x61 from the VOS header
    paths = {b.path for b in f.boxes}
    assert "moov -> trak[1] -> mdia -> minf -> stbl -> stss" in paths  # FBA: not every plane is an I plane
    assert "moov -> trak[0] -> mdia -> minf -> stbl -> stss" not in paths  # TTSI: every sentence is a RAP
    assert "moov -> trak[0] -> mdia -> minf -> stbl -> ctts" not in paths
    assert "moov -> trak[1] -> mdia -> minf -> stbl -> stsd -> mp4v -> esds" in paths
    stsz = _box(f, "trak[1] -> mdia -> minf -> stbl -> stsz")
    assert struct.unpack_from(">I", data, stsz.offset + 12)[0] == 12  # equal planes: one sample_size
    mdat = _box(f, "mdat")
    assert mdat.offset + mdat.size == len(data)
    # Samples are interleaved as interleave() orders them: plane 0, sentence 0 (both at 0 s), planes 1..35,
    # sentence 1 (1.2 s), planes 36..59, sentence 2 (2.0 s), planes 60..104: four FBA chunks.
    stco = _box(f, "trak[1] -> mdia -> minf -> stbl -> stco")
    assert struct.unpack_from(">I", data, stco.offset + 12)[0] == 4


def test_deterministic_and_independent_of_track_order() -> None:
    ttsi, fba = ttsi_units([500, 700]), fba_units(30)
    a = write_mp4(two_tracks(ttsi, fba))
    assert write_mp4(two_tracks(ttsi, fba)) == a
    assert write_mp4(list(reversed(two_tracks(ttsi, fba)))) == a
    assert b"\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x03\xe8" in a  # mvhd: creation = modification = 0


@settings(max_examples=examples(60), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(unit_lists("ttsi"), unit_lists("fba"), unit_lists("timeline"), st.booleans())
def test_hypothesis_round_trip(
    ttsi: list[AccessUnit], fba: list[AccessUnit], timeline: list[AccessUnit], co64: bool
) -> None:
    specs = [
        TrackSpec("ttsi", 3, TTSI_DSI, ttsi, timescale=1000, language="eng"),
        TrackSpec("fba", 9, FBA_DSI, fba, timescale=30000),
        TrackSpec("timeline", 4, TIMELINE_DSI, timeline, timescale=1000),
    ]
    data = write_mp4(specs, force_co64=co64)
    f = read_mp4(data)
    assert list(f.track("ttsi").access_units) == ttsi
    assert list(f.track("fba").access_units) == fba
    assert list(f.track("timeline").access_units) == timeline
    assert f.track("ttsi").language == "eng"
    assert {b.type for b in f.boxes} >= {"co64" if co64 else "stco"}
    assert write_mp4(specs, force_co64=co64) == data


def test_composition_offsets_signed_and_unsigned() -> None:
    later = [AccessUnit("fba", k, k + 2, 1, NTSC_FRAME, True, b"p") for k in range(5)]
    earlier = [AccessUnit("fba", k, max(0, k - 1) if k != 1 else 0, 1, NTSC_FRAME, True, b"p") for k in range(5)]
    for units, version in ((later, 0), (earlier, 1)):
        data = write_mp4([TrackSpec("fba", 1, FBA_DSI, units)])
        f = read_mp4(data)
        ctts = _box(f, "stbl -> ctts")
        assert data[ctts.offset + 8] == version
        assert [au.rescale(NTSC_FRAME) for au in f.track("fba").access_units] == units


def test_large_file_paths_co64_largesize_and_version_1(monkeypatch: pytest.MonkeyPatch) -> None:
    # Pretend 2^32 is 50000: the writer must switch to co64, a 64-bit mdat size and version-1 mdhd.
    monkeypatch.setattr(mp4_writer, "_U32", 50000)
    fba = [AccessUnit("fba", k, k, 1, NTSC_FRAME, True, bytes([k]) * 600) for k in range(100)]
    data = write_mp4([TrackSpec("fba", 1, FBA_DSI, fba)])
    f = read_mp4(data)
    assert {"co64"} <= {b.type for b in f.boxes} and "stco" not in {b.type for b in f.boxes}
    mdat = _box(f, "mdat")
    assert mdat.header_size == 16 and struct.unpack_from(">I", data, mdat.offset)[0] == 1
    assert data[_box(f, "mdhd").offset + 8] == 1
    assert [au.rescale(NTSC_FRAME) for au in f.track("fba").access_units] == fba


def test_unknown_boxes_are_listed_and_skipped() -> None:
    data, ttsi, _ = _sample_file(10)
    f = read_mp4(data)
    smhd = _box(f, "smhd")
    renamed = data[: smhd.offset + 4] + b"zzzz" + data[smhd.offset + 8 :]
    g = read_mp4(renamed)
    assert [au.rescale(MS) for au in g.track("ttsi").access_units] == ttsi
    assert "moov -> trak[0] -> mdia -> minf -> zzzz" in {b.path for b in g.boxes}
    extra = data + struct.pack(">I4s", 12, b"free") + b"abcd"
    assert read_mp4(extra).track("ttsi").access_units == f.track("ttsi").access_units


# ---------------------------------------------------------------------------------------------------------
# Writer misuse


def test_writer_refuses_bad_tracks() -> None:
    ttsi, fba = ttsi_units([100, 100]), fba_units(3)
    with pytest.raises(UsageError, match="at least one"):
        write_mp4([])
    with pytest.raises(UsageError, match="unique"):
        write_mp4([TrackSpec("ttsi", 1, TTSI_DSI, ttsi), TrackSpec("fba", 1, FBA_DSI, fba)])
    with pytest.raises(UsageError, match="expected 100"):
        gap = [ttsi[0], AccessUnit("ttsi", 150, 150, 100, MS, True, b"")]
        write_mp4([TrackSpec("ttsi", 1, TTSI_DSI, gap)])
    with pytest.raises(UsageError, match="expected 0"):
        write_mp4([TrackSpec("ttsi", 1, TTSI_DSI, [AccessUnit("ttsi", 5, 5, 1, MS, True, b"")])])
    with pytest.raises(UsageError, match="belongs to stream"):
        write_mp4([TrackSpec("ttsi", 1, TTSI_DSI, fba)])
    with pytest.raises(UsageError, match="whole number"):
        write_mp4([TrackSpec("fba", 1, FBA_DSI, fba, timescale=1000)])
    with pytest.raises(UsageError, match="does not describe TTSI"):
        write_mp4([TrackSpec("ttsi", 1, bytes.fromhex("1210"), ttsi)])
    with pytest.raises(UsageError, match="does not describe FBA"):
        write_mp4([TrackSpec("fba", 1, bytes.fromhex("000001b0 01 000001b5 09"), fba)])
    with pytest.raises(UsageError, match="give its timescale"):
        write_mp4([TrackSpec("ttsi", 1, TTSI_DSI, [])])
    with pytest.raises(UsageError, match="language"):
        write_mp4([TrackSpec("ttsi", 1, TTSI_DSI, ttsi, language="EN")])


# ---------------------------------------------------------------------------------------------------------
# Bad files


def test_truncation_at_every_byte_is_an_input_error() -> None:
    data, _, _ = _sample_file(6)
    for cut in range(len(data)):
        with pytest.raises(InputError):
            read_mp4(data[:cut])


def test_truncation_of_a_three_track_file_at_every_byte_is_an_input_error() -> None:
    data = _three_track_file(6)[0]
    for cut in range(len(data)):
        with pytest.raises(InputError):
            read_mp4(data[:cut])


def test_not_an_mp4() -> None:
    assert "empty" in _error(b"").message
    err = _error(b"\x00\x00\x00\x10moov" + bytes(8))
    assert "expected an 'ftyp' box first" in err.message and err.hint
    err = _error(b"RIFF\x00\x00\x00\x00WAVEfmt ")  # read as a 0x52494646-byte box of type 00000000
    assert err.path == ("0x00000000",) and "declares 1380533830 bytes" in err.message


def test_declared_sizes_past_their_parent() -> None:
    data, _, _ = _sample_file(10)
    f = read_mp4(data)
    moov = _box(f, "moov")
    err = _error(_patch(data, moov.offset, ">I", len(data)))
    assert err.path == ("moov",) and err.bit == moov.offset * 8 and "only" in err.message
    stsz = _box(f, "trak[1] -> mdia -> minf -> stbl -> stsz")
    err = _error(_patch(data, stsz.offset, ">I", 4000))
    assert err.path == ("moov", "trak[1]", "mdia", "minf", "stbl", "stsz")
    assert err.byte == stsz.offset and "remain in 'stbl'" in err.message
    assert str(err).startswith(f"f.mp4: bit {stsz.offset * 8} (byte {stsz.offset}, bit 0): moov -> trak[1] -> mdia")
    err = _error(_patch(data, stsz.offset, ">I", 4))
    assert "less than its 8-byte header" in err.message
    mdat = _box(f, "mdat")
    large = data[: mdat.offset] + struct.pack(">I4sQ", 1, b"mdat", 1 << 40) + data[mdat.offset + 8 :]
    assert "declares 1099511627776 bytes" in _error(large).message


def test_counts_are_checked_before_anything_is_allocated() -> None:
    data, _, _ = _sample_file(10)
    f = read_mp4(data)
    stbl = "trak[1] -> mdia -> minf -> stbl -> "
    stsz, stts, stsc, stco, stss = (_box(f, stbl + name) for name in ("stsz", "stts", "stsc", "stco", "stss"))
    # constant sample size: a count of 2^32-1 would be a list of 4 billion sizes
    err = _error(_patch(data, stsz.offset + 16, ">I", 0xFFFFFFFF))
    assert "more than the" in err.message and err.byte == stsz.offset + 12
    # a table of sizes: 2^32-1 entries cannot fit the box
    table = _patch(_patch(data, stsz.offset + 12, ">I", 0), stsz.offset + 16, ">I", 0xFFFFFFFF)
    assert "holds" in _error(table).message
    for box in (stts, stsc, stco, stss):
        err = _error(_patch(data, box.offset + 12, ">I", 0x7FFFFFFF))
        assert "declares 2147483647 entries" in err.message and err.path[-1] == box.type


def test_sample_tables_that_disagree() -> None:
    data, _, _ = _sample_file(105)
    f = read_mp4(data)
    stbl = "trak[1] -> mdia -> minf -> stbl -> "
    stts, stsc, stco, stss = (_box(f, stbl + name) for name in ("stts", "stsc", "stco", "stss"))
    first_count = struct.unpack_from(">I", data, stts.offset + 16)[0]
    err = _error(_patch(data, stts.offset + 16, ">I", first_count + 1))
    assert "stts describes 106 samples but stsz has 105" in err.message and err.hint == "the sample tables disagree"
    err = _error(_patch(data, stsc.offset + 20, ">I", 7))
    assert "stsc and stco place" in err.message
    ttsi_stsc = _box(f, "trak[0] -> mdia -> minf -> stbl -> stsc")  # one run: 3 chunks of 1 sentence
    err = _error(_patch(data, ttsi_stsc.offset + 16, ">I", 2))
    assert "place 2 samples in 3 chunks" in err.message  # the first run must start at chunk 1
    err = _error(_patch(data, stsc.offset + 16, ">I", 5))
    assert "first_chunk 5 must increase and be within 1..4" in err.message
    err = _error(_patch(data, stsc.offset + 20, ">I", 0))
    assert "samples_per_chunk is 0" in err.message
    err = _error(_patch(data, stsc.offset + 24, ">I", 2))
    assert "sample_description_index 2" in err.message
    err = _error(_patch(data, stco.offset + 16, ">I", len(data) - 4))
    assert "not inside an 'mdat'" in err.message and err.byte == stco.offset + 16
    err = _error(_patch(data, stco.offset + 16, ">I", 8))  # inside the file, but in ftyp
    assert "not inside an 'mdat'" in err.message
    err = _error(_patch(data, stss.offset + 16, ">I", 0))
    assert "stss entry 0 is sample 0" in err.message
    err = _error(_patch(data, stss.offset + 16, ">I", 106))
    assert "stss entry 0 is sample 106" in err.message
    err = _error(_patch(data, stss.offset + 20, ">I", 1))
    assert "stss entry 1 is sample 1: expected increasing" in err.message


def test_missing_boxes_and_tracks() -> None:
    data, _, _ = _sample_file(10)
    f = read_mp4(data)
    stsz = _box(f, "trak[0] -> mdia -> minf -> stbl -> stsz")
    err = _error(data[: stsz.offset + 4] + b"xxxx" + data[stsz.offset + 8 :])
    assert "'stbl' has no 'stsz' box" in err.message and err.path[-1] == "stbl"
    mvhd = _box(f, "mvhd")
    assert "'moov' has no 'mvhd'" in _error(data[: mvhd.offset + 4] + b"xxxx" + data[mvhd.offset + 8 :]).message
    only_ttsi = read_mp4(write_mp4([TrackSpec("ttsi", 1, TTSI_DSI, ttsi_units([10]))]), "t.mp4")
    with pytest.raises(InputError, match="no FBA track") as info:
        only_ttsi.track("fba")
    assert info.value.hint == "tracks found: track 1: TTSI" and info.value.source == "t.mp4"
    with pytest.raises(InputError, match="no FBA track"):
        read_mp4(write_mp4([TrackSpec("ttsi", 1, TTSI_DSI, ttsi_units([10]))]), require=("fba",))


def test_tracks_of_other_kinds_are_ignored_with_a_reason() -> None:
    data, _, _ = _sample_file(10)
    at = data.index(TTSI_DSI)
    aac = data[:at] + b"\x12\x10" + data[at + 2 :]  # audioObjectType 2 (AAC LC)
    f = read_mp4(aac)
    assert [t.kind for t in f.tracks] == ["fba"]
    assert f.ignored_tracks[0].track_id == 1 and "audioObjectType 2" in f.ignored_tracks[0].reason
    with pytest.raises(InputError) as info:
        f.track("ttsi")
    assert "audioObjectType 2" in (info.value.hint or "")


def test_two_tracks_of_one_kind() -> None:
    ttsi = ttsi_units([10])
    f = read_mp4(write_mp4([TrackSpec("ttsi", 1, TTSI_DSI, ttsi), TrackSpec("ttsi", 2, TTSI_DSI, ttsi)]))
    assert len(f.tracks) == 2
    with pytest.raises(UnsupportedError, match="2 TTSI tracks"):
        f.track("ttsi")


@settings(max_examples=examples(300), deadline=None)
@given(st.data())
def test_mangled_files_raise_only_input_errors(data: st.DataObject) -> None:
    original = _three_track_file(8)[0]
    mangled = bytearray(original)
    for _ in range(data.draw(st.integers(1, 6))):
        pos = data.draw(st.integers(0, len(mangled) - 1))
        mangled[pos] = data.draw(st.integers(0, 255))
    try:
        read_mp4(bytes(mangled))
    except Mpeg4faError as e:
        assert isinstance(e, InputError)


def test_reading_is_linear_in_the_number_of_samples() -> None:
    units = [AccessUnit("fba", k, k, 1, NTSC_FRAME, k % 30 == 0, b"\x00\x00\x01\xbb") for k in range(20000)]
    data = write_mp4([TrackSpec("fba", 1, FBA_DSI, units)])
    assert len(read_mp4(data).track("fba").access_units) == 20000
    assert Fraction(len(data), 20000) < 10  # ~4 bytes of sample table + 4 of payload per plane


def test_user_data_boxes_round_trip() -> None:
    from .support import fba_units, ttsi_units, two_tracks

    tracks = two_tracks(ttsi_units([400, 700, 300]), fba_units(20))
    data = write_mp4(tracks, user_data=[("m4fa", b'{"x": 1}'), ("abcd", b"")])
    f = read_mp4(data)
    assert f.user_data == (("m4fa", b'{"x": 1}'), ("abcd", b""))
    assert f.user_data_box("m4fa") == b'{"x": 1}' and f.user_data_box("zzzz") is None
    assert [t.access_units for t in f.tracks] == [t.access_units for t in read_mp4(write_mp4(tracks)).tracks]


# ---------------------------------------------------------------------------------------------------------
# The private timeline track


def test_timeline_track_round_trip_and_layout() -> None:
    data, ttsi, fba, timeline = _three_track_file()
    f = read_mp4(data, "f.mp4", require=("ttsi", "fba", "timeline"))
    t = f.track("timeline")
    assert list(t.access_units) == timeline  # on its own 1 ms clock, payloads byte for byte
    assert [au.rescale(MS) for au in f.track("ttsi").access_units] == ttsi
    assert [au.rescale(NTSC_FRAME) for au in f.track("fba").access_units] == fba
    assert (t.track_id, t.timescale, t.duration, t.sample_entry, t.handler_type, t.handler_name) == (
        3,
        1000,
        3500,
        "mp4s",
        "gesm",
        "mpeg4fa timeline",
    )
    assert t.decoder_specific_info == b"m4ft\x01"
    es = t.es_descriptor
    assert (es.es_id, es.sl_config.predefined) == (0, 2)
    assert (es.decoder_config.object_type_indication, es.decoder_config.stream_type) == (0xC0, 0x20)
    trak = "moov -> trak[2] -> mdia -> minf"
    paths = {b.path for b in f.boxes}
    assert {f"{trak} -> nmhd", f"{trak} -> stbl -> stsd -> mp4s -> esds"} <= paths
    assert not {f"{trak} -> vmhd", f"{trak} -> smhd", f"{trak} -> stbl -> stss"} & paths  # every sentence a RAP
    hdlr = _box(f, "trak[2] -> mdia -> hdlr")
    assert data[hdlr.offset + 16 : hdlr.offset + 20] == b"gesm"  # after size, type, version+flags, pre_defined
    nmhd = _box(f, "trak[2] -> mdia -> minf -> nmhd")
    assert data[nmhd.offset : nmhd.offset + nmhd.size] == b"\x00\x00\x00\x0cnmhd\x00\x00\x00\x00"
    mp4s = _box(f, "trak[2] -> mdia -> minf -> stbl -> stsd -> mp4s")
    assert data[mp4s.offset + 8 : mp4s.offset + 16] == bytes(6) + b"\x00\x01"  # reserved, data_reference_index
    esds = _box(f, "mp4s -> esds")
    # DecoderConfigDescriptor: OTI 0xC0, then streamType 0x20 << 2 | upStream 0 | reserved 1 = 0x81;
    # DecoderSpecificInfo: tag 5, 5 bytes, the DSI.
    body = data[esds.offset : esds.offset + esds.size]
    assert b"\xc0\x81" in body and b"\x05\x05m4ft\x01" in body
    # In mdat at 0 s: FBA plane 0, then the timeline of sentence 0, then sentence 0 (interleave's order).
    at = [data.index(au.payload) for au in (fba[0], timeline[0], ttsi[0])]
    assert at == sorted(at) and at[1] == at[0] + len(fba[0].payload) and at[2] == at[1] + len(timeline[0].payload)
    assert f.access_units()[:3] == [f.track("fba").access_units[0], timeline[0], f.track("ttsi").access_units[0]]


def test_timeline_track_changes_neither_iods_nor_profiles() -> None:
    ttsi, fba, timeline = ttsi_units([1200, 800, 1500]), fba_units(105), timeline_units([1200, 800, 1500])
    two = read_mp4(write_mp4(two_tracks(ttsi, fba)))
    data = write_mp4(three_tracks(ttsi, fba, timeline))
    three = read_mp4(data)
    assert three.iod is not None and three.iod.es_id_incs == (1, 2)  # not track 3: no terminal decodes it
    assert (three.iod.audio_profile_level, three.iod.visual_profile_level) == (0xFE, 0x61)
    assert three.iod == two.iod
    iods = _box(three, "moov -> iods")
    assert data[iods.offset : iods.offset + iods.size] == bytes.fromhex(
        "00000021 696f6473 00000000"  # size 33, 'iods', FullBox v0
        "10 13 004f ff ff fe 61 ff"  # MP4_IOD: ID 1, URL 0, inline 0, 1111; OD, scene, audio, visual, graphics
        "0e 04 00000001 0e 04 00000002"  # ES_ID_Inc for tracks 1 and 2
    )


def test_timeline_only_file() -> None:
    timeline = timeline_units([400, 600])
    f = read_mp4(write_mp4([TrackSpec("timeline", 7, TIMELINE_DSI, timeline)]))
    assert [t.kind for t in f.tracks] == ["timeline"] and list(f.track("timeline").access_units) == timeline
    assert f.iod is not None and f.iod.es_id_incs == () and f.access_units() == timeline


def test_foreign_user_private_tracks_are_ignored_with_a_reason() -> None:
    data, _, _, _ = _three_track_file(10)
    at = data.index(b"m4ft\x01")
    other = data[:at] + b"abcd" + data[at + 4 :]  # another user-private stream: same OTI and streamType
    f = read_mp4(other, "f.mp4")
    assert [t.kind for t in f.tracks] == ["ttsi", "fba"]
    ignored = f.ignored_tracks[0]
    assert (ignored.track_id, ignored.handler_type, ignored.sample_entry) == (3, "gesm", "mp4s")
    assert "user-private" in ignored.reason and "m4ft" in ignored.reason and "abcd" in ignored.reason
    with pytest.raises(InputError, match="no timeline track") as info:
        f.track("timeline")
    assert "track 3: a user-private stream" in (info.value.hint or "")
    esds = _box(read_mp4(data), "mp4s -> esds")
    oti = data.index(b"\xc0\x81", esds.offset)
    for patched, reason in (
        (_patch(data, oti, ">B", 0xC1), "objectTypeIndication 0xc1, streamType 0x20"),
        (_patch(data, oti + 1, ">B", 0x85), "objectTypeIndication 0xc0, streamType 0x21"),
    ):
        g = read_mp4(patched)
        assert [t.kind for t in g.tracks] == ["ttsi", "fba"] and g.ignored_tracks[0].reason == reason


def test_writer_refuses_bad_timeline_tracks() -> None:
    timeline = timeline_units([100, 100])
    with pytest.raises(UsageError, match="does not describe timeline: .*user-private"):
        write_mp4([TrackSpec("timeline", 1, b"m4fx\x01", timeline)])
    with pytest.raises(UsageError, match="belongs to stream 'ttsi'"):
        write_mp4([TrackSpec("timeline", 1, TIMELINE_DSI, ttsi_units([100]))])
    with pytest.raises(UsageError, match="belongs to stream 'timeline'"):
        write_mp4([TrackSpec("ttsi", 1, TTSI_DSI, timeline)])
    two = read_mp4(
        write_mp4([TrackSpec("timeline", 1, TIMELINE_DSI, timeline), TrackSpec("timeline", 2, TIMELINE_DSI, timeline)])
    )
    with pytest.raises(UnsupportedError, match="2 timeline tracks"):
        two.track("timeline")
