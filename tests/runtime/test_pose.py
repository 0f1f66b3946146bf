"""The pose model of docs/design.md: the flaps check, the tree carrying children and
their borrowed vertices, named positions, MOVE in the father's frame, the order
of several axes, normals, order-independence of the deltas, the pose against a
slow per-point reference on random bodies, and the C pose against the same
formulas in numpy (and against the numpy model it replaced) on a torus, the
hand, deep trees and the odd polygons; then the C module and its check."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from mop.runtime import pose as pose_module
from mop.runtime.pose import PoseModel, axis_direction, axis_rotation
from mop.runtime.scene import Scene

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "reference"))
from handlike import handlike_body_text  # noqa: E402
from numpy_pose import NumpyPoseModel  # noqa: E402


def load(text: str, path: str = "t.body") -> Scene:
    scene = Scene()
    scene.load_body(path, text)
    return scene


def points_of(scene: Scene, name: str) -> np.ndarray:
    obj = scene.get(name)
    return scene.pose().points[obj.first:obj.first + obj.count]


@pytest.fixture
def flaps() -> Scene:
    scene = Scene()
    scene.load_body(EXAMPLES / "flaps.body")
    return scene


# Three levels: ROOT turns about the z axis through the origin; MID hangs from it
# and turns about the line y=1, z=0 (through ROOT's points 5, 3 and its own 1, all
# at x=0); TIP hangs from MID. MID's and TIP's polygons borrow their fathers' points.
TREE = """\
NAME=ROOT
POINTS
1 0 0 0
2 1 0 0
3 0 1 0
4 1 1 0
5 0 1 1
POLYGONS
1 2 4 3
AXIS 1 2 1 3
END ROOT
NAME=MID
FATHER=ROOT
POINTS
1 0 2 0
2 1 2 0
POLYGONS
↑3 ↑4 2 1
AXIS 1 ↑5 ↑3 1
OPEN=0
SHUT=90
END MID
NAME=TIP
FATHER=MID
POINTS
1 0 3 0
2 1 3 0
POLYGONS
↑1 ↑2 2 1
END TIP
"""


# ---------------------------------------------------------------- the model

def test_rotate_flap2_moves_its_first_point_as_the_design_says(flaps):
    rest = flaps.pose().points.copy()
    flaps.rotate("FLAP2", 1, 90)
    np.testing.assert_allclose(points_of(flaps, "FLAP2")[0], [1.0, 0.0, 2.0], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(points_of(flaps, "FLAP1"), rest[:5])


def test_axis_direction_turns_p1_toward_p3():
    d = axis_direction([1, 0, 0], [0, 0, 0], [0, 1, 0])
    np.testing.assert_array_equal(d, [0, 0, 1])
    turned = axis_rotation([0, 0, 0], d, 90) @ [1, 0, 0, 1]
    np.testing.assert_allclose(turned[:3], [0, 1, 0], atol=1e-15)
    assert axis_direction([0, 0, 0], [1, 1, 1], [2, 2, 2]) is None
    assert axis_direction([1, 0, 0], [1, 0, 0], [0, 1, 0]) is None


def test_rotating_a_father_carries_its_children_and_their_borrowed_vertices():
    scene = load(TREE)
    rest = scene.pose().points.copy()
    scene.rotate("ROOT", 1, 30)
    turn = axis_rotation([0, 0, 0], [0, 0, 1], 30)
    expected = rest @ turn[:3, :3].T + turn[:3, 3]
    pose = scene.pose()
    np.testing.assert_allclose(pose.points, expected, atol=1e-12)
    # MID's polygon, half of it ROOT's points, moved rigidly with everything else.
    mid = scene.get("MID").polygons.start
    corners = pose.poly_vertices[pose.poly_start[mid]:pose.poly_start[mid + 1]]
    np.testing.assert_allclose(pose.points[corners], expected[[2, 3, 6, 5]], atol=1e-12)
    for obj in scene.objects:
        np.testing.assert_allclose(pose.world[obj.index], turn, atol=1e-12)


def test_a_joint_stretches_the_polygon_that_spans_it():
    scene = load(TREE)
    scene.rotate("MID", 1, 90)
    pose = scene.pose()
    # Axis 1 of MID runs along -x, so a positive turn takes ROOT's point 5 (above
    # the line) toward MID's point 1: MID, and TIP with it, swing down below the
    # line; ROOT's points, borrowed by MID's polygon, stay where they are.
    np.testing.assert_allclose(points_of(scene, "MID"), [[0, 1, -1], [1, 1, -1]], atol=1e-12)
    np.testing.assert_allclose(points_of(scene, "TIP"), [[0, 1, -2], [1, 1, -2]], atol=1e-12)
    np.testing.assert_array_equal(points_of(scene, "ROOT"),
                                  [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 1, 1]])
    assert scene.get("MID").axes[0].direction.tolist() == [-1.0, 0.0, 0.0]
    assert pose.points[pose.poly_vertices[4:8]].tolist()[:2] == [[0, 1, 0], [1, 1, 0]]


def test_position_and_togo(flaps):
    flaps.position("FLAP2", 1, "CLOSE")
    assert flaps.angle("FLAP2", 1) == 90.0
    assert flaps.togo("FLAP2", 1, "FLAT") == -90.0
    np.testing.assert_allclose(points_of(flaps, "FLAP2")[0], [1.0, 0.0, 2.0], atol=1e-12)
    flaps.rotate("FLAP2", 1, -30)
    assert flaps.togo("FLAP2", 1, "CLOSE") == 30.0


def test_move_is_in_the_fathers_frame():
    scene = load(TREE)
    scene.rotate("ROOT", 1, 90)
    scene.move("MID", 1, 0, 0)
    turn = axis_rotation([0, 0, 0], [0, 0, 1], 90)
    # MID's rest points turned with ROOT, then shifted along ROOT's turned x axis: +y.
    expected = np.array([[0, 2, 0], [1, 2, 0]]) @ turn[:3, :3].T + [0, 1, 0]
    np.testing.assert_allclose(points_of(scene, "MID"), expected, atol=1e-12)
    np.testing.assert_allclose(points_of(scene, "TIP"),
                               np.array([[0, 3, 0], [1, 3, 0]]) @ turn[:3, :3].T + [0, 1, 0], atol=1e-12)
    assert scene.translation("MID") == (1.0, 0.0, 0.0)


def test_several_axes_compose_as_r1_times_r2():
    scene = load("NAME=GIMBAL\nPOINTS\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n"
                 "AXIS 1 2 1 3\nAXIS 2 3 1 4\nEND GIMBAL\n")
    np.testing.assert_array_equal(scene.get("GIMBAL").axes[0].direction, [0, 0, 1])
    np.testing.assert_array_equal(scene.get("GIMBAL").axes[1].direction, [1, 0, 0])
    scene.rotate("GIMBAL", 1, 90)
    scene.rotate("GIMBAL", 2, 90)
    # L = R1 · R2: axis 2 acts first on a point, then axis 1. (0,1,0) → (0,0,1) → (0,0,1),
    # while R2 · R1 would give (-1,0,0).
    np.testing.assert_allclose(points_of(scene, "GIMBAL")[2], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(points_of(scene, "GIMBAL")[1], [0, 1, 0], atol=1e-12)
    r1 = axis_rotation([0, 0, 0], [0, 0, 1], 90)
    r2 = axis_rotation([0, 0, 0], [1, 0, 0], 90)
    np.testing.assert_allclose(scene.pose().world[0], r1 @ r2, atol=1e-12)


# ---------------------------------------------------------------- normals

def test_flat_square_normal_is_z(flaps):
    pose = flaps.pose()
    np.testing.assert_allclose(pose.poly_normals[0], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(pose.normals[[0, 3]], [[0, 0, 1], [0, 0, 1]], atol=1e-15)
    flipped = load("NAME=S\nPOINTS\n1 0 0 0\n2 0 1 0\n3 1 1 0\n4 1 0 0\nPOLYGONS\n1 2 3 4\nEND S\n")
    np.testing.assert_allclose(flipped.pose().normals, np.tile([0, 0, -1], (4, 1)), atol=1e-15)


def test_shared_vertex_normal_is_the_normalised_sum(flaps):
    flaps.rotate("FLAP2", 1, 90)
    pose = flaps.pose()
    np.testing.assert_allclose(pose.poly_normals, [[0, 0, 1], [-1, 0, 0]], atol=1e-12)
    half = math.sqrt(0.5)
    # FLAP1's points 2 and 3 are corners of both polygons; 1 and 4 of FLAP1's only.
    np.testing.assert_allclose(pose.normals[[1, 2]], [[-half, 0, half]] * 2, atol=1e-12)
    np.testing.assert_allclose(pose.normals[[0, 3]], [[0, 0, 1]] * 2, atol=1e-12)
    np.testing.assert_allclose(pose.normals[[5, 6]], [[-1, 0, 0]] * 2, atol=1e-12)
    # FLAP1's point 5 is in no polygon.
    assert pose.normals[4].tolist() == [0.0, 0.0, 0.0]


def test_a_degenerate_posed_polygon_has_a_zero_normal():
    scene = load("NAME=A\nPOINTS\n1 0 0 0\n2 1 0 0\n3 0 1 0\nPOLYGONS\n1 2 3\nEND A\n"
                 "NAME=B\nFATHER=A\nPOINTS\n1 2 0 0\nPOLYGONS\n↑1 ↑2 1\nEND B\n")
    pose = scene.pose()
    assert pose.poly_normals[1].tolist() == [0.0, 0.0, 0.0]
    np.testing.assert_allclose(pose.normals[3], [0, 0, 0])
    np.testing.assert_allclose(pose.normals[0], [0, 0, 1], atol=1e-15)


def test_a_pose_is_read_only_and_points_are_world_times_rest(flaps):
    flaps.rotate("FLAP2", 1, 33)
    flaps.move("FLAP1", 0.5, 0, 0)
    pose = flaps.pose()
    for a in (pose.points, pose.normals, pose.world, pose.poly_normals, pose.poly_vertices):
        with pytest.raises(ValueError):
            a[0] = 0
    assert pose.poly_vertices.dtype == pose.poly_start.dtype == pose.poly_object.dtype == np.int32
    rest = Scene()
    rest.load_body(EXAMPLES / "flaps.body")
    rest_h = np.c_[rest.pose().points, np.ones(7)]
    owner = [0] * 5 + [1] * 2
    np.testing.assert_allclose(pose.points, np.einsum("nij,nj->ni", pose.world[owner], rest_h)[:, :3],
                               atol=1e-12)


def test_an_empty_scene_poses():
    pose = Scene().pose()
    assert pose.points.shape == pose.normals.shape == (0, 3) and pose.world.shape == (0, 4, 4)
    assert pose.poly_start.tolist() == [0]


def test_pose_model_refuses_a_father_cycle():
    with pytest.raises(ValueError):
        PoseModel(rest_points=np.zeros((0, 3)), point_object=[], object_father=[1, 0], axis_object=[],
                  axis_origin=np.zeros((0, 3)), axis_direction=np.zeros((0, 3)), poly_vertices=[],
                  poly_start=[0], poly_object=[])


# ---------------------------------------------------------------- deltas commute

DELTAS = st.lists(
    st.one_of(
        st.tuples(st.just("rotate"), st.sampled_from(["ROOT", "MID"]),
                  st.floats(-360, 360, allow_nan=False)),
        st.tuples(st.just("move"), st.sampled_from(["ROOT", "MID", "TIP"]),
                  st.tuples(*[st.floats(-10, 10, allow_nan=False)] * 3)),
    ),
    min_size=1, max_size=12,
)


def _twice_area(pose, p: int) -> float:
    """The length of polygon p's Newell vector: twice its area."""
    corners = pose.points[pose.poly_vertices[pose.poly_start[p]:pose.poly_start[p + 1]]]
    return float(np.linalg.norm(np.cross(corners, np.roll(corners, -1, axis=0)).sum(axis=0)))


