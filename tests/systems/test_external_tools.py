"""Outside checks: mediainfo must recognise both tracks; ffmpeg must copy the raw access units out.

mediainfo is required in CI (.ci/run installs it); elsewhere, and for ffmpeg everywhere, a missing tool
skips its test.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from fractions import Fraction
from pathlib import Path

import pytest

from mpeg4fa.systems import AccessUnit, read_mp4, write_mp4

from .support import fba_units, ttsi_units, two_tracks


def _tool(name: str, required_in_ci: bool) -> str:
    path = shutil.which(name)
    if path is None:
        if required_in_ci and os.environ.get("CI"):
            pytest.fail(f"{name} is not installed (.ci/run installs it)")
        pytest.skip(f"{name} is not installed")
    return path


@pytest.fixture()
def sample(tmp_path: Path) -> tuple[Path, bytes, bytes]:
    """3 sentences (1.2 + 0.8 + 1.5 s) and 105 planes at 30000/1001 per second (3.5035 s)."""
    ttsi, fba = ttsi_units([1200, 800, 1500]), fba_units(105)
    path = tmp_path / "talk.mp4"
    path.write_bytes(write_mp4(two_tracks(ttsi, fba)))
    return path, b"".join(au.payload for au in ttsi), b"".join(au.payload for au in fba)


def _run(*args: str) -> subprocess.CompletedProcess[bytes]:
    return subprocess.run(args, capture_output=True, timeout=60, check=False)


def test_mediainfo_recognises_both_tracks(sample: tuple[Path, bytes, bytes]) -> None:
    mediainfo = _tool("mediainfo", required_in_ci=True)
    path = sample[0]
    result = _run(mediainfo, "--Output=JSON", str(path))
    assert result.returncode == 0, result.stderr
    tracks = {t["@type"]: t for t in json.loads(result.stdout)["media"]["track"]}
    general, audio, video = tracks["General"], tracks["Audio"], tracks["Video"]
    assert (general["Format"], general["AudioCount"], general["VideoCount"]) == ("MPEG-4", "1", "1")
    assert (general["CodecID"], general["Duration"], general["IsStreamable"]) == ("mp42", "3.504", "Yes")
    assert (audio["Format"], audio["CodecID"], audio["Duration"], audio["FrameCount"]) == (
        "TTSI",
        "mp4a-40-12",
        "3.500",
        "3",
    )
    assert (audio["SamplingRate"], audio["Channels"], audio["Title"]) == ("16000", "1", "MPEG-4 TTSI")
    assert (video["Format"], video["CodecID"], video["Title"]) == ("MPEG-4 Visual", "mp4v-20", "MPEG-4 FBA")
    assert (video["Duration"], video["FrameCount"], video["FrameRate_Num"], video["FrameRate_Den"]) == (
        "3.504",
        "105",
        "30000",
        "1001",
    )
    # The FBA identification is in the detailed dump of the esds (the JSON summary names the visual profile
    # only in some track layouts; see the spec notes).
    details = _run(mediainfo, "--Details=1", str(path)).stdout.decode("utf-8", "replace").splitlines()
    vot = [line.rstrip() for line in details if "visual_object_type:" in line]
    assert vot and vot[0].endswith("- FBA")  # "visual_object_type: 4 (0x4) - (4 bits) - FBA"
    profile = [line.rstrip() for line in details if "profile_and_level_indication:" in line]
    assert profile and profile[0].endswith("Simple Face Animation@L1")
    assert any("visualProfileLevelIndication:" in line and "Simple Face Animation@L1" in line for line in details)
    assert sum("fba_object_plane_start" in line for line in details) > 0  # it sees the planes' start codes


def test_ffmpeg_copies_the_raw_access_units(sample: tuple[Path, bytes, bytes]) -> None:
    ffmpeg = _tool("ffmpeg", required_in_ci=False)
    path, ttsi_bytes, fba_bytes = sample
    base = (ffmpeg, "-nostdin", "-hide_banner", "-loglevel", "error", "-i", str(path))
    ttsi = _run(*base, "-map", "0:a:0", "-c", "copy", "-f", "data", "-")
    assert ttsi.returncode == 0, ttsi.stderr
    assert ttsi.stdout == ttsi_bytes
    fba = _run(*base, "-map", "0:v:0", "-c", "copy", "-f", "data", "-")
    if fba.returncode != 0:
        # FFmpeg 5.1 refuses a video stream without picture dimensions in '-f data' (an FBA stream has no
        # video_object_layer to take them from); image2pipe writes the same packets without that check.
        assert b"dimensions not set" in fba.stderr, fba.stderr
        fba = _run(*base, "-map", "0:v:0", "-c", "copy", "-f", "image2pipe", "-")
        assert fba.returncode == 0, fba.stderr
    assert fba.stdout == fba_bytes


def test_reader_accepts_an_ffmpeg_remux(sample: tuple[Path, bytes, bytes], tmp_path: Path) -> None:
    """A file from another writer (mdat before moov, edts, btrt, sgpd/sbgp, udta, ES_ID = track_ID, a
    16 kHz media clock) reads to the same sentences at the same times."""
    ffmpeg = _tool("ffmpeg", required_in_ci=False)
    path = sample[0]
    remux = tmp_path / "remux.mp4"
    result = _run(
        ffmpeg,
        "-nostdin",
        "-hide_banner",
        "-loglevel",
        "error",
        "-i",
        str(path),
        "-map",
        "0:a:0",
        "-c",
        "copy",
        str(remux),
    )
    assert result.returncode == 0, result.stderr
    ours = read_mp4(path.read_bytes()).track("ttsi").access_units
    theirs = read_mp4(remux.read_bytes(), str(remux)).track("ttsi").access_units

    def timeline(units: tuple[AccessUnit, ...]) -> list[tuple[Fraction, Fraction, bool, bytes]]:
        return [(au.dts_seconds, au.duration_seconds, au.random_access, au.payload) for au in units]

    assert timeline(theirs) == timeline(ours)
