"""What the language server knows of a body file (`*.body`): its problems,
found by loading it into a scene of its own with the runtime's loader, its
outline (each object with its axes and shapes) and its folds (objects,
POINTS, POLYGONS and SHAPE blocks)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from ..runtime.body import AxisLine, EndLine, NameLine, Points, Polygons, Shape, parse_body
from ..runtime.errors import MopError, MopErrors, Span
from ..runtime.scene import Scene
from .outline import Fold, Symbol, comment_folds
from .positions import Lines


@dataclass
class BodyAnalysis:
    """A body file as an editor has it: its problems, its statements, its outline and folds."""

    text: str
    file: str
    errors: list[MopError]
    statements: list
    encoding: str = "utf-16"

    @cached_property
    def lines(self) -> Lines:
        return Lines(self.text, self.encoding)

    def folding_ranges(self) -> list[Fold]:
        return sorted(_body_folds(self.statements) + comment_folds(self.lines.lines),
                      key=lambda f: (f.first, f.last))

    def symbols(self) -> list[Symbol]:
        """The objects of the body, each with its axes and shapes."""
        out: list[Symbol] = []
        current: Symbol | None = None
        for st in self.statements:
            if isinstance(st, NameLine):
                current = Symbol(st.name, "object", st.span, st.name_span, "object")
                out.append(current)
            elif current is not None:
                if isinstance(st, AxisLine):
                    current.children.append(Symbol(f"AXIS {st.number}", "axis", st.span, st.number_span, "axis"))
                elif isinstance(st, Shape):
                    last = st.lines[-1].span if st.lines else st.span
                    whole = Span(st.span.file, st.span.line, st.span.col, last.end_line or last.line,
                                 last.end_col or last.col)
                    current.children.append(Symbol(f"SHAPE {st.name}", "shape", whole, st.name_span, "shape"))
                current.span = Span(current.span.file, current.span.line, current.span.col,
                                    st.span.end_line or st.span.line, st.span.end_col or st.span.col)
        return out


def _body_folds(statements: list) -> list[Fold]:
    """Each object from its NAME line, its END left in sight, and each POINTS,
    POLYGONS and SHAPE block."""
    folds: list[Fold] = []
    start = None
    for st in statements:
        if isinstance(st, NameLine):
            start = st.span.line
        elif isinstance(st, EndLine) and start is not None:
            if st.span.line - 1 > start:
                folds.append(Fold(start, st.span.line - 1))
            start = None
        if isinstance(st, (Points, Polygons, Shape)) and st.lines:
            last = st.lines[-1].span.end_line or st.lines[-1].span.line
            if last > st.span.line:
                folds.append(Fold(st.span.line, last))
    return folds


def analyse_body(text: str, file: str, encoding: str = "utf-16") -> BodyAnalysis:
    """A body file as an editor has it: its problems, found by loading it into
    a scene of its own, and its statements."""
    errors: list[MopError] = []
    statements: list = []
    try:
        statements = parse_body(text, file)
        Scene().load_body(file, text=text)
    except MopErrors as err:
        errors = list(err.errors)
    except MopError as err:
        errors = [err]
    return BodyAnalysis(text, file, errors, statements, encoding)
