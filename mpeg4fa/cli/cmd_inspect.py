"""``mpeg4fa inspect IN``: every syntax element with its offset, like a bitstream analyser.

IN is a raw FAP (.fba) or TTSI (.ttsi) stream, an MP4 file or a FlexMux stream (recognised by its first
bytes).  For containers: the boxes (or the stream header) with their byte offsets, the tracks, every access
unit with its time stamps, and each access unit's syntax.  The listing stops at the first error, which is
printed too (exit code 1).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from typing import Any

from ..bits.syntax_io import SyntaxElement
from ..codecs.fba import elements_to_json, format_elements, inspect
from ..errors import InputError
from ..fileio import MAX_INPUT_BYTES
from .cmd_decode import add_kind_arg, read_stream
from .options import int_arg

Inspector = Callable[[bytes, str, argparse.Namespace], tuple[str, str | None]]  # (listing, the error)


def _inspect_fba(data: bytes, source: str, args: argparse.Namespace) -> tuple[str, str | None]:
    found = inspect(data, source, resync=args.resync)
    text = elements_to_json(found, args.offset) if args.json else format_elements(found, args.offset)
    return text, None if found.error is None else str(found.error)


def _element_rows(elements: list[SyntaxElement], offset: int) -> list[dict[str, Any]]:
    return [
        {"bit": e.bit, "bits": e.nbits, "path": e.path, "name": e.name, "value": e.value, "note": e.note}
        for e in elements
        if e.nbits is None or e.bit + (e.nbits or 0) > offset
    ]


def _format_rows(rows: list[dict[str, Any]]) -> str:
    lines = []
    for r in rows:
        width = "" if r["bits"] is None else f"{r['bits']:>5}"
        where = f"{r['path']} -> " if r["path"] else ""
        lines.append(
            f"{r['bit']:>9} {width:>5}  {where}{r['name']} = {r['value']}" + (f"   ({r['note']})" if r["note"] else "")
        )
    return "\n".join(lines) + "\n"


def _render(doc: dict[str, Any], rows: list[dict[str, Any]], args: argparse.Namespace, error: str | None) -> str:
    if args.json:
        return json.dumps({**doc, "elements": rows, "error": error}, indent=1, ensure_ascii=False) + "\n"
    head = "".join(f"{k}: {v}\n" for k, v in doc.items() if not isinstance(v, list))
    for key, value in doc.items():
        if isinstance(value, list):
            head += f"{key}:\n" + "".join(f"  {item}\n" for item in value)
    text = head + "      bit  bits  element\n" + _format_rows(rows)
    return text + (f"error: {error}\n" if error else "")


def _inspect_ttsi(data: bytes, source: str, args: argparse.Namespace) -> tuple[str, str | None]:
    from ..codecs.ttsi.inspect import inspect_ttsi

    error = None
    try:
        elements = inspect_ttsi(data, source)
    except InputError as e:
        elements, error = [], str(e)
    return _render(
        {"file": source, "kind": "raw TTSI stream"}, _element_rows(elements, args.offset), args, error
    ), error


def _unit_syntax(kind: str, config: bytes | None, payload: bytes, byte: int, label: str) -> list[SyntaxElement]:
    """The syntax of one access unit, offsets made absolute (``byte`` = where the payload sits)."""
    from dataclasses import replace

    from ..codecs.ttsi.syntax import read_audio_specific_config, read_tts_sentence

    trace: list[SyntaxElement] = []
    if kind == "ttsi" and config is not None:
        read_tts_sentence(payload, read_audio_specific_config(config).tts_sequence, label, trace)
    return [replace(e, bit=e.bit + 8 * byte, path=f"{label} -> {e.path}" if e.path else label) for e in trace]


def _inspect_container(data: bytes, source: str, args: argparse.Namespace) -> tuple[str, str | None]:
    from ..systems import read_mp4
    from ..vtts.decoder import demux

    doc: dict[str, Any] = {"file": source}
    rows: list[dict[str, Any]] = []
    error = None
    try:
        demuxed = demux(data, source)
        doc["container"] = demuxed.container
        if demuxed.container == "mp4":
            f = read_mp4(data, source)
            doc["boxes"] = [f"byte {b.offset:>8}  size {b.size:>8}  {b.path}" for b in f.boxes]
        doc["parameters"] = demuxed.params.to_bytes().decode() if demuxed.params else None
        units = []
        for kind, config, aus in (
            ("ttsi", demuxed.ttsi_config, demuxed.ttsi_units),
            ("fba", demuxed.fba_config, demuxed.fba_units),
        ):
            if config is None:
                continue
            doc[f"{kind}_decoder_specific_info"] = config.hex(" ")
            for k, au in enumerate(aus):
                units.append(
                    f"{kind}[{k}] dts {au.dts} cts {au.cts} dur {au.duration} x {au.time_base} s"
                    f"{' RAP' if au.random_access else ''}  {len(au.payload)} bytes"
                )
                if kind == "ttsi":  # bit offsets within the access unit
                    rows += _element_rows(_unit_syntax(kind, config, au.payload, 0, f"ttsi[{k}]"), args.offset)
        doc["access_units"] = units
        if demuxed.fba_config is not None:
            stream = demuxed.fba_stream
            assert stream is not None
            found = inspect(stream, f"{source} (FAP stream, reassembled)")
            rows += [
                {
                    "bit": e.bit,
                    "bits": e.nbits,
                    "path": "fba (reassembled stream) -> " + e.path,
                    "name": e.name,
                    "value": e.value,
                    "note": e.note,
                }
                for e in found.elements
                if e.bit >= args.offset
            ]
            if found.error is not None:
                error = str(found.error)
    except InputError as e:
        error = str(e)
    return _render(doc, rows, args, error), error


INSPECTORS: dict[str, Inspector] = {
    "fba": _inspect_fba,
    "ttsi": _inspect_ttsi,
    "mp4": _inspect_container,
    "flexmux": _inspect_container,
}


def run(args: argparse.Namespace) -> int:
    data, source, kind = read_stream(args)
    text, error = INSPECTORS[kind](data, source, args)
    sys.stdout.write(text)
    if error is not None:  # the listing ends with it too; stderr has it as every command reports errors
        print(f"mpeg4fa: {error}", file=sys.stderr)
    return 0 if error is None else 1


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
        help="start at the element holding bit N",
    )
    add_kind_arg(p)
    p.add_argument("--resync", action="store_true", help="(.fba) continue past bad data at the next I plane")
    p.set_defaults(run=run)
