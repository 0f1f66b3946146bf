"""Peak memory of `mopc run` against the length of the film.

A run streams its film: the VM makes each frame's instructions as it takes
them, and each writer holds a frame or two (runtime/gif.py), so memory should
not grow with the number of frames beyond the program itself (the compiled
schedule, or the bytecode's columns: tens of bytes a frame). Each case runs a
film of the paper's flaps at 8×8 for each number of frames, in a process of
its own, and reports its peak resident memory (the child's own getrusage).
The last columns are what a frame costs, in bytes: the growth of the peak
from the shortest film to the longest, divided by the frames added. A run
that kept every frame (as `mopc` once did: a million frames took 4.5 GB)
costs kilobytes a frame; a streamed one, tens of bytes.

    .venv/bin/python benchmarks/memory_bench.py [--frames 10000,100000,1000000] [--cases mop,gif]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FLAPS = Path(__file__).resolve().parent.parent / "examples" / "flaps.body"

# name → (program file, extra arguments of `mopc run`)
CASES = {
    "mop": ("film.mop", []),  # compiled, nothing drawn: the VM alone
    "motion": ("film.motion", []),
    "mob": ("film.mob", []),
    "state": ("film.mop", ["--dump-state", "/dev/null"]),
    "gif": ("film.mop", ["-o", "film.gif"]),
    "mp4": ("film.mop", ["-o", "film.mp4"]),
    "png": ("film.mop", ["-o", "frames/"]),
    "jobs": ("film.mop", ["-o", "film.gif", "--jobs", "2"]),
}


def write_films(folder: Path, frames: int) -> None:
    shutil.copy(FLAPS, folder / "flaps.body")
    (folder / "film.mop").write_text(f'LOAD "flaps.body"\nFRAMES {frames}\n1, {frames} ROTATE "FLAP2", 1, 90\n')
    # MOTION text of a million frames must stay under the 16 MiB a text may be:
    # a turn every tenth frame.
    with open(folder / "film.motion", "w") as f:
        f.write('LOAD "flaps.body"\n')
        for k in range(frames):
            if k % 10 == 0:
                f.write("ROTATE FLAP2 1 0.5\n")
            f.write("DISPLAY\n")
    mopc(folder, "compile", "film.mop", "-o", "film.mob")


def mopc(folder: Path, *args: str) -> tuple[float, float]:
    """Run mopc; its peak resident memory in MB, and its seconds."""
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    t = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "mop", *args], cwd=folder, env=env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(p.pid, 0)
    seconds = time.perf_counter() - t
    error = p.stderr.read().decode()
    p.stderr.close()
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode != 0:
        raise SystemExit(f"mopc {' '.join(args)} failed ({p.returncode}):\n{error}")
    return usage.ru_maxrss / 1024, seconds  # kilobytes on Linux


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", default="10000,100000,1000000")
    parser.add_argument("--cases", default=",".join(CASES))
    args = parser.parse_args()
    lengths = sorted(int(n) for n in args.frames.split(","))
    cases = args.cases.split(",")
    peaks: dict[str, list[float]] = {case: [] for case in cases}
    with tempfile.TemporaryDirectory() as tmp:
        for n in lengths:
            folder = Path(tmp) / str(n)
            folder.mkdir()
            write_films(folder, n)
            for case in cases:
                program, extra = CASES[case]
                mb, seconds = mopc(folder, "run", program, "--size", "8x8", *extra)
                peaks[case].append(mb)
                print(f"{case:7s} {n:>9,} frames: peak {mb:8.1f} MB in {seconds:7.1f} s", flush=True)
                shutil.rmtree(folder / "frames", ignore_errors=True)
                for out in ("film.gif", "film.mp4"):
                    (folder / out).unlink(missing_ok=True)
            shutil.rmtree(folder)
    print()
    print(f"{'case':7s} " + " ".join(f"{n:>11,}" for n in lengths) + "   bytes a frame   longest/shortest")
    for case, row in peaks.items():
        if not row:
            continue
        per_frame = (row[-1] - row[0]) * 2**20 / max(1, lengths[-1] - lengths[0])
        print(f"{case:7s} " + " ".join(f"{mb:8.1f} MB" for mb in row) +
              f"   {per_frame:13.1f}   {row[-1] / row[0]:16.2f}")


if __name__ == "__main__":
    main()
