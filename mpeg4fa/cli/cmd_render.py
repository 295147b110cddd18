"""``mpeg4fa render IN -o OUT``: draw the animated face (and, in an MP4, play its speech).

IN is a FAP table (.fap .csv .json .npz), an MP4 / FlexMux / raw .fba stream (recognised by its first
bytes), or a script, which is spoken (or timed by ``--timing``) and converted first.  OUT's extension picks
the picture: ``.png`` one frame (``--frame N``) or a contact sheet (``--sheet``), ``.apng`` or ``.gif`` an
animation, ``.mp4`` a video with the speech muxed in (needs ffmpeg), ``.html`` a self-contained page that
plays the face with its speech and script in a browser (``render/html.py``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InputError, UsageError
from ..fileio import display_name, open_output, read_input_bytes, write_output_bytes
from ..speech.wav import check_wav
from ..table.fap_table import MAX_FRAMES, FapTable, parse_fps
from ..table.loaded import LoadedTable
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

if TYPE_CHECKING:
    from ..render.animate import Sound
    from ..render.html import Transcript
    from ..script.parser import Script
    from ..timing.timeline import Timeline

OUTPUTS = ("png", "apng", "gif", "mp4", "html")


def _note(args: argparse.Namespace, text: str) -> None:
    if not args.quiet:
        print(f"mpeg4fa: {text}", file=sys.stderr)


def _output_kind(args: argparse.Namespace) -> str:
    if args.to:
        return str(args.to)
    ext = Path(str(args.output)).suffix.lower().lstrip(".")
    if ext not in OUTPUTS:
        raise UsageError(
            f"cannot tell the picture kind of {args.output!r} from its extension "
            f"(expected .png, .apng, .gif, .mp4 or .html, or give --to)"
        )
    return ext


def _from_stream(
    data: bytes, kind: str, args: argparse.Namespace, want_audio: bool, want_text: bool
) -> tuple[FapTable, Sound | None, Transcript | None]:
    from ..codecs.fba import decode
    from ..vtts.decoder import demux, fap_path, vtts_path

    source = display_name(args.input)
    if kind == "fba":
        if args.path == "vtts":
            raise InputError("a raw FAP stream has no TTSI stream: only --path fap renders it", source=source)
        return decode(data, source=source).table, None, None
    if kind == "ttsi":
        raise InputError(
            "a raw TTSI stream: render its MP4, or decode it first "
            "(mpeg4fa decode IN --path vtts -o OUT.fap) and render the table",
            source=source,
        )
    demuxed = demux(data, source)
    fap = fap_path(demuxed) if demuxed.fba_config is not None else None
    path = args.path or ("fap" if fap is not None else "vtts")
    if path == "fap" and fap is None:
        raise InputError("the container has no FAP stream: render it with --path vtts", source=source)
    speech = want_audio and demuxed.ttsi_config is not None
    if path == "fap" and not speech and not (want_text and demuxed.ttsi_config is not None):
        assert fap is not None
        return fap.table, None, None
    voice = None if args.voice is None else str(args.voice)
    result = vtts_path(demuxed, fap=fap, voice=voice, audio=speech)
    for note in result.notes:
        _note(args, note)
    wav = result.synthesis if speech else None
    text = _transcript(result.script, result.timeline) if want_text else None
    if path == "fap":
        assert fap is not None
        return fap.table, wav, text
    return result.table, wav, text


def _transcript(script: Script, timeline: Timeline) -> Transcript:
    from ..render.html import transcript

    return transcript(script, timeline)


def _from_script(
    data: bytes, args: argparse.Namespace, want_text: bool
) -> tuple[FapTable, Sound | None, Transcript | None]:
    from ..converter import convert

    if args.path is not None:
        raise UsageError("--path is for MP4 / FlexMux input; a script is spoken and converted")
    script = spoken_script(data, display_name(args.input))
    wav: Sound | None = None
    if args.timing:
        from ..timing import read_timeline

        timeline = read_timeline(args.timing)
    else:
        from ..speech import DEFAULT_VOICE
        from ..speech.cli_support import synthesize_for_cli

        if args.voice is None:
            args.voice = DEFAULT_VOICE
        synthesis = synthesize_for_cli(script, args)
        timeline, wav = synthesis.timeline, synthesis
    result = convert(script, timeline, converter_options(args))
    for note in result.notes:
        _note(args, f"note: {note}")
    return result.table, wav, _transcript(script, timeline) if want_text else None


def load_input(
    args: argparse.Namespace, want_audio: bool, want_text: bool = False
) -> tuple[FapTable, Sound | None, Transcript | None]:
    """The table to draw, the speech that goes with it and (``want_text``) the script with its times
    (None: none, or not wanted)."""
    from ..codecs import sniff
    from ..systems import container_kind

    got = read_table_input(args)
    if isinstance(got, LoadedTable):
        if args.path is not None:
            raise UsageError("--path is for MP4 / FlexMux input, not for a FAP table")
        if args.timing:
            raise UsageError("--timing times a script; IN is a FAP table (its frames are its timing)")
        refuse_converter_options(args, "IN is a FAP table (it is drawn as it is)")
        return got.table, None, None
    data = got
    kind = container_kind(data) or sniff(data)
    if kind is not None:
        refuse_converter_options(args, "IN is a stream (decoded with the encoder's parameters)")
        return _from_stream(data, kind, args, want_audio, want_text)
    return _from_script(data, args, want_text)


def _size(args: argparse.Namespace, default: int) -> int:
    size = int(args.size) if args.size is not None else default
    if not 16 <= size <= 4096:
        raise UsageError(f"--size must be 16..4096 px, got {size}")
    return size


def run(args: argparse.Namespace) -> int:
    kind = _output_kind(args)
    if args.sheet:
        from ..render.animate import png_bytes
        from ..render.sheet import contact_sheet

        if args.input is not None:
            raise UsageError("--sheet draws the built-in poses: give no IN")
        if kind != "png":
            raise UsageError("a contact sheet is a .png")
        write_output_bytes(args.output, png_bytes(contact_sheet(args.sheet, _size(args, 256))))
        return 0
    if args.input is None:
        raise UsageError("give IN (a FAP table, an MP4 / .fba stream or a script), or --sheet")
    size = _size(args, 512)
    max_fps = parse_fps(args.max_fps) if args.max_fps is not None else None
    from ..render import animate  # Pillow is needed from here on: fail before any speech is synthesised

    ffmpeg = animate.find_ffmpeg() if kind == "mp4" else None
    if kind == "mp4" and ffmpeg is None:
        raise UsageError(
            "writing MP4 needs ffmpeg, and there is none on this machine (PATH): install it "
            "(Debian/Ubuntu: apt-get install ffmpeg) or write .gif or .apng instead"
        )
    sounded = kind in ("mp4", "html")
    want_audio = sounded and not args.mute and args.audio is None
    user_wav = None
    if args.audio is not None and sounded and not args.mute:  # checked before any speech or drawing
        user_wav = read_input_bytes(args.audio)
        check_wav(user_wav, display_name(args.audio))
    table, wav, text = load_input(args, want_audio, want_text=kind == "html")
    if table.num_frames == 0:  # what IN holds, not the command line: bad input (exit 1)
        raise InputError("the table has no frames to draw", source=display_name(args.input))
    if user_wav is not None:
        wav = user_wav
    progress = None if args.quiet else animate.FrameProgress(sys.stderr)

    if kind == "png":
        if args.frame >= table.num_frames:
            raise InputError(
                f"--frame {args.frame} is past the table's last frame, {table.num_frames - 1}",
                source=display_name(args.input),
            )
        (image,) = animate.render_frames(table, size, [args.frame])
        write_output_bytes(args.output, animate.png_bytes(image))
        _note(
            args,
            f"frame {args.frame} of {table.num_frames} ({float(table.frame_time(args.frame)):.3f} s), "
            f"{size}x{size} -> {display_name(args.output)}",
        )
        return 0
    if kind == "html":
        from ..render.html import player_html

        if args.mute:
            wav = None
        page = player_html(table, size, wav, text, title=f"mpeg4fa: {display_name(args.input)}").encode("utf-8")
        sound = "with the speech" if wav is not None else "without sound (no speech for this input)"
        script = "and its script" if text is not None else "no script text"
        _note(args, f"{table.num_frames} frames at {table.fps} fps, {size}x{size}, {sound}, {script}")
        write_output_bytes(args.output, page)
        _note(args, f"{len(page)} bytes -> {display_name(args.output)}")
        return 0
    if kind == "mp4":
        plan = animate.plan_frames(table, max_fps)
        codec, _ = animate.video_codec(ffmpeg or "ffmpeg")
        sound = "with the speech" if wav is not None else "without sound (no speech for this input)"
        if args.mute:
            sound = "without sound (--mute)"
        _note(args, f"{len(plan.indices)} frames at {plan.fps} fps, {size}x{size}, {codec}, {sound}")
        with open_output(args.output) as f:
            written = animate.write_mp4(f, table, size, wav, max_fps, progress=progress, ffmpeg=ffmpeg)
    else:
        limit = animate.DEFAULT_MAX_FPS if max_fps is None else max_fps
        plan = animate.plan_frames(table, min(limit, animate.GIF_MAX_FPS) if kind == "gif" else limit)
        _note(args, f"{len(plan.indices)} frames at {plan.fps} fps, {size}x{size}, {kind.upper()}")
        write = animate.write_gif if kind == "gif" else animate.write_apng
        with open_output(args.output) as f:  # frame by frame, as they are drawn
            written = write(f, table, size, limit, progress=progress)
    _note(args, f"{written} bytes -> {display_name(args.output)}")
    return 0


def _max_fps(text: str) -> str:
    try:
        parse_fps(text)
    except UsageError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return text


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "render",
        help="draw the animated face: PNG, GIF, APNG, MP4 with the speech, or an HTML player (needs the render extra)",
        description="Draw the face that the FAPs animate (a 2-D MPEG-4 face model, spec_notes.md 'Face renderer').\n"
        "IN: a FAP table, an MP4 / FlexMux / .fba stream, or a script (spoken with espeak-ng, or timed by\n"
        "--timing). OUT: .png (one frame, or a --sheet), .apng / .gif (animation), .mp4 (video with the\n"
        "speech; needs ffmpeg), .html (a self-contained page that plays the face, its speech and its script in a\n"
        "browser). FAP 1 and FAP 2 are drawn through the interop viseme / expression tables.",
        epilog="examples:\n  mpeg4fa render examples/hello.txt -o hello.mp4\n"
        "  mpeg4fa render hello.fap -o hello.gif --size 256 --max-fps 12.5\n"
        "  mpeg4fa render hello.mp4 --path vtts -o vtts.apng\n"
        "  mpeg4fa render hello.fap --frame 100 -o frame100.png\n"
        "  mpeg4fa render hello.mp4 -o hello.html\n"
        "  mpeg4fa render --sheet visemes -o visemes.png",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_input_output(
        p,
        "FAP table, MP4 / FlexMux / .fba stream, or script; - = stdin",
        ".png, .apng, .gif, .mp4 or .html (- = stdout with --to)",
        optional_input=True,
    )
    p.add_argument("--to", choices=OUTPUTS, help="picture kind (default: from OUT's extension)")
    p.add_argument(
        "--sheet",
        choices=("visemes", "expressions"),
        help="a contact sheet of the 14 visemes (and sil) or the 6 expressions at full intensity",
    )
    p.add_argument(
        "--size",
        type=int_arg(16, 4096),
        metavar="PX",
        help="image side in px, 16..4096 (default 512; sheets: 256 per face)",
    )
    p.add_argument(
        "--frame",
        type=int_arg(0, MAX_FRAMES - 1),
        default=0,
        metavar="N",
        help="for .png: the table frame to draw (default 0)",
    )
    p.add_argument(
        "--max-fps",
        type=_max_fps,
        metavar="F",
        help="show at most F frames a second, every k-th frame (default 25 for .gif/.apng; MP4: all)",
    )
    p.add_argument(
        "--path",
        choices=("fap", "vtts"),
        help="for MP4 / FlexMux input: the FAP stream (default) or the VTTS path (TTSI + converter)",
    )
    p.add_argument("--timing", metavar="JSON", help="for a script: a timeline JSON instead of speaking it")
    add_from_arg(p)
    p.add_argument(
        "--audio",
        metavar="WAV",
        help="for .mp4 and .html: this WAV as the sound (default: the speech of a script or of the stream's TTSI)",
    )
    p.add_argument("--mute", action="store_true", help="for .mp4 and .html: no sound track")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress or notes on stderr")
    add_script_args(p)
    file_roles(p, inputs=("input", "timing", "audio"), outputs=("output",))
    p.set_defaults(run=run, voice=None)
