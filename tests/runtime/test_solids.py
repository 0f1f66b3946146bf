"""Closed surfaces and their back faces: which polygon tables enclose a solid
(runtime/solids.py), and that leaving out the back faces of a closed surface
never changes a picture — outward or inward, turned every way, with the eye
inside it, and on the paper's hand."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mop.runtime._raster import ffi, lib
from mop.runtime.camera import Camera
from mop.runtime.raster import Renderer
from mop.runtime.scene import Scene
from mop.runtime.solids import closed_surfaces

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

# A unit cube, every face listed counter-clockwise seen from outside.
CUBE_POINTS = np.array([(x, y, z) for z in (0, 1) for y in (0, 1) for x in (0, 1)], dtype=float) - 0.5
CUBE_FACES = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]


def table(polygons):
    verts = np.array([i for poly in polygons for i in poly], dtype=np.int32)
    starts = np.cumsum([0] + [len(poly) for poly in polygons]).astype(np.int32)
    return verts, starts


def solids_of(polygons, n_points):
    verts, starts = table(polygons)
    solid, n = closed_surfaces(verts, starts, n_points)
    return solid.tolist(), n


def torus(rings: int, sides: int, major: float = 3.0, minor: float = 1.0):
    points, faces = [], []
    for i in range(rings):
        u = 2 * math.pi * i / rings
        for j in range(sides):
            v = 2 * math.pi * j / sides
            r = major + minor * math.cos(v)
            points.append((r * math.cos(u), r * math.sin(u), minor * math.sin(v)))
    for i in range(rings):
        for j in range(sides):
            a, b = i * sides + j, ((i + 1) % rings) * sides + j
            c, d = ((i + 1) % rings) * sides + (j + 1) % sides, i * sides + (j + 1) % sides
            faces += [[a, b, c], [a, c, d]]
    return np.array(points), faces


def rotation(ax: float, ay: float) -> np.ndarray:
    a, b = math.radians(ax), math.radians(ay)
    rx = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    ry = np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]])
    return ry @ rx


def camera(eye=(0.0, -9.0, 4.0), center=(0.0, 0.0, 0.0), size=(96, 72), near=0.5, far=40.0) -> Camera:
    return Camera(eye=eye, center=center, up=(0.0, 0.0, 1.0), fov=40.0, near=near, far=far,
                  width=size[0], height=size[1])


def normals_of(points, polygons):
    n = np.zeros_like(points)
    for poly in polygons:
        q = points[poly]
        n[poly] += np.cross(q - q.mean(axis=0), np.roll(q, -1, axis=0) - q.mean(axis=0)).sum(axis=0)
    length = np.linalg.norm(n, axis=1)
    length[length == 0] = 1.0
    return n / length[:, None]


def both_ways(points, polygons, cam, **kw):
    """The picture and id buffer with back faces left out and with every face drawn."""
    verts, starts = table(polygons)
    colors = np.random.default_rng(3).uniform(0.3, 1.0, (len(polygons), 3))
    normals = normals_of(points, polygons)
    culled = Renderer().render(points, normals, verts, starts, colors, cam, ids=True, cull=True, **kw)
    whole = Renderer().render(points, normals, verts, starts, colors, cam, ids=True, cull=False, **kw)
    return culled, whole


def assert_same_pictures(points, polygons, cam, **kw):
    (rgb_c, ids_c), (rgb_w, ids_w) = both_ways(points, polygons, cam, **kw)
    np.testing.assert_array_equal(ids_c, ids_w)
    np.testing.assert_array_equal(rgb_c, rgb_w)
    return ids_w


# ---------------------------------------------------------------- which tables are closed


def test_a_cube_is_one_closed_surface_either_way_round():
    assert solids_of(CUBE_FACES, 8) == ([0] * 6, 1)
    assert solids_of([face[::-1] for face in CUBE_FACES], 8) == ([0] * 6, 1)


def test_a_torus_is_closed_and_two_cubes_are_two_surfaces_numbered_in_order():
    points, faces = torus(8, 6)
    assert solids_of(faces, len(points)) == ([0] * len(faces), 1)
    second = [[i + 8 for i in face] for face in CUBE_FACES]
    assert solids_of(CUBE_FACES + second, 16) == ([0] * 6 + [1] * 6, 2)
    assert solids_of(second + CUBE_FACES, 16) == ([0] * 6 + [1] * 6, 2)


@pytest.mark.parametrize("faces, why", [
    (CUBE_FACES[1:], "a missing face leaves a border"),
    ([CUBE_FACES[0][::-1]] + CUBE_FACES[1:], "one face the wrong way round"),
    (CUBE_FACES + [CUBE_FACES[2]], "a face listed twice shares its edges three ways"),
    ([[0, 2, 3, 3, 1]] + CUBE_FACES[1:], "a face naming a point twice"),
    ([[0, 2, 3, 1], [1, 0]] + CUBE_FACES[1:], "a two-corner polygon glued to an edge"),
])
def test_a_table_that_is_not_closed_and_consistently_oriented_has_no_surface(faces, why):
    solid, n = solids_of(faces, 8)
    assert n == 0 and solid == [-1] * len(faces), why


def test_only_the_closed_piece_of_a_scene_is_a_surface():
    flap = [[8, 9, 10]]
    lidless = [[i + 11 for i in face] for face in CUBE_FACES[1:]]
    solid, n = solids_of(CUBE_FACES + flap + lidless, 19)
    assert n == 1 and solid == [0] * 6 + [-1] + [-1] * 5


def test_no_polygons_and_empty_polygons():
    assert closed_surfaces(np.zeros(0, np.int32), np.zeros(1, np.int32), 0)[1] == 0
    verts, starts = table([[], *CUBE_FACES])
    solid, n = closed_surfaces(verts, starts, 8)
    assert n == 1 and solid.tolist() == [-1] + [0] * 6


# ---------------------------------------------------------------- the same pictures


@settings(max_examples=25)
@given(st.floats(-180, 180), st.floats(-180, 180), st.booleans())
def test_leaving_out_back_faces_never_changes_a_torus_picture(ax, ay, inside_out):
    points, faces = torus(24, 12)
    if inside_out:
        faces = [face[::-1] for face in faces]
    posed = points @ rotation(ax, ay).T
    ids = assert_same_pictures(posed, faces, camera())
    assert (ids >= 0).sum() > 500


@pytest.mark.parametrize("shading", ["SMOOTH", "FLAT"])
def test_a_cube_inside_out_or_not_gives_the_same_picture(shading):
    for faces in (CUBE_FACES, [face[::-1] for face in CUBE_FACES]):
        posed = (CUBE_POINTS * 3.0) @ rotation(25, 40).T
        ids = assert_same_pictures(posed, faces, camera(), shading=shading)
        assert len(set(ids[ids >= 0].tolist())) == 3   # three faces of a cube show


def test_with_the_eye_inside_a_closed_surface_its_inside_is_drawn():
    # The near plane cuts the cube open: every face seen is a back face.
    ids = assert_same_pictures(CUBE_POINTS * 10.0, CUBE_FACES, camera(eye=(0.0, -1.0, 0.5)))
    assert (ids >= 0).all()


def test_the_near_plane_cutting_a_torus_shows_its_inside():
    points, faces = torus(24, 12)
    ids = assert_same_pictures(points, faces, camera(eye=(3.0, -0.6, 0.2), center=(3.0, 3.0, 0.0), near=0.3))
    assert (ids >= 0).mean() > 0.9


def test_the_paper_hand_is_the_same_with_its_back_faces_left_out():
    scene = Scene()
    scene.load_body(EXAMPLES / "hand.body")
    pose = scene.pose()
    assert closed_surfaces(pose.poly_vertices, pose.poly_start, len(pose.points))[1] == 1
    lo, hi = scene.bounds()
    centre, size = (lo + hi) / 2, float(np.linalg.norm(hi - lo))
    rng = np.random.default_rng(1972)
    for eye in rng.normal(size=(6, 3)):
        cam = camera(eye=tuple(centre + 1.6 * size * eye / np.linalg.norm(eye)), center=tuple(centre),
                     size=(160, 120), near=0.05 * size, far=5 * size)
        colors = np.full((len(pose.poly_start) - 1, 3), 0.8)
        culled = Renderer().render(pose.points, pose.normals, pose.poly_vertices, pose.poly_start, colors,
                                   cam, ids=True, cull=True)
        whole = Renderer().render(pose.points, pose.normals, pose.poly_vertices, pose.poly_start, colors,
                                  cam, ids=True, cull=False)
        np.testing.assert_array_equal(culled[1], whole[1])
        np.testing.assert_array_equal(culled[0], whole[0])


def test_wire_draws_every_edge_of_a_closed_surface():
    (rgb_c, _), (rgb_w, _) = both_ways(CUBE_POINTS * 3.0, CUBE_FACES, camera(), shading="WIRE")
    np.testing.assert_array_equal(rgb_c, rgb_w)


# ---------------------------------------------------------------- the table matters


def test_an_open_box_marked_closed_by_mistake_loses_its_inside():
    """The C side trusts poly_solid; this is why solids.py insists on closure.
    Seen from above, an open box shows the inside of its floor, a back face.
    Marked as one surface with a big closed cube off to the side (whose volume
    says which way is out), the floor is left out."""
    box = [face for face in CUBE_FACES if face != [4, 5, 7, 6]]   # no lid
    big = [[i + 8 for i in face] for face in CUBE_FACES]
    points = np.r_[CUBE_POINTS * 4.0, CUBE_POINTS * 6.0 + (14.0, 0.0, 0.0)]
    faces = box + big
    cam = camera(eye=(0.5, -0.5, 12.0), center=(0.0, 0.0, 0.0))
    verts, starts = table(faces)
    solid, n = closed_surfaces(verts, starts, len(points))
    assert n == 1 and solid.tolist() == [-1] * 5 + [0] * 6
    (_, ids_c), (_, ids_w) = both_ways(points, faces, cam)
    np.testing.assert_array_equal(ids_c, ids_w)
    floor = faces.index([0, 2, 3, 1])
    assert (ids_w == floor).sum() > 200

    wrong = np.zeros(len(faces), dtype=np.int32)
    canvas, mesh, view, workspace = direct_call(points, normals_of(points, faces), verts, starts, cam, wrong)
    assert lib.mop_render(canvas.struct[0], mesh.struct, view, workspace.struct[0]) == lib.MOP_OK
    # From above, everything that showed was an inside: a back face.
    assert (ids_w >= 0).sum() > 1000 and (canvas.ids == -1).all()


class _Kept:
    def __init__(self, struct, *keep):
        self.struct, self.keep = struct, keep


def direct_call(points, normals, verts, starts, cam, solid):
    """mop_render's arguments built by hand, with a poly_solid of our choosing."""
    from mop.runtime.raster import _clip_from_world

    points = np.ascontiguousarray(points, dtype=float)
    normals = np.ascontiguousarray(normals, dtype=float)
    colors = np.ones((len(starts) - 1, 3))
    keep = [ffi.from_buffer("double[]", points), ffi.from_buffer("double[]", normals),
            ffi.from_buffer("int32_t[]", verts), ffi.from_buffer("int32_t[]", starts),
            ffi.from_buffer("double[]", colors), ffi.from_buffer("int32_t[]", solid)]
    mesh = ffi.new("mop_mesh *")
    mesh.points, mesh.normals, mesh.poly_vertices, mesh.poly_start, mesh.poly_colors, mesh.poly_solid = keep
    mesh.n_points, mesh.n_corners, mesh.n_polys = len(points), len(verts), len(starts) - 1
    mesh.n_solids = int(solid.max()) + 1
    view = ffi.new("mop_view *")
    view.clip_from_world = _clip_from_world(cam)
    view.eye = list(cam.eye)
    light = np.subtract(cam.eye, cam.center)
    view.light = list(light / np.linalg.norm(light))
    view.ambient, view.intensity, view.shading = 0.2, 0.8, lib.MOP_SMOOTH
    rgb = np.zeros((cam.height, cam.width, 3), dtype=np.uint8)
    ids = np.zeros((cam.height, cam.width), dtype=np.int32)
    canvas = ffi.new("mop_canvas *")
    image, id_cdata = ffi.from_buffer("uint8_t[]", rgb), ffi.from_buffer("int32_t[]", ids)
    canvas.rgb, canvas.ids, canvas.rgb_size, canvas.ids_size = image, id_cdata, rgb.nbytes, ids.size
    canvas.width, canvas.height, canvas.stride = cam.width, cam.height, cam.width
    size = lib.mop_workspace_size(len(points), len(verts), len(starts) - 1, 4, mesh.n_solids,
                                  cam.width, cam.height)
    scratch = np.empty(size, dtype=np.uint8)
    ws = ffi.new("mop_workspace *")
    ws.base, ws.size = ffi.from_buffer(scratch, require_writable=True), size
    kept_canvas = _Kept(canvas, image, id_cdata, rgb)
    kept_canvas.ids = ids
    return kept_canvas, _Kept(mesh, *keep), view, _Kept(ws, scratch)


