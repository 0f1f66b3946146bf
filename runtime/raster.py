"""The picture processor: the Python side of the C scan-line renderer
(csrc/raster.h, built by cffi into `mop.runtime._raster`).

A film draws one polygon table frame after frame, so the table is prepared
once as a `Mesh`: checked in Python (for a message that names the fault) and
by C, which seals it, its closed surfaces found when first needed.
`Renderer.draw` takes a Mesh and the frame's own numbers (posed points,
normals, colours) and the camera, validates those (shapes, dtypes, picture
size; C checks that they are finite), hands them to one C call that does all
the per-point and per-pixel work, and turns the C status codes into
`MopError`s; `Renderer.render` takes a bare table and prepares it for that
one frame. A `Renderer` keeps its scratch workspace between frames and grows
it when a larger scene comes; every frame's image and id buffer are new
arrays that the caller may keep (C writes straight into them, so this costs
no copy)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .camera import Camera, CameraError
from .cmodules import load
from .errors import MopError
from .solids import closed_surfaces

# The ABI this wrapper was written for; the module says which one it was built with.
ABI_VERSION = 5
ffi, lib = load("_raster", "renderer", "csrc/raster.c", ABI_VERSION, "mop_abi_version", "MOP_RASTER_ABI_VERSION")

MAX_SIZE = int(lib.MOP_MAX_SIZE)
SHADINGS = {"SMOOTH": lib.MOP_SMOOTH, "FLAT": lib.MOP_FLAT, "WIRE": lib.MOP_WIRE}
_INT32_MAX = 2**31 - 1


class Renderer:
    """Renders frames; keeps the C workspace from one frame to the next.

    Not thread-safe: use one Renderer per thread."""

    def __init__(self) -> None:
        self._workspace = np.empty(0, dtype=np.uint8)
        self._canvas = ffi.new("mop_canvas *")
        self._mesh = ffi.new("mop_mesh *")
        self._view = ffi.new("mop_view *")
        self._workspace_struct = ffi.new("mop_workspace *")
        self._workspace_cdata = ffi.NULL
        self._camera: Camera | None = None
        self._headlight: list[float] = []
        self._lighting: tuple | None = None     # the arguments that set the view's lighting
        self._counts: tuple | None = None       # the counts the workspace was last sized for

    def render(self, points, normals, poly_vertices, poly_start, poly_colors, camera: Camera,
               **options) -> tuple[np.ndarray, np.ndarray | None]:
        """`draw` with a polygon table given as arrays, checked for this frame
        alone: a caller that draws one table in many frames prepares a `Mesh`
        once instead. poly_vertices: point indices of every polygon, one after
        the other; poly_start: (P + 1,) offsets into poly_vertices, from 0 to
        its length."""
        pts = _float_rows("points", points)
        return self.draw(Mesh(poly_vertices, poly_start, pts.shape[0]), pts, normals, poly_colors, camera,
                         **options)

    def draw(self, mesh: Mesh, points, normals, poly_colors, camera: Camera, *,
             light: Sequence[float] | None = None, ambient: float = 0.2, intensity: float = 0.8,
             background: Sequence[float] = (0.0, 0.0, 0.0), shading: str = "SMOOTH",
             ids: bool = False, cull: bool = True, antialias: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
        """One frame of `mesh`: an (H, W, 3) uint8 RGB image, row 0 at the top, and when
        `ids` is true an (H, W) int32 array of the polygon visible at each
        pixel (−1: background; in WIRE, the polygon whose edge was drawn last).

        points: (N, 3) world coordinates, N the mesh's; normals: (N, 3) vertex
        normals (needed for SMOOTH only, may be None otherwise; they need not
        be unit length); poly_colors: (P, 3) r g b. light: the direction toward the light, or
        None for a headlight from the centre of interest toward the eye.
        background: r g b in 0..1 (clamped). cull: leave out the back faces of
        closed surfaces (runtime/solids.py), which never show; the picture is
        the same either way unless a surface passes through itself.
        antialias: edges by the exact share of each pixel that polygons
        cover (docs/renderer.md, "Anti-aliased edges"); the id buffer is the
        same either way, and WIRE ignores it. Both returned arrays are new."""
        mode = _shading(shading)
        width, height = _picture_size(camera)
        # Finiteness is checked by C as it reads the numbers (MOP_ERR_NONFINITE),
        # the polygon table once, when the Mesh was made.
        pts = _float_rows("points", points)
        n_points = pts.shape[0]
        if n_points != mesh.n_points:
            raise MopError(f"the mesh has {mesh.n_points} points but {n_points} were given")
        if normals is None:
            if mode == lib.MOP_SMOOTH:
                raise MopError("SMOOTH shading needs vertex normals")
            nrm = None
        else:
            nrm = _float_rows("normals", normals)
            if nrm.shape[0] != n_points:
                raise MopError(f"there are {n_points} points but {nrm.shape[0]} normals")
        n_polys = mesh.n_polys
        colors = _float_rows("poly_colors", poly_colors)
        if colors.shape[0] != n_polys:
            raise MopError(f"there are {n_polys} polygons but {colors.shape[0]} polygon colours")

        view = self._view
        self._set_camera(camera, view)
        # The view struct keeps the lighting of the last frame (a movie seldom
        # changes it); a new camera brings a new headlight, so it forgets it.
        # All checked before any is set, so a refused frame leaves the struct
        # as it was; checked every frame, as the key they are compared by is
        # made of them (a `background` of None must be refused, not iterated).
        toward = None if light is None else _triple("light direction", light)
        shade = (_finite("ambient", ambient), _finite("intensity", intensity), _triple("background", background))
        lighting = (None if toward is None else tuple(toward), shade[0], shade[1], tuple(shade[2]))
        if lighting != self._lighting:
            view.light = self._headlight if toward is None else _unit("light direction", toward)
            view.ambient, view.intensity, view.background = shade
            self._lighting = lighting
        view.shading = mode
        antialias = bool(antialias) and mode != lib.MOP_WIRE
        view.antialias = antialias

        cull = cull and mode != lib.MOP_WIRE
        prepared = mesh.prepared(cull)
        counts = (n_points, mesh.n_corners, n_polys, mesh.max_corners, prepared.n_solids, width, height)
        if counts != self._counts:
            need = lib.mop_workspace_size(*counts)
            if need == 0:
                raise MopError("the scene is too large to render")
            self._grow_workspace(need)
            self._counts = counts

        rgb = np.empty((height, width, 3), dtype=np.uint8)
        # Anti-aliasing without one asked for reads C's own id buffer, in the workspace.
        id_buffer = np.empty((height, width), dtype=np.int32) if ids else None

        # cffi keeps a buffer exported only while its cdata lives: hold the
        # frame's own arrays until the call returns (the table's cdata lives
        # in the Mesh, the workspace's in the Renderer).
        buffers = (ffi.from_buffer("double[]", pts), ffi.from_buffer("double[]", nrm) if nrm is not None else ffi.NULL,
                   ffi.from_buffer("double[]", colors))
        image = ffi.from_buffer("uint8_t[]", rgb, require_writable=True)
        id_cdata = ffi.from_buffer("int32_t[]", id_buffer, require_writable=True) if id_buffer is not None else ffi.NULL

        # The sealed table, copied into the Renderer's own struct (a Mesh may
        # serve several Renderers), and the frame's numbers beside it.
        frame_mesh = self._mesh
        frame_mesh[0] = prepared[0]
        frame_mesh.points, frame_mesh.normals, frame_mesh.poly_colors = buffers
        canvas = self._canvas
        canvas.rgb, canvas.rgb_size = image, rgb.nbytes
        canvas.ids, canvas.ids_size = id_cdata, id_buffer.size if id_buffer is not None else 0
        canvas.width, canvas.height, canvas.stride = width, height, width

        status = lib.mop_render(canvas[0], frame_mesh, view, self._workspace_struct[0])
        # The structs outlive this call but the frame's arrays need not: leave
        # no raw pointer to them behind.
        canvas.rgb = canvas.ids = ffi.NULL
        frame_mesh.points = frame_mesh.normals = frame_mesh.poly_colors = ffi.NULL
        del buffers, image, id_cdata
        if status != lib.MOP_OK:
            if status == lib.MOP_ERR_NONFINITE:
                for name, a in (("points", pts), ("normals", nrm), ("poly_colors", colors)):
                    if a is not None:
                        _check_finite(name, a)
            raise MopError("renderer: " + ffi.string(lib.mop_status_text(status)).decode())
        return rgb, id_buffer

    def _set_camera(self, camera: Camera, view) -> None:
        """The camera into the view struct, which keeps it while it stays the same."""
        if camera != self._camera:
            clip_from_world = _clip_from_world(camera)
            # The headlight: from the centre of interest toward the eye.
            eye, center = _triple("camera eye", camera.eye), _triple("centre of interest", camera.center)
            self._headlight = _unit("headlight direction", [e - c for e, c in zip(eye, center)])
            view.clip_from_world = clip_from_world
            view.eye = eye
            self._camera = camera
            self._lighting = None

    def _grow_workspace(self, need: int) -> None:
        if self._workspace.nbytes < need:
            try:
                # Half as much again, so a scene that grows a little each frame
                # does not reallocate every frame.
                self._workspace = np.empty(need + need // 2, dtype=np.uint8)
            except MemoryError:
                raise MopError(f"the scene needs {need} bytes of renderer workspace, "
                               "more than this machine can give") from None
            # The workspace is the Renderer's own: its pointer may stay in the struct.
            self._workspace_cdata = ffi.from_buffer(self._workspace, require_writable=True)
            self._workspace_struct.base = self._workspace_cdata
            self._workspace_struct.size = self._workspace.nbytes


def yuv420p_shape(height: int, width: int) -> tuple[int, int]:
    """The shape of `yuv420p`'s planes for a picture of this size."""
    return (height + height % 2) * 3 // 2, width + width % 2


