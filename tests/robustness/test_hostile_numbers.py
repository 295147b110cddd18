"""Numbers from text: exponent forms, huge and tiny, in every reader and option that reads a number.

``Fraction("1e100000000")`` builds an integer of 10^8 digits (minutes), ``1e-5000`` used to be accepted and
then broke whatever printed it, and a JSON integer of 5000 digits raises ValueError.  Every such number is
now refused by the bounded grammar of :mod:`mpeg4fa.numtext`, with the file and the line or field.  The
command-line cases run in one subprocess under ``RLIMIT_CPU`` (a hang is killed and fails the test) and
``RLIMIT_AS``; nothing is timed.
"""

from __future__ import annotations

import json
import textwrap
from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import pytest

from mpeg4fa.errors import InputError, UsageError
from mpeg4fa.interop.importers import import_timing
from mpeg4fa.numtext import MAX_DIGITS, MAX_EXPONENT, NumberError, load_json, parse_integer, parse_number
from mpeg4fa.table.fap_table import parse_fps
from mpeg4fa.table.io import read_table_bytes
from mpeg4fa.timing.timeline import timeline_from_json
from mpeg4fa.vtts.decoder import demux
from mpeg4fa.vtts.encoder import VttsOptions, encode_script, flexmux_bytes, mp4_bytes
from mpeg4fa.vtts.params import VttsParams

from .forked_cli import run_script
from .readers import small_script, small_timeline

HUGE = "1e100000000"  # 10^8 digits as an integer
TINY = "1e-5000"  # 5000 digits in the denominator
LONG_INT = "1" + "0" * 5000  # past Python's 4300-digit int() limit


# -- the grammar ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("25", Fraction(25)),
        ("-3", Fraction(-3)),
        ("+2.5e3", Fraction(2500)),
        ("29.97", Fraction(2997, 100)),
        (".5", Fraction(1, 2)),
        ("1.", Fraction(1)),
        ("1E-2", Fraction(1, 100)),
        (f"1e{MAX_EXPONENT}", Fraction(10**MAX_EXPONENT)),
        (f"1e-{MAX_EXPONENT}", Fraction(1, 10**MAX_EXPONENT)),
        ("9" * MAX_DIGITS, Fraction(int("9" * MAX_DIGITS))),
        ("30000/1001", Fraction(30000, 1001)),
        ("30000 / 1001", Fraction(30000, 1001)),
    ],
)
def test_the_grammar_reads_plain_numbers_exactly(text: str, value: Fraction) -> None:
    assert parse_number(text, rational=True) == value


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        (HUGE, "exponent is out of range"),
        (TINY, "exponent is out of range"),
        (f"1e{MAX_EXPONENT + 1}", "exponent is out of range"),
        ("1e" + "9" * 4400, "characters"),
        ("9" * (MAX_DIGITS + 1), f"more than {MAX_DIGITS} digits"),
        ("0." + "0" * 10_000_000 + "1", "characters"),
        ("1/0", "denominator 0"),
        ("1/" + "9" * (MAX_DIGITS + 1), "digits"),
        ("1_000", "expected a number"),
        ("٢٥", "expected a number"),  # Arabic-Indic digits: int() reads them, the grammar does not
        ("inf", "expected a number"),
        ("nan", "expected a number"),
        ("0x10", "expected a number"),
        ("", "expected a number"),
        (".", "expected a number"),
        ("e5", "expected a number"),
    ],
)
def test_the_grammar_refuses_unbounded_and_foreign_numbers(text: str, reason: str) -> None:
    with pytest.raises(NumberError, match=reason):
        parse_number(text, rational=True)


def test_plain_decimals_and_integers() -> None:
    with pytest.raises(NumberError, match="without an exponent"):
        parse_number("1e2", exponent=False)
    with pytest.raises(NumberError, match="N/D"):
        parse_number("1/2/3", rational=True)
    assert parse_integer("-0012") == -12
    with pytest.raises(NumberError, match="more than 18 digits"):
        parse_integer("9" * 19, max_digits=18)
    for bad in ("1.0", "1e3", "", "+", "٣"):
        with pytest.raises(NumberError, match="whole number"):
            parse_integer(bad)


