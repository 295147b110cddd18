"""FlexMux streams written as the units are made: StreamingFlexMux and descriptions made before any unit."""

from __future__ import annotations

import io
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.cli import main
from mpeg4fa.errors import UsageError
from mpeg4fa.systems import AccessUnit, FlexMuxStream, interleave, read_flexmux, write_flexmux
from mpeg4fa.systems.flexmux import FlexMuxWriter, StreamingFlexMux
from mpeg4fa.vtts.encoder import encode_script, flexmux_bytes
from mpeg4fa.vtts.stream_encoder import open_streaming_flexmux, streaming_descriptions
from tests.hypothesis_profiles import examples
from tests.robustness.readers import small_script, small_timeline

from .support import FBA_DSI, MS, TIMELINE_DSI, TTSI_DSI, unit_lists

DSI = {"ttsi": TTSI_DSI, "fba": FBA_DSI, "timeline": TIMELINE_DSI}


@given(st.data())
@settings(max_examples=examples(100), deadline=None)
def test_any_hand_over_order_gives_the_batch_bytes(data: st.DataObject) -> None:
    """Whatever order the producers hand their units over in (each stream's own order kept), with bounds
    promised on the way, the bytes are write_flexmux's of the interleaved units."""
    tracks = {kind: data.draw(unit_lists(kind)) for kind in ("ttsi", "fba", "timeline")}
    streams = [
        FlexMuxStream.for_units(k, i + 1, DSI[k], units, 30000 if k == "fba" else 1000)
        for i, (k, units) in enumerate(tracks.items())
    ]
    expected = write_flexmux(streams, interleave(tracks.values()))
    out = io.BytesIO()
    mux = StreamingFlexMux(FlexMuxWriter(out, streams, flush=False))
    left = {k: list(units) for k, units in tracks.items()}
    for kind in [k for k, units in left.items() if not units]:
        mux.finish(kind)
    while any(left.values()):
        kind = data.draw(st.sampled_from(sorted(k for k, v in left.items() if v)))
        unit = left[kind].pop(0)
        mux.push(unit)
        if left[kind] and data.draw(st.booleans()):  # a bound no later than the stream's next unit
            mux.advance(kind, left[kind][0].dts_seconds)
        if not left[kind]:
            mux.finish(kind)
    assert mux.written == sum(map(len, tracks.values()))  # all out before close: every stream finished
    mux.close()
    assert out.getvalue() == expected


def test_a_unit_goes_out_as_soon_as_no_earlier_one_can_come() -> None:
    streams = streaming_descriptions(Fraction(25), TTSI_DSI, FBA_DSI)
    mux = StreamingFlexMux(FlexMuxWriter(io.BytesIO(), streams))
    frame = Fraction(1, 25)
    mux.push(AccessUnit("fba", 0, 0, 1, frame, True, b"\x00\x00\x01\xba"))
    assert mux.written == 1  # fba sorts first at t = 0
    mux.push(AccessUnit("fba", 1, 1, 1, frame, False, b"\x00\x00\x01\xbb"))
    assert mux.written == 1  # a TTSI or timeline unit at t < 40 ms could still come
    mux.push(AccessUnit("timeline", 0, 0, 500, MS, True, b"t"))
    assert mux.written == 2  # the timeline unit: nothing else sorts before it now
    mux.push(AccessUnit("ttsi", 0, 0, 500, MS, True, b"s"))
    assert mux.written == 2  # another timeline unit at 0 ms would sort before this TTSI unit
    mux.advance("ttsi", Fraction(1, 2))
    assert mux.written == 2
    mux.advance("timeline", Fraction(1, 2))  # the next sentence starts at 500 ms
    assert mux.written == 4  # the TTSI unit and the plane at 40 ms
    with pytest.raises(UsageError, match="before the stream's last"):
        mux.push(AccessUnit("ttsi", 100, 100, 1, MS, True, b"s"))
    mux.finish("ttsi")
    with pytest.raises(UsageError, match="no open"):
        mux.push(AccessUnit("ttsi", 900, 900, 1, MS, True, b"s"))


def test_descriptions_from_the_clock_alone() -> None:
    ttsi, fba, timeline = streaming_descriptions(Fraction(30000, 1001), TTSI_DSI, FBA_DSI)
    assert (ttsi.kind, ttsi.index, ttsi.timescale, ttsi.default_duration) == ("ttsi", 1, 1000, None)
    assert (fba.kind, fba.index, fba.timescale, fba.default_duration) == ("fba", 2, 30000, 1001)
    assert (timeline.kind, timeline.index, timeline.timescale) == ("timeline", 3, 1000)
    only = streaming_descriptions(Fraction(25), TTSI_DSI, None)
    assert [(s.kind, s.index) for s in only] == [("ttsi", 1), ("timeline", 2)]


def test_a_streamed_vtts_stream_decodes_as_the_batch_one(tmp_path: Path) -> None:
    """Units handed over sentence by sentence (TTSI, timeline, then the planes up to the sentence's end,
    the next sentence's start promised): `mpeg4fa decode` reads the stream as the batch one."""
    script = small_script()
    encoded = encode_script(script, timeline=small_timeline(script))
    assert encoded.ttsi is not None and encoded.timeline is not None and encoded.timeline_stream is not None
    by_sentence = [
        *zip((u.sentence for u in encoded.ttsi.access_units), encoded.ttsi_units),
        *zip((u.sentence for u in encoded.timeline_stream.access_units), encoded.timeline_units),
    ]
    out = io.BytesIO()
    mux = open_streaming_flexmux(out, encoded.params, encoded.ttsi.config_bytes, encoded.fba_config, flush=False)
    planes = list(encoded.fba_units)
    for k, timing in enumerate(encoded.timeline.sentences):
        for sentence, unit in by_sentence:
            if sentence == k:
                mux.push(unit)
        end = Fraction(timing.end_ms, 1000)
        while planes and planes[0].dts_seconds < end:
            mux.push(planes.pop(0))
        mux.advance("ttsi", end)
        mux.advance("timeline", end)
        assert mux.written > 0
    for plane in planes:
        mux.push(plane)
    mux.close()
    streamed = out.getvalue()
    _, units = read_flexmux(streamed)
    _, batch_units = read_flexmux(flexmux_bytes(encoded))
    assert [(u.stream, u.dts_seconds, u.duration * u.time_base, u.payload) for u in units] == [
        (u.stream, u.dts_seconds, u.duration * u.time_base, u.payload) for u in batch_units
    ]
    (tmp_path / "streamed.m4fx").write_bytes(streamed)
    (tmp_path / "batch.m4fx").write_bytes(flexmux_bytes(encoded))
    for name in ("streamed", "batch"):
        assert main(["decode", str(tmp_path / f"{name}.m4fx"), "-o", str(tmp_path / f"{name}.fap")]) == 0
    assert (tmp_path / "streamed.fap").read_bytes() == (tmp_path / "batch.fap").read_bytes()
