"""``mpeg4fa decode IN -o OUT``: the decoder, along the FAP path (default) or the VTTS path.

IN is an MP4 file, a FlexMux stream, or a raw FAP (.fba) or TTSI (.ttsi) elementary stream, recognised by
its first bytes.  ``--path fap`` decodes the transmitted FAP stream; ``--path vtts`` decodes the TTSI
stream, takes the timing from its prosody (or speaks it with espeak-ng), runs the converter with the
encoder's parameters and codes the result with the FAP stream's plane pattern.  Without ``--path``, the FAP
path when the input has a FAP stream, else the VTTS path (a note says so).  With ``--stream``, a FlexMux
stream read from a pipe is decoded as it arrives (FAP path, .fap to stdout): frames are written before the
input ends, and the header's frame count is 0 (not known yet); without it the table is written whole, its
count right.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from fractions import Fraction
from typing import TYPE_CHECKING

from ..codecs import sniff
from ..codecs.fba import DecodeResult, decode
from ..errors import MAX_REPORTED_ERRORS, InputError, UsageError
from ..fileio import display_name, open_output, read_input_bytes
from ..speech.cli_support import add_max_duration_arg
from ..table.fap_table import FapTable, parse_fps
from ..table.io import FORMATS, format_for, write_table
from .options import add_input_output, file_roles, fps_arg

if TYPE_CHECKING:
    from ..vtts.decoder import Demuxed

KINDS = ("mp4", "flexmux", "fba", "ttsi")


def input_kind(data: bytes, source: str, forced: str | None) -> str:
    """The kind of ``data``: a container or a raw elementary stream."""
    from ..systems import container_kind

    kind = forced or container_kind(data) or sniff(data)
    if kind is None:
        raise InputError(
            "not an MP4 file, a FlexMux stream or a raw FBA / TTSI stream (an FBA stream starts with "
            "0x000001B0, 0x000001B5 or 0x000001BA, a .ttsi file with 'TTSI')",
            source=source,
            bit=0,
        )
    return kind


def add_kind_arg(p: argparse.ArgumentParser) -> None:
    """``--format``: what IN is, when its first bytes should not decide (decode, inspect)."""
    p.add_argument("--format", choices=KINDS, help="input kind (default: from IN's first bytes)")


def read_stream(args: argparse.Namespace) -> tuple[bytes, str, str]:
    """IN's bytes, its name for messages and its kind (``--format``, else its first bytes)."""
    data = read_input_bytes(args.input)
    source = display_name(args.input)
    return data, source, input_kind(data, source, args.format)


def _fba_notes(result: DecodeResult) -> list[str]:
    notes = list(result.warnings)
    p = result.params
    for lost in result.lost[:MAX_REPORTED_ERRORS]:
        bound = "" if lost.exact else "at least "
        ms = f", {bound}{float(lost.num_frames * 1000 / p.fps):.0f} ms" if p.fps else ""
        kept = "the last good frame held, in time by the container's time stamps" if lost.exact else ""
        notes.append(
            f"lost {bound}{lost.num_frames} frame(s){ms} from frame {lost.first_frame} "
            f"(bits {lost.bit_start}..{lost.bit_end}){'; ' + kept if kept else ''}: {lost.reason}"
        )
    if len(result.lost) > MAX_REPORTED_ERRORS:
        rest = result.lost[MAX_REPORTED_ERRORS:]
        notes.append(f"... and {len(rest):,} more loss(es), {sum(r.num_frames for r in rest):,} frame(s)")
    notes.append(f"{p.num_frames} frame(s) at {p.fps} fps from {len(result.planes)} plane(s)")
    return notes


def _decode_raw_fba(data: bytes, source: str, args: argparse.Namespace) -> tuple[FapTable, list[str]]:
    if args.path == "vtts":
        raise InputError("a raw FAP stream has no TTSI stream: only --path fap decodes it", source=source)
    if args.timing_from != "auto":
        raise InputError("a raw FAP stream has no TTSI stream: --timing-from does not apply", source=source)
    if args.stream:
        raise UsageError("--stream decodes a FlexMux stream from a pipe (- as IN, - as OUT, .fap text)")
    fps = parse_fps(args.fps) if args.fps is not None else None
    result = decode(
        data,
        source=source,
        unsent=args.unsent,
        lr_copy=args.lr_copy,
        resync=args.resync,
        fps=fps,
        clamp_fap12=not args.unclamped_fap12,
    )
    return result.table, _fba_notes(result)


