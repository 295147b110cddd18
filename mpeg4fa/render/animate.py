"""A FAP table as pictures: one PNG frame, an animated GIF or APNG, or an MP4 with the speech (ffmpeg).

- Frames: FAP 1 and FAP 2 are written out (``low_level_faps``), each frame is deformed and drawn; a frame
  whose FAPs equal the previous one's reuses its picture.
- Frame rate: an animation shows every ``step``-th table frame, ``step = ceil(fps / max_fps)``, at
  ``fps / step``; each frame lasts until the next one's exact time, rounded to the format's clock (GIF
  1/100 s, APNG 1/1000 s) by rounding the running time, so the total never drifts.
- GIF: one palette for all frames (median cut over a few frames spread over the animation, no dithering:
  flat colours stay flat and frames do not shimmer); Pillow stores only the changed rectangle per frame.
- Bytes are reproducible: no timestamps or text chunks, and no randomness anywhere.  The MP4 is marked
  ``+bitexact`` but its bytes depend on the ffmpeg build; only the PNG/GIF/APNG bytes are promised.
"""

from __future__ import annotations

import io
import math
import shutil
import subprocess
import tempfile
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from fractions import Fraction
from functools import cache
from pathlib import Path
from typing import BinaryIO, Protocol

import numpy as np
import numpy.typing as npt

from ..errors import Mpeg4faError, UsageError
from ..progress import CountProgress
from ..table.fap_table import FapTable
from .deform import deform, low_level_faps
from .draw import HEAD_VIEW, Image, View, draw_pose

__all__ = [
    "DEFAULT_MAX_FPS",
    "FramePlan",
    "FrameProgress",
    "Progress",
    "Sound",
    "WavSource",
    "apng_bytes",
    "find_ffmpeg",
    "gif_bytes",
    "mp4_bytes",
    "plan_frames",
    "png_bytes",
    "render_frames",
]

Progress = Callable[[int, int], None]
DEFAULT_MAX_FPS = Fraction(25)
"""Animated GIF/APNG show at most 25 frames a second unless asked otherwise (size; GIF's 1/100 s clock)."""
GIF_MAX_FPS = Fraction(50)
"""Browsers slow GIF frames shorter than 2/100 s down to 1/10 s."""
_PALETTE_SAMPLES = 8


class WavSource(Protocol):
    """Speech that writes itself as a WAV file piece by piece (``mpeg4fa.speech.Synthesis``)."""

    def write_wav(self, f: BinaryIO) -> None: ...


Sound = bytes | WavSource
"""The sound track of an MP4: a WAV file's bytes, or speech that writes its WAV."""


class FrameProgress(CountProgress):
    """ "frame k/n" on a stream (see :class:`~mpeg4fa.progress.CountProgress`)."""

    unit = "frame"


@dataclass(frozen=True)
class FramePlan:
    """Which table frames an animation shows, at what rate."""

    indices: tuple[int, ...]
    fps: Fraction

    def durations(self, clock: int) -> list[int]:
        """Each frame's duration in units of 1/``clock`` s, from the rounded running time (no drift)."""
        ends = [round(Fraction(k + 1) / self.fps * clock) for k in range(len(self.indices))]
        starts = [0, *ends[:-1]]
        return [max(1, b - a) for a, b in zip(starts, ends)]


def plan_frames(table: FapTable, max_fps: Fraction | None) -> FramePlan:
    """Every ``ceil(fps / max_fps)``-th frame of ``table`` (all of them without ``max_fps``)."""
    step = 1 if max_fps is None else max(1, math.ceil(table.fps / max_fps))
    return FramePlan(tuple(range(0, table.num_frames, step)), table.fps / step)


def render_frames(
    table: FapTable,
    size: int,
    indices: Sequence[int] | None = None,
    *,
    view: View = HEAD_VIEW,
    progress: Progress | None = None,
) -> Iterator[Image.Image]:
    """The pictures of the table's frames ``indices`` (default all), in order."""
    faps = low_level_faps(table)
    chosen = range(table.num_frames) if indices is None else indices
    previous: npt.NDArray[np.float64] | None = None
    picture: Image.Image | None = None
    for done, k in enumerate(chosen, 1):
        if picture is None or previous is None or not np.array_equal(faps[k], previous):
            picture = draw_pose(deform(faps[k]), size, view=view)
            previous = faps[k]
        if progress is not None:
            progress(done, len(chosen))
        yield picture


def png_bytes(image: Image.Image) -> bytes:
    """A PNG with no metadata chunks (Pillow writes no tIME unless asked)."""
    buf = io.BytesIO()
    image.save(buf, format="PNG", optimize=False, compress_level=9)
    return buf.getvalue()


def _palette(table: FapTable, plan: FramePlan, size: int, view: View) -> Image.Image:
    picks = sorted(
        {
            plan.indices[round(i * (len(plan.indices) - 1) / max(_PALETTE_SAMPLES - 1, 1))]
            for i in range(_PALETTE_SAMPLES)
        }
    )
    samples = list(render_frames(table, size, picks, view=view))
    strip = Image.new("RGB", (size * len(samples), size))
    for i, im in enumerate(samples):
        strip.paste(im, (i * size, 0))
    return strip.quantize(256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)


def _need_frames(table: FapTable) -> None:
    if table.num_frames == 0:
        raise UsageError("the table has no frames to animate")


