"""The typed syntax tree of a MOP program. Every node keeps its source span so
that the checker, the scheduler and the language server can point at it.

The tree says what was written, nothing more: what a name refers to, whether a
statement is known or a routine, and what it does are decided in `check.py` and
`schedule.py`."""

from __future__ import annotations

from dataclasses import dataclass, field

from .runtime.errors import Span


# ---------------------------------------------------------------- expressions

@dataclass(frozen=True, slots=True)
class Number:
    value: float
    span: Span


@dataclass(frozen=True, slots=True)
class String:
    value: str
    span: Span


@dataclass(frozen=True, slots=True)
class Var:
    name: str
    span: Span


@dataclass(frozen=True, slots=True)
class Func:
    """A built-in function (SIN, MAX, ANGLE, TOGO…) applied to arguments."""

    name: str
    args: tuple[Expr, ...]
    span: Span
    name_span: Span


@dataclass(frozen=True, slots=True)
class Unary:
    op: str  # "-" or "+"
    operand: Expr
    span: Span


@dataclass(frozen=True, slots=True)
class Binary:
    op: str  # + - * / ^
    left: Expr
    right: Expr
    span: Span


Expr = Number | String | Var | Func | Unary | Binary


# ----------------------------------------------------------------- statements

@dataclass(frozen=True, slots=True)
class Name:
    """A word of the program with its place: a label, an instruction, a rate."""

    text: str
    span: Span


@dataclass(frozen=True, slots=True)
class Label:
    name: Name
    params: tuple[Name, ...] | None  # None: no declared parameters
    span: Span


@dataclass(frozen=True, slots=True)
class Period:
    """`start, end [, rate]`: inclusive frame numbers and the rate of change."""

    start: Expr
    end: Expr
    rate: Name | None
    span: Span


@dataclass(frozen=True, slots=True)
class Statement:
    label: Label | None
    period: Period | None
    instruction: Name
    args: tuple[Expr, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Assign:
    """`NAME = expr`: a global variable."""

    name: Name
    value: Expr
    span: Span


@dataclass(frozen=True, slots=True)
class Group:
    """`[label:] [period] BEGIN … END`: members keep their own periods."""

    label: Label | None
    period: Period | None
    members: tuple[Item, ...]
    span: Span  # from the BEGIN statement to its END


Item = Statement | Assign | Group


@dataclass(frozen=True, slots=True)
class Program:
    file: str
    items: tuple[Item, ...]
    text: str = field(repr=False, default="")


def without_places(node):
    """A node as nested tuples without its spans: two spellings of one
    statement (classic and in words) give the same."""
    if isinstance(node, tuple):
        return tuple(without_places(n) for n in node)
    if isinstance(node, (Number, String, Var, Func, Unary, Binary, Name, Label, Period, Statement, Assign, Group)):
        return (type(node).__name__,) + tuple(without_places(getattr(node, f)) for f in node.__slots__
                                              if f not in ("span", "name_span"))
    return node
