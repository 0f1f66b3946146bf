"""Catmull–Clark subdivision of a posed polygon table, for a smooth skin.

The paper's answer to its distorted joints was "curve fitting or B-spline
technique"; Catmull and Clark's 1978 rules are that technique for meshes of
any polygons. A film's topology never changes, so the rules are worked out
once per polygon table and level: every subdivided point is a fixed weighted
sum of the points before it, a sparse matrix a level. A frame then costs one
sparse product a level and a pass for the normals, not a rebuild.

Borrowed points are shared point numbers in the scene's table, so the parts
of a body subdivide as one connected surface and the joints bend smoothly.

The rules (docs/renderer.md, "Subdivision"):
- face point: the average of the face's points;
- edge point: of an edge between exactly two faces, the average of its two
  ends and the two face points; of any other edge — a boundary (one face) or a
  non-manifold edge (three or more) — its midpoint: such an edge is a crease;
- vertex point: a point on no crease edge, or on one, takes the smooth rule
  (Q + 2R + (n − 3)V) / n, n its edges, Q the average of its faces' points, R of
  its edges' midpoints; on exactly two crease edges, the crease rule
  (A + 6V + B) / 8 with A and B the creases' other ends, so a boundary is a
  cubic B-spline curve; on three or more, a corner, it stays where it is.
  A point on no polygon stays where it is.

After the first level every face is a quadrilateral; each subdivided face
remembers the polygon of the body file it came from (`origin`), for colours
and id buffers."""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .cmodules import load
from .errors import MopError
from .opcodes import MAX_LEVELS

if TYPE_CHECKING:
    from .raster import Mesh

ABI_VERSION = 1
ffi, lib = load("_subdivide", "subdivision", "csrc/subdivide.c", ABI_VERSION, "mop_subdivide_abi_version",
                "MOP_SUBDIVIDE_ABI_VERSION")

# Faces a subdivided table may have. A million quadrilaterals are 190 times
# the hand at level 2, and the renderer's workspace for them at 640×480 is
# already gigabytes (it grows with faces times picture height).
MAX_FACES = 1_048_576


class _Level:
    """One level's rule: new points = weights · old points, a row a new point
    (CSR: the entries of row r are indptr[r]:indptr[r+1]), applied in C
    (csrc/subdivide.c), which trusts what is checked here once."""

    def __init__(self, indptr: np.ndarray, cols: np.ndarray, weights: np.ndarray, n_in: int):
        if not (len(indptr) >= 1 and indptr[0] == 0 and indptr[-1] == len(cols) == len(weights)
                and np.all(np.diff(indptr) >= 0) and (len(cols) == 0 or 0 <= cols.min() <= cols.max() < n_in)
                and len(cols) < 2**31):
            raise AssertionError("a subdivision rule out of shape")
        self.indptr = _frozen(indptr.astype(np.int32))
        self.cols = _frozen(cols.astype(np.int32))
        self.weights = _frozen(weights.astype(np.float64))
        self.n_in, self.n_out = n_in, len(indptr) - 1
        self._c = (ffi.from_buffer("int32_t[]", self.indptr), ffi.from_buffer("int32_t[]", self.cols),
                   ffi.from_buffer("double[]", self.weights))

    def apply(self, points: np.ndarray) -> np.ndarray:
        src = _rows(points, self.n_in)
        out = np.empty((self.n_out, 3))
        self.apply_into(ffi.from_buffer("double[]", src), ffi.from_buffer("double[]", out))
        return out

    def apply_into(self, src, out) -> None:
        """apply() between cffi buffers of n_in and n_out rows of 3 doubles."""
        lib.mop_subdivide_apply(self.n_out, *self._c, src, out)


def _rows(points, n: int) -> np.ndarray:
    """`points` as the C-contiguous (n, 3) float64 array C reads, or an error."""
    a = np.ascontiguousarray(points, dtype=np.float64)
    if a.shape != (n, 3):
        raise MopError(f"expected {n} points of 3 coordinates for the subdivided surface, got {a.shape}")
    return a


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def subdivided_faces(n_corners: int, n_polys: int, level: int) -> int:
    """How many faces `level` subdivisions make of a table of `n_polys`
    polygons with `n_corners` corners in all, known before any is made: the
    first level makes a quadrilateral of every corner, each later one four of
    every quadrilateral."""
    if level <= 0:
        return n_polys
    return n_corners * 4 ** (level - 1)


def check_level(level: int, n_corners: int, n_polys: int) -> None:
    """Refuse, before allocating, a level past MAX_LEVELS or one that would make
    more than MAX_FACES faces."""
    if not 0 <= level <= MAX_LEVELS:
        raise MopError(f"subdivision levels run from 0 to {MAX_LEVELS}, not {level}")
    faces = subdivided_faces(n_corners, n_polys, level)
    if faces > MAX_FACES:
        raise MopError(f"subdividing {n_polys:,} polygons {level} times would make {faces:,} faces, "
                       f"more than the {MAX_FACES:,} the renderer takes (docs/limits.md)")


