"""Call expansion: the known list made into instances, every call of a routine
replaced by instances of the routine's statements, before anything is swept.

It exists apart from the sweep (`schedule.py`) because it decides which
statements run over which frames, and nothing yet about what they change:
binding declared or implicit parameters and FIRST/LAST, members without a
period taking the caller's period and rate, recursion bounded. An argument
that asks where an object is (ANGLE, TOGO) cannot be known yet; it is bound
as a thunk, which the sweep evaluates against the compile-time pose when the
routine's statement runs."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from . import ast
from .check import INSTRUCTIONS, MAX_FRAMES, Definitions
from .expr import Poisoned, evaluate, uses_query, variables
from .rates import LINEAR, Rate
from .runtime.errors import MopError

MAX_DEPTH = 100_000  # calls within calls: a walk may call itself once a step, for as long as the film
_REPEAT_WINDOW = 64  # how many enclosing calls are searched for one with the same routine and frames
MAX_INSTANCES = 1_000_000
# Statements that define rather than run: the checker has done them.
_DEFINITIONS = ("TABLE", "RATE", "FRAMES", "LOAD")

Query = Callable[[str, tuple, ast.Func], float]  # ANGLE or TOGO, its arguments, the call node


@dataclass(frozen=True, slots=True)
class Total:
    """What an instance changes in all over its period, known once its
    arguments are evaluated: the sweep adds it in, the source map, the hovers
    and the action map show it."""

    kind: str  # ROTATE: an axis turns (by ROTATE or POSITION); MOVE: an object moves; else SETTING
    target: object  # (object, axis number) for ROTATE; the object for MOVE; a SETTING's opcode
    value: object  # degrees; (dx, dy, dz) as an array; a SETTING's operands
    index: int = -1  # the axis slot (ROTATE) or the object's index (MOVE) that the change goes to


@dataclass(frozen=True, slots=True)
class Call:
    """A link of the chain of calls: shared by every instance below it, so a
    deep recursion costs one link a level, not a copy of the whole chain."""

    statement: ast.Statement
    routine: str
    period: tuple | None
    parent: Call | None
    depth: int


@dataclass
class Instance:
    """One statement made to run: by being known, or by a call (the chain of
    call statements that made it, outermost first)."""

    statement: ast.Statement
    env: dict
    start: int | None  # None: set-up, before frame 1
    end: int | None
    rate: Rate
    chain: Call | None  # the call that made it, and that call's caller…
    root: object = None  # the entry of the known list it came from: a statement or a group
    total: Total | None = None  # set by the sweep; None until it has run, or when it could not

    @property
    def calls(self) -> tuple[ast.Statement, ...]:
        """The call statements that made this instance, outermost first."""
        out = []
        link = self.chain
        while link is not None:
            out.append(link.statement)
            link = link.parent
        return tuple(reversed(out))

    @property
    def frames(self) -> int:
        return 0 if self.start is None else self.end - self.start + 1


def in_call(err: MopError, chain: Call | None) -> MopError:
    """Inside a routine, say which call gave the values that went wrong."""
    if chain is None or err.span is None or err.span.line == chain.statement.span.line:
        return err
    call = chain.statement
    return MopError(f"{err.message} (in {call.instruction.text} called at line {call.span.line})",
                    err.span, text=err.text)


def expand(d: Definitions, report: Callable[[MopError], None], query: Query) -> list[Instance]:
    """The instances of the known list of `d`. Problems go to `report`, and
    the instance they concern is dropped; `query` answers the ANGLE and TOGO
    of the thunks bound to parameters, when the sweep evaluates them."""
    return _Expander(d, report, query).run()


class _Reported(Exception):
    """A problem the checker has already reported: the instance is dropped."""


class _Expander:
    def __init__(self, d: Definitions, report: Callable[[MopError], None], query: Query):
        self.d = d
        self.report = report
        self.query = query
        self.instances: list[Instance] = []

    def fail(self, message: str, node) -> MopError:
        return MopError(message, node.span, text=self.d.text)

    def run(self) -> list[Instance]:
        work = [(item, dict(self.d.globals), None, None, item) for item in self.d.known]
        while work:
            item, env, inherited, calls, root = work.pop()
            try:
                period = self._period(item.period, env, inherited)
            except (_Reported, Poisoned):
                continue
            except MopError as err:
                self.report(in_call(err, calls))
                continue
            if period is not None and period[0] > period[1]:
                continue  # an empty period: the instance is not made
            if isinstance(item, ast.Group):
                work.extend((m, env, period, calls, root) for m in reversed(item.members)
                            if not isinstance(m, ast.Assign))
            elif item.instruction.text.upper() in INSTRUCTIONS:
                if not self._instance(item, env, period, calls, root):
                    break
            else:
                work.extend(self._call(item, env, period, calls, root))
        return self.instances

    def _instance(self, item: ast.Statement, env: dict, period, calls: Call | None, root) -> bool:
        """Make an instance of an instruction; False once there are too many."""
        if item.instruction.text.upper() in _DEFINITIONS:
            return True
        start, end, rate = period if period else (None, None, LINEAR)
        self.instances.append(Instance(item, env, start, end, rate, calls, root))
        if len(self.instances) > MAX_INSTANCES:
            self.report(self.fail(f"the program makes more than {MAX_INSTANCES} instances; "
                                  "is a routine calling itself without end?", item))
            return False
        return True

    def _call(self, item: ast.Statement, env: dict, period, calls: Call | None, root) -> list:
        """The routine's statement to expand for a call, with the callee's
        variables bound; none when the call cannot be made."""
        word = item.instruction.text
        routine = self.d.labels.get(word)
        if routine is None or len(item.args) != len(routine.params):
            return []  # reported by the checker
        depth = calls.depth + 1 if calls is not None else 1
        if depth > MAX_DEPTH or _repeats(calls, word, period):
            self.report(self.fail(f"runaway recursion: {word} calls itself over the same frames again and "
                                  "again; a routine that calls itself needs a frame period that runs out"
                                  if depth <= MAX_DEPTH else
                                  f"runaway recursion: calls of {word} nest more than {MAX_DEPTH} deep", item))
            return []
        callee = dict(self.d.globals)
        try:
            for name, arg in zip(routine.params, item.args):
                callee[name] = self._argument(arg, env)
        except Poisoned:
            return []
        except MopError as err:
            self.report(in_call(err, calls))
            return []
        if period is not None:
            callee["FIRST"], callee["LAST"] = float(period[0]), float(period[1])
        return [(routine.item, callee, period, Call(item, word, period, calls, depth), root)]

    def _period(self, period: ast.Period | None, env: dict, inherited):
        """(start, end, rate) of a frame period; a statement without one has its caller's."""
        if period is None:
            return inherited
        bounds = []
        for e in (period.start, period.end):
            v = evaluate(e, env, text=self.d.text)
            if isinstance(v, str):
                raise self.fail("a frame number is a number, not a string", e)
            if abs(v - round(v)) > 1e-9:
                raise self.fail(f"frame numbers are whole numbers, not {v:g} (FLOOR, CEIL or ROUND make one)", e)
            bounds.append(int(round(v)))
        start, end = bounds
        if start < 1 and end >= start:
            raise self.fail(f"frames are counted from 1; this period starts at frame {start}", period.start)
        if end > MAX_FRAMES:
            raise self.fail(f"a film has at most {MAX_FRAMES} frames", period.end)
        rate = self.d.rates.get(period.rate.text) if period.rate is not None else LINEAR
        if rate is None:
            raise _Reported()
        return (start, end, rate)

    def _argument(self, arg: ast.Expr, env: dict):
        """A call's argument: its value now, or — when it asks where an object
        is — a thunk evaluated where the routine uses it."""
        if uses_query(arg) or any(callable(env.get(v.name)) for v in variables(arg)):
            return lambda: evaluate(arg, env, self.query, text=self.d.text)
        return evaluate(arg, env, text=self.d.text)


def _repeats(chain: Call | None, routine: str, period) -> bool:
    """A call of a routine over the frames an enclosing call of it already
    covers: with no conditionals in MOP, it would do so forever."""
    key = period[:2] if period else None
    for _ in range(_REPEAT_WINDOW):
        if chain is None:
            return False
        if chain.routine == routine and (chain.period[:2] if chain.period else None) == key:
            return True
        chain = chain.parent
    return False
