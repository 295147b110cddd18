"""Hostile containers: inputs made to cost the MP4 and FlexMux readers (and the VTTS decoder behind them)
time, memory or stack.  Each case is built here, small, and must end in a located InputError (or decode),
with a cost bounded by a documented cap: the tests count what the reader did, never how long it took.

CLI cases run ``mpeg4fa`` in a process of its own, as a user runs it: a subprocess, or for the many bad
files one child forked per command line from one runner (``forked_cli``).
"""

from __future__ import annotations

import struct
import subprocess
import tracemalloc
from collections.abc import Callable
from dataclasses import replace
from functools import cache
from pathlib import Path

import construct as cs
import pytest

from mpeg4fa.codecs.fba import EncoderOptions, decode
from mpeg4fa.codecs.fba import inspect as fba_inspect
from mpeg4fa.errors import InputError
from mpeg4fa.script import parse_script
from mpeg4fa.systems import read_mp4
from mpeg4fa.systems.descriptors import TAG_DECODER_CONFIG, TAG_ES, descriptor_bytes
from mpeg4fa.systems.flexmux.model import (
    CONTROL,
    CONTROL_INDEX,
    CONTROL_SL,
    MAGIC,
    MAX_USER_DATA_BYTES,
    MSG_END,
    MSG_HEADER,
    MSG_STREAM,
    MSG_USER_DATA,
    VERSION,
    FlexMuxStream,
)
from mpeg4fa.systems.flexmux.sl import packets
from mpeg4fa.systems.mp4.reader import MAX_BOX_DEPTH, MAX_BOXES
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.table.io import read_table, table_to_bytes
from mpeg4fa.timing.timeline import timeline_to_json
from mpeg4fa.vtts.decoder import demux, vtts_path
from mpeg4fa.vtts.encoder import Encoded, VttsOptions, encode_script, flexmux_bytes, mp4_bytes
from tests.cli_run import run_mpeg4fa_text

from .forked_cli import run_many
from .readers import fba_seeds, flexmux_seeds, mp4_seeds, small_script, small_table, small_timeline, ttsi_seeds

ROOT = Path(__file__).resolve().parents[2]

CONTAINERS = frozenset({b"moov", b"trak", b"mdia", b"minf", b"dinf", b"stbl", b"edts", b"udta"})
PREFIXED = {b"stsd": 8, b"mp4a": 28, b"mp4v": 78, b"mp4s": 8}  # fixed fields before their child boxes


def box(kind: bytes, body: bytes = b"") -> bytes:
    return struct.pack(">I4s", 8 + len(body), kind) + body


FTYP = box(b"ftyp", b"isom" + bytes(4) + b"isom")


def nested(depth: int, kind: bytes = b"moov", leaf: bytes = b"free") -> bytes:
    """``depth`` boxes, each inside the one before: ``depth - 1`` of ``kind`` around a ``leaf``."""
    data = box(leaf)
    for _ in range(depth - 1):
        data = box(kind, data)
    return data


# -- a box tree of a real file, to edit and write back (the test's own walk: real files are shallow) ------
Tree = list[tuple[bytes, "bytes | tuple[bytes, Tree]"]]  # (type, payload) or (type, (fixed fields, children))


def parse_tree(data: bytes, start: int = 0, end: int | None = None) -> Tree:
    out: Tree = []
    pos, end = start, len(data) if end is None else end
    while pos < end:
        size, kind = struct.unpack_from(">I4s", data, pos)
        body = data[pos + 8 : pos + size]
        if kind in CONTAINERS or kind in PREFIXED:
            fixed = PREFIXED.get(kind, 0)
            out.append((kind, (body[:fixed], parse_tree(body, fixed))))
        else:
            out.append((kind, body))
        pos += size
    return out


def write_tree(tree: Tree) -> bytes:
    return b"".join(
        box(kind, content if isinstance(content, bytes) else content[0] + write_tree(content[1]))
        for kind, content in tree
    )


def edit(tree: Tree, kind: bytes, change: Callable[[bytes], bytes], nth: int | None = 0) -> Tree:
    """``tree`` with the body of the ``nth`` ``kind`` box in file order (None: of every one; the body is its
    fixed fields and children, as bytes) replaced by ``change(body)``."""
    seen = [0]

    def walk(tree: Tree) -> Tree:
        out: Tree = []
        for k, c in tree:
            index = seen[0]
            seen[0] += k == kind
            if k == kind and (nth is None or index == nth):
                out.append((k, change(c if isinstance(c, bytes) else c[0] + write_tree(c[1]))))
            else:
                out.append((k, c if isinstance(c, bytes) else (c[0], walk(c[1]))))
        return out

    return walk(tree)


