"""Call expansion: the known list made into instances, every call of a routine
replaced by instances of the routine's statements, before anything is swept.

It exists apart from the sweep (`schedule.py`) because it decides which
statements run over which frames, and nothing yet about what they change:
binding declared or implicit parameters and FIRST/LAST, members without a
period taking the caller's period and rate, recursion bounded. A call bounds
what it starts: an instance it makes (through any depth of calls, its own
recursion included) moves nothing outside the call's frames, its change
integrated over its own period at its rate and cut — not compressed — to
them; what was cut is reported once, at the call that cut it. An argument
that asks where an object is (ANGLE, TOGO) cannot be known yet; it is bound
as a thunk, which the sweep evaluates against the compile-time pose when the
routine's statement runs."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import ast
from .check import INSTRUCTIONS, MAX_FRAMES, Definitions, fixed_frames
from .expr import Poisoned, evaluate, uses_query, variables
from .rates import LINEAR, Rate
from .runtime.errors import MopError, MopWarning
from .runtime.opcodes import OpInfo

MAX_DEPTH = 100_000  # calls within calls: a walk may call itself once a step, for as long as the film
_REPEAT_WINDOW = 64  # how many enclosing calls are searched for one with the same routine and frames
# Every statement, group and call the expansion takes up is a step. A call
# that makes two calls doubles the work at each level, so a few lines can ask
# for 2^100 steps; this bound stops them within seconds, and is 700 times the
# minute film's 689 steps (docs/limits.md).
MAX_STEPS = 500_000
# The sweep works out each instance's change frame by frame: the frames of
# all instances together, a few seconds of that work (the minute film's are
# 12,760). Without it, 2^17 leaves of a tree of calls over a million
# frames each would take within the steps and run for an hour.
MAX_INSTANCE_FRAMES = 500_000_000
# Statements that define rather than run: the checker has done them.
_DEFINITIONS = ("TABLE", "RATE", "FRAMES", "LOAD")

Query = Callable[[str, tuple, ast.Func], float]  # ANGLE or TOGO, its arguments, the call node


@dataclass(frozen=True, slots=True)
class Total:
    """What an instance changes in all over its period, known once its
    arguments are evaluated: the sweep adds it in, the source map, the hovers
    and the action map show it."""

    kind: str  # ROTATE: an axis turns (by ROTATE or POSITION); MOVE: an object moves; SHAPE: a weight; else SETTING
    target: object  # (object, axis number) for ROTATE; the object for MOVE; (object, shape) for SHAPE; a SETTING's opcode
    value: object  # degrees; (dx, dy, dz) as an array; a SHAPE's change of weight; a SETTING's operands
    index: int = -1  # the axis slot (ROTATE), the object's index (MOVE) or the shape's (SHAPE) it goes to

    # What each kind holds, read as its type (the sweep makes each kind so).
    @property
    def turned(self) -> float:
        """A ROTATE's degrees."""
        assert self.kind == "ROTATE" and isinstance(self.value, float), "a turn is by degrees"
        return self.value

    @property
    def moved(self) -> np.ndarray:
        """A MOVE's (dx, dy, dz)."""
        assert self.kind == "MOVE" and isinstance(self.value, np.ndarray), "a move is by (dx, dy, dz)"
        return self.value

    @property
    def shaped(self) -> float:
        """A SHAPE's change of weight."""
        assert self.kind == "SHAPE" and isinstance(self.value, float), "a shape changes by a weight"
        return self.value

    @property
    def amount(self) -> float | np.ndarray:
        """How far a turn, a move or a shape goes, whichever it is."""
        return self.moved if self.kind == "MOVE" else self.shaped if self.kind == "SHAPE" else self.turned

    @property
    def setting(self) -> tuple[OpInfo, tuple]:
        """A SETTING's opcode and operands."""
        assert self.kind == "SETTING" and isinstance(self.target, OpInfo) and isinstance(self.value, tuple), \
            "a setting is an opcode and its operands"
        return self.target, self.value


@dataclass(frozen=True, slots=True)
class Call:
    """A link of the chain of calls: shared by every instance below it, so a
    deep recursion costs one link a level, not a copy of the whole chain."""

    statement: ast.Statement
    routine: str
    period: tuple | None
    parent: Call | None
    depth: int
    # The frames this call and every call around it allow (first, last):
    # nothing they make moves outside them. None: no call with a period.
    bound: tuple[int, int] | None = None
    frames: tuple[int, int] | None = None  # (start, end) of its period, which _repeats compares
    # The values its arguments were bound to, in order (a thunk for one that
    # asks where an object is): what the action map shows the call with.
    args: tuple = ()


