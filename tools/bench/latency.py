"""Latency of the streaming decode: each FAP access unit of the corpus's FlexMux streams, from its arrival
(demultiplexing included) to its frames as .fap text, wall time."""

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
    }
