"""Anti-aliased edges and the subdivided skin against the plain picture, side
by side in one run: the paper's hand at 640×480, smooth shaded, new vertex
positions every frame, through `Renderer.draw` — at level 0 aliased (the
baseline), level 0 anti-aliased, level 2 aliased and level 2 anti-aliased.
The level-2 frames are whole frames as `mopc run --subdivide 2` makes them:
the sparse product of the posed points, the subdivided surface's normals,
then the draw. Prints frames a second, each against the baseline, the
issue's two targets for level 2 with anti-aliasing (at least 800 frames a
second, and at most 5× the baseline's time), and how many pixels a frame's
edges remake: the work that anti-aliasing adds grows with those pixels, not
with the picture. Exits 1 when a target is missed.

    .venv/bin/python benchmarks/aa_bench.py [--seconds 2] [--level 2] [--cpu]

--cpu times by the CPU time of the thread, which the other work of a
shared machine disturbs far less than the wall clock (benchmarks/render_ab.py).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from render_bench import POSES, camera_for, colors_of, make_scene, poses_of, timed_together  # noqa: E402

from mop.runtime.raster import Mesh, Renderer  # noqa: E402

TARGET_FPS = 800     # level 2 with anti-aliasing, frames a second
TARGET_RATIO = 5.0   # ... and at most this many times the time of level 0 aliased


def remade_pixels(ids: np.ndarray, mesh: Mesh, colors: np.ndarray) -> int:
    """The pixels that anti-aliasing remakes (csrc/raster_coverage.c): those
    with two neighbouring centres among their 3×3 that show things that do not
    join — the background, polygons of other colours, or polygons that share no
    corner point (SMOOTH)."""
    corners = [set(mesh.poly_vertices[mesh.poly_start[p]:mesh.poly_start[p + 1]].tolist())
               for p in range(mesh.n_polys)]

    def apart(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        out = np.zeros(a.shape, dtype=bool)
        for k in np.flatnonzero(a != b):
            x, y = int(a.flat[k]), int(b.flat[k])
            out.flat[k] = x < 0 or y < 0 or not (colors[x] == colors[y]).all() or not corners[x] & corners[y]
        return out

    h, w = ids.shape
    across = np.zeros((h, w), dtype=bool)
    across[:, :-1] = apart(ids[:, :-1], ids[:, 1:])
    down = np.zeros((h, w), dtype=bool)
    down[:-1, :] = apart(ids[:-1, :], ids[1:, :])
    rows = across.copy()
    rows[1:] |= across[:-1]
    rows[:-1] |= across[1:]
    cols = down.copy()
    cols[1:] |= down[:-1]
    need = rows | cols
    need[:, 1:] |= rows[:, :-1] | cols[:, :-1]
    need[:, :-1] |= cols[:, 1:]
    return int(need.sum())


def main() -> int:
    parser = argparse.ArgumentParser(description="the hand with and without anti-aliasing and subdivision")
    parser.add_argument("--seconds", type=float, default=2.0, help="how long each measurement runs")
    parser.add_argument("--level", type=int, default=2, help="the subdivision level of the targets")
    parser.add_argument("--cpu", action="store_true", help="time by the thread's CPU time, not the wall clock")
    args = parser.parse_args()
    scene = make_scene("hand")
    poses = poses_of(scene, POSES)
    camera = camera_for(scene)
    colors = colors_of(scene, poses[0])
    mesh = scene.mesh()
    sub = scene.subdivided(args.level)
    sub_colors = colors[sub.rules.origin]
    renderer = Renderer()

    def plain(antialias: bool):
        def frame(i):
            p = poses[i % len(poses)]
            renderer.draw(mesh, p.points, p.normals, colors, camera, antialias=antialias)
        return frame

    def subdivided(antialias: bool):
        def frame(i):
            points, normals = sub.rules.frame(poses[i % len(poses)].points)
            renderer.draw(sub.mesh, points, normals, sub_colors, camera, antialias=antialias)
        return frame

    level = f"level {args.level}"
    steps = {"level 0": plain(False), "level 0, AA": plain(True), level: subdivided(False),
             f"{level}, AA": subdivided(True)}
    clock = time.thread_time if args.cpu else time.perf_counter
    fps = timed_together(steps, args.seconds * len(steps), clock=clock)

    # Where a level-2 frame's time goes: the sparse product and the normals, timed alone.
    points = [sub.rules.points(p.points) for p in poses]
    stages = timed_together({"product": lambda i: sub.rules.points(poses[i % len(poses)].points),
                             "normals": lambda i: sub.rules.normals(points[i % len(points)]),
                             "both": lambda i: sub.rules.frame(poses[i % len(poses)].points)},
                            args.seconds, clock=clock)

    plain_counts = [remade_pixels(renderer.draw(mesh, p.points, p.normals, colors, camera, ids=True)[1], mesh, colors)
                    for p in poses[:4]]
    sub_counts = [remade_pixels(renderer.draw(sub.mesh, q, sub.rules.normals(q), sub_colors, camera, ids=True)[1],
                                sub.mesh, sub_colors) for q in points[:4]]
    base = fps["level 0"]
    print(f"hand, {camera.width}×{camera.height}, SMOOTH, Renderer.draw "
          f"({mesh.n_polys} polygons; {level}: {sub.mesh.n_polys} faces):")
    for name, value in fps.items():
        print(f"  {name:14s} {value:8.0f} frames/s  {1e6 / value:7.0f} µs  {base / value:5.2f}× level 0's time")
    for name, value in stages.items():
        print(f"  {level} {name:8s} {1e6 / value:7.0f} µs a frame")
    pixels = camera.width * camera.height
    print(f"  pixels remade a frame: level 0 {np.mean(plain_counts):.0f}, {level} {np.mean(sub_counts):.0f} "
          f"of {pixels}")
    target = fps[f"{level}, AA"]
    ratio = base / target
    met = target >= TARGET_FPS and ratio <= TARGET_RATIO
    print(f"  target: {level} with AA ≥ {TARGET_FPS} frames/s: {target:.0f}; "
          f"within {TARGET_RATIO:g}× level 0 aliased: {ratio:.2f}× — {'met' if met else 'NOT met'}")
    return 0 if met else 1


if __name__ == "__main__":
    raise SystemExit(main())
