"""`FapTable`: per-frame MPEG-4 FAPs on a regular frame grid, the decoder's output.

Layout (spec_notes.md, "FapTable"): frame k is at exactly k / fps seconds, fps an exact rational.  Per
frame there is a mask of the 68 FAPs and 76 integer fields: FAP 1 as its 4 fields, FAP 2 as its 6, then
FAPs 3..68 one each, in FAPU.  Fields of FAPs that are masked off are always 0, so two tables are equal
exactly when their fps, masks and values are equal.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from fractions import Fraction
from typing import overload

import numpy as np
import numpy.typing as npt

from ..errors import UsageError
from ..face.tables import EXPRESSION_FIELDS, FAPS, HIGH_LEVEL_FIELDS, NUM_FAPS, VISEME_FIELDS
from ..numtext import NumberError, parse_number, shown

__all__ = [
    "FIELD_NAMES",
    "FRAMES_PER_INPUT_BYTE",
    "FRAME_BUDGET_BASE",
    "MAX_FRAMES",
    "NUM_FIELDS",
    "UNCLAMPED_NOTE",
    "FapFrame",
    "FapTable",
    "FapValue",
    "beyond_clamp",
    "check_field_value",
    "field_fap",
    "field_slice",
    "format_fps",
    "frame_cap",
    "frame_limit",
    "frame_limit_hint",
    "parse_fps",
]

NUM_FIELDS = 4 + 6 + (NUM_FAPS - 2)
FIELD_NAMES: tuple[str, ...] = VISEME_FIELDS + EXPRESSION_FIELDS + tuple(f.name for f in FAPS[2:])
"""Column names: the FAP 1 and FAP 2 field names, then the names of FAPs 3..68."""

MAX_FRAMES = 1 << 21
"""The most frames a table holds (about 23 h at 25 fps): the highest frame cap there is."""
FRAME_BUDGET_BASE = 1 << 16
"""Frames any input may make (65,536: 43 min 41 s at 25 fps), whatever its size."""
FRAMES_PER_INPUT_BYTE = 1
"""Frames each byte of the input adds to its budget (a typical FAP stream codes a frame in 4 bytes)."""

_frame_cap: ContextVar[int | None] = ContextVar("mpeg4fa_max_frames", default=None)


@contextmanager
def frame_cap(max_frames: int | None) -> Iterator[None]:
    """Make ``max_frames`` the frame cap within the block, in place of each input's budget (None: leave the
    current one).  The command line does this around a command for ``--max-frames``.

    Raises:
        UsageError: not a whole number 1..MAX_FRAMES.
    """
    if max_frames is None:
        yield
        return
    token = _frame_cap.set(_checked_cap(max_frames))
    try:
        yield
    finally:
        _frame_cap.reset(token)


def _checked_cap(max_frames: int) -> int:
    if isinstance(max_frames, bool) or not isinstance(max_frames, int) or not 1 <= max_frames <= MAX_FRAMES:
        raise UsageError(f"the frame cap must be a whole number 1..{MAX_FRAMES}, found {max_frames!r}")
    return max_frames


def frame_limit(input_bytes: int | None, max_frames: int | None = None) -> int:
    """The most frames a reader may make of an input of ``input_bytes`` bytes.

    ``max_frames`` if given, else the cap in force (:func:`frame_cap`, ``--max-frames``), else the input's
    budget: ``FRAME_BUDGET_BASE + FRAMES_PER_INPUT_BYTE * input_bytes``, at most :data:`MAX_FRAMES`.  An input
    of unknown size (None: a timeline from the speech engine) may make MAX_FRAMES.  So memory follows what an
    input holds: a 300-byte .fap cannot ask for 2^21 frames (1.9 GB) by one jump of its frame numbers.

    Raises:
        UsageError: ``max_frames`` not in 1..MAX_FRAMES.
    """
    if max_frames is not None:
        return _checked_cap(max_frames)
    cap = _frame_cap.get()
    if cap is not None:
        return cap
    if input_bytes is None:
        return MAX_FRAMES
    return min(MAX_FRAMES, FRAME_BUDGET_BASE + FRAMES_PER_INPUT_BYTE * input_bytes)


def frame_limit_hint(limit: int, input_bytes: int | None) -> str:
    """What an error over ``limit`` frames tells the user: where the limit comes from and how to raise it."""
    if limit >= MAX_FRAMES:
        return f"{MAX_FRAMES:,} frames is the most a table holds"
    if _frame_cap.get() is not None or input_bytes is None:
        where = f"the frame cap is {limit:,}"
    else:
        where = (
            f"the frame budget of a {input_bytes:,}-byte input is {limit:,} "
            f"({FRAME_BUDGET_BASE:,} + {FRAMES_PER_INPUT_BYTE} per byte)"
        )
    return f"{where}; --max-frames N raises it, up to {MAX_FRAMES:,}"


_FIELD_FAP = np.array([1] * 4 + [2] * 6 + list(range(3, NUM_FAPS + 1)), dtype=np.int64)
# Legal ranges of the high-level fields (columns 0..9); low-level FAPs only need to fit int32.
_HIGH_RANGES = {i: (f.i_min, f.i_max) for i, f in enumerate(HIGH_LEVEL_FIELDS)}
# viseme_blend and the expression intensities: a FAP decoder's dequantised level can pass 63 (64 for a 63 at
# fap_quant 2); a table made with unclamped_fap12=True holds them as they are (spec_notes "FAPs not sent").
_UNCLAMPED_COLUMNS = frozenset(i for i, f in enumerate(HIGH_LEVEL_FIELDS) if f.quantised)
_INT32 = (-(2**31), 2**31 - 1)

FapValue = int | tuple[int, ...]
"""A FAP's value in one frame: an int for FAPs 3..68, a 4-tuple for FAP 1, a 6-tuple for FAP 2."""


