"""Fades: INTENSITY, AMBIENT, BACKGROUND, COLOR and LIGHT over a frame period
change gradually, from the value in force when the period starts to the value
given, reached exactly on the period's last frame, at the period's rate.

MOTION's settings are absolute values, so a fade is written out as one
setting a frame (only where the value changes). It exists apart from the
sweep (`schedule.py`) because it needs what the sweep has found — the set-up's
settings, the camera of every frame (a LIGHT fades from the headlight when
none was set) — and decides nothing the sweep needs.

The value in force when a fade starts is the end of the fade of the same
setting before it, else the set-up's, else MOTION's default (the VM's
Settings; an object's colour from its body file). Two fades of one setting
(of one object, for COLOR) whose periods overlap are an error: which value
either starts from would be undecided."""

from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Callable

import numpy as np

from .expand import Instance, Total
from .paths import PathError, straight, turn
from .runtime import opcodes as oc
from .runtime.opcodes import Instruction, SourceLoc

# The settings that fade; the others (RESOLUTION, CLIP, SHADING, SUBDIVIDE, ANTIALIAS) switch at
# the first frame of their period, having no values between (docs/mop.md).
GRADUAL = ("INTENSITY", "AMBIENT", "BACKGROUND", "COLOR", "LIGHT")

Report = Callable[[str, Instance], None]


@dataclass(frozen=True, slots=True)
class Fade:
    inst: Instance
    op: oc.OpInfo
    args: tuple  # the operands given: the goal

    @property
    def start(self) -> int:
        assert self.inst.start is not None  # a fade has frames; a setting at set-up does not fade
        return self.inst.start

    @property
    def end(self) -> int:
        assert self.inst.end is not None  # as its start
        return self.inst.end

    @property
    def key(self) -> tuple:
        """Which setting it fades: one a word, COLOR one per object."""
        return (self.op.mnemonic, self.args[0] if self.op.mnemonic == "COLOR" else "")

    @property
    def what(self) -> str:
        return f"{self.op.mnemonic} fades of '{self.args[0]}'" if self.op.mnemonic == "COLOR" else \
            f"{self.op.mnemonic} fades"


def fades(timed: list[tuple[Instance, Total]]) -> list[Fade]:
    out = []
    for inst, total in timed:
        # A SETTING's total is its opcode and operands.
        assert isinstance(total.target, oc.OpInfo) and isinstance(total.value, tuple)
        out.append(Fade(inst, total.target, total.value))
    return out


def write_fades(found: list[Fade], initial: Callable[[tuple, int], tuple], frames: int,
                report: Report, loc: Callable[[Instance], SourceLoc]) -> dict[int, list[Instruction]]:
    """frame → the settings the fades write on it. `initial(key, frame)` is
    the value in force before `frame` when no fade of that setting came first."""
    by_key: dict[tuple, list[Fade]] = {}
    for fade in found:
        by_key.setdefault(fade.key, []).append(fade)
    out: dict[int, list[Instruction]] = {}
    for key in sorted(by_key):
        before = None
        for fade in _in_time(by_key[key]):
            if before is not None and fade.start <= before.end:
                report(f"two {fade.what} overlap at frame {fade.start} (the other is at line "
                       f"{before.inst.statement.span.line}); which value either starts from would be undecided",
                       fade.inst)
                continue
            start = before.args if before is not None else initial(key, fade.start)
            _write(fade, start, frames, report, loc, out)
            before = fade
    return out


def _in_time(found: list[Fade]) -> list[Fade]:
    """A setting's fades in the order of their periods; the same fade made
    twice (a routine called twice over the same frames) counts once."""
    unique = {(f.inst.start, f.inst.end, f.inst.rate.name, f.args): f for f in found}
    return [unique[k] for k in sorted(unique, key=lambda k: (k[0], k[1], k[2], str(k[3])))]


def _write(fade: Fade, start: tuple, frames: int, report: Report, loc, out: dict) -> None:
    """The fade's value on each of its frames, written where it changes."""
    inst, op = fade.inst, fade.op
    name = fade.args[:1] if op.mnemonic == "COLOR" else ()
    v0, v1 = np.array(start[len(name):], dtype=float), np.array(fade.args[len(name):], dtype=float)
    first, along = inst.progress(frames)  # cut to the frames of its calls and the film's
    s = along[1:]
    try:
        rows = turn(v0, v1, s) if op.mnemonic == "LIGHT" else straight(v0, v1, s)
    except PathError as err:
        report(f"LIGHT cannot fade from ({_numbers(v0)}) to ({_numbers(v1)}): {err}; fade by way of a "
               "direction between", inst)
        return
    lo, hi = np.minimum(v0, v1), np.maximum(v0, v1)
    previous = tuple(float(v) for v in v0)
    origin = (loc(inst),)
    for f, row in enumerate(rows.tolist(), start=first):
        args = (*name, *row)
        if np.any((np.asarray(row) < lo) | (np.asarray(row) > hi)) or op.mnemonic == "LIGHT":
            problem = oc.check_operands(op, args)
            if problem:
                report(f"at frame {f} the fade's rate overshoots: {op.mnemonic} would be {_numbers(row)}, "
                       f"and {problem}", inst)
                return
        if tuple(row) != previous:
            out.setdefault(f, []).append(Instruction(op, args, origin))
            previous = tuple(row)


def _numbers(values) -> str:
    return ", ".join(f"{float(v):g}" for v in values)
