"""What the language server knows about a document, computed from the
compiler's own parse, check and schedule — and testable without a client.

`analyse()` is `mop.compile.analyse` with an incremental front end: the
program is cut into *units* (runs of lines that the compiler's statement
splitter never cuts: a line that ends in a comma or an operator goes on on the
next), each unit parsed by the compiler's own `parse.parse_statements` and cached
by its text, so that an edit
re-parses only the units it touched; the others are reused, their spans moved
by as many lines as the edit added or removed. Groups are then nested and the
whole program checked and scheduled as usual, so every answer is the
compiler's.

The answers (`Analysis.hover`, `.completion`, `.definition`…) take and give
places as the compiler does — 1-based lines and columns counted in
characters, ends exclusive (`Span`); `Lines` converts them to and from the
protocol's 0-based UTF-16 positions. `server.py` only wraps them in LSP types."""

from __future__ import annotations

import bisect
import re
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from lark import Token

from .. import ast
from ..check import (AXIS_SECOND, FRAME_NAMES, INSTRUCTIONS, NOT_IN_MOP, OBJECT_FIRST, RESERVED, Definitions,
                     Routine, check, statements_of, walk)
from ..compile import Compiled, each_once
from ..expr import CONSTANTS, FUNCTIONS
from ..format import format_program, format_statement
from ..parse import Statements, classify, continues, lex, nest_groups, parse_statements
from ..rates import BUILTIN, LINEAR
from ..runtime import opcodes as oc
from ..runtime.errors import MopError, MopErrors, Span, in_order
from ..runtime.body import (AxisLine, EndLine, NameLine, Points, Polygons, PositionLine, parse_body,
                            read_body_text)
from ..runtime.scene import Scene, SceneObject
from ..expand import Instance
from ..schedule import schedule

NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
SPARK = "▁▂▃▄▅▆▇█"
# Instructions a MOP statement may name, derived from the checker's tables.
STATEMENT_WORDS = tuple(sorted(RESERVED - frozenset(NOT_IN_MOP)))
GROUP_WORDS = {"BEGIN": "[label:] [period] BEGIN … END — groups statements under one label; "
                        "each member keeps its own period, a member without one takes the group's",
               "END": "END — closes the group its BEGIN opened"}

# Semantic token legend (standard LSP token types and modifiers).
TOKEN_TYPES = ("keyword", "function", "enumMember", "variable", "parameter", "number", "string", "comment")
TOKEN_MODIFIERS = ("declaration", "readonly", "defaultLibrary")


# ================================================================ positions

class Lines:
    """A text's lines, for converting places between the compiler's 1-based
    character columns and the protocol's 0-based positions, counted in the
    code units the client and server agreed on (UTF-16 unless told)."""

    def __init__(self, text: str, encoding: str = "utf-16"):
        self.lines = text.split("\n")
        self.encoding = encoding

    def _line(self, line: int) -> str:
        return self.lines[line - 1] if 1 <= line <= len(self.lines) else ""

    def _units(self, s: str) -> int:
        if s.isascii() or self.encoding == "utf-32":
            return len(s)
        if self.encoding == "utf-8":
            return len(s.encode("utf-8"))
        return len(s.encode("utf-16-le")) // 2

    def to_lsp(self, line: int, col: int) -> tuple[int, int]:
        return line - 1, self._units(self._line(line)[:max(col - 1, 0)])

    def from_lsp(self, line0: int, char: int) -> tuple[int, int]:
        text = self._line(line0 + 1)
        if text.isascii() or self.encoding == "utf-32":
            return line0 + 1, min(max(char, 0), len(text)) + 1
        units = 0
        for i, ch in enumerate(text):
            if units >= char:
                return line0 + 1, i + 1
            units += self._units(ch)
        return line0 + 1, len(text) + 1

    def range(self, span: Span | None) -> tuple[tuple[int, int], tuple[int, int]]:
        if span is None:
            return (0, 0), (0, 0)
        start = self.to_lsp(span.line, span.col)
        if span.end_line is None or span.end_col is None:
            return start, (start[0], start[1] + 1)
        return start, self.to_lsp(span.end_line, span.end_col)

    def text_of(self, span: Span) -> str:
        """The text a span covers (one character for a span with no end)."""
        end_line = span.end_line if span.end_line is not None else span.line
        end_col = span.end_col if span.end_col is not None else span.col + 1
        if end_line == span.line:
            return self._line(span.line)[span.col - 1:end_col - 1]
        rows = [self._line(span.line)[span.col - 1:]]
        rows += [self._line(n) for n in range(span.line + 1, end_line)]
        rows.append(self._line(end_line)[:end_col - 1])
        return "\n".join(rows)


# ================================================================ quick fixes

# The compiler's suggestion, which ends every message that has one (check.suggest,
# the body checker's): the name it would have taken is the last one quoted before it.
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


# ================================================================ incremental parse

@dataclass(frozen=True, slots=True)
class Unit:
    """A unit placed in the document: it starts at line `start`."""

    start: int
    end: int
    text: str
    parsed: Statements  # parsed on its own: places counted from its first line, as line 1
    items: tuple
    errors: tuple[MopError, ...]


# Spans are made by the thousand when lines move; the slot setters skip the
# frozen dataclass's __init__ (half the cost) and make an equal Span.
_new = object.__new__
_set_file, _set_line, _set_col = Span.file.__set__, Span.line.__set__, Span.col.__set__
_set_end_line, _set_end_col = Span.end_line.__set__, Span.end_col.__set__


def _sh(span: Span, d: int) -> Span:
    s = _new(Span)
    _set_file(s, span.file)
    _set_line(s, span.line + d)
    _set_col(s, span.col)
    _set_end_line(s, None if span.end_line is None else span.end_line + d)
    _set_end_col(s, span.end_col)
    return s


def _shift_expr(e, d: int):
    t = type(e)
    if t is ast.Number:
        return ast.Number(e.value, _sh(e.span, d))
    if t is ast.String:
        return ast.String(e.value, _sh(e.span, d))
    if t is ast.Var:
        return ast.Var(e.name, _sh(e.span, d))
    if t is ast.Func:
        return ast.Func(e.name, tuple(_shift_expr(a, d) for a in e.args), _sh(e.span, d), _sh(e.name_span, d))
    if t is ast.Unary:
        return ast.Unary(e.op, _shift_expr(e.operand, d), _sh(e.span, d))
    return ast.Binary(e.op, _shift_expr(e.left, d), _shift_expr(e.right, d), _sh(e.span, d))


