"""The hand of examples/hand.body, and the two films made with it: the paper's
Figure 2 (examples/figure2.mop) and the minute film (examples/hand-minute.mop).

The body is checked as the paper describes it — sixteen parts in one tree, of
the paper's size — and as a surface: closed, consistently oriented with its
normals out, with the palm open only where the digits attach. Then it is
rendered at every named position of every axis, and with all the fingers
closed or spread, from several viewpoints, and must have no holes.

A hole is a background pixel that the 4-neighbour flood fill from the image
border over background pixels does not reach. A closed surface seen from
outside covers its silhouette, so a hole can only be light seen *through* the
body: a curled finger that makes a ring with the thumb, or two fingertips
that nearly touch, leave background enclosed between two parts of the surface
that are not joined there. Such an opening is real, and it is outside every
polygon's projection. So the test is exact: every hole pixel must lie outside
the projection of every polygon (by the renderer's own rule: a pixel belongs
to a polygon when its centre is inside it by the even-odd rule); a hole inside
some polygon's projection is a defect of the surface or of the renderer. A
control cuts a window through the palm and checks that the test finds it.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from mop.compile import compile_file
from mop.rates import SINE
from mop.runtime.camera import Camera
from mop.runtime.raster import Renderer
from mop.runtime.scene import Scene
from mop.runtime.vm import VM

from .conftest import EXAMPLES, ROOT, run_mopc

HAND = EXAMPLES / "hand.body"
FIGURE2 = EXAMPLES / "figure2.mop"
MINUTE = EXAMPLES / "hand-minute.mop"

DIGITS = ("THUMB", "INDEX", "MIDDLE", "RING", "LITTLE")
FINGERS = DIGITS[1:]
PARTS = [f"{d}{k}" for d in DIGITS for k in (1, 2, 3)]


@pytest.fixture(scope="module")
def scene() -> Scene:
    s = Scene()
    s.load_body(HAND)
    return s


def rest(scene: Scene) -> Scene:
    scene.axis_angles[:] = 0.0
    scene.translations[:] = 0.0
    return scene


# ---------------------------------------------------------------- the body

def test_the_body_file_is_what_the_generator_writes():
    made = subprocess.run([sys.executable, str(EXAMPLES / "make_hand.py")], capture_output=True,
                          text=True, check=True, cwd=ROOT).stdout
    assert made == HAND.read_text(encoding="utf-8")
    first = made.splitlines()[0:6]
    assert all(line.startswith("#") for line in first[:5])
    assert any("make_hand.py" in line for line in first)


def test_the_generator_writes_the_same_bytes_every_time(tmp_path):
    for name in ("one.body", "two.body"):
        subprocess.run([sys.executable, str(EXAMPLES / "make_hand.py"), "-o", str(tmp_path / name)], check=True, cwd=ROOT)
    assert (tmp_path / "one.body").read_bytes() == (tmp_path / "two.body").read_bytes() == HAND.read_bytes()


def test_sixteen_parts_in_one_tree(scene):
    names = [o.name for o in scene.objects]
    assert sorted(names) == sorted(["PALM", *PARTS])
    assert scene.get("PALM").father is None
    for d in DIGITS:
        assert scene.get(f"{d}1").father.name == "PALM"
        assert scene.get(f"{d}2").father.name == f"{d}1"
        assert scene.get(f"{d}3").father.name == f"{d}2"
    for o in scene.objects:
        assert o.color != (1.0, 1.0, 1.0) and o.color[0] > o.color[2]  # skin, not white


def test_the_size_of_the_papers_hand(scene):
    pose = rest(scene).pose()
    points, polygons = len(pose.points), len(pose.poly_start) - 1
    # The paper's "some 270 corner points … about 350 polygons".
    assert 260 <= points <= 280 and 335 <= polygons <= 365
    # The body file's header says how many.
    assert f"{points} points, {polygons} polygons, one closed surface" in HAND.read_text(encoding="utf-8")
    lo, hi = pose.points.min(axis=0), pose.points.max(axis=0)
    assert 18.0 <= hi[1] - lo[1] <= 19.5  # wrist to the middle fingertip


def _loops(pose, polys):
    """The directed edges of some polygons, and those whose reverse is not among them."""
    edges = []
    for p in polys:
        loop = pose.poly_vertices[pose.poly_start[p]:pose.poly_start[p + 1]].tolist()
        edges += list(zip(loop, loop[1:] + loop[:1]))
    return edges, {e for e in edges if (e[1], e[0]) not in set(edges)}


def test_the_surface_is_closed_and_faces_out(scene):
    pose = rest(scene).pose()
    edges, open_edges = _loops(pose, range(len(pose.poly_start) - 1))
    # Every directed edge once, and its reverse once: each edge is shared by
    # exactly two polygons that run along it in opposite directions.
    assert len(edges) == len(set(edges))
    assert not open_edges
    # Normals out: the enclosed volume is positive.
    volume = 0.0
    for p in range(len(pose.poly_start) - 1):
        v = pose.points[pose.poly_vertices[pose.poly_start[p]:pose.poly_start[p + 1]]]
        volume += sum(np.dot(v[0], np.cross(a, b)) for a, b in zip(v[1:-1], v[2:])) / 6.0
    assert volume > 100.0
    # So the renderer takes every polygon for one solid and leaves out its back faces.
    from mop.runtime.solids import closed_surfaces

    solid, n_solids = closed_surfaces(pose.poly_vertices, pose.poly_start, len(pose.points))
    assert n_solids == 1 and np.all(solid == 0)


def planarity(corners: np.ndarray) -> float:
    """How far a quad's corners lie from the plane through their centre
    across its two diagonals, as a fraction of its longer diagonal."""
    d1, d2 = corners[2] - corners[0], corners[3] - corners[1]
    n = np.cross(d1, d2)
    n = n / np.linalg.norm(n)
    return float(np.max(np.abs((corners - corners.mean(axis=0)) @ n)) / max(np.linalg.norm(d1), np.linalg.norm(d2)))


def test_every_quad_is_planar(scene):
    # A twisted quad draws as two creased halves and showed through its
    # neighbours as a bright sliver at the thumb's web.
    pose = rest(scene).pose()
    quads = [p for p in range(len(pose.poly_start) - 1) if pose.poly_start[p + 1] - pose.poly_start[p] == 4]
    assert len(quads) >= 150
    worst = {p: planarity(pose.points[pose.poly_vertices[pose.poly_start[p]:pose.poly_start[p + 1]]]) for p in quads}
    assert max(worst.values()) <= 0.002, sorted(worst.items(), key=lambda kv: -kv[1])[:3]
    # The measure sees a twist: one corner of a unit square lifted by 1% of its diagonal.
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0.01 * 2 ** 0.5], [0, 1, 0]], dtype=float)
    assert planarity(square) > 0.002


def _corners(pose, p) -> list[int]:
    return pose.poly_vertices[pose.poly_start[p]:pose.poly_start[p + 1]].tolist()


def _nail(scene, pose, digit) -> int:
    """The polygon of a digit's nail: the quad, of the last part's own points,
    beside the triangle that closes the tip."""
    tip = scene.get(f"{digit}3")
    own = range(tip.first, tip.first + tip.count)
    centre = tip.first + tip.point_numbers.index(1)
    polys = range(tip.polygons.start, tip.polygons.stop)
    around = [p for p in polys if centre in _corners(pose, p)]
    nails = [q for q in polys if len(_corners(pose, q)) == 4 and all(v in own for v in _corners(pose, q))
             and any(len(set(_corners(pose, q)) & set(_corners(pose, t))) == 2 for t in around)]
    assert len(nails) == 1, (digit, nails)
    return nails[0]


def test_fingertips_are_round_with_a_nail(scene):
    pose = rest(scene).pose()
    for d in DIGITS:
        tip = scene.get(f"{d}3")
        centre = tip.first + tip.point_numbers.index(1)
        around = [p for p in range(tip.polygons.start, tip.polygons.stop) if centre in _corners(pose, p)]
        # Three triangles meet in the fingertip: below the nail's free edge and on either side of the pad.
        assert len(around) == 3 and all(len(_corners(pose, p)) == 3 for p in around), d
        nail = _nail(scene, pose, d)
        corners = pose.points[_corners(pose, nail)]
        assert planarity(corners) <= 0.002, d
        # The nail is on the back of the fingertip: its normal (its corners run counter-clockwise seen
        # from outside) points away from the rest of the last part, all of which lies below its plane
        # but for one point, the cuticle's ridge standing behind it.
        normal = np.cross(corners[2] - corners[0], corners[3] - corners[1])
        area = 0.5 * np.linalg.norm(normal)
        normal /= 2.0 * area
        own = pose.points[tip.first:tip.first + tip.count]
        height = (own - corners.mean(axis=0)) @ normal
        assert np.sum(np.abs(height) < 1e-3) == 4 and np.sum(height > 1e-3) == 1, (d, np.round(height, 3))
        assert 0.5 < area < 3.0, (d, area)  # a centimetre or more long, most of the digit wide


def test_the_nails_show_on_the_back_of_the_hand(scene):
    # Seen from above the back of the hand, each finger's nail covers some pixels of its own.
    pose = rest(scene).pose()
    colors = np.tile([0.93, 0.75, 0.63], (len(pose.poly_start) - 1, 1))
    camera = Camera(eye=(0.0, 12.0, 30.0), center=(0.0, 12.0, 0.0), up=(0.0, 1.0, 0.0), fov=45.0, near=0.5,
                    far=200.0, width=400, height=400)
    _, ids = Renderer().render(pose.points, pose.normals, pose.poly_vertices, pose.poly_start, colors, camera,
                               ids=True)
    for d in FINGERS:
        assert np.sum(ids == _nail(scene, pose, d)) > 100, d


def test_subdivided_the_hand_is_one_closed_surface(scene):
    from mop.runtime.subdivide import Subdivision

    pose = rest(scene).pose()
    sub = Subdivision(pose.poly_vertices, pose.poly_start, len(pose.points), 2)
    assert sub.n_polys == 4 * len(pose.poly_vertices)
    assert 4700 <= sub.n_polys <= 5000  # the size the renderer's benchmarks measure
    quads = sub.poly_vertices.reshape(-1, 4)
    edges = np.stack([quads, np.roll(quads, -1, axis=1)], axis=2).reshape(-1, 2)
    # Manifold and closed: each directed edge once, and its reverse once, so
    # no edge was taken for a crease or a boundary.
    directed = {tuple(e) for e in edges.tolist()}
    assert len(directed) == len(edges) and all((b, a) in directed for a, b in directed)
    # Connected: the borrowed points join the sixteen parts into one surface.
    parent = list(range(sub.n_points))

    def root(v):
        while parent[v] != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        return v

    for a, b in edges.tolist():
        parent[root(a)] = root(b)
    assert len({root(int(v)) for v in quads.reshape(-1)}) == 1


def _owner(scene, index):
    return next(o.name for o in scene.objects if o.first <= index < o.first + o.count)


def _cycles(edges):
    """The vertex sets of the cycles that directed edges (each vertex left once) make."""
    nxt = dict(edges)
    out, todo = [], set(nxt)
    while todo:
        v = todo.pop()
        cycle = {v}
        while nxt[v] not in cycle:
            v = nxt[v]
            cycle.add(v)
            todo.discard(v)
        out.append(frozenset(cycle))
    return out


def test_the_palm_is_open_where_the_digits_attach(scene):
    pose = rest(scene).pose()
    palm = scene.get("PALM")
    _, boundary = _loops(pose, range(palm.polygons.start, palm.polygons.stop))
    # The palm's own polygons leave five holes of eight edges each, and each is
    # the ring of palm points that the first part of a digit borrows.
    borrowed = set()
    for d in DIGITS:
        part = scene.get(f"{d}1")
        verts = pose.poly_vertices[pose.poly_start[part.polygons.start]:pose.poly_start[part.polygons.stop]]
        borrowed.add(frozenset(int(v) for v in verts if _owner(scene, v) == "PALM"))
    assert len(boundary) == 40
    assert set(_cycles(boundary)) == borrowed
    assert all(len(ring) == 8 for ring in borrowed)


def test_every_part_is_a_tube_that_borrows_its_fathers_ring(scene):
    pose = rest(scene).pose()
    for name in PARTS:
        part = scene.get(name)
        _, boundary = _loops(pose, range(part.polygons.start, part.polygons.stop))
        owners = {_owner(scene, v) for e in boundary for v in e}
        # A digit's rings are of six points; the palm's, which its first part borrows, of eight.
        near = 8 if name.endswith("1") else 6
        if name.endswith("3"):  # a fingertip: closed beyond its last ring, open only at the joint
            assert len(boundary) == near and owners == {part.father.name}
        else:  # open at both ends: the father's ring and its own far ring
            assert len(boundary) == near + 6 and owners == {part.father.name, name}


def test_axes_and_named_positions(scene):
    for name in PARTS:
        axes = scene.get(name).axes
        flex = axes[0].positions
        assert flex["OPEN"] == 0
        low, high = (25, 70) if name.startswith("THUMB") else (60, 110)
        assert low <= flex["CLOSED"] <= high, name
        if name.endswith("1"):
            spread = axes[1].positions
            assert spread["TOGETHER"] == 0 and 3 <= abs(spread["SPREAD"]) <= 25, name
        else:
            assert len(axes) == 1
    palm = scene.get("PALM").axes
    assert palm[0].positions == {"DOWN": 0, "SIDE": 90, "UP": 180}
    assert {"STRAIGHT", "BENT"} <= set(palm[1].positions) and {"STRAIGHT"} <= set(palm[2].positions)


def test_every_joint_has_the_range_of_a_real_hand(scene):
    for name in PARTS:
        flex, *spread = scene.get(name).axes
        low, high = flex.range
        # Straight and a few degrees past it, no more; bent somewhat past the fist.
        if name.startswith("THUMB"):
            assert -15 <= low <= -5 and flex.positions["CLOSED"] < high <= 80, name
        else:
            assert -5 <= low < 0 and flex.positions["CLOSED"] < high <= 110, name
        for axis in spread:  # the knuckles spread a little either way
            assert axis.range[0] <= min(axis.positions.values()) and max(axis.positions.values()) <= axis.range[1]
            assert axis.range[1] - axis.range[0] <= 60, name
    turn, bend, swing = (a.range for a in scene.get("PALM").axes)
    assert turn[0] <= 0 and 180 <= turn[1] <= 190  # palm down to palm up
    assert bend == (-70, 80) and swing == (-35, 20)


def test_the_hand_refuses_a_finger_bent_backwards(tmp_path):
    import shutil

    shutil.copy(HAND, tmp_path / "hand.body")
    (tmp_path / "back.mop").write_text('LOAD "hand.body"\n1, 20 ROTATE "INDEX2", 1, -40\n', encoding="utf-8")
    r = run_mopc("check", "back.mop", cwd=tmp_path)
    assert r.returncode == 1
    assert r.stderr.splitlines()[0] == (
        'back.mop:2:1: error: INDEX2 axis 1 reaches -40° at frame 20 (its range is -5° to 110°); out from frame 3, '
        'to the end of the film; moved there by line 2 (ROTATE "INDEX2", 1, -40: −40°)')


def test_every_joint_turns_about_a_point_of_its_father(scene):
    # docs/design.md (Pose): the axis passes through p2 — here the joint's centre, held by the father.
    for name in PARTS:
        part = scene.get(name)
        father = part.father
        centres = rest(scene).pose().points[father.first:father.first + father.count]
        assert np.min(np.linalg.norm(centres - part.axes[0].origin, axis=1)) < 1e-9


def _point(scene, name, number):
    obj = scene.get(name)
    return scene.pose().points[obj.first + obj.point_numbers.index(number)]


def test_closing_curls_toward_the_palm(scene):
    # The hand lies palm down (the palm is the −z side). Closing any one joint
    # takes the fingertip down, toward the palm side; the whole fist brings
    # every fingertip back toward the wrist and under the palm.
    rest(scene)
    tips = {d: _point(scene, f"{d}3", 1).copy() for d in DIGITS}
    for name in PARTS:
        rest(scene).position(name, 1, "CLOSED")
        d = name[:-1]
        assert _point(scene, f"{d}3", 1)[2] < tips[d][2] - 0.5, name
    rest(scene)
    for name in PARTS:
        scene.position(name, 1, "CLOSED")
    for d in FINGERS:
        tip = _point(scene, f"{d}3", 1)
        assert tip[1] < tips[d][1] - 6 and tip[2] < -0.5, d
    # The thumb closes across the palm, toward the little finger's side.
    assert _point(scene, "THUMB3", 1)[0] > tips["THUMB"][0] + 4


def test_spreading_opens_gaps_between_the_fingers(scene):
    rest(scene)
    together = [_point(scene, f"{d}3", 1).copy() for d in DIGITS]
    for d in DIGITS:
        scene.position(f"{d}1", 2, "SPREAD")
    spread = [_point(scene, f"{d}3", 1) for d in DIGITS]
    for k in range(len(DIGITS) - 1):
        assert np.linalg.norm(spread[k + 1] - spread[k]) > np.linalg.norm(together[k + 1] - together[k]) + 0.5


def test_the_wrist_turns_the_hand_over(scene):
    rest(scene).position("PALM", 1, "UP")
    # Palm up: the back of the hand (+z at rest) now faces down, the thumb is on the +x side.
    assert _point(scene, "THUMB3", 1)[0] > 4
    rest(scene)


# ---------------------------------------------------------------- no holes

VIEWS = [  # eye, up; all look at the middle of the hand
    ((0.0, 9.0, 30.0), (0.0, 1.0, 0.0)),     # the back of the hand
    ((0.0, 9.0, -30.0), (0.0, 1.0, 0.0)),    # the palm
    ((20.0, -10.0, 18.0), (0.0, 0.0, 1.0)),  # from behind the wrist, above
    ((-18.0, 24.0, 12.0), (0.0, 0.0, 1.0)),  # from the thumb's side, ahead
    ((14.0, 26.0, -14.0), (0.0, 0.0, 1.0)),  # from below, ahead
    ((30.0, 9.0, 2.0), (0.0, 0.0, 1.0)),     # the little finger's side
]


def _cameras():
    return [Camera(eye=eye, center=(0.0, 8.0, -1.0), up=up, fov=45.0, near=0.5, far=200.0,
                   width=200, height=150) for eye, up in VIEWS]


def holes(ids: np.ndarray) -> np.ndarray:
    """Background pixels that a 4-neighbour flood fill from the border over
    background pixels does not reach."""
    background = ids < 0
    reached = np.zeros_like(background)
    for edge in (np.s_[0, :], np.s_[-1, :], np.s_[:, 0], np.s_[:, -1]):
        reached[edge] = background[edge]
    while True:
        grown = reached.copy()
        grown[1:, :] |= reached[:-1, :]
        grown[:-1, :] |= reached[1:, :]
        grown[:, 1:] |= reached[:, :-1]
        grown[:, :-1] |= reached[:, 1:]
        grown &= background
        if np.array_equal(grown, reached):
            return background & ~reached
        reached = grown


def inside_some_polygon(pose, camera: Camera, pixels: np.ndarray) -> np.ndarray:
    """For each pixel (row, column), whether its centre lies inside the
    projection of some polygon (even-odd rule, as the renderer covers), by
    more than a thousandth of a pixel."""
    m = camera.projection_matrix() @ camera.view_matrix()
    clip = np.c_[pose.points, np.ones(len(pose.points))] @ m.T
    ndc = clip[:, :3] / clip[:, 3:4]
    screen = np.c_[(ndc[:, 0] + 1) / 2 * camera.width, (1 - ndc[:, 1]) / 2 * camera.height]
    px = pixels[:, 1] + 0.5
    py = pixels[:, 0] + 0.5
    found = np.zeros(len(pixels), dtype=bool)
    for p in range(len(pose.poly_start) - 1):
        v = screen[pose.poly_vertices[pose.poly_start[p]:pose.poly_start[p + 1]]]
        a, b = v, np.roll(v, -1, axis=0)
        # Crossings of the ray to +x from each pixel centre with each edge.
        ay, by = a[:, 1][None, :], b[:, 1][None, :]
        straddle = (ay > py[:, None]) != (by > py[:, None])
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (py[:, None] - ay) / (by - ay)
            x_cross = a[:, 0][None, :] + t * (b[:, 0] - a[:, 0])[None, :]
        inside = (np.sum(straddle & (x_cross > px[:, None]), axis=1) % 2) == 1
        # ... and not within a thousandth of a pixel of an edge, where the tie rule decides.
        d = b - a
        length2 = np.maximum((d ** 2).sum(axis=1), 1e-300)
        u = np.clip(((px[:, None] - a[:, 0]) * d[:, 0] + (py[:, None] - a[:, 1]) * d[:, 1]) / length2, 0, 1)
        dist = np.hypot(a[:, 0] + u * d[:, 0] - px[:, None], a[:, 1] + u * d[:, 1] - py[:, None])
        found |= inside & (dist.min(axis=1) > 1e-3)
    return found


def defects(pose, colors, renderer, *, poly_filter=None) -> list[str]:
    """Hole pixels inside some polygon's projection, for every view."""
    found = []
    verts, start = pose.poly_vertices, pose.poly_start
    if poly_filter is not None:  # render only some polygons (the control)
        keep = [p for p in range(len(start) - 1) if poly_filter(p)]
        verts = np.concatenate([pose.poly_vertices[start[p]:start[p + 1]] for p in keep])
        start = np.concatenate([[0], np.cumsum([start[p + 1] - start[p] for p in keep])])
        colors = colors[keep]
    for k, camera in enumerate(_cameras()):
        _, ids = renderer.render(pose.points, pose.normals, verts, start, colors, camera, ids=True)
        pixels = np.argwhere(holes(ids))
        if len(pixels):
            bad = pixels[inside_some_polygon(pose, camera, pixels)]
            if len(bad):
                found.append(f"view {k}: {len(bad)} pixels, e.g. (row, col) {tuple(bad[0])}")
    return found