def rebuilt(data: bytes, kind: bytes, change: Callable[[bytes], bytes]) -> bytes:
    """The MP4 ``data`` (ftyp, moov, mdat) with ``kind``'s body changed inside moov, and the chunk offsets
    moved by what moov grew, so that the samples are still found."""
    tree = edit(parse_tree(data), kind, change)
    grown = len(write_tree(tree)) - len(data)

    def move(payload: bytes) -> bytes:
        count = struct.unpack_from(">I", payload, 4)[0]
        offsets = struct.unpack_from(f">{count}I", payload, 8)
        return payload[:4] + struct.pack(f">I{count}I", count, *(o + grown for o in offsets))

    return write_tree(edit(tree, b"stco", move, None))


def run_cli(*args: str | Path) -> subprocess.CompletedProcess[str]:
    """``mpeg4fa ARGS`` in a process of its own (forked: tests/cli_run.py)."""
    return run_mpeg4fa_text(*args, cwd=ROOT, timeout=120)


def assert_input_error(run: subprocess.CompletedProcess[str], *needles: str) -> None:
    """Exit 1 with one ``mpeg4fa:`` report (and its indented continuation lines), no traceback."""
    assert run.returncode == 1, (run.returncode, run.stderr)
    assert "Traceback" not in run.stderr and "Error:" not in run.stderr.split("mpeg4fa:")[0], run.stderr
    lines = run.stderr.splitlines()
    reports = [line for line in lines if line.startswith("mpeg4fa: ")]
    assert reports and all(line.startswith(("mpeg4fa: ", "    ")) for line in lines), run.stderr
    for needle in needles:
        assert needle in run.stderr, (needle, run.stderr)


# -- 1. nesting: no recursion, a depth cap -------------------------------------------------------------------
def test_990_nested_boxes_are_refused_at_the_depth_cap() -> None:
    data = FTYP + nested(990)  # about 8 KB: the recursive walk ran out of stack on it
    with pytest.raises(InputError) as caught:
        read_mp4(data, "deep.mp4")
    e = caught.value
    assert e.source == "deep.mp4"
    assert len(e.path) == MAX_BOX_DEPTH + 1 and e.path[-1] == "moov"  # the first box past the cap
    assert e.byte == len(FTYP) + 8 * MAX_BOX_DEPTH  # its header's offset
    assert f"{MAX_BOX_DEPTH} (MAX_BOX_DEPTH)" in e.message


def test_nesting_up_to_the_cap_is_walked() -> None:
    with pytest.raises(InputError) as caught:
        read_mp4(FTYP + nested(MAX_BOX_DEPTH))
    assert "MAX_BOX_DEPTH" not in caught.value.message  # the walk went through; moov lacks its mvhd
    assert "no 'mvhd' box" in caught.value.message


def test_deep_nesting_inside_a_sample_entry_is_refused() -> None:
    seed = mp4_seeds()[0]
    with pytest.raises(InputError) as caught:  # a sample entry's children are walked too
        read_mp4(rebuilt(seed, b"mp4a", lambda body: body + nested(990)), "entry.mp4")
    e = caught.value
    assert e.source == "entry.mp4" and "MAX_BOX_DEPTH" in e.message
    assert e.path[:7] == ("moov", "trak[0]", "mdia", "minf", "stbl", "stsd", "mp4a")
    assert len(e.path) == MAX_BOX_DEPTH + 1


def test_deep_nesting_inside_udta_is_another_writers_data() -> None:
    seed = mp4_seeds()[0]
    f = read_mp4(rebuilt(seed, b"udta", lambda body: body + nested(990)))  # a malformed udta is ignored
    assert {t.kind for t in f.tracks} == {"ttsi", "fba", "timeline"}
    assert f.user_data == ()


def test_the_rebuild_keeps_a_file_as_it_was() -> None:
    seed = mp4_seeds()[0]
    assert rebuilt(seed, b"esds", lambda body: body) == seed
    bigger = rebuilt(seed, b"udta", lambda body: body + box(b"free", bytes(100)))
    assert read_mp4(bigger).access_units() == read_mp4(seed).access_units()


