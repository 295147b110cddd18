"""A FAP table as pictures: one PNG frame, an animated GIF or APNG, or an MP4 with the speech (ffmpeg).

- Frames: FAP 1 and FAP 2 are written out (``low_level_faps``), each frame is deformed and drawn; a frame
  whose FAPs equal the previous one's reuses its picture.
- Frame rate: an animation shows every ``step``-th table frame, ``step = ceil(fps / max_fps)``, at
  ``fps / step``; each frame lasts until the next one's exact time, rounded to the format's clock (GIF
  1/100 s, APNG 1/1000 s) by rounding the running time, so the total never drifts.
- GIF: one palette for all frames (median cut over a few frames spread over the animation, no dithering:
  flat colours stay flat and frames do not shimmer); Pillow stores only the changed rectangle per frame.
- Animations are written as their frames are drawn, holding two frames whatever the length: the bytes are
  those of Pillow's ``save(save_all=True)`` of every frame at once (tested), which keeps every frame until
  the end (an hour at 25 fps would be 90,000 frames).  Each frame's bytes depend only on it and on the
  previous different frame: GIF frames are cut out of Pillow's file of that pair, APNG frames are Pillow's
  compressed image data in chunks written here (``fcTL``/``fdAT``; ``acTL``'s frame count is filled in at
  the end).  A frame equal to the previous one lengthens it, as in Pillow.
- Bytes are reproducible: no timestamps or text chunks, and no randomness anywhere.  The MP4 is marked
  ``+bitexact`` but its bytes depend on the ffmpeg build; only the PNG/GIF/APNG bytes are promised.
"""

from __future__ import annotations

import io
import math
import shutil
import struct
import subprocess
import tempfile
import zlib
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
from .draw import HEAD_VIEW, Image, ImageChops, View, draw_pose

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
    "write_apng",
    "write_gif",
    "write_mp4",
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
    """An animated GIF that loops (:func:`write_gif` into memory)."""
    buf = io.BytesIO()
    write_gif(buf, table, size, max_fps, view=view, progress=progress)
    return buf.getvalue()


def write_gif(
    f: BinaryIO,
    table: FapTable,
    size: int,
    max_fps: Fraction | None = DEFAULT_MAX_FPS,
    *,
    view: View = HEAD_VIEW,
    progress: Progress | None = None,
) -> int:
    """Write an animated GIF that loops to ``f``, frame by frame; the number of bytes written."""
    _need_frames(table)
    limit = GIF_MAX_FPS if max_fps is None else min(max_fps, GIF_MAX_FPS)
    plan = plan_frames(table, limit)
    palette = _palette(table, plan, size, view)
    writer = _GifWriter(f)
    frames = render_frames(table, size, plan.indices, view=view, progress=progress)
    for im, centis in zip(frames, plan.durations(100)):
        writer.add(im.quantize(palette=palette, dither=Image.Dither.NONE), 10 * centis)
    return writer.finish()


def apng_bytes(
    table: FapTable,
    size: int,
    max_fps: Fraction | None = DEFAULT_MAX_FPS,
    *,
    view: View = HEAD_VIEW,
    progress: Progress | None = None,
) -> bytes:
    """An animated PNG (APNG) that loops (:func:`write_apng` into memory)."""
    buf = io.BytesIO()
    write_apng(buf, table, size, max_fps, view=view, progress=progress)
    return buf.getvalue()


def write_apng(
    f: BinaryIO,
    table: FapTable,
    size: int,
    max_fps: Fraction | None = DEFAULT_MAX_FPS,
    *,
    view: View = HEAD_VIEW,
    progress: Progress | None = None,
) -> int:
    """Write an animated PNG (APNG) that loops to ``f``, frame by frame; the number of bytes written.

    ``f`` need not be seekable (the frame count, known at the end, is then filled in in a temporary file).
    """
    _need_frames(table)
    plan = plan_frames(table, max_fps)
    if not f.seekable():
        with tempfile.TemporaryFile() as spool:
            written = write_apng(spool, table, size, max_fps, view=view, progress=progress)
            spool.seek(0)
            shutil.copyfileobj(spool, f, 1 << 20)
        return written
    writer = _ApngWriter(f)
    for im, ms in zip(render_frames(table, size, plan.indices, view=view, progress=progress), plan.durations(1000)):
        writer.add(im, ms)
    return writer.finish()


_GIF_MAX_MS = 655_350
"""A GIF frame's delay is 16 bits of 1/100 s: a longer still is written as more frames of the picture."""


