"""``mpeg4fa animate SCRIPT -o OUT``: the whole VTTS without bitstreams (speech timing -> converter)."""

from __future__ import annotations

import argparse
import sys

from ..converter import convert
from ..fileio import display_name, open_output, read_input_bytes
from ..interop.cli_support import add_import_args, import_for_cli, timing_format_choices
from ..table.io import FORMATS, write_table
from ..timing import read_timeline
from .options import add_script_args, converter_options, file_roles, spoken_script


def run(args: argparse.Namespace) -> int:
    script = spoken_script(read_input_bytes(args.script), display_name(args.script))
    if args.timing and args.timing_format != "mpeg4fa":
        timeline = import_for_cli(args.timing, args.timing_format, script, args)
    elif args.timing:
        timeline = read_timeline(args.timing)
    else:
        from ..speech.cli_support import synthesize_for_cli  # the engine loads only when it is needed

        synthesis = synthesize_for_cli(script, args)
        timeline = synthesis.timeline
        if args.audio:
            with open_output(args.audio) as f:
                synthesis.write_wav(f)
    result = convert(script, timeline, converter_options(args))
    for note in result.notes:
        print(f"mpeg4fa: note: {note}", file=sys.stderr)
    write_table(result.table, args.output, args.to)
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "animate",
        help="script (+ timing) -> per-frame FAP table",
        description="Run the phoneme/bookmark-to-FAP converter on a script. The timing comes from "
        "--timing (a timeline JSON, e.g. from 'mpeg4fa speak') or, without it, from the speech engine.",
        epilog="example: mpeg4fa animate examples/hello.txt --timing hello.timing.json -o hello.fap",
    )
    p.add_argument("script", help="script file, - for stdin")
    p.add_argument("-o", "--output", required=True, help="output table (.fap .csv .json .npz, - = stdout)")
    p.add_argument("--to", choices=FORMATS, default=None, help="output format when it is not given by the extension")
    p.add_argument("--timing", help="timeline JSON (mpeg4fa-timing); without it the script is spoken")
    p.add_argument(
        "--timing-format",
        choices=timing_format_choices(),
        default="mpeg4fa",
        help="what --timing is: mpeg4fa (timeline JSON, the default) or another engine's output, "
        "as for 'mpeg4fa import'",
    )
    p.add_argument("--audio", help="also write the speech as a WAV file (when the script is spoken)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress or summary on stderr")
    add_script_args(p)
    add_import_args(p)
    file_roles(p, inputs=("script", "timing"), outputs=("output", "audio"))
    p.set_defaults(run=run)