def _shift_name(n: ast.Name, d: int) -> ast.Name:
    return ast.Name(n.text, _sh(n.span, d))


def _shift_item(item, d: int):
    if isinstance(item, ast.Assign):
        return ast.Assign(_shift_name(item.name, d), _shift_expr(item.value, d), _sh(item.span, d))
    label = item.label
    if label is not None:
        params = None if label.params is None else tuple(_shift_name(p, d) for p in label.params)
        label = ast.Label(_shift_name(label.name, d), params, _sh(label.span, d))
    period = item.period
    if period is not None:
        period = ast.Period(_shift_expr(period.start, d), _shift_expr(period.end, d),
                            None if period.rate is None else _shift_name(period.rate, d), _sh(period.span, d))
    return ast.Statement(label, period, _shift_name(item.instruction, d),
                         tuple(_shift_expr(a, d) for a in item.args), _sh(item.span, d))


_UNKNOWN = object()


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

    def _line_continues(self, line: str) -> bool | None:
        """Whether a statement that reaches the end of this line goes on on the
        next; None for a line with no tokens (it changes nothing)."""
        flag = self._continues.get(line, _UNKNOWN)
        if flag is _UNKNOWN:
            flag = self._old_continues.get(line, _UNKNOWN)
            if flag is _UNKNOWN:
                flag = continues(line)
            self._continues[line] = flag
        return flag

    def _parse_unit(self, text: str, file: str) -> Statements:
        key = (file, text)
        found = self._relative.get(key) or self._old_relative.get(key)
        if found is None:
            found = parse_statements(text, file)
        self._relative[key] = found
        return found

    def _place(self, text: str, file: str, start: int, end: int, full: str) -> Unit:
        key = (file, text, start)
        found = self._placed.get(key) or self._old_placed.get(key)
        if found is None:
            parsed = self._parse_unit(text, file)
            d = start - 1
            items = parsed.items if d == 0 else tuple(_shift_item(i, d) for i in parsed.items)
            errors = tuple(MopError(e.message, None if e.span is None else _sh(e.span, d), text=full)
                           for e in parsed.errors)
            found = Unit(start, end, text, parsed, items, errors)
        else:
            self._relative[(file, text)] = found.parsed
        self._placed[key] = found
        return found

    def parse(self, text: str, file: str) -> tuple[ast.Program, list[MopError], list[Unit]]:
        """The program, its syntax errors (as `mop.parse.parse` gives them) and its units."""
        self._old_continues, self._continues = self._continues, {}
        self._old_relative, self._relative = self._relative, {}
        self._old_placed, self._placed = self._placed, {}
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
        items: list = []
        errors: list[MopError] = []
        for u in units:
            items.extend(u.items)
            errors.extend(u.errors)
        for e in errors:
            e.text = text
        items = nest_groups(items, file, text, errors)
        return ast.Program(file, tuple(items), text), in_order(errors), units


# ================================================================ analysis

def analyse(text: str, file: str, base: Path | None = None, parser: Parser | None = None,
            encoding: str = "utf-16") -> "Analysis":
    """Everything known of a program, as `mop.compile.analyse` makes it (with
    the incremental parse). Never raises: a failure inside the compiler
    becomes `Analysis.internal_error` and the parse still serves."""
    base = base if base is not None else Path(file).parent
    parser = parser if parser is not None else Parser()
    program, errors, units = parser.parse(text, file)
    internal = None
    definitions, result = None, None
    try:
        definitions, check_errors = check(program, base)
        errors.extend(check_errors)
        result = schedule(definitions, errors, base) if definitions.bodies_ok else None
    except Exception as err:  # a compiler bug: reported, never fatal to the editor
        internal = f"{type(err).__name__}: {err}"
        if definitions is None:
            definitions = Definitions(file, text)
    return Analysis(text, file, base, Compiled(program, definitions, result, each_once(errors)), units, internal,
                    encoding)


@dataclass(frozen=True, slots=True)
class Ref:
    """A name, number or string of the program and what it refers to.

    kind: instruction (a reserved word), call (a label as an instruction),
    label, rate, global, param, frame (FIRST, LAST), constant (PI, T),
    variable (bound by nothing), function, object, position, string, number."""

    kind: str
    name: str
    span: Span
    definition: bool = False
    scope: str | None = None  # the routine of a parameter
    item: object = None  # the statement or item it belongs to
    extra: tuple = ()  # a position's (object, axis); a string's slot


@dataclass(frozen=True, slots=True)
class Location:
    file: str
    span: Span


@dataclass(frozen=True, slots=True)
class Completion:
    label: str
    kind: str  # keyword, routine, rate, global, param, constant, function, object, position, axis, file, mode
    detail: str = ""
    documentation: str = ""
    sort: str = "5"


@dataclass(slots=True)
class Symbol:
    name: str
    kind: str  # routine, statement, group, rate, global, object, axis
    span: Span
    selection: Span
    detail: str = ""
    children: list["Symbol"] = field(default_factory=list)


@dataclass(frozen=True, slots=True)
class Hint:
    line: int
    col: int
    label: str
    kind: str  # parameter, frames


@dataclass(frozen=True, slots=True)
class Fold:
    """Lines that fold away under the first: first to last, both included."""

    first: int
    last: int
    kind: str = "region"  # region, comment


@dataclass(frozen=True, slots=True)
class SemanticToken:
    line: int
    col: int
    end_col: int
    type: str
    modifiers: tuple[str, ...] = ()


class RenameError(ValueError):
    """A rename that cannot be done, with the reason in words."""


def _num(v) -> str:
    return f"{v:.6g}" if isinstance(v, (int, float)) else f'"{v}"'


def signature(word: str) -> str:
    """`ROTATE object, axis, degrees`, from the checker's table; optional
    operands (CAMERA's) in brackets."""
    word = word.upper()
    if word in GROUP_WORDS:
        return GROUP_WORDS[word].split(" — ")[0]
    sig = INSTRUCTIONS.get(word)
    if sig is None:
        return word
    if word == "TABLE":
        return "label: TABLE v1, v2, …"
    if word == "RATE":
        return "label: RATE formula in T"
    names = sig.names
    counts = sorted(len(s) for s in sig.shapes)
    if not counts or not names:
        return word
    out = ", ".join(names[:counts[0]])
    closing = ""
    for before, now in zip(counts, counts[1:]):
        out += " [, " + ", ".join(names[before:now])
        closing += "]"
    return f"{word} {out}{closing}"


