"""Text → MOP syntax tree, with recovery at statement boundaries so that one
broken statement never hides the problems of the rest of the file.

Lark does the lexing and the LALR parse (`grammar/mop.lark`). In between, this
module splits the tokens into statements and finds in each its label, the frame
period and the instruction: the instruction is the word that follows the period
with no comma or operator between (`76,175,B ROTATE …`), which no LALR(1)
grammar can see on its own. Groups (BEGIN … END) are nested here too, so a
missing END costs one diagnostic, not the file.

`parse` is two public stages, which the formatter and the language server
call too: `parse_statements` (each statement of a text parsed, with the
tokens as classified and the comments the lexer keeps aside) and
`nest_groups`. The language server parses a program in pieces with them,
cut where `continues` says a statement cannot go on."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import lru_cache

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedInput, UnexpectedToken
from lark.lexer import Lexer

from . import ast, natural
from .rates import BUILTIN
from .runtime.errors import MopError, Span, in_order
from .transform import ToAst

# A newline after one of these continues the statement on the next line.
_CONTINUES = frozenset({"COMMA", "PLUS", "MINUS", "STAR", "SLASH", "CIRCUMFLEX", "COLON", "LPAR"})
# Tokens that can end an expression: a word right after one is an instruction.
_ENDS_EXPR = frozenset({"NUMBER", "NAME", "RPAR", "STRING"})
# The types `classify` gives the words it finds (KEYWORD: a word of a statement written in words).
_CLASSIFIED = frozenset({"LABEL", "INSTR", "RATE", "KEYWORD"})


def parse(text: str, file: str = "<program>", cache: StatementCache | None = None
          ) -> tuple[ast.Program, list[MopError]]:
    """Parse a whole program. Returns the tree of everything that parsed and
    the diagnostics of everything that did not. With a `cache`, statements
    parsed by the cache's last parse are not parsed again."""
    found = parse_statements(text, file, cache)
    errors = list(found.errors)
    items = nest_groups(found.items, file, text, errors)
    return ast.Program(file, tuple(items), text), in_order(errors)


@dataclass(frozen=True, slots=True)
class Statements:
    """The statements of a text, each parsed on its own, groups not yet nested."""

    items: tuple[ast.Statement | ast.Assign, ...]  # in source order; BEGIN and END are statements here
    errors: tuple[MopError, ...]
    tokens: tuple[Token, ...]  # every token but the separators, typed as classified (INSTR, LABEL, RATE)
    comments: tuple[Comment, ...]
    # Where each statement written in words starts (line, column): the formatter keeps them in words.
    in_words: frozenset[tuple[int, int]] = frozenset()


def parse_statements(text: str, file: str = "<program>", cache: StatementCache | None = None) -> Statements:
    """Every statement of a text that parses, and the errors of those that do
    not; `nest_groups` makes the program's items of them. Statements written
    in words (mop/natural.py) are read as the classic ones they spell."""
    tokens, comments = lex(text)
    errors: list[MopError] = []
    statements = []
    words: list[Token] = []
    starts: dict[tuple[int, int], Token] = {}  # a statement in words: where its classic tokens start → its first word
    in_words: set[tuple[int, int]] = set()
    for toks in _split(tokens, file, text, errors):
        read = _read(toks, file, text, errors)
        if read is None:
            continue
        classified, keywords, natural_form = read
        statements.append(classified)
        words.extend(keywords)
        if natural_form:
            in_words.add((toks[0].line, toks[0].column))
            if (classified[0].line, classified[0].column) != (toks[0].line, toks[0].column):
                starts[(classified[0].line, classified[0].column)] = toks[0]
    items = _parse_all(statements, file, text, errors) if cache is None else cache.parse(statements, file, text, errors)
    if starts:
        items = [_from_first_word(item, starts) for item in items]
    retyped = {(t.line, t.column): t for st in statements for t in st if t.type in _CLASSIFIED}
    retyped.update({(t.line, t.column): t for t in words})
    typed = tuple(retyped.get((t.line, t.column), t) for t in tokens if t.type != "_SEP")
    return Statements(tuple(items), tuple(errors), typed, tuple(comments), frozenset(in_words))


