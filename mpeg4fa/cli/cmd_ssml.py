"""``mpeg4fa ssml SCRIPT --for polly|azure [-o OUT.ssml]``: the SSML to send to Polly or Azure.

The script's bookmarks become marks named ``b0``, ``b1``, ... (script order), where the speech layer places
them, so that the engine's speech marks or bookmark events, read back with ``mpeg4fa import`` or
``animate --timing-format``, give every bookmark its time (``interop/ssml.py``).
"""

from __future__ import annotations

import argparse
import re

from ..fileio import write_output_bytes
from ..interop.ssml import SSML_ENGINES, script_ssml
from ..script import read_script

_LANGUAGE = re.compile(r"[A-Za-z]{2,3}(?:-[A-Za-z0-9]{1,8}){0,3}")


def _language(text: str) -> str:
    """An xml:lang value such as en-US (BCP 47 shape: a 2-3 letter language, up to 3 subtags)."""
    if _LANGUAGE.fullmatch(text) is None:
        shown = text if len(text) <= 40 else text[:40] + "..."
        raise argparse.ArgumentTypeError(f"expected a language tag such as en-US, found {shown!r}")
    return text


def run(args: argparse.Namespace) -> int:
    script = read_script(args.script)
    text = script_ssml(script, args.engine, voice=args.voice, language=args.language)
    write_output_bytes(args.output, (text + "\n").encode("utf-8"))
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "ssml",
        help="the SSML for Polly or Azure, with the script's bookmarks as marks b0, b1, ...",
        description=(
            'Write the script as one SSML document for Amazon Polly (<mark name="b0"/>) or Azure Speech\n'
            '(<bookmark mark="b0"/>): the bookmarks become marks named b0, b1, ... in script order, placed\n'
            'where mpeg4fa\'s own speech places them; <PAUSE T> becomes <break time="Tms"/>. Ask the engine\n'
            "for its speech marks (Polly: viseme, word, ssml) or its viseme and bookmark events (Azure), then\n"
            "read them back with 'mpeg4fa import' or 'mpeg4fa animate --timing-format' to animate the script."
        ),
        epilog="examples:\n  mpeg4fa ssml hello.txt --for polly -o hello.polly.ssml\n"
        "  mpeg4fa ssml hello.txt --for azure --voice en-GB-SoniaNeural --language en-GB",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("script", metavar="SCRIPT", help="script file, - for stdin")
    p.add_argument("--for", dest="engine", required=True, choices=SSML_ENGINES, help="the engine: polly or azure")
    p.add_argument("-o", "--output", default="-", metavar="OUT", help="SSML file (default: - for stdout)")
    p.add_argument(
        "--voice",
        default="en-US-JennyNeural",
        help="azure: the <voice name> (default en-US-JennyNeural; Polly takes its voice in the request)",
    )
    p.add_argument(
        "--language",
        type=_language,
        default="en-US",
        help="azure: the document's xml:lang (default en-US)",
    )
    p.set_defaults(run=run)
