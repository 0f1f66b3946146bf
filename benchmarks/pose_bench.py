"""How fast the scene poses a hand-sized body: points and vertex normals for a
frame whose angles all changed since the last one, on one core.

A movie poses the scene once a frame, so this per-frame cost bounds every tool
that shows pictures. The body is `handlike.py`'s (16 objects, 271 points, 354
polygons, 16 axes). Each frame sets new angles for every axis and asks the scene
for its pose (world transforms, posed points, polygon and vertex normals); the
figure is the best of several runs, since this machine's speed swings between
runs. The second figure sends the same new angles through `Scene.rotate`, one
call per axis, as the VM does for a frame of ROTATE instructions.

    .venv/bin/python benchmarks/pose_bench.py [--frames 2000] [--runs 7]
"""

from __future__ import annotations

import os

# One core: keep BLAS from starting threads (before numpy is imported).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from handlike import handlike_body_text  # noqa: E402

from mop.runtime.scene import Scene  # noqa: E402

TARGET_FPS = 5000.0


def _angle_frames(scene: Scene, frames: int) -> np.ndarray:
    """Angles for every axis and frame, between OPEN and CLOSED, all different."""
    rng = np.random.default_rng(1972)
    top = np.array([max(a.positions.values(), default=90.0) for o in scene.objects for a in o.axes])
    return rng.uniform(0.0, 1.0, (frames, len(top))) * top


def bench_pose(scene: Scene, angles: np.ndarray) -> float:
    """Seconds for len(angles) frames: new angles written, then the pose."""
    start = time.perf_counter()
    for row in angles:
        scene.axis_angles[:] = row
        scene.pose()
    return time.perf_counter() - start


def bench_rotate(scene: Scene, angles: np.ndarray) -> float:
    """Seconds for len(angles) frames driven through Scene.rotate."""
    joints = [(o.name, a.number, a.slot) for o in scene.objects for a in o.axes]
    deltas = np.diff(angles, axis=0, prepend=scene.axis_angles[None, :]).tolist()
    start = time.perf_counter()
    for row in deltas:
        for name, number, slot in joints:
            scene.rotate(name, number, row[slot])
        scene.pose()
    return time.perf_counter() - start


def _blas() -> str:
    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        return "threadpoolctl not installed"
    return "; ".join(f"{i.get('internal_api')} {i.get('version')} {i.get('architecture')} "
                     f"threads={i.get('num_threads')}" for i in threadpool_info()) or "none"


def main() -> int:
    parser = argparse.ArgumentParser(description="pose a hand-sized body, frame after frame")
    parser.add_argument("--frames", type=int, default=2000)
    parser.add_argument("--runs", type=int, default=7)
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})

    scene = Scene()
    scene.load_body("handlike.body", handlike_body_text())
    pose = scene.pose()
    angles = _angle_frames(scene, args.frames)

    print(f"body: {len(scene.objects)} objects, {len(pose.points)} points, "
          f"{len(pose.poly_object)} polygons, {len(scene.axis_angles)} axes")
    print(f"python {platform.python_version()}, numpy {np.__version__}, BLAS: {_blas()}")
    print(f"OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '(unset)')} "
          f"OPENBLAS_L2_SIZE={os.environ.get('OPENBLAS_L2_SIZE', '(unset)')}")
    results = {}
    for label, fn in (("pose + normals", bench_pose), ("rotate x16 + pose + normals", bench_rotate)):
        fn(scene, angles[: min(200, len(angles))])  # warm up
        best = min(fn(scene, angles) for _ in range(args.runs))
        fps = args.frames / best
        results[label] = fps
        print(f"{label:30s} {fps:9.0f} frames/s  {1e6 * best / args.frames:7.1f} µs/frame "
              f"(best of {args.runs} × {args.frames} frames)")
    met = results["pose + normals"] >= TARGET_FPS
    print(f"target {TARGET_FPS:.0f} frames/s: {'met' if met else 'NOT met'}")
    return 0 if met else 1


if __name__ == "__main__":
    sys.exit(main())
