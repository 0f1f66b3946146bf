"""Random frames for the renderer's fuzz target: mostly well-formed scenes
(so that the C side draws something), bent in the ways a caller gets wrong —
NaN, infinities and huge coordinates, indices out of range, offsets that do
not match, wrong shapes and types, cameras that cannot look, picture sizes
past the limit. Pictures stay a few pixels across, so an example costs
microseconds of drawing; the size checks see every kind of bad size."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from mop.runtime.camera import Camera

SMALL = st.integers(-8, 8).map(float) | st.sampled_from([0.5, -0.25, 0.375, 1e-9, 2.0 ** -30])
WILD = st.sampled_from([float("nan"), float("inf"), -float("inf"), 1e308, -1e308, 1e15, 1e200, 5e-324, 0.0])


def _odd(good, *bad):
    """Mostly `good`, one time in twelve something no caller should hand
    over (hypothesis would merge repeats of one branch in a one_of, so the
    odds are drawn)."""
    wrong = st.one_of(*bad)
    return st.integers(0, 11).flatmap(lambda roll: wrong if roll == 7 else good)


NUMBER = _odd(SMALL, WILD)


def _rows(n: int, number=NUMBER):
    return st.lists(st.tuples(number, number, number), min_size=n, max_size=n)


NONSENSE = st.sampled_from([None, "abc", [[1, 2]], [[1, 2, 3, 4]], [["a", "b", "c"]], 7,
                            np.zeros((2, 3), dtype=complex), np.zeros((2, 3), dtype=bool),
                            np.zeros((1, 1, 3)), np.array([[1, 2, 3]], dtype=object)])


@st.composite
def polygons(draw, n_points: int):
    count = draw(st.integers(0, 8))
    sizes = [draw(st.integers(1, 6)) for _ in range(count)]
    reach = max(n_points, 1)
    index = _odd(st.integers(0, reach - 1), st.sampled_from([-1, reach, 2**31, -2**31, 2**63 - 1]))
    verts = [draw(index) for _ in range(sum(sizes))]
    starts = np.concatenate([[0], np.cumsum(sizes, dtype=np.int64)]).astype(np.int64).tolist()
    starts = draw(_odd(st.just(starts), st.just(starts[::-1]), st.just(starts[:-1]), st.just([]),
                       st.just([0, 2**40]), st.just([1] + starts[1:])))
    verts = draw(_odd(st.just(verts), st.just(np.array(verts, dtype=np.float64)), st.just("x"),
                      st.just(np.array(verts, dtype=np.uint64) if all(v >= 0 for v in verts) else verts)))
    return verts, starts, count


SIZE = _odd(st.integers(1, 24), st.sampled_from([0, -1, 16385, 2**31, 10**12, 1.5, float("nan"), "8", None]))


@st.composite
def cameras(draw):
    eye = draw(_odd(st.sampled_from([(0.0, -10.0, 0.0), (3.0, 4.0, 5.0), (0.0, 0.0, 10.0)]),
                    st.tuples(NUMBER, NUMBER, NUMBER)))
    center = draw(_odd(st.just((0.0, 0.0, 0.0)), st.tuples(NUMBER, NUMBER, NUMBER), st.just(eye)))
    up = draw(_odd(st.just((0.0, 0.0, 1.0)), st.tuples(NUMBER, NUMBER, NUMBER), st.just((0.0, 0.0, 0.0))))
    fov = draw(_odd(st.just(30.0), st.sampled_from([0.0, 180.0, 179.9, -5.0, 1e-9]), WILD))
    near = draw(_odd(st.just(0.1), st.sampled_from([0.0, -1.0, 1e-300]), WILD))
    far = draw(_odd(st.just(100.0), st.sampled_from([0.1, 0.05]), WILD))
    return Camera(eye=eye, center=center, up=up, fov=fov, near=near, far=far,
                  width=draw(SIZE), height=draw(SIZE))


@st.composite
def frames(draw) -> dict:
    n = draw(st.integers(0, 12))
    points = draw(_odd(_rows(n), NONSENSE))
    points2 = draw(_odd(_rows(n), _rows(n, WILD), NONSENSE))
    normals = draw(_odd(_rows(n), _rows(max(n - 1, 0)), st.none(), NONSENSE))
    verts, starts, count = draw(polygons(n))
    colors = draw(_odd(_rows(count, st.floats(0, 1)), _rows(count), _rows(count + 1), NONSENSE))
    return {
        "points": points, "points2": points2, "normals": normals, "poly_vertices": verts,
        "poly_start": starts, "poly_colors": colors, "camera": draw(cameras()),
        "light": draw(_odd(st.none(), st.tuples(NUMBER, NUMBER, NUMBER), st.just((0.0, 0.0, 0.0)), NONSENSE)),
        "ambient": draw(_odd(st.just(0.2), NUMBER)),
        "intensity": draw(_odd(st.just(0.8), NUMBER)),
        "background": draw(_odd(st.just((0.0, 0.0, 0.0)), st.tuples(NUMBER, NUMBER, NUMBER), NONSENSE)),
        "shading": draw(_odd(st.sampled_from(["SMOOTH", "FLAT", "WIRE"]), st.sampled_from(["smooth", "", "X"]))),
        "ids": draw(st.booleans()),
        "cull": draw(st.booleans()),
    }
