"""FAP tables as .npz (a zip of .npy arrays, as numpy.savez writes it).

Members: ``format`` (str ``"mpeg4fa-fap-table"``), ``version`` (1), ``fps_num`` and ``fps_den`` (the exact
frame rate), ``mask`` (n, 68) bool and ``values`` (n, 76) int32, all 0-d except the last two.

The writer builds the zip itself with a fixed date, host system, attributes and compression level, so
equal tables give equal bytes on every OS (numpy.savez_compressed leaves the host system and zip64
extras to zipfile, and its layout is a numpy internal).  The reader never trusts a header: it reads each
member's .npy header first and checks dtype, shape (at most ``frame_limit`` rows: the archive's budget) and the member's size before
it allocates anything, and it never unpickles.
"""

from __future__ import annotations

import io
import struct
import warnings
import zipfile
import zlib
from fractions import Fraction
from typing import Any

import numpy as np
import numpy.typing as npt

from ..errors import InputError, UsageError
from ..face.tables import NUM_FAPS
from ..numtext import shown
from .fap_table import (
    NUM_FIELDS,
    UNCLAMPED_NOTE,
    FapTable,
    beyond_clamp,
    check_field_value,
    field_fap,
    frame_limit,
    frame_limit_hint,
    parse_fps,
)
from .loaded import LoadedTable

__all__ = ["MAX_HEADER_BYTES", "read_npz_bytes", "write_npz_bytes"]

FORMAT_NAME = "mpeg4fa-fap-table"
FORMAT_VERSION = 1
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)  # the earliest date zip can store
_MEMBERS = ("format", "version", "fps_num", "fps_den", "mask", "values")
_MAX_STRING = 64  # characters in the format string
MAX_HEADER_BYTES = 4096
"""The longest .npy header read (ours are 118 bytes; numpy's own limit is 10,000)."""
_FIELD_MASK_INDEX = np.array([field_fap(c) - 1 for c in range(NUM_FIELDS)])
# Errors zipfile, zlib and numpy's header parser raise on malformed archives (RuntimeError covers
# encrypted members and NotImplementedError for unknown compression methods).
_ARCHIVE_ERRORS = (
    zipfile.BadZipFile,
    zipfile.LargeZipFile,
    RuntimeError,
    ValueError,
    TypeError,
    KeyError,
    OSError,
    EOFError,
    zlib.error,
    struct.error,
    SyntaxError,
    OverflowError,
)


