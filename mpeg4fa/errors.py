"""The exception tree of mpeg4fa.

Every reader raises :class:`InputError` (or a subclass) for bad input, and nothing else: a caller that
catches :class:`Mpeg4faError` has caught everything the library raises on purpose.  API misuse (a wrong
argument type, an impossible option) is a :class:`UsageError`, kept apart from malformed data.

An :class:`InputError` carries where the problem is, in whatever terms the input has: a source name with
line and column for text, a bit (and so byte) offset for bitstreams, and a syntax path such as
``fba_object -> fba_object_plane[17] -> fap_mask_type``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = [
    "EXCERPT_RADIUS",
    "MAX_REPORTED_ERRORS",
    "ConformanceMismatch",
    "Diagnostic",
    "InputError",
    "Mpeg4faError",
    "ScriptError",
    "SpeechError",
    "UnsupportedError",
    "UsageError",
    "excerpt_around",
    "excerpt_window",
]

EXCERPT_RADIUS = 60
"""An excerpt shows at most this many characters either side of the caret; a cut is marked with ``…``."""

MAX_REPORTED_ERRORS = 20
"""A :class:`ScriptError` prints its first 20 diagnostics, then how many more there are."""

_CUT = "…"


def _shown(text: str) -> str:
    """``text`` safe to print above a caret: a tab becomes a space, a control character (C0, DEL, C1) or a
    bidirectional override U+FFFD, one character for one, so the caret stays aligned and no escape sequence
    reaches the terminal."""
    if text.isprintable():
        return text
    return "".join(" " if c == "\t" else ("\ufffd" if _unsafe(c) else c) for c in text)


def _unsafe(c: str) -> bool:
    code = ord(c)
    return code < 0x20 or 0x7F <= code < 0xA0 or 0x202A <= code <= 0x202E or 0x2066 <= code <= 0x2069


def excerpt_around(text: str, offset: int, line_start: int = 0, radius: int = EXCERPT_RADIUS) -> tuple[str, int]:
    """The excerpt of the line of ``text`` that starts at ``line_start``, around ``offset``: at most ``radius``
    characters either side, ``…`` where the line is cut; and the 1-based column of ``offset`` in it (the
    caret's).  Reads O(radius) characters, however long the line."""
    left = max(line_start, offset - radius)
    stop = min(len(text), offset + radius + 1)
    newline = text.find("\n", offset, stop)
    if newline >= 0:
        piece, more = text[left:newline], False
    else:
        rest = text[stop : stop + 2]
        piece, more = text[left:stop], rest not in ("", "\r") and rest[0] != "\n" and rest != "\r\n"
    if not more:
        piece = piece.rstrip("\r")
    head = _CUT if left > line_start else ""
    return head + _shown(piece) + (_CUT if more else ""), offset - left + 1 + len(head)


def excerpt_window(line: str, column: int, radius: int = EXCERPT_RADIUS) -> tuple[str, int]:
    """:func:`excerpt_around` for a whole ``line`` and a 1-based ``column``: (shown text, caret column)."""
    return excerpt_around(line, max(column - 1, 0), 0, radius)


def _caret_lines(excerpt: str, column: int, excerpt_column: int | None) -> str:
    if excerpt_column is None:  # the whole line: cut it here
        shown, caret = excerpt_window(excerpt, column)
    elif len(excerpt) > 2 * EXCERPT_RADIUS + 3:  # a window, but longer than ours: cut it again
        shown, caret = excerpt_window(excerpt, excerpt_column)
    else:
        shown, caret = _shown(excerpt), excerpt_column
    return f"\n    {shown}\n    {' ' * (caret - 1)}^"


class Mpeg4faError(Exception):
    """The root of every exception mpeg4fa raises on purpose."""


@dataclass(frozen=True)
class Diagnostic:
    """One problem found in a text input, at ``line``:``column`` (both 1-based)."""

    message: str
    line: int
    column: int
    source: str = "<input>"
    excerpt: str | None = None  # the offending source line, or a window of it (see excerpt_column)
    hint: str | None = None
    excerpt_column: int | None = None
    """The caret's 1-based column in ``excerpt`` when the excerpt is a window of the line (from
    :func:`excerpt_around`); None when ``excerpt`` is the whole line (the caret is at ``column``)."""

    def location(self) -> str:
        return f"{self.source}:{self.line}:{self.column}"

    def __str__(self) -> str:
        text = f"{self.location()}: {self.message}"
        if self.excerpt is not None:
            text += _caret_lines(self.excerpt, self.column, self.excerpt_column)
        if self.hint:
            text += f"\n    hint: {self.hint}"
        return text


class InputError(Mpeg4faError, ValueError):
    """Malformed or unacceptable input data.

    Args:
        message: what is wrong, phrased as "expected X, found Y" where possible.
        source: the input's name (a path, ``<stdin>``, ``<bytes>``).
        line, column: 1-based text position.
        bit: bit offset from the start of the bitstream (the byte offset is ``bit // 8``).
        path: the syntax path, outermost first.
        hint: what the user could do about it.
        excerpt: the offending line of a text input (printed cut to a window around ``column``), or a
            window of it when ``excerpt_column`` gives the caret's column in it.
    """

    def __init__(
        self,
        message: str,
        *,
        source: str | None = None,
        line: int | None = None,
        column: int | None = None,
        bit: int | None = None,
        path: tuple[str, ...] | list[str] = (),
        hint: str | None = None,
        excerpt: str | None = None,
        excerpt_column: int | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.source = source
        self.line = line
        self.column = column
        self.bit = bit
        self.path = tuple(path)
        self.hint = hint
        self.excerpt = excerpt
        self.excerpt_column = excerpt_column

    @property
    def byte(self) -> int | None:
        return None if self.bit is None else self.bit // 8

    def location(self) -> str:
        """``file:line:column``, ``file: bit N (byte B)`` or just the source name."""
        where = self.source or "<input>"
        if self.line is not None:
            where += f":{self.line}"
            if self.column is not None:
                where += f":{self.column}"
        if self.bit is not None:
            where += f": bit {self.bit} (byte {self.bit // 8}, bit {self.bit % 8})"
        return where

    def __str__(self) -> str:
        text = f"{self.location()}: "
        if self.path:
            text += " -> ".join(self.path) + ": "
        text += self.message
        if self.excerpt is not None and self.column is not None:
            text += _caret_lines(self.excerpt, self.column, self.excerpt_column)
        if self.hint:
            text += f"\n    hint: {self.hint}"
        return text


class ScriptError(InputError):
    """A script (text with ``<FAP ...>`` bookmarks) has one or more errors.

    ``diagnostics`` holds the first ones found (the parser keeps :data:`MAX_REPORTED_ERRORS`), ``count``
    how many there are in all.  The message lists at most :data:`MAX_REPORTED_ERRORS`, then
    ``... and N more errors`` and the total.
    """

    def __init__(self, diagnostics: list[Diagnostic], count: int | None = None) -> None:
        first = diagnostics[0]
        super().__init__(
            first.message,
            source=first.source,
            line=first.line,
            column=first.column,
            hint=first.hint,
            excerpt=first.excerpt,
            excerpt_column=first.excerpt_column,
        )
        self.diagnostics = tuple(diagnostics)
        self.count = max(len(self.diagnostics), count or 0)

    def __str__(self) -> str:
        shown = self.diagnostics[:MAX_REPORTED_ERRORS]
        body = "\n".join(str(d) for d in shown)
        if self.count == 1:
            return body
        if self.count > len(shown):
            body += f"\n... and {self.count - len(shown):,} more errors"
        return f"{body}\n{self.count:,} errors"


class UnsupportedError(InputError):
    """Well-formed input that uses a feature mpeg4fa does not implement (e.g. FBA DCT coding)."""


class SpeechError(Mpeg4faError):
    """The speech engine failed: it crashed, hung past its timeout, or could not be loaded."""


class UsageError(Mpeg4faError, TypeError):
    """The API was called wrongly (bad option values, inconsistent arguments)."""


@dataclass
class ConformanceMismatch(Mpeg4faError):
    """Two decoding paths that must agree did not."""

    summary: str
    details: list[str] = field(default_factory=list)

    def __str__(self) -> str:
        return "\n".join([self.summary, *self.details])