def _read(toks: list[Token], file: str, text: str, errors: list[MopError]):
    """One statement's tokens classified, its words (if it is written in
    words) read into the classic tokens they spell: (tokens, the words, whether
    any part was in words); None after an error."""
    head = natural.read_head(toks, file, text, errors)
    if head is None:
        return None
    classified = _classify(head.tokens, file, text, errors)
    if classified is None:
        return None
    at = next((i for i, t in enumerate(classified) if t.type == "INSTR"), None)
    if at is None:
        return classified, head.keywords, head.natural  # an assignment
    from .check import RESERVED  # the checker owns the reserved words; it never imports the parser
    operands = natural.read_operands(classified[at], classified[at + 1:], RESERVED, file, text, errors)
    if operands is None:
        return None
    instr, args, keywords = operands
    return [*classified[:at], instr, *args], head.keywords + keywords, head.natural or bool(keywords)


def _from_first_word(item, starts: dict[tuple[int, int], Token]):
    """A statement in words spans from its first word (`IN`, `DEFINE`), which
    the classic tokens it was read into leave out."""
    first = starts.get((item.span.line, item.span.col))
    if first is None:
        return item
    s = item.span
    line, col, _, _ = token_place(first)
    return dataclasses.replace(item, span=Span(s.file, line, col, s.end_line, s.end_col))


def continues(line: str) -> bool | None:
    """Whether a statement that reaches the end of this line goes on on the
    next (the line ends in a comma or an operator); None for a line with no
    tokens, which neither ends a statement nor continues one."""
    tokens = [t for t in lex(line)[0] if t.type != "_SEP" or t.value == ";"]
    return tokens[-1].type in _CONTINUES if tokens else None


def classify(tokens: list[Token]) -> list[Token] | None:
    """One statement's tokens with its label, rate and instruction retyped
    LABEL, RATE and INSTR; None when it has no instruction where one must be."""
    head = natural.read_head(tokens, "", "", [])
    return None if head is None else _classify(head.tokens, "", "", [])


# ------------------------------------------------------------------ lexing

@dataclass(frozen=True, slots=True)
class Comment:
    text: str  # from the `#`, without the line break
    line: int
    col: int
    end_col: int


class _Collector:
    """The lexer's callback for the comments it otherwise ignores."""

    def __init__(self) -> None:
        self.found: list[Token] = []

    def __call__(self, tok: Token) -> Token:
        self.found.append(tok)
        return tok


@lru_cache(maxsize=1)
def _lexer() -> tuple[Lark, _Collector]:
    # parser=None: Lark keeps the lexer it builds, instead of building it anew at each lex().
    collector = _Collector()
    lark = Lark.open_from_package("mop.grammar", "mop.lark", parser=None, lexer="basic",
                                  lexer_callbacks={"COMMENT": collector})
    return lark, collector


def lex(text: str) -> tuple[list[Token], list[Comment]]:
    """The tokens of a text as the parser reads them, and its comments, which
    the grammar ignores: the formatter keeps them and the editor colours them."""
    lark, collector = _lexer()
    collector.found = []
    tokens = list(lark.lex(text))
    comments = []
    for t in collector.found:
        body = str(t).rstrip("\r")
        line, col, _, _ = token_place(t)
        comments.append(Comment(body, line, col, col + len(body)))
    collector.found = []
    return tokens, comments


class _Given(Lexer):
    """A lexer that hands on tokens made elsewhere (already classified)."""

    def __init__(self, lexer_conf):
        pass

    def lex(self, tokens, *_):
        return iter(tokens)


@lru_cache(maxsize=1)
def _parser() -> Lark:
    return Lark.open_from_package("mop.grammar", "mop.lark", parser="lalr", lexer=_Given,
                                  propagate_positions=True)


# ------------------------------------------------------------------ splitting

def token_place(tok: Token) -> tuple[int, int, int, int]:
    """A token's line, column, end line and end column, which lark types as
    optional but its lexer always sets."""
    line, col, end_line, end_col = tok.line, tok.column, tok.end_line, tok.end_column
    assert line is not None and col is not None and end_line is not None and end_col is not None
    return line, col, end_line, end_col


def _span(tok: Token, file: str) -> Span:
    return Span(file, *token_place(tok))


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
    depth, instr = 0, None
    commas: list[int] = []
    for j in range(p, n):
        tok = out[j]
        if tok.type == "NAME" and depth == 0 and j > p and out[j - 1].type in _ENDS_EXPR:
            # The first word that follows a phrase: after a period, the
            # instruction; with no period, the operands of the first word
            # written in words (`ROTATE PALM 1 BY 30`).
            if commas:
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

# How deep expressions and groups may nest (docs/limits.md): far past any
# program written by hand, and well within what every pass that walks the
# tree by recursion (transforming, checking, scheduling, formatting, the
# language server) can take. The parse itself is LALR, with no recursion.
MAX_NESTING = 100
# The tree nodes that nest an expression one level deeper.
_NESTING = frozenset({"add", "sub", "mul", "div", "pow", "neg", "pos", "func"})


