"""The tolerant .fap reader on one hand-written sample per variant (tests/data/fap), against tables and
notes written out by hand."""

from __future__ import annotations

from collections.abc import Mapping
from fractions import Fraction
from pathlib import Path

import pytest

from mpeg4fa.errors import InputError
from mpeg4fa.table.fap_table import FapTable, FapValue
from mpeg4fa.table.fapfile import read_fap_text
from mpeg4fa.table.io import read_table, read_table_bytes

DATA = Path(__file__).resolve().parent.parent / "data" / "fap"

VIS1 = (
    "FAP 1 given as a single value in {}: taken as viseme_select1, with viseme_select2=0, viseme_blend=63, viseme_def=0"
)
EXP1 = (
    "FAP 2 given as a single value in {}: taken as expression_select1, with expression_intensity1=63 "
    "and the other fields 0"
)
MS = "frame numbers are millisecond timestamps: frame = round(ms * fps / 1000)"

Frames = list[Mapping[int, FapValue]]
TWO_OPEN_JAW: Frames = [{3: 10}, {3: 20}]

# file -> (fps, frames, notes, name)
CASES: dict[str, tuple[Fraction | int, Frames, tuple[str, ...], str | None]] = {
    "canonical.fap": (
        25,
        [{1: (3, 0, 63, 0), 3: 120}, {}, {2: (1, 63, 0, 0, 0, 0), 19: 40, 68: -5}],
        (),
        "canonical",
    ),
    "comments.fap": (25, [{3: 100, 4: -20}, {3: 110, 4: -25}], (), "comments"),
    "version20.fap": (
        5,
        [{48: -7716, 49: 300}, {48: -7700, 49: 310}],
        ("version 2.0: values taken unscaled",),
        "jag",
    ),
    "version22.fap": (30, [{31: 5, 32: 6}, {31: 7, 32: 8}], (), "visage"),
    "name_spaces.fap": (10, TWO_OPEN_JAW, (), "my happy face"),
    "no_header.fap": (25, TWO_OPEN_JAW, ("no header: frame rate 25 assumed",), None),
    "version_only.fap": (25, TWO_OPEN_JAW, ("header is only a version number: frame rate 25 assumed",), None),
    "fps_only.fap": (30, TWO_OPEN_JAW, ("header is a single number: taken as the frame rate 30",), None),
    "fps_decimal.fap": (
        Fraction(30000, 1001),
        TWO_OPEN_JAW,
        ("frame rate 29.97 taken as 30000/1001",),
        "ntsc",
    ),
    # The comment's exact rate wins; no note because 29.97 is that rate to 3 decimals.
    "fps_comment.fap": (Fraction(2997, 100), TWO_OPEN_JAW, (), "exact"),
    "greta69.fap": (
        25,
        [{1: (5, 0, 63, 0), 3: 100}, {3: 110, 19: 30, 20: 31}],
        ("69 mask flags per frame (Greta): the 69th flag is ignored", VIS1.format("1 frame")),
        "greta",
    ),
    "tabs.fap": (
        5,
        [{48: -7716, 49: 300}, {48: -7700, 49: 310}],
        ("version 2.0: values taken unscaled",),
        "jag",
    ),
    "crlf.fap": (25, TWO_OPEN_JAW, (), "crlf"),
    "no_final_newline.fap": (25, TWO_OPEN_JAW, (), "nonl"),
    "bom.fap": (25, [{3: 10}], (), "bom"),
    "one_based.fap": (25, [{3: 10}, {3: 20}, {3: 30}], ("frame numbers are 1-based",), "onebased"),
    "milliseconds.fap": (25, [{3: 0}, {3: 10}, {3: 20}, {3: 30}, {3: 40}], (MS,), "ms"),
    "milliseconds_ntsc.fap": (
        Fraction(30000, 1001),
        [{3: 0}, {3: 10}, {3: 20}, {3: 30}],
        ("frame rate 29.97 taken as 30000/1001", MS),
        "ms",
    ),
    "changing_masks.fap": (25, [{3: 10}, {3: 20, 4: -4, 60: 7}, {2: (3, 40, 0, 0, 0, 1)}], (), "masks"),
    "single_values.fap": (
        10,
        [
            {1: (7, 0, 63, 0), 2: (4, 63, 0, 0, 0, 0), 3: 15},
            {1: (9, 0, 63, 0)},
            {1: (2, 0, 30, 1), 2: (5, 63, 0, 0, 0, 0)},  # 4 + 1 values: FAP 1 full, FAP 2 single
        ],
        (VIS1.format("2 frames"), EXP1.format("2 frames")),
        "vreng",
    ),
    "floats.fap": (
        25,
        [{1: (3, 0, 63, 0), 3: 120, 4: -21}, {3: 13, 4: 0}],
        ("3 non-integral values rounded half away from zero (first: -20.5 at line 3)",),
        "Xface::FapFile",
    ),
    "gaps.fap": (
        25,
        [{3: 10}, {3: 20, 4: 5}, {3: 20, 4: 5}, {3: 20, 4: 5}, {3: 40}, {3: 50}],
        (
            "frame numbers jump: 2 missing frames filled by holding the previous frame",
            "header says 4 frames, file has 6",
        ),
        "gaps",
    ),
    "header_count.fap": (25, TWO_OPEN_JAW, ("header says 10 frames, file has 2",), "count"),
    "visage_reconstructed.fap": (
        25,
        TWO_OPEN_JAW,
        ("header says 10000 frames, file has 2",),
        "reconstructed",
    ),
}


