"""Conflicts found before the film is made: an axis turned out of its range
(an elbow bent the wrong way) and one object's surface passing into another's
(a car driving through a tree), each reported with its frames and the MOP
statements that moved the objects there.

The compiler knows the pose of every object at every frame before anything is
drawn (`Schedule`), so both kinds are found exactly: the range rule is the
runtime's (runtime/limits.py), the collision test too (runtime/contacts.py);
what is here is the part only the compiler can do — saying which statements
are to blame, in the program's own words. docs/mop.md ("Conflicts") says what
is checked and how the statements are chosen."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import SupportsFloat, cast

import numpy as np

from . import ast
from .check import type_message
from .expand import Instance
from .expr import Poisoned, evaluate
from .runtime.errors import MopError, MopWarning, Span, did_you_mean
from .runtime.limits import Ranged, angle_text, excursions, range_text
from .schedule import Schedule

# How much of a statement a message quotes.
QUOTE = 40
# A statement whose share of an excursion is smaller than this (in degrees)
# did not take the axis there.
SHARE = 1e-6
MODES = ("error", "warning", "off")


@dataclass(frozen=True)
class Policy:
    """What the compiler does with each kind of conflict: report it as an
    "error" (the program does not compile), as a "warning", or not look
    ("off"). Leaving a range is an error by default: the body says the joint
    cannot go there. Passing into another object is a warning: the picture
    can be made, and the director decides."""

    limits: str = "error"
    contacts: str = "warning"

    def __post_init__(self) -> None:
        for mode in (self.limits, self.contacts):
            if mode not in MODES:
                raise ValueError(f"a conflict policy is one of {', '.join(MODES)}, not {mode!r}")


@dataclass(frozen=True)
class Blame:
    """A statement of the plan that took part in a conflict: a statement of
    the known list, or the call of a routine whose statements did."""

    statement: ast.Statement
    detail: str  # what it did, in words: `ROTATE "INDEX2", 1, 90: +90°`

    @property
    def line(self) -> int:
        return self.statement.span.line

    def __str__(self) -> str:
        return f"line {self.line} ({self.detail})"


@dataclass
class Conflict:
    """One conflict: a stretch of frames, its worst frame, what happened and
    who is to blame. `where` is the place of the diagnostic when no
    statement is (an axis whose rest angle is outside its range)."""

    kind: str  # "limit" or "contact"
    first: int
    last: int
    worst: int
    what: str  # `INDEX2 axis 1 reaches 185° at frame 312 (its range is 0° to 100°)`
    when: str  # `out from frame 300, back in range at frame 330`
    summary: str  # for a table: `INDEX2 axis 1 reaches 185° (range 0° to 100°)`
    objects: tuple[str, ...]
    blamed: list[Blame]
    severity: str
    where: Span | None = None
    text: str | None = field(default=None, repr=False)

    @property
    def frames(self) -> str:
        return f"{self.first}" if self.first == self.last else f"{self.first}–{self.last}"

    @property
    def message(self) -> str:
        return "; ".join(part for part in (self.what, self.when, self.moved_by()) if part)

    def moved_by(self) -> str:
        if not self.blamed:
            if self.kind == "contact":
                return "no statement moves them there: they are so at rest, as the body files have them"
            return "no statement moves it there: it is so at rest, as the body file has it"
        names = [str(b) for b in sorted(self.blamed, key=lambda b: (b.line, b.statement.span.col))]
        listed = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
        return f"moved there by {listed}"

    def diagnostic(self, statement: ast.Statement | None = None) -> MopError:
        """The conflict as a diagnostic at one of its statements (by default
        the first blamed, which did the most)."""
        kind = MopWarning if self.severity == "warning" else MopError
        if statement is None and self.blamed:
            statement = self.blamed[0].statement
        span = statement.span if statement is not None else self.where
        return kind(self.message, span, text=self.text)

    def diagnostics(self) -> list[MopError]:
        """The conflict at every statement blamed for it (the editor marks each)."""
        if not self.blamed:
            return [self.diagnostic()]
        return [self.diagnostic(b.statement) for b in self.blamed]


def find_conflicts(d, sched: Schedule, policy: Policy, errors: list[MopError]) -> list[Conflict]:
    """The conflicts of a scheduled film that `policy` asks for; each is
    added to `errors` as a diagnostic at the statement that did most. The
    program's TOUCH statements are checked whatever the policy."""
    found: list[Conflict] = []
    touches = exemptions(d, sched, errors)
    if policy.limits != "off":
        found += limit_conflicts(sched, d.scene, d.text, policy.limits)
    if policy.contacts != "off":
        check = ContactCheck(sched, d.scene, d.text, policy.contacts, touches, file=d.file)
        found += check.run()
        if check.skipped is not None:
            errors.append(check.skipped)
    errors.extend(c.diagnostic() for c in found)
    return found


