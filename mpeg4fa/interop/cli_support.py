"""Command-line glue for ``import``, ``animate --timing-format`` and ``convert``'s interop options.

Kept here so that the commands stay small: they add these arguments and call these functions.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING

from ..errors import UsageError
from ..fileio import write_output_bytes
from ..numtext import NumberError, parse_integer, shown
from .fapdialects import FAP_DIALECTS, dialect_losses, write_fap_dialect
from .visemesets import WEIGHT_SETS, weights_csv_bytes

if TYPE_CHECKING:
    from ..script import Script
    from ..table.fap_table import FapTable
    from ..timing.timeline import Timeline
    from .importers import ImportOptions

# The importers, the expansions and the timeline are imported where they are used: ``decode`` and ``convert``
# add the table options from here on every run, and only ``import`` and ``animate`` read foreign timing.

__all__ = [
    "add_import_args",
    "add_table_output_args",
    "check_table_output_args",
    "import_for_cli",
    "import_options",
    "transform_table",
    "write_interop_output",
]


def _ms(low: int, high: int) -> Callable[[str], int]:
    """An option type: whole milliseconds in ``low..high``, through the bounded number grammar (as
    ``mpeg4fa.cli.options.int_arg``, which this package may not import: the command line imports it)."""

    def parse(text: str) -> int:
        try:
            value = parse_integer(text.strip())
        except NumberError as e:
            raise argparse.ArgumentTypeError(f"expected whole milliseconds, found {shown(text)}: {e.reason}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected {low}..{high}, found {value}")
        return value

    return parse


def add_import_args(p: argparse.ArgumentParser) -> None:
    """Options of foreign-timing import (shared by ``import`` and ``animate``)."""
    from ..timing.timeline import MAX_DURATION_MS
    from .importers import DEFAULT_TAIL_MS
    from .importers._common import MAX_TAIL_MS
    from .phonesets import PHONE_SETS

    g = p.add_argument_group("timing import")
    g.add_argument(
        "--audio-duration-ms",
        type=_ms(0, MAX_DURATION_MS),
        default=None,
        metavar="MS",
        help="the audio's duration: ends the last viseme of files with start times only "
        "(default: last event + --tail-ms)",
    )
    g.add_argument(
        "--tail-ms",
        type=_ms(0, MAX_TAIL_MS),
        default=DEFAULT_TAIL_MS,
        metavar="MS",
        help=f"how long the last event of a start-times-only file lasts (default {DEFAULT_TAIL_MS})",
    )
    g.add_argument(
        "--phone-set",
        choices=PHONE_SETS,
        default=None,
        help="phone names of mbrola/marytts (default sampa) and festival (default arpabet) input",
    )
    g.add_argument(
        "--drop-pauses-over-ms",
        type=_ms(1, MAX_DURATION_MS),
        default=None,
        metavar="MS",
        help="remove pauses longer than MS and move later times earlier (MaryTTS phantom pause)",
    )


def import_options(args: argparse.Namespace) -> ImportOptions:
    from .importers import ImportOptions

    return ImportOptions(
        duration_ms=args.audio_duration_ms,
        tail_ms=args.tail_ms,
        phone_set=args.phone_set,
        drop_pauses_over_ms=args.drop_pauses_over_ms,
    )


def import_for_cli(path: str, format: str, script: Script | None, args: argparse.Namespace) -> Timeline:
    """Import ``path``; notes go to stderr as ``mpeg4fa: note: ...``."""
    from .importers import read_timing

    result = read_timing(path, format, script=script, options=import_options(args))
    for note in result.notes:
        print(f"mpeg4fa: note: {note}", file=sys.stderr)
    return result.timeline


def add_table_output_args(p: argparse.ArgumentParser) -> None:
    """``convert``'s options for players and engines."""
    g = p.add_argument_group("players and engines")
    g.add_argument(
        "--expand-visemes",
        action="store_true",
        help="write FAP 1 as low-level FAPs 3-18, 51-60 and the tongue's 44-46 (for players that ignore FAP 1)",
    )
    g.add_argument(
        "--expand-expressions",
        action="store_true",
        help="write FAP 2 as low-level FAPs (for players that ignore FAP 2)",
    )
    g.add_argument(
        "--fap-dialect",
        choices=FAP_DIALECTS,
        default="standard",
        help=".fap output as a player reads it: standard (default), xface, greta (69 flags, single FAP 1/2 values)",
    )
    g.add_argument(
        "--visemes",
        choices=WEIGHT_SETS,
        default=None,
        metavar="SET",
        help="write per-frame weights of a viseme set instead of a table: " + ", ".join(WEIGHT_SETS) + " (CSV)",
    )


def check_table_output_args(args: argparse.Namespace, target: str | None) -> None:
    """Usage errors before any input is read (``target``: the table format, None with --visemes)."""
    if args.fap_dialect != "standard" and (args.visemes is not None or target != "fap"):
        raise UsageError("--fap-dialect applies to .fap output only")


def transform_table(table: FapTable, args: argparse.Namespace) -> FapTable:
    """--expand-visemes, then --expand-expressions (each adds to low-level values already present)."""
    from .expand import expand_expressions, expand_visemes

    if args.expand_visemes:
        table = expand_visemes(table)
    if args.expand_expressions:
        table = expand_expressions(table)
    return table


def write_interop_output(table: FapTable, args: argparse.Namespace, name: str | None) -> bool:
    """Write the weights CSV or a .fap dialect; False when the ordinary table writer should run."""
    if args.visemes is not None:
        write_output_bytes(args.output, weights_csv_bytes(table, args.visemes))
        return True
    if args.fap_dialect == "standard":
        return False
    for loss in dialect_losses(table, args.fap_dialect):
        print(f"mpeg4fa: note: {loss}", file=sys.stderr)
    text = write_fap_dialect(table, args.fap_dialect, name if name is not None else "mpeg4fa")
    write_output_bytes(args.output, text.encode("utf-8"))
    return True


def timing_format_choices() -> tuple[str, ...]:
    """``--timing-format`` values: the project's timeline JSON and every importer."""
    from .importers import IMPORT_FORMATS

    return ("mpeg4fa", *IMPORT_FORMATS)