def yuv420p(rgb: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """A picture (H, W, 3 uint8) as a movie's H.264 encoder takes it: yuv420p
    planes, Y then Cb then Cr (BT.601, limited range), in one (3h/2, w)
    uint8 array, the picture padded by its last row or column to even sizes
    h and w (csrc/raster_yuv.c), written into `out` if given (a C-contiguous
    uint8 array of that shape: a render worker's slot of shared memory,
    runtime/handover.py). Done in C, from the frame buffer, because FFmpeg's
    own conversion took longer than drawing the frame (docs/performance.md,
    "Several cores and a cluster")."""
    if not (isinstance(rgb, np.ndarray) and rgb.dtype == np.uint8 and rgb.ndim == 3 and rgb.shape[2] == 3):
        raise MopError("a picture to convert is an (H, W, 3) array of uint8")
    height, width = rgb.shape[:2]
    if not (1 <= width <= MAX_SIZE and 1 <= height <= MAX_SIZE):
        raise MopError(f"a picture to convert is 1 to {MAX_SIZE} pixels each way, not {width}x{height}")
    source = np.ascontiguousarray(rgb)
    shape = yuv420p_shape(height, width)
    if out is None:
        planes = np.empty(shape, dtype=np.uint8)
    elif out.shape == shape and out.dtype == np.uint8 and out.flags.c_contiguous and out.flags.writeable:
        planes = out
    else:
        raise MopError(f"the planes of a {width}x{height} picture are a writable C-contiguous uint8 array "
                       f"of shape {shape}, not {out.shape} {out.dtype}")
    status = lib.mop_yuv420p(ffi.from_buffer("uint8_t[]", source), width, height, width, source.nbytes,
                             ffi.from_buffer("uint8_t[]", planes, require_writable=True), planes.nbytes)
    if status != lib.MOP_OK:  # unreachable past the checks above: C checks again, cheaply
        raise MopError("renderer: " + ffi.string(lib.mop_status_text(status)).decode())
    return planes


class Mesh:
    """A polygon table prepared for the renderer, once for many frames: read-only
    int32 copies of poly_vertices and poly_start (so the caller may change its
    own arrays), checked against `n_points` points; C checks it again and seals
    it (csrc/raster.h, mop_prepare_mesh), so that drawing a frame checks only
    the frame's numbers. The closed surfaces, for culling, are found the first
    time a frame is culled.

    Several Renderers may draw one Mesh."""

    def __init__(self, poly_vertices, poly_start, n_points: int):
        verts, starts, max_corners = _polygon_table(poly_vertices, poly_start, n_points)
        self.poly_vertices, self.poly_start = _frozen(verts.copy()), _frozen(starts.copy())
        self.n_points, self.max_corners = int(n_points), max_corners
        self.n_corners, self.n_polys = len(verts), len(starts) - 1
        self._cdata = (ffi.from_buffer("int32_t[]", self.poly_vertices),
                       ffi.from_buffer("int32_t[]", self.poly_start))
        self._solid: np.ndarray | None = None
        self._n_solids, self._solid_cdata = 0, ffi.NULL
        self._prepared: dict[bool, object] = {}   # cull → a sealed mop_mesh

    def prepared(self, cull: bool):
        """The sealed `mop_mesh *` for frames drawn with or without culling
        (with it, the table names its closed surfaces)."""
        struct = self._prepared.get(cull)
        if struct is None:
            struct = ffi.new("mop_mesh *")
            struct.poly_vertices, struct.poly_start = self._cdata
            struct.n_points, struct.n_corners, struct.n_polys = self.n_points, self.n_corners, self.n_polys
            struct.poly_solid, struct.n_solids = ffi.NULL, 0
            if cull:
                if self._solid is None:
                    solid, n_solids = closed_surfaces(self.poly_vertices, self.poly_start, self.n_points)
                    self._solid, self._n_solids = _frozen(solid), n_solids
                    self._solid_cdata = ffi.from_buffer("int32_t[]", self._solid)
                struct.poly_solid, struct.n_solids = self._solid_cdata, self._n_solids
            status = lib.mop_prepare_mesh(struct)
            if status != lib.MOP_OK:   # unreachable after _polygon_table, kept as C's word
                raise MopError("renderer: " + ffi.string(lib.mop_status_text(status)).decode())
            self._prepared[cull] = struct
        return struct


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def _shading(shading: str) -> int:
    mode = SHADINGS.get(str(shading).upper())
    if mode is None:
        raise MopError(f"unknown shading {shading!r}: use SMOOTH, FLAT or WIRE")
    return mode


def _picture_size(camera: Camera) -> tuple[int, int]:
    sizes = []
    for name in ("width", "height"):
        value = getattr(camera, name)
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise MopError(f"the picture {name} must be a whole number, not {value!r}")
        if not 1 <= value <= MAX_SIZE:
            raise MopError(f"the picture {name} {value} is outside 1..{MAX_SIZE}")
        sizes.append(int(value))
    return sizes[0], sizes[1]


def _clip_from_world(camera: Camera) -> list[float]:
    near, far = _finite("near plane", camera.near), _finite("far plane", camera.far)
    if not 0.0 < near < far:
        raise MopError(f"the clipping planes must satisfy 0 < near < far, not near {near}, far {far}")
    fov = _finite("field of view", camera.fov)
    if not 0.0 < fov < 180.0:
        raise CameraError(f"the field of view {fov} is outside 0..180 degrees")
    if not math.tan(math.radians(fov) / 2.0) > 0.0:  # 5e-324 degrees is 0 radians: the projection divides by it
        raise CameraError(f"the field of view {fov} is too narrow to project")
    eye = np.array(_triple("camera eye", camera.eye))
    center = np.array(_triple("centre of interest", camera.center))
    up = np.array(_triple("camera up", camera.up))
    with np.errstate(over="ignore"):  # an eye and a centre far apart overflow: refused below
        sight = center - eye
    if not np.isfinite(sight).all():
        raise CameraError("the camera's position is too far out to project")
    if not np.abs(sight).max() > 0.0:
        raise CameraError("the camera eye and its centre of interest are the same point")
    # Only directions matter here: each is scaled to a largest part of 1
    # first, so that a length of huge parts (an up of 1e308) cannot overflow.
    sight = sight / np.abs(sight).max()
    scale = np.abs(up).max()
    up = up / scale if scale > 0.0 else up
    if not np.linalg.norm(np.cross(sight / np.linalg.norm(sight), up)) > 1e-12 * np.linalg.norm(up):
        raise CameraError("the camera up vector is zero or along the line of sight")
    with np.errstate(all="ignore"):
        m = camera.projection_matrix() @ camera.view_matrix()
    if not np.isfinite(m).all():
        raise CameraError("the camera's position is too far out to project")
    return [float(v) for v in m.ravel()]


def _unit(what: str, v: list[float]) -> list[float]:
    scale = max(abs(x) for x in v)
    if not (scale > 0.0 and math.isfinite(scale)):
        raise MopError(f"the {what} is zero")
    v = [x / scale for x in v]
    length = math.sqrt(sum(x * x for x in v))
    return [x / length for x in v]


def _finite(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise MopError(f"the {name} must be a number, not {value!r}") from None
    if not math.isfinite(v):
        raise MopError(f"the {name} must be finite, not {v}")
    return v


def _triple(name: str, value) -> list[float]:
    try:
        items = [float(v) for v in value]
    except (TypeError, ValueError):
        raise MopError(f"the {name} must be three numbers, not {value!r}") from None
    if len(items) != 3 or not all(math.isfinite(v) for v in items):
        raise MopError(f"the {name} must be three finite numbers, not {value!r}")
    return items


def _float_rows(name: str, value) -> np.ndarray:
    """A C-contiguous (n, 3) float64 array; C checks that its numbers are finite."""
    try:
        a = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise MopError(f"{name} is not an array of numbers: {exc}") from None
    if a.dtype.kind not in "fiu" and not (a.dtype == object and a.size == 0):
        raise MopError(f"{name} must hold numbers, not {a.dtype}")
    if a.ndim == 1 and a.size == 0:
        a = a.reshape(0, 3)
    if a.ndim != 2 or a.shape[1] != 3:
        raise MopError(f"{name} must have shape (n, 3), not {a.shape}")
    if a.shape[0] > _INT32_MAX:
        raise MopError(f"{name} has too many rows ({a.shape[0]})")
    return np.ascontiguousarray(a, dtype=np.float64)


def _check_finite(name: str, a: np.ndarray) -> None:
    finite = np.isfinite(a)
    if not finite.all():
        row = int(np.flatnonzero(~finite.all(axis=1))[0])
        raise MopError(f"{name} row {row} is not finite: {a[row].tolist()}")


def _int_vector(name: str, value) -> np.ndarray:
    try:
        a = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise MopError(f"{name} is not an array of integers: {exc}") from None
    if a.size == 0 and a.ndim == 1:
        return np.zeros(0, dtype=np.int32)
    if a.dtype.kind not in "iu":
        raise MopError(f"{name} must hold integers, not {a.dtype}")
    if a.ndim != 1:
        raise MopError(f"{name} must be one-dimensional, not of shape {a.shape}")
    if a.shape[0] > _INT32_MAX:
        raise MopError(f"{name} is too long ({a.shape[0]})")
    return a


def _polygon_table(poly_vertices, poly_start, n_points: int) -> tuple[np.ndarray, np.ndarray, int]:
    """Checked int32 copies (or views) of the polygon table, and the most
    corners of any polygon."""
    verts = _int_vector("poly_vertices", poly_vertices)
    starts = _int_vector("poly_start", poly_start)
    if starts.shape[0] == 0:
        raise MopError("poly_start needs at least one offset (0, for no polygons)")
    if starts[0] != 0 or starts[-1] != verts.shape[0]:
        raise MopError(f"poly_start must run from 0 to the number of polygon corners ({verts.shape[0]}), "
                       f"not from {starts[0]} to {starts[-1]}")
    steps = np.diff(starts)
    if steps.size and steps.min() < 0:
        p = int(np.flatnonzero(steps < 0)[0])
        raise MopError(f"poly_start falls at polygon {p}: {starts[p]} then {starts[p + 1]}")
    if verts.size:
        lo, hi = verts.min(), verts.max()
        if lo < 0 or hi >= n_points:
            k = int(np.flatnonzero((verts < 0) | (verts >= n_points))[0])
            p = int(np.searchsorted(starts, k, side="right")) - 1
            raise MopError(f"polygon {p} refers to point {int(verts[k])}, "
                           f"but the points are numbered 0..{n_points - 1}")
    return (np.ascontiguousarray(verts, dtype=np.int32), np.ascontiguousarray(starts, dtype=np.int32),
            int(steps.max()) if steps.size else 0)