@dataclass(slots=True)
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
    bound: tuple[int, int] | None = None  # its calls' frames (Call.bound)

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
    def period(self) -> tuple[int, int] | None:
        """(start, end) of its period; None at set-up. The two ends are set
        together: an instance's period is a whole period or none."""
        if self.start is None:
            return None
        assert self.end is not None, "a period has both ends"
        return self.start, self.end

    @property
    def timed_period(self) -> tuple[int, int]:
        """(start, end) of the period of an instance that is not at set-up."""
        period = self.period
        assert period is not None, "asked only of a timed instance"
        return period

    @property
    def frames(self) -> int:
        """The length of its period, over which its change is integrated."""
        period = self.period
        return 0 if period is None else period[1] - period[0] + 1

    @property
    def applied(self) -> tuple[int, int] | None:
        """The frames it moves anything on: its period, cut to the frames of
        the calls that made it; None at set-up."""
        period = self.period
        if period is None or self.bound is None:
            return period
        return (max(period[0], self.bound[0]), min(period[1], self.bound[1]))

    def progress(self, frames: int) -> tuple[int, np.ndarray]:
        """The first frame it moves anything on, and how far along its change
        is (its rate's C) before that frame and at the end of it and of each
        frame after, up to the last frame it moves on (its applied frames,
        cut to the film's `frames`). The differences are the share of its
        change on each of those frames."""
        applied, period = self.applied, self.period
        assert applied is not None and period is not None, "only a timed instance progresses"
        (first, last), start = applied, period[0]
        c = self.rate.fractions(self.frames)
        return first, c[first - start:max(min(last, frames) - start + 2, first - start)]


def in_call(err: MopError, chain: Call | None) -> MopError:
    """Inside a routine, say which call gave the values that went wrong."""
    if chain is None or err.span is None or err.span.line == chain.statement.span.line:
        return err
    call = chain.statement
    kind = MopWarning if err.severity == "warning" else MopError
    return kind(f"{err.message} (in {call.instruction.text} called at line {call.span.line})",
                err.span, text=err.text)


def expand(d: Definitions, report: Callable[[MopError], None], query: Query) -> list[Instance]:
    """The instances of the known list of `d`. Problems go to `report`, and
    the instance they concern is dropped; `query` answers the ANGLE and TOGO
    of the thunks bound to parameters, when the sweep evaluates them."""
    return _Expander(d, report, query).run()


# What an item of the known list or of a routine is, for the expansion (a
# group is its members, in the order they are taken from the work list).
_DEFINITION, _INSTRUCTION, _CALL = "definition", "instruction", "call"


# A group's kind is its members, last first, as the work list pops them.
_Kind = str | tuple[ast.Statement | ast.Group, ...]
# A frame period made numbers: (start, end, rate).
_Period = tuple[int, int, Rate]


def _kind(item: ast.Statement | ast.Group) -> _Kind:
    if isinstance(item, ast.Group):
        return tuple(m for m in reversed(item.members) if not isinstance(m, ast.Assign))
    word = item.instruction.text.upper()
    if word in _DEFINITIONS:
        return _DEFINITION
    return _INSTRUCTION if word in INSTRUCTIONS else _CALL


class _Reported(Exception):
    """A problem the checker has already reported: the instance is dropped."""


