"""The syntax structures of the FBA elementary stream, each written once for reading and writing.

One function per structure, named as in ISO/IEC 14496-2 (names reconstructed in fba.md s1, s6 from the
reference-derived [VD]/[VE] code; the normative tables were not available, so every structure here is
UNVERIFIED against the standard).  A function receives a :class:`SyntaxIO`: a :class:`SyntaxReader` fills
the :class:`FbaPlane` from the bits, a :class:`SyntaxWriter` writes the plane's values.  Values are the
coded ones (quantised levels); quantisation and reconstruction live in :mod:`.quant` and the codec.

Errors in the data raise :class:`~mpeg4fa.errors.InputError` with the bit offset and the syntax path,
e.g. ``fba_object -> fba_object_plane[17] -> fba_object_plane_data -> marker_bit``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cache, lru_cache

import mpeg4fa.codecs.fba.core as _core  # a module reference: core.select() rebinds its functions

from ...bits.syntax_io import SyntaxElement
from ...bits.syntax_io import SyntaxIO as _BaseIO
from ...bits.syntax_io import SyntaxReader as _BaseReader
from ...bits.syntax_io import SyntaxWriter as _BaseWriter
from ...errors import InputError, UnsupportedError, UsageError
from ...face.tables import FAPS, NUM_FAPS
from ...table.fap_table import MAX_FRAMES
from .constants import (
    BAP_PARAMSET_MASK,
    DCT_CODING,
    DEFAULT_RANGE_CODES,
    FAP_PARAMSET_MASK,
    FBA_OBJECT_PLANE_START_CODE,
    GROUP_BOUNDS,
    HIGH_LEVEL_SYMBOL_FIELDS,
    LOW_LEVEL_FAPS,
    MARKER_BEFORE,
    NUM_GROUPS,
    START_CODE_PREFIX,
    USER_DATA_START_CODE,
    VISUAL_OBJECT_SEQUENCE_START_CODE,
    VISUAL_OBJECT_START_CODE,
)
from .core import SegmentModel as Model
from .layout import Layout, layout_for
from .quant import high_level_ranges, range_bounds

__all__ = [
    "FIELD_NAMES_BY_FAP",
    "CodingState",
    "FbaPlane",
    "StreamHeader",
    "SyntaxElement",
    "SyntaxIO",
    "SyntaxReader",
    "SyntaxWriter",
    "decode_expression",
    "decode_fap_group_mask",
    "decode_frame_rate",
    "decode_i_segment",
    "decode_ifap",
    "decode_new_minmax",
    "decode_pfap",
    "decode_skip_frames",
    "decode_time_code",
    "decode_viseme",
    "fba_object_plane",
    "fba_object_plane_data",
    "fba_object_plane_header",
    "next_start_code",
    "nextbits_bytealigned",
    "pack_range_list",
    "range_list_bits",
    "store_range_list",
    "user_data",
    "visual_object",
    "visual_object_sequence_start",
]

FIELD_NAMES_BY_FAP = {f.number: f.name for f in FAPS}
# The element names of an I plane's masks and range codes, made once (formatting them per element was a
# tenth of an I plane's time).
_MASK_NAMES = tuple(f"fap_mask[{index + 1}]" for index in range(NUM_FAPS))
_RANGE_NAMES = {
    name: {number: f"{name}[{FIELD_NAMES_BY_FAP[number]}]" for number in LOW_LEVEL_FAPS}
    for name in ("i_new_max", "i_new_min", "p_new_max", "p_new_min")
}
_VISEME_SYMBOLS = HIGH_LEVEL_SYMBOL_FIELDS[:3]  # columns 0, 1, 2
_EXPRESSION_SYMBOLS = HIGH_LEVEL_SYMBOL_FIELDS[3:]  # columns 4, 5, 6, 7


class SyntaxIO(_BaseIO):
    """The generic element operations (:mod:`mpeg4fa.bits.syntax_io`) plus FBA's arithmetic segments."""

    def segment(
        self,
        name: str,
        models: Sequence[Model],
        symbols: Sequence[int] | None,
        names: Sequence[str],
        mins: Sequence[int],
    ) -> list[int]:
        """One arithmetic-coded segment: decode ``len(models)`` symbols, or encode ``symbols``.

        ``names`` and ``mins`` (symbol = level - min) only label the trace.
        """
        raise NotImplementedError

    def next_bytealigned_code(self) -> int | None:
        """The 32 bits after next_start_code() stuffing, if they start with 0x000001 (reader only)."""
        return None


