"""The body file format (docs/bodies.md): reading a `*.body` file, saying in
words what is wrong with it, and checking it as a whole before any of it joins
a scene.

A body file is parsed by `grammar/body.lark` into a small AST (one node a line),
then checked as a whole — names, the father tree, every point reference, every
axis — so that all its problems are reported together, each at the token that
caused it. The checker hands the scene drafts that can no longer fail
(`scene.py` commits them), so a failed load leaves the scene exactly as it was.
This module knows the scene only through its public lookups: a body may name
the objects of a body loaded before it as fathers and brothers."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from functools import cache, lru_cache
from typing import TYPE_CHECKING

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedInput, UnexpectedToken

from .errors import MopError, MopErrors, Span, did_you_mean, in_order
from .opcodes import MAGNITUDE, MAX_MAGNITUDE
from .pose import axis_direction
from .source import read_source
from .syntax import Examples

if TYPE_CHECKING:
    from .scene import Scene

# A file with more syntax errors than this is probably not a body file at all.
MAX_SYNTAX_ERRORS = 25


# ---------------------------------------------------------------- the AST: one node a line

@dataclass(frozen=True, slots=True)
class NameLine:
    name: str
    name_span: Span
    span: Span


@dataclass(frozen=True, slots=True)
class FatherLine:
    name: str
    name_span: Span
    span: Span


@dataclass(frozen=True, slots=True)
class BrotherLine:
    name: str
    name_span: Span
    span: Span


@dataclass(frozen=True, slots=True)
class ColorLine:
    values: tuple[float, ...]
    value_spans: tuple[Span, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class TouchLine:
    """TOUCH=NAME: the object and NAME are meant to touch (a hand holding a cup)."""

    name: str
    name_span: Span
    span: Span


@dataclass(frozen=True, slots=True)
class ReferenceLine:
    """REFERENCE=n: the object's own point n is where a goal takes it (MOVE CHARLIE TO TABLE)."""

    number: int
    number_span: Span
    span: Span


@dataclass(frozen=True, slots=True)
class EndLine:
    name: str
    name_span: Span
    span: Span


@dataclass(frozen=True, slots=True)
class PointLine:
    number: int
    number_span: Span
    xyz: tuple[float, float, float]
    span: Span


@dataclass(frozen=True, slots=True)
class Points:
    lines: tuple[PointLine, ...]
    span: Span  # the POINTS keyword


@dataclass(frozen=True, slots=True)
class Shape:
    """SHAPE NAME and the point lines under it: other places for some of the
    object's own points, which a weight blends toward (docs/bodies.md, Shapes)."""

    name: str
    name_span: Span
    lines: tuple[PointLine, ...]
    span: Span  # the SHAPE keyword


@dataclass(frozen=True, slots=True)
class Ref:
    """A point reference: `own` n, `father` ↑n (^n, +n) or `brother` -n."""

    kind: str
    number: int
    text: str
    span: Span


