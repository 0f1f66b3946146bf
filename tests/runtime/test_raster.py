"""The C scan-line renderer: exact pixels on small cases, agreement with an
independent numpy z-buffer on the paper's flaps and on random scenes, and
garbage in (random, degenerate, non-finite, absurd) never crashing."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mop.runtime import raster
from mop.runtime._raster import ffi, lib
from mop.runtime.camera import Camera
from mop.runtime.errors import MopError
from mop.runtime.raster import Renderer

# ---------------------------------------------------------------- helpers


def screen_camera(width: int = 32, height: int = 24, **kw) -> Camera:
    """A camera on +z looking at the origin, for scenes placed in screen space."""
    base = dict(eye=(0.0, 0.0, 5.0), center=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov=60.0,
                near=1.0, far=20.0, width=width, height=height)
    return Camera(**{**base, **kw})


def clip_matrix(camera: Camera) -> np.ndarray:
    return camera.projection_matrix() @ camera.view_matrix()


def unproject(camera: Camera, sx: float, sy: float, z: float) -> np.ndarray:
    """The world point that lands on screen (sx, sy) at NDC depth z."""
    ndc = np.array([2.0 * sx / camera.width - 1.0, 1.0 - 2.0 * sy / camera.height, z, 1.0])
    h = np.linalg.solve(clip_matrix(camera), ndc)
    return h[:3] / h[3]


def project(camera: Camera, points: np.ndarray) -> np.ndarray:
    """(n, 3) screen x, y and NDC depth of points in front of the near plane."""
    h = np.c_[points, np.ones(len(points))] @ clip_matrix(camera).T
    assert (h[:, 2] >= -h[:, 3]).all() and (h[:, 3] > 0).all(), "reference needs points in front"
    ndc = h[:, :3] / h[:, 3:]
    return np.c_[(ndc[:, 0] + 1) / 2 * camera.width, (1 - ndc[:, 1]) / 2 * camera.height, ndc[:, 2]]


def table(polygons: list[list[int]]) -> tuple[np.ndarray, np.ndarray]:
    verts = np.array([i for poly in polygons for i in poly], dtype=np.int32)
    starts = np.cumsum([0] + [len(poly) for poly in polygons]).astype(np.int32)
    return verts, starts


def separate(polygons: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points and polygon table for polygons that share no points."""
    points = np.concatenate(polygons)
    sizes = [len(p) for p in polygons]
    verts = np.arange(points.shape[0], dtype=np.int32)
    starts = np.cumsum([0] + sizes).astype(np.int32)
    return points, verts, starts


def vertex_normals(points: np.ndarray, verts: np.ndarray, starts: np.ndarray) -> np.ndarray:
    normals = np.zeros_like(points)
    for p in range(len(starts) - 1):
        idx = verts[starts[p]:starts[p + 1]]
        q = points[idx]
        n = np.cross(q - q.mean(axis=0), np.roll(q, -1, axis=0) - q.mean(axis=0)).sum(axis=0)
        normals[idx] += n
    lengths = np.linalg.norm(normals, axis=1)
    lengths[lengths == 0] = 1.0
    return normals / lengths[:, None]


def render(points, verts, starts, camera, *, colors=None, normals=None, renderer=None, **kw):
    points = np.asarray(points, dtype=float)
    n_polys = len(starts) - 1
    if colors is None:
        colors = np.ones((n_polys, 3))
    if normals is None:
        normals = vertex_normals(points, np.asarray(verts), np.asarray(starts))
    kw.setdefault("ids", True)
    return (renderer or Renderer()).render(points, normals, verts, starts, colors, camera, **kw)


def pixel_centres(camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    return np.meshgrid(np.arange(camera.width) + 0.5, np.arange(camera.height) + 0.5)


def inside_even_odd(corners: np.ndarray, xc: np.ndarray, yc: np.ndarray) -> np.ndarray:
    """Pixel centres inside a screen polygon: an odd number of its edges cross
    the centre's row at or left of the centre. An edge counts on a row when
    the row lies in [its lower y, its upper y): the top-left rule."""
    inside = np.zeros(xc.shape, dtype=bool)
    n = len(corners)
    for k in range(n):
        (xa, ya), (xb, yb) = corners[k, :2], corners[(k + 1) % n, :2]
        if ya == yb:
            continue
        spans = (np.minimum(ya, yb) <= yc) & (yc < np.maximum(ya, yb))
        x_cross = xb + (yc - yb) * (xa - xb) / (ya - yb)
        inside ^= spans & (x_cross <= xc)
    return inside


def reference_ids(camera: Camera, points: np.ndarray, polygons: list[list[int]]) -> np.ndarray:
    """A z-buffer, independent of the C code: centre-inside coverage and, per
    polygon, the plane through its projected corners (NDC depth is affine in
    screen space for a planar polygon). Ties go to the earlier polygon."""
    xc, yc = pixel_centres(camera)
    depth = np.full(xc.shape, np.inf)
    ids = np.full(xc.shape, -1, dtype=np.int32)
    screen = project(camera, points)
    for p, poly in enumerate(polygons):
        s = screen[poly]
        inside = inside_even_odd(s, xc, yc)
        if not inside.any():
            continue
        a = np.c_[s[:, 0], s[:, 1], np.ones(len(s))]
        plane, *_ = np.linalg.lstsq(a, s[:, 2], rcond=None)
        z = plane[0] * xc + plane[1] * yc + plane[2]
        win = inside & (z < depth) & (z <= 1.0)
        depth[win] = z[win]
        ids[win] = p
    return ids


def distance_to_edges(camera: Camera, points: np.ndarray, polygons: list[list[int]],
                      px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """Distance from each pixel centre (px, py) to the nearest projected edge."""
    screen = project(camera, points)[:, :2]
    a = np.array([screen[poly[k]] for poly in polygons for k in range(len(poly))])
    b = np.array([screen[poly[(k + 1) % len(poly)]] for poly in polygons for k in range(len(poly))])
    q = np.c_[px, py][:, None, :]
    d = b - a
    t = np.clip(((q - a) * d).sum(axis=2) / np.maximum((d * d).sum(axis=1), 1e-300), 0, 1)
    return np.linalg.norm(q - (a + t[..., None] * d), axis=2).min(axis=1)


def assert_agrees_with_zbuffer(camera, points, polygons, ids):
    ref = reference_ids(camera, points, polygons)
    covered = (ids >= 0) | (ref >= 0)
    wrong = ids != ref
    assert covered.sum() > 0
    assert wrong.sum() <= 0.005 * covered.sum(), f"{wrong.sum()} of {covered.sum()} covered pixels disagree"
    if wrong.any():
        rows, cols = np.nonzero(wrong)
        dist = distance_to_edges(camera, points, polygons, cols + 0.5, rows + 0.5)
        assert dist.max() <= 1.0, f"a disagreement {dist.max():.2f} px from every edge"


def square(camera, x0, y0, x1, y1, z) -> np.ndarray:
    return np.array([unproject(camera, x, y, z) for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))])


# ---------------------------------------------------------------- the module


def test_the_compiled_module_imports_and_its_abi_matches():
    assert lib.mop_abi_version() == raster.ABI_VERSION
    assert lib.MOP_RASTER_ABI_VERSION == raster.ABI_VERSION
    assert raster.MAX_SIZE == 16384
    assert ffi.string(lib.mop_status_text(lib.MOP_ERR_INDEX)) == b"a polygon refers to a point that does not exist"


