"""Interpenetration: every frame of a film in which one object's surface passes
into another's — two fingers, a finger and the palm, a car and a tree.

The test is FCL's (python-fcl, the collision library behind MoveIt), never
one written here. Each object's polygons are split once, when the check
starts, into triangles of two kinds:

* *rigid* triangles, all of whose points are the object's own. They keep
  their shape, so each object's rigid triangles are one FCL bounding-volume
  tree, built once in the object's rest coordinates; a frame only gives it the
  object's world transform.
* *soft* triangles, which borrow points of the father or the brother: the skin
  across a joint, which stretches as the joint turns. Their shape changes
  from frame to frame, so they are placed where the frame's pose puts them and
  made into a small tree of their own, only on the frames that need it.

Objects joined by a point (a polygon of one uses a point of the other, or
both use one point: a father and the son whose skin borrows his ring) are
meant to touch and are never tested against each other, nor are pairs
exempted by TOUCH (in a body file, or by a MOP statement over some frames).
Every other pair is tested whole, every triangle of each.

Most pairs are far apart on most frames, and most frames repeat a pose: the
test is staged so that the expensive part runs rarely.

1. The world transform of every object on every frame, in numpy, a block of
   frames at a time (`world_transforms`, the pose model of DESIGN §3).
2. A box round each object's posed points; pairs whose boxes do not overlap
   are done with for that frame.
3. A pair's geometry is fixed by the transforms of its objects (and of the
   objects they borrow points from) relative to the first of them. Frames
   whose relative transforms agree to `KEY_DECIMALS` places give the same
   answer, so each such pose is tested once: a hand that sways with its
   fingers still is tested once for the whole sway.
4. FCL tests the two surfaces; if they do not cross, a closed object may
   still hold the other entirely inside it (a small box inside a big one),
   which the generalised winding number at one point of the other settles.

A crossing is a conflict; so is one object inside another's closed surface.
How deep the conflict goes (the frame a report calls the deepest) is the
farthest that a point of one object's surface (its points and the centres of
its triangles) lies inside the other's closed surface, measured to the
nearest point of that surface; FCL's own penetration depth is not a distance
for triangle meshes. An object's surface counts as closed when every edge of
its triangles is shared by two of them, once the openings where it joins
another object (a finger's end, the palm's rings) are capped. docs/mop.md
("Conflicts") says the same for the user."""

from __future__ import annotations

from dataclasses import dataclass, field
from collections.abc import Callable
from typing import TYPE_CHECKING

import fcl
import numpy as np

from .pose import tree_depths

if TYPE_CHECKING:
    from .scene import Scene

# Relative transforms equal to this many decimal places are one pose.
KEY_DECIMALS = 9
# Frames posed at once: enough to keep numpy busy, few enough to keep memory small.
CHUNK = 512
# A point is inside a closed surface when the surface winds round it at least half a time.
INSIDE = 0.5


class Stopped(Exception):
    """The check was asked to stop (the language server: the text changed)."""


# ---------------------------------------------------------------- the objects as collision geometry

@dataclass(eq=False)
class Surface:
    """One object's triangles: `tris` rows of global point indices (rigid
    ones first), its rigid tree in rest coordinates, and what closes it."""

    index: int
    name: str
    tris: np.ndarray  # (n, 3) global point indices
    n_rigid: int  # tris[:n_rigid] are rigid, the rest soft
    used: np.ndarray  # the global points its triangles use
    rigid_used: np.ndarray  # the global points its rigid triangles use
    soft_used: np.ndarray  # the global points its soft triangles use
    soft_faces: np.ndarray  # its soft triangles, numbered in soft_used
    borrows: frozenset[int]  # the other objects whose points its triangles use
    rigid: fcl.CollisionObject | None
    caps: np.ndarray  # (k, 2) directed edges (b, a) of its openings, each closed by a triangle to its loop's centre
    cap_loop: np.ndarray  # (k,) the loop of each cap edge
    loops: list[np.ndarray]  # the points of each opening
    closed: bool
    depth: int  # in the tree: a root is 0

    @property
    def soft(self) -> np.ndarray:
        return self.tris[self.n_rigid:]


