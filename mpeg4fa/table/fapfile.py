"""The ASCII .fap format (fba.md s9): a tolerant reader for every known variant and one strict writer.

Common layout::

    <version> <name> <fps> <frames>
    <68 mask flags 0/1>                          } once per frame
    <frame number> <values of the masked FAPs>   }

The writer's output is canonical (it will be hashed for conformance), so every byte of it is fixed:
``2.1 <name> <fps> <n>``, for a non-integral rate a ``# fps=N/D`` line, then per frame the 68 flags and
``<index from 0> <values>`` with FAP 1 as 4 and FAP 2 as 6 fields, single spaces, LF, final newline.

The reader's decisions are listed in spec_notes.md ("FAP table file formats"); each one it applies to a
file is reported in :attr:`LoadedTable.notes`.
"""

from __future__ import annotations

import itertools
import operator
import os
import re
from array import array
from collections.abc import Callable
from fractions import Fraction

import numpy as np

from ..errors import InputError, UsageError
from ..face.tables import NUM_FAPS
from ..numtext import NumberError, parse_number, shown
from .fap_table import (
    FIELD_NAMES,
    NUM_FIELDS,
    UNCLAMPED_NOTE,
    FapTable,
    beyond_clamp,
    check_field_value,
    field_slice,
    format_fps,
    frame_limit,
    frame_limit_hint,
    parse_fps,
)
from .loaded import FpsLike, LoadedTable, check_frame_numbers

__all__ = ["read_fap_text", "write_fap_text"]

_KNOWN_VERSIONS = ("2.0", "2.1", "2.2")
_TOKEN_RE = re.compile(r"[^ \t]+")
# Numbers: plain decimals (numtext's grammar without an exponent) of at most 40 characters.
_INT_RE = re.compile(r"[+-]?[0-9]{1,18}")
_RATIO_RE = re.compile(r"[0-9]{1,12}/[0-9]{1,12}")
_FPS_COMMENT_RE = re.compile(r"#[ \t]*fps[ \t]*=[ \t]*(\S*)[ \t]*")
_MAX_TOKEN = 40
_FAP_COLUMNS = np.array([1] * 4 + [2] * 6 + list(range(3, NUM_FAPS + 1))) - 1  # mask index of each field
_FIELD_MASK_INDEX: tuple[int, ...] = tuple(_FAP_COLUMNS.tolist())
# The single-value forms (VREng, Greta): the value is the first field, the rest take these defaults.
_VISEME_DEFAULTS = (0, 63, 0)  # viseme_select2, viseme_blend, viseme_def
_EXPRESSION_DEFAULTS = (63, 0, 0, 0, 0)  # expression_intensity1, select2, intensity2, init_face, def
_FLAG_BYTES = bytes.maketrans(b"01", b"\x00\x01")
_MAX_PLANS = 4096  # cached value layouts, one per distinct (mask, token count); the writer's masks too
_WRITE_BLOCK = 4096  # frames converted to Python rows at a time by the writer

Token = tuple[int, str]  # (1-based column, text)


# -- writer ------------------------------------------------------------------------------------------


def _decimal_fps(fps: Fraction) -> str:
    """``25`` or the rate rounded half up to 3 decimals with trailing zeros trimmed (``29.97``)."""
    if fps.denominator == 1:
        return str(fps.numerator)
    milli = int(fps * 1000 + Fraction(1, 2))
    return f"{milli // 1000}.{milli % 1000:03d}".rstrip("0").rstrip(".")


def fap_header_lines(fps: Fraction, num_frames: int, name: str = "mpeg4fa") -> list[str]:
    """The header line (and, for a non-integral rate, the exact-rate comment) of the canonical form."""
    safe = "_".join(str(name).split()) or "mpeg4fa"
    lines = [f"2.1 {safe} {_decimal_fps(fps)} {num_frames}"]
    if fps.denominator != 1:
        # The header decimal is lossy; this comment lets our reader restore the exact rate.
        lines.append(f"# fps={format_fps(fps)}")
    return lines


def _fields_of(flags: list[bool]) -> Callable[[list[int]], tuple[int, ...]]:
    """The values a frame with these mask flags writes, picked from its row of fields, as a tuple."""
    fields = [i for i, fap in enumerate(_FIELD_MASK_INDEX) if flags[fap]]
    if len(fields) >= 2:
        return operator.itemgetter(*fields)  # a tuple for 2+ items
    return lambda row: tuple(row[i] for i in fields)


