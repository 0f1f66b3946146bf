"""The MOTION virtual machine: executes MOTION instructions — from `.motion`
text, `.mob` bytecode or the teletype one line at a time — against a scene, and
hands every DISPLAY to a frame sink. Query answers go to the teletype.

The VM keeps the picture settings (camera, light, resolution, shading) beside
the scene's state; a frame is a snapshot of both, posed lazily so that a sink
that skips a frame costs nothing."""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Protocol

import numpy as np

from . import opcodes as oc
from .camera import DEFAULT_HEIGHT, DEFAULT_WIDTH, Camera, CameraError, CameraSpec, resolve_camera
from .errors import MopError, Span
from .limits import LimitWatch
from .opcodes import Instruction
from .scene import Scene
from .atomic import raise_if_stopped
from .source import folder_of
from .subdivide import check_level
from .pose import Pose

if TYPE_CHECKING:
    from .bytecode import Program


# How deep READ may nest (a file READs one that READs one…): each level is a
# few frames of Python's stack, which this keeps far from its limit.
MAX_READ_DEPTH = 50


@dataclass(frozen=True, slots=True)
class Settings:
    """The picture settings: the MOTION instructions that are not object changes."""

    width: int = DEFAULT_WIDTH
    height: int = DEFAULT_HEIGHT
    background: tuple[float, float, float] = (0.0, 0.0, 0.0)
    intensity: float = 0.8
    ambient: float = 0.2
    light: tuple[float, float, float] | None = None  # None: from the eye
    shading: str = "SMOOTH"
    antialias: bool = False  # ANTIALIAS ON: edges by exact pixel coverage (docs/renderer.md)
    subdivide: int = 0  # Catmull–Clark levels the picture is drawn at (runtime/subdivide.py)
    camera: CameraSpec | None = None  # None: frame the scene at the first frame
    clip: tuple[float, float] | None = None  # None: from the scene's size


@dataclass
class Frame:
    """One DISPLAY: its number (from 1), settings, camera, and the scene.

    A frame describes the scene as it is while the sink's `frame` method runs:
    the VM goes on changing the scene afterwards, so a sink that needs the
    pose or the state takes it then."""

    number: int
    settings: Settings
    camera: Camera
    scene: Scene
    colors: dict[str, tuple[float, float, float]]

    @cached_property
    def pose(self) -> Pose:
        return self.scene.pose()

    def to_json(self) -> dict:
        """The frame as docs/design.md's state dump describes it."""
        points = self.pose.points
        objects = {}
        for obj in self.scene.objects:
            own = points[obj.first:obj.first + obj.count].tolist()
            objects[obj.name] = {
                "move": list(self.scene.translation(obj.name)),
                "angles": {str(k): v for k, v in self.scene.angles(obj.name).items()},
                "points": {str(n): p for n, p in zip(obj.point_numbers, own)},
            }
            if obj.shapes:  # only then, so that a dump of a body without shapes reads as it always did
                objects[obj.name]["shapes"] = self.scene.weights(obj.name)
        return {"frame": self.number, "camera": self.camera.to_json(), "objects": objects}


class FrameSink(Protocol):
    """Where frames go: a picture writer, a state dump, the terminal."""

    def frame(self, frame: Frame) -> None: ...


Teletype = Callable[[str], None]


def format_number(x: float) -> str:
    """A number as the teletype prints it: ten significant digits, so that the
    last bits of rounding (89.99999999999999) do not show."""
    text = format(x, ".10g")
    return "0" if text == "-0" else text