def test_a_module_built_from_another_header_is_refused():
    from mop.runtime.cmodules import load

    with pytest.raises(ImportError, match=f"has ABI {raster.ABI_VERSION}, this wrapper needs 99: reinstall the project"):
        load("_raster", "renderer", "csrc/raster.c", 99, "mop_abi_version", "MOP_RASTER_ABI_VERSION")
    with pytest.raises(ImportError, match="mop.runtime._nothing is not built; reinstall the project"):
        load("_nothing", "nothing", "csrc/nothing.c", 1, "f", "C")


def test_workspace_size_rejects_negative_counts():
    assert lib.mop_workspace_size(-1, 0, 0, 0, 0, 1, 1) == 0
    assert lib.mop_workspace_size(10, 40, 10, 4, -1, 640, 480) == 0
    assert lib.mop_workspace_size(10, 40, 10, 4, 0, 640, 480) > 0


# ---------------------------------------------------------------- exact small cases


def test_a_nearer_square_hides_a_farther_one():
    cam = screen_camera(20, 16)
    near = square(cam, 2, 2, 10, 10, 0.2)
    far = square(cam, 6, 5, 14, 13, 0.5)
    for order in ((near, far), (far, near)):
        points, verts, starts = separate(list(order))
        _, ids = render(points, verts, starts, cam)
        first, second = (0, 1) if order[0] is near else (1, 0)
        expected = np.full((16, 20), -1)
        expected[5:13, 6:14] = second
        expected[2:10, 2:10] = first
        np.testing.assert_array_equal(ids, expected)


def test_interpenetrating_polygons_switch_at_the_crossing_column():
    cam = screen_camera(24, 12)
    flat_z, z_left, z_right = 0.515, 0.3, 0.7
    level = square(cam, 0.2, 1.2, 23.8, 10.8, flat_z)
    # Depth along x rises linearly from z_left at x = 0 to z_right at x = 24.
    slope = np.array([unproject(cam, x, y, z_left + (z_right - z_left) * x / 24)
                      for x, y in ((0.2, 1.2), (23.8, 1.2), (23.8, 10.8), (0.2, 10.8))])
    points, verts, starts = separate([level, slope])
    _, ids = render(points, verts, starts, cam)
    centres = np.arange(24) + 0.5
    sloped_nearer = z_left + (z_right - z_left) * centres / 24 < flat_z
    crossing = int(np.argmin(sloped_nearer))
    assert crossing == 13   # computed: 0.3 + 0.4·x/24 = 0.515 at x = 12.9
    for row in range(1, 11):
        np.testing.assert_array_equal(ids[row], np.where(sloped_nearer, 1, 0))
    assert (ids[0] == -1).all() and (ids[11] == -1).all()


@pytest.mark.parametrize("corners, split", [
    # The diagonal runs through pixel centres.
    ([(1.0, 1.0), (9.0, 1.0), (9.0, 9.0), (1.0, 9.0)], [[0, 1, 2], [0, 2, 3]]),
    ([(2.3, 1.7), (17.6, 3.1), (15.2, 14.9), (0.8, 11.4)], [[0, 1, 2], [0, 2, 3]]),
    # A horizontal seam along a row of pixel centres: the top-left rule gives it to the lower half.
    ([(10.0, 0.25), (19.25, 7.5), (10.0, 15.25), (0.75, 7.5)], [[0, 1, 3], [1, 2, 3]]),
])
def test_two_triangles_of_a_quad_cover_each_pixel_exactly_once(corners, split):
    cam = screen_camera(20, 16)
    points = np.array([unproject(cam, x, y, 0.4) for x, y in corners])
    _, ids = render(points, *table(split), cam)
    quad = inside_even_odd(np.array(corners), *pixel_centres(cam))
    np.testing.assert_array_equal(ids >= 0, quad)
    _, whole = render(points, *table([[0, 1, 2, 3]]), cam)
    np.testing.assert_array_equal(ids >= 0, whole >= 0)
    _, first = render(points, *table(split[:1]), cam)
    _, second = render(points, *table(split[1:]), cam)
    assert not ((first >= 0) & (second >= 0)).any(), "a pixel of the seam drawn twice"
    np.testing.assert_array_equal((first >= 0) | (second >= 0), quad)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_a_jittered_triangle_mesh_covers_its_pixels_exactly_once(seed):
    rng = np.random.default_rng(seed)
    cam = screen_camera(40, 30)
    nx, ny = 6, 5
    gx, gy = np.meshgrid(np.linspace(2, 38, nx), np.linspace(2, 28, ny))
    jitter = rng.uniform(-1.5, 1.5, size=(2, ny, nx))   # small enough that no quad folds
    jitter[:, [0, -1], :] = 0.0
    jitter[:, :, [0, -1]] = 0.0
    sx, sy = (gx + jitter[0]).ravel(), (gy + jitter[1]).ravel()
    depth = rng.uniform(0.2, 0.6, sx.size)    # not planar: each triangle is its own plane
    points = np.array([unproject(cam, x, y, z) for x, y, z in zip(sx, sy, depth)])
    triangles = []
    for j in range(ny - 1):
        for i in range(nx - 1):
            a, b, c, d = j * nx + i, j * nx + i + 1, (j + 1) * nx + i + 1, (j + 1) * nx + i
            triangles += [[a, b, c], [a, c, d]] if (i + j) % 2 else [[a, b, d], [b, c, d]]
    count = np.zeros((30, 40), dtype=int)
    renderer = Renderer()
    for tri in triangles:
        _, ids = render(points, *table([tri]), cam, renderer=renderer)
        count += ids >= 0
    hull = inside_even_odd(np.array([(2, 2), (38, 2), (38, 28), (2, 28)], float), *pixel_centres(cam))
    np.testing.assert_array_equal(count, hull.astype(int))


def test_a_polygon_crossing_the_near_plane_shows_its_visible_part():
    cam = Camera(eye=(0.0, 0.0, 0.0), center=(0.0, 1.0, 0.0), up=(0.0, 0.0, 1.0), fov=60.0,
                 near=0.5, far=50.0, width=64, height=48)
    # A wall at x = 0.2 from behind the eye (y = −2) to y = 5: the part nearer
    # than 0.5 is cut off by the near plane.
    wall = np.array([(0.2, -2.0, -0.5), (0.2, 5.0, -0.5), (0.2, 5.0, 0.5), (0.2, -2.0, 0.5)])
    _, ids = render(wall, *table([[0, 1, 2, 3]]), cam)
    # Independent expectation: cast a ray through each pixel centre.
    xc, yc = pixel_centres(cam)
    t = 1.0 / math.tan(math.radians(30.0))
    aspect = 64 / 48
    ray_x = (2 * xc / 64 - 1) * aspect / t     # eye space: right = +x world, forward = +y, up = +z
    ray_z = (1 - 2 * yc / 48) / t
    with np.errstate(divide="ignore"):
        s = 0.2 / ray_x                        # the ray (ray_x, 1, ray_z)·s meets x = 0.2
    hit_y, hit_z = s, s * ray_z
    expected = (ray_x > 0) & (hit_y >= 0.5) & (hit_y <= 5.0) & (np.abs(hit_z) <= 0.5)
    wrong = (ids >= 0) != expected
    assert expected.sum() > 200
    assert wrong.sum() <= 0.01 * expected.sum()
    # The near cut is the right end of the wall's picture, where the wall's
    # x/depth = 0.2/0.5 projects; it runs the full height of the picture.
    near_column = ((0.2 / 0.5) * t / aspect + 1) / 2 * 64
    assert not (ids[:, int(near_column) + 1:] >= 0).any()
    assert (ids[:, int(near_column) - 1] == 0).all()
    assert (ids[24, 35:int(near_column)] == 0).all()


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_a_strip_of_triangles_that_all_start_on_one_row_covers_its_outline_exactly(seed):
    # Some 150 edges join the active edge list on row 2, listed in a random
    # order: far more than the insertion sort of short lists handles, so
    # they go through the merge sort.  Coverage must still be exact.
    rng = np.random.default_rng(seed)
    cam = screen_camera(400, 24)
    n = 80
    top = np.c_[np.linspace(4, 396, n) + rng.uniform(-1, 1, n), rng.uniform(1.6, 2.5, n)]
    bottom = np.c_[np.linspace(4, 396, n) + rng.uniform(-1, 1, n), rng.uniform(19.5, 21.5, n)]
    corners = np.r_[top, bottom]
    points = np.array([unproject(cam, x, y, z) for (x, y), z in zip(corners, rng.uniform(0.2, 0.6, 2 * n))])
    triangles = [t for i in range(n - 1) for t in ([i, i + 1, n + i], [i + 1, n + i + 1, n + i])]
    order = rng.permutation(len(triangles))
    triangles = [triangles[k] for k in order]
    _, ids = render(points, *table(triangles), cam)
    outline = np.r_[top, bottom[::-1]]
    np.testing.assert_array_equal(ids >= 0, inside_even_odd(outline, *pixel_centres(cam)))
    assert_agrees_with_zbuffer(cam, points, triangles, ids)


