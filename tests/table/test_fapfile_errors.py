"""Errors of the .fap reader: exact line:column, message and excerpt."""

from __future__ import annotations

import tracemalloc

import pytest

from mpeg4fa.errors import InputError, UsageError
from mpeg4fa.table.fap_table import FRAME_BUDGET_BASE, MAX_FRAMES, UNCLAMPED_NOTE
from mpeg4fa.table.fapfile import read_fap_text
from mpeg4fa.table.io import read_table_bytes


def flags(*faps: int, n: int = 68) -> str:
    return " ".join("1" if i in faps else "0" for i in range(1, n + 1))


def fap(*lines: str) -> str:
    return "\n".join(lines) + "\n"


def error_of(text: str, **kwargs: str | int) -> InputError:
    with pytest.raises(InputError) as info:
        read_fap_text(text, "t.fap", **kwargs)
    return info.value


def where(e: InputError) -> tuple[int | None, int | None, str]:
    return e.line, e.column, e.message


def test_bad_flag() -> None:
    bad = flags(3).split(" ")
    bad[9] = "2"  # the 10th flag starts at column 19
    e = error_of(fap("2.1 x 25 2", flags(3), "0 10", " ".join(bad), "1 20"))
    assert where(e) == (4, 19, "expected a mask flag 0 or 1, found '2'")
    assert e.source == "t.fap" and e.excerpt == " ".join(bad)
    assert str(e).startswith("t.fap:4:19: expected a mask flag 0 or 1, found '2'\n")


def test_wrong_flag_count() -> None:
    e = error_of(fap("2.1 x 25 1", "0 0 1 0 0 0 0 0 0 0 0 0", "0 10"))
    assert where(e) == (2, 1, "expected 68 or 69 mask flags (0/1), found 12 tokens")
    assert e.hint is not None


def test_too_many_flags_points_at_the_first_extra() -> None:
    e = error_of(fap("2.1 x 25 1", flags(3, n=70), "0 10"))
    assert where(e) == (2, 139, "expected 68 or 69 mask flags (0/1), found 70 tokens")


def test_values_line_where_a_mask_is_expected() -> None:
    e = error_of(fap("2.1 x 25 2", flags(3), "0 10", "1 20"))
    assert where(e) == (4, 1, "expected 68 or 69 mask flags (0/1), found 2 tokens")


def test_69th_flag_set() -> None:
    e = error_of(fap("2.1 x 25 1", flags(3, 69, n=69), "0 10"))
    assert where(e) == (2, 137, "expected the 69th mask flag to be 0 (there is no FAP 69), found 1")


def test_headerless_bad_mask_is_reported_as_a_mask() -> None:
    e = error_of(fap("0 0 1 0 0 0 0", "0 10"))
    assert where(e) == (1, 1, "expected 68 or 69 mask flags (0/1), found 7 tokens")


def test_frame_numbers_backwards() -> None:
    e = error_of(fap("2.1 x 25 3", flags(3), "0 10", flags(3), "2 20", flags(3), "1 30"))
    assert where(e) == (
        7,
        1,
        "expected frame numbers to increase, found 1 after 2 (the frame number goes backwards)",
    )


def test_frame_numbers_repeat() -> None:
    e = error_of(fap("2.1 x 25 2", flags(3), "0 10", "# c", flags(3), "  0 20"))
    assert where(e) == (
        6,
        3,
        "expected frame numbers to increase, found 0 after 0 (the frame number repeats)",
    )


def test_bad_viseme_select() -> None:
    e = error_of(fap("2.1 x 25 1", flags(1), "0 15 0 63 0"))
    assert where(e) == (3, 3, "expected a legal value: viseme_select1 must be in 0..14, found 15")


def test_bad_viseme_blend_and_single_value_form() -> None:
    e = error_of(fap("2.1 x 25 1", flags(1), "0 3 0 -1 0"))
    assert where(e) == (3, 7, "expected a legal value: viseme_blend must be in 0..63, found -1")
    # 64, as a decoder that does not clamp dequantises a 63 at fap_quant 2, is read with a note (issue 18)
    loaded = read_fap_text(fap("2.1 x 25 1", flags(1), "0 3 0 64 0"))
    assert loaded.table.values[0, 2] == 64 and UNCLAMPED_NOTE in loaded.notes
    e = error_of(fap("2.1 x 25 1", flags(2, 3), "0\t7 10"))
    assert where(e) == (3, 3, "expected a legal value: expression_select1 must be in 0..6, found 7")
    assert e.excerpt == "0 7 10"  # tabs shown as spaces so the caret lines up


def test_low_level_value_must_fit_32_bits() -> None:
    e = error_of(fap("2.1 x 25 1", flags(3), "0 2147483648"))
    assert where(e) == (
        3,
        3,
        "expected a legal value: open_jaw must be in -2147483648..2147483647, found 2147483648",
    )


def test_too_few_values() -> None:
    e = error_of(fap("2.1 x 25 1", flags(3, 4), "0 10"))
    assert where(e) == (3, 5, "expected 2 values after the frame number for the 2 masked FAPs, found 1")


def test_too_many_values() -> None:
    e = error_of(fap("2.1 x 25 1", flags(3, 4), "0 10 20 30"))
    assert where(e) == (3, 9, "expected 2 values after the frame number for the 2 masked FAPs, found 3")