def _poses(scene):
    """(label, [(object, axis, position)]) for every named position of every
    axis, one axis at a time, then whole-hand poses."""
    for o in scene.objects:
        for a in o.axes:
            for name in a.positions:
                yield f"{o.name} {a.number} {name}", [(o.name, a.number, name)]
    fingers = [f"{d}{k}" for d in FINGERS for k in (1, 2, 3)]
    yield "all fingers CLOSED", [(n, 1, "CLOSED") for n in fingers]
    yield "a fist", [(n, 1, "CLOSED") for n in PARTS]
    yield "all SPREAD", [(f"{d}1", 2, "SPREAD") for d in DIGITS]
    yield "spread and closed", ([(f"{d}1", 2, "SPREAD") for d in DIGITS] + [(n, 1, "CLOSED") for n in PARTS])
    yield "a fist, palm up", [("PALM", 1, "UP")] + [(n, 1, "CLOSED") for n in PARTS]


def test_no_holes_at_any_named_position(scene):
    renderer = Renderer()
    colors = np.tile([0.93, 0.75, 0.63], (len(rest(scene).pose().poly_start) - 1, 1))
    problems = []
    count = 0
    for label, changes in _poses(scene):
        rest(scene)
        for name, axis, position in changes:
            scene.position(name, axis, position)
        count += 1
        problems += [f"{label}: {p}" for p in defects(scene.pose(), colors, renderer)]
    rest(scene)
    assert count > 40
    assert not problems, "\n".join(problems)


