"""The language server's parse: the compiler's own, done in pieces, so that an
edit costs the parse of what it changed and not of the whole program.

The program is cut into *units*: runs of lines that the compiler's statement
splitter never cuts (a line that ends in a comma or an operator goes on on
the next: `mop.parse.continues`). Each unit is parsed on its own by
`mop.parse.parse_statements` and cached by its text; an edit re-parses the
units it touched and reuses the others, their places moved by as many lines
as the edit added or removed above them (`shifted`). The units' statements
are then nested into groups by `mop.parse.nest_groups`, as the compiler's
parse does, so the program and its syntax errors equal `mop.parse.parse`'s.

A unit longer than `sizes.STATEMENT_CHARACTERS` is not parsed (a statement of
a million characters takes the parser half a minute): it stands in the
program as nothing, with a warning that says so (`Parser.skipped` counts
them), and the analysis checks only the syntax of such a program. A parse
that is asked to stop (the text changed meanwhile) raises
`mop.runtime.contacts.Stopped` between units.

A parse that has much to do (a large program opened) shows what it has so
far, now and then, through `progress`: the editor gets the diagnostics and
hovers of the lines already parsed instead of waiting for the last one."""

from __future__ import annotations

import dataclasses
import enum
import time
import types
import typing
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Final, TypeVar

from .. import ast
from ..parse import Statements, continues, nest_groups, parse_statements
from ..runtime.contacts import Stopped
from ..runtime.errors import MopError, Span, in_order
from .sizes import STATEMENT_CHARACTERS, long_statement


@dataclass(frozen=True, slots=True)
class Unit:
    """A unit placed in the document: its lines `start` to `end`."""

    start: int
    end: int
    text: str
    parsed: Statements  # parsed on its own: places counted from its first line, as line 1
    items: tuple  # its statements, at their places in the document
    errors: tuple[MopError, ...]


# ---------------------------------------------------------------- moving places

Node = TypeVar("Node")


def shifted(node: Node, lines: int) -> Node:
    """A syntax tree (any node of `mop.ast`, or a tuple of them) with every
    span moved down by `lines`. Worked out from the node classes' fields, so a
    field added to `mop/ast.py` needs nothing here."""
    shift = _SHIFTS.get(type(node))
    if shift is None:
        shift = _shift_of(type(node))
    return shift(node, lines)


# Spans are made by the thousand when lines move; the slot setters skip the
# frozen dataclass's __init__ (half the cost) and make an equal Span.
_new = object.__new__


def _slot_setter(name: str) -> Callable[[Span, object], None]:
    # The class attribute of a slot is its member descriptor, which the type
    # check takes for the field's value: read it from the class's namespace.
    slot: types.MemberDescriptorType = vars(Span)[name]
    return slot.__set__


_set_file, _set_line, _set_col = _slot_setter("file"), _slot_setter("line"), _slot_setter("col")
_set_end_line, _set_end_col = _slot_setter("end_line"), _slot_setter("end_col")


def _shift_span(span: Span, d: int) -> Span:
    s = _new(Span)
    _set_file(s, span.file)
    _set_line(s, span.line + d)
    _set_col(s, span.col)
    _set_end_line(s, None if span.end_line is None else span.end_line + d)
    _set_end_col(s, span.end_col)
    return s


def _shift_tuple(items: tuple, d: int) -> tuple:
    return tuple([shifted(x, d) for x in items])


def _unchanged(value, d: int):
    return value


# Each shift takes and gives a node of the class it is filed under, which the
# type of a table by class cannot say.
Shift = Callable[[Any, int], Any]
_SHIFTS: dict[type, Shift] = {Span: _shift_span, tuple: _shift_tuple}
_PLAIN = (str, int, float, bool)  # fields of these types hold no span: copied as they are


def _shift_of(cls: type) -> Shift:
    """The shift of one class, made once. For a dataclass it is written from
    the class's fields, as `dataclasses` writes an `__init__`: a new node of
    the class, each field copied (text and numbers), moved (a Span) or
    shifted in turn (anything else: nodes, tuples of them, None). Written out
    rather than looping over the fields at each node, which made a line added
    at the top of a long program cost a tenth more (docs/performance.md)."""
    if not dataclasses.is_dataclass(cls):
        _SHIFTS[cls] = _unchanged  # None, and the values inside nodes
        return _unchanged
    try:
        hints = typing.get_type_hints(cls)
    except (NameError, TypeError):
        hints = {}
    parts = []
    for f in dataclasses.fields(cls):
        if not f.init:
            raise TypeError(f"{cls.__name__}.{f.name}: a field outside __init__ cannot be shifted")
        hint = hints.get(f.name)
        value = f"node.{f.name}"
        parts.append(value if hint in _PLAIN else f"move({value}, d)" if hint is Span else f"shifted({value}, d)")
    scope: dict[str, Any] = {"cls": cls, "move": _shift_span, "shifted": shifted}
    exec(f"def shift_node(node, d):\n    return cls({', '.join(parts)})\n", scope)
    shift: Shift = scope["shift_node"]
    _SHIFTS[cls] = shift
    return shift


# ---------------------------------------------------------------- the parser

# The least time between two showings of a parse's progress; never less than
# four times what the last showing took, so that showing stays a small part.
PROGRESS_SECONDS = 0.25

Progress = Callable[[list[Unit], int], None]


class _Unknown(enum.Enum):
    """Not in a cache (None is a value there: a line that says nothing of the next)."""

    UNKNOWN = enum.auto()


_UNKNOWN: Final = _Unknown.UNKNOWN