class _Expander:
    def __init__(self, d: Definitions, report: Callable[[MopError], None], query: Query):
        self.d = d
        self.report = report
        self.query = query
        self.instances: list[Instance] = []
        # What calls cut, by (the call statement that cut, the side):
        # [the call, whether it cut its own recursion, how far the cut ran, the frames it cut at].
        self.cuts: dict[tuple, list] = {}
        self.steps = 0  # statements, groups and calls taken up, against MAX_STEPS
        self.instance_frames = 0  # the frames the instances made so far move on, against MAX_INSTANCE_FRAMES
        self.fixed: dict[int, object] = {}  # id of a routine's item → fixed_frames of it
        self.arg_facts: dict[int, tuple[bool, tuple[str, ...]]] = {}  # id of an argument → (asks the pose, its variables)

    def fail(self, message: str, node) -> MopError:
        return MopError(message, node.span, text=self.d.text)

    def run(self) -> list[Instance]:
        # (item, its variables, the period it inherits, the call it is in, the entry of the known list it is of)
        work: list[tuple[ast.Statement | ast.Group, dict, _Period | None, Call | None, ast.Statement | ast.Group]]
        work = [(item, dict(self.d.globals), None, None, item) for item in self.d.known]
        pop, push = work.pop, work.append
        kinds: dict[int, _Kind] = {}  # id of an item → what it is: its members if a group
        while work:
            item, env, inherited, calls, root = pop()
            self.steps += 1
            if self.steps > MAX_STEPS:
                # A film cut short at an arbitrary step would be wrong; none is made.
                self.report(self._too_many_steps(item, calls, root))
                return []
            kind = kinds.get(id(item))
            if kind is None:
                kind = kinds[id(item)] = _kind(item)
            if kind is _DEFINITION:
                continue
            if item.period is None:
                period = inherited
            else:
                try:
                    period = self._period(item.period, env)
                except (_Reported, Poisoned):
                    continue
                except MopError as err:
                    self.report(in_call(err, calls))
                    continue
                if period[0] > period[1]:
                    continue  # an empty period: the instance is not made
            if isinstance(kind, tuple):
                for m in kind:
                    push((m, env, period, calls, root))
            elif kind is _INSTRUCTION:
                assert isinstance(item, ast.Statement), "a group's kind is its members"
                self._instance(item, env, period, calls, root)
                if self.instance_frames > MAX_INSTANCE_FRAMES:
                    self.report(self._too_many_frames(calls, root))
                    return []
            else:
                assert isinstance(item, ast.Statement), "a group's kind is its members"
                work.extend(self._call(item, env, period, calls, root))
        for warning in self._cut_warnings():
            self.report(warning)
        return self.instances

    def _instance(self, item: ast.Statement, env: dict, period: _Period | None, calls: Call | None, root) -> None:
        """Make an instance of an instruction."""
        bound = calls.bound if calls is not None else None
        if period is not None and calls is not None and bound is not None and \
                not self._within(period[0], period[1], calls):
            return  # nothing of it is inside its calls' frames
        start, end, rate = period if period else (None, None, LINEAR)
        inst = Instance(item, env, start, end, rate, calls, root, bound=bound)
        self.instances.append(inst)
        applied = inst.applied
        if applied is not None:
            first, last = applied
            self.instance_frames += last - first + 1

    def _too_many_steps(self, item, calls: Call | None, root) -> MopError:
        """The one error of a program that expands past MAX_STEPS, at the
        entry of the known list being expanded, naming the calls it was in."""
        return self.fail(f"the program expands past {MAX_STEPS:,} steps (docs/limits.md){self._chain(item, calls, root)}"
                         ": a routine that calls routines twice or more doubles the work at each level", root)

    def _too_many_frames(self, calls: Call | None, root) -> MopError:
        """The one error of a program whose instances move on more than
        MAX_INSTANCE_FRAMES frames in all, at the entry being expanded."""
        return self.fail(f"the program's statement instances move on more than {MAX_INSTANCE_FRAMES:,} frames in "
                         f"all (docs/limits.md){self._chain(None, calls, root)}: each is worked out frame by frame, "
                         "and calls within calls multiply them", root)

    def _chain(self, item, calls: Call | None, root) -> str:
        """` in the calls …`: the calls being expanded, written short; or nothing."""
        names = []
        link = calls
        while link is not None:
            names.append(link.routine)
            link = link.parent
        names.reverse()
        if isinstance(item, ast.Statement) and item.instruction.text.upper() not in INSTRUCTIONS:
            names.append(item.instruction.text)  # the call about to be expanded
        if isinstance(root, ast.Group) and root.label is not None:
            names.insert(0, root.label.name.text)
        chain = fold_chain(names)
        if "×" in chain:
            chain += " (×n: n calls one inside another)"
        return f" in the calls {chain}" if names else ""

    def _call(self, item: ast.Statement, env: dict, period: _Period | None, calls: Call | None, root) -> list:
        """The routine's statement to expand for a call, with the callee's
        variables bound; none when the call cannot be made."""
        word = item.instruction.text
        routine = self.d.labels.get(word)
        if routine is None or len(item.args) != len(routine.params):
            return []  # reported by the checker
        if item.period is not None and self._fixed_frames(routine.item) is not None:
            return []  # a period for a routine that has frames of its own: reported by the checker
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
        outer = calls.bound if calls is not None else None
        if period is not None and calls is not None and outer is not None and \
                not self._within(period[0], period[1], calls):
            return []  # the call lies wholly outside its callers' frames
        bound = outer if period is None else (period[0], period[1]) if outer is None else \
            (max(outer[0], period[0]), min(outer[1], period[1]))
        link = Call(item, word, period, calls, depth, bound, period[:2] if period else None,
                    tuple(callee[name] for name in routine.params))
        return [(routine.item, callee, period, link, root)]

    def _fixed_frames(self, item):
        """fixed_frames of a routine's item, worked out once for all its calls."""
        key = id(item)
        if key not in self.fixed:
            self.fixed[key] = fixed_frames(self.d, item)
        return self.fixed[key]

    def _within(self, start: int, end: int, calls: Call) -> bool:
        """Whether frames start..end reach inside the frames the calls allow;
        what they cut is recorded for its warning."""
        assert calls.bound is not None, "asked only inside calls that bound their frames"
        first, last = calls.bound
        if end > last:
            self._cut(calls, "end", last, end)
        if start < first:
            self._cut(calls, "start", first, start)
        return start <= last and end >= first

    def _cut(self, calls: Call, side: str, at: int, reach: int) -> None:
        """Record a cut at the call that set the bound: the outermost whose frames end (or start) there."""
        index = 1 if side == "end" else 0
        link: Call | None = calls
        cutter = calls
        while link is not None and link.bound is not None and link.bound[index] == at:
            cutter = link
            link = link.parent
        # A cut of the routine's own recursion (a call of it inside the call that cut) is its last cycle.
        inner: Call | None = calls
        cycle = False
        while inner is not None and inner is not cutter:  # the cutter is on the chain: never past its end
            cycle = cycle or inner.routine == cutter.routine
            inner = inner.parent
        found = self.cuts.setdefault((id(cutter.statement), side), [cutter, False, reach, set()])
        found[1] = found[1] or cycle
        found[2] = max(found[2], reach) if side == "end" else min(found[2], reach)
        found[3].add(at)

    def _cut_warnings(self) -> list[MopError]:
        """One warning a call that cut what it started, at its frame period."""
        out = []
        for (_, side), (cutter, cycle, farthest, ats) in self.cuts.items():
            st = cutter.statement
            what = f"the last cycle of {cutter.routine}" if cycle else cutter.routine
            at = min(ats) if side == "end" else max(ats)
            if side == "end":
                message = (f"{what} is cut at frame {at}, where this call ends: its statements would run "
                           f"to frame {farthest}")
            else:
                message = (f"{what} is cut before frame {at}, where this call starts: its statements would "
                           f"start at frame {farthest}")
            if len(ats) > 1:
                message += f" (and it is cut so in {len(ats) - 1} more call{'s' if len(ats) > 2 else ''} of it)"
            node = st.period if st.period is not None else st.instruction
            out.append(in_call(MopWarning(message, node.span, text=self.d.text), cutter.parent))
        return out

    def _period(self, period: ast.Period, env: dict) -> _Period:
        """(start, end, rate) of a frame period."""
        bounds = []
        for e in (period.start, period.end):
            v = _frame_number(e, env)
            if v is None:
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
        facts = self.arg_facts.get(id(arg))
        if facts is None:  # once an argument, not once a call: the walk of its tree cost a tenth of the expansion
            facts = self.arg_facts[id(arg)] = (uses_query(arg), tuple(v.name for v in variables(arg)))
        queried, names = facts
        if queried or any(callable(env.get(name)) for name in names):
            return lambda: evaluate(arg, env, self.query, text=self.d.text)
        return evaluate(arg, env, text=self.d.text)