def test_the_palm_cups(scene):
    rest(scene)
    flat = scene.pose().points.copy()
    palm = scene.get("PALM")
    scene.set_shape("PALM", "CUPPED", 1.0)
    try:
        cupped = scene.pose()
        moved = cupped.points - flat
        own = moved[palm.first:palm.first + palm.count]
        # Between the wrist and the knuckles the sides of the palm come down
        # toward the palm side (−z); its middle stays.
        at = flat[palm.first:palm.first + palm.count]
        body = (at[:, 1] > 1.0) & (at[:, 1] < 6.0)
        down = own[body & (np.abs(at[:, 0] - 0.4) > 2.5), 2]
        assert len(down) >= 12 and np.all(down < -0.15) and down.mean() < -0.5
        assert np.all(np.abs(own[body & (np.abs(at[:, 0] - 0.4) < 0.5)]) < 0.1)
        assert np.all(moved[palm.first + palm.count:] == 0)  # the digits' own points stay
        # No holes, cupped and in a fist.
        renderer = Renderer()
        colors = np.tile([0.93, 0.75, 0.63], (len(cupped.poly_start) - 1, 1))
        problems = defects(cupped, colors, renderer)
        for name in PARTS:
            scene.position(name, 1, "CLOSED")
        problems += defects(scene.pose(), colors, renderer)
        assert not problems, problems
    finally:
        scene.set_shape("PALM", "CUPPED", 0.0)
        rest(scene)