def test_a_floor_from_behind_the_eye_mixes_clipped_and_unclipped_polygons_on_the_same_rows():
    # The edge table is counted in one pass and filled in a second; polygons
    # cut by the near plane are counted from their clipped outline, the
    # others from their corners' rows.  A floor of quads running from behind
    # the eye to the distance has both kinds on the same rows.
    cam = Camera(eye=(0.0, 0.0, 1.0), center=(0.0, 5.0, 0.6), up=(0.0, 0.0, 1.0), fov=60.0,
                 near=0.3, far=100.0, width=96, height=64)
    xs, ys = np.linspace(-12, 12, 25), np.linspace(-3, 30, 34)
    points = np.array([(x, y, 0.0) for y in ys for x in xs])
    quads = [[j * 25 + i, j * 25 + i + 1, (j + 1) * 25 + i + 1, (j + 1) * 25 + i]
             for j in range(33) for i in range(24)]
    rgb, ids = render(points, *table(quads), cam)
    _, ids_reversed = render(points, *table(quads[::-1]), cam)
    # The quads do not overlap, so each pixel shows the same one whatever
    # the order, and the floor fills the picture below its horizon.
    back = np.where(ids_reversed >= 0, len(quads) - 1 - ids_reversed, -1)
    np.testing.assert_array_equal(ids, back)
    assert (ids[40:] >= 0).all()
    assert (ids[:20] == -1).all()


def test_long_gouraud_spans_are_exact_interpolations_in_every_channel():
    # Spans hundreds of pixels long are painted sixteen pixels at a time:
    # every channel must still follow its own interpolation, without a seam.
    cam = screen_camera(640, 8)
    corners = np.array([(1.3, 0.7), (638.6, 0.7), (638.6, 7.4), (1.3, 7.4)])
    values = np.array([0.1, 0.95, 0.95, 0.1])
    points = np.array([unproject(cam, x, y, 0.4) for x, y in corners])
    color = (1.0, 0.5, 0.25)
    rgb, ids = render(points, *table([[0, 1, 2, 3]]), cam, normals=lit_normals(values, points, cam.eye),
                      colors=[color], light=LIGHT, ambient=0.0, intensity=1.0)
    cols = np.arange(math.ceil(1.3 - 0.5), math.ceil(638.6 - 0.5))
    expected = 0.1 + (cols + 0.5 - 1.3) / (638.6 - 1.3) * 0.85
    for row in range(1, 7):
        np.testing.assert_array_equal(np.flatnonzero(ids[row] == 0), cols)
        for channel, c in enumerate(color):
            got = rgb[row, cols, channel].astype(int)
            np.testing.assert_allclose(got, 255 * c * expected, atol=1.0)
            assert (np.diff(got) >= 0).all()


def test_polygons_behind_the_eye_or_off_screen_draw_nothing():
    cam = screen_camera(16, 12)
    off_screen = square(cam, 20, 2, 30, 10, 0.3)
    behind = np.array([(0.0, 0.0, 8.0), (1.0, 0.0, 8.0), (1.0, 1.0, 8.0)])
    beyond_far = np.array([(0.0, 0.0, -30.0), (1.0, 0.0, -30.0), (1.0, 1.0, -30.0)])
    straddling_behind = np.array([(-50.0, -50.0, 8.0), (50.0, -50.0, 8.0), (0.0, 50.0, 2.0)])
    points, verts, starts = separate([off_screen, behind, beyond_far])
    rgb, ids = render(points, verts, starts, cam, background=(0.2, 0.4, 0.6))
    assert (ids == -1).all()
    assert (rgb == [51, 102, 153]).all()
    _, ids = render(straddling_behind, *table([[0, 1, 2]]), cam)
    assert (ids == -1).all()   # the part in front of the near plane is above the picture


def test_the_far_plane_cuts_a_receding_polygon():
    cam = screen_camera(32, 8, far=6.0)
    # NDC depth rises along x from 0.2 to 1.2: the pixels beyond z = 1 (x > 25.6) are not drawn.
    quad = np.array([unproject(cam, x, y, 0.2 + x / 32) for x, y in ((0, 1), (32, 1), (32, 7), (0, 7))])
    _, ids = render(quad, *table([[0, 1, 2, 3]]), cam)
    expected = np.zeros((8, 32), dtype=bool)
    expected[1:7, :26] = True
    np.testing.assert_array_equal(ids >= 0, expected)


# ---------------------------------------------------------------- shading


LIGHT = np.array([0.0, 0.0, 1.0])


def lit_normals(values, points: np.ndarray, eye) -> np.ndarray:
    """Unit normals whose dot product with LIGHT is each value and which face
    the eye (so that two-sided lighting does not flip them)."""
    normals = []
    for v, p in zip(values, points):
        side = np.asarray(eye) - p
        side = side - (side @ LIGHT) * LIGHT
        side /= np.linalg.norm(side)
        normals.append(v * LIGHT + math.sqrt(1.0 - v * v) * side)
    normals = np.array(normals)
    assert ((normals * (np.asarray(eye) - points)).sum(axis=1) > 0).all()
    return normals


def test_gouraud_on_a_triangle_is_the_screen_space_interpolation_of_its_corners():
    cam = screen_camera(40, 30)
    corners = [(3.2, 2.6), (36.7, 8.1), (12.4, 27.3)]
    values = [0.2, 0.9, 0.55]
    points = np.array([unproject(cam, x, y, 0.4) for x, y in corners])
    rgb, ids = render(points, *table([[0, 1, 2]]), cam, normals=lit_normals(values, points, cam.eye),
                      colors=[(1.0, 0.5, 0.25)], light=LIGHT, ambient=0.0, intensity=1.0)
    xc, yc = pixel_centres(cam)
    (ax, ay), (bx, by), (cx, cy) = corners
    area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    wb = ((xc - ax) * (cy - ay) - (yc - ay) * (cx - ax)) / area
    wc = ((bx - ax) * (yc - ay) - (by - ay) * (xc - ax)) / area
    expected = (1 - wb - wc) * values[0] + wb * values[1] + wc * values[2]
    inside = ids == 0
    assert inside.sum() > 300
    for channel, color in enumerate((1.0, 0.5, 0.25)):
        got = rgb[..., channel][inside].astype(float)
        np.testing.assert_allclose(got, 255 * expected[inside] * color, atol=1.0)


