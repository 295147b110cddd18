"""Command-line options shared by several commands: the input and output files (encode, decode, convert,
render), the converter's options (animate, plot, encode, render) and, with espeak-ng's, the options of the
commands that speak a script and convert it (animate, encode, render)."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from fractions import Fraction

from ..converter import Coarticulation, ConverterOptions, Transition
from ..converter.convert import MAX_LAMBDA, MIN_LAMBDA
from ..converter.visemes import MAX_REACH_MS
from ..errors import UsageError
from ..numtext import NumberError, parse_integer, parse_number, shown
from ..speech.cli_support import add_speech_args
from ..table.fap_table import FRAME_BUDGET_BASE, FRAMES_PER_INPUT_BYTE, MAX_FRAMES, parse_fps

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
    add_max_frames_arg(p)
    g = p.add_argument_group("converter")
    g.add_argument("--fps", type=fps_arg, default="25", help="frame rate, exact: 25, 30000/1001, 29.97 (default 25)")
    g.add_argument(
        "--transition",
        choices=[t.value for t in Transition],
        default="hermite",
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
    g.add_argument("--anticipation-ms", type=reach, default=80, help="viseme dominance reach before a segment")
    g.add_argument("--carryover-ms", type=reach, default=60, help="viseme dominance reach after a segment")
    g.add_argument(
        "--min-hold-ms", type=int_arg(0, MAX_REACH_MS), default=60, help="shortest viseme core (anti-jitter)"
    )
    g.add_argument("--no-visemes", action="store_true", help="bookmark FAPs only, no FAP 1 from the phonemes")


def converter_options(args: argparse.Namespace) -> ConverterOptions:
    lam = args.lam  # a Fraction from lambda_arg (or None)
    try:
        coart = Coarticulation(args.anticipation_ms, args.carryover_ms, args.min_hold_ms)
    except ValueError as e:
        raise UsageError(str(e)) from None
    return ConverterOptions(
        fps=parse_fps(args.fps),
        transition=Transition(args.transition),
        lam=lam,
        coarticulation=coart,
        visemes=not args.no_visemes,
    )


def add_script_args(p: argparse.ArgumentParser) -> None:
    """The options of a command that speaks a script and converts it: the groups "speech (espeak-ng)" and
    "converter"."""
    add_speech_args(p)
    add_converter_args(p)
