"""How the camera and the picture settings get from one value to another over
a frame period: the values of every frame of a move or a fade, and the check
that each frame's camera can take a picture.

MOTION has no moves of its own: its CAMERA and its settings are absolute
values. So the scheduler (`schedule.py`) asks this module for the value of
every frame and writes one instruction a frame. Each path is a function of the
fraction s = C(i/n) of the period's rate (mop/rates.py): the start at s = 0,
the goal at s = 1 — exactly, not to within rounding — and, for a signed rate,
a little before the start or past the goal where the rate overshoots.

* A CAMERA move, a fade of INTENSITY, AMBIENT, BACKGROUND or COLOR: each
  number goes in a straight line from its start to its goal.
* An ORBIT: the camera goes round its centre of interest. The direction from
  the centre to the eye turns about the up vector (its azimuth) and tilts
  toward or away from it (its elevation), and the distance changes, each in
  proportion to s; the centre and the field of view go in straight lines.
  The eye never passes closer to the centre than the nearer end, so it never
  cuts through the subject, and it passes over the up vector's direction only
  where an end already looks along it.
* A LIGHT fade: the direction toward the light turns along the great circle
  between the two directions (the shorter way), so the light sweeps at the
  rate's pace rather than hurrying through the middle as a straight line
  would. docs/mop.md says what is refused and why."""

from __future__ import annotations

import math

import numpy as np

from .runtime.camera import CameraSpec

# Two directions this close to opposite (in radians) have no shorter way
# round between them: the path is chosen by a rule, or refused.
OPPOSITE = 1e-9
# The test the renderer applies (runtime/raster.py): an up vector this close
# to the line of sight leaves the picture without an "up".
_PARALLEL = 1e-12


class PathError(ValueError):
    """A move or a fade that has no well-defined path."""


def camera_row(spec: CameraSpec) -> np.ndarray:
    """A camera as CAMERA's ten operands: eye, centre, field of view, up."""
    return np.array([*spec.eye, *spec.center, spec.fov, *spec.up], dtype=float)