def _least_corner_sum(pose) -> float:
    """The shortest sum of the unit normals of the polygons at a corner."""
    sums = np.zeros_like(pose.points)
    for p in range(len(pose.poly_start) - 1):
        for v in set(pose.poly_vertices[pose.poly_start[p]:pose.poly_start[p + 1]].tolist()):
            sums[v] += pose.poly_normals[p]
    used = np.unique(pose.poly_vertices)
    return float(np.linalg.norm(sums[used], axis=1).min())


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_rotate_and_move_deltas_commute(data):
    deltas = data.draw(DELTAS)
    shuffled = data.draw(st.permutations(deltas))
    poses = []
    for order in (deltas, shuffled):
        scene = load(TREE)
        for kind, name, value in order:
            if kind == "rotate":
                scene.rotate(name, 1, value)
            else:
                scene.move(name, *value)
        poses.append(scene.pose())
    a, b = poses
    np.testing.assert_allclose(a.points, b.points, rtol=0, atol=1e-9)
    # A move can fold a polygon flat (MID's quad borrows two of ROOT's points),
    # or fold two polygons face to face, so that the unit normals at a corner
    # cancel: such a normal is the direction of rounding noise, which the two
    # orders round differently. Away from those, the normals must agree.
    assume(min(_twice_area(a, p) for p in range(len(a.poly_start) - 1)) > 1e-6)
    assume(_least_corner_sum(a) > 1e-6)
    np.testing.assert_allclose(a.normals, b.normals, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.world, b.world, rtol=0, atol=1e-9)


