"""Reading inputs and writing outputs safely: ``-`` is stdin/stdout, and files are written atomically.

An output file is first written to a temporary file in the same folder and renamed over the target only
when complete, so an error or Ctrl-C never leaves a partial file and never damages an existing one.

Within an :func:`output_group` (the command line runs every command in one) the outputs appear together:
each is written to its temporary file, and they are renamed into place, and stdout written, only when the
whole command has succeeded; if it fails, none is (a command with two outputs leaves both or neither).

A temporary file is named ``.NAME.PID.XXXXXXXX.part`` beside the output NAME (PID: the writing process).
A process killed outright (SIGKILL, a crash, a power cut) cannot remove its own, so writing NAME first
removes the ones of that naming whose process is gone.
"""

from __future__ import annotations

import os
import re
import shutil
import sys
import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path
from typing import BinaryIO

from .errors import InputError, UsageError

__all__ = [
    "MAX_INPUT_BYTES",
    "OutputGroup",
    "display_name",
    "open_output",
    "output_group",
    "read_input_bytes",
    "remove_stale_parts",
    "write_output_bytes",
]

MAX_INPUT_BYTES = 1 << 30
"""Inputs larger than 1 GiB are refused before they are read."""


def display_name(path: str | os.PathLike[str]) -> str:
    return "<stdin>" if str(path) == "-" else str(path)


def read_input_bytes(path: str | os.PathLike[str], limit: int = MAX_INPUT_BYTES) -> bytes:
    """The whole input (``-`` = stdin), refusing more than ``limit`` bytes.

    Raises:
        InputError: unreadable, missing, or too large.
    """
    name = display_name(path)
    try:
        if str(path) == "-":
            data = _read_at_most(sys.stdin.buffer, limit + 1)
        else:
            size = os.path.getsize(path)
            if size > limit:
                raise InputError(f"input is {size} bytes; the limit is {limit}", source=name)
            with open(path, "rb") as f:
                data = _read_at_most(f, limit + 1, size + 1)
    except OSError as e:
        raise InputError(f"cannot read: {e.strerror or e}", source=name) from None
    if len(data) > limit:
        raise InputError(f"input is larger than the limit of {limit} bytes", source=name)
    return data


_READ_CHUNK = 1 << 20


def _read_at_most(f: BinaryIO, limit: int, first: int = _READ_CHUNK) -> bytes:
    """Up to ``limit`` bytes of ``f``, read ``first`` bytes and then 1 MiB at a time.

    ``f.read(limit)`` would reserve ``limit`` bytes at once (a buffered read of n bytes allocates n up
    front): 1 GiB of address space for every input, which fails under a memory limit.
    """
    parts: list[bytes] = []
    total = 0
    want = min(limit, max(first, 1))
    while total < limit:
        piece = f.read(want)
        if not piece:
            break
        parts.append(piece)
        total += len(piece)
        want = min(_READ_CHUNK, limit - total)
    return b"".join(parts)  # one part: the part itself, not a copy


_STALE_PART = re.compile(r"([1-9][0-9]{0,9})\.[a-z0-9_]{8}\.part")  # after ".NAME.": PID, mkstemp's 8 letters


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):  # another user's process, or not a PID of this system
        return True
    return True


def remove_stale_parts(path: str | os.PathLike[str]) -> list[str]:
    """Remove the temporary files of output ``path`` (``.NAME.PID.XXXXXXXX.part`` beside it) that a process
    left when it was killed: only that exact naming, only when the process PID is no longer running.
    Returns the names removed."""
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    prefix = f".{target.name}."
    removed: list[str] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        if not entry.name.startswith(prefix):
            continue
        found = _STALE_PART.fullmatch(entry.name, len(prefix))
        if found is None or int(found.group(1)) == os.getpid() or _alive(int(found.group(1))):
            continue
        try:
            if entry.is_file(follow_symlinks=False):
                os.unlink(entry.path)
                removed.append(entry.name)
        except OSError:
            pass
    return removed