# -- descriptors nest too: unknown ones are skipped, never descended into ------------------------------------
def chain(tag: int, depth: int) -> bytes:
    """``depth`` descriptors of ``tag``, each the body of the one before."""
    data = b""
    for _ in range(depth):
        data = descriptor_bytes(tag, data)
    return data


def body_of(descriptor: bytes) -> bytes:
    """The body of a whole descriptor (tag, expandable size, body)."""
    at = 1
    while descriptor[at] & 0x80:
        at += 1
    return descriptor[at + 1 :]


@pytest.mark.parametrize("tag", [TAG_ES, TAG_DECODER_CONFIG, 0x05, 0x42])
def test_nested_descriptors_after_the_known_ones_are_skipped(tag: int) -> None:
    seed = mp4_seeds()[0]
    f = read_mp4(seed)
    es = f.tracks[0].es_descriptor.to_bytes()
    hostile = descriptor_bytes(TAG_ES, body_of(es) + chain(tag, 1000))  # about 4 KB of nesting
    g = read_mp4(rebuilt(seed, b"esds", lambda body: body[:4] + hostile))
    assert g.tracks[0].es_descriptor == f.tracks[0].es_descriptor
    assert g.access_units() == f.access_units()


def test_nested_descriptors_in_place_of_the_decoder_config_are_refused() -> None:
    seed = mp4_seeds()[0]
    es = read_mp4(seed).tracks[0].es_descriptor.to_bytes()
    hostile = descriptor_bytes(TAG_ES, body_of(es)[:3] + chain(TAG_ES, 1000))  # ES_ID and flags, then nesting
    with pytest.raises(InputError) as caught:
        read_mp4(rebuilt(seed, b"esds", lambda body: body[:4] + hostile), "nest.mp4")
    e = caught.value
    assert e.source == "nest.mp4" and e.bit is not None
    assert "has no DecoderConfigDescriptor" in e.message and "esds" in e.path


@pytest.mark.parametrize("command", ["inspect", "decode"])
def test_cli_deep_nesting(tmp_path: Path, command: str) -> None:
    path = tmp_path / "deep.mp4"
    path.write_bytes(FTYP + nested(990))
    out = ["-o", tmp_path / "out.fap"] if command == "decode" else []
    run = run_cli(command, path, *out)
    assert_input_error(
        run, str(path), f"more than the {MAX_BOX_DEPTH} (MAX_BOX_DEPTH)", f"byte {len(FTYP) + 8 * MAX_BOX_DEPTH}"
    )
    assert not (tmp_path / "out.fap").exists()


# -- 2. the cost of a box is small and their number is capped ------------------------------------------------
def parse_calls(monkeypatch: pytest.MonkeyPatch, data: bytes) -> int:
    """How many construct parses ``read_mp4(data)`` makes (``parse`` goes through ``parse_stream``)."""
    calls = [0]
    original = cs.Construct.parse_stream

    def counting(self: cs.Construct, stream: object, **context: object) -> object:
        calls[0] += 1
        return original(self, stream, **context)

    with monkeypatch.context() as m:
        m.setattr(cs.Construct, "parse_stream", counting)
        read_mp4(data)
    return calls[0]


def test_box_headers_are_not_parsed_with_construct(monkeypatch: pytest.MonkeyPatch) -> None:
    seed = mp4_seeds()[0]
    many = seed + box(b"free") * 5000  # 5000 more boxes that nothing reads
    assert parse_calls(monkeypatch, many) == parse_calls(monkeypatch, seed) > 0
    assert len(read_mp4(many).boxes) == len(read_mp4(seed).boxes) + 5000


def test_the_box_count_is_capped() -> None:
    assert read_mp4_error(FTYP + box(b"free") * (MAX_BOXES - 1)).message == "no 'moov' box"  # MAX_BOXES: read
    e = read_mp4_error(FTYP + box(b"free") * MAX_BOXES, "many.mp4")
    assert f"more than {MAX_BOXES} (MAX_BOXES) boxes" in e.message and e.source == "many.mp4"
    assert e.byte == len(FTYP) + 8 * (MAX_BOXES - 1)  # the first box past the cap


def read_mp4_error(data: bytes, source: str | None = None) -> InputError:
    with pytest.raises(InputError) as caught:
        read_mp4(data, source)
    return caught.value