def test_the_hole_test_finds_a_window_cut_through_the_palm(scene):
    pose = rest(scene).pose()
    colors = np.tile([0.93, 0.75, 0.63], (len(pose.poly_start) - 1, 1))
    palm = scene.get("PALM")

    def centroid(p):
        return pose.points[pose.poly_vertices[pose.poly_start[p]:pose.poly_start[p + 1]]].mean(axis=0)

    # Leave out the palm's polygons, back and front, over a patch in the middle.
    window = {p for p in range(palm.polygons.start, palm.polygons.stop)
              if np.hypot(*(centroid(p)[:2] - (0.5, 6.5))) < 1.6}
    assert len(window) >= 4
    found = defects(pose, colors, Renderer(), poly_filter=lambda p: p not in window)
    assert any(f.startswith("view 0:") for f in found)  # seen from the back of the hand
    assert any(f.startswith("view 1:") for f in found)  # and from the palm


# ---------------------------------------------------------------- Figure 2

class _Frames:
    def __init__(self):
        self.frames = []

    def frame(self, frame):
        self.frames.append(frame.to_json())


def _run(path: Path) -> list[dict]:
    sink = _Frames()
    VM(sink=sink, teletype=lambda line: None).run_program(compile_file(path).instructions(), path)
    return sink.frames