def test_value_count_matching_neither_fap1_form() -> None:
    e = error_of(fap("2.1 x 25 1", flags(1, 3), "0 1 2 3"))
    assert where(e) == (3, 8, "expected 5 or 2 values after the frame number for the 2 masked FAPs, found 3")
    e = error_of(fap("2.1 x 25 1", flags(1, 2), "0 1 2 3"))
    assert where(e) == (
        3,
        8,
        "expected 10 or 7 or 5 or 2 values after the frame number for the 2 masked FAPs, found 3",
    )


def test_not_a_number() -> None:
    e = error_of(fap("2.1 x 25 1", flags(3), "0 1e5"))
    assert where(e) == (3, 3, "expected a number for open_jaw, found '1e5'")


def test_bad_frame_numbers() -> None:
    assert where(error_of(fap("2.1 x 25 1", flags(3), "-1 10"))) == (
        3,
        1,
        "expected a frame number (0 or more), found '-1'",
    )
    assert where(error_of(fap("2.1 x 25 1", flags(3), "1.5 10"))) == (
        3,
        1,
        "expected an integer frame number, found '1.5'",
    )
    assert where(error_of(fap("2.1 x 25 1", flags(3), "0 10"), frame_numbers="index1")) == (
        3,
        1,
        "expected 1-based frame numbers (1 or more), found 0",
    )


def test_ms_timestamps_on_the_same_frame() -> None:
    e = error_of(fap("2.1 x 25 2", flags(3), "0 10", flags(3), "10 20"), frame_numbers="ms")
    assert where(e) == (
        5,
        1,
        "expected a timestamp on a new frame, found 10 ms on frame 0 like the one before",
    )


def test_frame_number_beyond_max_frames_is_refused_before_allocating() -> None:
    text = fap("2.1 x 25 1", flags(3), f"{MAX_FRAMES} 10")
    e = error_of(text, max_frames=MAX_FRAMES)
    assert where(e) == (
        3,
        1,
        f"expected at most {MAX_FRAMES} frames, found frame number {MAX_FRAMES} (frame {MAX_FRAMES})",
    )
    budget = FRAME_BUDGET_BASE + len(text)  # without a cap: the text's frame budget
    assert where(error_of(text))[2].startswith(f"expected at most {budget} frames, found frame number")
    tracemalloc.start()
    try:
        e = error_of(fap("2.1 x 25 2", flags(3), "0 10", flags(3), "99999999999999999 10"), frame_numbers="ms")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert e.line == 5 and e.message.startswith("expected at most ")
    assert peak < 1 << 20  # nothing sized by the frame number was allocated


def test_max_frames_boundary() -> None:
    five = {"max_frames": 5}
    assert read_fap_text(fap("2.1 x 25 1", flags(3), "4 10"), **five).table.num_frames == 5  # gap-filled to the cap
    e = error_of(fap("2.1 x 25 1", flags(3), "5 10"), **five)
    assert where(e) == (3, 1, "expected at most 5 frames, found frame number 5 (frame 5)")
    many = ["2.1 x 25 6"] + [line for k in range(6) for line in (flags(3), f"{k} 1")]
    e = error_of(fap(*many), **five)
    assert where(e) == (13, 1, "expected at most 5 frames, found more")


def test_missing_values_line() -> None:
    e = error_of(fap("2.1 x 25 2", flags(3), "0 10", flags(3)))
    assert where(e) == (
        4,
        1,
        "expected a values line '<frame> <values>' after this mask line, found the end of the file",
    )


def test_empty_and_comment_only_files() -> None:
    assert error_of("").message == "expected a .fap header or a mask line, found an empty file"
    assert error_of("# nothing\n\n  \n").message == "expected a .fap header or a mask line, found an empty file"


def test_header_errors() -> None:
    assert where(error_of(fap("v2.1 x 25 1"))) == (
        1,
        1,
        "expected a version number such as 2.1, found 'v2.1'",
    )
    assert where(error_of(fap("2.1 x 25 two"))) == (
        1,
        10,
        "expected the number of frames (an integer), found 'two'",
    )
    assert where(error_of(fap("2.1 25"))) == (
        1,
        1,
        "expected a header '<version> <name> <fps> <frames>', a single number or a mask line, found 2 tokens",
    )
    assert where(error_of(fap("hello"))) == (
        1,
        1,
        "expected a header '<version> <name> <fps> <frames>', a single number or a mask line, found 'hello'",
    )
    e = error_of(fap("2.1 x 0 1", flags(3), "0 10"))
    assert (e.line, e.column) == (1, 7) and e.message.startswith("expected a frame rate in (0, 1000], found '0'")
    e = error_of(fap("# fps=abc", "2.1 x 25 1", flags(3), "0 10"))
    assert (e.line, e.column) == (1, 1) and e.message.startswith("expected an exact frame rate such as 30000/1001")


def test_invalid_utf8() -> None:
    with pytest.raises(InputError) as info:
        read_table_bytes(b"2.1 x 25 1\n0 0 \xff 0\n", "fap", "t.fap")
    e = info.value
    assert (e.source, e.line, e.column) == ("t.fap", 2, 5)
    assert e.message == "expected UTF-8 text, found byte 0xff at byte offset 15"
    with pytest.raises(InputError) as info:
        read_table_bytes("# café ".encode() + b"\xc3(", "fap", "t.fap")
    assert (info.value.line, info.value.column) == (1, 8)
    assert info.value.message == "expected UTF-8 text, found byte 0xc3 at byte offset 8"


def test_bad_arguments_are_usage_errors() -> None:
    with pytest.raises(UsageError):
        read_fap_text("", frame_numbers="seconds")
    with pytest.raises(UsageError):
        read_fap_text("", default_fps=0)
