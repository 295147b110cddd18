"""``render IN -o face.html``: one self-contained HTML page that plays the face in a browser.

The page holds everything (no network, no external script, font or style; it works from ``file://``):

- the face model as exported here from :func:`~.model.face_model` and ``deform._linear``: neutral points,
  the linear FAP -> displacement matrix (sparse), the contact and eye constants, the expansion tables of
  ``interop.expand`` and the colours and view of ``draw``, so the JavaScript (``render/data/player.js``)
  uses the Python model's numbers, never a copy of its own (spec_notes.md, "The browser player");
- the FAP table as it is (FAP 1 and FAP 2 included; the page expands them as ``low_level_faps`` does):
  base64 of the int32 values and of the packed mask bits;
- the speech as a base64 WAV data URI, when there is speech;
- the script text with each word's and bookmark's time, when there is a timeline.

The same input gives the same bytes (no clock, no randomness; JSON in a fixed order).
"""

from __future__ import annotations

import base64
import html
import io
import json
import string
from dataclasses import asdict, dataclass
from importlib import resources
from typing import TYPE_CHECKING, Any

import numpy as np

from ..face.tables import EXPRESSIONS, FAPS, NUM_FAPS, VISEMES
from ..interop.expand import EXPRESSION_FAPS, VISEME_FAPS
from ..table.fap_table import FapTable
from . import contours, model
from .deform import (  # private names too: the player applies the same rules with the same numbers
    _INNER_PAIRS,
    _LIDS,
    _OUTER_LOWER,
    _OUTER_UPPER,
    LIP_PARTNERS,
    MAX_EYE_ANGLE,
    MAX_HEAD_ANGLE,
    MIN_CORNER,
    MIN_LIP,
    TONGUE_ROLL_REACH,
    _linear,
)

if TYPE_CHECKING:
    from ..script.parser import Script
    from ..timing.timeline import Timeline
    from .animate import Sound

__all__ = ["Transcript", "model_json", "player_html", "transcript"]


@dataclass(frozen=True)
class Transcript:
    """The script text and when each word and bookmark happens.

    Attributes:
        text: the script text (bookmarks removed, ``Script.text``).
        words: (start, end offset in ``text``, start ms, end ms).
        bookmarks: (offset in ``text``, canonical spelling, time ms or None = not reported, transition ms).
    """

    text: str
    words: tuple[tuple[int, int, int, int], ...]
    bookmarks: tuple[tuple[int, str, int | None, int], ...]


def transcript(script: Script, timeline: Timeline) -> Transcript:
    """The script's words and bookmarks with the timeline's times.

    Words are paired with the timeline's words by position when both count the same words (the engine
    reports one word per script word); otherwise the words are shown without times, not misaligned.
    """
    words = script.words
    timed = timeline.words
    pairs = (
        tuple((w.start, w.end, t.start_ms, t.end_ms) for w, t in zip(words, timed)) if len(words) == len(timed) else ()
    )
    marks = tuple((b.offset, b.canonical(), timeline.bookmark_time(b.index), b.transition_ms) for b in script.bookmarks)
    return Transcript(script.text, pairs, marks)


def _nonzero(a: np.ndarray[Any, Any]) -> list[list[float]]:
    return [[*map(int, k), float(a[k])] for k in zip(*np.nonzero(a))]


