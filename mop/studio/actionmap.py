"""The action map as the studio's page draws it: the project's model of the
map (mop/actionmap.py — a row per statement, call or group of the plan,
folding open to its parts, with bound values and no bars for motions of
zero), with what the page needs besides to retime a bar: an id for every
row, so that a drag names a row and not a place in the text, and for each
row either the frame numbers of its period or why it cannot be dragged
(mop/studio/retime.py)."""

from __future__ import annotations

from dataclasses import dataclass

from .. import ast
from ..actionmap import ActionMap, Row, build
from ..compile import Compiled
from .retime import literal_frame, why_fixed


@dataclass
class Placed:
    """A row of the map, with its id and what a drag of it may do."""

    id: int
    row: Row
    fixed: str | None  # why it cannot be dragged; None: it can

    @property
    def item(self) -> ast.Statement | ast.Group:
        node = self.row.node
        assert isinstance(node, (ast.Statement, ast.Group))
        return node


def placed(compiled: Compiled) -> tuple[ActionMap, list[dict], dict[int, Placed]]:
    """The map, its rows as the page reads them, and every row by id."""
    model = build(compiled)
    every: dict[int, Placed] = {}

    def visit(row: Row, inside: str | None) -> dict:
        node = row.node
        p = Placed(len(every), row, why_fixed(node, inside))
        every[p.id] = p
        span = node.span  # type: ignore[attr-defined]
        frames = row.frames
        out = {"id": p.id, "kind": row.kind, "label": row.label, "source": row.source, "file": row.file,
               "line": row.line, "col": row.col, "end_line": span.end_line or span.line,
               "first": frames[0] if frames else None, "last": frames[1] if frames else None,
               "setup": row.setup, "fixed": p.fixed,
               "bars": [{"first": b.first, "last": b.last, "label": b.label} for b in row.bars if b.first is not None],
               "children": [visit(c, row.word or "the group") for c in row.children]}
        period = getattr(node, "period", None)
        if p.fixed is None and period is not None:
            out["period"] = [literal_frame(period.start), literal_frame(period.end)]
        return out

    return model, [visit(r, None) for r in model.rows], every
