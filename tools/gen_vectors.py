"""Generate the conformance vectors and suites (conformance/vectors, conformance/suites).

Each generator below builds one vector from a documented input (a script in conformance/scripts/, or a
FAP table it writes to conformance/tables/) and says in its docstring what it exercises; its features come
from the vocabulary conformance/features.csv (an unknown tag stops the run).  Every vector is decoded by
mpeg4fa's own strict decoder before it is written: all its paths must decode and agree bit for bit (VTTS
vectors), with a carried timeline also with the speech engine switched off; tags that can be checked on the
stream are (the FBA syntax elements a tag names occur, a lossless vector decodes to its table, the FAPs and
high-level fields a tag says move do move).  A negative vector (``@negative``) is a valid stream with the
bytes its docstring names changed; mpeg4fa's decoder must reject it with the error the vector expects.

Run ``python tools/gen_vectors.py`` to regenerate everything (the outputs are deterministic: the same
espeak-ng gives the same bytes).  Expected MD5s are taken here once; afterwards they change only through
``tools/update_results.py``.  The run also rewrites the vector table of conformance/README.md.
"""

from __future__ import annotations

import csv
import functools
import re
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mpeg4fa.codecs.fba import EncodeResult, EncoderOptions, encode_stream
from mpeg4fa.codecs.fba.constants import QP
from mpeg4fa.codecs.fba.inspect import inspect
from mpeg4fa.codecs.fba.syntax import SyntaxElement
from mpeg4fa.codecs.ttsi import TtsiOptions
from mpeg4fa.codecs.ttsi.encoder import speech_rate_code
from mpeg4fa.codecs.ttsi.rawfile import write_ttsi_file
from mpeg4fa.codecs.ttsi.syntax import read_audio_specific_config, read_tts_sentence
from mpeg4fa.conformance import Result, Suite, Vector, compare_tables, decode_paths, md5_of, run_suite, save_suite
from mpeg4fa.conformance.suite import PATHS
from mpeg4fa.converter import ConverterOptions, Transition
from mpeg4fa.script import read_script
from mpeg4fa.table.fap_table import FapTable, field_slice
from mpeg4fa.table.fapfile import write_fap_text
from mpeg4fa.vtts.decoder import container_kind, demux
from mpeg4fa.vtts.encoder import Encoded, VttsOptions, encode_script, encode_table, flexmux_bytes, mp4_bytes

CONF = ROOT / "conformance"
SCRIPTS, VECTORS, TABLES, SUITES = CONF / "scripts", CONF / "vectors", CONF / "tables", CONF / "suites"
NEGATIVES, RAW_TTSI = CONF / "negative", CONF / "ttsi"
"""Negative vectors and raw .ttsi vectors live apart from vectors/, whose every file holds a valid FAP stream
(other tests read them all as such)."""
FEATURES, README = CONF / "features.csv", CONF / "README.md"
CONTAINER_FEATURES = {".mp4": "MP4", ".m4fx": "FlexMux", ".fba": "raw .fba", ".ttsi": "raw .ttsi"}
"""The systems feature each input kind gets without asking."""


def vocabulary() -> dict[str, str]:
    """conformance/features.csv: feature -> group (the lines starting with # are comments)."""
    lines = [line for line in FEATURES.read_text(encoding="utf-8").splitlines() if not line.startswith("#")]
    return {row["feature"]: row["group"] for row in csv.DictReader(lines)}


@dataclass
class Made:
    data: bytes
    suffix: str
    features: list[str]
    clauses: list[str]
    speech: dict[str, str] | None = None
    needs_speech: bool = False
    extra: dict[str, str] = field(default_factory=dict)
    table: FapTable | None = None  # what a lossless vector must decode to
    reject: dict[str, str] | None = None  # a negative vector: the error and the syntax element
    detail: str = ""  # appended to the description: the exact change of a negative vector


Generator = Callable[[], Made]
VTTS: dict[str, Generator] = {}
FAP: dict[str, Generator] = {}
NEGATIVE: dict[str, Generator] = {}


def vtts(fn: Generator) -> Generator:
    VTTS[fn.__name__] = fn
    return fn


def fap(fn: Generator) -> Generator:
    FAP[fn.__name__] = fn
    return fn


def negative(fn: Generator) -> Generator:
    NEGATIVE[fn.__name__] = fn
    return fn


def _encoded(name: str, options: VttsOptions | None = None) -> Encoded:
    return encode_script(read_script(str(SCRIPTS / name)), options or VttsOptions())


def _speech(encoded: Encoded) -> dict[str, str]:
    assert encoded.timeline is not None
    engine = encoded.timeline.engine
    return {"engine": engine["name"], "version": engine["version"], "voice": engine["voice"]}


def _script(
    name: str, options: VttsOptions | None = None, container: str = "mp4", fba_entry: str = "mp4v"
) -> tuple[bytes, dict[str, str]]:
    encoded = _encoded(name, options)
    data = mp4_bytes(encoded, fba_entry) if container == "mp4" else flexmux_bytes(encoded)
    return data, _speech(encoded)


def _options(**kw: object) -> VttsOptions:
    conv = {k: kw.pop(k) for k in ("fps", "transition", "lam") if k in kw}
    fba = {
        k: kw.pop(k)
        for k in list(kw)
        if k in ("fap_quant", "intra_period", "skip_frames", "time_codes", "partial_mask_type")
    }
    ttsi = {
        k: kw.pop(k) for k in list(kw) if k in ("prosody", "lip_shapes", "language", "gender", "age", "speech_rate")
    }
    return VttsOptions(converter=ConverterOptions(**conv), fba=EncoderOptions(**fba), ttsi=TtsiOptions(**ttsi), **kw)  # type: ignore[arg-type]


# -- VTTS vectors (TTSI + FAP stream) -----------------------------------------------------------------------
@vtts
def transitions_hermite() -> Made:
    """Three joy bookmarks, the second interrupting the first (gradient continuity by eq. 5, rescaled to
    the new T), a step (T = 0) reset of the eyebrows; Hermite (eq. 4); the default streams (TTSI text with
    bookmarks, the timeline stream)."""
    data, speech = _script("transitions.txt")
    return Made(
        data,
        ".mp4",
        ["hermite", "interrupted transition", "T=0 step", "reset", "bookmarks", "language en", "timeline stream"],
        ["paper s4 eq. 4", "paper s4 eq. 5", "project: the timeline stream"],
        speech,
    )


