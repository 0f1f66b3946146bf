"""Disassembly: MOTION instructions back to their canonical text.

`mopc dis` prints a bytecode file as MOTION text, and the two forms must
round-trip exactly (docs/motion.md, Canonical form), so every instruction has exactly one
spelling: the mnemonic in capitals, single spaces, names bare when they read
back as a bare word and quoted otherwise, paths always quoted, numbers in the
shortest decimal that reads back as the same float, the shading mode as its
word, and the source map as trailing `#@ file:line:col` annotations. Like
CPython's `dis`, formatting is kept apart from decoding, with one helper per
operand kind.
"""

from __future__ import annotations

from collections.abc import Iterable

from .motion import is_bare_file, is_bare_name, parse_motion
from .opcodes import KIND_WORDS, SHADING_MODES, SWITCHES, Instruction, SourceLoc


def format_number(value: float) -> str:
    """Python's repr (the shortest digits that read back exactly) without a
    trailing `.0`: 30, -0, 0.1, 1e+308, 5e-324."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


def format_name(name: str) -> str:
    return name if is_bare_name(name) else f'"{name}"'


def format_path(path: str) -> str:
    return f'"{path}"'  # a path is never a bare word: `flaps.body` would not read back


def format_location(loc: SourceLoc) -> str:
    file = loc.file if is_bare_file(loc.file) else f'"{loc.file}"'
    return f"{file}:{loc.line}:{loc.col}"


_FORMAT_OF_KIND = {
    "O": format_name,
    "S": format_name,
    "H": format_name,
    "P": format_path,
    "I": lambda pixels: str(int(pixels)),
    "A": lambda axis: str(int(axis)),
    "M": lambda mode: SHADING_MODES[mode],
    "B": lambda switch: SWITCHES[switch],
    "L": lambda levels: str(int(levels)),
    "F": format_number,
}
assert set(_FORMAT_OF_KIND) == set(KIND_WORDS), "every operand kind needs a format"


def format_instruction(instruction: Instruction) -> str:
    """One instruction as one line of canonical MOTION text (no newline)."""
    op = instruction.op
    text = " ".join([op.mnemonic, *(_FORMAT_OF_KIND[kind](value)
                                    for kind, value in zip(op.operands, instruction.args))])
    return text + "".join(f"  #@ {format_location(loc)}" for loc in instruction.origin)


def disassemble(instructions: Iterable[Instruction]) -> str:
    """A program as canonical MOTION text, one line per instruction."""
    return "".join(format_instruction(instruction) + "\n" for instruction in instructions)


def canonical(text: str, file: str) -> str:
    """The canonical spelling of a MOTION text (raises MopErrors if it has errors)."""
    return disassemble(parse_motion(text, file))