# ---------------------------------------------------------------- against a slow reference

def random_body(rng: np.random.Generator):
    """A random body as text, with the facts the reference needs: per object its
    father, rest points by number, axes as (p1, p2, p3) coordinates, and polygons
    as lists of (owner, number)."""
    n = int(rng.integers(2, 8))
    names = [f"O{i}" for i in range(n)]
    tree_order = rng.permutation(n)                     # fathers come earlier here…
    father = {names[tree_order[0]]: None}
    for k in range(1, n):
        father[names[tree_order[k]]] = names[tree_order[rng.integers(0, k)]] if rng.random() < 0.8 else None
    file_order = [names[i] for i in rng.permutation(n)]  # …but not necessarily in the file
    brother = {o: (str(rng.choice([m for m in names if m != o])) if rng.random() < 0.5 else None)
               for o in names}
    points = {}
    for o in names:
        numbers = rng.choice(np.arange(1, 20), size=int(rng.integers(3, 7)), replace=False)
        points[o] = {int(k): rng.uniform(-3, 3, 3) for k in numbers}

    def pick(o, kinds):
        kind = str(rng.choice([k for k in kinds if k == "own" or (father if k == "father" else brother)[o]]))
        owner = {"own": o, "father": father[o], "brother": brother[o]}[kind]
        number = int(rng.choice(list(points[owner])))
        text = {"own": str(number), "father": f"{rng.choice(['↑', '^', '+'])}{number}",
                "brother": f"-{number}"}[kind]
        return (owner, number), text

    body, axes, polygons = [], {}, {}
    for o in file_order:
        lines = [f"NAME={o}"]
        if father[o]:
            lines.append(f"FATHER={father[o]}")
        if brother[o]:
            lines.append(f"BROTHER={brother[o]}")
        lines.append("POINTS")
        lines += [f"{k} {float(x)!r} {float(y)!r} {float(z)!r}" for k, (x, y, z) in points[o].items()]
        lines.append("POLYGONS")
        polygons[o] = []
        for _ in range(int(rng.integers(0, 4))):
            refs = {}
            while len(refs) < int(rng.integers(3, 6)):
                key, text = pick(o, ["own", "father", "brother"])
                refs.setdefault(key, text)
            polygons[o].append(list(refs))
            lines.append(" ".join(refs.values()))
        axes[o] = []
        for k in range(int(rng.integers(0, 4))):
            while True:
                chosen = [pick(o, ["own", "father"]) for _ in range(3)]
                p1, p2, p3 = (points[owner][num] for (owner, num), _ in chosen)
                a, b = p1 - p2, p3 - p2
                if np.linalg.norm(np.cross(a, b)) > 0.2 * np.linalg.norm(a) * np.linalg.norm(b):
                    break
            axes[o].append((p1, p2, p3))
            lines.append(f"AXIS {k + 1} " + " ".join(text for _, text in chosen))
        lines.append(f"END {o}")
        body += lines
    return "\n".join(body) + "\n", file_order, father, points, axes, polygons


