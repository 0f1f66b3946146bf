"""A frame's picture: the posed scene of a DISPLAY, through the scan-line
renderer, with the frame's settings (light, shading, colours, background,
subdivision)."""

from __future__ import annotations

import numpy as np

from .raster import Renderer
from .vm import Frame


def polygon_colors(frame: Frame) -> np.ndarray:
    """(P, 3): each polygon in its object's colour — the body's COLOR, or the
    program's COLOR instruction where one was given."""
    scene = frame.scene
    per_object = np.array([frame.colors.get(o.name, o.color) for o in scene.objects], dtype=float).reshape(-1, 3)
    return per_object[frame.pose.poly_object] if len(per_object) else np.zeros((0, 3))


def render(frame: Frame, renderer: Renderer, *, shading: str | None = None,
           ids: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
    """The frame's RGB picture (H, W, 3 uint8) and, with `ids`, its polygon-id
    buffer. `shading` overrides the program's SHADING (the command line's
    choice). A subdivided picture's id buffer names the body file's polygons,
    as an unsubdivided one does."""
    s = frame.settings
    pose = frame.pose
    colors = polygon_colors(frame)
    if s.subdivide:
        sub = frame.scene.subdivided(s.subdivide)
        mesh, colors = sub.mesh, colors[sub.rules.origin]
        points, normals = sub.rules.frame(pose.points)   # kept by the rules: drawn at once, below
    else:
        mesh, points, normals = frame.scene.mesh(), pose.points, pose.normals
    rgb, id_buffer = renderer.draw(mesh, points, normals, colors, frame.camera, light=s.light, ambient=s.ambient,
                                   intensity=s.intensity, background=s.background, shading=shading or s.shading,
                                   ids=ids, antialias=s.antialias)
    if not s.subdivide:
        return rgb, id_buffer
    if id_buffer is not None:
        id_buffer = np.where(id_buffer >= 0, sub.rules.origin[np.maximum(id_buffer, 0)], -1).astype(id_buffer.dtype)
    return rgb, id_buffer