# ---------------------------------------------------------------- the film's angles

def setup_turns(sched: Schedule, n_slots: int) -> np.ndarray:
    """Each axis's angle after the set-up, from the set-up's ROTATEs."""
    slot = {name: i for i, name in enumerate(sched.slot_names)}
    out = np.zeros(n_slots)
    for ins in sched.setup:
        if ins.op.mnemonic == "ROTATE":
            out[slot[(ins.args[0], int(ins.args[1]))]] += ins.args[2]
    return out


def film_angles(sched: Schedule) -> np.ndarray:
    """(frames, slots): every axis's angle at every frame, frame 1 in row 0."""
    n_slots = len(sched.slot_names)
    start = setup_turns(sched, n_slots)
    return start[None, :] + np.cumsum(sched.rot[:, 1:sched.frames + 1], axis=1).T


def film_moves(sched: Schedule) -> np.ndarray:
    """(frames, objects, 3): every object's translation at every frame."""
    index = {name: i for i, name in enumerate(sched.object_names)}
    start = np.zeros((len(sched.object_names), 3))
    for ins in sched.setup:
        if ins.op.mnemonic == "MOVE":
            start[index[ins.args[0]]] += ins.args[1:4]
    return start[None] + np.cumsum(np.swapaxes(sched.mov[:, 1:sched.frames + 1], 0, 1), axis=0)


def frames_of(inst: Instance) -> tuple[int, int] | None:
    """The frames an instance moves anything on (None at set-up): its
    period, cut to the frames of the calls that made it."""
    return inst.applied


# ---------------------------------------------------------------- whom to blame

def root_statement(inst: Instance) -> ast.Statement:
    """The statement of the plan an instance comes from: the outermost call
    that made it, or itself."""
    calls = inst.calls
    return calls[0] if calls else inst.statement


def quote(text: str, st: ast.Statement) -> str:
    """A statement as written, from its instruction on, on one line."""
    lines = text.split("\n")
    s, i = st.span, st.instruction.span
    if not 1 <= i.line <= len(lines):
        return st.instruction.text
    if s.end_line == i.line and s.end_col:
        said = lines[i.line - 1][i.col - 1:s.end_col - 1]
    else:
        said = lines[i.line - 1][i.col - 1:]
    said = " ".join(said.split("#")[0].split()).rstrip(";")
    return said if len(said) <= QUOTE else said[:QUOTE - 1] + "…"


def share_through(inst: Instance, frame: int) -> float:
    """How much of an instance's turn is done by the end of `frame`."""
    t = inst.total
    assert t is not None and t.kind == "ROTATE"  # Moves holds the turns by their slot
    total = float(cast(SupportsFloat, t.value))  # a turn's total is its degrees
    span = frames_of(inst)
    if span is None:  # set-up
        return total
    first, last = span
    assert inst.start is not None  # as it has frames
    if frame < first:
        return 0.0
    c = inst.rate.fractions(inst.frames)
    return total * float(c[min(frame, last) - inst.start + 1] - c[first - inst.start])


