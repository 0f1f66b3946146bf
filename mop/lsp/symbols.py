"""The symbol table of a program: every name, number and string in it, and
what each refers to — a label, a rate, a global, a routine's parameter, an
object or a named position of the loaded bodies, a body file.

The compiler's checker has decided what every name means (`Definitions`);
this gathers where each one is written, which the hovers, definitions,
references, renames, highlighting and quick fixes all look up. The strings
passed to routines are followed into the routine: a string that reaches the
object operand of a ROTATE is an object name, one that reaches a POSITION's
last operand a named position, through any chain of calls."""

from __future__ import annotations

import bisect
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

from .. import ast
from ..check import FRAME_NAMES, OBJECT_FIRST, RESERVED, Definitions, Routine, statements_of
from ..expr import CONSTANTS, OBJECT_ARGS, SHAPE_QUERIES, queries
from ..runtime.errors import MopError, Span
from ..runtime.scene import Scene, SceneObject


@dataclass(frozen=True, slots=True)
class Ref:
    """A name, number or string of the program and what it refers to.

    kind: instruction (a reserved word), call (a label as an instruction),
    label, rate, global, param, frame (FIRST, LAST), constant (PI, T),
    variable (bound by nothing), function, object, position, shape, string, number."""

    kind: str
    name: str
    span: Span
    definition: bool = False
    scope: str | None = None  # the routine of a parameter
    item: ast.Item | None = None  # the statement or item it belongs to
    extra: tuple = ()  # a position's (object, axis); a shape's (object,); a file's path

    @property
    def end_col(self) -> int:
        """The column it ends before: a name of the tree always has an end."""
        end = self.span.end_col
        assert end is not None, "the parser gives every name an end"
        return end


@dataclass(frozen=True, slots=True)
class Slot:
    """What a routine's parameter stands for where the routine passes it on:
    an object, or a named position of `obj`'s axis `axis`. The object of a
    position is a name (`obj`), the call's argument `obj_param` when a
    parameter names it, or neither when the program does not tell."""

    kind: str  # "object" or "position"
    obj: str | None = None
    obj_param: int | None = None
    axis: int | None = None


def object_named(scene: Scene, name: str) -> SceneObject | None:
    """The object of that name in the loaded bodies, or None."""
    try:
        return scene.get(name)
    except MopError:
        return None


class Memo:
    """Values worked out from the parts of a document (its statements, its
    units), kept by the part's identity from one analysis to the next: what
    an edit left alone is the same object in the next parse
    (`incremental.py`), so its value is found again, and an edit costs the
    parts it changed. Holds what the last two analyses used."""

    def __init__(self) -> None:
        self._now: dict[int, tuple[object, Any]] = {}
        self._old: dict[int, tuple[object, Any]] = {}

    def turn(self) -> None:
        """A new analysis begins: what the one before last used may go."""
        self._old, self._now = self._now, {}

    def get(self, part: object, make: Callable[[Any], Any]) -> Any:
        key = id(part)
        hit = self._now.get(key)
        if hit is None or hit[0] is not part:
            hit = self._old.get(key)
            if hit is None or hit[0] is not part:
                hit = (part, make(part))
            self._now[key] = hit
        return hit[1]