def test_the_box_cap_holds_inside_udta() -> None:
    """A malformed udta is ignored as another writer's, but the box cap is not waived there."""
    seed = mp4_seeds()[0]
    e = read_mp4_error(rebuilt(seed, b"udta", lambda body: body + box(b"free") * MAX_BOXES))
    assert "MAX_BOXES" in e.message and e.path[:2] == ("moov", "udta")


@pytest.mark.parametrize("command", ["inspect", "decode"])
def test_cli_many_boxes(tmp_path: Path, command: str) -> None:
    path = tmp_path / "empty boxes.mp4"
    path.write_bytes(FTYP + box(b"free") * 200_000)  # 1.6 MB: 16 s before the box walk used struct
    out = ["-o", tmp_path / "out.fap"] if command == "decode" else []
    run = run_cli(command, path, *out)
    assert_input_error(run, str(path), f"more than {MAX_BOXES} (MAX_BOXES) boxes")
    assert not (tmp_path / "out.fap").exists()


# -- FlexMux: empty packets keep nothing, user data is capped, nested descriptors are skipped ---------------
def control(message: bytes) -> bytes:
    return packets(CONTROL_INDEX, CONTROL_SL, message, None, 0)


def flexmux_head(stream_count: int = 1) -> bytes:
    return control(
        CONTROL.build({"type": MSG_HEADER, "body": {"magic": MAGIC, "version": VERSION, "stream_count": stream_count}})
    )


def read_peak(data: bytes) -> tuple[int, InputError | None]:
    """tracemalloc's peak while ``read_flexmux(data)`` runs (the input itself not counted), and its error."""
    from mpeg4fa.systems import read_flexmux

    error = None
    tracemalloc.start()
    try:
        read_flexmux(data, "<hostile>")
    except InputError as e:
        error = e
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return peak, error


def test_empty_continuation_packets_keep_no_memory() -> None:
    """A unit opened and continued by packets that carry no byte: the memory stays flat however many come
    (a pipe can bring them for ever; each used to add a list entry)."""
    opened = bytes([CONTROL_INDEX, 1, 0x80])  # SL header: start, not end; no payload
    empty = bytes([CONTROL_INDEX, 1, 0x00])  # continuation, not end; no payload
    peaks = []
    for count in (2_000, 12_000):  # a list entry a packet: 10 000 more are 80 KiB, five times the bound
        peak, error = read_peak(flexmux_head() + opened + empty * count)
        assert error is not None and "cut off inside an access unit on index 0" in error.message
        peaks.append(peak)
    assert peaks[1] - peaks[0] < 16 << 10  # 10 000 more packets: < 16 KiB more (was 8 bytes a packet)


def user_data(size: int) -> bytes:
    return control(CONTROL.build({"type": MSG_USER_DATA, "body": {"key": b"junk", "payload": bytes(size)}}))


def test_user_data_is_capped() -> None:
    per = 1000  # bytes of payload a message; 5 more of type and key
    under = MAX_USER_DATA_BYTES // (per + 5)  # messages that fit the cap
    _, error = read_peak(flexmux_head() + user_data(per) * under)  # then cut: no stream message follows
    assert error is not None and "MAX_USER_DATA_BYTES" not in error.message
    _, error = read_peak(flexmux_head() + user_data(per) * (under + 1))
    assert error is not None and f"{MAX_USER_DATA_BYTES} bytes (MAX_USER_DATA_BYTES)" in error.message
    assert error.source == "<hostile>" and error.bit is not None


def fba_stream_message(es: bytes, index: int = 1) -> bytes:
    return control(CONTROL.build({"type": MSG_STREAM, "body": {"index": index, "es_descriptor": es}}))


def test_nested_descriptors_in_a_flexmux_stream_message() -> None:
    from mpeg4fa.systems import read_flexmux

    header, _ = read_flexmux(flexmux_seeds()[0])
    fba = header.stream("fba")
    es = fba.es_descriptor().to_bytes()
    end = control(CONTROL.build({"type": MSG_END, "body": {}}))
    skipped = descriptor_bytes(TAG_ES, body_of(es) + chain(TAG_ES, 1000))
    got, units = read_flexmux(flexmux_head() + fba_stream_message(skipped) + end)
    assert got.streams == (FlexMuxStream(fba.kind, 1, fba.timescale, fba.decoder_specific_info, fba.default_duration),)
    assert units == []
    refused = descriptor_bytes(TAG_ES, body_of(es)[:3] + chain(TAG_DECODER_CONFIG, 1000))
    _, error = read_peak(flexmux_head() + fba_stream_message(refused) + end)
    assert error is not None and error.source == "<hostile>" and error.path[0] == "flexmux"
    assert error.bit is not None


