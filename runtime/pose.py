"""The pose mathematics of docs/design.md (Pose): where every point of a scene is, and which
way every surface faces, for one state of the objects.

The scene (`scene.py`) owns the state: a translation per object and an angle per
axis. This module turns that state into a `Pose`: world transforms, posed
points, polygon normals and vertex normals. The tools that must agree on a
picture — the VM, `--dump-state`, the renderer, the tests — all take their
geometry from here.

The model, exactly:

* `AXIS k p1 p2 p3` passes through p2 with direction
  `normalize((p1 - p2) × (p3 - p2))`; a positive angle is a right-hand rotation
  about it, turning p1 toward p3. Axes are defined in the rest frame.
* An object's local transform is `L = T(d) · R1(θ1) · … · Rk(θk)` and its world
  transform `W = W(father) · L`; a point is posed as `W · rest`.
* A polygon's normal is Newell's; a vertex normal is the normalised sum of the
  unit normals of the polygons that use the vertex, zero for a point in none.

A movie poses the scene once a frame, so `PoseModel` precomputes everything that
does not change between frames when a body is loaded — the tree in an order
that puts fathers first, a Rodrigues basis per axis, the polygon table and the
vertex → polygon incidences — and checks it once; a frame is then one call into
C (csrc/pose.h, built by cffi into `mop.runtime._pose`) that does all the
per-object, per-point and per-polygon work, writing straight into the new
arrays of the `Pose`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .cmodules import load

# The ABI this wrapper was written for; the module says which one it was built with.
ABI_VERSION = 1
ffi, lib = load("_pose", "pose", "csrc/pose.c", ABI_VERSION, "mop_pose_abi_version", "MOP_POSE_ABI_VERSION")

# Three points closer to one line than this (relative to the lengths of the two
# edges at p2) define no axis: the direction would be noise.
COLLINEAR_TOLERANCE = 1e-9

_DEGREE = np.pi / 180.0
_INT32_MAX = 2**31 - 1

# What each refusal of mop_pose_check means; PoseModel's own checks come first,
# so one of these is a bug in the tables built here, not in the caller's input.
_CHECK_FAILURES = {
    lib.MOP_POSE_ERR_ARGUMENT: "a missing table or a negative count",
    lib.MOP_POSE_ERR_TREE: "a father that does not come before its child",
    lib.MOP_POSE_ERR_AXES: "an axis table out of step",
    lib.MOP_POSE_ERR_POINTS: "a point of no object",
    lib.MOP_POSE_ERR_POLYGON: "a polygon table out of step",
    lib.MOP_POSE_ERR_INCIDENCE: "a vertex incidence table out of step",
}


def axis_direction(p1, p2, p3) -> np.ndarray | None:
    """The unit direction of the axis through p2 perpendicular to the plane of
    p1, p2, p3, oriented so that a positive rotation turns p1 toward p3; None
    when the three points lie on one line (or two of them coincide)."""
    a = np.asarray(p1, dtype=np.float64) - np.asarray(p2, dtype=np.float64)
    b = np.asarray(p3, dtype=np.float64) - np.asarray(p2, dtype=np.float64)
    n = np.cross(a, b)
    length = float(np.linalg.norm(n))
    scale = float(np.linalg.norm(a) * np.linalg.norm(b))
    if scale == 0.0 or length <= COLLINEAR_TOLERANCE * scale:
        return None
    return n / length


def axis_rotation(origin, direction, degrees: float) -> np.ndarray:
    """The 4×4 transform that turns space by `degrees` (right hand) about the
    line through `origin` with unit `direction` (Rodrigues' formula)."""
    k = np.asarray(direction, dtype=np.float64)
    p = np.asarray(origin, dtype=np.float64)
    cross = _cross_matrix(k)
    theta = degrees * _DEGREE
    r = np.eye(3) + np.sin(theta) * cross + (1.0 - np.cos(theta)) * (cross @ cross)
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = p - r @ p
    return m


def tree_depths(father: np.ndarray) -> np.ndarray:
    """Each object's depth in the tree (0 for a root); a cycle of fathers is a
    ValueError."""
    # Each object is walked once: a walk stops at the first object whose depth
    # is known, so a chain of n objects costs n steps, not n²/2.
    n_obj = len(father)
    up_of = [int(f) for f in father]
    depth = [-1] * n_obj
    for obj in range(n_obj):
        path, up = [], obj
        while up >= 0 and depth[up] < 0:
            path.append(up)
            up = up_of[up]
            if len(path) > n_obj:
                raise ValueError("the fathers of the objects form a cycle")
        d = depth[up] if up >= 0 else -1
        for o in reversed(path):
            d += 1
            depth[o] = d
    return np.asarray(depth, dtype=np.intp)


def axis_basis(origin: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """(n_axes, 3, 12): for each axis the top three rows of B0, B1, B2, where
    its transform at angle θ is B0 + sin θ·B1 + (1 − cos θ)·B2, rows
    [I | 0], [K | −K p], [K² | −K² p] (Rodrigues about the line through p)."""
    basis = np.zeros((len(direction), 3, 12))
    for a in range(len(direction)):
        k = _cross_matrix(direction[a])
        k2 = k @ k
        for row, m in enumerate((np.eye(3), k, k2)):
            block = np.zeros((3, 4))
            block[:, :3] = m
            block[:, 3] = -(m @ origin[a]) if row else 0.0
            basis[a, row] = block.ravel()
    return basis


def _cross_matrix(k: np.ndarray) -> np.ndarray:
    """K with K @ v == k × v."""
    return np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])


