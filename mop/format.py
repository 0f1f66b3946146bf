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

A program with syntax errors is never formatted: what did not parse is not in
the tree, so formatting it would lose it."""

from __future__ import annotations

from bisect import bisect_left
from dataclasses import dataclass

from lark import Token

from . import ast
from .check import RESERVED
from .parse import Comment, nest_groups, parse_statements
from .runtime.errors import MopErrors, in_order

INDENT = "  "


# ------------------------------------------------------------ expressions

_SUM, _PRODUCT, _UNARY, _POWER, _ATOM = 1, 2, 3, 4, 5
_BINARY_PREC = {"+": _SUM, "-": _SUM, "*": _PRODUCT, "/": _PRODUCT}


class _Printer:
    def __init__(self, text: str):
        self.text = text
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
            return _ATOM, f'"{e.value}"'
        if isinstance(e, ast.Var):
            return _ATOM, e.name
        if isinstance(e, ast.Func):
            return _ATOM, f"{e.name}({', '.join(self.expr(a) for a in e.args)})"
        if isinstance(e, ast.Unary):
            return _UNARY, e.op + self.expr(e.operand, _UNARY)
        if e.op == "^":
            # power: atom "^" unary, right-associative
            return _POWER, f"{self.expr(e.left, _ATOM)}^{self.expr(e.right, _UNARY)}"
        prec = _BINARY_PREC[e.op]
        # left-associative: the right operand binds tighter than the operator
        return prec, f"{self.expr(e.left, prec)} {e.op} {self.expr(e.right, prec + 1)}"

    # -- statements

    def label(self, label: ast.Label | None) -> str:
        if label is None:
            return ""
        params = "" if label.params is None else "(" + ", ".join(p.text for p in label.params) + ")"
        return f"{label.name.text}{params}: "

    def period(self, period: ast.Period | None) -> str:
        if period is None:
            return ""
        parts = [self.expr(period.start), self.expr(period.end)]
        if period.rate is not None:
            parts.append(period.rate.text)
        return ", ".join(parts) + " "

    def statement(self, st: ast.Statement) -> str:
        word = st.instruction.text
        word = word.upper() if word.upper() in RESERVED else word
        args = ", ".join(self.expr(a) for a in st.args)
        return f"{self.label(st.label)}{self.period(st.period)}{word}" + (f" {args}" if args else "")

    def assign(self, a: ast.Assign) -> str:
        return f"{a.name.text} = {self.expr(a.value)}"


# ----------------------------------------------------------------- layout

@dataclass(slots=True)
class _Row:
    text: str
    depth: int
    first: int  # the source lines it came from
    last: int
    closes: bool = False  # an END: comments just before it belong to the members
    trailing: str | None = None


def _rows(items, printer: _Printer, begins: list[Token], depth: int, out: list[_Row]) -> None:
    for item in items:
        if isinstance(item, ast.Assign):
            out.append(_Row(printer.assign(item), depth, item.span.line, item.span.end_line or item.span.line))
        elif isinstance(item, ast.Statement):
            out.append(_Row(printer.statement(item), depth, item.span.line, item.span.end_line or item.span.line))
        else:
            start = (item.span.line, item.span.col)
            begin = next(t for t in begins if (t.line, t.column) >= start)
            head = f"{printer.label(item.label)}{printer.period(item.period)}BEGIN"
            out.append(_Row(head, depth, item.span.line, begin.line))
            _rows(item.members, printer, begins, depth + 1, out)
            end = item.span.end_line or item.span.line
            out.append(_Row("END", depth, end, end, closes=True))


def format_program(text: str, file: str = "<program>") -> str:
    """The program in canonical layout. Raises `MopErrors` with the syntax
    errors if it has any: then it is left to be fixed by hand."""
    found = parse_statements(text, file)
    errors = list(found.errors)
    items = nest_groups(found.items, file, text, errors)
    if errors:
        raise MopErrors(in_order(errors))
    comments: tuple[Comment, ...] = found.comments
    begins = [t for t in found.tokens if t.type == "INSTR" and t.value.upper() == "BEGIN"]
    printer = _Printer(text)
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
