"""Places in a document, as the compiler counts them and as the protocol does.

The compiler's places (`Span`) are 1-based lines and columns counted in
characters, ends exclusive; the protocol's are 0-based, their columns counted
in the code units the client and the server agreed on — UTF-16 unless told.
Every answer is worked out in the compiler's places; the server converts at
the edge with `Lines`."""

from __future__ import annotations

from ..runtime.errors import Span


class Lines:
    """A text's lines, for converting places between the compiler's 1-based
    character columns and the protocol's 0-based positions, counted in the
    code units the client and server agreed on (UTF-16 unless told)."""

    def __init__(self, text: str, encoding: str = "utf-16"):
        self.lines = text.split("\n")
        self.encoding = encoding

    def _line(self, line: int) -> str:
        return self.lines[line - 1] if 1 <= line <= len(self.lines) else ""

    def _units(self, s: str) -> int:
        if s.isascii() or self.encoding == "utf-32":
            return len(s)
        if self.encoding == "utf-8":
            return len(s.encode("utf-8"))
        return len(s.encode("utf-16-le")) // 2

    def to_lsp(self, line: int, col: int) -> tuple[int, int]:
        return line - 1, self._units(self._line(line)[:max(col - 1, 0)])

    def from_lsp(self, line0: int, char: int) -> tuple[int, int]:
        text = self._line(line0 + 1)
        if text.isascii() or self.encoding == "utf-32":
            return line0 + 1, min(max(char, 0), len(text)) + 1
        units = 0
        for i, ch in enumerate(text):
            if units >= char:
                return line0 + 1, i + 1
            units += self._units(ch)
        return line0 + 1, len(text) + 1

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
