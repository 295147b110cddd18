"""``render IN -o face.html``: the page is self-contained, and Chromium draws what the Python renderer draws.

Without a browser: no URL, no external script, style or font; the table and the speech are in the page; the
same input gives the same bytes; the CLI writes it from a table (+ ``--audio``) and from a script.

With headless Chromium (Debian's ``chromium``; skipped, naming it, where it is absent): the page is loaded
from ``file://`` at chosen moments (``#t=...``), screenshotted, and each screenshot is compared with the
Python renderer's PNG of the same frame (``TOLERANCE``, spec_notes.md "The browser player"); the page must
report itself ready with no error and nothing on the console; a wrong frame must fail the comparison.
"""

from __future__ import annotations

import base64
import json
import re
import shutil
import subprocess
from fractions import Fraction
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest

pytest.importorskip("PIL")

from mpeg4fa.cli import EXIT_OK, EXIT_USAGE, main
from mpeg4fa.render import animate
from mpeg4fa.render.draw import Image
from mpeg4fa.render.html import Transcript, player_html
from mpeg4fa.speech.wav import wav_header
from mpeg4fa.table.fap_table import FapTable
from mpeg4fa.table.io import write_table

ROOT = Path(__file__).resolve().parents[2]
SCRIPT, TIMING = ROOT / "examples" / "figure6.txt", ROOT / "examples" / "figure6.timing.json"
SIZE = 256
CHROMIUM = shutil.which("chromium")
TOLERANCE = {"mean": 1.5, "unmatched": 0.0025}
"""A screenshot matches the Python PNG when the mean absolute difference per channel is at most 1.5 (of 255)
and at most 0.25 % of the pixels are unmatched: more than 32 away in some channel from every pixel of the
other picture's 3x3 neighbourhood (canvas and Pillow anti-alias edges differently, by up to a pixel)."""

FRAMES: list[dict[int, int | tuple[int, ...]]] = [
    {},
    {1: (1, 0, 63, 0)},  # PP
    {1: (10, 0, 63, 0), 2: (1, 63, 0, 0, 0, 0)},  # aa, joy
    {1: (3, 0, 63, 0), 48: 20000, 49: -15000, 23: 30000, 31: 200},  # TH (tongue out), head and eyes turned
    {1: (13, 10, 40, 0), 2: (6, 50, 1, 20, 0, 0), 50: 10000, 29: 300, 19: 600, 3: 200},  # blends, roll, lid, pupil
]
SHOWN = (1, 2, 3, 4)
"""The frames screenshotted (frame 0 is the neutral face, drawn at load)."""


def _table() -> FapTable:
    return FapTable.from_frames(25, FRAMES)


def _wav(seconds: float = 0.2, rate: int = 16000) -> bytes:
    samples = round(seconds * rate)
    tone = (1000 * np.sin(np.arange(samples) * 2 * np.pi * 220 / rate)).astype("<i2")
    return wav_header(samples, rate) + tone.tobytes()


TRANSCRIPT = Transcript(
    text="Hello and welcome.",
    words=((0, 5, 0, 60), (6, 9, 60, 100), (10, 17, 100, 200)),
    bookmarks=((6, "<FAP 2 1 40 500>", 60, 500),),
)


def _data(page: str) -> dict[str, object]:
    match = re.search(r'<script type="application/json" id="data">(.*?)</script>', page, re.DOTALL)
    assert match is not None
    out: dict[str, object] = json.loads(match.group(1))
    return out


# ---- without a browser ----