def straight(start: np.ndarray, goal: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Each number on the straight line from start to goal: one row per
    fraction, the ends exact."""
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    rows = start[None, :] + (goal - start)[None, :] * s[:, None]
    return _exact_ends(rows, start, goal, s)


def _exact_ends(rows: np.ndarray, start: np.ndarray, goal: np.ndarray, s: np.ndarray) -> np.ndarray:
    rows[s == 0.0] = start
    rows[s == 1.0] = goal
    return rows


def orbit(current: CameraSpec, target: CameraSpec, s: np.ndarray) -> np.ndarray:
    """The camera of each fraction of an ORBIT from `current` to `target`, as
    rows of CAMERA's ten operands."""
    up = np.asarray(target.up, dtype=float)
    k = up / np.linalg.norm(up)
    before = np.asarray(current.up, dtype=float)
    if np.linalg.norm(np.cross(before, k)) > 1e-9 * np.linalg.norm(before) or before @ k <= 0.0:
        raise PathError("an ORBIT turns about the camera's up vector, so it cannot change it: the camera has "
                        f"({', '.join(f'{v:g}' for v in before)}) (change it with a CAMERA move)")
    start = camera_row(current)
    goal = camera_row(target)
    c0, c1 = start[3:6], goal[3:6]
    d0, d1 = start[0:3] - c0, goal[0:3] - c1
    r0, r1 = float(np.linalg.norm(d0)), float(np.linalg.norm(d1))
    if r0 == 0.0 or r1 == 0.0:
        raise PathError("the eye is on the centre of interest, which an ORBIT goes round")
    a, b = _plane_basis(d0, d1, k)
    az0, el0 = _angles(d0, a, b, k)
    az1, el1 = _angles(d1, a, b, k)
    turn = az1 - az0
    if abs(abs(turn) - math.pi) < OPPOSITE:
        turn = math.pi  # the other side, exactly: round to the eye's right (counter-clockwise seen from above)
    az = az0 + turn * s
    el = el0 + (el1 - el0) * s
    r = r0 + (r1 - r0) * s
    centre = c0[None, :] + (c1 - c0)[None, :] * s[:, None]
    direction = (np.cos(el)[:, None] * (np.cos(az)[:, None] * a + np.sin(az)[:, None] * b)
                 + np.sin(el)[:, None] * k)
    rows = np.empty((len(s), 10))
    rows[:, 0:3] = centre + r[:, None] * direction
    rows[:, 3:6] = centre
    rows[:, 6] = start[6] + (goal[6] - start[6]) * s
    rows[:, 7:10] = goal[7:10]
    return _exact_ends(rows, np.concatenate([start[:7], goal[7:10]]), goal, s)


def _plane_basis(d0: np.ndarray, d1: np.ndarray, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors across the up vector k, a toward the start's side
    (or the goal's, if the start looks straight along k), b = k × a."""
    for d in (d0, d1):
        h = d - (d @ k) * k
        n = float(np.linalg.norm(h))
        if n > _PARALLEL * float(np.linalg.norm(d)):
            a = h / n
            return a, np.cross(k, a)
    raise PathError("both ends look along the up vector: an ORBIT has no way round")


def _angles(d: np.ndarray, a: np.ndarray, b: np.ndarray, k: np.ndarray) -> tuple[float, float]:
    """The azimuth of d about k (from a toward b) and its elevation above the plane across k."""
    x, y, z = float(d @ a), float(d @ b), float(d @ k)
    return math.atan2(y, x), math.atan2(z, math.hypot(x, y))


def turn(start: np.ndarray, goal: np.ndarray, s: np.ndarray) -> np.ndarray:
    """A direction (a LIGHT) turning along the great circle from start to
    goal, its length changing in a straight line."""
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    l0, l1 = float(np.linalg.norm(start)), float(np.linalg.norm(goal))
    u0, u1 = start / l0, goal / l1
    angle = math.atan2(float(np.linalg.norm(np.cross(u0, u1))), float(u0 @ u1))
    if math.pi - angle < OPPOSITE:
        raise PathError("the two directions are opposite, so there is no shorter way round between them")
    length = l0 + (l1 - l0) * s
    if angle == 0.0:
        rows = length[:, None] * u0[None, :]
    else:
        w0 = np.sin((1.0 - s) * angle) / math.sin(angle)
        w1 = np.sin(s * angle) / math.sin(angle)
        rows = length[:, None] * (w0[:, None] * u0 + w1[:, None] * u1)
    return _exact_ends(rows, start, goal, s)


def camera_problem(rows: np.ndarray) -> tuple[int, str] | None:
    """The first row (of CAMERA's ten operands) whose camera cannot take a
    picture, and why; None when every one can."""
    eye, centre, fov, up = rows[:, 0:3], rows[:, 3:6], rows[:, 6], rows[:, 7:10]
    sight = centre - eye
    reach = np.linalg.norm(sight, axis=1)
    across = np.linalg.norm(np.cross(sight, up), axis=1)
    checks = (
        (reach == 0.0, "the eye is on the centre of interest"),
        (~((fov > 0.0) & (fov < 180.0)), "the field of view is not between 0 and 180 degrees"),
        (np.linalg.norm(up, axis=1) == 0.0, "the up vector is zero"),
        (across <= _PARALLEL * reach * np.linalg.norm(up, axis=1), "it looks along its up vector"),
    )
    found = [(int(np.argmax(bad)), why) for bad, why in checks if bad.any()]
    return min(found) if found else None


def turns_over(rows: np.ndarray) -> tuple[int, float] | None:
    """The first i where the picture turns upside down between row i and
    row i + 1 of a camera move — its "up" (the up vector as the camera sees
    it) turns by more than a right angle in one frame, which is what a
    straight move that passes over or under its centre of interest does —
    and by how many degrees. None when it never does."""
    if len(rows) < 2:
        return None
    with np.errstate(all="ignore"):
        sight = rows[:, 3:6] - rows[:, 0:3]
        f = sight / np.linalg.norm(sight, axis=1)[:, None]
        right = np.cross(f, rows[:, 7:10])
        right /= np.linalg.norm(right, axis=1)[:, None]
        seen_up = np.cross(right, f)
        cos = np.sum(seen_up[:-1] * seen_up[1:], axis=1)
    flipped = cos < 0.0  # false where a camera has no up (NaN): camera_problem names that frame
    if not flipped.any():
        return None
    i = int(np.argmax(flipped))
    return i, math.degrees(math.acos(max(-1.0, float(cos[i]))))
