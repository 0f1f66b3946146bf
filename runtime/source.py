"""Reading the files MOP takes — bodies, MOTION text, MOP programs, bytecode —
through one checked opener, so that no input can hang a tool or exhaust its
memory (docs/limits.md).

Only regular files are read, and only up to a size limit. The file is looked
at before it is read: a FIFO with no writer would block an ordinary open
forever, and `/dev/zero` would fill memory, so both are refused with a
message, as are folders, devices and sockets. The open itself is
non-blocking, and the size is checked again on the open file and while
reading, so a file swapped or grown in between cannot slip through.

Text is UTF-8 with a byte-order mark skipped, and every failure is a MopError —
a file that cannot be read, or the line and column of the first byte that is
not UTF-8."""

from __future__ import annotations

import os
import stat
from pathlib import Path

from .errors import MopError, Span

# The largest text file (body, MOP program, MOTION text) read: forty times the
# MOTION text of the minute film, and about a minute of parsing.
MAX_TEXT_BYTES = 16 * 1024 * 1024
# The largest bytecode file read: about five hours of film like the minute film.
MAX_BYTECODE_BYTES = 64 * 1024 * 1024

_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISSOCK, "a socket"))


def _kind(mode: int) -> str:
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def _size(n: int) -> str:
    return f"{n / 1024 / 1024:.0f} MiB" if n >= 1024 * 1024 else f"{n:,} bytes"


def folder_of(path: str | os.PathLike) -> Path:
    """The folder that a file's relative paths (LOAD, READ) are taken from:
    the file's own, through a symbolic link to it — where its author wrote
    it beside its bodies — not the link's."""
    path = Path(path)
    if path.is_symlink():
        return Path(os.path.realpath(path)).parent
    return path.parent


def too_large(file: str, what: str, limit: int) -> MopError:
    """The refusal of a file larger than `limit` bytes."""
    return MopError(f"cannot read {what} '{file}': it is larger than {_size(limit)}, "
                    f"the most MOP reads of a {what} (docs/limits.md)")


def read_bytes(path: str | os.PathLike, what: str, limit: int = MAX_TEXT_BYTES) -> bytes:
    """The bytes of the regular file at `path`, at most `limit` of them; `what`
    names it in messages ("body file"). Anything else is a MopError."""
    file = os.fspath(path)

    def refuse(reason: str) -> MopError:
        return MopError(f"cannot read {what} '{file}': {reason}")

    if "\0" in file:
        raise MopError(f"cannot read {what} {file!r}: a file name cannot hold a NUL byte")
    try:
        mode = os.stat(file).st_mode
    except OSError as e:
        raise refuse(e.strerror or str(e)) from None
    if not stat.S_ISREG(mode):
        raise refuse(f"it is {_kind(mode)}; only regular files are read")
    try:
        fd = os.open(file, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0))
    except OSError as e:
        raise refuse(e.strerror or str(e)) from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):  # replaced between the stat and the open
            raise refuse(f"it is {_kind(info.st_mode)}; only regular files are read")
        too_big = too_large(file, what, limit)
        if info.st_size > limit:
            raise too_big
        chunks, total = [], 0
        while True:  # to the end, which may have moved since the fstat
            chunk = os.read(fd, min(1 << 20, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
            if total > limit:
                raise too_big
    except OSError as e:
        raise refuse(e.strerror or str(e)) from None
    finally:
        os.close(fd)
    return b"".join(chunks)


def decode_text(data: bytes, file: str) -> str:
    """Bytes of a text source as text: UTF-8, a byte-order mark skipped; a
    MopError at the line and column of the first byte that is not UTF-8."""
    try:
        return data.decode("utf-8").removeprefix("\ufeff")  # editors may start with a BOM
    except UnicodeDecodeError as e:
        line_start = data.rfind(b"\n", 0, e.start) + 1
        line = data.count(b"\n", 0, e.start) + 1
        col = len(data[line_start:e.start].decode("utf-8", errors="replace")) + 1
        raise MopError(f"not UTF-8 text: byte 0x{data[e.start]:02x} cannot be decoded",
                       Span(file, line, col, line, col + 1),
                       text=data.decode("utf-8", errors="replace")) from None


def read_source(path: str | os.PathLike, what: str, limit: int = MAX_TEXT_BYTES) -> str:
    """The text of the file at `path`, at most `limit` bytes; `what` names it
    in messages ("body file")."""
    return decode_text(read_bytes(path, what, limit), os.fspath(path))
