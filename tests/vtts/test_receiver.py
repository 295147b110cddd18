"""The VTTS receiver (issue 19): a FlexMux stream decoded along the VTTS path as it arrives.

Streamed output must equal the batch decode (``vtts_path`` of the whole stream) bit for bit, frames and
speech, in both timing modes; frames must come out before the input ends; a stream ten times longer must
not need more memory; bad streams fail as the batch decoder fails.
"""

from __future__ import annotations

import io
import itertools
import threading
import tracemalloc
from pathlib import Path

import pytest

from mpeg4fa.converter import ConverterOptions
from mpeg4fa.errors import InputError, Mpeg4faError
from mpeg4fa.script import parse_script
from mpeg4fa.speech import synthesize
from mpeg4fa.systems import interleave, read_flexmux
from mpeg4fa.systems.flexmux.model import FlexMuxStream
from mpeg4fa.systems.flexmux.writer import write_flexmux
from mpeg4fa.systems.mp4 import read_mp4
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.vtts.decoder import demux, vtts_path
from mpeg4fa.vtts.encoder import VttsOptions, encode_script, flexmux_bytes
from mpeg4fa.vtts.params import USER_DATA_KEY
from mpeg4fa.vtts.receiver import Audio, Frames, VttsReceiver, receive
from mpeg4fa.vtts.streaming import AudioSink
from tests.cli_run import run_mpeg4fa
from tests.vtts.live import popen_mpeg4fa

ROOT = Path(__file__).resolve().parents[2]
VECTORS = ROOT / "conformance" / "vectors"


def _flexmux_of(path: Path) -> bytes:
    """The vector as a FlexMux stream (MP4 vectors remuxed: the same access units and m4fa parameters)."""
    data = path.read_bytes()
    if path.suffix == ".m4fx":
        return data
    f = read_mp4(data, str(path))
    streams = [
        FlexMuxStream.for_units(t.kind, i + 1, t.decoder_specific_info, t.access_units) for i, t in enumerate(f.tracks)
    ]
    user = f.user_data_box(USER_DATA_KEY)
    units = interleave([t.access_units for t in f.tracks])
    return write_flexmux(streams, units, user_data=[(USER_DATA_KEY, user)] if user is not None else [])


def _vtts_vectors() -> list[Path]:
    return [p for p in sorted(VECTORS.iterdir()) if p.suffix in (".mp4", ".m4fx") and demux(p.read_bytes()).ttsi_config]


def _received(data: bytes, **options: object) -> tuple[FapTable, bytes, list[Frames]]:
    frames: list[Frames] = []
    audio: list[bytes] = []
    count = 0
    for event in receive(io.BytesIO(data), "<test>", **options):
        if isinstance(event, Frames):
            assert event.first == count  # in order, no gap, no overlap
            count += len(event.table)
            frames.append(event)
        else:
            assert isinstance(event, Audio)
            audio.append(event.data())
    assert frames, "no frames came out"
    return FapTable.concat([f.table for f in frames]), b"".join(audio), frames


def _same(a: FapTable, b: FapTable) -> bool:
    return (
        a.fps == b.fps
        and a.num_frames == b.num_frames
        and bool((a.mask == b.mask).all())
        and bool((a.values == b.values).all())
    )


# Every vector along the carried timeline (cheap: no speech); a spread of them with the decoder's own TTS.
_TTS = ("transitions_hermite", "silence_sentences", "vtts_50fps_intra0_time_codes", "german", "no_timeline")


@pytest.mark.parametrize("path", _vtts_vectors(), ids=lambda p: p.stem)
def test_streamed_equals_batch_on_every_vtts_vector(path: Path) -> None:
    data = _flexmux_of(path)
    batch = vtts_path(demux(data, "<test>"))
    table, _, chunks = _received(data)
    assert _same(table, batch.table)
    if path.stem in _TTS:
        tts = vtts_path(demux(data, "<test>"), timing="tts")
        assert _same(_received(data, timing="tts")[0], tts.table)
    if path.stem == "legacy_prosody_0_1":
        return  # 0.1's prosody timing: decoded at the end
    assert len(chunks) > 1, "the frames came out in one piece"


