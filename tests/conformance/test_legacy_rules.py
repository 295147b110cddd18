"""A stream written by mpeg4fa 0.1.0 decodes bit-exactly after issue 17's converter rules.

``data/legacy_0.1.0_overlap.mp4`` is ``conformance/scripts/overlap.txt`` (three expressions overlapping, an
interrupted FAP 31 transition whose inherited slope overshoots) encoded by the 0.1.0 code: its ``m4fa`` user
data has no ``overshoot`` or ``expression_slots`` key, so the VTTS path must convert with the old rules
(``allow``, ``rank``) to equal the FAP stream the 0.1.0 encoder coded.  The MD5 is the 0.1.0 decoder's.
"""

from __future__ import annotations

from pathlib import Path

from mpeg4fa.conformance import decode_paths, load_suite
from mpeg4fa.vtts.decoder import demux

ROOT = Path(__file__).resolve().parents[2]
LEGACY = Path(__file__).resolve().parent / "data" / "legacy_0.1.0_overlap.mp4"
LEGACY_MD5 = "64365a9f89ab7156ae85a0f2b2fd56e4"  # both paths, decoded by mpeg4fa 0.1.0


def test_a_0_1_0_stream_decodes_with_the_old_rules_bit_exactly() -> None:
    data = LEGACY.read_bytes()
    params = demux(data, str(LEGACY)).params
    assert params is not None
    assert (params.converter.overshoot, params.converter.expression_slots) == ("allow", "rank")
    assert b"overshoot" not in data and b"expression_slots" not in data
    decoded = decode_paths(data, str(LEGACY), speech=False)
    assert decoded.comparison is not None and decoded.comparison.identical
    assert decoded.fap_md5 == decoded.vtts_md5 == LEGACY_MD5


def test_the_new_rules_change_this_script() -> None:
    # the same script encoded today (the overlapping_expressions vector): the new rules give other frames
    suite = load_suite(ROOT / "conformance" / "suites" / "mpeg4fa-vtts.json")
    vector = next(v for v in suite.vectors if v.name == "overlapping_expressions")
    assert vector.result["vtts"] != LEGACY_MD5


def test_the_old_rules_hold_when_the_stream_sets_the_frame_grid() -> None:
    """User data whose frame rate differs from the FAP stream's: the VTTS path converts on the stream's grid
    and keeps every other option, the old rules included (a field-by-field copy of the options dropped them)."""
    data = LEGACY.read_bytes()
    other = data.replace(b'"fps":"25"', b'"fps":"30"', 1)
    assert other != data and len(other) == len(data)
    from mpeg4fa.vtts.decoder import vtts_path

    demuxed = demux(other, "other.mp4")
    assert demuxed.params is not None and demuxed.params.converter.fps == 30
    result = vtts_path(demuxed, speech=False)
    assert decode_paths(data, str(LEGACY), speech=False).vtts_table == result.table