@vtts
def transitions_linear() -> Made:
    """The same bookmarks with the linear transition (eq. 1)."""
    data, speech = _script("transitions.txt", _options(transition=Transition.LINEAR))
    return Made(data, ".mp4", ["linear", "interrupted transition", "bookmarks"], ["paper s4 eq. 1"], speech)


@vtts
def transitions_exponential() -> Made:
    """The exponential transition (eq. 2, normalised to reach a), exact decimal arithmetic."""
    data, speech = _script("transitions.txt", _options(transition=Transition.EXPONENTIAL))
    return Made(data, ".mp4", ["exponential", "bookmarks"], ["paper s4 eq. 2 (normalised)"], speech)


@vtts
def transitions_logistic() -> Made:
    """The logistic transition (eq. 3 with the sign fixed, normalised), lambda 8."""
    data, speech = _script("transitions.txt", _options(transition=Transition.LOGISTIC, lam=Fraction(8)))
    return Made(data, ".mp4", ["logistic", "lambda", "bookmarks"], ["paper s4 eq. 3 (sign fixed, normalised)"], speech)


@vtts
def overlapping_expressions() -> Made:
    """Joy and surprise overlapping (FAP 2's two strongest expressions), anger joining, resets of all;
    head pitch and yaw low-level FAPs."""
    data, speech = _script("overlap.txt")
    return Made(
        data,
        ".mp4",
        ["two expressions", "reset", "low-level FAPs", "head rotation", "bookmarks"],
        ["fba.md s4 (expression_select1/2, intensity1/2)", "paper s4 (a = 0 resets)"],
        speech,
    )


@vtts
def bilabial_closures() -> Made:
    """Dense p, b, m: every bilabial gets a full closure frame (PP, blend 63); viseme blends in between."""
    data, speech = _script("bilabials.txt")
    return Made(
        data,
        ".mp4",
        ["viseme blend", "bilabial closure", "non-ASCII text"],
        ["paper Table 1", "fba.md s4 (viseme_blend)"],
        speech,
    )


@vtts
def lossless_fap_quant0() -> Made:
    """fap_quant = 0 (lossless FAP coding) on a script whose values all fit the coded ranges: the FAP path
    decodes to the converter's table exactly."""
    encoded = _encoded("small_values.txt", _options(fap_quant=0))
    return Made(
        mp4_bytes(encoded),
        ".mp4",
        ["fap_quant 0", "lossless", "low-level FAPs"],
        ["fba.md s5 (qstep 0: lossless)"],
        _speech(encoded),
        table=encoded.table,
    )


@vtts
def coarse_fap_quant8() -> Made:
    """fap_quant = 8: coarse quantisation; the VTTS path must run the same closed coding loop."""
    data, speech = _script("overlap.txt", _options(fap_quant=8))
    return Made(data, ".mp4", ["fap_quant 8", "closed-loop prediction"], ["fba.md s5"], speech)


@vtts
def ntsc_time_codes_intra() -> Made:
    """30000/1001 fps, a time code in every I plane, an I plane at least every 12 frames."""
    data, speech = _script("transitions.txt", _options(fps=Fraction(30000, 1001), time_codes=True, intra_period=12))
    return Made(
        data,
        ".mp4",
        ["time codes", "intra period N"],
        ["fba.md s6 (frame_rate, frequency_offset, time_code)"],
        speech,
    )


@vtts
def mask_type_2() -> Made:
    """Partly masked FAP groups coded with fap_mask_type 2 (1 elsewhere)."""
    data, speech = _script("overlap.txt", _options(partial_mask_type=2))
    return Made(
        data, ".mp4", ["fap_mask_type 2", "fap_mask_type 0", "fap_mask_type 3"], ["fba.md s6 (fap_mask_type)"], speech
    )


@vtts
def no_skip_frames() -> Made:
    """Every frame coded (skip frames off): the plane pattern the VTTS path must follow changes."""
    data, speech = _script("overlap.txt", _options(skip_frames=False))
    return Made(data, ".mp4", ["no skip frames"], ["fba.md s6 (skip_frames)"], speech)


@vtts
def no_timeline() -> Made:
    """Text and bookmarks only, no timeline stream (the paper's transmission): the decoder must speak the
    text with the same TTS (engine, version, voice) to reproduce the face."""
    data, speech = _script("transitions.txt", _options(timeline=False))
    return Made(
        data,
        ".mp4",
        ["no timeline stream", "bookmarks"],
        ["paper s3 (the decoder's TTS times the bookmarks)"],
        speech,
        needs_speech=True,
    )


@vtts
def prosody_reconstructed() -> Made:
    """TTSI prosody on (phoneme symbols and durations; the RECONSTRUCTED field layout) beside the timeline
    stream, which times the VTTS path."""
    data, speech = _script("transitions.txt", _options(prosody=True))
    return Made(
        data,
        ".mp4",
        ["prosody", "timeline stream"],
        ["14496-3 TTS_Sentence prosody (UNVERIFIED layout)", "project: the timeline stream"],
        speech,
    )


@vtts
def legacy_prosody_0_1() -> Made:
    """A stream as mpeg4fa 0.1 wrote it (frozen, not regenerated): prosody on by default, bookmark and word
    times in Phoneme_Symbols, no timeline stream.  Its timeline is used as transmitted."""
    data = (CONF / "frozen" / "legacy_prosody_0_1.mp4").read_bytes()
    speech = {"engine": "espeak-ng", "version": "1.52.0", "voice": "en-us"}
    return Made(
        data,
        ".mp4",
        ["0.1 prosody coding", "silence sentences", "split silence"],
        ["project: 0.1's Phoneme_Symbols coding (prosody.py)"],
        speech,
    )


@vtts
def silence_sentences() -> Made:
    """<PAUSE> sentences: TTSI silence sentences (one split over two access units, > 4095 ms)."""
    data, speech = _script("silence.txt")
    return Made(data, ".mp4", ["silence sentences", "split silence"], ["14496-3 TTS_Sentence Silence"], speech)


@vtts
def long_sentence() -> Made:
    """One sentence of more than 4095 UTF-8 bytes: split over access units with one TTS_Sentence_ID."""
    data, speech = _script("long_sentence.txt")
    return Made(data, ".mp4", ["sentence > 4095 bytes", "non-ASCII text"], ["14496-3 Length_of_Text (12 bits)"], speech)