class SymbolTable:
    """The refs of one program, found once, with the lookups made of them.

    With a `memo`, the refs of each statement are kept in it and found there
    again by the next table of the document. That is right only where a
    statement's refs depend on the statement alone — an analysis of the
    syntax alone, whose definitions are empty (no routine, global or object
    to look up)."""

    def __init__(self, program: ast.Program, definitions: Definitions, base: Path, memo: Memo | None = None):
        self.program = program
        self.definitions = definitions
        self.base = base
        self._memo = memo
        if memo is not None:
            memo.turn()
        # Where each top-level item's refs lie in `refs`: (its first line, first ref, end), in order.
        self._pieces: list[tuple[int, int, int]] = []
        self.refs: list[Ref] = self._collect()
        self._piece_lines = [p[0] for p in self._pieces]

    def object(self, name: str) -> SceneObject | None:
        return object_named(self.definitions.scene, name)

    @cached_property
    def refs_at(self) -> dict[tuple[int, int], Ref]:
        """The refs by the place (line, column) each starts at."""
        return {(r.span.line, r.span.col): r for r in self.refs}

    def _row(self, line: int) -> list[Ref]:
        """The refs on a line, by column: those of the item it is in (the
        items are in the order of their lines and never overlap)."""
        i = bisect.bisect_right(self._piece_lines, line) - 1
        if i < 0:
            return []
        _, first, end = self._pieces[i]
        return sorted((r for r in self.refs[first:end] if r.span.line == line), key=lambda r: r.span.col)

    def ref_at(self, line: int, col: int) -> Ref | None:
        """The name, number or string at a place (or just before it: the
        cursor at the end of a word is on that word)."""
        row = self._row(line)
        for r in row:
            if r.span.col <= col < r.end_col:
                return r
        for r in row:
            if r.span.end_col == col:
                return r
        return None

    def callers(self, name: str) -> list[ast.Statement]:
        """The statements that call the routine `name`."""
        return [r.item for r in self.refs
                if r.kind == "call" and r.name == name and isinstance(r.item, ast.Statement)]

    def _collect(self) -> list[Ref]:
        """Every ref of the program, in the order the tree holds them."""
        refs: list[Ref] = []
        item = self._collector(refs, self._memo)
        lines = []
        for top in self.program.items:
            first = len(refs)
            item(top, ())
            self._pieces.append((top.span.line, first, len(refs)))
            lines.append(top.span.line)
        if lines != sorted(lines):  # never from the parser; but ref_at must not lose a ref if it were
            self._pieces = [(min(lines, default=1), 0, len(refs))]
        return refs

    def refs_of(self, it: ast.Item) -> list[Ref]:
        """The refs of one item, worked out afresh (with this table's definitions)."""
        refs: list[Ref] = []
        self._collector(refs, None)(it, ())
        return refs

    def _collector(self, refs: list[Ref], memo: Memo | None) -> Callable[[Any, tuple[Routine, ...]], None]:
        """The function that adds an item's refs (its members' with it) to `refs`."""
        d = self.definitions
        add = refs.append

        def var(v: ast.Var, scopes: tuple[Routine, ...], in_rate: bool, st) -> None:
            for r in reversed(scopes):
                if v.name in r.params:
                    add(Ref("param", v.name, v.span, scope=r.name, item=st))
                    return
            if v.name in FRAME_NAMES:
                add(Ref("frame", v.name, v.span, item=st))
            elif in_rate and v.name == "T":
                # In a RATE, T is the time, even where a global T is bound (docs/mop.md).
                add(Ref("constant", v.name, v.span, item=st))
            elif v.name in d.global_items:
                add(Ref("global", v.name, v.span, item=st))
            elif v.name in CONSTANTS or (in_rate and v.name == "T"):
                add(Ref("constant", v.name, v.span, item=st))
            else:
                add(Ref("variable", v.name, v.span, scope=scopes[-1].name if scopes else None, item=st))

        def string(s: ast.String, slot: str, st, extra: tuple = ()) -> None:
            add(Ref(slot, s.value, s.span, item=st, extra=extra))

        def expr(e, scopes, in_rate, st) -> None:
            if isinstance(e, ast.Number):
                add(Ref("number", "", e.span, item=st))
            elif isinstance(e, ast.String):
                string(e, "string", st)
            elif isinstance(e, ast.Var):
                var(e, scopes, in_rate, st)
            elif isinstance(e, ast.Func):
                add(Ref("function", e.name, e.name_span, item=st))
                for i, a in enumerate(e.args):
                    position = e.name == "TOGO" and i == 2
                    if isinstance(a, ast.String) and e.name in SHAPE_QUERIES and i == 1:
                        string(a, "shape", st, _shape_of(e.args))
                    elif isinstance(a, ast.String) and (i in OBJECT_ARGS.get(e.name, ()) or position):
                        string(a, "position" if position else "object", st, _position_of(e.args) if position else ())
                    else:
                        expr(a, scopes, in_rate, st)
            elif isinstance(e, ast.Unary):
                expr(e.operand, scopes, in_rate, st)
            elif isinstance(e, ast.Binary):
                expr(e.left, scopes, in_rate, st)
                expr(e.right, scopes, in_rate, st)

        def item(it, scopes) -> None:
            if memo is not None and not isinstance(it, ast.Group):
                # A group is made anew by each parse, its members are not: they are looked up one by one.
                refs.extend(memo.get(it, self.refs_of))
                return
            if isinstance(it, ast.Assign):
                add(Ref("global", it.name.text, it.name.span, definition=True, item=it))
                expr(it.value, scopes, False, it)
                return
            word = it.instruction.text.upper() if isinstance(it, ast.Statement) else None
            is_rate = word in ("TABLE", "RATE")
            if it.label is not None:
                name = it.label.name.text
                add(Ref("rate" if is_rate else "label", name, it.label.name.span, definition=True, item=it))
                routine = d.labels.get(name)
                if routine is not None and routine.item is it:
                    scopes = (*scopes, routine)
                    for p in it.label.params or ():
                        add(Ref("param", p.text, p.span, definition=True, scope=name, item=it))
            if it.period is not None:
                expr(it.period.start, scopes, False, it)
                expr(it.period.end, scopes, False, it)
                if it.period.rate is not None:
                    add(Ref("rate", it.period.rate.text, it.period.rate.span, item=it))
            if isinstance(it, ast.Group):
                for m in it.members:
                    item(m, scopes)
                return
            instr = it.instruction
            if instr.text.upper() in RESERVED:
                add(Ref("instruction", instr.text.upper(), instr.span, item=it))
            else:
                add(Ref("call", instr.text, instr.span, item=it))
            for i, a in enumerate(it.args):
                object_or_position = (word in OBJECT_FIRST and i == 0) or (word == "POSITION" and i == 2)
                if isinstance(a, ast.String) and word == "SHAPE" and i == 1:
                    string(a, "shape", it, _shape_of(it.args))
                elif isinstance(a, ast.String) and object_or_position:
                    string(a, "object" if i == 0 else "position", it, _position_of(it.args) if i else ())
                elif isinstance(a, ast.String) and word == "LOAD" and i == 0:
                    string(a, "file", it, (str(self.base / a.value),))
                elif isinstance(a, ast.String) and word not in RESERVED and (given := self._argument(it, i)):
                    string(a, given[0], it, given[1])
                else:
                    expr(a, scopes, word == "RATE", it)

        return item

    @cached_property
    def _slots(self) -> dict[tuple[str, int], Slot]:
        """What each routine parameter stands for where the routine passes it
        on, by (routine, parameter index). Followed through calls to a fixed
        point, so FAN's WHERE is a named position because FINGER's is."""
        routines = [r for r in self.definitions.labels.values() if r.is_routine and r.params]
        slots: dict[tuple[str, int], Slot] = {}
        grew = True
        while grew:
            grew = False
            for r in routines:
                for st in statements_of(r.item):
                    for key, slot in _slots_of(st, r, slots):
                        if key not in slots:
                            slots[key] = slot
                            grew = True
        return slots

    def _argument(self, call: ast.Statement, i: int) -> tuple[str, tuple] | None:
        """The kind of ref (object, position) and its extra for the string
        argument i of a call: from what the routine does with it, or, when
        the routine does not tell, an object when the string names one."""
        slot = self._slots.get((call.instruction.text, i))
        if slot is None:
            a = call.args[i]
            return ("object", ()) if isinstance(a, ast.String) and self.object(a.value) is not None else None
        if slot.kind == "object":
            return "object", ()
        obj = slot.obj
        if (k := slot.obj_param) is not None:
            named = call.args[k] if k < len(call.args) else None
            obj = named.value if isinstance(named, ast.String) else None
        return "position", (obj, slot.axis)


