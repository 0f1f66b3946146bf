"""The camera: OpenGL-style matrices and the default camera that frames the scene."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mop.runtime.camera import Camera, CameraSpec, resolve_camera


def cam(**kw) -> Camera:
    base = dict(eye=(0.0, -10.0, 0.0), center=(0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0), fov=30.0,
                near=1.0, far=100.0, width=640, height=480)
    return Camera(**{**base, **kw})


def test_view_matrix_puts_the_eye_at_the_origin_looking_down_minus_z():
    v = cam().view_matrix()
    assert v @ [0, -10, 0, 1] == pytest.approx([0, 0, 0, 1])
    assert v @ [0, 0, 0, 1] == pytest.approx([0, 0, -10, 1])
    assert v @ [0, -10, 1, 1] == pytest.approx([0, 1, 0, 1])   # up stays up
    assert v @ [1, -10, 0, 1] == pytest.approx([1, 0, 0, 1])   # +x is to the right


def test_projection_maps_near_and_far_to_the_depth_range():
    p = cam().projection_matrix()
    for z, ndc in ((-1.0, -1.0), (-100.0, 1.0)):
        clip = p @ [0, 0, z, 1]
        assert clip[2] / clip[3] == pytest.approx(ndc)
    # A point on the top edge of the field of view lands on ndc y = 1.
    y = 10 * math.tan(math.radians(15))
    clip = p @ [0, y, -10, 1]
    assert clip[1] / clip[3] == pytest.approx(1.0)


def test_default_camera_frames_the_box_in_both_directions():
    lo, hi = np.array([-1.0, -2.0, 0.0]), np.array([3.0, 2.0, 1.0])
    for width, height in ((640, 480), (200, 800)):
        c = resolve_camera(None, None, width, height, lo, hi)
        assert c.center == pytest.approx((1.0, 0.0, 0.5))
        corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        clip = corners @ (c.projection_matrix() @ c.view_matrix()).T
        ndc = clip[:, :3] / clip[:, 3:]
        assert np.all(np.abs(ndc[:, :2]) < 1.0)       # every corner on screen
        assert np.all(np.abs(ndc[:, 2]) < 1.0)        # and between the clipping planes


def test_given_camera_and_clip_are_kept():
    spec = CameraSpec(eye=(5.0, 5.0, 5.0), center=(0.0, 0.0, 0.0), fov=50.0, up=(0.0, 1.0, 0.0))
    c = resolve_camera(spec, (0.25, 9.0), 10, 10, np.zeros(3), np.ones(3))
    assert (c.eye, c.center, c.fov, c.up, c.near, c.far) == (spec.eye, spec.center, 50.0, (0.0, 1.0, 0.0), 0.25, 9.0)


def test_camera_operands_leave_out_the_default_or_the_camera_a_move_starts_from():
    eye, center = (1.0, 2.0, 3.0), (0.0, 0.0, 0.0)
    assert CameraSpec.from_operands((*eye, *center)) == CameraSpec(eye, center, 30.0, (0.0, 0.0, 1.0))
    assert CameraSpec.from_operands((*eye, *center, 45.0)) == CameraSpec(eye, center, 45.0, (0.0, 0.0, 1.0))
    tilted = CameraSpec.from_operands((*eye, *center, 45.0, 0.0, 1.0, 0.0))
    assert tilted == CameraSpec(eye, center, 45.0, (0.0, 1.0, 0.0))
    # A CAMERA move that gives no field of view or up vector keeps the camera's.
    assert CameraSpec.from_operands((*center, *eye), like=tilted) == CameraSpec(center, eye, 45.0, (0.0, 1.0, 0.0))
