"""The MOP compiler's front door: text in, MOTION out, every diagnostic found
on the way — parse, check, schedule — collected and reported together.

Diagnostics are errors and warnings in one list, in the order of their
places: a program with warnings only still compiles, and the caller shows
them (the command line on standard error, the language server as warnings)."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import ast
from .check import Definitions, check
from .conflicts import Conflict, Policy, find_conflicts
from .emit import columns, count, instructions, stream
from .parse import StatementCache, parse
from .runtime.bytecode import encode, pack
from .runtime.source import folder_of, read_source
from .runtime.errors import MopError, MopErrors, errors_of, in_order, tally, warnings_of
from .runtime.opcodes import Instruction
from .schedule import Schedule, schedule


@dataclass
class Compiled:
    program: ast.Program
    definitions: Definitions | None
    schedule: Schedule | None
    diagnostics: list[MopError]  # errors and warnings, in the order of their places
    conflicts: list[Conflict] = field(default_factory=list)  # also among the diagnostics (mop/conflicts.py)

    @property
    def errors(self) -> list[MopError]:
        """The diagnostics that keep the program from compiling."""
        return errors_of(self.diagnostics)

    @property
    def warnings(self) -> list[MopError]:
        return warnings_of(self.diagnostics)

    def instructions(self, origins: bool = False) -> list[Instruction]:
        """The MOTION program; with `origins`, each instruction names the MOP
        statements that made it (the bytecode's source map)."""
        if self.errors:
            raise MopErrors(self.errors)
        assert self.schedule is not None  # a program without one has errors
        return instructions(self.schedule, origins)

    def film(self) -> Film:
        """The MOTION program with its source map, to be run as a stream."""
        if self.errors:
            raise MopErrors(self.errors)
        assert self.schedule is not None  # a program without one has errors
        return Film(self.schedule)

    def bytecode(self, origins: bool = False) -> bytes:
        """The `.mob` file. Without a source map it is written column by column
        for the whole film at once (mop/emit.py); with one, instruction by
        instruction — the same bytes either way for the same program."""
        if self.errors:
            raise MopErrors(self.errors)
        assert self.schedule is not None  # a program without one has errors
        if origins:
            return encode(stream(self.schedule, True))
        return pack(*columns(self.schedule))


class Film:
    """A compiled program as a run takes it: its instructions, with their
    source map, are made as the VM takes them (mop/emit.py), so that a film
    of a million frames is never held whole. It answers what a run asks of a
    program as a decoded one does (runtime/bytecode.py's Program): its
    length, how many instructions of a kind, the few LOADs."""

    def __init__(self, schedule: Schedule):
        self.schedule = schedule
        self._count = count(schedule)

    def __iter__(self):
        return stream(self.schedule, True)

    def __len__(self) -> int:
        return self._count[0]

    def count(self, mnemonic: str) -> int:
        if mnemonic == "DISPLAY":
            return self._count[1]
        s = self.schedule
        few = sum(ins.op.mnemonic == mnemonic for ins in self._few())
        if mnemonic == "ROTATE" and s.rot.size:
            few += int(np.count_nonzero(s.rot[:, 1:]))
        if mnemonic == "MOVE" and s.mov.size:
            few += int(np.count_nonzero(np.any(s.mov[:, 1:, :] != 0.0, axis=2)))
        return few

    def where(self, *mnemonics: str) -> list[Instruction]:
        """The instructions of these kinds that are not a frame's changes (LOAD, READ…)."""
        return [ins for ins in self._few() if ins.op.mnemonic in mnemonics]

    def _few(self):
        """The set-up, and the settings and camera of the frames."""
        yield from self.schedule.setup
        for events in self.schedule.events.values():
            yield from events


def analyse(text: str, file: str, base: Path | None = None, relative_to: Path | None = None,
            policy: Policy = Policy(), cache: StatementCache | None = None) -> Compiled:
    """Everything the compiler knows of a program, and all its diagnostics;
    never raises for bad input (the language server uses this). `file` names
    the program in messages; LOAD paths are relative to `base` (by default the
    file's folder); the MOTION it makes names bodies relative to `relative_to`
    (by default `base`: where the output will be read from). `policy` says
    what to do with the conflicts of the film (mop/conflicts.py); a `cache`
    keeps the statements parsed from one call to the next (mop/parse.py)."""
    base = base if base is not None else folder_of(file)
    program, errors = parse(text, file, cache)
    definitions, check_errors = check(program, base)
    errors.extend(check_errors)
    # Without its bodies the film cannot be run: the loader's errors say why.
    result = schedule(definitions, errors, relative_to if relative_to is not None else base) \
        if definitions.bodies_ok else None
    conflicts = find_conflicts(definitions, result, policy, errors) if result is not None else []
    return Compiled(definitions.program or program, definitions, result, each_once(errors), conflicts)


def each_once(errors: list[MopError]) -> list[MopError]:
    """A program's diagnostics as they are reported: each problem once (the
    checker and the scheduler may each find it), in the order of their places."""
    return in_order({(e.span, e.message): e for e in errors}.values())


# The largest MOP program read: 175 times the minute film's (a MOP statement
# costs more to parse than a MOTION line, and this keeps it within about half
# a minute, docs/limits.md).
MAX_PROGRAM_BYTES = 1024 * 1024


def read_program(path: str | os.PathLike) -> str:
    return read_source(path, "program", MAX_PROGRAM_BYTES)


def compile_file(path: str | os.PathLike, relative_to: Path | None = None, werror: bool = False,
                 policy: Policy = Policy()) -> Compiled:
    """Compile a `.mop` file; raises MopErrors with every diagnostic if there
    is an error (or, with `werror`, a warning). The warnings of a program that
    compiles are in `Compiled.warnings`, for the caller to show."""
    text = read_program(path)
    result = analyse(text, str(path), relative_to=relative_to, policy=policy)
    if result.errors or (werror and result.warnings):
        raise MopErrors(result.diagnostics + werror_failure(str(path), result.diagnostics, werror))
    return result


def werror_failure(file: str, diagnostics: list[MopError], werror: bool) -> list[MopError]:
    """The error that ends a report whose only problems are warnings, under `--werror`."""
    if not werror or errors_of(diagnostics) or not warnings_of(diagnostics):
        return []
    return [MopError(f"{tally(diagnostics)}, and --werror makes warnings errors", place=file)]
