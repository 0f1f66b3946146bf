"""Bodies and the scene: reading `*.body` files (DESIGN §2) into one scene of
objects, and keeping the state that MOTION changes (DESIGN §3).

A body file is parsed by `grammar/body.lark` into a small AST (one node a line),
then checked as a whole — names, the father tree, every point reference, every
axis — so that all its problems are reported together, each at the token that
caused it. Only a body with no problems joins the scene: a failed load leaves
the scene exactly as it was.

The scene keeps its state in numpy arrays (a translation per object, an angle
per axis) and its static structure in a `PoseModel`, so that posing a frame is
one call into C (`pose.py`). Lookups by name raise `MopError` with no
span; the caller (the VM, the REPL) knows which instruction asked and attaches
its span.
"""

from __future__ import annotations

import difflib
import math
import os
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import numpy as np
from lark import Lark, Token, Transformer
from lark.exceptions import UnexpectedCharacters, UnexpectedInput, UnexpectedToken

from .errors import MopError, MopErrors, Span
from .source import read_source
from .pose import Pose, PoseModel, axis_direction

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


Statement = (NameLine | FatherLine | BrotherLine | ColorLine | EndLine | Points | Polygons
             | AxisLine | PositionLine)


def _token_span(file: str, tok: Token) -> Span:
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

    def point_line(self, c):
        return PointLine(int(c[0]), self._span(c[0]), (float(c[1]), float(c[2]), float(c[3])),
                         self._line(c))

    def points(self, c):
        return Points(tuple(c[1:]), self._span(c[0]))

    def ref(self, c):
        tok = c[0]
        kind = {"INT": "own", "FATHER_REF": "father", "BROTHER_REF": "brother"}[tok.type]
        number = int(tok) if kind == "own" else int(tok[1:])
        return Ref(kind, number, str(tok), self._span(tok))

    def polygon_line(self, c):
        return PolygonLine(tuple(c), self._line(c))

    def polygons(self, c):
        return Polygons(tuple(c[1:]), self._span(c[0]))

    def axis_line(self, c):
        return AxisLine(int(c[1]), self._span(c[1]), (c[2], c[3], c[4]), self._line(c))

    def position_line(self, c):
        return PositionLine(str(c[0]), self._span(c[0]), float(c[1]), self._line(c))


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
def _keywords() -> tuple[str, ...]:
    """The keywords, as the grammar defines them (case-insensitive strings)."""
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
            hint = _did_you_mean(word.upper(), _keywords())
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
    label = e.match_examples(_parser().parse, _SYNTAX_EXAMPLES, use_accepts=True)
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


def parse_body(text: str, file: str) -> list[Statement]:
    """The statements of a body file, or `MopErrors` with every syntax error.

    After an error the offending line is blanked and the text parsed again, so
    each bad line is reported once and the lines after it still are checked."""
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


def _did_you_mean(name: str, candidates) -> str:
    close = difflib.get_close_matches(name, list(candidates), n=1)
    return f"; did you mean '{close[0]}'?" if close else ""


def unknown_object(name: str, names) -> str:
    """What to say of an object name that no loaded body has: the nearest
    name, or, when nothing is loaded at all, that the LOAD is missing (a
    program without its LOAD line would otherwise get one puzzling error for
    every object it names)."""
    names = list(names)
    if not names:
        return f"unknown object '{name}': no body is loaded; LOAD \"FILE.body\" loads one"
    return f"unknown object '{name}'{_did_you_mean(name, names)}"


# ---------------------------------------------------------------- the scene's objects

@dataclass(slots=True)
class Axis:
    """An axis of rotation, in the rest frame: through `origin`, along unit
    `direction`; `slot` is its place in the scene's angle array."""

    number: int
    origin: np.ndarray
    direction: np.ndarray
    positions: dict[str, float]
    slot: int
    span: Span | None = None