def field_slice(fap_number: int) -> slice:
    """The columns of FAP ``fap_number`` in :attr:`FapTable.values`."""
    if fap_number == 1:
        return slice(0, 4)
    if fap_number == 2:
        return slice(4, 10)
    if 3 <= fap_number <= NUM_FAPS:
        return slice(fap_number + 7, fap_number + 8)
    raise UsageError(f"no FAP {fap_number}: FAP numbers are 1..{NUM_FAPS}")


def field_fap(column: int) -> int:
    """The FAP number a column belongs to."""
    return int(_FIELD_FAP[column])


def beyond_clamp(column: int, value: int) -> bool:
    """``value`` is a viseme_blend or expression intensity past 63 as a FAP decoder that does not clamp
    dequantises it (64 for a 63 at fap_quant 2; ``decode --unclamped-fap12``): the table readers take it, into
    a table made with ``unclamped_fap12``, with a note."""
    return column in _UNCLAMPED_COLUMNS and _HIGH_RANGES[column][1] < value <= _INT32[1]


UNCLAMPED_NOTE = (
    "viseme_blend or expression intensities past 63, as a FAP decoder writes them without clamping "
    "(decode --unclamped-fap12): read as they are"
)


def check_field_value(column: int, value: int) -> str | None:
    """Why ``value`` is not legal in ``column``, or None when it is."""
    low, high = _HIGH_RANGES.get(column, _INT32)
    if low <= value <= high:
        return None
    return f"{FIELD_NAMES[column]} must be in {low}..{high}, found {value}"


_NTSC_BASES = (24, 30, 48, 60, 120)


def parse_fps(text: str | float | Fraction) -> Fraction:
    """An exact frame rate from ``25``, ``"30000/1001"``, ``"29.97"``, ``"2.5e1"`` or a Fraction.

    Text goes through the bounded number grammar (:mod:`mpeg4fa.numtext`), ``N/D`` included, surrounding
    blanks allowed.  Decimals within 0.005 of an NTSC rate n*1000/1001 (n = 24, 30, 48, 60, 120) are taken
    as that rate, because files write 30000/1001 as 29.97 (spec_notes.md, "Frame rates").

    Raises:
        UsageError: not a positive rate of at most 1000 fps.  A float is read as the decimal it prints as.
    """
    if isinstance(text, Fraction):
        rate = text
    elif isinstance(text, int):
        rate = Fraction(text)
    else:
        s = str(text).strip()
        try:
            rate = parse_number(s, rational=True)
        except NumberError as e:
            raise UsageError(
                f"not a frame rate: {shown(s)} (expected e.g. 25, 30000/1001 or 29.97): {e.reason}"
            ) from None
        if "/" not in s and rate.denominator != 1:
            for n in _NTSC_BASES:
                ntsc = Fraction(n * 1000, 1001)
                if abs(rate - ntsc) < Fraction(5, 1000):
                    rate = ntsc
                    break
    if rate <= 0 or rate > 1000:
        raise UsageError(f"frame rate must be in (0, 1000] fps, got {rate}")
    return rate


def format_fps(fps: Fraction) -> str:
    """``25`` or ``30000/1001``: the exact form used in our JSON, CSV and NPZ files."""
    return str(fps.numerator) if fps.denominator == 1 else f"{fps.numerator}/{fps.denominator}"


