"""The renderer's two builds paint the same bytes: on x86-64 the painting and
span set-up use SSE2, elsewhere the same arithmetic runs in scalar C, and
`make scalar` builds that scalar code here (MOP_NO_SIMD=1) to run the
renderer's tests against it. The other tests of the renderer allow a colour a
step of rounding, so this one holds the two builds to every byte.

`picture_set()` renders a fixed set of frames chosen to reach every painting
path: long Gouraud runs and one-colour runs (in sixteen-pixel blocks), short
runs, runs that end at the right edge of the picture (painted pixel by pixel),
pictures narrower than a block, overlapping and interpenetrating polygons,
the near and far planes, colours that saturate, non-grey backgrounds, the
id buffer — and each picture converted for a movie (yuv420p). The test, run
where MOP_REFERENCE_PYTHON names the Python of the other build (`make
scalar` sets it to the project's .venv), renders the set in both builds and
compares them byte for byte. Run as a script, this
file writes the set to an .npz file:

    python tests/runtime/test_raster_builds.py pictures.npz
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mop.runtime.camera import Camera, resolve_camera
from mop.runtime.raster import Renderer, yuv420p
from mop.runtime.scene import Scene

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
REFERENCE = "MOP_REFERENCE_PYTHON"


def _table(polygons):
    verts = np.array([i for poly in polygons for i in poly], dtype=np.int32)
    starts = np.cumsum([0] + [len(poly) for poly in polygons]).astype(np.int32)
    return verts, starts


def _torus(rings: int, sides: int):
    points, normals, faces = [], [], []
    for i in range(rings):
        u = 2 * math.pi * i / rings
        for j in range(sides):
            v = 2 * math.pi * j / sides
            r = 3 + math.cos(v)
            points.append((r * math.cos(u), r * math.sin(u), math.sin(v)))
            normals.append((math.cos(v) * math.cos(u), math.cos(v) * math.sin(u), math.sin(v)))
    for i in range(rings):
        for j in range(sides):
            a, b = i * sides + j, ((i + 1) % rings) * sides + j
            c, d = ((i + 1) % rings) * sides + (j + 1) % sides, i * sides + (j + 1) % sides
            faces += [[a, b, c], [a, c, d]]
    return np.array(points), np.array(normals), faces


def _hand_frames(renderer: Renderer, out: dict) -> None:
    scene = Scene()
    scene.load_body(EXAMPLES / "hand.body")
    rng = np.random.default_rng(1972)
    lo, hi = scene.bounds()
    far_view = resolve_camera(None, None, 320, 240, lo, hi)
    # Near enough that the near plane cuts the hand: it lies at the depth of
    # a tenth of the hand's points.
    eye, centre = np.array((3.0, -3.0, 3.0)), np.array((0.0, 8.0, 0.0))
    sight = (centre - eye) / np.linalg.norm(centre - eye)
    near = float(np.quantile((scene.pose().points - eye) @ sight, 0.1))
    close = Camera(eye=tuple(eye), center=tuple(centre), up=(0.0, 0.0, 1.0), fov=40.0, near=near, far=100.0,
                   width=203, height=150)
    tiny = [Camera(**{**far_view.to_json(), "width": w, "height": h}) for w, h in ((1, 1), (5, 3), (15, 9), (17, 4))]
    for k in range(6):
        scene.axis_angles[:] = rng.uniform(0, 60, len(scene.axis_angles))
        pose = scene.pose()
        colors = np.array([o.color for o in scene.objects])[pose.poly_object]
        args = (pose.points, pose.normals, pose.poly_vertices, pose.poly_start, colors)
        for name, camera in (("far", far_view), ("close", close)):
            for shading in ("SMOOTH", "FLAT"):
                for cull in (True, False):
                    rgb, ids = renderer.render(*args, camera, shading=shading, ids=True, cull=cull)
                    out[f"hand{k}-{name}-{shading}-{'cull' if cull else 'all'}-rgb"] = rgb
                    out[f"hand{k}-{name}-{shading}-{'cull' if cull else 'all'}-ids"] = ids
        rgb, ids = renderer.render(*args, far_view, shading="WIRE", ids=True, background=(0.1, 0.3, 0.5))
        out[f"hand{k}-wire-rgb"], out[f"hand{k}-wire-ids"] = rgb, ids
        for camera in tiny:
            rgb, ids = renderer.render(*args, camera, ids=True, background=(0.9, 0.2, 0.4))
            out[f"hand{k}-{camera.width}x{camera.height}-rgb"] = rgb
            out[f"hand{k}-{camera.width}x{camera.height}-ids"] = ids


def _torus_frames(renderer: Renderer, out: dict) -> None:
    points, normals, faces = _torus(40, 30)
    verts, starts = _table(faces)
    colors = np.tile((0.8, 0.7, 0.6), (len(faces), 1))
    for k, (eye, far) in enumerate((((9.0, -7.0, 6.0), 40.0), ((0.5, -4.5, 0.8), 40.0), ((9.0, 7.0, 3.0), 13.0))):
        camera = Camera(eye=eye, center=(0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0), fov=55.0, near=0.1, far=far,
                        width=257, height=193)
        rgb, ids = renderer.render(points, normals, verts, starts, colors, camera, ids=True,
                                   light=(0.3, -0.5, 0.8), ambient=0.1, intensity=1.3)
        out[f"torus{k}-rgb"], out[f"torus{k}-ids"] = rgb, ids


def _random_frames(renderer: Renderer, out: dict) -> None:
    """Large triangles and quads that overlap and pass through one another,
    some behind the eye or beyond the far plane, in random colours."""
    rng = np.random.default_rng(7)
    camera = Camera(eye=(0.0, 0.0, 6.0), center=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov=60.0,
                    near=0.5, far=11.0, width=300, height=200)
    for k in range(12):
        n_tri, n_quad = 40, 10
        points = rng.uniform((-5, -4, -6), (5, 4, 7), (3 * n_tri + 4 * n_quad, 3))
        normals = rng.normal(size=points.shape)
        polygons = [[3 * i, 3 * i + 1, 3 * i + 2] for i in range(n_tri)]
        polygons += [[3 * n_tri + 4 * i + j for j in range(4)] for i in range(n_quad)]
        colors = rng.uniform(0, 1, (len(polygons), 3))
        verts, starts = _table(polygons)
        for shading in ("SMOOTH", "FLAT"):
            background = (0.0, 0.0, 0.0) if k % 2 else (0.25, 0.5, 0.75)
            rgb, ids = renderer.render(points, normals, verts, starts, colors, camera, shading=shading, ids=True,
                                       background=background, ambient=0.3, intensity=1.1)
            out[f"random{k}-{shading}-rgb"], out[f"random{k}-{shading}-ids"] = rgb, ids


def picture_set() -> dict[str, np.ndarray]:
    """Every frame of the set, by name."""
    out: dict[str, np.ndarray] = {}
    renderer = Renderer()
    _hand_frames(renderer, out)
    _torus_frames(renderer, out)
    _random_frames(renderer, out)
    # Each picture as a movie's encoder takes it (csrc/raster_yuv.c): every
    # width from 1 to 300, even and odd, through SSE2's 16 columns and the rest.
    for name in [name for name in out if name.endswith("-rgb")]:
        out[name[:-3] + "yuv"] = yuv420p(out[name])
    return out


@pytest.mark.skipif(not os.environ.get(REFERENCE), reason=f"{REFERENCE} names no other build (make scalar sets it)")
def test_this_build_paints_every_byte_as_the_reference_build_does(tmp_path):
    reference_file = tmp_path / "reference.npz"
    r = subprocess.run([os.environ[REFERENCE], __file__, str(reference_file)], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr
    with np.load(reference_file) as stored:
        reference = {name: stored[name] for name in stored.files}
    ours = picture_set()
    assert sorted(ours) == sorted(reference)
    assert len(ours) > 200
    differ = [name for name in ours if not np.array_equal(ours[name], reference[name])]
    for name in differ[:3]:
        np.save(tmp_path / f"{name}.actual.npy", ours[name])
        np.save(tmp_path / f"{name}.reference.npy", reference[name])
        np.save(tmp_path / f"{name}.diff.npy", (ours[name] != reference[name]).any(axis=-1)
                if name.endswith("-rgb") else ours[name] != reference[name])
    assert not differ, (f"{len(differ)} of {len(ours)} frames differ from the reference build, first {differ[:3]}; "
                        f"actual, reference and diff arrays are in {tmp_path}")


if __name__ == "__main__":
    np.savez_compressed(sys.argv[1], **picture_set())
