"""A body file's bulk — its point and polygon lines, nearly all of a large
body — read without lark (docs/performance.md, "Loading a large body").

lark's parser and its tree cost about a fifth of a millisecond a line: four
seconds for a body of 20,000 polygons. Here a line that is plainly a point
(`n x y z`) under POINTS or SHAPE, or plainly a polygon (`1 2: ↑3 -4`) under
POLYGONS, is read by one regular expression and blanked; lark then parses
what is left, the skeleton of keyword lines (and any line written in a way
this module does not read), in milliseconds; and each section gets its lines
back, in order. A blank line is nothing to the grammar, so the skeleton
parses as the whole text would, less those lines; the sections lark finds
in it are checked to hold every blanked line of their kind, so a line taken
for a point where the grammar reads it otherwise is caught, not guessed.

The result is the list of statements lark would have made of the text, or
None when the skeleton does not parse or a line is out of its place: the
caller then parses the text whole, and every syntax error is reported as it
always was."""

from __future__ import annotations

import gc
import re
from contextlib import contextmanager
from dataclasses import fields

from lark.exceptions import UnexpectedInput

from .body import MAX_NUMBER, PointLine, PolygonLine, Points, Polygons, Ref, Shape, Statement, _BodyTransformer, _parser, _whole
from .errors import Span

# The grammar's own terminals (grammar/body.lark): what it ignores between
# tokens, its NUMBER, its point references and a comment to the line's end.
_WS = r"[\t \f\r]"
_NUMBER = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_END = rf"{_WS}*(?:#.*)?"

# Whitespace between the four, so that each group is a whole word: lark's
# lexer reads such a word as one token of the kind it is (NUMBER's longest
# match is its first one), and `1 0.5-3 2`, which it reads as four, is left to it.
_POINT = re.compile(rf"{_WS}*(\d+){_WS}+({_NUMBER}){_WS}+({_NUMBER}){_WS}+({_NUMBER}){_END}")
# A reference's kinds begin with different characters, so lark's lexer splits
# `1-2:3` as this does, whitespace or none.
_POLYGON = re.compile(rf"{_WS}*(?::{_WS}*)*[↑^+-]?\d+(?:{_WS}*(?:[↑^+-]?\d+|:))*{_END}")
_REF = re.compile(r"[↑^+-]?\d+")
_KIND = {"↑": "father", "^": "father", "+": "father", "-": "brother"}
# A number of no more digits than MAX_NUMBER's is read as it stands (`_whole`).
_DIGITS = len(str(MAX_NUMBER))

# The first word of a line that changes which kind of line follows.
_WORD = re.compile(rf"{_WS}*([^\W\d]\w*)")
_SECTION = {"POINTS": "point", "SHAPE": "point", "POLYGONS": "polygon"}


def parse_bulk(text: str, file: str) -> list[Statement] | None:
    """The statements of `text`, as the grammar reads them, or None: then
    parse it whole (the text is not plainly valid, and its errors are lark's).
    The skeleton is parsed before any line is made into statements, so a text
    with an error costs little more here than the look at each line."""
    lines = text.split("\n")
    points: list[tuple[int, re.Match]] = []
    polygons: list[tuple[int, str]] = []
    context = None
    point_match, polygon_match, word_match = _POINT.fullmatch, _POLYGON.fullmatch, _WORD.match
    for number, line in enumerate(lines, 1):
        if context == "point":
            m = point_match(line)
            if m is not None:
                points.append((number, m))
                lines[number - 1] = ""
                continue
        elif context == "polygon" and polygon_match(line) is not None:
            polygons.append((number, line))
            lines[number - 1] = ""
            continue
        w = word_match(line)
        if w is not None:
            context = _SECTION.get(w.group(1).upper())
    if not points and not polygons:
        return None  # nothing to save: the caller's parse is the same work
    skeleton = "\n".join(lines)
    if not skeleton.endswith("\n"):
        skeleton += "\n"
    try:
        tree = _parser().parse(skeleton)
    except UnexpectedInput:
        return None
    statements = _BodyTransformer(file).transform(tree)
    with _no_collection():
        return _merge(statements, [(n, _point_line(file, n, m)) for n, m in points],
                      [(n, _polygon_line(file, n, line)) for n, line in polygons])


