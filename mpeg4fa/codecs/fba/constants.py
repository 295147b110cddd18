"""Constants of the FBA (face animation) elementary stream, ISO/IEC 14496-2 face object.

Every value is cited to shared/reference/fba.md (section and source key); the standard's own text was not
available, so all of them are UNVERIFIED against ISO/IEC 14496-2 (spec_notes.md, "FAP elementary stream (FBA)").
"""

from __future__ import annotations

from ...face.tables import FAP_GROUP_SIZES, FAPS, HIGH_LEVEL_FIELDS, NUM_FAPS

__all__ = [
    "BAP_PARAMSET_MASK",
    "DCT_CODING",
    "DEFAULT_PROFILE",
    "DEFAULT_RANGE_CODES",
    "FACE_ANIMATION_PROFILES",
    "FAP_PARAMSET_MASK",
    "FBA_OBJECT_PLANE_START_CODE",
    "FBA_OBJECT_START_CODE",
    "GROUP_BOUNDS",
    "HIGH_LEVEL_DEF_FIELDS",
    "HIGH_LEVEL_SYMBOL_FIELDS",
    "LOOKAHEAD_BITS",
    "LOW_LEVEL_FAPS",
    "MARKER_BEFORE",
    "MAX_FREQUENCY",
    "MAX_RANGE_CODE",
    "NUM_GROUPS",
    "PREDICTIVE_CODING",
    "Q1",
    "Q2",
    "Q3",
    "QP",
    "RANGE_DELTA",
    "START_CODE_PREFIX",
    "TOP",
    "USER_DATA_START_CODE",
    "VISUAL_OBJECT_SEQUENCE_END_CODE",
    "VISUAL_OBJECT_SEQUENCE_START_CODE",
    "VISUAL_OBJECT_START_CODE",
    "VISUAL_OBJECT_TYPE_FBA",
    "ZERO_RUN_LIMIT",
]

# -- start codes (fba.md s1) ------------------------------------------------------------------------
VISUAL_OBJECT_SEQUENCE_START_CODE = 0x000001B0  # [WS]
VISUAL_OBJECT_SEQUENCE_END_CODE = 0x000001B1  # [WS], [VE] encode() writes it after the last plane
USER_DATA_START_CODE = 0x000001B2  # [WS]
VISUAL_OBJECT_START_CODE = 0x000001B5  # [WS]
FBA_OBJECT_START_CODE = 0x000001BA  # [WS], [VC] 442
FBA_OBJECT_PLANE_START_CODE = 0x000001BB  # [WS], [VC]
START_CODE_PREFIX = 0x000001  # 24 bits

VISUAL_OBJECT_TYPE_FBA = 0b0100  # [WS] "FBA ID"
FACE_ANIMATION_PROFILES = {
    0x61: "Simple Face Animation L1",
    0x62: "Simple Face Animation L2",
    0x63: "Simple FBA L1",
    0x64: "Simple FBA L2",
}  # [WS]
DEFAULT_PROFILE = 0x61

# -- plane header (fba.md s6) -----------------------------------------------------------------------
FAP_PARAMSET_MASK = 1  # fba_object_mask bit 0 [VD]
BAP_PARAMSET_MASK = 2  # fba_object_mask bit 1 [VD]
PREDICTIVE_CODING = 0  # coding_type [VD]
DCT_CODING = 1

# -- quantisation ranges (fba.md s5) -----------------------------------------------------------------
RANGE_DELTA = 60  # [VD] RANGE_DELTA: range codes are in units of 60
MAX_RANGE_CODE = 31  # 5-bit range code

NUM_GROUPS = len(FAP_GROUP_SIZES)  # 10


def _bounds() -> tuple[int, ...]:
    out = [0]
    for size in FAP_GROUP_SIZES:
        out.append(out[-1] + size)
    return tuple(out)


GROUP_BOUNDS: tuple[int, ...] = _bounds()
"""0-based FAP indices where each group starts, plus 68: (0, 2, 18, 30, ..., 64, 68) [VD] mask_index."""

LOW_LEVEL_FAPS: tuple[int, ...] = tuple(range(3, NUM_FAPS + 1))


def _marker_before() -> frozenset[int]:
    # decode_new_minmax [VD]: a marker bit before the first FAP of each group and every 4th FAP after it.
    out = set()
    for g in range(1, NUM_GROUPS):
        for index in range(GROUP_BOUNDS[g], GROUP_BOUNDS[g + 1]):
            if (index - GROUP_BOUNDS[g]) % 4 == 0:
                out.add(index + 1)
    return frozenset(out)


MARKER_BEFORE: frozenset[int] = _marker_before()
"""FAP numbers (3..68) that are preceded by a marker bit in each of the four range lists."""

QP: tuple[int, ...] = tuple(f.quant_step for f in FAPS)
"""QP[n - 1]: the per-FAP quantisation step (fba.md s3 [VE] fba_cooondef_QP = IQP)."""


def _range_code(limit: int) -> int:
    return -(-abs(limit) // RANGE_DELTA)  # rounded up to a multiple of 60, as [VD] init() does


DEFAULT_RANGE_CODES: dict[int, tuple[int, int, int, int]] = {
    f.number: (
        _range_code(f.i_max or 0),
        _range_code(f.i_min or 0),
        _range_code(f.p_max or 0),
        _range_code(f.p_min or 0),
    )
    for f in FAPS[2:]
}
"""Per FAP 3..68: the default (i_max, i_min, p_max, p_min) range codes (units of 60) a decoder assumes
before any new min/max was sent (fba.md s5 [VD] init(): the s3 table rounded up to multiples of 60)."""

# -- arithmetic coder (fba.md s7 [VC]) ----------------------------------------------------------------
TOP = 65535
Q1 = 16384
Q2 = 32768
Q3 = 49152
MAX_FREQUENCY = 16383
ZERO_RUN_LIMIT = 22  # a '1' is stuffed after this many consecutive 0 bits [VE] bit_in_psc_layer
LOOKAHEAD_BITS = 14  # decoder reads 16 ahead, the flush writes 2 [VB] adjust_bits

# -- high-level FAPs (fba.md s4) ----------------------------------------------------------------------
HIGH_LEVEL_SYMBOL_FIELDS: tuple[int, ...] = tuple(i for i, f in enumerate(HIGH_LEVEL_FIELDS) if f.symbol is not None)
"""Table columns (0..9) of the 7 arithmetic-coded high-level fields, in symbol order k = 0..6."""
HIGH_LEVEL_DEF_FIELDS: tuple[int, ...] = tuple(i for i, f in enumerate(HIGH_LEVEL_FIELDS) if f.symbol is None)
"""Table columns of the 1-bit fields: viseme_def (3), init_face (8), expression_def (9)."""
