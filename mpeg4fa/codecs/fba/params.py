"""Encoder options, and the coding parameters a decoded stream reveals (its plane pattern).

:class:`StreamParams` holds everything that decides the reconstructed values of a stream: the frame rate,
which frame each plane codes, which planes are I planes, and the fap_quant of each.  Passing it back to
:func:`~mpeg4fa.codecs.fba.encode` (as ``pattern``) or to :func:`~mpeg4fa.codecs.fba.reconstruct` codes
another table exactly as that stream was coded.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from itertools import compress
from operator import lt, ne, not_
from typing import Literal

from ...errors import UsageError
from .constants import DEFAULT_PROFILE, MAX_RANGE_CODE

__all__ = ["EncoderOptions", "HeaderStyle", "LostRange", "StartCodeStyle", "StreamParams"]

HeaderStyle = Literal["vos", "vo", "none"]
StartCodeStyle = Literal["none", "intra", "all"]


@dataclass(frozen=True, slots=True)
class EncoderOptions:
    """How :func:`~mpeg4fa.codecs.fba.encode` codes a table (spec_notes: "FAP elementary stream").

    Attributes:
        fap_quant: 0..31; 0 is lossless, else FAP n uses the step ``QP[n] * fap_quant``.
        intra_period: an I plane at least every this many frames (0: only the first one and those the
            mask or the ranges force).  A due I plane waits for the next frame that is not skipped.
        skip_frames: frames that a P plane would reproduce exactly (every level 0, same 1-bit fields) are
            not coded; the previous plane's number_of_frames_to_skip counts them.
        time_codes: send a time code (whole seconds of the frame's time) in every I plane.
        plane_start_codes: "none" (Visage style), "intra" (before every I plane, the default: it allows
            resynchronisation) or "all".  A start code is also added wherever the next plane's bits would
            otherwise look like a start code to the decoder.
        header: "vos" (visual object sequence + visual object headers), "vo", or "none" (the stream starts
            at the fba_object start code, as Visage writes it).
        partial_mask_type: the fap_mask_type written for a partly masked group, 1 or 2 (parsed alike).
        ranges: "tight" (smallest range codes that hold the values of each run of planes) or "default"
            (the FAP table's ranges, widened where the values need it).
        profile_and_level_indication: written in the VOS header (0x61 Simple Face Animation L1).
    """

    fap_quant: int = 1
    intra_period: int = 250
    skip_frames: bool = True
    time_codes: bool = False
    plane_start_codes: StartCodeStyle = "intra"
    header: HeaderStyle = "vos"
    partial_mask_type: int = 1
    ranges: Literal["tight", "default"] = "tight"
    profile_and_level_indication: int = DEFAULT_PROFILE

    def __post_init__(self) -> None:
        if not 0 <= self.fap_quant <= MAX_RANGE_CODE:
            raise UsageError(f"fap_quant must be 0..31, got {self.fap_quant}")
        if self.intra_period < 0:
            raise UsageError(f"intra_period must be >= 0, got {self.intra_period}")
        if self.plane_start_codes not in ("none", "intra", "all"):
            raise UsageError(f"plane_start_codes must be none, intra or all, got {self.plane_start_codes!r}")
        if self.header not in ("vos", "vo", "none"):
            raise UsageError(f"header must be vos, vo or none, got {self.header!r}")
        if self.partial_mask_type not in (1, 2):
            raise UsageError(f"partial_mask_type must be 1 or 2, got {self.partial_mask_type}")
        if self.ranges not in ("tight", "default"):
            raise UsageError(f"ranges must be tight or default, got {self.ranges!r}")
        if not 0 <= self.profile_and_level_indication <= 255:
            raise UsageError("profile_and_level_indication must be one byte")


@dataclass(frozen=True, slots=True)
class LostRange:
    """Frames a resynchronising decode could not read (filled with the last good frame)."""

    first_frame: int
    num_frames: int
    exact: bool  # False when the count is a lower bound (planes without start codes were skipped)
    bit_start: int
    bit_end: int
    reason: str


@dataclass(frozen=True, slots=True)
class StreamParams:
    """The plane pattern and framing of a stream, as decoded (or as an encoder produced it).

    ``plane_frames[i]`` is the frame plane ``i`` codes; the frames up to the next plane repeat it
    (skipped frames).  ``intra[i]`` and ``fap_quant[i]`` give its type and the fap_quant in force.
    """

    fps: Fraction
    num_frames: int
    plane_frames: tuple[int, ...]
    intra: tuple[bool, ...]
    fap_quant: tuple[int, ...]
    header: HeaderStyle = "vos"
    plane_start_codes: tuple[bool, ...] = ()
    time_codes: bool = False
    profile_and_level_indication: int | None = None
    partial_mask_type: int = 1

    def __post_init__(self) -> None:
        n = len(self.plane_frames)
        if len(self.intra) != n or len(self.fap_quant) != n:
            raise UsageError("plane_frames, intra and fap_quant must have one entry per plane")
        # map over the planes rather than a generator: a decoded stream has a plane per frame
        if not all(map(lt, self.plane_frames, self.plane_frames[1:])):
            raise UsageError("plane_frames must increase")
        if n and (self.plane_frames[0] != 0 or not self.intra[0] or self.plane_frames[-1] >= self.num_frames):
            raise UsageError("the first plane must be an I plane at frame 0, the last inside the table")
        if n and self.fap_quant.count(self.fap_quant[0]) == n:  # one fap_quant throughout: nothing to check
            return
        p_planes = list(map(not_, self.intra[1:]))  # plane j + 1 is a P plane: its fap_quant is plane j's
        if any(map(ne, compress(self.fap_quant, p_planes), compress(self.fap_quant[1:], p_planes))):
            raise UsageError("fap_quant can only change at an I plane")

    @property
    def num_planes(self) -> int:
        return len(self.plane_frames)

    def frame_types(self) -> str:
        """One character per frame: ``I``, ``P``, or ``-`` for a skipped frame."""
        out = ["-"] * self.num_frames
        for frame, intra in zip(self.plane_frames, self.intra):
            out[frame] = "I" if intra else "P"
        return "".join(out)

    def skips(self) -> tuple[int, ...]:
        """number_of_frames_to_skip of each plane."""
        ends = [*self.plane_frames[1:], self.num_frames]
        return tuple(e - f - 1 for f, e in zip(self.plane_frames, ends))

    def encoder_options(self) -> EncoderOptions:
        """Options that write this stream's framing (the plane pattern itself goes in as ``pattern``)."""
        starts = self.plane_start_codes
        if starts and all(starts):
            style: StartCodeStyle = "all"
        elif starts and any(starts):
            style = "intra"
        else:
            style = "none"
        return EncoderOptions(
            fap_quant=self.fap_quant[0] if self.fap_quant else 1,
            intra_period=0,
            time_codes=self.time_codes,
            plane_start_codes=style,
            header=self.header,
            partial_mask_type=self.partial_mask_type,
            profile_and_level_indication=self.profile_and_level_indication or DEFAULT_PROFILE,
        )