def test_the_speech_streams_too_and_equals_the_batch_speech() -> None:
    data = _flexmux_of(VECTORS / "silence_sentences.mp4")  # pauses: silent segments between sentences
    batch = vtts_path(demux(data, "<test>"), audio=True)
    table, pcm, _ = _received(data, audio=True)
    assert batch.synthesis is not None and pcm == batch.synthesis.pcm and _same(table, batch.table)


def test_a_ttsi_only_stream_is_timed_by_the_receivers_tts() -> None:
    """The paper's transmission: text and bookmarks only, no FAP stream, no timeline."""
    script = parse_script("Hello <FAP 2 1 40 300> there. How are <FAP 31 120 200> you? <PAUSE 200> Fine!")
    encoded = encode_script(script, VttsOptions(timeline=False))
    data = flexmux_bytes(encoded, fap_stream=False)
    batch = vtts_path(demux(data, "<test>"), audio=True)
    table, pcm, chunks = _received(data, audio=True)
    assert _same(table, batch.table) and batch.synthesis is not None and pcm == batch.synthesis.pcm
    assert len(chunks) >= 3  # sentence by sentence
    # first-use: FAP 2 and FAP 31 enter the mask at their bookmarks, not at frame 0
    assert not table.mask[0, 1] and table.mask[-1, 1] and not table.mask[0, 30] and table.mask[-1, 30]


def test_streams_it_cannot_follow_as_they_arrive_are_decoded_at_their_end() -> None:
    """0.1.0's presence rule puts every FAP in the mask from frame 0: the receiver says so, and the output
    is still the batch decode's."""
    script = parse_script("Hello there. Now <FAP 2 1 40 300> smile.")
    encoded = encode_script(script, VttsOptions(converter=ConverterOptions(presence="script")))
    data = flexmux_bytes(encoded)
    notes: list[str] = []
    table, _, chunks = _received(data, notes=notes)
    assert _same(table, vtts_path(demux(data, "<test>")).table) and len(chunks) == 1
    assert any("decoded when the input ends" in n and "presence rule" in n for n in notes)
    # mpeg4fa 0.1's TTSI prosody: a timing the receiver takes only whole
    data = _flexmux_of(ROOT / "conformance" / "frozen" / "legacy_prosody_0_1.mp4")
    notes.clear()
    table, _, chunks = _received(data, notes=notes)
    assert _same(table, vtts_path(demux(data, "<test>")).table) and len(chunks) == 1
    assert any("decoded when the input ends" in n and "prosody" in n for n in notes)


def test_frames_come_out_before_the_input_ends_through_a_pipe(tmp_path: Path) -> None:
    """Fed sentence by sentence, the decoder writes each sentence's frames while its input is still open:
    after each piece but the last, new frames must come out before the next piece is written."""
    script = parse_script("One <FAP 2 1 40 300> two. Three four five. Six seven. Eight nine ten.")
    data = flexmux_bytes(encode_script(script))
    _, units = read_flexmux(data)
    pieces = _cut_before_sentences(data, units)
    assert len(pieces) == 4
    proc = popen_mpeg4fa("decode", "-", "--path", "vtts", "-o", "-", "-q", cwd=tmp_path)
    assert proc.stdin is not None and proc.stdout is not None
    lines: list[bytes] = []
    grew = threading.Condition()

    def read() -> None:
        assert proc.stdout is not None
        for line in proc.stdout:
            with grew:
                lines.append(line)
                grew.notify_all()

    reader = threading.Thread(target=read)
    reader.start()
    try:
        for piece in pieces[:-1]:
            before = len(lines)
            proc.stdin.write(piece)
            proc.stdin.flush()
            with grew:  # the input stays open: only the receiver's own progress can add lines
                more = grew.wait_for(lambda n=before: len(lines) > n, timeout=120)  # type: ignore[misc]
                assert more, "no frames before the next sentence"
        proc.stdin.write(pieces[-1])
    finally:
        proc.stdin.close()
        reader.join(120)
    assert proc.wait(60) == 0
    batch = vtts_path(demux(data, "<test>")).table
    assert len(lines) == 1 + 2 * batch.num_frames  # the header, then two lines a frame: every frame once


