"""Command-line options shared by several commands: the input and output files (encode, decode, convert,
render), the converter's options (animate, plot, encode, render) and, with espeak-ng's, the options of the
commands that speak a script and convert it (animate, encode, render)."""

from __future__ import annotations

import argparse
import os
import re
import sys
from collections.abc import Callable
from fractions import Fraction
from typing import TYPE_CHECKING

from ..errors import InputError, UsageError
from ..fileio import check_output_place, display_name, read_input_bytes
from ..numtext import NumberError, parse_integer, parse_number, shown
from ..table.fap_table import FRAME_BUDGET_BASE, FRAMES_PER_INPUT_BYTE, MAX_FRAMES, parse_fps
from ..table.io import FORMATS, read_table, read_table_bytes, sniff_table

if TYPE_CHECKING:
    from ..converter import ConverterOptions
    from ..script import Script
    from ..table.loaded import LoadedTable

# The converter, the script parser and the speech engine are imported by the functions that use them: a
# command that neither speaks nor converts (decode, inspect, encode of a table) does not load them.

# -- option types: every number given as text goes through mpeg4fa.numtext (a bad one is exit 2) --------


def _because(message: str, error: NumberError) -> str:
    return message if error.reason.startswith("expected") else f"{message}: {error.reason}"


def fps_arg(text: str) -> Fraction:
    """``--fps``: an exact frame rate (25, 30000/1001, 29.97), through the bounded number grammar."""
    try:
        return parse_fps(text)
    except UsageError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def lambda_arg(text: str) -> Fraction:
    """``--lambda``: a number or N/D in MIN_LAMBDA..MAX_LAMBDA."""
    from ..converter.convert import MAX_LAMBDA, MIN_LAMBDA

    try:
        value = parse_number(text.strip(), rational=True)
    except NumberError as e:
        raise argparse.ArgumentTypeError(_because(f"expected a positive number, found {shown(text)}", e)) from None
    if not MIN_LAMBDA <= value <= MAX_LAMBDA:
        raise argparse.ArgumentTypeError(f"expected {MIN_LAMBDA}..{MAX_LAMBDA}, found {shown(text)}")
    return value


def int_arg(low: int, high: int) -> Callable[[str], int]:
    """An option type: a whole number in ``low..high`` (at most 40 digits are read)."""

    def parse(text: str) -> int:
        try:
            value = parse_integer(text.strip())
        except NumberError as e:
            raise argparse.ArgumentTypeError(_because(f"expected a whole number, found {shown(text)}", e)) from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected {low}..{high}, found {value}")
        return value

    parse.__name__ = "integer"  # argparse names the type in its error: "invalid integer value"
    return parse


TABLE_SUFFIXES = frozenset({".fap", ".csv", ".json", ".npz"})


def add_from_arg(p: argparse.ArgumentParser) -> None:
    """``--from FORMAT``: IN is a FAP table in this format (see :func:`read_table_input`)."""
    p.add_argument(
        "--from",
        dest="from_format",
        choices=FORMATS,
        help="IN is a FAP table in this format (default: by its extension; stdin by its first bytes)",
    )


def read_table_input(args: argparse.Namespace, default_fps: Fraction | int = 25) -> LoadedTable | bytes:
    """IN (``args.input``) as a FAP table when it is one, else its bytes (a script or a stream).

    A table by ``--from``, by its extension, or, for stdin (no extension), by its first bytes
    (:func:`~mpeg4fa.table.io.sniff_table`), as ``decode`` recognises streams: a table piped into
    ``render -`` was read as a script and its numbers spoken.
    """
    from_format = getattr(args, "from_format", None)
    if from_format or os.path.splitext(str(args.input))[1].lower() in TABLE_SUFFIXES:
        return read_table(args.input, from_format, default_fps=default_fps)
    data = read_input_bytes(args.input)
    fmt = sniff_table(data) if str(args.input) == "-" else None
    if fmt is None:
        return data
    return read_table_bytes(data, fmt, display_name(args.input), default_fps=default_fps)


