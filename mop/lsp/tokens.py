"""Semantic tokens: each word of a program coloured by what it is — a
reserved word, a routine or a rate, a global or a parameter, a built-in —
as the symbol table knows it, and for statements that did not parse, by the
parser's own classification of the word (INSTR, LABEL, RATE)."""

from __future__ import annotations

from dataclasses import dataclass

from lark import Token

from ..check import RESERVED, Definitions
from ..rates import BUILTIN
from .document import Document
from .symbols import Ref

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
    d = doc.definitions
    at = doc.table.refs_at
    out: list[SemanticToken] = []
    for u in doc.units:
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


def encoded(doc: Document) -> list[int]:
    """The tokens as the protocol sends them: five numbers each, relative
    to the one before, in the code units agreed with the client."""
    data: list[int] = []
    prev_line, prev_col = 0, 0
    for t in semantic_tokens(doc):
        line0, c0 = doc.lines.to_lsp(t.line, t.col)
        _, c1 = doc.lines.to_lsp(t.line, t.end_col)
        mods = 0
        for m in t.modifiers:
            mods |= 1 << TOKEN_MODIFIERS.index(m)
        data += [line0 - prev_line, c0 - prev_col if line0 == prev_line else c0, c1 - c0,
                 TOKEN_TYPES.index(t.type), mods]
        prev_line, prev_col = line0, c0
    return data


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
        if r.kind in ("object", "position", "string"):
            return "string", ()  # a name written bare, as its quoted spelling is coloured
    # In a statement that did not parse: by the compiler's classification alone.
    if t.type == "INSTR" or t.value.upper() in ("BEGIN", "END"):
        return ("keyword" if t.value.upper() in RESERVED else "function"), ()
    if t.type == "LABEL":
        return "function", ("declaration",)
    if t.type == "RATE":
        return "enumMember", ()
    return "variable", ()
