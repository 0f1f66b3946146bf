"""The scheduler: the paper's frame loop, run at compile time.

It takes the instances that call expansion makes of the known list
(`expand.py`) and sweeps them by their frame intervals — never testing every
statement on every frame. Each instance's arguments are evaluated at the start
of its period against the compile-time pose, so the ANGLE()/TOGO() queries
see where the objects are then. A POSITION is a goal (`goals.py`): its total
is solved, once every other change of its axis over its period is known, so
that it reaches its named angle on its last frame. CAMERA or ORBIT over a period is a
move from the camera of the frame before, and a setting over a period a fade
from the value in force (`fades.py`), both written out frame by frame.

What one frame changes is merged per (object, axis) and written in canonical
order (object, then instruction, then axis), then DISPLAY. Nothing depends on
the order of the program's statements: contributions are added in an order
fixed by what they are, not where they were written."""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from . import ast
from .check import INSTRUCTIONS, Definitions, type_message
from .expand import Instance, Total, expand, in_call
from .expr import PLACE_QUERIES, SHAPE_QUERIES, Poisoned, evaluate, uses_query, variables
from .fades import GRADUAL, fades, write_fades
from .goals import GOALS, Goal, PlaceGoal, clusters, place_conflicts, solve
from .paths import PathError, camera_problem, camera_row, orbit, straight, turns_over
from .runtime import opcodes as oc
from .runtime.camera import DEFAULT_HEIGHT, DEFAULT_WIDTH, CameraSpec, resolve_camera
from .runtime.errors import MopError, MopWarning, did_you_mean
from .runtime.opcodes import Instruction, SourceLoc
from .runtime.scene import SceneObject, SceneState, unknown_object
from .runtime.vm import Settings

_OP = {m: oc.BY_MNEMONIC[m] for m in oc.MNEMONICS}
# The statements the sweep leaves alone: they change nothing in the film.
NOT_SWEPT = ("TOUCH",)
_ROTATE, _MOVE, _CAMERA10 = _OP["ROTATE"][0], _OP["MOVE"][0], _OP["CAMERA"][2]
# The statements that move the camera over a period: the sweep leaves them to _cameras.
_DEFAULTS = Settings()
# A shape's weight this close to 0 or 1 is that end (see _Scheduler._weights).
WEIGHT_TOLERANCE = 1e-9  # the settings MOTION starts with, which a fade starts from when nothing set them
_CAMERA_MOVES = ("CAMERA", "ORBIT")


@dataclass
class Schedule:
    """The compiled film, before it is written out as MOTION (`emit.py`)."""

    frames: int
    instances: list[Instance]
    setup: list[Instruction]
    rot: np.ndarray  # (slots, frames + 1): the merged change of each axis on each frame
    mov: np.ndarray  # (objects, frames + 1, 3)
    events: dict[int, list[Instruction]]  # frame → settings, camera and shape weights, in opcode order
    slot_names: list[tuple[str, int]]  # slot → (object, axis number)
    object_slots: list[list[int]]  # object index → its rotation slots, by axis number
    object_names: list[str]
    # (shapes, frames + 1): each shape's weight on each frame (column 0: the set-up's), as the
    # SHAPEs of `setup` and `events` set it; the shapes in load order, named by shape_names.
    weights: np.ndarray = field(default_factory=lambda: np.zeros((0, 1)))
    shape_names: list[tuple[str, str]] = field(default_factory=list)  # shape slot → (object, shape)


def source_loc(st: ast.Statement) -> SourceLoc:
    """Where a statement stands, as the bytecode's source map names it."""
    return SourceLoc(st.span.file, st.span.line, st.span.col)


# What a setting is filed by: its instruction, or (COLOR, the object) for a colour, which each object has.
SettingKey = str | tuple[str, str]


@dataclass
class _Film:
    """What the sweep has added up so far."""

    frames: int
    rot: np.ndarray  # (slots, frames + 1): each axis's change on each frame
    mov: np.ndarray  # (objects, frames + 1, 3)
    setup_rot: np.ndarray  # (slots,): the set-up's turns
    setup_mov: np.ndarray  # (objects, 3)
    setup_settings: dict[SettingKey, tuple]  # the set-up's settings: key → (opcode, operands, statement)
    events: dict[int, dict[SettingKey, tuple]]  # frame → its settings, as setup_settings
    fades: list = field(default_factory=list)  # (instance, total) of each setting that fades (mop/fades.py)
    # Shape weights, kept as where each statement has taken them rather than
    # as changes a frame, so that a weight reaches its total exactly (a sum
    # of per-frame changes would miss it in the last bits, and a weight of
    # 1.0000000000000002 is out of range): the weight of shape s on frame f
    # is setup_shp[s] + shp[s, f] + shp_done[s, :f + 1].sum().
    setup_shp: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (shapes,)
    shp: np.ndarray = field(default_factory=lambda: np.zeros((0, 1)))  # (shapes, frames + 1): of the running statements
    shp_done: np.ndarray = field(default_factory=lambda: np.zeros((0, 1)))  # (shapes, frames + 1): totals, at the end
    shapers: list = field(default_factory=list)  # (instance, total, first, last frame) of each SHAPE over a period

    @classmethod
    def empty(cls, frames: int, n_slots: int, n_obj: int, n_shapes: int = 0) -> _Film:
        return cls(frames, np.zeros((n_slots, frames + 1)), np.zeros((n_obj, frames + 1, 3)),
                   np.zeros(n_slots), np.zeros((n_obj, 3)), {}, {}, setup_shp=np.zeros(n_shapes),
                   shp=np.zeros((n_shapes, frames + 1)), shp_done=np.zeros((n_shapes, frames + 2)))

    def weights(self) -> np.ndarray:
        """(shapes, frames + 1): every shape's weight on every frame (column 0: after the set-up)."""
        return self.setup_shp[:, None] + self.shp + np.cumsum(self.shp_done[:, :self.frames + 1], axis=1)

    def weights_at(self, frame: int) -> np.ndarray:
        """Every shape's weight at the end of `frame` (0: after the set-up)."""
        return self.setup_shp + self.shp[:, frame] + self.shp_done[:, :frame + 1].sum(axis=1)