@pytest.fixture(scope="module")
def figure2() -> list[dict]:
    return _run(FIGURE2)


def _changes(frames, name, axis=1):
    angles = np.array([0.0] + [f["objects"][name]["angles"][str(axis)] for f in frames])
    return np.diff(angles)


def _runs(changes):
    """(first frame, last frame) of each stretch of frames with changes (frames from 1)."""
    moving = np.abs(changes) > 1e-12
    out, start = [], None
    for i, m in enumerate(moving, start=1):
        if m and start is None:
            start = i
        if not m and start is not None:
            out.append((start, i - 1))
            start = None
    if start is not None:
        out.append((start, len(changes)))
    return out


def test_figure2_closes_and_opens_at_the_sine_rate(scene, figure2):
    assert len(figure2) == 61
    for name in PARTS:
        changes = _changes(figure2, name)
        runs = _runs(changes)
        assert len(runs) == 2, (name, runs)  # it closes, and then it opens
        closed = scene.get(name).axes[0].positions["CLOSED"]
        for (first, last), total in zip(runs, (closed, -closed)):
            n = last - first + 1
            assert n >= 10
            assert np.allclose(changes[first - 1:last], SINE.changes(total, n), rtol=0, atol=1e-9), name
        assert abs(figure2[-1]["objects"][name]["angles"]["1"]) < 1e-9  # open again at the end