def instruction_doc(word: str) -> str:
    word = word.upper()
    if word in GROUP_WORDS:
        return GROUP_WORDS[word].split(" — ", 1)[1]
    if word in NOT_IN_MOP:
        return f"not a MOP statement: {NOT_IN_MOP[word]}"
    sig = INSTRUCTIONS.get(word)
    if sig is None:
        return ""
    return sig.doc + (" (set-up only: no frame period, at the top level)" if sig.setup_only else "")


def rate_doc(name: str) -> str | None:
    """What a built-in rate is: its r(T) and how a change at that rate looks."""
    rate = BUILTIN.get(name)
    if rate is None:
        return None
    return f"r(T) = {rate.formula}: {rate.feel}" + (" (the default)" if rate is LINEAR else "")


def sparkline(rate, samples: int = 24) -> str:
    curve = rate.curve(samples)
    return "".join(SPARK[min(len(SPARK) - 1, max(0, int(round(float(v) * (len(SPARK) - 1)))))] for v in curve)


class Analysis:
    """One document's analysis. Built once per text; every question is
    answered from it (and what it works out lazily, once)."""

    def __init__(self, text: str, file: str, base: Path, compiled: Compiled, units: list[Unit],
                 internal_error: str | None = None, encoding: str = "utf-16"):
        self.text = text
        self.file = file
        self.base = base
        self.compiled = compiled
        self.units = units
        self.internal_error = internal_error
        self.lines = Lines(text, encoding)
        self._unit_starts = [u.start for u in units]

    @property
    def definitions(self) -> Definitions:
        return self.compiled.definitions

    @property
    def program(self) -> ast.Program:
        return self.compiled.program

    @property
    def scene(self) -> Scene:
        return self.definitions.scene

    # ------------------------------------------------------------ diagnostics

    def diagnostics(self) -> dict[str, list[MopError]]:
        """Every error and warning, by the file it points into: this
        program's own, and those of the bodies it loads."""
        out: dict[str, list[MopError]] = {self.file: []}
        for e in self.compiled.diagnostics:
            out.setdefault(e.span.file if e.span else self.file, []).append(e)
        return out

    def quick_fixes(self, error: MopError) -> list[Fix]:
        """The edits that take a "did you mean" suggestion of this program's:
        at the name itself, or — for a value a routine was given, reported
        where the routine uses it — at the string of each call that gave it,
        followed through the calls and globals that passed it on."""
        found = suggestion(error.message)
        if found is None or error.span is None or error.span.file != self.file:
            return []
        fix = direct_fix(error, self.lines)
        if fix is not None:
            return [fix]
        written, suggested = found
        r = self._refs_at.get((error.span.line, error.span.col))
        if r is None:
            return []
        called_at = _CALLED_AT.search(error.message)
        given = self._strings_given(r, written, int(called_at[1]) if called_at else None)
        return [Fix(f"Change '{written}' to '{suggested}' at line {g.span.line}", _string_inner(g.span), suggested)
                for g in given]

    def _strings_given(self, r: Ref, value: str, call_line: int | None) -> list[ast.String]:
        """The strings equal to `value` that reach the parameter or global
        `r`: a call's argument, the value of a global, or what the caller's
        own caller gave (only the call at `call_line`, when one is named)."""
        d = self.definitions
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
                for call in self._callers(x.scope):
                    if (only_line is None or call.span.line == only_line) and i < len(call.args):
                        given(call.args[i])

        def given(e) -> None:
            if isinstance(e, ast.String):
                if e.value == value and e not in out:
                    out.append(e)
            elif isinstance(e, ast.Var) and (x := self._refs_at.get((e.span.line, e.span.col))) is not None:
                follow(x)

        follow(r, call_line)
        return out

    # ------------------------------------------------------------ the symbol table

    @cached_property
    def refs(self) -> list[Ref]:
        d = self.definitions
        refs: list[Ref] = []
        add = refs.append

        def var(v: ast.Var, scopes: tuple[Routine, ...], in_rate: bool, st) -> None:
            for r in reversed(scopes):
                if v.name in r.params:
                    add(Ref("param", v.name, v.span, scope=r.name, item=st))
                    return
            if v.name in FRAME_NAMES:
                add(Ref("frame", v.name, v.span, item=st))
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
                    if isinstance(a, ast.String) and e.name in ("ANGLE", "TOGO") and i in (0, 2):
                        string(a, "object" if i == 0 else "position", st, _position_of(e.args) if i else ())
                    else:
                        expr(a, scopes, in_rate, st)
            elif isinstance(e, ast.Unary):
                expr(e.operand, scopes, in_rate, st)
            elif isinstance(e, ast.Binary):
                expr(e.left, scopes, in_rate, st)
                expr(e.right, scopes, in_rate, st)

        def item(it, scopes) -> None:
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
                if isinstance(a, ast.String) and ((word in OBJECT_FIRST and i == 0) or (word == "POSITION" and i == 2)):
                    string(a, "object" if i == 0 else "position", it, _position_of(it.args) if i else ())
                elif isinstance(a, ast.String) and word == "LOAD" and i == 0:
                    string(a, "file", it, (str(self.base / a.value),))
                elif isinstance(a, ast.String) and word not in RESERVED and (given := self._argument(it, i)):
                    string(a, given[0], it, given[1])
                else:
                    expr(a, scopes, word == "RATE", it)

        for top in self.program.items:
            item(top, ())
        return refs

    @cached_property
    def _slots(self) -> dict[tuple[str, int], tuple]:
        """What each routine parameter stands for where the routine passes it
        on, by (routine, parameter index): ("object",), or ("position",
        object, axis) with the object a name, ("param", k) — the call's
        argument k — or None. Followed through calls to a fixed point, so
        FAN's WHERE is a named position because FINGER's is."""
        routines = [r for r in self.definitions.labels.values() if r.is_routine and r.params]
        slots: dict[tuple[str, int], tuple] = {}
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
            return ("object", ()) if isinstance(a, ast.String) and self._object(a.value) is not None else None
        if slot[0] == "object":
            return "object", ()
        obj = slot[1]
        if isinstance(obj, tuple):
            k = obj[1]
            obj = call.args[k].value if k < len(call.args) and isinstance(call.args[k], ast.String) else None
        return "position", (obj, slot[2])

    @cached_property
    def _refs_by_line(self) -> dict[int, list[Ref]]:
        out: dict[int, list[Ref]] = {}
        for r in self.refs:
            out.setdefault(r.span.line, []).append(r)
        for v in out.values():
            v.sort(key=lambda r: r.span.col)
        return out

    @cached_property
    def _refs_at(self) -> dict[tuple[int, int], Ref]:
        return {(r.span.line, r.span.col): r for r in self.refs}

    def ref_at(self, line: int, col: int) -> Ref | None:
        """The name, number or string at a place (or just before it: the
        cursor at the end of a word is on that word)."""
        row = self._refs_by_line.get(line, ())
        for r in row:
            if r.span.col <= col < r.span.end_col:
                return r
        for r in row:
            if r.span.end_col == col:
                return r
        return None

    @cached_property
    def instances(self) -> dict[int, list[Instance]]:
        """The schedule's instances by the statement they are of (its id)."""
        out: dict[int, list[Instance]] = {}
        if self.compiled.schedule is not None:
            for inst in self.compiled.schedule.instances:
                out.setdefault(id(inst.statement), []).append(inst)
        return out

    def _callers(self, name: str) -> list[ast.Statement]:
        return [r.item for r in self.refs if r.kind == "call" and r.name == name]

    # ------------------------------------------------------------ hover

    def hover(self, line: int, col: int) -> str | None:
        """Markdown about what is at a place, or None."""
        r = self.ref_at(line, col)
        if r is None:
            return None
        d = self.definitions
        if r.kind == "instruction":
            return self._hover_instruction(r)
        if r.kind in ("label", "call"):
            if r.name in d.labels:
                return self._hover_routine(d.labels[r.name])
            if r.name in d.rate_items or r.name in d.rates:
                return self._hover_rate(r.name)
            return f"**{r.name}**: no statement has this label"
        if r.kind == "rate":
            return self._hover_rate(r.name)
        if r.kind == "object":
            return self._hover_object(r.name)
        if r.kind == "position":
            return self._hover_position(r)
        if r.kind == "file":
            return self._hover_file(r)
        if r.kind == "global":
            item = d.global_items.get(r.name)
            value = d.globals.get(r.name)
            shown = _num(value) if isinstance(value, (int, float, str)) else "no value (see the diagnostics)"
            where = f" (line {item.span.line})" if item else ""
            return f"**{r.name}** = {shown} — global{where}"
        if r.kind == "param":
            routine = d.labels.get(r.scope)
            k = routine.params.index(r.name) + 1 if routine and r.name in routine.params else 0
            how = "declared" if routine and routine.declared else "implicit, in order of first use"
            return f"**{r.name}** — parameter {k} of {r.scope} ({how}): bound by each call"
        if r.kind == "frame":
            which = "first" if r.name == "FIRST" else "last"
            return f"**{r.name}** — the {which} frame of the call's period (bound only by a call with a period)"
        if r.kind == "constant":
            if r.name == "T":
                return "**T** — time within the period, from 0 at its start to 1 at its end"
            return f"**{r.name}** = {CONSTANTS[r.name]:.10g}"
        if r.kind == "function":
            f = FUNCTIONS.get(r.name)
            return f"**{f.name}**({f.params}) — {f.doc}" if f else f"**{r.name}**(x) — unknown function"
        if r.kind == "variable":
            return f"**{r.name}** — bound by no global" + (f"; a parameter of {r.scope}?" if r.scope else "")
        return None

    def _hover_instruction(self, r: Ref) -> str:
        word = r.name
        parts = [f"**{signature(word)}**"]
        doc = instruction_doc(word)
        if doc:
            parts.append(doc)
        st = r.item
        if isinstance(st, ast.Statement) and word in INSTRUCTIONS and word not in ("TABLE", "RATE", "LOAD", "FRAMES"):
            parts.append(self._runs(st))
        return "\n\n".join(parts)

    def _runs(self, st: ast.Statement) -> str:
        found = self.instances.get(id(st), [])
        if not found:
            if self.compiled.schedule is None:
                return "_Not scheduled: the bodies did not load (see the diagnostics)._"
            return "_Never runs: it is part of a routine that no call reaches, or its period is empty._"
        shown = found[:12]
        lines = [f"- {_describe_instance(i)}" for i in shown]
        if len(found) > len(shown):
            lines.append(f"- … and {len(found) - len(shown)} more ({len(found)} instances)")
        return "\n".join(lines)

    def _hover_routine(self, routine: Routine) -> str:
        params = ", ".join(routine.params)
        head = f"**{routine.name}**({params})" if routine.params or routine.declared else f"**{routine.name}**"
        what = "group" if isinstance(routine.item, ast.Group) else "statement"
        if routine.is_routine:
            kind = (f"routine ({what}); parameters declared" if routine.declared else
                    f"routine ({what}); " + ("parameters in order of first use" if routine.params else "no parameters"))
        else:
            kind = f"known {what}: it runs in its own period"
        callers = self._callers(routine.name)
        if callers:
            lines = sorted({c.span.line for c in callers})
            called = "called at line" + ("s " if len(lines) > 1 else " ") + ", ".join(map(str, lines))
        else:
            called = "not called"
        return f"{head} — {kind}\n\n{called}"

    def _hover_rate(self, name: str) -> str:
        d = self.definitions
        rate = d.rates.get(name)
        if name in BUILTIN:
            head = f"**{name}** — built-in rate: {rate_doc(name)}"
        elif name in d.rate_items:
            st = d.rate_items[name]
            head = f"**{name}** — rate (line {st.span.line})\n\n```mop\n{format_statement(st, self.text)}\n```"
        else:
            return f"**{name}**: undefined rate"
        if rate is None:
            return head + "\n\n_Invalid: see the diagnostics._"
        return f"{head}\n\n`{sparkline(rate)}` r(T) from T = 0 to 1"

    def _hover_object(self, name: str) -> str:
        try:
            obj = self.scene.get(name)
        except MopError:
            return f"**{name}**: no object of that name in the loaded bodies"
        where = f"{Path(obj.file).name}" + (f", line {obj.span.line}" if obj.span else "")
        lines = [f"**{obj.name}** — object ({where})",
                 f"father: {obj.father.name if obj.father else 'none'}"
                 + (f" · brother: {obj.brother.name}" if obj.brother else "")]
        for a in obj.axes:
            positions = ", ".join(f"{k} = {v:g}°" for k, v in a.positions.items()) or "no named positions"
            lines.append(f"- axis {a.number}: {positions}")
        if not obj.axes:
            lines.append("- no axes")
        return "\n\n".join(lines[:2]) + "\n\n" + "\n".join(lines[2:])

    def _hover_file(self, r: Ref) -> str:
        path = Path(r.extra[0])
        if not path.is_file():
            return f"**{r.name}** — body file, not found (looked for {path})"
        try:
            names = [o.name for o in self.scene.objects if Path(o.file).resolve() == path.resolve()]
        except OSError:
            names = []
        objects = (f"{len(names)} object{'s' if len(names) != 1 else ''}: {', '.join(names)}" if names
                   else "no objects loaded from it (see the diagnostics)")
        return f"**{r.name}** — body file ({path.resolve()})\n\n{objects}"

    def _hover_position(self, r: Ref) -> str:
        obj_name, axis = r.extra or (None, None)
        try:
            obj = self.scene.get(obj_name) if obj_name else None
        except MopError:
            obj = None
        if obj is None:
            return f"**{r.name}** — a named position"
        for a in obj.axes:
            if (axis is None or a.number == axis) and r.name in a.positions:
                return f"**{r.name}** = {a.positions[r.name]:g}° — named position of {obj.name} axis {a.number}"
        return f"**{r.name}**: {obj.name} has no such named position" + (f" on axis {axis}" if axis else "")

    # ------------------------------------------------------------ definitions and references

    def definition(self, line: int, col: int) -> list[Location]:
        r = self.ref_at(line, col)
        if r is None:
            return []
        d = self.definitions
        if r.kind in ("label", "call", "rate"):
            if r.name in d.labels:
                return [Location(self.file, d.labels[r.name].item.label.name.span)]
            if r.name in d.rate_items:
                return [Location(self.file, d.rate_items[r.name].label.name.span)]
            return []
        if r.kind == "global" and r.name in d.global_items:
            return [Location(self.file, d.global_items[r.name].name.span)]
        if r.kind == "param":
            first = next((x for x in self.refs if x.kind == "param" and x.scope == r.scope and x.name == r.name), None)
            return [Location(self.file, first.span)] if first else []
        if r.kind == "object":
            obj = self._object(r.name)
            return [Location(obj.file, obj.span)] if obj is not None and obj.span else []
        if r.kind == "position":
            found = self._position_line(r)
            return [found] if found else []
        if r.kind == "file":
            path = Path(r.extra[0])
            return [Location(str(path), Span(str(path), 1, 1, 1, 1))] if path.is_file() else []
        return []

    def _object(self, name: str) -> SceneObject | None:
        try:
            return self.scene.get(name)
        except MopError:
            return None

    def _position_line(self, r: Ref) -> Location | None:
        """Where a named position is defined: its line in the body file."""
        obj_name, axis = r.extra or (None, None)
        obj = self._object(obj_name) if obj_name else None
        if obj is None:
            return None
        try:
            statements = parse_body(read_body_text(obj.file), obj.file)
        except MopError:
            return None
        inside, current_axis = False, None
        for st in statements:
            if isinstance(st, NameLine):
                inside, current_axis = st.name == obj.name, None
            elif inside and isinstance(st, AxisLine):
                current_axis = st.number
            elif inside and isinstance(st, PositionLine) and st.name == r.name:
                if axis is None or current_axis == axis:
                    return Location(obj.file, st.name_span)
        return None

    def _same(self, r: Ref):
        """The test for the other occurrences of what `r` names."""
        if r.kind in ("label", "call") or (r.kind == "rate" and r.name in self.definitions.rate_items):
            return lambda x: x.kind in ("label", "call", "rate") and x.name == r.name
        if r.kind == "rate":
            return lambda x: x.kind == "rate" and x.name == r.name
        if r.kind in ("param", "variable"):
            return lambda x: x.kind == r.kind and x.name == r.name and x.scope == r.scope
        if r.kind == "position":
            return lambda x: x.kind == "position" and x.name == r.name and x.extra[:1] == r.extra[:1]
        if r.kind in ("global", "object", "frame", "constant", "function"):
            return lambda x: x.kind == r.kind and x.name == r.name
        if r.kind == "instruction":
            return lambda x: x.kind == "instruction" and x.name == r.name
        return None

    def references(self, line: int, col: int, include_declaration: bool = True) -> list[Location]:
        r = self.ref_at(line, col)
        if r is None:
            return []
        same = self._same(r)
        if same is None:
            return []
        out = [Location(self.file, x.span) for x in self.refs
               if same(x) and (include_declaration or not x.definition)]
        if r.kind == "object" and include_declaration:
            obj = self._object(r.name)
            if obj is not None and obj.span:
                out.insert(0, Location(obj.file, obj.span))
        return out

    def prepare_rename(self, line: int, col: int) -> Ref | None:
        r = self.ref_at(line, col)
        if r is None:
            return None
        d = self.definitions
        if r.kind in ("label", "call", "rate") and (r.name in d.labels or r.name in d.rate_items):
            return r
        if r.kind == "global" and r.name in d.global_items:
            return r
        return None

    def rename(self, line: int, col: int, new_name: str) -> dict[str, list[tuple[Span, str]]]:
        """The edits that rename the label, rate or global at a place."""
        r = self.prepare_rename(line, col)
        if r is None:
            raise RenameError("only labels, rates and globals defined in this program can be renamed")
        if not NAME_RE.match(new_name):
            raise RenameError(f"'{new_name}' is not a name: a letter or _, then letters, digits or _")
        if new_name.upper() in RESERVED:
            raise RenameError(f"'{new_name}' is a reserved word")
        if new_name in BUILTIN or new_name in CONSTANTS or new_name in FRAME_NAMES or new_name == "T":
            raise RenameError(f"'{new_name}' is a name MOP gives a meaning to")
        if new_name != r.name and any(x.name == new_name for x in self.refs
                                      if x.kind not in ("string", "object", "position", "number", "instruction")):
            raise RenameError(f"'{new_name}' is already used in this program")
        same = self._same(r)
        return {self.file: [(x.span, new_name) for x in self.refs if same(x)]}

    # ------------------------------------------------------------ symbols

    def symbols(self) -> list[Symbol]:
        d = self.definitions

        def of(item) -> Symbol | None:
            if isinstance(item, ast.Assign):
                value = d.globals.get(item.name.text)
                detail = f"= {_num(value)}" if isinstance(value, (int, float, str)) else "global"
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

        return [s for s in (of(i) for i in self.program.items) if s is not None]

    # ------------------------------------------------------------ links and folding

    def document_links(self) -> list[tuple[Span, str]]:
        """The path of each LOAD (inside its quotes) and the body file it names."""
        return [(_string_inner(r.span), str(Path(r.extra[0]).resolve()))
                for r in self.refs if r.kind == "file" and Path(r.extra[0]).is_file()]

    def folding_ranges(self) -> list[Fold]:
        """Each BEGIN … END group, its END left in sight, and each run of
        comment lines."""
        folds = []
        for item in walk(self.program.items):
            if isinstance(item, ast.Group):
                last = (item.span.end_line or item.span.line) - 1
                if last > item.span.line:
                    folds.append(Fold(item.span.line, last))
        return sorted(folds + _comment_folds(self.lines.lines), key=lambda f: (f.first, f.last))

    # ------------------------------------------------------------ semantic tokens

    def semantic_tokens(self) -> list[SemanticToken]:
        d = self.definitions
        at = self._refs_at
        out: list[SemanticToken] = []
        for u in self.units:
            shift = u.start - 1
            for c in u.parsed.comments:
                out.append(SemanticToken(c.line + shift, c.col, c.end_col, "comment"))
            for t in u.parsed.tokens:
                line = t.line + shift
                kind = _TOKEN_KIND.get(t.type)
                if kind is not None:
                    out.append(SemanticToken(line, t.column, t.end_column, kind))
                    continue
                if t.type not in ("NAME", "INSTR", "LABEL", "RATE"):
                    continue
                r = at.get((line, t.column))
                typ, mods = _classify_token(t, r, d)
                if typ is not None:
                    out.append(SemanticToken(line, t.column, t.end_column, typ, mods))
        out.sort(key=lambda s: (s.line, s.col))
        return out

    def encoded_semantic_tokens(self) -> list[int]:
        """The tokens as the protocol sends them: five numbers each, relative
        to the one before, in UTF-16 units."""
        data: list[int] = []
        prev_line, prev_col = 0, 0
        for t in self.semantic_tokens():
            line0, c0 = self.lines.to_lsp(t.line, t.col)
            _, c1 = self.lines.to_lsp(t.line, t.end_col)
            mods = 0
            for m in t.modifiers:
                mods |= 1 << TOKEN_MODIFIERS.index(m)
            data += [line0 - prev_line, c0 - prev_col if line0 == prev_line else c0, c1 - c0,
                     TOKEN_TYPES.index(t.type), mods]
            prev_line, prev_col = line0, c0
        return data

    # ------------------------------------------------------------ inlay hints

    def inlay_hints(self, first_line: int = 1, last_line: int | None = None) -> list[Hint]:
        """Parameter names before the arguments of calls, and the frames that
        each member of a routine runs in, worked out from its instances."""
        last_line = last_line if last_line is not None else len(self.lines.lines)
        d = self.definitions
        hints: list[Hint] = []
        for item in walk(self.program.items):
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
                found = self.instances.get(id(st))
                if found:
                    end = st.span
                    hints.append(Hint(end.end_line or end.line, end.end_col or end.col, _frames_hint(found), "frames"))
        hints.sort(key=lambda h: (h.line, h.col))
        return hints

    # ------------------------------------------------------------ formatting

    def formatted(self) -> str | None:
        """The program in canonical layout; None when it has syntax errors."""
        try:
            return format_program(self.text, self.file)
        except MopErrors:
            return None

    # ------------------------------------------------------------ completion

    def _unit_at(self, line: int) -> Unit | None:
        i = bisect.bisect_right(self._unit_starts, line) - 1
        if i < 0:
            return None
        u = self.units[i]
        return u if u.start <= line <= u.end else None

    def _prefix(self, line: int, col: int) -> tuple[list[Token], bool]:
        """The tokens of the statement the cursor is in, up to the cursor, and
        whether the cursor is inside a comment."""
        u = self._unit_at(line)
        if u is None:
            return [], False
        rows = u.text.split("\n")[:line - u.start + 1]
        rows[-1] = rows[-1][:col - 1]
        tokens, comments = lex("\n".join(rows))
        in_comment = any(c.line == line - u.start + 1 for c in comments)
        current: list[Token] = []
        for t in tokens:
            if t.type == "_SEP":
                if t.value == ";":
                    current = []
                continue
            current.append(t)
        return current, in_comment

    def completion(self, line: int, col: int) -> list[Completion]:
        """What may be typed at a place: names inside strings (objects, named
        positions, body files, shading modes), axis numbers after an object,
        and otherwise the instructions and every name the program defines."""
        tokens, in_comment = self._prefix(line, col)
        if in_comment:
            return []
        end = (line, col)
        partial = None
        if tokens:
            last = tokens[-1]
            u = self._unit_at(line)
            at_end = u is not None and (last.end_line + u.start - 1, last.end_column) == end
            if at_end and last.type in ("NAME", "NUMBER", "BAD_STRING"):
                partial = last
                tokens = tokens[:-1]
        context, arg, args = _argument_context(tokens)
        if partial is not None and partial.type == "BAD_STRING":
            return self._string_completions(context, arg, args)
        if context in AXIS_SECOND + ("ANGLE", "TOGO") and arg == 1 and args and args[0][:1] and \
                args[0][0].type == "STRING" and len(args[0]) == 1:
            axes = self._axis_completions(args[0][0].value[1:-1])
            if axes:
                return axes
        return self._general_completions(tokens, partial, line)

    def _string_completions(self, context: str | None, arg: int, args: list[list[Token]]) -> list[Completion]:
        objects = self.scene.objects
        if context == "LOAD":
            found = sorted({p.relative_to(self.base).as_posix()
                            for pattern in ("*.body", "*/*.body")
                            for p in self.base.glob(pattern)})[:100]
            return [Completion(f, "file", "body file") for f in found]
        if context == "SHADING":
            return [Completion(m, "mode", "shading mode") for m in oc.SHADING_MODES]
        if context in ("POSITION", "TOGO") and arg == 2:
            name = _literal(args[0]) if args else None
            axis = _literal(args[1]) if len(args) > 1 else None
            obj = self._object(name) if isinstance(name, str) else None
            out = []
            for o in ([obj] if obj else objects):
                for a in o.axes:
                    if isinstance(axis, float) and a.number != axis and obj is not None:
                        continue
                    for k, v in a.positions.items():
                        out.append(Completion(k, "position", f"{o.name} axis {a.number}: {v:g}°"))
            unique = {}
            for c in out:
                unique.setdefault(c.label, c)
            return list(unique.values())
        return [Completion(o.name, "object", _object_detail(o)) for o in objects]

    def _axis_completions(self, name: str) -> list[Completion]:
        obj = self._object(name)
        if obj is None:
            return []
        out = []
        for a in obj.axes:
            positions = ", ".join(f"{k}={v:g}" for k, v in a.positions.items())
            out.append(Completion(str(a.number), "axis", f"axis {a.number} of {obj.name}", positions, sort="0"))
        return out

    def _general_completions(self, tokens: list[Token], partial: Token | None, line: int) -> list[Completion]:
        d = self.definitions
        slot = _slot(tokens, partial)
        first = {"instruction": ("keyword", "routine"), "rate": ("rate",)}.get(slot, ("param", "global", "constant",
                                                                                       "function"))
        out: list[Completion] = []
        if slot != "rate":
            for w in STATEMENT_WORDS:
                out.append(Completion(w, "keyword", signature(w), instruction_doc(w)))
            for name, r in d.labels.items():
                detail = "(" + ", ".join(r.params) + ")" if r.params else ""
                out.append(Completion(name, "routine", f"{name}{detail}" + (" — routine" if r.is_routine else "")))
        for name in d.rates:
            out.append(Completion(name, "rate", rate_doc(name) or "rate"))
        if slot == "rate":
            return [_sorted(c, first) for c in out]
        for name in d.global_items:
            value = d.globals.get(name)
            out.append(Completion(name, "global", f"= {_num(value)}" if isinstance(value, (int, float, str)) else "global"))
        for r in d.labels.values():
            if r.item.span.line <= line <= (r.item.span.end_line or r.item.span.line):
                for p in r.params:
                    out.append(Completion(p, "param", f"parameter of {r.name}"))
        for f in FUNCTIONS.values():
            out.append(Completion(f.name, "function", f.signature, f.doc))
        for name in (*CONSTANTS, *FRAME_NAMES):
            out.append(Completion(name, "constant", "the caller's frame" if name in FRAME_NAMES else "constant"))
        return [_sorted(c, first) for c in out]


