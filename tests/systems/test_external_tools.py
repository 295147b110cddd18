"""Outside checks: mediainfo must recognise the TTSI and FBA tracks; ffmpeg must copy the raw access units
out; a private timeline track beside them must change neither and be listed harmlessly.

mediainfo is required in CI (.ci/run installs it); elsewhere, and for ffmpeg/ffprobe everywhere, a missing
tool skips its test.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from fractions import Fraction
from pathlib import Path
from typing import NamedTuple

import pytest

from mpeg4fa.systems import AccessUnit, TrackSpec, read_mp4, write_mp4

from .support import FBA_DSI, TIMELINE_DSI, fba_units, three_tracks, timeline_units, ttsi_units, two_tracks


def _tool(name: str, required_in_ci: bool) -> str:
    path = shutil.which(name)
    if path is None:
        if required_in_ci and os.environ.get("CI"):
            pytest.fail(f"{name} is not installed (.ci/run installs it)")
        pytest.skip(f"{name} is not installed")
    return path


class Sample(NamedTuple):
    path: Path
    ttsi: bytes  # the concatenated access units of each track
    fba: bytes
    timeline: bytes | None  # None: no timeline track


SENTENCES = [1200, 800, 1500]


@pytest.fixture(params=["ttsi+fba", "ttsi+fba+timeline"])
def sample(request: pytest.FixtureRequest, tmp_path: Path) -> Sample:
    """3 sentences (1.2 + 0.8 + 1.5 s) and 105 planes at 30000/1001 per second (3.5035 s), and with the
    timeline one unit per sentence (the same times as the sentences)."""
    ttsi, fba, timeline = ttsi_units(SENTENCES), fba_units(105), timeline_units(SENTENCES)
    three = request.param == "ttsi+fba+timeline"
    path = tmp_path / "talk.mp4"
    path.write_bytes(write_mp4(three_tracks(ttsi, fba, timeline) if three else two_tracks(ttsi, fba)))
    joined = [b"".join(au.payload for au in units) for units in (ttsi, fba, timeline)]
    return Sample(path, joined[0], joined[1], joined[2] if three else None)


def _run(*args: str) -> subprocess.CompletedProcess[bytes]:
    return subprocess.run(args, capture_output=True, timeout=60, check=False)


def test_mediainfo_recognises_both_tracks(sample: Sample) -> None:
    mediainfo = _tool("mediainfo", required_in_ci=True)
    path = sample.path
    result = _run(mediainfo, "--Output=JSON", str(path))
    assert result.returncode == 0, result.stderr
    tracks = {t["@type"]: t for t in json.loads(result.stdout)["media"]["track"]}
    general, audio, video = tracks["General"], tracks["Audio"], tracks["Video"]
    # The timeline is an "Other" track named by its sample entry and OTI; TTSI and FBA read as without it.
    if sample.timeline is None:
        assert "OtherCount" not in general and "Other" not in tracks
    else:
        other = tracks["Other"]
        assert general["OtherCount"] == "1" and (other["ID"], other["Title"]) == ("3", "mpeg4fa timeline")
        assert (other["Format"], other["CodecID"], other["Duration"], other["FrameCount"]) == (
            "mp4s-C0",
            "mp4s-C0",
            "3.500",
            "3",
        )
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
    fields = [" ".join(line.split()[1:]) for line in details]  # each line: the byte offset (hex), the field
    assert fields.count("ES_ID_Inc (6 bytes)") == 2  # the iods: TTSI and FBA only
    if sample.timeline is not None:  # the timeline track's boxes, parsed without complaint
        assert "Component subtype: gesm" in fields and "Null Media Header (12 bytes)" in fields
        assert "objectTypeIndication: 192 (0xC0) -" in fields
        assert "streamType: 32 (0x20) - (6 bits) -" in fields


def test_ffmpeg_copies_the_raw_access_units(sample: Sample) -> None:
    ffmpeg = _tool("ffmpeg", required_in_ci=False)
    path, ttsi_bytes, fba_bytes = sample.path, sample.ttsi, sample.fba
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
    # The timeline track is a data stream to FFmpeg ('-f data' takes one stream: '-map 0' fails on the FBA
    # track's missing dimensions, with or without a timeline): its samples come out byte for byte.
    data = _run(*base, "-map", "0:d:0?", "-c", "copy", "-f", "data", "-")
    if sample.timeline is None:
        assert data.returncode != 0  # no data stream: nothing to write
    else:
        assert data.returncode == 0, data.stderr
        assert data.stdout == sample.timeline


def test_reader_accepts_an_ffmpeg_remux(sample: Sample, tmp_path: Path) -> None:
    """A file from another writer (mdat before moov, edts, btrt, sgpd/sbgp, udta, ES_ID = track_ID, a
    16 kHz media clock) reads to the same sentences at the same times."""
    ffmpeg = _tool("ffmpeg", required_in_ci=False)
    path = sample.path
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


def _log_lines(stderr: bytes) -> set[str]:
    """ffprobe's messages without its listing (indented, "Input #0") and with the log contexts' addresses
    dropped, so that two runs compare."""
    lines = stderr.decode("utf-8", "replace").splitlines()
    return {re.sub(r" @ 0x[0-9a-f]+", "", line) for line in lines if line and not line.startswith((" ", "Input #"))}


def test_ffprobe_lists_the_timeline_track_harmlessly(tmp_path: Path) -> None:
    ffprobe = _tool("ffprobe", required_in_ci=False)
    ttsi, fba, timeline = ttsi_units(SENTENCES), fba_units(105), timeline_units(SENTENCES)
    two, three = tmp_path / "two.mp4", tmp_path / "three.mp4"
    two.write_bytes(write_mp4(two_tracks(ttsi, fba)))
    three.write_bytes(write_mp4(three_tracks(ttsi, fba, timeline)))
    runs = [_run(ffprobe, "-hide_banner", str(path)) for path in (two, three)]
    listing = runs[1].stderr.decode("utf-8", "replace")
    assert re.search(r"Stream #0:2\[0x3\]\(und\): Data: none \(mp4s / 0x7334706D\)", listing), listing
    assert re.search(r"handler_name +: mpeg4fa timeline", listing)
    assert "Stream #0:0[0x1](und): Audio: aac (mp4a" in listing and "Stream #0:1[0x2](und): Video: mpeg4" in listing
    # FFmpeg 5.1's ffprobe ends with "Could not open codec for input stream 0" (it has no TTSI decoder), with
    # or without the timeline: the timeline adds no message and does not change the exit status.
    assert _log_lines(runs[1].stderr) == _log_lines(runs[0].stderr)
    assert runs[1].returncode == runs[0].returncode
    # Without the TTSI track ffprobe opens every decoder it has and describes the timeline as a data stream.
    fba_and_timeline = tmp_path / "fba_timeline.mp4"
    fba_and_timeline.write_bytes(
        write_mp4([TrackSpec("fba", 2, FBA_DSI, fba), TrackSpec("timeline", 3, TIMELINE_DSI, timeline)])
    )
    result = _run(ffprobe, "-v", "error", "-show_streams", "-of", "json", str(fba_and_timeline))
    assert result.returncode == 0, result.stderr
    assert _log_lines(result.stderr) <= {"[mpeg4] header damaged"}  # the FBA planes, not the timeline
    streams = json.loads(result.stdout)["streams"]
    assert [s["codec_type"] for s in streams] == ["video", "data"]
    data = streams[1]
    assert (data["id"], data["codec_tag_string"], data["time_base"], data["duration_ts"], data["nb_frames"]) == (
        "0x3",
        "mp4s",
        "1/1000",
        3500,
        "3",
    )
    assert data["tags"]["handler_name"] == "mpeg4fa timeline"
