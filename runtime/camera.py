"""The camera of a frame: where the eye is, what it looks at, and the default
camera that frames the whole scene when a program sets none (docs/design.md, Camera).

The matrices follow OpenGL's conventions (right-handed look-at, the usual
perspective matrix), so a picture can be checked pixel for pixel against an
OpenGL renderer."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import MopError

DEFAULT_FOV = 30.0
DEFAULT_UP = (0.0, 0.0, 1.0)
# The picture's size with no RESOLUTION, and so the shape the default camera frames.
DEFAULT_WIDTH, DEFAULT_HEIGHT = 640, 480
# The default camera looks at the scene from in front, to the right and above,
# so that a body lying in any of the coordinate planes is seen at a slant.
DEFAULT_VIEW_FROM = (1.0, -2.0, 1.2)
# With no CLIP, the planes are set from the scene's size at the first frame.
NEAR_FRACTION = 0.01
FAR_MULTIPLE = 100.0


class CameraError(MopError):
    """A camera that cannot take a picture: the fault of the statement that
    set it, which the VM names (the DISPLAY that found it only shows it)."""


@dataclass(frozen=True, slots=True)
class CameraSpec:
    """A camera as the CAMERA instruction gives it."""

    eye: tuple[float, float, float]
    center: tuple[float, float, float]
    fov: float = DEFAULT_FOV
    up: tuple[float, float, float] = DEFAULT_UP

    @classmethod
    def from_operands(cls, operands: Sequence[float], like: CameraSpec | None = None) -> CameraSpec:
        """The camera of CAMERA's 6, 7 or 10 operands: eye, centre, then the
        field of view, then the up vector. What they leave out is `like`'s
        (the camera a move starts from), or the default."""
        a = tuple(operands)
        fov = a[6] if len(a) >= 7 else (like.fov if like is not None else DEFAULT_FOV)
        up = (a[7], a[8], a[9]) if len(a) == 10 else (like.up if like is not None else DEFAULT_UP)
        return cls((a[0], a[1], a[2]), (a[3], a[4], a[5]), fov, up)


@dataclass(frozen=True, slots=True)
class Camera:
    """A resolved camera: everything needed to project a frame."""

    eye: tuple[float, float, float]
    center: tuple[float, float, float]
    up: tuple[float, float, float]
    fov: float
    near: float
    far: float
    width: int
    height: int

    def to_json(self) -> dict:
        return {"eye": list(self.eye), "center": list(self.center), "up": list(self.up),
                "fov": self.fov, "near": self.near, "far": self.far,
                "width": self.width, "height": self.height}

    def view_matrix(self) -> np.ndarray:
        """World → eye coordinates (the eye at the origin looking down −z)."""
        eye, center, up = (np.asarray(v, dtype=float) for v in (self.eye, self.center, self.up))
        f = center - eye
        f /= np.linalg.norm(f)
        s = np.cross(f, up)
        s /= np.linalg.norm(s)
        u = np.cross(s, f)
        m = np.eye(4)
        m[0, :3], m[1, :3], m[2, :3] = s, u, -f
        m[:3, 3] = -m[:3, :3] @ eye
        return m

    def projection_matrix(self) -> np.ndarray:
        """Eye → clip coordinates (OpenGL's perspective, depth in −1..1)."""
        t = 1.0 / math.tan(math.radians(self.fov) / 2.0)
        aspect = self.width / self.height
        n, f = self.near, self.far
        m = np.zeros((4, 4))
        m[0, 0] = t / aspect
        m[1, 1] = t
        m[2, 2] = (f + n) / (n - f)
        m[2, 3] = 2.0 * f * n / (n - f)
        m[3, 2] = -1.0
        return m


def resolve_camera(spec: CameraSpec | None, clip: tuple[float, float] | None,
                   width: int, height: int, lo: np.ndarray, hi: np.ndarray) -> Camera:
    """The camera for a frame, given the scene's bounding box [lo, hi] at the
    first frame: a CAMERA as given, or one that frames the whole box; CLIP as
    given, or planes set from the size of the box."""
    center = (lo + hi) / 2.0
    size = float(np.linalg.norm(hi - lo))
    if not math.isfinite(size) or size <= 0.0:
        size = 1.0
    if spec is None:
        radius = size / 2.0
        half_v = math.radians(DEFAULT_FOV) / 2.0
        half_h = math.atan(math.tan(half_v) * width / height)
        # Back off until the bounding sphere fits the narrower of the two angles.
        distance = 1.05 * radius / math.sin(min(half_v, half_h))
        direction = np.asarray(DEFAULT_VIEW_FROM) / np.linalg.norm(DEFAULT_VIEW_FROM)
        spec = CameraSpec(eye=_triple(center + distance * direction), center=_triple(center))
    if clip is None:
        reach = float(np.linalg.norm(np.subtract(spec.eye, spec.center)))
        clip = (NEAR_FRACTION * size, reach + FAR_MULTIPLE * size)
    return Camera(eye=spec.eye, center=spec.center, up=spec.up, fov=spec.fov,
                  near=clip[0], far=clip[1], width=width, height=height)


def _triple(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))
