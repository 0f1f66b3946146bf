"""How exactly the per-frame changes of a film add up to what its statements
say: the measurement behind the bound docs/mop.md states.

A statement's change of total A over n frames is written as the differences
of one cumulative array, c_i = A·C(i/n) (mop/rates.py); the VM adds them to
the axis one frame at a time. This measures, on the minute film
(examples/hand-minute.mop), on the compile benchmark's 100,000-frame program
of 1,000 statements, and on single statements of 24, 1,440 and 100,000 frames at
every built-in rate, a TABLE, a formula and two rates that dip below zero:

1. per statement instance: the VM-order float sum of its n changes against
   A, in units in the last place of A (ulp), and how many are bit-exact;
2. per axis of the film: the angle the VM ends with (set-up, then each
   frame's merged change, added in order) against the exactly rounded sum of
   the set-up and every instance's total (math.fsum), in degrees, in ulp of
   the angle, and per frame.

    .venv/bin/python benchmarks/total_drift.py
"""

from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compile_bench import program  # noqa: E402
from handlike import handlike_body_text  # noqa: E402

from mop.compile import analyse  # noqa: E402
from mop.rates import BUILTIN  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def in_order(values: np.ndarray, start: float = 0.0) -> float:
    """The sum as the VM makes it: one addition after another."""
    total = start
    for v in values.tolist():
        total += v
    return total


def ulps(error: float, of: float) -> float:
    return abs(error) / math.ulp(of) if of else abs(error) / math.ulp(1.0)


def per_instance(result) -> tuple[int, int, float]:
    """(instances, bit-exact ones, worst error in ulp of A)."""
    count = exact = 0
    worst = 0.0
    for inst in result.schedule.instances:
        t = inst.total
        if inst.start is None or t is None or t.kind != "ROTATE" or inst.end > result.schedule.frames:
            continue
        changes = inst.rate.changes(t.value, inst.frames)
        got = in_order(changes)
        count += 1
        exact += got == t.value
        worst = max(worst, ulps(got - t.value, t.value))
    return count, exact, worst


def per_axis(result) -> tuple[float, float, float]:
    """(worst error in degrees, in ulp of the largest angle the axis reaches,
    that per frame) over the film's axes; an axis with a statement the film's
    end cuts short is left out, having no whole total to be held to."""
    s = result.schedule
    totals: dict[int, list[float]] = {}
    cut = set()
    for inst in s.instances:
        t = inst.total
        if t is not None and t.kind == "ROTATE":
            totals.setdefault(t.index, []).append(t.value)
            if inst.start is not None and inst.end > s.frames:
                cut.add(t.index)
    setup = {s.slot_names.index(ins.args[:2]): ins.args[2] for ins in s.setup if ins.op.mnemonic == "ROTATE"}
    worst = (0.0, 0.0, 0.0)
    for slot, values in totals.items():
        if slot in cut:
            continue
        want = math.fsum(values)
        angles = np.cumsum(np.concatenate([[setup.get(slot, 0.0)], s.rot[slot, 1:]]))
        error = in_order(s.rot[slot, 1:], setup.get(slot, 0.0)) - want
        scale = float(np.abs(angles).max())
        worst = max(worst, (abs(error), ulps(error, scale), ulps(error, scale) / max(s.frames, 1)))
    return worst


def measure(name: str, text: str, folder: Path) -> None:
    result = analyse(text, str(folder / "prog.mop"), base=folder)
    assert not result.errors, result.errors[:3]
    count, exact, worst = per_instance(result)
    degrees, in_ulp, per_frame = per_axis(result)
    print(f"{name}: {result.schedule.frames:,} frames, {count:,} instances, {exact:,} bit-exact, "
          f"worst {worst:.1f} ulp of A; film's axes: worst {degrees:.3g}° = {in_ulp:.1f} ulp of the largest angle "
          f"({per_frame:.2g} ulp a frame)")


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "hand.body").write_text(handlike_body_text(), encoding="utf-8")
        minute = (ROOT / "examples" / "hand-minute.mop").read_text(encoding="utf-8")
        (folder / "real").mkdir()
        (folder / "real" / "hand.body").write_bytes((ROOT / "examples" / "hand.body").read_bytes())
        measure("the minute film", minute, folder / "real")
        measure("100,000 frames, 1,000 statements", program(100_000), folder)
        defined = {"WINDUP": "WINDUP: TABLE -0.3, 0, 1, 1, 0", "R": "R: RATE T^2 * (1 - T)",
                   "DIP": "DIP: RATE (T - 0.2) * (1 - T)"}
        for rate in [*BUILTIN, *defined]:
            for total in (30.0, 1e-3, 12345.678, -90.0):
                for frames in (24, 1440, 100_000):
                    text = f'LOAD "hand.body"\n{defined.get(rate, "")}\n1, {frames}, {rate} ROTATE "PALM", 1, {total}\n'
                    measure(f"one {rate} statement of {total:g} over {frames:,} frames", text, folder)
    return 0


if __name__ == "__main__":
    sys.exit(main())
