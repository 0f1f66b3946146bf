"""The action map as data: the rows of the paper's Figure 6 — one a
statement or call of the program, in the order of the program, each with
its bars along the frames — for `mopc timeline` to draw (mop/timeline.py)
and for anything else that draws the same chart (a browser, as JSON).

It exists apart from the drawing because what a row is, which frames its
bars cover and what it is labelled with are one decision, which every
picture of the map must share; the drawing only places them.

The model
---------
`build(compiled)` gives an `ActionMap`:

* `frames`: the film's length; `file`: the program; `instances`: how many
  statement instances the film has; `conflicts`: the film's conflicts
  (`ConflictMark`: first and last frame, severity, summary, whole message).
* `rows`: the top-level rows, one per statement, call or group of the known
  list (the statements that run by themselves), in program order. Set-up
  statements (no frame period) are rows too; definitions (LOAD, FRAMES,
  TABLE, RATE, globals) and routines that are only called are not.

A `Row`:

* `kind`: "statement" (an instruction such as ROTATE), "call" (of a
  routine) or "group" (BEGIN … END); `word`: the instruction, or the
  routine called; `label`: the row as the program would say it with every
  value bound — `BEND "INDEX1", "INDEX2", "INDEX3", 80`, not the routine's
  `BEND P1, P2, P3, A` — an argument that asks where an object is (ANGLE,
  TOGO) as written; `values`: those values in order (numbers, strings);
  `params`: for a call, the routine's parameters by name with their values.
* `file`, `line`, `col`, `source`: where the statement is, and its line as
  written (a routine's statement: the line in the routine).
* `depth`: 1 for a top-level row, 2 for its children, …
* `children`: for a call, the rows of the routine's statements (and groups)
  as this call ran them, in the routine's order; for a group, its members.
  A routine that calls itself is folded into one call: each of its
  statements is one row, with a bar for each time round, and the call that
  goes round again has no row of its own. Calls between (ROTFIN calls BEND
  calls ROTATE) each keep their row.
* `bars`: the frames the row changes something on, first to last
  inclusive, as `Bar`s: for a statement, one per instance (its period cut to
  its calls' frames), each with its own `label` and `total`; for a call or
  group, the frames any of its rows changes something on, as few bars as
  cover them. A motion that changes nothing (a turn of 0 degrees, a
  POSITION to where the axis already is, a TOUCH) has no bar; its row
  stays, so that the program's order is kept.
* `setup`: whether the row changes something at set-up, before frame 1.
* `frames`: (first, last) over all its bars, or None.
* `totals`: what it changes in all, on the frames it runs: `"PALM axis 1"`:
  degrees, `"PALM shape CUPPED"`: a weight, `"FLAP2"`: [dx, dy, dz]; a setting has
  its values in `values`.
* `instances`: how many statement instances it stands for.

`ActionMap.shown(depth)` lists the rows a picture to that depth shows, in
order (a row's children follow it while its depth is less than `depth`);
`ActionMap.to_json()` is the whole model as JSON-ready dicts and lists,
with the same names."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from . import ast
from .compile import Compiled
from .expand import Call, Instance
from .expr import evaluate, uses_query, variables
from .runtime.errors import MopError

# What the picture opens to unless told: the top-level rows, one per
# statement or call of the plan — 29 rows for the minute film.
DEFAULT_DEPTH = 1
# Below this a turn or a move is rounding, not a change anyone could see.
_NOTHING = 1e-9


@dataclass
class Bar:
    """Frames first..last (None: set-up) on which a row changes something."""

    first: int | None
    last: int | None
    label: str  # the instance or call, its values bound
    line: int  # the line of the statement that made it
    total: object = None  # a statement's bar: degrees, [dx, dy, dz], or a setting's values

    def to_json(self) -> dict:
        return {"first": self.first, "last": self.last, "label": self.label, "line": self.line,
                "total": _json_value(self.total)}


@dataclass
class Row:
    kind: str  # "statement", "call" or "group"
    word: str
    label: str
    values: list
    file: str
    line: int
    col: int
    source: str
    depth: int
    params: dict = field(default_factory=dict)
    bars: list[Bar] = field(default_factory=list)
    setup: bool = False
    totals: dict = field(default_factory=dict)
    instances: int = 0
    children: list[Row] = field(default_factory=list)
    node: object = field(default=None, repr=False, compare=False)  # the statement or group it stands for

    @property
    def frames(self) -> tuple[int, int] | None:
        timed = [(b.first, b.last) for b in self.bars if b.first is not None and b.last is not None]
        return (min(a for a, _ in timed), max(b for _, b in timed)) if timed else None

    def to_json(self) -> dict:
        return {"kind": self.kind, "word": self.word, "label": self.label,
                "values": [_json_value(v) for v in self.values],
                "params": {k: _json_value(v) for k, v in self.params.items()},
                "file": self.file, "line": self.line, "col": self.col, "source": self.source,
                "depth": self.depth, "frames": list(self.frames) if self.frames else None, "setup": self.setup,
                "bars": [b.to_json() for b in self.bars],
                "totals": {k: _json_value(v) for k, v in self.totals.items()},
                "instances": self.instances, "children": [c.to_json() for c in self.children]}


@dataclass
class ConflictMark:
    first: int
    last: int
    severity: str
    summary: str
    message: str

    def to_json(self) -> dict:
        return {"first": self.first, "last": self.last, "severity": self.severity,
                "summary": self.summary, "message": self.message}


@dataclass
class ActionMap:
    file: str
    frames: int
    instances: int
    rows: list[Row]
    conflicts: list[ConflictMark]

    def shown(self, depth: int = DEFAULT_DEPTH) -> list[Row]:
        """The rows a picture opened to `depth` shows, in order."""
        out: list[Row] = []
        stack = list(reversed(self.rows))
        while stack:
            row = stack.pop()
            out.append(row)
            if row.depth < depth:
                stack.extend(reversed(row.children))
        return out

    def to_json(self) -> dict:
        return {"file": self.file, "frames": self.frames, "instances": self.instances,
                "rows": [r.to_json() for r in self.rows], "conflicts": [c.to_json() for c in self.conflicts]}


def build(compiled: Compiled) -> ActionMap:
    """The action map of a program that compiled without errors."""
    if compiled.errors or compiled.schedule is None:
        raise MopError("the program has errors; `mopc check` lists them")
    return _Builder(compiled).run()


def _json_value(v):
    if v is None or isinstance(v, (str, bool, int)):
        return v
    if isinstance(v, float):
        return v
    if hasattr(v, "tolist"):
        return v.tolist()
    if isinstance(v, (tuple, list)):
        return [_json_value(x) for x in v]
    return str(v)


def format_value(v) -> str:
    """A bound value as the program would write it."""
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, float) and v.is_integer() and abs(v) < 1e15:
        return str(int(v))
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


class _Builder:
    def __init__(self, compiled: Compiled):
        assert compiled.schedule is not None and compiled.definitions is not None  # build() made sure
        self.compiled = compiled
        self.schedule = compiled.schedule
        self.d = compiled.definitions
        self.file = compiled.program.file
        self.text = compiled.program.text
        self.lines = self.text.split("\n")  # split once: every row's source is a line of it
        self.frames = self.schedule.frames
        self.top: list[Row] = []
        self.rows: dict[tuple[int, int], Row] = {}  # (id of the parent row or 0, id of the node) → row
        self.call_rows: dict[int, Row | None] = {}  # id of a Call → the row it runs under (folded)
        self.enclosing: dict[int, ast.Group] = {}  # id of a member → its group
        stack = list(compiled.program.items)
        while stack:
            item = stack.pop()
            if isinstance(item, ast.Group):
                for m in item.members:
                    self.enclosing[id(m)] = item
                stack.extend(item.members)

    def run(self) -> ActionMap:
        sched = self.schedule
        for inst in sched.instances:
            row = self._row_of_instance(inst)
            self._add_instance(row, inst)
        order = lambda r: (r.line, r.col)  # noqa: E731
        self.top.sort(key=order)
        for row in self.rows.values():
            row.children.sort(key=order)
            row.bars.sort(key=lambda b: (b.first is not None, b.first or 0, b.last or 0))
        for row in self.top:
            _gather(row)
        conflicts = [ConflictMark(c.first, c.last, c.severity, c.summary, c.message)
                     for c in sorted(self.compiled.conflicts, key=lambda c: (c.first, c.last, c.summary))]
        return ActionMap(self.file, sched.frames, len(sched.instances), self.top, conflicts)

    # -- where an instance's row is

    def _row_of_instance(self, inst: Instance) -> Row:
        parent: Row | None
        context: object
        if inst.chain is not None:
            parent, context = self._row_of_call(inst.chain, inst.root), self.d.labels[inst.chain.routine].item
        else:
            parent, context = self._root_row(inst.root), inst.root
        return self._descend(parent, context, inst.statement, inst.env, None)

    def _root_row(self, root) -> Row | None:
        """A known group is a row of its own; a known statement is its own row."""
        if isinstance(root, ast.Group):
            return self._row(None, root, None, None)
        return None

    def _row_of_call(self, call: Call, root) -> Row | None:
        """The row of a call, made once for all the instances below it. A call
        of the routine it is in is the same row as that call (folded)."""
        chain: list[Call] = []
        up: Call | None = call
        while up is not None and id(up) not in self.call_rows:
            chain.append(up)
            up = up.parent
        for link in reversed(chain):
            parent = link.parent
            row: Row | None
            if parent is not None and parent.routine == link.routine:
                row = self.call_rows[id(parent)]
            else:
                if parent is not None:
                    above, context = self.call_rows[id(parent)], self.d.labels[parent.routine].item
                else:
                    above, context = self._root_row(root), root
                row = self._descend(above, context, link.statement, None, link)
            self.call_rows[id(link)] = row
        return self.call_rows[id(call)]

    def _descend(self, parent: Row | None, context, node, env, call: Call | None) -> Row:
        """The row of `node` under `parent`, through the rows of the groups
        between the context (a routine's item, or the known list's entry) and it."""
        groups = []
        if node is not context:
            g = self.enclosing.get(id(node))
            while g is not None and g is not context:
                groups.append(g)
                g = self.enclosing.get(id(g))
        for g in reversed(groups):
            parent = self._row(parent, g, None, None)
        return self._row(parent, node, env, call)

    def _row(self, parent: Row | None, node, env, call: Call | None) -> Row:
        key = (id(parent) if parent is not None else 0, id(node))
        row = self.rows.get(key)
        if row is None:
            row = self._new_row(node, env, call, parent.depth + 1 if parent is not None else 1)
            self.rows[key] = row
            (parent.children if parent is not None else self.top).append(row)
        return row

    # -- what a row says

    def _new_row(self, node, env, call: Call | None, depth: int) -> Row:
        s = node.span
        source = _line(self.lines, s)
        if isinstance(node, ast.Group):
            name = node.label.name.text if node.label is not None else ""
            label = f"{name}: BEGIN … END" if name else "BEGIN … END"
            return Row("group", name, label, [], self.file, s.line, s.col, source, depth, node=node)
        word = node.instruction.text
        if call is not None:
            values = list(call.args)
            routine = self.d.labels[call.routine]
            shown = [self._arg_text(node.args[i]) if callable(v) else v for i, v in enumerate(values)]
            row = Row("call", word, _label(word, shown), shown, self.file, s.line, s.col, source, depth,
                      params=dict(zip(routine.params, shown)), node=node)
            return row
        shown = self._values(node, env)
        return Row("statement", word, _label(word, shown), shown, self.file, s.line, s.col, source, depth,
                   node=node)

    def _values(self, st: ast.Statement, env) -> list:
        """A statement's arguments with the values its instance bound them to."""
        out = []
        for arg in st.args:
            if uses_query(arg) or any(callable(env.get(v.name)) for v in variables(arg)):
                out.append(self._arg_text(arg))  # known only as the film runs
                continue
            try:
                out.append(evaluate(arg, env, text=self.text))
            except MopError:
                out.append(self._arg_text(arg))
        return out

    def _arg_text(self, arg) -> str:
        return _Written(_line(self.lines, arg.span))

    def _add_instance(self, row: Row, inst: Instance) -> None:
        row.instances += 1
        total = inst.total
        applied = inst.applied
        if applied is not None and applied[0] > self.frames:
            return  # after the film's end (FRAMES n)
        changed = _amount(inst, self.frames)
        if changed is None or total is None:
            return
        if inst.start is None:
            row.setup = True
        first, last = (applied[0], min(applied[1], self.frames)) if applied is not None else (None, None)
        label = row.label if inst.chain is None else _label(row.word, self._values(inst.statement, inst.env))
        row.bars.append(Bar(first, last, label, inst.statement.span.line,
                            changed if total.kind != "SETTING" else total.value))
        if total.kind == "ROTATE" and isinstance(total.target, tuple):
            key = f"{total.target[0]} axis {total.target[1]}"
            row.totals[key] = row.totals.get(key, 0.0) + changed
        elif total.kind == "SHAPE" and isinstance(total.target, tuple):
            key = f"{total.target[0]} shape {total.target[1]}"
            row.totals[key] = row.totals.get(key, 0.0) + changed
        elif total.kind == "MOVE":
            key = str(total.target)
            before = row.totals.get(key, [0.0, 0.0, 0.0])
            row.totals[key] = [a + b for a, b in zip(before, changed)]