def test_figure2_fans_out(figure2):
    # Each finger starts a little after the one before it, closing and opening.
    starts = [[run[0] for run in _runs(_changes(figure2, f"{d}1"))] for d in FINGERS]
    for phase in (0, 1):
        firsts = [s[phase] for s in starts]
        assert all(a < b for a, b in zip(firsts, firsts[1:])), firsts
    # The three parts of a finger move together.
    for d in FINGERS:
        assert _runs(_changes(figure2, f"{d}1")) == _runs(_changes(figure2, f"{d}3"))


def _panels(sheet: np.ndarray, paper=(24, 24, 24)) -> list[np.ndarray]:
    """The pictures of a contact sheet: the rectangles that are not the sheet's
    own colour and are taller than its labels."""
    ink = np.any(sheet != paper, axis=2)
    panels = []
    for r0, r1 in _spans(ink.any(axis=1)):
        if r1 - r0 < 60:  # a row of labels
            continue
        for c0, c1 in _spans(ink[r0:r1].any(axis=0)):
            panels.append(sheet[r0:r1, c0:c1])
    return panels


def _spans(flags):
    out, start = [], None
    for i, f in enumerate(list(flags) + [False]):
        if f and start is None:
            start = i
        elif not f and start is not None:
            out.append((start, i))
            start = None
    return out


