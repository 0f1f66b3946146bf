"""How `mopc run` scales with worker processes and a Dask cluster, in one run.

1. The minute film (examples/hand-minute.mop, 1,440 frames) end to end, to an
   MP4 and to a folder of PNG frames, with `--jobs 1` and `--jobs 2` taken in
   turn, round by round (so that the load of the machine falls on both
   alike): the wall time of each, their ratio, and the encoder's share (the
   `encoding` row of `--timings`, against the wall time). Then the same film
   as `make demo` renders it (640×480, `--subdivide 2 --aa`) to an MP4, the
   film users make: its frames cost several times as much to draw, so it is
   bound by the drawing, not by the encoder.
2. A large film: one body of 20,000 polygons (render_bench.py's torus) at
   1920×1080, turning over its frames (2,000 by default), into a folder of
   PNG frames: frames a second with 1 and 2 worker processes and on a
   LocalCluster of 2 workers on 127.0.0.1 (needs `mop-lang[cluster]`).

    .venv/bin/python benchmarks/parallel_bench.py [--rounds 2] [--large-frames 2000] [--skip-large|--skip-minute]
        [--skip-demo] [--skip-mp4] [--baseline PYTHON]

`--baseline PYTHON` runs every render of the minute film with that
interpreter too (another checkout's, with mop installed in it), in turn
with this one's, round by round: the code before a change beside the code
after it, at the same load.

Every render is a real `mopc run` in a process of its own, and every output
is checked against `--jobs 1`'s, so a fast wrong answer cannot pass. Beside
each wall time it reports the CPU seconds of the run's processes (which the
machine's other work changes far less) and the load average over it: on a
machine that others share, the wall times say little without them.
"""

from __future__ import annotations

import argparse
import filecmp
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
EXAMPLES = HERE.parent / "examples"
sys.path.insert(0, str(HERE))


def cpu_of_children() -> float:
    used = resource.getrusage(resource.RUSAGE_CHILDREN)
    return used.ru_utime + used.ru_stime


def mopc(*args: str, cwd: Path, python: str = sys.executable) -> tuple[float, dict[str, float]]:
    """Wall seconds of one `mopc run`, and its --timings rows, with the CPU
    seconds of all its processes as the row "cpu"."""
    start, cpu = time.perf_counter(), cpu_of_children()
    r = subprocess.run([python, "-m", "mop", "run", *args, "--timings"], cwd=cwd,
                       capture_output=True, text=True)
    wall = time.perf_counter() - start
    if r.returncode != 0:
        raise SystemExit(f"mopc run {' '.join(args)} failed:\n{r.stderr}")
    rows = {}
    for line in r.stderr.splitlines():
        parts = line.rsplit(None, 2)
        if len(parts) == 3 and parts[2] == "s":
            rows[parts[0]] = float(parts[1])
    rows["cpu"] = cpu_of_children() - cpu  # its workers are its children, and were waited for
    return wall, rows


def load() -> str:
    return f"{os.getloadavg()[0]:.1f}"


def same_folders(a: Path, b: Path) -> bool:
    names = sorted(p.name for p in a.iterdir())
    _, mismatch, errors = filecmp.cmpfiles(a, b, names, shallow=False)
    return names == sorted(p.name for p in b.iterdir()) and not mismatch and not errors


# The minute film's renders: the plain one, and the one `make demo` makes.
PLAIN: tuple[str, ...] = ()
DEMO = ("--size", "640x480", "--subdivide", "2", "--aa")


def encoder_alone(work: Path, film: Path) -> str:
    """The floor of an MP4 at any number of workers: the film's frames,
    already drawn and converted, through mopc's own encoder (runtime/sinks.py
    Mp4) in this process, wall and CPU seconds."""
    import av

    from mop.runtime.sinks import Mp4

    with av.open(str(film)) as container:
        planes = [f.to_ndarray(format="yuv420p") for f in container.decode(video=0)]
    start, cpu = time.perf_counter(), time.process_time()
    with Mp4(work / "alone.mp4", 24) as movie:
        for number, frame in enumerate(planes, start=1):
            movie.add_planes(number, frame)
    return (f"the encoder alone (libx264 on the {len(planes):,} frames, drawn and converted): "
            f"{time.perf_counter() - start:.2f} s, {time.process_time() - cpu:.2f} CPU seconds")


