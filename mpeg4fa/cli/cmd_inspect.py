"""``mpeg4fa inspect IN``: every syntax element with its offset, like a bitstream analyser.

IN is a raw FAP (.fba) or TTSI (.ttsi) stream, an MP4 file or a FlexMux stream (recognised by its first
bytes).  For containers: the boxes (or the stream header) with their byte offsets, the tracks, every access
unit with its time stamps, and each access unit's syntax.  The listing stops at the first error, which is
printed too (exit code 1).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from ..bits.listing import DEFAULT_MAX_ELEMENTS, MAX_ELEMENTS, Listing, Row, capped, write_json, write_text
from ..bits.syntax_io import ElementWindow, SyntaxElement
from ..codecs.fba import inspect
from ..codecs.fba.inspect import fba_rows, fba_summary, listing
from ..errors import InputError
from ..fileio import MAX_INPUT_BYTES
from .cmd_decode import add_kind_arg, read_stream
from .options import int_arg

Inspector = Callable[[bytes, str, argparse.Namespace], Listing]


def _window(args: argparse.Namespace) -> ElementWindow:
    return ElementWindow(args.offset, args.max_elements)


def _inspect_fba(data: bytes, source: str, args: argparse.Namespace) -> Listing:
    found = inspect(data, source, resync=args.resync, first_bit=args.offset, limit=args.max_elements)
    return listing(found, source)


def _inspect_ttsi(data: bytes, source: str, args: argparse.Namespace) -> Listing:
    from ..codecs.ttsi.inspect import inspect_ttsi
    from ..codecs.ttsi.rawfile import read_ttsi_file

    window = _window(args)
    out = Listing(source, "raw TTSI stream (14496-3 TTSI, project framing)", window=window)
    try:
        inspect_ttsi(data, source, window)
        out.summary = f"ok: {len(read_ttsi_file(data, source).access_units)} access unit(s)"
    except InputError as e:
        out.error = e
    out.rows = [Row(e, e.note) for e in window.elements]
    return out


def _unit_syntax(config: bytes, payload: bytes, label: str, window: ElementWindow) -> None:
    """A TTSI access unit's syntax into ``window``; offsets within the access unit."""
    from ..codecs.ttsi.inspect import marked
    from ..codecs.ttsi.syntax import read_audio_specific_config, read_tts_sentence

    trace: list[SyntaxElement] = []  # one sentence: a bounded number of elements (its text is one)
    read_tts_sentence(payload, read_audio_specific_config(config).tts_sequence, label, trace)
    for e in trace:
        window.append(marked(e.under(label)))


def _timeline_syntax(payload: bytes, label: str, window: ElementWindow) -> None:
    """A timeline stream access unit's syntax into ``window`` (offsets within the unit), traced straight into
    the window: a sentence of many phonemes is many elements, and the window keeps what it shows."""
    from ..codecs.timeline import read_timeline_sentence

    class Prefixed:
        def append(self, e: SyntaxElement, /) -> None:
            window.append(e.under(label))

    read_timeline_sentence(payload, label, Prefixed())


