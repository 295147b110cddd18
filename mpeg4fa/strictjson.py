"""JSON objects that refuse a repeated key, for the readers that must not take the last of two values; and
the test for a lone surrogate in a JSON string.

``json.loads(text, object_pairs_hook=unique_keys)`` raises :class:`DuplicateKey`; each reader turns it
into its own :class:`~mpeg4fa.errors.InputError` (FAP tables: ``table/jsonio.py``; importers:
``interop/importers/_common.py``).
"""

from __future__ import annotations

from typing import Any

__all__ = ["DuplicateKey", "lone_surrogate", "unique_keys"]


class DuplicateKey(Exception):
    """A JSON object gives ``key`` twice."""

    def __init__(self, key: str) -> None:
        super().__init__(key)
        self.key = key


def unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """The ``object_pairs_hook`` of :func:`json.loads`: the object as a dict, :class:`DuplicateKey` on a repeat."""
    result: dict[str, Any] = {}
    for key, value in pairs:
        if key in result:
            raise DuplicateKey(key)
        result[key] = value
    return result


def lone_surrogate(text: str) -> int | None:
    """The index of the first lone surrogate (U+D800..U+DFFF) in ``text``, or None.

    JSON's ``"\\ud800"`` decodes to one (a pair such as ``"\\ud83d\\ude00"`` decodes to one character, not
    two): no UTF-8 output can hold it, so a reader refuses it where it is, not a writer later.
    """
    if text.isascii():
        return None
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as e:
        return e.start
    return None
