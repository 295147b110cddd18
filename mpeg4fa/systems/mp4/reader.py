"""Reading an MP4 file: :func:`read_mp4` (the package docstring says what is covered).

Reading parses every box it needs with construct, checks every declared size against its parent before
anything is read from it, checks that the sample tables agree and that every sample lies inside an ``mdat``,
and returns typed objects; unknown boxes are listed and skipped.  Errors are
:class:`~mpeg4fa.errors.InputError` with ``bit = byte offset * 8`` and a box path such as
``moov -> trak[1] -> mdia -> minf -> stbl -> stsz`` (``trak`` is always indexed, from 0; another box type
only from its second occurrence in one parent on).
"""

from __future__ import annotations

import io
import struct
from bisect import bisect_right
from collections.abc import Iterable, Sequence
from fractions import Fraction
from typing import NamedTuple

import construct as cs

from ...errors import InputError, UnsupportedError
from ..access_unit import AccessUnit, StreamKind
from ..descriptors import ESDescriptor, ParseContext, parse_es_descriptor, parse_initial_object_descriptor
from ..kinds import stream_kind
from ._boxes import (
    AUDIO_SAMPLE_ENTRY,
    CO64,
    CTTS_V0,
    CTTS_V1,
    FTYP,
    FULL_BOX,
    HDLR,
    MDHD,
    MVHD,
    SAMPLE_ENTRY_HEAD,
    STCO,
    STSC,
    STSD_HEAD,
    STSS,
    STSZ,
    STSZ_HEAD,
    STTS,
    TABLE_HEAD,
    TKHD,
    VISUAL_SAMPLE_ENTRY,
)
from .model import BoxInfo, IgnoredTrack, Mp4File, Mp4Track

__all__ = ["MAX_BOXES", "MAX_BOX_DEPTH", "read_mp4"]

_CONTAINERS = frozenset({"moov", "trak", "mdia", "minf", "dinf", "stbl", "edts"})

MAX_BOX_DEPTH = 32
"""Boxes nest at most this deep (a project cap: mpeg4fa's files nest 8 deep, at
``moov -> trak -> mdia -> minf -> stbl -> stsd -> mp4a -> esds``, and real files fewer than 10); a deeper
box is an :class:`~mpeg4fa.errors.InputError` naming the cap, its offset and its box path."""

MAX_BOXES = 100_000
"""A file holds at most this many boxes (a project cap): every box is listed in :attr:`Mp4File.boxes`
(a few hundred bytes each, 30 MB for the cap), so their number bounds the reader's time and memory however
the file is made: mpeg4fa's files have about 30, other writers' non-fragmented files a few dozen."""

_BOX_HEADER = struct.Struct(">I4s")  # 14496-12 §4.2: size, type (BOX_HEADER in _boxes.py, at struct's speed)
_LARGE_SIZE = struct.Struct(">Q")


class _TooManyBoxes(InputError):
    """MAX_BOXES reached: never taken for another writer's malformed ``udta``, which is otherwise ignored."""


def _fourcc(raw: bytes) -> str:
    return raw.decode("latin-1") if all(0x20 <= b < 0x7F for b in raw) else "0x" + raw.hex()


class _Box(NamedTuple):  # a tuple: one is made for every box (a frozen dataclass costs several times more)
    type: str
    offset: int
    header: int
    end: int
    path: tuple[str, ...]

    @property
    def body(self) -> int:
        return self.offset + self.header

    @property
    def size(self) -> int:
        return self.end - self.offset


