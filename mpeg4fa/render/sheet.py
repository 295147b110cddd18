"""Contact sheets: the 14 visemes (with sil, the neutral face) and the 6 expressions at full intensity.

Each cell is one frame of FAP 1 (viseme_select1 = v, viseme_blend = 63) or FAP 2 (expression_select1 = e,
intensity1 = 63) written out through the interop tables, exactly as an animation frame is.
"""

from __future__ import annotations

import numpy as np

from ..errors import UsageError
from ..face.tables import EXPRESSIONS, VISEMES
from ..table.fap_table import FapTable
from .deform import deform, low_level_faps
from .draw import FACE_VIEW, LOWER_FACE_VIEW, STYLE, Image, ImageDraw, ImageFont, View, draw_pose, montage

__all__ = ["SHEETS", "SHEET_VIEWS", "contact_sheet", "sheet_cells", "sheet_table"]

SHEETS = ("visemes", "expressions")
SHEET_VIEWS: dict[str, View] = {"visemes": LOWER_FACE_VIEW, "expressions": FACE_VIEW}
"""The visemes are drawn brows to chin (the mouth is what differs), the expressions as the whole head."""
_LABEL_TEXT: tuple[int, int, int] = (52, 60, 72)
_NOTE_TEXT: tuple[int, int, int] = (110, 118, 130)


def sheet_table(kind: str) -> tuple[FapTable, list[tuple[str, str]]]:
    """One frame per cell, and each cell's (label, note)."""
    frames: list[dict[int, tuple[int, ...]]]
    if kind == "visemes":
        frames = [{1: (v.number, 0, 63, 0)} for v in VISEMES]
        labels = [(f"{v.number} {v.name}", ", ".join(v.phonemes) if v.phonemes else "neutral") for v in VISEMES]
    elif kind == "expressions":
        chosen = [e for e in EXPRESSIONS if e.number > 0]
        frames = [{2: (e.number, 63, 0, 0, 0, 0)} for e in chosen]
        labels = [(f"{e.number} {e.name}", "intensity 63") for e in chosen]
    else:
        raise UsageError(f"unknown sheet {kind!r} (expected one of {', '.join(SHEETS)})")
    return FapTable.from_frames(25, frames), labels


Font = ImageFont.ImageFont | ImageFont.FreeTypeFont


def _font(size: int) -> Font:
    try:
        return ImageFont.load_default(size=size)  # Pillow's bundled FreeType font: the same on every machine
    except (TypeError, ImportError):  # Pillow < 10.1 or no FreeType: the fixed bitmap font
        return ImageFont.load_default()


def _centred(d: ImageDraw.ImageDraw, x: float, y: float, text: str, font: Font, fill: tuple[int, int, int]) -> None:
    d.text((x - d.textlength(text, font=font) / 2, y), text, fill=fill, font=font)


def sheet_cells(kind: str, cell: int = 256) -> list[Image.Image]:
    """The faces of the sheet ``kind``, ``cell`` px square, without their labels (the tests measure these)."""
    table, _ = sheet_table(kind)
    return [draw_pose(deform(np.asarray(faps)), cell, view=SHEET_VIEWS[kind]) for faps in low_level_faps(table)]


def contact_sheet(kind: str, cell: int = 256, columns: int | None = None) -> Image.Image:
    """The sheet ``kind`` ("visemes" or "expressions"), ``cell`` px per face.

    Raises:
        UsageError: unknown kind or a cell size outside 64..1024.
    """
    if not 64 <= cell <= 1024:
        raise UsageError(f"sheet cell size must be 64..1024 px, got {cell}")
    _, labels = sheet_table(kind)
    columns = columns or (5 if kind == "visemes" else 3)
    strip = max(18, round(cell * 0.17))
    big, small = _font(max(10, round(strip * 0.46))), _font(max(8, round(strip * 0.34)))
    cells = []
    for face, (label, note) in zip(sheet_cells(kind, cell), labels):
        framed = Image.new("RGB", (cell, cell + strip), STYLE.background)
        framed.paste(face, (0, 0))
        d = ImageDraw.Draw(framed)
        _centred(d, cell / 2, cell + strip * 0.02, label, big, _LABEL_TEXT)
        _centred(d, cell / 2, cell + strip * 0.56, note, small, _NOTE_TEXT)
        cells.append(framed)
    return montage(cells, columns, STYLE.background)