# -- 3. the VTTS path on a FAP stream that resynchronised ----------------------------------------------------
@cache
def vtts_encoded() -> Encoded:
    """The seed script with an I plane every 4 frames and no skipped frames (14 frames, planes 0..13)."""
    script = small_script()
    options = VttsOptions(fba=EncoderOptions(intra_period=4, skip_frames=False))
    return encode_script(script, options, timeline=small_timeline(script))


def container(kind: str) -> bytes:
    return mp4_bytes(vtts_encoded()) if kind == "mp4" else flexmux_bytes(vtts_encoded())


def damaged(kind: str, planes: list[int]) -> bytes:
    """The container with the first marker bit of each of ``planes`` cleared (the plane cannot be decoded)."""
    data = container(kind)
    demuxed = demux(data)
    stream = demuxed.fba_stream
    assert stream is not None
    elements = fba_inspect(stream).elements
    out = bytearray(data)
    for plane in planes:
        bit = next(e.bit for e in elements if e.name == "marker_bit" and f"fba_object_plane[{plane}]" in e.path)
        at = bit // 8 - len(demuxed.fba_config or b"")  # in the access units' bytes
        for unit in demuxed.fba_units:
            if at < len(unit.payload):
                break
            at -= len(unit.payload)
        out[data.index(unit.payload) + at] &= ~(0x80 >> (bit % 8))
    return bytes(out)


def intra_planes() -> list[int]:
    """The I planes of :func:`vtts_encoded` (one a frame, no skips: plane k is frame k): every 4th, and where
    the mask grows (each FAP enters at its first bookmark)."""
    stream = demux(container("mp4")).fba_stream
    assert stream is not None
    intra = decode(stream).params.intra
    return [k for k, is_intra in enumerate(intra) if is_intra]


def ttsi_only(data: bytes) -> FapTable:
    """The VTTS table of the container without its FAP stream: the converter's own."""
    demuxed = demux(data)
    return vtts_path(replace(demuxed, fba_config=None, fba_units=()), speech=False).table


@pytest.mark.parametrize("kind", ["mp4", "flexmux"])
def test_vtts_resync_every_plane_lost(kind: str) -> None:
    every = intra_planes()  # every I plane: the P planes after each lean on it
    data = damaged(kind, every)
    with pytest.raises(InputError):
        vtts_path(demux(data), speech=False)  # without resync the damage is an error
    result = vtts_path(demux(data), resync=True, speech=False)
    assert any("lost every plane" in note for note in result.notes), result.notes
    assert result.table == result.raw == ttsi_only(data)


@pytest.mark.parametrize("kind", ["mp4", "flexmux"])
def test_vtts_resync_first_i_plane_lost(kind: str) -> None:
    result = vtts_path(demux(damaged(kind, [0])), resync=True, speech=False)
    assert any("lost its first I plane" in note for note in result.notes), result.notes
    assert result.table == result.raw
    assert result.table.num_frames == 14 and result.table.fps == 25  # the surviving planes' grid


@pytest.mark.parametrize("kind", ["mp4", "flexmux"])
def test_vtts_resync_middle_loss_keeps_the_surviving_pattern(kind: str) -> None:
    clean = vtts_path(demux(container(kind)), speech=False).table
    first, second, third = intra_planes()[:3]
    assert first == 0 and third - second >= 2
    result = vtts_path(demux(damaged(kind, [second])), resync=True, speech=False)
    assert any("coded with the plane pattern that survived" in note for note in result.notes), result.notes
    table = result.table
    assert table[:second] == clean[:second] and table[third:] == clean[third:]  # from the next I plane: exact
    assert (table.values[second:third] == clean.values[second - 1]).all()  # the lost frames hold, as on the FAP path


