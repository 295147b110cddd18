"""Drawing a face with Pillow: flat colours, smooth curves, deterministic pixels.

Everything is drawn on a canvas ``supersample`` times the output size and scaled down with LANCZOS, which
gives anti-aliased curves without Pillow's (absent) anti-aliased polygon drawing.  The order is back to
front: background, neck and shirt, ears, head, hair, cheeks, eyebrows, eyes (white, iris clipped to the
lids, lash line), nose, lips, then the mouth opening (interior, tongue, teeth, clipped to the inner lips).
The same contours always give the same pixels: no randomness, no clock, no threads.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..errors import UsageError
from .contours import Contours, face_contours
from .deform import Pose

try:
    from PIL import Image, ImageChops, ImageDraw, ImageFilter, ImageFont
except ImportError:  # pragma: no cover - exercised only without the extra
    raise UsageError("rendering needs Pillow: pip install 'mpeg4fa[render]'") from None

__all__ = [
    "FACE_VIEW",
    "HEAD_VIEW",
    "LOWER_FACE_VIEW",
    "STYLE",
    "Image",
    "ImageChops",
    "ImageDraw",
    "ImageFont",
    "Style",
    "View",
    "draw_contours",
    "draw_pose",
    "montage",
    "supersample_for",
]  # Image, ImageChops, ImageDraw, ImageFont: the other modules import Pillow through here, for its missing-extra error

Array = npt.NDArray[np.float64]
Rgb = tuple[int, int, int]


@dataclass(frozen=True)
class View:
    """The square of the face's plane (mm) that fills the image: centre and side."""

    cx: float
    cy: float
    span: float


HEAD_VIEW = View(0.0, -10.0, 300.0)
"""Head and shoulders."""
FACE_VIEW = View(0.0, 4.0, 270.0)
"""Tighter, for the expression sheet: the whole head."""
LOWER_FACE_VIEW = View(0.0, -30.0, 170.0)
"""Brows to chin, for the viseme sheet: the mouth is 1.6 times as large as in FACE_VIEW."""


@dataclass(frozen=True)
class Style:
    background: Rgb = (236, 241, 246)
    skin: Rgb = (245, 206, 176)
    skin_shadow: Rgb = (226, 178, 146)
    skin_line: Rgb = (205, 146, 114)
    hair: Rgb = (78, 54, 41)
    hair_shine: Rgb = (100, 72, 56)
    shirt: Rgb = (74, 118, 168)
    shirt_line: Rgb = (52, 88, 130)
    blush: Rgb = (240, 140, 140)
    brow: Rgb = (84, 58, 44)
    eye_white: Rgb = (252, 251, 247)
    iris: Rgb = (88, 136, 168)
    iris_rim: Rgb = (52, 92, 122)
    pupil: Rgb = (28, 32, 38)
    lash: Rgb = (58, 40, 32)
    upper_lip: Rgb = (196, 106, 106)
    lower_lip: Rgb = (214, 126, 120)
    lip_line: Rgb = (132, 62, 66)
    mouth: Rgb = (92, 30, 40)
    tongue: Rgb = (214, 104, 114)
    teeth: Rgb = (250, 247, 238)
    tooth_gap: Rgb = (222, 214, 200)
    nostril: Rgb = (176, 112, 88)


STYLE = Style()