class SyntaxReader(_BaseReader, SyntaxIO):
    """Reads FBA syntax elements from a :class:`~mpeg4fa.bits.BitReader`.

    ``segments``, if a list, receives ``(start, end)`` per segment read (:mod:`.legacy`); the decoder then
    reads P planes through this class too, as when tracing.
    """

    segments: list[tuple[int, int]] | None = None

    def segment(
        self,
        name: str,
        models: Sequence[Model],
        symbols: Sequence[int] | None,
        names: Sequence[str],
        mins: Sequence[int],
    ) -> list[int]:
        start = self.bits.tell()
        offsets: list[int] | None = [] if self.trace is not None else None
        try:
            out, end = _core.decode_segment(self.bits.data, self.bits.nbits, start, models, offsets)
        except InputError as e:
            raise self.error(e.message, bit=e.bit, name=name, cls=type(e)) from None
        if self.trace is not None and offsets is not None:
            self.record(start, end - start, name, f"{len(out)} symbol(s)", "arithmetic-coded segment")
            for sym, model, label, bit, low in zip(out, models, names, offsets, mins):
                size = model if isinstance(model, int) else model.n
                self.record(bit, None, label, sym + low, f"symbol {sym} of 0..{size - 1}")
        if self.segments is not None:
            self.segments.append((start, end))
        self.bits.seek(end)
        return out

    def next_bytealigned_code(self) -> int | None:
        pos = self.bits.tell()
        stuffing = 8 - (pos & 7)  # next_start_code() writes at least one bit: 0 then 1s
        code = self.bits.peek_u(32, pos + stuffing)
        if code is None or code >> 8 != START_CODE_PREFIX:
            return None
        return code


class SyntaxWriter(_BaseWriter, SyntaxIO):
    """Writes FBA syntax elements to a :class:`~mpeg4fa.bits.BitWriter`.

    ``segments``, if a list, receives ``(start, end, slack)`` per segment written (:func:`.arith.flush_slack`):
    the encoder needs them to keep reference-derived decoders reading (:mod:`.legacy`).
    """

    segments: list[tuple[int, int, int]] | None = None

    def segment(
        self,
        name: str,
        models: Sequence[Model],
        symbols: Sequence[int] | None,
        names: Sequence[str],
        mins: Sequence[int],
    ) -> list[int]:
        if symbols is None:
            raise UsageError(f"{name}: no symbols to write")
        slack: list[int] = []
        value, nbits = _core.encode_segment(models, symbols, slack)
        start = self.bits.tell()
        self.record(start, nbits, name, f"{len(symbols)} symbol(s)", "arithmetic-coded segment")
        self.bits.write_u(value, nbits)
        if self.segments is not None:
            self.segments.append((start, start + nbits, slack[0]))
        return list(symbols)


# -- stream-level structures ------------------------------------------------------------------------------
@dataclass(slots=True)
class StreamHeader:
    """What precedes the fba_object: VOS and VO headers, or nothing (style ``"none"``, as Visage writes)."""

    style: str = "vos"  # "vos": VOS + VO headers; "vo": VO header only; "none": starts at fba_object
    profile_and_level_indication: int | None = None
    is_visual_object_identifier: bool = False
    visual_object_verid: int = 0
    visual_object_priority: int = 0
    visual_object_type: int = 4
    user_data: list[bytes] = field(default_factory=list)


def next_start_code(io: SyntaxIO) -> None:
    """(14496-2 §5.2.4; fba.md s1 [WS], [VE] next_start_code) A '0' then '1's to the byte boundary.

    When already aligned the stuffing is the full byte 0x7F.
    """
    io.path.append("next_start_code")
    pos = io.tell()
    count = 8 - (pos & 7)
    pattern = (1 << (count - 1)) - 1  # 0111...
    got = io.u("stuffing", count, pattern)
    if got != pattern:
        raise io.error(
            f"next_start_code() stuffing must be {pattern:0{count}b}, found {got:0{count}b}",
            bit=pos,
            name="stuffing",
        )
    io.path.pop()


def nextbits_bytealigned(io: SyntaxIO) -> int | None:
    """(14496-2 §5.2.4 nextbits_bytealigned(), as [VB]) The start code after the stuffing, if any."""
    return io.next_bytealigned_code()


def user_data(io: SyntaxIO, header: StreamHeader) -> None:
    """(14496-2 §6.2.2 user_data()) user_data_start_code then bytes up to the next start-code prefix.

    Only read: the encoder writes no user data.
    """
    io.path.append("user_data")
    io.u("user_data_start_code", 32, USER_DATA_START_CODE)
    payload = bytearray()
    while True:
        if isinstance(io, SyntaxReader):
            nxt = io.bits.peek_u(24)
            if nxt is None or nxt == START_CODE_PREFIX:
                break
        else:
            break
        payload.append(io.u("user_data", 8))
    header.user_data.append(bytes(payload))
    io.path.pop()