def _string_inner(span: Span) -> Span:
    """The span of a string literal's text, without its quotes."""
    return Span(span.file, span.line, span.col + 1, span.end_line or span.line, (span.end_col or span.col + 2) - 1)


def _comment_folds(lines: list[str]) -> list[Fold]:
    folds, first = [], None
    for n, text in enumerate([*lines, ""], start=1):
        if text.lstrip().startswith("#"):
            first = n if first is None else first
            continue
        if first is not None and n - 1 > first:
            folds.append(Fold(first, n - 1, "comment"))
        first = None
    return folds


def _queries(e):
    """The ANGLE and TOGO calls inside an expression."""
    if isinstance(e, ast.Func):
        if e.name in ("ANGLE", "TOGO"):
            yield e
        for a in e.args:
            yield from _queries(a)
    elif isinstance(e, ast.Unary):
        yield from _queries(e.operand)
    elif isinstance(e, ast.Binary):
        yield from _queries(e.left)
        yield from _queries(e.right)


def _slots_of(st: ast.Statement, r: Routine, slots: dict) -> list[tuple[tuple[str, int], tuple]]:
    """The parameters of `r` that `st` passes where an object or a named
    position goes: straight to an instruction, to ANGLE or TOGO, or to a
    routine whose slot is known."""
    def param(e) -> int | None:
        return r.params.index(e.name) if isinstance(e, ast.Var) and e.name in r.params else None

    def obj(e):
        if isinstance(e, ast.String):
            return e.value
        k = param(e)
        return None if k is None else ("param", k)

    def axis(e) -> int | None:
        return int(e.value) if isinstance(e, ast.Number) and e.value == int(e.value) else None

    word, args = st.instruction.text.upper(), st.args
    out = []
    uses = [(word, args)] if word in OBJECT_FIRST else []
    uses += [(f.name, f.args) for a in args for f in _queries(a)]
    for name, a in uses:
        if a and param(a[0]) is not None:
            out.append(((r.name, param(a[0])), ("object",)))
        if name in ("POSITION", "TOGO") and len(a) > 2 and param(a[2]) is not None:
            out.append(((r.name, param(a[2])), ("position", obj(a[0]), axis(a[1]))))
    if word not in RESERVED:
        for j, a in enumerate(args):
            k, slot = param(a), slots.get((st.instruction.text, j))
            if k is None or slot is None:
                continue
            if slot[0] == "position" and isinstance(slot[1], tuple):
                m = slot[1][1]
                slot = ("position", obj(args[m]) if m < len(args) else None, slot[2])
            out.append(((r.name, k), slot))
    return out


