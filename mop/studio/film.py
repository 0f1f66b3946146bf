"""A compiled film held in memory so that any frame can be drawn at once.

`mopc run` executes the whole MOTION program to reach a frame; the studio
asks for frames in any order, many a second, and again after every save. So
the film keeps the state of every frame (each axis's angle and each object's
translation) and the picture settings in force at each DISPLAY, and a frame
is posed and drawn from those alone.

The states are not found by executing the MOTION instructions one by one
(0.6 s for the minute film here) but from the schedule's per-frame changes:
the set-up runs through the VM, then each frame's merged change of an axis
or an object is added to the state before it, in frame order — exactly the
additions the VM makes, so that a frame drawn here is the same picture, bit
for bit, as `mopc run --frames N:N` draws (tests/studio/test_film.py holds
every frame's state to the VM's).

A frame's look (settings, camera, colours) changes only on the frames that
have settings of their own (the schedule's events, but for the weights of
shapes): the VM takes a DISPLAY on those frames alone, and every other
frame has the look of the last one before it (a DISPLAY on all 1,440 frames
of the minute film was half the time from a save to its picture). The looks
are taken as frames ask for them: the first picture after a save needs
those up to its frame, and the studio takes the rest after it (`take_looks`)."""

from __future__ import annotations

import threading
from bisect import bisect_right
from dataclasses import dataclass
from pathlib import Path
import numpy as np

from ..compile import Compiled, analyse, read_program
from ..conflicts import Policy
from ..parse import StatementCache
from ..runtime import opcodes as oc
from ..runtime.errors import MopError, MopErrors
from ..runtime.opcodes import Instruction
from ..runtime.picture import render
from ..runtime.raster import Renderer
from ..runtime.camera import Camera
from ..runtime.scene import Scene
from ..runtime.vm import VM, Frame, Settings

SHADINGS = oc.SHADING_MODES  # the renderer's modes, which a picture of the film may ask for

# The first picture after a save is drawn before the film's objects are tested
# against each other (a warning by default, and seconds of work on a long
# film); the server runs that test afterwards and adds what it finds.
FIRST_POLICY = Policy(contacts="off")


@dataclass
class Look:
    """What a DISPLAY took besides the pose: its settings, camera and colours."""

    settings: Settings
    camera: Camera
    colors: dict


class _Looks:
    """A frame sink that keeps the look of each frame, not its pose."""

    def __init__(self) -> None:
        self.looks: list[Look] = []

    def frame(self, frame: Frame) -> None:
        self.looks.append(Look(frame.settings, frame.camera, frame.colors))


