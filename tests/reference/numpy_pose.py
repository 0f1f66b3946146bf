"""The pose in numpy, as `mop.runtime.pose.PoseModel` computed it before the
per-frame work moved into C (csrc/pose.c): the baseline that
`benchmarks/pose_bench.py` times side by side with the C pose, and a second opinion the
tests compare the C pose against. Same constructor, same `pose` method, same
`Pose`; only the speed differs.

A frame is a fixed number of whole-array numpy operations: no Python loop over
objects, points or polygons (only over tree depths and over axis slots, a
handful of each)."""

from __future__ import annotations

import numpy as np

from mop.runtime.pose import Pose, axis_basis, tree_depths

_DEGREE = np.pi / 180.0
# Dividing a zero vector by this leaves it zero; any real length is far larger.
# csrc/pose.h MOP_POSE_FLAT: a normal no longer than this times its scale has no direction.
_FLAT = 1e-12


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


class NumpyPoseModel:
    """runtime/pose.py's PoseModel as it was before the pose moved into C: the
    static half of posing a scene, turned at load time into the index arrays
    and bases that let `pose` work on whole arrays.

    Inside, objects are kept sorted by depth in the tree (stable, so load order
    within a depth), which makes each depth level a contiguous slice whose
    fathers all lie in earlier slices."""

    def __init__(self, *, rest_points, point_object, object_father, axis_object,
                 axis_origin, axis_direction, poly_vertices, poly_start, poly_object):
        rest = np.asarray(rest_points, dtype=np.float64).reshape(-1, 3)
        point_object = np.asarray(point_object, dtype=np.intp)
        father = np.asarray(object_father, dtype=np.intp)
        axis_object = np.asarray(axis_object, dtype=np.intp)
        origin = np.asarray(axis_origin, dtype=np.float64).reshape(-1, 3)
        direction = np.asarray(axis_direction, dtype=np.float64).reshape(-1, 3)
        self.n_objects = n_obj = len(father)
        self.n_points = n_pts = len(rest)
        self.n_axes = n_ax = len(axis_object)

        self.poly_vertices = _frozen(np.asarray(poly_vertices, dtype=np.int32).copy())
        self.poly_start = _frozen(np.asarray(poly_start, dtype=np.int32).copy())
        self.poly_object = _frozen(np.asarray(poly_object, dtype=np.int32).copy())
        self.n_polygons = n_poly = len(self.poly_object)

        # -- the tree, by depth level
        depth = tree_depths(father)
        order = np.argsort(depth, kind="stable")      # internal slot -> object
        slot = np.empty(n_obj, dtype=np.intp)          # object -> internal slot
        slot[order] = np.arange(n_obj)
        self._order = order
        self._slot = slot
        bounds = np.searchsorted(depth[order], np.arange(int(depth.max(initial=0)) + 2))
        self._n_roots = int(bounds[1]) if n_obj else 0
        self._levels = [(int(lo), int(hi), slot[father[order[lo:hi]]])
                        for lo, hi in zip(bounds[1:-1], bounds[2:]) if hi > lo]

        # -- axes: each frame an axis transform is coef · basis, coef = (1, sin θ, 1 − cos θ).
        self._basis = axis_basis(origin, direction)
        self._coef = np.zeros((n_ax, 3))
        self._coef[:, 0] = 1.0
        self._theta = np.zeros(n_ax)
        # One spare identity after the axes stands in for "no axis" in the gathers.
        self._axis = np.tile(np.eye(4), (n_ax + 1, 1, 1))
        self._axis_top = self._axis.reshape(n_ax + 1, 16)[:n_ax, None, :12]

        # -- local transforms: slot s holds every object's (s+1)-th axis, so
        # L = A(first) · A(second) · … is one gather and then a matmul per further slot.
        axes_of = [[] for _ in range(n_obj)]
        for a, obj in enumerate(axis_object):
            axes_of[obj].append(a)
        self._first_axis = np.array([axes_of[o][0] if axes_of[o] else n_ax for o in order],
                                    dtype=np.intp)
        self._more_axes = []
        for s in range(1, max((len(x) for x in axes_of), default=0)):
            rows = [i for i, o in enumerate(order) if len(axes_of[o]) > s]
            self._more_axes.append((np.array(rows, dtype=np.intp),
                                    np.array([axes_of[order[i]][s] for i in rows], dtype=np.intp)))
        self._local = np.zeros((n_obj, 4, 4))
        self._world = np.zeros((n_obj, 4, 4))

        # -- points: a gather of each point's world transform, then one einsum;
        # or, for objects of many points, one product per object's block of
        # points (each object's points are contiguous), which moves 16 times less.
        self._rest_h = np.ascontiguousarray(np.c_[rest, np.ones(n_pts)])
        self._point_slot = slot[point_object]
        self._point_w = np.zeros((n_pts, 4, 4))
        self._rest = np.ascontiguousarray(rest, dtype=np.float64).reshape(-1, 3)
        self._blocks = None
        if n_obj and n_pts > _BLOCK_POINTS * n_obj:
            cuts = np.flatnonzero(np.diff(point_object)) + 1
            starts = np.concatenate([[0], cuts]).tolist()
            stops = np.concatenate([cuts, [n_pts]]).tolist()
            self._blocks = [(int(slot[point_object[a]]), a, b) for a, b in zip(starts, stops)]

        # -- polygon normals (Newell): every polygon's vertices padded to the longest
        # with its first vertex, so that edge m runs from vertex m to vertex m+1
        # and the padding adds zero-length edges only. Newell's normal is
        # n_c = Σ (v_{c+1} − w_{c+1}) (v_{c+2} + w_{c+2}) over the edges v → w, so
        # one gather fetches v and w with their components rotated by one and by
        # two places, as four flat arrays on which the arithmetic runs contiguous.
        counts = np.diff(self.poly_start.astype(np.intp))
        width = int(counts.max(initial=0))
        pad = np.empty((n_poly, width + 1), dtype=np.intp)
        for p in range(n_poly):
            loop = self.poly_vertices[self.poly_start[p]:self.poly_start[p + 1]]
            pad[p, :] = loop[0]
            pad[p, :len(loop)] = loop
        comp = np.arange(3)
        v, w = 3 * pad[:, :-1, None], 3 * pad[:, 1:, None]
        self._newell_index = np.stack([v + (comp + 1) % 3, w + (comp + 1) % 3,
                                       v + (comp + 2) % 3, w + (comp + 2) % 3]).reshape(4, -1)
        self._newell = np.zeros(self._newell_index.shape)
        self._newell_diff = np.zeros(self._newell_index.shape[1])
        self._newell_sum = np.zeros(self._newell_index.shape[1])
        # Summing over the edges of each polygon as one small matrix product.
        self._edge_sum = np.tile(np.eye(3), (width, 1))
        self._width = width

        # -- vertex normals: one weighted bincount over the (vertex, polygon)
        # incidences, each pair once even if a polygon lists a point twice.
        pairs = np.unique(np.c_[self.poly_vertices.astype(np.intp),
                                np.repeat(np.arange(n_poly, dtype=np.intp), counts)], axis=0)
        self._incidence_weight = (3 * pairs[:, 1:2] + comp).ravel()
        self._incidence_bin = (3 * pairs[:, 0:1] + comp).ravel()
        # The scales of the floors: each polygon's corners, each vertex's polygons.
        self._corner_polygon = np.repeat(np.arange(n_poly, dtype=np.intp), counts)
        self._vertex_count = np.bincount(pairs[:, 0], minlength=n_pts).astype(np.float64)

    def pose(self, translations: np.ndarray, angles: np.ndarray) -> Pose:
        """Pose the scene: `translations` (n_objects, 3) in each father's frame,
        `angles` (n_axes,) in degrees, axes in load order."""
        n_ax = self.n_axes
        # Every axis transform at once: coef (n_ax, 1, 3) @ basis (n_ax, 3, 12).
        np.multiply(angles, _DEGREE, out=self._theta)
        np.sin(self._theta, out=self._coef[:, 1])
        np.cos(self._theta, out=self._coef[:, 2])
        np.subtract(1.0, self._coef[:, 2], out=self._coef[:, 2])
        if n_ax:
            np.matmul(self._coef[:, None, :], self._basis, out=self._axis_top)

        local = self._local
        self._axis.take(self._first_axis, axis=0, out=local, mode="clip")
        for rows, axes in self._more_axes:
            local[rows] = local[rows] @ self._axis[axes]
        # T(d) · M only adds d to M's translation column.
        local[:, :3, 3] += translations[self._order]

        world = self._world
        world[:self._n_roots] = local[:self._n_roots]
        for lo, hi, fathers in self._levels:
            np.matmul(world[fathers], local[lo:hi], out=world[lo:hi])

        if self._blocks is None:
            point_w = world.take(self._point_slot, axis=0, out=self._point_w, mode="clip")
            points = np.einsum("nij,nj->ni", point_w[:, :3, :], self._rest_h)
        else:
            points = np.empty_like(self._rest)
            for s, a, b in self._blocks:
                np.matmul(self._rest[a:b], world[s, :3, :3].T, out=points[a:b])
                points[a:b] += world[s, :3, 3]

        poly_normals = self._polygon_normals(points)
        normals = self._vertex_normals(poly_normals)
        return Pose(
            points=_frozen(points),
            normals=_frozen(normals),
            world=_frozen(world.take(self._slot, axis=0)),
            poly_normals=_frozen(poly_normals),
            poly_vertices=self.poly_vertices,
            poly_start=self.poly_start,
            poly_object=self.poly_object,
        )

    def _polygon_normals(self, points: np.ndarray) -> np.ndarray:
        # mode="clip" lets take write straight into `out` (the indices are valid by
        # construction); the default mode buffers the whole result first.
        g = points.reshape(-1).take(self._newell_index, out=self._newell, mode="clip")
        diff = np.subtract(g[0], g[1], out=self._newell_diff)
        np.add(g[2], g[3], out=self._newell_sum)
        np.multiply(diff, self._newell_sum, out=diff)
        n = diff.reshape(self.n_polygons, 3 * self._width) @ self._edge_sum
        corners = points[self.poly_vertices]
        size = np.bincount(self._corner_polygon, weights=np.einsum("ij,ij->i", corners, corners),
                           minlength=self.n_polygons)
        return _normalised(n, _FLAT * size)

    def _vertex_normals(self, poly_normals: np.ndarray) -> np.ndarray:
        weights = poly_normals.reshape(-1).take(self._incidence_weight)
        sums = np.bincount(self._incidence_bin, weights=weights, minlength=3 * self.n_points)
        return _normalised(sums.reshape(self.n_points, 3), _FLAT * self._vertex_count)


_BLOCK_POINTS = 64  # points per object above which posing goes object by object


def _normalised(v: np.ndarray, floor: np.ndarray) -> np.ndarray:
    """Each row scaled to unit length, or zero where it is no longer than its
    floor (NaN stays NaN)."""
    length = np.sqrt(np.einsum("ij,ij->i", v, v))
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = v / length[:, None]
    unit[length <= floor] = 0.0
    return unit
