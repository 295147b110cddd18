"""``mpeg4fa conform``: does the face driven by the text equal the transmitted one?

``conform FILE`` decodes both paths and compares every frame and FAP field (exit 0 identical, 3 not);
``--tolerance V`` accepts a largest value error up to V and reports the largest timing offset (for a
decoder whose TTS differs from the encoder's).  ``conform --suite SUITE.json`` runs a suite of vectors
with MD5s and prints a table (exit 3 when any vector fails).
"""

from __future__ import annotations

import argparse
import sys

from ..conformance.external import DEFAULT_TIMEOUT_S
from ..errors import ConformanceMismatch, InputError, UsageError
from ..fileio import display_name, read_input_bytes
from ..speech.cli_support import add_max_duration_arg
from .cmd_decode import input_kind
from .options import add_max_frames_arg, int_arg


def _one(args: argparse.Namespace) -> int:
    from ..conformance import decode_paths

    source = display_name(args.file)
    data = read_input_bytes(args.file)
    input_kind(data, source, None)
    decoded = decode_paths(data, source, speech=not args.no_speech)
    for note in decoded.notes:
        print(f"mpeg4fa: note: {note}", file=sys.stderr)
    c = decoded.comparison
    if c is None or decoded.fap_md5 is None or decoded.vtts_md5 is None:
        missing = "FAP (FBA) stream: no FAP path" if decoded.fap_md5 is None else "TTSI stream: no VTTS path"
        raise InputError(f"conform compares the two decoding paths, and the input has no {missing}", source=source)
    print(f"fap path  md5 {decoded.fap_md5}")
    timed = "timed by its timeline stream" if decoded.carried else "timed by the decoder's TTS"
    print(f"vtts path md5 {decoded.vtts_md5} ({timed})")
    print(c.report())
    if decoded.carried and decoded.vtts_tts_table is not None and decoded.fap_table is not None:
        from ..conformance import compare_tables

        own = compare_tables(decoded.fap_table, decoded.vtts_tts_table)  # another TTS may differ: information
        print(f"vtts path md5 {decoded.vtts_tts_md5} (timed by the decoder's TTS): {own.report()}")
    if c.identical:
        return 0
    if args.tolerance is not None and c.frames[0] == c.frames[1] and c.max_value_error <= args.tolerance:
        print(f"within tolerance {args.tolerance}")
        return 0
    raise ConformanceMismatch(f"{source}: the VTTS path differs from the FAP path")


def _suite(args: argparse.Namespace) -> int:
    from ..conformance import Result, load_suite, run_suite, save_suite
    from ..conformance.suite import update_suite

    if args.decoder is not None and args.update:
        raise UsageError("--update rewrites the suite from mpeg4fa's own decoder: not with --decoder")
    suite = load_suite(args.suite)
    if args.update:
        log: list[str] = []
        updated = update_suite(suite, speech=not args.no_speech, log=log)
        save_suite(updated)
        for line in log:
            print(f"UPDATED {line}")
        print(f"{len(log)} vector(s) of {suite.name} changed" if log else f"{suite.name}: nothing changed")
        return 0
    if args.decoder is not None:
        from ..conformance.external import decoder_command, run_suite_with

        command = decoder_command(args.decoder)
        outcomes = run_suite_with(suite, command, args.k, args.decoder_path, args.decoder_timeout)
    else:
        outcomes = run_suite(suite, args.k, speech=not args.no_speech)
    if not outcomes:
        raise InputError(f"no vector of {suite.name} matches -k {args.k!r}", source=display_name(args.suite))
    width = max(len(o.vector.name) for o in outcomes)
    print(f"suite {suite.name}: {len(outcomes)} vector(s)")
    print(f"{'vector'.ljust(width)}  {'result':<13}  {'time':>6}  features")
    for o in outcomes:
        print(f"{o.vector.name.ljust(width)}  {o.result.value:<13}  {o.seconds:5.2f}s  {', '.join(o.vector.features)}")
        if o.message:
            print(f"{''.ljust(width)}  {o.message}")
    counts = {r: sum(1 for o in outcomes if o.result is r) for r in Result}
    print(", ".join(f"{n} {r.value}" for r, n in counts.items() if n))
    if counts[Result.FAIL] or counts[Result.ERROR]:
        raise ConformanceMismatch(f"{suite.name}: {counts[Result.FAIL]} failed, {counts[Result.ERROR]} error(s)")
    return 0


def run(args: argparse.Namespace) -> int:
    if (args.file is None) == (args.suite is None):
        raise UsageError("give either FILE or --suite SUITE.json")
    if args.decoder is not None and args.suite is None:
        raise UsageError("--decoder runs a suite: give --suite SUITE.json")
    return _suite(args) if args.suite else _one(args)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "conform",
        help="check that the VTTS path equals the FAP path, or run a conformance suite",
        description="Decode both paths and compare every frame and FAP field (exit 0 identical, 3 mismatch), "
        "or run a conformance suite of vectors with MD5s.",
        epilog="examples:\n  mpeg4fa conform examples/out/hello.mp4\n"
        "  mpeg4fa conform --suite conformance/suites/mpeg4fa-vtts.json -k silence\n"
        "  mpeg4fa conform --suite conformance/suites/mpeg4fa-fap.json --decoder 'mydec {input} -o {output}'",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("file", nargs="?", help="an MP4 file or FlexMux stream with both streams")
    p.add_argument("--suite", help="a suite JSON file")
    p.add_argument("-k", metavar="PATTERN", help="only the vectors whose name contains PATTERN")
    p.add_argument(
        "--tolerance",
        type=int_arg(0, 1 << 32),  # FAP values are 32-bit: no error is larger
        metavar="V",
        help="accept a largest value error up to V (FILE mode)",
    )
    p.add_argument(
        "--no-speech", action="store_true", help="never run espeak-ng (vectors without prosody are then not supported)"
    )
    p.add_argument("--update", action="store_true", help="rewrite the suite's MD5s from this decoder, loudly")
    g = p.add_argument_group("another decoder (--suite)")
    g.add_argument(
        "--decoder",
        metavar="CMD",
        help="run this command on every vector instead of mpeg4fa: {input} is the vector, {output} the .fap it "
        "must write as canonical text (conformance/README.md); e.g. 'mydec {input} -o {output}'",
    )
    g.add_argument(
        "--decoder-path",
        choices=("fap", "vtts", "vtts_tts"),
        default="fap",
        help="which expected MD5 the decoder's output is compared with (default fap)",
    )
    g.add_argument(
        "--decoder-timeout",
        type=int_arg(1, 3600),
        default=DEFAULT_TIMEOUT_S,
        metavar="S",
        help=f"whole seconds a vector may take (default {DEFAULT_TIMEOUT_S})",
    )
    add_max_frames_arg(p)
    add_max_duration_arg(p)  # the silence and prosody of each TTSI stream
    p.set_defaults(run=run)
