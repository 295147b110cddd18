""".fap writers for what particular players read (fba.md s9 "Variants seen").

- ``standard``: the project's canonical writer (``table.fapfile.write_fap_text``): ``2.1 <name> <fps> <n>``,
  68 flags, FAP 1 as 4 and FAP 2 as 6 values.
- ``xface``: Xface's own header ``2.1 Xface::FapFile <fps> <n>`` (the ``name`` argument is not used), 68
  flags, FAP 1 as 4 and FAP 2 as 6 values [XF].  Xface reads fps as a float and casts it to short, so a
  non-integral rate plays at its integer part (reported by :func:`dialect_losses`).
- ``greta``: ``2.1 <name> <fps> <n>``, **69** mask flags per frame (Greta's FAPType counts a null_fap at
  index 0, NUMFAPS = 70; the 69th flag is 0) and **single values** for FAP 1 and FAP 2 [GR].  A single
  FAP 1 value is one viseme at full weight, a single FAP 2 value one expression at intensity 63 (how the
  project reader takes them), so a blend is written as its dominant viseme (viseme_select1 when
  viseme_blend >= 32, else select2) and two expressions as the stronger one (select1 on a tie, 0 when its
  intensity is 0).  fps is written as an integer (Greta reads an int); a non-integral rate is rounded half
  up, with no ``# fps=`` comment (it would disagree with the header by more than the project reader's 0.01
  tolerance), so the rate is lost.  Use --expand-visemes / --expand-expressions to keep the shapes exactly.

Frame numbers are 0-based in every dialect; the lines end in LF with a final newline.  Like the standard
writer, xface carries the exact rate of a non-integral fps in a ``# fps=N/D`` comment (Xface skips ``#``
lines), so the project's reader restores it.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import numpy.typing as npt

from ..errors import UsageError
from ..face.tables import NUM_FAPS
from ..table.fap_table import FapTable, format_fps
from ..table.fapfile import write_fap_text

__all__ = ["FAP_DIALECTS", "dialect_losses", "write_fap_dialect"]

FAP_DIALECTS: tuple[str, ...] = ("standard", "xface", "greta")

_FIELD_FAP = np.array([1] * 4 + [2] * 6 + list(range(3, NUM_FAPS + 1))) - 1


def _decimal_fps(fps: Fraction) -> str:
    if fps.denominator == 1:
        return str(fps.numerator)
    milli = int(fps * 1000 + Fraction(1, 2))
    return f"{milli // 1000}.{milli % 1000:03d}".rstrip("0").rstrip(".")


def _safe_name(name: str) -> str:
    return "_".join(str(name).split()) or "mpeg4fa"


def _greta_single(values: npt.NDArray[np.int32]) -> tuple[int, int]:
    """The single FAP 1 and FAP 2 values Greta's form can carry for one frame's fields."""
    v1, v2, blend = int(values[0]), int(values[1]), int(values[2])
    viseme = v1 if blend >= 32 else v2
    e1, i1, e2, i2 = (int(x) for x in values[4:8])
    expression, intensity = (e1, i1) if i1 >= i2 else (e2, i2)
    return viseme, expression if intensity > 0 else 0


def write_fap_dialect(table: FapTable, dialect: str, name: str = "mpeg4fa") -> str:
    """The .fap text of ``table`` in ``dialect`` (standard, xface, greta).

    Raises:
        UsageError: unknown dialect.
    """
    if dialect == "standard":
        return write_fap_text(table, name)
    if dialect not in FAP_DIALECTS:
        raise UsageError(f"unknown .fap dialect {dialect!r} (expected one of {', '.join(FAP_DIALECTS)})")
    fps = table.fps
    if dialect == "xface":
        lines = [f"2.1 Xface::FapFile {_decimal_fps(fps)} {table.num_frames}"]
    else:
        lines = [f"2.1 {_safe_name(name)} {int(fps + Fraction(1, 2))} {table.num_frames}"]
    if fps.denominator != 1 and dialect == "xface":
        lines.append(f"# fps={format_fps(fps)}")
    mask = table.mask
    values = table.values
    present = mask[:, _FIELD_FAP]
    for k in range(table.num_frames):
        flags = ["1" if f else "0" for f in mask[k].tolist()]
        if dialect == "xface":
            lines.append(" ".join(flags))
            lines.append(" ".join([str(k), *map(str, values[k][present[k]].tolist())]))
            continue
        lines.append(" ".join([*flags, "0"]))
        out = [str(k)]
        single1, single2 = _greta_single(values[k])
        if mask[k, 0]:
            out.append(str(single1))
        if mask[k, 1]:
            out.append(str(single2))
        out.extend(map(str, values[k][10:][mask[k, 2:]].tolist()))
        lines.append(" ".join(out))
    return "\n".join(lines) + "\n"


def dialect_losses(table: FapTable, dialect: str) -> tuple[str, ...]:
    """What ``dialect`` cannot carry of ``table``, one message each (empty: the file reads back equal).

    Raises:
        UsageError: unknown dialect.
    """
    if dialect not in FAP_DIALECTS:
        raise UsageError(f"unknown .fap dialect {dialect!r} (expected one of {', '.join(FAP_DIALECTS)})")
    out: list[str] = []
    fps = table.fps
    if dialect == "xface" and fps.denominator != 1:
        out.append(f"Xface casts the frame rate to an integer: {format_fps(fps)} fps plays at {int(fps)} fps")
    if dialect != "greta":
        return tuple(out)
    if fps.denominator != 1:
        out.append(f"Greta reads an integer frame rate: {format_fps(fps)} written as {int(fps + Fraction(1, 2))}")
    v = table.values.astype(np.int64)
    mask = table.mask
    # Visible losses only: one viseme at full weight, or one expression at 63 (or none), survive.
    single_viseme = (v[:, 2] == 63) | (v[:, 2] == 0) | (v[:, 0] == v[:, 1])
    lossy1 = mask[:, 0] & ~(single_viseme & (v[:, 3] == 0))
    active1 = (v[:, 4] > 0) & (v[:, 5] > 0)
    active2 = (v[:, 6] > 0) & (v[:, 7] > 0)
    one_full = (active1 & ~active2 & (v[:, 5] == 63)) | (active2 & ~active1 & (v[:, 7] == 63))
    lossy2 = mask[:, 1] & ~(one_full | (~active1 & ~active2))
    if lossy1.any():
        out.append(
            f"Greta takes one viseme per frame: {int(lossy1.sum())} frame(s) with a viseme blend written "
            "as their dominant viseme (--expand-visemes keeps the blend as low-level FAPs)"
        )
    if lossy2.any():
        out.append(
            f"Greta takes one expression at full intensity per frame: {int(lossy2.sum())} frame(s) "
            "written as their stronger expression (--expand-expressions keeps them as low-level FAPs)"
        )
    return tuple(out)
