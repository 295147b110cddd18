"""The FAP-only vectors: FAP tables coded as raw streams or carried alone (see tools/gen_vectors.py)."""

from __future__ import annotations

from fractions import Fraction

from mpeg4fa.codecs.fba import EncoderOptions, encode_stream
from mpeg4fa.codecs.fba.constants import QP
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.table.fapfile import write_fap_text
from mpeg4fa.vtts.encoder import encode_table, flexmux_bytes, mp4_bytes

from . import common
from .common import (
    TABLES,
    Made,
    fap,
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
    # common.TABLES, looked up at each call: a test points it at a temporary folder
    (common.TABLES / f"{name}.fap").write_text(write_fap_text(table, name), encoding="ascii")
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
