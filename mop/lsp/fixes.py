"""Quick fixes: the edit that takes a diagnostic's "did you mean"
suggestion — at the name itself, or, for a value a routine was given and
is reported where the routine uses it, at the string of each call that
gave it."""

from __future__ import annotations

import re
from dataclasses import dataclass

from .. import ast
from ..runtime.errors import MopError, Span
from .document import Document
from .positions import Lines, string_inner
from .symbols import Ref

# The compiler's suggestion, which ends every message that has one
# (runtime/errors.did_you_mean): the name it would have taken is the last one
# quoted before it.
_SUGGESTION = re.compile(r"; did you mean '([^'\n]*)'\?")
_QUOTED = re.compile(r"'([^'\n]*)'")
_CALLED_AT = re.compile(r"\(in \S+ called at line (\d+)\)")


@dataclass(frozen=True, slots=True)
class Fix:
    """An edit that takes a diagnostic's suggestion: `new_text` replaces `span`."""

    title: str
    span: Span
    new_text: str


def suggestion(message: str) -> tuple[str, str] | None:
    """(the name written, the name suggested) of a "did you mean" message."""
    m = _SUGGESTION.search(message)
    if m is None:
        return None
    written = _QUOTED.findall(message, 0, m.start())
    return (written[-1], m[1]) if written else None


def _inner(span: Span, text: str, start: int, end: int) -> Span:
    """The span of text[start:end], where `text` is what `span` covers."""
    def place(at: int) -> tuple[int, int]:
        lines_before = text.count("\n", 0, at)
        if lines_before == 0:
            return span.line, span.col + at
        return span.line + lines_before, at - text.rfind("\n", 0, at)
    (l0, c0), (l1, c1) = place(start), place(end)
    return Span(span.file, l0, c0, l1, c1)


def direct_fix(error: MopError, lines: Lines) -> Fix | None:
    """The fix of a "did you mean" diagnostic whose span holds the name
    written: the name itself, its string, or a call such as ANGLE("PALMM", 1)
    with the string inside. None when the span holds no such name."""
    found = suggestion(error.message)
    if found is None or error.span is None:
        return None
    written, suggested = found
    text = lines.text_of(error.span)
    title = f"Change '{written}' to '{suggested}'"
    strings = [m.start() + 1 for m in re.finditer(re.escape(f'"{written}"'), text)]
    if strings:
        # A named position comes after its object in POSITION, TOGO and their calls.
        at = strings[-1] if "named position" in error.message else strings[0]
        return Fix(title, _inner(error.span, text, at, at + len(written)), suggested)
    word = re.search(rf"(?<![A-Za-z0-9_]){re.escape(written)}(?![A-Za-z0-9_])", text)
    if word is not None:
        return Fix(title, _inner(error.span, text, word.start(), word.end()), suggested)
    return None


def quick_fixes(doc: Document, error: MopError) -> list[Fix]:
    """The edits that take a "did you mean" suggestion of this program's:
    at the name itself, or — for a value a routine was given, reported
    where the routine uses it — at the string of each call that gave it,
    followed through the calls and globals that passed it on."""
    found = suggestion(error.message)
    if found is None or error.span is None or error.span.file != doc.file:
        return []
    fix = direct_fix(error, doc.lines)
    if fix is not None:
        return [fix]
    written, suggested = found
    r = doc.table.refs_at.get((error.span.line, error.span.col))
    if r is None:
        return []
    called_at = _CALLED_AT.search(error.message)
    given = _strings_given(doc, r, written, int(called_at[1]) if called_at else None)
    return [Fix(f"Change '{written}' to '{suggested}' at line {g.span.line}", string_inner(g.span), suggested)
            for g in given]


def _strings_given(doc: Document, r: Ref, value: str, call_line: int | None) -> list[ast.String]:
    """The strings equal to `value` that reach the parameter or global
    `r`: a call's argument, the value of a global, or what the caller's
    own caller gave (only the call at `call_line`, when one is named)."""
    d = doc.definitions
    refs_at = doc.table.refs_at
    out: list[ast.String] = []
    seen: set[tuple[str | None, str]] = set()

    def follow(x: Ref, only_line: int | None = None) -> None:
        key = (x.scope if x.kind == "param" else None, x.name)
        if key in seen:
            return
        seen.add(key)
        if x.kind == "global" and x.name in d.global_items:
            given(d.global_items[x.name].value)
        elif x.kind == "param" and x.scope in d.labels and x.name in d.labels[x.scope].params:
            i = d.labels[x.scope].params.index(x.name)
            for call in doc.table.callers(x.scope):
                if (only_line is None or call.span.line == only_line) and i < len(call.args):
                    given(call.args[i])

    def given(e) -> None:
        if isinstance(e, ast.String):
            if e.value == value and e not in out:
                out.append(e)
        elif isinstance(e, ast.Var) and (x := refs_at.get((e.span.line, e.span.col))) is not None:
            follow(x)

    follow(r, call_line)
    return out