@dataclass(slots=True, eq=False)
class SceneObject:
    """One object of the scene. Its points are `first : first + count` of the
    scene's global point array, its polygons `polygons` of the global polygon
    numbering; its state (translation, angles) lives in the scene's arrays."""

    name: str
    index: int
    father: SceneObject | None
    brother: SceneObject | None
    color: tuple[float, float, float]
    point_numbers: list[int]
    first: int
    count: int
    axes: list[Axis]
    polygons: slice
    file: str = ""
    span: Span | None = None
    point_index: dict[int, int] = field(default_factory=dict)  # point number -> global index

    def __repr__(self) -> str:
        return f"SceneObject({self.name!r}, index={self.index})"


@dataclass(frozen=True, slots=True)
class SceneState:
    """A snapshot of what MOTION changes: every translation and every angle."""

    translations: np.ndarray
    axis_angles: np.ndarray


# ---------------------------------------------------------------- checking a body

@dataclass(slots=True)
class _DraftAxis:
    line: AxisLine
    positions: dict[str, PositionLine] = field(default_factory=dict)


@dataclass(slots=True, eq=False)
class _Draft:
    """An object as its lines describe it, before its references are resolved."""

    line: NameLine
    father: FatherLine | None = None
    brother: BrotherLine | None = None
    color: ColorLine | None = None
    points: dict[int, PointLine] = field(default_factory=dict)
    polygons: list[PolygonLine] = field(default_factory=list)
    axes: list[_DraftAxis] = field(default_factory=list)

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
    if isinstance(st, Points):
        return "POINTS"
    if isinstance(st, Polygons):
        return "POLYGONS"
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

    def collect(self, statements: list[Statement]) -> list[_Draft]:
        drafts: list[_Draft] = []
        current: _Draft | None = None
        axis: _DraftAxis | None = None  # the axis that named positions now belong to
        for st in statements:
            if isinstance(st, NameLine):
                if current is not None:
                    self.error(f"'{current.name}' has no END before NAME={st.name}; "
                               f"end it with END {current.name}", st.span)
                current = _Draft(st)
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
            axis = None
            if isinstance(st, FatherLine | BrotherLine | ColorLine):
                self._header(current, st)
            elif isinstance(st, Points):
                for p in st.lines:
                    first = current.points.get(p.number)
                    if first is not None:
                        self.error(f"point {p.number} of '{current.name}' is defined twice "
                                   f"(first on line {first.span.line})", p.number_span)
                    else:
                        current.points[p.number] = p
            elif isinstance(st, Polygons):
                current.polygons.extend(st.lines)
            elif isinstance(st, AxisLine):
                expected = len(current.axes) + 1
                if st.number != expected:
                    self.error(f"axis {st.number} of '{current.name}' is out of order: axes "
                               f"are numbered 1, 2, 3… and the next one is {expected}",
                               st.number_span)
                axis = _DraftAxis(st)
                current.axes.append(axis)
            elif isinstance(st, EndLine):
                if st.name != current.name:
                    self.error(f"END {st.name} does not match NAME={current.name} "
                               f"(line {current.line.span.line})", st.name_span)
                current = None
        if current is not None:
            self.error(f"missing END {current.name} at the end of the file "
                       f"('{current.name}' begins on line {current.line.span.line})",
                       self._end_of_file())
        return drafts

    def _header(self, draft: _Draft, st: FatherLine | BrotherLine | ColorLine) -> None:
        attr = {FatherLine: "father", BrotherLine: "brother", ColorLine: "color"}[type(st)]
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

    def _position(self, draft: _Draft, axis: _DraftAxis | None, st: PositionLine) -> None:
        if axis is None:
            self.error(f"the named position {st.name} is outside an AXIS; named positions "
                       "follow the AXIS line they belong to", st.name_span)
            return
        first = axis.positions.get(st.name)
        if first is not None:
            self.error(f"axis {axis.line.number} of '{draft.name}' already has a named "
                       f"position {st.name} (line {first.span.line})", st.name_span)
            return
        if not math.isfinite(st.degrees):
            self.error("a named position must be a finite number of degrees", st.span)
            return
        axis.positions[st.name] = st

    def _end_of_file(self) -> Span:
        lines = self.text.split("\n")  # numbered as the parser numbers them
        for number in range(len(lines), 0, -1):
            if lines[number - 1].strip():
                col = len(lines[number - 1].rstrip()) + 1
                return Span(self.file, number, col, number, col + 1)
        return Span(self.file, 1, 1, 1, 2)

    # -- pass 2: names, the tree, references

    def resolve(self, drafts: list[_Draft]) -> dict[str, _Draft]:
        """Check names and references; returns the drafts by name."""
        by_name: dict[str, _Draft] = {}
        for d in drafts:
            earlier = self.scene._by_name.get(d.name)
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

        fathers: dict[str, object] = {}   # draft name -> _Draft | SceneObject
        brothers: dict[str, object] = {}
        for d in drafts:
            for line, table, word in ((d.father, fathers, "father"), (d.brother, brothers, "brother")):
                if line is None:
                    continue
                target = by_name.get(line.name) or self.scene._by_name.get(line.name)
                if target is None:
                    self.error(f"unknown {word} '{line.name}'{_did_you_mean(line.name, known)}",
                               line.name_span)
                elif word == "brother" and target is d:
                    self.error(f"'{d.name}' cannot be its own brother", line.name_span)
                elif by_name.get(d.name) is d:
                    table[d.name] = target

        self._check_cycles(drafts, fathers)
        for d in drafts:
            if by_name.get(d.name) is not d:
                continue
            self._check_references(d, fathers.get(d.name), brothers.get(d.name))
        return by_name

    def _check_cycles(self, drafts: list[_Draft], fathers: dict[str, object]) -> None:
        reported: set[str] = set()
        for d in drafts:
            chain = [d.name]
            up = fathers.get(d.name)
            while isinstance(up, _Draft) and up.name not in chain:
                chain.append(up.name)
                up = fathers.get(up.name)
            if isinstance(up, _Draft) and up.name == d.name and d.name not in reported:
                reported.update(chain)
                path = " → ".join(f"'{n}'" for n in chain + [d.name])
                self.error(f"father cycle: {path}", d.father.name_span)
        for name in reported:
            fathers.pop(name, None)

    def _check_references(self, d: _Draft, father, brother) -> None:
        for poly in d.polygons:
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
                if axis_direction(*coords) is None:
                    self.error(f"the three points of axis {axis.line.number} of '{d.name}' lie "
                               "on one line, so they define no axis", axis.line.span)

    def _point(self, d: _Draft, father, brother, ref: Ref):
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
        numbers = owner.points if isinstance(owner, _Draft) else owner.point_index
        if ref.number not in numbers:
            whose = {"own": f"'{d.name}'", "father": f"the father '{owner.name}'",
                     "brother": f"the brother '{owner.name}'"}[ref.kind]
            self.error(f"{whose} has no point {ref.number}", ref.span)
            return None
        return (owner, ref.number)

    def _coordinates(self, key) -> tuple[float, float, float]:
        owner, number = key
        if isinstance(owner, _Draft):
            return owner.points[number].xyz
        return tuple(self.scene._rest[owner.point_index[number]])

    def check(self, statements: list[Statement]) -> list[_Draft]:
        drafts = self.collect(statements)
        self.resolve(drafts)
        if self.errors:
            self.errors.sort(key=lambda e: (e.span.line, e.span.col) if e.span else (0, 0))
            raise MopErrors(self.errors)
        return drafts


