"""``mpeg4fa tables``: print the face vocabulary as text or JSON."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from ..face.tables import EXPRESSIONS, FAPS, FAPU_DEFINITIONS, FEATURE_POINTS, VISEMES

TABLES = ("faps", "fapu", "visemes", "expressions", "feature-points")


def _rows(name: str) -> list[dict[str, Any]]:
    if name == "faps":
        return [
            {
                "number": f.number,
                "name": f.name,
                "unit": f.unit.value if f.unit else None,
                "direction": None if f.bidirectional is None else ("B" if f.bidirectional else "U"),
                "motion": f.motion,
                "group": f.group,
                "feature_point": f.feature_point,
                "quant_step": f.quant_step,
                "i_min": f.i_min,
                "i_max": f.i_max,
                "p_min": f.p_min,
                "p_max": f.p_max,
                "bifs_name": f.bifs_name,
            }
            for f in FAPS
        ]
    if name == "fapu":
        return [
            {
                "name": d.kind.value,
                "neutral_distance": d.neutral_distance,
                "definition": d.definition,
                "from": d.fp_a,
                "to": d.fp_b,
                "axis": d.axis,
                "divisor": d.divisor,
            }
            for d in FAPU_DEFINITIONS
        ]
    if name == "visemes":
        return [
            {"number": v.number, "name": v.name, "phonemes": list(v.phonemes), "examples": list(v.examples)}
            for v in VISEMES
        ]
    if name == "expressions":
        return [{"number": e.number, "name": e.name, "description": e.description} for e in EXPRESSIONS]
    return [{"id": p.id, "group": p.group, "index": p.index, "name": p.name} for p in FEATURE_POINTS]


def _text(rows: list[dict[str, Any]]) -> str:
    def cell(v: Any) -> str:
        if v is None:
            return "-"
        return " ".join(v) if isinstance(v, list) else str(v)

    keys = list(rows[0])
    cells = [[cell(r[k]) for k in keys] for r in rows]
    widths = [max(len(k), *(len(c[i]) for c in cells)) for i, k in enumerate(keys)]
    lines = ["  ".join(k.ljust(w) for k, w in zip(keys, widths)).rstrip()]
    lines += ["  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip() for row in cells]
    return "\n".join(lines) + "\n"


def run(args: argparse.Namespace) -> int:
    rows = _rows(args.table)
    sys.stdout.write(json.dumps(rows, indent=2, ensure_ascii=False) + "\n" if args.json else _text(rows))
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "tables",
        help="print the FAP, FAPU, viseme, expression or feature-point table",
        description="Print one of the MPEG-4 face tables (sources: spec_notes.md).",
    )
    p.add_argument("table", choices=TABLES)
    p.add_argument("--json", action="store_true", help="JSON instead of aligned text")
    p.set_defaults(run=run)
