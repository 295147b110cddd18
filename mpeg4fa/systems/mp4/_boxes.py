"""construct layouts of the ISO base media file format boxes mpeg4fa writes and reads (private).

Each ``Struct`` is a box *body* (what follows the 8- or 16-byte box header).  Clause numbers are those of
ISO/IEC 14496-12 (4th edition numbering, not checked against the normative text) and ISO/IEC 14496-14.
Only the :mod:`mpeg4fa.systems.mp4` package uses these; construct's ``Container``s never leave it.
"""

from __future__ import annotations

import struct

import construct as cs

# Box header (14496-12 §4.2): size 0 = "to the end of the file", size 1 = a 64-bit largesize follows.
BOX_HEADER = cs.Struct("size" / cs.Int32ub, "type" / cs.Bytes(4))
LARGE_SIZE = cs.Int64ub

FULL_BOX = cs.Struct("version" / cs.Int8ub, "flags" / cs.Int24ub)

# ftyp (§4.3)
FTYP = cs.Struct(
    "major_brand" / cs.Bytes(4),
    "minor_version" / cs.Int32ub,
    "compatible_brands" / cs.GreedyRange(cs.Bytes(4)),
)

_TIMES_V0 = cs.Struct("creation_time" / cs.Int32ub, "modification_time" / cs.Int32ub)
_TIMES_V1 = cs.Struct("creation_time" / cs.Int64ub, "modification_time" / cs.Int64ub)


def _by_version(v0: cs.Construct, v1: cs.Construct) -> cs.Construct:
    return cs.Switch(cs.this.version, {0: v0, 1: v1}, default=cs.Error)


# mvhd (§8.2.2)
MVHD = cs.Struct(
    "version" / cs.Int8ub,
    "flags" / cs.Int24ub,
    "times" / _by_version(_TIMES_V0, _TIMES_V1),
    "timescale" / cs.Int32ub,
    "duration" / _by_version(cs.Int32ub, cs.Int64ub),
    "rate" / cs.Int32sb,
    "volume" / cs.Int16sb,
    "reserved" / cs.Bytes(10),
    "matrix" / cs.Array(9, cs.Int32sb),
    "pre_defined" / cs.Bytes(24),
    "next_track_id" / cs.Int32ub,
)

# tkhd (§8.3.2)
TKHD = cs.Struct(
    "version" / cs.Int8ub,
    "flags" / cs.Int24ub,
    "times" / _by_version(_TIMES_V0, _TIMES_V1),
    "track_id" / cs.Int32ub,
    "reserved1" / cs.Int32ub,
    "duration" / _by_version(cs.Int32ub, cs.Int64ub),
    "reserved2" / cs.Bytes(8),
    "layer" / cs.Int16sb,
    "alternate_group" / cs.Int16sb,
    "volume" / cs.Int16sb,
    "reserved3" / cs.Int16ub,
    "matrix" / cs.Array(9, cs.Int32sb),
    "width" / cs.Int32ub,
    "height" / cs.Int32ub,
)

# mdhd (§8.4.2): language is ISO-639-2/T, three 5-bit letters offset by 0x60 after one pad bit.
MDHD = cs.Struct(
    "version" / cs.Int8ub,
    "flags" / cs.Int24ub,
    "times" / _by_version(_TIMES_V0, _TIMES_V1),
    "timescale" / cs.Int32ub,
    "duration" / _by_version(cs.Int32ub, cs.Int64ub),
    "language" / cs.BitStruct("pad" / cs.Bit, "letters" / cs.Array(3, cs.BitsInteger(5))),
    "pre_defined" / cs.Int16ub,
)

# hdlr (§8.4.3); the name is a null-terminated UTF-8 string (read leniently).
HDLR = cs.Struct(
    "version" / cs.Int8ub,
    "flags" / cs.Int24ub,
    "pre_defined" / cs.Int32ub,
    "handler_type" / cs.Bytes(4),
    "reserved" / cs.Bytes(12),
    "name" / cs.GreedyBytes,
)

# vmhd (§12.1.2), smhd (§12.2.2)
VMHD = cs.Struct(
    "version" / cs.Int8ub,
    "flags" / cs.Int24ub,
    "graphicsmode" / cs.Int16ub,
    "opcolor" / cs.Array(3, cs.Int16ub),
)
SMHD = cs.Struct("version" / cs.Int8ub, "flags" / cs.Int24ub, "balance" / cs.Int16sb, "reserved" / cs.Int16ub)
# nmhd (§8.4.5.2): the null media header of streams other than visual and audio, a bare FullBox.
NMHD = FULL_BOX

# dref (§8.7.2) holding one self-contained 'url ' entry (flags 1: the media data is in this file)
DREF_HEAD = cs.Struct("version" / cs.Int8ub, "flags" / cs.Int24ub, "entry_count" / cs.Int32ub)

# stsd (§8.5.2) head; the entries follow as boxes.
STSD_HEAD = DREF_HEAD