def _decode_raw_ttsi(data: bytes, source: str, args: argparse.Namespace) -> tuple[FapTable, list[str]]:
    from ..codecs.ttsi.rawfile import read_ttsi_file
    from ..converter import ConverterOptions
    from ..systems import AccessUnit
    from ..vtts.decoder import Demuxed
    from ..vtts.params import VttsParams

    if args.path == "fap":
        raise InputError("a raw TTSI stream has no FAP stream: decode it with --path vtts", source=source)
    if args.stream:
        raise UsageError("--stream decodes a FlexMux stream from a pipe (- as IN, - as OUT, .fap text)")
    raw = read_ttsi_file(data, source)
    fps = parse_fps(args.fps if args.fps is not None else 25)
    units = tuple(
        AccessUnit("ttsi", u.start_ms, u.start_ms, u.duration_ms, Fraction(1, 1000), True, u.payload)
        for u in raw.access_units
    )
    demuxed = Demuxed(
        "ttsi", source, ttsi_config=raw.config, ttsi_units=units, params=VttsParams(ConverterOptions(fps=fps))
    )
    table, notes = _run_vtts(demuxed, args, None)
    if args.path is None:
        notes.insert(0, "a raw TTSI stream: decoded along the VTTS path (--path vtts)")
    return table, notes


def _run_vtts(demuxed: Demuxed, args: argparse.Namespace, fap: DecodeResult | None) -> tuple[FapTable, list[str]]:
    from ..vtts.decoder import vtts_path

    result = vtts_path(
        demuxed,
        fap=fap,
        voice=args.voice,
        speech=not args.no_speech,
        audio=bool(args.audio),
        unsent=args.unsent,
        lr_copy=args.lr_copy,
        timing=args.timing_from,
        clamp_fap12=not args.unclamped_fap12,
    )
    if args.audio:
        assert result.synthesis is not None
        with open_output(args.audio) as f:  # sentence by sentence: pauses are never held as samples
            if args.audio_format == "s16le":
                for segment in result.synthesis.segments:
                    f.write(segment if isinstance(segment, bytes) else bytes(2 * segment))
            else:
                result.synthesis.write_wav(f)
    source = {"timeline": "the timeline stream", "prosody": "the TTSI prosody (mpeg4fa 0.1)"}.get(
        result.timing, "the decoder's TTS (espeak-ng)"
    )
    notes = [
        *result.notes,
        (
            f"VTTS path: {len(result.script.sentences)} sentence(s), timing from {source}, "
            f"{result.table.num_frames} frame(s) at {result.table.fps} fps"
        ),
    ]
    return result.table, notes


def _decode_container(data: bytes, source: str, args: argparse.Namespace) -> tuple[FapTable, list[str]]:
    from ..vtts.decoder import demux, fap_path

    demuxed = demux(data, source)
    fap = (
        fap_path(
            demuxed,
            unsent=args.unsent,
            lr_copy=args.lr_copy,
            resync=args.resync,
            clamp_fap12=not args.unclamped_fap12,
        )
        if demuxed.fba_config is not None
        else None
    )
    if args.stream:
        raise UsageError("--stream decodes a FlexMux stream from a pipe (- as IN, - as OUT, .fap text)")
    if args.path == "fap" and fap is None:  # with --audio too (that was an AssertionError, the WAV written)
        raise InputError("the container has no FAP stream: decode it with --path vtts", source=source)
    chosen = args.path is None and fap is None
    if args.path is None:  # VTTS when there is no FAP stream: the paper's transmission, text and bookmarks
        args.path = "fap" if fap is not None else "vtts"
    if args.path == "fap" and not args.audio:
        assert fap is not None
        ignored = (
            ["--timing-from applies to the VTTS path (--path vtts): ignored"] if args.timing_from != "auto" else []
        )
        return fap.table, _fba_notes(fap) + ignored
    table, notes = _run_vtts(demuxed, args, fap)
    if chosen:
        notes.insert(0, "no FAP stream: decoded along the VTTS path (--path vtts)")
    if args.path == "fap":
        assert fap is not None
        return fap.table, _fba_notes(fap) + notes
    return table, notes


