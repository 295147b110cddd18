"""SL packet headers (ISO/IEC 14496-1 §7.3.2.4) and the FlexMux packets that carry one access unit."""

from __future__ import annotations

from dataclasses import dataclass

from ...bits import BitReader, BitWriter
from ..access_unit import AccessUnit
from ..descriptors import SLConfigDescriptor

__all__ = ["SLHeader", "packets", "parse_sl_header", "sl_header"]


def sl_header(config: SLConfigDescriptor, start: bool, end: bool, au: AccessUnit | None, seq: int) -> bytes:
    """An SL packet header for ``config``, covering the fields the writer's configurations use."""
    w = BitWriter()
    w.write_flag(start)
    w.write_flag(end)
    if start and au is not None:
        w.write_flag(au.random_access)
        w.write_u(seq, config.au_seq_num_length)
        with_dts = au.dts != au.cts
        w.write_flag(with_dts)  # decodingTimeStampFlag
        w.write_flag(True)  # compositionTimeStampFlag
        if with_dts:
            w.write_u(au.dts, config.time_stamp_length)
        w.write_u(au.cts, config.time_stamp_length)
    return w.getvalue()  # byte-aligned with zero bits


@dataclass(frozen=True, slots=True)
class SLHeader:
    start: bool
    end: bool
    padding_only: bool
    random_access: bool
    au_seq: int | None
    dts: int | None
    cts: int | None
    length: int  # header bytes


def parse_sl_header(payload: bytes, config: SLConfigDescriptor, start_default: bool) -> SLHeader:
    """The SL packet header at the start of ``payload`` (field order of 14496-1 §7.3.2.4, ttsi.md §2.3).

    ``start_default``: the start flag to assume when the configuration does not send one.
    Raises EndOfStream (bit offset relative to ``payload``) when the header is cut off.
    """
    r = BitReader(payload)
    start = r.read_flag() if config.use_access_unit_start_flag else start_default
    end = r.read_flag() if config.use_access_unit_end_flag else True
    ocr_flag = r.read_flag() if config.ocr_length > 0 else False
    if config.use_idle_flag:
        r.read_flag()
    padding = r.read_flag() if config.use_padding_flag else False
    padding_bits = r.read_u(3) if padding else 0
    if padding and padding_bits == 0:
        return SLHeader(start, end, True, False, None, None, None, len(payload))
    r.read_u(config.packet_seq_num_length)
    if config.degradation_priority_length > 0 and r.read_flag():
        r.read_u(config.degradation_priority_length)
    if ocr_flag:
        r.read_u(config.ocr_length)
    rap = False
    seq = dts = cts = None
    if start:
        rap = r.read_flag() if config.use_random_access_point_flag else config.has_random_access_units_only_flag
        seq = r.read_u(config.au_seq_num_length) if config.au_seq_num_length else None
        dts_flag = cts_flag = False
        if config.use_time_stamps_flag:
            dts_flag = r.read_flag()
            cts_flag = r.read_flag()
        bitrate_flag = r.read_flag() if config.instant_bitrate_length > 0 else False
        if dts_flag:
            dts = r.read_u(config.time_stamp_length)
        if cts_flag:
            cts = r.read_u(config.time_stamp_length)
        r.read_u(config.au_length)
        if bitrate_flag:
            r.read_u(config.instant_bitrate_length)
    r.bytealign()
    return SLHeader(start, end, False, rap, seq, dts, cts, r.tell() // 8)


def packets(index: int, config: SLConfigDescriptor, body: bytes, au: AccessUnit | None, seq: int) -> bytes:
    """FlexMux packets carrying ``body`` as one access unit: a first packet, then continuations."""
    out = []
    pos = 0
    first = True
    while True:
        head_len = len(sl_header(config, first, False, au, seq))
        room = 255 - head_len
        last = len(body) - pos <= room
        chunk = body[pos : pos + room]
        pos += len(chunk)
        payload = sl_header(config, first, last, au, seq) + chunk  # at most 255 bytes by the room above
        out.append(bytes((index, len(payload))) + payload)  # PACKET, without construct's per-call cost
        first = False
        if last:
            return b"".join(out)
