"""``mpeg4fa convert``: convert a FAP table between .fap, .csv, .json and .npz."""

from __future__ import annotations

import argparse
import sys

from ..errors import UsageError
from ..interop.cli_support import (
    add_table_output_args,
    check_table_output_args,
    transform_table,
    write_interop_output,
)
from ..table.fap_table import parse_fps
from ..table.io import FORMATS, FRAME_NUMBER_MODES, format_for, read_table, write_table
from .options import add_input_output, file_roles, fps_arg


def run(args: argparse.Namespace) -> int:
    # Resolve both formats and the rate first, so that a usage error never consumes stdin.
    source = format_for(args.input, args.from_format)
    target = format_for(args.output, args.to_format) if args.visemes is None else None
    check_table_output_args(args, target)
    default_fps = parse_fps(args.fps) if args.fps is not None else 25
    if args.frame_numbers != "auto" and source != "fap":
        raise UsageError("--frame-numbers applies to .fap input only")
    loaded = read_table(args.input, source, default_fps=default_fps, frame_numbers=args.frame_numbers)
    for note in loaded.notes:
        print(f"mpeg4fa: note: {note}", file=sys.stderr)
    table = transform_table(loaded.table, args)
    name = args.name if args.name is not None else loaded.name
    if not write_interop_output(table, args, name):
        write_table(table, args.output, target, name=name)
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "convert",
        help="convert a FAP table between .fap, .csv, .json and .npz",
        description=(
            "Convert a FAP table. Formats come from the file extensions (.fap .csv .json .npz); "
            "- is stdin/stdout, and then --from/--to are required. The .fap reader accepts the known "
            "variants and reports each interpretation it makes as a note on stderr; the .fap writer "
            "always writes one canonical form."
        ),
    )
    add_input_output(p, "input file, or - for stdin", "output file, or - for stdout")
    p.add_argument("--from", dest="from_format", choices=FORMATS, help="input format (default: from IN's extension)")
    p.add_argument("--to", dest="to_format", choices=FORMATS, help="output format (default: from OUT's extension)")
    p.add_argument(
        "--fps", type=fps_arg, metavar="F", help="frame rate for inputs that give none (default 25), e.g. 30000/1001"
    )
    p.add_argument("--name", metavar="NAME", help="name in the .fap header (default: the input's, else mpeg4fa)")
    p.add_argument(
        "--frame-numbers",
        choices=FRAME_NUMBER_MODES,
        default="auto",
        help=".fap input: frame numbers from 0 (index0), from 1 (index1), millisecond timestamps (ms), "
        "or detect (auto, the default)",
    )
    add_table_output_args(p)
    file_roles(p, inputs=("input",), outputs=("output",))
    p.set_defaults(run=run)