class _Written(str):
    """An argument shown as written (its value is known only as the film runs)."""


def _label(word: str, values: list) -> str:
    return f"{word} {', '.join(v if isinstance(v, _Written) else format_value(v) for v in values)}".rstrip()


def _line(lines: list[str], span) -> str:
    """What the program says at a span (one line of it), spaces folded."""
    if not 1 <= span.line <= len(lines):
        return ""
    line = lines[span.line - 1]
    end = span.end_col if span.end_line == span.line and span.end_col else len(line) + 1
    return " ".join(line[span.col - 1:end - 1].split())


def _amount(inst: Instance, frames: int):
    """What an instance changes on the frames it runs (its change cut as its
    calls cut it), or None when it changes nothing."""
    total = inst.total
    if total is None:
        return None
    if total.kind == "SETTING":
        return total.value
    share = 1.0
    if inst.start is not None:
        _, c = inst.progress(frames)
        share = float(c[-1] - c[0]) if len(c) else 0.0
    value: Any = total.value
    if total.kind in ("ROTATE", "SHAPE"):  # one number: degrees, or a shape's weight
        turn = float(value) * share
        return turn if abs(turn) > _NOTHING else None
    moved = [float(v) * share for v in value]
    return moved if any(abs(v) > _NOTHING for v in moved) else None


def _gather(top: Row) -> None:
    """Each call's and group's bars and totals, from its rows, bottom up."""
    order = []
    stack = [top]
    while stack:
        row = stack.pop()
        order.append(row)
        stack.extend(row.children)
    for row in reversed(order):
        if row.kind == "statement":
            continue
        spans: list[tuple[int, int]] = []
        for child in row.children:
            row.setup = row.setup or child.setup
            row.instances += child.instances
            spans.extend((b.first, b.last) for b in child.bars if b.first is not None and b.last is not None)
            for key, v in child.totals.items():
                if isinstance(v, list):
                    before = row.totals.get(key, [0.0, 0.0, 0.0])
                    row.totals[key] = [a + b for a, b in zip(before, v)]
                else:
                    row.totals[key] = row.totals.get(key, 0.0) + v
        row.bars = [Bar(a, b, row.label, row.line) for a, b in _merged(spans)]
        if row.setup:
            row.bars.insert(0, Bar(None, None, row.label, row.line))


def _merged(spans: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """Frame spans joined where they overlap or touch."""
    out: list[list[int]] = []
    for a, b in sorted(spans):
        if out and a <= out[-1][1] + 1:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return [(a, b) for a, b in out]
