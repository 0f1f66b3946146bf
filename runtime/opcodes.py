"""The MOTION instruction set: the one table that the text parser, the bytecode
reader and writer, the disassembler, the VM and (later) the compiler, REPL and
editor grammars all derive from.

Each opcode has a mnemonic (its word in `.motion` text), a string of operand
kinds, and an optional check of its operand values that both the assembler and
the bytecode loader apply, so a program is validated once, before it runs.

Operand kinds, and the bytecode stream each lives in:

    kind  meaning                               stream
    O     object name (an index in the names)   words  (u32)
    S     named position of an axis             words  (u32)
    P     file path, relative to the reader     words  (u32)
    I     pixel count, 1..MAX_PIXELS            words  (u32)
    A     axis number, 1..255                   bytes  (u8)
    M     shading mode (SMOOTH, FLAT, WIRE)     bytes  (u8)
    B     switch (OFF, ON)                      bytes  (u8: 0, 1)
    L     subdivision levels, 0..MAX_LEVELS     bytes  (u8)
    F     number (finite float64)               numbers (f64)

Several opcodes may share a mnemonic when they differ only in how many operands
were given (CAMERA with or without a field of view and an up vector), like Lua's
LOADK/LOADKX: the text form chooses by count, the disassembler prints the word.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from collections.abc import Callable

from .camera import DEFAULT_UP
from .errors import Span

MAX_PIXELS = 16384  # widest or tallest picture RESOLUTION accepts
MAX_LEVELS = 6      # most Catmull–Clark levels SUBDIVIDE takes (runtime/subdivide.py)
# The largest size of any number MOTION holds: an operand, a coordinate, an
# object's translation or angle. Products of a few such numbers (a normal, a
# squared length) stay finite, so no computation on them overflows
# (docs/limits.md).
MAX_MAGNITUDE = 1e15
MAGNITUDE = f"1e{round(math.log10(MAX_MAGNITUDE))}"  # as messages write it
SHADING_MODES = ("SMOOTH", "FLAT", "WIRE")
_MODES_IN_WORDS = ", ".join(SHADING_MODES[:-1]) + " or " + SHADING_MODES[-1]
SWITCHES = ("OFF", "ON")  # a switch's byte is its index here
_SWITCHES_IN_WORDS = " or ".join(reversed(SWITCHES))  # ON first, as people say it

KIND_WORDS = {"O": "object", "S": "position", "H": "shape", "P": "path", "I": "pixels",
              "A": "axis", "M": "mode", "B": "switch", "L": "levels", "F": "number"}
KIND_NAMES = {
    "O": "an object name",
    "S": "a named position",
    "H": "a shape of the object",
    "P": "a file path",
    "I": "a whole number of pixels",
    "A": "an axis number",
    "M": f"a shading mode ({_MODES_IN_WORDS})",
    "B": _SWITCHES_IN_WORDS,
    "L": "a number of subdivision levels",
    "F": "a number",
}
STREAM_OF_KIND = {"O": "words", "S": "words", "H": "words", "P": "words", "I": "words",
                  "A": "bytes", "M": "bytes", "B": "bytes", "L": "bytes", "F": "numbers"}
NAME_KINDS = frozenset("OSHP")


def _unit_interval(*values: float) -> str | None:
    if any(not 0.0 <= v <= 1.0 for v in values):
        return "colour components must lie between 0 and 1"
    return None


def _check_weight(args: tuple) -> str | None:
    if not 0.0 <= args[2] <= 1.0:
        return "a shape's weight lies between 0 (the object as its POINTS give it) and 1 (the shape itself)"
    return None


def _check_camera(args: tuple) -> str | None:
    eye, center = args[0:3], args[3:6]
    if eye == center:
        return "the eye and the centre of interest must differ"
    if len(args) >= 7 and not 0.0 < args[6] < 180.0:
        return "the field of view must lie strictly between 0 and 180 degrees"
    # Without an up vector the camera has the default one, which the line of
    # sight must not follow either: a camera looking straight down has no "up".
    up = tuple(args[7:10]) if len(args) == 10 else DEFAULT_UP
    if up == (0.0, 0.0, 0.0):
        return "the up vector must not be zero"
    view = [c - e for e, c in zip(eye, center)]
    cross = (view[1] * up[2] - view[2] * up[1], view[2] * up[0] - view[0] * up[2],
             view[0] * up[1] - view[1] * up[0])
    if math.hypot(*cross) <= 1e-12 * math.hypot(*view) * math.hypot(*up):
        if len(args) == 10:
            return "the up vector must not be parallel to the line of sight"
        return (f"the camera looks along the default up vector ({', '.join(f'{v:g}' for v in DEFAULT_UP)}): "
                "give CAMERA an up vector (ex ey ez cx cy cz fov ux uy uz)")
    return None


def _check_clip(args: tuple) -> str | None:
    near, far = args
    if not 0.0 < near < far:
        return "CLIP needs 0 < near < far"
    return None


def _check_light(args: tuple) -> str | None:
    if args == (0.0, 0.0, 0.0):
        return "the light direction must not be zero"
    return None


def _check_non_negative(args: tuple) -> str | None:
    if args[0] < 0.0:
        return "the value must not be negative"
    return None


@dataclass(frozen=True, slots=True)
class OpInfo:
    code: int
    mnemonic: str
    operands: str  # the kind of each operand, one letter each (see the table above)
    names: tuple[str, ...]  # what each operand is called in messages, hovers and the docs
    doc: str  # what the instruction does
    check: Callable[[tuple], str | None] | None = None

    def __post_init__(self) -> None:
        if len(self.names) != len(self.operands):
            raise ValueError(f"{self.mnemonic} 0x{self.code:02x}: {len(self.operands)} operands, "
                             f"{len(self.names)} names")

    @property
    def signature(self) -> str:
        return " ".join([self.mnemonic, *(KIND_WORDS[k] for k in self.operands)])

    @property
    def form(self) -> str:
        """The operands as the documentation writes them: `object axis degrees`."""
        return " ".join(self.names)


def _op(code: int, mnemonic: str, operands: str, names: str, doc: str,
        check: Callable[[tuple], str | None] | None = None) -> OpInfo:
    return OpInfo(code, mnemonic, operands, tuple(names.split()), doc, check)


# code  mnemonic   kinds   operand names   what it does
OPCODES: tuple[OpInfo, ...] = (
    _op(0x01, "LOAD", "P", "path", "add the body in the file to the scene"),
    _op(0x02, "READ", "P", "path", "execute the instructions of another MOTION file in place"),
    _op(0x10, "ROTATE", "OAF", "object axis degrees", "add degrees to the object's angle about the axis"),
    _op(0x11, "MOVE", "OFFF", "object dx dy dz", "add to the object's translation, in its father's frame"),
    _op(0x12, "POSITION", "OAS", "object axis name", "set the angle about the axis to the named position"),
    _op(0x20, "DISPLAY", "", "", "take the picture: the current state becomes the next frame"),
    _op(0x30, "ANGLE", "OA", "object axis", "answer the angle about the axis now"),
    _op(0x31, "TOGO", "OAS", "object axis name", "answer how far the axis must turn to reach the named position"),
    _op(0x32, "WHERE", "O", "object", "answer the translation, every angle and where the first point is"),
    _op(0x40, "RESOLUTION", "II", "width height", "the picture size in pixels"),
    _op(0x41, "BACKGROUND", "FFF", "r g b", "the colour behind every object", lambda a: _unit_interval(*a)),
    _op(0x42, "INTENSITY", "F", "i", "the strength of the light", _check_non_negative),
    _op(0x43, "AMBIENT", "F", "a", "light that reaches every surface", _check_non_negative),
    _op(0x44, "LIGHT", "FFF", "x y z", "the direction toward the light", _check_light),
    _op(0x50, "CAMERA", "FFFFFF", "ex ey ez cx cy cz", "eye and centre of interest", _check_camera),
    _op(0x51, "CAMERA", "FFFFFFF", "ex ey ez cx cy cz fov", "and the vertical field of view in degrees",
        _check_camera),
    _op(0x52, "CAMERA", "FFFFFFFFFF", "ex ey ez cx cy cz fov ux uy uz", "and the up vector", _check_camera),
    _op(0x53, "CLIP", "FF", "near far", "the distances of the clipping planes", _check_clip),
    _op(0x54, "SHADING", "M", "mode", "SMOOTH (Gouraud), FLAT or WIRE"),
    _op(0x55, "COLOR", "OFFF", "object r g b", "the object's colour", lambda a: _unit_interval(*a[1:])),
    _op(0x56, "SUBDIVIDE", "L", "levels", "draw the surfaces subdivided this many times by Catmull–Clark "
        "rules (0: the polygons as they are)"),
    _op(0x57, "ANTIALIAS", "B", "switch", "ON: edges without stair steps, each edge pixel by the exact share "
        "of it that each polygon covers; OFF (the default): each pixel by the polygon at its centre"),
    _op(0x58, "SHAPE", "OHF", "object shape weight", "set how far the object is toward one of its shapes (0 to 1; "
        "the shapes add up: each point at rest + Σ weight × (shape − rest), before the object turns)",
        _check_weight),
)

BY_CODE: dict[int, OpInfo] = {op.code: op for op in OPCODES}
BY_MNEMONIC: dict[str, tuple[OpInfo, ...]] = {}
for _info in OPCODES:
    BY_MNEMONIC[_info.mnemonic] = BY_MNEMONIC.get(_info.mnemonic, ()) + (_info,)
MNEMONICS: tuple[str, ...] = tuple(BY_MNEMONIC)

# The opcode of each single-opcode mnemonic, for code that names one directly.
LOAD, READ, ROTATE, MOVE, POSITION, DISPLAY, ANGLE, TOGO, WHERE, SHAPE = (
    BY_MNEMONIC[m][0] for m in ("LOAD", "READ", "ROTATE", "MOVE", "POSITION", "DISPLAY", "ANGLE", "TOGO", "WHERE",
                                "SHAPE"))


@dataclass(frozen=True, slots=True)
class SourceLoc:
    """One source-map entry: a statement (in MOP or MOTION text) behind an instruction."""

    file: str
    line: int
    col: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}"


@dataclass(frozen=True, slots=True)
class Instruction:
    """One MOTION instruction. `args` follow `op.operands`: str for O/S/H/P, int for
    I/A/M, float for F. `origin` is the source map (what made the instruction);
    `span` is where the instruction itself was written, when it came from text.
    Neither takes part in equality: two instructions are the same instruction."""

    op: OpInfo
    args: tuple
    origin: tuple[SourceLoc, ...] = field(default=(), compare=False)
    span: Span | None = field(default=None, compare=False)


# The rule each operand value obeys, worded once: the text parser, the bytecode
# loader and check_operands all report a broken rule in these words.
OPERAND_RULES = {
    "F": f"numbers must be finite and at most {MAGNITUDE} in size",
    "A": "axis numbers run from 1 to 255",
    "I": f"a picture is from 1 to {MAX_PIXELS} pixels wide and tall",
    "M": f"the shading mode must be {_MODES_IN_WORDS}",
    "B": f"a switch is {_SWITCHES_IN_WORDS}",
    "L": f"subdivision levels are a whole number from 0 to {MAX_LEVELS}",
    **dict.fromkeys(NAME_KINDS, "names must be non-empty and hold no quote, newline or NUL"),
}
NAME_FORBIDDEN = '"\n\r\0'  # a name is written between quotes on one line of text

# The reserved words of MOTION text: a name spelled like one is written quoted.
KEYWORDS = frozenset(MNEMONICS) | frozenset(SHADING_MODES) | frozenset(SWITCHES)


def check_operand(kind: str, value) -> str | None:
    """The rule of one operand kind (see OPERAND_RULES); the message, or None."""
    if kind == "F":
        ok = abs(value) <= MAX_MAGNITUDE  # false for NaN too
    elif kind == "A":
        ok = 1 <= value <= 255
    elif kind == "I":
        ok = 1 <= value <= MAX_PIXELS
    elif kind == "M":
        ok = 0 <= value < len(SHADING_MODES)
    elif kind == "B":
        ok = 0 <= value < len(SWITCHES)
    elif kind == "L":
        ok = 0 <= value <= MAX_LEVELS
    else:
        ok = bool(value) and not any(c in value for c in NAME_FORBIDDEN)
    return None if ok else OPERAND_RULES[kind]


def check_operands(op: OpInfo, args: tuple) -> str | None:
    """The value checks shared by the assembler and the bytecode loader; returns
    a message for the first problem, or None."""
    for kind, value in zip(op.operands, args):
        message = check_operand(kind, value)
        if message:
            return message
    return op.check(args) if op.check else None
