"""``mpeg4fa encode IN -o OUT``: the encoder.

IN is a script (spoken with espeak-ng, or timed by ``--timing``) or a FAP table (.fap .csv .json .npz).
OUT's kind comes from its extension or ``--container``:

- ``.mp4``: MP4 with a TTSI track (scripts) and the FAP track;
- ``.m4fx``: a FlexMux stream of SL packets (for pipes: ``-o - --container flexmux``);
- ``.fba``: the raw FAP (FBA) elementary stream;
- ``.ttsi``: the raw TTSI elementary stream (scripts only).
"""

from __future__ import annotations

import argparse
import sys
from fractions import Fraction
from pathlib import Path

from ..codecs.fba import EncoderOptions, encode_stream
from ..codecs.ttsi import TtsiOptions, encode_ttsi
from ..codecs.ttsi.rawfile import write_ttsi_file
from ..converter import convert
from ..errors import UsageError
from ..fileio import display_name, write_output_bytes
from ..numtext import shown
from ..table.fap_table import MAX_FRAMES, FapTable, parse_fps
from ..table.loaded import LoadedTable
from ..timing import read_timeline
from ..vtts.encoder import Encoded
from .options import (
    add_from_arg,
    add_input_output,
    add_script_args,
    converter_options,
    file_roles,
    int_arg,
    read_table_input,
    refuse_converter_options,
    spoken_script,
)

CONTAINERS = {".mp4": "mp4", ".m4fx": "flexmux", ".fba": "fba", ".ttsi": "ttsi"}


def language_arg(text: str) -> str:
    """``--language``: an ISO 639 code as the TTSI stream packs it (639-1 ``en`` or 639-2 ``eng``)."""
    from ..codecs.ttsi import pack_language

    try:
        pack_language(text)
    except UsageError:
        raise argparse.ArgumentTypeError(f"expected an ISO 639 code such as en or eng, found {shown(text)}") from None
    return text


def _container(args: argparse.Namespace) -> str:
    kind = args.container or CONTAINERS.get(Path(str(args.output)).suffix.lower())
    if kind is None:
        raise UsageError(
            f"cannot tell the output kind of {args.output!r} from its extension "
            f"(expected {', '.join(CONTAINERS)}; or give --container)"
        )
    return kind


def _fba_options(args: argparse.Namespace) -> EncoderOptions:
    return EncoderOptions(
        fap_quant=args.fap_quant,
        intra_period=args.intra_period,
        skip_frames=not args.no_skip,
        time_codes=args.time_codes,
        plane_start_codes=args.start_codes,
        header=args.header,
        partial_mask_type=args.mask_type,
        ranges=args.ranges,
    )


def _ttsi_options(args: argparse.Namespace) -> TtsiOptions:
    if args.prosody and args.no_prosody:
        raise UsageError("--prosody and --no-prosody contradict each other (no prosody is the default)")
    return TtsiOptions(
        prosody=args.prosody,
        lip_shapes=args.lip_shapes,
        language=args.language,
        gender=args.gender,
        age=args.age,
        speech_rate=args.speech_rate,
    )


def _bitrate(nbytes: int, seconds: Fraction) -> str:
    return f"{nbytes} bytes, {float(nbytes * 8 / seconds) if seconds else 0:.0f} bit/s"


def _carried(encoded: Encoded) -> int:
    """The FAP stream's size as every report states it (the demo, ``encode``, the benchmark): its decoder
    configuration and access units, as carried; a raw ``.fba`` adds the 4-byte end code."""
    return len(encoded.fba_config) + sum(len(u.payload) for u in encoded.fba_units)


def _frames_s(encoded: Encoded) -> Fraction:
    """A FAP stream's duration: its frames at its frame rate (a TTSI stream's: its speech)."""
    frames = encoded.table.num_frames if encoded.table else 0
    return Fraction(frames) / encoded.fps


def _report(args: argparse.Namespace, text: str) -> None:
    if not args.quiet:
        print(f"mpeg4fa: {text}", file=sys.stderr)


def _encode_table(args: argparse.Namespace, kind: str, table: FapTable) -> bytes:
    from ..vtts.encoder import encode_table, flexmux_bytes, mp4_bytes

    if kind == "ttsi":
        raise UsageError("a FAP table has no text: it cannot become a TTSI stream")
    if kind == "fba":
        result = encode_stream(table, _fba_options(args), source=display_name(args.input))
        bits = 8 * len(result.data)
        _report(
            args,
            f"{table.num_frames} frame(s), {result.planes} plane(s) ({result.intra_planes} I), "
            f"{len(result.data)} bytes, {bits / max(table.num_frames, 1):.1f} bits/frame, "
            f"{_bitrate(len(result.data), table.duration).split(', ')[1]}",
        )
        return result.data
    if args.no_fap_stream:
        raise UsageError("--no-fap-stream needs a script: a FAP table has no TTSI stream to carry instead")
    encoded = encode_table(table, _fba_options(args))
    _report(args, f"FAP stream: {table.num_frames} frames, {_bitrate(len(encoded.fba.data), table.duration)}")
    return mp4_bytes(encoded, args.fba_sample_entry) if kind == "mp4" else flexmux_bytes(encoded)