def _frame_number(e: ast.Expr, env: dict):
    """The value of the frame numbers most periods are written with — a
    number, a variable, `FIRST + 12` — without the general evaluator, which
    costs most of a step; None for anything else, which it then evaluates."""
    if isinstance(e, ast.Number):
        return e.value if math.isfinite(e.value) else None
    if isinstance(e, ast.Var):
        v = env.get(e.name)
        return v if isinstance(v, float) else None
    if isinstance(e, ast.Binary) and e.op in ("+", "-") and isinstance(e.left, ast.Var) \
            and isinstance(e.right, ast.Number):
        v = env.get(e.left.name)
        if not isinstance(v, float) or not math.isfinite(e.right.value):
            return None
        v = v + e.right.value if e.op == "+" else v - e.right.value
        return v if math.isfinite(v) else None  # the evaluator says where it overflowed
    return None


def fold_chain(names: list[str], shown: int = 8) -> str:
    """A chain of calls, outermost first, written short: a routine, or a few
    routines, repeated one inside another is written once with the count of
    the repeats (`W ×98`: W in W, 98 deep; `(A calls B) ×40`), and a long
    chain keeps its two ends."""
    parts = []
    i = 0
    while i < len(names):
        best_k, best_r = 1, 1
        for k in range(1, 5):
            block = names[i:i + k]
            r = 1
            while names[i + r * k:i + (r + 1) * k] == block:
                r += 1
            if r > 1 and r * k > best_r * best_k:
                best_k, best_r = k, r
        block = names[i:i + best_k]
        if best_r == 1:
            parts.append(block[0])
        else:
            inner = block[0] if best_k == 1 else f"({' calls '.join(block)})"
            parts.append(f"{inner} ×{best_r}")
        i += best_k * best_r
    if len(parts) > shown:
        parts = parts[:shown // 2] + ["…"] + parts[-(shown // 2):]
        return " calls ".join(parts) + f" ({len(names)} calls deep)"
    return " calls ".join(parts)


def _repeats(chain: Call | None, routine: str, period) -> bool:
    """A call of a routine over the frames an enclosing call of it already
    covers: with no conditionals in MOP, it would do so forever."""
    key = period[:2] if period else None
    for _ in range(_REPEAT_WINDOW):
        if chain is None:
            return False
        if chain.frames == key and chain.routine == routine:
            return True
        chain = chain.parent
    return False