@pytest.mark.parametrize("kind", ["mp4", "flexmux"])
def test_vtts_resync_any_damaged_fap_byte(kind: str) -> None:
    """Every byte of the FAP access units flipped in turn: the VTTS path with resync decodes or reports."""
    data = container(kind)
    demuxed = demux(data)
    outcomes = {"ok": 0, "refused": 0}
    for unit in demuxed.fba_units:
        start = data.index(unit.payload)
        for at in range(start, start + len(unit.payload)):
            hostile = bytearray(data)
            hostile[at] ^= 0xFF
            try:
                vtts_path(demux(bytes(hostile), "hostile"), resync=True, speech=False)
                outcomes["ok"] += 1
            except InputError as e:
                assert e.source is not None and e.source.startswith("hostile"), e
                outcomes["refused"] += 1
    assert outcomes["ok"] and outcomes["refused"]


@pytest.mark.parametrize("kind", ["mp4", "flexmux"])
def test_cli_vtts_resync_every_plane_lost(tmp_path: Path, kind: str) -> None:
    data = damaged(kind, intra_planes())
    path = tmp_path / f"lost.{'mp4' if kind == 'mp4' else 'm4fx'}"
    path.write_bytes(data)
    out = tmp_path / "out.fap"
    assert_input_error(run_cli("decode", path, "--path", "vtts", "-o", out), str(path), "marker_bit")
    run = run_cli("decode", path, "--path", "vtts", "--resync", "--no-speech", "-o", out)
    assert run.returncode == 0, run.stderr
    assert "Traceback" not in run.stderr and "lost every plane" in run.stderr
    assert read_table(out).table == ttsi_only(data)


# -- 5. bad data is exit 1 and names its file, in every command ----------------------------------------------
@cache
def long_ttsi_only() -> bytes:
    """A TTSI-only MP4 whose VTTS parameters ask for 1000 fps over 36 min of prosody: 2,165,760 frames, past
    every frame cap, found by the converter (which is not told the file's name).  Made once per process (a
    second and a half; a test and the command lines' files read it)."""
    script = parse_script("<PAUSE 60000>Hello world. " * 36, "<long>")
    data = mp4_bytes(encode_script(script, VttsOptions(), timeline=small_timeline(script)), fap_stream=False)
    return rebuilt(data, b"m4fa", lambda body: body.replace(b'"fps":"25"', b'"fps":"1000"'))


def test_errors_below_the_decoder_name_the_input() -> None:
    with pytest.raises(InputError) as caught:
        vtts_path(demux(long_ttsi_only(), "long.mp4"), speech=False)
    e = caught.value
    assert e.source is not None and e.source.startswith("long.mp4") and "frames; the limit is" in e.message


BAD_CONTAINERS: dict[str, Callable[[], bytes]] = {
    "cut.mp4": lambda: mp4_seeds()[0][:700],
    "no moov.mp4": lambda: FTYP + box(b"free"),
    "deep.mp4": lambda: FTYP + nested(990),
    "bad params.mp4": lambda: rebuilt(mp4_seeds()[0], b"m4fa", lambda body: b"{{" + body[2:]),
    "cut.m4fx": lambda: flexmux_seeds()[0][:100],
    "cut.fba": lambda: fba_seeds()[0][:20],
    "lost.mp4": lambda: damaged("mp4", [0]),  # a FAP stream that does not decode (without --resync)
}