class _GifWriter:
    """Pillow's animated GIF (``save_all=True``, ``loop=0``, ``optimize=False``), written as frames come.

    Pillow writes the file's header with the first frame, every later frame as the rectangle that changed
    since the previous different frame, and a frame equal to the previous one as a longer duration of it.
    So a frame's bytes are those of the second frame of Pillow's file of (previous different frame, frame),
    and the first frame's those of the first frame of (frame, next different frame): each cut out here.
    A still longer than a GIF delay holds (655.35 s; Pillow failed with an OverflowError) goes on as
    one-pixel frames that change nothing.
    """

    def __init__(self, f: BinaryIO) -> None:
        self.f = f
        self.written = 0  # bytes
        self.previous: Image.Image | None = None  # the last frame written
        self.pending: Image.Image | None = None  # the last different frame, written when the next one comes
        self.pending_ms = 0
        self.pending_pixels = b""

    def add(self, im: Image.Image, ms: int) -> None:
        pixels = im.tobytes()
        if self.pending is not None and pixels == self.pending_pixels and im.getpalette() == self.pending.getpalette():
            self.pending_ms += ms  # Pillow: the same picture again lengthens the frame
            return
        if self.pending is not None:
            self._write_pending(im)
        self.pending, self.pending_ms, self.pending_pixels = im, ms, pixels

    def _put(self, data: bytes) -> None:
        self.f.write(data)
        self.written += len(data)

    def _write_pending(self, following: Image.Image | None, last: bool = False) -> None:
        assert self.pending is not None
        ms = min(self.pending_ms, _GIF_MAX_MS)
        if self.previous is None:  # the header and the first frame
            data = _gif_pair(self.pending, ms, following or _nudged(self.pending), 10)
            self._put(data[: _gif_first_image_end(data)])
        else:
            data = _gif_pair(self.previous, 10, self.pending, ms)
            self._put(data[_gif_first_image_end(data) : -1])  # the second frame, without the trailer
        left = self.pending_ms - ms
        while left > 0:  # the same picture for longer than one frame can last
            ms = min(left, _GIF_MAX_MS)
            data = _gif_pair(_nudged(self.pending), 10, self.pending, ms)
            self._put(data[_gif_first_image_end(data) : -1])
            left -= ms
        self.previous = self.pending

    def finish(self) -> int:
        assert self.pending is not None
        if self.previous is None and self.pending_ms <= _GIF_MAX_MS:
            # one picture in all: Pillow writes a still image of the whole duration
            buf = io.BytesIO()
            self.pending.save(buf, format="GIF", save_all=True, duration=self.pending_ms, loop=0, optimize=False)
            self._put(buf.getvalue())
            return self.written
        self._write_pending(None)
        self._put(b";")
        return self.written


def _nudged(im: Image.Image) -> Image.Image:
    """``im`` with its first pixel changed: the frame before a GIF frame that changes that pixel back."""
    other = im.copy()
    other.putpixel((0, 0), 1 if im.getpixel((0, 0)) == 0 else 0)
    return other


def _gif_pair(first: Image.Image, first_ms: int, second: Image.Image, second_ms: int) -> bytes:
    buf = io.BytesIO()
    first.save(
        buf,
        format="GIF",
        save_all=True,
        append_images=[second],
        duration=[first_ms, second_ms],
        loop=0,
        optimize=False,
    )
    return buf.getvalue()


def _gif_first_image_end(gif: bytes) -> int:
    """Where the first image block of a GIF (Pillow's) ends: after its data's block terminator."""

    def sub_blocks(at: int) -> int:
        while gif[at]:
            at += gif[at] + 1
        return at + 1

    flags = gif[10]
    at = 13 + (3 << ((flags & 7) + 1) if flags & 0x80 else 0)  # header, screen descriptor, colour table
    while gif[at] == 0x21:  # extensions (the loop, the first frame's graphic control)
        at = sub_blocks(at + 2)
    if gif[at] != 0x2C:
        raise Mpeg4faError(f"unexpected GIF block 0x{gif[at]:02x} from Pillow at byte {at}")
    flags = gif[at + 9]
    at += 10 + (3 << ((flags & 7) + 1) if flags & 0x80 else 0)  # image descriptor, local colour table
    return sub_blocks(at + 1)  # LZW code size, then the data


_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _png_chunk(kind: bytes, *data: bytes) -> bytes:
    body = b"".join(data)
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(body, zlib.crc32(kind)))


def _png_chunks(png: bytes) -> list[tuple[bytes, bytes]]:
    chunks, at = [], len(_PNG_SIGNATURE)
    while at < len(png):
        (length,) = struct.unpack(">I", png[at : at + 4])
        chunks.append((png[at + 4 : at + 8], png[at + 8 : at + 8 + length]))
        at += 12 + length
    return chunks


def _png_of(im: Image.Image) -> bytes:
    """A still PNG as the animation's frames are compressed (level 9, no optimize)."""
    buf = io.BytesIO()
    im.save(buf, format="PNG", optimize=False, compress_level=9)
    return buf.getvalue()


