"""The scene: its lookups fail in words, its state is queried, copied and
restored, and its pose is kept until the state changes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mop.runtime.errors import MopError
from mop.runtime.scene import Scene

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


# ---------------------------------------------------------------- the scene's API

@pytest.fixture
def flaps() -> Scene:
    scene = Scene()
    scene.load_body(EXAMPLES / "flaps.body")
    return scene


def test_lookups_fail_in_words_without_a_span(flaps):
    cases = [
        (lambda: flaps.get("FLAP3"), "unknown object 'FLAP3'; did you mean 'FLAP2'?"),
        (lambda: flaps.get("ELBOW"), "unknown object 'ELBOW'"),
        (lambda: flaps.rotate("FLAP1", 1, 10), "object 'FLAP1' has no axis 1"),
        (lambda: flaps.rotate("FLAP2", 2, 10), "object 'FLAP2' has no axis 2"),
        (lambda: flaps.position("FLAP2", 1, "CLOSED"),
         "axis 1 of 'FLAP2' has no named position 'CLOSED'; did you mean 'CLOSE'?"),
        (lambda: flaps.togo("FLAP2", 1, "OPEN"),
         "axis 1 of 'FLAP2' has no named position 'OPEN' (it has FLAT, CLOSE)"),
        (lambda: flaps.move("FLAP1", float("nan"), 0, 0), "numbers must be finite and at most 1e15 in size"),
    ]
    for call, message in cases:
        with pytest.raises(MopError) as info:
            call()
        assert (info.value.message, info.value.span) == (message, None)


def test_state_queries(flaps):
    flaps.rotate("FLAP2", 1, 30)
    flaps.rotate("FLAP2", 1, 15)
    flaps.move("FLAP2", 1, 0, 0)
    flaps.move("FLAP2", 0.5, -2, 3)
    assert flaps.angle("FLAP2", 1) == 45.0
    assert flaps.angles("FLAP2") == {1: 45.0} and flaps.angles("FLAP1") == {}
    assert flaps.translation("FLAP2") == (1.5, -2.0, 3.0)
    assert flaps.translation("FLAP1") == (0.0, 0.0, 0.0)
    assert flaps.togo("FLAP2", 1, "CLOSE") == 45.0
    flaps.position("FLAP2", 1, "FLAT")
    assert flaps.angle("FLAP2", 1) == 0.0
    np.testing.assert_array_equal(flaps.translations, [[0, 0, 0], [1.5, -2, 3]])
    np.testing.assert_array_equal(flaps.axis_angles, [0.0])


def test_copy_and_restore_state(flaps):
    flaps.rotate("FLAP2", 1, 30)
    saved = flaps.copy_state()
    posed = flaps.pose().points.copy()
    flaps.rotate("FLAP2", 1, 60)
    flaps.move("FLAP1", 1, 1, 1)
    flaps.restore_state(saved)
    assert flaps.angle("FLAP2", 1) == 30.0 and flaps.translation("FLAP1") == (0.0, 0.0, 0.0)
    np.testing.assert_array_equal(flaps.pose().points, posed)
    # A snapshot is a copy: changing the scene does not change it.
    flaps.rotate("FLAP2", 1, 5)
    assert saved.axis_angles.tolist() == [30.0]
    # Objects loaded after the snapshot keep their own state.
    flaps.load_body("more.body", "NAME=MORE\nEND MORE\n")
    flaps.move("MORE", 1, 2, 3)
    flaps.restore_state(saved)
    assert flaps.translation("MORE") == (1.0, 2.0, 3.0) and flaps.angle("FLAP2", 1) == 30.0


def test_bounds(flaps):
    lo, hi = flaps.bounds()
    np.testing.assert_array_equal(lo, [0, 0, 0])
    np.testing.assert_array_equal(hi, [2, 1, 1])
    flaps.move("FLAP1", 0, 0, -1)  # FLAP2 goes with its father
    lo, hi = flaps.bounds()
    np.testing.assert_array_equal(lo, [0, 0, -1])
    np.testing.assert_array_equal(hi, [2, 1, 0])
    empty = Scene()
    assert [b.tolist() for b in empty.bounds()] == [[0, 0, 0], [0, 0, 0]]


def test_pose_is_cached_until_the_state_changes(flaps):
    first = flaps.pose()
    assert flaps.pose() is first
    flaps.rotate("FLAP2", 1, 1)
    second = flaps.pose()
    assert second is not first and second.points[5].tolist() != first.points[5].tolist()
    # Writing the state arrays directly is seen too.
    flaps.axis_angles[0] = 0.0
    np.testing.assert_array_equal(flaps.pose().points, first.points)
    flaps.translations[1] = (0.0, 0.0, 1.0)
    assert flaps.pose().points[5].tolist() == [2.0, 0.0, 2.0]


def test_the_renderers_mesh_is_made_once_a_scene_and_again_after_a_load(flaps):
    mesh = flaps.mesh()
    flaps.rotate("FLAP2", 1, 30)
    pose = flaps.pose()
    assert flaps.mesh() is mesh
    np.testing.assert_array_equal(mesh.poly_vertices, pose.poly_vertices)
    np.testing.assert_array_equal(mesh.poly_start, pose.poly_start)
    assert mesh.n_points == len(pose.points) == 7
    flaps.load_body(EXAMPLES / "hand.body")
    bigger = flaps.mesh()
    assert bigger is not mesh and bigger.n_points == len(flaps.pose().points) > 7
    np.testing.assert_array_equal(bigger.poly_start, flaps.pose().poly_start)
