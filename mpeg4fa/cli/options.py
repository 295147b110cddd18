"""Command-line options shared by several commands: the input and output files (encode, decode, convert,
render), the converter's options (animate, plot, encode, render) and, with espeak-ng's, the options of the
commands that speak a script and convert it (animate, encode, render)."""

from __future__ import annotations

import argparse
from fractions import Fraction

from ..converter import Coarticulation, ConverterOptions, Transition
from ..errors import UsageError
from ..speech.cli_support import add_speech_args
from ..table.fap_table import parse_fps


def add_input_output(
    p: argparse.ArgumentParser, input_help: str, output_help: str, *, optional_input: bool = False
) -> None:
    """IN and ``-o OUT``: the file a command reads and the one it must write (the helps say what ``-`` is)."""
    p.add_argument("input", metavar="IN", nargs="?" if optional_input else None, help=input_help)
    p.add_argument("-o", "--output", metavar="OUT", required=True, help=output_help)


def add_converter_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("converter")
    g.add_argument("--fps", default="25", help="frame rate, exact: 25, 30000/1001, 29.97 (default 25)")
    g.add_argument(
        "--transition",
        choices=[t.value for t in Transition],
        default="hermite",
        help="bookmark transition function (the paper's eq. 1-4; default hermite)",
    )
    g.add_argument(
        "--lambda",
        dest="lam",
        default=None,
        help="rate of the exponential (default 1) / steepness of the logistic (default 10)",
    )
    g.add_argument("--anticipation-ms", type=int, default=80, help="viseme dominance reach before a segment")
    g.add_argument("--carryover-ms", type=int, default=60, help="viseme dominance reach after a segment")
    g.add_argument("--min-hold-ms", type=int, default=60, help="shortest viseme core (anti-jitter)")
    g.add_argument("--no-visemes", action="store_true", help="bookmark FAPs only, no FAP 1 from the phonemes")


def converter_options(args: argparse.Namespace) -> ConverterOptions:
    try:
        lam = None if args.lam is None else Fraction(args.lam)
    except (ValueError, ZeroDivisionError):
        raise UsageError(f"--lambda: expected a positive number, found {args.lam!r}") from None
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