def supersample_for(size: int) -> int:
    """4x up to 512 px, less above, so that the canvas stays near 2048 px."""
    return max(2, min(4, 2048 // max(size, 1)))


class _Canvas:
    def __init__(self, size: int, view: View, factor: int, background: Rgb) -> None:
        self.px = size * factor
        self.scale = self.px / view.span
        self.x0 = view.cx - view.span / 2
        self.y1 = view.cy + view.span / 2
        self.image = Image.new("RGB", (self.px, self.px), background)
        self.draw = ImageDraw.Draw(self.image)

    def pts(self, mm: Array) -> list[tuple[float, float]]:
        xy = np.empty_like(mm)
        xy[:, 0] = (mm[:, 0] - self.x0) * self.scale
        xy[:, 1] = (self.y1 - mm[:, 1]) * self.scale
        return [(a, b) for a, b in xy.tolist()]  # tolist: the same Python floats, without a call per number

    def width(self, mm: float) -> int:
        return max(1, round(mm * self.scale))

    def polygon(self, mm: Array, fill: Rgb, outline: Rgb | None = None, line_mm: float = 0.0) -> None:
        if len(mm) >= 3:
            self.draw.polygon(self.pts(mm), fill=fill)
            if outline is not None:
                self.line(np.vstack([mm, mm[:1]]), outline, line_mm)

    def line(self, mm: Array, fill: Rgb, line_mm: float) -> None:
        if len(mm) >= 2:
            self.draw.line(self.pts(mm), fill=fill, width=self.width(line_mm), joint="curve")

    def disc(
        self,
        centre: Array,
        radius_mm: float,
        fill: Rgb,
        draw: ImageDraw.ImageDraw | None = None,
        offset: tuple[int, int] = (0, 0),
    ) -> None:
        ((x, y),) = self.pts(centre.reshape(1, 2))
        r = radius_mm * self.scale
        target = draw or self.draw
        target.ellipse((x - r - offset[0], y - r - offset[1], x + r - offset[0], y + r - offset[1]), fill=fill)

    def blob(self, centre: Array, rx_mm: float, ry_mm: float, fill: Rgb) -> None:
        ((x, y),) = self.pts(centre.reshape(1, 2))
        rx, ry = rx_mm * self.scale, ry_mm * self.scale
        self.draw.ellipse((x - rx, y - ry, x + rx, y + ry), fill=fill)

    def box(self, mm: Array, pad: int = 2) -> tuple[int, int, int, int] | None:
        pts = np.array(self.pts(mm))
        left, top = np.floor(pts.min(axis=0)).astype(int) - pad
        right, bottom = np.ceil(pts.max(axis=0)).astype(int) + pad
        left, top = max(int(left), 0), max(int(top), 0)
        right, bottom = min(int(right), self.px), min(int(bottom), self.px)
        if right - left < 1 or bottom - top < 1:
            return None
        return left, top, right, bottom

    def clipped(self, mm: Array, paint: Callable[[ImageDraw.ImageDraw, tuple[int, int]], None]) -> None:
        """Run ``paint`` on a layer that shows only inside the polygon ``mm``."""
        if len(mm) < 3:
            return
        box = self.box(mm)
        if box is None:
            return
        left, top, right, bottom = box
        layer = self.image.crop(box)
        paint(ImageDraw.Draw(layer), (left, top))
        mask = Image.new("L", (right - left, bottom - top), 0)
        ImageDraw.Draw(mask).polygon([(x - left, y - top) for x, y in self.pts(mm)], fill=255)
        self.image.paste(layer, (left, top), mask)

    def soft_disc(self, centre: Array, radius_mm: float, colour: Rgb, strength: float) -> None:
        """A blurred disc blended over the canvas (cheek blush)."""
        ((x, y),) = self.pts(centre.reshape(1, 2))
        r = radius_mm * self.scale
        blur = r * 0.6
        reach = r + 3 * blur
        box = (int(x - reach), int(y - reach), int(x + reach) + 1, int(y + reach) + 1)
        mask = Image.new("L", (box[2] - box[0], box[3] - box[1]), 0)
        ImageDraw.Draw(mask).ellipse(
            (x - r - box[0], y - r - box[1], x + r - box[0], y + r - box[1]), fill=round(255 * strength)
        )
        mask = mask.filter(ImageFilter.GaussianBlur(blur))
        self.image.paste(colour, box, mask)

    def offset(self, mm: Array, at: tuple[int, int]) -> list[tuple[float, float]]:
        return [(x - at[0], y - at[1]) for x, y in self.pts(mm)]


def draw_contours(
    c: Contours, size: int, *, view: View = HEAD_VIEW, style: Style = STYLE, supersample: int | None = None
) -> Image.Image:
    """The face as an RGB image ``size`` x ``size``.

    Raises:
        UsageError: ``size`` outside 16..4096.
    """
    if not 16 <= size <= 4096:
        raise UsageError(f"image size must be 16..4096 px, got {size}")
    factor = supersample or supersample_for(size)
    cv = _Canvas(size, view, factor, style.background)
    s = style

    cv.polygon(c.neck, s.skin_shadow)
    cv.polygon(c.shirt, s.shirt, s.shirt_line, 1.2)
    for ear, fold in zip(c.ears, c.ear_folds):
        cv.polygon(ear, s.skin, s.skin_line, 1.1)
        cv.line(fold, s.skin_line, 1.0)
    cv.polygon(c.outline, s.skin, s.skin_line, 1.3)
    cv.polygon(c.hair, s.hair)
    cv.line(c.hair_shine, s.hair_shine, 3.0)
    for cheek in c.cheeks:
        cv.soft_disc(cheek, 10.0, s.blush, 0.28)
    for brow in c.brows:
        cv.polygon(brow, s.brow)

    for k, eye in enumerate(c.eyes):
        iris, pupil = c.irises[k], c.pupil_radii[k]

        def paint_eye(
            d: ImageDraw.ImageDraw, at: tuple[int, int], iris: Array = iris, pupil: float = pupil, eye: Array = eye
        ) -> None:
            d.polygon(cv.offset(eye, at), fill=s.eye_white)
            cv.disc(iris, c.iris_radius, s.iris_rim, d, at)
            cv.disc(iris, c.iris_radius * 0.86, s.iris, d, at)
            cv.disc(iris, pupil, s.pupil, d, at)
            cv.disc(iris + np.array([-0.3, 0.35]) * c.iris_radius, c.iris_radius * 0.2, s.eye_white, d, at)

        cv.clipped(eye, paint_eye)
        cv.line(c.lower_lids[k], s.skin_line, 0.7)
        cv.line(c.upper_lids[k], s.lash, 1.4)
        cv.line(c.creases[k], s.skin_line, 0.6)

    for stroke in c.nose:
        cv.line(stroke, s.skin_line, 1.0)
    for nostril in c.nostrils:
        cv.blob(nostril, 1.6, 0.9, s.nostril)

    cv.polygon(c.lips, s.lower_lip)
    cv.polygon(c.upper_lip, s.upper_lip)

    def paint_mouth(d: ImageDraw.ImageDraw, at: tuple[int, int]) -> None:
        d.polygon(cv.offset(c.inner_mouth, at), fill=s.mouth)
        lower_gaps, upper_gaps = c.tooth_gaps[len(c.tooth_gaps) // 2 :], c.tooth_gaps[: len(c.tooth_gaps) // 2]
        if not c.tongue_out:
            d.polygon(cv.offset(c.tongue, at), fill=s.tongue)
        d.polygon(cv.offset(c.lower_teeth, at), fill=s.teeth)
        for gap in lower_gaps:
            d.line(cv.offset(gap, at), fill=s.tooth_gap, width=cv.width(0.35))
        if c.tongue_out:  # the tip thrust between the teeth lies over the lower incisors, under the upper ones
            d.polygon(cv.offset(c.tongue, at), fill=s.tongue)
        d.polygon(cv.offset(c.upper_teeth, at), fill=s.teeth)
        for gap in upper_gaps:
            d.line(cv.offset(gap, at), fill=s.tooth_gap, width=cv.width(0.35))

    if _area_px(cv, c.inner_mouth) > 1.0:
        cv.clipped(c.inner_mouth, paint_mouth)
    cv.line(c.inner_upper, s.lip_line, 0.8)
    cv.line(c.inner_lower, s.lip_line, 0.8)
    if factor == 1:
        return cv.image
    # box-reduce to twice the size first (exact coverage, fast), then LANCZOS the last factor of 2
    return cv.image.resize((size, size), Image.Resampling.LANCZOS, reducing_gap=2.0)


def _area_px(cv: _Canvas, mm: Array) -> float:
    pts = np.array(cv.pts(mm))
    x, y = pts[:, 0], pts[:, 1]
    return abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))) / 2


def draw_pose(
    pose: Pose, size: int, *, view: View = HEAD_VIEW, style: Style = STYLE, supersample: int | None = None
) -> Image.Image:
    """:func:`draw_contours` of the pose's :func:`~.contours.face_contours`."""
    return draw_contours(face_contours(pose), size, view=view, style=style, supersample=supersample)


def montage(images: Sequence[Image.Image], columns: int, background: Rgb) -> Image.Image:
    """Equal-sized images in a grid, row by row."""
    w, h = images[0].size
    rows = -(-len(images) // columns)
    sheet = Image.new("RGB", (w * columns, h * rows), background)
    for k, im in enumerate(images):
        sheet.paste(im, ((k % columns) * w, (k // columns) * h))
    return sheet
