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

Each time is the best of several runs in this one process.

    .venv/bin/python benchmarks/hostile_bench.py [--runs 3] [--scale 1]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from mop.compile import analyse
from mop.runtime.body import check_body, parse_body
from mop.runtime.errors import MopError, MopErrors
from mop.runtime.motion import parse_motion
from mop.runtime.pose import tree_depths
from mop.runtime.scene import Scene


def best(fn, runs: int) -> float:
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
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


CASES = [
    ("MOTION: bad lines", motion_errors, 10_000),
    ("report: junk characters", report_of_junk, 20_000),
    ("body: father chain (check)", lambda n: body_chain(n, False), 5_000),
    ("body: father cycle (check)", lambda n: body_chain(n, True), 5_000),
    ("pose: tree depths of a chain", depths, 200_000),
    ("MOP: chain of globals", globals_chain, 5_000),
    ("MOP: bad statements", mop_errors, 5_000),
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


if __name__ == "__main__":
    main()