def model_json() -> dict[str, Any]:
    """The face model, the deformation rules' constants and the drawing style, for player.js."""
    from .draw import HEAD_VIEW, STYLE  # draw.py needs Pillow, as every render output does

    m = model.face_model()
    linear = _linear(m)  # the one matrix both renderers apply
    expression_faps = sorted({n for e in EXPRESSION_FAPS.values() for n in e})
    viseme_faps = sorted({n for v in VISEME_FAPS.values() for n in v})
    return {
        "ids": list(m.ids),
        "neutral": [float(x) for x in m.neutral.ravel()],
        "head": [int(h) for h in m.head],
        "linear": _nonzero(linear),  # [point, axis, FAP number, mm per unit]
        "irisd0": float(m.fapu.irisd0),
        "lipPartners": [list(p) for p in LIP_PARTNERS],
        "minLip": MIN_LIP,
        "minCorner": MIN_CORNER,
        "tongueRollReach": TONGUE_ROLL_REACH,
        "maxEyeAngle": MAX_EYE_ANGLE,
        "maxHeadAngle": MAX_HEAD_ANGLE,
        "eyeballRadius": model.EYEBALL_RADIUS,
        "irisShare": model.IRIS_SHARE,
        "pupilShare": model.PUPIL_SHARE,
        "innerPairs": [list(p) for p in _INNER_PAIRS],
        "outerUpper": [list(p) for p in _OUTER_UPPER],
        "outerLower": [list(p) for p in _OUTER_LOWER],
        "lids": [list(p) for p in _LIDS],
        "samples": contours.SAMPLES,
        "teethReach": contours.TEETH_REACH,
        "view": asdict(HEAD_VIEW),
        "style": asdict(STYLE),
        "visemes": {
            "faps": viseme_faps,
            "poses": [[VISEME_FAPS[v].get(n, 0) for n in viseme_faps] for v in range(len(VISEMES))],
        },
        "expressions": {
            "faps": expression_faps,
            "poses": [[EXPRESSION_FAPS[e].get(n, 0) for n in expression_faps] for e in range(len(EXPRESSIONS))],
        },
        "ranges": [list(f.value_range()) if not f.high_level else [0, 0] for f in FAPS],
        "numFaps": NUM_FAPS,
    }


def _table_json(table: FapTable) -> dict[str, Any]:
    values = np.ascontiguousarray(table.values, dtype="<i4")
    mask = np.packbits(np.ascontiguousarray(table.mask, dtype=np.uint8), axis=1, bitorder="little")
    return {
        "fps": [table.fps.numerator, table.fps.denominator],
        "frames": table.num_frames,
        "fields": int(values.shape[1]),
        "values": base64.b64encode(values.tobytes()).decode("ascii"),
        "maskBytes": int(mask.shape[1]),
        "mask": base64.b64encode(mask.tobytes()).decode("ascii"),
    }


def _wav_bytes(sound: Sound) -> bytes:
    if isinstance(sound, bytes):
        return sound
    buffer = io.BytesIO()
    sound.write_wav(buffer)
    return buffer.getvalue()


def _script_json(t: Transcript | None) -> dict[str, Any] | None:
    if t is None:
        return None
    return {
        "text": t.text,
        "words": [list(w) for w in t.words],
        "bookmarks": [list(b) for b in t.bookmarks],
    }


def _data_text(name: str) -> str:
    return resources.files("mpeg4fa.render").joinpath("data").joinpath(name).read_text(encoding="utf-8")


def _inline_json(obj: object) -> str:
    # Inside <script>, "</script" ends the element and "<!--" changes how the parser reads the rest (HTML
    # Standard 4.12.1.3, restrictions for contents of script elements); text from a stream is untrusted, so no
    # "<" is left at all: in JSON "<" occurs only inside strings, where "\u003c" is the same character.
    return json.dumps(obj, ensure_ascii=True, separators=(",", ":")).replace("<", "\\u003c")


def player_html(
    table: FapTable,
    size: int,
    sound: Sound | None = None,
    script: Transcript | None = None,
    title: str = "mpeg4fa face",
) -> str:
    """The page (see the module notes); ``size`` is the canvas side in px."""
    data = {"size": size, "model": model_json(), "table": _table_json(table), "script": _script_json(script)}
    audio = ""
    if sound is not None:
        wav = base64.b64encode(_wav_bytes(sound)).decode("ascii")
        audio = f'<audio id="audio" preload="auto" src="data:audio/wav;base64,{wav}"></audio>'
    return string.Template(_data_text("player.html")).substitute(
        title=html.escape(title),
        size=size,
        audio=audio,
        data=_inline_json(data),
        script=_data_text("player.js").replace("</", "<\\/"),
    )
