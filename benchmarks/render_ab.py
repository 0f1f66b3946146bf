"""The renderer's C scan-line pass against another revision of it, side by
side in one run: the figure to read when a change to csrc/ must keep the
speed.

This machine's speed swings by a quarter from one second to the next, so two
runs of render_bench.py, one per build, cannot show a change of a few per
cent. Here both builds are loaded into one process and take turns window by
window (render_bench.py's `timed_together`, best of five windows after a
warm-up) on the same frames, for several rounds, the two taking the first
turn in alternate rounds; each round gives a ratio, and the median of the
ratios is the verdict. Both are built the same way,
each by its own revision's csrc/build_c.py, into a temporary folder (the
project's installed module is not touched): REV from `git archive`, the
other from the working tree's csrc/. Before timing, the two are checked to
paint the same bytes on the benchmark's frames.

    .venv/bin/python benchmarks/render_ab.py REV [--rounds 5] [--seconds 2] [--scenes hand torus]

With --wrapper, each build is driven through its own revision's
runtime/raster.py instead (what a film pays for a frame: the Python checks,
the structs and the C call), the same frames drawn by both. --aa draws with
anti-aliased edges and --level N the scene subdivided N times (its points
and normals made before the timing, so only the draw is timed); both go
through the wrapper, which owns the id buffer that anti-aliasing reads:

    .venv/bin/python benchmarks/render_ab.py main --scenes hand --level 2 --aa
"""

from __future__ import annotations

import argparse
import importlib.util
import io
import os
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

import render_bench as rb

ROOT = Path(__file__).resolve().parents[1]


def build(csrc: Path, out: Path, name: str):
    """(ffi, lib) of the renderer built from the folder `csrc` by its own
    build_c.py, loaded under the name `name` (so two builds live side by side)."""
    cwd = os.getcwd()
    out.mkdir(parents=True)
    # Outside the project, build_c.py names its sources by absolute paths,
    # which cffi needs: it builds from within `out`.
    os.chdir(out)
    try:
        spec = importlib.util.spec_from_file_location(f"build_c_{name}", csrc / "build_c.py")
        script = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(script)
        so = script.raster.compile(tmpdir=str(out), verbose=False)
    finally:
        os.chdir(cwd)
    spec = importlib.util.spec_from_file_location(f"{name}._raster", so)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.ffi, module.lib


def wrapper(source: str, name: str, c_module):
    """The module runtime/raster.py of `source` bound to the C build `c_module`
    ((ffi, lib)), loaded as mop.runtime.<name> so that its own imports are
    the working tree's modules."""
    from mop.runtime import cmodules

    spec = importlib.util.spec_from_loader(f"mop.runtime.{name}", loader=None)
    module = importlib.util.module_from_spec(spec)
    module.__package__ = "mop.runtime"
    sys.modules[spec.name] = module
    real = cmodules.load
    cmodules.load = lambda *args: c_module   # the wrapper's `load(...)` at import
    try:
        exec(compile(source, f"{name}/runtime/raster.py", "exec"), module.__dict__)
    finally:
        cmodules.load = real
    return module


def wrapper_step(module, scene, poses, colors, camera, **options):
    """step(i): one frame of pose i through the wrapper `module`, as a film
    draws it: a prepared Mesh where the wrapper has one, else the table of
    the scene given every frame. `options` go to the draw (antialias)."""
    renderer, first = module.Renderer(), poses[0]
    if hasattr(module, "Mesh"):
        mesh = module.Mesh(first.poly_vertices, first.poly_start, len(first.points))

        def step(i):
            p = poses[i % len(poses)]
            return renderer.draw(mesh, p.points, p.normals, colors, camera, **options)[0]
    else:
        def step(i):
            p = poses[i % len(poses)]
            return renderer.render(p.points, p.normals, p.poly_vertices, p.poly_start, colors, camera,
                                   **options)[0]
    return step


def subdivided_poses(scene, poses, colors, level: int):
    """The poses' subdivided surfaces at `level` (points, normals and the
    subdivided table, as a pose has them) and the faces' colours."""
    sub = scene.subdivided(level)
    out = []
    for p in poses:
        # frame() writes into arrays it keeps and overwrites at its next call:
        # copies, or every pose would be the last.
        points, normals = (a.copy() for a in sub.rules.frame(p.points))
        out.append(SimpleNamespace(points=points, normals=normals, poly_vertices=sub.mesh.poly_vertices,
                                   poly_start=sub.mesh.poly_start))
    return out, colors[sub.rules.origin]


