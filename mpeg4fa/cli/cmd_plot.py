"""``mpeg4fa plot IN -o OUT.png``: FAP curves over time, with the bookmark times marked."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ..converter import convert
from ..errors import InputError, UsageError
from ..face.tables import EXPRESSIONS, NUM_FAPS, VISEMES, fap
from ..fileio import display_name, write_output_bytes
from ..script import Script
from ..speech.cli_support import speak_for_cli
from ..table.fap_table import FapTable
from ..table.loaded import LoadedTable
from ..timing import read_timeline
from .options import (
    add_from_arg,
    add_script_args,
    converter_options,
    file_roles,
    int_arg,
    read_table_input,
    refuse_converter_options,
    spoken_script,
)

PLOT_FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf"}  # what matplotlib writes without more packages


def _plot_format(output: str) -> str:
    kind = PLOT_FORMATS.get(Path(output).suffix.lower())
    if kind is None:
        raise UsageError(f"{output}: plot writes .png, .svg or .pdf (the extension picks the format)")
    return kind


def _load(args: argparse.Namespace) -> tuple[FapTable, Script | None, tuple[int, ...]]:
    """The table to plot, and the script and bookmark times to mark (None, () for a bare table)."""
    from ..codecs import sniff
    from ..systems import container_kind

    source = display_name(args.input)
    got = read_table_input(args)
    if isinstance(got, LoadedTable):
        refuse_converter_options(args, "IN is a FAP table (it is plotted as it is)")
        if args.timing:
            raise UsageError("--timing times a script; IN is a FAP table (its frames are its timing)")
        return got.table, None, ()
    kind = container_kind(got) or sniff(got)
    if kind is not None:
        refuse_converter_options(args, "IN is a stream (decoded with the encoder's parameters)")
        if args.timing:
            raise UsageError("--timing times a script; IN is a stream")
        return _from_stream(got, kind, source, args)
    script = spoken_script(got, source)
    timeline = read_timeline(args.timing) if args.timing else speak_for_cli(script, args)
    result = convert(script, timeline, converter_options(args))
    return result.table, script, result.bookmark_times


def _from_stream(
    data: bytes, kind: str, source: str, args: argparse.Namespace
) -> tuple[FapTable, Script | None, tuple[int, ...]]:
    """A stream's FAP path (its VTTS path when it has no FAP stream), the bookmarks of its TTSI marked."""
    from ..codecs.fba import decode
    from ..converter import resolve_bookmark_times
    from ..vtts.decoder import demux, fap_path, vtts_path

    if kind == "fba":
        return decode(data, source=source).table, None, ()
    if kind == "ttsi":
        raise InputError(
            "a raw TTSI stream: plot its MP4, or decode it first (mpeg4fa decode IN -o OUT.fap)", source=source
        )
    demuxed = demux(data, source)
    fap = fap_path(demuxed) if demuxed.fba_config is not None else None
    if demuxed.ttsi_config is None:
        assert fap is not None
        return fap.table, None, ()
    voice = None if args.voice is None else str(args.voice)
    result = vtts_path(demuxed, fap=fap, voice=voice)
    times, _ = resolve_bookmark_times(result.script, result.timeline)
    table = result.table if fap is None else fap.table
    return table, result.script, tuple(times)


