"""One exception tree for every user error, each with a place in a source.

Every tool (CLI, REPL, language server) reports a `MopError` the same way:
`file:line:col: error: message`, then the offending line and a caret. Binary
inputs have no lines, so their errors name a byte offset instead. A
`MopWarning` is reported the same way with `warning:`: something that runs,
but probably not as its author meant (a routine no statement calls, a cycle
cut at the end of its call). It never stops a compile unless `--werror` says so.

The two things every report shares are here too, worded once: the order
errors are listed in, and the "did you mean" that ends a message about a
misspelt name."""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Span:
    """A place in a text source: 1-based line and column; the end is exclusive."""

    file: str
    line: int
    col: int
    end_line: int | None = None
    end_col: int | None = None

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}"


class MopError(Exception):
    """A user error: bad input of any kind, never a bug in MOP itself.

    `text` is the source the span points into, when it did not come from a file
    on disk (the teletype, an editor buffer); otherwise the file is read when the
    error is formatted."""

    severity = "error"

    def __init__(self, message: str, span: Span | None = None, *, text: str | None = None,
                 place: str | None = None):
        super().__init__(message)
        self.message = message
        self.span = span
        self.text = text
        # Where the error is when it has no line to point at: "run.mob: instruction 12".
        self.place = place

    def __str__(self) -> str:
        if self.span:
            return f"{self.span}: {self.severity}: {self.message}"
        return f"{self.place}: {self.severity}: {self.message}" if self.place else f"{self.severity}: {self.message}"

    def format(self) -> str:
        """The full report: the location line, then the source line and a caret."""
        head = str(self)
        if self.span is None:
            return head
        line = _source_line(self.span, self.text)
        if line is None:
            return head
        caret_at = max(self.span.col - 1, 0)
        width = 1
        if self.span.end_line == self.span.line and self.span.end_col:
            width = max(self.span.end_col - self.span.col, 1)
        line, caret_at, width = _window(line, caret_at, width)
        # Tabs keep their width under the caret so it lines up in a terminal.
        pad = "".join("\t" if ch == "\t" else " " for ch in line[:caret_at])
        return f"{head}\n    {line}\n    {pad}{'^' * width}"


class MopWarning(MopError):
    """A program that compiles but probably does not say what its author
    meant: reported like an error, with `warning:`; it fails only under
    `--werror`."""

    severity = "warning"


def errors_of(diagnostics: Iterable[MopError]) -> list[MopError]:
    """The diagnostics that stop a compile: all but the warnings."""
    return [d for d in diagnostics if d.severity == "error"]


def warnings_of(diagnostics: Iterable[MopError]) -> list[MopError]:
    return [d for d in diagnostics if d.severity == "warning"]


def tally(diagnostics: Iterable[MopError]) -> str:
    """"2 errors, 1 warning", or "no problems": the count a summary line gives."""
    found = list(diagnostics)
    errors, warnings = len(errors_of(found)), len(warnings_of(found))
    parts = [f"{n:,} {what}{'' if n == 1 else 's'}" for n, what in ((errors, "error"), (warnings, "warning")) if n]
    return ", ".join(parts) or "no problems"


# A report shows at most this many errors, and this much of a line: a file of
# junk must not turn into gigabytes of diagnostics (docs/limits.md).
MAX_REPORTED_ERRORS = 50
MAX_SHOWN_LINE = 160


def _window(line: str, caret_at: int, width: int) -> tuple[str, int, int]:
    """The part of a long line around the caret, cut with "…" on each side it
    was cut, and the caret's place and width in it."""
    if len(line) <= MAX_SHOWN_LINE:
        return line, caret_at, width
    start = max(0, min(caret_at - MAX_SHOWN_LINE // 3, len(line) - MAX_SHOWN_LINE))
    end = start + MAX_SHOWN_LINE
    shown = ("…" if start else "") + line[start:end] + ("…" if end < len(line) else "")
    caret = caret_at - start + (1 if start else 0)
    return shown, caret, max(1, min(width, end - caret_at))


def _left_out(errors: list) -> list[str]:
    """The line that says how many errors a report leaves out, if it leaves any."""
    more = len(errors) - MAX_REPORTED_ERRORS
    if more <= 0:
        return []
    return [f"error: {more:,} more error{'s' if more != 1 else ''} not shown ({len(errors):,} in all)"]


class MopErrors(MopError):
    """Several errors found in one pass (a body file, a program): all are
    reported, with the warnings found beside them."""

    def __init__(self, errors: list[MopError]):
        if not errors:
            raise ValueError("MopErrors needs at least one error")
        super().__init__(errors[0].message, errors[0].span, text=errors[0].text)
        self.errors = list(errors)

    def __str__(self) -> str:
        shown = self.errors[:MAX_REPORTED_ERRORS]
        return "\n".join([*(str(e) for e in shown), *_left_out(self.errors)])

    def format(self) -> str:
        shown = self.errors[:MAX_REPORTED_ERRORS]
        return "\n".join([*(e.format() for e in shown), *_left_out(self.errors)])


class BytecodeError(MopError):
    """A `.mob` file that fails validation; binary, so it names a byte offset."""

    def __init__(self, message: str, offset: int, file: str = "<bytecode>"):
        super().__init__(message)
        self.offset = offset
        self.file = file

    def __str__(self) -> str:
        return f"{self.file}: error: at byte {self.offset}: {self.message}"

    def format(self) -> str:
        return str(self)


def in_order(errors: Iterable[MopError]) -> list[MopError]:
    """Errors in the order of their places: by file, line and column, those
    with no place first; errors at one place keep the order they were found in."""
    return sorted(errors, key=lambda e: (e.span.file, e.span.line, e.span.col) if e.span else ("", 0, 0))


def did_you_mean(name: str, candidates: Iterable[str]) -> str:
    """"; did you mean 'X'?" for the candidate nearest a misspelt name, or
    nothing. The language server's quick fixes read this wording back."""
    close = difflib.get_close_matches(name, list(candidates), n=1)
    return f"; did you mean '{close[0]}'?" if close else ""


# The lines of the text last quoted from: the errors of one file share their text.
_last_split: tuple[str, list[str]] = ("", [""])


def _source_line(span: Span, text: str | None) -> str | None:
    global _last_split
    if text is None:
        from .source import read_bytes

        try:
            text = read_bytes(span.file, "source").decode("utf-8", errors="replace")
        except MopError:
            return None
    if _last_split[0] is not text:
        # Only "\n" ends a line for the parsers; str.splitlines would also split on
        # form feeds and Unicode separators and show the wrong line.
        _last_split = (text, text.split("\n"))
    lines = _last_split[1]
    if 1 <= span.line <= len(lines):
        return lines[span.line - 1].rstrip("\r")
    return None
