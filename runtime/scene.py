"""The scene (docs/design.md, Pose): every object of the bodies loaded so far, and the
state that MOTION changes — a translation per object, an angle per axis.

Loading a body file is `body.py`'s work up to the last check; the scene only
commits what the checker passed, so nothing here fails on a user's file. The
state lives in numpy arrays and the static structure in a `PoseModel`, so that
posing a frame is one call into C (`pose.py`). Lookups by name raise
`MopError` with no span; the caller (the VM, the compiler, the REPL) knows
which instruction asked and attaches its span.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .body import Draft, Ref, check_body, parse_body, read_body_text
from .errors import MopError, Span, did_you_mean
from .opcodes import MAGNITUDE, MAX_MAGNITUDE, SHAPE, check_operand, check_operands
from .pose import Pose, PoseModel, axis_direction

if TYPE_CHECKING:
    from .raster import Mesh
    from .subdivide import SubdividedMesh


def unknown_object(name: str, names) -> str:
    """What to say of an object name that no loaded body has: the nearest
    name, or, when nothing is loaded at all, that the LOAD is missing (a
    program without its LOAD line would otherwise get one puzzling error for
    every object it names)."""
    names = list(names)
    if not names:
        return f"unknown object '{name}': no body is loaded; LOAD \"FILE.body\" loads one"
    return f"unknown object '{name}'{did_you_mean(name, names)}"


# ---------------------------------------------------------------- the scene's objects

@dataclass(slots=True)
class Axis:
    """An axis of rotation, in the rest frame: through `origin`, along unit
    `direction`; `slot` is its place in the scene's angle array; `range`,
    the lowest and highest angle it may take (its RANGE), or None."""

    number: int
    origin: np.ndarray
    direction: np.ndarray
    positions: dict[str, float]
    slot: int
    span: Span | None = None
    range: tuple[float, float] | None = None


@dataclass(slots=True)
class Shape:
    """A shape of an object (its body file's SHAPE section): the global
    indices of the points it gives and each one's offset from its rest
    place; `slot` is its place in the scene's weight array."""

    name: str
    slot: int
    indices: np.ndarray  # (n,) intp: global point indices
    offsets: np.ndarray  # (n, 3): shape − rest, in the rest frame
    span: Span | None = None
    # The offsets laid out over the points from the shape's first to its last,
    # zero between (an object's points are consecutive): one slice to add,
    # where indexing point by point cost more than the pose itself. None when
    # that run is much longer than the shape, so memory stays the shape's size.
    run_start: int = 0
    run_offsets: np.ndarray | None = None

    def __post_init__(self) -> None:
        if len(self.indices):
            start, stop = int(self.indices.min()), int(self.indices.max()) + 1
            if stop - start <= 4 * len(self.indices):
                self.run_start = start
                self.run_offsets = np.zeros((stop - start, 3))
                self.run_offsets[self.indices - start] = self.offsets

    @property
    def count(self) -> int:
        return len(self.indices)

    def add_to(self, points: np.ndarray, weight: float) -> None:
        """points += weight · (shape − rest), for the points the shape gives."""
        if self.run_offsets is not None:
            points[self.run_start:self.run_start + len(self.run_offsets)] += weight * self.run_offsets
        else:
            points[self.indices] += weight * self.offsets  # a shape's indices are distinct


@dataclass(slots=True, eq=False)
class SceneObject:
    """One object of the scene. Its points are `first : first + count` of the
    scene's global point array, its polygons `polygons` of the global polygon
    numbering; its state (translation, angles) lives in the scene's arrays."""

    name: str
    index: int
    father: SceneObject | None
    brother: SceneObject | None
    color: tuple[float, float, float]
    point_numbers: list[int]
    first: int
    count: int
    axes: list[Axis]
    polygons: slice
    file: str = ""
    span: Span | None = None
    point_index: dict[int, int] = field(default_factory=dict)  # point number -> global index
    touches: tuple[str, ...] = ()  # the objects its TOUCH= lines say it is meant to touch
    reference: int | None = None  # global index of its reference point (REFERENCE=, else its first); None: no points
    shapes: dict[str, Shape] = field(default_factory=dict)  # its SHAPE sections, in file order

    def __repr__(self) -> str:
        return f"SceneObject({self.name!r}, index={self.index})"


@dataclass(frozen=True, slots=True)
class SceneState:
    """A snapshot of what MOTION changes: every translation, every angle and
    every shape's weight (None: every weight 0)."""

    translations: np.ndarray
    axis_angles: np.ndarray
    shape_weights: np.ndarray | None = None



# ---------------------------------------------------------------- the scene

class Scene:
    """Every object loaded so far, their state, and their pose.

    State arrays (replaced, longer, when a body is loaded):
    `translations` (n_objects, 3), each object's d in its father's frame, and
    `axis_angles` (n_axes,) in degrees, the axes of the objects in load order;
    `shape_weights` (n_shapes,), each from 0 to 1, the shapes in load order."""

    def __init__(self) -> None:
        self.objects: list[SceneObject] = []
        self._by_name: dict[str, SceneObject] = {}
        self.translations = np.zeros((0, 3))
        self.axis_angles = np.zeros(0)
        self.shape_weights = np.zeros(0)
        self._shapes: list[Shape] = []  # by slot
        self._rest = np.zeros((0, 3))
        self._poly_vertices = np.zeros(0, dtype=np.int32)
        self._poly_start = np.zeros(1, dtype=np.int32)
        self._poly_object = np.zeros(0, dtype=np.int32)
        self._model = self._build_model()
        self._mesh: Mesh | None = None
        self._subdivided: dict[int, SubdividedMesh] = {}
        self._pose: Pose | None = None
        self._posed_state: tuple[bytes, bytes, bytes] | None = None

    # -- loading

    def load_body(self, path: str | os.PathLike, text: str | None = None) -> list[SceneObject]:
        """Add the objects of a body file and return them. With `text`, that is
        the body and `path` only names it in messages. Raises `MopErrors` with
        every problem in the file; then the scene is unchanged."""
        file = os.fspath(path)
        if text is None:
            text = read_body_text(file)
        statements = parse_body(text, file)
        drafts = check_body(statements, file, text, self)
        return self._add(drafts, file)

    def _add(self, drafts: list[Draft], file: str) -> list[SceneObject]:
        """Commit checked drafts; nothing here can fail on user input."""
        new, rest = self._new_objects(drafts, file)
        by_name = {**self._by_name, **{o.name: o for o in new}}
        all_rest = np.concatenate([self._rest, np.array(rest, dtype=np.float64).reshape(-1, 3)])
        polygons = self._join(drafts, new, by_name, all_rest)
        self._commit(new, by_name, all_rest, *polygons)
        return new

    def _new_objects(self, drafts: list[Draft], file: str) -> tuple[list[SceneObject], list]:
        """An object for each draft, its points numbered after the scene's,
        and the rest positions of those points."""
        n_obj, n_pts = len(self.objects), len(self._rest)
        new: list[SceneObject] = []
        rest: list[tuple[float, float, float]] = []
        for i, d in enumerate(drafts):
            numbers = list(d.points)
            new.append(SceneObject(name=d.name, index=n_obj + i, father=None, brother=None,
                                   color=_color(d), point_numbers=numbers, first=n_pts,
                                   count=len(numbers), axes=[], polygons=slice(0, 0), file=file,
                                   span=d.line.name_span,
                                   point_index={n: n_pts + j for j, n in enumerate(numbers)}))
            n_pts += len(numbers)
            rest.extend(d.points[n].xyz for n in numbers)
        return new, rest

    def _join(self, drafts: list[Draft], new: list[SceneObject], by_name: dict[str, SceneObject],
              all_rest: np.ndarray) -> tuple[list[int], list[int], list[int]]:
        """Give the new objects their fathers, brothers, axes and polygons;
        returns the polygons' vertices, vertex counts and objects."""
        n_poly, n_ax, n_shapes = len(self._poly_object), len(self.axis_angles), len(self.shape_weights)
        poly_vertices: list[int] = []
        poly_counts: list[int] = []
        poly_object: list[int] = []
        for d, obj in zip(drafts, new):
            obj.father = by_name[d.father.name] if d.father else None
            obj.brother = by_name[d.brother.name] if d.brother else None
            obj.touches = tuple(dict.fromkeys(t.name for t in d.touches))
            if obj.count:
                obj.reference = obj.point_index[d.reference.number if d.reference else obj.point_numbers[0]]
            start = n_poly + len(poly_counts)
            # Each kind of reference's table of points, looked up once an object, not once a point.
            index = {"own": obj.point_index, "father": obj.father.point_index if obj.father else {},
                     "brother": obj.brother.point_index if obj.brother else {}}
            for poly in d.polygons:
                poly_vertices.extend([index[r.kind][r.number] for r in poly.refs])
                poly_counts.append(len(poly.refs))
            poly_object.extend([obj.index] * len(d.polygons))
            obj.polygons = slice(start, n_poly + len(poly_counts))
            for sh in d.shapes.values():
                indices = np.array([obj.point_index[p.number] for p in sh.lines], dtype=np.intp)
                places = np.array([p.xyz for p in sh.lines], dtype=np.float64).reshape(-1, 3)
                obj.shapes[sh.name] = Shape(sh.name, n_shapes, indices, places - all_rest[indices], sh.name_span)
                n_shapes += 1
            for a in d.axes:
                p1, p2, p3 = (all_rest[self._global_index(obj, r)] for r in a.line.refs)
                direction = axis_direction(p1, p2, p3)
                assert direction is not None, "check_body refuses an axis on three points in a line"
                obj.axes.append(Axis(number=a.line.number, origin=p2.copy(), direction=direction,
                                     positions={k: v.degrees for k, v in a.positions.items()},
                                     slot=n_ax, span=a.line.span, range=a.limits))
                n_ax += 1
        return poly_vertices, poly_counts, poly_object

    def _commit(self, new: list[SceneObject], by_name: dict[str, SceneObject], all_rest: np.ndarray,
                poly_vertices: list[int], poly_counts: list[int], poly_object: list[int]) -> None:
        """The scene's arrays, longer by the new objects; their state starts at zero."""
        self.objects.extend(new)
        self._by_name = by_name
        self._rest = all_rest
        self.translations = np.concatenate([self.translations, np.zeros((len(new), 3))])
        self.axis_angles = np.concatenate([self.axis_angles, np.zeros(sum(len(o.axes) for o in new))])
        added = [sh for o in new for sh in o.shapes.values()]
        self._shapes.extend(added)
        self.shape_weights = np.concatenate([self.shape_weights, np.zeros(len(added))])
        self._poly_vertices = np.concatenate([self._poly_vertices,
                                              np.array(poly_vertices, dtype=np.int32)])
        starts = self._poly_start[-1] + np.cumsum(poly_counts, dtype=np.int64)
        self._poly_start = np.concatenate([self._poly_start, starts.astype(np.int32)])
        self._poly_object = np.concatenate([self._poly_object, np.array(poly_object, dtype=np.int32)])
        self._model = self._build_model()
        self._mesh = None
        self._subdivided = {}
        self._pose = None

    @staticmethod
    def _global_index(obj: SceneObject, ref: Ref) -> int:
        owner = {"own": obj, "father": obj.father, "brother": obj.brother}[ref.kind]
        assert owner is not None, "check_body refuses a reference to a father or brother there is not"
        return owner.point_index[ref.number]

    def _build_model(self) -> PoseModel:
        return PoseModel(**self._model_arrays())

    def _model_arrays(self) -> dict:
        """The static structure of the scene, as PoseModel's keyword arguments."""
        axes = [(o.index, a) for o in self.objects for a in o.axes]
        return dict(
            rest_points=self._rest,
            point_object=np.repeat(np.arange(len(self.objects)), [o.count for o in self.objects]),
            object_father=[o.father.index if o.father else -1 for o in self.objects],
            axis_object=[i for i, _ in axes],
            axis_origin=np.array([a.origin for _, a in axes]).reshape(-1, 3),
            axis_direction=np.array([a.direction for _, a in axes]).reshape(-1, 3),
            poly_vertices=self._poly_vertices,
            poly_start=self._poly_start,
            poly_object=self._poly_object,
        )

    # -- lookups

    def find(self, name: str) -> SceneObject | None:
        """The object called `name`, or None."""
        return self._by_name.get(name)

    def rest_point(self, obj: SceneObject, number: int) -> tuple[float, float, float]:
        """Point `number` of `obj` where its body file puts it."""
        x, y, z = self._rest[obj.point_index[number]]
        return (float(x), float(y), float(z))

    def get(self, name: str) -> SceneObject:
        obj = self._by_name.get(name)
        if obj is None:
            raise MopError(unknown_object(name, self._by_name))
        return obj

    def axis(self, name: str, axis: int) -> Axis:
        """Axis number `axis` (from 1) of the object called `name`."""
        obj = self.get(name)
        if not 1 <= axis <= len(obj.axes):
            raise MopError(f"object '{name}' has no axis {axis}")
        return obj.axes[axis - 1]

    def named_position(self, name: str, axis: int, position: str) -> float:
        """The angle, in degrees, that a named position of an axis stands for."""
        a = self.axis(name, axis)
        value = a.positions.get(position)
        if value is None:
            hint = did_you_mean(position, a.positions)
            if not hint:
                hint = (f" (it has {', '.join(a.positions)})" if a.positions
                        else " (it has no named positions)")
            raise MopError(f"axis {axis} of '{name}' has no named position '{position}'{hint}")
        return value

    def shape(self, name: str, shape: str) -> Shape:
        """The shape called `shape` of the object called `name`."""
        obj = self.get(name)
        found = obj.shapes.get(shape)
        if found is None:
            hint = did_you_mean(shape, obj.shapes)
            if not hint:
                hint = f" (it has {', '.join(obj.shapes)})" if obj.shapes else " (it has no SHAPE in its body file)"
            raise MopError(f"'{name}' has no shape '{shape}'{hint}")
        return found

    # -- what MOTION changes

    def rotate(self, name: str, axis: int, degrees: float) -> None:
        slot = self.axis(name, axis).slot
        # Python floats, not numpy's: an overflow is a value to refuse, not a warning.
        angle = float(self.axis_angles[slot]) + _finite(degrees)
        if not abs(angle) <= MAX_MAGNITUDE:
            raise MopError(f"this would turn axis {axis} of '{name}' past {MAGNITUDE} degrees, "
                           "the most an angle may be (docs/limits.md)")
        self.axis_angles[slot] = angle

    def move(self, name: str, dx: float, dy: float, dz: float) -> None:
        index = self.get(name).index
        moved = [float(d) + _finite(v) for d, v in zip(self.translations[index], (dx, dy, dz))]
        if not all(abs(d) <= MAX_MAGNITUDE for d in moved):
            raise MopError(f"this would move '{name}' farther than {MAGNITUDE} from where it starts, "
                           "the farthest a translation may be (docs/limits.md)")
        self.translations[index] = moved

    def position(self, name: str, axis: int, position: str) -> None:
        value = self.named_position(name, axis, position)
        self.axis_angles[self.axis(name, axis).slot] = value

    def set_shape(self, name: str, shape: str, weight: float) -> None:
        """How far the object is toward its shape: 0 (its POINTS) to 1 (the shape)."""
        slot = self.shape(name, shape).slot
        weight = _finite(weight)
        if not 0.0 <= weight <= 1.0:
            raise MopError(check_operands(SHAPE, (name, shape, weight)) or "a weight lies between 0 and 1")
        self.shape_weights[slot] = weight

    # -- queries

    def weight(self, name: str, shape: str) -> float:
        return float(self.shape_weights[self.shape(name, shape).slot])

    def weights(self, name: str) -> dict[str, float]:
        """The weight of each of the object's shapes, in file order."""
        return {sh.name: float(self.shape_weights[sh.slot]) for sh in self.get(name).shapes.values()}

    def angle(self, name: str, axis: int) -> float:
        return float(self.axis_angles[self.axis(name, axis).slot])

    def togo(self, name: str, axis: int, position: str) -> float:
        return self.named_position(name, axis, position) - self.angle(name, axis)

    def translation(self, name: str) -> tuple[float, float, float]:
        x, y, z = self.translations[self.get(name).index]
        return (float(x), float(y), float(z))

    def angles(self, name: str) -> dict[int, float]:
        return {a.number: float(self.axis_angles[a.slot]) for a in self.get(name).axes}

    # -- the picture

    def mesh(self) -> Mesh:
        """The polygon table prepared for the renderer (runtime/raster.py): made
        and checked once a scene, and again after a LOAD, so that drawing a
        frame hands C only the posed points."""
        if self._mesh is None:
            # Here, not at the top: the compiler uses scenes and never draws.
            from .raster import Mesh

            self._mesh = Mesh(self._model.poly_vertices, self._model.poly_start, self._model.n_points)
        return self._mesh

    def polygon_counts(self) -> tuple[int, int]:
        """The corners of every polygon together, and the polygons."""
        return len(self._model.poly_vertices), len(self._model.poly_start) - 1

    def subdivided(self, level: int) -> SubdividedMesh:
        """The polygon table subdivided `level` times (runtime/subdivide.py) and
        prepared for the renderer: the rules worked out once a scene and level,
        and again after a LOAD, so that a frame costs a sparse product a level."""
        made = self._subdivided.get(level)
        if made is None:
            from .raster import Mesh
            from .subdivide import SubdividedMesh, Subdivision

            m = self._model
            rules = Subdivision(m.poly_vertices, m.poly_start, m.n_points, level)
            made = SubdividedMesh(rules, Mesh(rules.poly_vertices, rules.poly_start, rules.n_points))
            self._subdivided = {level: made}   # one level at a time is what a film draws
        return made

    def pose(self) -> Pose:
        """The current pose. It is kept until the state changes (a Pose is
        read-only), and the state is compared by value, so writing into
        `translations`, `axis_angles` or `shape_weights` directly is as good
        as calling `rotate`."""
        state = (self.translations.tobytes(), self.axis_angles.tobytes(), self.shape_weights.tobytes())
        if self._pose is None or state != self._posed_state:
            self._pose = self._model.pose(self.translations, self.axis_angles, self.blended_rest())
            self._posed_state = state
        return self._pose

    def blended_rest(self) -> np.ndarray | None:
        """Every point in the rest frame with the shapes blended in,
        `rest + Σ w · (shape − rest)` (docs/bodies.md, Shapes); None when
        every weight is 0, so that a scene without shapes poses as it did."""
        if not self.shape_weights.any():
            return None
        blended = self._rest.copy()
        for sh in self._shapes:
            w = float(self.shape_weights[sh.slot])
            if w != 0.0:
                sh.add_to(blended, w)
        return blended

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The min and max corners of every posed point; zeros for a scene with no points."""
        points = self.pose().points
        if len(points) == 0:
            return np.zeros(3), np.zeros(3)
        return points.min(axis=0), points.max(axis=0)

    def copy_state(self) -> SceneState:
        return SceneState(self.translations.copy(), self.axis_angles.copy(), self.shape_weights.copy())

    def restore_state(self, state: SceneState) -> None:
        """Put back a snapshot. Objects loaded after it was taken keep their state."""
        n_obj, n_ax = len(state.translations), len(state.axis_angles)
        if n_obj > len(self.translations) or n_ax > len(self.axis_angles):
            raise ValueError("the snapshot belongs to another scene")
        self.translations[:n_obj] = state.translations
        self.axis_angles[:n_ax] = state.axis_angles
        weights = state.shape_weights
        if weights is None:
            self.shape_weights[:] = 0.0
        else:
            if len(weights) > len(self.shape_weights):
                raise ValueError("the snapshot belongs to another scene")
            self.shape_weights[:len(weights)] = weights


def _finite(value: float) -> float:
    value = float(value)
    message = check_operand("F", value)
    if message:
        raise MopError(message)
    return value


def _color(d: Draft) -> tuple[float, float, float]:
    """COLOR=r g b, or COLOR=w for a grey; white without a COLOR= line."""
    if d.color is None:
        return (1.0, 1.0, 1.0)
    v = d.color.values
    return (v[0], v[0], v[0]) if len(v) == 1 else (v[0], v[1], v[2])
