"""Evaluating MOP expressions — by the compiler itself, never by Python's eval.

Values are numbers (float) or strings. One evaluator serves both scalars (the
arguments of statements) and numpy arrays of T (RATE formulas), by the library
of functions it is given."""

from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Callable, Iterator, Mapping

import numpy as np

from . import ast
from .runtime.errors import MopError

Value = float | str

# Names every program can use without binding them.
CONSTANTS = {"PI": math.pi}


@dataclass(frozen=True, slots=True)
class Function:
    """A built-in function: how many arguments it takes, what they are (as a
    signature shows them) and what it gives."""

    name: str
    least: int
    most: int | None  # None: any number
    params: str
    doc: str
    query: bool = False  # asks the compile-time pose, so it is not allowed where the pose is unknown

    @property
    def signature(self) -> str:
        return f"{self.name}({self.params})"


FUNCTIONS: dict[str, Function] = {f.name: f for f in (
    Function("SIN", 1, 1, "x", "sine of an angle in radians"),
    Function("COS", 1, 1, "x", "cosine of an angle in radians"),
    Function("TAN", 1, 1, "x", "tangent of an angle in radians"),
    Function("SQRT", 1, 1, "x", "square root"),
    Function("ABS", 1, 1, "x", "absolute value"),
    Function("MIN", 1, None, "a, b, …", "the least of its arguments"),
    Function("MAX", 1, None, "a, b, …", "the greatest of its arguments"),
    Function("FLOOR", 1, 1, "x", "the greatest whole number not above x (FLOOR(-2.5) is -3)"),
    Function("CEIL", 1, 1, "x", "the least whole number not below x (CEIL(2.1) is 3)"),
    Function("ROUND", 1, 1, "x", "the nearest whole number, halves away from zero (ROUND(2.5) is 3, "
             "ROUND(-2.5) is -3)"),
    Function("ANGLE", 2, 2, '"OBJ", axis', "the angle of an axis at the start of the statement's period",
             query=True),
    Function("TOGO", 3, 3, '"OBJ", axis, "NAME"',
             "how far an axis must turn to reach a named position, at the start of the period", query=True),
    Function("WEIGHT", 2, 2, '"OBJ", "SHAPE"', "how far an object is toward one of its shapes (0 to 1), at the "
             "start of the period", query=True),
    # The pose in space (docs/mop.md, "Asking where things are"): a place is an object's reference point.
    Function("X", 1, 2, '"OBJ"[, point]', "the x of an object's reference point (or of its point n) in the "
             "world, at the start of the period", query=True),
    Function("Y", 1, 2, '"OBJ"[, point]', "the y of an object's reference point (or of its point n) in the "
             "world, at the start of the period", query=True),
    Function("Z", 1, 2, '"OBJ"[, point]', "the z of an object's reference point (or of its point n) in the "
             "world, at the start of the period", query=True),
    Function("DISTANCE", 2, 2, '"A", "B"', "how far apart the reference points of two objects are, at the "
             "start of the period", query=True),
    Function("HEADING", 2, 2, '"A", "B"', "the direction from A's reference point to B's across the floor: "
             "degrees counter-clockwise from +X seen from above (+Z), from -180 to 180, at the start of the "
             "period", query=True),
)}
# The queries whose arguments are objects (a bare name is an object's there: mop/bare.py), by position.
OBJECT_ARGS = {"ANGLE": (0,), "TOGO": (0,), "WEIGHT": (0,), "X": (0,), "Y": (0,), "Z": (0,), "DISTANCE": (0, 1),
               "HEADING": (0, 1)}
# name → (least, most arguments), for the evaluator
ARITY = {f.name: (f.least, f.most) for f in FUNCTIONS.values()}
QUERIES = frozenset(f.name for f in FUNCTIONS.values() if f.query)
# The queries of where things are in space, which a body's reference points answer.
PLACE_QUERIES = frozenset({"X", "Y", "Z", "DISTANCE", "HEADING"})
# Those whose second argument is an axis of the first, and the one whose second is a shape of it.
AXIS_QUERIES = frozenset({"ANGLE", "TOGO"})
SHAPE_QUERIES = frozenset({"WEIGHT"})
assert AXIS_QUERIES | SHAPE_QUERIES | PLACE_QUERIES == QUERIES

SCALAR = {
    "SIN": math.sin, "COS": math.cos, "TAN": math.tan, "ABS": abs,
    "SQRT": lambda x: math.sqrt(x) if x >= 0 else math.nan,
    # Python's min and max take one iterable or several numbers: always give them numbers.
    "MIN": lambda *a: min(a), "MAX": lambda *a: max(a),
    # Floats, as every value is; + 0.0 makes CEIL(-0.5) 0, not -0.
    "FLOOR": lambda x: float(math.floor(x)) + 0.0, "CEIL": lambda x: float(math.ceil(x)) + 0.0,
    "ROUND": lambda x: _round_half_away(x),
}
VECTOR = {
    "SIN": np.sin, "COS": np.cos, "TAN": np.tan, "ABS": np.abs, "SQRT": np.sqrt,
    "MIN": lambda *a: np.minimum.reduce(np.broadcast_arrays(*a)),
    "MAX": lambda *a: np.maximum.reduce(np.broadcast_arrays(*a)),
    "FLOOR": lambda x: np.floor(x) + 0.0, "CEIL": lambda x: np.ceil(x) + 0.0,
    "ROUND": lambda x: _round_half_away(x, np),
}

Query = Callable[[str, tuple, ast.Func], float]