def _drawn(picture: np.ndarray) -> float:
    """The fraction of a picture that is not its background (the corner's colour)."""
    return float(np.any(picture != picture[0, 0], axis=2).mean())


def test_figure2_contact_sheet(tmp_path):
    r = run_mopc("contact", FIGURE2, "--frames", "11", "-o", tmp_path / "figure2.png")
    assert r.returncode == 0, r.stderr
    panels = _panels(np.asarray(Image.open(tmp_path / "figure2.png").convert("RGB")))
    assert len(panels) == 11
    assert all(p.shape == (240, 320, 3) for p in panels)
    covered = [_drawn(p) for p in panels]
    assert all(c > 0.05 for c in covered), covered
    # The hand closes and opens: the middle of the sequence covers less than its ends.
    assert covered[5] < 0.85 * covered[0] and covered[5] < 0.85 * covered[10]


def test_figure2_and_the_minute_film_check_clean():
    for program in (FIGURE2, MINUTE):
        r = run_mopc("check", program)
        assert r.returncode == 0 and r.stderr == f"{program}: no problems\n", r.stderr


# ---------------------------------------------------------------- the minute film

@pytest.fixture(scope="module")
def minute_motion() -> list[str]:
    r = run_mopc("compile", MINUTE, "--emit", "motion", "-o", "-", cwd=EXAMPLES)
    assert r.returncode == 0, r.stderr
    return r.stdout.splitlines()