def _sorted(c: Completion, first: tuple[str, ...]) -> Completion:
    return Completion(c.label, c.kind, c.detail, c.documentation, "0" if c.kind in first else "5")


def _position_of(args) -> tuple:
    """(object, axis) of a POSITION or TOGO, as far as literals tell."""
    obj = args[0].value if args and isinstance(args[0], ast.String) else None
    axis = int(args[1].value) if len(args) > 1 and isinstance(args[1], ast.Number) and \
        args[1].value == int(args[1].value) else None
    return (obj, axis)


def _object_detail(o: SceneObject) -> str:
    axes = len(o.axes)
    return f"object, {axes} ax{'es' if axes != 1 else 'is'}" + (f", father {o.father.name}" if o.father else "")


def _literal(tokens: list[Token]):
    if len(tokens) != 1:
        return None
    t = tokens[0]
    if t.type == "STRING":
        return t.value[1:-1]
    if t.type == "NUMBER":
        return float(t.value)
    return None


def _argument_context(tokens: list[Token]) -> tuple[str | None, int, list[list[Token]]]:
    """Which instruction or function the cursor gives an argument to, which
    argument (from 0), and the tokens of the arguments before it."""
    stack: list[int] = []
    for i, t in enumerate(tokens):
        if t.type == "LPAR":
            stack.append(i)
        elif t.type == "RPAR" and stack:
            stack.pop()
    if stack:
        i = stack[-1]
        if i > 0 and tokens[i - 1].type == "NAME":
            return tokens[i - 1].value.upper(), *_split_args(tokens[i + 1:])
        return None, 0, []
    classified = classify(list(tokens)) if tokens else None
    if not classified:
        return None, 0, []
    for i, t in enumerate(classified):
        if t.type == "INSTR":
            return t.value.upper(), *_split_args(tokens[i + 1:])
    return None, 0, []


