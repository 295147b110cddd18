"""The compiled FAP core (``_fbacore``) against the pure-Python one (``arith``, ``models``): bit for bit.

Both cores code every conformance vector to the same tables, warnings and errors (type, message, bit
offset, syntax path), and re-encode the decoded tables to the same bytes; hypothesis adds random tables
and options, damaged and random streams (with and without ``--resync``), random segments and models.
Where the extension was not built, the comparisons are skipped with that reason; the whole tests/fba
directory runs on the pure core with ``MPEG4FA_PURE=1``.
"""

from __future__ import annotations

import functools
import os
import random
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpeg4fa.codecs.fba import DecodeResult, EncodeResult, arith, core, decode, encode, encode_stream, models
from mpeg4fa.codecs.fba import encoder as fba_encoder
from mpeg4fa.codecs.fba.constants import DEFAULT_RANGE_CODES, MAX_FREQUENCY
from mpeg4fa.codecs.fba.decoder import IncrementalDecoder
from mpeg4fa.errors import InputError, Mpeg4faError, UsageError
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.vtts.decoder import demux

from .fba_strategies import encoder_options, fba_tables

ROOT = Path(__file__).resolve().parents[2]
VECTORS = sorted(
    p
    for folder in ("vectors", "negative", "frozen")
    for p in (ROOT / "conformance" / folder).rglob("*")
    if p.suffix in (".fba", ".mp4", ".m4fx")
)

needs_compiled = pytest.mark.skipif(
    not core.compiled_available(), reason="the compiled FAP core is not built (no C compiler at install time?)"
)


def fba_stream_of(path: Path) -> bytes | None:
    """The FAP elementary stream of a vector, or None (a container without one, or one that does not demux)."""
    data = path.read_bytes()
    if path.suffix == ".fba":
        return data
    try:
        return demux(data, path.name).fba_stream
    except InputError:
        return None


Outcome = tuple[str, Any]


def outcome(run: Callable[[], Any]) -> Outcome:
    """What a run gives: its value, or the error it raises, as comparable data."""
    try:
        return "ok", run()
    except Mpeg4faError as e:
        return "error", (type(e), str(e), getattr(e, "bit", None), tuple(getattr(e, "path", ())))


def decoded(result: DecodeResult) -> tuple[Any, ...]:
    return (result.table, result.params, result.header, result.planes, result.lost, result.warnings)


def encoded(result: EncodeResult) -> EncodeResult:
    return result  # a dataclass: bytes, pattern, symbols, plane and segment bits, legacy stops


def on_both(run: Callable[[], Any]) -> tuple[Outcome, Outcome]:
    with core.using("pure"):
        pure = outcome(run)
    with core.using("compiled"):
        compiled = outcome(run)
    return pure, compiled


def assert_same_decode(data: bytes, **kwargs: Any) -> Outcome:
    pure, compiled = on_both(lambda: decoded(decode(data, **kwargs)))
    assert compiled == pure
    return pure


# -- the switch ----------------------------------------------------------------------------------------------


def test_the_core_in_use_is_named_and_switchable() -> None:
    before = core.current()
    with core.using("pure"):
        assert core.decode_segment is arith.decode_segment
        assert core.new_model is models.FenwickModel
        assert core.CORE_NAME.startswith("pure Python")
        assert all(getattr(core, name) is None for name in core._COMPILED_ONLY)
    assert core.current() == before
    if core.compiled_available():
        with core.using("compiled"):
            assert core.CORE_NAME == "compiled (C)"
            for name in core._COMPILED_ONLY:  # each declared above, each the extension's function
                assert name in core.__annotations__ and getattr(core, name) is getattr(core.COMPILED, name)
    else:
        with pytest.raises(UsageError, match="not built"):
            core.select("compiled")


@pytest.mark.parametrize("pure", [False, True])
def test_version_names_the_core(pure: bool) -> None:
    env = {k: v for k, v in os.environ.items() if k != "MPEG4FA_PURE"}
    if pure:
        env["MPEG4FA_PURE"] = "1"
    run = subprocess.run(
        [sys.executable, "-m", "mpeg4fa", "--version"],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    if pure:
        expected = "pure Python (MPEG4FA_PURE=1)"
    elif core.compiled_available():
        expected = "compiled (C)"
    else:
        expected = "pure Python (compiled core not built)"
    assert run.stderr == f"FAP core: {expected}\n"


def test_the_default_core_follows_the_environment() -> None:
    """Where the extension is built it is the default, unless MPEG4FA_PURE=1 (as this process was started)."""
    forced = os.environ.get("MPEG4FA_PURE") == "1"
    code = "from mpeg4fa.codecs.fba import core; print(core.current())"
    env = {k: v for k, v in os.environ.items() if k != "MPEG4FA_PURE"}
    run = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120, check=False
    )
    assert run.stdout.strip() == ("compiled" if core.compiled_available() else "pure")
    if forced:
        assert core.current() == "pure"


# -- conformance vectors ---------------------------------------------------------------------------------------