@dataclass(frozen=True, slots=True)
class FapFrame:
    """One frame: the FAPs present and their values (see :data:`FapValue`)."""

    faps: Mapping[int, FapValue]

    def __contains__(self, fap_number: object) -> bool:
        return fap_number in self.faps

    def __getitem__(self, fap_number: int) -> FapValue:
        return self.faps[fap_number]


class FapTable:
    """Per-frame FAPs on the grid k / fps (immutable; numpy-backed).

    Args:
        fps: frame rate, exact (``Fraction``, int or a string such as ``"30000/1001"``).
        mask: bool array (frames, 68); ``mask[k, n - 1]`` says FAP n is present in frame k.
        values: int array (frames, 76) laid out as :data:`FIELD_NAMES`.  Fields of absent FAPs are set to 0.
        unclamped_fap12: viseme_blend and the two expression intensities may hold any 32-bit value, as a
            FAP decoder dequantises them without clamping to 0..63 (``decode(..., clamp_fap12=False)``);
            slices and concatenations keep it.  The other high-level fields keep their ranges.

    Raises:
        UsageError: shapes, dtypes or high-level field ranges are wrong.
    """

    __slots__ = ("_fps", "_mask", "_unclamped_fap12", "_values")

    def __init__(
        self,
        fps: Fraction | int | str,
        mask: npt.ArrayLike,
        values: npt.ArrayLike,
        *,
        unclamped_fap12: bool = False,
    ) -> None:
        self._fps = parse_fps(fps)
        m = np.array(mask, dtype=bool, copy=True)
        raw = np.asarray(values)
        if m.ndim != 2 or m.shape[1] != NUM_FAPS:
            raise UsageError(f"mask must have shape (frames, {NUM_FAPS}), got {m.shape}")
        if raw.shape != (m.shape[0], NUM_FIELDS):
            raise UsageError(f"values must have shape ({m.shape[0]}, {NUM_FIELDS}), got {raw.shape}")
        if m.shape[0] > MAX_FRAMES:
            raise UsageError(f"a table holds at most {MAX_FRAMES} frames, got {m.shape[0]}")
        if raw.size and not np.issubdtype(raw.dtype, np.integer):
            raise UsageError(f"values must be integers, got dtype {raw.dtype}")
        if raw.size and (raw.min() < _INT32[0] or raw.max() > _INT32[1]):
            raise UsageError("values must fit in 32 bits")
        v = raw.astype(np.int32, copy=True)
        np.multiply(v, m[:, _FIELD_FAP - 1], out=v)  # absent fields to 0: a third of a boolean-index store's time
        for column, (low, high) in _HIGH_RANGES.items():
            if unclamped_fap12 and column in _UNCLAMPED_COLUMNS:
                continue
            col = v[:, column]
            if col.size and (col.min() < low or col.max() > high):
                bad = int(np.flatnonzero((col < low) | (col > high))[0])
                raise UsageError(f"frame {bad}: {check_field_value(column, int(col[bad]))}")
        m.flags.writeable = False
        v.flags.writeable = False
        self._mask = m
        self._values = v
        self._unclamped_fap12 = unclamped_fap12

    # -- construction ---------------------------------------------------------------------------------
    @classmethod
    def _unchecked(
        cls, fps: Fraction | int | str, mask: np.ndarray, values: np.ndarray, unclamped_fap12: bool
    ) -> FapTable:
        """A table of arrays that already hold every invariant ``__init__`` checks (shapes, bool and int32,
        absent fields 0, the high-level ranges), taken as they are and made read-only: the compiled decoder's
        frame grid (``planes.frames_from_planes``), whose tables tests/fba/test_core.py compares with those of
        the reference path, which this constructor does check.  Its checks and copies were an eighth of a
        typical decode."""
        table = object.__new__(cls)
        mask.flags.writeable = False
        values.flags.writeable = False
        table._fps = parse_fps(fps)
        table._mask = mask
        table._values = values
        table._unclamped_fap12 = unclamped_fap12
        return table

    @classmethod
    def empty(cls, fps: Fraction | int | str, num_frames: int = 0) -> FapTable:
        """A table of ``num_frames`` frames with no FAP present."""
        return cls(fps, np.zeros((num_frames, NUM_FAPS), bool), np.zeros((num_frames, NUM_FIELDS), np.int32))

    @classmethod
    def from_frames(cls, fps: Fraction | int | str, frames: Iterable[FapFrame | Mapping[int, FapValue]]) -> FapTable:
        """Build a table from per-frame mappings ``{fap_number: value}``."""
        rows = [f.faps if isinstance(f, FapFrame) else f for f in frames]
        mask = np.zeros((len(rows), NUM_FAPS), bool)
        values = np.zeros((len(rows), NUM_FIELDS), np.int64)
        for k, row in enumerate(rows):
            for number, value in row.items():
                cols = field_slice(number)
                width = cols.stop - cols.start
                items = (value,) if isinstance(value, int) else tuple(value)
                if len(items) != width:
                    raise UsageError(f"frame {k}: FAP {number} takes {width} value(s), got {len(items)}")
                mask[k, number - 1] = True
                values[k, cols] = items
        return cls(fps, mask, values)

    @classmethod
    def concat(cls, tables: Sequence[FapTable]) -> FapTable:
        """The frames of ``tables`` one after another (all must have the same fps)."""
        if not tables:
            raise UsageError("concat needs at least one table")
        fps = tables[0].fps
        if any(t.fps != fps for t in tables):
            raise UsageError("concat: all tables must have the same frame rate")
        return cls(
            fps,
            np.concatenate([t.mask for t in tables]),
            np.concatenate([t.values for t in tables]),
            unclamped_fap12=any(t.unclamped_fap12 for t in tables),
        )

    # -- access ---------------------------------------------------------------------------------------
    @property
    def fps(self) -> Fraction:
        return self._fps

    @property
    def unclamped_fap12(self) -> bool:
        """Whether viseme_blend and the intensities may pass 0..63 (see the constructor)."""
        return self._unclamped_fap12

    @property
    def mask(self) -> npt.NDArray[np.bool_]:
        """Read-only (frames, 68) bool array."""
        return self._mask

    @property
    def values(self) -> npt.NDArray[np.int32]:
        """Read-only (frames, 76) int32 array, columns as :data:`FIELD_NAMES`."""
        return self._values

    @property
    def num_frames(self) -> int:
        return int(self._mask.shape[0])

    def __len__(self) -> int:
        return self.num_frames

    @property
    def duration(self) -> Fraction:
        """num_frames / fps, in seconds."""
        return self.num_frames / self._fps

    def frame_time(self, k: int) -> Fraction:
        """The exact time of frame k in seconds."""
        return k / self._fps

    def column(self, name: str) -> npt.NDArray[np.int32]:
        """One field over all frames, by name (``"viseme_blend"``, ``"open_jaw"``, ...)."""
        try:
            return self._values[:, FIELD_NAMES.index(name)]
        except ValueError:
            raise UsageError(f"no field named {name!r}") from None

    def fap_values(self, fap_number: int) -> npt.NDArray[np.int32]:
        """FAP n's values: shape (frames,) for FAPs 3..68, (frames, 4) or (frames, 6) for FAPs 1 and 2."""
        cols = field_slice(fap_number)
        block = self._values[:, cols]
        return block[:, 0] if fap_number >= 3 else block

    def frame(self, k: int) -> FapFrame:
        if not -self.num_frames <= k < self.num_frames:
            raise IndexError(f"frame {k} out of range (table has {self.num_frames})")
        faps: dict[int, FapValue] = {}
        row = self._values[k]
        for index in np.flatnonzero(self._mask[k]):
            number = int(index) + 1
            cols = field_slice(number)
            faps[number] = int(row[cols.start]) if number >= 3 else tuple(int(x) for x in row[cols])
        return FapFrame(faps)

    def __iter__(self) -> Iterator[FapFrame]:
        return (self.frame(k) for k in range(self.num_frames))

    @overload
    def __getitem__(self, key: int) -> FapFrame: ...
    @overload
    def __getitem__(self, key: slice) -> FapTable: ...
    def __getitem__(self, key: int | slice) -> FapFrame | FapTable:
        if isinstance(key, slice):
            return FapTable(self._fps, self._mask[key], self._values[key], unclamped_fap12=self._unclamped_fap12)
        return self.frame(key)

    def slice_time(self, start: Fraction | float, end: Fraction | float | None = None) -> FapTable:
        """The frames k with start <= k / fps < end (seconds); the result starts again at frame 0."""
        first = _ceil(Fraction(start) * self._fps)
        last = self.num_frames if end is None else _ceil(Fraction(end) * self._fps)
        return self[max(first, 0) : max(min(last, self.num_frames), 0)]

    def used_faps(self) -> tuple[int, ...]:
        """The FAP numbers present in at least one frame."""
        return tuple(int(i) + 1 for i in np.flatnonzero(self._mask.any(axis=0)))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, FapTable):
            return NotImplemented
        return (
            self._fps == other._fps
            and np.array_equal(self._mask, other._mask)
            and np.array_equal(self._values, other._values)
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"FapTable(fps={format_fps(self._fps)}, frames={self.num_frames}, faps={list(self.used_faps())})"


def _ceil(x: Fraction) -> int:
    return -((-x.numerator) // x.denominator)
