"""Catmull–Clark subdivision written the textbook way — a face, an edge and a
point at a time, with dictionaries — as the second opinion that the sparse
rules of `mop.runtime.subdivide` are checked against. Slow and plain on
purpose: each rule reads as the 1978 paper (and docs/renderer.md) states it,
boundaries and non-manifold edges as creases, points on three or more creases
as corners."""

from __future__ import annotations


def subdivide(points: list[tuple[float, float, float]], faces: list[list[int]]):
    """One level: (new points, new faces), new points numbered old points
    first, then one per edge in order of first appearance, then one per face."""
    def avg(ps):
        return tuple(sum(c) / len(ps) for c in zip(*ps))

    face_pts = [avg([points[v] for v in f]) for f in faces]
    edge_faces: dict[tuple[int, int], list[int]] = {}
    for fi, f in enumerate(faces):
        for i, v in enumerate(f):
            w = f[(i + 1) % len(f)]
            edge_faces.setdefault((min(v, w), max(v, w)), []).append(fi)
    edges = sorted(edge_faces)
    edge_pt = {}
    for e in edges:
        a, b = points[e[0]], points[e[1]]
        fs = edge_faces[e]
        if len(fs) == 2:
            edge_pt[e] = avg([a, b, face_pts[fs[0]], face_pts[fs[1]]])
        else:
            edge_pt[e] = avg([a, b])
    new_points = []
    for v, p in enumerate(points):
        v_edges = [e for e in edges if v in e]
        v_faces = [fi for fi, f in enumerate(faces) for u in f if u == v]
        creases = [e for e in v_edges if len(edge_faces[e]) != 2]
        if not v_faces or len(creases) >= 3:
            new_points.append(p)
        elif len(creases) == 2:
            a = points[creases[0][0] + creases[0][1] - v]
            b = points[creases[1][0] + creases[1][1] - v]
            new_points.append(tuple((x + 6 * y + z) / 8 for x, y, z in zip(a, p, b)))
        else:
            k = len(v_edges)
            q = avg([face_pts[fi] for fi in v_faces])
            r = avg([avg([points[e[0]], points[e[1]]]) for e in v_edges])
            new_points.append(tuple((qc + 2 * rc + (k - 3) * pc) / k for qc, rc, pc in zip(q, r, p)))
    n = len(points)
    edge_index = {e: n + i for i, e in enumerate(edges)}
    new_points += [edge_pt[e] for e in edges] + face_pts
    new_faces = []
    for fi, f in enumerate(faces):
        for i, v in enumerate(f):
            w, u = f[(i + 1) % len(f)], f[i - 1]
            new_faces.append([v, edge_index[(min(v, w), max(v, w))], n + len(edges) + fi,
                              edge_index[(min(u, v), max(u, v))]])
    return new_points, new_faces