def test_page_is_self_contained_and_embeds_the_table_and_the_speech() -> None:
    table, wav = _table(), _wav()
    page = player_html(table, SIZE, wav, TRANSCRIPT)
    assert not re.search(r"https?://|//[a-z0-9.-]+\.[a-z]{2,}/", page, re.IGNORECASE), "a URL in the page"
    assert not re.search(r"<script[^>]*\bsrc\s*=", page, re.IGNORECASE)
    assert not re.search(r"<link\b|@import|url\(", page, re.IGNORECASE)
    assert re.search(r"default-src 'none'", page)  # the page's own CSP refuses any fetch
    assert f'src="data:audio/wav;base64,{base64.b64encode(wav).decode()}"' in page
    data = _data(page)
    embedded = data["table"]
    assert isinstance(embedded, dict)
    values = np.frombuffer(base64.b64decode(embedded["values"]), "<i4").reshape(table.num_frames, -1)
    assert np.array_equal(values, table.values)
    mask = np.unpackbits(
        np.frombuffer(base64.b64decode(embedded["mask"]), np.uint8).reshape(table.num_frames, -1),
        axis=1,
        bitorder="little",
    )[:, : table.mask.shape[1]]
    assert np.array_equal(mask.astype(bool), table.mask)
    assert embedded["fps"] == [25, 1]
    assert data["script"] == {
        "text": TRANSCRIPT.text,
        "words": [list(w) for w in TRANSCRIPT.words],
        "bookmarks": [list(b) for b in TRANSCRIPT.bookmarks],
    }
    assert player_html(table, SIZE, wav, TRANSCRIPT) == page  # deterministic
    assert "<audio" not in player_html(table, SIZE)


def test_model_comes_from_the_python_model() -> None:
    from mpeg4fa.render.model import face_model

    model = _data(player_html(_table(), SIZE))["model"]
    assert isinstance(model, dict)
    m = face_model()
    assert model["ids"] == list(m.ids)
    assert np.array_equal(np.array(model["neutral"]).reshape(-1, 3), m.neutral)
    assert model["irisd0"] == m.fapu.irisd0


def test_cli_writes_html_from_a_table_and_a_script(tmp_path: Path) -> None:
    fap, wav, out = tmp_path / "t.fap", tmp_path / "s.wav", tmp_path / "face.html"
    write_table(_table(), fap)
    wav.write_bytes(_wav())
    assert main(["render", str(fap), "--audio", str(wav), "-o", str(out), "--size", "64", "-q"]) == EXIT_OK
    page = out.read_text(encoding="utf-8")
    assert "data:audio/wav;base64," in page and _data(page)["script"] is None
    assert main(["render", str(fap), "--audio", str(wav), "--mute", "-o", str(out), "-q"]) == EXIT_OK
    assert "<audio" not in out.read_text(encoding="utf-8")
    assert main(["render", str(SCRIPT), "--timing", str(TIMING), "-o", str(out), "-q"]) == EXIT_OK
    script = _data(out.read_text(encoding="utf-8"))["script"]
    assert isinstance(script, dict) and script["text"].startswith("Look at me")
    assert script["words"] == []  # figure6.timing.json times no words: shown without times
    assert [b[2] for b in script["bookmarks"]] == [200, 450, 1500]
    assert main(["render", str(fap), "-o", str(tmp_path / "face.htm"), "-q"]) == EXIT_USAGE  # no such kind


# ---- in Chromium ----

needs_chromium = pytest.mark.skipif(
    CHROMIUM is None, reason="chromium is not installed (Debian/Ubuntu: apt-get install chromium)"
)


def chromium(url: str, workdir: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """Headless Chromium on ``url``, isolated (a fresh profile, no background traffic), logging to stderr."""
    assert CHROMIUM is not None
    command = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        "--hide-scrollbars",
        "--force-device-scale-factor=1",
        f"--user-data-dir={workdir / 'profile'}",
        "--enable-logging=stderr",
        "--v=0",
        *args,
        url,
    ]
    return subprocess.run(command, capture_output=True, text=True, timeout=120, check=False)


def console_lines(stderr: str) -> list[str]:
    """The page's console messages (Chromium logs them as ``INFO:CONSOLE``), uncaught errors included."""
    return [line for line in stderr.splitlines() if ":CONSOLE" in line or "Uncaught" in line]