class _Reader:
    def __init__(self, data: bytes, source: str | None) -> None:
        self.data = data
        self.source = source
        self.boxes: list[BoxInfo] = []
        self.tree: dict[int, list[_Box]] = {}  # container offset -> its children, from the one walk
        self.fourccs: dict[bytes, str] = {}  # box type bytes -> name, made once per type

    # -- errors and framing ------------------------------------------------------------------------------

    def error(
        self,
        message: str,
        offset: int,
        path: tuple[str, ...],
        cls: type[InputError] = InputError,
        *,
        hint: str | None = None,
    ) -> InputError:
        return cls(message, source=self.source, bit=offset * 8, path=path, hint=hint)

    def children(self, start: int, end: int, path: tuple[str, ...]) -> list[_Box]:
        """The boxes in ``data[start:end]``, each checked to fit inside it.

        The children of container boxes are walked too (kept in ``tree``), with an explicit stack, not
        recursion: a box nested deeper than :data:`MAX_BOX_DEPTH` is an error, whatever the file holds.
        """
        out: list[_Box] = []
        # (next offset, end, path, the list the boxes go to, type counts): one entry per open container
        stack: list[tuple[int, int, tuple[str, ...], list[_Box], dict[str, int]]] = [(start, end, path, out, {})]
        while stack:
            pos, end, path, found, seen = stack.pop()
            if pos >= end:
                continue
            box = self.box_at(pos, end, path, seen)
            found.append(box)
            stack.append((box.end, end, path, found, seen))  # this level goes on after the box
            if box.type in _CONTAINERS:
                kids: list[_Box] = []
                self.tree[box.offset] = kids
                stack.append((box.body, box.end, box.path, kids, {}))
        return out

    def box_at(self, pos: int, end: int, path: tuple[str, ...], seen: dict[str, int]) -> _Box:
        """The box whose header is at ``pos`` inside ``data[:end]`` (in the parent at ``path``), checked and listed."""
        if end - pos < 8:
            raise self.error(
                f"expected a box header (8 bytes), found {end - pos} byte(s) before the end "
                f"of {'the file' if not path else repr(path[-1])}",
                pos,
                path,
            )
        if len(self.boxes) >= MAX_BOXES:
            raise self.error(
                f"the file has more than {MAX_BOXES} (MAX_BOXES) boxes, more than mpeg4fa reads",
                pos,
                path,
                _TooManyBoxes,
                hint="mpeg4fa's files have about 30 boxes: the file is damaged or not one mpeg4fa can read",
            )
        size, raw = _BOX_HEADER.unpack_from(self.data, pos)  # struct, not construct: this runs for every box
        kind = self.fourccs.get(raw) or self.fourccs.setdefault(raw, _fourcc(raw))
        count = seen.get(kind, 0)
        seen[kind] = count + 1
        name = f"{kind}[{count}]" if kind == "trak" or count else kind
        here = (*path, name)
        if len(here) > MAX_BOX_DEPTH:
            raise self.error(
                f"box '{kind}' is nested {len(here)} levels deep, more than the {MAX_BOX_DEPTH} "
                "(MAX_BOX_DEPTH) mpeg4fa reads",
                pos,
                here,
                hint="real MP4 files nest fewer than 10 levels: the file is damaged",
            )
        header = 8
        if size == 1:
            if end - pos < 16:
                raise self.error("the 64-bit box size is cut off", pos + 8, here)
            (size,) = _LARGE_SIZE.unpack_from(self.data, pos + 8)
            header = 16
        elif size == 0:
            size = end - pos  # "extends to the end of the file" (here: of the enclosing box)
        if kind == "uuid":
            header += 16
        if size < header:
            raise self.error(f"box '{kind}' declares {size} bytes, less than its {header}-byte header", pos, here)
        if size > end - pos:
            where = "the file" if not path else f"'{path[-1]}'"
            raise self.error(
                f"box '{kind}' declares {size} bytes but only {end - pos} remain in {where}",
                pos,
                here,
                hint="the file is truncated or the box size is wrong",
            )
        box = _Box(kind, pos, header, pos + size, here)
        self.boxes.append(BoxInfo(pos, size, " -> ".join(here), kind, header))
        return box

    def kids(self, box: _Box) -> list[_Box]:
        """The children of a container box (walked, checked and listed with the file's first walk)."""
        return self.tree[box.offset]

    def one(self, boxes: list[_Box], kind: str, parent: _Box, required: bool = True) -> _Box | None:
        found = [b for b in boxes if b.type == kind]
        if len(found) > 1:
            raise self.error(f"more than one '{kind}' box", found[1].offset, found[1].path)
        if not found and required:
            raise self.error(f"'{parent.type}' has no '{kind}' box", parent.offset, parent.path)
        return found[0] if found else None

    def need(self, boxes: list[_Box], kind: str, parent: _Box) -> _Box:
        box = self.one(boxes, kind, parent)
        assert box is not None  # one() raised otherwise
        return box

    def parse(self, struct: cs.Construct, box: _Box, start: int | None = None) -> tuple[cs.Container, int]:
        """``struct`` over the box body (from ``start``); construct errors become InputError at their byte."""
        begin = box.body if start is None else start
        stream = io.BytesIO(self.data[begin : box.end])
        try:
            return struct.parse_stream(stream), begin + stream.tell()
        except cs.ConstructError as e:
            detail = str(e).splitlines()[-1].strip() if str(e) else type(e).__name__
            raise self.error(f"malformed '{box.type}' box: {detail}", begin + stream.tell(), box.path) from None

    def table(self, struct: cs.Construct, box: _Box, per_entry: int, entry_bytes: int) -> tuple[int, list[int]]:
        """(version, flat values) of a FullBox table, its entry_count checked against the box first."""
        head, _ = self.parse(TABLE_HEAD, box)
        room = box.end - box.body - 8
        if head.entry_count * entry_bytes > room:
            raise self.error(
                f"'{box.type}' declares {head.entry_count} entries ({head.entry_count * entry_bytes} "
                f"bytes) but the box holds {room} bytes",
                box.body + 4,
                box.path,
            )
        parsed, _ = self.parse(struct, box)
        values = list(parsed.table)
        assert len(values) == head.entry_count * per_entry
        return head.version, values


