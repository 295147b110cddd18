"""Bit rates: the raw FAP elementary stream in bits per frame (three corpora, fap_quant 0, 1, 2), and the
VTTS case, the TTSI stream against the FAP stream it replaces, per second of speech."""

from __future__ import annotations

from typing import Any

from mpeg4fa.codecs.fba import EncodeResult, EncoderOptions, encode_stream
from mpeg4fa.codecs.timeline import encode_timeline
from mpeg4fa.codecs.ttsi import TtsiOptions, TtsiStream, encode_ttsi
from mpeg4fa.errors import InputError
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.timing import Timeline
from mpeg4fa.vtts.encoder import Encoded

from .corpus import DENSE_SECONDS, FPS, Item, dense_table
from .report import Report


def fap_stream(report: Report, tables: list[FapTable], dense: FapTable) -> dict[str, Any]:
    """Bits per frame of the converter's tables, the 66-FAP table and one within +-1860 (which fap_quant 0 can
    code), at fap_quant 0, 1 and 2."""
    report.section("Compression (the raw FAP elementary stream, default options; bits per frame at 25 fps)")
    comp: dict[str, Any] = {}
    small = dense_table(DENSE_SECONDS, seed=2, limit=1860)
    corpora = {"typical VTTS": tables, "66 FAPs": [dense], "66 FAPs within +-1860": [small]}
    for name, tabs in corpora.items():
        n = sum(t.num_frames for t in tabs)
        for fq in (0, 1, 2):
            try:
                streams = [encode_stream(t, EncoderOptions(fap_quant=fq)) for t in tabs]
            except InputError as e:  # fap_quant 0 codes at most +-1860 raw units (range code 31 x 60)
                report.line(f"{name}, fap_quant {fq}", "n/a: values beyond the +-1860 that fap_quant 0 can code")
                comp[f"{name} fq{fq}"] = {"error": e.message}
                continue
            bits = sum(len(r.data) * 8 for r in streams)
            report.line(f"{name}, fap_quant {fq}", f"{bits / n:.1f} bits/frame, {bits / n * FPS / 1000:.2f} kbit/s")
            comp[f"{name} fq{fq}"] = {"bits_per_frame": round(bits / n, 2), "kbit_s": round(bits / n * FPS / 1000, 3)}
    return comp


def vtts(
    report: Report,
    items: list[Item],
    timelines: list[Timeline],
    ttsi: list[TtsiStream],
    encoded: list[Encoded],
    fap_streams: list[EncodeResult],
    speech_s: float,
) -> dict[str, Any]:
    """Each VTTS mode's streams against the FAP stream as carried and as a raw stream (issue 18): the TTSI stream
    alone (the default: text and bookmarks; the paper's receiver needs nothing else), the timeline stream that
    makes the VTTS path exact without the encoder's TTS, and TTSI with the (reconstructed) prosody option."""
    report.section("VTTS: the streams that replace the FAP stream (per second of speech)")
    ttsi_bits = sum(len(a.payload) * 8 for s in ttsi for a in s.access_units) + sum(
        len(s.config_bytes) * 8 for s in ttsi
    )
    prosody = [encode_ttsi(it.script, tl, TtsiOptions(prosody=True)) for it, tl in zip(items, timelines)]
    prosody_bits = sum(len(a.payload) * 8 for s in prosody for a in s.access_units) + sum(
        len(s.config_bytes) * 8 for s in prosody
    )
    timeline_bits = sum(encode_timeline(it.script, tl).nbytes * 8 for it, tl in zip(items, timelines))
    carried = sum(len(u.payload) * 8 for e in encoded for u in e.fba_units) + sum(
        len(e.fba_config) * 8 for e in encoded
    )
    raw_fap = sum(len(r.data) * 8 for r in fap_streams)
    report.line("TTSI alone (text + bookmarks; the paper's transmission)", f"{ttsi_bits / speech_s:.0f} bit/s")
    report.line("timeline stream (phoneme, word, bookmark times)", f"{timeline_bits / speech_s:.0f} bit/s")
    report.line("TTSI with prosody (reconstructed syntax, --prosody)", f"{prosody_bits / speech_s:.0f} bit/s")
    report.line(
        "FAP stream, as carried (MP4: a start code on every plane) / raw stream",
        f"{carried / speech_s:.0f} / {raw_fap / speech_s:.0f} bit/s",
    )
    report.line(
        "TTSI alone / TTSI + timeline, against the FAP stream carried",
        f"{ttsi_bits / carried:.2f} / {(ttsi_bits + timeline_bits) / carried:.2f}",
    )
    report.line(
        "TTSI alone / TTSI + timeline, against the raw FAP stream",
        f"{ttsi_bits / raw_fap:.2f} / {(ttsi_bits + timeline_bits) / raw_fap:.2f}",
    )
    return {
        "ttsi_bit_s": round(ttsi_bits / speech_s, 1),
        "timeline_bit_s": round(timeline_bits / speech_s, 1),
        "ttsi_prosody_bit_s": round(prosody_bits / speech_s, 1),
        "fap_carried_bit_s": round(carried / speech_s, 1),
        "fap_raw_bit_s": round(raw_fap / speech_s, 1),
    }
