"""The raw TTSI elementary-stream file (``.ttsi``): project framing, byte-aligned, written with construct.

MPEG-4 defines no file of its own for a bare TTSI stream (it travels in MP4 or SL packets), so mpeg4fa
uses this documented framing (spec_notes.md, "TTSI"):

    "TTSI"  magic (4 bytes) | version u8 = 1 | config_length u16 | AudioSpecificConfig (config_length bytes)
    then per access unit:   payload_length u32 | start_ms u32 | duration_ms u32 | TTS_Sentence bytes

All integers big-endian.  A declared length is checked against the bytes that are there before anything
is read; an access unit is at most 1 MiB.
"""

from __future__ import annotations

from dataclasses import dataclass

import construct as cs

from ...errors import InputError
from .encoder import TtsiAccessUnit, TtsiStream
from .syntax import read_audio_specific_config

__all__ = ["HEADER_SIZE", "MAGIC", "MAX_AU_BYTES", "RECORD_HEADER", "RawTtsi", "read_ttsi_file", "write_ttsi_file"]

MAGIC = b"TTSI"
MAX_AU_BYTES = 1 << 20
_HEADER = cs.Struct("magic" / cs.Const(MAGIC), "version" / cs.Const(1, cs.Int8ub), "config_length" / cs.Int16ub)
_RECORD = cs.Struct("payload_length" / cs.Int32ub, "start_ms" / cs.Int32ub, "duration_ms" / cs.Int32ub)
HEADER_SIZE = _HEADER.sizeof()
RECORD_HEADER = _RECORD.sizeof()


@dataclass(frozen=True)
class RawTtsi:
    config: bytes
    access_units: tuple[TtsiAccessUnit, ...]
    au_offsets: tuple[int, ...]  # byte offset of each payload in the file


def write_ttsi_file(stream: TtsiStream) -> bytes:
    out = [_HEADER.build({"config_length": len(stream.config_bytes)}), stream.config_bytes]
    for au in stream.access_units:
        out.append(
            _RECORD.build({"payload_length": len(au.payload), "start_ms": au.start_ms, "duration_ms": au.duration_ms})
        )
        out.append(au.payload)
    return b"".join(out)


def read_ttsi_file(data: bytes, source: str = "<ttsi>") -> RawTtsi:
    """Split a ``.ttsi`` file into its configuration and access units (payloads are not parsed here).

    Raises:
        InputError: wrong magic or version, a length past the end of the file, an oversized access unit,
            start times going back, a malformed AudioSpecificConfig.
    """

    def fail(message: str, offset: int, path: str) -> InputError:
        return InputError(message, source=source, bit=8 * offset, path=["ttsi_file", path])

    if len(data) < HEADER_SIZE:
        raise fail(f"expected a {HEADER_SIZE}-byte header, found {len(data)} byte(s)", 0, "header")
    try:
        head = _HEADER.parse(data[:HEADER_SIZE])
    except cs.ConstructError:
        raise fail("not a .ttsi file: expected the magic 'TTSI' and version 1", 0, "header") from None
    pos = HEADER_SIZE
    if pos + head.config_length > len(data):
        raise fail(f"config_length {head.config_length} runs past the end of the file", 5, "config_length")
    config = data[pos : pos + head.config_length]
    read_audio_specific_config(config, f"{source} (AudioSpecificConfig at byte {pos})")
    pos += head.config_length
    units: list[TtsiAccessUnit] = []
    offsets: list[int] = []
    last = 0
    while pos < len(data):
        k = len(units)
        if pos + RECORD_HEADER > len(data):
            raise fail(
                f"access unit {k}: expected a {RECORD_HEADER}-byte record header, found {len(data) - pos}",
                pos,
                f"access_unit[{k}]",
            )
        rec = _RECORD.parse(data[pos : pos + RECORD_HEADER])
        if rec.payload_length > MAX_AU_BYTES:
            raise fail(
                f"access unit {k}: payload_length {rec.payload_length} exceeds {MAX_AU_BYTES}",
                pos,
                f"access_unit[{k}] -> payload_length",
            )
        if pos + RECORD_HEADER + rec.payload_length > len(data):
            raise fail(
                f"access unit {k}: payload_length {rec.payload_length} runs past the end of the file",
                pos,
                f"access_unit[{k}] -> payload_length",
            )
        if rec.start_ms < last:
            raise fail(
                f"access unit {k} starts at {rec.start_ms} ms, before the previous one ({last} ms)",
                pos + 4,
                f"access_unit[{k}] -> start_ms",
            )
        last = rec.start_ms
        start = pos + RECORD_HEADER
        units.append(TtsiAccessUnit(data[start : start + rec.payload_length], rec.start_ms, rec.duration_ms, -1))
        offsets.append(start)
        pos = start + rec.payload_length
    return RawTtsi(config, tuple(units), tuple(offsets))