def gif_bytes(
    table: FapTable,
    size: int,
    max_fps: Fraction | None = DEFAULT_MAX_FPS,
    *,
    view: View = HEAD_VIEW,
    progress: Progress | None = None,
) -> bytes:
    """An animated GIF that loops."""
    _need_frames(table)
    limit = GIF_MAX_FPS if max_fps is None else min(max_fps, GIF_MAX_FPS)
    plan = plan_frames(table, limit)
    palette = _palette(table, plan, size, view)
    frames = [
        im.quantize(palette=palette, dither=Image.Dither.NONE)
        for im in render_frames(table, size, plan.indices, view=view, progress=progress)
    ]
    buf = io.BytesIO()
    frames[0].save(
        buf,
        format="GIF",
        save_all=True,
        append_images=frames[1:],
        duration=[10 * d for d in plan.durations(100)],
        loop=0,
        optimize=False,
    )
    return buf.getvalue()


def apng_bytes(
    table: FapTable,
    size: int,
    max_fps: Fraction | None = DEFAULT_MAX_FPS,
    *,
    view: View = HEAD_VIEW,
    progress: Progress | None = None,
) -> bytes:
    """An animated PNG (APNG) that loops."""
    _need_frames(table)
    plan = plan_frames(table, max_fps)
    frames = list(render_frames(table, size, plan.indices, view=view, progress=progress))
    buf = io.BytesIO()
    frames[0].save(
        buf,
        format="PNG",
        save_all=True,
        append_images=frames[1:],
        duration=plan.durations(1000),
        loop=0,
        optimize=False,
        compress_level=9,
        default_image=False,
    )
    return buf.getvalue()


def find_ffmpeg() -> str | None:
    """The ffmpeg on the PATH, if any."""
    return shutil.which("ffmpeg")


@cache
def _has_encoder(ffmpeg: str, name: str) -> bool:
    try:
        listing = subprocess.run(
            [ffmpeg, "-hide_banner", "-encoders"], capture_output=True, text=True, timeout=30, check=False
        ).stdout
    except (OSError, subprocess.SubprocessError):
        return False
    return any(line.split()[1:2] == [name] for line in listing.splitlines() if line.strip())


def video_codec(ffmpeg: str) -> tuple[str, list[str]]:
    """H.264 (libx264) where ffmpeg has it, else MPEG-4 part 2, which every ffmpeg build has."""
    if _has_encoder(ffmpeg, "libx264"):
        return "libx264", ["-c:v", "libx264", "-preset", "medium", "-crf", "20", "-tune", "animation"]
    return "mpeg4", ["-c:v", "mpeg4", "-q:v", "3"]


def mp4_bytes(
    table: FapTable,
    size: int,
    wav: Sound | None,
    max_fps: Fraction | None = None,
    *,
    view: View = HEAD_VIEW,
    progress: Progress | None = None,
    ffmpeg: str | None = None,
) -> bytes:
    """An MP4 of the animation with ``wav`` (the speech) as its sound track, made by ffmpeg.

    Frames go to ffmpeg as raw RGB through a pipe; the sound is muxed with ``-shortest``.

    Raises:
        UsageError: no ffmpeg on the machine, or an odd ``size`` (4:2:0 video needs even sides).
        Mpeg4faError: ffmpeg failed.
    """
    _need_frames(table)
    tool = ffmpeg or find_ffmpeg()
    if tool is None:
        raise UsageError(
            "writing MP4 needs ffmpeg, and there is none on this machine (PATH): install it "
            "(Debian/Ubuntu: apt-get install ffmpeg) or write .gif or .apng instead"
        )
    if size % 2:
        raise UsageError(f"MP4 video needs an even --size, got {size}")
    plan = plan_frames(table, max_fps)
    _, codec = video_codec(tool)
    with tempfile.TemporaryDirectory(prefix="mpeg4fa-render-") as tmp:
        out, log = Path(tmp) / "out.mp4", Path(tmp) / "ffmpeg.log"
        cmd = [
            tool,
            "-hide_banner",
            "-loglevel",
            "error",
            "-y",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
            "-s",
            f"{size}x{size}",
            "-framerate",
            f"{plan.fps.numerator}/{plan.fps.denominator}",
            "-i",
            "pipe:0",
        ]
        if wav is not None:
            with open(Path(tmp) / "speech.wav", "wb") as sound:
                if isinstance(wav, bytes):
                    sound.write(wav)
                else:
                    wav.write_wav(sound)  # piece by piece: pauses are never held as samples
            cmd += [
                "-i",
                str(Path(tmp) / "speech.wav"),
                "-map",
                "0:v:0",
                "-map",
                "1:a:0",
                "-c:a",
                "aac",
                "-b:a",
                "96k",
                "-shortest",
            ]
        cmd += [
            *codec,
            "-pix_fmt",
            "yuv420p",
            "-movflags",
            "+faststart",
            "-fflags",
            "+bitexact",
            "-flags:v",
            "+bitexact",
            "-map_metadata",
            "-1",
            str(out),
        ]
        with open(log, "wb") as err:
            proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=err)
            assert proc.stdin is not None
            try:
                for im in render_frames(table, size, plan.indices, view=view, progress=progress):
                    proc.stdin.write(im.tobytes())
            except BrokenPipeError:
                pass  # ffmpeg stopped early; its exit code and log say why
            finally:
                try:
                    proc.stdin.close()
                except BrokenPipeError:
                    pass
                code = proc.wait()
        if code != 0 or not out.exists():
            detail = log.read_text(encoding="utf-8", errors="replace").strip().splitlines()[-3:]
            raise Mpeg4faError(f"ffmpeg failed with exit code {code}: {' / '.join(detail) or 'no message'}")
        return out.read_bytes()