def _encode_script(args: argparse.Namespace, kind: str, data: bytes) -> bytes | None:
    from ..speech.cli_support import speak_for_cli
    from ..vtts.encoder import VttsOptions, encode_script, mp4_bytes, write_flexmux_stream

    if kind == "ttsi" and args.no_timeline:  # before any speech: the command line alone says so
        raise UsageError("--no-timeline: a raw .ttsi file never holds the timeline stream (MP4 and FlexMux do)")
    if kind == "fba" and (args.no_fap_stream or args.no_timeline):
        raise UsageError(
            f"{'--no-fap-stream' if args.no_fap_stream else '--no-timeline'} does not apply to a .fba file "
            "(it holds the FAP stream alone)"
        )
    ttsi_options = _ttsi_options(args)
    script = spoken_script(data, display_name(args.input))
    timeline = read_timeline(args.timing) if args.timing else speak_for_cli(script, args)
    if kind == "ttsi":
        return write_ttsi_file(encode_ttsi(script, timeline, ttsi_options))
    if kind == "fba":
        table = convert(script, timeline, converter_options(args)).table
        return encode_stream(table, _fba_options(args), source=display_name(args.input)).data
    options = VttsOptions(
        converter=converter_options(args),
        fba=_fba_options(args),
        ttsi=ttsi_options,
        voice=args.voice,
        rate=args.rate,
        pitch=args.pitch,
        timeline=not args.no_timeline,
    )
    encoded = encode_script(script, options, timeline)
    seconds = Fraction(timeline.duration_ms, 1000)
    ttsi_bytes = sum(len(u.payload) for u in encoded.ttsi_units)
    times = encoded.timeline_stream
    _report(
        args,
        f"{len(script.sentences)} sentence(s), {timeline.duration_ms} ms, "
        f"{encoded.table.num_frames if encoded.table else 0} frames at {encoded.fps} fps; "
        f"TTSI {_bitrate(ttsi_bytes, seconds)}; "
        f"timeline {_bitrate(times.nbytes, seconds) if times else 'not carried'}; "
        + (
            "FAP stream not carried" if args.no_fap_stream else f"FAP {_bitrate(_carried(encoded), _frames_s(encoded))}"
        ),
    )
    fap_stream = not args.no_fap_stream
    if kind == "flexmux" and str(args.output) == "-":
        # unit by unit, flushed: a pipe reader starts at once
        write_flexmux_stream(encoded, sys.stdout.buffer, fap_stream=fap_stream)
        return None
    if kind == "flexmux":
        from ..vtts.encoder import flexmux_bytes

        return flexmux_bytes(encoded, fap_stream=fap_stream)
    return mp4_bytes(encoded, args.fba_sample_entry, fap_stream=fap_stream)


def _streams_script(args: argparse.Namespace, kind: str) -> bool:
    """Whether to encode as the script arrives: a script piped in, a FlexMux stream piped out."""
    if not (kind == "flexmux" and str(args.input) == "-" and str(args.output) == "-" and not args.timing):
        return False
    if getattr(args, "from_format", None):
        return False
    from ..table.io import sniff_table

    peek = sys.stdin.buffer.peek(64)[:64] if hasattr(sys.stdin.buffer, "peek") else b""
    return not peek or sniff_table(peek) is None


def _encode_streaming(args: argparse.Namespace) -> int:
    from ..vtts.encoder import VttsOptions
    from ..vtts.stream_encoder import encode_streaming

    options = VttsOptions(
        converter=converter_options(args),
        fba=_fba_options(args),
        ttsi=_ttsi_options(args),
        voice=args.voice,
        rate=args.rate,
        pitch=args.pitch,
        timeline=not args.no_timeline,
    )
    if args.time_codes:
        raise UsageError(
            "--time-codes: a script encoded as it arrives codes its FAP stream sentence by sentence, "
            "and time codes would count from each sentence"
        )
    done = encode_streaming(
        sys.stdin.buffer, sys.stdout.buffer, options, fap_stream=not args.no_fap_stream, name=display_name(args.input)
    )
    seconds = Fraction(done.duration_ms, 1000)
    _report(
        args,
        f"streamed: {done.sentences} sentence(s), {done.duration_ms} ms, {done.frames} frames at "
        f"{options.converter.fps} fps; TTSI {_bitrate(done.ttsi_bytes, seconds)}; "
        f"timeline {_bitrate(done.timeline_bytes, seconds) if options.timeline else 'not carried'}; "
        + ("FAP stream not carried" if args.no_fap_stream else f"FAP {_bitrate(done.fba_bytes, seconds)}"),
    )
    return 0