def read_mp4(data: bytes, source: str | None = None, *, require: Iterable[StreamKind] = ()) -> Mp4File:
    """Parse an MP4 file held in memory.

    Args:
        data: the whole file.
        source: its name, for error messages.
        require: stream kinds that must be present (else :class:`InputError`).

    Raises:
        InputError: a malformed or truncated file, sizes past their parent, sample tables that disagree,
            samples outside ``mdat``, a required track missing.
        UnsupportedError: well-formed features mpeg4fa does not read (several sample descriptions).
    """
    r = _Reader(bytes(data), source)
    top = r.children(0, len(r.data), ())
    if not top:
        raise r.error("the file is empty: expected an 'ftyp' box", 0, ())
    if top[0].type != "ftyp":
        raise r.error(
            f"expected an 'ftyp' box first, found '{top[0].type}'",
            0,
            top[0].path,
            hint="this is not an MP4 / ISO base media file",
        )
    ftyp, _ = r.parse(FTYP, top[0])
    moovs = [b for b in top if b.type == "moov"]
    if len(moovs) != 1:
        raise r.error(
            "no 'moov' box" if not moovs else "more than one 'moov' box",
            moovs[1].offset if moovs else 0,
            moovs[1].path if moovs else (),
        )
    moov = moovs[0]
    mdats = sorted((b.body, b.end) for b in top if b.type == "mdat")
    moov_kids = r.kids(moov)
    mvhd, _ = r.parse(MVHD, r.need(moov_kids, "mvhd", moov))
    if mvhd.timescale == 0:
        raise r.error("mvhd timescale is 0", r.need(moov_kids, "mvhd", moov).body + 12, (*moov.path, "mvhd"))
    iod = None
    iods_box = r.one(moov_kids, "iods", moov, required=False)
    if iods_box is not None:
        iod = parse_initial_object_descriptor(
            r.data, iods_box.body + 4, iods_box.end, ParseContext(0, source, iods_box.path)
        )
    tracks: list[Mp4Track] = []
    ignored: list[IgnoredTrack] = []
    ids: set[int] = set()
    for trak in (b for b in moov_kids if b.type == "trak"):
        track = _read_trak(r, trak, mdats)
        if track.track_id in ids:
            raise r.error(f"track_ID {track.track_id} is used twice", trak.offset, trak.path)
        ids.add(track.track_id)
        (tracks if isinstance(track, Mp4Track) else ignored).append(track)  # type: ignore[arg-type]
    user_data: list[tuple[str, bytes]] = []
    udta = r.one(moov_kids, "udta", moov, required=False)
    if udta is not None:
        try:  # other writers' udta may hold non-box data (a QuickTime 0 terminator): then it is not ours
            children = r.children(udta.body, udta.end, udta.path)
        except _TooManyBoxes:
            raise
        except InputError:
            children = []
        user_data = [(child.type, r.data[child.body : child.end]) for child in children]
    result = Mp4File(
        user_data=tuple(user_data),
        major_brand=_fourcc(ftyp.major_brand),
        minor_version=ftyp.minor_version,
        compatible_brands=tuple(_fourcc(b) for b in ftyp.compatible_brands),
        timescale=mvhd.timescale,
        duration=mvhd.duration,
        tracks=tuple(tracks),
        ignored_tracks=tuple(ignored),
        iod=iod,
        boxes=tuple(sorted(r.boxes, key=lambda b: b.offset)),
        source=source,
    )
    for kind in require:
        result.track(kind)
    return result