# SampleEntry (§8.5.2.2) + AudioSampleEntry (§12.2.3) / VisualSampleEntry (§12.1.3) fixed fields; an
# MpegSampleEntry 'mp4s' (14496-14 §5.6) is the bare SampleEntry (SAMPLE_ENTRY_HEAD) + esds.
AUDIO_SAMPLE_ENTRY = cs.Struct(
    "reserved" / cs.Bytes(6),
    "data_reference_index" / cs.Int16ub,
    "reserved2" / cs.Bytes(8),
    "channelcount" / cs.Int16ub,
    "samplesize" / cs.Int16ub,
    "pre_defined" / cs.Int16ub,
    "reserved3" / cs.Int16ub,
    "samplerate" / cs.Int32ub,
)
VISUAL_SAMPLE_ENTRY = cs.Struct(
    "reserved" / cs.Bytes(6),
    "data_reference_index" / cs.Int16ub,
    "pre_defined" / cs.Int16ub,
    "reserved2" / cs.Int16ub,
    "pre_defined2" / cs.Bytes(12),
    "width" / cs.Int16ub,
    "height" / cs.Int16ub,
    "horizresolution" / cs.Int32ub,
    "vertresolution" / cs.Int32ub,
    "reserved3" / cs.Int32ub,
    "frame_count" / cs.Int16ub,
    "compressorname" / cs.Bytes(32),
    "depth" / cs.Int16ub,
    "pre_defined3" / cs.Int16sb,
)
SAMPLE_ENTRY_HEAD = cs.Struct("reserved" / cs.Bytes(6), "data_reference_index" / cs.Int16ub)

# Sample tables.  The readers check entry_count against the box size with TABLE_HEAD before parsing the
# whole table, so a declared count never makes construct read (or allocate) past the box.
TABLE_HEAD = cs.Struct("version" / cs.Int8ub, "flags" / cs.Int24ub, "entry_count" / cs.Int32ub)


class PackedArray(cs.Construct):  # type: ignore[misc]
    """``count`` big-endian integers of one struct format, converted in one call.

    construct's ``Array`` costs microseconds per element (seconds for an hour of 30 fps planes) and its
    compiled form costs startup time and raises ``struct.error`` on short data; this keeps construct's
    stream and error handling (a short read is a ``StreamError``) at the speed of ``struct``.
    """

    def __init__(self, count: object, fmt: str) -> None:
        super().__init__()
        self.count = count
        self.fmt = fmt
        self.width = struct.calcsize(">" + fmt)

    def _parse(self, stream: object, context: object, path: str) -> list[int]:
        n = cs.core.evaluate(self.count, context)
        data = cs.core.stream_read(stream, n * self.width, path)
        return list(struct.unpack(f">{n}{self.fmt}", data))

    def _build(self, obj: list[int], stream: object, context: object, path: str) -> list[int]:
        n = cs.core.evaluate(self.count, context)
        if len(obj) != n:
            raise cs.RangeError(f"expected {n} values, found {len(obj)}", path=path)
        try:
            data = struct.pack(f">{n}{self.fmt}", *obj)
        except struct.error as e:
            raise cs.FormatFieldError(str(e), path=path) from None
        cs.core.stream_write(stream, data, len(data), path)
        return obj

    def _sizeof(self, context: object, path: str) -> int:
        return int(cs.core.evaluate(self.count, context)) * self.width


def _table(per_entry: int, fmt: str) -> cs.Construct:
    """FullBox + entry_count + entry_count entries of ``per_entry`` values each (flattened)."""
    return cs.Struct(
        "version" / cs.Int8ub,
        "flags" / cs.Int24ub,
        "entry_count" / cs.Int32ub,
        "table" / PackedArray(cs.this.entry_count * per_entry, fmt),
    )


STTS = _table(2, "I")  # §8.6.1.2: (sample_count, sample_delta)
CTTS_V0 = _table(2, "I")  # §8.6.1.3: (sample_count, sample_offset), offsets unsigned
CTTS_V1 = _table(2, "i")  # version 1: signed offsets (the counts are < 2^31 whenever they fit the file)
STSC = _table(3, "I")  # §8.7.4: (first_chunk, samples_per_chunk, sample_description_index)
STCO = _table(1, "I")  # §8.7.5
CO64 = _table(1, "Q")
STSS = _table(1, "I")  # §8.6.2: 1-based sync sample numbers
STSZ_HEAD = cs.Struct(
    "version" / cs.Int8ub, "flags" / cs.Int24ub, "sample_size" / cs.Int32ub, "sample_count" / cs.Int32ub
)
STSZ = cs.Struct(  # §8.7.3: a table only when sample_size is 0
    "version" / cs.Int8ub,
    "flags" / cs.Int24ub,
    "sample_size" / cs.Int32ub,
    "sample_count" / cs.Int32ub,
    "entries" / cs.If(cs.this.sample_size == 0, PackedArray(cs.this.sample_count, "I")),
)
