"""Inlay hints: the names of a routine's parameters before the arguments of
each call, and after each statement of a routine the frames it runs in,
summed up from the compiler's schedule of its instances."""

from __future__ import annotations

from dataclasses import dataclass

from .. import ast
from ..check import RESERVED, statements_of, walk
from ..expand import Instance
from .document import Document


@dataclass(frozen=True, slots=True)
class Hint:
    line: int
    col: int
    label: str
    kind: str  # parameter, frames


def inlay_hints(doc: Document, first_line: int = 1, last_line: int | None = None) -> list[Hint]:
    """Parameter names before the arguments of calls, and the frames that
    each member of a routine runs in, worked out from its instances."""
    last_line = last_line if last_line is not None else len(doc.lines.lines)
    d = doc.definitions
    hints: list[Hint] = []
    for item in walk(doc.program.items):
        if not isinstance(item, ast.Statement):
            continue
        if item.span.line > last_line or (item.span.end_line or item.span.line) < first_line:
            continue
        routine = d.labels.get(item.instruction.text)
        if routine is not None and len(routine.params) == len(item.args) and \
                item.instruction.text.upper() not in RESERVED:
            for p, a in zip(routine.params, item.args):
                hints.append(Hint(a.span.line, a.span.col, f"{p}:", "parameter"))
    for r in d.labels.values():
        if not r.is_routine:
            continue
        for st in statements_of(r.item):
            if st.span.line > last_line or (st.span.end_line or st.span.line) < first_line:
                continue
            found = doc.instances.get(id(st))
            if found:
                end = st.span
                hints.append(Hint(end.end_line or end.line, end.end_col or end.col, _frames_hint(found), "frames"))
    hints.sort(key=lambda h: (h.line, h.col))
    return hints


def _frames_hint(found: list[Instance]) -> str:
    parts = []
    for inst in found[:3]:
        if inst.start is None:
            parts.append("set-up")
        elif inst.frames == 1:
            parts.append(f"{inst.start}")
        else:
            parts.append(f"{inst.start}–{inst.end}")
    more = f", … ({len(found)} instances)" if len(found) > 3 else ""
    return f"frames {', '.join(parts)}{more}"
