"""``mpeg4fa speak SCRIPT -o TIMING.json [--audio OUT.wav]``: speak a script with espeak-ng."""

from __future__ import annotations

import argparse

from ..errors import UsageError
from ..fileio import display_name, open_output, read_input_bytes, write_output_bytes
from ..speech.cli_support import add_speech_args, synthesize_for_cli, timeline_file_bytes
from .options import file_roles, spoken_script


def run(args: argparse.Namespace) -> int:
    if args.output == "-" and args.audio == "-":
        raise UsageError("only one of -o and --audio can be - (stdout)")
    script = spoken_script(read_input_bytes(args.script), display_name(args.script))
    result = synthesize_for_cli(script, args)
    write_output_bytes(args.output, timeline_file_bytes(result.timeline, script.source))
    if args.audio:
        with open_output(args.audio) as f:  # sentence by sentence: pauses are never held as samples
            result.write_wav(f)
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "speak",
        help="speak a script with espeak-ng: its timeline (phonemes, words, bookmarks) and audio",
        description="Synthesise a script with espeak-ng, one sentence per worker process, and write the "
        "timeline (JSON: phonemes with IPA and mnemonic, words, a time for every bookmark) and optionally "
        "the speech as 16-bit mono WAV. The same script and options always give the same bytes.",
        epilog="example: mpeg4fa speak examples/hello.txt -o hello.timing.json --audio hello.wav --voice de",
    )
    p.add_argument("script", help="script file (UTF-8), - for stdin")
    p.add_argument("-o", "--output", required=True, metavar="TIMING.json", help="timeline file, - for stdout")
    p.add_argument("--audio", metavar="OUT.wav", help="also write the speech as WAV (- for stdout)")
    add_speech_args(p)
    p.add_argument("-q", "--quiet", action="store_true", help="no progress and no summary on stderr")
    file_roles(p, inputs=("script",), outputs=("output", "audio"))
    p.set_defaults(run=run)
