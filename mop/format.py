"""The canonical layout of a MOP program, made from its syntax tree and its
comments: `mopc fmt` and the language server's formatting both use it.

One statement a line, written `label: start, end, rate INSTRUCTION a, b, c`;
the members of a group indented two spaces under its BEGIN; reserved words in
capitals; expressions with single spaces around `+ - * /`, none around `^`,
and only the parentheses the tree needs. Numbers and strings are kept exactly
as written, so a formatted program compiles to the same film. Comments stay
where they were: on their own line before the statement that follows them, or
at the end of the line of the statement they followed. One blank line is kept
where the source had any.

Statements are written as they were, classic or in words (mop/natural.py),
unless a style is asked for: `classic` writes every statement with commas
and quoted names, `natural` every one in words, names bare where the loaded
bodies make them mean the same (mop/bare.py). A statement whose words would
read back as anything else than it is (a name that is also a variable, a
sign right after a bare object) is written classic, so a conversion never
changes what a program does.

A program with syntax errors is never formatted: what did not parse is not in
the tree, so formatting it would lose it."""

from __future__ import annotations

import re
from bisect import bisect_left
from dataclasses import dataclass
from pathlib import Path

from lark import Token

from . import ast, bare, natural
from .check import RESERVED, expressions_of, scene_of, walk
from .expr import variables
from .parse import Comment, nest_groups, parse_statements
from .runtime.errors import MopErrors, in_order
from .runtime.scene import Scene
from .runtime.source import folder_of

INDENT = "  "
STYLES = ("classic", "natural")
_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


# ------------------------------------------------------------ expressions

_SUM, _PRODUCT, _UNARY, _POWER, _ATOM = 1, 2, 3, 4, 5
_BINARY_PREC = {"+": _SUM, "-": _SUM, "*": _PRODUCT, "/": _PRODUCT}


class _Printer:
    def __init__(self, text: str, names: _Names | None = None):
        self.text = text
        self.names = names
        self.words = False  # writing the statement at hand in words
        starts = [0]
        for i, ch in enumerate(text):
            if ch == "\n":
                starts.append(i + 1)
        self.starts = starts

    def source(self, span) -> str:
        """The text a one-line span covers, exactly as written."""
        at = self.starts[span.line - 1]
        return self.text[at + span.col - 1: at + span.end_col - 1]

    def expr(self, e: ast.Expr, need: int = _SUM) -> str:
        prec, out = self._expr(e)
        return f"({out})" if prec < need else out

    def _expr(self, e: ast.Expr) -> tuple[int, str]:
        if isinstance(e, ast.Number):
            return _ATOM, self.source(e.span)
        if isinstance(e, ast.String):
            return _ATOM, self.string(e)
        if isinstance(e, ast.Var):
            return _ATOM, e.name
        if isinstance(e, ast.Func):
            slots = {("TOGO", 2): "position", ("WEIGHT", 1): "shape"}
            args = [self.string(a, slots[e.name, i]) if (e.name, i) in slots and isinstance(a, ast.String)
                    else self.expr(a) for i, a in enumerate(e.args)]
            return _ATOM, f"{e.name}({', '.join(args)})"
        if isinstance(e, ast.Unary):
            return _UNARY, e.op + self.expr(e.operand, _UNARY)
        if e.op == "^":
            # power: atom "^" unary, right-associative
            return _POWER, f"{self.expr(e.left, _ATOM)}^{self.expr(e.right, _UNARY)}"
        prec = _BINARY_PREC[e.op]
        # left-associative: the right operand binds tighter than the operator
        return prec, f"{self.expr(e.left, prec)} {e.op} {self.expr(e.right, prec + 1)}"

    def string(self, e: ast.String, slot: str = "") -> str:
        """A string, written bare in words where reading it back gives it again."""
        if self.words and self.names is not None and self.names.bare(e.value, slot):
            return e.value
        return f'"{e.value}"'

    # -- statements

    def label(self, label: ast.Label | None) -> str:
        if label is None:
            return ""
        params = None if label.params is None else tuple(p.text for p in label.params)
        if self.words:
            return natural.label_words(label.name.text, params) + " "
        return f"{label.name.text}{'' if params is None else '(' + ', '.join(params) + ')'}: "

    def period(self, period: ast.Period | None) -> str:
        if period is None:
            return ""
        start, end = self.expr(period.start), self.expr(period.end)
        rate = period.rate.text if period.rate is not None else None
        if self.words:
            return natural.period_words(start, end, rate) + " "
        return ", ".join([start, end] + ([rate] if rate is not None else [])) + " "

    def operands(self, st: ast.Statement, word: str) -> str:
        """The instruction and its operands."""
        if not self.words:
            listed = ", ".join(self.expr(a) for a in st.args)
            return word + (f" {listed}" if listed else "")
        slots = [_slot(word, i, len(st.args)) for i in range(len(st.args))]
        args = [self.string(a, slot) if isinstance(a, ast.String) else self.expr(a)
                for a, slot in zip(st.args, slots)]
        if word not in RESERVED:
            return f"{word} {natural.call_words(args, [isinstance(a, ast.String) for a in st.args])}".rstrip()
        words = natural.operand_words(word, args, [isinstance(a, ast.String) for a in st.args])
        if words is None:
            return word + (f" {', '.join(args)}" if args else "")
        return f"{words[0]} {words[1]}"

    def statement(self, st: ast.Statement) -> str:
        word = st.instruction.text
        word = word.upper() if word.upper() in RESERVED else word
        return f"{self.label(st.label)}{self.period(st.period)}{self.operands(st, word)}"

    def assign(self, a: ast.Assign) -> str:
        return f"{a.name.text} = {self.expr(a.value)}"

    def group_head(self, g: ast.Group) -> str:
        return f"{self.label(g.label)}{self.period(g.period)}BEGIN"


