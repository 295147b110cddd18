"""The converter: visemes with coarticulation and closures, expressions, bookmark times, streaming."""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpeg4fa.converter import ConverterOptions, Transition, convert, phoneme_visemes, resolve_bookmark_times
from mpeg4fa.converter.convert import expression_rows
from mpeg4fa.converter.streaming import StreamingConverter
from mpeg4fa.errors import InputError
from mpeg4fa.script import parse_script
from mpeg4fa.table.fap_table import FapTable, field_slice
from mpeg4fa.timing import BookmarkTiming, PhonemeTiming, Timeline, WordTiming
from tests.hypothesis_profiles import examples


def _phonemes(*spec: tuple[str, int]) -> tuple[PhonemeTiming, ...]:
    out, t = [], 0
    for symbol, duration in spec:
        out.append(PhonemeTiming(symbol, t, duration))
        t += duration
    return tuple(out)


@pytest.mark.parametrize(
    "name,visemes",
    [
        ("", (0,)),
        ("p", (1,)),
        ("ˈaɪ", (10, 12)),
        ("oʊ", (13, 14)),
        ("ɔːɹ", (13, 9)),
        ("tʃ", (6,)),
        ("dʒ", (6,)),
        ("pf", (1, 2)),
        ("ts", (4, 7)),
        ("œ̃", (13,)),
        ("ə-", (11,)),
        ("(en)", ()),
        ("h", (-1,)),
        ("ʃ", (6,)),
        ("θ", (3,)),
        ("ŋ", (5,)),
        ("ɲ", (8,)),
        ("β", (1,)),
        ("ɾ", (4,)),
        ("y", (14,)),
        ("ɜː", (9,)),
    ],
)
def test_phoneme_to_viseme_follows_table_1(name: str, visemes: tuple[int, ...]) -> None:
    assert phoneme_visemes(name) == (visemes, ())


def test_unknown_characters_are_reported() -> None:
    assert phoneme_visemes("a☃") == ((10, -1), ("☃",))


