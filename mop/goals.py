"""Goals: statements that say where a thing must be when their period ends,
not how far it moves. The paper's named positions are goals — "when one wants
the arm to go straight, regardless of the position it is in, it is only
necessary to give an instruction that the forearm go to position OPEN".

The rule (docs/mop.md, "Named positions are goals"): a goal reaches its
target exactly on the last frame of its period, with every other
contribution to what it sets counted — the set-up, everything before its
period, and every other statement that changes it within the period. Its
total is solved for: target − (the value before its period) − (the others'
changes within it). Goals on one channel whose periods overlap are solved
together: with the same target they are one goal, reached at the end of
each (the one that ends first makes the move; the others add only what
keeps the target against other changes); with different targets they
contradict each other, which is an error.

It exists apart from the sweep (`schedule.py`) because the rule is one for
every goal-directed statement. A goal kind is a channel and a target: for
POSITION the channel is one axis (its slot), the target the named angle. A
goal that sets several numbers — a `MOVE … TO` a point, say — is one goal a
number (a channel each: the object's x, y and z), each solved by this same
rule; `Goal.channel` names which."""

from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Callable

from .expand import Instance

# The instructions that are goals, and what of the compiled film they set.
GOALS = {"POSITION": "ROTATE"}


@dataclass(frozen=True, slots=True)
class PlaceGoal:
    """`MOVE CHARLIE TO TABLE [SHORT BY d]` (classic `POSITION "CHARLIE",
    "TABLE"[, d]`): the object's reference point is at the target's on the
    last frame of the period, or `short` short of it on the line between
    them. Its three channels are the object's translation; since moving an
    object shifts its reference point by its father's rotation of the move,
    the total is found from where the point would be without it, exactly."""

    inst: Instance
    obj: int  # the object's index in the scene
    target: str  # the object whose reference point it goes to
    short: float  # how far short of it it stops

    @property
    def start(self) -> int | None:
        return self.inst.start

    @property
    def end(self) -> int | None:
        return self.inst.end


def place_conflicts(goals: list[PlaceGoal], conflict: Callable[[PlaceGoal, PlaceGoal], None]) -> list[PlaceGoal]:
    """The place goals that can be solved: two on one object whose periods
    overlap (or both at set-up) pursue it at once, and neither could count
    the other, so each such pair is reported and both are left out."""
    bad: set[int] = set()
    by_object: dict[int, list[PlaceGoal]] = {}
    for g in sorted(goals, key=lambda g: (g.obj, g.start or 0, g.end or 0, g.target, g.short)):
        by_object.setdefault(g.obj, []).append(g)
    for same in by_object.values():
        for i, a in enumerate(same):
            for b in same[i + 1:]:
                if a.start is None or b.start is None:
                    overlap = a.start is None and b.start is None  # both at set-up
                else:
                    assert a.end is not None  # a timed goal has both ends
                    overlap = b.start <= a.end
                if overlap:
                    conflict(a, b)
                    bad.update((id(a), id(b)))
    return [g for same in by_object.values() for g in same if id(g) not in bad]


@dataclass(frozen=True, slots=True)
class Goal:
    inst: Instance
    channel: tuple  # what it sets: ("ROTATE", slot)
    target: float  # the value it must reach
    name: str  # how the program names the target ("CLOSED")

    @property
    def start(self) -> int | None:
        return self.inst.start

    @property
    def end(self) -> int | None:
        return self.inst.end

    def done_by(self, frame: int) -> float:
        """How much of its total it has made by the end of `frame`: its rate's
        C over its whole period (a goal cut by its call is cut, not hurried)."""
        inst = self.inst
        assert inst.start is not None and inst.end is not None  # only a timed goal is done by a frame
        if frame < inst.start:
            return 0.0
        return float(inst.rate.fractions(inst.frames)[min(frame, inst.end) - inst.start + 1])


def order(goal: Goal) -> tuple:
    """The order goals are taken in: by what they are, never by where they
    were written, so that shuffling statements changes no bit."""
    inst = goal.inst
    return (goal.channel, inst.start or 0, inst.end or 0, inst.rate.name, goal.target)