class Moves:
    """The instances of a film that turn or move something, by the axis
    they turn and by the object they turn or move: a long film has many
    instances, and each conflict asks about a few of them."""

    def __init__(self, instances: list[Instance]):
        self.by_slot: dict[int, list[Instance]] = {}
        self.by_object: dict[str, list[Instance]] = {}
        for inst in instances:
            t = inst.total
            if t is None or t.kind not in ("ROTATE", "MOVE"):
                continue
            if t.kind == "ROTATE":
                self.by_slot.setdefault(t.index, []).append(inst)
            # A move's target is its object; a turn's is (object, axis).
            obj = cast(str, t.target) if t.kind == "MOVE" else cast(tuple, t.target)[0]
            self.by_object.setdefault(obj, []).append(inst)


def standing_turns(instances: list[Instance], slot: int, frame: int, sign: float) -> list[tuple[Instance, float]]:
    """The turns of an axis that still stand at `frame` in the direction
    `sign` (+1: up, −1: down), and how much of each: the instances are taken
    in the order they start, and a turn the other way takes back the latest
    turns first (so a close and then an open leave nothing standing)."""
    turning = [i for i in instances if i.total is not None and i.total.kind == "ROTATE" and i.total.index == slot
               and (i.start is None or i.start <= frame)]
    turning.sort(key=lambda i: (i.start or 0, i.end or 0, i.statement.span.line, i.statement.span.col))
    stack: list[list] = []
    for inst in turning:
        amount = sign * share_through(inst, frame)
        if amount > 0:
            stack.append([inst, amount])
            continue
        back = -amount
        while back > 0 and stack:
            take = min(back, stack[-1][1])
            stack[-1][1] -= take
            back -= take
            if stack[-1][1] <= SHARE:
                stack.pop()
    return [(inst, amount) for inst, amount in stack if amount > SHARE]


def blame_turns(text: str, standing: list[tuple[Instance, float]], sign: float) -> list[Blame]:
    """The statements of the plan behind the standing turns, the one that did
    most first (among equals, the one that started last)."""
    by_root: dict[int, list] = {}
    for inst, amount in standing:
        root = root_statement(inst)
        entry = by_root.setdefault(id(root), [root, 0.0, inst.start or 0, inst.start is None])
        entry[1] += amount
        entry[2] = max(entry[2], inst.start or 0)
        entry[3] = entry[3] and inst.start is None
    ordered = sorted(by_root.values(), key=lambda e: (-round(e[1], 9), -e[2], e[0].span.line))
    out = []
    for root, amount, _, setup in ordered:
        detail = f"{quote(text, root)}: {'+' if sign > 0 else '−'}{angle_text(amount)}"
        out.append(Blame(root, detail + (", at set-up" if setup else "")))
    return out


# ---------------------------------------------------------------- joint limits

def limit_conflicts(sched: Schedule, scene, text: str, severity: str,
                    angles: np.ndarray | None = None) -> list[Conflict]:
    """Every stretch of frames in which the film takes an axis out of its
    range, blamed on the statements whose turns stand at the worst frame."""
    ranged = Ranged.of(scene)
    if not len(ranged) or sched.frames < 1:
        return []
    angles = film_angles(sched) if angles is None else angles
    slot_of = {name: int(slot) for name, slot in zip(ranged.names, ranged.slots)}
    moves = Moves(sched.instances)
    out = []
    for e in excursions(ranged, angles):
        slot = slot_of[(e.object, e.axis)]
        sign = 1.0 if e.above else -1.0
        blamed = blame_turns(text, standing_turns(moves.by_slot.get(slot, []), slot, e.worst, sign), sign)
        summary = f"{e.object} axis {e.axis} reaches {angle_text(e.worst_angle)} (range {range_text(e.low, e.high)})"
        out.append(Conflict("limit", e.first, e.last, e.worst, e.what(), e.when(), summary, (e.object,), blamed,
                            severity, where=_load_of(scene, e.object), text=text))
    return out


def _load_of(scene, name: str) -> Span | None:
    """Where the body of an object was loaded from: its NAME= line."""
    obj = scene.find(name)
    return obj.span if obj is not None else None


