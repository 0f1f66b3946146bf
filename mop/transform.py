"""Lark parse tree → MOP syntax tree (`mop.ast`), and nothing else: one method a
grammar rule, each node given the span of what it was built from."""

from __future__ import annotations

from lark import Token, Transformer, v_args

from . import ast
from .runtime.errors import Span


@v_args(meta=True)
class ToAst(Transformer):
    def __init__(self, file: str):
        super().__init__()
        self.file = file

    def _span(self, meta) -> Span:
        return Span(self.file, meta.line, meta.column, meta.end_line, meta.end_column)

    def _tok(self, tok: Token) -> Span:
        assert tok.line is not None and tok.column is not None  # the lexer places every token
        return Span(self.file, tok.line, tok.column, tok.end_line, tok.end_column)

    def _name(self, tok: Token) -> ast.Name:
        return ast.Name(str(tok), self._tok(tok))

    # statements

    def start(self, meta, items):
        return items

    def statement(self, meta, children):
        label, period, instr, arguments = children
        return ast.Statement(label, period, self._name(instr), tuple(arguments or ()), self._span(meta))

    def assign(self, meta, children):
        name, value = children
        return ast.Assign(ast.Name(name.name, name.span), value, self._span(meta))

    def label(self, meta, children):
        name, params = children
        return ast.Label(self._name(name), params, self._span(meta))

    def params(self, meta, names):
        return tuple(ast.Name(n.name, n.span) for n in names)

    def period(self, meta, children):
        start, end, rate = children
        return ast.Period(start, end, self._name(rate) if rate is not None else None, self._span(meta))

    def arguments(self, meta, exprs):
        return tuple(exprs)

    # expressions

    # Tokens: every NAME becomes a Var here; the rules that use a NAME as a
    # name (assign, params, func) take it back.

    @v_args(inline=True)
    def NUMBER(self, tok):
        return ast.Number(float(tok), self._tok(tok))

    @v_args(inline=True)
    def STRING(self, tok):
        return ast.String(str(tok)[1:-1], self._tok(tok))

    @v_args(inline=True)
    def NAME(self, tok):
        return ast.Var(str(tok), self._tok(tok))

    def func(self, meta, children):
        name, *args = children
        args = tuple(a for a in args if a is not None)
        return ast.Func(name.name.upper(), args, self._span(meta), name.span)

    def _binary(self, op, meta, children):
        return ast.Binary(op, children[0], children[1], self._span(meta))

    def add(self, meta, children):
        return self._binary("+", meta, children)

    def sub(self, meta, children):
        return self._binary("-", meta, children)

    def mul(self, meta, children):
        return self._binary("*", meta, children)

    def div(self, meta, children):
        return self._binary("/", meta, children)

    def pow(self, meta, children):
        return self._binary("^", meta, children)

    def neg(self, meta, children):
        return ast.Unary("-", children[0], self._span(meta))

    def pos(self, meta, children):
        return ast.Unary("+", children[0], self._span(meta))