def test_gouraud_interpolates_along_the_edges_then_linearly_along_each_span():
    cam = screen_camera(48, 24)
    corners = np.array([(2.5, 2.5), (45.5, 4.5), (40.5, 21.5), (6.5, 19.5)])
    values = np.array([0.1, 0.95, 0.3, 0.7])       # not affine: a triangle could not show this
    points = np.array([unproject(cam, x, y, 0.4) for x, y in corners])
    rgb, ids = render(points, *table([[0, 1, 2, 3]]), cam, normals=lit_normals(values, points, cam.eye),
                      light=LIGHT, ambient=0.0, intensity=1.0)

    def along(k0, k1, y):
        t = (y - corners[k0, 1]) / (corners[k1, 1] - corners[k0, 1])
        return corners[k0, 0] + t * (corners[k1, 0] - corners[k0, 0]), values[k0] + t * (values[k1] - values[k0])

    checked = 0
    for row in range(5, 19):               # rows crossed by the left (3–0) and right (1–2) edges only
        y = row + 0.5
        (xl, vl), (xr, vr) = along(3, 0, y), along(1, 2, y)
        cols = np.flatnonzero(ids[row] == 0)
        np.testing.assert_array_equal(cols, np.arange(math.ceil(xl - 0.5), math.ceil(xr - 0.5)))
        expected = vl + (cols + 0.5 - xl) / (xr - xl) * (vr - vl)
        np.testing.assert_allclose(rgb[row, cols, 0], 255 * expected, atol=1.0)
        checked += len(cols)
    assert checked > 400


def test_lighting_is_two_sided_and_defaults_to_a_headlight():
    cam = screen_camera(16, 12)
    quad = square(cam, 2, 2, 14, 10, 0.4)
    verts, starts = table([[0, 1, 2, 3]])
    toward = np.tile((0.0, 0.0, 1.0), (4, 1))
    front, _ = render(quad, verts, starts, cam, normals=toward, ambient=0.2, intensity=0.8)
    back, _ = render(quad, verts, starts, cam, normals=-toward, ambient=0.2, intensity=0.8)
    np.testing.assert_array_equal(front, back)
    # The headlight runs from the centre of interest to the eye: along +z here.
    assert (front[5, 5] == [255, 255, 255]).all()
    dim, _ = render(quad, verts, starts, cam, normals=toward, light=(1.0, 0.0, 0.0), ambient=0.2,
                    intensity=0.8, colors=[(0.5, 1.0, 1.0)])
    assert (dim[5, 5] == [26, 51, 51]).all()


def flaps(theta: float) -> np.ndarray:
    """The paper's two flaps: FLAP2 (points 4, 5 and two of FLAP1's) turned by
    theta degrees about the line through (1, 0, 1) with direction (0, −1, 0)."""
    points = np.array([(0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1), (2, 0, 1), (2, 1, 1)], dtype=float)
    t = math.radians(theta)
    u, origin = np.array([0.0, -1.0, 0.0]), np.array([1.0, 0.0, 1.0])
    for i in (4, 5):
        v = points[i] - origin
        points[i] = origin + v * math.cos(t) + np.cross(u, v) * math.sin(t) + u * (u @ v) * (1 - math.cos(t))
    return points


FLAP_POLYGONS = [[0, 1, 2, 3], [4, 5, 2, 1]]
FLAP_CAMERA = Camera(eye=(3.0, -3.0, 3.5), center=(1.0, 0.5, 1.0), up=(0.0, 0.0, 1.0), fov=40.0,
                     near=0.1, far=100.0, width=160, height=120)


def test_the_flaps_pose_as_the_design_says():
    np.testing.assert_allclose(flaps(90)[4], (1.0, 0.0, 2.0), atol=1e-12)


def test_flat_shading_gives_one_colour_per_polygon_from_its_newell_normal():
    points = flaps(60)
    rgb, ids = render(points, *table(FLAP_POLYGONS), FLAP_CAMERA, shading="FLAT",
                      colors=[(0.9, 0.8, 0.7), (0.5, 0.7, 0.9)], light=(0.0, 0.0, 1.0))
    for p in (0, 1):
        colours = np.unique(rgb[ids == p], axis=0)
        assert len(colours) == 1
    eye = np.array(FLAP_CAMERA.eye)
    for p, color in enumerate([(0.9, 0.8, 0.7), (0.5, 0.7, 0.9)]):
        q = points[FLAP_POLYGONS[p]]
        normal = sum(np.cross(q[k], q[(k + 1) % 4]) for k in range(4))
        normal /= np.linalg.norm(normal)
        if normal @ (eye - q.mean(axis=0)) < 0:
            normal = -normal
        expected = 255 * np.clip((0.2 + 0.8 * max(0.0, normal[2])) * np.array(color), 0, 1)
        np.testing.assert_allclose(rgb[ids == p][0], expected, atol=0.51)
    # FLAP1 faces the light; the eye sees FLAP2's side turned away from it.
    np.testing.assert_allclose(rgb[ids == 0][0], 255 * np.array([0.9, 0.8, 0.7]), atol=0.51)
    np.testing.assert_allclose(rgb[ids == 1][0], 255 * 0.2 * np.array([0.5, 0.7, 0.9]), atol=0.51)


def test_smooth_shading_of_the_flaps_varies_where_their_normals_differ():
    points = flaps(60)
    rgb, ids = render(points, *table(FLAP_POLYGONS), FLAP_CAMERA, light=(0.0, 0.0, 1.0))
    assert len(np.unique(rgb[ids == 1], axis=0)) > 10


def test_wire_draws_the_edges_only_in_the_object_colour():
    cam = screen_camera(40, 30)
    quad = square(cam, 5.3, 4.7, 33.6, 25.2, 0.4)
    rgb, ids = render(quad, *table([[0, 1, 2, 3]]), cam, shading="WIRE", colors=[(1.0, 0.5, 0.0)],
                      background=(0.0, 0.0, 0.2))
    drawn = ids == 0
    assert (rgb[drawn] == [255, 128, 0]).all()
    assert (rgb[~drawn] == [0, 0, 51]).all()
    assert not drawn[7:24, 7:32].any(), "the interior stays background"
    for row, col in ((4, 20), (25, 20), (15, 5), (15, 33)):
        assert drawn[row, col], (row, col)
    assert 2 * (28 + 20) <= drawn.sum() <= 2 * (29 + 21) + 4


def test_wire_ids_name_the_polygon_of_the_edge_and_shared_edges_draw_the_same_pixels():
    cam = screen_camera(24, 24)
    corners = [(2.2, 2.9), (21.4, 3.3), (19.1, 20.7), (3.6, 18.2)]
    points = np.array([unproject(cam, x, y, 0.4) for x, y in corners])
    _, first = render(points, *table([[0, 1, 2]]), cam, shading="WIRE")
    _, second = render(points, *table([[2, 3, 0]]), cam, shading="WIRE")
    _, both = render(points, *table([[0, 1, 2], [2, 3, 0]]), cam, shading="WIRE")
    assert set(np.unique(both)) == {-1, 0, 1}
    np.testing.assert_array_equal(both >= 0, (first >= 0) | (second >= 0))
    diagonal = (first >= 0) & (second >= 0)
    assert diagonal.sum() >= 15 and (both[diagonal] == 1).all()


# ---------------------------------------------------------------- against a z-buffer


@pytest.mark.parametrize("theta", [0, 30, 60, 90, 120, 150, 175, 200, 270])
def test_the_flaps_agree_with_a_zbuffer(theta):
    points = flaps(theta)
    _, ids = render(points, *table(FLAP_POLYGONS), FLAP_CAMERA)
    assert_agrees_with_zbuffer(FLAP_CAMERA, points, FLAP_POLYGONS, ids)