def _by_frame(lines):
    """The instructions before each DISPLAY: frame 1's, frame 2's, …"""
    frames, current = [], []
    for line in lines:
        if line == "DISPLAY":
            frames.append(current)
            current = []
        else:
            current.append(line)
    return frames


def test_the_minute_film_is_a_minute_of_some_13000_instructions(minute_motion):
    assert sum(1 for line in minute_motion if line == "DISPLAY") == 1440
    assert 8000 <= len(minute_motion) <= 30000
    source = [line for line in MINUTE.read_text(encoding="utf-8").splitlines()]
    assert 60 <= len(source) <= 125  # the paper's page and a half


def test_the_minute_film_moves_the_camera_and_overlaps_motions(minute_motion):
    frames = _by_frame(minute_motion)
    camera_frames = [i for i, f in enumerate(frames, start=1) if any(x.startswith("CAMERA") for x in f)]
    assert len(camera_frames) > 1
    # The fingers close while the hand turns.
    together = [i for i, f in enumerate(frames, start=1)
                if any(x.startswith("ROTATE PALM 1 ") for x in f)
                and any(re.match(r"ROTATE (INDEX|MIDDLE|RING|LITTLE)[123] 1 ", x) for x in f)]
    assert len(together) > 24


def test_the_minute_film_uses_the_rates_routines_and_the_papers_call():
    text = MINUTE.read_text(encoding="utf-8")
    for word in ("SINE", "SLOWIN", "SLOWOUT", "TABLE", "ROTFIN(A, B, C, D)", "ROTFIN 45, 45, 50, 60",
                 "FIRST + 48, LAST WAVE", 'SHAPE "PALM", "CUPPED"'):
        assert word in text, word


def test_the_palm_cups_in_each_fist_of_the_minute_film(minute_motion):
    weights = {}
    for frame, lines in enumerate(_by_frame(minute_motion), start=1):
        for line in lines:
            if line.startswith("SHAPE PALM CUPPED "):
                weights[frame] = float(line.split()[-1])
    # Cupped fully at the end of each fist (frames 216-312 and 1201-1272),
    # flat again when the fan that follows it has opened the hand.
    assert weights[312] == 1.0 and weights[1272] == 1.0
    assert weights[max(f for f in weights if f < 1201)] == 0.0 and weights[max(weights)] == 0.0
    assert all(0.0 <= w <= 1.0 for w in weights.values())


def test_the_minute_film_renders(tmp_path):
    out = tmp_path / "frames"
    r = run_mopc("run", MINUTE, "--frames", "600:603", "--size", "96x72", "-o", f"{out}/")
    assert r.returncode == 0, r.stderr
    names = sorted(p.name for p in out.glob("frame_*"))
    assert names == [f"frame_{n:04d}.png" for n in range(600, 604)]
    pictures = [np.asarray(Image.open(out / n).convert("RGB")) for n in names]
    assert all(p.shape == (72, 96, 3) for p in pictures)
    assert all(_drawn(p) > 0.03 for p in pictures)
    assert not np.array_equal(pictures[0], pictures[-1])  # it moves


def test_the_minute_film_state_dump(tmp_path):
    dump = tmp_path / "state.jsonl"
    r = run_mopc("run", MINUTE, "--frames", "1:2", "--dump-state", dump)
    assert r.returncode == 0, r.stderr
    first = json.loads(dump.read_text().splitlines()[0])
    assert set(first["objects"]) == {"PALM", *PARTS}


def test_docs_name_the_palm_axes_and_positions_as_the_hand_has_them():
    text = (ROOT / "docs" / "bodies.md").read_text(encoding="utf-8")
    rows = re.findall(r"^\| (\d) \| [^|]+ \| (.+) \|$", text, re.M)
    documented = {int(k): {name: float(v.replace("−", "-")) for name, v in re.findall(r"`(\w+)`=(−?\d+)", cells)}
                  for k, cells in rows}
    scene = Scene()
    scene.load_body(HAND)
    assert documented == {a.number: a.positions for a in scene.get("PALM").axes}
