"""Generate the conformance vectors and suites (conformance/vectors, conformance/suites).

Each generator below builds one vector from a documented input (a script in conformance/scripts/, or a
FAP table it writes to conformance/tables/) and says in its docstring what it exercises.  Every vector is
decoded by mpeg4fa's own strict decoder before it is written: both paths must decode, agree bit for bit
(VTTS vectors) and, for vectors with prosody, do so with the speech engine switched off.

Run ``python tools/gen_vectors.py`` to regenerate everything (the outputs are deterministic: the same
espeak-ng gives the same bytes).  Expected MD5s are taken here once; afterwards they change only through
``tools/update_results.py``.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from mpeg4fa.codecs.fba import EncoderOptions, encode_stream
from mpeg4fa.codecs.ttsi import TtsiOptions
from mpeg4fa.conformance import Suite, Vector, decode_paths, md5_of, save_suite
from mpeg4fa.converter import ConverterOptions, Transition
from mpeg4fa.script import read_script
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.table.fapfile import write_fap_text
from mpeg4fa.vtts.encoder import VttsOptions, encode_script, encode_table, flexmux_bytes, mp4_bytes

CONF = ROOT / "conformance"
SCRIPTS, VECTORS, TABLES, SUITES = CONF / "scripts", CONF / "vectors", CONF / "tables", CONF / "suites"


@dataclass
class Made:
    data: bytes
    suffix: str
    features: list[str]
    clauses: list[str]
    speech: dict[str, str] | None = None
    needs_speech: bool = False
    extra: dict[str, str] = field(default_factory=dict)


Generator = Callable[[], Made]
VTTS: dict[str, Generator] = {}
FAP: dict[str, Generator] = {}


def vtts(fn: Generator) -> Generator:
    VTTS[fn.__name__] = fn
    return fn


def fap(fn: Generator) -> Generator:
    FAP[fn.__name__] = fn
    return fn


def _script(name: str, options: VttsOptions | None = None, container: str = "mp4") -> tuple[bytes, dict[str, str]]:
    encoded = encode_script(read_script(str(SCRIPTS / name)), options or VttsOptions())
    assert encoded.timeline is not None
    engine = encoded.timeline.engine
    speech = {"engine": engine["name"], "version": engine["version"], "voice": engine["voice"]}
    return (mp4_bytes(encoded) if container == "mp4" else flexmux_bytes(encoded)), speech


def _options(**kw: object) -> VttsOptions:
    conv = {k: kw.pop(k) for k in ("fps", "transition", "lam") if k in kw}
    fba = {
        k: kw.pop(k)
        for k in list(kw)
        if k in ("fap_quant", "intra_period", "skip_frames", "time_codes", "partial_mask_type")
    }
    ttsi = {k: kw.pop(k) for k in list(kw) if k in ("prosody", "lip_shapes")}
    return VttsOptions(converter=ConverterOptions(**conv), fba=EncoderOptions(**fba), ttsi=TtsiOptions(**ttsi), **kw)  # type: ignore[arg-type]


# -- VTTS vectors (TTSI + FAP stream) -----------------------------------------------------------------------
@vtts
def transitions_hermite() -> Made:
    """Three joy bookmarks, the second interrupting the first (gradient continuity by eq. 5, rescaled to
    the new T), a step (T = 0) reset of the eyebrows; Hermite (eq. 4), prosody on."""
    data, speech = _script("transitions.txt")
    return Made(
        data,
        ".mp4",
        ["hermite", "interrupted transition", "T=0 step", "reset", "prosody"],
        ["paper s4 eq. 4", "paper s4 eq. 5", "14496-3 TTS_Sentence prosody (UNVERIFIED layout)"],
        speech,
    )


@vtts
def transitions_linear() -> Made:
    """The same bookmarks with the linear transition (eq. 1)."""
    data, speech = _script("transitions.txt", _options(transition=Transition.LINEAR))
    return Made(data, ".mp4", ["linear", "interrupted transition"], ["paper s4 eq. 1"], speech)


@vtts
def transitions_exponential() -> Made:
    """The exponential transition (eq. 2, normalised to reach a), exact decimal arithmetic."""
    data, speech = _script("transitions.txt", _options(transition=Transition.EXPONENTIAL))
    return Made(data, ".mp4", ["exponential"], ["paper s4 eq. 2 (normalised)"], speech)


@vtts
def transitions_logistic() -> Made:
    """The logistic transition (eq. 3 with the sign fixed, normalised), lambda 8."""
    data, speech = _script("transitions.txt", _options(transition=Transition.LOGISTIC, lam=Fraction(8)))
    return Made(data, ".mp4", ["logistic", "lambda"], ["paper s4 eq. 3 (sign fixed, normalised)"], speech)


@vtts
def overlapping_expressions() -> Made:
    """Joy and surprise overlapping (FAP 2's two strongest expressions), anger joining, resets of all;
    head pitch and yaw low-level FAPs."""
    data, speech = _script("overlap.txt")
    return Made(
        data,
        ".mp4",
        ["two expressions", "reset", "low-level FAPs", "head rotation"],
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
        ["viseme blend", "bilabial closure", "coarticulation", "non-ASCII punctuation"],
        ["paper Table 1", "fba.md s4 (viseme_blend)"],
        speech,
    )


@vtts
def lossless_fap_quant0() -> Made:
    """fap_quant = 0 (lossless FAP coding) on a script whose values all fit the coded ranges."""
    data, speech = _script("small_values.txt", _options(fap_quant=0))
    return Made(data, ".mp4", ["fap_quant 0"], ["fba.md s5 (qstep 0: lossless)"], speech)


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
        ["30000/1001 fps", "time codes", "intra period"],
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
def no_prosody() -> Made:
    """TTSI without prosody: the decoder must speak the text with the same TTS (engine, version, voice)."""
    data, speech = _script("transitions.txt", _options(prosody=False))
    return Made(
        data,
        ".mp4",
        ["prosody off", "needs the same TTS"],
        ["14496-3 TTS_Sequence Prosody_Enable"],
        speech,
        needs_speech=True,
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
def lip_shapes_flexmux() -> Made:
    """TTSI lip shapes on, carried in a FlexMux stream (SL packets) instead of MP4."""
    data, speech = _script("bilabials.txt", _options(lip_shapes=True), container="flexmux")
    return Made(
        data, ".m4fx", ["lip shapes", "FlexMux"], ["14496-3 Lip_Shape (UNVERIFIED layout)", "14496-1 FlexMux"], speech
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


def _fap_vector(name: str, table: FapTable, options: EncoderOptions, container: str) -> bytes:
    (TABLES / f"{name}.fap").write_text(write_fap_text(table, name), encoding="ascii")
    if container == "fba":
        return encode_stream(table, options).data
    return mp4_bytes(encode_table(table, options))


@fap
def fap_masks_skips() -> Made:
    """A raw .fba of _masks_table: fap_mask_type 0, 1 and 3 per group, a mask change (I plane), skip frames,
    intra period 30, fap_quant 2, plane start codes on I planes."""
    data = _fap_vector("fap_masks_skips", _masks_table(), EncoderOptions(fap_quant=2, intra_period=30), "fba")
    return Made(
        data,
        ".fba",
        ["FAP-only", "fap_mask_type 0/1/3", "mask change", "skip frames", "intra period", "fap_quant 2"],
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
        ["FAP-only", "fap_quant 0", "no headers", "no plane start codes"],
        ["fba.md s1 (Visage framing)", "fba.md s5"],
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
        ["FAP-only", "MP4", "30000/1001 fps", "time codes", "fap_mask_type 2"],
        ["fba.md s6", "14496-14 FBA track"],
    )


def _build(generators: dict[str, Generator], suite_name: str, description: str) -> Suite:
    vectors = []
    for name, gen in generators.items():
        made = gen()
        decoded = decode_paths(made.data, name, speech=made.needs_speech)
        if decoded.comparison is not None and not decoded.comparison.identical:
            sys.exit(f"gen_vectors: {name}: the paths differ:\n{decoded.comparison.report()}")
        if decoded.notes and any("fitted" in n for n in decoded.notes):
            sys.exit(f"gen_vectors: {name}: {decoded.notes}")
        path = VECTORS / f"{name}{made.suffix}"
        path.write_bytes(made.data)
        doc = (gen.__doc__ or "").strip().replace("\n", " ")
        vectors.append(
            Vector(
                name,
                " ".join(doc.split()),
                f"../vectors/{path.name}",
                md5_of(made.data),
                {"fap": decoded.fap_md5, "vtts": decoded.vtts_md5},
                tuple(made.features),
                tuple(made.clauses),
                made.speech,
                made.needs_speech,
            )
        )
        print(f"{name:28} {len(made.data):7} bytes  fap {decoded.fap_md5}  vtts {decoded.vtts_md5}")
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


def main() -> int:
    for folder in (VECTORS, TABLES, SUITES):
        folder.mkdir(parents=True, exist_ok=True)
    vtts_suite = _build(
        VTTS,
        "mpeg4fa-vtts",
        "Scripts encoded to MP4/FlexMux with TTSI + FAP streams: the VTTS "
        "path (TTSI + converter) must equal the FAP path bit for bit.",
    )
    _build(FAP, "mpeg4fa-fap", "FAP-only streams made from FAP tables: FBA syntax and coder features.")
    _selfcheck(vtts_suite)
    return 0


if __name__ == "__main__":
    sys.exit(main())
