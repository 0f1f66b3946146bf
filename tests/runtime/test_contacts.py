"""The interpenetration check's pieces: the world transforms it computes a
block of frames at a time agree with the pose model's, the winding number
tells inside from outside, the hand's parts split into rigid and soft
triangles and close once their joints are capped, and only objects that
share no point are paired."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mop.runtime.contacts import Check, Tree, joined, surfaces, winding_numbers, world_transforms
from mop.runtime.scene import Scene, SceneState

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def hand() -> Scene:
    scene = Scene()
    scene.load_body(EXAMPLES / "hand.body")
    return scene


def test_world_transforms_agree_with_the_pose_model(hand):
    rng = np.random.default_rng(7)
    n_obj, n_ax = len(hand.objects), len(hand.axis_angles)
    moves = rng.uniform(-3, 3, (5, n_obj, 3))
    angles = rng.uniform(-90, 90, (5, n_ax))
    world = world_transforms(Tree.of(hand), moves, angles)
    saved = hand.copy_state()
    try:
        for f in range(5):
            hand.restore_state(SceneState(moves[f], angles[f]))
            np.testing.assert_allclose(world[f], hand.pose().world, atol=1e-12)
    finally:
        hand.restore_state(saved)


def test_the_winding_number_tells_inside_from_outside():
    corners = np.array([[x, y, z] for x in (0.0, 1.0) for y in (0.0, 1.0) for z in (0.0, 1.0)])
    # Each face as two triangles, counter-clockwise seen from outside (corner i is at x, y, z = i's bits).
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    tris = np.array([[corners[a], corners[b], corners[c]] for f in faces for a, b, c in ((f[0], f[1], f[2]),
                                                                                       (f[0], f[2], f[3]))])
    points = np.array([[0.5, 0.5, 0.5], [0.9, 0.1, 0.2], [1.5, 0.5, 0.5], [-3.0, 4.0, 0.5]])
    np.testing.assert_allclose(winding_numbers(points, tris), [1, 1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(winding_numbers(points, tris[:, ::-1]), [-1, -1, 0, 0], atol=1e-12)


def test_the_hands_parts_are_rigid_tubes_with_soft_joints_closed_once_capped(hand):
    parts = {s.name: s for s in surfaces(hand)}
    assert len(parts) == 16
    palm, index1, index3 = parts["PALM"], parts["INDEX1"], parts["INDEX3"]
    assert len(palm.soft) == 0 and palm.borrows == frozenset()
    # The first band of a finger part borrows its father's ring and narrows it from eight points
    # to six: four quads halved and six triangles, fourteen triangles.
    assert len(index1.soft) == 14 and index1.borrows == {hand.find("PALM").index}
    assert index3.borrows == {hand.find("INDEX2").index}
    # Open where the digits join (the palm's five rings), closed once those are capped.
    assert len(palm.loops) == 5 and all(s.closed for s in parts.values())


def test_only_objects_that_share_no_point_are_paired(hand):
    pairs = joined(surfaces(hand))
    names = {o.index: o.name for o in hand.objects}
    sons = {frozenset((o.index, o.father.index)) for o in hand.objects if o.father}
    assert pairs == sons
    check = Check(hand)
    assert len(check.all_pairs()) == check.pair_count == 16 * 15 // 2 - 15
    assert {"INDEX3", "PALM"} in [{names[a], names[b]} for a, b in check.all_pairs()]


def test_the_flaps_are_not_closed(flaps_body):
    scene = Scene()
    scene.load_body(flaps_body)
    flap1, flap2 = surfaces(scene)
    assert not flap1.closed and not flap2.closed
    assert flap2.n_rigid == 0 and len(flap2.soft) == 2  # the hinged square borrows two of FLAP1's points