def _fan(vertices: np.ndarray) -> list[tuple[int, int, int]]:
    """A polygon as triangles round its first point."""
    return [(int(vertices[0]), int(vertices[i]), int(vertices[i + 1])) for i in range(1, len(vertices) - 1)]


def _openings(tris: np.ndarray, shared: set[int]):
    """The boundary of a triangle set, as directed edges to cap, the loop
    each belongs to and the points of each loop; and whether the set is
    closed once every loop whose points all belong to another object's
    polygons too (a joint) is capped."""
    edges: dict[tuple[int, int], int] = {}
    for a, b, c in tris.tolist():
        for e in ((a, b), (b, c), (c, a)):
            key = (min(e), max(e))
            edges[key] = edges.get(key, 0) + 1
    if any(n > 2 for n in edges.values()):
        return np.zeros((0, 2), int), np.zeros(0, int), [], False
    directed = [(a, b) for t in tris.tolist() for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))
                if edges[(min(a, b), max(a, b))] == 1]
    parent: dict[int, int] = {}

    def find(x: int) -> int:
        while parent.setdefault(x, x) != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for a, b in directed:
        parent[find(a)] = find(b)
    roots = sorted({find(a) for a, _ in directed})
    loop_of = {r: i for i, r in enumerate(roots)}
    loops = [np.array(sorted({p for e in directed for p in e if find(p) == r}), dtype=np.intp) for r in roots]
    closed = all(set(loop.tolist()) <= shared for loop in loops)
    caps = np.array([(b, a) for a, b in directed], dtype=np.intp).reshape(-1, 2)
    return caps, np.array([loop_of[find(a)] for a, _ in directed], dtype=np.intp), loops, closed


def surfaces(scene: Scene) -> list[Surface]:
    """Every object of the scene as collision geometry (objects with no
    polygons are left out)."""
    pose = scene.pose()
    owner = np.repeat(np.arange(len(scene.objects)), [o.count for o in scene.objects])
    rest = rest_points(scene)
    depth = tree_depths(np.array([o.father.index if o.father else -1 for o in scene.objects], dtype=np.intp))
    tris_of: dict[int, list] = {o.index: [] for o in scene.objects}
    starts = pose.poly_start
    for p, obj in enumerate(pose.poly_object.tolist()):
        tris_of[obj].extend(_fan(pose.poly_vertices[starts[p]:starts[p + 1]]))
    users: dict[int, set[int]] = {}  # point → the objects whose triangles use it
    for obj, tris in tris_of.items():
        for t in tris:
            for p in t:
                users.setdefault(p, set()).add(obj)
    out = []
    for o in scene.objects:
        tris = np.array(tris_of[o.index], dtype=np.intp).reshape(-1, 3)
        if not len(tris):
            continue
        own = owner[tris] == o.index
        rigid_rows, soft_rows = tris[own.all(axis=1)], tris[~own.all(axis=1)]
        ordered = np.concatenate([rigid_rows, soft_rows])
        used = np.unique(ordered)
        shared = {p for p in used.tolist() if len(users.get(p, ())) > 1 or owner[p] != o.index}
        caps, cap_loop, loops, closed = _openings(ordered, shared)
        soft_used, soft_faces = np.unique(soft_rows, return_inverse=True)
        out.append(Surface(o.index, o.name, ordered, len(rigid_rows), used, np.unique(rigid_rows), soft_used,
                           soft_faces.reshape(-1, 3).astype(np.int64),
                           frozenset(int(owner[p]) for p in used if owner[p] != o.index),
                           _rigid_object(rest, rigid_rows), caps, cap_loop, loops, closed, int(depth[o.index])))
    return out


def rest_points(scene: Scene) -> np.ndarray:
    """Every point of the scene where its body file puts it, in global order."""
    out = np.zeros((sum(o.count for o in scene.objects), 3))
    for o in scene.objects:
        for n in o.point_numbers:
            out[o.point_index[n]] = scene.rest_point(o, n)
    return out


