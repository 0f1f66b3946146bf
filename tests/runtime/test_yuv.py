"""A movie's colour conversion (csrc/raster_yuv.c): every frame of an MP4 is
turned from the renderer's RGB into the yuv420p planes H.264 takes, by our C
module rather than FFmpeg's swscale. It is held to FFmpeg's conversion with
the same colour-plane filter (the mean of each 2×2 block, swscale's AREA)
within one level per sample — not to the bit, as FFmpeg rounds its own way —
on drawn frames and on noise, at even and odd sizes; to the BT.601 levels of
black, white and the primaries exactly; and to the padding of odd sizes by
the last row and column. `make scalar` runs these against the scalar build
and test_raster_builds.py holds the two builds to the same bytes."""

from __future__ import annotations

from pathlib import Path

import av
import numpy as np
import pytest

from mop.runtime.camera import resolve_camera
from mop.runtime.errors import MopError
from mop.runtime.raster import Renderer, yuv420p
from mop.runtime.scene import Scene

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def ffmpeg(rgb: np.ndarray) -> np.ndarray:
    """FFmpeg's conversion of the picture padded to even sizes as ours pads it."""
    h, w = rgb.shape[:2]
    padded = np.pad(rgb, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge")
    frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(padded), format="rgb24")
    return frame.reformat(format="yuv420p", interpolation="AREA", threads=1).to_ndarray()


def hand_pictures() -> list[np.ndarray]:
    """The hand drawn in a few poses, smooth and flat, plain and anti-aliased:
    gradients, hard silhouettes against the background, thin fingers."""
    scene = Scene()
    scene.load_body(EXAMPLES / "hand.body")
    lo, hi = scene.bounds()
    camera = resolve_camera(None, None, 321, 241, lo, hi)
    rng = np.random.default_rng(1972)
    renderer = Renderer()
    pictures = []
    for k in range(4):
        scene.axis_angles[:] = rng.uniform(0, 60, len(scene.axis_angles))
        pose = scene.pose()
        colors = np.array([o.color for o in scene.objects])[pose.poly_object]
        rgb, _ = renderer.render(pose.points, pose.normals, pose.poly_vertices, pose.poly_start, colors, camera,
                                 shading="FLAT" if k == 3 else "SMOOTH", antialias=k % 2 == 1,
                                 background=(0.2, 0.4, 0.9))
        pictures.append(rgb)
    return pictures


def assert_within_a_level(ours: np.ndarray, theirs: np.ndarray) -> None:
    assert ours.shape == theirs.shape and ours.dtype == np.uint8
    worst = np.abs(ours.astype(int) - theirs.astype(int)).max()
    assert worst <= 1, f"a sample is {worst} levels from FFmpeg's"


def test_drawn_frames_agree_with_ffmpeg_within_a_level():
    for rgb in hand_pictures():
        assert_within_a_level(yuv420p(rgb), ffmpeg(rgb))


# Not two rows high: there swscale takes the one row of colour from the
# second row alone, where every other height gets the mean of both.
@pytest.mark.parametrize("height, width", [(1, 1), (4, 2), (3, 5), (15, 16), (16, 17), (31, 47), (48, 64),
                                           (240, 320)])
def test_noise_agrees_with_ffmpeg_within_a_level(height: int, width: int):
    # Noise is the hardest case for the colour planes: every 2×2 block differs.
    rgb = np.random.default_rng(height * 1000 + width).integers(0, 256, (height, width, 3), dtype=np.uint8)
    assert_within_a_level(yuv420p(rgb), ffmpeg(rgb))


@pytest.mark.parametrize("colour, levels", [((0, 0, 0), (16, 128, 128)), ((255, 255, 255), (235, 128, 128)),
                                            ((255, 0, 0), (81, 90, 240)), ((0, 255, 0), (145, 54, 34)),
                                            ((0, 0, 255), (41, 240, 110))])
def test_black_white_and_the_primaries_have_their_bt601_levels(colour, levels):
    planes = yuv420p(np.full((4, 6, 3), colour, dtype=np.uint8))
    y, u, v = planes[:4].ravel(), planes[4:5].ravel(), planes[5:6].ravel()
    assert (set(y), set(u), set(v)) == ({levels[0]}, {levels[1]}, {levels[2]})


def test_an_odd_picture_is_padded_by_its_last_row_and_column():
    rgb = np.random.default_rng(5).integers(0, 256, (7, 9, 3), dtype=np.uint8)
    padded = np.pad(rgb, ((0, 1), (0, 1), (0, 0)), mode="edge")
    planes = yuv420p(rgb)
    assert planes.shape == (12, 10)
    assert np.array_equal(planes, yuv420p(padded))


def test_a_view_of_a_larger_picture_converts_as_a_copy_of_it():
    rgb = np.random.default_rng(6).integers(0, 256, (40, 60, 3), dtype=np.uint8)
    view = rgb[3:33, 5:55]
    assert np.array_equal(yuv420p(view), yuv420p(view.copy()))


@pytest.mark.parametrize("bad", [np.zeros((4, 4, 3), dtype=np.float64), np.zeros((4, 4), dtype=np.uint8),
                                 np.zeros((4, 4, 4), dtype=np.uint8), np.zeros((0, 4, 3), dtype=np.uint8)])
def test_what_is_not_a_picture_is_refused(bad):
    with pytest.raises(MopError, match="a picture to convert"):
        yuv420p(bad)
