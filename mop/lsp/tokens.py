"""Semantic tokens: each word of a program coloured by what it is — a
reserved word, a routine or a rate, a global or a parameter, a built-in —
as the symbol table knows it, and for statements that did not parse, by the
parser's own classification of the word (INSTR, LABEL, RATE)."""

from __future__ import annotations

import functools
from dataclasses import dataclass

from lark import Token

from ..check import RESERVED, Definitions
from ..parse import Statements
from ..rates import BUILTIN
from .document import Document
from .positions import Lines
from .symbols import Memo, Ref

# The legend (standard LSP token types and modifiers).
TOKEN_TYPES = ("keyword", "function", "enumMember", "variable", "parameter", "number", "string", "comment")
TOKEN_MODIFIERS = ("declaration", "readonly", "defaultLibrary")


@dataclass(frozen=True, slots=True)
class SemanticToken:
    line: int
    col: int
    end_col: int
    type: str
    modifiers: tuple[str, ...] = ()


def semantic_tokens(doc: Document) -> list[SemanticToken]:
    """Every token of the program with what it is, the statements that did not
    parse included (by the parser's classification alone), and the comments."""
    return [SemanticToken(*t) for t in _tokens(doc)]


def _tokens(doc: Document) -> list[tuple]:
    """The tokens as (line, col, end_col, type, modifiers) in order: plain
    tuples, since a large program has a hundred thousand of them."""
    d = doc.definitions
    at = doc.table.refs_at
    out: list[tuple] = []
    for u in doc.units:
        out += _unit_tokens(u.parsed, u.start - 1, at, d)
    return out


def _unit_tokens(parsed: Statements, shift: int, at: dict[tuple[int, int], Ref], d: Definitions) -> list[tuple]:
    """The tokens of one unit, in order, its lines moved down by `shift`;
    `at` has the refs by the place they start at."""
    out: list[tuple] = []
    add = out.append
    for c in parsed.comments:
        add((c.line + shift, c.col, c.end_col, "comment", ()))
    for t in parsed.tokens:
        # Read here, not through parse.token_place: this loop meets every token of the program.
        line, col = t.line, t.column
        assert line is not None and col is not None, "the lexer places every token"
        line += shift
        kind = _TOKEN_KIND.get(t.type)
        if kind is not None:
            add((line, col, t.end_column, kind, ()))
            continue
        if t.type not in _NAMED:
            continue
        typ, mods = _classify_token(t, at.get((line, col)), d)
        if typ is not None:
            add((line, col, t.end_column, typ, mods))
    out.sort()
    return out


_NAMED = frozenset(("NAME", "INSTR", "LABEL", "RATE"))


def encoded(doc: Document) -> list[int]:
    """The tokens as the protocol sends them: five numbers each, relative
    to the one before, in the code units agreed with the client."""
    memo = doc.memo
    if memo is not None:
        return _joined(doc, memo.tokens)
    return _encode(_tokens(doc), doc.lines)


def _encode(found: list[tuple], lines: Lines) -> list[int]:
    data: list[int] = []
    prev_line, prev_col = 0, 0
    to_lsp = lines.to_lsp
    for line, col, end_col, typ, modifiers in found:
        line0, c0 = to_lsp(line, col)
        c1 = to_lsp(line, end_col)[1]
        data += (line0 - prev_line, c0 - prev_col if line0 == prev_line else c0, c1 - c0,
                 _TYPE_INDEX[typ], _modifier_bits(modifiers))
        prev_line, prev_col = line0, c0
    return data


def _joined(doc: Document, memo: Memo) -> list[int]:
    """The encoded tokens of an analysis of the syntax alone, made of each
    unit's, which depend on the unit alone: each is encoded as if it stood
    first in the document and kept in `memo` by the unit's parse, which
    stays the same object wherever the unit moves (`incremental.py`).
    Joining them only moves the first token of each unit to its line."""
    memo.turn()
    table, d, encoding = doc.table, doc.definitions, doc.encoding

    def encode_unit(parsed: Statements, text: str) -> tuple[list[int], int]:
        at = {(r.span.line, r.span.col): r for it in parsed.items for r in table.refs_of(it)}
        found = _unit_tokens(parsed, 0, at, d)
        data = _encode(found, Lines(text, encoding))
        return data, (found[-1][0] - 1 if found else 0)

    data: list[int] = []
    prev = 0  # the line (0-based) of the last token so far
    for u in doc.units:
        part, last = memo.get(u.parsed, functools.partial(encode_unit, text=u.text))
        if part:
            first = len(data)
            data += part
            data[first] += u.start - 1 - prev
            prev = u.start - 1 + last
    return data


_TYPE_INDEX = {t: i for i, t in enumerate(TOKEN_TYPES)}


@functools.cache
def _modifier_bits(modifiers: tuple[str, ...]) -> int:
    bits = 0
    for m in modifiers:
        bits |= 1 << TOKEN_MODIFIERS.index(m)
    return bits


# KEYWORD: a word of a statement written in words (IN, FRAMES, BY, DEFINE …).
_TOKEN_KIND = {"NUMBER": "number", "STRING": "string", "BAD_STRING": "string", "KEYWORD": "keyword"}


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
        if r.kind in ("object", "position", "shape", "string"):
            return "string", ()  # a name written bare, as its quoted spelling is coloured
    # In a statement that did not parse: by the compiler's classification alone.
    if t.type == "INSTR" or t.value.upper() in ("BEGIN", "END"):
        return ("keyword" if t.value.upper() in RESERVED else "function"), ()
    if t.type == "LABEL":
        return "function", ("declaration",)
    if t.type == "RATE":
        return "enumMember", ()
    return "variable", ()
