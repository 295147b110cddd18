"""Hand-made decoder configs and access units for the systems tests (the real codecs supply real ones)."""

from __future__ import annotations

from fractions import Fraction

from hypothesis import strategies as st

from mpeg4fa.bits import BitWriter
from mpeg4fa.systems import AccessUnit, StreamKind, TrackSpec

MS = Fraction(1, 1000)
NTSC_FRAME = Fraction(1001, 30000)  # one tick per plane at 29.97 planes per second
NTSC_TICK = Fraction(1, 30000)


def ttsi_config(sfi: int = 8, channels: int = 1, sequence_id: int = 1, language: int = 0x0656E) -> bytes:
    """AudioSpecificConfig per ttsi.md 1.1: AOT 12 (5), samplingFrequencyIndex (4), channelConfiguration (4),
    then TTS_Sequence: TTS_Sequence_ID (5), Language_Code (18), seven enable flags (all 0); zero-padded."""
    w = BitWriter()
    w.write_u(12, 5)
    w.write_u(sfi, 4)
    w.write_u(channels, 4)
    w.write_u(sequence_id, 5)
    w.write_u(language, 18)
    w.write_u(0, 7)
    return w.getvalue()


TTSI_DSI = ttsi_config()
assert TTSI_DSI == bytes.fromhex("640846 56e000")  # the example of ttsi.md 1.1

# visual_object_sequence_start_code + profile_and_level_indication 0x61 (Simple Face Animation L1), then
# visual_object_start_code + is_visual_object_identifier 0, visual_object_type 0100, next_start_code() 0 11.
FBA_DSI = bytes.fromhex("000001b0 61 000001b5 23")


# The private timeline stream: the systems layer reads only its magic, so any payload will do here.
TIMELINE_DSI = b"m4ft\x01"


def fba_plane(k: int, size: int = 8) -> bytes:
    """Plane k: the first opens with fba_object_start_code, the others with the plane start code."""
    start = b"\x00\x00\x01\xba" if k == 0 else b"\x00\x00\x01\xbb"
    return start + bytes((k + i) % 256 for i in range(size))


def ttsi_units(durations: list[int], sizes: list[int] | None = None) -> list[AccessUnit]:
    units = []
    t = 0
    for i, d in enumerate(durations):
        size = sizes[i] if sizes is not None else 20 + i
        units.append(AccessUnit("ttsi", t, t, d, MS, True, bytes((i + j) % 251 for j in range(size))))
        t += d
    return units


def timeline_units(durations: list[int]) -> list[AccessUnit]:
    """One unit per sentence on a 1 ms clock, each payload distinct from every TTSI and FBA payload."""
    units = []
    t = 0
    for i, d in enumerate(durations):
        payload = b"TL" + bytes([i]) + bytes((7 * i + j) % 256 for j in range(5 + 3 * i))
        units.append(AccessUnit("timeline", t, t, d, MS, True, payload))
        t += d
    return units


def fba_units(count: int, every: int = 10, size: int = 8) -> list[AccessUnit]:
    return [AccessUnit("fba", k, k, 1, NTSC_FRAME, k % every == 0, fba_plane(k, size)) for k in range(count)]


def two_tracks(ttsi: list[AccessUnit], fba: list[AccessUnit]) -> list[TrackSpec]:
    return [TrackSpec("ttsi", 1, TTSI_DSI, ttsi), TrackSpec("fba", 2, FBA_DSI, fba)]


def three_tracks(ttsi: list[AccessUnit], fba: list[AccessUnit], timeline: list[AccessUnit]) -> list[TrackSpec]:
    return [*two_tracks(ttsi, fba), TrackSpec("timeline", 3, TIMELINE_DSI, timeline)]


@st.composite
def unit_lists(draw: st.DrawFn, kind: StreamKind, max_units: int = 12) -> list[AccessUnit]:
    """Back-to-back units from dts 0: random payloads (0..2000 bytes), durations, RAP flags, CTS offsets."""
    n = draw(st.integers(1 if kind == "fba" else 0, max_units))
    units = []
    t = 0
    for _ in range(n):
        payload = draw(st.binary(min_size=0, max_size=2000))
        if kind in ("ttsi", "timeline"):
            duration = draw(st.integers(1, 5000))
            units.append(AccessUnit(kind, t, t, duration, MS, draw(st.booleans()), payload))
        else:
            duration = 1001 * draw(st.integers(1, 4))
            offset = 1001 * draw(st.integers(0, 2))
            units.append(AccessUnit("fba", t, t + offset, duration, NTSC_TICK, draw(st.booleans()), payload))
        t += duration
    return units