# ---------------------------------------------------------------- the summary

def conflict_table(conflicts: list[Conflict]) -> str:
    """The conflicts of a film as a table, in the order of their frames:
    each with its frames, its worst frame and the lines of the statements
    blamed (`mopc check` prints it after the diagnostics)."""
    rows = [("", "frames", "worst", "conflict", "statements")]
    for c in sorted(conflicts, key=lambda c: (c.first, c.last, c.summary)):
        lines = sorted({b.line for b in c.blamed})
        said = ("line " if len(lines) == 1 else "lines ") + ", ".join(map(str, lines)) if lines else "(at rest)"
        rows.append((c.severity, c.frames, str(c.worst), c.summary, said))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    count = f"{len(conflicts)} conflict{'s' if len(conflicts) != 1 else ''}"
    out = [f"{count} in the film:"]
    for r in rows:
        out.append("  " + "  ".join(cell.ljust(w) for cell, w in zip(r, widths)).rstrip())
    return "\n".join(out)


# ---------------------------------------------------------------- objects passing into each other

def exemptions(d, sched: Schedule, errors: list[MopError]) -> dict[tuple[int, int], np.ndarray | None]:
    """The pairs of objects a TOUCH statement exempts: a pair (object
    indices, smaller first) → the frames it is exempt on (a mask over frames
    1…F), or None for the whole film (a TOUCH at set-up). A TOUCH of an
    unknown object is an error at the name."""
    out: dict[tuple[int, int], np.ndarray | None] = {}
    names = [o.name for o in d.scene.objects]
    for inst in sched.instances:
        st = inst.statement
        if st.instruction.text.upper() != "TOUCH" or len(st.args) != 2:
            continue
        env = dict(inst.env)
        if inst.start is not None and inst.end is not None:  # both or neither: None at set-up
            env.setdefault("FIRST", float(inst.start))
            env.setdefault("LAST", float(inst.end))
        pair = []
        try:
            for arg in st.args:
                name = evaluate(arg, env, text=d.text)
                if not isinstance(name, str):  # worded as the checker words a literal, so it is said once
                    raise MopError(type_message("TOUCH", "string", name), arg.span, text=d.text)
                obj = d.scene.find(name)
                if obj is None:
                    raise MopError(f"TOUCH names an unknown object '{name}'{did_you_mean(name, names)}", arg.span,
                                   text=d.text)
                pair.append(obj.index)
        except Poisoned:
            continue
        except MopError as err:
            errors.append(err)
            continue
        if pair[0] == pair[1]:
            errors.append(MopError(f"TOUCH names '{d.scene.objects[pair[0]].name}' twice: it exempts two objects "
                                   "from each other", st.span, text=d.text))
            continue
        key = (min(pair), max(pair))
        span = frames_of(inst)  # None at set-up
        if span is None or key in out and out[key] is None:
            out[key] = None
            continue
        first, last = span
        mask = out.get(key)
        if mask is None:
            mask = out[key] = np.zeros(sched.frames, bool)
        mask[max(first, 1) - 1:min(last, sched.frames)] = True
    return out