def _split_args(tokens: list[Token]) -> tuple[int, list[list[Token]]]:
    args: list[list[Token]] = [[]]
    depth = 0
    for t in tokens:
        if t.type == "LPAR":
            depth += 1
        elif t.type == "RPAR":
            depth -= 1
        if t.type == "COMMA" and depth == 0:
            args.append([])
        else:
            args[-1].append(t)
    return len(args) - 1, args[:-1]


def _slot(tokens: list[Token], partial: Token | None) -> str:
    """What the word at the cursor would be: the instruction, the rate of the
    period, or part of an expression."""
    if any(t.type == "EQUAL" for t in tokens[:2]):
        return "expression"
    word = partial if partial is not None and partial.type == "NAME" else Token("NAME", "_")
    if not tokens:
        return "instruction"
    probe = classify([*tokens, word])
    if probe is None:
        commas = sum(1 for t in tokens if t.type == "COMMA")
        return "rate" if commas == 2 and tokens[-1].type == "COMMA" else "expression"
    kind = probe[-1].type
    return {"INSTR": "instruction", "RATE": "rate"}.get(kind, "expression")


def _describe_instance(inst: Instance) -> str:
    if inst.start is None:
        when = "set-up, before frame 1"
    elif inst.frames == 1:
        when = f"frame {inst.start}"
    else:
        when = f"frames {inst.start}–{inst.end} ({inst.frames} frames)"
    if inst.start is not None and inst.rate.name != "LINEAR":
        when += f" at rate {inst.rate.name}"
    text = f"{when}, {_change(inst)}"
    if inst.calls:
        call = inst.calls[-1]
        text += f" — via {call.instruction.text} at line {call.span.line}"
    return text


