"""The action map as data for the studio's page: one row per entry of the
program's plan (a top-level statement, call or group), in the order of the
program, each folding open to the parts it made — a call to the calls and
statements of its routine, as deep as they go.

A row has its statement's text with the values bound to it (`BEND "INDEX1",
"INDEX2", "INDEX3", 80` rather than `BEND P1, P2, P3, A`), its file, line and
column, the frames it moves anything on, and whether its bar can be dragged
(mop/studio/retime.py says why not when it cannot). A motion that changes
nothing gets no bar. The page draws the rows; the server keeps the statement
behind each row's id, so that a drag names a row, not a place in the text."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from .. import ast
from ..compile import Compiled
from ..expand import Instance
from .retime import why_fixed


@dataclass
class Row:
    id: int
    item: ast.Statement | ast.Group
    label: str
    kind: str  # "statement", "call" or "group"
    first: int | None = None
    last: int | None = None
    fixed: str | None = None  # why it cannot be dragged; None: it can
    children: list[Row] = field(default_factory=list)

    def cover(self, first: int, last: int) -> None:
        self.first = first if self.first is None else min(self.first, first)
        self.last = last if self.last is None else max(self.last, last)

    def to_json(self, file: str) -> dict:
        s = self.item.span
        out = {"id": self.id, "label": self.label, "kind": self.kind, "file": file, "line": s.line, "col": s.col,
               "end_line": s.end_line or s.line, "first": self.first, "last": self.last, "fixed": self.fixed,
               "children": [c.to_json(file) for c in self.children]}
        period = getattr(self.item, "period", None)
        if period is not None and self.fixed is None:
            out["period"] = [int(period.start.value), int(period.end.value)]
        return out


def _text(source: str, node) -> str:
    """What the program says at a node's span, on one line."""
    s = node.span
    lines = source.split("\n")
    if not 1 <= s.line <= len(lines):
        return ""
    if s.end_line == s.line and s.end_col:
        piece = lines[s.line - 1][s.col - 1:s.end_col - 1]
    else:
        piece = lines[s.line - 1][s.col - 1:]
    return " ".join(piece.split("#")[0].split()) if "#" in piece and '"' not in piece else " ".join(piece.split())


def _value(v) -> str | None:
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return f"{v:g}"
    return None  # a thunk (ANGLE, TOGO): shown as written


def bound_label(source: str, st: ast.Statement, env: dict) -> str:
    """The statement's instruction and arguments, each variable replaced by the
    value bound to it where one is (a routine's parameters)."""
    args = []
    for a in st.args:
        shown = _value(env.get(a.name)) if isinstance(a, ast.Var) and a.name in env else None
        args.append(shown if shown is not None else _text(source, a))
    return f"{st.instruction.text} {', '.join(args)}".rstrip()


def call_label(compiled: Compiled, source: str, st: ast.Statement, env: dict) -> str:
    """A call with the values its routine's parameters were bound to."""
    routine = compiled.definitions.labels.get(st.instruction.text) if compiled.definitions else None
    if routine is None or len(routine.params) != len(st.args):
        return _text(source, st)
    shown = [_value(env.get(p)) for p in routine.params]
    if any(v is None for v in shown):
        return bound_label(source, st, {})
    return f"{st.instruction.text} {', '.join(v for v in shown if v is not None)}"


def _head(source: str, item) -> str:
    if isinstance(item, ast.Group):
        name = f"{item.label.name.text}: " if item.label else ""
        period = f"{_text(source, item.period)} " if item.period else ""
        return f"{name}{period}BEGIN … END"
    return _text(source, item)


def _changes(inst: Instance) -> bool:
    """Whether an instance changes anything (a motion of zero gets no bar)."""
    t = inst.total
    if t is None or t.kind == "SETTING":
        return True
    value: Any = t.value
    if t.kind == "MOVE":
        return any(float(x) != 0.0 for x in value)
    return float(value) != 0.0


class _Builder:
    def __init__(self, compiled: Compiled):
        self.source = compiled.program.text
        self.rows: dict[int, Row] = {}  # id → row, every level
        self.next_id = 0

    def row(self, item, label: str, kind: str, fixed: str | None) -> Row:
        r = Row(self.next_id, item, label, kind, fixed=fixed)
        self.rows[r.id] = r
        self.next_id += 1
        return r


def action_map(compiled: Compiled) -> tuple[list[Row], dict[int, Row]]:
    """The top-level rows in the order of the program, and every row by id."""
    b = _Builder(compiled)
    source = compiled.program.text
    assert compiled.schedule is not None, "the map is drawn of a program that compiled"
    frames = compiled.schedule.frames
    tops: dict[int, Row] = {}
    order: list = []
    calls: dict[int, Row] = {}  # id of a Call link → its row

    def top(root) -> Row:
        r = tops.get(id(root))
        if r is None:
            kind = "group" if isinstance(root, ast.Group) else \
                ("call" if root.instruction.text not in _instruction_words() else "statement")
            r = tops[id(root)] = b.row(root, _head(source, root), kind, why_fixed(root))
            order.append(root)
        return r

    for inst in compiled.schedule.instances:
        if not _changes(inst):
            continue
        parent = top(inst.root)
        links = []
        link = inst.chain
        while link is not None:
            links.append(link)
            link = link.parent
        links.reverse()
        rows_on_path = [parent]
        for depth, link in enumerate(links):
            if depth == 0 and link.statement is inst.root:
                continue  # the top-level call is the top row itself
            r = calls.get(id(link))
            if r is None:
                inside = links[depth - 1].routine if depth else None
                r = b.row(link.statement, _text(source, link.statement), "call", why_fixed(None, inside))
                calls[id(link)] = r
                rows_on_path[-1].children.append(r)
            if link is links[-1] and r.label == _text(source, link.statement):
                # The instance's own variables are those this call bound.
                r.label = call_label(compiled, source, link.statement, inst.env)
            rows_on_path.append(r)
        if inst.statement is not inst.root:
            inside = links[-1].routine if links else (inst.root.label.name.text if isinstance(inst.root, ast.Group)
                                                      and inst.root.label else "the group")
            leaf = b.row(inst.statement, bound_label(source, inst.statement, inst.env), "statement",
                         why_fixed(None, inside))
            rows_on_path[-1].children.append(leaf)
            rows_on_path.append(leaf)
        else:
            parent.label = _head(source, inst.root)
        if inst.applied is not None:
            first, last = inst.applied
            last = min(last, frames)
            for r in rows_on_path:
                r.cover(first, last)
    ordered = sorted(order, key=lambda item: (item.span.line, item.span.col))
    return [tops[id(item)] for item in ordered], b.rows


def _instruction_words():
    from ..check import INSTRUCTIONS

    return INSTRUCTIONS
