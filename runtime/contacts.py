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
   frames at a time (`world_transforms`, the pose model of docs/design.md, Pose).
2. A box round each object's posed points. The broad phase: the boxes
   round a whole block of frames, sorted along one axis (`sweep_and_prune`),
   give the pairs that may meet in the block — never the list of all pairs,
   which for 5,000 objects is 12 million — and those pairs' boxes are then
   compared frame by frame. A pair whose boxes do not meet on a frame is done
   with for that frame. Memory stays bounded: a block holds at most
   BLOCK_ELEMENTS numbers of a kind, and after MAX_PAIR_FRAMES pair-frames
   whose boxes meet the check stops, saying from which frame on it did not
   look (docs/limits.md).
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
from collections.abc import Callable, Set as AbstractSet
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
# The most elements (points of a block of frames, pairs of boxes compared at
# once) an array of the check holds: a scene of many objects is posed fewer
# frames at a time, so memory stays bounded whatever the scene.
BLOCK_ELEMENTS = 2_000_000
# The check looks at pairs of objects whose boxes meet, frame by frame, up to
# this many such pair-frames in all (docs/limits.md); past it, it stops and
# says from which frame on it did not look.
MAX_PAIR_FRAMES = 2_000_000
# The poses remembered (a pair's pose already tested) and the soft trees kept:
# past these, the memory is let go and a pose seen again is tested again.
MAX_POSES = 200_000
MAX_SOFT_TREES = 20_000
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
    for obj, listed in tris_of.items():
        for t in listed:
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
    along `direction` (Rodrigues), as docs/design.md (Pose) defines an axis."""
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
    then `run` over the states of a film. `meeting` is the broad phase: it
    finds the pairs of boxes that meet (`sweep_and_prune`; the benchmark
    puts an all-pairs one beside it)."""

    def __init__(self, scene: Scene, exempt: AbstractSet[frozenset[int]] = frozenset(), meeting=None):
        self.scene = scene
        self.meeting = meeting or sweep_and_prune
        self.tree = Tree.of(scene)
        self.rest = rest_points(scene)
        self.spans = [(o.index, o.first, o.first + o.count) for o in scene.objects if o.count]
        self.parts = surfaces(scene)
        self.by_index = {s.index: s for s in self.parts}
        self.row = {s.index: i for i, s in enumerate(self.parts)}
        names = {o.name: o.index for o in scene.objects}
        touching = {frozenset((o.index, names[t])) for o in scene.objects for t in o.touches if t in names}
        skip = joined(self.parts) | touching | set(exempt)
        # The pairs never tested, as codes of their rows (smaller row × rows + larger), sorted.
        n = len(self.parts)
        rows = sorted((min(r), max(r)) for r in ([self.row[i] for i in p] for p in skip
                                                if len(p) == 2 and all(i in self.row for i in p)))
        self.skip_codes = np.unique(np.array([a * n + b for a, b in rows], dtype=np.int64))
        self.pair_count = n * (n - 1) // 2 - len(self.skip_codes)  # the pairs that may meet
        self._pair_objects: dict[tuple[int, int], tuple[int, ...]] = {}
        # Boxes are kept for each object's rigid and soft triangles apart: a
        # soft tree is made, and tested, only where its box meets the other's.
        self.subs = [(s.index, kind) for s in self.parts for kind, n in (("rigid", s.n_rigid),
                                                                          ("soft", len(s.soft))) if n]
        self.sub_row = {sub: i for i, sub in enumerate(self.subs)}
        lists = [self.by_index[o].rigid_used if kind == "rigid" else self.by_index[o].soft_used for o, kind in self.subs]
        self.sub_points = np.concatenate(lists) if lists else np.zeros(0, np.intp)
        self.sub_at = np.concatenate([[0], np.cumsum([len(x) for x in lists])[:-1]]).astype(np.intp)
        self.obj_at = np.array([self.sub_row[sub] for sub in self.subs
                                if sub[1] == "rigid" or self.by_index[sub[0]].n_rigid == 0], dtype=np.intp)
        # Frames posed at once: CHUNK, or fewer when the scene has many points.
        self.chunk = int(np.clip(BLOCK_ELEMENTS // max(len(self.rest), len(self.sub_points), 1), 1, CHUNK))
        self.soft_trees: dict[int, dict[bytes, fcl.CollisionObject]] = {s.index: {} for s in self.parts}
        self.tests = 0  # pairs tested on a frame by FCL (for the benchmarks)
        self.trees_made = 0  # soft trees made
        self.trees_dropped = 0  # of those, let go (MAX_SOFT_TREES)
        self.pair_frames = 0  # frames on which a pair's boxes met and the pair was looked at
        self.unchecked: int | None = None  # the first frame not checked, when MAX_PAIR_FRAMES stopped the check

    def all_pairs(self) -> list[tuple[int, int]]:
        """Every pair that may meet, as object indices (for small scenes: tests, the plain check)."""
        n = len(self.parts)
        codes = set(self.skip_codes.tolist())
        return [(self.parts[i].index, self.parts[j].index) for i in range(n) for j in range(i + 1, n)
                if i * n + j not in codes]

    def pair_objects(self, a: int, b: int) -> tuple[int, ...]:
        """The objects whose transforms fix a pair's geometry, the first of the pair first."""
        objects = self._pair_objects.get((a, b))
        if objects is None:
            objects = self._pair_objects[(a, b)] = (
                a, *sorted(({b} | self.by_index[a].borrows | self.by_index[b].borrows) - {a}))
        return objects

    # -- the film

    def run(self, translations: np.ndarray, angles: np.ndarray,
            exempt_frames: dict[tuple[int, int], np.ndarray] | None = None, first_frame: int = 1,
            stop: Callable[[], bool] | None = None) -> list[Penetration]:
        """Every penetration over the frames whose states are given:
        translations (F, objects, 3) and angles (F, axes), frame `first_frame`
        in row 0. `exempt_frames` maps a pair (indices, smaller first) to a
        mask over the F frames on which it is not checked. `stop` is asked
        now and then; when it says so, the check raises `Stopped`. When the
        pairs that meet add up to more than MAX_PAIR_FRAMES pair-frames, the
        check ends before the frame that passes it: `unchecked` is then
        that frame, and what was found before it is returned."""
        self.stop = stop or (lambda: False)
        runs = self._hits(translations, angles, exempt_frames or {}, first_frame)
        return self._stretches(runs, translations, angles, first_frame)

    def _hits(self, translations: np.ndarray, angles: np.ndarray, exempt_frames,
              first_frame: int) -> dict[tuple[int, int], list[list[int]]]:
        """Each pair's runs of frames in conflict, [first, last] rows."""
        n_frames = len(translations)
        runs: dict[tuple[int, int], list[list[int]]] = {}
        self.pair_frames, self.unchecked = 0, None
        if not self.pair_count:
            return runs
        exempt = {(self.row[a], self.row[b]): m for (a, b), m in exempt_frames.items()
                  if a in self.row and b in self.row}
        seen: dict[tuple[int, int], dict[bytes, bool]] = {}
        self.seen_count = 0
        lo, size = 0, self.chunk
        while lo < n_frames:
            hi = min(n_frames, lo + size)
            block = self._pose(translations[lo:hi], angles[lo:hi])
            met = self._met(block, exempt, lo, MAX_PAIR_FRAMES - self.pair_frames)
            if met is None:  # past the limit within these frames: look again at fewer, down to the one that passes
                if hi - lo > 1:
                    size = (hi - lo) // 2
                    continue
                self.unchecked = lo + first_frame
                break
            self.pair_frames += len(met[2])
            self._test_met(block, met, lo, seen, runs)
            lo, size = hi, min(self.chunk, 2 * size)
        return runs

    def _met(self, block: _Block, exempt, lo: int, limit: int):
        """The pairs whose boxes meet on some frame of a block, and on which
        frames: (rows a, rows b, frame in the block, pair of each), sorted by
        pair and frame; None when they meet on more than `limit` pair-frames.
        First the boxes round all the frames of the block: most pairs never
        come near."""
        n = len(self.parts)
        ra, rb = self.meeting(block.obj_lo.min(axis=0), block.obj_hi.max(axis=0), limit)
        if ra is None:
            return None
        keep = ~np.isin(ra.astype(np.int64) * n + rb, self.skip_codes)
        ra, rb = ra[keep], rb[keep]
        f_count = len(block.world)
        batch = max(1, BLOCK_ELEMENTS // f_count)
        frames, pairs, total = [], [], 0
        for at in range(0, len(ra), batch):
            a, b = ra[at:at + batch], rb[at:at + batch]
            near = np.ones((f_count, len(a)), bool)
            for axis in range(3):
                lo_, hi_ = block.obj_lo[:, :, axis], block.obj_hi[:, :, axis]
                near &= (lo_[:, a] <= hi_[:, b]) & (lo_[:, b] <= hi_[:, a])
            for j in (np.flatnonzero([(x, y) in exempt for x, y in zip(a.tolist(), b.tolist())])
                      if exempt else ()):
                near[:, j] &= ~exempt[(int(a[j]), int(b[j]))][lo:lo + f_count]
            column, frame_of = np.nonzero(near.T)
            total += len(column)
            if total > limit:
                return None
            pairs.append(column + at)
            frames.append(frame_of)
        pair_of = np.concatenate(pairs) if pairs else np.zeros(0, np.intp)
        return ra, rb, np.concatenate(frames) if frames else np.zeros(0, np.intp), pair_of

    def _test_met(self, block: _Block, met, lo: int, seen, runs) -> None:
        """The exact test of each pair on each frame its boxes meet: once for
        each pose of the pair (its objects' transforms relative to the first)."""
        ra, rb, frame_of, pair_of = met
        if not len(pair_of):
            return
        cuts = np.flatnonzero(np.diff(pair_of)) + 1
        for ps, fs in zip(np.split(pair_of, cuts), np.split(frame_of, cuts)):
            if self.stop():
                raise Stopped()
            a, b = self.parts[ra[ps[0]]].index, self.parts[rb[ps[0]]].index
            keys = self._key_rows(block.world, fs, self.pair_objects(a, b))
            poses, first, which = np.unique(keys.view(np.dtype((np.void, keys.dtype.itemsize * keys.shape[1]))).ravel(),
                                            return_index=True, return_inverse=True)
            known = seen.setdefault((a, b), {})
            hit = np.zeros(len(poses), bool)
            for u in np.argsort(first, kind="stable").tolist():  # in the order of the frames, as they come
                key = poses[u].tobytes()
                h = known.get(key)
                if h is None:
                    h = known[key] = self._test(a, b, block.frame(int(fs[first[u]])))
                    self.seen_count += 1
                hit[u] = h
            _extend(runs.setdefault((a, b), []), lo + fs[hit[which.ravel()]])
            if self.seen_count > MAX_POSES:  # memory stays bounded; a pose seen again is tested again
                seen.clear()
                self.seen_count = 0

    def _pose(self, translations: np.ndarray, angles: np.ndarray) -> _Block:
        """A block of frames posed, with the box round each object's rigid
        and soft triangles and round each object on each frame."""
        world = world_transforms(self.tree, translations, angles)
        points = _place(world, self.spans, self.rest)
        gathered = points[:, self.sub_points]
        sub_lo = np.minimum.reduceat(gathered, self.sub_at, axis=1)
        sub_hi = np.maximum.reduceat(gathered, self.sub_at, axis=1)
        obj_lo = np.minimum.reduceat(sub_lo, self.obj_at, axis=1)
        obj_hi = np.maximum.reduceat(sub_hi, self.obj_at, axis=1)
        return _Block(self, world, points, sub_lo, sub_hi, obj_lo, obj_hi)

    @staticmethod
    def _key_rows(world: np.ndarray, frames: np.ndarray, objects: tuple[int, ...]) -> np.ndarray:
        """For each frame, the pose of some objects relative to the first of
        them, rounded to KEY_DECIMALS: one row a frame."""
        w = world[np.ix_(frames, np.asarray(objects, dtype=np.intp))]
        base = w[:, 0]
        r_t = np.swapaxes(base[:, :3, :3], 1, 2)
        rot = r_t[:, None] @ w[:, 1:, :3, :3]
        move = (r_t[:, None] @ (w[:, 1:, :3, 3] - base[:, None, :3, 3])[..., None])[..., 0]
        rel = np.concatenate([rot.reshape(len(frames), -1), move.reshape(len(frames), -1)], axis=1)
        return np.ascontiguousarray(np.round(rel, KEY_DECIMALS) + 0.0)  # + 0.0: no −0 beside 0

    @staticmethod
    def _keys(world: np.ndarray, frames: np.ndarray, objects: tuple[int, ...]) -> list[bytes]:
        """The rows of `_key_rows` as bytes."""
        return [row.tobytes() for row in Check._key_rows(world, frames, objects)]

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
                if self.trees_made - self.trees_dropped >= MAX_SOFT_TREES:
                    for trees in self.soft_trees.values():
                        trees.clear()
                    self.trees_dropped = self.trees_made
                w = frame.world[s.index]
                local = (frame.points[s.soft_used] - w[:3, 3]) @ w[:3, :3]
                obj = self.soft_trees[s.index][key] = fcl.CollisionObject(_tree(local, s.soft_faces), fcl.Transform())
                self.trees_made += 1
        assert obj is not None  # a rigid tree is asked for only of a surface that has rigid triangles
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

    def _stretches(self, runs: dict[tuple[int, int], list[list[int]]], translations: np.ndarray,
                   angles: np.ndarray, first_frame: int) -> list[Penetration]:
        """Each pair's stretches of frames in conflict, with the deepest frame
        of each. A stretch of up to `GRID` frames is measured on every frame;
        a longer one on `GRID` frames evenly spread over it, and then on every
        frame between the two grid frames either side of the deepest of them
        (a conflict deepens and then eases, so the deepest frame is there) —
        or, when those are more than `WHOLE` frames apart, on a grid between
        them again, and so on."""
        stretches = [(k, lo, hi) for k in sorted(runs) for lo, hi in runs[k]]
        depth: dict[tuple[tuple[int, int], int], tuple[float, bool]] = {}  # (pair, frame) → (depth, b deeper)
        windows = [(k, lo, hi, hi - lo + 1 <= GRID) for k, lo, hi in stretches]  # (pair, frames, measure all)
        while windows:
            need: dict[int, list[tuple[int, int]]] = {}  # frame → the pairs to measure on it
            plans = [range(lo, hi + 1) if whole else _grid(lo, hi) for _, lo, hi, whole in windows]
            for (k, *_), frames in zip(windows, plans):
                for f in frames:
                    if (k, f) not in depth:
                        need.setdefault(f, []).append(k)
            self._measure(need, translations, angles, depth)
            narrower = []
            for (k, lo, hi, whole), grid in zip(windows, plans):
                if whole:
                    continue
                m = max(range(len(grid)), key=lambda i: (round(depth[(k, grid[i])][0], 9), -i))
                lo, hi = grid[max(m - 1, 0)], grid[min(m + 1, len(grid) - 1)]
                narrower.append((k, lo, hi, hi - lo + 1 <= WHOLE))
            windows = narrower
        names = {o.index: o.name for o in self.scene.objects}
        out = []
        for k, lo, hi in stretches:
            a, b = k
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

    def _measure(self, need: dict[int, list[tuple[int, int]]], translations, angles, depth) -> None:
        """The depth of each pair on each frame asked for, frames posed a
        block at a time; once for each pose of the pair."""
        frames = sorted(need)
        seen: dict[tuple[tuple[int, int], bytes], tuple[float, bool]] = {}
        for lo in range(0, len(frames), self.chunk):
            block_frames = np.array(frames[lo:lo + self.chunk])
            block = self._pose(translations[block_frames], angles[block_frames])
            rows: dict[tuple[int, int], list[int]] = {}  # pair → its frames in the block
            for i, f in enumerate(block_frames.tolist()):
                for k in need[f]:
                    rows.setdefault(k, []).append(i)
            for k, at in rows.items():
                if self.stop():
                    raise Stopped()
                for i, key in zip(at, self._keys(block.world, np.array(at), self.pair_objects(*k))):
                    if (k, key) not in seen:
                        seen[(k, key)] = self._depth(*k, block.frame(i))
                    depth[(k, int(block_frames[i]))] = seen[(k, key)]


GRID = 16  # a stretch longer than this is measured on a grid of frames, then around its deepest
WHOLE = 256  # around the deepest of a grid, at most this many frames are measured one by one


def _grid(lo: int, hi: int) -> list[int]:
    if hi - lo + 1 <= GRID:
        return list(range(lo, hi + 1))
    return sorted(set(np.linspace(lo, hi, GRID).round().astype(int).tolist()))


def _extend(runs: list[list[int]], frames: np.ndarray) -> None:
    """Add frames (increasing, after those of `runs`) to a pair's runs of
    frames in conflict, [first, last] each."""
    if not len(frames):
        return
    cuts = np.flatnonzero(np.diff(frames) != 1) + 1
    for part in np.split(frames, cuts):
        first, last = int(part[0]), int(part[-1])
        if runs and runs[-1][1] == first - 1:
            runs[-1][1] = last
        else:
            runs.append([first, last])


def sweep_and_prune(lo: np.ndarray, hi: np.ndarray, limit: int):
    """The pairs of boxes (corners `lo`, `hi`, one row each) that meet, as
    two arrays of rows, the smaller first; (None, None) when there are more
    than `limit`. The boxes are sorted along the axis on which they overlap
    least; each is compared only with those that start before it ends on
    that axis, in batches of at most BLOCK_ELEMENTS."""
    n = len(lo)
    none = np.zeros(0, np.intp)
    if n < 2:
        return none, none
    best = None
    for axis in range(3):
        order = np.argsort(lo[:, axis], kind="stable")
        ends = np.searchsorted(lo[order, axis], hi[order, axis], side="right")
        count = np.maximum(ends - np.arange(1, n + 1), 0)
        total = int(count.sum())
        if best is None or total < best[0]:
            best = (total, order, count)
    assert best is not None  # set on the first axis
    _, order, count = best
    before = np.concatenate([[0], np.cumsum(count)])
    found_a, found_b, found = [], [], 0
    start = 0
    while start < n:
        # As many sorted boxes as have at most BLOCK_ELEMENTS candidates between them (one at least).
        stop = max(start + 1, int(np.searchsorted(before, before[start] + BLOCK_ELEMENTS, side="right")) - 1)
        stop = min(stop, n)
        c = count[start:stop]
        k = np.repeat(np.arange(start, stop), c)
        other = k + 1 + np.arange(len(k)) - np.repeat(before[start:stop] - before[start], c)
        a, b = order[k], order[other]
        ok = np.all(lo[a] <= hi[b], axis=1) & np.all(lo[b] <= hi[a], axis=1)
        a, b = a[ok], b[ok]
        found += len(a)
        if found > limit:
            return None, None
        found_a.append(np.minimum(a, b))
        found_b.append(np.maximum(a, b))
        start = stop
    a, b = np.concatenate(found_a), np.concatenate(found_b)
    order = np.lexsort((b, a))
    return a[order], b[order]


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
