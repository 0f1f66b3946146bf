"""How fast the MOP compiler turns a program into a film of MOTION bytecode.

Three measurements, each the best of several runs in this one process:

1. A generated program of about 1,000 statements and routines (known
   statements, routine definitions, calls, groups, a recursive routine) on a
   hand-sized body, over 100,000 frames: MOTION instructions emitted per
   second, for the whole compile (parse, check, schedule, bytecode).
2. Scaling: the same program stretched from 10,000 to 100,000 frames (every
   period ×10): the time ratio, against the instruction ratio.
3. The paper's reference size, a minute of film: 1,440 frames and about 13,000
   instructions, compiled in-process (interpreter start-up excluded).

As a baseline, run side by side, the same film is written out instruction by
instruction (`encode(emit.instructions(schedule))`) instead of column by column.

    .venv/bin/python benchmarks/compile_bench.py [--runs 3]
"""

from __future__ import annotations

import argparse
import random
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "reference"))
from handlike import FINGERS, handlike_body_text  # noqa: E402

from mop.compile import analyse  # noqa: E402
from mop.runtime.bytecode import decode, encode  # noqa: E402

PARTS = ["THUMB1", "THUMB2", "THUMB3"] + [f"{f}{i}" for f in FINGERS for i in (1, 2, 3)]
RATES = ["LINEAR", "SINE", "SLOWIN", "SLOWOUT", "B", "R"]


def program(frames: int, statements: int = 1000, seed: int = 1972) -> str:
    """A film of `frames` frames in about `statements` statements: each period is
    a fixed fraction of the film, so stretching the film stretches them all."""
    rnd = random.Random(seed)
    unit = frames / 1000.0
    lines = ['LOAD "hand.body"', f"FRAMES {frames}",
             "B: TABLE 0, .2, .6, 1, .6, .2, 0", "R: RATE T^2 * (1 - T)",
             "ROTFIN(P, A, B2, C): BEGIN",
             '  ROTATE P, 1, A', "END",
             "CURL(F, A): BEGIN",
             *[f'  ROTATE "{f}{i}", 1, A * {0.5 + 0.25 * i}' for f in FINGERS for i in (1, 2, 3)],
             "END",
             "WAVE(A): BEGIN",
             f"  FIRST, FIRST + {max(2, round(12 * unit))}, SINE ROTATE \"PALM\", 1, A",
             f"  FIRST + {max(3, round(13 * unit))}, FIRST + {max(5, round(25 * unit))}, SINE ROTATE \"PALM\", 1, -A",
             f"  FIRST + {max(6, round(26 * unit))}, LAST WAVE A",
             "END"]
    made = len(lines)
    while made < statements:
        start = rnd.randint(1, frames - round(40 * unit) - 1)
        end = start + rnd.randint(max(2, round(5 * unit)), max(3, round(40 * unit)))
        rate = rnd.choice(RATES)
        pick = rnd.random()
        if pick < 0.7:
            part = rnd.choice(PARTS)
            lines.append(f'{start}, {end}, {rate} ROTATE "{part}", 1, {rnd.uniform(-40, 40):.3f}')
        elif pick < 0.85:
            lines.append(f"{start}, {end}, {rate} CURL \"X\", {rnd.uniform(-30, 30):.3f}")
        elif pick < 0.95:
            lines.append(f'{start}, {end}, {rate} ROTFIN "{rnd.choice(PARTS)}", {rnd.uniform(-20, 20):.3f}, 0, 0')
        else:
            lines.append(f"{start}, {min(end + round(200 * unit), frames)} WAVE {rnd.uniform(5, 15):.3f}")
        made += 1
    return "\n".join(lines) + "\n"


def minute() -> str:
    """The paper's reference: a minute of film, the fingers closing and opening
    in turn while the hand turns, about 13,000 MOTION changes."""
    lines = ['LOAD "hand.body"', "FRAMES 1440"]
    for cycle in range(4):
        base = 1 + cycle * 360
        for k, part in enumerate(PARTS):
            lines.append(f'{base + 3 * k}, {base + 3 * k + 79}, SINE POSITION "{part}", 1, "CLOSED"')
            lines.append(f'{base + 150 + 3 * k}, {base + 3 * k + 229}, SINE POSITION "{part}", 1, "OPEN"')
        lines.append(f'{base}, {base + 359}, SINE ROTATE "PALM", 1, {30 if cycle % 2 else -30}')
    return "\n".join(lines) + "\n"


def timed(text: str, folder: Path, runs: int, writer) -> tuple[float, int]:
    best, count = float("inf"), 0
    for _ in range(runs):
        start = time.perf_counter()
        result = analyse(text, str(folder / "prog.mop"), base=folder)
        assert not result.errors, result.errors[:3]
        data = writer(result)
        best = min(best, time.perf_counter() - start)
        count = len(decode(data))
    return best, count


def main() -> int:
    parser = argparse.ArgumentParser(description="compile generated MOP programs")
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "hand.body").write_text(handlike_body_text())
        columns = lambda r: r.bytecode()  # noqa: E731
        one_by_one = lambda r: encode(r.instructions())  # noqa: E731
        big = program(100_000)
        print(f"program: {big.count(chr(10))} lines, hand-sized body (16 objects, 16 axes)")
        t_small, n_small = timed(program(10_000), folder, args.runs, columns)
        t_big, n_big = timed(big, folder, args.runs, columns)
        t_base, n_base = timed(big, folder, args.runs, one_by_one)
        assert n_base == n_big
        print(f"100,000 frames: {n_big:,} instructions in {t_big:.3f} s = {n_big / t_big:,.0f} instructions/s")
        print(f" 10,000 frames: {n_small:,} instructions in {t_small:.3f} s = {n_small / t_small:,.0f} instructions/s")
        print(f"scaling: 10x the frames gives {n_big / n_small:.2f}x the instructions and costs "
              f"{t_big / t_small:.2f}x the time (target at most 11x)")
        print(f"baseline (instruction by instruction): {n_base / t_base:,.0f} instructions/s; "
              f"the column writer is {t_base / t_big:.1f}x faster, side by side in this run")
        t_min, n_min = timed(minute(), folder, args.runs, columns)
        print(f"a minute of film: 1,440 frames, {n_min:,} instructions in {t_min:.3f} s (target under 0.25 s)")
        met = n_big / t_big >= 1_000_000 and t_big / t_small <= 11 and t_min < 0.25
        print("targets:", "met" if met else "NOT met")
    return 0 if met else 1


if __name__ == "__main__":
    sys.exit(main())
