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
    "ConformanceMismatch",
    "Diagnostic",
    "InputError",
    "Mpeg4faError",
    "ScriptError",
    "SpeechError",
    "UnsupportedError",
    "UsageError",
]


class Mpeg4faError(Exception):
    """The root of every exception mpeg4fa raises on purpose."""


@dataclass(frozen=True)
class Diagnostic:
    """One problem found in a text input, at ``line``:``column`` (both 1-based)."""

    message: str
    line: int
    column: int
    source: str = "<input>"
    excerpt: str | None = None  # the offending source line
    hint: str | None = None

    def location(self) -> str:
        return f"{self.source}:{self.line}:{self.column}"

    def __str__(self) -> str:
        text = f"{self.location()}: {self.message}"
        if self.excerpt is not None:
            shown = self.excerpt.replace("\t", " ")
            text += f"\n    {shown}\n    {' ' * (self.column - 1)}^"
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
            text += f"\n    {self.excerpt}\n    {' ' * (self.column - 1)}^"
        if self.hint:
            text += f"\n    hint: {self.hint}"
        return text


class ScriptError(InputError):
    """A script (text with ``<FAP ...>`` bookmarks) has one or more errors; all are in ``diagnostics``."""

    def __init__(self, diagnostics: list[Diagnostic]) -> None:
        first = diagnostics[0]
        super().__init__(
            first.message,
            source=first.source,
            line=first.line,
            column=first.column,
            hint=first.hint,
            excerpt=first.excerpt,
        )
        self.diagnostics = tuple(diagnostics)

    def __str__(self) -> str:
        count = len(self.diagnostics)
        body = "\n".join(str(d) for d in self.diagnostics)
        return body if count == 1 else f"{body}\n{count} errors"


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