def screenshot(page: Path, moment: str, out: Path, size: int, width: int | None = None) -> npt.NDArray[np.int16]:
    """The page at ``#moment`` as an (size, size, 3) array of the canvas (the canvas is at the top left)."""
    run = chromium(
        f"{page.as_uri()}#{moment}", out.parent, f"--screenshot={out}", f"--window-size={width or size + 420},{size}"
    )
    assert run.returncode == 0 and out.exists(), run.stderr[-2000:]
    assert console_lines(run.stderr) == []
    return np.asarray(Image.open(out).convert("RGB"), dtype=np.int16)[:size, :size]


def difference(a: npt.NDArray[np.int16], b: npt.NDArray[np.int16]) -> dict[str, float]:
    """``mean``: mean absolute difference per channel; ``unmatched``: the share of pixels of either picture
    more than 32 away (in some channel) from all 9 pixels around the same place in the other."""

    def unmatched(x: npt.NDArray[np.int16], y: npt.NDArray[np.int16]) -> int:
        h, w = y.shape[:2]
        pad = np.pad(y, ((1, 1), (1, 1), (0, 0)), mode="edge")
        best = np.full((h, w), 255, np.int16)
        for dy in range(3):
            for dx in range(3):
                best = np.minimum(best, np.abs(x - pad[dy : dy + h, dx : dx + w]).max(axis=2))
        return int((best > 32).sum())

    return {
        "mean": float(np.abs(a - b).mean()),
        "unmatched": max(unmatched(a, b), unmatched(b, a)) / (a.shape[0] * a.shape[1]),
    }


def within(d: dict[str, float]) -> bool:
    return d["mean"] <= TOLERANCE["mean"] and d["unmatched"] <= TOLERANCE["unmatched"]


@needs_chromium
def test_chromium_draws_the_python_frames(tmp_path: Path) -> None:
    table = _table()
    page = tmp_path / "face.html"
    page.write_text(player_html(table, SIZE, _wav(), TRANSCRIPT), encoding="utf-8")
    python = {k: np.asarray(im, dtype=np.int16) for k, im in zip(SHOWN, animate.render_frames(table, SIZE, SHOWN))}
    shots = {}
    for k in SHOWN:
        t = (Fraction(k) + Fraction(1, 2)) / table.fps  # the middle of frame k: floor(t * fps) = k
        shots[k] = screenshot(page, f"t={float(t)}", tmp_path / f"frame{k}.png", SIZE)
    measured = {k: difference(shots[k], python[k]) for k in SHOWN}
    assert all(within(d) for d in measured.values()), measured
    # the comparison can fail: each screenshot against the Python picture of another frame
    wrong = {(k, j): difference(shots[k], python[j]) for k in SHOWN for j in SHOWN if j != k}
    assert not any(within(d) for d in wrong.values()), wrong


@needs_chromium
def test_page_is_ready_without_errors(tmp_path: Path) -> None:
    page = tmp_path / "face.html"
    page.write_text(player_html(_table(), SIZE, _wav(), TRANSCRIPT), encoding="utf-8")
    run = chromium(f"{page.as_uri()}#frame=3", tmp_path, "--dump-dom")
    assert run.returncode == 0, run.stderr[-2000:]
    head = re.search(r"<html[^>]*>", run.stdout)
    assert head is not None
    assert 'data-status="ready"' in head.group(0) and 'data-frame="3"' in head.group(0)
    assert "data-errors" not in head.group(0)
    assert console_lines(run.stderr) == []
    # at 0.08 s (frame 2) the word "and" is spoken and its bookmark takes effect
    run = chromium(f"{page.as_uri()}#t=0.08", tmp_path, "--dump-dom")
    assert re.search(r'<span class="word now">and</span>', run.stdout), run.stdout[-3000:]
    assert re.search(r'<span class="mark on"[^>]*>&lt;FAP 2 1 40 500&gt;</span>', run.stdout)