# ---------------------------------------------------------------- the scene

class Scene:
    """Every object loaded so far, their state, and their pose.

    State arrays (replaced, longer, when a body is loaded):
    `translations` (n_objects, 3), each object's d in its father's frame, and
    `axis_angles` (n_axes,) in degrees, the axes of the objects in load order."""

    def __init__(self) -> None:
        self.objects: list[SceneObject] = []
        self._by_name: dict[str, SceneObject] = {}
        self.translations = np.zeros((0, 3))
        self.axis_angles = np.zeros(0)
        self._rest = np.zeros((0, 3))
        self._poly_vertices = np.zeros(0, dtype=np.int32)
        self._poly_start = np.zeros(1, dtype=np.int32)
        self._poly_object = np.zeros(0, dtype=np.int32)
        self._model = self._build_model()
        self._pose: Pose | None = None
        self._posed_state: tuple[bytes, bytes] | None = None

    # -- loading

    def load_body(self, path: str | os.PathLike, text: str | None = None) -> list[SceneObject]:
        """Add the objects of a body file and return them. With `text`, that is
        the body and `path` only names it in messages. Raises `MopErrors` with
        every problem in the file; then the scene is unchanged."""
        file = os.fspath(path)
        if text is None:
            text = read_body_text(file)
        statements = parse_body(text, file)
        drafts = _BodyChecker(file, text, self).check(statements)
        return self._add(drafts, file)

    def _add(self, drafts: list[_Draft], file: str) -> list[SceneObject]:
        """Commit checked drafts; nothing here can fail on user input."""
        n_obj = len(self.objects)
        n_pts = len(self._rest)
        n_poly = len(self._poly_object)
        n_ax = len(self.axis_angles)
        by_name = dict(self._by_name)

        new: list[SceneObject] = []
        rest, poly_vertices, poly_counts, poly_object = [], [], [], []
        for i, d in enumerate(drafts):
            numbers = list(d.points)
            color = (1.0, 1.0, 1.0)
            if d.color is not None:
                v = d.color.values
                color = (v[0], v[0], v[0]) if len(v) == 1 else (v[0], v[1], v[2])
            obj = SceneObject(name=d.name, index=n_obj + i, father=None, brother=None,
                              color=color, point_numbers=numbers, first=n_pts, count=len(numbers),
                              axes=[], polygons=slice(0, 0), file=file, span=d.line.name_span,
                              point_index={n: n_pts + j for j, n in enumerate(numbers)})
            n_pts += len(numbers)
            rest.extend(d.points[n].xyz for n in numbers)
            by_name[d.name] = obj
            new.append(obj)

        all_rest = np.concatenate([self._rest, np.array(rest, dtype=np.float64).reshape(-1, 3)])
        for d, obj in zip(drafts, new):
            obj.father = by_name[d.father.name] if d.father else None
            obj.brother = by_name[d.brother.name] if d.brother else None
            start = n_poly + len(poly_counts)
            for poly in d.polygons:
                poly_vertices.extend(self._global_index(obj, r) for r in poly.refs)
                poly_counts.append(len(poly.refs))
                poly_object.append(obj.index)
            obj.polygons = slice(start, n_poly + len(poly_counts))
            for a in d.axes:
                p1, p2, p3 = (all_rest[self._global_index(obj, r)] for r in a.line.refs)
                obj.axes.append(Axis(number=a.line.number, origin=p2.copy(),
                                     direction=axis_direction(p1, p2, p3),
                                     positions={k: v.degrees for k, v in a.positions.items()},
                                     slot=n_ax, span=a.line.span))
                n_ax += 1

        self.objects.extend(new)
        self._by_name = by_name
        self._rest = all_rest
        self.translations = np.concatenate([self.translations, np.zeros((len(new), 3))])
        self.axis_angles = np.concatenate([self.axis_angles, np.zeros(n_ax - len(self.axis_angles))])
        self._poly_vertices = np.concatenate([self._poly_vertices,
                                              np.array(poly_vertices, dtype=np.int32)])
        starts = self._poly_start[-1] + np.cumsum(poly_counts, dtype=np.int64)
        self._poly_start = np.concatenate([self._poly_start, starts.astype(np.int32)])
        self._poly_object = np.concatenate([self._poly_object, np.array(poly_object, dtype=np.int32)])
        self._model = self._build_model()
        self._pose = None
        return new

    @staticmethod
    def _global_index(obj: SceneObject, ref: Ref) -> int:
        owner = {"own": obj, "father": obj.father, "brother": obj.brother}[ref.kind]
        return owner.point_index[ref.number]

    def _build_model(self) -> PoseModel:
        return PoseModel(**self._model_arrays())

    def _model_arrays(self) -> dict:
        """The static structure of the scene, as PoseModel's keyword arguments."""
        axes = [(o.index, a) for o in self.objects for a in o.axes]
        return dict(
            rest_points=self._rest,
            point_object=np.repeat(np.arange(len(self.objects)), [o.count for o in self.objects]),
            object_father=[o.father.index if o.father else -1 for o in self.objects],
            axis_object=[i for i, _ in axes],
            axis_origin=np.array([a.origin for _, a in axes]).reshape(-1, 3),
            axis_direction=np.array([a.direction for _, a in axes]).reshape(-1, 3),
            poly_vertices=self._poly_vertices,
            poly_start=self._poly_start,
            poly_object=self._poly_object,
        )

    # -- lookups

    def get(self, name: str) -> SceneObject:
        obj = self._by_name.get(name)
        if obj is None:
            raise MopError(unknown_object(name, self._by_name))
        return obj

    def _axis(self, name: str, axis: int) -> Axis:
        obj = self.get(name)
        if not 1 <= axis <= len(obj.axes):
            raise MopError(f"object '{name}' has no axis {axis}")
        return obj.axes[axis - 1]

    def _named(self, name: str, axis: int, position: str) -> float:
        a = self._axis(name, axis)
        value = a.positions.get(position)
        if value is None:
            hint = _did_you_mean(position, a.positions)
            if not hint:
                hint = (f" (it has {', '.join(a.positions)})" if a.positions
                        else " (it has no named positions)")
            raise MopError(f"axis {axis} of '{name}' has no named position '{position}'{hint}")
        return value

    # -- what MOTION changes

    def rotate(self, name: str, axis: int, degrees: float) -> None:
        slot = self._axis(name, axis).slot
        self.axis_angles[slot] += _finite(degrees)

    def move(self, name: str, dx: float, dy: float, dz: float) -> None:
        index = self.get(name).index
        self.translations[index] += (_finite(dx), _finite(dy), _finite(dz))

    def position(self, name: str, axis: int, position: str) -> None:
        value = self._named(name, axis, position)
        self.axis_angles[self._axis(name, axis).slot] = value

    # -- queries

    def angle(self, name: str, axis: int) -> float:
        return float(self.axis_angles[self._axis(name, axis).slot])

    def togo(self, name: str, axis: int, position: str) -> float:
        return self._named(name, axis, position) - self.angle(name, axis)

    def translation(self, name: str) -> tuple[float, float, float]:
        x, y, z = self.translations[self.get(name).index]
        return (float(x), float(y), float(z))

    def angles(self, name: str) -> dict[int, float]:
        return {a.number: float(self.axis_angles[a.slot]) for a in self.get(name).axes}

    # -- the picture

    def pose(self) -> Pose:
        """The current pose. It is kept until the state changes (a Pose is
        read-only), and the state is compared by value, so writing into
        `translations` or `axis_angles` directly is as good as calling `rotate`."""
        state = (self.translations.tobytes(), self.axis_angles.tobytes())
        if self._pose is None or state != self._posed_state:
            self._pose = self._model.pose(self.translations, self.axis_angles)
            self._posed_state = state
        return self._pose

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The min and max corners of every posed point; zeros for a scene with no points."""
        points = self.pose().points
        if len(points) == 0:
            return np.zeros(3), np.zeros(3)
        return points.min(axis=0), points.max(axis=0)

    def copy_state(self) -> SceneState:
        return SceneState(self.translations.copy(), self.axis_angles.copy())

    def restore_state(self, state: SceneState) -> None:
        """Put back a snapshot. Objects loaded after it was taken keep their state."""
        n_obj, n_ax = len(state.translations), len(state.axis_angles)
        if n_obj > len(self.translations) or n_ax > len(self.axis_angles):
            raise ValueError("the snapshot belongs to another scene")
        self.translations[:n_obj] = state.translations
        self.axis_angles[:n_ax] = state.axis_angles


def _finite(value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise MopError("numbers must be finite")
    return value