def _cut_before_sentences(data: bytes, units: list[object]) -> list[bytes]:
    """``data`` cut where each TTSI access unit's FlexMux packets start (found by their payload)."""
    cuts = []
    at = 0
    for unit in units:
        if getattr(unit, "stream", None) != "ttsi":
            continue
        payload = unit.payload  # type: ignore[attr-defined]
        found = data.find(payload[: min(len(payload), 24)], at)
        if found > 0:
            cuts.append(max(found - 16, at))  # a little before: inside its packet header is fine too
            at = found + 1
    bounds = [0, *cuts[1:], len(data)]
    return [data[a:b] for a, b in itertools.pairwise(bounds) if b > a]


def test_memory_stays_flat_over_a_ten_times_longer_stream() -> None:
    """Peak memory of the receiver (carried timing, FAP stream coding loop) for a stream and one ten times
    longer: it holds a sentence and a plane pattern, not the stream."""
    sentence = "The quick <FAP 2 1 40 300> brown fox jumps over the <FAP 31 100 200> lazy dog. "
    base = parse_script(sentence * 2)
    long = parse_script(sentence * 20)
    timeline_short = synthesize(base).timeline
    timeline_long = synthesize(long).timeline
    streams = [flexmux_bytes(encode_script(s, timeline=t)) for s, t in ((base, timeline_short), (long, timeline_long))]
    for _ in receive(io.BytesIO(streams[1]), "<warm-up>"):  # the interpreter's caches and free lists filled
        pass
    peaks = []
    for data in streams:
        tracemalloc.start()
        count = 0
        for event in receive(io.BytesIO(data), "<test>"):
            if isinstance(event, Frames):
                count += len(event.table)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
        assert count == vtts_path(demux(data, "<test>")).table.num_frames
    assert peaks[1] < 1.5 * peaks[0], peaks  # measured (3 and 30 sentences): 264 KB against 238 KB