def _round_half_away(x, lib=math):
    """The nearest whole number, a half rounded away from zero, as animators
    count (Python's round and numpy's go to the even neighbour: 2.5 → 2).
    The fraction is taken after the floor, which is exact, so that
    0.49999999999999994 stays 0 (floor(x + 0.5) would make it 1)."""
    a = abs(x) if lib is math else np.abs(x)
    whole = lib.floor(a)
    whole = whole + (a - whole >= 0.5)
    return (math.copysign(float(whole), x) if lib is math else np.copysign(whole, x)) + 0.0


class Poisoned(Exception):
    """A name whose own definition failed (and was reported there): whatever
    uses it is dropped without a second, confusing error."""


def poisoned():
    raise Poisoned()


class Unbound(MopError):
    """A variable with no value here: the caller decides what that means."""


def subexpressions(expr: ast.Expr) -> Iterator[ast.Expr]:
    """An expression and every expression inside it, each before those it
    holds, left to right: the one walk of the tree that the finders of
    variables and queries (here and in the language server) share."""
    yield expr
    if isinstance(expr, ast.Func):
        for a in expr.args:
            yield from subexpressions(a)
    elif isinstance(expr, ast.Unary):
        yield from subexpressions(expr.operand)
    elif isinstance(expr, ast.Binary):
        yield from subexpressions(expr.left)
        yield from subexpressions(expr.right)


def variables(expr: ast.Expr) -> Iterator[ast.Var]:
    """Every variable an expression uses, in order of appearance."""
    return (e for e in subexpressions(expr) if isinstance(e, ast.Var))


def queries(expr: ast.Expr) -> Iterator[ast.Func]:
    """The calls of queries of the pose (ANGLE, TOGO, X …) inside an
    expression, in order of appearance."""
    return (e for e in subexpressions(expr) if isinstance(e, ast.Func) and e.name in QUERIES)


def uses_query(expr: ast.Expr) -> bool:
    return any(True for _ in queries(expr))


def evaluate(expr: ast.Expr, env: Mapping[str, object], query: Query | None = None, *,
             vector: bool = False, text: str | None = None):
    """The value of `expr` where names are looked up in `env` (a value, or a
    zero-argument callable giving one: a call's argument, evaluated where it is
    used). `query` answers the queries of the pose (ANGLE, TOGO, X, DISTANCE…);
    without one they are an error."""
    lib = VECTOR if vector else SCALAR

    def err(message: str, node) -> MopError:
        return MopError(message, node.span, text=text)

    def number(value, node):
        if isinstance(value, str):
            raise err(f"a string (\"{value}\") cannot be used in arithmetic", node)
        return value

    def ev(e):
        value = step(e)
        # Every value on the way stays finite: an overflow is refused at the
        # operation that made it, before SIN or a comparison meets an inf.
        if not vector and isinstance(value, float) and not math.isfinite(value):
            what = "the number is too large" if isinstance(e, ast.Number) else \
                "the result is too large: it overflows"
            raise err(f"{what} (numbers are at most about 1.8e308)", e)
        return value

    def step(e):
        if isinstance(e, ast.Number):
            return e.value
        if isinstance(e, ast.String):
            return e.value
        if isinstance(e, ast.Var):
            if e.name in env:
                v = env[e.name]
                return v() if callable(v) else v
            if e.name in CONSTANTS:
                return CONSTANTS[e.name]
            raise Unbound(f"'{e.name}' has no value here", e.span, text=text)
        if isinstance(e, ast.Unary):
            v = number(ev(e.operand), e.operand)
            return -v if e.op == "-" else v
        if isinstance(e, ast.Binary):
            a = number(ev(e.left), e.left)
            b = number(ev(e.right), e.right)
            if e.op == "+":
                return a + b
            if e.op == "-":
                return a - b
            if e.op == "*":
                return a * b
            if e.op == "/":
                if vector:
                    return np.divide(a, b, dtype=float)
                if b == 0:
                    raise err("division by zero", e.right)
                return a / b
            if not vector:
                try:
                    result = a ** b
                except (OverflowError, ZeroDivisionError):
                    raise err("the power is too large or divides by zero", e) from None
                if isinstance(result, complex):
                    raise err("a negative number to a fractional power has no real value", e)
                return result
            return np.power(np.asarray(a, dtype=float), b)
        if isinstance(e, ast.Func):
            if e.name not in ARITY:
                raise MopError(f"unknown function '{e.name}'", e.name_span, text=text)
            least, most = ARITY[e.name]
            if len(e.args) < least or (most is not None and len(e.args) > most):
                want = str(least) if least == most else f"at least {least}"
                raise err(f"{e.name} takes {want} argument{'s' if want != '1' else ''}", e)
            if e.name in QUERIES:
                if query is None:
                    raise err(f"{e.name} asks where an object is, which is not known here", e)
                return query(e.name, tuple(ev(a) for a in e.args), e)
            args = [number(ev(a), a) for a in e.args]
            result = lib[e.name](*args)
            if not vector and isinstance(result, float) and math.isnan(result):
                raise err(f"{e.name} has no value for {', '.join(f'{a:g}' for a in args)}", e)
            return result
        raise TypeError(f"not an expression: {e!r}")

    try:
        if vector:
            with np.errstate(all="ignore"):
                value = ev(expr)
        else:
            value = ev(expr)
    except OverflowError:
        raise err("the number is too large", expr) from None
    if not vector and isinstance(value, float) and not math.isfinite(value):
        raise err("the value is not a finite number", expr)
    return value
