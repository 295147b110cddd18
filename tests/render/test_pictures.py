"""Pictures: deterministic bytes, no metadata, frame plans, GIF/APNG structure, sheets, MP4 via ffmpeg."""

from __future__ import annotations

import io
import shutil
import struct
from fractions import Fraction

import pytest

pytest.importorskip("PIL")

from PIL import Image

from mpeg4fa.render import animate
from mpeg4fa.render.deform import deform
from mpeg4fa.render.draw import draw_pose
from mpeg4fa.render.sheet import contact_sheet
from mpeg4fa.speech import wav_bytes
from mpeg4fa.table.fap_table import FapTable


def _chunks(png: bytes) -> list[bytes]:
    out, at = [], 8
    while at < len(png):
        (length,) = struct.unpack(">I", png[at : at + 4])
        out.append(png[at + 4 : at + 8])
        at += 12 + length
    return out


def _table(frames: int = 12) -> FapTable:
    return FapTable.from_frames(
        25, [{3: 40 * k, 19: 80 * k, 2: (1, min(63, 6 * k), 0, 0, 0, 0)} for k in range(frames)]
    )


def test_the_same_frame_gives_the_same_bytes() -> None:
    faps = {3: 300, 12: 150, 13: 150, 49: 8000}
    first = animate.png_bytes(draw_pose(deform(faps), 96))
    second = animate.png_bytes(draw_pose(deform(faps), 96))
    assert first == second
    assert _chunks(first) == [b"IHDR", b"IDAT", b"IEND"]  # no tIME, no text
    assert first != animate.png_bytes(draw_pose(deform({}), 96))
    assert Image.open(io.BytesIO(first)).size == (96, 96)


def test_frame_plan_and_durations() -> None:
    table = FapTable.empty(25, 10)
    plan = animate.plan_frames(table, Fraction(25, 2))
    assert plan.indices == (0, 2, 4, 6, 8) and plan.fps == Fraction(25, 2)
    assert plan.durations(100) == [8] * 5
    ntsc = animate.plan_frames(FapTable.empty(Fraction(30000, 1001), 300), Fraction(25))
    assert ntsc.fps == Fraction(15000, 1001)
    cs = ntsc.durations(100)
    assert set(cs) <= {6, 7} and sum(cs) == round(Fraction(150 * 1001, 15000) * 100)  # no drift
    assert animate.plan_frames(table, None).indices == tuple(range(10))


def test_gif_is_deterministic_and_timed() -> None:
    table = _table()
    data = animate.gif_bytes(table, 64, Fraction(25))
    assert data == animate.gif_bytes(table, 64, Fraction(25))
    im = Image.open(io.BytesIO(data))
    assert data[:6] == b"GIF89a" and im.info.get("loop") == 0
    total = 0
    for k in range(getattr(im, "n_frames", 1)):
        im.seek(k)
        total += im.info["duration"]
    assert total == 12 * 40


def test_apng_is_animated() -> None:
    data = animate.apng_bytes(_table(6), 48, Fraction(25))
    assert data == animate.apng_bytes(_table(6), 48, Fraction(25))
    im = Image.open(io.BytesIO(data))
    assert im.format == "PNG" and getattr(im, "is_animated", False) and getattr(im, "n_frames", 1) == 6
    assert b"tIME" not in _chunks(data)


def test_progress_counts_frames() -> None:
    seen: list[tuple[int, int]] = []
    list(animate.render_frames(_table(5), 32, progress=lambda d, n: seen.append((d, n))))
    assert seen == [(k, 5) for k in range(1, 6)]


def test_held_frames_reuse_the_picture() -> None:
    frames = list(animate.render_frames(FapTable.empty(25, 4), 32))
    assert all(f is frames[0] for f in frames)


def test_contact_sheets() -> None:
    visemes = contact_sheet("visemes", 64)
    assert visemes.size[0] == 5 * 64 and visemes.size[1] > 3 * 64  # 15 cells (sil + 14), label strips
    expressions = contact_sheet("expressions", 64)
    assert expressions.size[0] == 3 * 64 and expressions.size[1] > 2 * 64
    assert animate.png_bytes(expressions) == animate.png_bytes(contact_sheet("expressions", 64))


def test_empty_table_is_a_usage_error() -> None:
    from mpeg4fa.errors import UsageError

    with pytest.raises(UsageError):
        animate.gif_bytes(FapTable.empty(25, 0), 32)


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="needs ffmpeg")
def test_mp4_has_video_and_sound() -> None:
    wav = wav_bytes(bytes(2 * 16000 // 2), 16000)  # 0.5 s of silence
    data = animate.mp4_bytes(_table(12), 64, wav)
    assert data[4:8] == b"ftyp" and b"mdat" in data
    assert b"soun" in data and b"vide" in data  # the handler types of both tracks


def test_mp4_without_ffmpeg_says_so(monkeypatch: pytest.MonkeyPatch) -> None:
    from mpeg4fa.errors import UsageError

    monkeypatch.setattr(animate, "find_ffmpeg", lambda: None)
    with pytest.raises(UsageError, match="needs ffmpeg"):
        animate.mp4_bytes(_table(2), 64, None)