def spoken_script(data: bytes, source: str) -> Script:
    """IN as a script a command will speak or time: refused when it says nothing (no word, no pause),
    with a warning when nine words in ten are numbers (a FAP table given as a script?)."""
    from ..script import parse_script_bytes

    script = parse_script_bytes(data, source)
    words = script.words
    if not words and not any(s.pause_ms for s in script.sentences):
        raise InputError("the script has no words to speak (and no <PAUSE>): nothing to animate", source=source)
    if len(words) >= 8 and 10 * sum(bool(_NUMBER_WORD.fullmatch(w.text)) for w in words) >= 9 * len(words):
        print(
            f"mpeg4fa: warning: {source}: the script's words are numbers: is it a FAP table? "
            "(give it a table extension, or --from fap|csv|json|npz)",
            file=sys.stderr,
        )
    return script


_NUMBER_WORD = re.compile(r"[-+]?[\d.,/]+")


def file_roles(p: argparse.ArgumentParser, *, inputs: tuple[str, ...], outputs: tuple[str, ...]) -> None:
    """Name the arguments that are files the command reads and writes: before any work, ``main`` checks
    that each output can be made and is none of the inputs (:func:`mpeg4fa.fileio.check_output_place`)."""
    p.set_defaults(file_inputs=inputs, file_outputs=outputs)


def check_file_roles(args: argparse.Namespace) -> None:
    """The checks :func:`file_roles` asks for (a no-op for commands that write no file)."""
    inputs = [getattr(args, name, None) for name in getattr(args, "file_inputs", ())]
    seen: dict[str, str] = {}
    for name in getattr(args, "file_outputs", ()):
        path = getattr(args, name, None)
        if path is None:
            continue
        check_output_place(path, inputs)
        where = "-" if path == "-" else os.path.realpath(path)
        if where in seen and where != "-":
            raise UsageError(f"{path}: named for two outputs ({seen[where]} and --{name})")
        seen[where] = f"--{name}"


def add_input_output(
    p: argparse.ArgumentParser, input_help: str, output_help: str, *, optional_input: bool = False
) -> None:
    """IN and ``-o OUT``: the file a command reads and the one it must write (the helps say what ``-`` is),
    and ``--max-frames``."""
    p.add_argument("input", metavar="IN", nargs="?" if optional_input else None, help=input_help)
    p.add_argument("-o", "--output", metavar="OUT", required=True, help=output_help)
    add_max_frames_arg(p)


def add_max_frames_arg(p: argparse.ArgumentParser) -> None:
    """``--max-frames N``: the frame cap in place of each input's budget (the one shared definition).

    The command line applies it around the whole command (``mpeg4fa.cli.main``:
    ``fap_table.frame_cap(args.max_frames)``), so every reader and the converter see it.  Added by
    :func:`add_input_output` and :func:`add_converter_args`; a second call on the same parser does nothing.
    """
    if "--max-frames" in p._option_string_actions:
        return
    p.add_argument(
        "--max-frames",
        type=int_arg(1, MAX_FRAMES),
        metavar="N",
        help=f"the most frames an input may make (default: {FRAME_BUDGET_BASE:,} + {FRAMES_PER_INPUT_BYTE} per "
        f"input byte; at most {MAX_FRAMES:,})",
    )


