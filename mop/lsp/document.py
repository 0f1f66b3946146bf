"""What the language server knows of one program, which every answer reads:
its text and lines, the compiler's result (program, definitions, schedule,
diagnostics), the units of its incremental parse, and — worked out the first
time an answer needs them — its symbol table and the schedule's instances by
statement.

The answers (`hover.py`, `completion.py`, `navigation.py`, `outline.py`,
`tokens.py`, `hints.py`, `fixes.py`) are functions of a `Document`;
`analysis.py` makes one and puts the answers on it."""

from __future__ import annotations

import bisect
from functools import cached_property
from pathlib import Path

from .. import ast
from ..check import Definitions
from ..compile import Compiled
from ..conflicts import Conflict
from ..expand import Instance
from ..runtime.errors import MopWarning
from ..runtime.scene import Scene, SceneObject
from .incremental import Unit
from .positions import Lines
from .symbols import Memo, Ref, SymbolTable, object_named


class Memos:
    """What the analyses of one document keep for the next (`symbols.Memo`):
    the refs of its statements and the semantic tokens of its units. Kept
    only by analyses of the syntax alone, where these depend on the part
    alone, so that a keystroke in a program too large for more costs the
    statement it changed, not the table and the tokens of all."""

    def __init__(self) -> None:
        self.refs = Memo()
        self.tokens = Memo()


class Document:
    """One program's analysis, built once per text; what it works out lazily,
    it works out once."""

    def __init__(self, text: str, file: str, base: Path, compiled: Compiled, units: list[Unit],
                 internal_error: str | None = None, encoding: str = "utf-16", memos: Memos | None = None):
        self.text = text
        self.encoding = encoding
        self.memos = memos
        self.file = file
        self.base = base  # the folder LOAD paths are relative to
        self.compiled = compiled
        self.units = units
        self.internal_error = internal_error  # a failure inside the compiler, in words
        self.lines = Lines(text, encoding)
        self._unit_starts = [u.start for u in units]
        # Objects passing into each other: the server's second round puts them here when they come.
        self.contacts: list[Conflict] = []
        # ...and the warning that the check of them stopped at its limit (docs/limits.md), if it did.
        self.contacts_skipped: MopWarning | None = None
        # Why only the syntax was analysed (docs/limits.md); None after a full analysis.
        self.partial: str | None = None
        # While the program is still being parsed: how many of its lines this analysis holds.
        self.reading: int | None = None

    @property
    def definitions(self) -> Definitions:
        d = self.compiled.definitions
        assert d is not None, "an analysis is made with the checker's definitions, if only empty ones"
        return d

    @property
    def program(self) -> ast.Program:
        return self.compiled.program

    @property
    def scene(self) -> Scene:
        return self.definitions.scene

    @property
    def conflicts(self) -> list[Conflict]:
        """The film's conflicts known so far: the first round's, and the
        second's once it has come."""
        return self.compiled.conflicts + self.contacts

    def knows(self, line: int) -> bool:
        """Whether this analysis can answer about a line: one it has parsed."""
        return self.reading is None or line <= self.reading

    @property
    def has_table(self) -> bool:
        """Whether the symbol table is made (answers that read it cost nothing more)."""
        return "table" in self.__dict__

    @property
    def memo(self) -> Memos | None:
        """The document's memos, for an analysis of the syntax alone (None otherwise)."""
        return self.memos if self.partial is not None else None

    @cached_property
    def table(self) -> SymbolTable:
        memo = self.memo
        return SymbolTable(self.program, self.definitions, self.base, memo.refs if memo is not None else None)

    @property
    def refs(self) -> list[Ref]:
        return self.table.refs

    def ref_at(self, line: int, col: int) -> Ref | None:
        """The name, number or string at a place (or just before it: the
        cursor at the end of a word is on that word)."""
        return self.table.ref_at(line, col)

    def object(self, name: str) -> SceneObject | None:
        return object_named(self.scene, name)

    @cached_property
    def instances(self) -> dict[int, list[Instance]]:
        """The schedule's instances by the statement they are of (its id)."""
        out: dict[int, list[Instance]] = {}
        if self.compiled.schedule is not None:
            for inst in self.compiled.schedule.instances:
                out.setdefault(id(inst.statement), []).append(inst)
        return out

    def unit_at(self, line: int) -> Unit | None:
        """The unit of the incremental parse that holds a line."""
        i = bisect.bisect_right(self._unit_starts, line) - 1
        if i < 0:
            return None
        u = self.units[i]
        return u if u.start <= line <= u.end else None