def _rigid_object(rest: np.ndarray, tris: np.ndarray) -> fcl.CollisionObject | None:
    """The rigid triangles as one FCL tree, in rest coordinates."""
    if not len(tris):
        return None
    points, faces = np.unique(tris, return_inverse=True)
    model = fcl.BVHModel()
    model.beginModel(len(points), len(tris))
    model.addSubModel(rest[points], faces.reshape(-1, 3).astype(np.int64))
    model.endModel()
    return fcl.CollisionObject(model, fcl.Transform())


def joined(parts: list[Surface]) -> set[frozenset[int]]:
    """The pairs of objects that share a point: a polygon of one uses a point
    of the other, or both use one point."""
    out = set()
    by_point: dict[int, list[int]] = {}
    for s in parts:
        for other in s.borrows:
            out.add(frozenset((s.index, other)))
        for p in s.used.tolist():
            by_point.setdefault(p, []).append(s.index)
    for users in by_point.values():
        for i, a in enumerate(users):
            for b in users[i + 1:]:
                out.add(frozenset((a, b)))
    return out


# ---------------------------------------------------------------- the pose of every frame

@dataclass(frozen=True)
class Tree:
    """What the pose model needs of a scene, as arrays: the objects fathers
    first, and each object's axes in order."""

    order: np.ndarray  # objects, fathers before sons
    father: np.ndarray  # each object's father, −1 for a root
    axes: list[list[tuple[int, np.ndarray, np.ndarray]]]  # per object: (slot, origin, direction)

    @classmethod
    def of(cls, scene: Scene) -> Tree:
        father = np.array([o.father.index if o.father else -1 for o in scene.objects], dtype=np.intp)
        order = np.argsort(tree_depths(father), kind="stable")
        axes = [[(a.slot, np.asarray(a.origin, float), np.asarray(a.direction, float)) for a in o.axes]
                for o in scene.objects]
        return cls(order, father, axes)


def _turns(origin: np.ndarray, direction: np.ndarray, degrees: np.ndarray) -> np.ndarray:
    """(F, 4, 4): the rotation by each angle about the line through `origin`
    along `direction` (Rodrigues), as DESIGN §3 defines an axis."""
    k = direction
    cross = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    theta = np.radians(degrees)[:, None, None]
    r = np.eye(3) + np.sin(theta) * cross + (1.0 - np.cos(theta)) * (cross @ cross)
    m = np.zeros((len(degrees), 4, 4))
    m[:, :3, :3] = r
    m[:, :3, 3] = origin - r @ origin
    m[:, 3, 3] = 1.0
    return m


