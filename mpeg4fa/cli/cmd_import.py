"""``mpeg4fa import FORMAT FILE -o TIMING.json``: a timing from another engine as an mpeg4fa timeline."""

from __future__ import annotations

import argparse

from ..fileio import display_name, write_output_bytes
from ..interop.cli_support import add_import_args, import_for_cli
from ..interop.importers import IMPORT_FORMATS
from ..script import read_script
from ..speech.cli_support import timeline_file_bytes
from .options import file_roles


def run(args: argparse.Namespace) -> int:
    script = read_script(args.script) if args.script else None
    timeline = import_for_cli(args.file, args.format, script, args)
    # checked against the timeline reader's caps: import never writes a timeline that mpeg4fa refuses
    write_output_bytes(args.output, timeline_file_bytes(timeline, display_name(args.file)))
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "import",
        help="timings of other engines (Polly, Azure, MBROLA, MaryTTS, Festival, Rhubarb) -> timeline",
        description="Read phoneme, viseme, word and mark times written by another speech engine or lip-sync "
        "tool and write them as an mpeg4fa timeline (the input of 'mpeg4fa animate --timing'). Marks named "
        "b0, b1, ... are the script's bookmarks in order; --script checks and pairs them. Viseme-level "
        "inputs become representative phonemes so that FAP 1 gets the converter's coarticulation.",
        epilog="example: mpeg4fa import polly hello.marks --script hello.txt -o hello.timing.json",
    )
    p.add_argument("format", metavar="FORMAT", choices=IMPORT_FORMATS, help=" | ".join(IMPORT_FORMATS))
    p.add_argument("file", metavar="FILE", help="the engine's output, - for stdin")
    p.add_argument("-o", "--output", required=True, metavar="TIMING.json", help="timeline file, - for stdout")
    p.add_argument("--script", metavar="SCRIPT", help="the script the timing was made from (pairs bookmarks)")
    add_import_args(p)
    file_roles(p, inputs=("file", "script"), outputs=("output",))
    p.set_defaults(run=run)