def random_scene(rng: np.random.Generator, n_polygons: int) -> tuple[np.ndarray, list[list[int]]]:
    """Random triangles and planar quads (parallelograms) in a box."""
    points, polygons = [], []
    for _ in range(n_polygons):
        centre = rng.uniform((-2.0, -2.0, -2.0), (2.0, 2.0, 2.0))
        u, v = rng.normal(size=(2, 3)) * rng.uniform(0.1, 0.8)
        if rng.random() < 0.5:
            corners = [centre, centre + u, centre + v + 0.3 * u]
        else:
            corners = [centre - u - v, centre + u - v, centre + u + v, centre - u + v]
        polygons.append(list(range(len(points), len(points) + len(corners))))
        points.extend(corners)
    return np.array(points), polygons


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_random_scenes_agree_with_a_zbuffer(seed):
    rng = np.random.default_rng(seed)
    points, polygons = random_scene(rng, 350)
    cam = Camera(eye=tuple(rng.uniform(-1, 1, 3) + (0.0, -9.0, 3.0)), center=(0.0, 0.0, 0.0),
                 up=(0.0, 0.0, 1.0), fov=45.0, near=0.5, far=30.0, width=160, height=120)
    _, ids = render(points, *table(polygons), cam, colors=rng.uniform(0, 1, (350, 3)))
    assert (ids >= 0).sum() > 5000
    assert_agrees_with_zbuffer(cam, points, polygons, ids)


def test_a_self_intersecting_polygon_is_filled_even_odd():
    cam = screen_camera(32, 24)
    star = [(16 + 14 * math.sin(a), 12 - 11 * math.cos(a)) for a in np.radians(np.arange(5) * 144.0 + 3.0)]
    bowtie = [(2.3, 2.1), (29.7, 21.6), (29.2, 2.4), (2.8, 21.9)]
    for corners in (star, bowtie):
        points = np.array([unproject(cam, x, y, 0.4) for x, y in corners])
        _, ids = render(points, *table([list(range(len(corners)))]), cam)
        expected = inside_even_odd(np.array(corners), *pixel_centres(cam))
        wrong = (ids >= 0) != expected
        assert wrong.sum() <= 2, wrong.sum()
        assert expected.sum() > 100


# ---------------------------------------------------------------- the Python API


def test_frames_are_new_arrays_and_ids_are_optional():
    cam = screen_camera(16, 12)
    quad = square(cam, 2, 2, 14, 10, 0.4)
    renderer = Renderer()
    first, no_ids = render(quad, *table([[0, 1, 2, 3]]), cam, renderer=renderer, ids=False)
    assert no_ids is None and first.shape == (12, 16, 3) and first.dtype == np.uint8
    kept = first.copy()
    second, ids = render(quad, *table([[0, 1, 2, 3]]), cam, renderer=renderer, background=(1, 0, 0))
    assert ids.dtype == np.int32 and ids.shape == (12, 16)
    np.testing.assert_array_equal(first, kept)
    assert not np.shares_memory(first, second)


def test_a_renderer_grows_its_workspace_and_still_agrees():
    rng = np.random.default_rng(7)
    cam = Camera(eye=(0.0, -9.0, 3.0), center=(0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0), fov=45.0,
                 near=0.5, far=30.0, width=80, height=60)
    small, big = random_scene(rng, 5), random_scene(rng, 200)
    renderer = Renderer()
    results = [render(s[0], *table(s[1]), cam, renderer=renderer) for s in (small, big, small, big)]
    fresh = [render(s[0], *table(s[1]), cam) for s in (small, big)]
    for got, want in zip(results, fresh + fresh):
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_array_equal(got[1], want[1])


def test_a_renderer_checks_a_polygon_table_again_when_it_changes_in_place():
    cam = screen_camera(16, 12)
    points = np.array([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0), (0.0, 1.0, 0.0)])
    verts, starts = np.array([0, 1, 2], dtype=np.int32), np.array([0, 3], dtype=np.int32)
    renderer = Renderer()
    first = render(points, verts, starts, cam, renderer=renderer)[1]
    verts[2] = 3
    second = render(points, verts, starts, cam, renderer=renderer)[1]
    np.testing.assert_array_equal(second, render(points, verts, starts, cam)[1])
    assert not np.array_equal(first, second)
    verts[2] = 4
    with pytest.raises(MopError, match="polygon 0 refers to point 4"):
        render(points, verts, starts, cam, normals=np.tile((0.0, 0.0, 1.0), (4, 1)), renderer=renderer)


def test_shading_names_are_case_insensitive_and_normals_are_optional_when_not_smooth():
    cam = screen_camera(16, 12)
    quad = square(cam, 2, 2, 14, 10, 0.4)
    verts, starts = table([[0, 1, 2, 3]])
    for shading in ("flat", "wire", "Smooth"):
        normals = None if shading != "Smooth" else np.tile((0.0, 0.0, 1.0), (4, 1))
        Renderer().render(quad, normals, verts, starts, [(1, 1, 1)], cam, shading=shading)
    with pytest.raises(MopError, match="normals"):
        Renderer().render(quad, None, verts, starts, [(1, 1, 1)], cam)
    with pytest.raises(MopError, match="unknown shading"):
        Renderer().render(quad, None, verts, starts, [(1, 1, 1)], cam, shading="PHONG")


# ---------------------------------------------------------------- garbage in

GOOD = dict(points=np.array([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0)]),
            normals=np.tile((0.0, 0.0, 1.0), (3, 1)), poly_vertices=[0, 1, 2], poly_start=[0, 3],
            poly_colors=[(1.0, 1.0, 1.0)])


def call(camera=None, **changes):
    args = {**GOOD, **changes}
    camera = camera or screen_camera(16, 12)
    return Renderer().render(args["points"], args["normals"], args["poly_vertices"], args["poly_start"],
                             args["poly_colors"], camera, ids=True)


@pytest.mark.parametrize("changes, message", [
    (dict(points=np.array([(0.0, 0.0, 0.0), (np.nan, 0.0, 0.0), (1.0, 1.0, 0.0)])), "points row 1"),
    (dict(points=np.array([(0.0, 0.0, 0.0), (1.0, np.inf, 0.0), (1.0, 1.0, 0.0)])), "not finite"),
    (dict(normals=np.array([(0.0, 0.0, 1.0), (0.0, -np.inf, 1.0), (0.0, 0.0, 1.0)])), "normals row 1"),
    (dict(poly_colors=[(np.nan, 1.0, 1.0)]), "poly_colors"),
    (dict(points=np.zeros((3, 2))), r"shape \(n, 3\)"),
    (dict(points=[["a", "b", "c"]] * 3), "numbers"),
    (dict(normals=np.zeros((2, 3))), "3 points but 2 normals"),
    (dict(poly_vertices=[0, 1, 3]), "polygon 0 refers to point 3"),
    (dict(poly_vertices=[0, -1, 2]), "refers to point -1"),
    (dict(poly_vertices=[0.0, 1.0, 2.0]), "integers"),
    (dict(poly_start=[0, 2]), "from 0 to"),
    (dict(poly_start=[1, 3]), "from 0 to"),
    (dict(poly_start=[]), "at least one"),
    (dict(poly_start=[0, 3, 1, 3], poly_colors=[(1, 1, 1)] * 3), "falls at polygon 1"),
    (dict(poly_colors=[(1.0, 1.0, 1.0)] * 2), "1 polygons but 2"),
])
def test_bad_input_is_a_clear_error(changes, message):
    with pytest.raises(MopError, match=message):
        call(**changes)