class Film:
    """Every frame of a compiled program, ready to be drawn."""

    def __init__(self, path: Path, text: str, compiled: Compiled):
        self.path, self.text, self.compiled = path, text, compiled
        sched = compiled.schedule
        assert sched is not None, "a film is made of a program that compiled"
        looks = _Looks()
        scene = _rested(compiled)
        self._vm = VM(scene=scene, sink=looks, teletype=lambda line: None, limits="off")
        if scene is None:
            self._vm.execute(sched.setup, path)
        else:
            self._vm.execute([ins for ins in sched.setup if ins.op is not oc.LOAD], path)
        scene = self._vm.scene
        self.frames = max(sched.frames, 1)
        self._angles = _accumulate(scene.axis_angles, sched.rot, sched.frames,
                                   [scene.axis(name, k).slot for name, k in sched.slot_names])
        self._moves = _accumulate(scene.translations, sched.mov, sched.frames,
                                  [scene.get(name).index for name in sched.object_names])
        self._weights = np.zeros((len(scene.shape_weights), sched.weights.shape[1]))
        self._weights[[scene.shape(o, name).slot for o, name in sched.shape_names]] = sched.weights
        # Frame 1 always: its pose is the one the default camera frames. A
        # frame whose events only weigh shapes keeps the look of the one
        # before (the weights are posed from the schedule's, below): of the
        # minute film's 643 frames with events, 258 are such.
        self._look_frames = sorted({1, *(f for f, ins in sched.events.items()
                                         if 1 <= f <= self.frames and any(i.op is not oc.SHAPE for i in ins))})
        self._events = sched.events
        self._looks = looks.looks
        self._taking = threading.Lock()
        # Only the first DISPLAY reads the pose (the box that the default
        # camera frames), so only frame 1's state is put in place.
        self._pose(1)
        self._take_looks(0)
        self._renderer = Renderer()
        first = self._looks[0].settings
        self.width, self.height = first.width, first.height

    def _take_looks(self, last: int) -> None:
        """Run the VM on to the look of the `last` frame that changes it (by
        its place in _look_frames), if it has not got there. The looks are
        taken as frames ask for them, not all at once when the film is made:
        the first picture after a save is of a frame near where the user
        was, and the looks after it took 10–25 ms of the save."""
        if last < len(self._looks):
            return
        display = Instruction(oc.DISPLAY, ())
        # The server takes the rest in a thread of its own while frames are
        # drawn: one run of the VM at a time, and it is given no SHAPEs, so
        # that it never touches the scene a picture is being drawn of (a
        # picture has the weights from _pose).
        with self._taking:
            taken = len(self._looks)
            self._vm.execute([ins for f in self._look_frames[taken:last + 1]
                              for ins in (*(i for i in self._events.get(f, ()) if i.op is not oc.SHAPE), display)],
                             self.path)

    def take_looks(self) -> None:
        """Every frame's look, taken now: raises the MopError of a DISPLAY
        that cannot be taken (a camera that cannot project)."""
        self._take_looks(len(self._look_frames) - 1)

    def look(self, number: int) -> Look:
        """The settings, camera and colours of frame `number` (from 1)."""
        at = bisect_right(self._look_frames, number) - 1
        self._take_looks(at)
        return self._looks[at]

    @property
    def bodies(self) -> list[Path]:
        """The body files the program loads."""
        return [Path(f) for f in dict.fromkeys(o.file for o in self._vm.scene.objects)]

    def _pose(self, f: int) -> None:
        scene = self._vm.scene
        scene.axis_angles[:] = self._angles[:, min(f, self._angles.shape[1] - 1)]
        scene.translations[:] = self._moves[:, min(f, self._moves.shape[1] - 1)]
        if self._weights.size:  # the shapes' weights, as the film's SHAPEs set them (docs/mop.md, Shapes)
            scene.shape_weights[:] = self._weights[:, min(f, self._weights.shape[1] - 1)]

    def picture(self, number: int, shading: str | None = None) -> np.ndarray:
        """Frame `number` (from 1) as an (H, W, 3) uint8 picture; `shading`
        overrides the program's SHADING."""
        if not 1 <= number <= self.frames:
            raise MopError(f"frame {number} is not in the film (1 to {self.frames})")
        self._pose(number)
        look = self.look(number)
        frame = Frame(number, look.settings, look.camera, self._vm.scene, look.colors)
        rgb, _ = render(frame, self._renderer, shading=shading)
        return rgb


def _rested(compiled: Compiled) -> Scene | None:
    """The scene the checker loaded the program's bodies into, put at rest:
    the set-up's LOADs load the same files in the same order (by path), so
    it is the scene they would make, without reading and checking the
    bodies a second time. None if the checker loaded none."""
    d = compiled.definitions
    if d is None or not d.bodies_ok or not d.scene.objects:
        return None
    d.scene.axis_angles[:] = 0.0
    d.scene.translations[:] = 0.0
    return d.scene


def _accumulate(start: np.ndarray, changes: np.ndarray, frames: int, rows: list[int]) -> np.ndarray:
    """The state on each frame (column f, 0 for the set-up): the set-up's
    state, then each frame's changes added to the frame before, one addition
    a frame in order as the VM makes them."""
    steps = np.zeros((start.shape[0], frames + 1, *start.shape[1:]))
    steps[:, 0] = start
    if changes.size and rows:
        steps[rows, 1:] = changes[:, 1:frames + 1]
    return np.cumsum(steps, axis=1)


def compile_film(path: Path, text: str | None = None, cache: StatementCache | None = None
                 ) -> tuple[Film | None, Compiled | None, list[MopError]]:
    """The film of the program at `path` (its text, if already read), the
    compiler's answer, and the diagnostics; no film if there are errors.
    The studio keeps a `cache` of parsed statements from one save to the
    next: a save parses only the statements it changed."""
    try:
        text = read_program(path) if text is None else text
    except MopError as err:
        return None, None, [err]
    compiled = analyse(text, str(path), policy=FIRST_POLICY, cache=cache)
    if compiled.errors:
        return None, compiled, compiled.diagnostics
    try:
        return Film(path, text, compiled), compiled, compiled.diagnostics
    except MopErrors as err:
        return None, compiled, [*compiled.diagnostics, *err.errors]
    except MopError as err:
        return None, compiled, [*compiled.diagnostics, err]