@needs_compiled
@pytest.mark.parametrize("path", VECTORS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_conformance_vectors_decode_and_encode_the_same(path: Path) -> None:
    data = fba_stream_of(path)
    if data is None:
        pytest.skip("no FAP stream in this vector")
    kind, value = assert_same_decode(data, fps=25)
    assert_same_decode(data, fps=25, resync=True)
    assert_same_decode(data, fps=25, unsent="drop", lr_copy=True)
    if kind == "ok":
        table, params = value[0], value[1]
        if params.plane_frames:  # the same pattern re-encoded: the same bytes
            pure, compiled = on_both(lambda: encode(table, params.encoder_options(), pattern=params))
        else:
            pure, compiled = on_both(lambda: encoded(encode_stream(table)))
        assert compiled == pure


def test_the_vectors_are_there() -> None:
    assert len(VECTORS) >= 20
    assert any(p.parent.name == "negative" for p in VECTORS)


# -- random tables and streams ---------------------------------------------------------------------------------

_SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@needs_compiled
@_SETTINGS
@given(table=fba_tables(max_frames=40), options=encoder_options)
def test_random_tables_code_the_same(table: FapTable, options: Any) -> None:
    pure, compiled = on_both(lambda: encoded(encode_stream(table, options)))
    assert compiled == pure
    if pure[0] == "ok":
        data = pure[1].data
        assert_same_decode(data)
        assert_same_decode(data, unsent="drop")


@needs_compiled
@_SETTINGS
@given(
    table=fba_tables(max_frames=30),
    options=encoder_options,
    edits=st.lists(st.tuples(st.integers(0, 2**31), st.integers(0, 7)), min_size=1, max_size=4),
    cut=st.none() | st.integers(0, 2**31),
    resync=st.booleans(),
)
def test_damaged_streams_fail_the_same(
    table: FapTable, options: Any, edits: list[tuple[int, int]], cut: int | None, resync: bool
) -> None:
    """Flipped bits and truncation anywhere: the same result, or the same error at the same bit and path."""
    try:
        data = bytearray(encode_stream(table, options).data)
    except InputError:
        return
    for where, bit in edits:
        data[where % len(data)] ^= 1 << bit
    if cut is not None:
        del data[cut % (len(data) + 1) :]
    assert_same_decode(bytes(data), fps=25, resync=resync)


@needs_compiled
@_SETTINGS
@given(data=st.binary(max_size=300), prefix=st.sampled_from((b"", b"\x00\x00\x01\xba", b"\x00\x00\x01\xba\x7f")))
def test_random_bytes_fail_the_same(data: bytes, prefix: bytes) -> None:
    assert_same_decode(prefix + data, fps=25)
    assert_same_decode(prefix + data, fps=25, resync=True)


@needs_compiled
def test_long_p_runs_with_model_halving_and_errors_late_in_a_run() -> None:
    """A long stream (models halved many times, runs of hundreds of P planes), then errors in mid-run planes:
    the compiled run hands the failing plane back, and the error, its bit and the resync are the same."""
    import numpy as np

    rng = np.random.default_rng(5)
    n = 900
    mask = np.ones((n, 68), bool)
    mask[:, :2] = False
    values = np.cumsum(rng.integers(-3, 4, (n, 76)), axis=0)
    values[:, :10] = 0
    table = FapTable(25, mask, np.clip(values, -1800, 1800))
    from mpeg4fa.codecs.fba import EncoderOptions

    data = encode_stream(table, EncoderOptions(fap_quant=0, intra_period=600)).data
    assert_same_decode(data)
    for where in (len(data) // 3, len(data) // 2, len(data) - 40, len(data) - 3):
        damaged = bytearray(data)
        damaged[where] ^= 0x10
        assert_same_decode(bytes(damaged))
        assert_same_decode(bytes(damaged), resync=True)
        assert_same_decode(bytes(damaged[:where]))


@needs_compiled
@pytest.mark.parametrize(
    "options",
    [
        {},
        {"skip_frames": False, "intra_period": 0},
        {"intra_period": 37, "plane_start_codes": "all", "time_codes": True},
        {"fap_quant": 0, "plane_start_codes": "none", "header": "none", "ranges": "default"},
        {"fap_quant": 9, "intra_period": 1},
    ],
)
def test_long_tables_code_the_same_with_the_encoder_options(options: dict[str, Any]) -> None:
    """Runs of hundreds of P frames through the compiled planner, writer and joiner (``plan_p_run``,
    ``encode_p_run``, ``join_planes``): held stretches (skipped frames), a mask that changes mid-run, jumps past
    the P ranges (forced I planes), the intra period: the same stream, parameters, plane and segment bits and
    legacy stops as the pure core's, and the same symbols."""
    import numpy as np

    from mpeg4fa.codecs.fba import EncoderOptions

    rng = np.random.default_rng(11)
    n = 700
    mask = np.ones((n, 68), bool)
    mask[300:420, 20:30] = False  # a new mask mid-run, and back
    values = np.cumsum(rng.integers(-4, 5, (n, 76)), axis=0)
    values[150:230] = values[150]  # held: skipped frames, but for the 1-bit fields' changes at 200 and 210
    values[500:, 40] += 1700  # a jump past the P range: an I plane
    values[:, :10] = 0
    values[:, 3] = (np.arange(n) // 50) % 2  # viseme_def and init_face change now and then
    values[:, 8] = (np.arange(n) // 70) % 2
    table = FapTable(25, mask, np.clip(values, -1800, 1800))
    opts = EncoderOptions(**options)
    pure, compiled = on_both(lambda: encoded(encode_stream(table, opts)))
    assert compiled == pure
    assert pure[0] == "ok" and pure[1].intra_planes >= 3
    if opts.skip_frames:
        assert sum(pure[1].params.frame_types().count(c) for c in "-") >= 39


@needs_compiled
@pytest.mark.parametrize("start_codes", ["none", "intra", "all"])
def test_a_table_without_faps_codes_the_same(start_codes: str) -> None:
    """Every frame's mask empty: runs of P planes with no symbol at all (no level to copy), on both cores."""
    import numpy as np

    from mpeg4fa.codecs.fba import EncoderOptions

    table = FapTable(25, np.zeros((40, 68), bool), np.zeros((40, 76), np.int64))
    for skip in (True, False):
        opts = EncoderOptions(plane_start_codes=start_codes, skip_frames=skip)  # type: ignore[arg-type]
        pure, compiled = on_both(lambda o=opts: encoded(encode_stream(table, o)))  # type: ignore[misc]
        assert compiled == pure and pure[0] == "ok"
        assert_same_decode(pure[1].data)


@needs_compiled
@pytest.mark.parametrize("fap_quant", [2, 7])
def test_values_at_the_int32_edge_encode_alike(fap_quant: int) -> None:
    """Values near +-2**31 at a step above 1: a level may reconstruct past int32, which the compiled planner
    leaves to the Python loop: the same stream, or the same error, as the pure core."""
    import numpy as np

    mask = np.ones((30, 68), bool)
    values = np.zeros((30, 76), np.int64)
    values[:, 10:] = np.where(np.arange(30)[:, None] % 2, 2**31 - 1, 2**31 - 3)
    values[5:, 11] = -(2**31)
    table = FapTable(25, mask, values)
    from mpeg4fa.codecs.fba import EncoderOptions

    pure, compiled = on_both(lambda: encoded(encode_stream(table, EncoderOptions(fap_quant=fap_quant))))
    assert compiled == pure


@needs_compiled
def test_a_bad_symbol_leaves_the_models_as_the_python_coder_does() -> None:
    """encode_segment checks every symbol before it codes; a bad one is raised after the symbols before it
    are counted, as in arith.encode_segment (which counts as it checks)."""
    assert core.COMPILED is not None
    states = []
    for encode_with, model in (
        (arith.encode_segment, models.FenwickModel),
        (core.COMPILED.encode_segment, core.COMPILED.Model),
    ):
        ms = [model(4), model(4), model(4)]
        with pytest.raises(UsageError, match="outside"):
            encode_with(ms, [1, 3, 9])
        states.append([m.cumul_list() for m in ms])
    assert states[0] == states[1]
    assert states[0][0] != models.FenwickModel(4).cumul_list()  # the first symbol was counted


def _packed(planes: list[tuple[tuple[int, int], list[tuple[int, int, int]]]]) -> Any:
    """The planes as one encoder.PackedPlanes, as encode_p_run packs them (segments from the run's start)."""
    from array import array

    from mpeg4fa.codecs.fba.encoder import PackedPlanes

    whole = total = 0
    ends, segs = array("q"), array("q")
    for (value, nbits), plane_segs in planes:
        for a, b, slack in plane_segs:
            segs.extend((total + a, total + b, slack))
        whole, total = (whole << nbits) | value, total + nbits
        ends.append(total)
    pad = -total % 8
    return PackedPlanes((whole << pad).to_bytes((total + pad) // 8, "big"), ends.tobytes(), segs.tobytes())


_PLANE = st.tuples(
    st.integers(0, 300).flatmap(lambda n: st.tuples(st.integers(0, 2**n - 1), st.just(n))),
    st.booleans(),
    st.lists(st.tuples(st.integers(0, 300), st.integers(0, 300), st.integers(-1, 2**14)), max_size=3),
)


@needs_compiled
@settings(max_examples=200, deadline=None)
@given(
    groups=st.lists(
        st.one_of(
            _PLANE.map(lambda p: [p]),
            # a compiled run: planes of the same number of segments, each within its plane
            st.integers(0, 3).flatmap(
                lambda k: st.lists(
                    st.tuples(
                        st.integers(0, 90).flatmap(lambda n: st.tuples(st.integers(0, 2**n - 1), st.just(n))),
                        st.booleans(),
                        st.lists(st.tuples(st.integers(0, 90), st.integers(0, 90)), min_size=k, max_size=k),
                    ).map(lambda p: (p[0], p[1], [(min(a, b, p[0][1]), min(max(a, b), p[0][1]), 5) for a, b in p[2]])),
                    max_size=12,
                ).map(lambda run: ("packed", run))
            ),
        ),
        max_size=12,
    ),
    header_bytes=st.integers(0, 5),
)
def test_planes_are_joined_as_the_python_loop_joins_them(groups: list[Any], header_bytes: int) -> None:
    """join_planes against encoder._write_planes' loop: the same bits, plane starts and segment spans, for
    planes given one by one and in compiled runs (PackedPlanes), which the loop unpacks: the same as the
    same planes given one by one."""
    from mpeg4fa.bits import BitWriter
    from mpeg4fa.codecs.fba.encoder import _write_planes

    payloads: list[Any] = []
    segments: list[Any] = []
    starts: list[bool] = []
    plain: list[Any] = []
    for group in groups:
        packed = isinstance(group, tuple)
        planes = group[1] if packed else group
        starts += [start for _, start, _ in planes]
        plain += [(payload, list(segs)) for payload, _, segs in planes]
        if packed:
            payloads.append(_packed([(payload, segs) for payload, _, segs in planes]))
            segments.append(None)
        else:
            payloads += [payload for payload, _, _ in planes]
            segments += [list(segs) for _, _, segs in planes]
    results = []
    for kind, given_payloads, given_segments in (
        ("pure", [p for p, _ in plain], [segs for _, segs in plain]),
        ("pure", payloads, segments),
        ("compiled", payloads, segments),
        ("compiled", [p for p, _ in plain], [segs for _, segs in plain]),
    ):
        with core.using(kind):  # type: ignore[arg-type]
            out = BitWriter()
            out.write_u(0xA5 * header_bytes, 8 * header_bytes)
            placed = _write_planes(out, given_payloads, list(starts), given_segments)
            results.append((out.getvalue(), out.tell(), placed))
        if kind == "compiled":  # the join took them (else the Python loop above was compared with itself)
            assert core.COMPILED is not None
            joined = core.COMPILED.join_planes(given_payloads, list(starts), given_segments, 8 * header_bytes)
            assert joined is not NotImplemented
    assert results[1] == results[0] and results[2] == results[0] and results[3] == results[0]


@needs_compiled
def test_a_packed_run_whose_parts_disagree_is_refused_by_both_joins() -> None:
    """join_planes takes a PackedPlanes only when its ends ascend within its bits and its segments lie in
    their planes, the same number a plane; else NotImplemented, and the Python loop's unpacking raises a
    UsageError rather than write other bits."""
    from array import array

    from mpeg4fa.bits import BitWriter
    from mpeg4fa.codecs.fba.encoder import PackedPlanes, _write_planes

    assert core.COMPILED is not None
    join = core.COMPILED.join_planes
    good = _packed([((5, 3), [(0, 3, 1)]), ((1, 2), [(0, 1, -1)])])
    joined = join([good], [False, True], [None], 0)
    assert joined[1] == 3 + 5 + 32 + 2 and joined[2] == [0, 3]
    assert array("q", joined[3]).tolist() == [0, 3, 1, 40, 41, -1]

    def q(*xs: int) -> bytes:
        return array("q", xs).tobytes()

    for bad, starts in (
        (PackedPlanes(good.bits, q(3, 2), good.segments), [False, False]),  # ends descend
        (PackedPlanes(good.bits, q(3, 9), good.segments), [False, False]),  # past the bits
        (PackedPlanes(good.bits, good.ends, q(0, 3, 1)), [False, False]),  # a segment for one plane of two
        (PackedPlanes(good.bits, good.ends, q(0, 4, 1, 3, 4, 0)), [False, False]),  # a segment across planes
        (PackedPlanes(good.bits, good.ends[:7], good.segments), [False]),  # not whole int64s
        (good, [False]),  # more planes than starts
        (good, [False, False, False]),  # fewer
        (good, [False, None]),  # a start that is not a bool
    ):
        assert join([bad], starts, [None], 0) is NotImplemented, bad
        if bad is not good:
            with pytest.raises(UsageError, match="PackedPlanes"):
                _write_planes(BitWriter(), [bad], starts, [None])
    assert join([good], [False, False], [[(0, 1, 0)]], 0) is NotImplemented  # segments given twice
    assert join([(1, 1)], [False], [None], 0) is NotImplemented  # a plane's segments missing
    with pytest.raises(UsageError, match="without its segments"):
        _write_planes(BitWriter(), [(1, 1)], [False], [None])


@needs_compiled
@_SETTINGS
@given(table=fba_tables(max_frames=40), options=encoder_options)
def test_the_planner_gives_the_same_records_on_both_cores(table: FapTable, options: Any) -> None:
    """encoder.plan: the compiled planner's runs (kept as one buffer each inside the encoder) become the same
    PlannedPlane records as the pure planner's."""
    from mpeg4fa.codecs.fba.encoder import plan

    pure, compiled = on_both(lambda: plan(table, options))
    assert compiled == pure


@needs_compiled
def test_a_compiled_run_that_stops_early_is_finished_plane_by_plane(monkeypatch: pytest.MonkeyPatch) -> None:
    """A run whose payloads the compiled core codes only in part (it stops before a plane the Python path must
    code) is finished plane by plane: the stream is the pure core's.  The stop is forced by giving the real
    encode_p_run the first half of each compact run only."""
    import numpy as np

    rng = np.random.default_rng(3)
    values = np.cumsum(rng.integers(-4, 5, (200, 76)), axis=0)
    values[:, :10] = 0
    table = FapTable(25, np.ones((200, 68), bool), np.clip(values, -1800, 1800))
    with core.using("pure"):
        pure = encode_stream(table)
    with core.using("compiled"):
        real = core.encode_p_run
        assert real is not None
        halves = []

        def first_half(*args: Any) -> Any:
            if isinstance(args[8], bytes) and len(args[12]) > 1:
                n, nsym = len(args[12]) // 2, len(args[8]) // 8 // len(args[12])
                args = (*args[:8], args[8][: 8 * n * nsym], None, None, args[11][: 24 * n], args[12][:n], args[13])
                halves.append(n)
            return real(*args)

        monkeypatch.setattr(core, "encode_p_run", first_half)
        compiled = encode_stream(table)
    assert halves
    assert compiled == pure


@needs_compiled
def test_the_encoder_runs_take_only_what_they_can_do() -> None:
    """The compiled planner, writer, joiner and bounds on arguments they do not take: NotImplemented (the
    Python loop runs), or they stop before the plane (the Python path codes it), or a UsageError."""
    import numpy as np

    from mpeg4fa.codecs.fba.layout import layout_for

    assert core.COMPILED is not None
    c = core.COMPILED
    layout = layout_for([True] * 68, 1)
    values = np.zeros((4, 76), np.int32)
    mask = np.ones((4, 68), bool)
    qlow = [v for col in layout.low_cols for v in (col, 1, 0)]
    args = (0, layout.mask_bytes, [0] * 76, [], qlow, 60, 0, [], layout.p_tables[1], False, False, True, 10)
    high_free = layout_for([False, False] + [True] * 66, 1)
    qlow = [v for col in high_free.low_cols for v in (col, 1, 0)]
    args = (0, high_free.mask_bytes, [0] * 76, [], qlow, 60, 0, [], high_free.p_tables[1], False, False, True, 10)
    mask[:, :2] = False
    got = c.plan_p_run(values, mask, *args)
    assert got is not NotImplemented and got[0] == 4  # every frame held: skipped
    assert got[1] == 4
    for bad_values, bad_mask in (
        (values.astype(np.int64), mask),  # not int32
        (values, mask.astype(np.uint8)),  # not bool
        (values[:, ::2], mask),  # not contiguous
        (values[:3], mask),  # frames differ
    ):
        assert c.plan_p_run(bad_values, bad_mask, *args) is NotImplemented
    assert c.plan_p_run(values, mask, 0, b"\x01" * 67, *args[2:]) is NotImplemented  # a short mask row
    assert c.plan_p_run(values, mask, 5, *args[1:]) is NotImplemented  # past the table
    assert c.plan_p_run(values, mask, *args[:4], qlow[:-1], *args[5:]) is NotImplemented  # a ragged table
    # the writer: a 1-bit field that is not 0 or 1, a skip past the budget, a level out of its model
    model = c.Model(3)
    low = [model]
    for defs, skip, level, done in (((0, 2, 0), 0, 1, 1), ((0, 0, 0), 11, 1, 1), ((0, 0, 0), 0, 5, 1)):
        got = c.encode_p_run(
            [], [], [], [], low, [0], False, False, [[], []], [[], []], [[1], [level]], [(0, 0, 0), defs], [0, skip], 10
        )
        assert got[0] == done
    with pytest.raises(UsageError, match="differ"):
        c.encode_p_run([], [], [], [], low, [0], False, False, [[]], [], [[1]], [(0, 0, 0)], [0], 10)

    # compact: the levels and 1-bit fields as int64 bytes
    def q(*xs: int) -> bytes:
        return np.array(xs, np.int64).tobytes()

    for levels, defs, done in (
        (q(1, 5), q(0, 0, 0, 0, 0, 0), 1),
        (q(1, 1), q(0, 0, 0, 0, 1, 2), 1),
        (q(1, 2), q(0, 0, 0, 1, 0, 1), 2),
    ):
        got = c.encode_p_run([], [], [], [], [c.Model(3)], [0], False, False, levels, None, None, defs, [0, 0], 10)
        assert got[0] == done
    with pytest.raises(UsageError, match="do not match"):
        c.encode_p_run([], [], [], [], [c.Model(3)], [0], False, False, q(1), None, None, q(0, 0, 0), [0, 0], 10)
    with pytest.raises(TypeError, match="bytes, None, None and bytes"):
        c.encode_p_run([], [], [], [], [c.Model(3)], [0], False, False, q(1), [], None, q(0, 0, 0), [0], 10)
    # the joiner: a value wider than its bits, a negative one, a base off a byte, a start that is not a bool
    for payloads, starts, base in (
        ([(8, 3)], [False], 0),
        ([(-1, 3)], [False], 0),
        ([(2**64, 64)], [False], 0),  # one word's worth of bits, a value one wider
        ([(2**64 - 1, 63)], [False], 0),
        ([(-(2**63), 64)], [False], 0),
        ([(1, 3)], [False], 4),
        ([(1, 3)], [1], 0),
        ([(1, 3)], [False, True], 0),
    ):
        assert c.join_planes(payloads, starts, None, base) is NotImplemented
    assert c.level_bounds([], 3) is NotImplemented
    assert c.level_bounds([[1, 2], [3]], 2) is NotImplemented
    assert c.level_bounds([[1, 2**70]], 2) is NotImplemented
    assert c.level_bounds([[1, -5], [4, 2]], 2) == ([4, 2], [1, -5])


@needs_compiled
@settings(max_examples=300, deadline=None)
@given(
    rows=st.lists(st.tuples(st.integers(-2000, 2000), st.integers(-2000, 2000), st.integers(-2000, 2000)), max_size=66),
    fap_quant=st.integers(0, 31),
    with_defaults=st.booleans(),
)
def test_range_codes_are_the_python_ones(rows: list[tuple[int, int, int]], fap_quant: int, with_defaults: bool) -> None:
    """An I plane's range codes (encoder._range_codes): the compiled ones are encoder._range_codes_of's,
    defaults and fap_quant 0 included; where a level has no code the compiled function declines
    (NotImplemented) and the Python one raises."""
    assert core.COMPILED is not None
    faps, highs, lows = ([r[i] for r in rows] for i in range(3))
    defaults = [DEFAULT_RANGE_CODES[n] for n in range(3, 3 + len(rows))] if with_defaults else None
    compiled = core.COMPILED.range_codes(faps, highs, lows, fap_quant, defaults)
    try:
        python = fba_encoder._range_codes_of(faps, highs, lows, fap_quant, defaults)
    except ValueError:
        assert compiled is NotImplemented
    else:
        assert compiled == python
    assert core.COMPILED.range_codes([1], [0], [0], 32, None) is NotImplemented  # not a fap_quant
    assert core.COMPILED.range_codes([2**50], [0], [0], 1, None) is NotImplemented
    assert core.COMPILED.range_codes([1], [0], [0], 1, [(0, 0, 0, 32)]) is NotImplemented  # not a code


@needs_compiled
def test_the_incremental_decoder_gives_the_same_frames() -> None:
    path = ROOT / "conformance" / "vectors" / "fap_intra_every_frame_flexmux.m4fx"
    demuxed = demux(path.read_bytes())
    assert demuxed.fba_config is not None

    def frames() -> list[Any]:
        dec = IncrementalDecoder(demuxed.fba_config or b"")
        return [dec.push_run(unit.payload, i) for i, unit in enumerate(demuxed.fba_units)]

    pure, compiled = on_both(frames)
    assert compiled == pure
    assert pure[0] == "ok" and len(pure[1]) > 10


# -- segments and models ---------------------------------------------------------------------------------------


def _model_pair(n: int) -> tuple[Any, Any]:
    assert core.COMPILED is not None
    return models.FenwickModel(n), core.COMPILED.Model(n)


@needs_compiled
@settings(max_examples=200, deadline=None)
@given(
    sizes=st.lists(st.integers(1, 700) | st.sampled_from((1, 2, 3721, MAX_FREQUENCY)), min_size=0, max_size=80),
    adaptive=st.lists(st.booleans(), min_size=80, max_size=80),
    seed=st.integers(0, 2**32 - 1),
    segments=st.integers(1, 6),
    skew=st.sampled_from((0.0, 0.9, 1.0)),
)
def test_segments_code_the_same(sizes: list[int], adaptive: list[bool], seed: int, segments: int, skew: float) -> None:
    """Random models (uniform and adaptive), random symbols (often repeated: long zero runs and stuffing),
    given as symbols or as levels with offsets, several segments in a row sharing the adaptive models: the
    same bits, slack, end and offsets."""
    assert core.COMPILED is not None
    rng = random.Random(seed)
    pairs = [_model_pair(n) if a else (n, n) for n, a in zip(sizes, adaptive)]
    py_models = [p[0] for p in pairs]
    c_models = [p[1] for p in pairs]
    bits = value = 0
    all_symbols = []
    for _ in range(segments):
        symbols = [0 if rng.random() < skew else rng.randrange(n) for n in sizes]
        slack_py: list[int] = []
        slack_c: list[int] = []
        if rng.random() < 0.5:  # as the encoder calls it: levels and their minima
            offsets = [rng.randint(-2000, 2000) for _ in symbols]
            levels = [s + o for s, o in zip(symbols, offsets)]
            got_py = arith.encode_segment(py_models, levels, slack_py, offsets)
            got_c = core.COMPILED.encode_segment(c_models, levels, slack_c, offsets)
        else:
            got_py = arith.encode_segment(py_models, symbols, slack_py)
            got_c = core.COMPILED.encode_segment(c_models, symbols, slack_c)
        assert got_c == got_py
        assert slack_c == slack_py
        value = (value << got_py[1]) | got_py[0]
        bits += got_py[1]
        all_symbols.append(symbols)
    for p, c in zip(py_models, c_models):
        if not isinstance(p, int):
            assert c.cumul_list() == p.cumul_list()
            assert (c.n, c.total, c.freq) == (p.n, p.total, p.freq)
    tail = rng.getrandbits(24)
    value = (value << 24) | tail
    bits += 24
    pad = -bits % 8
    data = (value << pad).to_bytes((bits + pad) // 8, "big")
    py_models = [models.FenwickModel(n) if a else n for n, a in zip(sizes, adaptive)]
    c_models = [core.COMPILED.Model(n) if a else n for n, a in zip(sizes, adaptive)]
    pos = 0
    for symbols in all_symbols:
        off_py: list[int] = []
        off_c: list[int] = []
        got_py = arith.decode_segment(data, len(data) * 8, pos, py_models, off_py)
        got_c = core.COMPILED.decode_segment(data, len(data) * 8, pos, c_models, off_c)
        assert got_c == got_py
        assert off_c == off_py
        assert got_py[0] == symbols
        pos = got_py[1]


@needs_compiled
@settings(max_examples=300, deadline=None)
@given(
    data=st.binary(min_size=0, max_size=64),
    sizes=st.lists(st.integers(1, 300), min_size=0, max_size=40),
    adaptive=st.booleans(),
    start=st.integers(0, 64),
    zeros=st.integers(0, 40),
)
def test_arbitrary_bits_decode_the_same(data: bytes, sizes: list[int], adaptive: bool, start: int, zeros: int) -> None:
    """Any bits (runs of zeros for missing stuffing, too few bits): the same symbols and end, or the same
    EndOfStream / StuffingError at the same bit."""
    assert core.COMPILED is not None
    data = bytes(zeros // 8) + data
    nbits = len(data) * 8
    pos = start  # past nbits too: zeros are read, then EndOfStream
    py_models = [models.FenwickModel(n) if adaptive else n for n in sizes]
    c_models = [core.COMPILED.Model(n) if adaptive else n for n in sizes]
    py = outcome(lambda: arith.decode_segment(data, nbits, pos, py_models, []))
    c = outcome(lambda: core.COMPILED.decode_segment(data, nbits, pos, c_models, []))
    assert c == py


@needs_compiled
@pytest.mark.parametrize("hold", [0.0, 0.6, 0.95])
def test_the_search_agrees_where_a_count_meets_the_line(hold: float) -> None:
    """decode_core finds an adaptive symbol without a division: the last s with prefix(s) * length <=
    total * (high - code), among the symbols near the last one (after repeats, by one branch).  Where the
    two sides are equal the symbol is the upper one, and small totals meet that line often: tiny models
    carried from segment to segment as P planes carry them, symbols that hold (repeats), step and jump,
    coded by the Python encoder and decoded by both cores, then the same bits damaged."""
    assert core.COMPILED is not None
    rng = random.Random(14)
    for _ in range(30):
        sizes = [rng.choice((2, 3, 4, 5, 8, 17, 40)) for _ in range(rng.randint(1, 10))]
        last = [0] * len(sizes)
        enc_models = [models.FenwickModel(n) for n in sizes]
        value = bits = 0
        for _ in range(60):
            for i, n in enumerate(sizes):
                r = rng.random()
                step = 0 if r < hold else rng.choice((-1, 1, -2, 2, -3, 3, 4, -4)) if r < 0.9 else rng.randrange(n)
                last[i] = min(max(last[i] + step, 0), n - 1) if r < 0.9 else step
            got, nbits = arith.encode_segment(enc_models, list(last))
            value, bits = (value << nbits) | got, bits + nbits
        pad = -bits % 8 + 32
        clean = (value << pad).to_bytes((bits + pad) // 8, "big")
        damaged = bytearray(clean)
        for _ in range(3):
            damaged[rng.randrange(len(damaged))] ^= 1 << rng.randrange(8)
        for data in (clean, bytes(damaged)):
            py_models = [models.FenwickModel(n) for n in sizes]
            c_models = [core.COMPILED.Model(n) for n in sizes]
            pos = 0
            for _ in range(60):
                py = outcome(functools.partial(arith.decode_segment, data, len(data) * 8, pos, py_models))
                c = outcome(functools.partial(core.COMPILED.decode_segment, data, len(data) * 8, pos, c_models))
                assert c == py
                if py[0] != "ok":
                    break
                pos = py[1][1]


@needs_compiled
@pytest.mark.parametrize(("n", "repeats", "symbol"), [(4, 0, 2), (4, 2, 1), (8, 0, 4)])
def test_a_code_exactly_on_the_line_decodes_the_upper_symbol(n: int, repeats: int, symbol: int) -> None:
    """The boundary itself.  An n-symbol model decodes symbol 0 `repeats` times (a 16-bit code of 0xFFFF:
    total * (high - code) = 0), then a segment with the code 0x7FFF: length 65536 and high - code = 32768,
    so prefix(s) * length <= total * (high - code) reads 2 * prefix(s) <= total.  With counts 1 + r, 1, ...
    the line is met exactly: by prefix(2) = 2 of total 4 (the window's test), prefix(1) = 3 of total 6 (two
    repeats: decode_core's one-branch test for a model that repeats) and prefix(4) = 4 of total 8 (the edge
    just past the window, found by the walk).  The reference takes the upper symbol there."""
    assert core.COMPILED is not None
    hold, line = b"\xff\xff\x00\x00", b"\x7f\xff\x00\x00"
    counts = [1 + repeats] + [1] * (n - 1)
    assert 2 * sum(counts[:symbol]) == sum(counts)  # on the line, by construction
    answers = []
    for coder, model in ((arith.decode_segment, models.FenwickModel(n)), (core.COMPILED.decode_segment, None)):
        model = model or core.COMPILED.Model(n)
        for _ in range(repeats):
            assert coder(hold, 32, 0, [model])[0] == [0]
        answers.append((coder(line, 32, 0, [model]), model.total, model.freq))
    assert answers[0] == answers[1]
    assert answers[0][0][0] == [symbol]


@needs_compiled
def test_an_empty_interval_is_refused_alike() -> None:
    """A model of MAX_FREQUENCY symbols halves only when its total equals MAX_FREQUENCY ([VE] update), so
    after its first halving the total grows past the coder's shortest length and a symbol's interval can
    come out empty: no stream has such a model (an I range has at most 3,721 symbols), but the API builds one.
    Both coders refuse the symbol with the same UsageError (the C one had shifted by a negative count there),
    the symbols before it counted alike."""
    assert core.COMPILED is not None
    rng = random.Random(21)
    symbols = [rng.randrange(MAX_FREQUENCY) for _ in range(20_000)]
    got = []
    for coder, model in (
        (arith.encode_segment, models.FenwickModel(MAX_FREQUENCY)),
        (core.COMPILED.encode_segment, core.COMPILED.Model(MAX_FREQUENCY)),
    ):
        got.append((outcome(functools.partial(coder, [model] * len(symbols), symbols)), model.total, model.freq))
    assert got[0] == got[1]
    (kind, (error, message, _, _)), total, _ = got[0]
    assert kind == "error" and error is UsageError and "interval is empty" in message
    assert MAX_FREQUENCY < total < MAX_FREQUENCY + len(symbols)  # refused part-way, not at once


@needs_compiled
def test_models_agree_through_halving() -> None:
    """Thousands of updates (several halvings at MAX_FREQUENCY) on both models; every query agrees."""
    assert core.COMPILED is not None
    rng = random.Random(3)
    for n in (1, 2, 7, 64, 121, 601, 3721):
        py, c = _model_pair(n)
        for step in range(40_000 if n < 1000 else 20_000):
            s = min(int(rng.expovariate(0.3)), n - 1) if step % 3 else rng.randrange(n)
            if step % 2:
                assert c.code(s) == py.code(s)
            else:
                cum = py.total - 1 - py.bounds(s)[0] if rng.random() < 0.5 else rng.randrange(py.total)
                assert c.decode(cum) == py.decode(cum)
            if step % 997 == 0:
                assert c.cumul_list() == py.cumul_list()
                assert c.total == py.total
                assert c.find_bounds(0) == py.find_bounds(0)
                assert c.bounds(n - 1) == py.bounds(n - 1)


@needs_compiled
@settings(max_examples=150, deadline=None)
@given(
    n=st.sampled_from((1, 2, 3, 9, 10, 17, 121, 601, 3721, MAX_FREQUENCY)) | st.integers(1, 800),
    steps=st.lists(st.integers(-12, 12) | st.integers(-20_000, 20_000), min_size=1, max_size=400),
    edges=st.lists(st.sampled_from(("low", "high", "any")), min_size=400, max_size=400),
    warm=st.integers(0, 40_000),
)
def test_models_agree_walking_from_the_last_symbol(n: int, steps: list[int], edges: list[str], warm: int) -> None:
    """The compiled Model walks from the last symbol to a near one (up to its walk limit, 8) and takes its
    block sums beyond: symbols a few steps up and down, across the limit, against both ends and far away,
    after counts skewed by `warm` updates (halvings among them), with updates of other symbols between; decoded at the low and high end of each
    symbol's interval, where a walk stopping one early or late would show."""
    py, c = _model_pair(n)
    rng = random.Random(warm)
    for _ in range(warm % 20_000):
        s = min(int(rng.expovariate(0.5)), n - 1)
        py.update(s)
        c.update(s)
    s = n // 2
    for k, (step, edge) in enumerate(zip(steps, edges)):
        s = min(max(s + step, 0), n - 1)
        if k % 7 == 3:  # a count changed away from the walk, below or above the last symbol
            other = rng.randrange(n)
            py.update(other)
            c.update(other)
        if k % 2:
            assert c.code(s) == py.code(s)
        else:
            low, high = py.bounds(s)  # cumul[s + 1] <= cum < cumul[s]
            cum = {"low": low, "high": high - 1, "any": rng.randrange(low, high)}[edge]
            got = c.decode(cum)
            assert got == py.decode(cum) and got[0] == s  # the count lies in s's interval: s decodes
    assert c.cumul_list() == py.cumul_list()
    assert (c.total, c.freq) == (py.total, py.freq)


@needs_compiled
def test_the_coder_divides_exactly_without_dividing() -> None:
    """The C coder divides by a model's total and by the register length through tables of reciprocals
    (Lemire, Kaser and Kurz 2019): every divisor it can meet, at the dividends where a reciprocal one off
    would first give a wrong quotient (each of the two tables planted one off at one divisor fails this)."""
    assert core.COMPILED is not None
    assert core.COMPILED.division_misses() == []


@needs_compiled
def test_the_core_refuses_bad_fap_groups_and_keeps_its_own() -> None:
    """_configure takes the FAP groups (constants.GROUP_BOUNDS) only if they ascend from 0 to 68, all or none."""
    from mpeg4fa.bits import EndOfStream
    from mpeg4fa.codecs.fba.constants import GROUP_BOUNDS

    assert core.COMPILED is not None
    stream = encode_stream(FapTable(25, [[True] * 68] * 3, [[0] * 76] * 3)).data
    before = decode(stream)
    for bad in ((5, 5, 18, 30, 38, 42, 47, 50, 60, 64, 68), (0, 2, 18, 30, 38, 42, 47, 50, 60, 64, 67), (0,) * 11):
        with pytest.raises(ValueError, match="ascend from 0 to 68"):
            core.COMPILED._configure(EndOfStream, arith.StuffingError, UsageError, bad)
    assert decode(stream).table == before.table
    core.COMPILED._configure(EndOfStream, arith.StuffingError, UsageError, GROUP_BOUNDS)


@needs_compiled
def test_the_cores_records_are_left_out_of_the_cycle_collector() -> None:
    """The encoder keeps no Python object a segment or a compiled P plane (their bits and offsets are int64
    bytes), nor the decoder one a plane (its records are an int64 array and the time codes): the cycle
    collector scanned such objects all at every pass (a quarter of a typical VTTS encode)."""
    import gc
    from array import array

    from mpeg4fa.codecs.fba import EncoderOptions

    assert core.COMPILED is not None
    table = FapTable(25, [[True] * 68] * 40, [[0] * 10 + [(k * 7 + j) % 9 for j in range(66)] for k in range(40)])
    result = encode_stream(table, EncoderOptions(intra_period=15))
    held = [type(r) for r in gc.get_referents(result.segments) if not isinstance(r, type)]  # its class aside
    assert len(result.segments) == 120 and held == [array]
    decoded = decode(result.data)
    held = [type(r) for r in gc.get_referents(decoded.planes) if not isinstance(r, type)]
    assert len(decoded.planes) == 40 and sorted(held, key=str) == [array, dict]
    count, bits, ends, segments = core.COMPILED.encode_p_run(
        [], [], [], [], [core.COMPILED.Model(3)], [0], False, False, [[], []], [[], []], [[1], [2]],
        [(0, 0, 0), (0, 0, 0)], [0, 0], 10,
    )  # fmt: skip
    assert count == 2 and {type(bits), type(ends), type(segments)} == {bytes}
    # two planes of 4 header bits and one segment each
    assert array("q", ends)[0] > 4 and len(array("q", segments)) == 6 and array("q", segments)[0] == 4


@needs_compiled
def test_usage_errors_are_the_same() -> None:
    assert core.COMPILED is not None
    compiled = core.COMPILED
    for models_, symbols in (([3, 5], [1]), ([3], [3]), ([3], [-1]), ([4], [2**70]), ([70000], [69999]), ([0], [0])):
        py = outcome(lambda m=models_, s=symbols: arith.encode_segment(m, s))
        c = outcome(lambda m=models_, s=symbols: compiled.encode_segment(m, s))
        assert c == py
        assert py[0] == "error"
    # a uniform model the registers cannot code (an empty interval), decoding too
    for kind_of in (arith.decode_segment, compiled.decode_segment):
        with pytest.raises(UsageError, match=r"a uniform model has 1\.\.16384 symbols, got 20000"):
            kind_of(bytes(8), 64, 0, [20000])
    with pytest.raises(ValueError, match="at least one symbol"):
        core.COMPILED.Model(0)
    model = compiled.Model(4)
    with pytest.raises(TypeError, match="initialised again"):
        model.__init__(2)  # a coder in progress may hold it
    assert model.n == 4
    with pytest.raises(TypeError, match="never initialised"):
        compiled.decode_segment(bytes(8), 64, 0, [compiled.Model.__new__(compiled.Model)])
    with pytest.raises(TypeError):
        core.COMPILED.encode_segment([models.FenwickModel(3)], [1])


@needs_compiled
@settings(max_examples=200, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    fap_quant=st.sampled_from((0, 1, 2, 7, 31)),
    spread=st.sampled_from((2, 40, 2**31, 2**45)),
)
def test_p_levels_and_their_reconstruction_are_the_same(seed: int, fap_quant: int, spread: int) -> None:
    """The encoder's P quantiser and layout.apply_p_levels on both cores, values from tiny to past int32 and
    past what the C functions take: the same levels (or None), the same state, the same error."""
    from mpeg4fa.codecs.fba.encoder import _PLevels
    from mpeg4fa.codecs.fba.layout import ReconstructionError, apply_p_levels, layout_for
    from mpeg4fa.codecs.fba.quant import high_level_ranges, max_level

    rng = random.Random(seed)
    mask = [rng.random() < 0.6 for _ in range(68)]
    layout = layout_for(mask, fap_quant)
    hl_inter = high_level_ranges(fap_quant)[1]
    recon = [rng.randint(-spread, spread) for _ in range(76)]
    x = [r + rng.randint(-spread, spread) if rng.random() < 0.8 else r for r in recon]
    limit = max_level(fap_quant)
    vis = [rng.randint(-20, 20) for _ in layout.viseme_cols]
    expr = [rng.randint(-70, 70) for _ in layout.expression_cols]
    faps = [rng.randint(-2000, 2000) for _ in layout.low_cols]
    results = []
    for kind in ("pure", "compiled"):
        with core.using(kind):
            levels = _PLevels()(layout, list(x), list(recon), limit, hl_inter)
            state = list(recon)
            try:
                applied: object = apply_p_levels(layout, vis, expr, (1, 0, 1), faps, state)
            except ReconstructionError as e:
                applied = (str(e), e.column)
            results.append((levels, applied, state))
    assert results[1] == results[0]


@needs_compiled
def test_a_symbol_whose_index_changes_the_list_cannot_crash_the_encoder() -> None:
    """The C encoder reads each symbol afresh: a symbol whose __index__ empties the list ends in an error."""
    assert core.COMPILED is not None
    symbols: list[Any] = []

    class Shrinking:
        def __index__(self) -> int:
            symbols.clear()
            return 1

    symbols[:] = [Shrinking(), 1, 2]
    with pytest.raises(RuntimeError, match="changed"):
        core.COMPILED.encode_segment([3, 3, 3], symbols)


def test_offsets_out_of_a_model_fail_alike() -> None:
    """A level whose symbol (level - offset) leaves its model, and offsets of the wrong length: the same
    UsageError from both cores."""
    assert core.COMPILED is not None
    for levels, offsets in (([5, 9], [5, 5]), ([5, 3], [5, 5]), ([5, 6], [5]), ([2**40, 2], [2**40 + 1, 0])):
        outcomes = []
        for encode_with, model in (
            (arith.encode_segment, models.FenwickModel),
            (core.COMPILED.encode_segment, core.COMPILED.Model),
        ):
            try:
                outcomes.append(encode_with([model(4), 4], levels, None, offsets))
            except UsageError as e:
                outcomes.append(("UsageError", str(e)))
        assert outcomes[0] == outcomes[1], (levels, offsets)
        assert outcomes[0][0] == "UsageError"


def _random_rows(rng: random.Random, spread: int) -> Any:
    """Rows as the decoder keeps them: planes sharing mask tuples in runs, states, frames per plane.  The
    high-level selects and flags within their ranges (as the decoder's checks keep them); the blend and
    intensities anywhere in ``spread`` (clamped, or a table that takes them unclamped)."""
    from mpeg4fa.codecs.fba.planes import Rows
    from mpeg4fa.face.tables import HIGH_LEVEL_FIELDS

    rows = Rows()
    mask = tuple(rng.random() < 0.5 for _ in range(68))
    for plane in range(rng.randint(1, 40)):
        if rng.random() < 0.3:
            mask = tuple(rng.random() < rng.choice((0.1, 0.5, 0.9)) for _ in range(68))
        state = [rng.randint(-spread, spread) for _ in range(76)]
        for column, f in enumerate(HIGH_LEVEL_FIELDS):
            if not f.quantised:
                state[column] = rng.randint(f.i_min, f.i_max)
        rows.add(plane, rng.choice((0, 1, 1, 1, 2, 7)), mask, state)
    return rows


@needs_compiled
@settings(max_examples=150, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    spread=st.sampled_from((3, 70, 2**31 - 1, 2**31, 2**40)),
    unsent=st.sampled_from(("hold", "drop")),
    lr_copy=st.booleans(),
    clamp=st.booleans(),
)
def test_frames_from_planes_is_the_same_on_both_cores(
    seed: int, spread: int, unsent: Any, lr_copy: bool, clamp: bool
) -> None:
    """The per-plane states on the frame grid: held or dropped, LR-copied, clamped, planes covering 0 to 7
    frames, values from tiny to past int32 (where the C function hands back to numpy): the same table, or
    the same error."""
    from fractions import Fraction

    from mpeg4fa.codecs.fba.planes import frames_from_planes

    rows = _random_rows(random.Random(seed), spread)
    results = []
    for kind in ("pure", "compiled"):
        with core.using(kind):
            try:
                table = frames_from_planes(Fraction(25), rows, sum(rows.counts), unsent, lr_copy, clamp)
                results.append(("ok", table.mask.tobytes(), table.values.tobytes(), table.num_frames))
            except Mpeg4faError as e:
                results.append(("error", type(e), str(e)))
    assert results[1] == results[0]


@needs_compiled
def test_i_plane_body_takes_only_what_python_gives(monkeypatch: pytest.MonkeyPatch) -> None:
    """The compiled rest of an I plane (``i_plane_body``) on the arguments a decode gives it: the reference's
    state, else None with nothing changed where an input is not what Python gives (the reference path then
    reads the plane); tables that do not fit are a UsageError."""
    import copy

    from mpeg4fa.codecs.fba import stream_decoder

    assert core.COMPILED is not None
    body = core.COMPILED.i_plane_body
    calls: list[tuple[Any, ...]] = []
    monkeypatch.setattr(core, "i_plane_body", lambda *a: calls.append(copy.deepcopy(a)) or body(*a))
    table = FapTable(25, [[True] * 68] * 6, [[0] * 10 + [(k * 5 + j) % 40 - 20 for j in range(66)] for k in range(6)])
    data = encode_stream(table).data
    decoded = decode(data)
    with monkeypatch.context() as m:
        m.setattr(stream_decoder, "FAST_I_PLANES", False)
        assert decode(data) == decoded  # the reference path: the same result
    args = calls[0]
    got = body(*copy.deepcopy(args))
    assert got is not None and got[0] == decoded.planes[0].end and len(got[1]) == 66
    for position, bad in (
        (5, [[0] * 69] * 3),  # three code columns
        (5, [[0] * 68] * 4),  # a column too short
        (5, [[0.0] * 69] * 4),  # not ints
        (5, [[32] * 69] * 4),  # not 5-bit codes
        (5, [(0,) * 69] * 4),  # tuples: not the lists the plane's codes go into
        (9, [2**62] * 76),  # a state past what the core takes
        (10, [0] * 6),  # the P tables' lengths differ from the layout's
    ):
        changed = list(copy.deepcopy(args))
        changed[position] = bad
        codes, recon = copy.deepcopy(changed[5]), list(changed[9])
        assert body(*changed) is None, position
        assert changed[5] == codes and changed[9] == recon  # nothing changed
    for position, bad in ((3, bytes(271)), (6, bytes(16)), (6, bytes(23)), (2, -1)):
        changed = list(copy.deepcopy(args))
        changed[position] = bad
        with pytest.raises(UsageError):
            body(*changed)
    cut = list(copy.deepcopy(args))
    cut[1] = args[2] + 20  # the stream ends inside the FAP segment: the reference raises there
    codes = copy.deepcopy(cut[5])
    assert body(*cut) is None and cut[5] == codes


@needs_compiled
def test_frames_from_rows_takes_only_what_it_can_do() -> None:
    """Masks that are not tuples of 68 bools, a negative count, more frames than max_frames: NotImplemented
    (numpy's path runs); tables and lengths that do not fit: an error; nothing read past a buffer."""
    from array import array

    from mpeg4fa.codecs.fba.planes import _C_TABLES

    assert core.COMPILED is not None
    run = core.COMPILED.frames_from_rows
    state = array("q", range(76))
    good = (True,) * 68
    assert run(state, [good], [2], *_C_TABLES, True, True, True, 10) is not NotImplemented
    for masks, counts, max_frames in (
        ([[True] * 68], [1], 10),
        ([(True,) * 67], [1], 10),
        ([(1,) * 68], [1], 10),
        ([good], [-1], 10),
        ([good], [11], 10),
        ([good], [2**70], 10),
    ):
        assert run(state, masks, counts, *_C_TABLES, True, False, False, max_frames) is NotImplemented
    field_fap, lr, clamped = _C_TABLES
    for tables in ((field_fap[:-1], lr, clamped), (field_fap, lr[:-1], clamped), (bytes([68] * 76), lr, clamped)):
        with pytest.raises(UsageError, match="bad tables"):
            run(state, [good], [1], *tables, True, False, False, 10)
    with pytest.raises(UsageError, match="lengths differ"):
        run(state, [good, good], [1, 1], *_C_TABLES, True, False, False, 10)
    with pytest.raises(UsageError, match="lengths differ"):
        run(state[:-1], [good], [1], *_C_TABLES, True, False, False, 10)