def _slot(word: str, i: int, n: int) -> str:
    """What an operand names, where a bare name could be read as more than an object."""
    if word == "POSITION" and i == n - 1 and i >= 1:
        return "position"
    if word == "SHAPE" and i == 1:
        return "shape"
    return bare.SLOT_OF.get(word, "")


class _Names:
    """What a bare word would be read back as: the loaded bodies' names, less
    every name the program uses as a variable."""

    def __init__(self, scene: Scene, program_names: set[str]):
        self.objects = {o.name for o in scene.objects}
        self.positions = {p for o in scene.objects for a in o.axes for p in a.positions}
        self.shapes = {sh for o in scene.objects for sh in o.shapes}
        self.taken = program_names | bare.BOUND_BY_MOP | RESERVED | natural.WORDS

    def bare(self, value: str, slot: str) -> bool:
        if not _WORD.match(value) or value in self.taken or value.upper() in self.taken:
            return False
        return value in self.objects or (slot == "position" and value in self.positions and
                                         value not in self.objects) or \
            (slot == "shape" and value in self.shapes and value not in self.objects) or \
            value in bare.CHOICES.get(slot, ())


def _variables(items) -> set[str]:
    """Every name a program uses as a variable, binds or declares."""
    out: set[str] = set()
    for it in walk(items):
        if isinstance(it, ast.Assign):
            out.add(it.name.text)
            out.update(v.name for v in variables(it.value))
        elif it.label is not None:
            out.update(p.text for p in it.label.params or ())
    for it in items:
        for e in expressions_of(it):
            out.update(v.name for v in variables(e))
    return out


# ----------------------------------------------------------------- layout

@dataclass(slots=True)
class _Row:
    text: str
    depth: int
    first: int  # the source lines it came from
    last: int
    closes: bool = False  # an END: comments just before it belong to the members
    trailing: str | None = None


def _rows(items, printer: _Lines, begins: list[Token], depth: int, out: list[_Row]) -> None:
    for item in items:
        if isinstance(item, ast.Assign):
            out.append(_Row(printer.assign(item), depth, item.span.line, item.span.end_line or item.span.line))
        elif isinstance(item, ast.Statement):
            out.append(_Row(printer.line(item), depth, item.span.line, item.span.end_line or item.span.line))
        else:
            start = (item.span.line, item.span.col)
            begin = next(t for t in begins if (t.line, t.column) >= start)
            assert begin.line is not None  # the lexer places every token
            out.append(_Row(printer.line(item), depth, item.span.line, begin.line))
            _rows(item.members, printer, begins, depth + 1, out)
            end = item.span.end_line or item.span.line
            out.append(_Row("END", depth, end, end, closes=True))


