"""Places in a document, as the compiler counts them and as the protocol does.

The compiler's places (`Span`) are 1-based lines and columns counted in
characters, ends exclusive; the protocol's are 0-based, their columns counted
in the code units the client and the server agreed on — UTF-16 unless told.
Every answer is worked out in the compiler's places; the server converts at
the edge with `Lines`."""

from __future__ import annotations

from bisect import bisect_left
from itertools import accumulate

from ..runtime.errors import Span


def _utf16_width(ch: str) -> int:
    return 2 if ord(ch) > 0xFFFF else 1


def _utf8_width(ch: str) -> int:
    n = ord(ch)
    return 1 if n < 0x80 else 2 if n < 0x800 else 3 if n < 0x10000 else 4


class Lines:
    """A text's lines, for converting places between the compiler's 1-based
    character columns and the protocol's 0-based positions, counted in the
    code units the client and server agreed on (UTF-16 unless told).

    A conversion costs the same on a line of a million characters as on a
    short one: an ASCII line needs no counting, and a line with other
    characters gets, the first time it is asked about, the running count of
    its code units, which each conversion then searches. A lone surrogate
    (which JSON lets a client send) counts as the one code unit it is."""

    def __init__(self, text: str, encoding: str = "utf-16"):
        self.lines = text.split("\n")
        self.encoding = encoding
        self._counts: dict[int, list[int] | None] = {}  # line → units before each character; None: 1 a character

    def _line(self, line: int) -> str:
        return self.lines[line - 1] if 1 <= line <= len(self.lines) else ""

    def _running(self, line: int) -> list[int] | None:
        """The code units before each character of a line (one more entry
        than it has characters), or None when each character is one unit."""
        try:
            return self._counts[line]
        except KeyError:
            pass
        s = self._line(line)
        counts = None
        if not (s.isascii() or self.encoding == "utf-32"):
            width = _utf8_width if self.encoding == "utf-8" else _utf16_width
            counts = list(accumulate(map(width, s), initial=0))
        self._counts[line] = counts
        return counts

    def to_lsp(self, line: int, col: int) -> tuple[int, int]:
        counts = self._running(line)
        i = min(max(col - 1, 0), len(self._line(line)))
        return line - 1, i if counts is None else counts[i]

    def from_lsp(self, line0: int, char: int) -> tuple[int, int]:
        counts = self._running(line0 + 1)
        n = len(self._line(line0 + 1))
        if counts is None:
            return line0 + 1, min(max(char, 0), n) + 1
        # the first character that starts at or after `char` units (inside a
        # character's units: the character after it, as the protocol rounds)
        return line0 + 1, min(bisect_left(counts, char), n) + 1

    def range(self, span: Span | None) -> tuple[tuple[int, int], tuple[int, int]]:
        if span is None:
            return (0, 0), (0, 0)
        start = self.to_lsp(span.line, span.col)
        if span.end_line is None or span.end_col is None:
            return start, (start[0], start[1] + 1)
        return start, self.to_lsp(span.end_line, span.end_col)

    def text_of(self, span: Span) -> str:
        """The text a span covers (one character for a span with no end)."""
        end_line = span.end_line if span.end_line is not None else span.line
        end_col = span.end_col if span.end_col is not None else span.col + 1
        if end_line == span.line:
            return self._line(span.line)[span.col - 1:end_col - 1]
        rows = [self._line(span.line)[span.col - 1:]]
        rows += [self._line(n) for n in range(span.line + 1, end_line)]
        rows.append(self._line(end_line)[:end_col - 1])
        return "\n".join(rows)


def string_inner(span: Span) -> Span:
    """The span of a string literal's text, without its quotes."""
    return Span(span.file, span.line, span.col + 1, span.end_line or span.line, (span.end_col or span.col + 2) - 1)


def moved_line(old: list[str], new: list[str], line0: int) -> int | None:
    """How many lines the edits from the lines `old` to the lines `new` moved
    line `line0` (0-based) of `new` down (negative: up), or None when they
    changed it. Edits that keep the line count are taken to keep every line
    in its place; otherwise the lines before the first that differs and after
    the last stayed as they were, and those between are changed."""
    if not 0 <= line0 < len(new):
        return None
    if len(old) == len(new):
        return 0 if old[line0] == new[line0] else None
    same = min(len(old), len(new))
    first = next((i for i in range(same) if old[i] != new[i]), same)
    if line0 < first:
        return 0
    last = next((k for k in range(same - first) if old[-1 - k] != new[-1 - k]), same - first)
    down = len(new) - len(old)
    return down if line0 >= len(new) - last else None