def minute_film(work: Path, rounds: int, options: tuple[str, ...] = PLAIN, kinds=("MP4", "PNG folder"),
                baseline: str | None = None) -> None:
    for name in ("hand.body", "hand-minute.mop"):
        shutil.copy(EXAMPLES / name, work)
    film = "minute film" + (f" ({' '.join(options)}, as make demo)" if options else "")
    outputs = {"MP4": "film{}{}.mp4", "PNG folder": "frames{}{}/"}
    codes = {"": sys.executable, **({"baseline ": baseline} if baseline else {})}
    for kind, out in ((kind, outputs[kind]) for kind in kinds):
        walls: dict[tuple[str, int], list[float]] = {(c, j): [] for c in codes for j in (1, 2)}
        encoding: dict[tuple[str, int], list[float]] = {(c, j): [] for c in codes for j in (1, 2)}
        cpu: dict[tuple[str, int], list[float]] = {(c, j): [] for c in codes for j in (1, 2)}
        loads = [load()]
        for _ in range(rounds):
            for code, python in codes.items():
                for jobs in (1, 2):
                    target = out.format(code.strip(), jobs)  # mopc replaces the last round's output whole
                    wall, rows = mopc("hand-minute.mop", "-o", target, "--jobs", str(jobs), *options, cwd=work,
                                      python=python)
                    walls[code, jobs].append(wall)
                    encoding[code, jobs].append(rows.get("encoding", 0.0))
                    cpu[code, jobs].append(rows["cpu"])
            loads.append(load())
        for code in codes:
            name = code.strip()
            if kind == "MP4":
                same = (work / f"film{name}1.mp4").read_bytes() == (work / f"film{name}2.mp4").read_bytes()
                if not code:
                    same = same and (not baseline or (work / "film1.mp4").read_bytes()
                                     == (work / "filmbaseline1.mp4").read_bytes())
                    print(encoder_alone(work, work / "film1.mp4"))
            else:
                same = same_folders(work / f"frames{name}1", work / f"frames{name}2")
                if not code and baseline:
                    same = same and same_folders(work / "frames1", work / "framesbaseline1")
            one, two = min(walls[code, 1]), min(walls[code, 2])
            rounds_said = "; ".join(f"{a:.2f} / {b:.2f} ({a / b:.2f}×)"
                                    for a, b in zip(walls[code, 1], walls[code, 2]))
            print(f"{code}{film}, {kind}: --jobs 1 {one:6.2f} s, --jobs 2 {two:6.2f} s, ratio {two / one:.2f} "
                  f"({one / two:.2f}×, best of {rounds}; rounds {rounds_said}); CPU seconds --jobs 1 "
                  f"{min(cpu[code, 1]):.2f}, --jobs 2 {min(cpu[code, 2]):.2f}; encoder's share of the wall time: "
                  f"--jobs 1 {min(encoding[code, 1]) / one:.0%}, --jobs 2 {min(encoding[code, 2]) / two:.0%} "
                  f"(workers' conversions and compressions added up); load average {' → '.join(loads)}; "
                  f"same bytes: {same}")


def large_film(work: Path, frames: int) -> None:
    from render_bench import torus_body_text

    (work / "torus.body").write_text(torus_body_text(100, 100))
    (work / "large.mop").write_text(f'LOAD "torus.body"\nFRAMES {frames}\nRESOLUTION 1920, 1080\n'
                                    f'1, {frames} ROTATE "TORUS", 1, 360\n')
    results = {}
    for label, extra in (("1 process", ["--jobs", "1"]), ("2 processes", ["--jobs", "2"])):
        before = load()
        wall, rows = mopc("large.mop", "-o", f"{label[0]}/", *extra, cwd=work)
        results[label] = (wall, rows["cpu"], f"{before} → {load()}")
    try:
        from distributed import LocalCluster
    except ImportError:
        print("large film: no LocalCluster (pip install 'mop-lang[cluster]')")
    else:
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address=":0") as cluster:
            before = load()
            wall, _ = mopc("large.mop", "-o", "cluster/", "--scheduler", cluster.scheduler_address, cwd=work)
            # The cluster's workers are not mopc's children: their CPU is not counted.
            results["LocalCluster, 2 workers"] = (wall, None, f"{before} → {load()}")
        if not same_folders(work / "1", work / "cluster"):
            raise SystemExit("the cluster's frames differ from --jobs 1's")
    if not same_folders(work / "1", work / "2"):
        raise SystemExit("--jobs 2's frames differ from --jobs 1's")
    for label, (wall, cpu, loads) in results.items():
        used = f", {cpu:.1f} CPU seconds" if cpu is not None else ""
        print(f"large film (20,000 polygons, 1920×1080, {frames:,} frames), {label}: "
              f"{frames / wall:6.2f} frames a second ({wall:.1f} s{used}; load average {loads})")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rounds", type=int, default=2)
    p.add_argument("--large-frames", type=int, default=2000)
    p.add_argument("--skip-large", action="store_true")
    p.add_argument("--skip-minute", action="store_true")
    p.add_argument("--skip-demo", action="store_true", help="leave out the minute film as make demo renders it")
    p.add_argument("--skip-mp4", action="store_true", help="leave out the plain minute film's MP4")
    p.add_argument("--baseline", metavar="PYTHON",
                   help="an interpreter with another checkout's mop: its renders of the minute film in turn with these")
    args = p.parse_args()
    with tempfile.TemporaryDirectory(prefix="mop-parallel-bench-") as tmp:
        if not args.skip_minute:
            minute_film(Path(tmp), args.rounds, kinds=("PNG folder",) if args.skip_mp4 else ("MP4", "PNG folder"),
                        baseline=args.baseline)
        if not args.skip_demo:
            minute_film(Path(tmp), args.rounds, DEMO, kinds=("MP4",), baseline=args.baseline)
        if not args.skip_large:
            large_film(Path(tmp), args.large_frames)
    return 0


if __name__ == "__main__":
    sys.exit(main())