class _Lines(_Printer):
    """The printer of a whole program: each statement in its style, and one
    in words only where its words read back as the same statement."""

    def __init__(self, text: str, file: str, style: str | None, in_words: frozenset, names: _Names | None):
        super().__init__(text, names)
        self.file = file
        self.style = style
        self.in_words = in_words
        self.scene: Scene | None = None

    def line(self, item) -> str:
        self.words = self.style == "natural" or (self.style is None and
                                                 (item.span.line, item.span.col) in self.in_words)
        try:
            written = self.statement(item) if isinstance(item, ast.Statement) else self.group_head(item)
            if self.words and not self._reads_back(item, written):
                self.words = False
                written = self.statement(item) if isinstance(item, ast.Statement) else self.group_head(item)
        finally:
            self.words = False
        return written

    def _reads_back(self, item, written: str) -> bool:
        found = parse_statements(written, self.file)
        if found.errors or len(found.items) != 1:
            return False
        got: ast.Statement | ast.Assign | ast.Group = found.items[0]
        if self.scene is not None:
            got = bare.resolve(ast.Program(self.file, (got,), written), self.scene, {}, [], False, False).items[0]
        if isinstance(item, ast.Group):
            assert isinstance(got, ast.Statement)  # a group's head line reads back as a statement
            return ast.without_places((item.label, item.period)) == ast.without_places((got.label, got.period)) and \
                getattr(got, "instruction", None) is not None and got.instruction.text.upper() == "BEGIN"
        return ast.without_places(item) == ast.without_places(got)


def format_program(text: str, file: str = "<program>", style: str | None = None,
                   base: Path | None = None) -> str:
    """The program in canonical layout, each statement in its own style or
    all in `style` ("classic" or "natural"). Names are judged against the
    bodies the program loads (from `base`, by default the file's folder).
    Raises `MopErrors` with the syntax errors if it has any: then it is left
    to be fixed by hand."""
    found = parse_statements(text, file)
    errors = list(found.errors)
    items = nest_groups(found.items, file, text, errors)
    if errors:
        raise MopErrors(in_order(errors))
    comments: tuple[Comment, ...] = found.comments
    begins = [t for t in found.tokens if t.type == "INSTR" and t.value.upper() == "BEGIN"]
    program = ast.Program(file, tuple(items), text)
    scene = None
    if style is not None or found.in_words:
        scene = scene_of(program, base if base is not None else folder_of(file))
    names = None
    if scene is not None:
        globals_ = {it.name.text: it for it in items if isinstance(it, ast.Assign)}
        items = list(bare.resolve(program, scene, globals_, [], False, False).items)
        names = _Names(scene, _variables(items))
    printer = _Lines(text, file, style, found.in_words, names)
    printer.scene = scene
    rows: list[_Row] = []
    _rows(items, printer, begins, 0, rows)

    # A comment after code on its line trails the last row that ends there;
    # any other comment goes on its own line before the first row it precedes.
    lines = text.split("\n")
    ends_at = {row.last: i for i, row in enumerate(rows)}
    last_lines = [row.last for row in rows]
    before: dict[int, list[Comment]] = {}
    after: list[Comment] = []
    for c in comments:
        code_before = lines[c.line - 1][:c.col - 1].strip() != ""
        if code_before and c.line in ends_at:
            rows[ends_at[c.line]].trailing = c.text
            continue
        i = bisect_left(last_lines, c.line)  # rows are in source order
        (after if i == len(rows) else before.setdefault(i, [])).append(c)

    out: list[str] = []
    previous = None  # the last source line written out

    def put(line: str, first: int, last: int) -> None:
        nonlocal previous
        if previous is not None and first > previous + 1 and out and out[-1] != "":
            out.append("")
        out.append(line)
        previous = last

    for i, row in enumerate(rows):
        depth = row.depth + 1 if row.closes else row.depth
        for c in before.get(i, ()):
            put(INDENT * depth + c.text, c.line, c.line)
        text_line = INDENT * row.depth + row.text
        if row.trailing is not None:
            text_line += "  " + row.trailing
        put(text_line, row.first, max(row.last, previous or 0))
    for c in after:
        put(c.text, c.line, c.line)
    return "\n".join(out) + "\n" if out else ""


def format_statement(statement: ast.Statement, text: str) -> str:
    """One statement of `text` in canonical layout (a hover shows a rate's so)."""
    return _Printer(text).statement(statement)


def is_formatted(text: str, file: str = "<program>") -> bool:
    return format_program(text, file) == text