@dataclass(frozen=True, slots=True)
class PolygonLine:
    refs: tuple[Ref, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Polygons:
    lines: tuple[PolygonLine, ...]
    span: Span  # the POLYGONS keyword


@dataclass(frozen=True, slots=True)
class AxisLine:
    number: int
    number_span: Span
    refs: tuple[Ref, Ref, Ref]
    span: Span


@dataclass(frozen=True, slots=True)
class PositionLine:
    name: str
    name_span: Span
    degrees: float
    span: Span


@dataclass(frozen=True, slots=True)
class RangeLine:
    """RANGE low high, the angles the axis above may take; `values` is empty
    for RANGE alone (from the least to the greatest named position)."""

    values: tuple[float, ...]
    value_spans: tuple[Span, ...]
    span: Span


Statement = (NameLine | FatherLine | BrotherLine | ColorLine | TouchLine | ReferenceLine | EndLine | Points | Polygons
             | Shape | AxisLine | PositionLine | RangeLine)


# Point and axis numbers run up to this; a longer one is read as one past it
# (Python refuses to read an integer of more than 4,300 digits at all).
MAX_NUMBER = 999_999_999


def _whole(digits: str) -> int:
    digits = str(digits)
    return int(digits) if len(digits.lstrip("0")) <= len(str(MAX_NUMBER)) else MAX_NUMBER + 1


def _token_span(file: str, tok: Token) -> Span:
    assert tok.line is not None and tok.column is not None  # the lexer places every token
    return Span(file, tok.line, tok.column, tok.end_line, tok.end_column)


class _BodyTransformer(Transformer):
    """Tree → AST and nothing else; each node keeps the span of its tokens."""

    def __init__(self, file: str):
        super().__init__()
        self.file = file

    def _span(self, tok: Token) -> Span:
        return _token_span(self.file, tok)

    def _line(self, c) -> Span:
        """From a line's first token to its last. (Not the rule's `meta`: that takes
        in the line break, which swallows the blank lines after it.)"""
        start = c[0].span if isinstance(c[0], Ref) else self._span(c[0])
        end = c[-1].span if isinstance(c[-1], Ref) else self._span(c[-1])
        return Span(self.file, start.line, start.col, end.end_line, end.end_col)

    def start(self, children):
        return children

    def name_line(self, c):
        return NameLine(str(c[1]), self._span(c[1]), self._line(c))

    def father_line(self, c):
        return FatherLine(str(c[1]), self._span(c[1]), self._line(c))

    def brother_line(self, c):
        return BrotherLine(str(c[1]), self._span(c[1]), self._line(c))

    def color_line(self, c):
        return ColorLine(tuple(float(t) for t in c[1:]), tuple(self._span(t) for t in c[1:]),
                         self._line(c))

    def end_line(self, c):
        return EndLine(str(c[1]), self._span(c[1]), self._line(c))

    def touch_line(self, c):
        return TouchLine(str(c[1]), self._span(c[1]), self._line(c))

    def reference_line(self, c):
        return ReferenceLine(_whole(c[1]), self._span(c[1]), self._line(c))

    def point_line(self, c):
        return PointLine(_whole(c[0]), self._span(c[0]), (float(c[1]), float(c[2]), float(c[3])),
                         self._line(c))

    def points(self, c):
        return Points(tuple(c[1:]), self._span(c[0]))

    def shape(self, c):
        return Shape(str(c[1]), self._span(c[1]), tuple(c[2:]), self._span(c[0]))

    def ref(self, c):
        tok = c[0]
        kind = {"INT": "own", "FATHER_REF": "father", "BROTHER_REF": "brother"}[tok.type]
        number = _whole(tok) if kind == "own" else _whole(tok[1:])
        return Ref(kind, number, str(tok), self._span(tok))

    @v_args(meta=True)
    def polygon_line(self, meta, c):
        if not c:
            # Colons alone (`:`): a polygon of no points, told so by the checker, at the first colon.
            return PolygonLine((), Span(self.file, meta.line, meta.column, meta.line, meta.column + 1))
        return PolygonLine(tuple(c), self._line(c))

    def polygons(self, c):
        return Polygons(tuple(c[1:]), self._span(c[0]))

    def axis_line(self, c):
        return AxisLine(_whole(c[1]), self._span(c[1]), (c[2], c[3], c[4]), self._line(c))

    def position_line(self, c):
        return PositionLine(str(c[0]), self._span(c[0]), float(c[1]), self._line(c))

    def range_line(self, c):
        return RangeLine(tuple(float(t) for t in c[1:]), tuple(self._span(t) for t in c[1:]), self._line(c))


# ---------------------------------------------------------------- parsing and syntax errors

@cache
def _parser() -> Lark:
    return Lark.open_from_package("mop.grammar", "body.lark", parser="lalr",
                                  propagate_positions=True)


# Malformed lines, by the friendly message for the parser state they fail in
# (`UnexpectedInput.match_examples`). The parser states are LALR's, so each
# example stands for every line that goes wrong at the same place.
_POINT = "expected a point number and three coordinates"
_SYNTAX_EXAMPLES: dict[str, list[str]] = {
    _POINT: [
        "NAME=A\nPOINTS\n1\n", "NAME=A\nPOINTS\n1 0\n", "NAME=A\nPOINTS\n1 0 0\n",
        "NAME=A\nPOINTS\n1 0 0 0 0\n", "NAME=A\nPOINTS\n-1 0 0 0\n",
        "NAME=A\nPOINTS\n1 0 0 0\n-1 0 0 0\n", "NAME=A\nPOINTS\n1 0 0 0\n1 0 0\n",
        "NAME=A\nPOINTS\n1 0 0 0\n1 0\n", "NAME=A\nPOINTS\n1 0 0 0\n1\n",
        "NAME=A\nPOINTS\n1 0 0 0\n1 0 0 0 0\n",
        "NAME=A\nSHAPE S\n1\n", "NAME=A\nSHAPE S\n1 0 0\n", "NAME=A\nSHAPE S\n1 0 0 0 0\n",
        "NAME=A\nSHAPE S\n^1 0 0 0\n", "NAME=A\nSHAPE S\n1 0 0 0\n1 0\n",
    ],
    "expected point numbers: n for the object's own point, ↑n (or ^n, +n) for the "
    "father's, -n for the brother's": [
        "NAME=A\nPOLYGONS\n1.5\n", "NAME=A\nPOLYGONS\n1 2.5\n",
        "NAME=A\nPOLYGONS\n1 2 3\n1 2.5\n", "NAME=A\nPOLYGONS\n1 2 3\n1.5\n",
    ],
    "expected AXIS, the axis number and three point references": [
        "NAME=A\nAXIS\n", "NAME=A\nAXIS 1\n", "NAME=A\nAXIS 1 1\n", "NAME=A\nAXIS 1 1 2\n",
        "NAME=A\nAXIS 1 1 2 3 4\n", "NAME=A\nAXIS 1.5 1 2 3\n",
    ],
    "expected NAME=the object's name (one word)": [
        "NAME\n", "NAME=\n", "NAME=A B\n",
    ],
    "expected FATHER=the father's name (one word)": [
        "NAME=A\nFATHER\n", "NAME=A\nFATHER=\n", "NAME=A\nFATHER=A B\n",
    ],
    "expected BROTHER=the brother's name (one word)": [
        "NAME=A\nBROTHER\n", "NAME=A\nBROTHER=\n", "NAME=A\nBROTHER=A B\n",
    ],
    "expected COLOR=r g b (each 0 to 1) or COLOR=w (one whiteness value)": [
        "NAME=A\nCOLOR\n", "NAME=A\nCOLOR=\n", "NAME=A\nCOLOR=1 1\n", "NAME=A\nCOLOR=1 1 1 1\n",
    ],
    "expected TOUCH=the name of an object this one is meant to touch (one word)": [
        "NAME=A\nTOUCH\n", "NAME=A\nTOUCH=\n", "NAME=A\nTOUCH=A B\n",
    ],
    "expected REFERENCE=the number of one of the object's own points": [
        "NAME=A\nREFERENCE\n", "NAME=A\nREFERENCE=\n", "NAME=A\nREFERENCE=A\n", "NAME=A\nREFERENCE=1 2\n",
    ],
    "expected RANGE and the lowest and highest angle of the axis (RANGE -5 110), or RANGE alone for "
    "its least to its greatest named position": [
        "NAME=A\nAXIS 1 1 2 3\nRANGE 1\n", "NAME=A\nAXIS 1 1 2 3\nRANGE 1 2 3\n",
        "NAME=A\nAXIS 1 1 2 3\nRANGE=1\n", "NAME=A\nAXIS 1 1 2 3\nRANGE A\n",
    ],
    "expected SHAPE and the shape's name (one word), alone on its line; its points follow it, one a line": [
        "NAME=A\nSHAPE\n", "NAME=A\nSHAPE 1\n", "NAME=A\nSHAPE A B\n", "NAME=A\nSHAPE=A\n",
        "NAME=A\nSHAPE A 1\n",
    ],
    "expected END and the object's name": [
        "NAME=A\nEND\n", "NAME=A\nEND A B\n",
    ],
    "POINTS stands alone on its line; the points follow it, one a line": [
        "NAME=A\nPOINTS 1\n",
    ],
    "POLYGONS stands alone on its line; the polygons follow it, one a line": [
        "NAME=A\nPOLYGONS 1\n",
    ],
    "a named position is NAME=degrees, on a line of its own": [
        "NAME=A\nAXIS 1 1 2 3\nOPEN 0\n", "NAME=A\nAXIS 1 1 2 3\nOPEN=\n",
        "NAME=A\nAXIS 1 1 2 3\nOPEN=0 1\n",
    ],
    "a line of numbers must follow POINTS (points) or POLYGONS (polygons)": [
        "1 0 0 0\n", "NAME=A\n1 0 0 0\n", "NAME=A\nAXIS 1 1 2 3\n1 0 0 0\n",
    ],
}



def _in_every_context(examples: dict[str, list[str]]) -> dict[str, list[str]]:
    """Each example also as the file's first statement and as a later one: LALR
    states match only at the same stack depth, and the first statement of a file
    sits one level shallower than the rest."""
    out = {}
    for label, texts in examples.items():
        variants = []
        for t in texts:
            for v in (t, t.removeprefix("NAME=A\n"), "NAME=Q\n" + t):
                if v and v not in variants:
                    variants.append(v)
        out[label] = variants
    return out


_SYNTAX_EXAMPLES = _in_every_context(_SYNTAX_EXAMPLES)


@cache
def _examples() -> Examples[str]:
    return Examples(_parser().parse, _SYNTAX_EXAMPLES, use_accepts=True)



@cache
def keywords() -> tuple[str, ...]:
    """The keywords, as the grammar defines them (case-insensitive strings):
    the one list the editor's grammar is checked against."""
    return tuple(t.name for t in _parser().terminals
                 if t.pattern.type == "str" and "i" in t.pattern.flags)


# Terminals in words; a keyword is its own word.
_TOKEN_WORDS = {
    "_NL": "the end of the line", "$END": "the end of the file", "EQUAL": "'='",
    "INT": "a whole number", "NUMBER": "a number", "IDENT": "a name",
    "FATHER_REF": "a father's point", "BROTHER_REF": "a brother's point", "_COLON": "':'",
}


def _found(tok: Token) -> str:
    if tok.type in ("_NL", "$END"):
        return _TOKEN_WORDS[tok.type]
    return f"'{tok}'"


def _syntax_error(file: str, e: UnexpectedInput, text: str, lines: list[str]) -> MopError:
    """A lark error as a MopError at the bad token, in words a user reads."""
    span = _syntax_span(file, e, lines)
    if isinstance(e, UnexpectedToken):
        # A word alone on its line, where only '=' could follow: a misspelt keyword.
        word = _previous_word(e)
        if e.token.type in ("_NL", "$END") and e.expected == {"EQUAL"} and word is not None:
            hint = did_you_mean(word.upper(), keywords())
            return MopError(f"unknown keyword '{word}'{hint}", _token_span(file, word), text=text)
        keyword = _keyword_before_equals(e)
        if keyword is not None and e.token.type in ("NUMBER", "INT"):
            return MopError(f"{keyword.upper()} is a keyword, so it cannot name a position; "
                            f"{keyword.upper()}= takes a name", span, text=text)
        found = _found(e.token)
    elif isinstance(e, UnexpectedCharacters):
        found = f"the character {e.char!r}"
    else:
        found = "the end of the file"
    label = _examples().match(e)
    if label is not None:
        return MopError(f"{label}; found {found}", span, text=text)
    expected = sorted(_TOKEN_WORDS.get(t, t) for t in getattr(e, "expected", ()) or ())
    # "the end of the line" comes too soon; a token is unexpected.
    message = f"{found} comes too soon" if found.startswith("the end") else f"unexpected {found}"
    if expected:
        message += f"; expected {', '.join(expected)}"
    return MopError(message, span, text=text)


def _previous_word(e: UnexpectedToken) -> Token | None:
    stack = e.state.value_stack if e.state is not None else []
    if stack and isinstance(stack[-1], Token) and stack[-1].type == "IDENT":
        return stack[-1]
    return None


def _keyword_before_equals(e: UnexpectedToken) -> Token | None:
    stack = e.state.value_stack if e.state is not None else []
    if (len(stack) >= 2 and isinstance(stack[-1], Token) and stack[-1].type == "EQUAL"
            and isinstance(stack[-2], Token) and stack[-2].type in ("NAME", "FATHER", "BROTHER")):
        return stack[-2]
    return None


def _syntax_span(file: str, e: UnexpectedInput, lines: list[str]) -> Span:
    if isinstance(e, UnexpectedToken) and e.token.type != "$END":
        tok = e.token
        if tok.type == "_NL":
            # A line break token starts where its line ends: point just past the text.
            return Span(file, tok.line, tok.column, tok.line, tok.column + 1)
        return _token_span(file, tok)
    line = getattr(e, "line", -1)
    col = getattr(e, "column", -1)
    if line is None or line < 1:
        line = max(len(lines), 1)
        col = len(lines[line - 1]) + 1 if lines else 1
    return Span(file, line, col, line, col + 1)


def _blank_line(text: str, line: int) -> str:
    """The text with line `line` emptied, so that the parse can go on past it.
    A section keyword is kept, or every line of its section would fail too."""
    lines = text.split("\n")
    if not 1 <= line <= len(lines):
        return text
    words = lines[line - 1].split()
    keep = words[0] if words and words[0].upper() in ("POINTS", "POLYGONS") else ""
    lines[line - 1] = keep
    return "\n".join(lines)


# Body texts up to this size are remembered parsed, the last few: the
# language server re-checks a program on every keystroke, and parsing the
# hand's body took most of that time (docs/performance.md). Of larger texts
# only the last is remembered (its statements take some 35 times its size):
# `mopc run` loads a body in its compile and again in its VM, and forked
# workers inherit the parse, which for a body of 80,000 polygons is 1.5 s.
PARSED_TEXT_BYTES = 1 << 20


def parse_body(text: str, file: str) -> list[Statement]:
    """The statements of a body file, or `MopErrors` with every syntax error.
    Its statements are immutable, so a text parsed before (the last few
    small ones, the last large one) is not parsed again."""
    if len(text) > PARSED_TEXT_BYTES:
        return list(_parsed_large_body(text, file))
    return list(_parsed_body(text, file))


@lru_cache(maxsize=8)
def _parsed_body(text: str, file: str) -> tuple[Statement, ...]:
    return tuple(_parse_body(text, file))


@lru_cache(maxsize=1)
def _parsed_large_body(text: str, file: str) -> tuple[Statement, ...]:
    return tuple(_parse_body(text, file))


def _parse_body(text: str, file: str) -> list[Statement]:
    """The parse itself: a body's bulk without lark when the text is plainly
    valid (`bodybulk.py`), else the whole text by lark, as below."""
    # Imported here: the fast path builds this module's statements.
    from .bodybulk import parse_bulk

    statements = parse_bulk(text, file)
    return statements if statements is not None else parse_body_whole(text, file)


def parse_body_whole(text: str, file: str) -> list[Statement]:
    """Every line by lark. After an error the offending line is blanked and the
    text parsed again, so each bad line is reported once and the lines after
    it still are checked."""
    source_lines = [line.rstrip("\r") for line in text.split("\n")]
    work = text if text.endswith("\n") else text + "\n"
    errors: list[MopError] = []
    while True:
        try:
            tree = _parser().parse(work)
        except UnexpectedInput as e:
            error = _syntax_error(file, e, text, source_lines)
            errors.append(error)
            if len(errors) >= MAX_SYNTAX_ERRORS:
                errors.append(MopError(f"too many syntax errors; stopped after {len(errors)}",
                                       None, text=text))
                raise MopErrors(errors) from None
            assert error.span is not None  # a syntax error is always at its place
            blanked = _blank_line(work, error.span.line)
            if blanked == work:
                raise MopErrors(errors) from None
            work = blanked
            continue
        if errors:
            raise MopErrors(errors)
        return _BodyTransformer(file).transform(tree)


def read_body_text(path: str | os.PathLike) -> str:
    """The text of a body file; `MopErrors` if it cannot be read or is not UTF-8."""
    try:
        return read_source(path, "body file")
    except MopError as e:
        raise MopErrors([e]) from None


# ---------------------------------------------------------------- checking a body

@dataclass(slots=True)
class DraftAxis:
    """An AXIS line and the named positions that follow it."""

    line: AxisLine
    positions: dict[str, PositionLine] = field(default_factory=dict)
    range: RangeLine | None = None
    limits: tuple[float, float] | None = None  # the angles it may take, once the range is checked


@dataclass(slots=True, eq=False)
class Draft:
    """An object as its lines describe it. `check_body` returns drafts only
    when every reference in them resolves, so the scene can commit them
    without checking anything again."""

    line: NameLine
    father: FatherLine | None = None
    brother: BrotherLine | None = None
    color: ColorLine | None = None
    points: dict[int, PointLine] = field(default_factory=dict)
    polygons: list[PolygonLine] = field(default_factory=list)
    shapes: dict[str, Shape] = field(default_factory=dict)
    axes: list[DraftAxis] = field(default_factory=list)
    touches: list[TouchLine] = field(default_factory=list)
    reference: ReferenceLine | None = None

    @property
    def name(self) -> str:
        return self.line.name


def _describe(st: Statement) -> str:
    if isinstance(st, NameLine):
        return f"NAME={st.name}"
    if isinstance(st, FatherLine):
        return "FATHER="
    if isinstance(st, BrotherLine):
        return "BROTHER="
    if isinstance(st, ColorLine):
        return "COLOR="
    if isinstance(st, EndLine):
        return f"END {st.name}"
    if isinstance(st, TouchLine):
        return f"TOUCH={st.name}"
    if isinstance(st, ReferenceLine):
        return "REFERENCE="
    if isinstance(st, RangeLine):
        return "RANGE"
    if isinstance(st, Points):
        return "POINTS"
    if isinstance(st, Polygons):
        return "POLYGONS"
    if isinstance(st, Shape):
        return f"SHAPE {st.name}"
    if isinstance(st, AxisLine):
        return f"AXIS {st.number}"
    return f"the named position {st.name}"


class _BodyChecker:
    """Turns a body's statements into drafts, then checks everything that spans
    lines or objects. Collects every problem instead of stopping at the first."""

    def __init__(self, file: str, text: str, scene: Scene):
        self.file = file
        self.text = text
        self.scene = scene
        self.errors: list[MopError] = []

    def error(self, message: str, span: Span) -> None:
        self.errors.append(MopError(message, span, text=self.text))

    # -- pass 1: lines into objects

    def collect(self, statements: list[Statement]) -> list[Draft]:
        drafts: list[Draft] = []
        current: Draft | None = None
        axis: DraftAxis | None = None  # the axis that named positions now belong to
        for st in statements:
            if isinstance(st, NameLine):
                if current is not None:
                    self.error(f"'{current.name}' has no END before NAME={st.name}; "
                               f"end it with END {current.name}", st.span)
                current = Draft(st)
                drafts.append(current)
                axis = None
                continue
            if current is None:
                self.error(f"{_describe(st)} is outside an object; an object begins "
                           "with NAME= and ends with END", st.span)
                continue
            if isinstance(st, PositionLine):
                self._position(current, axis, st)
                continue
            if isinstance(st, RangeLine):
                self._range(current, axis, st)
                continue
            axis = self._line(current, st)
            if isinstance(st, EndLine):
                current = None
        if current is not None:
            self.error(f"missing END {current.name} at the end of the file "
                       f"('{current.name}' begins on line {current.line.span.line})",
                       self._end_of_file())
        return drafts

    def _line(self, draft: Draft, st: Statement) -> DraftAxis | None:
        """Add a line of an object to its draft (NAME= and named positions
        aside); an AXIS line returns the axis its named positions will join."""
        if isinstance(st, FatherLine | BrotherLine | ColorLine | ReferenceLine):
            self._header(draft, st)
        elif isinstance(st, Points):
            for p in st.lines:
                first = draft.points.get(p.number)
                x, y, z = p.xyz  # spelt out, not all(): a large body has tens of thousands of points
                if not (abs(x) <= MAX_MAGNITUDE and abs(y) <= MAX_MAGNITUDE and abs(z) <= MAX_MAGNITUDE):
                    self.error(f"coordinates must be finite and at most {MAGNITUDE} in size (docs/limits.md)",
                               p.span)
                if p.number > MAX_NUMBER:
                    self.error(f"point numbers run from 1 to {MAX_NUMBER:,}", p.number_span)
                elif first is not None:
                    self.error(f"point {p.number} of '{draft.name}' is defined twice "
                               f"(first on line {first.span.line})", p.number_span)
                else:
                    draft.points[p.number] = p
        elif isinstance(st, Polygons):
            draft.polygons.extend(st.lines)
        elif isinstance(st, Shape):
            self._shape(draft, st)
        elif isinstance(st, TouchLine):
            draft.touches.append(st)
        elif isinstance(st, AxisLine):
            expected = len(draft.axes) + 1
            if st.number != expected:
                self.error(f"axis {st.number} of '{draft.name}' is out of order: axes "
                           f"are numbered 1, 2, 3… and the next one is {expected}",
                           st.number_span)
            axis = DraftAxis(st)
            draft.axes.append(axis)
            return axis
        elif isinstance(st, EndLine) and st.name != draft.name:
            self.error(f"END {st.name} does not match NAME={draft.name} "
                       f"(line {draft.line.span.line})", st.name_span)
        return None

    def _shape(self, draft: Draft, st: Shape) -> None:
        """A SHAPE section: its name once per object, each of its points once,
        each coordinate in range. That its points are the object's own is
        checked once every POINTS section is read (`_check_shapes`)."""
        first = draft.shapes.get(st.name)
        if first is not None:
            self.error(f"'{draft.name}' already has a shape {st.name} (line {first.span.line}); each shape of an "
                       "object has a name of its own", st.name_span)
            return
        seen: dict[int, PointLine] = {}
        for p in st.lines:
            if not all(abs(v) <= MAX_MAGNITUDE for v in p.xyz):
                self.error(f"coordinates must be finite and at most {MAGNITUDE} in size (docs/limits.md)", p.span)
            elif p.number in seen:
                self.error(f"point {p.number} is given twice in shape {st.name} of '{draft.name}' "
                           f"(first on line {seen[p.number].span.line})", p.number_span)
            else:
                seen[p.number] = p
        draft.shapes[st.name] = Shape(st.name, st.name_span, tuple(seen.values()), st.span)

    def _check_shapes(self, d: Draft) -> None:
        for shape in d.shapes.values():
            for p in shape.lines:
                if p.number not in d.points:
                    have = f" (its points are {min(d.points)} to {max(d.points)})" if d.points else \
                        " (it has no points)"
                    self.error(f"shape {shape.name} of '{d.name}' gives point {p.number}, but '{d.name}' has no "
                               f"point {p.number} of its own{have}; a shape moves only the object's own points",
                               p.number_span)

    def _header(self, draft: Draft, st: FatherLine | BrotherLine | ColorLine | ReferenceLine) -> None:
        attr = {FatherLine: "father", BrotherLine: "brother", ColorLine: "color",
                ReferenceLine: "reference"}[type(st)]
        first = getattr(draft, attr)
        if first is not None:
            self.error(f"{_describe(st)} is given twice for '{draft.name}' "
                       f"(first on line {first.span.line})", st.span)
            return
        if isinstance(st, ColorLine):
            for value, span in zip(st.values, st.value_spans):
                if not 0.0 <= value <= 1.0:
                    self.error("colour components lie between 0 and 1", span)
        setattr(draft, attr, st)

    def _position(self, draft: Draft, axis: DraftAxis | None, st: PositionLine) -> None:
        if axis is None:
            self.error(f"the named position {st.name} is outside an AXIS; named positions "
                       "follow the AXIS line they belong to", st.name_span)
            return
        first = axis.positions.get(st.name)
        if first is not None:
            self.error(f"axis {axis.line.number} of '{draft.name}' already has a named "
                       f"position {st.name} (line {first.span.line})", st.name_span)
            return
        if not abs(st.degrees) <= MAX_MAGNITUDE:
            self.error(f"a named position must be a finite number of degrees, at most {MAGNITUDE} in size",
                       st.span)
            return
        axis.positions[st.name] = st

    def _range(self, draft: Draft, axis: DraftAxis | None, st: RangeLine) -> None:
        if axis is None:
            where = "it has no AXIS line yet" if not draft.axes else "a line other than a named position comes between"
            self.error(f"RANGE is outside an AXIS: a range follows the AXIS line it belongs to, beside its "
                       f"named positions ({where} in '{draft.name}')", st.span)
            return
        if axis.range is not None:
            self.error(f"axis {axis.line.number} of '{draft.name}' already has a RANGE (line "
                       f"{axis.range.span.line})", st.span)
            return
        axis.range = st

    def check_ranges(self, drafts: list[Draft]) -> None:
        """Each axis's RANGE, made into limits once its named positions are
        all known: RANGE alone spans them, and every one must lie inside."""
        for d in drafts:
            for axis in d.axes:
                st = axis.range
                if st is None:
                    continue
                names = axis.positions
                if st.values and not self._valid_range(d, axis, st):
                    continue
                if st.values:
                    low, high = st.values
                elif len(names) < 2:
                    have = "none" if not names else f"only {next(iter(names))}"
                    self.error(f"RANGE alone runs from the least to the greatest named position of the axis, "
                               f"and axis {axis.line.number} of '{d.name}' has {have}; give the angles: "
                               "RANGE low high", st.span)
                    continue
                else:
                    low = min(p.degrees for p in names.values())
                    high = max(p.degrees for p in names.values())
                axis.limits = (low, high)
                for p in names.values():
                    if not low <= p.degrees <= high:
                        self.error(f"the named position {p.name}={p.degrees:g} lies outside the range of axis "
                                   f"{axis.line.number} of '{d.name}' ({low:g}° to {high:g}°, line "
                                   f"{st.span.line})", p.span)

    def _valid_range(self, d: Draft, axis: DraftAxis, st: RangeLine) -> bool:
        for value, span in zip(st.values, st.value_spans):
            if not abs(value) <= MAX_MAGNITUDE:
                self.error(f"a RANGE is a finite number of degrees at each end, at most {MAGNITUDE} in size", span)
                return False
        low, high = st.values
        if low > high:
            self.error(f"the range of axis {axis.line.number} of '{d.name}' runs from its lowest angle to "
                       f"its highest: {low:g} is above {high:g} (RANGE {high:g} {low:g} says it)",
                       Span(self.file, st.span.line, st.value_spans[0].col, st.span.line,
                            st.value_spans[1].end_col))
            return False
        return True

    def _end_of_file(self) -> Span:
        lines = self.text.split("\n")  # numbered as the parser numbers them
        for number in range(len(lines), 0, -1):
            if lines[number - 1].strip():
                col = len(lines[number - 1].rstrip()) + 1
                return Span(self.file, number, col, number, col + 1)
        return Span(self.file, 1, 1, 1, 2)

    # -- pass 2: names, the tree, references

    def resolve(self, drafts: list[Draft]) -> dict[str, Draft]:
        """Check names and references; returns the drafts by name."""
        by_name: dict[str, Draft] = {}
        for d in drafts:
            earlier = self.scene.find(d.name)
            if earlier is not None:
                where = f" (from {earlier.span})" if earlier.span else ""
                self.error(f"an object named '{d.name}' is already in the scene{where}",
                           d.line.name_span)
            elif d.name in by_name:
                self.error(f"duplicate object name '{d.name}' (first on line "
                           f"{by_name[d.name].line.span.line})", d.line.name_span)
            else:
                by_name[d.name] = d
        known = list(by_name) + [o.name for o in self.scene.objects]

        fathers: dict[str, object] = {}   # draft name -> Draft | SceneObject
        brothers: dict[str, object] = {}
        for d in drafts:
            for line, table, word in ((d.father, fathers, "father"), (d.brother, brothers, "brother")):
                if line is None:
                    continue
                target = by_name.get(line.name) or self.scene.find(line.name)
                if target is None:
                    self.error(f"unknown {word} '{line.name}'{did_you_mean(line.name, known)}",
                               line.name_span)
                elif word == "brother" and target is d:
                    self.error(f"'{d.name}' cannot be its own brother", line.name_span)
                elif by_name.get(d.name) is d:
                    table[d.name] = target
            for touch in d.touches:
                if by_name.get(touch.name) is None and self.scene.find(touch.name) is None:
                    self.error(f"TOUCH= names an unknown object '{touch.name}' (it must be in this file or in a "
                               f"body loaded before it){did_you_mean(touch.name, known)}", touch.name_span)
                elif touch.name == d.name:
                    self.error(f"'{d.name}' cannot be meant to touch itself", touch.name_span)

        self._check_cycles(drafts, fathers)
        for d in drafts:
            if by_name.get(d.name) is not d:
                continue
            self._check_references(d, fathers.get(d.name), brothers.get(d.name))
        return by_name

    def _check_cycles(self, drafts: list[Draft], fathers: dict[str, object]) -> None:
        """Report each father cycle once, at the FATHER= of its object that comes
        first in the file. Each object is walked once, so a chain of thousands
        of objects costs no more than thousands of steps."""
        first_seen: dict[str, int] = {}
        for i, d in enumerate(drafts):
            first_seen.setdefault(d.name, i)
        done: set[str] = set()
        cycles: list[list[Draft]] = []
        for d in drafts:
            on_path: dict[str, int] = {}  # name -> its place in `path`
            path: list[Draft] = []
            node: object = d
            while isinstance(node, Draft) and node.name not in done and node.name not in on_path:
                on_path[node.name] = len(path)
                path.append(node)
                node = fathers.get(node.name)
            if isinstance(node, Draft) and node.name in on_path:
                cycles.append(path[on_path[node.name]:])
            done.update(on_path)
        for cycle in cycles:
            k = min(range(len(cycle)), key=lambda j: first_seen[cycle[j].name])
            cycle = cycle[k:] + cycle[:k]
            shown = [f"'{c.name}'" for c in cycle]
            if len(shown) > 8:  # a cycle of thousands is told by its ends
                shown = [*shown[:4], f"… ({len(shown) - 7:,} more) …", *shown[-3:]]
            told = " → ".join([*shown, shown[0]])
            father = cycle[0].father
            assert father is not None  # every object on a cycle has a father
            self.error(f"father cycle: {told}", father.name_span)
            for c in cycle:
                fathers.pop(c.name, None)

    def _check_references(self, d: Draft, father, brother) -> None:
        self._check_shapes(d)
        if d.reference is not None and d.reference.number not in d.points:
            self.error(f"REFERENCE={d.reference.number}: '{d.name}' has no point {d.reference.number} of its own"
                       + (f" (its points are {min(d.points)} to {max(d.points)})" if d.points else
                          " (it has no points)"), d.reference.number_span)
        own = d.points
        for poly in d.polygons:
            # Most polygons name only points of their own object, all of them there:
            # their points are told apart by number alone.
            numbers = [r.number for r in poly.refs if r.kind == "own" and r.number in own]
            if len(numbers) == len(poly.refs):
                if len(set(numbers)) < 3:
                    self.error(f"a polygon needs at least 3 distinct points; this one has {len(set(numbers))}",
                               poly.span)
                continue
            keys = [self._point(d, father, brother, ref) for ref in poly.refs]
            if all(k is not None for k in keys):
                distinct = len(set(keys))
            else:
                distinct = len({(r.kind, r.number) for r in poly.refs})
            if distinct < 3:
                self.error(f"a polygon needs at least 3 distinct points; this one has {distinct}",
                           poly.span)
        for axis in d.axes:
            keys = [self._point(d, father, brother, ref) for ref in axis.line.refs]
            if all(k is not None for k in keys):
                coords = [self._coordinates(k) for k in keys]
                if not all(abs(v) <= MAX_MAGNITUDE for xyz in coords for v in xyz):
                    continue  # a point out of range, reported on its line
                if axis_direction(*coords) is None:
                    self.error(f"the three points of axis {axis.line.number} of '{d.name}' lie "
                               "on one line, so they define no axis", axis.line.span)

    def _point(self, d: Draft, father, brother, ref: Ref):
        """(owner, number) for a reference that resolves, else None (reported)."""
        if ref.kind == "own":
            owner = d
        elif ref.kind == "father":
            if d.father is None:
                self.error(f"{ref.text} refers to the father, but '{d.name}' has no FATHER=",
                           ref.span)
                return None
            owner = father
        else:
            if d.brother is None:
                self.error(f"{ref.text} refers to the brother, but '{d.name}' has no BROTHER=",
                           ref.span)
                return None
            owner = brother
        if owner is None:
            return None  # an unknown father or brother, reported already
        numbers = owner.points if isinstance(owner, Draft) else owner.point_index
        if ref.number not in numbers:
            whose = {"own": f"'{d.name}'", "father": f"the father '{owner.name}'",
                     "brother": f"the brother '{owner.name}'"}[ref.kind]
            self.error(f"{whose} has no point {ref.number}", ref.span)
            return None
        return (owner, ref.number)

    def _coordinates(self, key) -> tuple[float, float, float]:
        owner, number = key
        if isinstance(owner, Draft):
            return owner.points[number].xyz
        return self.scene.rest_point(owner, number)

    def check(self, statements: list[Statement]) -> list[Draft]:
        drafts = self.collect(statements)
        self.check_ranges(drafts)
        self.resolve(drafts)
        if self.errors:
            raise MopErrors(in_order(self.errors))
        return drafts


def check_body(statements: list[Statement], file: str, text: str, scene: Scene) -> list[Draft]:
    """The objects of a parsed body file, checked against themselves and
    against the objects already in `scene`; `MopErrors` with every problem,
    in the order of the file."""
    return _BodyChecker(file, text, scene).check(statements)