@pytest.fixture(scope="module")
def bad_files(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("bad files")
    for name, make in BAD_CONTAINERS.items():
        (folder / name).write_bytes(make())
    (folder / "ttsi only.mp4").write_bytes(mp4_bytes(vtts_encoded(), fap_stream=False))
    (folder / "raw.ttsi").write_bytes(ttsi_seeds()[0])
    (folder / "raw.fba").write_bytes(fba_seeds()[0])
    (folder / "long.mp4").write_bytes(long_ttsi_only())
    (folder / "bad.fap").write_text("2.1 fap\nbad header\n")
    (folder / "bad.csv").write_text("frame,fap3\nx,y\n")
    (folder / "no frames.fap").write_bytes(table_to_bytes(FapTable.empty(25, 0), "fap"))
    (folder / "small.fap").write_bytes(table_to_bytes(small_table(), "fap"))
    (folder / "bad script.txt").write_text("Hello <FAP 999 1 2> world\n")
    (folder / "timing.json").write_text(timeline_to_json(small_timeline()))
    return folder


CONTAINER_COMMANDS: list[tuple[str, ...]] = [  # OUT as @OUT.ext, another input of the folder as @name
    ("decode", "-o", "@OUT.fap"),
    ("inspect",),
    ("conform", "--no-speech"),
    ("render", "-o", "@OUT.png"),
]


CASES: list[tuple[str, tuple[str, ...], str]] = [
    *((name, cmd, "") for name in BAD_CONTAINERS for cmd in CONTAINER_COMMANDS),
    ("ttsi only.mp4", ("decode", "--path", "fap", "-o", "@OUT.fap"), "has no FAP stream"),
    ("ttsi only.mp4", ("render", "--path", "fap", "-o", "@OUT.png"), "has no FAP stream"),
    ("raw.ttsi", ("decode", "--path", "fap", "-o", "@OUT.fap"), "a raw TTSI stream has no FAP stream"),
    ("raw.ttsi", ("render", "-o", "@OUT.png"), "a raw TTSI stream"),
    ("raw.fba", ("decode", "--path", "vtts", "-o", "@OUT.fap"), "a raw FAP stream has no TTSI stream"),
    ("raw.fba", ("render", "--path", "vtts", "-o", "@OUT.png"), "a raw FAP stream has no TTSI stream"),
    ("long.mp4", ("decode", "--path", "vtts", "--no-speech", "-o", "@OUT.fap"), "frames; the limit is"),
    ("bad.fap", ("plot", "-o", "@OUT.png"), "1:1"),
    ("bad.csv", ("plot", "-o", "@OUT.png"), "1:7"),
    ("bad.fap", ("render", "-o", "@OUT.png"), "1:1"),
    ("no frames.fap", ("plot", "-o", "@OUT.png"), "no FAP to plot"),
    ("no frames.fap", ("render", "-o", "@OUT.png"), "no frames to draw"),
    ("no frames.fap", ("render", "-o", "@OUT.gif"), "no frames to draw"),
    ("small.fap", ("plot", "--fap", "50", "-o", "@OUT.png"), "FAP 50"),
    ("small.fap", ("render", "--frame", "12", "-o", "@OUT.png"), "--frame 12 is past the table's last frame, 11"),
    ("bad script.txt", ("plot", "--timing", "@timing.json", "-o", "@OUT.png"), "1:12"),
    ("bad script.txt", ("render", "--timing", "@timing.json", "-o", "@OUT.png"), "1:12"),
]


@pytest.fixture(scope="module")
def bad_data_runs(
    bad_files: Path, tmp_path_factory: pytest.TempPathFactory
) -> dict[tuple[str, tuple[str, ...], str], tuple[Path, subprocess.CompletedProcess[str]]]:
    """Each case's output folder and run: one process per command line, forked from one runner
    (``forked_cli``), so that 45 of them do not each pay the interpreter's and numpy's start-up."""
    argvs, folders = [], []
    for name, command, _ in CASES:
        out = tmp_path_factory.mktemp("bad data out")
        args = [
            str(out / a[1:]) if a.startswith("@OUT") else str(bad_files / a[1:]) if a[:1] == "@" else a for a in command
        ]
        argvs.append([args[0], str(bad_files / name), *args[1:]])
        folders.append(out)
    rows = run_many(argvs, tmp_path_factory.mktemp("bad data runner"))
    return {
        case: (out, subprocess.CompletedProcess(argv, int(str(row["exit"])), "", str(row["stderr"])))
        for case, argv, out, row in zip(CASES, argvs, folders, rows)
    }


@pytest.mark.xdist_group("cli_bad_data")  # the runner runs once, in one worker
@pytest.mark.parametrize(("name", "command", "needle"), CASES, ids=[f"{c[1][0]}-{c[0]}" for c in CASES])
def test_cli_bad_data_is_exit_1_with_the_file_name(
    bad_data_runs: dict[tuple[str, tuple[str, ...], str], tuple[Path, subprocess.CompletedProcess[str]]],
    bad_files: Path,
    name: str,
    command: tuple[str, ...],
    needle: str,
) -> None:
    out, run = bad_data_runs[(name, command, needle)]
    assert_input_error(run, f"mpeg4fa: {bad_files / name}", needle)
    assert not any(out.iterdir())  # no output, not even a partial one


def test_cli_conform_unmatched_pattern_names_the_suite(tmp_path: Path) -> None:
    suite = ROOT / "conformance" / "suites" / "mpeg4fa-fap.json"
    assert_input_error(run_cli("conform", "--suite", suite, "-k", "no such vector"), str(suite), "matches -k")