@vtts
def french() -> Made:
    """French with accents and typographic punctuation (voice fr)."""
    data, speech = _script("french.txt", _options(voice="fr"))
    return Made(data, ".mp4", ["language fr", "non-ASCII text"], ["TTSI Language_Code (project packing)"], speech)


@vtts
def german() -> Made:
    """German umlauts and ß (voice de)."""
    data, speech = _script("german.txt", _options(voice="de"))
    return Made(data, ".mp4", ["language de", "non-ASCII text"], ["TTSI Language_Code (project packing)"], speech)


@vtts
def spanish() -> Made:
    """Spanish with ñ, inverted punctuation (voice es)."""
    data, speech = _script("spanish.txt", _options(voice="es"))
    return Made(data, ".mp4", ["language es", "non-ASCII text"], ["TTSI Language_Code (project packing)"], speech)


@vtts
def italian() -> Made:
    """Italian with accented vowels (voice it), a joy bookmark and raised brows."""
    data, speech = _script("italian.txt", _options(voice="it"))
    return Made(
        data, ".mp4", ["language it", "non-ASCII text", "bookmarks"], ["TTSI Language_Code (project packing)"], speech
    )


@vtts
def lip_shapes_flexmux() -> Made:
    """TTSI lip shapes on, carried in a FlexMux stream (SL packets) instead of MP4."""
    data, speech = _script("bilabials.txt", _options(lip_shapes=True), container="flexmux")
    return Made(
        data, ".m4fx", ["lip shapes", "FlexMux"], ["14496-3 Lip_Shape (UNVERIFIED layout)", "14496-1 FlexMux"], speech
    )


@vtts
def ttsi_gender_age_rate() -> Made:
    """Gender 1, Age 5 and Speech_Rate (espeak-ng at 175 wpm: code 3) in the TTS_Sequence and every
    TTS_Sentence."""
    options = _options(gender=1, age=5, speech_rate=speech_rate_code(175), rate=175)
    data, speech = _script("small_values.txt", options)
    return Made(
        data,
        ".mp4",
        ["gender", "age", "speech rate", "bookmarks"],
        ["14496-3 Table 6.1 (Gender_Enable, Age_Enable, Speech_Rate_Enable)", "14496-3 Table 6.2"],
        speech,
    )


@vtts
def vtts_12_5fps_quant5() -> Made:
    """The converter and the FAP stream at 12.5 fps (frame_rate 12, seconds 8), fap_quant 5."""
    data, speech = _script("small_values.txt", _options(fps=Fraction(25, 2), fap_quant=5))
    return Made(data, ".mp4", ["fap_quant 5", "closed-loop prediction"], ["fba.md s6 (frame_rate, seconds)"], speech)


@vtts
def vtts_24fps_quant31_intra1() -> Made:
    """24 fps, fap_quant 31 (the coarsest step) and an I plane for every frame."""
    data, speech = _script("small_values.txt", _options(fps=24, fap_quant=31, intra_period=1))
    return Made(
        data,
        ".mp4",
        ["fap_quant 31", "intra period 1", "closed-loop prediction"],
        ["fba.md s5 (fap_quant)", "fba.md s6 (is_intra)"],
        speech,
    )


@vtts
def vtts_50fps_intra0_time_codes() -> Made:
    """50 fps, intra period 0 (one I plane unless the masks force more), time codes in the I planes."""
    data, speech = _script("italian.txt", _options(voice="it", fps=50, intra_period=0, time_codes=True))
    return Made(data, ".mp4", ["intra period 0", "time codes"], ["fba.md s6 (is_intra, time_code)"], speech)


@vtts
def vtts_30fps_mp4s() -> Made:
    """30 fps, the FBA track written as an MpegSampleEntry (mp4s, the entry ffmpeg can copy) instead of mp4v."""
    data, speech = _script("bilabials.txt", _options(fps=30), fba_entry="mp4s")
    return Made(data, ".mp4", ["mp4s sample entry", "viseme blend"], ["14496-14 s5.6 (MpegSampleEntry)"], speech)


@vtts
def raw_ttsi() -> Made:
    """A raw .ttsi file (mpeg4fa's framing) of the transitions script: no FAP stream, no timeline, no encoder
    parameters; the decoder's TTS times it and the converter runs with its defaults at 25 fps (only the
    vtts path; needs the encoder's TTS)."""
    encoded = _encoded("transitions.txt", _options(timeline=False))
    assert encoded.ttsi is not None
    return Made(
        write_ttsi_file(encoded.ttsi),
        ".ttsi",
        ["no timeline stream", "bookmarks", "hermite"],
        ["project: codecs/ttsi/rawfile.py", "paper s3"],
        _speech(encoded),
        needs_speech=True,
    )


# -- FAP-only vectors (from FAP tables, no TTSI) ---------------------------------------------------------------
def _masks_table() -> FapTable:
    """120 frames at 25 fps: visemes throughout; all of group 4 (eyebrows 31-38, mask type 3); part of
    group 2 (3, 5, 12, 13: partial mask); group 7 (head) only from frame 40 (a mask change); runs of
    identical frames (skipped frames)."""
    frames = []
    for k in range(120):
        hold = k // 6 * 6 if 60 <= k < 90 else k  # frames 60..89 repeat in runs of 6: skips
        f: dict[int, int | tuple[int, ...]] = {1: (hold % 15, (hold + 3) % 15, (hold * 7) % 64, 0)}
        for n in range(31, 39):
            f[n] = (hold * 13 + n * 7) % 400 - 200
        for n in (3, 5, 12, 13):
            f[n] = (hold * (n + 1) * 5) % 300
        if k >= 40:
            for n in (48, 49, 50):
                f[n] = ((hold * 997 + n * 131) % 3600) - 1800
        frames.append(f)
    return FapTable.from_frames(25, frames)


def _all_faps_table(frames: int = 40, fps: Fraction | int = 25, step: int | None = None) -> FapTable:
    """Every low-level FAP 3..68 in every frame, each moving -10..10 steps from neutral; a step is the FAP's
    own QP (so that every one still moves after quantisation) unless ``step`` is given."""
    return FapTable.from_frames(
        fps,
        [{n: (step or QP[n - 1]) * ((k * (n % 5 + 1) + n) % 21 - 10) for n in range(3, 69)} for k in range(frames)],
    )