@contextmanager
def _no_collection():
    """The cycle collector held off while the lines are made: a line is five to
    eight small objects, none of them in a cycle, and the collector, counting
    them, ran over the whole growing heap again and again (half the time of
    the read, for the torus of docs/performance.md)."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


# The statements of the bulk are made by setting their slots, as their frozen
# dataclasses' __init__ would, in a third of its time (which was most of the
# read). tests/runtime/test_bodybulk.py holds them equal to lark's.
_new = object.__new__


def _setters(cls: type, *names: str):
    assert tuple(f.name for f in fields(cls)) == names, f"{cls.__name__}'s fields have changed"
    return tuple(getattr(cls, name).__set__ for name in names)


_SPAN = _setters(Span, "file", "line", "col", "end_line", "end_col")
_REF_SLOTS = _setters(Ref, "kind", "number", "text", "span")
_POINT_SLOTS = _setters(PointLine, "number", "number_span", "xyz", "span")
_POLYGON_SLOTS = _setters(PolygonLine, "refs", "span")


def _span(file: str, line: int, col: int, end_col: int,
          _file=_SPAN[0], _line=_SPAN[1], _col=_SPAN[2], _end_line=_SPAN[3], _end_col=_SPAN[4]) -> Span:
    s = _new(Span)
    _file(s, file)
    _line(s, line)
    _col(s, col)
    _end_line(s, line)
    _end_col(s, end_col)
    return s


def _point_line(file: str, number: int, m: re.Match,
                _number=_POINT_SLOTS[0], _number_span=_POINT_SLOTS[1], _xyz=_POINT_SLOTS[2],
                _whole_span=_POINT_SLOTS[3]) -> PointLine:
    start, end = m.span(1)
    digits = m.group(1)
    p = _new(PointLine)
    _number(p, int(digits) if len(digits) <= _DIGITS else _whole(digits))
    _number_span(p, _span(file, number, start + 1, end + 1))
    _xyz(p, (float(m.group(2)), float(m.group(3)), float(m.group(4))))
    _whole_span(p, _span(file, number, start + 1, m.end(4) + 1))
    return p


def _polygon_line(file: str, number: int, line: str,
                  _kind=_REF_SLOTS[0], _number=_REF_SLOTS[1], _text=_REF_SLOTS[2], _ref_span=_REF_SLOTS[3],
                  _refs=_POLYGON_SLOTS[0], _line_span=_POLYGON_SLOTS[1]) -> PolygonLine:
    if "#" in line:
        line = line.partition("#")[0]
    refs = []
    end = 0
    for m in _REF.finditer(line):
        word = m.group()
        kind = _KIND.get(word[0])
        if kind is None:
            kind, digits = "own", word
        else:
            digits = word[1:]
        start, end = m.span()
        r = _new(Ref)
        _kind(r, kind)
        _number(r, int(digits) if len(digits) <= _DIGITS else _whole(digits))
        _text(r, word)
        _ref_span(r, _span(file, number, start + 1, end + 1))
        refs.append(r)
    p = _new(PolygonLine)
    _refs(p, tuple(refs))
    _line_span(p, _span(file, number, refs[0].span.col, end + 1))
    return p


def _merge(statements: list[Statement], points: list[tuple[int, PointLine]],
           polygons: list[tuple[int, PolygonLine]]) -> list[Statement] | None:
    """Each blanked line back into the section it lies in: after its keyword
    and before the next statement. None if one lies anywhere else."""
    starts = [st.span.line for st in statements]
    out: list[Statement] = []
    taken = {"point": 0, "polygon": 0}
    for i, st in enumerate(statements):
        end = starts[i + 1] if i + 1 < len(statements) else 1 << 62
        if isinstance(st, Points | Shape):
            found = _within(points, taken, "point", starts[i], end)
            if found:
                lines = _in_order(st.lines, found)
                st = Points(lines, st.span) if isinstance(st, Points) else Shape(st.name, st.name_span, lines, st.span)
        elif isinstance(st, Polygons):
            found = _within(polygons, taken, "polygon", starts[i], end)
            if found:
                st = Polygons(_in_order(st.lines, found), st.span)
        out.append(st)
    if taken["point"] != len(points) or taken["polygon"] != len(polygons):
        return None  # a line outside every section of its kind, or before the first statement
    return out


def _within(entries: list, taken: dict[str, int], kind: str, start: int, end: int) -> tuple:
    """The entries of one kind on the lines strictly between `start` and `end`;
    entries before `start` not yet taken stay untaken, and so fail the merge."""
    i = taken[kind]
    if i < len(entries) and entries[i][0] <= start:
        return ()
    j = i
    while j < len(entries) and entries[j][0] < end:
        j += 1
    taken[kind] = j
    return tuple(node for _, node in entries[i:j])


def _in_order(parsed: tuple, found: tuple) -> tuple:
    """The section's lines lark read in the skeleton and those read here, by line."""
    if not parsed:
        return found
    return tuple(sorted(parsed + found, key=lambda node: node.span.line))