def run(args: argparse.Namespace) -> int:
    kind = _container(args)  # before reading, so that a usage error never consumes stdin
    if _streams_script(args, kind):
        return _encode_streaming(args)
    got = read_table_input(args, parse_fps(args.fps) if args.fps is not None else 25)
    if isinstance(got, LoadedTable):
        if args.timing:
            raise UsageError("--timing times a script; IN is a FAP table (its frames are its timing)")
        refuse_converter_options(args, "IN is a FAP table (encoded as it is)", allow=("fps",))
        for note in got.notes:
            print(f"mpeg4fa: note: {note}", file=sys.stderr)
        data: bytes | None = _encode_table(args, kind, got.table)
    else:
        data = _encode_script(args, kind, got)
    if data is not None:
        write_output_bytes(args.output, data)
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "encode",
        help="script or FAP table -> MP4 / FlexMux / raw FAP or TTSI stream",
        description="Encode a script (text with <FAP ...> bookmarks: speech -> converter -> FAP stream; the "
        "text with its bookmarks -> TTSI stream; the speech's exact timing -> timeline stream) or a FAP table "
        "(FAP stream only). Deterministic to the byte. A script piped to a FlexMux stream on stdout "
        "(encode - --container flexmux -o -) is encoded as it arrives: each sentence's access units go out "
        "once the sentence is complete (at . ! ? followed by the next sentence, a blank line, or the end).",
        epilog="examples:\n  mpeg4fa encode examples/hello.txt -o hello.mp4\n"
        "  mpeg4fa encode examples/hello.txt --container flexmux -o - | mpeg4fa decode - -o -\n"
        "  ... | mpeg4fa encode - --container flexmux -o - | ...   (a piped script: encoded sentence by sentence)\n"
        "  mpeg4fa encode table.fap --fap-quant 0 -o table.fba",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_input_output(
        p, "script, or FAP table (.fap .csv .json .npz); - = stdin", "output (.mp4 .m4fx .fba .ttsi), - = stdout"
    )
    p.add_argument("--container", choices=sorted(set(CONTAINERS.values())), help="output kind (default: extension)")
    add_from_arg(p)
    p.add_argument("--timing", help="timeline JSON for a script, instead of speaking it")
    p.add_argument("-q", "--quiet", action="store_true", help="no summary on stderr")
    p.add_argument(
        "--no-fap-stream",
        action="store_true",
        help="carry the TTSI stream alone (the paper's VTTS transmission: decode with --path vtts)",
    )
    p.add_argument(
        "--fba-sample-entry",
        choices=("mp4v", "mp4s"),
        default="mp4v",
        help="MP4 sample entry of the FAP track: mp4v (mediainfo decodes the FBA object; default) or "
        "mp4s (ffmpeg copies it with -f data)",
    )
    add_script_args(p)
    g = p.add_argument_group("FAP stream (FBA)")
    g.add_argument(
        "--fap-quant",
        type=int_arg(0, 31),
        default=1,
        metavar="Q",
        help="0..31: 0 lossless, else FAP n uses step QP[n]*Q (default 1)",
    )
    g.add_argument(
        "--intra-period",
        type=int_arg(0, MAX_FRAMES),
        default=250,
        metavar="N",
        help="an I plane at least every N frames, 0 = only when needed (default 250)",
    )
    g.add_argument("--no-skip", action="store_true", help="code every frame (no skipped frames)")
    g.add_argument("--time-codes", action="store_true", help="a time code in every I plane")
    g.add_argument(
        "--start-codes",
        choices=("none", "intra", "all"),
        default="intra",
        help="plane start codes in a raw .fba (MP4/FlexMux always put one on every plane)",
    )
    g.add_argument(
        "--header",
        choices=("vos", "vo", "none"),
        default="vos",
        help="headers of a raw .fba: VOS+VO, VO only, or none (MP4/FlexMux: always VOS+VO)",
    )
    g.add_argument(
        "--mask-type", type=int_arg(1, 2), default=1, metavar="{1,2}", help="fap_mask_type for partial groups"
    )
    g.add_argument("--ranges", choices=("tight", "default"), default="tight", help="range codes sent in I planes")
    t = p.add_argument_group("TTSI stream")
    t.add_argument(
        "--prosody",
        action="store_true",
        help="also send each phoneme's symbol and duration in TTSI prosody (RECONSTRUCTED syntax: the field "
        "widths after F0_Contour_Enable are not verified; default: text and bookmarks only)",
    )
    t.add_argument("--no-prosody", action="store_true", help=argparse.SUPPRESS)  # 0.1's option: now the default
    t.add_argument(
        "--no-timeline",
        action="store_true",
        help="leave out the timeline stream (mpeg4fa's private stream of exact phoneme, word and bookmark "
        "times): a decoder then times the text with its own TTS, as the paper's receiver does",
    )
    t.add_argument("--lip-shapes", action="store_true", help="send each phoneme's viseme and position")
    t.add_argument("--language", type=language_arg, help="ISO 639 language code (default: from the voice)")
    t.add_argument("--gender", type=int_arg(0, 1), metavar="{0,1}", help="send Gender (0/1)")
    t.add_argument("--age", type=int_arg(0, 7), metavar="0..7", help="send Age")
    t.add_argument(
        "--speech-rate", type=int_arg(0, 15), metavar="0..15", help="send Speech_Rate (code r = 100 + 25 r wpm)"
    )
    file_roles(p, inputs=("input", "timing"), outputs=("output",))
    p.set_defaults(run=run)