class _Pending:
    """One output being written: a temporary file beside the target, renamed over it when complete."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.name = str(path)
        self.target = Path(path)
        folder = self.target.parent if str(self.target.parent) else Path(".")
        remove_stale_parts(self.target)
        try:
            prefix = f".{self.target.name}.{os.getpid()}."
            fd, self.tmp = tempfile.mkstemp(prefix=prefix, suffix=".part", dir=folder)
        except OSError as e:
            raise self.error(e) from None
        try:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(self.tmp, 0o666 & ~umask)  # mkstemp makes 0600; an output file gets the usual mode
            self.file: BinaryIO = os.fdopen(fd, "wb")
        except OSError as e:
            os.close(fd)
            self.discard()
            raise self.error(e) from None

    def error(self, e: OSError) -> InputError:
        return InputError(f"cannot write: {e.strerror or e}", source=self.name)

    def finish(self) -> None:
        """Flush the data to the disk and close the file."""
        try:
            self.file.flush()
            os.fsync(self.file.fileno())
            self.file.close()
        except OSError as e:
            raise self.error(e) from None

    def commit(self) -> None:
        try:
            os.replace(self.tmp, self.target)
        except OSError as e:
            raise self.error(e) from None

    def discard(self) -> None:
        try:
            self.file.close()
        except (AttributeError, OSError):
            pass
        try:
            os.unlink(self.tmp)
        except OSError:
            pass


class OutputGroup:
    """Outputs that appear together: files complete in their temporary files, and what goes to stdout."""

    def __init__(self) -> None:
        self.files: list[_Pending] = []
        self.stdout: list[BinaryIO | bytes] = []  # spooled or held, written at commit

    def add(self, pending: _Pending) -> None:
        for other in self.files:
            if os.path.abspath(other.target) == os.path.abspath(pending.target):
                pending.discard()
                raise UsageError(f"two outputs of this command are the same file: {pending.name}")
        self.files.append(pending)

    def commit(self) -> None:
        """Rename every file into place (after checking that each can be), then write stdout's part."""
        try:
            for pending in self.files:
                if os.path.isdir(pending.target):
                    raise InputError("cannot write: Is a directory", source=pending.name)
            while self.files:
                self.files[0].commit()
                self.files.pop(0)
        except BaseException:
            self.discard()
            raise
        out = sys.stdout.buffer
        for part in self.stdout:
            if isinstance(part, bytes):
                out.write(part)
            else:
                part.seek(0)
                shutil.copyfileobj(part, out, 1 << 20)
                part.close()
        self.stdout.clear()
        out.flush()

    def discard(self) -> None:
        """Remove every temporary file; nothing is written."""
        for pending in self.files:
            pending.discard()
        self.files.clear()
        for part in self.stdout:
            if not isinstance(part, bytes):
                part.close()
        self.stdout.clear()


_group: ContextVar[OutputGroup | None] = ContextVar("mpeg4fa_output_group", default=None)


@contextmanager
def output_group() -> Iterator[OutputGroup]:
    """Outputs written within the block (:func:`open_output`, :func:`write_output_bytes`) appear together
    when the block ends normally, none when it raises, is interrupted or calls ``discard()``.  Within an
    outer group the block belongs to it."""
    outer = _group.get()
    if outer is not None:
        yield outer
        return
    group = OutputGroup()
    token = _group.set(group)
    try:
        yield group
    except BaseException:
        group.discard()
        raise
    finally:
        _group.reset(token)
    group.commit()


@contextmanager
def open_output(path: str | os.PathLike[str]) -> Iterator[BinaryIO]:
    """A binary file to write ``path`` through, atomically (``-`` = stdout): a temporary file in the target
    folder, renamed over the target when the block ends normally, removed when it raises or is
    interrupted.  For outputs written piece by piece (a WAV, an animation) without holding them whole.

    Raises:
        InputError: the folder or the file cannot be written (the error names the path).
    """
    group = _group.get()
    if str(path) == "-":
        if group is None:
            yield sys.stdout.buffer
            sys.stdout.buffer.flush()
        else:  # held until the group's files are in place
            spool = tempfile.SpooledTemporaryFile(max_size=8 << 20)  # noqa: SIM115 - kept until the commit
            try:
                yield spool  # type: ignore[misc]
            except BaseException:
                spool.close()
                raise
            group.stdout.append(spool)  # type: ignore[arg-type]
        return
    pending = _Pending(path)
    try:
        yield pending.file
        pending.finish()
        if group is None:
            pending.commit()
        else:
            group.add(pending)
    except OSError as e:  # the block writes to the file: a full disk, a quota
        pending.discard()
        raise pending.error(e) from None
    except BaseException:
        pending.discard()
        raise


def check_output_place(path: str | os.PathLike[str], inputs: Sequence[str | os.PathLike[str] | None] = ()) -> None:
    """Before any work: output ``path`` can be made (its folder exists and can be written, it is not a
    folder) and is none of ``inputs`` (the same file by device and inode, whatever the names).  ``-`` is
    stdout and always fine.

    Raises:
        InputError: the place cannot be written (exit 1, as a write that fails later: the file system, not the
            command line, says no), naming the output.
        UsageError: the output is an input (what the command line alone got wrong).
    """
    if str(path) == "-":
        return
    target = Path(path)
    folder = target.parent
    if target.is_dir():
        raise InputError("cannot write: it is a folder", source=str(path))
    if not folder.is_dir():
        raise InputError(f"cannot write: there is no folder {str(folder)!r}", source=str(path))
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"cannot write: the folder {str(folder)!r} is not writable", source=str(path))
    for other in inputs:
        if other is None or str(other) == "-":
            continue
        try:
            same = os.path.samefile(target, other)
        except OSError:  # one of them does not exist (yet)
            continue
        if same:
            raise UsageError(f"{path}: the output is also an input ({other}): refusing to overwrite it")


def write_output_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (``-`` = stdout).

    Raises:
        InputError: the folder cannot be written (the error names the path).
    """
    if str(path) == "-":
        group = _group.get()
        if group is not None:
            group.stdout.append(data)  # held until the group's files are in place
            return
        sys.stdout.buffer.write(data)
        sys.stdout.buffer.flush()
        return
    with open_output(path) as f:
        f.write(data)