class Subdivision:
    """The subdivided table of one polygon table at one level, and the rules
    that carry posed points to it."""

    def __init__(self, poly_vertices, poly_start, n_points: int, level: int):
        verts = np.asarray(poly_vertices, dtype=np.int64)
        starts = np.asarray(poly_start, dtype=np.int64)
        check_level(level, len(verts), len(starts) - 1)
        if level < 1:
            raise ValueError("level 0 is the polygon table itself: draw its Mesh")
        self.level = level
        self._levels: list[_Level] = []
        origin = np.arange(len(starts) - 1, dtype=np.int32)
        n = int(n_points)
        for _ in range(level):
            rule, verts, starts, parent, n = _one_level(verts, starts, n)
            self._levels.append(rule)
            origin = origin[parent]
        self.poly_vertices = verts.astype(np.int32)
        self.poly_start = starts.astype(np.int32)
        self.n_points = n
        self.origin = origin   # (F,) the body file's polygon each face came from
        self._normals = _NormalRule(self.poly_vertices, self.poly_start, n)
        self._buffers = threading.local()   # frame()'s, one set a thread

    @property
    def n_polys(self) -> int:
        return len(self.poly_start) - 1

    def points(self, points: np.ndarray) -> np.ndarray:
        """The subdivided points of a frame's posed points, (n_points, 3)."""
        out = np.asarray(points, dtype=np.float64)
        for rule in self._levels:
            out = rule.apply(out)
        return out

    def normals(self, points: np.ndarray) -> np.ndarray:
        """Vertex normals of the subdivided surface: at each point, the sum of
        the vector areas of the faces around it (not unit length; zero for a
        point on no face)."""
        return self._normals.apply(points)

    def frame(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`points(points)` and their `normals()` for drawing a frame, made into
        arrays this Subdivision keeps and overwrites at the thread's next call:
        a film draws one frame after another, and fresh arrays of the hand's
        5,000 points at level 2 are fresh pages from the system every frame."""
        made = getattr(self._buffers, "made", None)
        if made is None:
            outs = [np.empty((rule.n_out, 3)) for rule in self._levels]
            normals = np.empty((self.n_points, 3))
            made = ([(out, ffi.from_buffer("double[]", out)) for out in outs],
                    (normals, ffi.from_buffer("double[]", normals)))
            self._buffers.made = made
        levels, (normals, normals_c) = made
        src = _rows(points, self._levels[0].n_in)
        current = ffi.from_buffer("double[]", src)
        for rule, (_, out_c) in zip(self._levels, levels):
            rule.apply_into(current, out_c)
            current = out_c
        self._normals.apply_into(current, normals_c)
        return levels[-1][0], normals


@dataclass(frozen=True)
class SubdividedMesh:
    """A scene's subdivided table at one level, with the renderer's prepared
    Mesh of it (Scene.subdivided makes and keeps one)."""

    rules: Subdivision
    mesh: Mesh


class _NormalRule:
    """Vertex normals of the subdivided quadrilaterals, in C."""

    def __init__(self, verts: np.ndarray, starts: np.ndarray, n_points: int):
        assert len(verts) == 4 * (len(starts) - 1) and (len(verts) == 0 or 0 <= verts.min() <= verts.max() < n_points)
        self.quads = _frozen(np.ascontiguousarray(verts, dtype=np.int32))
        self.n_quads, self.n_points = len(starts) - 1, n_points
        self._c = ffi.from_buffer("int32_t[]", self.quads)

    def apply(self, points: np.ndarray) -> np.ndarray:
        src = _rows(points, self.n_points)
        out = np.empty((self.n_points, 3))
        self.apply_into(ffi.from_buffer("double[]", src), ffi.from_buffer("double[]", out))
        return out

    def apply_into(self, src, out) -> None:
        """apply() between cffi buffers of n_points rows of 3 doubles."""
        lib.mop_quad_normals(self.n_quads, self._c, self.n_points, src, out)


def _one_level(verts: np.ndarray, starts: np.ndarray, n: int):
    """One Catmull–Clark step on a table of `n` points: the rule, the new
    table (old points first, then edge points, then face points) and, for
    each new face, the face it came from."""
    counts = np.diff(starts)
    n_faces, n_corners = len(counts), len(verts)
    face_of = np.repeat(np.arange(n_faces), counts)
    nxt = np.arange(n_corners) + 1
    nxt[starts[1:] - 1] = starts[:-1]
    prv = np.arange(n_corners) - 1
    prv[starts[:-1]] = starts[1:] - 1
    a, b = verts, verts[nxt]

    # Undirected edges, numbered; the edge that leaves each corner.
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    edges, edge_of = np.unique(lo * n + hi, return_inverse=True)
    edge_of = edge_of.reshape(-1)
    e_lo, e_hi = edges // n, edges % n
    n_edges = len(edges)
    faces_on_edge = np.bincount(edge_of, minlength=n_edges)
    smooth_edge = faces_on_edge == 2

    # Rows of the rule as (row, col, weight); face points first in the table
    # order below but built from the old points directly.
    rows, cols, weights = [], [], []

    def add(r, c, w):
        rows.append(np.asarray(r, dtype=np.int64))
        cols.append(np.asarray(c, dtype=np.int64))
        weights.append(np.broadcast_to(np.asarray(w, dtype=np.float64), np.shape(r)).copy())

    first_edge, first_face = n, n + n_edges
    inv_count = 1.0 / counts[face_of]             # each corner's share of its face point

    # Face points.
    add(first_face + face_of, verts, inv_count)

    # Edge points: a smooth edge takes a quarter of each end and of each face
    # point; a crease its midpoint.
    e_weight = np.where(smooth_edge, 0.25, 0.5)
    add(first_edge + np.arange(n_edges), e_lo, e_weight)
    add(first_edge + np.arange(n_edges), e_hi, e_weight)
    smooth_corner = smooth_edge[edge_of]
    ce = edge_of[smooth_corner]
    # The face point of each face on a smooth edge, spread over its points.
    corner_face = face_of[smooth_corner]
    spread_rows = np.repeat(first_edge + ce, counts[corner_face])
    spread_cols = verts[_corners_of(starts, counts, corner_face)]
    spread_w = np.repeat(0.25 / counts[corner_face], counts[corner_face])
    add(spread_rows, spread_cols, spread_w)

    # Vertex points.
    ends = np.concatenate((e_lo, e_hi))
    others = np.concatenate((e_hi, e_lo))
    n_edges_at = np.bincount(ends, minlength=n)
    crease = ~np.concatenate((smooth_edge, smooth_edge))
    n_creases_at = np.bincount(ends[crease], minlength=n)
    faces_at = np.bincount(verts, minlength=n)
    on_face = faces_at > 0
    smooth_v = on_face & (n_creases_at <= 1)
    crease_v = on_face & (n_creases_at == 2)
    fixed_v = ~(smooth_v | crease_v)

    add(np.flatnonzero(fixed_v), np.flatnonzero(fixed_v), 1.0)

    # Crease rule: 6/8 of the point, 1/8 of each crease's other end.
    add(np.flatnonzero(crease_v), np.flatnonzero(crease_v), 0.75)
    on_crease = crease & crease_v[ends]
    add(ends[on_crease], others[on_crease], 0.125)

    # Smooth rule: (Q + 2R + (k − 3)V) / k with k edges at the point.
    k = n_edges_at.astype(np.float64)
    sv = np.flatnonzero(smooth_v)
    add(sv, sv, (k[sv] - 3.0) / k[sv])
    # 2R/k: each edge's midpoint weighs 2/k over k edges → 1/k² to each end.
    se = smooth_v[ends]
    r_w = 1.0 / (k[ends[se]] ** 2)
    add(ends[se], ends[se], r_w)
    add(ends[se], others[se], r_w)
    # Q/k: each face around the point weighs 1/(faces·k), spread over its points.
    sc = np.flatnonzero(smooth_v[verts])
    v_of = verts[sc]
    f_of = face_of[sc]
    share = 1.0 / (faces_at[v_of] * k[v_of] * counts[f_of])
    q_rows = np.repeat(v_of, counts[f_of])
    q_cols = verts[_corners_of(starts, counts, f_of)]
    add(q_rows, q_cols, np.repeat(share, counts[f_of]))

    row = np.concatenate(rows)
    col = np.concatenate(cols)
    w = np.concatenate(weights)
    order = np.argsort(row, kind="stable")
    row, col, w = row[order], col[order], w[order]
    n_new = n + n_edges + n_faces
    indptr = np.searchsorted(row, np.arange(n_new + 1))
    # Every old point has a row (a point on no face keeps itself), every edge
    # and face one; reduceat needs that no row be empty.
    assert np.all(np.diff(indptr) > 0)
    rule = _Level(indptr, col, w, n)

    # New faces: a quadrilateral at every corner, in the orientation of its face.
    quads = np.stack((verts, first_edge + edge_of, first_face + face_of, first_edge + edge_of[prv]), axis=1)
    new_starts = np.arange(0, 4 * n_corners + 1, 4, dtype=np.int64)
    return rule, quads.reshape(-1), new_starts, face_of, n_new


def _corners_of(starts: np.ndarray, counts: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The corner indices of each face in `faces`, one face after another."""
    sizes = counts[faces]
    total = int(sizes.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64)
    run_start = np.cumsum(sizes) - sizes
    return np.repeat(starts[faces] - run_start, sizes) + np.arange(total)