class _ApngWriter:
    """Pillow's APNG (``save_all=True``, ``loop=0``, ``default_image=False``, level 9), written as frames come.

    Pillow compares each frame with the previous different one: equal (and the summed delay still fits
    in fcTL's 16-bit fraction) lengthens that one; else only the changed rectangle is stored.  Its
    compressed data is that of the rectangle saved as a still PNG, in IDAT chunks for the first frame and
    fdAT chunks (numbered with the fcTLs) for the others.
    """

    def __init__(self, f: BinaryIO) -> None:
        self.f = f
        self.start = f.tell()
        self.written = 0
        self.frames = 0
        self.sequence = 0
        self.actl_at = -1
        self.pending: Image.Image | None = None
        self.pending_box: tuple[int, int, int, int] | None = None
        self.pending_ms = 0

    def _write(self, data: bytes) -> None:
        self.f.write(data)
        self.written += len(data)

    def add(self, im: Image.Image, ms: int) -> None:
        box: tuple[int, int, int, int] | None = None
        if self.pending is not None:
            delta = ImageChops.subtract_modulo(im.convert("RGBA"), self.pending.convert("RGBA"))
            box = delta.getbbox(alpha_only=False)
            if not box:
                total = self.pending_ms + ms
                if Fraction(total / 1000).limit_denominator(65535).numerator <= 65535:
                    self.pending_ms = total
                    return
            self._write_pending()
        self.pending, self.pending_box, self.pending_ms = im, box, ms

    def _write_pending(self) -> None:
        assert self.pending is not None
        im = self.pending
        box = self.pending_box or (0, 0, *im.size)
        if self.pending_box:
            im = im.crop(box)
        chunks = _png_chunks(_png_of(im))
        if self.frames == 0:
            header = _PNG_SIGNATURE + b"".join(_png_chunk(k, d) for k, d in chunks[: _first_idat(chunks)])
            self._write(header)
            self.actl_at = self.written
            self._write(_png_chunk(b"acTL", struct.pack(">II", 0, 0)))  # the frame count comes at the end
        delay = Fraction(self.pending_ms / 1000).limit_denominator(65535)
        if delay.numerator > 65535:
            raise UsageError(f"an APNG frame cannot last {self.pending_ms} ms")
        self._write(
            _png_chunk(
                b"fcTL",
                struct.pack(
                    ">IIIIIHHBB", self.sequence, *im.size, box[0], box[1], delay.numerator, delay.denominator, 0, 0
                ),
            )
        )
        self.sequence += 1
        for kind, data in chunks:
            if kind != b"IDAT":
                continue
            if self.frames == 0:
                self._write(_png_chunk(b"IDAT", data))
            else:
                self._write(_png_chunk(b"fdAT", struct.pack(">I", self.sequence), data))
                self.sequence += 1
        self.frames += 1

    def finish(self) -> int:
        assert self.pending is not None
        if self.frames == 0:  # one picture in all: Pillow writes a still PNG
            data = _png_of(self.pending)
            self._write(data)
            return self.written
        self._write_pending()
        self._write(_png_chunk(b"IEND"))
        end = self.f.tell()
        self.f.seek(self.start + self.actl_at)
        self.f.write(_png_chunk(b"acTL", struct.pack(">II", self.frames, 0)))
        self.f.seek(end)
        return self.written


def _first_idat(chunks: list[tuple[bytes, bytes]]) -> int:
    return next(k for k, (kind, _) in enumerate(chunks) if kind == b"IDAT")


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
    """An MP4 of the animation with ``wav`` as its sound track (:func:`write_mp4` into memory)."""
    buf = io.BytesIO()
    write_mp4(buf, table, size, wav, max_fps, view=view, progress=progress, ffmpeg=ffmpeg)
    return buf.getvalue()


def write_mp4(
    f: BinaryIO,
    table: FapTable,
    size: int,
    wav: Sound | None,
    max_fps: Fraction | None = None,
    *,
    view: View = HEAD_VIEW,
    progress: Progress | None = None,
    ffmpeg: str | None = None,
) -> int:
    """Write an MP4 of the animation with ``wav`` (the speech) as its sound track, made by ffmpeg, to ``f``;
    the number of bytes written.

    Frames go to ffmpeg as raw RGB through a pipe (one at a time); the sound is muxed with ``-shortest``;
    ffmpeg's file is copied to ``f`` 1 MiB at a time.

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
            except BaseException:  # an error, Ctrl-C, SIGTERM: ffmpeg need not finish a video no one gets
                proc.kill()
                raise
            finally:
                try:
                    proc.stdin.close()
                except BrokenPipeError:
                    pass
                code = proc.wait()
        if code != 0 or not out.exists():
            detail = log.read_text(encoding="utf-8", errors="replace").strip().splitlines()[-3:]
            raise Mpeg4faError(f"ffmpeg failed with exit code {code}: {' / '.join(detail) or 'no message'}")
        with open(out, "rb") as made:
            shutil.copyfileobj(made, f, 1 << 20)
        return out.stat().st_size