@pytest.mark.parametrize("camera, message", [
    (screen_camera(0, 12), "width 0 is outside"),
    (screen_camera(16, 16385), "height 16385 is outside"),
    (screen_camera(16.5, 12), "whole number"),
    (screen_camera(16, 12, near=0.0), "near"),
    (screen_camera(16, 12, near=5.0, far=2.0), "near"),
    (screen_camera(16, 12, far=math.inf), "finite"),
    (screen_camera(16, 12, fov=180.0), "field of view"),
    (screen_camera(16, 12, eye=(0.0, 0.0, 0.0)), "same point"),
    (screen_camera(16, 12, up=(0.0, 0.0, 2.0)), "up vector"),
])
def test_a_bad_camera_is_a_clear_error(camera, message):
    with pytest.raises(MopError, match=message):
        call(camera)


def test_extreme_but_valid_picture_sizes_render():
    for width, height in ((1, 1), (16384, 1), (1, 16384)):
        rgb, ids = call(screen_camera(width, height))
        assert rgb.shape == (height, width, 3) and ids.shape == (height, width)


def test_an_empty_scene_is_the_background():
    rgb, ids = Renderer().render(np.zeros((0, 3)), np.zeros((0, 3)), [], [0], np.zeros((0, 3)),
                                 screen_camera(8, 6), background=(1, 1, 1), ids=True)
    assert (rgb == 255).all() and (ids == -1).all()


def degenerate_scene():
    """Exactly degenerate polygons, built from dyadic world points rather than
    through a solve whose last bits differ from CPU to CPU. The camera's odd
    size puts a pixel centre at the middle of the picture, where the line
    through points 0, 1 and 2 passes (point 1 is the origin)."""
    cam = screen_camera(15, 11)
    points = np.array([(-0.5, -0.25, -1.0), (0.0, 0.0, 0.0), (0.75, 0.375, 1.5),  # on one line
                       (0.25, 0.5, 0.0), (0.25, 0.5, 0.0), (0.25, 0.5, 0.0),         # one point thrice
                       (-3.0, 1.0, 0.0), (3.0, 1.0, 0.0)])
    polygons = [[0, 1, 2], [3, 4, 5], [6, 7], [6], [], [0, 0, 0, 0], [1, 1, 2, 2], [0, 1, 2, 1]]
    return cam, points, polygons


@pytest.mark.parametrize("shading", ["SMOOTH", "FLAT", "WIRE"])
def test_degenerate_polygons_are_well_defined(shading):
    cam, points, polygons = degenerate_scene()
    rgb, ids = render(points, *table(polygons), cam, shading=shading,
                      normals=np.tile((0.0, 0.0, 1.0), (len(points), 1)))
    if shading == "WIRE":
        assert set(np.unique(ids)) <= {-1, 0, 1, 2, 5, 6, 7}
        assert (ids == 2).sum() >= 8     # a two-corner polygon is a line
    else:
        assert (ids == -1).all(), "zero-area polygons cover nothing"
        assert (rgb == 0).all()


@pytest.mark.parametrize("shading", ["SMOOTH", "FLAT"])
def test_a_degenerate_polygon_nudged_by_1e_12_gives_the_same_picture(shading):
    # Rounding gives a polygon that is flat on the screen an area of either
    # sign; the rule in docs/renderer.md ("Polygons without area") makes every
    # such copy cover nothing, so the picture cannot depend on the CPU.
    cam, points, polygons = degenerate_scene()
    normals = np.tile((0.0, 0.0, 1.0), (len(points), 1))
    expected = render(points, *table(polygons), cam, shading=shading, normals=normals)
    for corner in (0, 1, 2):
        for step in ((1, 0, 0), (0, 1, 0), (0, 0, 1), (-1, 1, 0), (1, -1, 1)):
            nudged = points.copy()
            nudged[corner] += 1e-12 * np.array(step, dtype=float)
            rgb, ids = render(nudged, *table(polygons), cam, shading=shading, normals=normals)
            assert (ids == expected[1]).all() and (rgb == expected[0]).all(), (corner, step)


def test_a_thin_polygon_with_real_area_is_drawn():
    # The rule drops only what rounding could have made: a sliver a few
    # hundredths of a pixel tall that holds the middle pixel centre is drawn.
    cam = screen_camera(15, 11)
    points = np.array([(-1.0, -0.0078125, 0.0), (1.0, -0.0078125, 0.0), (0.0, 0.015625, 0.0)])
    _, ids = render(points, *table([[0, 1, 2]]), cam, normals=np.tile((0.0, 0.0, 1.0), (3, 1)))
    assert ids[5, 7] == 0
    assert (ids[:5] == -1).all() and (ids[6:] == -1).all()


@pytest.mark.parametrize("scale", [1e30, 1e100, 1e300, 1.7e308])
def test_huge_coordinates_give_a_well_defined_picture(scale):
    cam = screen_camera(24, 16)
    quad = square(cam, 2, 2, 20, 14, 0.4)
    huge = np.array([(scale, 0.0, 0.0), (0.0, scale, -1.0), (-scale, -scale, 0.5)])
    points = np.concatenate([quad, huge, quad[:2]])
    polygons = [[0, 1, 2, 3], [4, 5, 6], [0, 4, 1], [7, 8, 5], [4, 5, 6, 0]]
    for shading in ("SMOOTH", "FLAT", "WIRE"):
        rgb, ids = render(points, *table(polygons), cam, shading=shading,
                          normals=np.tile((scale, -scale, scale), (points.shape[0], 1)))
        assert rgb.shape == (16, 24, 3)
        assert ids.min() >= -1 and ids.max() < len(polygons)
        if shading != "WIRE":
            assert (ids >= 0).sum() >= (ids[2:14, 2:20] == 0).sum() > 0


