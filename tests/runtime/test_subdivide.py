"""Catmull–Clark subdivision (runtime/subdivide.py): the textbook values of a
cube, agreement with a plain face-by-face implementation on meshes with
boundaries, non-manifold edges and polygons of any size, normals, limits,
and the pictures and id buffers `mopc run --subdivide` makes."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from mop.runtime.errors import MopError
from mop.runtime.subdivide import MAX_FACES, Subdivision, check_level, subdivided_faces
from tests.reference.catmull_clark import subdivide as reference

ROOT = Path(__file__).resolve().parents[2]
CUBE_POINTS = [(x, y, z) for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)]
CUBE_FACES = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]


def table(faces):
    return [v for f in faces for v in f], np.cumsum([0] + [len(f) for f in faces])


def ours(points, faces, level):
    verts, starts = table(faces)
    s = Subdivision(verts, starts, len(points), level)
    return s, s.points(np.array(points, dtype=float))


def theirs(points, faces, level):
    for _ in range(level):
        points, faces = reference(points, faces)
    return np.array(points), np.array(faces)


def test_a_cube_once_has_the_textbook_points():
    s, p = ours(CUBE_POINTS, CUBE_FACES, 1)
    assert (s.n_points, s.n_polys) == (26, 24)
    # The corner (1, 1, 1): Q = (1/3, 1/3, 1/3), R = (2/3, 2/3, 2/3), n = 3, so (Q + 2R) / 3.
    assert p[7] == pytest.approx([5 / 9] * 3, abs=1e-12)
    faces = p[20:]   # after the 8 old points and the 12 edge points
    assert sorted(map(tuple, np.round(faces, 12).tolist())) == sorted(
        [tuple(float(c) for c in v) for axis in range(3) for sign in (-1, 1)
         for v in [np.eye(3)[axis] * sign]])
    edges = p[8:20]
    # An edge point is the mean of its ends and its two faces' points: (3/4, 3/4, 0) and its like.
    assert np.allclose(np.sort(np.abs(edges), axis=1), [[0, 0.75, 0.75]] * 12, atol=1e-12)


def test_a_cube_twice_matches_the_plain_rules_and_stays_inside_its_first_level():
    s, p = ours(CUBE_POINTS, CUBE_FACES, 2)
    points, faces = theirs(CUBE_POINTS, CUBE_FACES, 2)
    assert (s.n_points, s.n_polys) == (98, 96)
    assert np.allclose(p, points, atol=1e-12)
    assert np.array_equal(s.poly_vertices.reshape(-1, 4), faces)
    assert p[7] == pytest.approx([0.50925925925925926] * 3, abs=1e-12)   # 55/108


GRID = [(float(x), float(y), 0.1 * x * y) for y in range(3) for x in range(3)]
MESHES = {
    # An open sheet: its rim is a boundary, a crease; its corners lie on two creases.
    "open sheet": (GRID, [[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6], [4, 5, 8, 7]]),
    # A fin on the sheet's middle edge: three faces on one edge, a non-manifold crease.
    "non-manifold": (GRID + [(1.0, 1.5, 2.0)], [[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6], [4, 5, 8, 7], [1, 4, 9]]),
    # Triangles and a pentagon in a closed box-like shell, and a point on no polygon.
    "mixed": ([(0, 0, 0), (2, 0, 0), (2, 2, 0), (0, 2, 0), (1, 1, 2), (1, -1, 1), (9, 9, 9)],
              [[0, 5, 1, 2, 3], [0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4], [0, 5, 1][::-1]]),
}


@pytest.mark.parametrize("name", sorted(MESHES))
@pytest.mark.parametrize("level", [1, 2])
def test_every_rule_matches_the_plain_implementation(name, level):
    pts, faces = MESHES[name]
    s, p = ours(pts, faces, level)
    points, new_faces = theirs(pts, faces, level)
    assert np.allclose(p, points, atol=1e-12)
    assert np.array_equal(s.poly_vertices.reshape(-1, 4), new_faces)


def test_a_boundary_point_follows_the_b_spline_rule():
    s, p = ours(*MESHES["open sheet"], 1)
    # Point 1, (1, 0, 0), on the rim between (0, 0, 0) and (2, 0, 0): (a + 6v + b) / 8.
    assert p[1] == pytest.approx([1.0, 0.0, 0.0], abs=1e-12)
    # The sheet's corner (0, 0, 0) lies on two creases too: (a + 6v + b) / 8 with a = (1, 0, 0), b = (0, 1, 0).
    assert p[0] == pytest.approx([1 / 8, 1 / 8, 0.0], abs=1e-12)


def test_a_point_on_no_polygon_stays_where_it_is():
    s, p = ours(*MESHES["mixed"], 2)
    assert p[6] == pytest.approx([9, 9, 9])


def test_each_face_remembers_the_polygon_it_came_from():
    pts, faces = MESHES["mixed"]
    s, _ = ours(pts, faces, 2)
    counts = np.bincount(s.origin, minlength=len(faces))
    assert counts.tolist() == [4 * len(f) for f in faces]
    assert s.n_polys == subdivided_faces(sum(map(len, faces)), len(faces), 2)


def test_the_normals_of_a_subdivided_cube_point_outward():
    s, p = ours(CUBE_POINTS, CUBE_FACES, 2)
    n = s.normals(p)
    unit = n / np.linalg.norm(n, axis=1, keepdims=True)
    assert np.all(np.einsum("ij,ij->i", unit, p / np.linalg.norm(p, axis=1, keepdims=True)) > 0.8)
    # The corner's normal runs along the diagonal, by symmetry.
    assert unit[7] == pytest.approx([3 ** -0.5] * 3, abs=1e-9)


def test_a_frame_is_the_points_and_normals_made_into_arrays_kept_for_the_next():
    s, _ = ours(CUBE_POINTS, CUBE_FACES, 2)
    first, turned = np.array(CUBE_POINTS), np.array(CUBE_POINTS) @ np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])
    points, normals = s.frame(first)
    assert (points == s.points(first)).all() and (normals == s.normals(points)).all()
    again, again_normals = s.frame(turned)
    assert again is points and again_normals is normals   # no new arrays a frame
    assert (again == s.points(turned)).all() and (again_normals == s.normals(s.points(turned))).all()
    with pytest.raises(MopError):
        s.frame(first[:5])


def test_levels_and_sizes_past_the_limits_are_refused_before_anything_is_made():
    check_level(6, 10, 3)
    with pytest.raises(MopError, match="subdivision levels run from 0 to 6, not 7"):
        check_level(7, 10, 3)
    corners = MAX_FACES // 4 ** 5 + 1          # one corner more than level 6 can take
    check_level(6, corners - 1, 1)
    with pytest.raises(MopError, match=rf"would make {corners * 4 ** 5:,} faces, more than the {MAX_FACES:,}"):
        # A table this size is never built: the count is known from the corners.
        Subdivision(np.zeros(corners, dtype=np.int32), [0, corners], 1, 6)


def mopc(*args):
    # Not from the checkout's folder, where `-m mop` would find the sources rather than the installed package.
    return subprocess.run([sys.executable, "-m", "mop", *map(str, args)], cwd=ROOT / "examples",
                          capture_output=True, text=True)


def test_run_subdivide_draws_a_smoother_hand_whose_ids_name_the_body_files_polygons(tmp_path):
    plain, smooth = tmp_path / "plain", tmp_path / "smooth"
    for out, extra in ((plain, []), (smooth, ["--subdivide", "2"])):
        r = mopc("run", ROOT / "examples" / "figure2.mop", "--frames", "6:6", "--size", "160x120", "-o", f"{out}/",
                 "--ids", f"{out}-ids/", *extra)
        assert r.returncode == 0, r.stderr
    a = np.asarray(Image.open(plain / "frame_0006.png"))
    b = np.asarray(Image.open(smooth / "frame_0006.png"))
    assert a.shape == b.shape and not np.array_equal(a, b)
    ids_a, ids_b = np.load(f"{plain}-ids/frame_0006.npy"), np.load(f"{smooth}-ids/frame_0006.npy")
    polygons = hand_counts()[1]
    assert ids_b.min() >= -1 and ids_b.max() < polygons    # the hand's polygons, not the 5,000 faces drawn
    # The same hand covers nearly the same pixels: the skin shrinks a little toward its limit surface.
    covered_a, covered_b = (ids_a >= 0).sum(), (ids_b >= 0).sum()
    assert 0.8 * covered_a < covered_b <= covered_a
    assert len(np.unique(ids_b[ids_b >= 0])) > len(np.unique(ids_a[ids_a >= 0])) // 2


def hand_counts() -> tuple[int, int]:
    from mop.runtime.scene import Scene

    scene = Scene()
    scene.load_body(ROOT / "examples" / "hand.body")
    return scene.polygon_counts()


def test_the_subdivide_option_and_instruction_refuse_bad_levels(tmp_path):
    r = mopc("run", ROOT / "examples" / "figure2.mop", "--subdivide", "7", "-o", f"{tmp_path}/out/")
    assert r.returncode == 2
    assert "argument --subdivide: expected a whole number of levels from 0 to 6" in r.stderr
    motion = tmp_path / "big.motion"
    motion.write_text(f'LOAD "{ROOT}/examples/hand.body"\nSUBDIVIDE 6\nDISPLAY\n')
    r = mopc("run", motion, "-o", tmp_path / "big.png")
    assert r.returncode == 1
    corners, polygons = hand_counts()
    assert (f"{motion}:2:1: error: subdividing {polygons} polygons 6 times would make {corners * 4 ** 5:,} faces, "
            f"more than the {MAX_FACES:,} the renderer takes") in r.stderr
    assert "Traceback" not in r.stderr and not (tmp_path / "big.png").exists()


def test_subdivide_survives_bytecode_and_the_disassembler(tmp_path):
    prog = tmp_path / "s.mop"
    prog.write_text(f'LOAD "{ROOT}/examples/hand.body"\nSUBDIVIDE 3\nFRAMES 1\n')
    assert mopc("compile", prog, "-o", tmp_path / "s.mob").returncode == 0
    r = mopc("dis", tmp_path / "s.mob")
    assert r.returncode == 0 and "SUBDIVIDE 3" in r.stdout
    from mop.runtime import opcodes as oc
    from mop.runtime.bytecode import decode, encode

    [op] = oc.BY_MNEMONIC["SUBDIVIDE"]
    data = bytearray(encode([oc.Instruction(op, (3,))]))
    # One instruction: its byte operand comes just before its opcode.
    at = data.index(bytes([3, op.code]))
    data[at] = 9
    with pytest.raises(MopError, match="subdivision levels are a whole number from 0 to 6"):
        decode(bytes(data), "nine.mob")
    bad = tmp_path / "bad.motion"
    bad.write_text("SUBDIVIDE 2.5\n")
    r = mopc("run", bad)
    assert r.returncode == 1 and "bad.motion:1:11: error: subdivision levels are a whole number from 0 to 6" in r.stderr