def test_diphthong_splits_and_pause_is_viseme_0() -> None:
    script = parse_script("Hi")
    timeline = Timeline(400, _phonemes(("", 100), ("aɪ", 200), ("", 100)))
    table = convert(script, timeline, ConverterOptions(fps=Fraction(100), coarticulation=_no_coart())).table
    v1 = table.column("viseme_select1")
    assert v1[150 // 10] == 10 and v1[250 // 10] == 12  # first half aa, second half ih
    assert v1[50 // 10] == 0 and v1[-1] == 0


def _no_coart():  # type: ignore[no-untyped-def]
    from mpeg4fa.converter import Coarticulation

    return Coarticulation(anticipation_ms=1, carryover_ms=1, min_hold_ms=0)


@settings(max_examples=examples(60), deadline=None)
@given(
    st.lists(
        st.tuples(st.sampled_from(["p", "b", "m", "a", "i", "s", "t", "", "u"]), st.integers(1, 120)),
        min_size=1,
        max_size=25,
    ),
    st.sampled_from([Fraction(25), Fraction(30000, 1001), Fraction(10)]),
)
def test_every_bilabial_reaches_full_closure(spec: list[tuple[str, int]], fps: Fraction) -> None:
    phonemes = _phonemes(*spec)
    duration = phonemes[-1].end_ms
    table = convert(parse_script("x"), Timeline(duration, phonemes), ConverterOptions(fps=fps)).table
    closed = {k for k in range(len(table)) if table.values[k, 0] == 1 and table.values[k, 2] == 63}
    # each run of bilabials (they merge into one PP segment) owns a closed frame near its centre
    t, runs, start = 0, [], None
    for symbol, d in spec:
        if symbol in "pbm" and symbol:
            start = t if start is None else start
        elif start is not None:
            runs.append((start, t))
            start = None
        t += d
    if start is not None:
        runs.append((start, t))
    for a, b in runs:
        centre_frame = min(round(Fraction(a + b, 2) * fps / 1000 + Fraction(1, 10**9)), len(table) - 1)
        assert any(abs(k - centre_frame) <= 1 for k in closed), (a, b, sorted(closed))


def test_blend_moves_smoothly_between_visemes() -> None:
    timeline = Timeline(800, _phonemes(("", 100), ("a", 300), ("u", 300), ("", 100)))
    table = convert(parse_script("au"), timeline, ConverterOptions(fps=Fraction(100))).table
    weights = []  # weight of viseme 'aa' (10) per frame
    for k in range(len(table)):
        s1, s2, blend = (int(x) for x in table.values[k, 0:3])
        w = (blend if s1 == 10 else 0) + (63 - blend if s2 == 10 else 0)
        weights.append(w)
    middle = weights[25:55]
    assert max(middle) == 63 and min(middle) <= 1
    assert all(abs(a - b) <= 12 for a, b in itertools.pairwise(middle))  # no jumps inside the transition


def test_two_strongest_expressions_with_tie_rule() -> None:
    amps = np.zeros((4, 7), np.int64)
    amps[0, [1, 6]] = [40, 20]
    amps[1, [2, 3, 5]] = [10, 30, 30]
    amps[2, 4] = 63
    rows = expression_rows(amps)
    assert rows.tolist() == [[1, 40, 6, 20, 0, 0], [3, 30, 5, 30, 0, 0], [4, 63, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0]]


def test_overlapping_expressions_in_a_table() -> None:
    script = parse_script("<FAP 2 1 40 0>a <FAP 2 6 60 0>b <FAP 2 1 0 0>c.")
    timeline = Timeline(300, (), (), (BookmarkTiming(0, 0), BookmarkTiming(1, 100), BookmarkTiming(2, 200)))
    table = convert(script, timeline, ConverterOptions(fps=Fraction(10), visemes=False)).table
    assert table.fap_values(2).tolist() == [[1, 40, 0, 0, 0, 0], [6, 60, 1, 40, 0, 0], [6, 60, 0, 0, 0, 0]]
    assert table.used_faps() == (2,)


def test_missing_bookmark_times_follow_the_documented_rule() -> None:
    script = parse_script("Hello <FAP 2 1 40 500> world.<FAP 31 10 0> Again <FAP 31 0 0>")
    words = (WordTiming("Hello", 0, 300), WordTiming("world", 310, 600), WordTiming("Again", 800, 1000))
    timeline = Timeline(1200, (), words, (BookmarkTiming(1, None),))
    times, notes = resolve_bookmark_times(script, timeline)
    assert times == [310, 600, 1000]
    assert [n.split(": ")[1] for n in notes] == [
        "310 ms (start of the word it precedes)",
        "600 ms (end of its sentence)",
        "1000 ms (end of its sentence)",
    ]
    # words that do not line up with the script: end of speech
    times, _ = resolve_bookmark_times(script, Timeline(1200, (), words[:2]))
    assert times == [1200, 1200, 1200]


def test_timeline_must_fit_the_script() -> None:
    script = parse_script("a <FAP 31 1 1> b <FAP 31 2 2>")
    with pytest.raises(InputError, match="timeline has bookmark 5"):
        convert(script, Timeline(100, (), (), (BookmarkTiming(5, 1),)))
    with pytest.raises(InputError, match="comes before bookmark 0"):
        convert(script, Timeline(100, (), (), (BookmarkTiming(0, 50), BookmarkTiming(1, 10))))


def test_frame_grid_and_mask() -> None:
    script = parse_script("a <FAP 48 1000 200> b")
    timeline = Timeline(1001, _phonemes(("a", 500), ("b", 501)), (), (BookmarkTiming(0, 100),))
    table = convert(script, timeline, ConverterOptions(fps=Fraction(30000, 1001))).table
    assert len(table) == 30  # frames k * 1001/30000 s < 1.001 s: k < 30 exactly
    assert table.used_faps() == (1, 48)
    # first-use: FAP 48 from frame 3, the first at or after its bookmark (3 * 1001/30 ms = 100.1 ms >= 100)
    assert table.mask[:, 0].all() and table.mask[3:, 47].all() and not table.mask[:3, 47].any()
    assert table.column("head_pitch")[-1] == 1000
    old = convert(script, timeline, ConverterOptions(fps=Fraction(30000, 1001), presence="script")).table
    assert old.mask[:, 47].all() and old.column("head_pitch")[0] == 0  # the script rule: present from frame 0
    assert (old.values[3:] == table.values[3:]).all() and not old.values[:3, field_slice(48)].any()


def test_presence_first_use_per_fap() -> None:
    """FAP 2 enters at its first expression bookmark, each other FAP at its own first bookmark."""
    script = parse_script("a <FAP 2 1 40 100> b <FAP 31 100 0> c <FAP 2 3 63 100> <FAP 31 0 0> d")
    marks = tuple(BookmarkTiming(i, t) for i, t in enumerate((200, 400, 600, 600)))
    table = convert(script, Timeline(1000, _phonemes(("a", 1000)), (), marks)).table  # 25 fps: 40 ms frames
    assert table.mask[5:, 1].all() and not table.mask[:5, 1].any()
    assert table.mask[10:, 30].all() and not table.mask[:10, 30].any()
    assert table.mask[:, 0].all() and table.used_faps() == (1, 2, 31)
    assert len(convert(script, Timeline(1002), ConverterOptions(fps=Fraction(30000, 1001))).table) == 31


_symbols = st.sampled_from(["", "p", "m", "a", "aɪ", "h", "s", "ʃ", "u", "oʊ", "t", "(en)"])


@st.composite
def _timelines(draw):  # type: ignore[no-untyped-def]
    phon = draw(st.lists(st.tuples(_symbols, st.integers(0, 150)), max_size=30))
    phonemes = _phonemes(*phon)
    end = phonemes[-1].end_ms if phonemes else 0
    duration = end + draw(st.integers(0, 300))
    marks = draw(
        st.lists(
            st.tuples(st.sampled_from([2, 3, 31, 48]), st.integers(1, 6), st.integers(0, 60), st.integers(0, 700)),
            max_size=10,
        )
    )
    text = "w " + " ".join(f"<FAP 2 {s} {a} {t}> w" if n == 2 else f"<FAP {n} {a * 10} {t}> w" for n, s, a, t in marks)
    times = sorted(draw(st.lists(st.integers(0, duration), min_size=len(marks), max_size=len(marks))))
    marks_timed = tuple(BookmarkTiming(i, t) for i, t in enumerate(times))
    return parse_script(text), Timeline(duration, phonemes, (), marks_timed)


@settings(max_examples=examples(150), deadline=None)
@given(
    _timelines(),
    st.sampled_from([Fraction(25), Fraction(30000, 1001), Fraction(60)]),
    st.sampled_from(list(Transition)),
    st.booleans(),
)
def test_streaming_equals_batch(case, fps: Fraction, transition: Transition, visemes: bool) -> None:  # type: ignore[no-untyped-def]
    script, timeline = case
    options = ConverterOptions(fps=fps, transition=transition, visemes=visemes)
    batch = convert(script, timeline, options).table
    stream = StreamingConverter(script, options)
    events = sorted(
        [(p.start_ms, 0, i) for i, p in enumerate(timeline.phonemes)]
        + [(b.time_ms or 0, 1, b.index) for b in timeline.bookmarks]
    )
    chunks = []
    for _, kind, i in events:
        chunk = (
            stream.push_phoneme(timeline.phonemes[i])
            if kind == 0
            else stream.push_bookmark(i, timeline.bookmarks[i].time_ms or 0)
        )
        chunks.append(chunk)
    chunks.append(stream.finish(timeline.duration_ms))
    assert FapTable.concat(chunks) == batch
