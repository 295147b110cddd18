"""Numbers read from text: one bounded grammar for every file, user-data field and option that spells one.

Python's own conversions cost by the size of the number a text *means*, not by the characters it has:
``Fraction("1e100000000")`` builds an integer of 10^8 digits (minutes of CPU), ``Fraction("1e-5000")`` is
accepted and then breaks whatever prints it (``int`` -> ``str`` is limited to 4300 digits), ``Decimal``
keeps such exponents and fails later in arithmetic.  So untrusted text becomes a number only here, and
only after its grammar and bounds are checked (spec_notes.md, "Robustness", "Numbers from text")::

    number   := [sign] digits ["." [digits]] [exponent]  |  [sign] "." digits [exponent]
    exponent := ("e" | "E") [sign] digits             with a value in -MAX_EXPONENT..MAX_EXPONENT
    rational := [sign] digits [blanks] "/" [blanks] digits   (only where the caller accepts N/D)
    sign     := "+" | "-"      digits := ASCII 0-9, at most MAX_DIGITS in a number (in each side of N/D)

So a number read from text is at most 10^(MAX_DIGITS + MAX_EXPONENT) and at least 10^-(MAX_DIGITS +
MAX_EXPONENT) away from 0: every later operation on it is cheap.  Surrounding whitespace is the caller's
business.  The range a field allows (a frame rate in (0, 1000], a time in ms) is checked by the caller.

The errors are :class:`NumberError`, a ValueError that never leaves mpeg4fa: every caller turns it into
its own located :class:`~mpeg4fa.errors.InputError` (or a usage error for an option).  :func:`load_json`
is :func:`json.loads` with the same bounds on the floats of a document (and, like Python, integers of at
most ``sys.get_int_max_str_digits()`` digits), NaN and Infinity refused, and the line and column of the
offending number in its error.
"""

from __future__ import annotations

import json
import re
import sys
from collections.abc import Callable
from decimal import Decimal
from fractions import Fraction
from typing import Any, Literal

__all__ = [
    "GRAMMAR",
    "MAX_DIGITS",
    "MAX_EXPONENT",
    "NumberError",
    "load_json",
    "parse_decimal",
    "parse_integer",
    "parse_number",
    "shown",
]

MAX_DIGITS = 40
"""Digits in one number (in each side of ``N/D``): more than any field needs (int32 has 10, a frame rate 6)."""
MAX_EXPONENT = 40
"""The largest exponent, either way: ``1e40`` and ``1e-40`` are read, ``1e41`` is refused."""
GRAMMAR = (
    f"a number: optional sign, at most {MAX_DIGITS} digits, an optional fraction, "
    f"an optional exponent -{MAX_EXPONENT}..{MAX_EXPONENT}"
)
"""How an error message describes the grammar."""

_MAX_CHARS = 2 * MAX_DIGITS + 16  # a sign, a point, an exponent of a few digits, N/D with blanks
_NUMBER_RE = re.compile(r"([+-]?)([0-9]*)(?:\.([0-9]*))?(?:[eE]([+-]?[0-9]+))?")
_RATIONAL_RE = re.compile(r"([+-]?)([0-9]+)[ \t]*/[ \t]*([0-9]+)")
_INTEGER_RE = re.compile(r"[+-]?[0-9]+")
_SHOWN = 40


class NumberError(ValueError):
    """``text`` is not a number of the bounded grammar; ``reason`` says why (for the caller's message).

    ``line`` and ``column`` (1-based) are set by :func:`load_json`: where the number is in the document.
    """

    def __init__(self, text: str, reason: str, line: int | None = None, column: int | None = None) -> None:
        super().__init__(f"{shown(text)}: {reason}")
        self.text = text
        self.reason = reason
        self.line = line
        self.column = column


def shown(text: str) -> str:
    """``text`` quoted for a message, cut to 40 characters (a hostile number can be megabytes long)."""
    return repr(text) if len(text) <= _SHOWN else repr(text[:_SHOWN]) + f"... ({len(text)} characters)"


def _mantissa(text: str, *, exponent: bool) -> tuple[int, int, int]:
    """(sign, digits as an int, power of ten) of a decimal number, after the grammar's checks."""
    if len(text) > _MAX_CHARS:
        raise NumberError(text, f"more than {_MAX_CHARS} characters")
    match = _NUMBER_RE.fullmatch(text)
    if match is None or not (match.group(2) or match.group(3)):
        raise NumberError(text, f"expected {GRAMMAR}")
    sign, whole, fraction, power = match.groups()
    fraction = fraction or ""
    if len(whole) + len(fraction) > MAX_DIGITS:
        raise NumberError(text, f"more than {MAX_DIGITS} digits")
    scale = 0
    if power is not None:
        if not exponent:
            raise NumberError(text, "expected a plain decimal, without an exponent")
        scale = int(power)  # at most _MAX_CHARS digits: cheap
        if not -MAX_EXPONENT <= scale <= MAX_EXPONENT:
            raise NumberError(text, f"its exponent is out of range ({power}, not -{MAX_EXPONENT}..{MAX_EXPONENT})")
    return (-1 if sign == "-" else 1), int(whole + fraction or "0"), scale - len(fraction)


