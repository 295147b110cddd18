"""The encoder's VTTS parameters, carried beside the two streams (``m4fa`` user data).

The FAP stream fixes the frame rate, fap_quant and plane pattern; the TTSI stream the text, bookmarks and
(with prosody) the timing.  What neither says is how the encoder's converter shaped the curves (transition
function, lambda, coarticulation) and which speech engine and voice made the timing.  A decoder that is to
reproduce the encoder's face bit for bit needs both, so the encoder writes them as a small JSON document in
the container: MP4 ``moov/udta/m4fa``, FlexMux user data ``m4fa`` (project decision, spec_notes.md "VTTS").
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from ..converter import Coarticulation, ConverterOptions, Transition
from ..errors import InputError, Mpeg4faError
from ..numtext import NumberError, load_json, parse_number, shown
from ..table.fap_table import format_fps, parse_fps

__all__ = ["PARAMS_FORMAT", "USER_DATA_KEY", "VttsParams"]

USER_DATA_KEY = "m4fa"
PARAMS_FORMAT = "mpeg4fa-vtts"


@dataclass(frozen=True)
class VttsParams:
    converter: ConverterOptions = field(default_factory=ConverterOptions)
    speech: Mapping[str, str] = field(default_factory=dict)  # the timeline's engine: name, version, voice...

    def to_bytes(self) -> bytes:
        c = self.converter
        doc = {
            "format": PARAMS_FORMAT,
            "version": 1,
            "converter": {
                "fps": format_fps(c.fps),
                "transition": c.transition.value,
                "lambda": None if c.lam is None else str(Fraction(c.lam)),
                "anticipation_ms": c.coarticulation.anticipation_ms,
                "carryover_ms": c.coarticulation.carryover_ms,
                "min_hold_ms": c.coarticulation.min_hold_ms,
                "weights": list(c.coarticulation.weights),
                "visemes": c.visemes,
            },
            "speech": dict(sorted(self.speech.items())),
        }
        return json.dumps(doc, sort_keys=True, separators=(",", ":")).encode("utf-8")

    @classmethod
    def from_bytes(cls, data: bytes, source: str = "<m4fa>") -> VttsParams:
        """Parse the document.

        Raises:
            InputError: not the expected JSON, or values out of range.
        """

        def fail(message: str) -> InputError:
            return InputError(f"m4fa parameters: {message}", source=source, path=["m4fa"])

        try:
            doc: Any = load_json(data.decode("utf-8"))
        except NumberError as e:  # an exponent out of range, too many digits, NaN, Infinity
            raise fail(f"the number {shown(e.text)} at line {e.line}, column {e.column}: {e.reason}") from None
        except (ValueError, RecursionError):  # not UTF-8, not JSON, nested too deeply
            raise fail("not UTF-8 JSON") from None
        if not isinstance(doc, dict) or doc.get("format") != PARAMS_FORMAT or doc.get("version") != 1:
            raise fail(f"expected format {PARAMS_FORMAT!r} version 1")
        conv = doc.get("converter")
        speech = doc.get("speech", {})
        if not isinstance(conv, dict) or not isinstance(speech, dict):
            raise fail("'converter' and 'speech' must be objects")
        try:
            lam = conv.get("lambda")
            coart = Coarticulation(
                int(conv["anticipation_ms"]),
                int(conv["carryover_ms"]),
                int(conv["min_hold_ms"]),
                tuple(int(w) for w in conv["weights"]),
            )
            options = ConverterOptions(
                fps=parse_fps(str(conv["fps"])),
                transition=Transition(conv["transition"]),
                lam=None if lam is None else parse_number(str(lam).strip(), rational=True),
                coarticulation=coart,
                visemes=bool(conv["visemes"]),
            )
        except (KeyError, TypeError, ValueError, ZeroDivisionError, OverflowError, Mpeg4faError) as e:  # (inf ms)
            raise fail(f"bad converter parameters ({type(e).__name__}: {e})") from None
        return cls(options, {str(k): str(v) for k, v in speech.items()})