DECODERS: dict[str, Callable[[bytes, str, argparse.Namespace], tuple[FapTable, list[str]]]] = {
    "fba": _decode_raw_fba,
    "ttsi": _decode_raw_ttsi,
    "mp4": _decode_container,
    "flexmux": _decode_container,
}


def _stream_flexmux(args: argparse.Namespace, target: str) -> int:
    from ..vtts.streaming import stream_fap_path

    stream_fap_path(
        sys.stdin.buffer,
        sys.stdout,
        target,
        display_name(args.input),
        name=args.name,
        unsent=args.unsent,
        lr_copy=args.lr_copy,
        clamp_fap12=not args.unclamped_fap12,
    )
    return 0


def _stream_vtts(args: argparse.Namespace) -> int:
    from ..vtts.streaming import AudioSink, stream_vtts_path

    notes: list[str] = []
    sink = AudioSink(args.audio, args.audio_format) if args.audio else None
    frames = stream_vtts_path(
        sys.stdin.buffer,
        sys.stdout,
        display_name(args.input),
        name=args.name,
        audio=sink,
        realtime=args.realtime,
        notes=notes,
        voice=args.voice,
        speech=not args.no_speech,
        unsent=args.unsent,
        lr_copy=args.lr_copy,
        timing=args.timing_from,
        clamp_fap12=not args.unclamped_fap12,
    )
    if not args.quiet:
        for note in [*notes, f"VTTS path, streamed: {frames} frame(s)"]:
            print(f"mpeg4fa: {note}", file=sys.stderr)
    return 0


