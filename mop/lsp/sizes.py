"""How much of a document the language server analyses, by its size.

An editor asks about a document after every keystroke, so each answer must
come back in a moment whatever the document holds. The compiler's check and
scheduler take time in proportion to the program (about a second for 4,000
lines here), and one statement of a million characters takes the parser half
a minute. So past the sizes below the server does less, and says so in one
diagnostic on the document's first line (docs/limits.md, "The language
server"):

* up to `FULL_ANALYSIS_CHARACTERS`: everything — syntax, check, schedule,
  conflicts;
* larger, or with a statement of more than `STATEMENT_CHARACTERS`: only the
  syntax of each statement (that long statement is not parsed), and the
  answers that need no schedule: words, tokens, outline, folds, completion
  of the instructions;
* past `MAX_PROGRAM_BYTES` (what `mopc` refuses to read): nothing.

An analysis that runs longer than `ANALYSIS_SECONDS` (a program that the
compiler expands without end, say) is stopped and the document is treated as
too large."""

from __future__ import annotations

from ..compile import MAX_PROGRAM_BYTES
from ..runtime.errors import MopWarning, Span

# About 4,000 lines of statements like the minute film's: twenty times that film.
FULL_ANALYSIS_CHARACTERS = 128 * 1024
# A statement (with the lines it continues on) longer than this is not parsed
# in the editor: 20,000 characters parse in about half a second.
STATEMENT_CHARACTERS = 20_000
# The longest a full analysis may run before it is stopped.
ANALYSIS_SECONDS = 20.0

__all__ = ["ANALYSIS_SECONDS", "FULL_ANALYSIS_CHARACTERS", "MAX_PROGRAM_BYTES", "STATEMENT_CHARACTERS",
           "long_statement", "not_read", "reading", "syntax_only", "too_slow"]

_CHECK = "`mopc check` checks it all"


def syntax_only(file: str, characters: int) -> MopWarning:
    """The one diagnostic of a document too large for full analysis."""
    return MopWarning(f"this program is too large for full analysis in the editor ({characters:,} characters; "
                      f"the most is {FULL_ANALYSIS_CHARACTERS:,}): only the syntax of its statements is checked "
                      f"here, not its names, bodies or film; {_CHECK}", Span(file, 1, 1))


def long_statement(file: str, line: int, characters: int) -> MopWarning:
    """The diagnostic of a statement too long to parse in the editor."""
    return MopWarning(f"this statement is too long to check in the editor ({characters:,} characters; the most is "
                      f"{STATEMENT_CHARACTERS:,}), and with it the program is only checked for syntax; {_CHECK}",
                      Span(file, line, 1))


def reading(file: str, line: int, lines: int) -> MopWarning:
    """The diagnostic of a program whose parse is still under way."""
    return MopWarning(f"this program is still being read in the editor: its statements are checked up to line "
                      f"{line:,} of {lines:,} so far, and the rest follow", Span(file, 1, 1))


def not_read(file: str, size: int) -> MopWarning:
    """The diagnostic of a document larger than mopc reads."""
    return MopWarning(f"this program is not analysed in the editor: it is larger than "
                      f"{MAX_PROGRAM_BYTES / 1024 / 1024:g} MiB ({size:,} bytes), the most MOP reads of a program", Span(file, 1, 1))


def too_slow(file: str, body: bool = False) -> MopWarning:
    """The diagnostic of a document whose analysis was stopped."""
    if body:
        return MopWarning(f"the check of this body took longer than {ANALYSIS_SECONDS:g} s and was stopped; "
                          f"`mopc check` of a program that loads it checks it", Span(file, 1, 1))
    return MopWarning(f"the full analysis of this program took longer than {ANALYSIS_SECONDS:g} s and was stopped: "
                      f"only the syntax of its statements is checked here; {_CHECK}", Span(file, 1, 1))
