"""The encoder's VTTS parameters, carried beside the two streams (``m4fa`` user data).

The FAP stream fixes the frame rate, fap_quant and plane pattern; the TTSI stream the text, bookmarks and
(with prosody) the timing.  What neither says is how the encoder's converter shaped the curves (transition
function, lambda, coarticulation) and which speech engine and voice made the timing.  A decoder that is to
reproduce the encoder's face bit for bit needs both, so the encoder writes them as a small JSON document in
the container: MP4 ``moov/udta/m4fa``, FlexMux user data ``m4fa`` (project decision, spec_notes.md "VTTS").
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from ..converter import Coarticulation, ConverterOptions, Transition
from ..converter.convert import EXPRESSION_SLOT_RULES, MAX_LAMBDA, MIN_LAMBDA, OVERSHOOT_RULES, PRESENCE_RULES
from ..converter.visemes import MAX_REACH_MS, MAX_WEIGHT
from ..errors import InputError, UsageError
from ..numtext import NumberError, load_json, parse_integer, parse_number, shown
from ..speech.engine import PITCH_RANGE, RATE_RANGE
from ..strictjson import DuplicateKey, lone_surrogate, unique_keys
from ..table.fap_table import format_fps, parse_fps
from ..timing.timeline import Timeline

__all__ = ["FLEXMUX_LOCATION", "MP4_LOCATION", "PARAMS_FORMAT", "USER_DATA_KEY", "VttsParams"]

USER_DATA_KEY = "m4fa"
PARAMS_FORMAT = "mpeg4fa-vtts"


@dataclass(frozen=True)
class VttsParams:
    converter: ConverterOptions = field(default_factory=ConverterOptions)
    speech: Mapping[str, str] = field(default_factory=dict)  # the timeline's engine: name, version, voice...

    def __post_init__(self) -> None:
        # What the encoder writes, the decoder reads: the same checks as from_bytes (rate, pitch, voice ...).
        _Reader("<m4fa>", (USER_DATA_KEY,)).speech(dict(self.speech))

    def to_bytes(self) -> bytes:
        c = self.converter
        converter: dict[str, Any] = {
            "fps": format_fps(c.fps),
            "transition": c.transition.value,
            "lambda": None if c.lam is None else str(Fraction(c.lam)),
            "anticipation_ms": c.coarticulation.anticipation_ms,
            "carryover_ms": c.coarticulation.carryover_ms,
            "min_hold_ms": c.coarticulation.min_hold_ms,
            "weights": list(c.coarticulation.weights),
            "visemes": c.visemes,
        }
        # The rules added by issues 17 and 19, only when they are not the old ones: a document without them means
        # the old rules, so an encode with the old rules writes the bytes 0.1.0 wrote (and 0.1.0 reads it right).
        for key, (legacy, _) in _LEGACY_RULES.items():
            if getattr(c, key) != legacy:
                converter[key] = getattr(c, key)
        doc = {
            "format": PARAMS_FORMAT,
            "version": 1,
            "converter": converter,
            "speech": dict(sorted(self.speech.items())),
        }
        return json.dumps(doc, sort_keys=True, separators=(",", ":")).encode("utf-8")

    @classmethod
    def for_timeline(cls, converter: ConverterOptions, timeline: Timeline) -> VttsParams:
        """The parameters an encoder writes for ``timeline``: its engine becomes ``speech``.

        Raises:
            InputError: an engine value the decoder would refuse (``rate`` not 80..450, a bad ``voice`` ...),
                naming the timeline's file and key (``t.json: $.engine -> rate``).
        """
        speech = dict(timeline.engine)
        where = "the timeline's engine (it travels as the m4fa speech parameters)"
        _Reader(timeline.source or "<timeline>", ("$.engine",), where, ()).speech(speech)
        return cls(converter, speech)

    @classmethod
    def from_bytes(cls, data: bytes, source: str = "<m4fa>", location: tuple[str, ...] = ("m4fa",)) -> VttsParams:
        """Parse and validate the document: every field's type and range, before any of it is used.

        Args:
            source: the file the user data is in.
            location: where in that file: :data:`MP4_LOCATION` (``moov/udta/m4fa``), :data:`FLEXMUX_LOCATION`
                (the FlexMux user-data control message), or just ``m4fa``.  An error's syntax path is this,
                then the field (``moov -> udta -> m4fa -> speech -> rate``).

        Raises:
            InputError: not UTF-8 JSON with unique keys, a missing key, a value of the wrong type or range.
        """
        return _Reader(source, location).params(data)


MP4_LOCATION = ("moov", "udta", USER_DATA_KEY)
"""The MP4 box path of the parameters."""
FLEXMUX_LOCATION = ("FlexMux user data", USER_DATA_KEY)
"""The FlexMux control message that carries the parameters (``user_data`` with the key ``m4fa``)."""
MAX_SPEECH_TEXT = 256
"""Characters in one ``speech`` value (engine name, version, voice ...): far more than any engine writes."""
_SPEECH_INTS = {"rate": RATE_RANGE, "pitch": PITCH_RANGE, "sample_rate": (1, 1_000_000)}
_VOICE_NAME = re.compile(r"[^\x00-\x1f\x7f]{1,64}")  # as the speech engine's check
_CONVERTER_KEYS = (
    "fps",
    "transition",
    "lambda",
    "anticipation_ms",
    "carryover_ms",
    "min_hold_ms",
    "weights",
    "visemes",
)
_LEGACY_RULES = {
    "overshoot": ("allow", OVERSHOOT_RULES),
    "expression_slots": ("rank", EXPRESSION_SLOT_RULES),
    "presence": ("script", PRESENCE_RULES),
}
"""Converter rules added after version 1 documents were first written (issues 17 and 19): optional keys; a
document without one was written by an encoder that used the old rule, which the decoder then uses too."""


class _Reader:
    """The m4fa document's fields, each checked where it is; errors carry the container location and field."""

    def __init__(
        self,
        source: str,
        location: tuple[str, ...],
        what: str = "m4fa parameters",
        speech_path: tuple[str, ...] = ("speech",),
    ) -> None:
        self.source = source
        self.location = location  # where the document is (moov -> udta -> m4fa)
        self.what = what  # the messages' first words
        self.speech_path = speech_path  # where the speech object is in it

    def fail(self, where: tuple[str, ...], message: str) -> InputError:
        return InputError(f"{self.what}: {message}", source=self.source, path=[*self.location, *where])

    def params(self, data: bytes) -> VttsParams:
        try:
            doc: Any = load_json(data.decode("utf-8"), object_pairs_hook=unique_keys)
        except UnicodeDecodeError as e:
            raise self.fail((), f"expected UTF-8 JSON, found byte 0x{data[e.start]:02x} at byte {e.start}") from None
        except json.JSONDecodeError as e:
            raise self.fail((), f"expected JSON: {e.msg} at line {e.lineno}, column {e.colno}") from None
        except NumberError as e:  # an exponent out of range, too many digits, NaN, Infinity
            raise self.fail((), f"the number {shown(e.text)} at line {e.line}, column {e.column}: {e.reason}") from None
        except DuplicateKey as e:
            raise self.fail((), f"expected each key once in an object, found {shown(e.key)} twice") from None
        except RecursionError:
            raise self.fail((), "expected JSON nested a few levels deep, found it nested too deeply") from None
        top = self.obj(doc, ())
        if top.get("format") != PARAMS_FORMAT:
            raise self.fail(("format",), f"expected {PARAMS_FORMAT!r}, found {_shown(top.get('format'))}")
        version = top.get("version")
        if isinstance(version, bool) or version != 1:
            raise self.fail(("version",), f"expected 1, found {_shown(version)}")
        converter = self.converter(self.obj(top.get("converter"), ("converter",)))
        speech = self.speech(self.obj(top.get("speech", {}), ("speech",)))
        return VttsParams(converter, speech)

    # -- typed access --------------------------------------------------------------------------------
    def obj(self, value: Any, where: tuple[str, ...]) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(where, f"expected an object, found {_shown(value)}")
        return value

    def int(self, value: Any, where: tuple[str, ...], low: int, high: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(where, f"expected an integer {low}..{high}, found {_shown(value)}")
        if not low <= value <= high:
            raise self.fail(where, f"expected an integer {low}..{high}, found {_shown(value)}")
        return value

    def number_text(self, value: Any, where: tuple[str, ...], example: str) -> str:
        """A number given as a JSON number or as text (``"30000/1001"``), as the text to parse."""
        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            raise self.fail(where, f"expected a number such as {example}, found {_shown(value)}")
        return str(value).strip()

    def converter(self, conv: dict[str, Any]) -> ConverterOptions:
        for key in _CONVERTER_KEYS:
            if key not in conv:
                raise self.fail(("converter",), f"expected a key {key!r}, found none")
        fps_text = self.number_text(conv["fps"], ("converter", "fps"), '"25" or "30000/1001"')
        try:
            fps = parse_fps(fps_text)
        except UsageError as e:
            raise self.fail(("converter", "fps"), f"expected a frame rate: {e}") from None
        raw_transition = conv["transition"]
        names = [t.value for t in Transition]
        if not isinstance(raw_transition, str) or raw_transition not in names:
            raise self.fail(
                ("converter", "transition"), f"expected one of {', '.join(names)}, found {_shown(raw_transition)}"
            )
        lam = None
        if conv["lambda"] is not None:
            where = ("converter", "lambda")
            lam_text = self.number_text(conv["lambda"], where, '"1/2" or "10"')
            try:
                lam = parse_number(lam_text, rational=True)
            except NumberError as e:
                raise self.fail(
                    where, f'expected a number such as "1/2", found {shown(lam_text)}: {e.reason}'
                ) from None
            if not MIN_LAMBDA <= lam <= MAX_LAMBDA:
                raise self.fail(where, f"expected {MIN_LAMBDA}..{MAX_LAMBDA}, found {shown(lam_text)}")
        reach = (
            self.int(conv["anticipation_ms"], ("converter", "anticipation_ms"), 1, MAX_REACH_MS),
            self.int(conv["carryover_ms"], ("converter", "carryover_ms"), 1, MAX_REACH_MS),
            self.int(conv["min_hold_ms"], ("converter", "min_hold_ms"), 0, MAX_REACH_MS),
        )
        raw_weights = conv["weights"]
        if not isinstance(raw_weights, list) or len(raw_weights) != 15:
            raise self.fail(("converter", "weights"), f"expected a list of 15 weights, found {_shown(raw_weights)}")
        weights = tuple(self.int(w, ("converter", f"weights[{k}]"), 1, MAX_WEIGHT) for k, w in enumerate(raw_weights))
        visemes = conv["visemes"]
        if not isinstance(visemes, bool):
            raise self.fail(("converter", "visemes"), f"expected true or false, found {_shown(visemes)}")
        rules: dict[str, str] = {}
        for key, (legacy, choices) in _LEGACY_RULES.items():
            rule = conv.get(key, legacy)
            if not isinstance(rule, str) or rule not in choices:
                raise self.fail(("converter", key), f"expected one of {', '.join(choices)}, found {_shown(rule)}")
            rules[key] = rule
        try:  # every field is checked above; the constructors check again
            return ConverterOptions(
                fps=fps,
                transition=Transition(raw_transition),
                lam=lam,
                coarticulation=Coarticulation(*reach, weights),
                visemes=visemes,
                overshoot=rules["overshoot"],
                expression_slots=rules["expression_slots"],
                presence=rules["presence"],
            )
        except (ValueError, UsageError) as e:  # pragma: no cover - the checks above are the constructors'
            raise self.fail(("converter",), str(e)) from None

    def speech(self, raw: dict[str, Any]) -> dict[str, str]:
        """The timeline's engine: strings; ``rate``, ``pitch`` and ``sample_rate`` whole numbers in range, the
        ``voice`` a voice name (the decoder speaks with them)."""
        out: dict[str, str] = {}
        for key, value in raw.items():
            where = (*self.speech_path, key)
            if isinstance(value, bool) or not isinstance(value, (str, int)):
                raise self.fail(where, f"expected a string, found {_shown(value)}")
            text = str(value) if isinstance(value, int) else value
            for what, item in (("key", key), ("text", text)):
                bad = lone_surrogate(item)
                if bad is not None:
                    raise self.fail(where, f"expected {what} without a lone surrogate, found U+{ord(item[bad]):04X}")
            if len(text) > MAX_SPEECH_TEXT:
                raise self.fail(where, f"expected at most {MAX_SPEECH_TEXT} characters, found {len(text)}")
            if key in _SPEECH_INTS:
                low, high = _SPEECH_INTS[key]
                try:
                    number = parse_integer(text, max_digits=9)
                except NumberError as e:
                    raise self.fail(
                        where, _because(f"expected a whole number {low}..{high}, found {shown(text)}", e)
                    ) from None
                if not low <= number <= high:
                    raise self.fail(where, f"expected a whole number {low}..{high}, found {number}")
            elif key == "voice" and not _VOICE_NAME.fullmatch(text):
                raise self.fail(where, f"expected a voice name such as 'en-us' (1..64 characters), found {shown(text)}")
            out[key] = text
        return out


def _because(message: str, error: NumberError) -> str:
    return message if error.reason.startswith("expected") else f"{message}: {error.reason}"


def _shown(value: Any) -> str:
    """A JSON value for a message, cut to 40 characters."""
    try:
        text = json.dumps(value, ensure_ascii=False)
    except (TypeError, ValueError):  # pragma: no cover - parsed JSON always dumps
        text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."