def test_json_numbers_are_bounded_and_located() -> None:
    assert load_json("[1.5, 2e3, 7]", floats="fraction") == [Fraction(3, 2), Fraction(2000), 7]
    for doc, where, token in [
        ('{"a": [1,\n  ' + HUGE + "]}", (2, 3), HUGE),
        ('{"s": "1e-5000 in a string",\n "x": ' + TINY + "}", (2, 7), TINY),
        ('{"n":\n ' + LONG_INT + "}", (2, 2), LONG_INT),
        ('[1, "NaN", NaN]', (1, 12), "NaN"),
        ("[-Infinity]", (1, 2), "-Infinity"),
    ]:
        with pytest.raises(NumberError) as info:
            load_json(doc)
        assert (info.value.line, info.value.column, info.value.text) == (*where, token)


# -- frame rates in the table formats -----------------------------------------------------------------

MASK_1 = " ".join(["0"] * 67 + ["1"])  # only FAP 68


def _fap(header: str, comment: str = "") -> bytes:
    return (header + "\n" + comment + MASK_1 + "\n0 5\n").encode()


def _csv(rate: str) -> bytes:
    return f"# mpeg4fa fap table, fps={rate}\nframe\n".encode()


def _json(rate: str) -> bytes:
    return (
        '{"format": "mpeg4fa-fap-table", "version": 1,\n "fps": ' + rate + ', "num_frames": 0, "frames": []}'
    ).encode()


@pytest.mark.parametrize("rate", [HUGE, TINY, "1e41", "1" * 50])
@pytest.mark.parametrize(
    ("fmt", "make", "line", "column"),
    [
        ("fap", lambda r: _fap(f"2.1 x {r} 1"), 1, 7),
        ("fap", lambda r: _fap(r), 1, 1),  # a header of the rate alone
        ("fap", lambda r: _fap("2.1 x 25 1", f"# fps={r}\n"), 2, 1),
        ("csv", _csv, 1, 26),
        ("json", lambda r: _json(json.dumps(r)), None, None),  # a string: its JSON path
        ("json", _json, 2, 9),  # a number: its line and column
    ],
)
def test_a_table_frame_rate_in_exponent_form_is_refused_where_it_is(
    fmt: str, make: object, line: int | None, column: int | None, rate: str
) -> None:
    data = make(rate)  # type: ignore[operator]
    with pytest.raises(InputError) as info:
        read_table_bytes(data, fmt, f"t.{fmt}")
    e = info.value
    assert e.source == f"t.{fmt}"
    if line is None:
        assert e.message.startswith("fps: ")
    elif not (fmt == "json" and rate == "1" * 50):  # an integer of 50 digits is JSON: out of range, not refused
        assert (e.line, e.column) == (line, column), e
    assert "Traceback" not in str(e)


def test_a_long_json_integer_in_a_table_is_located() -> None:
    doc = _json("25").replace(b'"frames": []', b'"frames": [{"open_jaw":\n ' + LONG_INT.encode() + b"}]")
    with pytest.raises(InputError, match="more than 4300 digits") as info:
        read_table_bytes(doc.replace(b'"num_frames": 0', b'"num_frames": 1'), "json", "t.json")
    assert (info.value.source, info.value.line, info.value.column) == ("t.json", 3, 2)


@pytest.mark.parametrize("rate", [HUGE, TINY])
def test_parse_fps_refuses_exponent_forms_quickly(rate: str) -> None:
    with pytest.raises(UsageError, match="exponent is out of range"):
        parse_fps(rate)
    assert parse_fps("2.997e1") == Fraction(30000, 1001)  # an exponent in range, NTSC as before


# -- the m4fa parameters, alone and carried in MP4 and FlexMux ------------------------------------------

PARAMS = VttsParams().to_bytes()