def reference_pose(file_order, father, points, axes, polygons, moves, angles):
    """Point by point with plain vectors: Rodrigues on each point about each axis
    (the last axis first, as L = T(d)·R1·…·Rk says), then up the fathers."""

    def rotate(v, p1, p2, p3, degrees):
        k = np.cross(p1 - p2, p3 - p2)
        k = k / math.sqrt(k @ k)
        t = math.radians(degrees)
        r = v - p2
        return p2 + r * math.cos(t) + np.cross(k, r) * math.sin(t) + k * (k @ r) * (1 - math.cos(t))

    def world(o, v):
        while o is not None:
            for i in reversed(range(len(axes[o]))):
                v = rotate(v, *axes[o][i], angles[o][i])
            v = v + moves[o]
            o = father[o]
        return v

    posed = {(o, k): world(o, p) for o in file_order for k, p in points[o].items()}
    unit = {}
    for o in file_order:
        for i, loop in enumerate(polygons[o]):
            n = np.zeros(3)
            for a, b in zip(loop, loop[1:] + loop[:1]):
                (xa, ya, za), (xb, yb, zb) = posed[a], posed[b]
                n += [(ya - yb) * (za + zb), (za - zb) * (xa + xb), (xa - xb) * (ya + yb)]
            unit[(o, i)] = n / math.sqrt(n @ n)
    normals = {}
    for key in posed:
        total = sum((unit[(o, i)] for o in file_order for i, loop in enumerate(polygons[o]) if key in loop),
                    np.zeros(3))
        length = math.sqrt(total @ total)
        # Polygons facing opposite ways at a vertex cancel: then its direction is
        # rounding noise, in the reference as in the pose, and not compared.
        normals[key] = total / length if length > 1e-6 else None
    transforms = {}
    for o in file_order:
        origin = world(o, np.zeros(3))
        m = np.eye(4)
        m[:3, 3] = origin
        for j in range(3):
            m[:3, j] = world(o, np.eye(3)[j]) - origin
        transforms[o] = m
    return posed, normals, transforms, unit


@pytest.mark.parametrize("seed", range(16))
def test_vectorised_pose_matches_the_reference(seed):
    rng = np.random.default_rng(seed)
    text, file_order, father, points, axes, polygons = random_body(rng)
    scene = load(text)
    moves = {o: rng.uniform(-2, 2, 3) for o in file_order}
    angles = {o: rng.uniform(-180, 180, len(axes[o])) for o in file_order}
    for o in file_order:
        scene.move(o, *moves[o])
        for k, a in enumerate(angles[o]):
            scene.rotate(o, k + 1, a)
    posed, normals, transforms, unit = reference_pose(file_order, father, points, axes, polygons,
                                                      moves, angles)
    pose = scene.pose()
    assert [o.name for o in scene.objects] == file_order
    for obj in scene.objects:
        own = [(obj.name, k) for k in obj.point_numbers]
        span = slice(obj.first, obj.first + obj.count)
        np.testing.assert_allclose(pose.points[span], [posed[k] for k in own], rtol=0, atol=1e-9)
        for k, normal in zip(own, pose.normals[span]):
            if normals[k] is not None:
                np.testing.assert_allclose(normal, normals[k], rtol=0, atol=1e-9)
        np.testing.assert_allclose(pose.world[obj.index], transforms[obj.name], rtol=0, atol=1e-9)
        for i, p in enumerate(range(obj.polygons.start, obj.polygons.stop)):
            np.testing.assert_allclose(pose.poly_normals[p], unit[(obj.name, i)], rtol=0, atol=1e-9)
            corners = pose.points[pose.poly_vertices[pose.poly_start[p]:pose.poly_start[p + 1]]]
            np.testing.assert_allclose(corners, [posed[k] for k in polygons[obj.name][i]], rtol=0, atol=1e-9)


