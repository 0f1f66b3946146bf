"""Text → MOP syntax tree, with recovery at statement boundaries so that one
broken statement never hides the problems of the rest of the file.

Lark does the lexing and the LALR parse (`grammar/mop.lark`). In between, this
module splits the tokens into statements and finds in each its label, the frame
period and the instruction: the instruction is the word that follows the period
with no comma or operator between (`76,175,B ROTATE …`), which no LALR(1)
grammar can see on its own. Groups (BEGIN … END) are nested here too, so a
missing END costs one diagnostic, not the file."""

from __future__ import annotations

from functools import lru_cache

from lark import Lark, Token
from lark.exceptions import UnexpectedInput, UnexpectedToken
from lark.lexer import Lexer

from . import ast
from .rates import BUILTIN
from .runtime.errors import MopError, Span, in_order
from .transform import ToAst

# A newline after one of these continues the statement on the next line.
_CONTINUES = frozenset({"COMMA", "PLUS", "MINUS", "STAR", "SLASH", "CIRCUMFLEX", "COLON", "LPAR"})
# Tokens that can end an expression: a word right after one is an instruction.
_ENDS_EXPR = frozenset({"NUMBER", "NAME", "RPAR", "STRING"})


class _Given(Lexer):
    """A lexer that hands on tokens made elsewhere (already classified)."""

    def __init__(self, lexer_conf):
        pass

    def lex(self, tokens, *_):
        return iter(tokens)


@lru_cache(maxsize=1)
def _lexer() -> Lark:
    # parser=None: Lark keeps the lexer it builds, instead of building it anew at each lex().
    return Lark.open_from_package("mop.grammar", "mop.lark", parser=None, lexer="basic")


@lru_cache(maxsize=1)
def _parser() -> Lark:
    return Lark.open_from_package("mop.grammar", "mop.lark", parser="lalr", lexer=_Given,
                                  propagate_positions=True)


def parse(text: str, file: str = "<program>") -> tuple[ast.Program, list[MopError]]:
    """Parse a whole program. Returns the tree of everything that parsed and
    the diagnostics of everything that did not."""
    errors: list[MopError] = []
    statements = []
    for toks in _split(_lexer().lex(text), file, text, errors):
        classified = _classify(toks, file, text, errors)
        if classified is not None:
            statements.append(classified)
    items = _parse_statements(statements, file, text, errors)
    items = _nest_groups(items, file, text, errors)
    return ast.Program(file, tuple(items), text), in_order(errors)


# ------------------------------------------------------------------ splitting

def _span(tok: Token, file: str) -> Span:
    return Span(file, tok.line, tok.column, tok.end_line, tok.end_column)


def _split(tokens, file: str, text: str, errors: list[MopError]):
    """Statements as lists of tokens: ended by a newline or `;` outside
    parentheses, unless the line ends in a comma or an operator."""
    current: list[Token] = []
    depth = 0
    bad = False
    for tok in tokens:
        kind = tok.type
        if kind == "_SEP":
            if tok.value == "\n" or tok.value == "\r\n":
                if current and current[-1].type in _CONTINUES:
                    continue
            if current and not bad:
                yield current
            current, depth, bad = [], 0, False
            continue
        # One error a statement: the statement is dropped at its first bad
        # token, and a line of junk would otherwise give one error a character.
        if kind == "BAD_STRING":
            if not bad:
                errors.append(MopError("unterminated string: add the closing \"", _span(tok, file), text=text))
            bad = True
        elif kind == "BAD":
            if not bad:
                errors.append(MopError(f"unexpected character {tok.value!r}", _span(tok, file), text=text))
            bad = True
        elif kind == "LPAR":
            depth += 1
        elif kind == "RPAR":
            depth = max(depth - 1, 0)
        current.append(tok)
    if current and not bad:
        yield current


