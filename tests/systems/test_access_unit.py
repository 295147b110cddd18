"""AccessUnit: validation, exact rescaling, and exact interleaving across time bases."""

from __future__ import annotations

from fractions import Fraction

import pytest

from mpeg4fa.errors import UsageError
from mpeg4fa.systems import AccessUnit, interleave

from .support import MS, NTSC_FRAME, fba_units, timeline_units, ttsi_units


def test_fields_and_seconds() -> None:
    au = AccessUnit("fba", 3, 3, 1, NTSC_FRAME, True, bytearray(b"ab"))  # type: ignore[arg-type]
    assert au.payload == b"ab" and isinstance(au.payload, bytes)
    assert au.dts_seconds == Fraction(3003, 30000) and au.duration_seconds == Fraction(1001, 30000)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"stream": "aac"},
        {"stream": "timelines"},
        {"dts": -1},
        {"cts": 1.5},
        {"duration": True},
        {"time_base": Fraction(0)},
        {"time_base": 0.001},
        {"payload": "text"},
    ],
)
def test_bad_fields_are_usage_errors(kwargs: dict[str, object]) -> None:
    fields: dict[str, object] = {
        "stream": "ttsi",
        "dts": 0,
        "cts": 0,
        "duration": 1,
        "time_base": MS,
        "random_access": True,
        "payload": b"",
    }
    fields.update(kwargs)
    with pytest.raises(UsageError):
        AccessUnit(**fields)  # type: ignore[arg-type]


def test_rescale_is_exact_or_refused() -> None:
    au = AccessUnit("fba", 2, 3, 1, NTSC_FRAME, False, b"x")
    fine = au.rescale(Fraction(1, 30000))
    assert (fine.dts, fine.cts, fine.duration) == (2002, 3003, 1001)
    assert fine.rescale(NTSC_FRAME) == au
    with pytest.raises(UsageError, match="whole number"):
        au.rescale(MS)  # 1001/30000 s is 33.3666... ms


def test_interleave_orders_by_exact_time_then_stream() -> None:
    ttsi = ttsi_units([1001, 1000])  # at 0 ms and 1001 ms
    fba = fba_units(40)  # frame 30 is at 1001 ms exactly, frame 31 at 1034.3 ms
    order = interleave([ttsi, fba])
    assert len(order) == 42
    times = [au.dts_seconds for au in order]
    assert times == sorted(times)
    at_1001 = [au.stream for au in order if au.dts_seconds == Fraction(1001, 1000)]
    assert at_1001 == ["fba", "ttsi"]  # ties: by stream name
    assert order[0].stream == "fba" and order[1].stream == "ttsi"


def test_interleave_three_streams() -> None:
    ttsi = ttsi_units([50, 50])  # at 0 and 50 ms
    timeline = timeline_units([30, 70])  # at 0 and 30 ms
    fba = fba_units(3)  # at 0, 33.37 and 66.73 ms
    order = interleave([ttsi, fba, timeline])
    # At 0 s the names order the three: the sentence's timeline comes before the sentence itself.
    assert order == [fba[0], timeline[0], ttsi[0], timeline[1], fba[1], ttsi[1], fba[2]]
    assert interleave([timeline, ttsi, fba]) == order  # the order of the tracks does not matter
    assert interleave([timeline]) == timeline


def test_timeline_units_are_access_units() -> None:
    au = AccessUnit("timeline", 1200, 1200, 800, MS, True, b"m4ft payload")
    assert au.rescale(Fraction(1, 16000)).dts == 19200 and au.duration_seconds == Fraction(4, 5)