class ContactCheck:
    """The check for objects passing into each other, made ready — the
    scene's geometry read, the film's poses added up — so that `run` can go
    on elsewhere: the language server runs it in a thread of its own, as a
    second round of diagnostics, and that thread never touches the scene."""

    def __init__(self, sched: Schedule, scene, text: str, severity: str,
                 touches: dict[tuple[int, int], np.ndarray | None], file: str | None = None):
        from .runtime.contacts import Check

        self.sched, self.scene, self.text, self.severity, self.file = sched, scene, text, severity, file
        self.check = None
        self.skipped: MopWarning | None = None  # what the check left out, when it reached its limit
        if sched.frames < 1 or len(scene.objects) < 2:
            return
        self.check = Check(scene, exempt={frozenset(p) for p, mask in touches.items() if mask is None})
        self.exempt = {p: m for p, m in touches.items() if m is not None}
        self.moves, self.angles = film_moves(sched), film_angles(sched)

    def run(self, stop=None) -> list[Conflict]:
        """Every stretch of frames in which one object passes into another,
        blamed on the statements that moved either of them relative to the
        other between the first frame of the stretch and its deepest. `stop`
        is asked now and then; when it says so, `runtime.contacts.Stopped`
        is raised."""
        if self.check is None:
            return []
        found = self.check.run(self.moves, self.angles, self.exempt, stop=stop)
        if self.check.unchecked is not None:
            self.skipped = self._skipped(self.check.unchecked)
        moves = Moves(self.sched.instances)
        return [_contact(p, moves, self.scene, self.text, self.severity) for p in found]

    def _skipped(self, frame: int) -> MopWarning:
        """The warning that the check stopped at its limit before `frame`."""
        from .runtime.contacts import MAX_PAIR_FRAMES

        assert self.check is not None  # only a check that ran can have stopped
        rest = f"frame {frame}" if frame == self.sched.frames else f"frames {frame}–{self.sched.frames}"
        return MopWarning(f"objects passing into each other were not looked for on {rest}: by then the check had "
                          f"looked at pairs of objects close enough to meet on {self.check.pair_frames:,} frames "
                          f"(a pair on a frame counts once), and it looks at no more than {MAX_PAIR_FRAMES:,} "
                          "(docs/limits.md)", place=self.file)


def contact_check(d, sched: Schedule, severity: str = "warning") -> ContactCheck:
    """The contact check of a program's film alone, made ready to run (the
    language server's second round; the first has reported the TOUCHes)."""
    return ContactCheck(sched, d.scene, d.text, severity, exemptions(d, sched, []), file=d.file)


def _contact(p, moves: Moves, scene, text: str, severity: str) -> Conflict:
    frames = f"frame {p.first}" if p.first == p.last else f"frames {p.first}–{p.last}"
    deep = f", {p.depth:.2g} inside" if p.depth > 0 else ""
    what = f"{frames}: {p.subject} passes into {p.into} (deepest at frame {p.worst}{deep})"
    movers_ = [scene.objects[i].name for i in sorted(movers(scene, *p.pair))]
    blamed = blame_moves(text, [inst for name in movers_ for inst in moves.by_object.get(name, [])],
                         p.first, p.worst)
    return Conflict("contact", p.first, p.last, p.worst, what, "", f"{p.subject} passes into {p.into}",
                    (p.subject, p.into), blamed, severity, text=text)


def movers(scene, a: int, b: int) -> set[int]:
    """The objects whose moves and turns change where two objects are
    relative to each other: each one and its fathers, up to the first
    father they share (whose motion carries both alike)."""
    def chain(i: int) -> list[int]:
        out = []
        o = scene.objects[i]
        while o is not None:
            out.append(o.index)
            o = o.father
        return out

    up_a, up_b = chain(a), chain(b)
    shared = set(up_a) & set(up_b)
    return {i for i in up_a + up_b if i not in shared}


def blame_moves(text: str, instances: list[Instance], first: int, worst: int) -> list[Blame]:
    """The statements of the plan among `instances` (those that turn or move
    the objects concerned) that move something on a frame from `first` to
    `worst` (or, for a conflict from frame 1, at set-up): those moving at
    `first` first, the latest begun first."""
    moving = []
    for inst in instances:
        assert inst.total is not None  # Moves holds only instances with a total
        if not np.any(np.asarray(inst.total.value) != 0):
            continue
        span = frames_of(inst)
        if span is None:
            if first == 1:
                moving.append((inst, False, 0))
        elif span[0] <= worst and span[1] >= first:
            moving.append((inst, span[0] <= first, span[0]))
    moving.sort(key=lambda m: (not m[1], -m[2], m[0].statement.span.line))
    out, seen = [], set()
    for inst, _, _ in moving:
        root = root_statement(inst)
        if id(root) not in seen:
            seen.add(id(root))
            out.append(Blame(root, quote(text, root) + (", at set-up" if inst.start is None else "")))
    return out