def _change(inst: Instance) -> str:
    st = inst.statement
    word = st.instruction.text.upper()
    total = inst.total
    if total is None:
        return f"{word}: did not run (see the diagnostics)"
    if total.kind == "ROTATE":
        (obj, k), value = total.target, total.value
        if word == "POSITION":
            target = st.args[2].value if len(st.args) > 2 and isinstance(st.args[2], ast.String) else "its position"
            return f"POSITION {obj} axis {k} to {target}: by {value:.6g}°"
        return f"ROTATE {obj} axis {k} by {value:.6g}°"
    if total.kind == "MOVE":
        v = [float(x) for x in total.value]
        return f"MOVE {total.target} by ({', '.join(f'{x:.6g}' for x in v)})"
    args = list(total.value)
    if word == "SHADING" and args:
        args = [oc.SHADING_MODES[int(args[0])]]
    shown = ", ".join(a if isinstance(a, str) else f"{a:.6g}" for a in args)
    return f"{word} {shown}"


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


_TOKEN_KIND = {"NUMBER": "number", "STRING": "string", "BAD_STRING": "string"}


def _classify_token(t: Token, r: Ref | None, d: Definitions) -> tuple[str | None, tuple[str, ...]]:
    if r is not None:
        decl = ("declaration",) if r.definition else ()
        if r.kind == "instruction":
            return "keyword", ()
        if r.kind in ("label", "call"):
            return ("enumMember" if r.name in d.rate_items else "function"), decl
        if r.kind == "rate":
            return "enumMember", decl + (("defaultLibrary",) if r.name in BUILTIN else ())
        if r.kind == "global":
            return "variable", decl + ("readonly",)
        if r.kind == "param":
            return "parameter", decl
        if r.kind == "frame":
            return "parameter", ("readonly", "defaultLibrary")
        if r.kind == "constant":
            return "variable", ("readonly", "defaultLibrary")
        if r.kind == "function":
            return "function", ("defaultLibrary",)
        if r.kind == "variable":
            return "variable", ()
    # In a statement that did not parse: by the compiler's classification alone.
    if t.type == "INSTR" or t.value.upper() in ("BEGIN", "END"):
        return ("keyword" if t.value.upper() in RESERVED else "function"), ()
    if t.type == "LABEL":
        return "function", ("declaration",)
    if t.type == "RATE":
        return "enumMember", ()
    return "variable", ()