def _slots_of(st: ast.Statement, r: Routine, slots: dict[tuple[str, int], Slot]
              ) -> list[tuple[tuple[str, int], Slot]]:
    """The parameters of `r` that `st` passes where an object or a named
    position goes: straight to an instruction, to ANGLE or TOGO, or to a
    routine whose slot is known."""
    def param(e: ast.Expr) -> int | None:
        return r.params.index(e.name) if isinstance(e, ast.Var) and e.name in r.params else None

    def position(e: ast.Expr, axis: int | None) -> Slot:
        return Slot("position", e.value if isinstance(e, ast.String) else None, param(e), axis)

    def axis(e: ast.Expr) -> int | None:
        return int(e.value) if isinstance(e, ast.Number) and e.value == int(e.value) else None

    word, args = st.instruction.text.upper(), st.args
    out: list[tuple[tuple[str, int], Slot]] = []
    uses = [(word, args)] if word in OBJECT_FIRST else []
    uses += [(f.name, f.args) for a in args for f in queries(a)]
    for name, a in uses:
        for i in OBJECT_ARGS.get(name, (0,)):
            if len(a) > i and (k := param(a[i])) is not None:
                out.append(((r.name, k), Slot("object")))
        if name in ("POSITION", "TOGO") and len(a) > 2 and (k := param(a[2])) is not None:
            out.append(((r.name, k), position(a[0], axis(a[1]))))
    if word not in RESERVED:
        for j, arg in enumerate(args):
            k, slot = param(arg), slots.get((st.instruction.text, j))
            if k is None or slot is None:
                continue
            if slot.kind == "position" and (m := slot.obj_param) is not None:
                slot = position(args[m], slot.axis) if m < len(args) else Slot("position", axis=slot.axis)
            out.append(((r.name, k), slot))
    return out


def _position_of(args: tuple[ast.Expr, ...]) -> tuple[str | None, int | None]:
    """(object, axis) of a POSITION or TOGO, as far as literals tell."""
    obj = args[0].value if args and isinstance(args[0], ast.String) else None
    axis = int(args[1].value) if len(args) > 1 and isinstance(args[1], ast.Number) and \
        args[1].value == int(args[1].value) else None
    return (obj, axis)


def _shape_of(args: tuple[ast.Expr, ...]) -> tuple[str | None]:
    """(object,) of a SHAPE or WEIGHT, as far as a literal tells."""
    return (args[0].value if args and isinstance(args[0], ast.String) else None,)