class VM:
    """Executes MOTION. Instructions from text carry a span; from bytecode an
    index and perhaps a source map; errors point at whichever is known."""

    def __init__(self, scene: Scene | None = None, sink: FrameSink | None = None,
                 teletype: Teletype = print, overrides: dict | None = None, limits: str = "error"):
        self.scene = scene if scene is not None else Scene()
        # The axes' ranges (runtime/limits.py): "error", "warning", "off", or
        # "refuse" for the teletype, which refuses the instruction itself.
        self.limits = LimitWatch(limits)
        self.sink = sink
        self.teletype = teletype
        self.settings = Settings()
        # Command-line choices (--size) that win over the program's settings.
        self.overrides = dict(overrides or {})
        self.colors: dict[str, tuple[float, float, float]] = {}
        self.frame_number = 0
        # Told of every instruction that ran to its end, with the folder its
        # paths are relative to; a READ is told as the instructions it ran
        # (the teletype journals those of a READ that failed halfway).
        self.executed: Callable[[Instruction, Path], None] | None = None
        self._first_bounds: tuple[np.ndarray, np.ndarray] | None = None
        self._camera_set_by: Instruction | None = None  # the CAMERA in force, which a camera error names
        self._reading: list[Path] = []
        self._dispatch = {
            oc.BY_MNEMONIC[m][0].code: getattr(self, f"_op_{m.lower()}")
            for m in oc.MNEMONICS if m != "CAMERA"
        }
        for op in oc.BY_MNEMONIC["CAMERA"]:
            self._dispatch[op.code] = self._op_camera

    # -- running ----------------------------------------------------------

    def run_file(self, path: str | os.PathLike) -> None:
        """Execute a `.motion` or `.mob` file; relative paths in it are taken
        relative to the file's folder."""
        self.run_program(load_instructions(Path(path)), path)

    def run_program(self, instructions: Iterable[Instruction], path: str | os.PathLike) -> None:
        """Execute the instructions of the file at `path` (already read)."""
        path = Path(path)
        resolved = path.resolve()
        if resolved in self._reading:
            chain = " → ".join(p.name for p in [*self._reading, resolved])
            raise MopError(f"READ cycle: {chain}")
        self._reading.append(resolved)
        try:
            self.execute(instructions, path)
        finally:
            self._reading.pop()

    def execute(self, instructions: Iterable[Instruction], source: str | os.PathLike = "<teletype>") -> None:
        """Execute instructions in order. `source` is the file they came from:
        LOAD and READ paths are relative to its folder."""
        # From the teletype, paths are the typed ones, relative to where it runs.
        base = folder_of(source) if str(source) != "<teletype>" else Path()
        for index, ins in enumerate(instructions):
            # A failed instruction leaves no trace: a DISPLAY whose picture
            # could not be taken uses up no frame number. (A READ's own
            # instructions that ran stay done: each undid its own failure.)
            taken = self.frame_number, self._first_bounds
            raise_if_stopped()  # a stop that a library swallowed is not waited out to the end of the film
            try:
                self._dispatch[ins.op.code](ins, base)
            except MopError as err:
                if ins.op is not oc.READ:
                    self.frame_number, self._first_bounds = taken
                if err.span is None:
                    raise _locate(err, ins, index, source) from None
                raise
            if self.executed is not None and ins.op is not oc.READ:
                self.executed(ins, base)

    def step(self, ins: Instruction, source: str | os.PathLike = "<teletype>") -> None:
        """Execute one instruction (the teletype's line)."""
        self.execute([ins], source)

    # -- object changes ---------------------------------------------------

    def _op_load(self, ins: Instruction, base: Path) -> None:
        self.scene.load_body(base / ins.args[0])

    def _op_read(self, ins: Instruction, base: Path) -> None:
        if len(self._reading) > MAX_READ_DEPTH:
            raise MopError(f"READ may nest files at most {MAX_READ_DEPTH} deep (docs/limits.md); this READ "
                           "goes deeper")
        # A cycle (or a file that cannot be read) has no span of its own:
        # execute() gives it this READ's.
        self.run_file(base / ins.args[0])

    def _op_rotate(self, ins: Instruction, base: Path) -> None:
        self._turn(ins, self.scene.rotate)

    def _op_move(self, ins: Instruction, base: Path) -> None:
        self.scene.move(*ins.args)

    def _op_position(self, ins: Instruction, base: Path) -> None:
        self._turn(ins, self.scene.position)

    def _op_shape(self, ins: Instruction, base: Path) -> None:
        self.scene.set_shape(*ins.args)

    def _turn(self, ins: Instruction, change) -> None:
        """ROTATE or POSITION, remembered as the last to turn its axis (a
        range's error names it)."""
        slot = self.scene.axis(ins.args[0], ins.args[1]).slot
        before = float(self.scene.axis_angles[slot])
        change(*ins.args)
        self.limits.turned[slot] = ins
        self.limits.refuse(self.scene, slot, before)

    def _op_display(self, ins: Instruction, base: Path) -> None:
        self.frame_number += 1
        self.limits.display(self.scene, self.frame_number)
        if self._first_bounds is None:
            self._first_bounds = self.scene.bounds() if self.scene.objects else (np.zeros(3), np.zeros(3))
        if self.sink is None:
            return
        s = replace(self.settings, **self.overrides) if self.overrides else self.settings
        camera = resolve_camera(s.camera, s.clip, s.width, s.height, *self._first_bounds)
        try:
            self.sink.frame(Frame(self.frame_number, s, camera, self.scene, dict(self.colors)))
        except CameraError as err:
            # The DISPLAY only found the fault: the CAMERA that set the camera made it.
            by = self._camera_set_by
            message = f"at frame {self.frame_number}: {err.message}"
            if err.span is None and by is not None and (by.span is not None or by.origin):
                raise _locate(MopError(message), by, 0, "") from None
            raise MopError(message) from None

    # -- queries ----------------------------------------------------------

    def _op_angle(self, ins: Instruction, base: Path) -> None:
        name, axis = ins.args
        self.teletype(f"ANGLE {name} {axis} = {format_number(self.scene.angle(name, axis))}")

    def _op_togo(self, ins: Instruction, base: Path) -> None:
        name, axis, position = ins.args
        value = self.scene.togo(name, axis, position)
        self.teletype(f"TOGO {name} {axis} {position} = {format_number(value)}")

    def _op_where(self, ins: Instruction, base: Path) -> None:
        name = ins.args[0]
        obj = self.scene.get(name)
        move = " ".join(format_number(v) for v in self.scene.translation(name))
        angles = " ".join(f"{k}:{format_number(v)}" for k, v in self.scene.angles(name).items())
        parts = [f"WHERE {name} = MOVE {move}", f"ANGLES {angles or '-'}"]
        if obj.shapes:
            parts.append("SHAPES " + " ".join(f"{k}:{format_number(v)}" for k, v in self.scene.weights(name).items()))
        if obj.count:
            first = self.scene.pose().points[obj.first]
            parts.append(f"POINT {obj.point_numbers[0]} AT " + " ".join(format_number(v) for v in first))
        self.teletype("; ".join(parts))

    # -- settings ---------------------------------------------------------

    def _set(self, **changes) -> None:
        self.settings = replace(self.settings, **changes)

    def _op_resolution(self, ins: Instruction, base: Path) -> None:
        self._set(width=ins.args[0], height=ins.args[1])

    def _op_background(self, ins: Instruction, base: Path) -> None:
        self._set(background=tuple(ins.args))

    def _op_intensity(self, ins: Instruction, base: Path) -> None:
        self._set(intensity=ins.args[0])

    def _op_ambient(self, ins: Instruction, base: Path) -> None:
        self._set(ambient=ins.args[0])

    def _op_light(self, ins: Instruction, base: Path) -> None:
        self._set(light=tuple(ins.args))

    def _op_camera(self, ins: Instruction, base: Path) -> None:
        self._set(camera=CameraSpec.from_operands(ins.args))
        self._camera_set_by = ins

    def _op_clip(self, ins: Instruction, base: Path) -> None:
        self._set(clip=tuple(ins.args))

    def _op_shading(self, ins: Instruction, base: Path) -> None:
        self._set(shading=oc.SHADING_MODES[ins.args[0]])

    def _op_antialias(self, ins: Instruction, base: Path) -> None:
        self._set(antialias=oc.SWITCHES[ins.args[0]] == "ON")

    def _op_subdivide(self, ins: Instruction, base: Path) -> None:
        # Refused here, at its line, when the scene as it stands would be too
        # big subdivided; a LOAD after it is checked when the frame is drawn.
        check_level(ins.args[0], *self.scene.polygon_counts())
        self._set(subdivide=ins.args[0])

    def _op_color(self, ins: Instruction, base: Path) -> None:
        name, *rgb = ins.args
        self.scene.get(name)
        self.colors[name] = tuple(rgb)


