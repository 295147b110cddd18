"""``make demo``: the main job on the bundled example, through the real command line.

Encodes examples/hello.txt (speech with espeak-ng -> converter -> FAP stream; text and bookmarks -> TTSI
stream; the speech's timing -> timeline stream) into an MP4 file, decodes it along both paths (the
transmitted FAP stream; TTSI + converter, timed once by the timeline stream and once by the decoder's own
TTS, as the paper's receiver), writes examples/out/ (the .mp4, both .fap tables, the .wav, a plot, the rendered face as a GIF,
as an HTML player with the speech and, where ffmpeg exists, as an MP4 with the speech) and prints a report: the
duration, the frames, the bit rate of each stream and whether the two paths agree bit for bit.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
import wave
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "hello.txt"
OUT = ROOT / "examples" / "out"
MPEG4FA = [sys.executable, "-m", "mpeg4fa"]


def step(title: str, *args: str) -> None:
    print(f"\n$ mpeg4fa {' '.join(args)}", flush=True)
    started = time.perf_counter()
    result = subprocess.run([*MPEG4FA, *args], cwd=ROOT, check=False)
    if result.returncode != 0:
        sys.exit(f"demo: step '{title}' failed with exit code {result.returncode}")
    print(f"  ({title}: {time.perf_counter() - started:.2f} s)", flush=True)


def rel(path: Path) -> str:
    return str(path.relative_to(ROOT))


def main() -> int:
    sys.path.insert(0, str(ROOT))
    from mpeg4fa.vtts.decoder import demux

    OUT.mkdir(parents=True, exist_ok=True)
    mp4, fap, vtts = OUT / "hello.mp4", OUT / "hello_fap.fap", OUT / "hello_vtts.fap"
    own = OUT / "hello_vtts_tts.fap"
    wav, png = OUT / "hello.wav", OUT / "hello.png"
    step("check the script", "check", rel(EXAMPLE))
    step("encode", "encode", rel(EXAMPLE), "-o", rel(mp4))
    step("decode, FAP path", "decode", rel(mp4), "-o", rel(fap))
    step("decode, VTTS path", "decode", rel(mp4), "--path", "vtts", "--audio", rel(wav), "-o", rel(vtts))
    step(
        "decode, VTTS path with its own TTS",
        "decode",
        rel(mp4),
        "--path",
        "vtts",
        "--timing-from",
        "tts",
        "-o",
        rel(own),
    )
    step("plot", "plot", rel(fap), "--fap", "2", "--fap", "31", "--fap", "48", "-o", rel(png))
    face_gif, face_mp4 = OUT / "hello_face.gif", OUT / "hello_face.mp4"
    step("render the face, GIF", "render", rel(mp4), "-o", rel(face_gif), "--size", "256", "--max-fps", "12.5")
    video = shutil.which("ffmpeg") is not None
    if video:
        step("render the face, MP4 with the speech", "render", rel(mp4), "-o", rel(face_mp4))
    else:
        print("\n(no ffmpeg on this machine: hello_face.mp4, the face with its speech, is skipped)", flush=True)
    player = OUT / "hello.html"
    step("render the face, HTML player with the speech", "render", rel(mp4), "-o", rel(player))

    demuxed = demux(mp4.read_bytes(), rel(mp4))
    frames = sum(u.duration for u in demuxed.fba_units)
    fps = demuxed.params.converter.fps if demuxed.params else 25
    seconds = frames / float(fps)
    speech_ms = sum(u.duration for u in demuxed.ttsi_units)
    ttsi_bytes = sum(len(u.payload) for u in demuxed.ttsi_units)
    timeline_bytes = sum(len(u.payload) for u in demuxed.timeline_units) + len(demuxed.timeline_config or b"")
    fba_bytes = sum(len(u.payload) for u in demuxed.fba_units) + len(demuxed.fba_config or b"")
    with wave.open(str(wav), "rb") as w:
        audio_ms = w.getnframes() * 1000 // w.getframerate()
    same = fap.read_bytes() == vtts.read_bytes() == own.read_bytes()
    print("\nreport")
    print(f"  script       {rel(EXAMPLE)}")
    print(f"  duration     {speech_ms} ms of speech ({audio_ms} ms of WAV), {frames} frames at {fps} fps")
    print(
        f"  TTSI stream  {len(demuxed.ttsi_units)} access units, {ttsi_bytes} bytes, "
        f"{ttsi_bytes * 8 / (speech_ms / 1000):.0f} bit/s (text and bookmarks)"
    )
    print(
        f"  timeline     {len(demuxed.timeline_units)} access units, {timeline_bytes} bytes, "
        f"{timeline_bytes * 8 / (speech_ms / 1000):.0f} bit/s (phoneme, word and bookmark times)"
    )
    print(
        f"  FAP stream   {len(demuxed.fba_units)} planes, {fba_bytes} bytes, {fba_bytes * 8 / seconds:.0f} bit/s, "
        f"{fba_bytes * 8 / frames:.1f} bits/frame"
    )
    print(f"  MP4 file     {rel(mp4)}, {mp4.stat().st_size} bytes")
    print(f"  all paths    {'agree bit for bit' if same else 'DIFFER'} ({rel(fap)}, {rel(vtts)}, {rel(own)})")
    faces = "hello_face.gif, hello_face.mp4, hello.html" if video else "hello_face.gif, hello.html"
    print(
        f"  outputs      {rel(OUT)}/: hello.mp4, hello_fap.fap, hello_vtts.fap, hello_vtts_tts.fap, hello.wav, hello.png, {faces}"
    )
    return 0 if same else 3


if __name__ == "__main__":
    sys.exit(main())
