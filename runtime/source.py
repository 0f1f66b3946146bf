"""Reading the text files MOP takes (bodies, MOTION, MOP programs): UTF-8, a
byte-order mark skipped, and every failure a MopError — a file that cannot be
read, or the line and column of the first byte that is not UTF-8."""

from __future__ import annotations

import os
from pathlib import Path

from .errors import MopError, Span


def read_source(path: str | os.PathLike, what: str) -> str:
    """The text of the file at `path`; `what` names it in messages ("body file")."""
    file = os.fspath(path)
    try:
        data = Path(file).read_bytes()
    except OSError as e:
        raise MopError(f"cannot read {what} '{file}': {e.strerror or e}") from None
    try:
        return data.decode("utf-8").removeprefix("\ufeff")  # editors may start with a BOM
    except UnicodeDecodeError as e:
        line_start = data.rfind(b"\n", 0, e.start) + 1
        line = data.count(b"\n", 0, e.start) + 1
        col = len(data[line_start:e.start].decode("utf-8", errors="replace")) + 1
        raise MopError(f"not UTF-8 text: byte 0x{data[e.start]:02x} cannot be decoded",
                       Span(file, line, col, line, col + 1),
                       text=data.decode("utf-8", errors="replace")) from None