def _user_data_loop(io: SyntaxIO, header: StreamHeader) -> None:
    if isinstance(io, SyntaxReader):
        while io.bits.is_aligned() and io.bits.peek_u(32) == USER_DATA_START_CODE:
            user_data(io, header)


def visual_object_sequence_start(io: SyntaxIO, header: StreamHeader) -> None:
    """(14496-2 §6.2.2 VisualObjectSequence(); fba.md s1 [WS]) Start code and profile_and_level_indication."""
    io.path.append("visual_object_sequence")
    code = io.u("visual_object_sequence_start_code", 32, VISUAL_OBJECT_SEQUENCE_START_CODE)
    if code != VISUAL_OBJECT_SEQUENCE_START_CODE:
        raise io.error(f"expected visual_object_sequence_start_code 0x000001B0, found 0x{code:08X}", bit=io.tell() - 32)
    header.profile_and_level_indication = io.u(
        "profile_and_level_indication", 8, header.profile_and_level_indication or 0
    )
    _user_data_loop(io, header)
    io.path.pop()


def visual_object(io: SyntaxIO, header: StreamHeader) -> None:
    """(14496-2 §6.2.2 VisualObject(); fba.md s1 [WS]) The VO header up to the FBA object.

    Raises:
        UnsupportedError: visual_object_type is not FBA (0100).
    """
    io.path.append("visual_object")
    code = io.u("visual_object_start_code", 32, VISUAL_OBJECT_START_CODE)
    if code != VISUAL_OBJECT_START_CODE:
        raise io.error(f"expected visual_object_start_code 0x000001B5, found 0x{code:08X}", bit=io.tell() - 32)
    header.is_visual_object_identifier = io.flag("is_visual_object_identifier", header.is_visual_object_identifier)
    if header.is_visual_object_identifier:
        header.visual_object_verid = io.u("visual_object_verid", 4, header.visual_object_verid)
        header.visual_object_priority = io.u("visual_object_priority", 3, header.visual_object_priority)
    header.visual_object_type = io.u("visual_object_type", 4, header.visual_object_type)
    if header.visual_object_type != 4:
        kinds = {1: "video", 2: "still texture", 3: "mesh", 5: "3D mesh"}
        kind = kinds.get(header.visual_object_type, "reserved")
        raise io.error(
            f"visual_object_type {header.visual_object_type:04b} ({kind}) is not an FBA object",
            bit=io.tell() - 4,
            name="visual_object_type",
            cls=UnsupportedError,
        )
    next_start_code(io)
    _user_data_loop(io, header)
    io.path.pop()


# -- planes -----------------------------------------------------------------------------------------------
@dataclass(slots=True)
class FbaPlane:
    """The syntax elements of one fba_object_plane (coded values: quantised levels, range codes)."""

    index: int = 0  # plane number in the stream (for paths), not coded
    skip_limit: int = MAX_FRAMES  # the most frames the skip count may reach (the decoder's budget); not coded
    bit: int = 0  # where the plane starts, its start code included; not coded
    has_start_code: bool = False
    is_intra: bool = True
    fba_object_mask: int = FAP_PARAMSET_MASK
    is_frame_rate: bool = False
    frame_rate: int = 0
    seconds: int = 0
    frequency_offset: int = 0
    is_time_code: bool = False
    time_code_hours: int = 0
    time_code_minutes: int = 0
    time_code_seconds: int = 0
    skip_frames: bool = False
    number_of_frames_to_skip: int = 0
    fap_quant: int = 0
    fap_mask_type: list[int] = field(default_factory=lambda: [0] * NUM_GROUPS)
    fap_mask: list[bool] = field(default_factory=lambda: [False] * NUM_FAPS)  # index n - 1 = FAP n
    suggested_gender: int = 0
    coding_type: int = 0
    is_i_new_max: bool = True
    is_i_new_min: bool = True
    is_p_new_max: bool = True
    is_p_new_min: bool = True
    i_new_max: dict[int, int] = field(default_factory=dict)  # FAP number -> 5-bit range code
    i_new_min: dict[int, int] = field(default_factory=dict)
    p_new_max: dict[int, int] = field(default_factory=dict)
    p_new_min: dict[int, int] = field(default_factory=dict)
    viseme: list[int] = field(default_factory=list)  # levels of viseme_select1, viseme_select2, viseme_blend
    viseme_def: int = 0
    expression: list[int] = field(default_factory=list)  # select1, intensity1, select2, intensity2
    init_face: int = 0
    expression_def: int = 0
    faps: list[int] = field(default_factory=list)  # levels of the masked FAPs 3..68, ascending
    end: int = 0  # bit after the plane; not coded
    at_start_code: bool = False  # reader only: the plane start code itself is next (resynchronisation)
    start_code_seen: bool | None = None  # reader only: whether the caller already found one after stuffing

    def new_ranges(self) -> tuple[tuple[bool, dict[int, int], str], ...]:
        return (
            (self.is_i_new_max, self.i_new_max, "i_new_max"),
            (self.is_i_new_min, self.i_new_min, "i_new_min"),
            (self.is_p_new_max, self.p_new_max, "p_new_max"),
            (self.is_p_new_min, self.p_new_min, "p_new_min"),
        )