def _language(letters: Sequence[int]) -> str:
    text = "".join(chr(v + 0x60) for v in letters)
    return text if all("a" <= c <= "z" for c in text) else "und"


def _read_trak(r: _Reader, trak: _Box, mdats: list[tuple[int, int]]) -> Mp4Track | IgnoredTrack:
    kids = r.kids(trak)
    tkhd, _ = r.parse(TKHD, r.need(kids, "tkhd", trak))
    mdia = r.need(kids, "mdia", trak)
    mdia_kids = r.kids(mdia)
    mdhd_box = r.need(mdia_kids, "mdhd", mdia)
    mdhd, _ = r.parse(MDHD, mdhd_box)
    if mdhd.timescale == 0:
        raise r.error("mdhd timescale is 0", mdhd_box.body + (20 if mdhd.version else 12), mdhd_box.path)
    hdlr, _ = r.parse(HDLR, r.need(mdia_kids, "hdlr", mdia))
    minf = r.need(mdia_kids, "minf", mdia)
    stbl = r.need(r.kids(minf), "stbl", minf)
    stbl_kids = r.kids(stbl)
    handler = _fourcc(hdlr.handler_type)
    handler_name = bytes(hdlr.name).split(b"\0", 1)[0].decode("utf-8", "replace")

    # Sample description: exactly one entry is used.
    stsd = r.need(stbl_kids, "stsd", stbl)
    head, after = r.parse(STSD_HEAD, stsd)
    entries = r.children(after, stsd.end, stsd.path)
    if head.entry_count != len(entries) or not entries:
        raise r.error(
            f"stsd declares {head.entry_count} sample entries and holds {len(entries)}",
            stsd.body + 4,
            stsd.path,
        )
    entry = entries[0]
    audio = visual = None
    if entry.type == "mp4a":
        audio, pos = r.parse(AUDIO_SAMPLE_ENTRY, entry)
        pos += {1: 16, 2: 36}.get(int.from_bytes(audio.reserved2[:2], "big"), 0)  # QuickTime sound v1/v2
    elif entry.type == "mp4v":
        visual, pos = r.parse(VISUAL_SAMPLE_ENTRY, entry)
    elif entry.type == "mp4s":
        _, pos = r.parse(SAMPLE_ENTRY_HEAD, entry)
    else:
        pos = -1
    es: ESDescriptor | None = None
    if pos >= 0:
        if pos > entry.end:
            raise r.error(f"sample entry '{entry.type}' is shorter than its fixed fields", entry.offset, entry.path)
        esds = r.one(r.children(pos, entry.end, entry.path), "esds", entry, required=False)
        if esds is not None:
            _, start = r.parse(FULL_BOX, esds)
            es, _ = parse_es_descriptor(r.data, start, esds.end, ParseContext(0, r.source, esds.path))

    units = _read_samples(r, stbl, stbl_kids, mdats, len(entries))
    if es is None:
        return IgnoredTrack(tkhd.track_id, handler, entry.type, f"sample entry '{entry.type}' without an esds")
    config = es.decoder_config
    kind, why = stream_kind(config.object_type_indication, config.stream_type, config.decoder_specific_info)
    if kind is None:
        return IgnoredTrack(tkhd.track_id, handler, entry.type, why)
    tick = Fraction(1, mdhd.timescale)
    aus = tuple(AccessUnit(kind, dts, cts, dur, tick, rap, payload) for dts, cts, dur, rap, payload in units)
    return Mp4Track(
        kind=kind,
        track_id=tkhd.track_id,
        timescale=mdhd.timescale,
        duration=mdhd.duration,
        language=_language(mdhd.language.letters),
        handler_type=handler,
        handler_name=handler_name,
        sample_entry=entry.type,
        es_descriptor=es,
        access_units=aus,
        sample_rate=audio.samplerate >> 16 if audio is not None else 0,
        channel_count=audio.channelcount if audio is not None else 0,
        width=visual.width if visual is not None else 0,
        height=visual.height if visual is not None else 0,
    )