def revision_csrc(rev: str, into: Path) -> Path:
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "csrc"], capture_output=True, check=True)
    with tarfile.open(fileobj=io.BytesIO(archive.stdout)) as tar:
        tar.extractall(into, filter="data")
    return into / "csrc"


def main() -> int:
    parser = argparse.ArgumentParser(description="the C scan-line pass of the working tree against a revision")
    parser.add_argument("rev", help="the git revision to compare with, e.g. HEAD or a commit")
    parser.add_argument("--rounds", type=int, default=5, help="rounds of timing, each giving a ratio")
    parser.add_argument("--seconds", type=float, default=2.0, help="length of one round, for each build")
    parser.add_argument("--scenes", nargs="+", choices=rb.SCENES, default=list(rb.SCENES), help="which scenes")
    parser.add_argument("--wrapper", action="store_true",
                        help="drive each build through its own revision's runtime/raster.py")
    parser.add_argument("--wall", action="store_true",
                        help="time by the wall clock, not by the CPU time of the benchmark's thread")
    parser.add_argument("--aa", action="store_true", help="anti-aliased edges (through the wrapper)")
    parser.add_argument("--level", type=int, default=0,
                        help="draw the scene subdivided this many times (through the wrapper)")
    args = parser.parse_args()
    args.wrapper = args.wrapper or args.aa or args.level > 0
    options = {"antialias": True} if args.aa else {}
    clock = time.perf_counter if args.wall else time.thread_time
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        before = build(revision_csrc(args.rev, tmp / "rev"), tmp / "rev-build", "before")
        shutil.copytree(ROOT / "csrc", tmp / "work" / "csrc")
        after = build(tmp / "work" / "csrc", tmp / "work-build", "after")
        make_step = rb.bare_c_call
        if args.wrapper:
            old = subprocess.run(["git", "-C", str(ROOT), "show", f"{args.rev}:runtime/raster.py"],
                                 capture_output=True, check=True, text=True).stdout
            modules = {"before": wrapper(old, "_raster_before", before),
                       "after": wrapper((ROOT / "runtime" / "raster.py").read_text(), "_raster_after", after)}
            before, after = ("before",), ("after",)

            def make_step(scene, poses, colors, camera, which):
                return wrapper_step(modules[which], scene, poses, colors, camera, **options)
        what = "a frame through runtime/raster.py" if args.wrapper else "the C scan-line pass alone"
        what += f"{', anti-aliased' if args.aa else ''}{f', subdivided {args.level} times' if args.level else ''}"
        print(f"{rb.WIDTH}x{rb.HEIGHT}, smooth shaded, {what} (frames/s), "
              f"{args.rev} against the working tree, {args.rounds} rounds")
        verdicts = []
        for name in args.scenes:
            scene = rb.make_scene(name)
            poses = rb.poses_of(scene, rb.POSES)
            camera = rb.camera_for(scene)
            colors = rb.colors_of(scene, poses[0])
            if args.level:
                poses, colors = subdivided_poses(scene, poses, colors, args.level)
            builds = {"before": before, "after": after}
            steps = {k: make_step(scene, poses, colors, camera, *build) for k, build in builds.items()}
            same = all(np.array_equal(steps["before"](i), steps["after"](i)) for i in range(len(poses)))
            ratios = []
            print(f"\n{name}:{'' if same else '  THE PICTURES DIFFER'}")
            for round_ in range(args.rounds):
                # Which build goes first alternates from round to round, both
                # in each window and in making its buffers afresh (where they
                # fall in memory moves a figure by a few per cent).
                order = ("before", "after") if round_ % 2 == 0 else ("after", "before")
                steps = {k: make_step(scene, poses, colors, camera, *builds[k]) for k in order}
                fps = rb.timed_together(steps, args.seconds, clock=clock)
                ratios.append(fps["after"] / fps["before"])
                print(f"  round {round_ + 1}: before {fps['before']:8.1f}  after {fps['after']:8.1f}  "
                      f"after/before {ratios[-1]:.3f}")
            median = statistics.median(ratios)
            print(f"  median after/before {median:.3f} (range {min(ratios):.3f}-{max(ratios):.3f})")
            verdicts.append((name, median, same))
    print("\nafter/before, median of the rounds:")
    for name, median, same in verdicts:
        print(f"  {name:10s} {median:.3f}{'' if same else '  (pictures differ)'}")
    return 0 if all(same for _, _, same in verdicts) else 1


if __name__ == "__main__":
    sys.exit(main())