class CodingState:
    """What both sides keep between planes: the layout, range codes and the adaptive P models.

    Everything is rebuilt at each I plane (:meth:`begin_intra`); P planes only read it and update the
    models.  Range codes that an I plane does not resend keep their last value (initially the fba.md s3
    defaults) and are rescaled by the current fap_quant.
    """

    def __init__(self) -> None:
        self.intra_seen = False
        self.layout: Layout = layout_for([False] * NUM_FAPS, 0)
        # The range codes in force, one list per new_ranges() slot (i_max, i_min, p_max, p_min) indexed by FAP
        # number (0..2 unused): an I plane looks up four per low-level FAP.
        self.codes: list[list[int]] = [
            [DEFAULT_RANGE_CODES[n][slot] if n in DEFAULT_RANGE_CODES else 0 for n in range(NUM_FAPS + 1)]
            for slot in range(4)
        ]
        self.low_names: Sequence[str] = ()
        self.low_i_sizes: list[int] = []
        self.low_i_min: list[int] = []
        self.low_i_max: list[int] = []
        self.low_p_min: list[int] = []
        self.low_p_max: list[int] = []
        self.low_p_models: list[_core.AdaptiveModel] = []
        self.viseme_i: tuple[list[Model], list[int]] = ([], [])
        self.viseme_p: tuple[list[Model], list[int]] = ([], [])
        self.expression_i: tuple[list[Model], list[int]] = ([], [])
        self.expression_p: tuple[list[Model], list[int]] = ([], [])

    @property
    def fap_quant(self) -> int:
        return self.layout.fap_quant

    @property
    def mask(self) -> tuple[bool, ...]:
        return self.layout.mask

    def begin_intra(self, plane: FbaPlane) -> None:
        """(fba.md s5, s7 [VD] decode_new_minmax + init_arith) New mask, ranges and uniform models."""
        self.intra_seen = True
        fq = plane.fap_quant
        self.layout = layout_for(plane.fap_mask, fq)
        for column, (flag, codes, name) in zip(self.codes, plane.new_ranges()):
            if flag and codes:
                if min(codes) < LOW_LEVEL_FAPS[0] or max(codes) > NUM_FAPS:
                    raise UsageError(f"{name}: range codes are for FAPs 3..{NUM_FAPS}, got {sorted(codes)}")
                for number, code in codes.items():
                    column[number] = code
        faps = self.layout.low_faps
        bound = range_bounds(fq)  # range_from_code(code, fq) for each 5-bit code
        i_max_codes, i_min_codes, p_max_codes, p_min_codes = self.codes
        i_max = [bound[i_max_codes[n]] for n in faps]
        i_min = [-bound[i_min_codes[n]] for n in faps]
        p_max = [bound[p_max_codes[n]] for n in faps]
        p_min = [-bound[p_min_codes[n]] for n in faps]
        low_models = list(map(_core.new_model, [hi - lo + 1 for lo, hi in zip(p_min, p_max)]))
        high_models: list[Model] = list(map(_core.new_model, _high_level_lists(fq)[3]))
        self.set_intra(
            self.layout,
            i_max,
            i_min,
            p_max,
            p_min,
            [hi - lo + 1 for lo, hi in zip(i_min, i_max)],
            low_models,
            high_models,
        )

    def set_intra(
        self,
        layout: Layout,
        i_max: list[int],
        i_min: list[int],
        p_max: list[int],
        p_min: list[int],
        i_sizes: list[int],
        low_models: list[_core.AdaptiveModel],
        high_models: list[Model],
    ) -> None:
        """The state an I plane leaves (the end of :meth:`begin_intra`, which the compiled I planes share):
        its layout, the low-level FAPs' ranges and models, the 7 high-level symbols' models (fresh, of
        their P-range sizes) and minima split per segment."""
        self.intra_seen = True
        self.layout = layout
        self.low_names = _low_names(layout.low_faps)
        self.low_i_max, self.low_i_min, self.low_p_max, self.low_p_min = i_max, i_min, p_max, p_min
        self.low_i_sizes = i_sizes
        self.low_p_models = low_models
        hl_i_min, hl_i_sizes, hl_p_min, _ = _high_level_lists(layout.fap_quant)
        self.viseme_i = (list(hl_i_sizes[:3]), list(hl_i_min[:3]))
        self.viseme_p = (high_models[:3], list(hl_p_min[:3]))
        self.expression_i = (list(hl_i_sizes[3:]), list(hl_i_min[3:]))
        self.expression_p = (high_models[3:], list(hl_p_min[3:]))