def fap_frame_lines(table: FapTable, first_index: int = 0) -> list[str]:
    """The two lines of each frame of ``table``, numbered from ``first_index`` (for streamed output).

    Frames become Python rows a block at a time (bounded memory); each distinct mask's flag line, value
    format and field picker are made once (a decoded stream repeats a few masks over thousands of frames),
    and a frame's line is one ``%`` formatting (with these, 1.5 times faster than joining ``str`` of each
    value; the compiled writer, :func:`fap_frame_text`, ten times).
    """
    lines: list[str] = []
    plans: dict[tuple[bool, ...], tuple[str, str, Callable[[list[int]], tuple[int, ...]]]] = {}
    mask, values = table.mask, table.values
    for block in range(0, table.num_frames, _WRITE_BLOCK):
        flag_rows = mask[block : block + _WRITE_BLOCK].tolist()
        for k, (flags, row) in enumerate(
            zip(flag_rows, values[block : block + _WRITE_BLOCK].tolist()), first_index + block
        ):
            key = tuple(flags)
            plan = plans.get(key)
            if plan is None:
                if len(plans) >= _MAX_PLANS:
                    plans.clear()
                pick = _fields_of(flags)
                line = " ".join(["%d"] * (1 + len(pick(row))))
                plan = plans[key] = (" ".join("1" if f else "0" for f in flags), line, pick)
            lines.append(plan[0])
            lines.append(plan[1] % (k, *plan[2](row)))
    return lines


Buffer = bytes | memoryview  # what the compiled writer reads (collections.abc.Buffer from Python 3.12)


def _compiled_frame_lines() -> Callable[[Buffer, Buffer, int, int, bytes], str] | None:
    """The compiled writer (``_fapformat.c``, built by ``pip install`` where a C compiler exists), unless it
    is missing or ``MPEG4FA_PURE=1`` asks for the Python one (as for the FAP core)."""
    if os.environ.get("MPEG4FA_PURE") == "1":
        return None
    try:
        from . import _fapformat  # type: ignore[attr-defined]  # setup.py builds it (optional)
    except ImportError:
        return None
    lines: Callable[[Buffer, Buffer, int, int, bytes], str] = _fapformat.frame_lines
    return lines


COMPILED_FRAME_LINES = _compiled_frame_lines()
"""The compiled form of :func:`fap_frame_text`, or None where the Python one runs."""
_FIELD_FAP_BYTES = bytes(_FIELD_MASK_INDEX)


def fap_frame_text(table: FapTable, first_index: int = 0, *, compiled: bool = True) -> str:
    """The lines of :func:`fap_frame_lines` joined by LF, no final LF: the compiled writer's text where it
    was built, ten times faster (``compiled=False``, or ``MPEG4FA_PURE=1``, gives the Python one's;
    tests/table/test_fapformat.py checks that both are the same bytes)."""
    if compiled and COMPILED_FRAME_LINES is not None:
        mask = np.ascontiguousarray(table.mask, dtype=np.uint8)
        values = np.ascontiguousarray(table.values, dtype=np.int32)
        return COMPILED_FRAME_LINES(mask.data, values.data, table.num_frames, first_index, _FIELD_FAP_BYTES)
    return "\n".join(fap_frame_lines(table, first_index))


def fap_run_lines(mask: tuple[bool, ...], values: list[int], count: int, first_index: int) -> list[str]:
    """The lines of ``count`` equal frames (fields as in :class:`FapTable`), numbered from ``first_index``:
    :func:`fap_frame_lines` of such a table, without building it (the streaming decoder's output)."""
    head = " ".join("1" if flag else "0" for flag in mask)
    body = " ".join(str(value) for value, fap in zip(values, _FIELD_MASK_INDEX) if mask[fap])
    tail = " " + body if body else ""
    lines: list[str] = []
    for k in range(first_index, first_index + count):
        lines += (head, f"{k}{tail}")
    return lines


def write_fap_text(table: FapTable, name: str = "mpeg4fa") -> str:
    """The canonical .fap text of ``table``.

    Whitespace in ``name`` becomes ``_`` (the header is whitespace-separated); an empty name becomes
    ``mpeg4fa``.
    """
    head = "\n".join(fap_header_lines(table.fps, table.num_frames, name))
    return f"{head}\n{fap_frame_text(table)}\n" if table.num_frames else head + "\n"


