"""How fast the scene poses a frame whose angles all changed since the last one:
world transforms, points, polygon and vertex normals, on one core — the C pose
(csrc/pose.c, one call a frame) against the numpy pose it replaced, measured
side by side in the same run.

A movie poses the scene once a frame, so this per-frame cost bounds every tool
that shows pictures. Two scenes: the body of `tests/reference/handlike.py` (16 objects, 271
points, 354 polygons, 16 axes) and the renderer benchmark's torus (one object,
10,003 points, 20,000 triangles, one axis). Each frame sets new angles for every
axis and poses. Figures are the best of several runs, since this machine's speed
swings between runs; the C and numpy runs alternate, so both see the same swings.

For each scene: `pose (C)` (`PoseModel.pose`, the C call and its wrapper),
`numpy pose (before C)` (the same frames through `tests/reference/numpy_pose.py`, the model
before C) and `Scene.pose` (new angles written into the scene, then
`Scene.pose()`). For the hand also `rotate x16 + Scene.pose`, the same angles
sent through `Scene.rotate`, one call per axis as the VM does for a frame of
ROTATE instructions, and the object-loop baseline: the pose written the plain
way.

    .venv/bin/python benchmarks/pose_bench.py [--frames 2000] [--torus-frames 200] [--runs 7]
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
# The reference bodies and the numpy pose live with the tests, which check against them.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "reference"))
from handlike import handlike_body_text  # noqa: E402
from numpy_pose import NumpyPoseModel  # noqa: E402
from render_bench import torus_body_text  # noqa: E402

from mop.runtime.pose import axis_rotation  # noqa: E402
from mop.runtime.scene import Scene  # noqa: E402

# Seconds a frame, at most, for PoseModel.pose.
TARGETS = {"hand": 20e-6, "torus": 400e-6}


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


def bench_model(model, translations: np.ndarray, angles: np.ndarray) -> float:
    """Seconds for len(angles) frames of `model.pose`, the C model's or numpy's."""
    start = time.perf_counter()
    for row in angles:
        model.pose(translations, row)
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
    normals, summed onto vertices with np.add.at. What posing costs without a
    precomputed model."""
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


def _best(fn, runs: int) -> float:
    return min(fn() for _ in range(runs))


def _line(label: str, seconds: float, frames: int, runs: int) -> None:
    print(f"  {label:26s} {frames / seconds:9.0f} frames/s  {1e6 * seconds / frames:8.1f} µs/frame "
          f"(best of {runs} × {frames} frames)")


def run_scene(name: str, text: str, frames: int, runs: int) -> float:
    """Prints the figures of one scene; returns the seconds a frame of PoseModel.pose."""
    scene = Scene()
    scene.load_body(f"{name}.body", text)
    pose = scene.pose()
    angles = _angle_frames(scene, frames)
    print(f"\n{name}: {len(scene.objects)} objects, {len(pose.points)} points, "
          f"{len(pose.poly_object)} polygons, {len(scene.axis_angles)} axes")
    model, numpy_model = scene._model, NumpyPoseModel(**scene._model_arrays())
    translations = scene.translations
    # The two models agree before they are timed against each other.
    a, b = model.pose(translations, angles[0]), numpy_model.pose(translations, angles[0])
    for field in ("world", "points", "poly_normals", "normals"):
        assert np.allclose(getattr(a, field), getattr(b, field), rtol=0, atol=1e-11), field

    warm = angles[: min(200, len(angles))]
    bench_model(model, translations, warm)
    bench_model(numpy_model, translations, warm)
    c_best = numpy_best = float("inf")
    for _ in range(runs):  # alternating, so that both see the machine's swings
        c_best = min(c_best, bench_model(model, translations, angles))
        numpy_best = min(numpy_best, bench_model(numpy_model, translations, angles))
    _line("pose (C)", c_best, frames, runs)
    _line("numpy pose (before C)", numpy_best, frames, runs)
    print(f"  C is {numpy_best / c_best:.1f}x the numpy pose, measured side by side in this run")
    bench_pose(scene, warm)
    _line("Scene.pose", _best(lambda: bench_pose(scene, angles), runs), frames, runs)
    if name == "hand":
        bench_rotate(scene, warm)
        _line("rotate x16 + Scene.pose", _best(lambda: bench_rotate(scene, angles), runs), frames, runs)
        scene.axis_angles[:] = angles[0]
        points, normals = _straightforward_pose(scene, scene.pose())
        assert np.allclose(points, scene.pose().points) and np.allclose(normals, scene.pose().normals, atol=1e-9)
        bench_baseline(scene, warm)
        _line("baseline (object loop)", _best(lambda: bench_baseline(scene, angles), runs), frames, runs)
    return c_best / frames


def main() -> int:
    parser = argparse.ArgumentParser(description="pose the hand and the torus, frame after frame")
    parser.add_argument("--frames", type=int, default=2000, help="frames a run, for the hand")
    parser.add_argument("--torus-frames", type=int, default=200, help="frames a run, for the torus")
    parser.add_argument("--runs", type=int, default=7)
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})

    print(f"python {platform.python_version()}, numpy {np.__version__}, BLAS: {_blas()}")
    print(f"OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '(unset)')} "
          f"OPENBLAS_L2_SIZE={os.environ.get('OPENBLAS_L2_SIZE', '(unset)')}")
    seconds = {"hand": run_scene("hand", handlike_body_text(), args.frames, args.runs),
               "torus": run_scene("torus", torus_body_text(), args.torus_frames, args.runs)}
    print()
    met = True
    for name, target in TARGETS.items():
        ok = seconds[name] <= target
        met = met and ok
        print(f"target for the {name}: {1e6 * target:.0f} µs a pose: {'met' if ok else 'NOT met'} "
              f"({1e6 * seconds[name]:.1f} µs)")
    return 0 if met else 1


if __name__ == "__main__":
    sys.exit(main())