def render_plot(
    table: FapTable,
    faps: list[int],
    expressions: list[int],
    script: Script | None,
    times: tuple[int, ...],
    title: str,
    output: str = "plot.png",
) -> bytes:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise UsageError("plotting needs matplotlib: pip install 'mpeg4fa[plot]'") from None
    import io

    t_ms = np.arange(len(table)) * 1000 / float(table.fps)
    fig, axes = plt.subplots(len(faps), 1, figsize=(8, 2.6 * len(faps) + 0.6), sharex=True, squeeze=False)
    for ax, number in zip(axes[:, 0], faps):
        if number == 1:
            ax.step(t_ms, table.column("viseme_select1"), where="post", color="tab:purple", lw=1.2)
            ax.set_yticks(range(15), [v.name for v in VISEMES], fontsize=7)
            ax.set_ylabel("viseme_select1")
        elif number == 2:
            fields = table.fap_values(2)
            chosen = expressions or sorted({int(x) for x in fields[:, [0, 2]].ravel() if x})
            for s in chosen:
                amp = np.where(fields[:, 0] == s, fields[:, 1], 0) + np.where(fields[:, 2] == s, fields[:, 3], 0)
                ax.plot(t_ms, amp, lw=1.8, label=f"{EXPRESSIONS[s].name} (FAP 2 {s})")
            ax.set_ylabel("intensity")
            ax.set_ylim(-2, 66)
            if chosen:  # beside the axes: a legend inside covered the curves it names
                ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, borderaxespad=0)
        else:
            info = fap(number)
            ax.plot(t_ms, table.fap_values(number), lw=1.8, color="tab:green")
            ax.set_ylabel(f"{info.name}\n({info.unit.value if info.unit else ''})", fontsize=8)
        if script is not None:
            for b, t in zip(script.bookmarks, times):
                if b.fap == number and (number != 2 or not expressions or b.expression in expressions):
                    ax.axvline(t, color="tab:red", ls="--", lw=0.9)
                    ax.annotate(
                        b.canonical(),
                        (t, 1.0),
                        xycoords=("data", "axes fraction"),
                        fontsize=7,
                        rotation=90,
                        va="top",
                        ha="right",
                        color="tab:red",
                    )
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time (ms)")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    buf = io.BytesIO()
    kind = PLOT_FORMATS.get(Path(output).suffix.lower(), "png")
    metadata = {"png": {"Software": None}, "svg": {"Date": None, "Creator": None}, "pdf": {"CreationDate": None}}
    with matplotlib.rc_context({"svg.hashsalt": "mpeg4fa"}):  # the same bytes for the same input
        fig.savefig(buf, format=kind, dpi=110, metadata=metadata[kind])
    plt.close(fig)
    return buf.getvalue()


def run(args: argparse.Namespace) -> int:
    _plot_format(args.output)  # before any work
    table, script, times = _load(args)
    faps = args.fap or [n for n in table.used_faps()][:6]
    source = display_name(args.input)
    if not faps:  # what the file holds, not the command line: bad input (exit 1)
        raise InputError("the table has no FAP to plot", source=source)
    for n in faps:
        if not table.mask[:, n - 1].any():
            raise InputError(
                f"FAP {n} ({fap(n).name}) is not in the table (--fap {n}); it has {list(table.used_faps())}",
                source=source,
            )
    title = f"{args.input}  ({len(table)} frames at {table.fps} fps)"
    write_output_bytes(args.output, render_plot(table, faps, args.expression or [], script, times, title, args.output))
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "plot",
        help="plot FAP curves over time (needs the plot extra)",
        description="Plot FAP curves over time from a FAP table, a stream (MP4 / FlexMux / .fba: its FAP "
        "stream, the bookmarks of its TTSI marked) or a script (spoken with espeak-ng, or timed by --timing; "
        "bookmark times marked). OUT: .png, .svg or .pdf.",
        epilog="example: mpeg4fa plot examples/figure6.txt --timing examples/figure6.timing.json "
        "--fap 2 --expression 1 --fps 100 -o figure6.png",
    )
    p.add_argument("input", help="a FAP table (.fap .csv .json .npz), a stream or a script; - for stdin")
    p.add_argument("-o", "--output", required=True, help=".png, .svg or .pdf file")
    p.add_argument("--timing", help="timeline JSON for a script, instead of speaking it")
    add_from_arg(p)
    p.add_argument(
        "--fap",
        type=int_arg(1, NUM_FAPS),
        action="append",
        help=f"FAP number to plot, 1..{NUM_FAPS} (repeatable; default: all used)",
    )
    p.add_argument(
        "--expression",
        type=int_arg(1, len(EXPRESSIONS) - 1),
        action="append",
        help=f"with --fap 2: which expression(s), 1..{len(EXPRESSIONS) - 1} (joy .. surprise)",
    )
    add_script_args(p)  # a script is spoken (and its pauses count against --max-duration) and converted
    p.add_argument("-q", "--quiet", action="store_true", help="no progress or summary on stderr")
    file_roles(p, inputs=("input", "timing"), outputs=("output",))
    p.set_defaults(run=run)
