"""Speed: every stage of the toolkit on the corpus, one core, CPU seconds (median of the runs), as real-time
factors against the targets; and the animation side of the VTTS decoder against the speech synthesis."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from mpeg4fa.codecs.fba import EncodeResult, EncoderOptions, decode, encode_stream
from mpeg4fa.codecs.ttsi import TtsiStream, decode_ttsi, encode_ttsi
from mpeg4fa.converter import convert
from mpeg4fa.speech import synthesize
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.timing import Timeline
from mpeg4fa.vtts.decoder import demux, fap_path, vtts_path
from mpeg4fa.vtts.encoder import Encoded, VttsOptions, encode_script, flexmux_bytes, mp4_bytes

from .corpus import DENSE_SECONDS, FPS, Item, dense_table
from .espeak import espeak_engine_seconds
from .measuring import measure
from .report import Report, fmt_time, progress


@dataclass
class Products:
    """What the speed runs made, which the compression, latency and scaling measures take as their input."""

    timelines: list[Timeline]  # espeak-ng's, one per script
    speech_s: float
    tables: list[FapTable]  # the converter's
    fap_streams: list[EncodeResult]  # their FAP streams, default options
    dense: FapTable  # the 66-FAP table (seed 1)
    ttsi: list[TtsiStream]
    encoded: list[Encoded]  # the VTTS encoder's output, one per script
    fxs: list[bytes]  # its FlexMux streams


def run(report: Report, items: list[Item], runs: int) -> tuple[dict[str, Any], dict[str, Any], Products]:
    """The speed section: its JSON, the corpus's description (durations from the synthesis) and the products."""
    t_speech, syntheses = measure(lambda: [synthesize(it.script, voice=it.voice, workers=1) for it in items], runs)
    t_engine = espeak_engine_seconds(items, runs)
    timelines = [s.timeline for s in syntheses]
    speech_s = sum(tl.duration_ms for tl in timelines) / 1000
    words = sum(len(it.script.words) for it in items)
    bookmarks = sum(len(it.script.bookmarks) for it in items)
    languages = sorted({it.voice for it in items})
    described = {
        "scripts": [it.name for it in items],
        "voices": languages,
        "speech_s": speech_s,
        "words": words,
        "bookmarks": bookmarks,
        "sentences": sum(len(it.script.sentences) for it in items),
        "bookmark_every_s": round(speech_s / bookmarks, 2),
        "dense_fap_table": {"seconds": DENSE_SECONDS, "fps": FPS, "faps": 66, "seed": 1},
    }
    progress("converter, FAP coder, TTSI, systems")
    t_conv, tables = measure(lambda: [convert(it.script, tl).table for it, tl in zip(items, timelines)], runs)
    frames = sum(t.num_frames for t in tables)
    video_s = frames / FPS
    options = EncoderOptions()
    t_fenc, fap_streams = measure(lambda: [encode_stream(t, options) for t in tables], runs)
    t_fdec, _ = measure(lambda: [decode(r.data) for r in fap_streams], runs)
    typical_symbols = sum(r.symbols for r in fap_streams)
    dense = dense_table(DENSE_SECONDS, seed=1)
    dense_s = dense.num_frames / FPS
    t_denc, dense_stream = measure(lambda: encode_stream(dense, options), runs)
    t_ddec, _ = measure(lambda: decode(dense_stream.data), runs)
    t_tenc, ttsi = measure(lambda: [encode_ttsi(it.script, tl) for it, tl in zip(items, timelines)], runs)
    t_tdec, _ = measure(lambda: [decode_ttsi(s.config_bytes, [a.payload for a in s.access_units]) for s in ttsi], runs)
    encoded = [encode_script(it.script, VttsOptions(voice=it.voice), timeline=tl) for it, tl in zip(items, timelines)]
    t_mp4, mp4s = measure(lambda: [mp4_bytes(e) for e in encoded], runs)
    t_demux, _demuxed = measure(lambda: [demux(m) for m in mp4s], runs)
    t_fx, fxs = measure(lambda: [flexmux_bytes(e) for e in encoded], runs)
    t_fxdemux, _ = measure(lambda: [demux(f) for f in fxs], runs)
    progress(f"full encode x{runs} (speech included), full decode")

    def full_encode() -> list[bytes]:
        out = []
        for it in items:
            timeline = synthesize(it.script, voice=it.voice, workers=1).timeline
            out.append(mp4_bytes(encode_script(it.script, VttsOptions(voice=it.voice), timeline=timeline)))
        return out

    t_full_enc, _ = measure(full_encode, runs)
    t_dec_fap, _ = measure(lambda: [fap_path(demux(m)) for m in mp4s], runs)
    t_dec_vtts, _ = measure(lambda: [vtts_path(demux(m), speech=False) for m in mp4s], runs)

    tts_only = [mp4_bytes(e, fap_stream=False) for e in encoded]  # the paper's transmission: TTSI alone

    def receiver() -> list[Any]:
        # The VTTS decoder proper: the TTSI stream drives the converter; there is no FAP stream.
        return [vtts_path(demux(m), speech=False) for m in tts_only]

    t_rx, _ = measure(receiver, runs)

    report.section(f"Speed (one core; CPU s, median of {runs} [min-max]; RTF = media duration / time)")
    report.line("speech synthesis (espeak-ng, 1 worker)", fmt_time(t_speech, speech_s))
    report.line("  of which espeak-ng's own work (both passes, no process start-ups)", fmt_time(t_engine, speech_s))
    conv_rtf = speech_s / t_conv.median
    report.line("converter (timeline -> FAP table)", fmt_time(t_conv, speech_s), ">= 2000x", conv_rtf >= 2000)
    enc_rtf, dec_rtf = video_s / t_fenc.median, video_s / t_fdec.median
    report.line(
        "FAP encode, typical VTTS (converter output)",
        fmt_time(t_fenc, video_s) + f", {typical_symbols / t_fenc.median / 1000:.0f}k sym/s",
        ">= 1000x",
        enc_rtf >= 1000,
    )
    report.line(
        "FAP decode, typical VTTS (converter output)",
        fmt_time(t_fdec, video_s) + f", {typical_symbols / t_fdec.median / 1000:.0f}k sym/s",
        ">= 1000x",
        dec_rtf >= 1000,
    )
    report.line(
        "FAP encode, 66 FAPs (FAP-table corpus)",
        fmt_time(t_denc, dense_s) + f", {dense_stream.symbols / t_denc.median / 1000:.0f}k sym/s",
        ">= 200x",
        dense_s / t_denc.median >= 200,
    )
    report.line(
        "FAP decode, 66 FAPs (FAP-table corpus)",
        fmt_time(t_ddec, dense_s) + f", {dense_stream.symbols / t_ddec.median / 1000:.0f}k sym/s",
        ">= 200x",
        dense_s / t_ddec.median >= 200,
    )
    report.line("TTSI encode", fmt_time(t_tenc, speech_s))
    report.line("TTSI decode", fmt_time(t_tdec, speech_s))
    report.line("MP4 mux / demux", f"{fmt_time(t_mp4, speech_s)} / {fmt_time(t_demux, speech_s)}")
    report.line("FlexMux mux / demux", f"{fmt_time(t_fx, speech_s)} / {fmt_time(t_fxdemux, speech_s)}")
    report.line("full encode (speech + convert + both streams + MP4)", fmt_time(t_full_enc, speech_s))
    report.line("full decode, FAP path (MP4 -> table)", fmt_time(t_dec_fap, speech_s))
    report.line("full decode, VTTS path with the FAP stream's coding loop (no speech)", fmt_time(t_dec_vtts, speech_s))
    report.line("full decode, VTTS receiver (TTSI-only MP4 -> table, no speech)", fmt_time(t_rx, speech_s))
    animation = t_rx.median / t_speech.median
    strict = t_rx.median / t_engine.median
    report.line(
        "animation side of the VTTS decoder / synthesis as run", f"{animation:.1%}", "<= 10%", animation <= 0.10
    )
    report.line("animation side of the VTTS decoder / espeak-ng's own work", f"{strict:.1%}", "<= 10%", strict <= 0.10)
    report.line(
        "  (VTTS path with the FAP stream's coding loop / synthesis as run, / espeak-ng's own work)",
        f"{t_dec_vtts.median / t_speech.median:.1%}, {t_dec_vtts.median / t_engine.median:.1%}",
    )
    measured = {
        "speech_synthesis": t_speech.as_json(speech_s),
        "espeak_engine": t_engine.as_json(speech_s),
        "converter": t_conv.as_json(speech_s),
        "fap_encode_typical": {**t_fenc.as_json(video_s), "symbols": typical_symbols, "frames": frames},
        "fap_decode_typical": {**t_fdec.as_json(video_s), "symbols": typical_symbols, "frames": frames},
        "fap_encode_66": {**t_denc.as_json(dense_s), "symbols": dense_stream.symbols, "frames": dense.num_frames},
        "fap_decode_66": {**t_ddec.as_json(dense_s), "symbols": dense_stream.symbols, "frames": dense.num_frames},
        "ttsi_encode": t_tenc.as_json(speech_s),
        "ttsi_decode": t_tdec.as_json(speech_s),
        "mp4_mux": t_mp4.as_json(speech_s),
        "mp4_demux": t_demux.as_json(speech_s),
        "flexmux_mux": t_fx.as_json(speech_s),
        "flexmux_demux": t_fxdemux.as_json(speech_s),
        "full_encode": t_full_enc.as_json(speech_s),
        "full_decode_fap_path": t_dec_fap.as_json(speech_s),
        "full_decode_vtts_path": t_dec_vtts.as_json(speech_s),
        "vtts_receiver": t_rx.as_json(speech_s),
        "animation_over_synthesis": round(animation, 4),
        "animation_over_espeak_engine": round(strict, 4),
    }
    return measured, described, Products(timelines, speech_s, tables, fap_streams, dense, ttsi, encoded, fxs)