def add_converter_args(p: argparse.ArgumentParser) -> None:
    from ..converter import Transition
    from ..converter.convert import EXPRESSION_SLOT_RULES, OVERSHOOT_RULES, PRESENCE_RULES
    from ..converter.visemes import MAX_REACH_MS

    add_max_frames_arg(p)
    g = p.add_argument_group("converter")
    g.add_argument("--fps", type=fps_arg, default=None, help="frame rate, exact: 25, 30000/1001, 29.97 (default 25)")
    g.add_argument(
        "--transition",
        choices=[t.value for t in Transition],
        default=None,
        help="bookmark transition function (the paper's eq. 1-4; default hermite)",
    )
    g.add_argument(
        "--lambda",
        dest="lam",
        type=lambda_arg,
        default=None,
        help="rate of the exponential (default 1) / steepness of the logistic (default 10)",
    )
    reach = int_arg(1, MAX_REACH_MS)
    g.add_argument(
        "--anticipation-ms", type=reach, default=None, help="viseme dominance reach before a segment (default 80)"
    )
    g.add_argument(
        "--carryover-ms", type=reach, default=None, help="viseme dominance reach after a segment (default 60)"
    )
    g.add_argument(
        "--min-hold-ms",
        type=int_arg(0, MAX_REACH_MS),
        default=None,
        help="shortest viseme core, anti-jitter (default 60)",
    )
    g.add_argument("--no-visemes", action="store_true", help="bookmark FAPs only, no FAP 1 from the phonemes")
    g.add_argument(
        "--overshoot",
        choices=OVERSHOOT_RULES,
        default=None,
        help="limit: an interrupted Hermite transition keeps its slope but stays within its start and target "
        "plus 1/8 of the largest displacement; "
        "allow: the paper's curve as it is, the rule of 0.1.0 and streams without the m4fa key (default limit)",
    )
    g.add_argument(
        "--expression-slots",
        choices=EXPRESSION_SLOT_RULES,
        default=None,
        help="fade: FAP 2 expressions entering and leaving its two slots fade over 200 ms; "
        "rank: each frame's two strongest, the rule of 0.1.0 (default fade)",
    )
    g.add_argument(
        "--presence",
        choices=PRESENCE_RULES,
        default=None,
        help="first-use: a bookmark-driven FAP enters the mask at its first bookmark, as a receiver that "
        "has not seen the rest of the script can follow (streaming); script: every FAP the script drives "
        "from frame 0, the rule of 0.1.0 and of streams without the m4fa key (default first-use)",
    )


# The converter options' defaults: None in the parser, so that an option given can be told from one not
# given (a table input refuses them: it is not converted).
_CONVERTER_DEFAULTS = {
    "fps": "25",
    "transition": "hermite",
    "anticipation_ms": 80,
    "carryover_ms": 60,
    "min_hold_ms": 60,
    "overshoot": "limit",
    "expression_slots": "fade",
    "presence": "first-use",
}
_CONVERTER_FLAGS = {
    "fps": "--fps",
    "transition": "--transition",
    "lam": "--lambda",
    "anticipation_ms": "--anticipation-ms",
}
_CONVERTER_FLAGS |= {"carryover_ms": "--carryover-ms", "min_hold_ms": "--min-hold-ms", "no_visemes": "--no-visemes"}
_CONVERTER_FLAGS |= {"overshoot": "--overshoot", "expression_slots": "--expression-slots", "presence": "--presence"}


def refuse_converter_options(args: argparse.Namespace, why: str, *, allow: tuple[str, ...] = ()) -> None:
    """A UsageError naming the converter options given when they cannot apply (``why``: the input's kind)."""
    given = [flag for dest, flag in _CONVERTER_FLAGS.items() if dest not in allow and getattr(args, dest, None)]
    if given:
        raise UsageError(f"{', '.join(given)}: {why}, so converter options do not apply")


def _converter_value(args: argparse.Namespace, dest: str) -> object:
    value = getattr(args, dest)
    return _CONVERTER_DEFAULTS[dest] if value is None else value


def converter_options(args: argparse.Namespace) -> ConverterOptions:
    from ..converter import Coarticulation, ConverterOptions, Transition

    lam = args.lam  # a Fraction from lambda_arg (or None)
    reaches = [_converter_value(args, d) for d in ("anticipation_ms", "carryover_ms", "min_hold_ms")]
    try:
        coart = Coarticulation(*reaches)  # type: ignore[arg-type]
    except ValueError as e:
        raise UsageError(str(e)) from None
    return ConverterOptions(
        fps=parse_fps(_converter_value(args, "fps")),  # type: ignore[arg-type]
        transition=Transition(_converter_value(args, "transition")),
        lam=lam,
        coarticulation=coart,
        visemes=not args.no_visemes,
        overshoot=str(_converter_value(args, "overshoot")),
        expression_slots=str(_converter_value(args, "expression_slots")),
        presence=str(_converter_value(args, "presence")),
    )


def add_script_args(p: argparse.ArgumentParser) -> None:
    """The options of a command that speaks a script and converts it: the groups "speech (espeak-ng)" and
    "converter"."""
    from ..speech.cli_support import add_speech_args

    add_speech_args(p)
    add_converter_args(p)