@cache  # 32 fap_quant values: made once each, not at every I plane
def _high_level_lists(fap_quant: int) -> tuple[tuple[int, ...], ...]:
    """The 7 high-level symbols' I-plane minima and model sizes, then P-plane ones (high_level_ranges)."""
    intra, inter = high_level_ranges(fap_quant)
    return (
        tuple(lo for lo, _ in intra),
        tuple(hi - lo + 1 for lo, hi in intra),
        tuple(lo for lo, _ in inter),
        tuple(hi - lo + 1 for lo, hi in inter),
    )


@lru_cache(maxsize=1024)  # bounded: a damaged stream can change its mask at every I plane
def _low_names(faps: tuple[int, ...]) -> tuple[str, ...]:
    """The element names of a low-level segment (a stream has a few masks)."""
    return tuple(FIELD_NAMES_BY_FAP[n] for n in faps)


def fba_object_plane(io: SyntaxIO, st: CodingState, plane: FbaPlane) -> None:
    """(14496-2 §6.2.10 fba_object_plane(); fba.md s6 [VD]/[VE]) Header then data of one plane."""
    io.path.append(f"fba_object_plane[{plane.index}]")
    plane.bit = io.tell()
    fba_object_plane_header(io, st, plane)
    fba_object_plane_data(io, st, plane)
    plane.end = io.tell()
    io.path.pop()


def fba_object_plane_header(io: SyntaxIO, st: CodingState, plane: FbaPlane) -> None:
    """(14496-2 §6.2.10 fba_object_plane_header(); fba.md s6 [VD]/[VE] fba_object_plane_header)

    Optional plane start code, is_intra, fba_object_mask, and the face temporal header.

    Raises:
        UnsupportedError: the plane carries body animation (BAP) parameters.
    """
    io.path.append("fba_object_plane_header")
    if io.writing:
        if plane.has_start_code:
            next_start_code(io)
            io.u("fba_object_plane_start_code", 32, FBA_OBJECT_PLANE_START_CODE)
    elif plane.at_start_code:  # resynchronising: positioned on the code, the stuffing before it unknown
        plane.has_start_code = True
        io.u("fba_object_plane_start_code", 32)
    elif plane.start_code_seen or (
        plane.start_code_seen is None and nextbits_bytealigned(io) == FBA_OBJECT_PLANE_START_CODE
    ):
        plane.has_start_code = True
        next_start_code(io)
        io.u("fba_object_plane_start_code", 32)
    plane.is_intra = io.flag("is_intra", plane.is_intra)
    plane.fba_object_mask = io.u("fba_object_mask", 2, plane.fba_object_mask)
    if plane.fba_object_mask & BAP_PARAMSET_MASK:
        raise io.error(
            f"fba_object_mask {plane.fba_object_mask}: body animation (BAP) planes are not supported",
            bit=io.tell() - 2,
            name="fba_object_mask",
            cls=UnsupportedError,
        )
    if not plane.fba_object_mask & FAP_PARAMSET_MASK:
        raise io.error(
            "fba_object_mask 0: a plane with neither FAPs nor BAPs (reserved)",
            bit=io.tell() - 2,
            name="fba_object_mask",
        )
    if plane.is_intra:
        plane.is_frame_rate = io.flag("is_frame_rate", plane.is_frame_rate)
        if plane.is_frame_rate:
            decode_frame_rate(io, plane)
        plane.is_time_code = io.flag("is_time_code", plane.is_time_code)
        if plane.is_time_code:
            decode_time_code(io, plane)
    plane.skip_frames = io.flag("skip_frames", plane.skip_frames)
    if plane.skip_frames:
        decode_skip_frames(io, plane)
    else:
        plane.number_of_frames_to_skip = 0
    io.path.pop()