class _Scheduler:
    """One program's sweep: its instances activated against the compile-time
    pose, their changes added into a `_Film`, the film made a `Schedule`."""

    def __init__(self, d: Definitions, errors: list[MopError], relative_to: Path):
        self.d = d
        self.errors = errors
        self.seen: set = set()
        self.relative_to = relative_to
        scene = d.scene
        self.scene = scene
        self.slot_names = [(o.name, a.number) for o in scene.objects for a in o.axes]
        self.object_slots = [[a.slot for a in o.axes] for o in scene.objects]
        self.object_names = [o.name for o in scene.objects]
        self.object_index = {n: i for i, n in enumerate(self.object_names)}
        self.shape_names = [(o.name, sh.name) for o in scene.objects for sh in o.shapes.values()]
        # slot → its angle at the end of frame − 1, during the sweep
        self.angles_before: Callable[[int], float] | None = None
        # () → the whole state at the end of frame − 1, during the sweep
        self.state_before: Callable[[], SceneState] | None = None
        self.goals: dict[int, Goal] = {}  # id of a goal's instance → its goal, once its arguments are known
        self.place_goals: dict[int, PlaceGoal] = {}  # likewise for a MOVE … TO an object (goals.PlaceGoal)
        self.contradictions: set[tuple[int, int]] = set()  # pairs of goal statements reported
        self._arg_facts: dict[int, tuple[bool, tuple[str, ...]]] = {}  # id of an argument → _facts of it

    # -- diagnostics, each reported once however many instances hit it

    def error(self, err: MopError) -> None:
        key = (err.span, err.message)
        if key not in self.seen:
            self.seen.add(key)
            self.errors.append(err)

    def fail(self, message: str, node) -> MopError:
        return MopError(message, node.span, text=self.d.text)

    # -- the compile-time pose

    def query(self, name: str, args: tuple, node: ast.Func) -> float:
        """A query of the pose, answered from the pose before the frame being activated."""
        if name in PLACE_QUERIES:
            return self._place_query(name, args, node)
        if name in SHAPE_QUERIES:
            return self._weight_query(name, args, node)
        obj, axis = args[0], args[1]
        if not isinstance(obj, str):
            raise self.fail(f"{name} needs an object name in quotes first", node)
        if isinstance(axis, str) or axis != int(axis):
            raise self.fail(f"{name} needs a whole axis number second", node)
        try:
            slot = self.scene.axis(obj, int(axis)).slot
            target = self.scene.named_position(obj, int(axis), args[2]) if name == "TOGO" else 0.0
        except MopError as err:
            raise self.fail(err.message, node) from None
        if self.angles_before is None:
            # Asked while calls are expanded: the value reached a frame period
            # through a routine's parameter, and frames are fixed before anything moves.
            raise self.fail(f"{name} cannot give a frame number: the frames are fixed before anything moves", node)
        now = self.angles_before(slot)
        return target - now if name == "TOGO" else now

    def _weight_query(self, name: str, args: tuple, node: ast.Func) -> float:
        """WEIGHT: how far an object is toward one of its shapes, before the frame being activated."""
        if not all(isinstance(a, str) for a in args):
            raise self.fail(f"{name} needs an object name and one of its shapes (in quotes, or bare)", node)
        try:
            slot = self.scene.shape(args[0], args[1]).slot
        except MopError as err:
            raise self.fail(err.message, node) from None
        if self.state_before is None:
            raise self.fail(f"{name} cannot give a frame number: the frames are fixed before anything moves", node)
        weights = self.state_before().shape_weights
        return 0.0 if weights is None else float(weights[slot])

    def _place_query(self, name: str, args: tuple, node: ast.Func) -> float:
        """X, Y, Z, DISTANCE or HEADING: where reference points (or points) are in the world."""
        if not all(isinstance(a, str) for a in args[:1 if name in "XYZ" else 2]):
            raise self.fail(f"{name} needs object names first (in quotes, or bare)", node)
        if name in "XYZ" and len(args) == 2 and (isinstance(args[1], str) or args[1] != int(args[1])):
            raise self.fail(f"{name} needs a whole point number second", node)
        if self.state_before is None:
            raise self.fail(f"{name} cannot give a frame number: the frames are fixed before anything moves", node)
        pose = self._posed(self.state_before())
        if name in "XYZ":
            where = self._point_at(pose, args[0], int(args[1]) if len(args) == 2 else None, node)
            return float(where["XYZ".index(name)])
        a, b = (self._point_at(pose, o, None, node) for o in args[:2])
        if name == "DISTANCE":
            return float(np.sqrt(((b - a) ** 2).sum()))
        dx, dy = float(b[0] - a[0]), float(b[1] - a[1])
        if dx == 0.0 and dy == 0.0:
            raise self.fail(f"HEADING: '{args[1]}' is straight above or below '{args[0]}', so there is no "
                            "direction across the floor from one to the other", node)
        return math.degrees(math.atan2(dy, dx))

    def _posed(self, state: SceneState):
        scene = self.scene
        saved = scene.copy_state()
        try:
            scene.restore_state(state)
            return scene.pose()
        finally:
            scene.restore_state(saved)

    def _point_at(self, pose, name: str, number: int | None, node) -> np.ndarray:
        """Where an object's reference point, or its point `number`, is in a pose."""
        obj = self.scene.find(name)
        if obj is None:
            raise self.fail(unknown_object(name, self.object_names), node)
        if number is not None:
            if number not in obj.point_index:
                raise self.fail(f"'{name}' has no point {number}", node)
            return pose.points[obj.point_index[number]]
        if obj.reference is None:
            raise self.fail(f"'{name}' has no points, so it has no reference point", node)
        return pose.points[obj.reference]

    # -- the sweep

    def run(self) -> Schedule:
        instances = expand(self.d, self.error, self.query)
        # TOUCH moves nothing: it exempts two objects from the conflict check (mop/conflicts.py).
        moving = [i for i in instances if i.statement.instruction.text.upper() not in NOT_SWEPT]
        last = max((a[1] for i in moving if (a := i.applied) is not None), default=0)
        frames = self.d.frames if self.d.frames is not None else last
        if self.d.frames is not None and last > frames:
            self._cut_by_frames(moving, frames)
        film = _Film.empty(frames, len(self.slot_names), len(self.object_names), len(self.shape_names))
        setup = [i for i in moving if i.start is None and not self._orbit_at_setup(i)]
        timed = [i for i in moving if (a := i.applied) is not None and a[0] <= frames]
        cameras = [i for i in timed if i.statement.instruction.text.upper() in _CAMERA_MOVES]
        timed = [i for i in timed if i.statement.instruction.text.upper() not in _CAMERA_MOVES]
        self._sweep_setup(setup, film)
        self._sweep_frames(timed, film)
        self._check_magnitudes(film, setup + timed)
        weights = self._weights(film, setup + timed)
        setup_instr = self._setup_instructions(film, weights)
        event_instr = {f: _ordered(ev) for f, ev in film.events.items()}
        self._shape_events(film, weights, event_instr)
        camera_at = self._cameras(cameras, film, event_instr)
        faded = write_fades(fades(film.fades), lambda key, f: self._in_force(film, camera_at, key, f), frames,
                            lambda message, inst: self.error(in_call(self.fail(message, inst.statement), inst.chain)),
                            lambda inst: source_loc(inst.statement))
        for f, written in faded.items():
            event_instr.setdefault(f, []).extend(written)
        for written in event_instr.values():
            written.sort(key=lambda ins: (ins.op.code, ins.args))
        return Schedule(frames, instances, setup_instr, film.rot, film.mov, event_instr, self.slot_names,
                        self.object_slots, self.object_names, weights, self.shape_names)

    def _cut_by_frames(self, instances: list[Instance], frames: int) -> None:
        """FRAMES n ends the film at frame n: a warning names the motions it
        cuts while they still run (a call's by the call)."""
        running: dict[int, tuple[ast.Statement, int]] = {}
        for inst in instances:
            applied = inst.applied
            if applied is None:
                continue
            word = inst.statement.instruction.text.upper()
            # A switch (RESOLUTION, CLIP, SHADING, SUBDIVIDE) is done at its first frame; the rest run to
            # their last.
            lasting = word not in ("RESOLUTION", "CLIP", "SHADING", "SUBDIVIDE", "ANTIALIAS")
            first, last = applied
            if (last if lasting else first) > frames:
                st = inst.calls[0] if inst.chain is not None else inst.statement
                if id(st) not in running or running[id(st)][1] < last:
                    running[id(st)] = (st, last)
        if not running:
            return
        cut = sorted(running.values(), key=lambda sl: (sl[0].span.line, sl[0].span.col))
        named = [f"{st.instruction.text}{' called' if st.instruction.text.upper() not in INSTRUCTIONS else ''} "
                 f"at line {st.span.line} (to frame {last})" for st, last in cut[:5]]
        more = f" and {len(cut) - 5} more" if len(cut) > 5 else ""
        where = next((st for st in self.d.setup if st.instruction.text.upper() == "FRAMES"), None)
        if where is None:  # a FRAMES inside a group, an error of its own already
            return
        self.error(MopWarning(f"FRAMES {frames} ends the film while {'these run' if len(cut) > 1 else 'this runs'}"
                              f": {', '.join(named)}{more}", where.span, text=self.d.text))

    def _orbit_at_setup(self, inst: Instance) -> bool:
        """An ORBIT needs frames to go round in: at set-up it is an error."""
        if inst.statement.instruction.text.upper() != "ORBIT":
            return False
        self.error(in_call(self.fail("ORBIT goes round over a frame period: give it one (CAMERA places the "
                                     "camera at set-up)", inst.statement), inst.chain))
        return True

    def _activated(self, batch: list[Instance]) -> list[tuple[Instance, Total]]:
        """The instances of a batch that run, with what they change, in the
        order their contributions are added."""
        done = []
        for inst in batch:
            total = self._activate(inst)
            if total is not None:
                done.append((inst, total))
        return sorted(done, key=lambda it: _key(*it))

    def _sweep_setup(self, setup: list[Instance], film: _Film) -> None:
        """Set-up: everything asks about the rest pose, then all is applied;
        a goal at set-up counts the rest of the set-up."""
        self.angles_before = lambda slot: 0.0
        self.state_before = lambda: SceneState(np.zeros((len(self.object_names), 3)), np.zeros(len(self.slot_names)),
                                               np.zeros(len(self.shape_names)))
        goals = []
        places = []
        for inst, c in self._activated(setup):
            if id(inst) in self.goals:
                goals.append(self.goals[id(inst)])
            elif id(inst) in self.place_goals:
                places.append(self.place_goals[id(inst)])
            elif c.kind == "ROTATE":
                film.setup_rot[c.index] += c.value
            elif c.kind == "MOVE":
                film.setup_mov[c.index] += c.value
            elif c.kind == "SHAPE":
                film.setup_shp[c.index] += c.value
            else:
                self._setting(film.setup_settings, c, inst, "at set-up")
        for group in clusters(goals, self._contradiction):
            slot = group[0].channel[1]
            totals = self._solved(group, lambda g, slot=slot: g.target - float(film.setup_rot[slot]))
            for g in group:
                if id(g.inst) in totals:
                    film.setup_rot[slot] += totals[id(g.inst)]
        for pg in place_conflicts(places, self._place_conflict):
            total = self._place_total(pg, _state(film, 0))
            if total is not None:
                pg.inst.total = replace(_total(pg.inst), value=total)
                film.setup_mov[pg.obj] += total

    def _sweep_frames(self, timed: list[Instance], film: _Film) -> None:
        """Timed instances: those that ask nothing of the pose first; then, in
        order of their start, those that ask (each batch seeing the frames
        before it) and the goals, each solved at its first frame counting
        everything known by then — which is all but the statements that ask
        and start later, and those may not change a goal's axis within it."""
        goals = [i for i in timed if i.statement.instruction.text.upper() in GOALS]
        rest = [i for i in timed if i.statement.instruction.text.upper() not in GOALS]
        asking: dict[int, list[Instance]] = {}
        quiet = []
        for inst in rest:
            if self._asks(inst):
                asking.setdefault(inst.timed_period[0], []).append(inst)
            else:
                quiet.append(inst)
        self._add_timed(quiet, film)
        groups: dict[int, list[list[Goal]]] = {}
        for group in clusters(self._known_goals(goals), self._contradiction):
            groups.setdefault(min(g.inst.timed_period[0] for g in group), []).append(group)
        places: dict[int, list[PlaceGoal]] = {}
        for pg in place_conflicts([self.place_goals[id(i)] for i in goals if id(i) in self.place_goals],
                                  self._place_conflict):
            places.setdefault(pg.inst.timed_period[0], []).append(pg)
        solved: list[Goal] = []
        placed: list[PlaceGoal] = []
        for start in sorted(set(asking) | set(groups) | set(places)):
            if start in asking:
                self.angles_before = lambda slot, s=start: float(film.setup_rot[slot] + film.rot[slot, 1:s].sum())
                self.state_before = lambda s=start: _state(film, s - 1)
                added = self._add_timed(asking[start], film)
                self._after_goals(added, solved)
                self._after_places(added, placed)
            for group in groups.get(start, ()):
                self._reach(group, film)
                solved.extend(group)
            for pg in places.get(start, ()):
                # At its last frame, with everything known by its first counted.
                total = self._place_total(pg, _state(film, min(pg.inst.timed_period[1], film.frames)))
                if total is not None:
                    pg.inst.total = placed_total = replace(_total(pg.inst), value=total)
                    self._add(pg.inst, placed_total, film)
                placed.append(pg)

    def _known_goals(self, insts: list[Instance]) -> list[Goal]:
        """The goals of these instances, their arguments evaluated before the
        sweep: what a goal aims at cannot depend on where things are."""
        found = []
        for inst in insts:
            if self._asks(inst):
                self.error(in_call(self.fail(f"{inst.statement.instruction.text.upper()} is a goal, solved before "
                                             "the film runs: its object, axis and named position cannot ask "
                                             "ANGLE or TOGO", inst.statement), inst.chain))
            elif self._activate(inst) is not None and id(inst) in self.goals:
                found.append(self.goals[id(inst)])
        return found

    def _reach(self, group: list[Goal], film: _Film) -> None:
        """Solve a group of goals of one axis at its first frame and add them
        in: each reaches its target at its last frame, every other change of
        the axis known by then counted."""
        slot, first = group[0].channel[1], min(g.inst.timed_period[0] for g in group)
        before = float(film.setup_rot[slot] + film.rot[slot, 1:first].sum())

        def remaining(g: Goal) -> float:
            end = g.inst.timed_period[1]
            return (g.target - before) - float(film.rot[slot, first:min(end, film.frames) + 1].sum())

        totals = self._solved(group, remaining)
        for g in sorted(group, key=lambda g: _key(g.inst, _total(g.inst))):
            if id(g.inst) in totals:
                self._add(g.inst, _total(g.inst), film)

    def _solved(self, group: list[Goal], remaining) -> dict[int, float]:
        """A group's totals, kept as each instance's total (empty when it
        cannot be solved, which is reported)."""
        totals = solve(group, remaining)
        if totals is None:
            g = group[0]
            obj, k = self.slot_names[g.channel[1]]
            self.error(in_call(self.fail(f"the POSITIONs of axis {k} of '{obj}' that overlap here cannot all "
                                         f"reach '{g.name}' at their ends", g.inst.statement), g.inst.chain))
            return {}
        out = {}
        for g in group:
            try:
                value = self._bounded(totals[id(g.inst)], g.inst.statement)
            except MopError as err:
                self.error(in_call(err, g.inst.chain))
                continue
            g.inst.total = replace(_total(g.inst), value=value)
            out[id(g.inst)] = value
        return out

    def _contradiction(self, a: Goal, b: Goal, shared: tuple[int, int] | None) -> None:
        """Two goals of one axis that overlap and aim at different targets."""
        pair = (id(a.inst.statement), id(b.inst.statement))
        if pair in self.contradictions:
            return
        self.contradictions.add(pair)
        obj, k = self.slot_names[a.channel[1]]
        when = "at set-up" if shared is None else \
            f"on frame {shared[0]}" if shared[0] == shared[1] else f"on frames {shared[0]} to {shared[1]}"
        other = a.inst.statement
        self.error(in_call(self.fail(
            f"this {b.inst.statement.instruction.text.upper()} turns axis {k} of '{obj}' to '{b.name}' while the "
            f"one at line {other.span.line} turns it to '{a.name}', {when}: the axis cannot reach both",
            b.inst.statement), b.inst.chain))

    def _after_goals(self, added: list[tuple[Instance, Total]], solved: list[Goal]) -> None:
        """A statement that asks the pose is known only at its first frame: a
        goal of the same axis that began before and still runs could not count it."""
        for inst, c in added:
            if c.kind != "ROTATE":
                continue
            start = inst.timed_period[0]
            for g in solved:
                if g.channel == ("ROTATE", c.index) and g.inst.timed_period[0] < start <= g.inst.timed_period[1]:
                    obj, k = self.slot_names[c.index]
                    self.error(in_call(self.fail(
                        f"this {inst.statement.instruction.text.upper()} turns axis {k} of '{obj}' within the "
                        f"POSITION at line {g.inst.statement.span.line} (frames {g.start} to {g.end}), which "
                        f"must count it to reach '{g.name}'; but it asks where things are (ANGLE, TOGO) at frame "
                        f"{inst.start}, after that POSITION began: start it no later than the POSITION, or "
                        "after it", inst.statement), inst.chain))
                    break

    def _after_places(self, added: list[tuple[Instance, Total]], placed: list[PlaceGoal]) -> None:
        """As _after_goals, for a MOVE … TO a place: a statement that asks and
        moves its object, or turns it or moves or turns one of its fathers,
        within the goal, after it began, would move the point it aims."""
        for inst, c in added:
            if c.kind not in ("MOVE", "ROTATE"):
                continue
            moved = c.index if c.kind == "MOVE" else self.object_index[self.slot_names[c.index][0]]
            start = inst.timed_period[0]
            for g in placed:
                if moved in self._carriers(g.obj) and g.inst.timed_period[0] < start <= g.inst.timed_period[1]:
                    name = self.object_names[g.obj]
                    self.error(in_call(self.fail(
                        f"this {inst.statement.instruction.text.upper()} moves '{name}' within the MOVE {name} TO "
                        f"{g.target} at line {g.inst.statement.span.line} (frames {g.start} to {g.end}), which must "
                        f"count it; but it asks where things are at frame {inst.start}, after that goal began: "
                        "start it no later than the goal, or after it", inst.statement), inst.chain))
                    break

    def _carriers(self, index: int) -> set[int]:
        """An object and its fathers: what moves its reference point."""
        out = set()
        obj: SceneObject | None = self.scene.objects[index]
        while obj is not None:
            out.add(obj.index)
            obj = obj.father
        return out

    def _add_timed(self, batch: list[Instance], film: _Film) -> list[tuple[Instance, Total]]:
        """Each instance's change spread over its frames at its rate; a
        setting at the first frame of its period. Returns what was added."""
        added = self._activated(batch)
        for inst, c in added:
            self._add(inst, c, film)
        return added

    def _add(self, inst: Instance, c: Total, film: _Film) -> None:
        """One instance's change added into the film."""
        if c.kind == "SETTING":
            if c.setting[0].mnemonic in GRADUAL:
                film.fades.append((inst, c))
            else:
                start = inst.timed_period[0]
                self._setting(film.events.setdefault(start, {}), c, inst, f"at frame {start}")
            return
        # Integrated over its whole period, applied only where its calls and the film let it move.
        first, along = inst.progress(film.frames)
        stop = first + len(along) - 1
        if c.kind == "ROTATE":
            turned = c.turned * along
            film.rot[c.index, first:stop] += turned[1:] - turned[:-1]  # np.diff's subtraction, without its checks
        elif c.kind == "SHAPE":
            reached = c.shaped * (along - along[0])  # where this statement has taken the weight, frame by frame
            film.shp[c.index, first:stop] += reached[1:]
            film.shp_done[c.index, stop] += reached[-1]
            film.shapers.append((inst, c, first, stop - 1))
        else:
            moved = c.moved
            for axis in range(3):
                film.mov[c.index, first:stop, axis] += np.diff(moved[axis] * along)

    def _check_magnitudes(self, film: _Film, instances: list[Instance]) -> None:
        """Every angle and translation stays within MAX_MAGNITUDE on every
        frame, and so does every change MOTION will be given (each statement's
        total already does); else, on the first frame where one does not, a
        statement that turns or moves it then is refused."""
        for kind, setup, per_frame, what in (
                ("ROTATE", film.setup_rot, film.rot, "turn axis {axis} of '{obj}' past {limit} degrees, the most an angle "
                                                      "may be"),
                ("MOVE", film.setup_mov, film.mov, "move '{obj}' farther than {limit} from where it starts, the "
                                                   "farthest a translation may be")):
            if not per_frame.size and not setup.size:
                continue
            state = setup[:, None] + np.cumsum(per_frame[:, 1:], axis=1)
            bad = ~(np.abs(state) <= oc.MAX_MAGNITUDE) | ~(np.abs(per_frame[:, 1:]) <= oc.MAX_MAGNITUDE)
            at_setup = ~(np.abs(setup) <= oc.MAX_MAGNITUDE)
            if kind == "MOVE":
                bad, at_setup = bad.any(axis=2), at_setup.any(axis=1)
            if at_setup.any():
                index, frame = int(at_setup.argmax()), None
            elif bad.any():
                frame = int(bad.any(axis=0).argmax()) + 1
                index = int(bad[:, frame - 1].argmax())
            else:
                continue
            obj, axis = self.slot_names[index] if kind == "ROTATE" else (self.object_names[index], None)
            active = [i for i in instances if i.total is not None and i.total.kind == kind
                      and i.total.index == index and (i.applied is None if frame is None else
                                                      (a := i.applied) is not None and a[0] <= frame <= a[1])]
            if active:
                # The one that began last pushed it over; among equals, the first written.
                culprit = min(active, key=lambda i: (-(i.start or 0), i.statement.span.line, i.statement.span.col))
                when = "at set-up" if frame is None else f"at frame {frame}"
                message = f"this would {what.format(obj=obj, axis=axis, limit=oc.MAGNITUDE)} ({when}; docs/limits.md)"
                self.error(in_call(self.fail(message, culprit.statement), culprit.chain))

    def _weights(self, film: _Film, instances: list[Instance]) -> np.ndarray:
        """Every shape's weight on every frame (column 0: after the set-up),
        each within 0 and 1; else, on the first frame where one is not, a
        statement that changes it then is refused. A weight within
        WEIGHT_TOLERANCE of an end is that end: totals that add up to 1 in
        decimals (0.7 + 0.2 + 0.1) need not in binary."""
        weights = film.weights()
        if not weights.size:
            return weights
        near = np.abs(weights - np.clip(weights, 0.0, 1.0)) <= WEIGHT_TOLERANCE
        weights = np.where(near, np.clip(weights, 0.0, 1.0), weights)
        bad = ~near
        if not bad.any():
            return weights
        frame = int(bad.any(axis=0).argmax())
        index = int(bad[:, frame].argmax())
        obj, shape = self.shape_names[index]
        value = float(weights[index, frame])
        active = [i for i in instances if i.total is not None and i.total.kind == "SHAPE" and i.total.index == index
                  and (i.applied is None if frame == 0 else (a := i.applied) is not None and a[0] <= frame)]
        if active:
            # The one that began last took it out; among equals, the first written.
            culprit = min(active, key=lambda i: (-(i.start or 0), i.statement.span.line, i.statement.span.col))
            when = "at set-up" if frame == 0 else f"at frame {frame}"
            self.error(in_call(self.fail(
                f"this SHAPE takes the weight of shape {shape} of '{obj}' to {value:.6g} {when}; a shape's weight "
                "lies between 0 (the object as its POINTS give it) and 1 (the shape itself)",
                culprit.statement), culprit.chain))
        return np.clip(weights, 0.0, 1.0)

    def _shape_events(self, film: _Film, weights: np.ndarray, events: dict[int, list[Instruction]]) -> None:
        """A SHAPE on each frame a weight changes, naming the statements that change it then."""
        if not weights.size:
            return
        _SHAPE = oc.SHAPE
        by_slot: dict[int, list] = {}
        for inst, c, first, last in film.shapers:
            by_slot.setdefault(c.index, []).append((first, last, source_loc(inst.statement)))
        changed = weights[:, 1:] != weights[:, :-1]
        for slot, frame in zip(*np.nonzero(changed)):
            slot, f = int(slot), int(frame) + 1
            obj, shape = self.shape_names[slot]
            origin = tuple(sorted({loc for first, last, loc in by_slot.get(slot, ()) if first <= f <= last},
                                  key=lambda l: (l.line, l.col, l.file)))
            events.setdefault(f, []).append(Instruction(_SHAPE, (obj, shape, float(weights[slot, f])), origin))

    def _asks(self, inst: Instance) -> bool:
        env = inst.env
        for a in inst.statement.args:
            if isinstance(a, _LITERALS):
                continue
            queried, names = self._facts(a)
            if queried or any(callable(env.get(name)) for name in names):
                return True
        return False

    def _facts(self, arg: ast.Expr) -> tuple[bool, tuple[str, ...]]:
        """Whether an argument asks the pose itself, and the variables it
        uses: found once an argument, not once an instance (a routine's
        statements are asked about at every call; the walk of each tree
        was a tenth of the schedule of the minute film)."""
        facts = self._arg_facts.get(id(arg))
        if facts is None:
            facts = self._arg_facts[id(arg)] = (uses_query(arg), tuple(v.name for v in variables(arg)))
        return facts

    def _activate(self, inst: Instance) -> Total | None:
        """Evaluate an instance's arguments at the start of its period: what it
        changes in all, kept as `inst.total`; None when it cannot run."""
        st = inst.statement
        word = st.instruction.text.upper()
        env = dict(inst.env)
        period = inst.period
        if period is not None:
            env.setdefault("FIRST", float(period[0]))
            env.setdefault("LAST", float(period[1]))
        try:
            text = self.d.text
            args = [_literal(a, text) if isinstance(a, _LITERALS) else self._value(a, env, text) for a in st.args]
            if word == "POSITION" and len(args) in (2, 3) and isinstance(args[1], str):
                args = self._goal_operands(args, st)
            sig = INSTRUCTIONS[word]
            counts = [len(s) for s in sig.shapes]
            if word == "POSITION" and len(args) in (2, 3) and isinstance(args[1], str):
                result = self._place_goal(args, st, inst)
                inst.total = result
                return result
            if len(args) not in counts:
                return None  # reported by the checker
            shape = sig.shapes[counts.index(len(args))]
            for a, node, kind in zip(args, st.args, shape):
                if (kind == "number") == isinstance(a, str):
                    raise self.fail(type_message(word, kind, a), node)
            result = self._change(word, args, st, inst)
        except Poisoned:
            return None
        except MopError as err:
            self.error(in_call(err, inst.chain))
            return None
        inst.total = result
        return result

    def _value(self, arg: ast.Expr, env: dict, text: str):
        """An argument's value. A variable bound to a string or a finite
        number is that value, as the evaluator would give it, without the
        evaluator (most arguments in routines are a parameter)."""
        if isinstance(arg, ast.Var):
            v = env.get(arg.name)
            if isinstance(v, str) or (isinstance(v, float) and math.isfinite(v)):
                return v
        return evaluate(arg, env, self.query, text=text)

    def _goal_operands(self, args: list, st: ast.Statement) -> list:
        """`POSITION obj, NAME` whose names came as values (a routine's
        parameters, which mop/bare.py cannot see through): NAME is a named
        position of one of obj's axes, or a place — an object to go to."""
        if not isinstance(args[0], str):
            return args  # the type is reported with the others
        self._object(args[0], st.args[0])
        name = args[1]
        if self.scene.find(name) is not None:
            if len(args) == 3 and isinstance(args[2], str):
                raise self.fail(f"POSITION \"{args[0]}\", \"{name}\" goes to the object {name}: what follows is "
                                "how far short of it to stop, a number", st.args[2])
            return args
        if len(args) == 3:
            raise self.fail(self._not_a_place(args[0], name), st.args[1])
        axes = [a.number for a in self.scene.get(args[0]).axes if name in a.positions]
        if len(axes) == 1:
            return [args[0], float(axes[0]), name]
        if len(axes) > 1:
            raise self.fail(f"'{name}' is a named position of axes {', '.join(map(str, axes))} of '{args[0]}': "
                            f"say which (MOVE {args[0]} {axes[0]} TO {name})", st.args[1])
        raise self.fail(self._not_a_place(args[0], name), st.args[1])

    def _not_a_place(self, obj: str, name: str) -> str:
        """What MOVE obj TO name can go to, for a name that is none of them."""
        positions = sorted({p for a in self.scene.get(obj).axes for p in a.positions})
        places = [o for o in self.object_names if o != obj]
        known = [*places, *positions]
        hint = did_you_mean(name, known)
        listed = (f"; the objects are {', '.join(places[:12])}{' …' if len(places) > 12 else ''}" if places else
                  "; there is no other object")
        listed += f", and the named positions of '{obj}' {', '.join(positions)}" if positions else \
            f", and '{obj}' has no named positions"
        return f"MOVE {obj} TO '{name}': '{name}' is neither an object to go to nor a named position of '{obj}'" \
            + (hint or listed)

    def _place_goal(self, args: list, st: ast.Statement, inst: Instance) -> Total:
        """A MOVE … TO an object: a goal whose total is solved when the sweep
        knows everything else that moves the object (goals.PlaceGoal)."""
        if not isinstance(args[0], str):
            raise self.fail(type_message("POSITION", "string", args[0]), st.args[0])
        o = self._object(args[0], st.args[0])
        target = args[1]
        if target == args[0]:
            raise self.fail(f"MOVE {target} TO {target}: an object cannot go to itself", st.args[1])
        if self.scene.objects[o].reference is None:
            raise self.fail(f"'{args[0]}' has no points, so it has no reference point to move", st.args[0])
        if self.scene.get(target).reference is None:
            raise self.fail(f"'{target}' has no points, so it has no reference point to go to", st.args[1])
        short = 0.0
        if len(args) == 3:
            if isinstance(args[2], str):
                raise self.fail(type_message("MOVE … TO … SHORT BY", "number", args[2]), st.args[2])
            short = self._bounded(args[2], st.args[2])
        self.place_goals[id(inst)] = PlaceGoal(inst, o, target, short)
        return Total("MOVE", self.object_names[o], np.zeros(3), o)

    def _place_total(self, g: PlaceGoal, state: SceneState) -> np.ndarray | None:
        """The move that takes g's object's reference point where g says,
        from where the state puts it (the state of g's last frame counting
        all but g); None, reported, when it is too large for MOTION."""
        pose = self._posed(state)
        obj = self.scene.objects[g.obj]
        here = pose.points[obj.reference]
        there = pose.points[self.scene.get(g.target).reference]
        way = there - here
        length = float(np.sqrt((way ** 2).sum()))
        if g.short and length > 0.0:
            way = way * ((length - g.short) / length)
        # A move is made in the father's frame: its world rotation turns it. In
        # plain floats, not BLAS, whose last bits differ from CPU to CPU.
        world = way.tolist()
        if obj.father is not None:
            turn = pose.world[obj.father.index][:3, :3].tolist()
            world = [turn[0][i] * world[0] + turn[1][i] * world[1] + turn[2][i] * world[2] for i in range(3)]
        try:
            return np.array([self._bounded(float(v), g.inst.statement) for v in world])
        except MopError as err:
            self.error(in_call(err, g.inst.chain))
            return None

    def _place_conflict(self, a: PlaceGoal, b: PlaceGoal) -> None:
        name = self.object_names[a.obj]
        sa, sb = a.inst.statement, b.inst.statement
        # Two goals conflict when both are at set-up or both are timed and overlap (goals.place_conflicts).
        when = "at set-up" if a.inst.period is None else \
            f"on frames {max(a.inst.timed_period[0], b.inst.timed_period[0])} to " \
            f"{min(a.inst.timed_period[1], b.inst.timed_period[1])}"
        self.error(in_call(self.fail(
            f"this MOVE {name} TO {b.target} and the MOVE {name} TO {a.target} at line {sa.span.line} both take "
            f"'{name}' somewhere {when}: each would have to count the other, so neither can; give them periods "
            "one after the other", sb), b.inst.chain))

    def _object(self, name: str, node) -> int:
        if name not in self.object_index:
            raise self.fail(unknown_object(name, self.object_names), node)
        return self.object_index[name]

    def _axis_slot(self, name: str, k: float, node_obj, node_axis) -> int:
        o = self._object(name, node_obj)
        axes = self.object_slots[o]
        if k != int(k) or not 1 <= k <= len(axes):
            have = f"axes 1 to {len(axes)}" if len(axes) > 1 else ("axis 1" if axes else "no axes")
            raise self.fail(f"'{name}' has {have}; there is no axis {k:g}", node_axis)
        return axes[int(k) - 1]

    def _change(self, word: str, args: list, st: ast.Statement, inst: Instance) -> Total:
        a = st.args
        if word == "ROTATE":
            slot = self._axis_slot(args[0], args[1], a[0], a[1])
            return Total("ROTATE", self.slot_names[slot], self._bounded(args[2], a[2]), slot)
        if word == "POSITION":
            slot = self._axis_slot(args[0], args[1], a[0], a[1])
            try:
                target = self.scene.named_position(args[0], int(args[1]), args[2])
            except MopError as err:
                raise self.fail(err.message, a[2]) from None
            # A goal: its total is solved when the sweep knows what else turns the axis (goals.py).
            self.goals[id(inst)] = Goal(inst, ("ROTATE", slot), float(target), args[2])
            return Total("ROTATE", self.slot_names[slot], 0.0, slot)
        if word == "MOVE":
            o = self._object(args[0], a[0])
            moved = [self._bounded(v, node) for v, node in zip(args[1:4], a[1:4])]
            return Total("MOVE", self.object_names[o], np.array(moved, dtype=float), o)
        if word == "SHAPE":
            self._object(args[0], a[0])
            try:
                slot = self.scene.shape(args[0], args[1]).slot
            except MopError as err:
                raise self.fail(err.message, a[1]) from None
            return Total("SHAPE", self.shape_names[slot], self._bounded(args[2], a[2]), slot)
        return self._setting_change(word, args, st, inst.start is not None)

    def _bounded(self, value: float, node) -> float:
        """A statement's change, held to the size of a MOTION number."""
        problem = oc.check_operand("F", float(value))
        if problem:
            raise self.fail(problem, node)
        return float(value)

    def _setting_change(self, word: str, args: list, st: ast.Statement, timed: bool) -> Total:
        """A setting's opcode and operands, as MOTION will hold them."""
        a = st.args
        if word == "COLOR":
            self._object(args[0], a[0])
        if word == "SHADING":
            mode = args[0].upper()
            if mode not in oc.SHADING_MODES:
                quoted = [f'"{m}"' for m in oc.SHADING_MODES]
                raise self.fail(f"SHADING is {', '.join(quoted[:-1])} or {quoted[-1]}", a[0])
            args = [oc.SHADING_MODES.index(mode)]
        if word == "ANTIALIAS":
            switch = args[0].upper()
            if switch not in oc.SWITCHES:
                raise self.fail("ANTIALIAS is \"ON\" or \"OFF\"", a[0])
            args = [oc.SWITCHES.index(switch)]
        if word == "SUBDIVIDE":
            if args[0] != int(args[0]):
                raise self.fail(oc.OPERAND_RULES["L"], a[0])
            args = [int(args[0])]
        if word == "RESOLUTION":
            if any(v != int(v) for v in args):
                raise self.fail("a RESOLUTION is whole numbers of pixels", st.instruction)
            args = [int(v) for v in args]
        if word in _CAMERA_MOVES:
            op = next(o for o in _OP["CAMERA"] if len(o.operands) == len(args))
        else:
            op = _OP[word][0]
        operands = tuple(float(v) if isinstance(v, float) else v for v in args)
        if word in _CAMERA_MOVES and timed:
            # A move's goal keeps the up vector and field of view it leaves
            # out from the camera it starts from: every frame is judged in _cameras.
            problem = next(filter(None, (oc.check_operand(k, v) for k, v in zip(op.operands, operands))), None)
        else:
            problem = oc.check_operands(op, operands)
        if problem:
            raise self.fail(problem, st)
        return Total("SETTING", op, operands)

    def _setting(self, into: dict, total: Total, inst: Instance, when: str) -> None:
        op, args = total.setting
        word = op.mnemonic
        key = (word, args[0]) if word == "COLOR" else word
        if key in into and into[key][1] != args:
            other = into[key][2]
            self.error(self.fail(f"two {word} settings {when} disagree (the other is at line "
                                 f"{other.span.line}); which one wins would depend on their order", inst.statement))
            return
        into[key] = (op, args, inst.statement)

    def _in_force(self, film: _Film, camera_at, key: tuple[str, str], frame: int) -> tuple:
        """The operands of a setting in force before `frame` when no fade of
        it came first: the set-up's, or MOTION's default."""
        word, obj = key
        given = film.setup_settings.get((word, obj) if word == "COLOR" else word)
        if given is not None:
            return given[1]
        if word == "COLOR":
            return (obj, *self.scene.get(obj).color)
        if word == "LIGHT":
            # No LIGHT: the headlight, from the centre of interest toward the eye.
            cam = camera_at(frame - 1)
            return tuple(float(e - c) for e, c in zip(cam.eye, cam.center))
        value = getattr(_DEFAULTS, word.lower())
        return tuple(value) if isinstance(value, tuple) else (value,)

    def _setup_instructions(self, film: _Film, weights: np.ndarray) -> list[Instruction]:
        """LOAD, the set-up's settings, then what the set-up turns, moves and shapes."""
        setup_rot, setup_mov = film.setup_rot, film.setup_mov
        out = []
        for path, _ in sorted(self.d.loads, key=lambda ps: str(ps[0])):
            rel = os.path.relpath(path, self.relative_to)
            out.append(Instruction(_OP["LOAD"][0], (Path(rel).as_posix(),)))
        out.extend(_ordered(film.setup_settings))
        for o, slots in enumerate(self.object_slots):
            for s in slots:
                if setup_rot[s] != 0.0:
                    out.append(Instruction(_ROTATE, (*self.slot_names[s], float(setup_rot[s]))))
            if np.any(setup_mov[o] != 0.0):
                out.append(Instruction(_MOVE, (self.object_names[o], *map(float, setup_mov[o]))))
        for slot, (obj, shape) in enumerate(self.shape_names):
            if weights[slot, 0] != 0.0:
                out.append(Instruction(oc.SHAPE, (obj, shape, float(weights[slot, 0]))))
        return out

    def _cameras(self, cameras: list[Instance], film: _Film, events: dict[int, list[Instruction]]):
        """CAMERA over a period moves the camera from where it is to where the
        statement says, ORBIT takes it round its centre of interest, each at
        its statement's rate (mop/paths.py); periods must not overlap, and
        every frame's camera must be able to take a picture. Returns the
        camera in force after a given frame (0: before the first)."""
        if not cameras:
            return lambda f: self._first_camera(film)
        done = [i for i in cameras if self._activate(i) is not None]
        done.sort(key=lambda i: (*i.timed_period, i.statement.instruction.text.upper(), str(_total(i).value)))
        current = first = self._first_camera(film)
        segments = []  # (first frame, the move's cameras, where it ends)
        before: Instance | None = None
        before_applied = (0, 0)
        for inst in done:
            applied = inst.applied
            assert applied is not None, "a camera move has a period"
            if before is not None and applied[0] <= before_applied[1]:
                self.error(self.fail(f"two camera moves overlap at frame {inst.start} (the other, "
                                     f"{before.statement.instruction.text.upper()}, is at line "
                                     f"{before.statement.span.line})", inst.statement))
                continue
            before, before_applied = inst, applied
            target = CameraSpec.from_operands(_total(inst).setting[1], like=current)
            rows = self._camera_path(inst, current, target, film.frames)
            if rows is not None and len(rows):
                loc = (source_loc(inst.statement),)
                for f, row in enumerate(rows.tolist(), start=applied[0]):
                    events.setdefault(f, []).append(Instruction(_CAMERA10, tuple(row), loc))
                if applied[1] < inst.timed_period[1]:  # cut by its call: it stops where it is
                    r = rows[-1]
                    target = CameraSpec(tuple(r[0:3]), tuple(r[3:6]), float(r[6]), tuple(r[7:10]))
                segments.append((applied[0], rows, target))
            current = target
        return lambda f: _camera_after(f, first, segments)

    def _camera_path(self, inst: Instance, current: CameraSpec, target: CameraSpec, frames: int):
        """The camera of each frame of a move, as rows of CAMERA's ten
        operands; None, and an error, when a frame's camera cannot take a picture."""
        word = inst.statement.instruction.text.upper()
        first, along = inst.progress(frames)
        s = along[1:]
        try:
            rows = orbit(current, target, s) if word == "ORBIT" else \
                straight(camera_row(current), camera_row(target), s)
        except PathError as err:
            self.error(in_call(self.fail(f"{word}: {err}", inst.statement), inst.chain))
            return None
        bad = camera_problem(rows)
        # A move (a period longer than a frame; one frame is a cut) is judged from the camera it starts from.
        over = turns_over(np.vstack([camera_row(current), rows])) if word == "CAMERA" and inst.frames > 1 else None
        if over is not None and (bad is None or over[0] <= bad[0]):
            f = first + over[0]
            self.error(in_call(self.fail(
                f"between frames {f - 1} and {f} the camera passes over or under its centre of interest, so the "
                f"picture turns upside down from one frame to the next (its up turns {over[1]:.0f}°); a CAMERA "
                "move takes the eye in a straight line, an ORBIT goes round the centre",
                inst.statement), inst.chain))
            return None
        if bad is None:
            return rows
        i, why = bad
        eye, centre, up = (", ".join(f"{v:g}" for v in rows[i, a:b]) for a, b in ((0, 3), (3, 6), (7, 10)))
        message = (f"the camera at frame {first + i} cannot take a picture: {why} "
                   f"(eye {eye}, centre {centre}, up {up})")
        if word == "CAMERA" and i < len(rows) - 1:
            message += "; a CAMERA move takes the eye in a straight line, an ORBIT goes round the centre"
        self.error(in_call(self.fail(message, inst.statement), inst.chain))
        return None

    def _first_camera(self, film: _Film) -> CameraSpec:
        """The camera of frame 1: a set-up CAMERA, or the default that frames
        the scene as it is at frame 1 (the VM makes the same one)."""
        setup_settings, frames = film.setup_settings, film.frames
        if "CAMERA" in setup_settings:
            return CameraSpec.from_operands(setup_settings["CAMERA"][1])
        res = setup_settings.get("RESOLUTION", (None, (DEFAULT_WIDTH, DEFAULT_HEIGHT)))[1]
        scene = self.scene
        saved = scene.copy_state()
        try:
            scene.restore_state(SceneState(film.setup_mov + (film.mov[:, 1] if frames >= 1 else 0.0),
                                           film.setup_rot + (film.rot[:, 1] if frames >= 1 else 0.0),
                                           np.clip(film.weights_at(min(frames, 1)), 0.0, 1.0)))
            lo, hi = scene.bounds() if scene.objects else (np.zeros(3), np.zeros(3))
        finally:
            scene.restore_state(saved)
        cam = resolve_camera(None, None, res[0], res[1], lo, hi)
        return CameraSpec(cam.eye, cam.center, cam.fov, cam.up)


