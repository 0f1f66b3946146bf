"""Anti-aliased edges: the renderer's pictures against the exact share of each
pixel that a polygon covers (computed here by clipping the projected polygon
to every pixel square), edges that change smoothly while a square turns, no
seam where polygons meet, the id buffer unchanged — and the MOTION setting,
the MOP statement and `mopc --aa` that switch it on."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mop.runtime.camera import Camera, resolve_camera
from mop.runtime.raster import Renderer
from mop.runtime.scene import Scene

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

SIZE = 48
HALF = 11.3        # half the square's side, in pixels
STEP = 0.25        # degrees the square turns from one frame to the next


def camera(width: int = SIZE, height: int = SIZE) -> Camera:
    return Camera(eye=(0.0, 0.0, 5.0), center=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov=60.0,
                  near=1.0, far=20.0, width=width, height=height)


def project(cam: Camera, points: np.ndarray) -> np.ndarray:
    """(n, 2) screen x, y of world points (matrix products only: no solve)."""
    m = cam.projection_matrix() @ cam.view_matrix()
    h = np.c_[points, np.ones(len(points))] @ m.T
    ndc = h[:, :2] / h[:, 3:]
    return np.c_[(ndc[:, 0] + 1) / 2 * cam.width, (1 - ndc[:, 1]) / 2 * cam.height]


def world_per_pixel(cam: Camera) -> float:
    """World units per pixel in the plane z = 0, which faces the camera."""
    return 2.0 * 5.0 * math.tan(math.radians(cam.fov) / 2) / cam.height


def square(degrees: float, half: float = HALF, center=(0.0, 0.0), z: float = 0.0, cam: Camera | None = None):
    """The corners of a square in the plane z, turned by `degrees` about its centre."""
    unit = world_per_pixel(cam or camera())
    a = math.radians(degrees)
    corners = []
    for k in range(4):
        t = a + math.pi / 4 + k * math.pi / 2
        r = half * math.sqrt(2.0)
        corners.append((center[0] + r * math.cos(t) * unit, center[1] + r * math.sin(t) * unit, z))
    return np.array(corners)


def clipped_area(poly: np.ndarray, x0: float, y0: float) -> float:
    """The exact area of the convex polygon inside the pixel [x0, x0+1] × [y0, y0+1]
    (Sutherland–Hodgman against the four sides, then the shoelace formula)."""
    ring = [tuple(p) for p in poly]
    for axis, bound, keep_below in ((0, x0, False), (0, x0 + 1, True), (1, y0, False), (1, y0 + 1, True)):
        out = []
        for k, cur in enumerate(ring):
            prev = ring[k - 1]
            inside_cur = cur[axis] <= bound if keep_below else cur[axis] >= bound
            inside_prev = prev[axis] <= bound if keep_below else prev[axis] >= bound
            if inside_cur != inside_prev:
                t = (bound - prev[axis]) / (cur[axis] - prev[axis])
                out.append((prev[0] + t * (cur[0] - prev[0]), prev[1] + t * (cur[1] - prev[1])))
            if inside_cur:
                out.append(cur)
        ring = out
        if not ring:
            return 0.0
    xs, ys = np.array(ring).T
    return abs(float(np.dot(xs, np.roll(ys, -1)) - np.dot(ys, np.roll(xs, -1)))) / 2.0


def exact_coverage(screen: np.ndarray, width: int = SIZE, height: int = SIZE) -> np.ndarray:
    """(H, W) share of each pixel inside the convex screen polygon."""
    cover = np.zeros((height, width))
    lo = np.floor(screen.min(axis=0)).astype(int)
    hi = np.ceil(screen.max(axis=0)).astype(int)
    for y in range(max(lo[1], 0), min(hi[1], height)):
        for x in range(max(lo[0], 0), min(hi[0], width)):
            cover[y, x] = clipped_area(screen, x, y)
    return cover


def draw(polygons: list[np.ndarray], colors, cam: Camera | None = None, *, antialias: bool = True,
         shading: str = "FLAT", ids: bool = False, renderer: Renderer | None = None):
    """Polygons that share no points, lit flat and evenly (each in its own colour)."""
    cam = cam or camera()
    points = np.concatenate(polygons)
    verts = np.arange(len(points), dtype=np.int32)
    starts = np.cumsum([0] + [len(p) for p in polygons]).astype(np.int32)
    normals = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    return (renderer or Renderer()).render(points, normals, verts, starts, np.asarray(colors, dtype=float), cam,
                                           ambient=1.0, intensity=0.0, shading=shading, ids=ids,
                                           antialias=antialias)


def grey(rgb: np.ndarray) -> np.ndarray:
    assert (rgb[..., 0] == rgb[..., 1]).all() and (rgb[..., 1] == rgb[..., 2]).all()
    return rgb[..., 0].astype(int)


def reference(degrees: float) -> np.ndarray:
    """The exact picture of the white square on black, in levels of 255."""
    return np.rint(255.0 * exact_coverage(project(camera(), square(degrees)))).astype(int)


# ---------------------------------------------------------------- the picture of an edge

@pytest.mark.parametrize("degrees", [0.0, 0.4, 3.0, 10.0, 22.5, 30.1, 44.0, 45.0])
@pytest.mark.parametrize("shading", ["FLAT", "SMOOTH"])
def test_a_turning_square_matches_its_exact_coverage(degrees, shading):
    rgb, _ = draw([square(degrees)], [[1.0, 1.0, 1.0]], shading=shading)
    ours, exact = grey(rgb), reference(degrees)
    assert np.abs(ours - exact).max() <= 2
    # The aliased picture is far from it: the test pattern has edges to smooth.
    aliased, _ = draw([square(degrees)], [[1.0, 1.0, 1.0]], antialias=False, shading=shading)
    assert np.abs(grey(aliased) - exact).max() > 60


def test_an_edge_over_another_polygon_mixes_their_colours_by_area():
    """A white square in front of a larger red one: each edge pixel is white and
    red in the proportions of the areas, with no black from the background."""
    front = square(17.0, half=8.0, z=0.5)
    back = square(0.0, half=20.0, z=-0.5)
    rgb, _ = draw([back, front], [[1.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    cover = exact_coverage(project(camera(), front))
    inside_back = exact_coverage(project(camera(), back)) == 1.0
    red, green = rgb[..., 0].astype(int), rgb[..., 1].astype(int)
    assert (red[inside_back] == 255).all()
    assert np.abs(green - np.rint(255 * cover))[inside_back].max() <= 2


def test_polygons_that_share_an_edge_leave_no_seam():
    """A square cut along its diagonal into two triangles looks like the whole square."""
    corners = square(12.0)
    halves = [corners[[0, 1, 2]], corners[[0, 2, 3]]]
    whole, _ = draw([corners], [[1.0, 1.0, 1.0]])
    cut, _ = draw(halves, [[1.0, 1.0, 1.0]] * 2)
    assert np.abs(grey(whole) - grey(cut)).max() <= 1
    assert (grey(cut)[np.rint(255 * exact_coverage(project(camera(), corners))) == 255] == 255).all()


def shared_halves(colors, shading: str, antialias: bool = True, fold: float = 0.0):
    """A turned square cut along its diagonal into two triangles that share
    their two corner points (as the faces of a body do), lit by a light
    across it so that SMOOTH shades it from one corner to the other; `fold`
    lifts the corner of one of them toward the eye."""
    corners = square(12.0)
    corners[1, 2] += fold
    normals = np.array([[-0.6, -0.3, 0.74], [0.5, -0.5, 0.71], [0.6, 0.3, 0.74], [-0.5, 0.5, 0.71]])
    return Renderer().render(corners, normals, np.array([0, 1, 2, 0, 2, 3], dtype=np.int32),
                             np.array([0, 3, 6], dtype=np.int32), np.asarray(colors, dtype=float), camera(),
                             light=(0.3, 0.2, 1.0), ambient=0.2, intensity=0.8, shading=shading, ids=True,
                             antialias=antialias)


def test_polygons_that_join_keep_the_scans_colour_along_their_seam():
    """In SMOOTH, two polygons of one colour that share corner points are one
    smooth surface: the pixels along their seam keep the scan's (continuous)
    colour and only the outline is remade. Of two colours, or in FLAT, the
    seam is remade too."""
    joined, ids = shared_halves([[0.9, 0.8, 0.7]] * 2, "SMOOTH")
    aliased, _ = shared_halves([[0.9, 0.8, 0.7]] * 2, "SMOOTH", antialias=False)
    changed = (joined != aliased).any(axis=2)
    seam = np.zeros_like(changed)
    seam[:, :-1] |= (ids[:, :-1] != ids[:, 1:]) & (ids[:, :-1] >= 0) & (ids[:, 1:] >= 0)
    seam[:-1, :] |= (ids[:-1, :] != ids[1:, :]) & (ids[:-1, :] >= 0) & (ids[1:, :] >= 0)
    inner = seam.copy()
    for dy in (-2, -1, 0, 1, 2):       # the seam's pixels away from the outline
        for dx in (-2, -1, 0, 1, 2):
            inner &= np.roll(np.roll(ids, dy, axis=0), dx, axis=1) >= 0
    assert inner.sum() > 20 and changed.any()
    assert not changed[inner].any()
    # FLAT's facets differ in colour once the square is folded.
    for colors, shading, fold in (([[0.9, 0.8, 0.7], [0.2, 0.5, 0.9]], "SMOOTH", 0.0),
                                  ([[0.9, 0.8, 0.7]] * 2, "FLAT", 0.3)):
        remade, _ = shared_halves(colors, shading, fold=fold)
        plain, _ = shared_halves(colors, shading, antialias=False, fold=fold)
        assert (remade != plain).any(axis=2)[inner].any()


def test_the_id_buffer_is_the_same_with_and_without_anti_aliasing():
    polygons = [square(0.0, half=20.0, z=-0.5), square(17.0, half=8.0, z=0.5), square(40.0, half=6.0,
                                                                                       center=(0.4, 0.3))]
    colors = [[1.0, 0.0, 0.0], [1.0, 1.0, 1.0], [0.2, 0.5, 0.9]]
    for shading in ("SMOOTH", "FLAT"):
        aliased, ids_off = draw(polygons, colors, antialias=False, shading=shading, ids=True)
        smooth, ids_on = draw(polygons, colors, antialias=True, shading=shading, ids=True)
        assert (ids_on == ids_off).all()
        # Only pixels at edges change.
        changed = (smooth != aliased).any(axis=2)
        assert changed.any()
        edge = np.zeros_like(changed)
        diff_x = ids_off[:, 1:] != ids_off[:, :-1]
        diff_y = ids_off[1:, :] != ids_off[:-1, :]
        edge[:, 1:] |= diff_x
        edge[:, :-1] |= diff_x
        edge[1:, :] |= diff_y
        edge[:-1, :] |= diff_y
        grown = edge.copy()
        grown[1:, :] |= edge[:-1, :]
        grown[:-1, :] |= edge[1:, :]
        grown[:, 1:] |= grown[:, :-1].copy()
        grown[:, :-1] |= grown[:, 1:].copy()
        assert not (changed & ~grown).any()


def test_the_picture_is_the_same_without_an_id_buffer_frame_after_frame():
    """Anti-aliasing without an id buffer asked for reads an id buffer of the
    renderer's own, which carries only the ids it reads and keeps the last
    frame's elsewhere: the subdivided hand, posed anew in pictures of two
    sizes and two backgrounds by one renderer, is byte for byte the picture
    drawn with the caller's id buffer."""
    scene = Scene()
    scene.load_body(EXAMPLES / "hand.body")
    sub = scene.subdivided(2)
    lo, hi = scene.bounds()
    views = [resolve_camera(None, None, w, h, lo, hi) for w, h in ((160, 120), (97, 61))]
    rng = np.random.default_rng(15)
    alone, asked = Renderer(), Renderer()
    for k in range(6):
        scene.axis_angles[:] = rng.uniform(0, 60, len(scene.axis_angles))
        pose = scene.pose()
        colors = np.array([o.color for o in scene.objects])[pose.poly_object][sub.rules.origin]
        points, normals = sub.rules.frame(pose.points)
        options = {"antialias": True, "background": (0.1, 0.3, 0.5) if k % 3 else (0.2, 0.2, 0.2)}
        cam = views[k % 2]
        mine, _ = alone.draw(sub.mesh, points, normals, colors, cam, **options)
        theirs, ids = asked.draw(sub.mesh, points, normals, colors, cam, ids=True, **options)
        assert (ids >= 0).any() and (ids < 0).any()
        assert (mine == theirs).all()