@pytest.mark.parametrize("number", [HUGE, TINY])
@pytest.mark.parametrize(
    "patch",
    [
        lambda n: PARAMS.replace(b'"fps":"25"', b'"fps":"' + n + b'"'),
        lambda n: PARAMS.replace(b'"lambda":null', b'"lambda":"' + n + b'"'),
        lambda n: PARAMS.replace(b'"lambda":null', b'"lambda":' + n),
        lambda n: PARAMS.replace(b'"anticipation_ms":80', b'"anticipation_ms":' + n),
        lambda n: PARAMS.replace(b'"weights":[', b'"weights":[' + n + b","),
    ],
)
def test_m4fa_numbers_in_exponent_form(patch: object, number: str) -> None:
    doc = patch(number.encode())  # type: ignore[operator]
    assert doc != PARAMS
    with pytest.raises(InputError, match="m4fa parameters") as info:
        VttsParams.from_bytes(doc, "f.mp4")
    assert info.value.source == "f.mp4"


def test_m4fa_long_integer_is_located() -> None:
    doc = PARAMS.replace(b'"carryover_ms":60', b'"carryover_ms":' + LONG_INT.encode())
    with pytest.raises(InputError, match=r"line 1, column \d+: more than 4300 digits"):
        VttsParams.from_bytes(doc, "f.mp4")


class _RawParams:
    """Stands for VttsParams in an Encoded: the container carries these bytes as its m4fa user data."""

    def __init__(self, raw: bytes) -> None:
        self.raw = raw

    def to_bytes(self) -> bytes:
        return self.raw


def containers(raw: bytes) -> dict[str, bytes]:
    script = small_script()
    encoded = encode_script(script, VttsOptions(), timeline=small_timeline(script))
    hostile = replace(encoded, params=_RawParams(raw))  # type: ignore[arg-type]
    return {"mp4": mp4_bytes(hostile), "m4fx": flexmux_bytes(hostile)}


@pytest.mark.parametrize("number", [HUGE, TINY])
def test_m4fa_in_mp4_and_flexmux(number: str) -> None:
    raw = PARAMS.replace(b'"fps":"25"', b'"fps":"' + number.encode() + b'"')
    for ext, data in containers(raw).items():
        with pytest.raises(InputError, match="m4fa parameters") as info:
            demux(data, f"f.{ext}")
        assert info.value.source == f"f.{ext}"


# -- JSON of the timelines and the importers -----------------------------------------------------------


@pytest.mark.parametrize("number", [HUGE, TINY, LONG_INT])
def test_timeline_numbers(number: str) -> None:
    with pytest.raises(InputError, match="not JSON mpeg4fa reads") as info:
        timeline_from_json('{"format": "mpeg4fa-timing", "version": 1,\n "duration_ms": ' + number + "}", "t.json")
    assert (info.value.source, info.value.line, info.value.column) == ("t.json", 2, 17)


@pytest.mark.parametrize("number", [HUGE, TINY, LONG_INT])
@pytest.mark.parametrize(
    ("fmt", "doc", "line"),
    [
        ("polly", '{"time":0,"type":"viseme","value":"p"}\n{"time":N,"type":"viseme","value":"p"}\n', 2),
        ("rhubarb", '{"mouthCues": [\n{"start": 0, "end": N, "value": "A"}]}', 2),
        ("azure", '[{"AudioOffset": N, "VisemeId": 1}]', 1),
    ],
)
def test_importer_numbers(fmt: str, doc: str, line: int, number: str) -> None:
    with pytest.raises(InputError) as info:
        import_timing(fmt, doc.replace("N", number), source=f"x.{fmt}")
    assert (info.value.source, info.value.line) == (f"x.{fmt}", line), info.value


def test_importer_text_numbers_stay_plain_decimals() -> None:
    with pytest.raises(InputError, match="number") as info:
        import_timing("mbrola", f"; m\na {HUGE}\n", source="x.pho")
    assert (info.value.source, info.value.line) == ("x.pho", 2)


# -- the command line, in a subprocess with a CPU-time limit ------------------------------------------