def parse_number(text: str, *, exponent: bool = True, rational: bool = False) -> Fraction:
    """The exact value of ``text`` (see the module's grammar).

    Args:
        exponent: accept ``1.5e3`` (False: plain decimals only, as the .fap and importer text formats).
        rational: also accept ``N/D`` (a frame rate such as ``30000/1001``, a lambda such as ``1/2``).

    Raises:
        NumberError: not that grammar, or out of its bounds (``N/0`` too).
    """
    if rational and "/" in text:
        if len(text) > _MAX_CHARS:
            raise NumberError(text, f"more than {_MAX_CHARS} characters")
        match = _RATIONAL_RE.fullmatch(text)
        if match is None:
            raise NumberError(text, "expected a ratio N/D of two whole numbers")
        sign, num, den = match.groups()
        if len(num) > MAX_DIGITS or len(den) > MAX_DIGITS:
            raise NumberError(text, f"more than {MAX_DIGITS} digits in N or D")
        if not den.strip("0"):
            raise NumberError(text, "a ratio with the denominator 0")
        return Fraction((-1 if sign == "-" else 1) * int(num), int(den))
    sign, digits, power = _mantissa(text, exponent=exponent)
    if power >= 0:
        return Fraction(sign * digits * 10**power)
    return Fraction(sign * digits, 10**-power)


def parse_integer(text: str, *, max_digits: int = MAX_DIGITS) -> int:
    """A whole number written as ``[sign] digits`` (no point, no exponent), of at most ``max_digits`` digits.

    Raises:
        NumberError: anything else.
    """
    body = text[1:] if text.startswith(("+", "-")) else text
    if not (body.isascii() and body.isdigit()):
        raise NumberError(text, "expected a whole number: optional sign and digits")
    if len(body) > max_digits:
        raise NumberError(text, f"more than {max_digits} digits")
    return int(body) if text[0] != "-" else -int(body)


def parse_decimal(text: str) -> Decimal:
    """:func:`parse_number` as an exact :class:`~decimal.Decimal` (the importers' JSON numbers).

    Raises:
        NumberError: not the grammar, or out of its bounds.
    """
    _mantissa(text, exponent=True)
    return Decimal(text)


def _float(text: str) -> float:
    _mantissa(text, exponent=True)
    return float(text)


# -- JSON -----------------------------------------------------------------------------------------

FloatKind = Literal["float", "decimal", "fraction"]
_FLOAT_PARSERS: dict[str, Callable[[str], Any]] = {"float": _float, "decimal": parse_decimal, "fraction": parse_number}
# A JSON string (to step over) or a JSON number; the scan only runs to place an error, and stops there.
_JSON_TOKEN_RE = re.compile(r'"(?:[^"\\]|\\.)*"|-?[0-9]+(?:\.[0-9]*)?(?:[eE][+-]?[0-9]+)?|-?Infinity|NaN')
_CONSTANTS = ("NaN", "Infinity", "-Infinity")


def _reject_constant(name: str) -> Any:
    raise NumberError(name, "NaN and Infinity are not JSON numbers")


def _locate(text: str, bad: Callable[[str], bool]) -> tuple[str, int, int] | None:
    """The first number token of a JSON ``text`` for which ``bad`` is true, with its line and column."""
    for match in _JSON_TOKEN_RE.finditer(text):
        token = match.group()
        if token[0] != '"' and bad(token):
            start = match.start()
            return token, text.count("\n", 0, start) + 1, start - (text.rfind("\n", 0, start) + 1) + 1
    return None


def load_json(
    text: str,
    *,
    floats: FloatKind = "float",
    object_pairs_hook: Callable[[list[tuple[str, Any]]], Any] | None = None,
) -> Any:
    """:func:`json.loads` with bounded numbers.

    Floats (``1.5``, ``2e3``) go through the grammar and become a float, an exact Decimal or an exact Fraction
    (``floats``); integers are read as Python reads them (one longer than ``sys.get_int_max_str_digits()``
    costs no time and is refused here); NaN, Infinity and -Infinity are refused.

    Raises:
        json.JSONDecodeError: not JSON (it has a line and a column).
        NumberError: a number out of bounds, with the ``line`` and ``column`` where it stands.
        RecursionError: nested too deeply (the caller reports it).
        Whatever ``object_pairs_hook`` raises.
    """
    try:
        return json.loads(
            text,
            parse_float=_FLOAT_PARSERS[floats],
            parse_constant=_reject_constant,
            object_pairs_hook=object_pairs_hook,
        )
    except NumberError as e:
        literal = e.text
        found = _locate(text, lambda token: token == literal)
        raise NumberError(literal, e.reason, *(found[1:] if found else (None, None))) from None
    except json.JSONDecodeError:
        raise
    except ValueError:  # int(): more digits than sys.get_int_max_str_digits()
        limit = sys.get_int_max_str_digits()
        found = _locate(text, lambda token: 0 < limit < len(token.lstrip("-")))
        if found is None:
            raise
        raise NumberError(found[0], f"more than {limit} digits", found[1], found[2]) from None