# ================================================================ body files

@dataclass
class BodyAnalysis:
    text: str
    file: str
    errors: list[MopError]
    statements: list
    encoding: str = "utf-16"

    @cached_property
    def lines(self) -> Lines:
        return Lines(self.text, self.encoding)

    def folding_ranges(self) -> list[Fold]:
        return sorted(_body_folds(self.statements) + _comment_folds(self.lines.lines),
                      key=lambda f: (f.first, f.last))

    def symbols(self) -> list[Symbol]:
        """The objects of the body, each with its axes."""
        out: list[Symbol] = []
        current: Symbol | None = None
        for st in self.statements:
            if isinstance(st, NameLine):
                current = Symbol(st.name, "object", st.span, st.name_span, "object")
                out.append(current)
            elif current is not None:
                if isinstance(st, AxisLine):
                    current.children.append(Symbol(f"AXIS {st.number}", "axis", st.span, st.number_span, "axis"))
                current.span = Span(current.span.file, current.span.line, current.span.col,
                                    st.span.end_line or st.span.line, st.span.end_col or st.span.col)
        return out


def _body_folds(statements: list) -> list[Fold]:
    """Each object from its NAME line, its END left in sight, and each POINTS
    and POLYGONS block."""
    folds: list[Fold] = []
    start = None
    for st in statements:
        if isinstance(st, NameLine):
            start = st.span.line
        elif isinstance(st, EndLine) and start is not None:
            if st.span.line - 1 > start:
                folds.append(Fold(start, st.span.line - 1))
            start = None
        if isinstance(st, (Points, Polygons)) and st.lines:
            last = st.lines[-1].span.end_line or st.lines[-1].span.line
            if last > st.span.line:
                folds.append(Fold(st.span.line, last))
    return folds


def analyse_body(text: str, file: str, encoding: str = "utf-16") -> BodyAnalysis:
    """A body file as an editor has it: its problems, found by loading it into
    a scene of its own, and its statements."""
    errors: list[MopError] = []
    statements: list = []
    try:
        statements = parse_body(text, file)
        Scene().load_body(file, text=text)
    except MopErrors as err:
        errors = list(err.errors)
    except MopError as err:
        errors = [err]
    return BodyAnalysis(text, file, errors, statements, encoding)