def _inspect_container(data: bytes, source: str, args: argparse.Namespace) -> Listing:
    from ..systems import read_mp4
    from ..vtts.decoder import demux

    limit = args.max_elements
    window = _window(args)
    out = Listing(source, "container", window=window)
    try:
        demuxed = demux(data, source)
        out.kind = "MP4 file (14496-14)" if demuxed.container == "mp4" else "FlexMux stream (14496-1)"
        if demuxed.container == "mp4":
            boxes = read_mp4(data, source).boxes
            out.head.append(
                ("boxes", capped((f"byte {b.offset:>8}  size {b.size:>8}  {b.path}" for b in boxes), limit, "boxes"))
            )
        out.head.append(("parameters", demuxed.params.to_bytes().decode() if demuxed.params else "none"))
        units: list[str] = []
        for kind, config, aus in (
            ("ttsi", demuxed.ttsi_config, demuxed.ttsi_units),
            ("timeline", demuxed.timeline_config, demuxed.timeline_units),
            ("fba", demuxed.fba_config, demuxed.fba_units),
        ):
            if config is None:
                continue
            out.head.append((f"{kind}_decoder_specific_info", config.hex(" ")))
            units += (
                f"{kind}[{k}] dts {au.dts} cts {au.cts} dur {au.duration} x {au.time_base} s"
                f"{' RAP' if au.random_access else ''}  {len(au.payload)} bytes"
                for k, au in enumerate(aus)
            )
        out.head.append(("access_units", capped(units, limit, "access units")))
        del units
        if demuxed.ttsi_config is not None:  # bit offsets within each access unit
            for k, au in enumerate(demuxed.ttsi_units):
                _unit_syntax(demuxed.ttsi_config, au.payload, f"ttsi[{k}]", window)
        if demuxed.timeline_config is not None:
            from ..codecs.timeline import read_timeline_config

            read_timeline_config(demuxed.timeline_config, f"{source} (timeline stream)")
            for k, au in enumerate(demuxed.timeline_units):
                _timeline_syntax(au.payload, f"timeline[{k}]", window)
        out.rows = [Row(e, e.note) for e in window.elements]
        stream = demuxed.fba_stream
        if stream is not None:
            room = None if limit is None else max(0, limit - len(window.elements))
            found = inspect(stream, f"{source} (FAP stream, reassembled)", first_bit=args.offset, limit=room)
            window.before += found.window.before
            window.after += found.window.after
            window.stopped_at = found.window.stopped_at
            label = "fba (reassembled stream)"
            out.rows += [Row(r.element.under(label), r.note, r.frame) for r in fba_rows(found)]
            out.error = found.error
            summary = fba_summary(found)
            if summary is not None:
                out.summary, out.summary_json = summary
        if out.error is None and out.summary is None:
            out.summary = "ok"
    except InputError as e:
        out.error = e
        out.rows = out.rows or [Row(e, e.note) for e in window.elements]
    return out


INSPECTORS: dict[str, Inspector] = {
    "fba": _inspect_fba,
    "ttsi": _inspect_ttsi,
    "mp4": _inspect_container,
    "flexmux": _inspect_container,
}


def run(args: argparse.Namespace) -> int:
    data, source, kind = read_stream(args)
    found = INSPECTORS[kind](data, source, args)
    del data
    (write_json if args.json else write_text)(found, sys.stdout)
    if found.error is not None:  # the listing ends with it too; stderr has it as every command reports errors
        print(f"mpeg4fa: {found.error}", file=sys.stderr)
    return 0 if found.error is None else 1


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "inspect",
        help="list every syntax element (and box, access unit) with its offset",
        description="Show a stream's structure: for MP4 the boxes with byte offsets, the tracks and access units "
        "with time stamps; for every stream each syntax element (arithmetic-coded symbols included) with its bit "
        "offset, length, syntax path and value, up to the first error.",
    )
    p.add_argument("input", metavar="IN", help=".mp4, FlexMux, .fba or .ttsi; - for stdin")
    p.add_argument("--json", action="store_true", help="machine-readable listing")
    p.add_argument(
        "--offset",
        type=int_arg(0, 8 * MAX_INPUT_BYTES),
        default=0,
        metavar="N",
        help="start at the element holding bit N (in a container: within each access unit's TTSI and the "
        "reassembled FAP stream)",
    )
    p.add_argument(
        "--max-elements",
        type=int_arg(1, MAX_ELEMENTS),
        default=DEFAULT_MAX_ELEMENTS,
        metavar="N",
        help=f"list at most N syntax elements, and N of each list of boxes and access units (default "
        f"{DEFAULT_MAX_ELEMENTS:,}, at most {MAX_ELEMENTS:,}); the listing says how many it left out",
    )
    add_kind_arg(p)
    p.add_argument("--resync", action="store_true", help="(.fba) continue past bad data at the next I plane")
    p.set_defaults(run=run)