def decode_frame_rate(io: SyntaxIO, plane: FbaPlane) -> None:
    """(14496-2 §6.2.10 decode_frame_rate(); fba.md s6 [VD]) frame_rate 8, seconds 4, frequency_offset 1."""
    io.path.append("decode_frame_rate")
    plane.frame_rate = io.u("frame_rate", 8, plane.frame_rate)
    plane.seconds = io.u("seconds", 4, plane.seconds)
    plane.frequency_offset = io.u("frequency_offset", 1, plane.frequency_offset)
    if plane.frame_rate == 0 and plane.seconds == 0:
        raise io.error("frame_rate 0 and seconds 0: a frame rate of 0 fps", bit=io.tell() - 13)
    io.path.pop()


def decode_time_code(io: SyntaxIO, plane: FbaPlane) -> None:
    """(14496-2 §6.2.10 decode_time_code(); fba.md s6 [VD]) hours 5, minutes 6, marker_bit, seconds 6."""
    io.path.append("decode_time_code")
    start = io.tell()
    plane.time_code_hours = io.u("time_code_hours", 5, plane.time_code_hours)
    plane.time_code_minutes = io.u("time_code_minutes", 6, plane.time_code_minutes)
    io.marker_bit()
    plane.time_code_seconds = io.u("time_code_seconds", 6, plane.time_code_seconds)
    if plane.time_code_hours > 23 or plane.time_code_minutes > 59 or plane.time_code_seconds > 59:
        raise io.error(
            f"time code {plane.time_code_hours}:{plane.time_code_minutes:02}:"
            f"{plane.time_code_seconds:02} is not a time of day (reserved values)",
            bit=start,
        )
    io.path.pop()


def decode_skip_frames(io: SyntaxIO, plane: FbaPlane) -> None:
    """(14496-2 §6.2.10 decode_skip_frames(); fba.md s6 [VD]/[VE]) 4-bit chunks summed while a chunk is 15."""
    io.path.append("decode_skip_frames")
    remaining = plane.number_of_frames_to_skip
    total = 0
    while True:
        chunk = io.u("number_of_frames_to_skip", 4, min(remaining, 15))
        total += chunk
        remaining -= chunk
        if chunk != 15:
            break
        if total > plane.skip_limit:  # past the frames the stream may still code: stop reading chunks
            raise io.error(
                f"number_of_frames_to_skip exceeds {plane.skip_limit}, the frames the stream may still code",
                name="number_of_frames_to_skip",
            )
    plane.number_of_frames_to_skip = total
    io.path.pop()


def fba_object_plane_data(io: SyntaxIO, st: CodingState, plane: FbaPlane) -> None:
    """(14496-2 §6.2.10 fba_object_plane_data(); fba.md s6 [VD]/[VE]) The face part of a plane.

    Raises:
        UnsupportedError: coding_type 1 (DCT).
        InputError: marker bits, a P plane before any I plane, range codes, stuffing, truncation.
    """
    io.path.append("fba_object_plane_data")
    if plane.is_intra:
        plane.fap_quant = io.u("fap_quant", 5, plane.fap_quant)
        for g in range(NUM_GROUPS):
            io.path.append(f"fap_group[{g + 1}]")
            io.marker_bit()
            kind = plane.fap_mask_type[g] = io.u("fap_mask_type", 2, plane.fap_mask_type[g])
            first, stop = GROUP_BOUNDS[g], GROUP_BOUNDS[g + 1]
            if kind in (1, 2):
                decode_fap_group_mask(io, plane, g)
            else:
                plane.fap_mask[first:stop] = [kind == 3] * (stop - first)
            io.path.pop()
        plane.suggested_gender = io.u("suggested_gender", 1, plane.suggested_gender)
        plane.coding_type = io.u("coding_type", 1, plane.coding_type)
        if plane.coding_type == DCT_CODING:
            decode_i_segment(io, st, plane)
        plane.is_i_new_max = io.flag("is_i_new_max", plane.is_i_new_max)
        plane.is_i_new_min = io.flag("is_i_new_min", plane.is_i_new_min)
        plane.is_p_new_max = io.flag("is_p_new_max", plane.is_p_new_max)
        plane.is_p_new_min = io.flag("is_p_new_min", plane.is_p_new_min)
        decode_new_minmax(io, plane)
        st.begin_intra(plane)
        decode_ifap(io, st, plane)
    else:
        if not st.intra_seen:
            raise io.error("a P plane before any I plane: nothing to predict from", bit=plane.bit, name="is_intra")
        plane.fap_quant = st.fap_quant
        plane.fap_mask = list(st.mask)
        decode_pfap(io, st, plane)
    io.path.pop()


