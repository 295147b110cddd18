"""Compression against general-purpose compressors: the FAP stream beside xz -9 and gzip -9 of the same
quantised table (levels and frame-to-frame deltas), and the floors of that comparison (the coder's flush and
fixed syntax, the order-0 entropy of the deltas)."""

from __future__ import annotations

import gzip
import lzma
from typing import Any

import numpy as np

from mpeg4fa.codecs.fba import EncoderOptions, decode, encode_stream
from mpeg4fa.codecs.fba.constants import QP
from mpeg4fa.codecs.fba.quant import quant
from mpeg4fa.face.tables import HIGH_LEVEL_FIELDS
from mpeg4fa.table.fap_table import FapTable, field_fap

from .coder import Accounts
from .corpus import dense_table
from .report import Report


def field_steps(fap_quant: int) -> list[int]:
    """The quantisation step of each of the 76 table columns (1 where a field is sent as it is)."""
    steps = []
    for c in range(76):
        if c < len(HIGH_LEVEL_FIELDS):
            steps.append(fap_quant if HIGH_LEVEL_FIELDS[c].quantised and fap_quant else 1)
        else:
            steps.append(QP[field_fap(c) - 1] * fap_quant or 1)
    return steps


def quantised_levels(table: FapTable, fap_quant: int) -> np.ndarray:
    """The documented binary form's content: (frames, fields) levels of the coded fields.

    Fields: every column of the FAPs present in the table (FAP 1: select1, select2, blend, viseme_def;
    FAP 2: select1, intensity1, select2, intensity2, init_face, expression_def; FAPs 3..68 one each), in
    column order; level = quant(value, step) with the FAP coder's step, so the decoded table's values are
    exact multiples of it (a clamped intensity rounds to its level).
    """
    cols = [c for c in range(76) if table.mask[:, field_fap(c) - 1].any()]
    steps = field_steps(fap_quant)
    values = table.values[:, cols].tolist()
    return np.array([[quant(v, steps[c]) for v, c in zip(row, cols)] for row in values], dtype=np.int64)


def delta_entropy_bits(levels: np.ndarray) -> float:
    """Order-0 entropy of each field's frame-to-frame deltas over the whole table, summed (bits).

    What a coder of P levels that knew each field's delta distribution in advance, and coded every frame
    at no other cost, would need: a floor for the FAP coder's per-FAP adaptive models.
    """
    deltas = np.diff(levels, axis=0)
    total = 0.0
    for column in deltas.T:
        _, counts = np.unique(column, return_counts=True)
        p = counts / counts.sum()
        total += float(-(counts * np.log2(p)).sum())
    return total


def general_purpose(levels: np.ndarray) -> dict[str, int]:
    """Bytes of xz -9 and gzip -9 of the levels (int16 LE, frame-major) and of their frame-to-frame deltas."""
    if levels.size and (levels.min() < -32768 or levels.max() > 32767):
        raise AssertionError("a level does not fit int16")
    absolute = levels.astype("<i2").tobytes()
    deltas = np.diff(levels, axis=0, prepend=np.zeros((1, levels.shape[1]), np.int64)).astype("<i2").tobytes()
    return {
        "raw": len(absolute),
        "xz_levels": len(lzma.compress(absolute, preset=9)),
        "xz_deltas": len(lzma.compress(deltas, preset=9)),
        "gzip_levels": len(gzip.compress(absolute, compresslevel=9, mtime=0)),
        "gzip_deltas": len(gzip.compress(deltas, compresslevel=9, mtime=0)),
    }


def versus(report: Report, tables: list[FapTable], dense: FapTable, accounts: Accounts) -> dict[str, Any]:
    """The FAP stream against xz -9 and gzip -9 of the same levels, with the floors of the comparison (from the
    coder's ``accounts``), then 66-FAP tables of smaller motion."""
    report.section("Against general-purpose compressors (the same quantised table, fap_quant 1; spec_notes: Benchmark)")
    versus: dict[str, Any] = {}
    for name, tabs in (("typical VTTS", tables), ("66 FAPs", [dense])):
        account, fba_bits, n = accounts[name]
        h0 = 0.0
        sizes: dict[str, int] = {}
        open_bits = 0  # intra_period 0: one I plane, no random access, the models never reset
        for t in tabs:
            r = encode_stream(t, EncoderOptions(fap_quant=1))
            levels = quantised_levels(decode(r.data, unsent="drop").table, 1)
            h0 += delta_entropy_bits(levels)
            for k, v in general_purpose(levels).items():
                sizes[k] = sizes.get(k, 0) + v
            open_bits += len(encode_stream(t, EncoderOptions(fap_quant=1, intra_period=0)).data) * 8
        fba = fba_bits / 8
        xz_bits = sizes["xz_levels"] * 8
        ratio = fba_bits / xz_bits
        overhead = account.flush + fba_bits - account.bits + account.stuffing  # the bits no symbol needs
        report.line(
            f"{name}: FAP stream / xz -9 (levels)",
            f"{fba_bits / n:.1f} vs {xz_bits / n:.1f} bits/frame = {ratio:.2f}",
            "<= 0.50",
            ratio <= 0.5,
        )
        report.line(
            f"{name}: ... / xz -9 (deltas), / gzip -9 (levels, deltas)",
            f"{fba / sizes['xz_deltas']:.2f}, {fba / sizes['gzip_levels']:.2f}, {fba / sizes['gzip_deltas']:.2f}",
        )
        report.line(f"{name}: ... with intra_period 0 (no random access)", f"{open_bits / xz_bits:.2f}")
        report.line(
            f"{name}: floor: flush + fixed syntax alone / xz -9",
            f"{overhead / n:.1f} bits/frame = {overhead / xz_bits:.2f}",
        )
        report.line(
            f"{name}: floor: + order-0 entropy of the deltas / xz -9",
            f"{(overhead + h0) / n:.1f} bits/frame = {(overhead + h0) / xz_bits:.2f}",
        )
        versus[name] = {
            "fap_stream_bytes": int(fba),
            "frames": n,
            **sizes,
            "delta_entropy_bits": round(h0),
            "syntax_overhead_bits": round(overhead),
            "intra_period_0_bytes": open_bits // 8,
            "ratio_xz_levels": round(ratio, 3),
            "ratio_xz_deltas": round(fba / sizes["xz_deltas"], 3),
            "ratio_floor": round((overhead + h0) / xz_bits, 3),
        }
    for amplitude in (0.1, 0.05):  # the stress corpus moves every FAP within +-20 % of its range; real faces less
        small = dense_table(120, seed=1, amplitude=amplitude)
        r = encode_stream(small, EncoderOptions(fap_quant=1))
        sizes = general_purpose(quantised_levels(decode(r.data, unsent="drop").table, 1))
        ratio = len(r.data) / sizes["xz_levels"]
        report.line(
            f"66 FAPs moving within +-{amplitude * 50:.1f} % (120 s): FAP stream / xz -9 (levels, deltas)",
            f"{ratio:.2f}, {len(r.data) / sizes['xz_deltas']:.2f}",
        )
        versus[f"66 FAPs amplitude {amplitude}"] = {
            "fap_stream_bytes": len(r.data),
            **sizes,
            "ratio_xz_levels": round(ratio, 3),
        }
    return versus