def run(args: argparse.Namespace) -> int:
    from ..interop.cli_support import check_table_output_args, transform_table, write_interop_output

    # stdout defaults to .fap text, so that `encode ... -o - | decode - -o -` needs no options
    target = (
        format_for(args.output, args.to_format or ("fap" if args.output == "-" else None))
        if args.visemes is None
        else None
    )
    check_table_output_args(args, target)
    if args.path == "fap" and args.timing_from != "auto" and not args.audio:
        raise UsageError("--timing-from times the VTTS path: not with --path fap")
    plain = (
        args.visemes is None and args.fap_dialect == "standard" and not (args.expand_visemes or args.expand_expressions)
    )
    piped = plain and args.input == "-" and args.output == "-" and target == "fap"
    if args.audio_format != "wav" and not args.audio:
        raise UsageError("--audio-format says how --audio is written: give --audio")
    if args.stream or (args.path == "vtts" and piped):  # the VTTS path from a pipe: the paper's receiver
        if not piped:
            raise UsageError("--stream decodes a FlexMux stream from a pipe (- as IN, - as OUT, .fap text)")
        if args.path != "vtts" and args.audio:
            raise UsageError("--audio is the VTTS path's speech: add --path vtts")
        if args.resync:
            raise UsageError("--resync does not apply to --stream (the streamed decoder stops at the first bad unit)")
        peek = sys.stdin.buffer.peek(16)[:16] if hasattr(sys.stdin.buffer, "peek") else b""
        if peek and input_kind(peek, "<stdin>", args.format) == "flexmux":
            if args.path == "vtts":
                if args.audio == "-":
                    raise UsageError("--audio -: the frames stream to stdout; give the audio a file or a named pipe")
                return _stream_vtts(args)
            if args.realtime:
                raise UsageError("--realtime paces the VTTS path's receiver (--path vtts)")
            assert target is not None
            return _stream_flexmux(args, target)
        if args.stream and args.path == "vtts":
            raise UsageError("--stream decodes a FlexMux stream from a pipe; this input is not one")
    if args.realtime:
        raise UsageError("--realtime paces a streamed VTTS decode: a FlexMux stream on stdin, - as OUT, --path vtts")
    data, source, kind = read_stream(args)
    table, notes = DECODERS[kind](data, source, args)
    if not args.quiet:
        for note in notes:
            print(f"mpeg4fa: {note}", file=sys.stderr)
    table = transform_table(table, args)
    if not write_interop_output(table, args, args.name):
        write_table(table, args.output, target, name=args.name)
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "decode",
        help="MP4 / FlexMux / raw stream -> per-frame FAP table (FAP or VTTS path)",
        description="Decode to a FAP table (.fap .csv .json .npz). --path fap (default) decodes the FAP stream; "
        "--path vtts runs the converter on the TTSI stream (timing from the timeline stream when the container "
        "carries one, else from espeak-ng: --timing-from) and codes it like the FAP stream. Bad data is an error with its bit or byte offset and syntax path.",
        epilog="examples:\n  mpeg4fa decode hello.mp4 -o hello.fap\n"
        "  mpeg4fa decode hello.mp4 --path vtts --audio hello.wav -o hello_vtts.fap\n"
        "  mpeg4fa encode examples/hello.txt --container flexmux -o - | mpeg4fa decode - -o -\n"
        "  ... | mpeg4fa decode - --path vtts -o - --audio speech.wav   (the receiver: sentence by sentence)",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_input_output(p, "MP4, FlexMux, .fba or .ttsi; - for stdin", "table file, or - for stdout")
    p.add_argument("--to", dest="to_format", choices=FORMATS, help="table format (default: from OUT's extension)")
    add_kind_arg(p)
    p.add_argument(
        "--path",
        choices=("fap", "vtts"),
        default=None,
        help="which decoding path (default: fap when IN has a FAP stream, else vtts)",
    )
    p.add_argument(
        "--stream",
        action="store_true",
        help="FlexMux from a pipe to .fap on stdout: write each frame as its access unit arrives; the .fap "
        "header then says 0 frames (the count is not known yet). Without it the table is written whole, except "
        "along the VTTS path (--path vtts), which from a pipe always streams: sentence by sentence",
    )
    p.add_argument(
        "--audio",
        metavar="WAV",
        help="write the VTTS path's speech (espeak-ng) as WAV; streamed, the file grows sentence by sentence",
    )
    p.add_argument(
        "--audio-format",
        choices=("wav", "s16le"),  # vtts.streaming.AUDIO_FORMATS
        default="wav",
        help="how --audio is written: wav (default; streamed to a pipe its sizes say 0xFFFFFFFF) or s16le, raw "
        "16-bit mono PCM at the engine's rate (22050 Hz), for pipes",
    )
    p.add_argument(
        "--realtime",
        action="store_true",
        help="streamed VTTS decode: write each frame at its presentation time (the first frame at once) and "
        "report how late the frames were",
    )
    p.add_argument("--voice", help="espeak-ng voice for the VTTS path (default: the encoder's)")
    p.add_argument(
        "--no-speech", action="store_true", help="never run espeak-ng (needs a timeline carried in the container)"
    )
    p.add_argument(
        "--timing-from",
        choices=("auto", "carried", "tts"),  # vtts.decoder.TIMING_MODES (not imported: the CLI starts light)
        default="auto",
        help="the VTTS path's timing: the timeline the container carries (carried: its timeline stream, or "
        "mpeg4fa 0.1's TTSI prosody), the decoder's own TTS (tts: espeak-ng, the paper's receiver), or the "
        "first that there is (auto, default)",
    )
    add_max_duration_arg(p)
    p.add_argument(
        "--unsent",
        choices=("hold", "drop"),
        default="hold",
        help="FAPs a plane does not send: hold their last value (default) or leave them out",
    )
    p.add_argument("--lr-copy", action="store_true", help="give an unsent FAP the value of its sent left/right partner")
    p.add_argument(
        "--unclamped-fap12",
        action="store_true",
        help="output viseme_blend and the expression intensities as dequantised, as decoders derived from the "
        "reference software do (a 63 at fap_quant 2 is 64); by default they are clamped to their range 0..63",
    )
    p.add_argument("--resync", action="store_true", help="on bad FAP data continue at the next I plane")
    p.add_argument(
        "--fps", type=fps_arg, metavar="F", help="frame rate for streams that send none (raw .ttsi: default 25)"
    )
    p.add_argument("--name", metavar="NAME", help="name in the .fap header")
    p.add_argument("-q", "--quiet", action="store_true", help="no notes on stderr")
    from ..interop.cli_support import add_table_output_args

    add_table_output_args(p)
    file_roles(p, inputs=("input",), outputs=("output", "audio"))
    p.set_defaults(run=run)