def test_bad_streams_fail_as_the_batch_decoder_fails() -> None:
    rejected = 0
    for path in sorted((ROOT / "conformance" / "negative").iterdir()):
        if path.suffix not in (".mp4", ".m4fx"):
            continue
        try:
            data = _flexmux_of(path)
        except Mpeg4faError:
            continue  # the container itself is what is damaged: no FlexMux to make of it
        try:
            demuxed = demux(data, "<test>")
            if demuxed.ttsi_config is None:
                continue
            vtts_path(demuxed)
        except InputError:
            with pytest.raises(InputError):
                _received(data)
            rejected += 1
            continue
    assert rejected >= 5, rejected  # the damaged TTSI and timeline vectors reach the receiver
    cut = _flexmux_of(VECTORS / "transitions_hermite.mp4")
    with pytest.raises(InputError):
        _received(cut[: len(cut) // 2])  # a stream cut in the middle
    header, units = read_flexmux(cut)  # a FAP stream declared, none of its units sent
    planeless = write_flexmux(list(header.streams), [u for u in units if u.stream != "fba"], user_data=header.user_data)
    with pytest.raises(InputError) as batch:
        vtts_path(demux(planeless, "<test>"))
    with pytest.raises(InputError) as streamed:
        _received(planeless)
    assert streamed.value.message == batch.value.message


def test_the_receiver_is_finished_once() -> None:
    data = _flexmux_of(VECTORS / "french.mp4")
    header, units = read_flexmux(data)
    receiver = VttsReceiver(header)
    for unit in units:
        receiver.push(unit)
    receiver.finish()
    with pytest.raises(Mpeg4faError):
        receiver.finish()
    with pytest.raises(Mpeg4faError):
        receiver.push(units[0])


def test_audio_sink_fixes_the_wav_header_and_leaves_nothing_on_failure(tmp_path: Path) -> None:
    sink = AudioSink(str(tmp_path / "a.wav"))
    sink.write(Audio(0, b"\x01\x00" * 100, 22050))
    sink.write(Audio(100, 50, 22050))  # 50 silent samples
    sink.close(True)
    wav = (tmp_path / "a.wav").read_bytes()
    assert wav[:4] == b"RIFF" and int.from_bytes(wav[40:44], "little") == 300 and len(wav) == 344
    failed = AudioSink(str(tmp_path / "b.wav"))
    failed.write(Audio(0, b"\x00\x00", 22050))
    failed.close(False)
    assert not (tmp_path / "b.wav").exists()
    raw = AudioSink(str(tmp_path / "c.raw"), "s16le")
    raw.write(Audio(0, b"\x02\x00" * 3, 22050))
    raw.close(True)
    assert (tmp_path / "c.raw").read_bytes() == b"\x02\x00" * 3


def test_the_command_line_streams_the_vtts_path_and_its_audio(tmp_path: Path) -> None:
    data = _flexmux_of(VECTORS / "transitions_hermite.mp4")
    run = run_mpeg4fa("decode", "-", "--path", "vtts", "-o", "-", "--audio", "a.wav", cwd=tmp_path, stdin=data)
    assert run.returncode == 0, run.stderr
    batch = vtts_path(demux(data, "<test>"), audio=True)
    lines = run.stdout.decode().splitlines()
    assert lines[0].split()[3] == "0"  # streamed: the header's count is not known
    assert len(lines) == 1 + 2 * batch.table.num_frames
    assert batch.synthesis is not None and (tmp_path / "a.wav").read_bytes() == batch.synthesis.wav()
    raw = run_mpeg4fa(
        "decode", "-", "--path", "vtts", "-o", "-", "--audio", "a.pcm", "--audio-format", "s16le",
        cwd=tmp_path, stdin=data,
    )  # fmt: skip
    assert raw.returncode == 0 and (tmp_path / "a.pcm").read_bytes() == batch.synthesis.pcm
    short = flexmux_bytes(encode_script(parse_script("Hi <FAP 2 1 40 100> there.")))  # paced: 0.8 s of frames
    fast = run_mpeg4fa("decode", "-", "--path", "vtts", "-o", "-", cwd=tmp_path, stdin=short)
    timed = run_mpeg4fa("decode", "-", "--path", "vtts", "-o", "-", "--realtime", cwd=tmp_path, stdin=short)
    assert timed.returncode == 0 and b"realtime: " in timed.stderr and timed.stdout == fast.stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--realtime",), b"--realtime paces a streamed VTTS decode"),
        (("--audio-format", "s16le"), b"--audio-format says how --audio is written"),
        (("--path", "fap", "--realtime", "--stream"), b"--realtime paces the VTTS path"),
        (("--path", "vtts", "--resync"), b"--resync does not apply"),
        (("--path", "vtts", "--audio", "-"), b"--audio -: the frames stream to stdout"),
    ],
)
def test_options_that_cannot_apply_are_refused(tmp_path: Path, args: tuple[str, ...], message: bytes) -> None:
    data = _flexmux_of(VECTORS / "french.mp4")
    run = run_mpeg4fa("decode", "-", "-o", "-", *args, cwd=tmp_path, stdin=data)
    assert run.returncode == 2 and message in run.stderr, run.stderr
    assert list(tmp_path.iterdir()) == []