def world_transforms(tree: Tree, translations: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """(F, objects, 4, 4): each object's world transform on each of F frames,
    from each frame's translations (F, objects, 3) and angles (F, axes):
    `W = W(father) · T(d) · R1(θ1) · … · Rk(θk)`."""
    n_frames, n_obj = translations.shape[0], translations.shape[1]
    world = np.zeros((n_frames, n_obj, 4, 4))
    for o in tree.order.tolist():
        local = np.zeros((n_frames, 4, 4))
        local[:] = np.eye(4)
        local[:, :3, 3] = translations[:, o]
        for slot, origin, direction in tree.axes[o]:
            local = local @ _turns(origin, direction, angles[:, slot])
        f = tree.father[o]
        world[:, o] = local if f < 0 else world[:, f] @ local
    return world


def _place(world: np.ndarray, spans: list[tuple[int, int, int]], rest: np.ndarray) -> np.ndarray:
    """(F, points, 3): the points posed by their owners' transforms; `spans`
    gives each object's points as (object, first, end)."""
    out = np.empty((len(world), len(rest), 3))
    for o, a, b in spans:
        w = world[:, o]
        out[:, a:b] = rest[a:b] @ np.swapaxes(w[:, :3, :3], 1, 2) + w[:, None, :3, 3]
    return out


# ---------------------------------------------------------------- geometry the test needs

def winding_numbers(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """How many times a closed triangle surface winds round each point (the
    generalised winding number, Jacobson et al. 2013, from Van Oosterom and
    Strackee's solid angle): 1 inside, 0 outside, −1 inside a surface turned
    inside out. `triangles` is (t, 3, 3)."""
    p = points[:, None, :]
    ax, ay, az = (triangles[None, :, 0, k] - p[..., k] for k in range(3))
    bx, by, bz = (triangles[None, :, 1, k] - p[..., k] for k in range(3))
    cx, cy, cz = (triangles[None, :, 2, k] - p[..., k] for k in range(3))
    la = np.sqrt(ax * ax + ay * ay + az * az)
    lb = np.sqrt(bx * bx + by * by + bz * bz)
    lc = np.sqrt(cx * cx + cy * cy + cz * cz)
    det = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
    den = la * lb * lc + (ax * bx + ay * by + az * bz) * lc + (bx * cx + by * cy + bz * cz) * la \
        + (cx * ax + cy * ay + cz * az) * lb
    return np.arctan2(det, den).sum(axis=1) / (2.0 * np.pi)


_POINT = fcl.Sphere(0.0)


def distances(points: np.ndarray, surfaces_: list[fcl.CollisionObject]) -> np.ndarray:
    """The distance from each point to the nearest of the FCL objects."""
    probe = fcl.CollisionObject(_POINT, fcl.Transform())
    out = np.full(len(points), np.inf)
    for i, p in enumerate(points):
        probe.setTranslation(p)
        for s in surfaces_:
            result = fcl.DistanceResult()
            out[i] = min(out[i], fcl.distance(s, probe, fcl.DistanceRequest(), result))
    return out


def _meet(a, b) -> bool:
    """Whether two boxes, (low, high) corners as lists, meet."""
    (alo, ahi), (blo, bhi) = a, b
    return alo[0] <= bhi[0] and blo[0] <= ahi[0] and alo[1] <= bhi[1] and blo[1] <= ahi[1] \
        and alo[2] <= bhi[2] and blo[2] <= ahi[2]


def _transform(w: np.ndarray) -> fcl.Transform:
    return fcl.Transform(np.ascontiguousarray(w[:3, :3]), np.ascontiguousarray(w[:3, 3]))


def _tree(points: np.ndarray, faces: np.ndarray) -> fcl.BVHModel:
    model = fcl.BVHModel()
    model.beginModel(len(points), len(faces))
    model.addSubModel(points, faces)
    model.endModel()
    return model


# ---------------------------------------------------------------- the check

@dataclass(frozen=True)
class Penetration:
    """A stretch of frames in which two objects' surfaces pass into each
    other. `into` is the object that the other (`subject`) passes into: the
    one reached deepest, or, when neither is closed, the one higher in the
    tree. `depth` is at the worst frame, 0 when neither surface is closed."""

    subject: str
    into: str
    first: int
    last: int
    worst: int
    depth: float
    pair: tuple[int, int]  # the objects' indices, subject first


@dataclass
class _Frame:
    """What one frame's tests need: its transforms and posed points, and what
    has been made for it so far (FCL transforms, capped surfaces)."""

    world: np.ndarray  # (objects, 4, 4)
    points: np.ndarray  # (points, 3)
    sub_lo: np.ndarray  # (rigid and soft parts, 3): the boxes round each
    sub_hi: np.ndarray
    obj_lo: np.ndarray  # (objects with triangles, 3)
    obj_hi: np.ndarray
    transforms: dict[int, fcl.Transform] = field(default_factory=dict)
    closed: dict[int, np.ndarray] = field(default_factory=dict)
    boxes: dict[int, tuple] = field(default_factory=dict)
    soft_keys: dict[int, bytes] = field(default_factory=dict)

    def soft_key(self, s: Surface) -> bytes:
        """The pose of the objects a surface borrows points from, relative to it."""
        key = self.soft_keys.get(s.index)
        if key is None:
            key = self.soft_keys[s.index] = Check._keys(self.world[None], np.zeros(1, int),
                                                        (s.index, *sorted(s.borrows)))[0]
        return key

    def transform(self, obj: int) -> fcl.Transform:
        t = self.transforms.get(obj)
        if t is None:
            t = self.transforms[obj] = _transform(self.world[obj])
        return t

    def box(self, sub: int) -> tuple:
        """A part's box as lists, for comparing in Python."""
        b = self.boxes.get(sub)
        if b is None:
            b = self.boxes[sub] = (self.sub_lo[sub].tolist(), self.sub_hi[sub].tolist())
        return b


class Check:
    """The interpenetration check of one scene: its geometry, built once,
    then `run` over the states of a film."""

    def __init__(self, scene: Scene, exempt: set[frozenset[int]] = frozenset()):
        self.scene = scene
        self.tree = Tree.of(scene)
        self.rest = rest_points(scene)
        self.spans = [(o.index, o.first, o.first + o.count) for o in scene.objects if o.count]
        self.parts = surfaces(scene)
        self.by_index = {s.index: s for s in self.parts}
        names = {o.name: o.index for o in scene.objects}
        touching = {frozenset((o.index, names[t])) for o in scene.objects for t in o.touches if t in names}
        skip = joined(self.parts) | touching | set(exempt)
        self.pairs = [(a.index, b.index) for i, a in enumerate(self.parts) for b in self.parts[i + 1:]
                      if frozenset((a.index, b.index)) not in skip]
        # The objects whose transforms fix each pair's geometry, the first of the pair first.
        self.pair_objects = [(a, *sorted(({b} | self.by_index[a].borrows | self.by_index[b].borrows) - {a}))
                             for a, b in self.pairs]
        # Boxes are kept for each object's rigid and soft triangles apart: a
        # soft tree is made, and tested, only where its box meets the other's.
        self.subs = [(s.index, kind) for s in self.parts for kind, n in (("rigid", s.n_rigid),
                                                                          ("soft", len(s.soft))) if n]
        self.sub_row = {sub: i for i, sub in enumerate(self.subs)}
        lists = [self.by_index[o].rigid_used if kind == "rigid" else self.by_index[o].soft_used for o, kind in self.subs]
        self.sub_points = np.concatenate(lists)
        self.sub_at = np.concatenate([[0], np.cumsum([len(x) for x in lists])[:-1]])
        self.row = {s.index: i for i, s in enumerate(self.parts)}
        self.obj_at = np.array([self.sub_row[sub] for sub in self.subs
                                if sub[1] == "rigid" or self.by_index[sub[0]].n_rigid == 0])
        self.soft_trees: dict[int, dict[bytes, fcl.CollisionObject]] = {s.index: {} for s in self.parts}
        self.tests = 0  # pairs tested on a frame by FCL (for the benchmarks)
        self.trees_made = 0  # soft trees made

    # -- the film

    def run(self, translations: np.ndarray, angles: np.ndarray,
            exempt_frames: dict[tuple[int, int], np.ndarray] | None = None, first_frame: int = 1,
            stop: Callable[[], bool] | None = None) -> list[Penetration]:
        """Every penetration over the frames whose states are given:
        translations (F, objects, 3) and angles (F, axes), frame `first_frame`
        in row 0. `exempt_frames` maps a pair (indices, smaller first) to a
        mask over the F frames on which it is not checked. `stop` is asked
        now and then; when it says so, the check raises `Stopped`."""
        self.stop = stop or (lambda: False)
        hits = self._hits(translations, angles, exempt_frames or {})
        return self._stretches(hits, translations, angles, first_frame)

    def _hits(self, translations: np.ndarray, angles: np.ndarray, exempt_frames) -> np.ndarray:
        """(pairs, F): whether each pair is in conflict on each frame."""
        n_frames, n_pairs = len(translations), len(self.pairs)
        hits = np.zeros((n_pairs, n_frames), bool)
        if not n_pairs:
            return hits
        row_a = np.array([self.row[a] for a, _ in self.pairs])
        row_b = np.array([self.row[b] for _, b in self.pairs])
        exempt = [(k, exempt_frames[p]) for k, p in enumerate(self.pairs) if p in exempt_frames]
        seen: list[dict[bytes, bool]] = [{} for _ in self.pairs]
        # Frames a block: the boxes of every pair on every frame of a block are compared at once.
        chunk = int(np.clip(2_000_000 // n_pairs, 16, CHUNK))
        for lo in range(0, n_frames, chunk):
            hi = min(n_frames, lo + chunk)
            frames, near, which = self._block(translations[lo:hi], angles[lo:hi], row_a, row_b)
            for k, mask in exempt:
                at = np.searchsorted(which, k)
                if at < len(which) and which[at] == k:
                    near[:, at] &= ~mask[lo:hi]
            column, frame_of = np.nonzero(near.T)
            if not len(column):
                continue
            pair_of = which[column]
            cuts = np.flatnonzero(np.diff(pair_of)) + 1
            for ks, fs in zip(np.split(pair_of, cuts), np.split(frame_of, cuts)):
                if self.stop():
                    raise Stopped()
                k = int(ks[0])
                a, b = self.pairs[k]
                for f, key in zip(fs.tolist(), self._keys(frames.world, fs, self.pair_objects[k])):
                    hit = seen[k].get(key)
                    if hit is None:
                        hit = seen[k][key] = self._test(a, b, frames.frame(f))
                    hits[k, lo + f] = hit
        return hits

    def _block(self, translations: np.ndarray, angles: np.ndarray, row_a, row_b):
        """A block of frames posed; the pairs (of `row_a`, `row_b`) whose boxes
        meet on some frame of it, and on which frames: (F, those pairs)."""
        world = world_transforms(self.tree, translations, angles)
        points = _place(world, self.spans, self.rest)
        gathered = points[:, self.sub_points]
        sub_lo = np.minimum.reduceat(gathered, self.sub_at, axis=1)
        sub_hi = np.maximum.reduceat(gathered, self.sub_at, axis=1)
        obj_lo = np.minimum.reduceat(sub_lo, self.obj_at, axis=1)
        obj_hi = np.maximum.reduceat(sub_hi, self.obj_at, axis=1)
        # First the boxes round all the frames of the block: most pairs never come near.
        all_lo, all_hi = obj_lo.min(axis=0), obj_hi.max(axis=0)
        which = np.flatnonzero(np.all(all_lo[row_a] <= all_hi[row_b], axis=1) &
                               np.all(all_lo[row_b] <= all_hi[row_a], axis=1))
        ra, rb = row_a[which], row_b[which]
        near = np.ones((len(world), len(which)), bool)
        for axis in range(3):
            lo_, hi_ = obj_lo[:, :, axis], obj_hi[:, :, axis]
            near &= (lo_[:, ra] <= hi_[:, rb]) & (lo_[:, rb] <= hi_[:, ra])
        return _Block(self, world, points, sub_lo, sub_hi, obj_lo, obj_hi), near, which

    @staticmethod
    def _keys(world: np.ndarray, frames: np.ndarray, objects: tuple[int, ...]) -> list[bytes]:
        """For each frame, the pose of some objects relative to the first of them."""
        w = world[np.ix_(frames, objects)]
        base = w[:, 0]
        r_t = np.swapaxes(base[:, :3, :3], 1, 2)
        rot = r_t[:, None] @ w[:, 1:, :3, :3]
        move = (r_t[:, None] @ (w[:, 1:, :3, 3] - base[:, None, :3, 3])[..., None])[..., 0]
        rel = np.concatenate([rot.reshape(len(frames), -1), move.reshape(len(frames), -1)], axis=1)
        keys = np.round(rel, KEY_DECIMALS) + 0.0  # + 0.0: no −0 beside 0
        return [row.tobytes() for row in keys]

    # -- one pair on one frame

    def _test(self, a: int, b: int, frame: _Frame) -> bool:
        """Whether two objects are in conflict on a frame: their surfaces cross,
        or one's closed surface holds the other."""
        self.tests += 1
        sa, sb = self.by_index[a], self.by_index[b]
        if self._cross(sa, sb, frame):
            return True
        ra, rb = self.row[a], self.row[b]
        lo, hi = frame.obj_lo, frame.obj_hi
        inside = lambda x, y: bool(np.all(lo[x] >= lo[y]) and np.all(hi[x] <= hi[y]))
        return bool((sb.closed and inside(ra, rb) and self._holds(sb, frame, frame.points[sa.used[:1]])) or
                    (sa.closed and inside(rb, ra) and self._holds(sa, frame, frame.points[sb.used[:1]])))

    def _depth(self, a: int, b: int, frame: _Frame) -> tuple[float, bool]:
        """How deep a conflict goes on a frame, and whether b is the one that
        reaches deeper into a."""
        sa, sb = self.by_index[a], self.by_index[b]
        ra, rb = self.row[a], self.row[b]
        into_b = self._reach(sa, sb, frame, frame.obj_lo[rb], frame.obj_hi[rb])
        into_a = self._reach(sb, sa, frame, frame.obj_lo[ra], frame.obj_hi[ra])
        return max(into_a, into_b), into_a > into_b

    def _sub_object(self, s: Surface, kind: str, frame: _Frame) -> fcl.CollisionObject:
        """An object's rigid or soft FCL tree, placed by its transform for the
        frame. A soft tree is made in the object's own coordinates for the
        pose of the objects it borrows from, and kept for when that pose comes
        again (a finger held bent while the hand moves)."""
        if kind == "rigid":
            obj = s.rigid
        else:
            key = frame.soft_key(s)
            obj = self.soft_trees[s.index].get(key)
            if obj is None:
                w = frame.world[s.index]
                local = (frame.points[s.soft_used] - w[:3, 3]) @ w[:3, :3]
                obj = self.soft_trees[s.index][key] = fcl.CollisionObject(_tree(local, s.soft_faces), fcl.Transform())
                self.trees_made += 1
        obj.setTransform(frame.transform(s.index))
        return obj

    def _cross(self, sa: Surface, sb: Surface, frame: _Frame) -> bool:
        """Whether the two surfaces cross: each rigid or soft tree of one
        against each of the other whose boxes meet."""
        request = fcl.CollisionRequest()
        for ka in ("rigid", "soft"):
            x = self.sub_row.get((sa.index, ka))
            if x is None:
                continue
            for kb in ("rigid", "soft"):
                y = self.sub_row.get((sb.index, kb))
                if y is None or not _meet(frame.box(x), frame.box(y)):
                    continue
                if fcl.collide(self._sub_object(sa, ka, frame), self._sub_object(sb, kb, frame), request,
                               fcl.CollisionResult()):
                    return True
        return False

    def _placed(self, s: Surface, frame: _Frame) -> list[fcl.CollisionObject]:
        return [self._sub_object(s, kind, frame) for kind in ("rigid", "soft") if (s.index, kind) in self.sub_row]

    def _closed_triangles(self, s: Surface, frame: _Frame) -> np.ndarray:
        """(t, 3, 3): an object's triangles where the frame puts them, with
        its openings capped by a fan to each opening's centre."""
        tris = frame.closed.get(s.index)
        if tris is not None:
            return tris
        tris = frame.points[s.tris]
        if len(s.caps):
            centres = np.array([frame.points[loop].mean(axis=0) for loop in s.loops])
            caps = np.stack([frame.points[s.caps[:, 0]], frame.points[s.caps[:, 1]], centres[s.cap_loop]], axis=1)
            tris = np.concatenate([tris, caps])
        frame.closed[s.index] = tris
        return tris

    def _holds(self, s: Surface, frame: _Frame, points: np.ndarray) -> bool:
        """Whether a closed surface holds the points inside it."""
        return bool(np.all(np.abs(winding_numbers(points, self._closed_triangles(s, frame))) >= INSIDE))

    def _reach(self, s: Surface, into: Surface, frame: _Frame, box_lo: np.ndarray, box_hi: np.ndarray) -> float:
        """How far the surface of `s` reaches inside the closed surface of
        `into`: the farthest of its points and triangle centres inside, from
        the nearest point of that surface; 0 when `into` is not closed."""
        if not into.closed:
            return 0.0
        samples = np.concatenate([frame.points[s.used], frame.points[s.tris].mean(axis=1)])
        samples = samples[np.all((samples >= box_lo) & (samples <= box_hi), axis=1)]
        if not len(samples):
            return 0.0
        inside = samples[np.abs(winding_numbers(samples, self._closed_triangles(into, frame))) >= INSIDE]
        if not len(inside):
            return 0.0
        return float(distances(inside, self._placed(into, frame)).max())

    # -- stretches

    def _stretches(self, hits: np.ndarray, translations: np.ndarray, angles: np.ndarray,
                   first_frame: int) -> list[Penetration]:
        """Each pair's stretches of frames in conflict, with the deepest frame
        of each. A stretch of up to `GRID` frames is measured on every frame;
        a longer one on `GRID` frames evenly spread over it, and then on every
        frame between the two grid frames either side of the deepest of them
        (a conflict deepens and then eases, so the deepest frame is there)."""
        from .limits import stretches

        runs = [(k, lo, hi) for k in range(len(self.pairs)) for lo, hi in stretches(hits[k])]
        depth: dict[tuple[int, int], tuple[float, bool]] = {}  # (pair, frame) → (depth, the second deeper)
        for refine in (False, True):
            need: dict[int, list[int]] = {}  # frame → the pairs to measure on it
            for k, lo, hi in runs:
                grid = _grid(lo, hi)
                if refine:
                    if len(grid) == hi - lo + 1:
                        continue
                    m = max(range(len(grid)), key=lambda i: (round(depth[(k, grid[i])][0], 9), -i))
                    grid = range(grid[max(m - 1, 0)], grid[min(m + 1, len(grid) - 1)] + 1)
                for f in grid:
                    if (k, f) not in depth:
                        need.setdefault(f, []).append(k)
            self._measure(need, translations, angles, depth)
        names = {o.index: o.name for o in self.scene.objects}
        out = []
        for k, lo, hi in runs:
            a, b = self.pairs[k]
            measured = [(round(depth[(k, f)][0], 9), -f) for f in range(lo, hi + 1) if (k, f) in depth]
            d, w = max(measured)
            w = -w
            if d > 0.0:
                subject_is_b = depth[(k, w)][1]
            else:  # no depth to go by: the one lower in the tree moved into the other
                subject_is_b = self.by_index[b].depth > self.by_index[a].depth
            s, t = (b, a) if subject_is_b else (a, b)
            out.append(Penetration(names[s], names[t], lo + first_frame, hi + first_frame, w + first_frame,
                                   float(depth[(k, w)][0]), (s, t)))
        return sorted(out, key=lambda p: (p.first, p.last, p.subject, p.into))

    def _measure(self, need: dict[int, list[int]], translations, angles, depth) -> None:
        """The depth of each pair on each frame asked for, frames posed a block at a time."""
        frames = sorted(need)
        seen: dict[tuple[int, bytes], tuple[float, bool]] = {}
        for lo in range(0, len(frames), CHUNK):
            block_frames = np.array(frames[lo:lo + CHUNK])
            block = self._block(translations[block_frames], angles[block_frames], np.zeros(0, int), np.zeros(0, int))[0]
            for i, f in enumerate(block_frames.tolist()):
                if self.stop():
                    raise Stopped()
                for k in need[f]:
                    a, b = self.pairs[k]
                    key = (k, self._keys(block.world, np.array([i]), self.pair_objects[k])[0])
                    if key not in seen:
                        seen[key] = self._depth(a, b, block.frame(i))
                    depth[(k, f)] = seen[key]


GRID = 16  # a stretch longer than this is measured on a grid of frames, then around its deepest


def _grid(lo: int, hi: int) -> list[int]:
    if hi - lo + 1 <= GRID:
        return list(range(lo, hi + 1))
    return sorted(set(np.linspace(lo, hi, GRID).round().astype(int).tolist()))


@dataclass
class _Block:
    """A block of frames posed: what a frame of it is made from."""

    check: Check
    world: np.ndarray
    points: np.ndarray
    sub_lo: np.ndarray
    sub_hi: np.ndarray
    obj_lo: np.ndarray
    obj_hi: np.ndarray
    made: dict[int, _Frame] = field(default_factory=dict)

    def frame(self, i: int) -> _Frame:
        f = self.made.get(i)
        if f is None:
            f = self.made[i] = _Frame(self.world[i], self.points[i], self.sub_lo[i], self.sub_hi[i],
                                      self.obj_lo[i], self.obj_hi[i])
        return f