class Parser:
    """The compiler's parse, done unit by unit with a cache, so that an edit
    costs the parse of what it changed. Results equal `mop.parse.parse`'s.

    The caches keep what the last parse used (and what the one before used),
    so they stay the size of a document or two however long one edits."""

    def __init__(self) -> None:
        self._continues: dict[str, bool | None] = {}
        self._old_continues: dict[str, bool | None] = {}
        self._relative: dict[tuple[str, str], Statements] = {}
        self._old_relative: dict[tuple[str, str], Statements] = {}
        self._placed: dict[tuple[str, str, int], Unit] = {}
        self._old_placed: dict[tuple[str, str, int], Unit] = {}
        self.skipped = 0  # units of the last parse too long to parse
        self._stop: Callable[[], bool] | None = None
        self._progress: Progress | None = None
        self._progress_at = 0.0  # when progress is shown next

    def _line_continues(self, line: str) -> bool | None:
        flag = self._continues.get(line, _UNKNOWN)
        if flag is _UNKNOWN:
            flag = self._old_continues.get(line, _UNKNOWN)
            if flag is _UNKNOWN:
                # A line too long to parse is not lexed either: its unit ends with it.
                flag = continues(line) if len(line) <= STATEMENT_CHARACTERS else False
            self._continues[line] = flag
        return flag

    def _parse_unit(self, text: str, file: str) -> Statements:
        key = (file, text)
        found = self._relative.get(key) or self._old_relative.get(key)
        if found is None:
            if self._stop is not None and self._stop():
                raise Stopped()
            if len(text) > STATEMENT_CHARACTERS:
                found = Statements((), (long_statement(file, 1, len(text)),), (), ())
            else:
                found = parse_statements(text, file)
        self._relative[key] = found
        return found

    def _place(self, text: str, file: str, start: int, end: int, full: str) -> Unit:
        key = (file, text, start)
        found = self._placed.get(key) or self._old_placed.get(key)
        if found is None:
            parsed = self._parse_unit(text, file)
            d = start - 1
            items = parsed.items if d == 0 else shifted(parsed.items, d)
            errors = tuple(type(e)(e.message, None if e.span is None else _shift_span(e.span, d), text=full)
                           for e in parsed.errors)
            found = Unit(start, end, text, parsed, items, errors)
        else:
            self._relative[(file, text)] = found.parsed
        self._placed[key] = found
        if len(text) > STATEMENT_CHARACTERS:
            self.skipped += 1
        return found

    def units(self, text: str, file: str) -> list[Unit]:
        """The text cut into units, each parsed (or taken from the cache).
        A parse that is stopped keeps what it parsed and loses nothing of
        the caches: the next parse, of a newer text, starts from there."""
        self.skipped = 0
        older = self._old_continues, self._old_relative, self._old_placed
        last_continues, last_relative, last_placed = last = self._continues, self._relative, self._placed
        self._old_continues, self._continues = self._continues, {}
        self._old_relative, self._relative = self._relative, {}
        self._old_placed, self._placed = self._placed, {}
        try:
            return self._cut(text, file)
        except BaseException:
            last_continues.update(self._continues)
            last_relative.update(self._relative)
            last_placed.update(self._placed)
            self._old_continues, self._old_relative, self._old_placed = older
            self._continues, self._relative, self._placed = last
            raise

    def _cut(self, text: str, file: str) -> list[Unit]:
        lines = text.split("\n")
        units: list[Unit] = []
        first, going_on = 0, False
        for i, line in enumerate(lines):
            flag = self._line_continues(line)
            if flag is not None:
                going_on = flag
            if not going_on or i == len(lines) - 1:
                units.append(self._place("\n".join(lines[first:i + 1]), file, first + 1, i + 1, text))
                first, going_on = i + 1, False
                if self._progress is not None and i < len(lines) - 1 and time.monotonic() >= self._progress_at:
                    self._show_progress(units, i + 1)
        return units

    def _show_progress(self, units: list[Unit], lines: int) -> None:
        assert self._progress is not None
        began = time.monotonic()
        self._progress(list(units), lines)
        now = time.monotonic()
        self._progress_at = now + max(PROGRESS_SECONDS, 4 * (now - began))

    def parse(self, text: str, file: str, stop: Callable[[], bool] | None = None,
              progress: Progress | None = None) -> tuple[ast.Program, list[MopError], list[Unit]]:
        """The program, its syntax errors (as `mop.parse.parse` gives them) and
        its units. `stop` is asked before each unit that must be parsed;
        `progress`, when the parse has taken `PROGRESS_SECONDS`, is given the
        units parsed so far and the count of lines they hold, and again
        from time to time (from the thread that parses)."""
        self._stop, self._progress = stop, progress
        self._progress_at = time.monotonic() + PROGRESS_SECONDS
        try:
            units = self.units(text, file)
        finally:
            self._stop = self._progress = None
        program, errors = assemble(units, file, text)
        return program, errors, units


def assemble(units: list[Unit], file: str, text: str, nesting: bool = True) -> tuple[ast.Program, list[MopError]]:
    """The program of some units in order and its syntax errors; without
    `nesting`, the errors of nesting groups are left out (the units of a
    parse still under way: a group may close in the units to come)."""
    items: list = []
    errors: list[MopError] = []
    for u in units:
        items.extend(u.items)
        errors.extend(u.errors)
    for e in errors:
        e.text = text
    nested = nest_groups(items, file, text, errors if nesting else [])
    return ast.Program(file, tuple(nested), text), in_order(errors)