def test_objects_of_many_points_pose_as_the_numpy_model_did():
    """A body whose objects have many points each (which the numpy model posed
    one object's block at a time) poses as that model posed it."""
    scene = Scene()
    scene.load_body("big.body", handlike_body_text(points_per_ring=40, grid=(30, 20)))
    rng = np.random.default_rng(3)
    translations = rng.uniform(-2, 2, scene.translations.shape)
    angles = rng.uniform(-90, 90, scene.axis_angles.shape)
    assert_same_pose(scene._model.pose(translations, angles),
                     NumpyPoseModel(**scene._model_arrays()).pose(translations, angles))


# ---------------------------------------------------------------- the C pose against numpy

def numpy_pose(rest, point_object, father, axis_object, origin, direction, poly_vertices, poly_start,
               translations, angles):
    """The formulas of the module docstring in plain numpy, one object and one
    polygon at a time: L = T(d)·R1·…·Rk, W = W(father)·L, Newell's normal, and
    each vertex the normalised sum over the distinct polygons that use it, with
    csrc/pose.h's rule that a vector no longer than 1e-12 of its scale (Σ |corner|²
    of a polygon, the number of polygons of a vertex) is zero."""
    rest, father = np.asarray(rest, dtype=float).reshape(-1, 3), list(father)
    point_object, axis_object = np.asarray(point_object), np.asarray(axis_object)
    local = []
    for o in range(len(father)):
        m = np.eye(4)
        for a in np.flatnonzero(axis_object == o):
            m = m @ axis_rotation(origin[a], direction[a], angles[a])
        m[:3, 3] += translations[o]
        local.append(m)
    world = [None] * len(father)
    for o in range(len(father)):
        chain = [o]
        while father[chain[-1]] >= 0:
            chain.append(father[chain[-1]])
        w = np.eye(4)
        for up in reversed(chain):
            w = w @ local[up]
        world[o] = w
    world = np.array(world).reshape(-1, 4, 4)
    points = np.einsum("nij,nj->ni", world[point_object][:, :3], np.c_[rest, np.ones(len(rest))])

    def unit(v, scale):
        length = math.sqrt(v @ v)
        return np.zeros(3) if length <= 1e-12 * scale else v / length

    poly_normals = np.zeros((len(poly_start) - 1, 3))
    sums, counts = np.zeros_like(points), np.zeros(len(points))
    for p in range(len(poly_start) - 1):
        loop = list(poly_vertices[poly_start[p]:poly_start[p + 1]])
        v, w = points[loop], points[loop[1:] + loop[:1]]
        n = np.sum([(v[:, 1] - w[:, 1]) * (v[:, 2] + w[:, 2]), (v[:, 2] - w[:, 2]) * (v[:, 0] + w[:, 0]),
                    (v[:, 0] - w[:, 0]) * (v[:, 1] + w[:, 1])], axis=1)
        poly_normals[p] = unit(n, float(np.sum(v * v)))
        for i in set(loop):
            sums[i] += poly_normals[p]
            counts[i] += 1
    normals = np.array([unit(v, k) for v, k in zip(sums, counts)]).reshape(-1, 3)
    return world, points, poly_normals, normals


def assert_same_pose(pose, expected, rtol=1e-12):
    """Equal to rtol of each array's largest entry: the sums run in another order."""
    if not isinstance(expected, tuple):
        expected = expected.world, expected.points, expected.poly_normals, expected.normals
    for name, want in zip(("world", "points", "poly_normals", "normals"), expected):
        got = getattr(pose, name)
        assert got.shape == np.shape(want), name
        scale = max(float(np.abs(want).max(initial=0.0)), 1.0)
        np.testing.assert_allclose(got, want, rtol=rtol, atol=rtol * scale, err_msg=name)


def model_and_reference(arrays, translations, angles):
    model = PoseModel(**arrays)
    args = [arrays[k] for k in ("rest_points", "point_object", "object_father", "axis_object",
                                "axis_origin", "axis_direction", "poly_vertices", "poly_start")]
    return model.pose(translations, angles), numpy_pose(*args, translations, angles)


def torus_arrays(rings=48, sides=32):
    """One object, a torus of rings × sides × 2 triangles, turning about the z
    axis; a second object hangs from it by an axis of its own and shares the
    torus's first ring in a fan of quadrilaterals."""
    u = 2 * np.pi * np.arange(rings)[:, None] / rings
    v = 2 * np.pi * np.arange(sides)[None, :] / sides
    r = 3 + np.cos(v)
    torus = np.stack([r * np.cos(u), r * np.sin(u), np.sin(v) + 0 * u], axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(rings), np.arange(sides), indexing="ij")
    a, b = i * sides + j, (i + 1) % rings * sides + j
    c, d = (i + 1) % rings * sides + (j + 1) % sides, i * sides + (j + 1) % sides
    triangles = np.stack([np.c_[a.ravel(), b.ravel(), c.ravel()], np.c_[a.ravel(), c.ravel(), d.ravel()]],
                         axis=1).reshape(-1, 3)
    n = len(torus)
    handle = torus[:sides] * [1.2, 1.2, 1.0] + [0.0, 0.0, 2.0]
    quads = [[j, (j + 1) % sides, n + (j + 1) % sides, n + j] for j in range(sides)]
    loops = [list(t) for t in triangles] + quads
    return dict(
        rest_points=np.r_[torus, handle],
        point_object=[0] * n + [1] * sides,
        object_father=[-1, 0],
        axis_object=[0, 1],
        axis_origin=np.array([[0.0, 0, 0], [4.0, 0, 1]]),
        axis_direction=np.array([[0.0, 0, 1], [0.0, 1, 0]]),
        poly_vertices=np.concatenate(loops),
        poly_start=np.r_[0, np.cumsum([len(x) for x in loops])],
        poly_object=[0] * len(triangles) + [1] * sides,
    )


