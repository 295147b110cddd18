"""The SSML to send to Polly or Azure for a script, with the script's bookmarks as named marks.

The marks are named ``b0``, ``b1``, ... (bookmark index in script order, the names the speech layer uses
for espeak-ng), placed as the speech layer places them: before the word a bookmark precedes (snapped to
the word's start when it is inside one), or at the end of its sentence.  Importing the engine's marks
with the same script then gives every bookmark its time (:func:`~.importers._common.pair_marks`).

- ``polly``: ``<speak>...<mark name="b0"/>...</speak>``;
- ``azure``: ``<speak version="1.0" ...><voice name="...">...<bookmark mark="b0"/>...</voice></speak>``.

``<PAUSE T>`` sentences become ``<break time="Tms"/>``.  The text is escaped as in the speech layer: only
the marks are markup.
"""

from __future__ import annotations

from ..errors import UsageError
from ..script import Script

__all__ = ["SSML_ENGINES", "script_ssml"]

SSML_ENGINES: tuple[str, ...] = ("polly", "azure")
# An attribute value's escapes (those of xml.sax.saxutils.quoteattr, whose import pulls in urllib, http and
# ssl: a tenth of every command's start-up), always in double quotes.
_ATTRIBUTE_ESCAPES = (
    ("&", "&amp;"),
    ("<", "&lt;"),
    (">", "&gt;"),
    ('"', "&quot;"),
    ("\n", "&#10;"),
    ("\r", "&#13;"),
    ("\t", "&#9;"),
)


def _attribute(value: str) -> str:
    """``value`` as a double-quoted XML attribute value."""
    for raw, reference in _ATTRIBUTE_ESCAPES:
        value = value.replace(raw, reference)
    return f'"{value}"'


def _body(script: Script) -> str:
    from ..speech.ssml import build_document  # the speech layer's placement rules, not its engine

    parts: list[str] = []
    for sentence in script.sentences:
        if sentence.pause_ms is not None:
            parts.append(f'<break time="{sentence.pause_ms}ms"/>')
            continue
        doc = build_document(script, sentence).ssml
        parts.append(doc.removeprefix("<speak>").removesuffix("</speak>"))
    return " ".join(p for p in parts if p)


def script_ssml(
    script: Script, engine: str = "polly", *, voice: str = "en-US-JennyNeural", language: str = "en-US"
) -> str:
    """The whole script as one SSML document for ``engine`` (polly or azure).

    Raises:
        UsageError: unknown engine.
    """
    body = _body(script)
    if engine == "polly":
        return f"<speak>{body}</speak>"
    if engine == "azure":
        body = body.replace('<mark name="', '<bookmark mark="')
        return (
            f'<speak version="1.0" xmlns="http://www.w3.org/2001/10/synthesis" xml:lang={_attribute(language)}>'
            f"<voice name={_attribute(voice)}>{body}</voice></speak>"
        )
    raise UsageError(f"unknown SSML engine {engine!r} (expected one of {', '.join(SSML_ENGINES)})")