def test_a_vertex_just_past_the_near_plane_at_the_side_is_clipped_to_the_guard_band():
    cam = screen_camera(24, 16, near=1.0)
    # A long sliver from far out at the side to the middle: its screen
    # coordinates are enormous but the visible part must still be drawn.
    points = np.array([(1e12, 0.0, 3.999999), (0.0, 0.3, 0.0), (0.0, -0.3, 0.0)])
    _, ids = render(points, *table([[0, 1, 2]]), cam)
    assert ids[8, 12:].min() == 0


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_random_garbage_never_crashes(data):
    special = st.sampled_from([0.0, -0.0, 1e-300, -1e-300, 1e300, -1e300, 1.7e308, np.nan, np.inf, -np.inf])
    number = st.one_of(st.floats(-10, 10), special, st.floats(allow_nan=True, allow_infinity=True))
    n_points = data.draw(st.integers(0, 8))
    points = np.array(data.draw(st.lists(st.tuples(number, number, number), min_size=n_points,
                                         max_size=n_points)), dtype=float).reshape(-1, 3)
    normals = np.array(data.draw(st.lists(st.tuples(number, number, number), min_size=n_points,
                                          max_size=n_points)), dtype=float).reshape(-1, 3)
    sizes = data.draw(st.lists(st.integers(0, 6), max_size=5))
    verts = data.draw(st.lists(st.integers(-2, max(n_points + 1, 0)), min_size=sum(sizes),
                               max_size=sum(sizes)))
    starts = np.cumsum([0] + sizes).tolist()
    if data.draw(st.booleans()):
        starts = data.draw(st.lists(st.integers(-1, len(verts) + 1), min_size=len(starts),
                                    max_size=len(starts)))
    colors = np.array(data.draw(st.lists(st.tuples(number, number, number), min_size=len(sizes),
                                         max_size=len(sizes))), dtype=float).reshape(-1, 3)
    coordinate = st.floats(-20, 20)
    cam = Camera(eye=data.draw(st.tuples(coordinate, coordinate, coordinate)),
                 center=data.draw(st.tuples(coordinate, coordinate, coordinate)),
                 up=data.draw(st.sampled_from([(0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (1.0, 1.0, 1.0)])),
                 fov=data.draw(st.floats(1, 179)), near=data.draw(st.floats(1e-3, 2)),
                 far=data.draw(st.floats(3, 1e6)), width=data.draw(st.integers(1, 48)),
                 height=data.draw(st.integers(1, 48)))
    shading = data.draw(st.sampled_from(["SMOOTH", "FLAT", "WIRE"]))
    try:
        rgb, ids = Renderer().render(points, normals, verts, starts, colors, cam, shading=shading, ids=True,
                                     light=data.draw(st.sampled_from([None, (1.0, 2.0, 3.0)])))
    except MopError:
        return
    assert rgb.shape == (cam.height, cam.width, 3)
    assert ids.min() >= -1 and ids.max() < len(sizes)


# ---------------------------------------------------------------- the C checks themselves


class Direct:
    """A valid mop_render call built by hand, to break one field at a time."""

    def __init__(self):
        self.points = np.array([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0)])
        self.normals = np.tile((0.0, 0.0, 1.0), (3, 1))
        self.verts = np.array([0, 1, 2], dtype=np.int32)
        self.starts = np.array([0, 3], dtype=np.int32)
        self.colors = np.ones((1, 3))
        self.solid, self.n_solids = np.array([0], dtype=np.int32), 1
        self.rgb = np.full((12, 16, 3), 7, dtype=np.uint8)
        self.ids = np.full((12, 16), 7, dtype=np.int32)
        self.workspace = np.empty(lib.mop_workspace_size(3, 3, 1, 3, 1, 16, 12), dtype=np.uint8)
        self.canvas = ffi.new("mop_canvas *")
        self.mesh = ffi.new("mop_mesh *")
        self.view = ffi.new("mop_view *")
        self.ws = ffi.new("mop_workspace *")
        self.keep = []
        self.view.clip_from_world = list(clip_matrix(screen_camera(16, 12)).ravel())
        self.view.eye = [0.0, 0.0, 5.0]
        self.view.light = [0.0, 0.0, 1.0]
        self.view.ambient, self.view.intensity = 0.2, 0.8
        self.view.shading = lib.MOP_SMOOTH

    def buffer(self, ctype, array):
        cdata = ffi.from_buffer(ctype, array)
        self.keep.append(cdata)
        return cdata

    def run(self) -> int:
        m, c = self.mesh, self.canvas
        m.points, m.normals = self.buffer("double[]", self.points), self.buffer("double[]", self.normals)
        m.poly_vertices, m.poly_start = self.buffer("int32_t[]", self.verts), self.buffer("int32_t[]", self.starts)
        m.poly_colors = self.buffer("double[]", self.colors)
        m.n_points, m.n_corners, m.n_polys = len(self.points), len(self.verts), len(self.starts) - 1
        m.poly_solid = self.buffer("int32_t[]", self.solid) if self.solid is not None else ffi.NULL
        m.n_solids = self.n_solids
        c.rgb, c.ids = self.buffer("uint8_t[]", self.rgb), self.buffer("int32_t[]", self.ids)
        c.width, c.height, c.stride = 16, 12, 16
        c.rgb_size, c.ids_size = self.rgb.nbytes, self.ids.size
        self.ws.base, self.ws.size = self.buffer("uint8_t[]", self.workspace), self.workspace.nbytes
        return self.patch() if hasattr(self, "patch") else lib.mop_render(c[0], m, self.view, self.ws[0])


def test_a_direct_call_renders():
    d = Direct()
    assert d.run() == lib.MOP_OK
    assert (d.ids == 0).any() and (d.ids == -1).any()


@pytest.mark.parametrize("breakage, status", [
    (lambda d: setattr(d, "verts", np.array([0, 1, 3], dtype=np.int32)), lib.MOP_ERR_INDEX),
    (lambda d: setattr(d, "verts", np.array([0, -5, 2], dtype=np.int32)), lib.MOP_ERR_INDEX),
    (lambda d: setattr(d, "starts", np.array([0, 2], dtype=np.int32)), lib.MOP_ERR_POLYGON),
    (lambda d: setattr(d, "starts", np.array([0, 4, 3], dtype=np.int32)), lib.MOP_ERR_POLYGON),
    (lambda d: setattr(d, "workspace", d.workspace[:-65]), lib.MOP_ERR_WORKSPACE),
    (lambda d: setattr(d, "rgb", d.rgb[:11]), lib.MOP_ERR_BUFFER),
    (lambda d: setattr(d, "ids", d.ids[:11]), lib.MOP_ERR_BUFFER),
    (lambda d: setattr(d.view, "shading", 3), lib.MOP_ERR_ARGUMENT),
    (lambda d: setattr(d, "solid", np.array([1], dtype=np.int32)), lib.MOP_ERR_SOLID),
    (lambda d: setattr(d, "solid", np.array([-2], dtype=np.int32)), lib.MOP_ERR_SOLID),
    (lambda d: setattr(d, "solid", None), lib.MOP_ERR_ARGUMENT),
    (lambda d: setattr(d, "n_solids", -1), lib.MOP_ERR_ARGUMENT),
    (lambda d: d.points.__setitem__((1, 0), np.nan), lib.MOP_ERR_NONFINITE),
    (lambda d: d.points.__setitem__((2, 2), -np.inf), lib.MOP_ERR_NONFINITE),
    (lambda d: d.normals.__setitem__((0, 1), np.inf), lib.MOP_ERR_NONFINITE),
    (lambda d: d.colors.__setitem__((0, 2), np.nan), lib.MOP_ERR_NONFINITE),
])
def test_c_refuses_what_would_write_or_read_outside_a_buffer(breakage, status):
    d = Direct()
    breakage(d)
    before = d.rgb.copy()
    assert d.run() == status
    np.testing.assert_array_equal(d.rgb, before)


@pytest.mark.parametrize("field, value, status", [
    ("width", 0, lib.MOP_ERR_SIZE), ("height", 16385, lib.MOP_ERR_SIZE), ("stride", 15, lib.MOP_ERR_SIZE),
    ("rgb_size", 16 * 12 * 3 - 1, lib.MOP_ERR_BUFFER), ("ids_size", 16 * 12 - 1, lib.MOP_ERR_BUFFER),
    ("rgb", ffi.NULL, lib.MOP_ERR_ARGUMENT),
])
def test_c_checks_the_canvas(field, value, status):
    d = Direct()

    def patch():
        setattr(d.canvas, field, value)
        return lib.mop_render(d.canvas[0], d.mesh, d.view, d.ws[0])

    d.patch = patch
    assert d.run() == status


def test_c_anti_aliases_without_an_id_buffer_in_its_own_whose_rows_are_the_width():
    """Anti-aliasing without the caller's id buffer reads the workspace's, which
    has rows of the picture's width: the same picture as with the caller's, and
    a picture of a wider stride is refused before anything is written."""
    with_ids = Direct()
    with_ids.view.antialias = 1
    assert with_ids.run() == lib.MOP_OK
    d = Direct()
    d.rgb = np.full((12, 17, 3), 7, dtype=np.uint8)

    def without_ids(stride):
        def patch():
            d.view.antialias = 1
            d.canvas.ids, d.canvas.ids_size, d.canvas.stride = ffi.NULL, 0, stride
            return lib.mop_render(d.canvas[0], d.mesh, d.view, d.ws[0])
        return patch

    d.patch = without_ids(17)
    assert d.run() == lib.MOP_ERR_ARGUMENT
    assert (d.rgb == 7).all()
    d.patch = without_ids(16)
    assert d.run() == lib.MOP_OK
    np.testing.assert_array_equal(d.rgb.reshape(-1)[:12 * 16 * 3].reshape(12, 16, 3), with_ids.rgb)