def decode_fap_group_mask(io: SyntaxIO, plane: FbaPlane, g: int) -> None:
    """(14496-2 §6.2.10 decode_fap_group_mask(); fba.md s6 [VD]) One mask bit per FAP of group ``g + 1``."""
    for index in range(GROUP_BOUNDS[g], GROUP_BOUNDS[g + 1]):
        plane.fap_mask[index] = io.flag(_MASK_NAMES[index], plane.fap_mask[index])


def decode_new_minmax(io: SyntaxIO, plane: FbaPlane) -> None:
    """(14496-2 §6.2.10 decode_new_minmax(); fba.md s5 [VD]) Range codes (units of 60) per masked FAP.

    Each selected list runs over FAPs 3..68; a marker bit precedes the first FAP of every group and every
    4th FAP within it, whether or not that FAP is masked.
    """
    io.path.append("decode_new_minmax")
    for flag, codes, name in plane.new_ranges():
        if not flag or _range_list_at_once(io, plane.fap_mask, codes):
            continue
        for number in LOW_LEVEL_FAPS:
            if number in MARKER_BEFORE:
                io.marker_bit()
            if plane.fap_mask[number - 1]:
                codes[number] = io.u(_RANGE_NAMES[name][number], 5, codes.get(number, 0))
    io.path.pop()


# A range list's bits for one mask: (width, the marker bits as a mask, (shift, FAP number) per 5-bit code).
_RangeListBits = tuple[int, int, tuple[tuple[int, int], ...]]
_RANGE_LIST_BITS: dict[tuple[bool, ...], _RangeListBits] = {}
_MAX_RANGE_LISTS = 256  # masks remembered (a stream has a few; a damaged one could have many)
FAST_RANGE_LISTS = True
"""False: every range list is read element by element (the reference; tests/fba/test_fast_paths.py)."""


def range_list_bits(mask: tuple[bool, ...]) -> _RangeListBits:
    """(14496-2 §6.2.10 decode_new_minmax(); fba.md s5 [VD]) One range list for this mask as a single field:
    its width, its marker bits as a mask, (shift, FAP number) per 5-bit code (cached)."""
    layout = _RANGE_LIST_BITS.get(mask)
    if layout is None:
        items = []  # (FAP number, or 0 for a marker bit), in stream order
        for number in LOW_LEVEL_FAPS:
            if number in MARKER_BEFORE:
                items.append(0)
            if mask[number - 1]:
                items.append(number)
        width = sum(5 if number else 1 for number in items)
        markers, fields, end = 0, [], width
        for number in items:
            end -= 5 if number else 1
            if number:
                fields.append((end, number))
            else:
                markers |= 1 << end
        if len(_RANGE_LIST_BITS) >= _MAX_RANGE_LISTS:
            _RANGE_LIST_BITS.clear()
        layout = _RANGE_LIST_BITS[mask] = (width, markers, tuple(fields))
    return layout


def pack_range_list(mask: tuple[bool, ...], codes: dict[int, int]) -> tuple[int, int] | None:
    """(14496-2 §6.2.10 decode_new_minmax(); fba.md s5 [VE]) One range list as the writer writes it, as a
    single field (value, width), the unsent codes written as 0; None if a code is not 0..31 (the element loop
    raises there).  ``codes`` is not changed: :func:`store_range_list` does what the writer leaves in it."""
    width, packed, fields = range_list_bits(mask)
    for shift, number in fields:
        code = codes.get(number, 0)
        if code.__class__ is not int or not 0 <= code <= 31:
            return None
        packed |= code << shift
    return packed, width


def store_range_list(mask: tuple[bool, ...], codes: dict[int, int]) -> None:
    """(14496-2 §6.2.10 decode_new_minmax(); fba.md s5 [VE]) The codes the writer leaves in a range list: each
    masked FAP's, 0 where none was given."""
    for _, number in range_list_bits(mask)[2]:
        codes.setdefault(number, 0)