def load_instructions(path: Path) -> Program:
    """The program of a `.mob` (by its magic) or `.motion` file, read once
    through the checked opener (runtime/source.py), and kept in columns: it
    makes its instructions as the VM takes them."""
    from .bytecode import MAGIC, decode
    from .motion import load_motion
    from .source import MAX_BYTECODE_BYTES, MAX_TEXT_BYTES, decode_text, read_bytes, too_large

    bytecode = Path(path).suffix.lower() == ".mob"
    data = read_bytes(path, "bytecode file" if bytecode else "MOTION file",
                      MAX_BYTECODE_BYTES if bytecode else max(MAX_BYTECODE_BYTES, MAX_TEXT_BYTES))
    # A .mob is bytecode even when its first bytes are wrong: then the loader says why.
    if bytecode or data.startswith(MAGIC):
        return decode(data, str(path))
    if len(data) > MAX_TEXT_BYTES:
        raise too_large(str(path), "MOTION file", MAX_TEXT_BYTES)
    return load_motion(decode_text(data, str(path)), str(path))


def _locate(err: MopError, ins: Instruction, index: int, source) -> MopError:
    """Give a runtime error the place of the instruction that caused it: its
    text, else the statement the source map names, else its index."""
    if ins.span is not None:
        return MopError(err.message, ins.span, text=err.text)
    if ins.origin:
        o = ins.origin[0]
        return MopError(err.message, Span(o.file, o.line, o.col))
    return MopError(err.message, place=f"{source}: instruction {index + 1} ({ins.op.mnemonic})")