def _state(film: _Film, frame: int) -> SceneState:
    """Every translation and angle at the end of `frame` (0: after the set-up), as added up so far."""
    return SceneState(film.setup_mov + film.mov[:, 1:frame + 1].sum(axis=1),
                      film.setup_rot + film.rot[:, 1:frame + 1].sum(axis=1),
                      np.clip(film.weights_at(frame), 0.0, 1.0))


def _camera_after(frame: int, first: CameraSpec, segments: list) -> CameraSpec:
    """The camera in force after `frame`, from the moves written out."""
    camera = first
    for start, rows, target in segments:
        if frame < start:
            break
        i = frame - start
        if i < len(rows):
            r = rows[i]
            camera = CameraSpec(tuple(r[0:3]), tuple(r[3:6]), float(r[6]), tuple(r[7:10]))
        else:
            camera = target
    return camera


# Most arguments are written as they are meant ("PALM", 1, 30): read without
# the evaluator, which costs more than the rest of an instance's activation.
_LITERALS = (ast.Number, ast.String)


def _literal(a: ast.Number | ast.String, text: str):
    if isinstance(a, ast.Number) and not math.isfinite(a.value):
        return evaluate(a, {}, text=text)  # says it is too large, as for any expression
    return a.value


def _key(inst: Instance, total: Total) -> tuple:
    """The order contributions are added in: by what they are, never by where
    they were written, so that shuffling statements changes no bit."""
    if total.kind == "SETTING":
        op, operands = total.setting
        return (1, inst.start or 0, op.mnemonic, str(operands))
    amount = total.amount
    value = (amount,) if isinstance(amount, float) else tuple(np.atleast_1d(amount).tolist())
    return (0, inst.start or 0, inst.end or 0, total.kind, total.index, inst.rate.name, value)


def _total(inst: Instance) -> Total:
    """The total of an instance the sweep has activated: a goal's, which
    solving it fills in."""
    assert inst.total is not None, "a goal's total is set when it is activated"
    return inst.total


def _ordered(settings: dict) -> list[Instruction]:
    return [Instruction(op, args, (source_loc(st),)) for op, args, st in
            sorted(settings.values(), key=lambda v: (v[0].code, v[1]))]


def schedule(d: Definitions, errors: list[MopError], relative_to: Path | None = None) -> Schedule:
    base = relative_to if relative_to is not None else Path(d.file).parent
    return _Scheduler(d, errors, base).run()