@dataclass(frozen=True, slots=True)
class Pose:
    """One posed scene. Every array is read-only, so a pose may be kept (a frame
    for a contact sheet, the scene's cache) while the scene moves on.

    Global point order is the objects in load order, each object's points in
    file order; polygons are numbered the same way. The topology arrays are the
    scene's own, shared by every pose of it."""

    points: np.ndarray         # (N, 3) world coordinates of every point
    normals: np.ndarray        # (N, 3) unit vertex normals; zero for a point in no polygon
    world: np.ndarray          # (n_objects, 4, 4) world transform of each object
    poly_normals: np.ndarray   # (P, 3) unit polygon normals (Newell); zero if degenerate
    poly_vertices: np.ndarray  # int32, flat global point indices of every polygon
    poly_start: np.ndarray     # int32 (P + 1,): polygon p is poly_vertices[start[p]:start[p+1]]
    poly_object: np.ndarray    # int32 (P,): the object whose POLYGONS list holds polygon p


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


class PoseModel:
    """The static half of posing a scene: the tree, the axes and the polygon
    topology, turned at load time into the tables of `mop_pose_model`
    (csrc/pose.h), checked once, so that `pose` is one C call.

    Inside, objects are kept in slots sorted by depth in the tree (stable, so
    load order within a depth): every father's slot comes before its children's,
    which is the order in which C composes the world transforms.

    Not thread-safe: the state is copied into buffers of the model for the call."""

    def __init__(self, *, rest_points, point_object, object_father, axis_object,
                 axis_origin, axis_direction, poly_vertices, poly_start, poly_object):
        rest = np.ascontiguousarray(rest_points, dtype=np.float64).reshape(-1, 3)
        point_object = np.asarray(point_object, dtype=np.intp).reshape(-1)
        father = np.asarray(object_father, dtype=np.intp).reshape(-1)
        axis_object = np.asarray(axis_object, dtype=np.intp).reshape(-1)
        origin = np.asarray(axis_origin, dtype=np.float64).reshape(-1, 3)
        direction = np.asarray(axis_direction, dtype=np.float64).reshape(-1, 3)
        self.n_objects = n_obj = len(father)
        self.n_points = n_pts = len(rest)
        self.n_axes = n_ax = len(axis_object)

        self.poly_vertices = _frozen(np.asarray(poly_vertices, dtype=np.int32).reshape(-1).copy())
        self.poly_start = _frozen(np.asarray(poly_start, dtype=np.int32).reshape(-1).copy())
        self.poly_object = _frozen(np.asarray(poly_object, dtype=np.int32).reshape(-1).copy())
        self.n_polygons = n_poly = len(self.poly_object)
        counts = _validate(rest, point_object, father, axis_object, origin, direction,
                           self.poly_vertices, self.poly_start, self.poly_object)

        # -- the tree, by depth level
        depth = tree_depths(father)
        order = np.argsort(depth, kind="stable")      # slot -> object
        slot = np.empty(n_obj, dtype=np.intp)          # object -> slot
        slot[order] = np.arange(n_obj)
        fathers = father[order]
        slot_father = np.where(fathers >= 0, slot[np.maximum(fathers, 0)], -1)

        # -- axes: each frame an axis transform is B0 + sin θ·B1 + (1 − cos θ)·B2.
        basis = axis_basis(origin, direction)
        # Each object's axes in load order, the objects by slot: L = A1 · A2 · … · Ak.
        by_slot = np.argsort(slot[axis_object], kind="stable")
        axis_start = np.concatenate([[0], np.cumsum(np.bincount(slot[axis_object], minlength=n_obj))])

        # -- vertex normals gather, for each point, the polygons that use it: each
        # (vertex, polygon) pair once even if a polygon lists a point twice, in
        # increasing polygon order.
        # Each pair as one int64, vertex · n_poly + polygon (both below 2³¹, as
        # _validate checks), which sorts as the rows do: np.unique of the rows
        # sorted a structured view, several times slower for a large body.
        keys = np.unique(self.poly_vertices.astype(np.int64) * max(n_poly, 1)
                         + np.repeat(np.arange(n_poly, dtype=np.int64), counts))
        pairs = np.stack(np.divmod(keys, max(n_poly, 1)), axis=1).astype(np.intp)
        vertex_start = np.concatenate([[0], np.cumsum(np.bincount(pairs[:, 0], minlength=n_pts))])

        tables = {
            "slot_object": _int32(order),
            "slot_father": _int32(slot_father),
            "slot_axis_start": _int32(axis_start),
            "slot_axes": _int32(by_slot),
            "axis_basis": _frozen(np.ascontiguousarray(basis)),
            "rest": _frozen(rest.copy()),
            "point_object": _int32(point_object),
            "poly_start": self.poly_start,
            "poly_vertices": self.poly_vertices,
            "vertex_start": _int32(vertex_start),
            "vertex_polys": _int32(pairs[:, 1]),
        }
        model = ffi.new("mop_pose_model *")
        model.n_objects, model.n_axes, model.n_points = n_obj, n_ax, n_pts
        model.n_polys, model.n_corners, model.n_incidences = n_poly, len(self.poly_vertices), len(pairs)
        # The cdata of each buffer must outlive the model that points into it.
        self._buffers = []
        for name, array in tables.items():
            cdata = ffi.from_buffer("int32_t[]" if array.dtype == np.int32 else "double[]", array)
            self._buffers.append(cdata)
            setattr(model, name, cdata)
        status = lib.mop_pose_check(model)
        if status != lib.MOP_POSE_OK:
            raise RuntimeError(f"the pose tables are inconsistent: {_CHECK_FAILURES.get(status, status)}")
        self._model = model
        self._tables = tables

        # The rest points a pose with shapes blended in reads instead (`pose`'s `rest`).
        self._blended = np.zeros((n_pts, 3))
        self._rest_cdata = model.rest
        self._blended_cdata = ffi.from_buffer("double[]", self._blended)

        self._translations = np.zeros((n_obj, 3))
        self._angles = np.zeros(n_ax)
        frame = ffi.new("mop_pose_frame *")
        self._buffers += [ffi.from_buffer("double[]", self._translations),
                          ffi.from_buffer("double[]", self._angles)]
        frame.translations, frame.angles = self._buffers[-2:]
        self._frame = frame

    def pose(self, translations: np.ndarray, angles: np.ndarray, rest: np.ndarray | None = None) -> Pose:
        """Pose the scene: `translations` (n_objects, 3) in each father's frame,
        `angles` (n_axes,) in degrees, axes in load order; `rest`, the points
        in the rest frame with the shapes blended in (Scene.blended_rest), or
        None for the rest points the model was made with. A blended point is
        posed by its object's transform, as its rest place would be: the
        blend comes before the rotation."""
        self._translations[...] = translations
        self._angles[...] = angles
        if rest is not None:
            self._blended[...] = rest
        self._model.rest = self._blended_cdata if rest is not None else self._rest_cdata
        # A new block every frame, since a Pose may be kept; C writes straight
        # into it, and one block costs one allocation and one buffer export
        # where four arrays would cost four of each.
        n_pts, n_obj, n_poly = self.n_points, self.n_objects, self.n_polygons
        # The block is world | points | poly_normals | normals; a, b, c are where
        # the last three start.
        a = 16 * n_obj
        b = a + 3 * n_pts
        c = b + 3 * n_poly
        block = np.empty(c + 3 * n_pts)
        out = ffi.from_buffer("double[]", block, require_writable=True)
        frame = self._frame
        frame.world, frame.points, frame.poly_normals, frame.normals = out, out + a, out + b, out + c
        lib.mop_pose(self._model, frame)
        # cffi keeps the buffer exported while `out` lives: it must live until
        # the call returns, and need not live longer.
        del out
        block.flags.writeable = False  # and with it every view below
        return Pose(
            points=block[a:b].reshape(n_pts, 3),
            normals=block[c:].reshape(n_pts, 3),
            world=block[:a].reshape(n_obj, 4, 4),
            poly_normals=block[b:c].reshape(n_poly, 3),
            poly_vertices=self.poly_vertices,
            poly_start=self.poly_start,
            poly_object=self.poly_object,
        )


