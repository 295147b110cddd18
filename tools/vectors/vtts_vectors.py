"""The VTTS vectors: scripts encoded with TTSI, timeline and FAP streams (see tools/gen_vectors.py)."""

from __future__ import annotations

from fractions import Fraction

from mpeg4fa.codecs.ttsi.encoder import speech_rate_code
from mpeg4fa.codecs.ttsi.rawfile import write_ttsi_file
from mpeg4fa.converter import Transition
from mpeg4fa.vtts.encoder import mp4_bytes

from .common import (
    CONF,
    Made,
    _encoded,
    _options,
    _script,
    _speech,
    vtts,
)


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