def test_wire_is_not_anti_aliased():
    corners = square(12.0)
    a, _ = draw([corners], [[1.0, 1.0, 1.0]], shading="WIRE")
    b, _ = draw([corners], [[1.0, 1.0, 1.0]], shading="WIRE", antialias=False)
    assert (a == b).all()


# ---------------------------------------------------------------- edges that do not crawl

def film(frames: int, antialias: bool) -> np.ndarray:
    renderer = Renderer()
    return np.stack([grey(draw([square(k * STEP)], [[1.0, 1.0, 1.0]], antialias=antialias,
                               renderer=renderer)[0]) for k in range(frames)])


def crawl(pictures: np.ndarray, exact: np.ndarray) -> tuple[int, int]:
    """How far a film's edges jump and flicker against the exact film.

    jump: the largest difference, over pixels and frames, between a pixel's change
    from one frame to the next and the exact change. flicker: the largest
    reversal in a pixel whose exact value only rises (or only falls) through the
    film — how far it falls back below the highest value it had reached."""
    delta, exact_delta = np.diff(pictures, axis=0), np.diff(exact, axis=0)
    jump = int(np.abs(delta - exact_delta).max())
    rising = (exact_delta >= 0).all(axis=0)
    falling = (exact_delta <= 0).all(axis=0)
    back_down = np.maximum.accumulate(pictures, axis=0) - pictures
    back_up = pictures - np.minimum.accumulate(pictures, axis=0)
    flicker = int(max(back_down[:, rising].max(initial=0), back_up[:, falling].max(initial=0)))
    return jump, flicker