def _int32(a: np.ndarray) -> np.ndarray:
    return _frozen(np.ascontiguousarray(a, dtype=np.int32))


def _validate(rest, point_object, father, axis_object, origin, direction,
              poly_vertices, poly_start, poly_object) -> np.ndarray:
    """Raise ValueError unless the model's input is consistent: every length
    matching, every index in range, every count within int32. Returns the
    number of corners of each polygon."""
    n_obj, n_pts, n_ax, n_poly = len(father), len(rest), len(axis_object), len(poly_object)
    if max(n_obj, n_pts, n_ax, n_poly, len(poly_vertices)) > _INT32_MAX:
        raise ValueError("the scene is too large to pose")
    if len(point_object) != n_pts:
        raise ValueError(f"there are {n_pts} points but {len(point_object)} point objects")
    if len(origin) != n_ax or len(direction) != n_ax:
        raise ValueError(f"there are {n_ax} axes but {len(origin)} origins and {len(direction)} directions")
    if len(poly_start) != n_poly + 1:
        raise ValueError(f"there are {n_poly} polygons but {len(poly_start)} polygon starts")
    if not (np.all(point_object >= 0) and np.all(point_object < n_obj)):
        raise ValueError("a point belongs to no object")
    if not (np.all(father >= -1) and np.all(father < n_obj)):
        raise ValueError("an object's father is not an object")
    if not (np.all(axis_object >= 0) and np.all(axis_object < n_obj)):
        raise ValueError("an axis belongs to no object")
    counts = np.diff(poly_start.astype(np.intp))
    if poly_start[0] != 0 or poly_start[-1] != len(poly_vertices) or np.any(counts < 0):
        raise ValueError("poly_start must rise from 0 to the number of polygon corners")
    if not (np.all(poly_vertices >= 0) and np.all(poly_vertices < n_pts)):
        raise ValueError("a polygon corner is not a point")
    return counts
