"""Hostile inputs that once took quadratic or cubic time, timed at n and 2n.

Each case is an input a fuzzer found that grew the time (or the output) far
faster than the input: a near-linear algorithm takes about twice as long for
twice the input, so the ratio column should read about 2 (a quadratic one
reads 4, a cubic one 8). docs/limits.md lists the limits these inputs meet.

1. MOTION error recovery: n lines, each a syntax error (20,000 took 76 s).
2. A report of errors: a MOP line of n junk characters, and the size of what
   `mopc check` prints for it (10 KB once printed 150 MB).
3. A body's father chain of n objects, and a cycle of n (a chain of 5,000
   hung the cubic cycle check); the tree depths of a chain of n objects.
4. A chain of n globals, each using the one before (990 was a RecursionError).
5. MOP error recovery: n statements, each a syntax error.
6. The action map of n statements (50,000 took 111 s), laid out and written
   as SVG; the program is compiled beforehand, outside the time.
7. The expansion of calls: a tree of calls of n steps in all (each group
   calling the next twice); then, alone, the time that programs which would
   expand without end, or sweep for an hour, take to be refused at a limit.

Each time is the best of several runs in this one process, in seconds of
CPU (the process's own time), which a shared machine's other work disturbs
far less than the time on the clock.

    .venv/bin/python benchmarks/hostile_bench.py [--runs 3] [--scale 1]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from mop.compile import analyse
from mop.runtime.body import check_body, parse_body
from mop.runtime.errors import MopError, MopErrors
from mop.runtime.motion import parse_motion
from mop.runtime.pose import tree_depths
from mop.timeline import layout, to_svg

# The programs LOAD the flaps from here, as if they stood beside them.
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
from mop.runtime.scene import Scene


def best(fn, runs: int) -> float:
    times = []
    for _ in range(runs):
        t = time.process_time()
        fn()
        times.append(time.process_time() - t)
    return min(times)


def refused(fn):
    """Run fn, which must fail with our own errors; return them."""
    try:
        fn()
    except MopError as err:
        return err
    raise AssertionError("the input was accepted")


def chain_body(n: int, cycle: bool) -> str:
    lines = []
    for i in range(n):
        lines += [f"NAME=O{i}", *([f"FATHER=O{(i - 1) % n}"] if i or cycle else []),
                  "POINTS", "1 0 0 0", "2 1 0 0", "3 0 1 0", "POLYGONS", "1 2 3", f"END O{i}"]
    return "\n".join(lines) + "\n"


def motion_errors(n: int):
    text = "MOVE A 1 2 ,,\n" * n
    return lambda: refused(lambda: parse_motion(text, "bad.motion"))


def report_of_junk(n: int):
    text = "@" * n + "\n"
    return lambda: len(refused(lambda: _check(text)).format())


def _check(text: str):
    result = analyse(text, "junk.mop")
    if result.errors:
        raise MopErrors(result.errors)


def body_chain(n: int, cycle: bool):
    text = chain_body(n, cycle)
    statements = parse_body(text, "chain.body")  # parsing is linear and not what is measured
    if cycle:
        return lambda: refused(lambda: check_body(statements, "chain.body", text, Scene()))
    return lambda: check_body(statements, "chain.body", text, Scene())


def depths(n: int):
    father = np.arange(-1, n - 1)
    return lambda: tree_depths(father)


def globals_chain(n: int):
    text = "A0 = 1\n" + "".join(f"A{i} = A{i - 1} + 1\n" for i in range(1, n))
    return lambda: analyse(text, "globals.mop")


def mop_errors(n: int):
    text = '1, 2 ROTATE "A" 1 2\n' * n
    return lambda: analyse(text, "bad.mop")


def timeline(n: int):
    text = 'LOAD "flaps.body"\n' + "".join(f'{1 + i % 1000},{9 + i % 1000} ROTATE "FLAP2",1,{i % 7 - 3}\n'
                                           for i in range(n))
    compiled = analyse(text, str(EXAMPLES / "timeline.mop"))
    assert not compiled.errors, compiled.errors[:3]
    return lambda: to_svg(*layout(compiled))


def tree_of_calls(steps: int, levels: int = 20) -> str:
    """A program that expands in `steps` steps: calls into groups that each
    call the next twice, down to an empty one (tests/test_hostile.py)."""
    lines = ['LOAD "flaps.body"']
    for i in range(levels):
        lines += [f"G{i}: BEGIN", f"  FIRST, LAST G{i + 1}", f"  FIRST, LAST G{i + 1}", "END"]
    lines += [f"G{levels}: BEGIN", "END"]
    for i in range(levels + 1):
        cost = 2 ** (levels - i + 2) - 2  # the call, its group, and the calls and groups below
        while steps >= cost:
            lines.append(f"1, 2 G{i}")
            steps -= cost
    lines += ['1, 2 ROTATE "FLAP2", 1, 1'] * steps
    return "\n".join(lines) + "\n"


def expansion(n: int):
    text = tree_of_calls(n)
    return lambda: analyse(text, str(EXAMPLES / "tree.mop"))


def doubling(levels: int, leaf: str) -> str:
    lines = ['LOAD "flaps.body"']
    for i in range(levels):
        lines += [f"G{i}: BEGIN", f"  FIRST, LAST G{i + 1}", f"  FIRST, LAST G{i + 1}", "END"]
    return "\n".join(lines + [f"G{levels}: BEGIN", leaf, "END", "1, 100 G0"]) + "\n"


RUNAWAY = {
    "a routine calling itself twice": 'LOAD "flaps.body"\nW: BEGIN\n  FIRST, LAST ROTATE "FLAP2", 1, 1\n'
                                      "  FIRST+1, LAST W\n  FIRST+2, LAST W\nEND\n1, 100 W\n",
    "20 groups, each calling the next twice": doubling(20, '  FIRST, LAST ROTATE "FLAP2", 1, 1'),
    "the same, the leaf an empty group": doubling(20, ""),
    "17 such groups over a million frames (frames in all)": doubling(17, '  FIRST, LAST ROTATE "FLAP2", 1, 1')
    .replace("1, 100 G0", "1, 1000000 G0"),
}


def runaway(text: str):
    def refused_at_the_limit():
        errors = analyse(text, str(EXAMPLES / "runaway.mop")).errors
        assert any("expands past" in e.message or "frames in all" in e.message for e in errors), errors
    return refused_at_the_limit


CASES = [
    ("MOTION: bad lines", motion_errors, 10_000),
    ("report: junk characters", report_of_junk, 20_000),
    ("body: father chain (check)", lambda n: body_chain(n, False), 5_000),
    ("body: father cycle (check)", lambda n: body_chain(n, True), 5_000),
    ("pose: tree depths of a chain", depths, 200_000),
    ("MOP: chain of globals", globals_chain, 5_000),
    ("MOP: bad statements", mop_errors, 5_000),
    ("timeline: statements", timeline, 25_000),
    ("expansion: steps of a tree of calls", expansion, 100_000),
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--scale", type=float, default=1.0, help="multiply every n")
    args = ap.parse_args()
    print(f"{'case':32s} {'n':>9s} {'time':>9s} {'2n':>9s} {'time':>9s} {'ratio':>6s}")
    for name, make, n in CASES:
        n = max(1, round(n * args.scale))
        t1 = best(make(n), args.runs)
        t2 = best(make(2 * n), args.runs)
        print(f"{name:32s} {n:9,d} {t1:8.3f}s {2 * n:9,d} {t2:8.3f}s {t2 / t1:6.2f}")
    for n in (10_000, 60_000):
        size = report_of_junk(n)()
        print(f"report of {n:,} junk characters: {size:,} bytes of diagnostics")
    from mop.expand import MAX_INSTANCE_FRAMES, MAX_STEPS
    for name, text in RUNAWAY.items():
        t = best(runaway(text), 1)
        print(f"refused at a limit ({MAX_STEPS:,} steps, or {MAX_INSTANCE_FRAMES:,} frames of instances): "
              f"{name} ({len(text):,} bytes) in {t:.2f} s")


if __name__ == "__main__":
    main()