Contradiction = Callable[[Goal, Goal, tuple[int, int] | None], None]


def clusters(goals: list[Goal], contradiction: Contradiction) -> list[list[Goal]]:
    """The goals grouped to be solved together: on one channel, those whose
    periods overlap, one after another (set-up goals are all at one moment).
    Two that overlap with different targets are reported, with the frames
    they share; each of a group with a contradiction is then solved alone."""
    out: list[list[Goal]] = []
    by_channel: dict[tuple, list[Goal]] = {}
    for g in sorted(goals, key=order):
        by_channel.setdefault(g.channel, []).append(g)
    for channel in sorted(by_channel):
        group: list[Goal] = []
        reach: int | None = None
        for g in by_channel[channel]:
            # The goals asked for are all at set-up or all timed (both ends or neither).
            if group and (g.start is None or (reach is not None and g.start <= reach)):
                group.append(g)
                if g.start is None:
                    reach = None
                else:
                    assert reach is not None and g.end is not None
                    reach = max(reach, g.end)
                continue
            if group:
                out.extend(_consistent(group, contradiction))
            group, reach = [g], g.end
        if group:
            out.extend(_consistent(group, contradiction))
    return out


def _consistent(group: list[Goal], contradiction: Contradiction) -> list[list[Goal]]:
    bad = False
    for i, a in enumerate(group):
        for b in group[i + 1:]:
            shared: tuple[int, int] | None = None
            if a.start is not None:
                # All of a group are timed when one is.
                assert b.start is not None and a.end is not None and b.end is not None
                shared = (max(a.start, b.start), min(a.end, b.end))
            if a.target != b.target and (shared is None or shared[0] <= shared[1]):
                contradiction(a, b, shared)
                bad = True
    return [[g] for g in group] if bad else [group]


def solve(group: list[Goal], remaining: Callable[[Goal], float]) -> dict[int, float] | None:
    """The total of each goal of a group, by id of its instance: what makes
    each reach its target at its last frame. `remaining(g)` is how far g's
    target is from where the channel will be at g's last frame counting
    everything but the group. Goals that end on the same frame share one
    constraint: the first of them (in `order`) carries it, the others add
    nothing. None when the constraints cannot all be met."""
    carriers: dict[int | None, Goal] = {}
    for g in sorted(group, key=order):
        carriers.setdefault(g.end, g)
    ends = sorted(carriers, key=lambda e: -1 if e is None else e)
    movers = [carriers[e] for e in ends]
    rows = [[1.0 if e is None else m.done_by(e) for m in movers] for e in ends]
    totals = _linear(rows, [remaining(carriers[e]) for e in ends])
    if totals is None:
        return None
    out = {id(g.inst): 0.0 for g in group}
    out.update({id(m.inst): x for m, x in zip(movers, totals)})
    return out


def _linear(a: list[list[float]], b: list[float]) -> list[float] | None:
    """x with a·x = b, by Gaussian elimination with partial pivoting, in
    plain floats (no BLAS, whose last bits differ from CPU to CPU); None when
    a is singular. A goal alone is a 1×1 system: x = b, exactly."""
    n = len(b)
    if n == 1:
        return [b[0] / a[0][0]] if a[0][0] != 0.0 else None
    m = [row[:] + [v] for row, v in zip(a, b)]
    for col in range(n):
        pivot = max(range(col, n), key=lambda r: abs(m[r][col]))
        if abs(m[pivot][col]) < 1e-12:
            return None
        m[col], m[pivot] = m[pivot], m[col]
        for r in range(col + 1, n):
            f = m[r][col] / m[col][col]
            if f != 0.0:
                m[r] = [x - f * y for x, y in zip(m[r], m[col])]
    x = [0.0] * n
    for r in range(n - 1, -1, -1):
        x[r] = (m[r][n] - sum(m[r][c] * x[c] for c in range(r + 1, n))) / m[r][r]
    return x
