"""The arithmetic coder against the ideal adaptive code length: every segment the FBA encoder writes is
replayed and counted (symbols, flush, stuffing, the ideal bits of each field)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from mpeg4fa.codecs.fba import EncoderOptions, encode_stream
from mpeg4fa.codecs.fba import core as fba_core
from mpeg4fa.codecs.fba.constants import Q1, Q2, Q3, TOP, ZERO_RUN_LIMIT
from mpeg4fa.codecs.fba.models import FenwickModel
from mpeg4fa.table.fap_table import FapTable

from .report import Report


@dataclass
class CoderAccount:
    segments: int = 0
    symbols: int = 0
    bits: int = 0  # as written, stuffing included
    stuffing: int = 0
    ideal: float = 0.0  # sum of -log2 p under the same adaptive models
    coded: float = 0.0  # -log2 of the final interval: what the integer coder spent before its flush
    flush: float = 0.0  # bits written minus stuffing minus coded: the termination
    by_field: dict[str, float] = dataclasses.field(default_factory=dict)  # ideal bits per coded field


_HIGH_LEVEL_SEGMENTS = {
    3: ("viseme_select1", "viseme_select2", "viseme_blend"),
    4: ("expression_select1", "intensity1", "expression_select2", "intensity2"),
}


def _field_name(models: Sequence[Any], position: int) -> str:
    """The field a symbol codes: FAP 1 and FAP 2 segments have 3 and 4 symbols, a low-level one (in the
    benchmark's tables) more; its FAPs are named by position, as the layout differs between scripts."""
    names = _HIGH_LEVEL_SEGMENTS.get(len(models))
    kind = "I" if isinstance(models[position], int) else "P"
    return f"{kind} {names[position]}" if names else f"{kind} low-level FAP #{position + 1} of the plane"


@contextmanager
def account_arithmetic_coding(account: CoderAccount) -> Iterator[None]:
    """Count, for every segment the FBA encoder writes, its bits against the ideal adaptive code length.

    Every adaptive model gets a replica (a fresh models.FenwickModel, as the encoder's own models start)
    that sees the same symbols, so -log2 p is taken under exactly the counts the coder used.  The coder
    itself is replayed with the reference renormalisation (its bits and stuffed '1's included) to count its
    interval doublings D: a segment is D + 2 data bits plus stuffing, which must equal what encode_segment
    wrote; D + log2(65536 / final width) of them are the code and the rest is the flush.
    """
    real = fba_core.encode_segment  # the core in use; the codec calls it through core's attribute
    replicas: dict[int, tuple[object, FenwickModel]] = {}  # keeps the models alive: ids stay unique

    def counted(
        models: Sequence[Any],
        symbols: Sequence[int],
        slack: list[int] | None = None,
        offsets: Sequence[int] | None = None,
    ) -> tuple[int, int]:
        value, nbits = real(models, symbols, slack, offsets)
        if offsets is not None:  # levels and their minima (the I-plane writer's call): the coded symbols
            symbols = [s - o for s, o in zip(symbols, offsets)]
        low, high, doublings, pending, ideal = 0, TOP, 0, 0, 0.0
        stuffing = zeros = 0  # the replay's own count of stuffed '1's, from the bits it emits

        def emit(bit: int, count: int = 1) -> None:
            nonlocal stuffing, zeros
            for _ in range(count):
                if zeros == ZERO_RUN_LIMIT:
                    stuffing, zeros = stuffing + 1, 0
                zeros = 0 if bit else zeros + 1

        for position, (model, s) in enumerate(zip(models, symbols)):
            before = ideal
            if isinstance(model, int):
                total, c_low, c_high = model, model - s - 1, model - s
            else:
                entry = replicas.get(id(model))
                if entry is None:
                    entry = replicas[id(model)] = (model, FenwickModel(model.n))
                replica = entry[1]
                total = replica.total
                c_low, c_high = replica.code(s)
            ideal -= math.log2((c_high - c_low) / total)
            name = _field_name(models, position)
            account.by_field[name] = account.by_field.get(name, 0.0) + ideal - before
            length = high - low + 1
            high = low - 1 + length * c_high // total
            low += length * c_low // total
            while True:
                if high < Q2:
                    emit(0)
                    emit(1, pending)
                    pending = 0
                elif low >= Q2:
                    emit(1)
                    emit(0, pending)
                    pending = 0
                    low, high = low - Q2, high - Q2
                elif low >= Q1 and high < Q3:
                    pending += 1
                    low, high = low - Q1, high - Q1
                else:
                    break
                low, high = 2 * low, 2 * high + 1
                doublings += 1
        bit = 0 if low < Q1 else 1  # encoder_flush: one more pending bit, then the quarter's bit
        emit(bit)
        emit(1 - bit, pending + 1)
        if nbits != doublings + 2 + stuffing:
            raise AssertionError(f"the replayed coder wrote {doublings + 2 + stuffing} bits, encode_segment {nbits}")
        coded = doublings + math.log2((TOP + 1) / (high - low + 1))
        account.segments += 1
        account.symbols += len(symbols)
        account.bits += nbits
        account.stuffing += stuffing
        account.ideal += ideal
        account.coded += coded
        account.flush += doublings + 2 - coded
        return value, nbits

    fba_core.encode_segment = counted  # the syntax writer and the P-plane fast path both call it there
    try:
        yield
    finally:
        fba_core.encode_segment = real


Accounts = dict[str, tuple[CoderAccount, int, int]]  # name -> (account, stream bits, frames)


def account(tables: list[FapTable], dense: FapTable) -> Accounts:
    """The coder's account of the converter's tables and of the 66-FAP table, fap_quant 1.

    On the pure core: the compiled one codes whole runs of P planes in one call, past the segment coder the
    account wraps (both write the same bits, tests/fba/test_core.py).  Every symbol of the streams must have
    been counted."""
    accounts: Accounts = {}
    for name, tabs in (("typical VTTS", tables), ("66 FAPs", [dense])):
        account = CoderAccount()
        with fba_core.using("pure"), account_arithmetic_coding(account):
            results = [encode_stream(t, EncoderOptions(fap_quant=1)) for t in tabs]
        if account.symbols != sum(r.symbols for r in results):
            raise AssertionError(
                f"{name}: the account saw {account.symbols} symbols of {sum(r.symbols for r in results)}"
            )
        accounts[name] = account, sum(len(r.data) * 8 for r in results), sum(t.num_frames for t in tabs)
    return accounts


def report_coder(report: Report, accounts: Accounts) -> dict[str, Any]:
    """The coder against the ideal adaptive code length, its flush and stuffing, where the bits go."""
    coder: dict[str, Any] = {}
    report.section("Arithmetic coder against the ideal adaptive code length (sum of -log2 p), fap_quant 1")
    for name, (account, stream_bits, n) in accounts.items():
        excess = account.coded / account.ideal - 1
        report.line(
            f"{name}: coder / ideal, flush aside",
            f"{excess:+.3%} ({account.coded:,.0f} vs {account.ideal:,.0f} bits)",
            "<= +1%",
            excess <= 0.01,
        )
        report.line(
            f"{name}: flush, stuffing",
            f"{account.flush:,.0f} bits ({account.flush / account.segments:.2f}"
            f" per segment, {account.flush / (account.bits - account.stuffing):.1%}), {account.stuffing} bits",
        )
        report.line(
            f"{name}: stream bits/frame: symbols + flush + other syntax",
            f"{account.coded / n:.1f} + {account.flush / n:.1f} + "
            f"{(stream_bits - account.bits + account.stuffing) / n:.1f} = {stream_bits / n:.1f}",
        )
        top = sorted(account.by_field.items(), key=lambda kv: -kv[1])[:6]
        report.line(
            f"{name}: ideal bits/frame of the costliest fields",
            ", ".join(
                f"{field.split(' ', 1)[1]} {bits / n:.1f}" + (" (I)" if field[0] == "I" else "") for field, bits in top
            ),
        )
        coder[name] = dataclasses.asdict(account) | {"excess": round(excess, 5)}
    return coder