def write_npz_bytes(table: FapTable) -> bytes:
    """The .npz bytes of ``table`` (deterministic for a given zlib)."""
    arrays: dict[str, npt.NDArray[Any]] = {
        "format": np.array(FORMAT_NAME),
        "version": np.array(FORMAT_VERSION, dtype=np.int64),
        "fps_num": np.array(table.fps.numerator, dtype=np.int64),
        "fps_den": np.array(table.fps.denominator, dtype=np.int64),
        "mask": np.ascontiguousarray(table.mask, dtype=np.bool_),
        "values": np.ascontiguousarray(table.values, dtype="<i4"),
    }
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as archive:
        for name, array in arrays.items():
            buf = io.BytesIO()
            np.lib.format.write_array(buf, array, version=(1, 0), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = 3  # ZipInfo picks the host OS otherwise
            info.external_attr = 0o644 << 16
            archive.writestr(info, buf.getvalue(), compress_type=zipfile.ZIP_DEFLATED, compresslevel=6)
    return out.getvalue()


def _read_member(
    archive: zipfile.ZipFile,
    name: str,
    kinds: str,
    max_itemsize: int,
    ndim: int,
    fail: Any,
    limit: int = 0,
    hint: str | None = None,
) -> npt.NDArray[Any]:
    """One member's array, after checking its header against what the layout allows."""
    member = f"{name}.npy"
    info = archive.getinfo(member)
    with archive.open(info) as f:
        shape, fortran, dtype, header_end = _read_header(f, member, fail)
        if dtype.kind not in kinds or dtype.hasobject or dtype.itemsize > max_itemsize or dtype.names:
            raise fail(member, f"unexpected dtype {dtype.str}")
        if len(shape) != ndim:
            raise fail(member, f"expected {ndim} dimension(s), found shape {shape}")
        if ndim == 2:
            width = NUM_FAPS if name == "mask" else NUM_FIELDS
            if shape[1] != width or not 0 <= shape[0] <= limit:
                error = fail(member, f"expected shape (n, {width}) with n <= {limit}, found {shape}")
                error.hint = hint if shape[1] == width else None
                raise error
        size = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
        if info.file_size != header_end + size:
            raise fail(member, f"expected {header_end + size} bytes for shape {shape}, found {info.file_size}")
        data = f.read(size + 1)  # reading to the end also makes zipfile check the CRC
        if len(data) != size:
            raise fail(member, f"expected {size} bytes of data, found {len(data)}")
    array = np.frombuffer(data, dtype=dtype)
    return array.reshape(shape, order="F" if fortran else "C")


def _read_header(f: Any, member: str, fail: Any) -> tuple[tuple[int, ...], bool, np.dtype[Any], int]:
    """(shape, fortran order, dtype, bytes up to the data) of a .npy member, its header read within bounds.

    The magic, the version and the header's length are read here, and the length is checked (at most
    ``MAX_HEADER_BYTES``) before the header is: numpy's own reader takes a version 2.0 length of up to 4 GiB
    (the inflated member supplies the bytes).  numpy then parses the header text (``ast.literal_eval``): what
    it raises on a malformed one (``tokenize.TokenError`` for an unclosed bracket or string, ValueError,
    SyntaxError, ...) becomes an InputError naming the member.
    """
    prefix = f.read(8)
    if len(prefix) < 8 or prefix[:6] != b"\x93NUMPY":
        raise fail(member, f"expected a .npy array (the magic \\x93NUMPY), found {prefix[:8]!r}")
    version = (prefix[6], prefix[7])
    if version not in ((1, 0), (2, 0)):
        raise fail(member, f"expected .npy format version 1.0 or 2.0, found {version[0]}.{version[1]}")
    width = 2 if version == (1, 0) else 4
    raw_length = f.read(width)
    if len(raw_length) < width:
        raise fail(member, "expected the length of the .npy header, found the end of the member")
    length = int.from_bytes(raw_length, "little")
    if length > MAX_HEADER_BYTES:
        raise fail(member, f"expected a .npy header of at most {MAX_HEADER_BYTES} bytes, found a length of {length}")
    header = f.read(length)
    if len(header) < length:
        raise fail(member, f"expected a .npy header of {length} bytes, found {len(header)}")
    buf = io.BytesIO(prefix + raw_length + header)
    try:
        np.lib.format.read_magic(buf)
        read = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
        with warnings.catch_warnings():  # a hostile header's "\e" must not print Python's escape warnings
            warnings.simplefilter("ignore")
            shape, fortran, dtype = read(buf)
    except Exception as e:  # noqa: BLE001 - numpy's parser on untrusted text: any failure is a bad header
        text = header.decode("latin-1").strip()
        raise fail(
            member, f"expected a .npy header numpy reads, found {shown(text)} ({type(e).__name__}: {str(e)[:80]})"
        ) from None
    return shape, fortran, dtype, 8 + width + length


def read_npz_bytes(data: bytes, source: str = "<input>", *, max_frames: int | None = None) -> LoadedTable:
    """Parse the .npz written by :func:`write_npz_bytes` (or by ``numpy.savez`` with the same arrays).

    ``max_frames``: the most rows (None: the cap in force, else the budget of the archive's size, before
    decompression: ``frame_limit``), checked on the .npy headers before anything is inflated.

    Raises:
        InputError: not a zip, missing or malformed members, wrong values (naming the member).
    """

    def fail(member: str | None, message: str) -> InputError:
        return InputError(f"{member}: {message}" if member else message, source=source)

    member = None
    limit = frame_limit(len(data), max_frames)
    hint = frame_limit_hint(limit, len(data))
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            names = set(archive.namelist())
            for name in sorted(names):
                if not name.endswith(".npy") or name[:-4] not in _MEMBERS:
                    raise fail(name, f"expected only the members {', '.join(m + '.npy' for m in _MEMBERS)}")
            for name in _MEMBERS:
                if f"{name}.npy" not in names:
                    raise fail(None, f"expected a member {name}.npy, found none")
            arrays: dict[str, npt.NDArray[Any]] = {}
            for name in _MEMBERS:
                member = f"{name}.npy"
                if name == "format":
                    arrays[name] = _read_member(archive, name, "U", 4 * _MAX_STRING, 0, fail)
                elif name == "mask":
                    arrays[name] = _read_member(archive, name, "b", 1, 2, fail, limit, hint)
                else:
                    arrays[name] = _read_member(archive, name, "iu", 8, 0 if name != "values" else 2, fail, limit, hint)
    except InputError:
        raise
    except _ARCHIVE_ERRORS as e:
        where = f"{member}: " if member else ""
        raise InputError(
            f"{where}expected a .npz archive of .npy arrays: {type(e).__name__}: {e}", source=source
        ) from None
    if str(arrays["format"][()]) != FORMAT_NAME:
        raise fail("format.npy", f"expected {FORMAT_NAME!r}, found {str(arrays['format'][()])!r}")
    if int(arrays["version"][()]) != FORMAT_VERSION:
        raise fail("version.npy", f"expected {FORMAT_VERSION}, found {int(arrays['version'][()])}")
    try:
        fps = parse_fps(Fraction(int(arrays["fps_num"][()]), int(arrays["fps_den"][()])))
    except (UsageError, ZeroDivisionError):
        raise fail("fps_num.npy", "expected fps_num / fps_den to be a frame rate in (0, 1000]") from None
    mask = arrays["mask"]
    raw = arrays["values"]
    if mask.shape[0] != raw.shape[0]:
        raise fail("values.npy", f"expected {mask.shape[0]} rows like mask.npy, found {raw.shape[0]}")
    values = raw.copy()  # still in the file's dtype, so the range checks below see exact values
    absent = ~mask[:, _FIELD_MASK_INDEX]
    notes: list[str] = []
    stray = int(np.count_nonzero(values[absent]))
    if stray:
        notes.append(f"values.npy: {stray} nonzero value(s) of absent FAPs ignored")
        values[absent] = 0
    unclamped = False
    if values.size:
        for column in range(NUM_FIELDS):
            col = values[:, column]
            for extreme in (int(col.min()), int(col.max())):
                problem = check_field_value(column, extreme)
                if problem is not None and beyond_clamp(column, extreme):
                    unclamped = True
                elif problem is not None:
                    frame = int(np.flatnonzero(col == extreme)[0])
                    raise fail("values.npy", f"frame {frame}: expected a legal value: {problem}")
    if unclamped:
        notes.append(UNCLAMPED_NOTE)
    return LoadedTable(FapTable(fps, mask, values.astype(np.int32), unclamped_fap12=unclamped), tuple(notes))