# -- reader ------------------------------------------------------------------------------------------


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _round_half_away(x: Fraction) -> int:
    half_up = int(abs(x) + Fraction(1, 2))  # int() of a non-negative Fraction is its floor
    return half_up if x >= 0 else -half_up


def _number(text: str) -> Fraction | int | None:
    """An int for plain integers (the common case, kept fast), a Fraction for decimals, else None."""
    if _INT_RE.fullmatch(text):
        return int(text)
    return _decimal(text)


def _column(line: str, index: int) -> int:
    """The 1-based column of token ``index`` of ``line`` (computed only for error reports)."""
    for i, match in enumerate(_TOKEN_RE.finditer(line)):
        if i == index:
            return match.start() + 1
    return len(line) + 1


def _decimal(text: str) -> Fraction | None:
    """A plain decimal of at most 40 characters (the bounded grammar without an exponent), else None."""
    if len(text) > _MAX_TOKEN:
        return None
    try:
        return parse_number(text, exponent=False)
    except NumberError:
        return None


class _Reader:
    """One pass over the lines; frames are collected into compact buffers, then laid on the frame grid."""

    def __init__(self, text: str, source: str, default_fps: Fraction, frame_numbers: str, limit: int) -> None:
        self.text = text.removeprefix("\ufeff")
        self.source = source
        self.limit = limit  # the most frames this input may make (frame_limit)
        self.default_fps = default_fps
        self.mode = frame_numbers
        self.notes: list[str] = []
        self.name: str | None = None
        self.header_frames: int | None = None
        self.fps: Fraction | None = None
        # header state, resolved into self.fps when the data starts
        self.header_seen = False
        self.header_fps: Token | None = None
        self.header_fps_line: tuple[int, str] = (0, "")
        self.single_header: Fraction | None = None  # a header of one number (a rate, or SEMAINE's start ms)
        self.comment_fps: Fraction | None = None
        # per-record data
        self.masks = bytearray()
        self.values = array("i")
        self.numbers: list[Fraction | int] = []
        self.number_at: list[tuple[int, str, str]] = []  # line number, token, line text
        self.plans: dict[tuple[bytes, int], tuple[tuple[int, ...], bool, bool]] = {}
        # counters for the notes
        self.flags69 = 0
        self.single1 = 0
        self.single2 = 0
        self.rounded = 0
        self.unclamped = False  # a viseme_blend or intensity past 63 was read (beyond_clamp)
        self.first_rounded: tuple[str, int] | None = None

    def error(self, message: str, line: int, column: int, text: str | None, hint: str | None = None) -> InputError:
        excerpt = None if text is None else text.replace("\t", " ")
        return InputError(message, source=self.source, line=line, column=column, excerpt=excerpt, hint=hint)

    # -- driver ----------------------------------------------------------------------------------
    def run(self) -> LoadedTable:
        pending: tuple[int, str, bytes] | None = None  # the mask line waiting for its values line
        for number, raw in enumerate(self.text.split("\n"), 1):
            line = raw.removesuffix("\r")
            stripped = line.lstrip(" \t")
            if not stripped:
                continue
            if stripped.startswith("#"):
                if self.fps is None:
                    self.fps_comment(stripped, number, line, len(line) - len(stripped) + 1)
                continue
            tokens = [t for t in line.replace("\t", " ").split(" ") if t]
            if not self.header_seen and self.fps is None and not _mask_like(tokens):
                self.header([(m.start() + 1, m.group()) for m in _TOKEN_RE.finditer(line)], number, line)
                continue
            if self.fps is None:
                self.resolve_fps()
            if pending is None:
                pending = (number, line, self.mask(tokens, number, line))
            else:
                self.record(pending[2], tokens, number, line)
                pending = None
        if pending is not None:
            raise self.error(
                "expected a values line '<frame> <values>' after this mask line, found the end of the file",
                pending[0],
                1,
                pending[1],
            )
        if self.fps is None:
            if not self.header_seen:
                raise self.error("expected a .fap header or a mask line, found an empty file", 1, 1, None)
            self.resolve_fps()
        return self.build()

    # -- header ------------------------------------------------------------------------------------
    def fps_comment(self, stripped: str, line_no: int, line: str, column: int) -> None:
        match = _FPS_COMMENT_RE.fullmatch(stripped)
        if match is None or self.comment_fps is not None:
            return
        try:
            self.comment_fps = parse_fps(match.group(1))
        except UsageError:
            raise self.error(
                f"expected an exact frame rate such as 30000/1001 in the '# fps=' comment, found {shown(match.group(1))}",
                line_no,
                column,
                line,
            ) from None

    def header(self, tokens: list[Token], line_no: int, line: str) -> None:
        self.header_seen = True
        expected = "expected a header '<version> <name> <fps> <frames>', a single number or a mask line"
        if len(tokens) == 1:
            column, text = tokens[0]
            if text in _KNOWN_VERSIONS:
                self.version_notes(text)
                return
            if _rate_value(text) is None:
                raise self.error(f"{expected}, found {shown(text)}", line_no, column, line)
            self.header_fps = tokens[0]
            self.header_fps_line = (line_no, line)
            return
        if len(tokens) == 2:
            raise self.error(f"{expected}, found 2 tokens", line_no, tokens[0][0], line)
        column, version = tokens[0]
        if _decimal(version) is None:
            raise self.error(f"expected a version number such as 2.1, found {shown(version)}", line_no, column, line)
        column, frames = tokens[-1]
        count = _decimal(frames)
        if count is None or count < 0 or count.denominator != 1:
            raise self.error(
                f"expected the number of frames (an integer), found {shown(frames)}", line_no, column, line
            )
        self.header_frames = int(count)
        self.header_fps = tokens[-2]
        self.header_fps_line = (line_no, line)
        if len(tokens) >= 4:
            # Names may contain spaces (only the first and the last two tokens have fixed meanings).
            last_col, last = tokens[-3]
            self.name = line[tokens[1][0] - 1 : last_col - 1 + len(last)]
        self.version_notes(version)

    def version_notes(self, version: str) -> None:
        if _decimal(version) == 2:
            self.notes.append("version 2.0: values taken unscaled")
        elif version not in _KNOWN_VERSIONS:
            self.notes.append(f"version {version} is not 2.0, 2.1 or 2.2: read like 2.1")

    def resolve_fps(self) -> None:
        comment = self.comment_fps
        if self.header_fps is None:
            if not self.header_seen:
                where = "no header"
            else:
                where = "header is only a version number"
            if comment is not None:
                self.fps = comment
                self.notes.append(f"{where}: frame rate {format_fps(comment)} from the '# fps=' comment")
            else:
                self.fps = self.default_fps
                self.notes.append(f"{where}: frame rate {format_fps(self.default_fps)} assumed")
            return
        column, text = self.header_fps
        line_no, line = self.header_fps_line
        raw = _rate_value(text)
        if self.header_frames is None:
            self.single_header = raw  # SEMAINE's start time in ms, perhaps: the frame numbers decide
            if raw is not None and raw > _MAX_RATE and self.mode == "auto":
                self.fps = Fraction(25)  # not a frame rate; frame_indices() checks SEMAINE's grid
                return
            self.notes.append(f"header is a single number: taken as the frame rate {text}")
        if comment is not None and raw is not None and abs(raw - comment) <= Fraction(1, 100):
            self.fps = comment
            # Quiet when the header is the comment's rate rounded to 3 decimals, as the writer puts it.
            if comment != _try_fps(text) and raw != Fraction(_decimal_fps(comment)):
                self.notes.append(f"frame rate {format_fps(comment)} from the '# fps=' comment (header says {text})")
            return
        try:
            self.fps = parse_fps(text)
        except UsageError as e:
            raise self.error(
                f"expected a frame rate in (0, 1000], found {shown(text)} ({e})", line_no, column, line
            ) from None
        if comment is not None:
            self.notes.append(
                f"'# fps={format_fps(comment)}' comment disagrees with the header frame rate {text}: header used"
            )
        if raw is not None and raw != self.fps:
            self.notes.append(f"frame rate {text} taken as {format_fps(self.fps)}")

    # -- frames ------------------------------------------------------------------------------------
    def mask(self, tokens: list[str], line_no: int, line: str) -> bytes:
        count = len(tokens)
        if count not in (68, 69):
            raise self.error(
                f"expected 68 or 69 mask flags (0/1), found {_plural(count, 'token')}",
                line_no,
                _column(line, 69 if count > 69 else 0),
                line,
                hint="each frame is a line of mask flags followed by a line '<frame> <values>'",
            )
        joined = "".join(tokens)
        if len(joined) != count or joined.strip("01"):
            bad = next(i for i, text in enumerate(tokens) if text not in ("0", "1"))
            raise self.error(
                f"expected a mask flag 0 or 1, found {shown(tokens[bad])}", line_no, _column(line, bad), line
            )
        flags = joined.encode("ascii").translate(_FLAG_BYTES)
        if count == 69:
            if flags[68]:
                raise self.error(
                    "expected the 69th mask flag to be 0 (there is no FAP 69), found 1",
                    line_no,
                    _column(line, 68),
                    line,
                )
            self.flags69 += 1
            flags = flags[:68]
        return flags

    def value(self, tokens: list[str], index: int, field: int, line_no: int, line: str) -> int:
        text = tokens[index]
        number = _number(text)
        if number is None:
            raise self.error(
                f"expected a number for {FIELD_NAMES[field]}, found {shown(text)}",
                line_no,
                _column(line, index),
                line,
            )
        if number.denominator == 1:
            result = int(number)
        else:
            result = _round_half_away(Fraction(number))
            self.rounded += 1
            if self.first_rounded is None:
                self.first_rounded = (text, line_no)
        problem = check_field_value(field, result)
        if problem is not None:
            if not beyond_clamp(field, result):
                raise self.error(f"expected a legal value: {problem}", line_no, _column(line, index), line)
            self.unclamped = True
        return result

    def plan(self, flags: bytes, given: int, line_no: int, line: str) -> tuple[tuple[int, ...], bool, bool]:
        """The field each value token goes to, and whether FAP 1 / FAP 2 use their single-value form."""
        has1, has2 = bool(flags[0]), bool(flags[1])
        others = sum(flags[2:])
        # FAP 1 takes 4 or 1 values and FAP 2 takes 6 or 1; the totals others+{0,1,4}+{0,1,6} never
        # coincide, so the token count alone tells which form each one uses.
        options = sorted(
            {
                (others + (1 if s1 else 4) * has1 + (1 if s2 else 6) * has2, s1, s2)
                for s1 in ((False, True) if has1 else (False,))
                for s2 in ((False, True) if has2 else (False,))
            },
            reverse=True,
        )
        for count, single1, single2 in options:
            if count == given:
                break
        else:
            counts = " or ".join(str(c) for c, _, _ in options)
            masked = others + has1 + has2
            if given > options[0][0]:
                at = _column(line, options[0][0] + 1)
            else:
                at = len(line.rstrip(" \t")) + 1
            raise self.error(
                f"expected {counts} values after the frame number for the {_plural(masked, 'masked FAP')}, "
                f"found {given}",
                line_no,
                at,
                line,
            )
        fields: list[int] = []
        for fap in range(1, NUM_FAPS + 1):
            if flags[fap - 1]:
                cols = field_slice(fap)
                single = (fap == 1 and single1) or (fap == 2 and single2)
                fields.extend(range(cols.start, cols.start + 1 if single else cols.stop))
        return tuple(fields), single1, single2

    def record(self, flags: bytes, tokens: list[str], line_no: int, line: str) -> None:
        if len(self.numbers) >= self.limit:
            raise self.error(
                f"expected at most {self.limit} frames, found more",
                line_no,
                _column(line, 0),
                line,
                hint=frame_limit_hint(self.limit, len(self.text)),
            )
        text = tokens[0]
        number = _number(text)
        if number is None or number < 0:
            raise self.error(
                f"expected a frame number (0 or more), found {shown(text)}", line_no, _column(line, 0), line
            )
        key = (flags, len(tokens) - 1)
        plan = self.plans.get(key)
        if plan is None:
            plan = self.plan(flags, len(tokens) - 1, line_no, line)
            if len(self.plans) >= _MAX_PLANS:
                self.plans.clear()
            self.plans[key] = plan
        fields, single1, single2 = plan
        row = [0] * NUM_FIELDS
        for index, field in enumerate(fields, 1):
            row[field] = self.value(tokens, index, field, line_no, line)
        if single1:
            row[1:4] = _VISEME_DEFAULTS
            self.single1 += 1
        if single2:
            row[5:10] = _EXPRESSION_DEFAULTS
            self.single2 += 1
        self.masks += flags
        self.values.extend(row)
        self.numbers.append(number)
        self.number_at.append((line_no, text, line))

    # -- frame numbers and the grid ------------------------------------------------------------------
    def frame_indices(self, fps: Fraction) -> list[int]:
        numbers = self.numbers
        for i in range(1, len(numbers)):
            if numbers[i] <= numbers[i - 1]:
                line_no, text, line = self.number_at[i]
                what = "repeats" if numbers[i] == numbers[i - 1] else "goes backwards"
                raise self.error(
                    f"expected frame numbers to increase, found {text} after {self.number_at[i - 1][1]} "
                    f"(the frame number {what})",
                    line_no,
                    _column(line, 0),
                    line,
                )
        mode = self.mode
        if mode == "auto" and self.single_header is not None:
            semaine = self.semaine_grid(numbers)
            if semaine is not None:
                return semaine
        if mode == "auto":
            mode = "index0"
            if numbers and numbers[0] == 1:
                mode = "index1"
                self.notes.append("frame numbers are 1-based")
            elif len(numbers) >= 2 and numbers[-1] > Fraction(3, 2) * len(numbers):
                step = Fraction(1000) / fps
                steps = sorted(Fraction(b - a) for a, b in itertools.pairwise(numbers))
                middle = len(steps) // 2
                median = steps[middle] if len(steps) % 2 else (steps[middle - 1] + steps[middle]) / 2
                if abs(median - step) <= step / 4:
                    mode = "ms"
                    self.notes.append("frame numbers are millisecond timestamps: frame = round(ms * fps / 1000)")
        indices: list[int] = []
        for i, number in enumerate(numbers):
            line_no, text, line = self.number_at[i]
            if mode == "ms":
                index = _round_half_away(number * fps / 1000)
                if indices and index <= indices[-1]:
                    raise self.error(
                        f"expected a timestamp on a new frame, found {text} ms on frame {index} like the one before",
                        line_no,
                        _column(line, 0),
                        line,
                    )
            else:
                if number.denominator != 1:
                    raise self.error(
                        f"expected an integer frame number, found {shown(text)}", line_no, _column(line, 0), line
                    )
                index = int(number) - (1 if mode == "index1" else 0)
                if index < 0:
                    raise self.error(
                        "expected 1-based frame numbers (1 or more), found 0", line_no, _column(line, 0), line
                    )
            if index >= self.limit:
                raise self.error(
                    f"expected at most {self.limit} frames, found frame number {text} (frame {index})",
                    line_no,
                    _column(line, 0),
                    line,
                    hint=frame_limit_hint(self.limit, len(self.text)),
                )
            indices.append(index)
        return indices

    def semaine_grid(self, numbers: list[Fraction | int]) -> list[int] | None:
        """The frames of SEMAINE's dialect (its "dummy" components' example2.fap and example3.fap): a header of
        one number, the start time in ms, and frame numbers that are times in ms on a 40 ms grid (SEMAINE's
        own reader replaces them with a running time). Read as 25 fps from the first frame; None when the
        numbers are not on that grid (then a header above any frame rate is refused, as before)."""
        header = self.single_header
        assert header is not None
        grid = len(numbers) >= 2 and all(
            n.denominator == 1 and (n - numbers[0]) % _SEMAINE_STEP_MS == 0 for n in numbers
        )
        if not grid or not (header > _MAX_RATE or numbers[0] == header or numbers[0] >= _SEMAINE_STEP_MS):
            if header > _MAX_RATE:
                line_no, line = self.header_fps_line
                raise self.error(
                    f"expected a frame rate in (0, {_MAX_RATE}], found {self.header_fps[1] if self.header_fps else header}"
                    " (a single-number header: SEMAINE's start time in ms only with frame numbers on a 40 ms grid)",
                    line_no,
                    self.header_fps[0] if self.header_fps else 1,
                    line,
                )
            return None
        if header <= _MAX_RATE:
            self.notes[:] = [n for n in self.notes if not n.startswith("header is a single number")]
        self.fps = Fraction(25)
        self.notes.append(
            f"SEMAINE's dialect: the single-number header ({header}) is a start time in ms and the frame numbers "
            f"are times in ms on a 40 ms grid: read as 25 fps from the first frame ({numbers[0]} ms)"
        )
        indices = [int(n - numbers[0]) // _SEMAINE_STEP_MS for n in numbers]
        if indices[-1] >= self.limit:
            line_no, text, line = self.number_at[-1]
            raise self.error(
                f"expected at most {self.limit} frames, found frame number {text} (frame {indices[-1]})",
                line_no,
                _column(line, 0),
                line,
                hint=frame_limit_hint(self.limit, len(self.text)),
            )
        return indices

    def build(self) -> LoadedTable:
        fps = self.fps
        assert fps is not None
        if self.flags69:
            self.notes.append("69 mask flags per frame (Greta): the 69th flag is ignored")
        if self.single1:
            self.notes.append(
                f"FAP 1 given as a single value in {_plural(self.single1, 'frame')}: "
                "taken as viseme_select1, with viseme_select2=0, viseme_blend=63, viseme_def=0"
            )
        if self.single2:
            self.notes.append(
                f"FAP 2 given as a single value in {_plural(self.single2, 'frame')}: "
                "taken as expression_select1, with expression_intensity1=63 and the other fields 0"
            )
        if self.first_rounded is not None:
            text, line_no = self.first_rounded
            self.notes.append(
                f"{_plural(self.rounded, 'non-integral value')} rounded half away from zero "
                f"(first: {text} at line {line_no})"
            )
        indices = self.frame_indices(fps)
        fps = self.fps  # SEMAINE's dialect sets it from the frame numbers
        assert fps is not None
        count = len(indices)
        total = indices[-1] + 1 if indices else 0
        mask = np.zeros((total, NUM_FAPS), dtype=bool)
        values = np.zeros((total, NUM_FIELDS), dtype=np.int32)
        if count:
            first = indices[0]
            rec_mask = np.frombuffer(bytes(self.masks), dtype=np.uint8).reshape(count, NUM_FAPS).astype(bool)
            rec_values = np.frombuffer(self.values.tobytes(), dtype=np.intc).reshape(count, NUM_FIELDS)
            # Each grid row takes the last record at or before it: frames missing from the file hold.
            owner = np.searchsorted(np.array(indices, dtype=np.int64), np.arange(first, total), side="right") - 1
            mask[first:] = rec_mask[owner]
            values[first:] = rec_values[owner]
            if first:
                self.notes.append(f"the first frame number is frame {first}: frames 0..{first - 1} have no FAPs")
            filled = total - first - count
            if filled:
                self.notes.append(
                    f"frame numbers jump: {_plural(filled, 'missing frame')} filled by holding the previous frame"
                )
        if self.header_frames is not None and self.header_frames != total:
            self.notes.append(f"header says {_plural(self.header_frames, 'frame')}, file has {total}")
        if self.unclamped:
            self.notes.append(UNCLAMPED_NOTE)
        return LoadedTable(FapTable(fps, mask, values, unclamped_fap12=self.unclamped), tuple(self.notes), self.name)


_MAX_RATE = 1000  # the highest frame rate parse_fps accepts
_SEMAINE_STEP_MS = 40  # SEMAINE's frames: 25 fps


def _try_fps(text: str) -> Fraction | None:
    try:
        return parse_fps(text)
    except UsageError:
        return None


def _mask_like(tokens: list[str]) -> bool:
    """A line of more than 4 tokens, all 0/1: a mask line (maybe with a wrong count), never a header."""
    return len(tokens) > 4 and all(text in ("0", "1") for text in tokens)


def _rate_value(text: str) -> Fraction | None:
    """The number a header frame-rate token spells (``25``, ``29.97``, ``30000/1001``), unchecked."""
    if _RATIO_RE.fullmatch(text):
        try:
            return parse_number(text, rational=True)
        except NumberError:  # N/0
            return None
    return _decimal(text)


def read_fap_text(
    text: str,
    source: str = "<input>",
    *,
    default_fps: FpsLike = 25,
    frame_numbers: str = "auto",
    max_frames: int | None = None,
) -> LoadedTable:
    """Parse .fap text in any known variant (fba.md s9).

    Args:
        default_fps: the frame rate when the file gives none (no header, or only a version).
        frame_numbers: ``auto`` (detect), ``index0``, ``index1`` or ``ms`` (millisecond timestamps).
        max_frames: the most frames the table may have (None: the cap in force, else the text's budget,
            :func:`~mpeg4fa.table.fap_table.frame_limit`); frames missing between two frame numbers count.

    Raises:
        InputError: malformed input, at the offending line:column with an excerpt.
        UsageError: bad arguments.
    """
    check_frame_numbers(frame_numbers)
    limit = frame_limit(len(text), max_frames)
    return _Reader(text, source, parse_fps(default_fps), frame_numbers, limit).run()
