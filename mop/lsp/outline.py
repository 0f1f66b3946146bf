"""A document's outline and folds: the symbols an editor lists (routines,
labelled statements and groups, rates, globals) and the ranges it can fold
away (BEGIN … END groups, runs of comment lines). Body files have an outline
and folds of their own (`bodies.py`), made of the same two shapes."""

from __future__ import annotations

from dataclasses import dataclass, field

from .. import ast
from ..check import walk
from ..runtime.errors import Span
from .document import Document
from .vocabulary import number_text


@dataclass(slots=True)
class Symbol:
    """An entry of the outline: `span` is all it covers, `selection` its name."""

    name: str
    kind: str  # routine, statement, group, rate, global, object, axis, shape
    span: Span
    selection: Span
    detail: str = ""
    children: list[Symbol] = field(default_factory=list)


@dataclass(frozen=True, slots=True)
class Fold:
    """Lines that fold away under the first: first to last, both included."""

    first: int
    last: int
    kind: str = "region"  # region, comment


def symbols(doc: Document) -> list[Symbol]:
    """The outline: routines, labelled statements and groups, rates and
    globals, the members of a group under it."""
    d = doc.definitions

    def of(item) -> Symbol | None:
        if isinstance(item, ast.Assign):
            value = d.globals.get(item.name.text)
            detail = f"= {number_text(value)}" if isinstance(value, (int, float, str)) else "global"
            return Symbol(item.name.text, "global", item.span, item.name.span, detail)
        children = []
        if isinstance(item, ast.Group):
            children = [s for s in (of(m) for m in item.members) if s is not None]
        if item.label is None:
            if isinstance(item, ast.Group):
                last = item.span.end_line or item.span.line
                return Symbol("BEGIN … END", "group", item.span, Span(item.span.file, item.span.line, item.span.col,
                                                                     item.span.line, item.span.col + 1),
                              f"lines {item.span.line}–{last}", children)
            return None
        name = item.label.name.text
        if isinstance(item, ast.Statement) and item.instruction.text.upper() in ("TABLE", "RATE"):
            return Symbol(name, "rate", item.span, item.label.name.span, item.instruction.text.upper())
        routine = d.labels.get(name)
        params = "(" + ", ".join(routine.params) + ")" if routine and routine.params else ""
        if routine is not None and routine.is_routine:
            kind = "routine"
        else:
            kind = "group" if isinstance(item, ast.Group) else "statement"
        return Symbol(name, kind, item.span, item.label.name.span,
                      (params + " " if params else "") + ("group" if isinstance(item, ast.Group) else
                                                           item.instruction.text), children)

    return [s for s in (of(i) for i in doc.program.items) if s is not None]



def folding_ranges(doc: Document) -> list[Fold]:
    """Each BEGIN … END group, its END left in sight, and each run of
    comment lines."""
    folds = []
    for item in walk(doc.program.items):
        if isinstance(item, ast.Group):
            last = (item.span.end_line or item.span.line) - 1
            if last > item.span.line:
                folds.append(Fold(item.span.line, last))
    return sorted(folds + comment_folds(doc.lines.lines), key=lambda f: (f.first, f.last))


def comment_folds(lines: list[str]) -> list[Fold]:
    """Each run of two or more lines that hold only a comment."""
    folds, first = [], None
    for n, text in enumerate([*lines, ""], start=1):
        if text.lstrip().startswith("#"):
            first = n if first is None else first
            continue
        if first is not None and n - 1 > first:
            folds.append(Fold(first, n - 1, "comment"))
        first = None
    return folds
