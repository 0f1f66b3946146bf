"""What shapes between extremes cost a frame (docs/bodies.md, "Shapes"): the
hand of examples/hand.body posed with every angle new each frame, against the
same hand with the palm given a shape of every one of its points and that
shape's weight new each frame too, so that each pose blends the rest points
(`Scene.blended_rest`) before the C pose. Side by side in one run, taking
turns (benchmarks/render_bench.py, `timed_together`); prints frames a second
of each and the cost of the blend as a ratio and in microseconds a frame.

    .venv/bin/python benchmarks/shapes_bench.py [--seconds 2]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from render_bench import timed_together  # noqa: E402

from mop.runtime.scene import Scene  # noqa: E402

HAND = Path(__file__).resolve().parent.parent / "examples" / "hand.body"


def hand_with_a_palm_shape() -> Scene:
    """The hand, its palm with a shape that moves every palm point a little."""
    plain = Scene()
    plain.load_body(HAND)
    palm = plain.get("PALM")
    moved = "\n".join(f"{n} {x:.6f} {y:.6f} {z + 0.1:.6f}"
                      for n in palm.point_numbers for x, y, z in [plain.rest_point(palm, n)])
    text = HAND.read_text(encoding="utf-8").replace("END PALM", f"SHAPE CUPPED\n{moved}\nEND PALM", 1)
    scene = Scene()
    scene.load_body("hand.body", text=text)
    return scene


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="time each way is run for")
    args = parser.parse_args()
    plain, shaped = Scene(), hand_with_a_palm_shape()
    plain.load_body(HAND)
    n_axes = len(plain.axis_angles)

    def pose(scene: Scene, blend: bool):
        def step(i: int) -> None:
            scene.axis_angles[:] = (i % 90) * 0.5 + 0.01 * (1 + i % n_axes)
            if blend:
                scene.shape_weights[0] = (i % 101) / 100
            scene.pose()
        return step

    fps = timed_together({"plain": pose(plain, False), "shaped": pose(shaped, True)}, args.seconds)
    shape = shaped.shape("PALM", "CUPPED")
    print(f"hand: {len(plain.pose().points)} points, a palm shape of {shape.count} points")
    print(f"  pose, angles new each frame:                {fps['plain']:9.0f} frames/s")
    print(f"  pose, angles and the shape's weight new:    {fps['shaped']:9.0f} frames/s  "
          f"({fps['plain'] / fps['shaped']:.2f}× the time, "
          f"+{1e6 / fps['shaped'] - 1e6 / fps['plain']:.0f} µs a frame)")


if __name__ == "__main__":
    main()
