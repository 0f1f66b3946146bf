"""Joint limits: an axis's RANGE (docs/bodies.md) and the rule that every tool
applies to it the same way — the compiler to a whole film before anything is
drawn, the MOTION VM at each DISPLAY, the teletype at each instruction.

It lives in the runtime, not the compiler, because the VM needs the rule too
and the runtime never imports the compiler. What is here knows angles, frames
and axes; which MOP statements took an axis out of its range is the
compiler's to say (mop/conflicts.py).

The rule: an axis with a range is *outside* it when its angle is below the
low end or above the high end by more than `TOLERANCE` degrees, so that a turn
that adds up to an end exactly in floating point is not an excursion. An
*excursion* is a stretch of consecutive frames outside the range."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .errors import MopError, MopWarning, Span

if TYPE_CHECKING:
    from .opcodes import Instruction
    from .scene import Scene

TOLERANCE = 1e-9  # degrees
# What the tools do with an excursion: report it as an error or as a warning,
# or not look. The teletype refuses the instruction instead ("refuse").
MODES = ("error", "warning", "off")


def angle_text(degrees: float) -> str:
    """An angle as messages print it: 185°, 100.5°, -12.25°."""
    text = f"{degrees:.2f}".rstrip("0").rstrip(".")
    return ("0" if text == "-0" else text) + "°"


def range_text(low: float, high: float) -> str:
    return f"{angle_text(low)} to {angle_text(high)}"


@dataclass(frozen=True, slots=True)
class Ranged:
    """The axes of a scene that have a range, as arrays over those axes."""

    slots: np.ndarray  # the axes' places in the scene's angle array
    low: np.ndarray
    high: np.ndarray
    names: tuple[tuple[str, int], ...]  # (object, axis number) of each

    @classmethod
    def of(cls, scene: Scene) -> Ranged:
        axes = [(o.name, a, a.range) for o in scene.objects for a in o.axes if a.range is not None]
        return cls(np.array([a.slot for _, a, _ in axes], dtype=np.intp),
                   np.array([r[0] for _, _, r in axes], dtype=float),
                   np.array([r[1] for _, _, r in axes], dtype=float),
                   tuple((name, a.number) for name, a, _ in axes))

    def __len__(self) -> int:
        return len(self.slots)

    def excess(self, angles: np.ndarray) -> np.ndarray:
        """How far each ranged axis is past its range, in degrees: positive
        above the high end, negative below the low end, 0 inside. `angles` is
        the scene's angle array, or one such row per frame."""
        a = np.asarray(angles, dtype=float)[..., self.slots]
        over = np.where(a > self.high + TOLERANCE, a - self.high, 0.0)
        return np.where(a < self.low - TOLERANCE, a - self.low, over)


def outside(angle: float, low: float, high: float) -> float:
    """How far one angle is past its range (the sign as in `Ranged.excess`)."""
    if angle > high + TOLERANCE:
        return angle - high
    if angle < low - TOLERANCE:
        return angle - low
    return 0.0


def stretches(mask: np.ndarray) -> list[tuple[int, int]]:
    """The runs of True in a 1-D mask, as (first, last) indices, inclusive."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    edges = np.flatnonzero(m[1:] != m[:-1])
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])]


@dataclass(frozen=True, slots=True)
class Excursion:
    """A stretch of frames in which an axis is outside its range."""

    object: str
    axis: int
    low: float
    high: float
    first: int  # the first frame outside
    last: int  # the last frame outside
    worst: int  # the frame farthest outside (the first of them, if several)
    worst_angle: float
    frames: int  # the film's last frame: an excursion that reaches it never comes back

    @property
    def back(self) -> int | None:
        """The frame the axis is inside its range again; None if it never is."""
        return self.last + 1 if self.last < self.frames else None

    @property
    def above(self) -> bool:
        return self.worst_angle > self.high

    def what(self) -> str:
        """`INDEX2 axis 1 reaches 185° at frame 312 (its range is 0° to 100°)`."""
        return (f"{self.object} axis {self.axis} reaches {angle_text(self.worst_angle)} at frame {self.worst} "
                f"(its range is {range_text(self.low, self.high)})")

    def when(self) -> str:
        """`out at frame 300, back at frame 330`, as the stretch was."""
        if self.first == self.last:
            span = f"out at frame {self.first} only"
        else:
            span = f"out from frame {self.first}"
        back = self.back
        return f"{span}, back in range at frame {back}" if back is not None else f"{span}, to the end of the film"


def excursions(ranged: Ranged, angles: np.ndarray, first_frame: int = 1) -> list[Excursion]:
    """Every excursion in a film: `angles` holds the scene's angle array for
    each frame, frame `first_frame` in row 0. In the order of the axes, then
    of the frames."""
    if not len(ranged) or not len(angles):
        return []
    excess = ranged.excess(angles)
    frames = first_frame + len(angles) - 1
    found = []
    for k in np.flatnonzero(np.any(excess != 0.0, axis=0)):
        column = excess[:, k]
        for a, b in stretches(column != 0.0):
            w = a + int(np.argmax(np.abs(column[a:b + 1])))
            name, number = ranged.names[k]
            found.append(Excursion(name, number, float(ranged.low[k]), float(ranged.high[k]),
                                   a + first_frame, b + first_frame, w + first_frame,
                                   float(angles[w, ranged.slots[k]]), frames))
    return found


def place_of(ins: Instruction) -> Span | None:
    """Where an instruction was written: its line of MOTION text, or the MOP
    statement that the bytecode's source map names."""
    if ins.span is not None:
        return ins.span
    if ins.origin:
        o = ins.origin[0]
        return Span(o.file, o.line, o.col)
    return None