_RUNNER = textwrap.dedent(
    """
    import io, json, resource, sys
    from contextlib import redirect_stderr
    from mpeg4fa.cli import main
    resource.setrlimit(resource.RLIMIT_CPU, (60, 60))  # a hang dies of SIGXCPU: no exit line, the test fails
    resource.setrlimit(resource.RLIMIT_AS, (2 << 30, resource.getrlimit(resource.RLIMIT_AS)[1]))
    for argv in json.loads(sys.argv[1]):
        err = io.StringIO()
        with redirect_stderr(err):
            try:
                code = main(argv)
            except BaseException as e:  # anything escaping main() is a failure, reported as such
                code = f"escaped {type(e).__name__}: {e}"
        print(json.dumps({"argv": argv, "exit": code, "stderr": err.getvalue()}), flush=True)
    """
)


def run_cli(cases: list[list[str]], cwd: Path) -> list[dict[str, object]]:
    return run_script(_RUNNER, cases, cwd)


def test_the_command_line_refuses_exponent_forms(tmp_path: Path) -> None:
    (tmp_path / "huge.fap").write_bytes(_fap(f"2.1 x {HUGE} 1"))
    (tmp_path / "tiny.json").write_bytes(_json(json.dumps(TINY)))
    (tmp_path / "huge.csv").write_bytes(_csv(HUGE))
    (tmp_path / "ok.json").write_bytes(_json('"25"'))
    (tmp_path / "s.txt").write_text("Hi there.\n")
    (tmp_path / "t.json").write_text('{"format": "mpeg4fa-timing", "version": 1, "duration_ms": 400}')
    raw = PARAMS.replace(b'"lambda":null', b'"lambda":"' + HUGE.encode() + b'"')
    for ext, data in containers(raw).items():
        (tmp_path / f"c.{ext}").write_bytes(data)
    animate = ["animate", "s.txt", "--timing", "t.json", "-o", "o.fap"]
    cases: list[tuple[list[str], int, str]] = [
        (["convert", "huge.fap", "-o", "o.csv"], 1, "huge.fap:1:7: "),
        (["convert", "tiny.json", "-o", "o.csv"], 1, "tiny.json: fps: "),
        (["convert", "huge.csv", "-o", "o.fap"], 1, "huge.csv:1:26: "),
        (["convert", "ok.json", "-o", "o.csv", "--fps", HUGE], 2, "--fps"),
        (["convert", "ok.json", "-o", "o.csv", "--fps", TINY], 2, "--fps"),
        (["decode", "c.mp4", "-o", "o.fap", "--fps", TINY], 2, "--fps"),
        (["decode", "c.mp4", "-o", "o.fap"], 1, "c.mp4"),
        (["decode", "c.m4fx", "--path", "vtts", "--no-speech", "-o", "o.fap"], 1, "c.m4fx"),
        ([*animate, "--fps", HUGE], 2, "--fps"),
        ([*animate, "--lambda", HUGE], 2, "--lambda"),
        ([*animate, "--lambda", TINY], 2, "--lambda"),
        ([*animate, "--lambda", "1e9"], 2, "--lambda"),  # in range for the grammar, not for the curves
        ([*animate, "--anticipation-ms", LONG_INT], 2, "--anticipation-ms"),
        ([*animate, "--min-hold-ms", "1e3"], 2, "--min-hold-ms"),
        ([*animate, "--fps", "2.5e1", "--lambda", "1/2", "--transition", "logistic"], 0, ""),
    ]
    rows = run_cli([argv for argv, _, _ in cases], tmp_path)
    for (argv, code, where), row in zip(cases, rows):
        err = str(row["stderr"])
        assert row["exit"] == code, (argv, row)
        assert "Traceback" not in err, (argv, err)
        if code:
            first = err.splitlines()[0] if code == 1 else err.splitlines()[-1]
            assert where in first, (argv, err)
        if code == 1:
            assert first.startswith("mpeg4fa: "), (argv, err)


@pytest.mark.parametrize("number", [HUGE, TINY, LONG_INT])
def test_suite_numbers(tmp_path: Path, number: str) -> None:
    from mpeg4fa.conformance import load_suite

    suite = tmp_path / "s.json"
    suite.write_text('{"name": "s",\n "test_vectors": [], "version": ' + number + "}")
    with pytest.raises(InputError, match="not a conformance suite") as info:
        load_suite(suite)
    assert (info.value.source, info.value.line, info.value.column) == (str(suite), 2, 33)