def bumpy_sphere(rng: np.random.Generator, rings: int, sides: int, bump: float):
    """A closed UV sphere of quads (triangles at the poles) with every point
    pushed in or out at random: non-planar quads, still a surface that does
    not pass through itself."""
    points = [(0.0, 0.0, 1.0)]
    for i in range(1, rings):
        t = math.pi * i / rings
        for j in range(sides):
            u = 2 * math.pi * j / sides
            points.append((math.sin(t) * math.cos(u), math.sin(t) * math.sin(u), math.cos(t)))
    points.append((0.0, 0.0, -1.0))
    points = np.array(points) * (1.0 + bump * rng.uniform(-1, 1, (len(points), 1)))
    ring = lambda i, j: 1 + (i - 1) * sides + j % sides   # noqa: E731
    faces = [[0, ring(1, j), ring(1, j + 1)] for j in range(sides)]
    for i in range(1, rings - 1):
        faces += [[ring(i, j), ring(i + 1, j), ring(i + 1, j + 1), ring(i, j + 1)] for j in range(sides)]
    south = len(points) - 1
    faces += [[south, ring(rings - 1, j + 1), ring(rings - 1, j)] for j in range(sides)]
    return points, faces


@settings(max_examples=40)
@given(st.integers(0, 2**32 - 1), st.floats(1.2, 8.0), st.floats(-180, 180), st.floats(-80, 80))
def test_bumpy_spheres_from_near_and_far_are_the_same_with_back_faces_left_out(seed, distance, yaw, pitch):
    rng = np.random.default_rng(seed)
    points, faces = bumpy_sphere(rng, 10, 14, 0.08)
    y, p = math.radians(yaw), math.radians(pitch)
    eye = distance * np.array([math.cos(p) * math.cos(y), math.cos(p) * math.sin(y), math.sin(p)])
    verts, starts = table(faces)
    assert closed_surfaces(verts, starts, len(points))[1] == 1
    assert_same_pictures(points, faces, camera(eye=tuple(eye), near=0.3))