@dataclass
class LimitWatch:
    """The VM's side of the rule. At each DISPLAY every ranged axis must be
    inside its range; in "error" mode the first that is not stops the run, at
    the instruction that last turned it, in "warning" mode each excursion is
    kept for `warnings()`. In "refuse" mode (the teletype) an instruction that
    leaves its axis outside is refused before the next one runs."""

    mode: str = "error"
    turned: dict[int, Instruction] = field(default_factory=dict)  # slot → the instruction that last turned it
    _ranged: Ranged | None = None
    _objects: int = -1
    # slot → [first, last, worst, worst angle, index in Ranged, the instruction that turned it then]
    _open: dict[int, list] = field(default_factory=dict)
    _done: list[tuple[Excursion, Instruction | None]] = field(default_factory=list)

    def ranged(self, scene: Scene) -> Ranged:
        if self._ranged is None or self._objects != len(scene.objects):
            self._ranged, self._objects = Ranged.of(scene), len(scene.objects)
        return self._ranged

    def display(self, scene: Scene, frame: int) -> None:
        """A DISPLAY of frame `frame` (from 1)."""
        if self.mode in ("off", "refuse"):
            return
        ranged = self.ranged(scene)
        if not len(ranged):
            return
        excess = ranged.excess(scene.axis_angles)
        if self.mode == "error":
            bad = np.flatnonzero(excess)
            if len(bad):
                raise self._error(scene, ranged, int(bad[0]), f"at frame {frame}, ")
            return
        for k in range(len(ranged)):
            slot = int(ranged.slots[k])
            run = self._open.get(slot)
            if excess[k] != 0.0:
                angle = float(scene.axis_angles[slot])
                if run is None:
                    self._open[slot] = [frame, frame, frame, angle, k, self.turned.get(slot)]
                else:
                    run[1] = frame
                    if abs(excess[k]) > abs(outside(run[3], ranged.low[k], ranged.high[k])):
                        run[2], run[3], run[5] = frame, angle, self.turned.get(slot)
            elif run is not None:
                self._close(ranged, slot, frame)

    def refuse(self, scene: Scene, slot: int, before: float) -> None:
        """In "refuse" mode, after an instruction turned axis `slot` from
        `before`: put it back and raise, if it is now outside its range and
        farther out than it was."""
        if self.mode != "refuse":
            return
        ranged = self.ranged(scene)
        where = np.flatnonzero(ranged.slots == slot)
        if not len(where):
            return
        k = int(where[0])
        low, high = float(ranged.low[k]), float(ranged.high[k])
        now = float(scene.axis_angles[slot])
        if abs(outside(now, low, high)) > abs(outside(before, low, high)):
            scene.axis_angles[slot] = before
            name, number = ranged.names[k]
            raise MopError(f"refused: this would turn {name} axis {number} to {angle_text(now)}, outside its range "
                           f"({range_text(low, high)}); it stays at {angle_text(before)}")

    def _error(self, scene: Scene, ranged: Ranged, k: int, when: str) -> MopError:
        slot = int(ranged.slots[k])
        name, number = ranged.names[k]
        angle = float(scene.axis_angles[slot])
        message = (f"{when}{name} axis {number} is at {angle_text(angle)}, outside its range "
                   f"({range_text(float(ranged.low[k]), float(ranged.high[k]))})")
        ins = self.turned.get(slot)
        span = place_of(ins) if ins is not None else None
        if ins is not None and span is None:
            message += f"; the last instruction to turn it was {ins.op.mnemonic} {' '.join(map(str, ins.args))}"
        return MopError(message, span)

    def _close(self, ranged: Ranged, slot: int, frame: int | None) -> None:
        first, last, worst, angle, k, ins = self._open.pop(slot)
        name, number = ranged.names[k]
        self._done.append((Excursion(name, number, float(ranged.low[k]), float(ranged.high[k]), first, last, worst,
                                     angle, last + 1 if frame is not None else last), ins))

    def warnings(self) -> list[MopWarning]:
        """In "warning" mode, each excursion of the run so far, at the
        instruction that had turned the axis last at its worst frame."""
        if self._ranged is not None:
            for slot in list(self._open):
                self._close(self._ranged, slot, None)
        out = []
        for e, ins in sorted(self._done, key=lambda d: (d[0].first, d[0].object, d[0].axis)):
            out.append(MopWarning(f"{e.what()}; {e.when()}", place_of(ins) if ins is not None else None))
        return out