@needs_chromium
def test_a_broken_page_is_caught(tmp_path: Path) -> None:
    """The checks above can fail: a page whose script throws reports it, on the console and in the DOM."""
    page = tmp_path / "broken.html"
    html = player_html(_table(), SIZE).replace('"use strict";', '"use strict"; setTimeout(() => nosuch(), 0);', 1)
    page.write_text(html, encoding="utf-8")
    run = chromium(page.as_uri(), tmp_path, "--dump-dom", "--virtual-time-budget=1000")
    assert any("Uncaught ReferenceError" in line for line in console_lines(run.stderr))
    assert "data-errors=" in run.stdout


@needs_chromium
def test_bookmarks_at_one_place_are_shown_in_script_order(tmp_path: Path) -> None:
    """The page orders the text's pieces with a consistent comparison: several bookmarks before one word keep
    the script's order (an inconsistent sort showed <FAP 32 ...> before <FAP 31 ...> in the demo)."""
    marks = tuple((6, f"<FAP {n} 180 300>", 60, 300) for n in (31, 32, 33, 34, 35))
    script = Transcript("Hello and welcome.", TRANSCRIPT.words, marks)
    page = tmp_path / "marks.html"
    page.write_text(player_html(_table(), SIZE, None, script), encoding="utf-8")
    run = chromium(f"{page.as_uri()}#frame=0", tmp_path, "--dump-dom")
    shown = re.findall(r'<span class="mark[^"]*"[^>]*>&lt;FAP (\d+) 180 300&gt;</span>', run.stdout)
    assert shown == ["31", "32", "33", "34", "35"], run.stdout[-2000:]


def test_cli_writes_html_from_a_stream_with_its_carried_timing(tmp_path: Path) -> None:
    """An MP4 of TTSI + timeline + FAP streams: the page shows the TTSI script, timed by the timeline stream
    (no speech engine with --mute), and the FAP path's frames."""
    from mpeg4fa.vtts.decoder import demux, fap_path
    from mpeg4fa.vtts.encoder import VttsOptions, encode_script, mp4_bytes
    from tests.robustness.readers import small_script, small_timeline

    script = small_script()
    timeline = small_timeline(script)
    stream = tmp_path / "s.mp4"
    stream.write_bytes(mp4_bytes(encode_script(script, VttsOptions(), timeline=timeline)))
    out = tmp_path / "s.html"
    assert main(["render", str(stream), "--mute", "-o", str(out), "--size", "64", "-q"]) == EXIT_OK
    page = out.read_text(encoding="utf-8")
    data = _data(page)
    shown = data["script"]
    assert isinstance(shown, dict) and shown["text"] == script.text.strip()  # as TTS_Text carries it
    assert [b[2] for b in shown["bookmarks"]] == [b.time_ms for b in timeline.bookmarks]
    assert [w[2:] for w in shown["words"]] == [[w.start_ms, w.end_ms] for w in timeline.words]
    assert "<audio" not in page
    frames = fap_path(demux(stream.read_bytes())).table.num_frames
    assert isinstance(data["table"], dict) and data["table"]["frames"] == frames


def test_script_text_cannot_end_or_bend_the_data_element() -> None:
    """Text from a stream is untrusted: "</script>" and "<!--<script>" in the script stay data."""
    hostile = "a </script><script>alert(1)</script> <!--<script> b"
    text = Transcript(hostile, (), ((0, "<FAP 2 1 40 500>", 0, 500),))
    page = player_html(_table(), SIZE, None, text)
    body = re.search(r'<script type="application/json" id="data">(.*?)</script>', page, re.DOTALL)
    assert body is not None and "<" not in body.group(1)
    assert _data(page)["script"] == {"text": hostile, "words": [], "bookmarks": [[0, "<FAP 2 1 40 500>", 0, 500]]}
    assert page.count("<script") == 2  # the data element and the player: nothing the text added