def test_edges_do_not_crawl_while_a_square_turns_slowly():
    """Frame by frame each pixel follows the exact coverage: its change never
    differs from the exact change by more than the two levels each picture may
    be off, and a pixel whose exact value only rises (or falls) never falls back
    (or rises back) by more than that. The aliased film jumps by whole levels."""
    frames = 33
    exact = np.stack([reference(k * STEP) for k in range(frames)])
    jump, flicker = crawl(film(frames, antialias=True), exact)
    assert jump <= 4 and flicker <= 4
    jump, flicker = crawl(film(frames, antialias=False), exact)
    assert jump > 200


# ---------------------------------------------------------------- garbage in

@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(-8, 4.9)), min_size=3, max_size=24),
       st.integers(1, 20), st.integers(1, 20), st.sampled_from(["SMOOTH", "FLAT"]))
def test_random_polygons_through_the_near_plane_never_crash(coords, width, height, shading):
    """Polygons of 3 to 8 corners anywhere, some crossing the near plane or
    behind the eye, pictures down to 1×1: a well-defined picture, the id buffer
    that anti-aliasing leaves alone."""
    points = np.array(coords, dtype=float)
    sizes, k = [], 0
    while k + 3 <= len(points):
        n = min(3 + k % 6, len(points) - k)
        sizes.append(n)
        k += n
    points = points[:k]
    verts = np.arange(k, dtype=np.int32)
    starts = np.cumsum([0] + sizes).astype(np.int32)
    normals = np.tile([0.0, 0.3, 1.0], (k, 1))
    colors = np.linspace(0.1, 1.0, 3 * len(sizes)).reshape(-1, 3)
    cam = camera(width, height)
    renderer = Renderer()
    on, ids_on = renderer.render(points, normals, verts, starts, colors, cam, shading=shading, ids=True,
                                 antialias=True)
    off, ids_off = renderer.render(points, normals, verts, starts, colors, cam, shading=shading, ids=True)
    assert (ids_on == ids_off).all()
    assert on.shape == off.shape == (height, width, 3)
    # Without an id buffer asked for, anti-aliasing reads one of its own.
    alone, _ = renderer.render(points, normals, verts, starts, colors, cam, shading=shading, antialias=True)
    assert (alone == on).all()
    # Where the 3×3 centres show one polygon, nothing changed.
    uniform = np.ones((height, width), dtype=bool)
    padded = np.pad(ids_off, 1, mode="edge")
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            uniform &= padded[1 + dy:1 + dy + height, 1 + dx:1 + dx + width] == ids_off
    assert (on[uniform] == off[uniform]).all()