def _high_level_table() -> FapTable:
    """60 frames of FAP 1 and FAP 2 only, every field moving: both visemes and expressions, blend and
    intensities over 0..63, viseme_def, init_face and expression_def set in some frames."""
    frames: list[dict[int, int | tuple[int, ...]]] = []
    for k in range(60):
        viseme = (k % 15, (k * 4 + 7) % 15, (k * 9) % 64, int(k % 10 == 3))
        expression = (k // 3 % 7, (k * 5) % 64, (k // 2 + 3) % 7, 63 - (k * 7) % 64, int(k % 12 == 5), int(k % 9 == 4))
        frames.append({1: viseme, 2: expression})
    return FapTable.from_frames(25, frames)


def _runs_table() -> FapTable:
    """560 frames at 25 fps (22 s, time codes past 0:00:20): a few moving frames between holds of 40, 200
    and 300 identical frames, so that number_of_frames_to_skip runs to several 4-bit chunks."""
    frames: list[dict[int, int | tuple[int, ...]]] = []
    for hold in (40, 200, 300):
        for k in range(6):
            frames.append({3: 40 * k, 31: 30 * (k % 3), 48: 170 * k})
        frames.extend([dict(frames[-1])] * hold)
    frames.extend({3: 20 * k, 31: 0, 48: 0} for k in range(14))
    return FapTable.from_frames(25, frames)


def _mask_changes_table(fps: Fraction | int = 25) -> FapTable:
    """90 frames whose sent FAPs change every 5 frames: groups 2, 4, 5 and 8 come and go, whole or in part."""
    frames: list[dict[int, int | tuple[int, ...]]] = []
    for k in range(90):
        phase = k // 5 % 6
        f: dict[int, int | tuple[int, ...]] = {3: 8 * k}
        if phase in (1, 2, 5):
            f.update({n: (k * 11 + n) % 200 - 100 for n in range(31, 39)})  # group 4, whole
        if phase in (2, 3):
            f.update({39: 6 * k, 41: -6 * k})  # group 5, part
        if phase in (0, 3, 4):
            f.update({n: (k * 3 + n) % 120 for n in (4, 5, 12, 13, 16, 17)})  # more of group 2
        if phase == 4:
            f.update({n: 12 * (k % 9) for n in range(51, 61)})  # group 8, whole
        frames.append(f)
    return FapTable.from_frames(fps, frames)


def _fap_vector(name: str, table: FapTable, options: EncoderOptions, container: str) -> bytes:
    (TABLES / f"{name}.fap").write_text(write_fap_text(table, name), encoding="ascii")
    if container == "fba":
        return encode_stream(table, options).data
    if container == "flexmux":
        return flexmux_bytes(encode_table(table, options))
    return mp4_bytes(encode_table(table, options))


@fap
def fap_masks_skips() -> Made:
    """A raw .fba of _masks_table: fap_mask_type 0, 1 and 3 per group, a mask change (I plane), skip frames,
    intra period 30, fap_quant 2, plane start codes on I planes."""
    data = _fap_vector("fap_masks_skips", _masks_table(), EncoderOptions(fap_quant=2, intra_period=30), "fba")
    return Made(
        data,
        ".fba",
        [
            "FAP-only",
            "fap_mask_type 0",
            "fap_mask_type 1",
            "fap_mask_type 3",
            "mask change",
            "skip frames",
            "intra period N",
            "fap_quant 2",
            "VOS header",
            "viseme_select1",
            "viseme_select2",
            "viseme_blend",
            "head rotation",
        ],
        ["fba.md s5-s7"],
    )


@fap
def fap_lossless_visage() -> Made:
    """fap_quant 0 (lossless), no VOS/VO headers and no plane start codes: a stream as Visage writes it."""
    table = _masks_table()[:80]
    data = _fap_vector(
        "fap_lossless_visage", table, EncoderOptions(fap_quant=0, header="none", plane_start_codes="none"), "fba"
    )
    return Made(
        data,
        ".fba",
        ["FAP-only", "fap_quant 0", "lossless", "no headers", "no plane start codes"],
        ["fba.md s1 (Visage framing)", "fba.md s5"],
        table=table,
    )


@fap
def fap_ntsc_mp4() -> Made:
    """An FBA-only MP4 at 30000/1001 fps with time codes and fap_mask_type 2 for partial groups."""
    base = _masks_table()
    table = FapTable(Fraction(30000, 1001), base.mask, base.values)
    data = _fap_vector("fap_ntsc_mp4", table, EncoderOptions(time_codes=True, partial_mask_type=2), "mp4")
    return Made(
        data,
        ".mp4",
        ["FAP-only", "time codes", "fap_mask_type 2", "fap_quant 1", "plane start codes on all planes"],
        ["fba.md s6", "14496-14 FBA track"],
    )


@fap
def fap_all_66_faps() -> Made:
    """Every low-level FAP (3..68) in every frame and moving, fap_quant 1: each group whole (fap_mask_type 3),
    every FAP's arithmetic model and range code used."""
    data = _fap_vector("fap_all_66_faps", _all_faps_table(), EncoderOptions(), "fba")
    return Made(
        data,
        ".fba",
        ["FAP-only", "66 low-level FAPs", "fap_quant 1", "fap_mask_type 3", "head rotation", "low-level FAPs"],
        ["fba.md s3 (faps.csv)", "fba.md s5 (decode_ifap, decode_pfap)"],
    )


@fap
def fap_all_66_faps_lossless() -> Made:
    """All 66 low-level FAPs, lossless (fap_quant 0) at 30000/1001 fps: the decoded table is the table."""
    table = _all_faps_table(24, Fraction(30000, 1001), step=7)
    data = _fap_vector("fap_all_66_faps_lossless", table, EncoderOptions(fap_quant=0), "fba")
    return Made(data, ".fba", ["FAP-only", "66 low-level FAPs", "fap_quant 0", "lossless"], ["fba.md s5"], table=table)


@fap
def fap_high_level_fields() -> Made:
    """FAP 1 and FAP 2 alone in an MP4, every field moving: viseme_select1/2, viseme_blend, viseme_def,
    expression_select1/2, intensity1/2, init_face, expression_def."""
    data = _fap_vector("fap_high_level_fields", _high_level_table(), EncoderOptions(), "mp4")
    return Made(
        data,
        ".mp4",
        [
            "FAP-only",
            "viseme_select1",
            "viseme_select2",
            "viseme_blend",
            "viseme_def",
            "expression_select1",
            "expression_select2",
            "expression_intensity1",
            "expression_intensity2",
            "init_face",
            "expression_def",
        ],
        ["fba.md s4 (decode_viseme, decode_expression)"],
    )


@fap
def fap_quant5_12_5fps() -> Made:
    """fap_quant 5 at 12.5 fps (frame_rate 12, seconds 8), the mask changes of _mask_changes_table."""
    table = _mask_changes_table(Fraction(25, 2))
    data = _fap_vector("fap_quant5_12_5fps", table, EncoderOptions(fap_quant=5), "fba")
    return Made(
        data,
        ".fba",
        ["FAP-only", "fap_quant 5", "mask change", "fap_mask_type 1", "fap_mask_type 0"],
        ["fba.md s5 (fap_quant)", "fba.md s6 (frame_rate, seconds)"],
    )


@fap
def fap_quant31_24fps() -> Made:
    """fap_quant 31 (the largest) at 24 fps on all 66 FAPs: most values quantise to a few levels."""
    data = _fap_vector("fap_quant31_24fps", _all_faps_table(30, 24), EncoderOptions(fap_quant=31), "fba")
    return Made(data, ".fba", ["FAP-only", "fap_quant 31"], ["fba.md s5 (fap_quant)"])


@fap
def fap_intra_every_frame_flexmux() -> Made:
    """Intra period 1 (every plane an I plane) at 30 fps, carried in a FlexMux stream."""
    table = _masks_table()[:50]
    data = _fap_vector(
        "fap_intra_every_frame_flexmux",
        FapTable(30, table.mask, table.values),
        EncoderOptions(intra_period=1),
        "flexmux",
    )
    return Made(data, ".m4fx", ["FAP-only", "intra period 1", "FlexMux"], ["fba.md s6 (is_intra)", "14496-1 FlexMux"])


@fap
def fap_intra_period_0_50fps() -> Made:
    """Intra period 0 at 50 fps: an I plane only at the start and where a mask change forces one."""
    data = _fap_vector("fap_intra_period_0_50fps", _mask_changes_table(50), EncoderOptions(intra_period=0), "fba")
    return Made(
        data, ".fba", ["FAP-only", "intra period 0", "mask change", "fap_mask_type 1"], ["fba.md s6 (is_intra)"]
    )


@fap
def fap_long_skip_runs() -> Made:
    """Holds of 40, 200 and 300 frames (number_of_frames_to_skip up to 20 4-bit chunks), time codes in the I
    planes up to 0:00:22, intra period 0."""
    data = _fap_vector("fap_long_skip_runs", _runs_table(), EncoderOptions(time_codes=True, intra_period=0), "fba")
    return Made(
        data,
        ".fba",
        ["FAP-only", "long skip run", "skip frames", "time codes", "intra period 0"],
        ["fba.md s6 (skip_frames, number_of_frames_to_skip, time_code)"],
    )


@fap
def fap_mask_type_2_vo_start_codes() -> Made:
    """fap_mask_type 2 for every partial group as masks change, a VO header without the VOS, a plane start
    code before every plane; no skip frames."""
    data = _fap_vector(
        "fap_mask_type_2_vo_start_codes",
        _mask_changes_table(),
        EncoderOptions(partial_mask_type=2, header="vo", plane_start_codes="all", skip_frames=False),
        "fba",
    )
    return Made(
        data,
        ".fba",
        [
            "FAP-only",
            "fap_mask_type 2",
            "mask change",
            "VO header",
            "plane start codes on all planes",
            "no skip frames",
        ],
        ["fba.md s1 (headers, start codes)", "fba.md s6 (fap_mask_type)"],
    )


@fap
def fap_default_ranges_mp4s() -> Made:
    """The FAP table's default range codes (not the tightest), fap_quant 8, in an MP4 whose FBA track is an
    MpegSampleEntry (mp4s)."""
    table = _masks_table()[:60]
    (TABLES / "fap_default_ranges_mp4s.fap").write_text(
        write_fap_text(table, "fap_default_ranges_mp4s"), encoding="ascii"
    )
    data = mp4_bytes(encode_table(table, EncoderOptions(ranges="default", fap_quant=8)), "mp4s")
    return Made(
        data,
        ".mp4",
        ["FAP-only", "default ranges", "fap_quant 8", "mp4s sample entry"],
        ["fba.md s5 (range codes)", "14496-14 s5.6 (MpegSampleEntry)"],
    )


# -- negative vectors (valid streams with bytes changed: a decoder must reject them) ---------------------------
def _set_bits(data: bytes, bit: int, nbits: int, value: int) -> bytes:
    """``data`` with the ``nbits`` bits from ``bit`` (MSB first) replaced by ``value``."""
    number, total = int.from_bytes(data, "big"), 8 * len(data)
    shift = total - bit - nbits
    number = (number & ~(((1 << nbits) - 1) << shift)) | (value << shift)
    return number.to_bytes(len(data), "big")


def _where(bit: int) -> str:
    return f"bit {bit} (byte {bit // 8}, bit {bit % 8} from the MSB)"


def _fba_element(data: bytes, name: str, nth: int = 0) -> SyntaxElement:
    """The ``nth`` element called ``name`` in a raw FBA stream (its bit offset, width, value)."""
    return [e for e in inspect(data).elements if e.name == name][nth]


@functools.cache
def _valid_fba_result() -> EncodeResult:
    """The FBA stream the FBA negatives damage: the first 30 frames of _masks_table, default options."""
    return encode_stream(_masks_table()[:30], EncoderOptions())


def _valid_fba() -> bytes:
    return _valid_fba_result().data


@functools.cache
def _valid_encoded() -> Encoded:
    """The script the MP4, FlexMux, TTSI and timeline negatives damage: small_values.txt, default options."""
    return _encoded("small_values.txt")


@functools.cache
def _valid_mp4() -> bytes:
    return mp4_bytes(_valid_encoded())


def _unit_offset(data: bytes, payload: bytes) -> int:
    """The byte offset of an access unit's payload in a container (it must occur once)."""
    assert data.count(payload) == 1, "an access unit's bytes occur more than once"
    return data.index(payload)


def _ttsi_text(k: int = 0) -> tuple[int, bytes]:
    """The bit offset of TTS_Text of TTSI access unit ``k`` in _valid_mp4, and the text."""
    encoded = _valid_encoded()
    assert encoded.ttsi is not None
    payload = encoded.ttsi_units[k].payload
    sequence = read_audio_specific_config(encoded.ttsi.config_bytes, "config").tts_sequence
    trace: list[SyntaxElement] = []
    text = read_tts_sentence(payload, sequence, "unit", trace).text
    element = next(e for e in trace if e.name == "TTS_Text")
    return 8 * _unit_offset(_valid_mp4(), payload) + element.bit, text


def _fba_negative(feature: str, reject: tuple[str, str], clause: str, bit: int, nbits: int, value: int) -> Made:
    """_valid_fba with ``nbits`` bits from ``bit`` set to ``value``; the description says the old and new bits."""
    data = _valid_fba()
    old = (int.from_bytes(data, "big") >> (8 * len(data) - bit - nbits)) & ((1 << nbits) - 1)
    return Made(
        _set_bits(data, bit, nbits, value),
        ".fba",
        [feature],
        [clause],
        reject={"error": reject[0], "path": reject[1]},
        detail=f"({_where(bit)}: {nbits} bit(s) {old:0{nbits}b} -> {value:0{nbits}b})",
    )


@negative
def fba_truncated_plane() -> Made:
    """A raw .fba cut inside its last plane's arithmetic-coded data: the segment runs past the end of the
    stream (14496-2 s6.2 fba_object_plane_data; EndOfStream, a truncated stream)."""
    data = _valid_fba()
    cut = _valid_fba_result().plane_bits[-1] // 8 + 3  # three bytes into the last plane
    return Made(
        data[:cut],
        ".fba",
        ["truncated stream"],
        ["14496-2 s6.2 (fba_object_plane_data)"],
        reject={"error": "EndOfStream", "path": "fba_object_plane_data"},
        detail=f"(the {len(data)}-byte stream cut to its first {cut} bytes)",
    )


@negative
def fba_marker_bit_zero() -> Made:
    """The marker_bit before fap_group[1] of plane 0 set to 0 (a marker_bit is always 1: 14496-2 s6.2)."""
    e = _fba_element(_valid_fba(), "marker_bit")
    return _fba_negative("marker bit", ("InputError", "marker_bit"), "14496-2 s6.2 (marker_bit)", e.bit, 1, 0)


@negative
def fba_reserved_object_mask() -> Made:
    """Plane 0's fba_object_mask set to 00: a plane with neither FAPs nor BAPs (reserved, 14496-2 s6.3)."""
    e = _fba_element(_valid_fba(), "fba_object_mask")
    return _fba_negative(
        "reserved value",
        ("InputError", "fba_object_mask"),
        "14496-2 s6.3 (fba_object_mask)",
        e.bit,
        2,
        0,
    )


@negative
def fba_frame_rate_zero() -> Made:
    """Plane 0's frame_rate set to 0 (with seconds 0 and frequency_offset 0): a rate of 0 fps, which no
    plane timing can use (14496-2 s6.3 decode_frame_rate)."""
    e = _fba_element(_valid_fba(), "frame_rate")
    return _fba_negative(
        "reserved value",
        ("InputError", "decode_frame_rate"),
        "14496-2 s6.3 (frame_rate)",
        e.bit,
        8,
        0,
    )


@negative
def fba_not_a_face_object() -> Made:
    """visual_object_type 0100 (FBA) changed to 0011 (mesh): the stream's object is not a face animation
    object, so an FBA decoder must not read on (14496-2 s6.3 visual_object_type)."""
    e = _fba_element(_valid_fba(), "visual_object_type")
    return _fba_negative(
        "unsupported object",
        ("UnsupportedError", "visual_object_type"),
        "14496-2 s6.3 (visual_object_type)",
        e.bit,
        4,
        0b0011,
    )


@negative
def fba_missing_stuffing() -> Made:
    """A stuffed '1' after 22 zeros of arithmetic-coded data set to 0 (the coder stuffs a 1 after every 22
    zeros, so that no start code can appear: fba.md s5, [VE] bit_in_psc_layer).  The stream is all 66 FAPs
    falling by 15 each frame, fap_quant 8: its P planes code long runs of the lowest symbol."""
    table = FapTable.from_frames(25, [{n: 300 - 15 * k for n in range(3, 69)} for k in range(15)])
    data = encode_stream(table, EncoderOptions(fap_quant=8)).data
    bits = "".join(f"{b:08b}" for b in data)
    runs = [m.start() for m in re.finditer("(?<=1)0{22}1", bits)]  # start codes have 23 zeros
    assert runs, "no stuffed bit in the stream"
    bit = runs[0] + 22
    return Made(
        _set_bits(data, bit, 1, 0),
        ".fba",
        ["missing stuffing"],
        ["fba.md s5 (bit stuffing)"],
        reject={"error": "InputError", "path": "fap_segment"},
        detail=f"({_where(bit)}: the stuffed 1 -> 0)",
    )


@negative
def mp4_box_past_parent() -> Made:
    """The MP4 of small_values.txt with the size of moov's first child, mvhd, set to the size of moov itself:
    the box runs past its parent (14496-12 s4.2)."""
    data = _valid_mp4()
    moov, mvhd = data.index(b"moov") - 4, data.index(b"mvhd") - 4
    size = int.from_bytes(data[moov : moov + 4], "big")
    old = int.from_bytes(data[mvhd : mvhd + 4], "big")
    return Made(
        data[:mvhd] + size.to_bytes(4, "big") + data[mvhd + 4 :],
        ".mp4",
        ["box past parent"],
        ["14496-12 s4.2 (box size)"],
        reject={"error": "InputError", "path": "mvhd"},
        detail=f"(bytes {mvhd}..{mvhd + 3}: size {old} -> {size})",
    )


@negative
def flexmux_packet_past_end() -> Made:
    """The FlexMux stream of small_values.txt cut in the middle of its last packets: a packet's length runs
    past the end of the stream, and no end message came (14496-1 s11.2)."""
    data = flexmux_bytes(_valid_encoded())
    cut = len(data) - 40
    return Made(
        data[:cut],
        ".m4fx",
        ["FlexMux cut"],
        ["14496-1 s11.2 (FlexMux packet)"],
        reject={"error": "InputError", "path": "packet"},
        detail=f"(the {len(data)}-byte stream cut to its first {cut} bytes)",
    )


@negative
def ttsi_length_of_text_past_unit() -> Made:
    """Length_of_Text of the first TTS_Sentence raised by 13: the text runs past its access unit (14496-3
    Table 6.2)."""
    bit, text = _ttsi_text()
    bit -= 12  # Length_of_Text is the 12 bits before TTS_Text
    return Made(
        _set_bits(_valid_mp4(), bit, 12, len(text) + 13),
        ".mp4",
        ["Length_of_Text"],
        ["14496-3 Table 6.2 (Length_of_Text)"],
        reject={"error": "InputError", "path": "Length_of_Text"},
        detail=f"({_where(bit)}: Length_of_Text {len(text)} -> {len(text) + 13})",
    )


@negative
def ttsi_text_not_utf8() -> Made:
    """The third byte of the first TTS_Text ('a' of "Small") set to 0xFF, which no UTF-8 text holds
    (ttsi.md s1.2; project: TTS_Text is UTF-8)."""
    bit, text = _ttsi_text()
    bit += 16
    return Made(
        _set_bits(_valid_mp4(), bit, 8, 0xFF),
        ".mp4",
        ["not UTF-8"],
        ["ttsi.md s1.2 (TTS_Text)"],
        reject={"error": "InputError", "path": "TTS_Text"},
        detail=f"({_where(bit)}: 0x{text[2]:02X} -> 0xFF)",
    )


def _bookmark_negative(old: bytes, new: bytes) -> Made:
    bit, text = _ttsi_text()
    changed = text.replace(old, new, 1)
    assert len(changed) == len(text) and changed != text
    at = bit + 8 * text.index(old)
    return Made(
        _set_bits(_valid_mp4(), bit, 8 * len(text), int.from_bytes(changed, "big")),
        ".mp4",
        ["bookmark markup"],
        ["paper s3 (bookmark syntax)", "ttsi.md s3.3"],
        reject={"error": "InputError", "path": "TTS_Text"},
        detail=f"(from {_where(at)}: {old.decode()!r} -> {new.decode()!r})",
    )


@negative
def ttsi_bookmark_no_such_fap() -> Made:
    """A bookmark in TTS_Text naming FAP 99: bookmarks take FAP numbers 2..68 (paper s3)."""
    return _bookmark_negative(b"<FAP 31 100 200>", b"<FAP 99 100 200>")


@negative
def ttsi_bookmark_unterminated() -> Made:
    """A bookmark in TTS_Text whose closing '>' is a space: an unterminated tag (paper s3)."""
    return _bookmark_negative(b"<FAP 31 100 200>", b"<FAP 31 100 200 ")


@negative
def timeline_wrong_sentence_id() -> Made:
    """The first timeline stream unit's TTS_Sentence_ID (its first 10 bits) set to 5: it times a sentence
    that does not come next (project: spec_notes.md "Timeline stream")."""
    data = _valid_mp4()
    bit = 8 * _unit_offset(data, _valid_encoded().timeline_units[0].payload)
    return Made(
        _set_bits(data, bit, 10, 5),
        ".mp4",
        ["timeline sentence id"],
        ["project: the timeline stream (Timeline_Sentence)"],
        reject={"error": "InputError", "path": "TTS_Sentence_ID"},
        detail=f"({_where(bit)}: TTS_Sentence_ID 0 -> 5)",
    )


@negative
def raw_ttsi_record_past_end() -> Made:
    """A raw .ttsi file whose first access unit record's payload_length is raised past the end of the file
    (project: codecs/ttsi/rawfile.py)."""
    encoded = _valid_encoded()
    assert encoded.ttsi is not None
    data = write_ttsi_file(encoded.ttsi)
    at = 7 + len(encoded.ttsi.config_bytes)  # magic, version, config_length, the config
    old = int.from_bytes(data[at : at + 4], "big")
    new = len(data)
    return Made(
        data[:at] + new.to_bytes(4, "big") + data[at + 4 :],
        ".ttsi",
        ["ttsi record past end"],
        ["project: the .ttsi framing"],
        reject={"error": "InputError", "path": "payload_length"},
        detail=f"(bytes {at}..{at + 3}: payload_length {old} -> {new})",
    )


# -- building, checking and writing -------------------------------------------------------------------------
def _fba_stream(data: bytes) -> bytes | None:
    if container_kind(data) is None:
        return data if data[:4] != b"TTSI" else None
    return demux(data, "vector").fba_stream


def _check(name: str, made: Made, table: FapTable | None) -> list[str]:
    """Tags checked against the stream: why each one is wrong (empty when all hold)."""
    wrong: list[str] = []
    tags = set(made.features)
    stream = _fba_stream(made.data)
    values: dict[str, set[int | str]] = {}
    if stream is not None:
        for e in inspect(stream).elements:
            values.setdefault(e.name, set()).add(e.value)
    syntax = {
        "time codes": ("is_time_code", 1),
        "skip frames": ("skip_frames", 1),
        "long skip run": ("number_of_frames_to_skip", 15),
        **{f"fap_mask_type {n}": ("fap_mask_type", n) for n in range(4)},
        **{f"fap_quant {n}": ("fap_quant", n) for n in (0, 1, 2, 5, 8, 31)},
    }
    for tag, (element, value) in syntax.items():
        if tag in tags and value not in values.get(element, set()):
            wrong.append(f"{tag}: no {element} = {value} in the FAP stream")
    if "no skip frames" in tags and 1 in values.get("skip_frames", set()):
        wrong.append("no skip frames: a plane skips frames")
    if "intra period 1" in tags and 0 in values.get("is_intra", set()):
        wrong.append("intra period 1: a P plane")
    if table is not None:
        sent = [set(table.values[table.mask[:, n - 1], field_slice(n).start].tolist()) for n in range(3, 69)]
        if "66 low-level FAPs" in tags and not all(len(v) > 1 for v in sent):
            wrong.append("66 low-level FAPs: a FAP does not move")
        fields = {"viseme_select1": (1, 0), "viseme_select2": (1, 1), "viseme_blend": (1, 2), "viseme_def": (1, 3)}
        fields |= {
            "expression_select1": (2, 0),
            "expression_intensity1": (2, 1),
            "expression_select2": (2, 2),
            "expression_intensity2": (2, 3),
            "init_face": (2, 4),
            "expression_def": (2, 5),
        }
        for tag, (n, k) in fields.items():
            column = table.values[table.mask[:, n - 1], field_slice(n).start + k]
            if tag in tags and len(set(column.tolist())) < 2:
                wrong.append(f"{tag}: takes one value only")
        if "lossless" in tags and (made.table is None or not compare_tables(made.table, table).identical):
            wrong.append("lossless: the decoded table is not the coded one")
    return [f"{name}: {w}" for w in wrong]


def _auto_features(made: Made, table: FapTable | None, carried: bool, known: dict[str, str]) -> list[str]:
    """The features a vector has without asking: its container, its frame rate, its timeline stream."""
    extra = [CONTAINER_FEATURES[made.suffix]]
    if carried and "0.1 prosody coding" not in made.features:
        extra.append("timeline stream")
    if table is not None:
        fps = table.fps if table.fps.denominator in (1, 1001) else f"{float(table.fps):g}"  # 12.5, 30000/1001
        if f"{fps} fps" in known:
            extra.append(f"{fps} fps")
    return [f for f in extra if f not in made.features]


def _vector(name: str, made: Made, result: dict[str, str | None], features: list[str], path: Path) -> Vector:
    doc = " ".join((made_doc(name) + " " + made.detail).split())
    return Vector(
        name,
        doc,
        f"../{path.parent.name}/{path.name}",
        md5_of(made.data),
        result,
        tuple(features),
        tuple(made.clauses),
        made.speech,
        made.needs_speech,
        made.reject,
    )


def made_doc(name: str) -> str:
    gen = {**VTTS, **FAP, **NEGATIVE}[name]
    return (gen.__doc__ or "").strip()


def _build(generators: dict[str, Generator], suite_name: str, description: str, known: dict[str, str]) -> Suite:
    vectors = []
    for name, gen in generators.items():
        made = gen()
        unknown = [f for f in made.features if f not in known]
        if unknown:
            sys.exit(f"gen_vectors: {name}: features not in {FEATURES.name}: {unknown}")
        path = (NEGATIVES if made.reject else RAW_TTSI if made.suffix == ".ttsi" else VECTORS) / f"{name}{made.suffix}"
        if made.reject is not None:
            path.write_bytes(made.data)
            vectors.append(_vector(name, made, {}, [*made.features, CONTAINER_FEATURES[made.suffix]], path))
            print(f"{name:32} {len(made.data):7} bytes  reject {made.reject}")
            continue
        decoded = decode_paths(made.data, name, speech=True)
        if decoded.comparison is not None and not decoded.comparison.identical:
            sys.exit(f"gen_vectors: {name}: the paths differ:\n{decoded.comparison.report()}")
        if decoded.fap_table is not None and decoded.vtts_tts_table is not None:
            own = compare_tables(decoded.fap_table, decoded.vtts_tts_table)
            if not own.identical:
                sys.exit(f"gen_vectors: {name}: the decoder's own TTS differs:\n{own.report()}")
        carried = decoded.vtts_md5 is not None and not made.needs_speech  # a carried timeline: no TTS needed
        if carried and decode_paths(made.data, name, speech=False).vtts_md5 != decoded.vtts_md5:
            sys.exit(f"gen_vectors: {name}: the VTTS path needs the speech engine")
        if decoded.notes and any("fitted" in n for n in decoded.notes):
            sys.exit(f"gen_vectors: {name}: {decoded.notes}")
        table = decoded.fap_table if decoded.fap_table is not None else decoded.vtts_table
        wrong = _check(name, made, table)
        if wrong:
            sys.exit("gen_vectors: " + "; ".join(wrong))
        path.write_bytes(made.data)
        features = [*made.features, *_auto_features(made, table, decoded.carried, known)]
        vectors.append(_vector(name, made, {p: decoded.md5(p) for p in PATHS}, features, path))
        print(f"{name:32} {len(made.data):7} bytes  fap {decoded.fap_md5}  vtts {decoded.vtts_md5}")
    suite = Suite(suite_name, description, tuple(vectors), SUITES / f"{suite_name}.json")
    save_suite(suite)
    return suite


def _selfcheck(suite: Suite) -> None:
    """A suite that must fail: a wrong expected MD5, and an input whose MD5 does not match."""
    from dataclasses import replace

    first, second = suite.vectors[0], suite.vectors[1]
    wrong = replace(first, name=f"{first.name}_wrong_result", result={**first.result, "fap": "0" * 32})
    changed = replace(second, name=f"{second.name}_changed_input", input_md5="f" * 32)
    path = CONF / "selfcheck" / "fail.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    save_suite(Suite("selfcheck-fail", "Must fail: proves the runner can fail.", (wrong, changed), path))


TABLE_START, TABLE_END = "<!-- vectors: written by tools/gen_vectors.py -->", "<!-- /vectors -->"


def vector_table(suites: list[Suite]) -> str:
    """The README's table of vectors: suite, vector, input, paths with a result (or the error), features."""
    rows = ["| suite | vector | input | result | features |", "|---|---|---|---|---|"]
    for suite in suites:
        for v in suite.vectors:
            if v.reject is not None:
                result = f"reject: {v.reject['error']} at {v.reject['path']}"
            else:
                result = ", ".join(p for p in PATHS if v.result.get(p))
            rows.append(
                f"| {suite.name} | `{v.name}` | {Path(v.input_file).suffix} | {result} | {', '.join(v.features)} |"
            )
    return "\n".join(rows)


def _write_readme_table(suites: list[Suite]) -> None:
    text = README.read_text(encoding="utf-8")
    head, rest = text.split(TABLE_START, 1)
    _, tail = rest.split(TABLE_END, 1)
    README.write_text(f"{head}{TABLE_START}\n{vector_table(suites)}\n{TABLE_END}{tail}", encoding="utf-8")


def main() -> int:
    for folder in (VECTORS, TABLES, SUITES, NEGATIVES, RAW_TTSI):
        folder.mkdir(parents=True, exist_ok=True)
    known = vocabulary()
    vtts_suite = _build(
        VTTS,
        "mpeg4fa-vtts",
        "Scripts encoded to MP4/FlexMux (one raw .ttsi) with TTSI + FAP streams: the VTTS "
        "path (TTSI + converter) must equal the FAP path bit for bit.",
        known,
    )
    fap_suite = _build(
        FAP, "mpeg4fa-fap", "FAP-only streams made from FAP tables: FBA syntax and coder features.", known
    )
    negative_suite = _build(
        NEGATIVE,
        "mpeg4fa-negative",
        "Damaged or illegal streams (valid ones with the bytes each vector names changed): a decoder must "
        "reject every one (conformance/README.md, 'Negative vectors').",
        known,
    )
    bugs = [o for o in run_suite(negative_suite) if o.result is not Result.PASS]
    for o in bugs:
        print(f"gen_vectors: {o.vector.name}: NOT REJECTED AS EXPECTED (a decoder bug?): {o.result.value}: {o.message}")
    _selfcheck(vtts_suite)
    _write_readme_table([vtts_suite, fap_suite, negative_suite])
    return 1 if bugs else 0


if __name__ == "__main__":
    sys.exit(main())
