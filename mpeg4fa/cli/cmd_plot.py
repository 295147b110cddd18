"""``mpeg4fa plot IN -o OUT.png``: FAP curves over time, with the bookmark times marked."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ..converter import convert
from ..errors import InputError, UsageError
from ..face.tables import EXPRESSIONS, NUM_FAPS, VISEMES, fap
from ..fileio import display_name, write_output_bytes
from ..script import Script, read_script
from ..speech.cli_support import add_max_duration_arg
from ..table.fap_table import FapTable
from ..table.io import read_table
from ..timing import read_timeline
from .options import add_converter_args, converter_options, int_arg

TABLE_SUFFIXES = {".fap", ".csv", ".json", ".npz"}


def _load(args: argparse.Namespace) -> tuple[FapTable, Script | None, tuple[int, ...]]:
    if Path(args.input).suffix.lower() in TABLE_SUFFIXES and not args.timing:
        return read_table(args.input).table, None, ()
    if not args.timing:
        raise UsageError(
            f"{args.input} is not a FAP table (.fap .csv .json .npz): a script needs --timing TIMING.json to be plotted"
        )
    script = read_script(args.input)
    result = convert(script, read_timeline(args.timing), converter_options(args))
    return result.table, script, result.bookmark_times


def render_plot(
    table: FapTable, faps: list[int], expressions: list[int], script: Script | None, times: tuple[int, ...], title: str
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
            if chosen:
                ax.legend(loc="upper right", fontsize=8)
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
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def run(args: argparse.Namespace) -> int:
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
    write_output_bytes(args.output, render_plot(table, faps, args.expression or [], script, times, title))
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "plot",
        help="plot FAP curves over time (needs the plot extra)",
        description="Plot FAP curves from a FAP table, or from a script with --timing (bookmark times marked).",
        epilog="example: mpeg4fa plot examples/figure6.txt --timing examples/figure6.timing.json "
        "--fap 2 --expression 1 --fps 100 -o figure6.png",
    )
    p.add_argument("input", help="a FAP table (.fap .csv .json .npz) or a script (with --timing)")
    p.add_argument("-o", "--output", required=True, help="PNG file")
    p.add_argument("--timing", help="timeline JSON for a script input")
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
    add_converter_args(p)
    add_max_duration_arg(p)  # a script's pauses
    p.set_defaults(run=run)