def test_every_sample_is_covered() -> None:
    assert sorted(p.name for p in DATA.glob("*.fap")) == sorted(CASES)


@pytest.mark.parametrize("filename", sorted(CASES))
def test_variant(filename: str) -> None:
    fps, frames, notes, name = CASES[filename]
    loaded = read_table(DATA / filename)
    assert loaded.table == FapTable.from_frames(fps, frames)
    assert loaded.notes == notes
    assert loaded.name == name


def test_sample_bytes_are_what_the_variant_claims() -> None:
    # The variants live in the bytes: make sure the sample files really have them.
    raw = {p.name: p.read_bytes() for p in DATA.glob("*.fap")}
    assert raw["crlf.fap"].count(b"\r\n") == 5 and b"\n" not in raw["crlf.fap"].replace(b"\r\n", b"")
    assert not raw["no_final_newline.fap"].endswith(b"\n")
    assert raw["bom.fap"].startswith(b"\xef\xbb\xbf")
    assert b"\t" in raw["tabs.fap"]
    assert len(raw["greta69.fap"].split(b"\n")[1].split()) == 69


def test_default_fps_used_without_header() -> None:
    loaded = read_table(DATA / "no_header.fap", default_fps="30000/1001")
    assert loaded.table.fps == Fraction(30000, 1001)
    assert loaded.notes == ("no header: frame rate 30000/1001 assumed",)


def test_fps_comment_without_header() -> None:
    text = (DATA / "no_header.fap").read_text()
    loaded = read_fap_text("# fps=24000/1001\n" + text)
    assert loaded.table.fps == Fraction(24000, 1001)
    assert loaded.notes == ("no header: frame rate 24000/1001 from the '# fps=' comment",)


def test_fps_comment_disagreeing_with_header() -> None:
    text = (DATA / "fps_decimal.fap").read_text().replace("29.97", "30", 1)
    loaded = read_fap_text("# fps=30000/1001\n" + text)
    assert loaded.table.fps == 30
    assert loaded.notes == ("'# fps=30000/1001' comment disagrees with the header frame rate 30: header used",)


