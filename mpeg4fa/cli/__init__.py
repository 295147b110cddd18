"""The ``mpeg4fa`` command line: ``main(argv) -> int``.

Exit codes: 0 ok, 1 bad input, 2 usage, 3 conformance mismatch.  Data goes to stdout, diagnostics to
stderr; an :class:`~mpeg4fa.errors.InputError` becomes its one-line (or caret) report, never a traceback.
A command's outputs (files, and what it writes to stdout through :mod:`mpeg4fa.fileio`) appear together
when it succeeds, none when it fails (:func:`~mpeg4fa.fileio.output_group`).

SIGTERM is handled like Ctrl-C: it raises :class:`Terminated` (a KeyboardInterrupt) in the main thread, so
the same clean-up runs (speech workers killed, temporary files removed), and the exit code is 143
(128 + 15; Ctrl-C: 130).  A second SIGTERM during that clean-up is ignored; SIGKILL still ends it.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from collections.abc import Sequence
from types import FrameType

from .. import __version__
from ..errors import ConformanceMismatch, InputError, Mpeg4faError, UsageError
from ..fileio import output_group
from ..script.limits import duration_cap
from ..table.fap_table import frame_cap
from . import commands
from .options import check_file_roles

__all__ = [
    "EXIT_INPUT",
    "EXIT_INTERRUPTED",
    "EXIT_MISMATCH",
    "EXIT_OK",
    "EXIT_TERMINATED",
    "EXIT_USAGE",
    "Terminated",
    "build_parser",
    "main",
]

EXIT_OK, EXIT_INPUT, EXIT_USAGE, EXIT_MISMATCH = 0, 1, 2, 3
EXIT_INTERRUPTED = 128 + signal.SIGINT  # 130
EXIT_TERMINATED = 128 + signal.SIGTERM  # 143
# The exit code of an Mpeg4faError: that of the first class it is an instance of, else EXIT_INPUT.  A
# UsageError (exit 2) is for what the command line alone gets wrong: an option's value, a missing or
# conflicting option.  Whatever only an input can tell is an InputError naming the file (exit 1), even when
# an option asked for it: a stream, a FAP or a frame the file lacks (tests/robustness/test_hostile_containers.py).
_EXIT_CODES: tuple[tuple[type[Mpeg4faError], int], ...] = (
    (InputError, EXIT_INPUT),
    (UsageError, EXIT_USAGE),
    (ConformanceMismatch, EXIT_MISMATCH),
)

EPILOG = """\
examples:
  mpeg4fa check examples/hello.txt                      validate a script, list sentences and bookmarks
  mpeg4fa encode examples/hello.txt -o hello.mp4        speech + converter -> TTSI and FAP streams in MP4
  mpeg4fa decode hello.mp4 -o hello.fap                 the transmitted FAP stream -> FAP table
  mpeg4fa decode hello.mp4 --path vtts -o vtts.fap      TTSI + converter -> FAP table (the VTTS path)
  mpeg4fa conform hello.mp4                             do both paths agree bit for bit?
  mpeg4fa encode examples/hello.txt --container flexmux -o - | mpeg4fa decode - -o -
  mpeg4fa animate examples/hello.txt -o hello.fap --audio hello.wav
  mpeg4fa tables faps --json                            the 68 FAPs as JSON

exit codes: 0 ok, 1 bad input, 2 usage error, 3 conformance mismatch, 130 Ctrl-C, 143 SIGTERM
"""


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the main thread is, as Ctrl-C raises KeyboardInterrupt."""


def _on_sigterm(signum: int, frame: FrameType | None) -> None:
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # let the clean-up finish; SIGKILL still ends it
    raise Terminated


class _Version(argparse.Action):
    """--version: the version on stdout; on stderr which FAP-stream core runs (imported only here: the other
    commands import only the modules they need)."""

    def __call__(self, parser: argparse.ArgumentParser, *_: object) -> None:
        from ..codecs.fba.core import CORE_NAME

        print(f"mpeg4fa {__version__}")
        print(f"FAP core: {CORE_NAME}", file=sys.stderr)
        parser.exit()


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The parser of every command; given the command line ``argv``, only of the commands it needs
    (:func:`commands.names_for`: its own command's, so that only that command's modules are imported)."""
    parser = argparse.ArgumentParser(
        prog="mpeg4fa",
        description="MPEG-4 Visual Text-to-Speech: face animation parameters (FAPs) from text with bookmarks.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--version", action=_Version, nargs=0, help="show the version (on stderr: the FAP core) and exit"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    commands.register_all(sub, commands.names_for(argv))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    # The interrupt handlers span the whole run, parser building included: Ctrl-C or SIGTERM at any
    # moment after main() starts is a clean exit, never a traceback.
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _on_sigterm) if main_thread else None
    try:
        return _run(argv)
    except Terminated:
        print("mpeg4fa: terminated (SIGTERM)", file=sys.stderr)
        return EXIT_TERMINATED
    except KeyboardInterrupt:
        print("mpeg4fa: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous if previous is not None else signal.SIG_DFL)


def _run(argv: Sequence[str] | None) -> int:
    parser = build_parser(sys.argv[1:] if argv is None else argv)
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # argparse exits 2 on usage errors, 0 on --help/--version
        return int(e.code or 0)
    if not getattr(args, "run", None):
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    try:
        # --max-duration and --max-frames (cli/options.py add_max_frames_arg), where a command has them
        # and the outputs appear together, only if the command succeeds (fileio.output_group)
        with (
            duration_cap(getattr(args, "max_duration", None)),
            frame_cap(getattr(args, "max_frames", None)),
            output_group() as outputs,
        ):
            check_file_roles(args)  # an output that cannot be made, or is an input: before any work
            code = int(args.run(args))
            if code != EXIT_OK:
                outputs.discard()
            return code
    except Mpeg4faError as e:
        print(f"mpeg4fa: {e}", file=sys.stderr)
        return next((code for kind, code in _EXIT_CODES if isinstance(e, kind)), EXIT_INPUT)
    except BrokenPipeError:
        return EXIT_OK
