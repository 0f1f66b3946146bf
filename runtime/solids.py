"""Closed surfaces: which polygons of a scene enclose a solid, so that the
renderer may leave out their back faces (csrc/raster.h, `poly_solid`).

A closed surface here is a set of polygons, connected through shared edges,
in which every polygon has three or more distinct corners and every edge
a→b of a polygon is the edge b→a of exactly one other polygon: the surface
has no border, no edge is shared three ways, and all its polygons are listed
the same way round (outward or inward: the renderer tells which from the
surface's volume each frame). The paper's hand, a torus, a cube are; a single
flap, a box with a missing lid, two polygons sharing an edge the same way
round are not, and are always drawn whole.

This depends only on the polygon table, not on where the points are, so it is
worked out once for a scene and reused for every frame."""

from __future__ import annotations

import numpy as np


# The tables last asked about, and their answers: the studio makes a new
# scene, and so a new mesh, for every save of the program, whose bodies are
# mostly the same (the answer took 8 ms of the first picture of each save).
_KNOWN: dict[tuple[bytes, bytes, int], tuple[np.ndarray, int]] = {}
_KNOWN_MOST = 4


def closed_surfaces(poly_vertices: np.ndarray, poly_start: np.ndarray, n_points: int) -> tuple[np.ndarray, int]:
    """(poly_solid, n_solids): for each polygon the index of the closed surface
    it belongs to, or −1; surfaces are numbered in order of their first polygon.

    poly_vertices and poly_start are a valid polygon table over n_points points
    (the renderer checks that before it asks)."""
    key = (np.asarray(poly_vertices, dtype=np.int64).tobytes(), np.asarray(poly_start, dtype=np.int64).tobytes(),
           int(n_points))
    known = _KNOWN.get(key)
    if known is None:
        known = _KNOWN[key] = _closed_surfaces(poly_vertices, poly_start, n_points)
        while len(_KNOWN) > _KNOWN_MOST:
            del _KNOWN[next(iter(_KNOWN))]
    solid, n_solids = known
    return solid.copy(), n_solids


def _closed_surfaces(poly_vertices: np.ndarray, poly_start: np.ndarray, n_points: int) -> tuple[np.ndarray, int]:
    verts = np.asarray(poly_vertices, dtype=np.int64)
    starts = np.asarray(poly_start, dtype=np.int64)
    n_polys = len(starts) - 1
    solid = np.full(n_polys, -1, dtype=np.int32)
    if n_polys == 0 or len(verts) == 0:
        return solid, 0
    counts = np.diff(starts)
    poly_of = np.repeat(np.arange(n_polys), counts)
    # Each corner's successor around its own polygon.
    nxt = np.arange(len(verts)) + 1
    last = starts[1:][counts > 0] - 1
    nxt[last] = starts[:-1][counts > 0]
    a, b = verts, verts[nxt]

    # A polygon fit for a surface: three corners or more, none repeated.
    fit = counts >= 3
    corner_key = poly_of * n_points + verts
    order = np.argsort(corner_key, kind="stable")
    repeated = corner_key[order][1:] == corner_key[order][:-1]
    fit[poly_of[order][1:][repeated]] = False

    # Every directed edge once, its reverse once.
    size = max(int(n_points), 1)
    key = a * size + b
    unique, first, times = np.unique(key, return_index=True, return_counts=True)
    reverse = b * size + a
    at = np.searchsorted(unique, reverse)
    at_ok = at < len(unique)
    has_reverse = np.zeros(len(key), dtype=bool)
    has_reverse[at_ok] = unique[at[at_ok]] == reverse[at_ok]
    once = times[np.searchsorted(unique, key)] == 1
    reverse_once = np.zeros(len(key), dtype=bool)
    reverse_once[has_reverse] = times[at[has_reverse]] == 1
    paired = once & has_reverse & reverse_once & (a != b)

    # A polygon with any unpaired edge is on a border; every polygon joined to
    # it through shared edges is then not part of a closed surface either.
    good_corner = paired & fit[poly_of]
    partner = np.full(len(key), -1, dtype=np.int64)
    partner[has_reverse] = poly_of[first[at[has_reverse]]]

    parent = np.arange(n_polys)

    def root(p: int) -> int:
        while parent[p] != p:
            parent[p] = parent[parent[p]]
            p = parent[p]
        return p

    # Union along every shared edge, good or not, so a border taints its whole piece.
    link = partner >= 0
    for p, q in zip(poly_of[link].tolist(), partner[link].tolist()):
        rp, rq = root(p), root(q)
        if rp != rq:
            parent[max(rp, rq)] = min(rp, rq)
    roots = np.array([root(p) for p in range(n_polys)])
    bad_roots = np.unique(roots[poly_of[~good_corner]])
    closed = ~np.isin(roots, bad_roots) & fit
    if not closed.any():
        return solid, 0
    labels, numbered = np.unique(roots[closed], return_inverse=True)
    solid[closed] = numbered.astype(np.int32)
    return solid, int(len(labels))