def test_the_c_pose_of_a_torus_is_the_numpy_pose():
    arrays = torus_arrays()
    rng = np.random.default_rng(7)
    for _ in range(3):
        translations, angles = rng.uniform(-2, 2, (2, 3)), rng.uniform(-360, 360, 2)
        pose, expected = model_and_reference(arrays, translations, angles)
        assert_same_pose(pose, expected)
        assert_same_pose(pose, NumpyPoseModel(**arrays).pose(translations, angles))


def test_the_c_pose_of_the_hand_is_the_numpy_pose():
    scene = Scene()
    scene.load_body("hand.body", handlike_body_text())
    arrays = scene._model_arrays()
    rng = np.random.default_rng(11)
    for _ in range(3):
        scene.translations[:] = rng.uniform(-1, 1, scene.translations.shape)
        scene.axis_angles[:] = rng.uniform(-120, 120, scene.axis_angles.shape)
        pose = scene.pose()
        _, expected = model_and_reference(arrays, scene.translations, scene.axis_angles)
        assert_same_pose(pose, expected)
        assert_same_pose(pose, NumpyPoseModel(**arrays).pose(scene.translations, scene.axis_angles))


def small_arrays(points, loops, **extra):
    """One object with these rest points and polygons, and no axes."""
    return dict(rest_points=np.array(points, dtype=float), point_object=[0] * len(points),
                object_father=[-1], axis_object=[], axis_origin=np.zeros((0, 3)),
                axis_direction=np.zeros((0, 3)), poly_vertices=np.concatenate(loops).astype(int),
                poly_start=np.r_[0, np.cumsum([len(x) for x in loops])], poly_object=[0] * len(loops),
                **extra)


def test_a_polygon_that_lists_a_point_twice_counts_once_at_that_vertex():
    # Polygon 0 goes round the unit square through point 1 twice (a spike out to
    # point 4 and back); polygon 1 is a triangle standing up from the square's edge.
    arrays = small_arrays([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [0.5, 0, 1]],
                          [[0, 1, 4, 1, 2, 3], [0, 5, 1]])
    pose, expected = model_and_reference(arrays, np.zeros((1, 3)), np.zeros(0))
    assert_same_pose(pose, expected)
    np.testing.assert_allclose(pose.poly_normals, [[0, 0, 1], [0, 1, 0]], atol=1e-15)
    half = math.sqrt(0.5)
    # Counted twice, point 1's normal would lean toward the square's: (0, 1, 2)/√5.
    np.testing.assert_allclose(pose.normals[1], [0, half, half], atol=1e-15)
    np.testing.assert_allclose(pose.normals[4], [0, 0, 1], atol=1e-15)


def test_degenerate_polygons_and_points_in_no_polygon_have_zero_normals():
    # Polygon 1 is three points on one line; polygon 2 a point listed three times;
    # point 6 is in no polygon. Point 0 is in the good square and in polygon 1.
    arrays = small_arrays([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [3, 0, 0], [5, 5, 5],
                           [7, 7, 7]], [[0, 1, 2, 3], [0, 4, 5], [7, 7, 7]])
    pose, expected = model_and_reference(arrays, np.zeros((1, 3)), np.zeros(0))
    assert_same_pose(pose, expected)
    assert pose.poly_normals[1:].tolist() == [[0.0, 0.0, 0.0]] * 2
    assert pose.normals[[4, 5, 6, 7]].tolist() == [[0.0, 0.0, 0.0]] * 4
    np.testing.assert_allclose(pose.normals[0], [0, 0, 1], atol=1e-15)


def newell(points: np.ndarray) -> np.ndarray:
    """Newell's vector of one polygon, in the order of pose.c's sums."""
    v, w = points, np.roll(points, -1, axis=0)
    return np.array([np.sum((v[:, 1] - w[:, 1]) * (v[:, 2] + w[:, 2])),
                     np.sum((v[:, 2] - w[:, 2]) * (v[:, 0] + w[:, 0])),
                     np.sum((v[:, 0] - w[:, 0]) * (v[:, 1] + w[:, 1]))])