def _range_list_at_once(io: SyntaxIO, fap_mask: list[bool], codes: dict[int, int]) -> bool:
    """One list of :func:`decode_new_minmax` read or written in one go without a trace: True if it was, False
    (nothing read or written) when the element-by-element loop must run: tracing, too few bits or a marker
    bit that is 0 (reading), a code that is not 0..31 (writing), for which the loop raises the error at its
    element.  An I plane's range lists were most of its time (up to 66 codes and 20 marker bits each)."""
    if not FAST_RANGE_LISTS or io.trace is not None:
        return False
    mask = tuple(fap_mask)
    if isinstance(io, SyntaxWriter):  # the loop writes codes.get(number, 0) and stores what it wrote
        packed = pack_range_list(mask, codes)
        if packed is None:
            return False
        store_range_list(mask, codes)
        io.bits.write_u(*packed)
        return True
    width, markers, fields = range_list_bits(mask)
    if not isinstance(io, SyntaxReader):
        return False
    value = io.bits.peek_u(width)
    if value is None or value & markers != markers:
        return False
    for shift, number in fields:
        codes[number] = (value >> shift) & 31
    io.bits.seek(io.bits.tell() + width)
    return True


def decode_i_segment(io: SyntaxIO, st: CodingState, plane: FbaPlane) -> None:
    """(14496-2 §6.2.10 decode_i_segment(); fba.md s10) DCT coding: its syntax is not public.

    Raises:
        UnsupportedError: always, before any DCT bit is read.
    """
    raise io.error(
        "coding_type 1 (DCT coding of FAP segments) is not supported: its syntax and Huffman "
        "tables are not publicly available",
        bit=io.tell() - 1,
        name="coding_type",
        cls=UnsupportedError,
    )


def decode_viseme(io: SyntaxIO, st: CodingState, plane: FbaPlane) -> None:
    """(14496-2 §6.2.10 decode_viseme(); fba.md s4 [VD]/[VE] code_viseme) 3 symbols, flush, viseme_def."""
    io.path.append("decode_viseme")
    models, mins = st.viseme_i if plane.is_intra else st.viseme_p
    symbols = [q - m for q, m in zip(plane.viseme, mins)] if io.writing else None
    got = io.segment("viseme_segment", models, symbols, ("viseme_select1", "viseme_select2", "viseme_blend"), mins)
    plane.viseme = [s + m for s, m in zip(got, mins)]
    plane.viseme_def = io.u("viseme_def", 1, plane.viseme_def)
    io.path.pop()


def decode_expression(io: SyntaxIO, st: CodingState, plane: FbaPlane) -> None:
    """(14496-2 §6.2.10 decode_expression(); fba.md s4 [VD]) 4 symbols, flush, init_face, expression_def."""
    io.path.append("decode_expression")
    models, mins = st.expression_i if plane.is_intra else st.expression_p
    symbols = [q - m for q, m in zip(plane.expression, mins)] if io.writing else None
    got = io.segment(
        "expression_segment",
        models,
        symbols,
        ("expression_select1", "expression_intensity1", "expression_select2", "expression_intensity2"),
        mins,
    )
    plane.expression = [s + m for s, m in zip(got, mins)]
    plane.init_face = io.u("init_face", 1, plane.init_face)
    plane.expression_def = io.u("expression_def", 1, plane.expression_def)
    io.path.pop()


def decode_ifap(io: SyntaxIO, st: CodingState, plane: FbaPlane) -> None:
    """(14496-2 §6.2.10 decode_ifap(); fba.md s6 [VD]) Viseme and expression segments if masked, then the
    segment of low-level FAPs (always present, possibly empty), with uniform I models."""
    io.path.append("decode_ifap")
    if plane.fap_mask[0]:
        decode_viseme(io, st, plane)
    if plane.fap_mask[1]:
        decode_expression(io, st, plane)
    mins = st.low_i_min
    symbols = [q - m for q, m in zip(plane.faps, mins)] if io.writing else None
    got = io.segment("fap_segment", st.low_i_sizes, symbols, st.low_names, mins)
    plane.faps = [s + m for s, m in zip(got, mins)]
    io.path.pop()


def decode_pfap(io: SyntaxIO, st: CodingState, plane: FbaPlane) -> None:
    """(14496-2 §6.2.10 decode_pfap(); fba.md s6 [VD]) As decode_ifap with the adaptive P models."""
    io.path.append("decode_pfap")
    if st.mask[0]:
        decode_viseme(io, st, plane)
    if st.mask[1]:
        decode_expression(io, st, plane)
    mins = st.low_p_min
    symbols = [q - m for q, m in zip(plane.faps, mins)] if io.writing else None
    got = io.segment("fap_segment", st.low_p_models, symbols, st.low_names, mins)
    plane.faps = [s + m for s, m in zip(got, mins)]
    io.path.pop()