def test_c_checks_the_mesh_pointers_and_counts():
    d = Direct()

    def patch():
        d.mesh.normals = ffi.NULL
        first = lib.mop_render(d.canvas[0], d.mesh, d.view, d.ws[0])
        d.view.shading = lib.MOP_FLAT
        second = lib.mop_render(d.canvas[0], d.mesh, d.view, d.ws[0])
        d.mesh.n_polys = -1
        third = lib.mop_render(d.canvas[0], d.mesh, d.view, d.ws[0])
        return first, second, third

    d.patch = patch
    assert d.run() == (lib.MOP_ERR_ARGUMENT, lib.MOP_OK, lib.MOP_ERR_ARGUMENT)
    assert lib.mop_render(d.canvas[0], ffi.NULL, d.view, d.ws[0]) == lib.MOP_ERR_ARGUMENT


@pytest.mark.parametrize("breakage, status", [
    (lambda d: setattr(d, "verts", np.array([0, 1, 3], dtype=np.int32)), lib.MOP_ERR_INDEX),
    (lambda d: setattr(d, "starts", np.array([0, 2], dtype=np.int32)), lib.MOP_ERR_POLYGON),
    (lambda d: setattr(d, "solid", np.array([1], dtype=np.int32)), lib.MOP_ERR_SOLID),
])
def test_preparing_a_mesh_refuses_a_broken_table_and_leaves_it_unsealed(breakage, status):
    d = Direct()
    breakage(d)

    def patch():
        return lib.mop_prepare_mesh(d.mesh), d.mesh.seal, lib.mop_render(d.canvas[0], d.mesh, d.view, d.ws[0])

    d.patch = patch
    assert d.run() == (status, 0, status)
    assert lib.mop_prepare_mesh(ffi.NULL) == lib.MOP_ERR_ARGUMENT


def test_a_sealed_mesh_draws_the_same_and_is_checked_again_once_its_table_is_changed():
    d = Direct()

    def patch():
        plain = lib.mop_render(d.canvas[0], d.mesh, d.view, d.ws[0]), d.rgb.copy(), d.ids.copy()
        assert lib.mop_prepare_mesh(d.mesh) == lib.MOP_OK and d.mesh.seal != 0 and d.mesh.max_corners == 3
        d.rgb[:] = d.ids[:] = 7
        sealed = lib.mop_render(d.canvas[0], d.mesh, d.view, d.ws[0]), d.rgb.copy(), d.ids.copy()
        # Each is a change that would let C read outside the points, the
        # offsets or the workspace if it trusted the seal.
        answers = []
        for field, value in (("n_points", 2), ("n_polys", 0), ("max_corners", 1)):
            saved = getattr(d.mesh, field)
            setattr(d.mesh, field, value)
            answers.append(lib.mop_render(d.canvas[0], d.mesh, d.view, d.ws[0]))
            setattr(d.mesh, field, saved)
        other = np.array([0, 1, 2], dtype=np.int32)
        d.mesh.poly_vertices = d.buffer("int32_t[]", other)
        other[2] = 3   # a new table is read through a new pointer: checked again
        answers.append(lib.mop_render(d.canvas[0], d.mesh, d.view, d.ws[0]))
        return plain, sealed, answers

    d.patch = patch
    plain, sealed, answers = d.run()
    assert plain[0] == sealed[0] == lib.MOP_OK
    np.testing.assert_array_equal(plain[1], sealed[1])
    np.testing.assert_array_equal(plain[2], sealed[2])
    # n_points 2: point 2 is outside; n_polys 0: the offsets end at 0, not 3;
    # max_corners 1: recomputed as 3, which the workspace holds, so it draws.
    assert answers == [lib.MOP_ERR_INDEX, lib.MOP_ERR_POLYGON, lib.MOP_OK, lib.MOP_ERR_INDEX]


def test_a_mesh_is_checked_once_and_draws_what_the_bare_table_draws():
    rng = np.random.default_rng(11)
    cam = Camera(eye=(0.0, -9.0, 3.0), center=(0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0), fov=45.0,
                 near=0.5, far=30.0, width=80, height=60)
    points, polygons = random_scene(rng, 40)
    verts, starts = table(polygons)
    normals = vertex_normals(points, verts, starts)
    colors = rng.uniform(0.2, 1.0, (len(starts) - 1, 3))
    mesh = raster.Mesh(verts, starts, len(points))
    verts[0] = len(points) + 5   # the mesh keeps its own copy
    assert not mesh.poly_vertices.flags.writeable and not mesh.poly_start.flags.writeable
    verts[0] = mesh.poly_vertices[0]
    renderer = Renderer()
    for shading in ("SMOOTH", "FLAT", "WIRE", "SMOOTH"):
        for cull in (True, False):
            want = Renderer().render(points, normals, verts, starts, colors, cam, shading=shading, ids=True,
                                     cull=cull)
            got = renderer.draw(mesh, points, normals, colors, cam, shading=shading, ids=True, cull=cull)
            np.testing.assert_array_equal(got[0], want[0])
            np.testing.assert_array_equal(got[1], want[1])
    with pytest.raises(MopError, match=f"the mesh has {len(points)} points but 3 were given"):
        renderer.draw(mesh, points[:3], normals[:3], colors, cam)
    with pytest.raises(MopError, match="polygon 0 refers to point 9"):
        raster.Mesh([0, 1, 9], [0, 3], 4)


def test_a_refused_frame_leaves_a_renderer_as_it_was():
    cam = screen_camera(16, 12)
    points = np.array([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0)])
    verts, starts = np.array([0, 1, 2], dtype=np.int32), np.array([0, 3], dtype=np.int32)
    renderer = Renderer()
    kw = dict(light=(0.0, 1.0, 1.0), ambient=0.1, background=(0.2, 0.3, 0.4))
    want = render(points, verts, starts, cam, renderer=renderer, **kw)
    with pytest.raises(MopError, match="ambient"):
        render(points, verts, starts, cam, renderer=renderer, light=(1.0, 0.0, 0.0), ambient="dim")
    with pytest.raises(MopError, match="field of view"):
        render(points, verts, starts, screen_camera(16, 12, fov=0.0), renderer=renderer)
    got = render(points, verts, starts, cam, renderer=renderer, **kw)
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[0], render(points, verts, starts, cam, **kw)[0])


def test_a_renderer_follows_every_change_of_camera_and_lighting_between_frames():
    points = np.array([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0), (0.0, 1.0, 0.3)])
    verts, starts = np.array([0, 1, 2, 0, 2, 3], dtype=np.int32), np.array([0, 3, 6], dtype=np.int32)
    frames = [dict(cam=screen_camera(16, 12)), dict(cam=screen_camera(16, 12), light=(1.0, 0.0, 1.0)),
              dict(cam=screen_camera(16, 12, eye=(1.0, 0.5, 4.0)), light=(1.0, 0.0, 1.0)),
              dict(cam=screen_camera(16, 12, eye=(1.0, 0.5, 4.0)), ambient=0.5, intensity=0.3),
              dict(cam=screen_camera(16, 12), background=(1.0, 0.0, 0.0)), dict(cam=screen_camera(16, 12))]
    renderer = Renderer()
    for f in frames:
        kw = dict(f)
        cam = kw.pop("cam")
        got = render(points, verts, starts, cam, renderer=renderer, **kw)
        want = render(points, verts, starts, cam, **kw)
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_array_equal(got[1], want[1])