def test_a_polygon_squashed_flat_has_no_normal_and_leaves_its_corners_alone():
    # Polygon 1 is three points on one line whose coordinates are not exact in
    # binary: its Newell vector is rounding noise, which unit length would turn
    # into an arbitrary direction, tilting point 0's smooth normal.
    a, d = np.array([1.1, 2.3, 0.7]), np.array([0.7, 1.3, 0.2]) / 3
    line = [a + k * d for k in (1, 2)]
    arrays = small_arrays([a, a + [1, 0, 0], a + [1, 1, 0], a + [0, 1, 0], *line],
                          [[0, 1, 2, 3], [0, 4, 5]])
    noise = newell(arrays["rest_points"][[0, 4, 5]])
    assert 0 < np.linalg.norm(noise) < 1e-15  # the case is real: the sums round
    pose, expected = model_and_reference(arrays, np.zeros((1, 3)), np.zeros(0))
    assert_same_pose(pose, expected)
    assert pose.poly_normals[1].tolist() == [0.0, 0.0, 0.0]
    assert pose.normals[[4, 5]].tolist() == [[0.0, 0.0, 0.0]] * 2
    np.testing.assert_allclose(pose.normals[0], [0, 0, 1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(NumpyPoseModel(**arrays).pose(np.zeros((1, 3)), np.zeros(0)).normals,
                               pose.normals, rtol=0, atol=1e-15)


def test_a_joint_folded_shut_leaves_no_normal_where_the_faces_meet():
    # LID hangs from BASE by their shared edge (x = 1) and turns 180° about it, so
    # its square lies on BASE's, face to face: at the two shared points the unit
    # normals cancel but for sin(180°)'s rounding, a sum ~1e-16 long pointing
    # anywhere. It is no normal at all; the unshared corners keep their square's.
    scene = load("""\
NAME=BASE
POINTS
1 0 0 0
2 1 0 0
3 1 1 0
4 0 1 0
POLYGONS
1 2 3 4
END BASE
NAME=LID
FATHER=BASE
POINTS
1 2 0 0
2 2 1 0
3 1 0 1
POLYGONS
^2 1 2 ^3
AXIS 1 1 ^2 3
END LID
""")
    scene.rotate("LID", 1, 180)
    pose = scene.pose()
    np.testing.assert_allclose(pose.points[4:6], [[0, 0, 0], [0, 1, 0]], atol=1e-15)
    np.testing.assert_allclose(pose.poly_normals, [[0, 0, 1], [0, 0, -1]], atol=1e-15)
    assert 0 < abs(pose.poly_normals[1, 0]) < 1e-15  # the fold is not exact: the sum is noise
    assert pose.normals[[1, 2]].tolist() == [[0.0, 0.0, 0.0]] * 2
    np.testing.assert_allclose(pose.normals[[0, 3]], [[0, 0, 1]] * 2, atol=1e-15)
    np.testing.assert_allclose(pose.normals[[4, 5]], [[0, 0, -1]] * 2, atol=1e-15)


def test_a_polygon_too_small_for_the_squares_of_its_corners_has_no_normal():
    # A triangle 1e-160 across: Newell's vector (~1e-320) and the squares of its
    # corners both underflow, so it has no normal rather than a direction of
    # denormals.
    arrays = small_arrays([[0, 0, 0], [1e-160, 0, 0], [0, 1e-160, 0]], [[0, 1, 2]])
    pose, expected = model_and_reference(arrays, np.zeros((1, 3)), np.zeros(0))
    assert pose.poly_normals.tolist() == expected[2].tolist() == [[0.0, 0.0, 0.0]]


def test_an_object_with_several_axes_composes_them_in_order():
    rng = np.random.default_rng(5)
    points = rng.uniform(-1, 1, (12, 3))
    directions = rng.normal(size=(4, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    # The axes of object 1 are listed between and after object 0's.
    arrays = dict(rest_points=points, point_object=[0] * 6 + [1] * 6, object_father=[-1, 0],
                  axis_object=[0, 1, 0, 1], axis_origin=rng.uniform(-1, 1, (4, 3)),
                  axis_direction=directions, poly_vertices=[0, 1, 2, 3, 6, 7, 8, 0, 9, 10, 11],
                  poly_start=[0, 4, 8, 11], poly_object=[0, 1, 1])
    for _ in range(4):
        translations, angles = rng.uniform(-2, 2, (2, 3)), rng.uniform(-180, 180, 4)
        pose, expected = model_and_reference(arrays, translations, angles)
        assert_same_pose(pose, expected)
        r = [axis_rotation(arrays["axis_origin"][a], directions[a], angles[a]) for a in range(4)]
        local0, local1 = r[0] @ r[2], r[1] @ r[3]
        local0[:3, 3] += translations[0]
        local1[:3, 3] += translations[1]
        np.testing.assert_allclose(pose.world[1], local0 @ local1, atol=1e-12)


@pytest.mark.parametrize("shape", ["chain", "branches"])
def test_deep_trees_pose_from_the_root_down(shape):
    """200 objects in a tree up to 200 levels deep, numbered so that many a child
    comes before its father: C still composes every father first."""
    rng = np.random.default_rng(9)
    n = 200
    numbering = rng.permutation(n)          # tree position -> object number
    father = np.full(n, -1)
    for k in range(1, n):
        up = k - 1 if shape == "chain" else int(rng.integers(max(0, k - 3), k))
        father[numbering[k]] = numbering[up]
    points = rng.uniform(-1, 1, (3 * n, 3))
    loops = [[3 * o, 3 * o + 1, 3 * o + 2] for o in range(n)]
    loops += [[3 * o, 3 * father[o] + 1, 3 * o + 2, 3 * father[o]] for o in range(n) if father[o] >= 0]
    arrays = dict(rest_points=points, point_object=np.repeat(np.arange(n), 3), object_father=father,
                  axis_object=np.arange(n), axis_origin=points[::3],
                  axis_direction=np.tile([0.0, 0.6, 0.8], (n, 1)), poly_vertices=np.concatenate(loops),
                  poly_start=np.r_[0, np.cumsum([len(x) for x in loops])], poly_object=[0] * len(loops))
    # Small angles, so that 200 levels of turns keep the points within a few units.
    translations, angles = rng.uniform(-0.01, 0.01, (n, 3)), rng.uniform(-3, 3, n)
    pose, expected = model_and_reference(arrays, translations, angles)
    assert_same_pose(pose, expected, rtol=1e-10)


def test_a_kept_pose_does_not_change_when_the_scene_moves_on(flaps):
    first = flaps.pose()
    kept = first.points.copy(), first.normals.copy(), first.world.copy(), first.poly_normals.copy()
    flaps.rotate("FLAP2", 1, 45)
    second = flaps.pose()
    assert second is not first and not np.array_equal(second.points, kept[0])
    for array, copy in zip((first.points, first.normals, first.world, first.poly_normals), kept):
        np.testing.assert_array_equal(array, copy)


@pytest.mark.parametrize("change, message", [
    (dict(point_object=[0, 0, 1]), "no object"),
    (dict(poly_vertices=[0, 1, 3]), "not a point"),
    (dict(poly_start=[0, 2]), "rise from 0"),
    (dict(poly_start=[0, 3, 2], poly_object=[0, 0]), "rise from 0"),
    (dict(object_father=[1]), "not an object"),
    (dict(object_father=[-2]), "not an object"),
    (dict(axis_object=[1], axis_origin=np.zeros((1, 3)), axis_direction=[[0.0, 0, 1]]), "no object"),
    (dict(axis_object=[0]), "origins"),
])
def test_pose_model_refuses_inconsistent_input(change, message):
    arrays = small_arrays([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    arrays.update(change)
    with pytest.raises(ValueError, match=message):
        PoseModel(**arrays)


# ---------------------------------------------------------------- the C module itself

def test_the_c_module_is_built_with_the_abi_of_its_wrapper():
    from mop.runtime import _pose

    assert _pose.lib.mop_pose_abi_version() == _pose.lib.MOP_POSE_ABI_VERSION == pose_module.ABI_VERSION


def test_mop_pose_check_refuses_every_broken_table():
    """The C check on its own, table by table: what it must refuse for
    mop_pose() to stay inside its buffers."""
    ffi, lib = pose_module.ffi, pose_module.lib
    good = dict(slot_object=[1, 0], slot_father=[-1, 0], slot_axis_start=[0, 1, 1], slot_axes=[0],
                axis_basis=[0.0] * 36, rest=[0.0] * 9, point_object=[0, 1, 1], poly_start=[0, 3],
                poly_vertices=[0, 1, 2], vertex_start=[0, 1, 2, 3], vertex_polys=[0, 0, 0])
    counts = dict(n_objects=2, n_axes=1, n_points=3, n_polys=1, n_corners=3, n_incidences=3)

    def check(**change):
        tables = {**good, **{k: v for k, v in change.items() if k in good}}
        model = ffi.new("mop_pose_model *")
        keep = []
        for name, values in tables.items():
            array = np.array(values, dtype=np.float64 if name in ("axis_basis", "rest") else np.int32)
            keep.append(ffi.from_buffer("double[]" if array.dtype == np.float64 else "int32_t[]", array))
            setattr(model, name, keep[-1])
        for name, value in {**counts, **{k: v for k, v in change.items() if k in counts}}.items():
            setattr(model, name, value)
        return lib.mop_pose_check(model)

    assert check() == lib.MOP_POSE_OK
    assert lib.mop_pose_check(ffi.NULL) == lib.MOP_POSE_ERR_ARGUMENT
    assert check(n_points=-1) == lib.MOP_POSE_ERR_ARGUMENT
    assert check(slot_object=[2, 0]) == lib.MOP_POSE_ERR_TREE
    assert check(slot_father=[-1, 1]) == lib.MOP_POSE_ERR_TREE
    assert check(slot_father=[0, 0]) == lib.MOP_POSE_ERR_TREE
    assert check(slot_axis_start=[0, 1, 0]) == lib.MOP_POSE_ERR_AXES
    assert check(slot_axis_start=[1, 1, 1]) == lib.MOP_POSE_ERR_AXES
    assert check(slot_axes=[1]) == lib.MOP_POSE_ERR_AXES
    assert check(point_object=[0, 2, 1]) == lib.MOP_POSE_ERR_POINTS
    assert check(poly_start=[0, 2]) == lib.MOP_POSE_ERR_POLYGON
    assert check(poly_vertices=[0, 3, 2]) == lib.MOP_POSE_ERR_POLYGON
    assert check(vertex_start=[0, 2, 1, 3]) == lib.MOP_POSE_ERR_INCIDENCE
    assert check(vertex_polys=[0, -1, 0]) == lib.MOP_POSE_ERR_INCIDENCE
