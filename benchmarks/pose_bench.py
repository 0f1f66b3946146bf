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

from mop.runtime.pose import axis_rotation  # noqa: E402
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


def _straightforward_pose(scene: Scene, pose) -> tuple[np.ndarray, np.ndarray]:
    """The baseline: the pose mathematics written the plain way — one object at
    a time in tree order, one 4×4 matrix product per axis, then numpy for the
    normals, summed onto vertices with np.add.at. What posing costs without the
    precomputed, level-by-level model."""
    world = {}
    points = np.empty_like(pose.points)
    rest = scene._rest
    for obj in scene.objects:  # fathers load before their children in these bodies
        m = np.eye(4)
        m[:3, 3] = scene.translations[obj.index]
        for axis in obj.axes:
            m = m @ axis_rotation(axis.origin, axis.direction, scene.axis_angles[axis.slot])
        w = world[obj.father.index] @ m if obj.father is not None else m
        world[obj.index] = w
        own = rest[obj.first:obj.first + obj.count]
        points[obj.first:obj.first + obj.count] = own @ w[:3, :3].T + w[:3, 3]
    # Newell's normal of each polygon: the sum of v_i × v_(i+1) around its ring.
    flat = pose.poly_vertices
    nxt = np.arange(1, len(flat) + 1)
    nxt[pose.poly_start[1:] - 1] = pose.poly_start[:-1]
    poly_normals = np.add.reduceat(np.cross(points[flat], points[flat[nxt]]), pose.poly_start[:-1])
    lengths = np.linalg.norm(poly_normals, axis=1, keepdims=True)
    poly_normals = np.divide(poly_normals, lengths, out=np.zeros_like(poly_normals), where=lengths > 0)
    vertex_normals = np.zeros_like(points)
    np.add.at(vertex_normals, flat, np.repeat(poly_normals, np.diff(pose.poly_start), axis=0))
    lengths = np.linalg.norm(vertex_normals, axis=1, keepdims=True)
    return points, np.divide(vertex_normals, lengths, out=np.zeros_like(vertex_normals), where=lengths > 0)


def bench_baseline(scene: Scene, angles: np.ndarray) -> float:
    pose = scene.pose()
    start = time.perf_counter()
    for row in angles:
        scene.axis_angles[:] = row
        _straightforward_pose(scene, pose)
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
    # The baseline agrees with the scene's pose before it is timed against it.
    scene.axis_angles[:] = angles[0]
    points, normals = _straightforward_pose(scene, scene.pose())
    assert np.allclose(points, scene.pose().points) and np.allclose(normals, scene.pose().normals, atol=1e-9)
    for label, fn in (("pose + normals", bench_pose), ("rotate x16 + pose + normals", bench_rotate),
                      ("baseline (object loop)", bench_baseline)):
        fn(scene, angles[: min(200, len(angles))])  # warm up
        best = min(fn(scene, angles) for _ in range(args.runs))
        fps = args.frames / best
        results[label] = fps
        print(f"{label:30s} {fps:9.0f} frames/s  {1e6 * best / args.frames:7.1f} µs/frame "
              f"(best of {args.runs} × {args.frames} frames)")
    print(f"pose + normals is {results['pose + normals'] / results['baseline (object loop)']:.1f}x "
          "the object-loop baseline, measured side by side in this run")
    met = results["pose + normals"] >= TARGET_FPS
    print(f"target {TARGET_FPS:.0f} frames/s: {'met' if met else 'NOT met'}")
    return 0 if met else 1


if __name__ == "__main__":
    sys.exit(main())