def _too_deep(tree: Tree) -> Tree | None:
    """The first node of an expression in `tree` nested deeper than
    MAX_NESTING, or None; found without recursion, however deep the tree."""
    stack = [(tree, 0)]
    while stack:
        node, depth = stack.pop()
        if isinstance(node, Tree):
            depth += node.data in _NESTING
            if depth > MAX_NESTING:
                return node
            stack.extend((child, depth) for child in reversed(node.children))
    return None


def _nesting_error(node: Tree, file: str, text: str) -> MopError:
    m = node.meta
    return MopError(f"an expression may hold at most {MAX_NESTING} operations and functions one inside another "
                    "(docs/limits.md); this one goes deeper here: split it, naming a part with a global",
                    Span(file, m.line, m.column, m.end_line, m.end_column), text=text)


def _shallow(tree: Tree, file: str, text: str, errors: list[MopError]) -> Tree:
    """The parsed program without the statements nested too deep, each of
    which is reported, so that no later pass meets a tree it cannot walk."""
    kept = []
    for child in tree.children:
        deep = _too_deep(child)
        if deep is None:
            kept.append(child)
        else:
            errors.append(_nesting_error(deep, file, text))
    return tree if len(kept) == len(tree.children) else Tree(tree.data, kept, tree.meta)


def _parse_all(statements: list[list[Token]], file: str, text: str, errors: list[MopError]) -> list:
    """Parse all statements at once; on a syntax error, one by one so that
    every broken statement is reported and every good one kept."""
    if not statements:
        return []
    to_ast = ToAst(file)
    sep = Token("_SEP", "\n")
    stream = [tok for st in statements for tok in (*st, sep)]
    try:
        tree = _parser().parse(stream)
    except UnexpectedInput:
        pass
    else:
        return to_ast.transform(_shallow(tree, file, text, errors))
    items = []
    for st in statements:
        try:
            items.extend(to_ast.transform(_shallow(_parser().parse(st), file, text, errors)))
        except UnexpectedToken as err:
            errors.append(_syntax_error(err, st, file, text))
    return items


class StatementCache:
    """The syntax trees of the statements of the last parse, by their tokens
    (type, text and place), for a caller that parses one program again after
    each edit (the studio, after each save): the lexing is done again, the
    parse only of the statements that changed or moved. The trees equal an
    uncached parse's; a parse with a syntax error is done whole, uncached."""

    def __init__(self) -> None:
        self._last: dict[tuple, object] = {}

    def parse(self, statements: list[list[Token]], file: str, text: str, errors: list[MopError]) -> list:
        keys = [(file, *((t.type, str(t), t.line, t.column, t.end_line, t.end_column) for t in st))
                for st in statements]
        found = [self._last.get(k) for k in keys]
        missing = [st for st, item in zip(statements, found) if item is None]
        fresh: list[MopError] = []
        parsed = _parse_all(missing, file, text, fresh)
        if fresh or len(parsed) != len(missing):
            self._last = {}
            return _parse_all(statements, file, text, errors)
        made = iter(parsed)
        items = [item if item is not None else next(made) for item in found]
        self._last = dict(zip(keys, items))
        return items


def _syntax_error(err: UnexpectedToken, toks: list[Token], file: str, text: str) -> MopError:
    tok = err.token
    if tok.type == "$END":
        _, _, end_line, end_col = token_place(toks[-1])
        span = Span(file, end_line, end_col, end_line, end_col + 1)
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


def nest_groups(items, file: str, text: str, errors: list[MopError]) -> list:
    """The program's items: the statements between each BEGIN and its END
    made the members of a group. Errors (an END alone, a BEGIN never closed)
    are added to `errors`."""
    top: list = []
    stack: list[tuple[ast.Statement, list]] = []
    # BEGINs past MAX_NESTING open no group: their members join the deepest
    # group there is, and their ENDs close nothing (the first is reported).
    flat = 0
    for item in items:
        members = stack[-1][1] if stack else top
        if _is(item, "BEGIN"):
            if item.args:
                errors.append(MopError("BEGIN takes no arguments", item.args[0].span, text=text))
            if len(stack) >= MAX_NESTING:
                if not flat:
                    errors.append(MopError(f"groups may nest at most {MAX_NESTING} deep (docs/limits.md); "
                                           "this BEGIN goes deeper", item.instruction.span, text=text))
                flat += 1
                continue
            stack.append((item, []))
        elif _is(item, "END"):
            if flat:
                flat -= 1
                continue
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