def test_fps_comment_wins_with_note() -> None:
    text = (DATA / "fps_decimal.fap").read_text().replace("29.97", "29.965", 1)
    loaded = read_fap_text(text.replace("\n", "\n# fps=2997/100\n", 1))
    assert loaded.table.fps == Fraction(2997, 100)
    assert loaded.notes == ("frame rate 2997/100 from the '# fps=' comment (header says 29.965)",)


def test_leading_gap_frames_have_no_faps() -> None:
    text = (DATA / "header_count.fap").read_text().replace("\n0 10\n", "\n3 10\n").replace("\n1 20\n", "\n4 20\n")
    loaded = read_fap_text(text)
    assert loaded.table == FapTable.from_frames(25, [{}, {}, {}, {3: 10}, {3: 20}])
    assert loaded.notes == (
        "the first frame number is frame 3: frames 0..2 have no FAPs",
        "header says 10 frames, file has 5",
    )


def test_forced_frame_number_modes() -> None:
    ms = (DATA / "milliseconds.fap").read_bytes()
    # Read as plain indices, 0 40 80 ... are frames with long holds in between.
    loaded = read_table_bytes(ms, "fap", frame_numbers="index0")
    assert loaded.table.num_frames == 161
    assert loaded.table.frame(39) == loaded.table.frame(0) and loaded.table.frame(40)[3] == 10
    one = read_table_bytes((DATA / "one_based.fap").read_bytes(), "fap", frame_numbers="index1")
    assert one.table == FapTable.from_frames(25, [{3: 10}, {3: 20}, {3: 30}]) and one.notes == ()


def test_ms_timestamps_may_be_decimals() -> None:
    text = (DATA / "milliseconds_ntsc.fap").read_text().replace("\n33 10\n", "\n33.367 10\n")
    loaded = read_fap_text(text)
    assert loaded.table == FapTable.from_frames(Fraction(30000, 1001), [{3: 0}, {3: 10}, {3: 20}, {3: 30}])


def test_sparse_zero_based_numbers_are_not_ms() -> None:
    # Steps of 1: never milliseconds, whatever the frame rate.
    text = "2.1 x 1000 3\n" + "\n".join(f"{' '.join(['0'] * 68)}\n{k}" for k in range(3)) + "\n"
    assert read_fap_text(text).notes == ()


def _semaine(header: str, times: list[int]) -> str:
    """A file as SEMAINE's "dummy" components ship them: a one-number header (the start time in ms), then
    per frame the mask and a value line whose first number is the frame's time in ms."""
    mask = " ".join("1" if n == 3 else "0" for n in range(1, 69))
    return header + "\n" + "".join(f"{mask}\n{t} {10 + k}\n" for k, t in enumerate(times))


@pytest.mark.parametrize(
    "header,times",
    [
        ("65080", [65080, 65120, 65160, 65200]),  # was refused: "frame rate 65080"
        ("960", [960, 1000, 1040, 1080]),  # was 960 fps with empty frames between
        ("65080", [65080, 65120, 65200]),  # a frame missing: held, on the grid
    ],
)
def test_semaine_dialect_is_read_at_25_fps_from_its_first_frame(header: str, times: list[int]) -> None:
    loaded = read_fap_text(_semaine(header, times), "example2.fap")
    frames = [(t - times[0]) // 40 for t in times]
    assert loaded.table.fps == 25 and loaded.table.num_frames == frames[-1] + 1
    values = loaded.table.fap_values(3)
    assert [int(values[f]) for f in frames] == [10 + k for k in range(len(times))]
    (semaine,) = [n for n in loaded.notes if n.startswith("SEMAINE's dialect")]
    assert f"({header})" in semaine and not any("taken as the frame rate" in n for n in loaded.notes)


def test_a_single_number_header_stays_a_rate_off_the_semaine_grid() -> None:
    assert read_fap_text(_semaine("25", [0, 1, 2])).table.num_frames == 3
    with pytest.raises(InputError, match="SEMAINE's start time in ms only with frame numbers on a 40 ms grid"):
        read_fap_text(_semaine("65080", [0, 1, 2]))
