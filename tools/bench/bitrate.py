"""Bit rates: the raw FAP elementary stream in bits per frame (three corpora, fap_quant 0, 1, 2), and the
VTTS case, the TTSI stream against the FAP stream it replaces, per second of speech."""

from __future__ import annotations

from typing import Any

from mpeg4fa.codecs.fba import EncodeResult, EncoderOptions, encode_stream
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
    """The TTSI stream (with and without prosody) against the FAP stream as carried and as a raw stream."""
    report.section("VTTS: the TTSI stream against the FAP stream it replaces (as carried, per second of speech)")
    ttsi_bits = sum(len(a.payload) * 8 for s in ttsi for a in s.access_units)
    bare = [encode_ttsi(it.script, tl, TtsiOptions(prosody=False)) for it, tl in zip(items, timelines)]
    bare_bits = sum(len(a.payload) * 8 for s in bare for a in s.access_units)
    carried = sum(len(u.payload) * 8 for e in encoded for u in e.fba_units) + sum(
        len(e.fba_config) * 8 for e in encoded
    )
    raw_fap = sum(len(r.data) * 8 for r in fap_streams)
    ttsi_config = sum(len(s.config_bytes) * 8 for s in ttsi)  # decoder specific info, like the FAP stream's header
    report.line("TTSI, text + bookmarks + prosody", f"{ttsi_bits / speech_s:.0f} bit/s")
    report.line("TTSI, text + bookmarks", f"{bare_bits / speech_s:.0f} bit/s")
    report.line(
        "FAP stream, as carried (MP4: a start code on every plane) / raw stream",
        f"{carried / speech_s:.0f} / {raw_fap / speech_s:.0f} bit/s",
    )
    report.line(
        "TTSI (+ its config) / FAP stream carried, with and without prosody",
        f"{(ttsi_bits + ttsi_config) / carried:.2f}, {(bare_bits + ttsi_config) / carried:.2f}",
    )
    report.line(
        "TTSI (+ its config) / raw FAP stream, with and without prosody",
        f"{(ttsi_bits + ttsi_config) / raw_fap:.2f}, {(bare_bits + ttsi_config) / raw_fap:.2f}",
    )
    return {
        "ttsi_bit_s": round(ttsi_bits / speech_s, 1),
        "ttsi_no_prosody_bit_s": round(bare_bits / speech_s, 1),
        "fap_carried_bit_s": round(carried / speech_s, 1),
        "fap_raw_bit_s": round(raw_fap / speech_s, 1),
    }