def _classify(toks: list[Token], file: str, text: str, errors: list[MopError]) -> list[Token] | None:
    """Retype the label, the instruction and the rate of one statement."""
    out = list(toks)
    p = 0
    n = len(out)
    # label:  NAME ":"  or  NAME "(" NAME {"," NAME} ")" ":"
    if n >= 2 and out[0].type == "NAME" and out[1].type == "COLON":
        out[0] = Token.new_borrow_pos("LABEL", out[0].value, out[0])
        p = 2
    elif n >= 4 and out[0].type == "NAME" and out[1].type == "LPAR":
        j = 2
        while j + 1 < n and out[j].type == "NAME" and out[j + 1].type == "COMMA":
            j += 2
        if j + 2 < n and out[j].type == "NAME" and out[j + 1].type == "RPAR" and out[j + 2].type == "COLON":
            out[0] = Token.new_borrow_pos("LABEL", out[0].value, out[0])
            p = j + 3
    if p == 0 and n >= 2 and out[0].type == "NAME" and out[1].type == "EQUAL":
        return out  # an assignment
    if p >= n:
        errors.append(MopError("a label must be followed by an instruction on the same line",
                               _span(out[-1], file), text=text))
        return None
    # The instruction: the first word that follows a whole `start, end[, rate]`.
    depth, commas, instr = 0, [], None
    for j in range(p, n):
        tok = out[j]
        if tok.type == "NAME" and depth == 0 and j > p and commas and out[j - 1].type in _ENDS_EXPR:
            instr = j
            break
        if tok.type == "LPAR":
            depth += 1
        elif tok.type == "RPAR":
            depth -= 1
        elif tok.type == "COMMA" and depth == 0:
            commas.append(j)
    if instr is None:
        if out[p].type != "NAME":
            errors.append(MopError("expected an instruction: a reserved word such as ROTATE, or the label "
                                   "of a routine to call", _span(out[p], file), text=text))
            return None
        instr = p
    elif len(commas) > 2:
        errors.append(MopError("a frame period is start, end [, rate]: too many parts before the "
                               f"instruction '{out[instr].value}'", _span(out[commas[2]], file), text=text))
        return None
    elif len(commas) == 2:
        if commas[1] != instr - 2 or out[instr - 1].type != "NAME":
            errors.append(MopError(f"the rate of a frame period is a name: {', '.join(BUILTIN)}, "
                                   "or the label of a TABLE or RATE", _span(out[commas[1] + 1], file), text=text))
            return None
        out[instr - 1] = Token.new_borrow_pos("RATE", out[instr - 1].value, out[instr - 1])
    out[instr] = Token.new_borrow_pos("INSTR", out[instr].value, out[instr])
    return out


# -------------------------------------------------------------------- parsing

def _parse_statements(statements: list[list[Token]], file: str, text: str, errors: list[MopError]) -> list:
    """Parse all statements at once; on a syntax error, one by one so that
    every broken statement is reported and every good one kept."""
    if not statements:
        return []
    to_ast = ToAst(file)
    sep = Token("_SEP", "\n")
    stream = [tok for st in statements for tok in (*st, sep)]
    try:
        return to_ast.transform(_parser().parse(stream))
    except UnexpectedInput:
        pass
    items = []
    for st in statements:
        try:
            items.extend(to_ast.transform(_parser().parse(st)))
        except UnexpectedToken as err:
            errors.append(_syntax_error(err, st, file, text))
    return items


def _syntax_error(err: UnexpectedToken, toks: list[Token], file: str, text: str) -> MopError:
    tok = err.token
    if tok.type == "$END":
        last = toks[-1]
        span = Span(file, last.end_line, last.end_column, last.end_line, last.end_column + 1)
        if "RPAR" in err.expected:
            return MopError("missing ')'", span, text=text)
        return MopError("the statement ends too soon: an expression is missing", span, text=text)
    span = _span(tok, file)
    shown = f"'{tok.value}'"
    depth = 0
    for t in toks:
        if t is tok:
            break
        depth += (t.type == "LPAR") - (t.type == "RPAR")
    if depth > 0 and "RPAR" in err.expected:
        return MopError(f"expected ',' or ')' before {shown}", span, text=text)
    if tok.type in ("NAME", "NUMBER", "STRING", "LPAR") and "COMMA" in err.expected:
        return MopError(f"expected ',' before {shown}: arguments are separated by commas", span, text=text)
    if tok.type == "INSTR":
        return MopError(f"unexpected {shown}: a frame period needs a start and an end frame", span, text=text)
    return MopError(f"unexpected {shown}", span, text=text)


# --------------------------------------------------------------------- groups

def _is(item, word: str) -> bool:
    return isinstance(item, ast.Statement) and item.instruction.text.upper() == word


def _nest_groups(items: list, file: str, text: str, errors: list[MopError]) -> list:
    top: list = []
    stack: list[tuple[ast.Statement, list]] = []
    for item in items:
        members = stack[-1][1] if stack else top
        if _is(item, "BEGIN"):
            if item.args:
                errors.append(MopError("BEGIN takes no arguments", item.args[0].span, text=text))
            stack.append((item, []))
        elif _is(item, "END"):
            if not stack:
                errors.append(MopError("END without a BEGIN", item.span, text=text))
                continue
            if item.label or item.period or item.args:
                errors.append(MopError("END stands alone: no label, frame period or arguments", item.span, text=text))
            begin, body = stack.pop()
            group = _group(begin, body, item.span)
            (stack[-1][1] if stack else top).append(group)
        else:
            members.append(item)
    while stack:
        begin, body = stack.pop()
        errors.append(MopError("BEGIN without an END: the group runs to the end of the file",
                               begin.instruction.span, text=text))
        (stack[-1][1] if stack else top).append(_group(begin, body, begin.span))
    return top


def _group(begin: ast.Statement, body: list, end: Span) -> ast.Group:
    s = begin.span
    return ast.Group(begin.label, begin.period, tuple(body),
                     Span(s.file, s.line, s.col, end.end_line or end.line, end.end_col or end.col))
