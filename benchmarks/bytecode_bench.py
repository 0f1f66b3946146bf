"""How fast MOTION programs go to bytecode and back.

A compiled movie is loaded whole before it runs, so decoding (with its full
validation) must stay far ahead of everything else: the target is two million
instructions a second. Two programs of the compiler's output shape are timed —
the paper's minute of film (about 13,000 instructions: nine ROTATEs and a
DISPLAY a frame, sixteen objects, a source map entry per ROTATE) and a feature of
over a million instructions — decoding, encoding and parsing the MOTION text.

    .venv/bin/python benchmarks/bytecode_bench.py
"""

from __future__ import annotations

import time

from mop.runtime.bytecode import decode, encode
from mop.runtime.dis import disassemble
from mop.runtime.motion import parse_motion
from mop.runtime.opcodes import DISPLAY, ROTATE, Instruction, SourceLoc

TARGET = 2_000_000  # decoded instructions a second


def film(frames: int) -> list[Instruction]:
    """A program shaped like the compiler's: per frame nine ROTATEs of sixteen
    objects in turn, each traced to a MOP statement, then DISPLAY."""
    objects = [f"FINGER{k}" for k in range(16)]
    program = []
    for frame in range(1, frames + 1):
        for k in range(9):
            name = objects[(frame + k) % len(objects)]
            degrees = 0.3 * ((frame * 7 + k) % 101) - 15.0
            program.append(Instruction(ROTATE, (name, 1 + k % 3, degrees),
                                       (SourceLoc("hand.mop", 10 + k, 1),)))
        program.append(Instruction(DISPLAY, ()))
    return program


def best(function, runs: int) -> float:
    """The best of several runs, in seconds (the machine's speed swings)."""
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    print(f"{'program':<10} {'instructions':>12} {'bytes':>11} {'decode/s':>12} "
          f"{'encode/s':>12} {'parse/s':>12}")
    for label, frames, parse_runs in (("minute", 1300, 3), ("feature", 100_000, 0)):
        program = film(frames)
        data = encode(program)
        n = len(program)
        runs = 20 if n < 100_000 else 5
        decode_s = best(lambda data=data: decode(data), runs)
        encode_s = best(lambda program=program: encode(program), max(runs // 4, 2))
        parse = "-"
        if parse_runs:
            text = disassemble(program)
            parse = f"{n / best(lambda text=text: parse_motion(text, 'film.motion'), parse_runs):12,.0f}"
        print(f"{label:<10} {n:>12,} {len(data):>11,} {n / decode_s:12,.0f} {n / encode_s:12,.0f} {parse:>12}")
        if n / decode_s < TARGET:
            print(f"  below the target of {TARGET:,} decoded instructions a second")


if __name__ == "__main__":
    main()