def _per_sample(r: _Reader, box: _Box, runs: list[int], count: int) -> list[int]:
    """The (sample_count, value) runs of an ``stts`` or ``ctts`` table as one value per sample.

    The runs must describe exactly the ``count`` samples of ``stsz``.
    """
    total = sum(runs[0::2])
    if total != count:
        raise r.error(
            f"{box.type} describes {total} samples but stsz has {count}",
            box.body + 4,
            box.path,
            hint="the sample tables disagree",
        )
    return [value for n, value in zip(runs[0::2], runs[1::2]) for _ in range(n)]


def _read_samples(
    r: _Reader,
    stbl: _Box,
    kids: list[_Box],
    mdats: list[tuple[int, int]],
    n_entries: int,
) -> list[tuple[int, int, int, bool, bytes]]:
    """(dts, cts, duration, random_access, payload) per sample, after checking that the tables agree.

    Every count is bounded by its box's size (or, for a constant sample size, by the file's size) before
    any list is expanded from it.
    """
    data = r.data
    stsz = r.need(kids, "stsz", stbl)
    head, _ = r.parse(STSZ_HEAD, stsz)
    count = head.sample_count
    if head.sample_size == 0:
        room = stsz.end - stsz.body - 12
        if count * 4 > room:
            raise r.error(
                f"stsz declares {count} sample sizes ({count * 4} bytes) but holds {room} bytes",
                stsz.body + 8,
                stsz.path,
            )
        sizes = list(r.parse(STSZ, stsz)[0].entries)
    else:
        if count * head.sample_size > len(data):
            raise r.error(
                f"stsz declares {count} samples of {head.sample_size} bytes, more than the {len(data)}-byte file holds",
                stsz.body + 4,
                stsz.path,
            )
        sizes = [head.sample_size] * count

    stts = r.need(kids, "stts", stbl)
    durations = _per_sample(r, stts, r.table(STTS, stts, 2, 8)[1], count)

    offsets = [0] * count
    ctts = r.one(kids, "ctts", stbl, required=False)
    if ctts is not None:
        head_c, _ = r.parse(TABLE_HEAD, ctts)
        offsets = _per_sample(r, ctts, r.table(CTTS_V1 if head_c.version == 1 else CTTS_V0, ctts, 2, 8)[1], count)

    sync: set[int] | None = None
    stss = r.one(kids, "stss", stbl, required=False)
    if stss is not None:
        _, numbers = r.table(STSS, stss, 1, 4)
        for k, number in enumerate(numbers):
            if not 1 <= number <= count or (k and number <= numbers[k - 1]):
                raise r.error(
                    f"stss entry {k} is sample {number}: expected increasing numbers in 1..{count}",
                    stss.body + 8 + 4 * k,
                    stss.path,
                )
        sync = set(numbers)

    stco = r.one(kids, "stco", stbl, required=False)
    co64 = r.one(kids, "co64", stbl, required=False)
    if (stco is None) == (co64 is None):
        raise r.error("expected exactly one of 'stco' and 'co64'", stbl.offset, stbl.path)
    chunk_box = stco if stco is not None else co64
    assert chunk_box is not None
    _, chunk_offsets = r.table(STCO if stco is not None else CO64, chunk_box, 1, 4 if stco is not None else 8)

    stsc = r.need(kids, "stsc", stbl)
    _, flat = r.table(STSC, stsc, 3, 12)
    rows = list(zip(flat[0::3], flat[1::3], flat[2::3]))
    n_chunks = len(chunk_offsets)
    described = 0
    for k, (first, per_chunk, description) in enumerate(rows):
        at = stsc.body + 8 + 12 * k
        previous = rows[k - 1][0] if k else 0
        if first <= previous or first > n_chunks:
            raise r.error(
                f"stsc entry {k}: first_chunk {first} must increase and be within 1..{n_chunks}",
                at,
                stsc.path,
                hint="the sample tables disagree",
            )
        if per_chunk == 0:
            raise r.error(f"stsc entry {k}: samples_per_chunk is 0", at + 4, stsc.path)
        if not 1 <= description <= n_entries:
            raise r.error(
                f"stsc entry {k}: sample_description_index {description} is not in 1..{n_entries}",
                at + 8,
                stsc.path,
            )
        if description != 1:
            raise r.error("samples use several sample descriptions", at + 8, stsc.path, UnsupportedError)
        last = rows[k + 1][0] if k + 1 < len(rows) else n_chunks + 1
        described += (last - first) * per_chunk
    if (rows and rows[0][0] != 1) or described != count or (n_chunks and not rows):
        raise r.error(
            f"stsc and {chunk_box.type} place {described} samples in {n_chunks} chunks, but stsz has {count}",
            stsc.offset,
            stsc.path,
            hint="the sample tables disagree",
        )

    # Slice the samples, each chunk checked to lie inside one mdat payload.
    starts = [start for start, _ in mdats]
    out: list[tuple[int, int, int, bool, bytes]] = []
    sample = 0
    dts = 0
    for k, (first, per_chunk, _) in enumerate(rows):
        last = rows[k + 1][0] if k + 1 < len(rows) else n_chunks + 1
        for chunk in range(first - 1, last - 1):
            position = chunk_offsets[chunk]
            length = sum(sizes[sample : sample + per_chunk])
            m = bisect_right(starts, position) - 1
            if m < 0 or position + length > mdats[m][1]:
                raise r.error(
                    f"chunk {chunk + 1} ({length} bytes at offset {position}) is not inside an 'mdat' box",
                    chunk_box.body + 8 + (4 if stco is not None else 8) * chunk,
                    chunk_box.path,
                    hint="the file is truncated or its chunk offsets are wrong",
                )
            for _ in range(per_chunk):
                size = sizes[sample]
                cts = dts + offsets[sample]
                if cts < 0:
                    raise r.error(
                        f"sample {sample + 1} has a negative composition time {cts}",
                        ctts.offset if ctts is not None else stbl.offset,
                        ctts.path if ctts is not None else stbl.path,
                    )
                out.append(
                    (
                        dts,
                        cts,
                        durations[sample],
                        sync is None or sample + 1 in sync,
                        data[position : position + size],
                    )
                )
                position += size
                dts += durations[sample]
                sample += 1
    return out