# ---------------------------------------------------------------- the setting and the command line

FLAPS = """LOAD "{body}"
RESOLUTION 64 48
ROTATE FLAP2 1 30
{setting}DISPLAY
"""


def flaps_program(tmp_path, name: str, setting: str = "") -> str:
    from tests.conftest import EXAMPLES

    path = tmp_path / name
    path.write_text(FLAPS.format(body=(EXAMPLES / "flaps.body").as_posix(), setting=setting), encoding="utf-8")
    return str(path)


def picture(path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB"))


def test_antialias_on_in_motion_is_mopc_run_aa(tmp_path):
    from tests.conftest import run_mopc

    plain = flaps_program(tmp_path, "plain.motion")
    on = flaps_program(tmp_path, "on.motion", "ANTIALIAS ON\n")
    off = flaps_program(tmp_path, "off.motion", "ANTIALIAS ON\nANTIALIAS OFF\n")
    for args, out in (([plain], "a.png"), ([plain, "--aa"], "b.png"), ([on], "c.png"), ([off], "d.png")):
        result = run_mopc("run", *args, "-o", str(tmp_path / out))
        assert result.returncode == 0, result.stderr
    a, b, c, d = (picture(tmp_path / n) for n in ("a.png", "b.png", "c.png", "d.png"))
    assert (b == c).all() and (a == d).all()
    assert (a != b).any(axis=2).sum() > 20   # the flaps' edges
    sheet = run_mopc("contact", plain, "--frames", "1", "--aa", "-o", str(tmp_path / "sheet.png"))
    assert sheet.returncode == 0, sheet.stderr


def test_antialias_round_trips_through_bytecode_and_refuses_other_words(tmp_path):
    from tests.conftest import run_mopc

    on = flaps_program(tmp_path, "on.motion", "ANTIALIAS ON\n")
    mob = tmp_path / "on.mob"
    assert run_mopc("asm", on, "-o", str(mob)).returncode == 0
    text = run_mopc("dis", str(mob))
    assert text.returncode == 0 and "ANTIALIAS ON" in text.stdout
    bad = flaps_program(tmp_path, "bad.motion", "ANTIALIAS MAYBE\n")
    result = run_mopc("run", bad)
    assert result.returncode == 1
    assert "bad.motion:4:11: error: expected ON or OFF, got" in result.stderr
    assert "Traceback" not in result.stderr
