"""Anti-aliased edges against the aliased picture, side by side in one run:
the paper's hand at 640×480, smooth shaded, new vertex positions every frame,
through `Renderer.draw` with `antialias` off and on (and, when the renderer
can subdivide, at subdivision level 2 with it on). Prints frames a second,
the ratio of the times, and how many pixels a frame's edges remake — the
work that anti-aliasing adds grows with those pixels, not with the picture.

    .venv/bin/python benchmarks/aa_bench.py [--seconds 2]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from render_bench import POSES, camera_for, colors_of, make_scene, poses_of, timed_together  # noqa: E402

from mop.runtime.raster import Renderer  # noqa: E402


def remade_pixels(ids: np.ndarray) -> int:
    """The pixels whose 3×3 centres do not all show one polygon (raster_coverage.c)."""
    h, w = ids.shape
    padded = np.pad(ids, 1, mode="edge")
    uniform = np.ones((h, w), dtype=bool)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            uniform &= padded[1 + dy:1 + dy + h, 1 + dx:1 + dx + w] == ids
    return int((~uniform).sum())


def main() -> int:
    parser = argparse.ArgumentParser(description="the hand with and without anti-aliasing")
    parser.add_argument("--seconds", type=float, default=2.0, help="how long each measurement runs")
    args = parser.parse_args()
    scene = make_scene("hand")
    poses = poses_of(scene, POSES)
    camera = camera_for(scene)
    colors = colors_of(scene, poses[0])
    mesh = scene.mesh()
    renderer = Renderer()

    def step(antialias: bool):
        def frame(i):
            p = poses[i % len(poses)]
            renderer.draw(mesh, p.points, p.normals, colors, camera, antialias=antialias)
        return frame

    steps = {"aliased": step(False), "anti-aliased": step(True)}
    fps = timed_together(steps, args.seconds * len(steps))
    counts = [remade_pixels(renderer.draw(mesh, p.points, p.normals, colors, camera, ids=True)[1])
              for p in poses[:8]]
    print(f"hand, {camera.width}×{camera.height}, SMOOTH, Renderer.draw:")
    for name, value in fps.items():
        print(f"  {name:14s} {value:8.0f} frames/s  {1e6 / value:7.0f} µs")
    print(f"  anti-aliased / aliased time: {fps['aliased'] / fps['anti-aliased']:.2f}×")
    print(f"  pixels remade a frame: {np.mean(counts):.0f} of {camera.width * camera.height} "
          f"({100 * np.mean(counts) / (camera.width * camera.height):.1f}%)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
