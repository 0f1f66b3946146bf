"""Retiming by dragging: a bar of the action map moved or stretched becomes
new frame numbers in the program's text, and nothing else changes.

Only the characters of the period's start and end are replaced, so comments,
layout and every other statement stay byte for byte. A period can be dragged
when both its ends are whole numbers written as such (`169, 312`); a period
that is an expression (`FIRST + 11`, `N, N + 50`) or a statement inside a
routine cannot, and `why_fixed` says why (the call that placed the routine's
parts is dragged instead: docs/studio.md).

The file is written only if it is still what the page last read (its digest),
atomically, keeping its permissions (runtime/atomic.py); each write keeps the
bytes before it, so that undo puts the file back byte for byte, a step at a
time."""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass, field
from pathlib import Path

from .. import ast
from ..runtime.atomic import rewrite
from ..runtime.errors import MopError
from ..runtime.source import read_bytes
from ..compile import MAX_PROGRAM_BYTES

BOM = "\ufeff"


def digest(data: bytes) -> str:
    """What the page holds of a file's version: its bytes' SHA-256."""
    return hashlib.sha256(data).hexdigest()


class Changed(MopError):
    """The file on disk is not the one the page read: nothing was written."""


def literal_frame(e) -> int | None:
    """The frame number an end of a period states, if it states one plainly."""
    if isinstance(e, ast.Number) and float(e.value).is_integer():
        return int(e.value)
    return None


def why_fixed(item, inside: str | None = None) -> str | None:
    """Why the bar of `item` cannot be dragged, or None if it can. `inside`
    names the routine a part belongs to."""
    if inside is not None:
        return f"a part of {inside}: its frames come from the call, so drag the call's bar"
    period = getattr(item, "period", None)
    if period is None:
        return "it has no frame period of its own (set-up, or it takes its caller's)"
    if literal_frame(period.start) is None or literal_frame(period.end) is None:
        return "its period is an expression, not frame numbers: edit it in the program"
    return None


def _offsets(text: str):
    starts = [0]
    for i, ch in enumerate(text):
        if ch == "\n":
            starts.append(i + 1)
    return lambda line, col: starts[line - 1] + col - 1


def retimed(text: str, period: ast.Period, start: int, end: int) -> str:
    """The text with the period's start and end replaced by `start` and `end`."""
    if not 1 <= start <= end:
        raise MopError(f"a period runs from frame 1 or later to a frame not before its start, not {start}, {end}")
    at = _offsets(text)
    pieces: list[tuple[int, int, str]] = []
    for e, frame in ((period.end, end), (period.start, start)):  # from the back, so offsets stay valid
        s = e.span
        assert s.end_line is not None and s.end_col is not None, "a number's span has an end"
        pieces.append((at(s.line, s.col), at(s.end_line, s.end_col), str(frame)))
    for a, b, value in pieces:
        text = text[:a] + value + text[b:]
    return text


@dataclass
class Retimer:
    """The program's file, the writes made to it, and their undoing."""

    path: Path
    undo: list[tuple[bytes, str]] = field(default_factory=list)  # (bytes before, digest after)

    def read(self) -> bytes:
        return read_bytes(self.path, "program", MAX_PROGRAM_BYTES)

    def _write(self, data: bytes) -> None:
        rewrite(self.path, data.decode("utf-8"))

    def _check(self, seen: str) -> bytes:
        now = self.read()
        if digest(now) != seen:
            raise Changed(f"'{os.fspath(self.path)}' has changed since the page read it; nothing was written")
        return now

    def retime(self, seen: str, period: ast.Period, start: int, end: int) -> bytes:
        """Rewrite the period if the file is the one with digest `seen`; the new bytes."""
        before = self._check(seen)
        text = before.decode("utf-8")
        bom = BOM if text.startswith(BOM) else ""
        after = (bom + retimed(text[len(bom):], period, start, end)).encode("utf-8")
        if after != before:
            self._write(after)
            self.undo.append((before, digest(after)))
        return after

    def undo_last(self, seen: str) -> bytes:
        """Put back the bytes before the last retime, if the file is still what it made."""
        if not self.undo:
            raise MopError("nothing to undo")
        before, made = self.undo[-1]
        if seen != made:
            raise Changed(f"'{os.fspath(self.path)}' has changed since the last retime; nothing was undone")
        self._check(made)
        self._write(before)
        self.undo.pop()
        return before
