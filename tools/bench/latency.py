"""Latency of the streaming decode, wall time: the FAP path (each FAP access unit of the corpus's FlexMux
streams, from its arrival, demultiplexing included, to its frames as .fap text) and the VTTS receiver (each
sentence, from its first TTSI access unit to its first frame: with the decoder's TTS, one sentence's
synthesis)."""

from __future__ import annotations

import io
import time
from typing import Any

from mpeg4fa.codecs.fba.decoder import IncrementalDecoder
from mpeg4fa.systems import AccessUnit, FlexMuxHeader, iter_flexmux
from mpeg4fa.table.fapfile import fap_frame_lines

from .report import Report


def run(report: Report, fxs: list[bytes]) -> dict[str, Any]:
    """Every unit's delay; the report gives the median, p95, p99 and max (ms)."""
    delays: list[float] = []
    for blob in fxs:
        decoder: IncrementalDecoder | None = None
        index = written = 0
        events = iter_flexmux(io.BytesIO(blob), "bench")
        while True:
            arrived = time.perf_counter()  # the unit's bytes are there: demultiplexing it is timed too
            event = next(events, None)
            if event is None:
                break
            if isinstance(event, FlexMuxHeader):
                fba = next(s for s in event.streams if s.kind == "fba")
                decoder = IncrementalDecoder(fba.decoder_specific_info)
                continue
            assert isinstance(event, AccessUnit) and decoder is not None
            if event.stream != "fba":
                continue
            chunk = decoder.push(event.payload, index)
            text = "\n".join(fap_frame_lines(chunk, written))
            delays.append(time.perf_counter() - arrived)
            written += chunk.num_frames
            index += 1
            del text
    delays.sort()
    q = {p: delays[min(len(delays) - 1, int(p / 100 * len(delays)))] * 1000 for p in (50, 95, 99)}
    report.section(
        "Latency of streaming decode (FlexMux -> .fap text), per FAP access unit (one plane, 40 ms+), demux included"
    )
    report.line(
        "access unit in -> its frames out",
        f"median {q[50]:.3f} ms, p95 {q[95]:.3f} ms, p99 {q[99]:.3f} ms, max {delays[-1] * 1000:.3f} ms (wall)",
    )
    return {
        "units": len(delays),
        "median": round(q[50], 4),
        "p95": round(q[95], 4),
        "p99": round(q[99], 4),
        "max": round(delays[-1] * 1000, 4),
        "receiver": receiver(report, fxs),
    }


def receiver(report: Report, fxs: list[bytes]) -> dict[str, Any]:
    """The VTTS receiver (issue 19): from a sentence's first TTSI access unit in to that sentence's first
    frame out, with the timeline stream's timing and with the decoder's own TTS, units pushed as fast as
    they are taken (processing latency: a live stream adds only its own pace)."""
    import math
    from fractions import Fraction

    from mpeg4fa.codecs.ttsi.syntax import read_tts_sentence
    from mpeg4fa.systems import read_flexmux
    from mpeg4fa.vtts.receiver import Frames, VttsReceiver

    out: dict[str, Any] = {}
    report.section(
        "Latency of the VTTS receiver (FlexMux -> frames), per sentence: its first TTSI unit in -> its first frame out"
    )
    for mode, timing in (("carried", "auto"), ("tts", "tts")):
        delays: list[float] = []
        for blob in fxs:
            header, units = read_flexmux(blob, "bench")
            receiver = VttsReceiver(header, "bench", timing=timing)
            fps = receiver.params.converter.fps
            waiting: list[tuple[int, float]] = []  # (the sentence's first frame, when its unit came)
            last_sentence = -1
            for unit in [*units, None]:
                came = time.perf_counter()
                events = receiver.push(unit) if unit is not None else receiver.finish()
                done = time.perf_counter()
                if unit is not None and unit.stream == "ttsi":
                    sid = read_tts_sentence(unit.payload, receiver.ttsi_sequence, "bench").tts_sentence_id
                    if sid != last_sentence:  # a sentence's first unit
                        last_sentence = sid
                        waiting.append((math.ceil(Fraction(unit.cts) * unit.time_base * fps), came))
                for event in events:
                    if isinstance(event, Frames):
                        end = event.first + len(event.table)
                        while waiting and waiting[0][0] < end:
                            delays.append(done - waiting.pop(0)[1])
        delays.sort()
        q = {p: delays[min(len(delays) - 1, int(p / 100 * len(delays)))] * 1000 for p in (50, 99)}
        what = "timeline stream" if mode == "carried" else "decoder's TTS (espeak-ng)"
        report.line(
            f"timing from the {what}",
            f"median {q[50]:.1f} ms, p99 {q[99]:.1f} ms, max {delays[-1] * 1000:.1f} ms over {len(delays)} sentences",
        )
        out[mode] = {
            "sentences": len(delays),
            "median": round(q[50], 2),
            "p99": round(q[99], 2),
            "max": round(delays[-1] * 1000, 2),
        }
    return out
