"""Generate `examples/hand.body`: a right hand organised as the paper's.

    python examples/make_hand.py > examples/hand.body
    python examples/make_hand.py -o examples/hand.body

Catmull's hand had "some 270 corner points … about 350 polygons" in sixteen
parts: the palm, and three parts for the thumb and for each finger, in a tree
(PALM → INDEX1 → INDEX2 → INDEX3, and so on; part 1 is the knuckle). This
script builds a body of that size and organisation from a few measurements,
so that the hand is a program rather than a table of numbers, and writes it in
the paper's body format (docs/bodies.md).

Where the hand is. Units are about a centimetre. At rest the hand lies flat,
palm down: +y runs from the wrist (y = 0) to the fingertips (the middle
finger's tip is at y ≈ 18.9), +z is the back of the hand, and the thumb is on
the −x side: a right hand seen from above. The middle finger lies along the
y axis.

The surface is closed. Every edge of every polygon is shared by exactly two
polygons, and each polygon's points run counter-clockwise seen from outside,
so every normal points out (`orient` turns polygons round until they agree,
`check_closed` checks the result).

* The palm is a tube of three cross-sections of 24 points (at the wrist, in
  the middle of the palm, and under the knuckles), closed at the wrist by a
  fan round the wrist's centre. At its far end the tube meets the four finger
  rings (six points each, which belong to the palm) and three web quads that
  join each finger's side to its neighbour's. On the radial side near the
  wrist two of the tube's quads are left out, and a collar of six quads joins
  that hole to the thumb's ring: the ball of the thumb. These five rings are
  the palm's openings, the only places where its surface is not closed on its
  own.
* Each part of a digit is a tube of hexagonal rings. Its first band of
  polygons borrows the ring of its father (`↑n`), so when the part turns the
  band stretches across the joint: the skin of the knuckle flexes, as the
  paper's joints did. The bands across the second and third joints, which
  bend furthest, are triangles, so that no polygon twists out of its plane.
  The last part of each digit is capped by a fan round the fingertip.

The axes. Every joint turns about an axis through the joint's centre: a point
of the father that no polygon uses (as the paper's FLAP1 has point 5 only for
FLAP2's axis). AXIS 1 of each part is its flexion, perpendicular to the plane
of the joint's centre p2, the part's own palm-side point p1 and its father's
palm-side point p3 (docs/design.md, Pose: direction normalize((p1 − p2) × (p3 − p2)), a
positive angle turns p1 toward p3), so positive angles curl the digit toward
the palm; named positions OPEN=0 and CLOSED (a fist). The first part of each
finger, and THUMB1, have AXIS 2, the spread: for a finger, about the palm's
normal through the knuckle (defined by the next joint's centre and the
neighbour's knuckle), positive toward the little finger; for the thumb, away
from the index finger. Named positions TOGETHER=0 and SPREAD. The palm has
three axes through the centre of the wrist: TURN about the middle finger's
line (DOWN=0 palm down, SIDE=90 thumb up, UP=180 palm up), the bend of the
wrist (STRAIGHT, BENT, BACK) and its swing from side to side (STRAIGHT,
RADIAL, ULNAR). Every axis is checked here against the direction it is meant
to have. Every axis has a RANGE, the angles a real hand's joint can reach
(FINGER_RANGES and the others below): the compiler, the VM and the teletype
refuse to bend a finger backwards or a wrist past what it can do.

Point 1 of every part is its far end (the centre of its next joint, or the
fingertip), so `WHERE INDEX3` tells where the index fingertip is; point 1 of
the palm is the centre of the wrist.

The output is deterministic: the same text on every run.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, field

import numpy as np

SKIN = (0.93, 0.75, 0.63)
RING = 6   # points round each digit
LOOP = 24  # points round each cross-section of the palm
X, Y, Z = np.eye(3)

# ---------------------------------------------------------------- the measurements


@dataclass(frozen=True)
class Finger:
    name: str
    x: float                             # across the hand, at the knuckle
    knuckle: float                       # y of the knuckle (the first joint's centre)
    lengths: tuple[float, float, float]  # knuckle → second joint → third joint → tip
    width: tuple[float, float]           # half width at the knuckle and at the tip
    depth: tuple[float, float]           # half thickness at the knuckle and at the tip
    closed: tuple[float, float, float]   # CLOSED of each part's flexion, degrees
    spread: float                        # SPREAD of the first part (positive: toward the little finger)
    splay: float                         # how far the finger points outward at rest, degrees


FINGERS = (
    Finger("INDEX", -2.04, 9.45, (4.0, 2.4, 1.9), (1.14, 0.9), (0.84, 0.64), (88, 100, 70), -15, -2.0),
    Finger("MIDDLE", 0.0, 9.75, (4.4, 2.7, 2.0), (1.17, 0.92), (0.86, 0.66), (90, 102, 70), -5, 0.0),
    Finger("RING", 1.99, 9.4, (4.1, 2.6, 1.95), (1.1, 0.86), (0.82, 0.62), (92, 100, 68), 10, 1.5),
    Finger("LITTLE", 3.8, 8.6, (3.2, 1.9, 1.75), (0.95, 0.74), (0.72, 0.55), (89, 91, 62), 20, 4.0),
)

# The thumb: the centre of its joint with the wrist (inside the ball of the
# thumb), its direction at rest, the way its pad faces (the way it closes),
# the lengths of its parts, how far each part is turned back from the one
# before at rest, and the half width and half thickness at each joint and the tip.
THUMB_BASE = np.array([-2.0, 2.0, -0.75])
THUMB_DIRECTION = np.array([-0.6, 0.78, -0.14])
THUMB_PAD = np.array([0.8, 0.2, -0.6])
THUMB_LENGTHS = (3.7, 2.7, 2.3)
THUMB_BACK = (0.0, 8.0, 6.0)
THUMB_WIDTH = (1.45, 1.05, 1.0, 0.85)
THUMB_DEPTH = (1.2, 1.0, 0.9, 0.72)
THUMB_CLOSED = (35, 45, 65)
THUMB_SPREAD = 20

# How far each joint can turn (its RANGE), in degrees, as a real hand's do.
# A finger's joints straighten and go a few degrees past straight, no more;
# each bends somewhat past its CLOSED, the middle joint furthest. The knuckles
# spread a little either way. The thumb's joints have their own ranges (its
# last joint bends back further than a finger's), and the wrist turns the
# palm from down to up, bends and swings as a forearm and a wrist can.
FINGER_RANGES = ((-5, 100), (-5, 110), (-5, 90))
FINGER_SPREAD_RANGE = (-25, 25)
THUMB_RANGES = ((-15, 50), (-10, 60), (-15, 80))
THUMB_SPREAD_RANGE = (-10, 50)
WRIST_RANGES = ((-10, 185), (-70, 80), (-35, 20))  # turn, bend, swing
THUMB_RING_OUT = 1.1  # how far along the thumb from its joint's centre the palm's thumb ring is

# The ring before a joint and the ring after it stand this far from the joint's
# centre, as a fraction of the digit's depth there: the skin that stretches.
JOINT_GAP = 0.55
# How far before the fingertip the last ring is, as a fraction of the depth there.
TIP = 0.8

# The palm's cross-sections: y; x of the radial and the ulnar edge; z of the
# back and of the palm side; how much the back arches down toward the edges;
# how much the edges are rounded; how much the back rises over each knuckle.
WRIST_SECTION = (0.0, -2.45, 2.8, 1.35, -1.55, 0.25, 0.5, 0.0)
MIDDLE_SECTION = (4.8, -3.15, 4.4, 1.25, -1.45, 0.35, 0.45, 0.0)
KNUCKLE_SECTION = (8.2, -3.05, 4.6, 1.05, -1.3, 0.3, 0.45, 0.12)

# ---------------------------------------------------------------- a little mesh builder

Handle = tuple[str, int]  # (object, point number)


@dataclass
class Part:
    name: str
    father: str | None
    points: list[np.ndarray] = field(default_factory=list)
    polygons: list[list[Handle]] = field(default_factory=list)
    # (p1, p2, p3), the named positions, the range
    axes: list[tuple[tuple[Handle, Handle, Handle], list[tuple[str, float]], tuple[float, float]]] = \
        field(default_factory=list)

    def add(self, p) -> Handle:
        self.points.append(np.asarray(p, dtype=float))
        return (self.name, len(self.points))

    def ring(self, centre, u, n, rx, rz) -> list[Handle]:
        """RING points round `centre`, across the direction u: point 0 on the
        back (+n), then on toward the side s = u × n, point 3 on the palm side."""
        s = np.cross(u, n)
        out = []
        for j in range(RING):
            psi = math.radians(90.0 - 360.0 / RING * j)
            out.append(self.add(centre + rx * math.cos(psi) * s + rz * math.sin(psi) * n))
        return out


def band(part: Part, a: list[Handle], b: list[Handle], triangles: bool = False) -> None:
    """Polygons joining two rings of equal length, point j to point j."""
    k = len(a)
    for j in range(k):
        a0, a1, b0, b1 = a[j], a[(j + 1) % k], b[j], b[(j + 1) % k]
        if triangles:
            part.polygons += [[a0, a1, b1], [a0, b1, b0]]
        else:
            part.polygons.append([a0, a1, b1, b0])


def fan(part: Part, loop: list[Handle], centre: Handle) -> None:
    k = len(loop)
    for j in range(k):
        part.polygons.append([loop[j], loop[(j + 1) % k], centre])


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def turn(v, axis, degrees) -> np.ndarray:
    """v turned about the unit axis by degrees (right-hand rule)."""
    t = math.radians(degrees)
    return v * math.cos(t) + np.cross(axis, v) * math.sin(t) + axis * np.dot(axis, v) * (1 - math.cos(t))


def lerp(a, b, t):
    return a + (b - a) * t


class Hand:
    def __init__(self) -> None:
        self.parts: dict[str, Part] = {}

    def part(self, name: str, father: str | None = None) -> Part:
        self.parts[name] = Part(name, father)
        return self.parts[name]

    def pos(self, h: Handle) -> np.ndarray:
        return self.parts[h[0]].points[h[1] - 1]

    def axis(self, part: Part, p1: Handle, p2: Handle, p3: Handle, want, positions, limits) -> None:
        """An AXIS through p2 that must lie along `want`: p1 and p3 are
        swapped if need be, so that a positive angle turns the way `want` says;
        `limits` is its RANGE."""
        d = unit(np.cross(self.pos(p1) - self.pos(p2), self.pos(p3) - self.pos(p2)))
        want = unit(want)
        if np.dot(d, want) < 0:
            p1, p3, d = p3, p1, -d
        assert np.dot(d, want) > 0.9999, (part.name, d, want)
        assert all(limits[0] <= v <= limits[1] for _, v in positions), (part.name, positions, limits)
        part.axes.append(((p1, p2, p3), positions, limits))


# ---------------------------------------------------------------- the hand

def build() -> Hand:
    hand = Hand()
    palm = hand.part("PALM")
    wrist = palm.add([0.0, 0.0, 0.0])  # point 1: the centre of the wrist

    # The palm holds the centre of each digit's first joint, and its first ring.
    knuckles: dict[str, Handle] = {}
    rings: dict[str, list[Handle]] = {}
    frames: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for f in FINGERS:
        frames[f.name] = (turn(Y, -Z, f.splay), Z)
        knuckles[f.name] = palm.add([f.x, f.knuckle, 0.0])
    thumb_u = unit(THUMB_DIRECTION)
    thumb_n = unit(-THUMB_PAD - np.dot(-THUMB_PAD, thumb_u) * thumb_u)  # the way the thumbnail faces
    knuckles["THUMB"] = palm.add(THUMB_BASE)
    for f in FINGERS:
        u, n = frames[f.name]
        c = hand.pos(knuckles[f.name])
        rings[f.name] = palm.ring(c - JOINT_GAP * f.depth[0] * u, u, n, f.width[0], f.depth[0])
    rings["THUMB"] = palm.ring(THUMB_BASE + THUMB_RING_OUT * thumb_u, thumb_u, thumb_n,
                               THUMB_WIDTH[0], THUMB_DEPTH[0])

    # The far end of the palm: the finger rings and the webs between them make
    # one loop of 24 points, which the palm's last cross-section joins.
    I, M, R, L = (rings[f.name] for f in FINGERS)
    far = [I[4], I[5], I[0], I[1], M[5], M[0], M[1], R[5], R[0], R[1], L[5], L[0], L[1], L[2],
           L[3], L[4], R[2], R[3], R[4], M[2], M[3], M[4], I[2], I[3]]
    assert len(far) == LOOP
    for a, b in ((I, M), (M, R), (R, L)):
        palm.polygons.append([a[1], a[2], b[4], b[5]])  # the web between two fingers

    # The cross-sections have a column for each point of that loop: it keeps
    # the point's place across the hand, and its side (back or palm).
    far_pos = [hand.pos(h) for h in far]
    lo, hi = far_pos[0][0], far_pos[12][0]  # the radial and the ulnar edge of the knuckle row

    def section(y, x0, x1, top, bottom, arch, rounding, bumps) -> list[Handle]:
        """24 points at height y: each column's x scaled from the knuckle row
        onto [x0, x1] (x = 0, the middle finger's line, stays), on the back at
        z = top, arched down toward the edges, or on the palm side at
        z = bottom; the columns near the edges drawn in toward the middle to
        round the sides; the back raised over each knuckle by `bumps`."""
        out = []
        for j, p in enumerate(far_pos):
            x = x0 * p[0] / lo if p[0] < 0 else x1 * p[0] / hi
            t = (p[0] - lo) / (hi - lo)
            shrink = 1.0 - rounding * max(0.0, 1.0 - min(t, 1 - t) / 0.12) ** 2
            if p[2] > 0:
                z = top * (1.0 - arch * (2 * t - 1) ** 2) + (bumps if j in (2, 5, 8, 11) else 0.0)
            else:
                z = bottom
            out.append(palm.add([x, y, z * shrink]))
        return out

    wrist_loop = section(*WRIST_SECTION)
    middle_loop = section(*MIDDLE_SECTION)
    knuckle_loop = section(*KNUCKLE_SECTION)

    fan(palm, wrist_loop, wrist)
    # The thumb's hole: the quads of columns 23–0–1 between the wrist and the
    # middle of the palm are left out, and a collar joins the hole to the ring.
    for j in range(LOOP):
        if j not in (23, 0):
            k = (j + 1) % LOOP
            palm.polygons.append([wrist_loop[j], wrist_loop[k], middle_loop[k], middle_loop[j]])
    band(palm, middle_loop, knuckle_loop)
    band(palm, knuckle_loop, far)
    hole = [wrist_loop[23], wrist_loop[0], wrist_loop[1], middle_loop[1], middle_loop[0], middle_loop[23]]
    palm.polygons += collar(hand, hole, rings["THUMB"], thumb_u)

    # The fingers, and the thumb, whose parts turn back a little at rest.
    for f in FINGERS:
        u, n = frames[f.name]
        digit(hand, f.name, knuckles[f.name], rings[f.name], [(u, n)] * 3, f.lengths,
              [lerp(f.width[0], f.width[1], t) for t in (0, 0.45, 0.8, 1.0)],
              [lerp(f.depth[0], f.depth[1], t) for t in (0, 0.45, 0.8, 1.0)], f.closed, FINGER_RANGES)
    side = np.cross(thumb_u, thumb_n)
    thumb_frames = [(turn(thumb_u, side, back), turn(thumb_n, side, back)) for back in np.cumsum(THUMB_BACK)]
    digit(hand, "THUMB", knuckles["THUMB"], rings["THUMB"], thumb_frames, THUMB_LENGTHS,
          THUMB_WIDTH, THUMB_DEPTH, THUMB_CLOSED, THUMB_RANGES, one_ring_first=True)

    # The palm's axes, through the centre of the wrist (all in the plane y = 0,
    # or on the middle finger's line x = 0, so that each is exact).
    middle = knuckles["MIDDLE"]
    turning, bending, swinging = WRIST_RANGES
    hand.axis(palm, wrist_loop[1], wrist, wrist_loop[5], Y, [("DOWN", 0), ("SIDE", 90), ("UP", 180)], turning)
    hand.axis(palm, middle, wrist, wrist_loop[20], -X, [("STRAIGHT", 0), ("BENT", 50), ("BACK", -40)], bending)
    hand.axis(palm, middle, wrist, knuckles["INDEX"], Z, [("STRAIGHT", 0), ("RADIAL", 15), ("ULNAR", -25)], swinging)
    # The spreads: each finger about the palm's normal through its knuckle.
    names = [f.name for f in FINGERS]
    for i, f in enumerate(FINGERS):
        part = hand.parts[f"{f.name}1"]
        other = knuckles[names[i + 1] if i + 1 < len(names) else names[i - 1]]
        hand.axis(part, (part.name, 1), knuckles[f.name], other, -Z, [("TOGETHER", 0), ("SPREAD", f.spread)],
                  FINGER_SPREAD_RANGE)
    t1 = hand.parts["THUMB1"]
    away = -np.cross(thumb_u, hand.pos(knuckles["INDEX"]) - THUMB_BASE)
    hand.axis(t1, (t1.name, 1), knuckles["THUMB"], knuckles["INDEX"], away,
              [("TOGETHER", 0), ("SPREAD", THUMB_SPREAD)], THUMB_SPREAD_RANGE)
    return hand


def collar(hand: Hand, hole: list[Handle], ring: list[Handle], outward) -> list[list[Handle]]:
    """Quads joining the boundary of a hole to a ring of as many points, the
    ring taken in the direction and from the point that twist it least."""
    hp = [hand.pos(h) for h in hole]
    rp = [hand.pos(h) for h in ring]

    def winding(ps) -> float:
        return float(np.dot(sum(np.cross(a, b) for a, b in zip(ps, ps[1:] + ps[:1])), outward))

    if (winding(hp) > 0) != (winding(rp) > 0):
        ring, rp = ring[::-1], rp[::-1]
    k = len(hole)
    best = min(range(k), key=lambda s: sum(np.linalg.norm(hp[j] - rp[(j + s) % k]) ** 2 for j in range(k)))
    ring = ring[best:] + ring[:best]
    return [[hole[j], hole[(j + 1) % k], ring[(j + 1) % k], ring[j]] for j in range(k)]


def digit(hand: Hand, name: str, knuckle: Handle, base_ring: list[Handle], frames, lengths,
          widths, depths, closed, ranges, one_ring_first: bool = False) -> None:
    """The three parts of a digit, growing from the palm's ring `base_ring`
    and turning first about the joint centre `knuckle`, a point of the palm.
    `frames` gives each part's direction u and its back n; `widths` and
    `depths` the half sizes at each joint and at the tip, `ranges` the
    RANGE of each part's flexion. With
    `one_ring_first`, the first part has a single ring, before its far joint
    (the thumb's first part, whose near end is the palm's collar)."""
    father, father_ring, joint = "PALM", base_ring, knuckle
    centre = hand.pos(knuckle)
    for k, (u, n) in enumerate(frames):
        part = hand.part(f"{name}{k + 1}", father)
        tip = k == 2
        end = centre + lengths[k] * u
        far_end = part.add(end)  # point 1: the next joint's centre, or the fingertip
        own = []
        if k > 0 or not one_ring_first:
            own.append(part.ring(centre + JOINT_GAP * depths[k] * u, u, n, widths[k], depths[k]))
        back = (TIP if tip else JOINT_GAP) * depths[k + 1]
        own.append(part.ring(end - back * u, u, n, widths[k + 1], depths[k + 1]))
        band(part, father_ring, own[0], triangles=k > 0)  # across the joint
        for a, b in zip(own, own[1:]):
            band(part, a, b)
        if tip:
            fan(part, own[-1], far_end)
        # Flexion: through the joint's centre, turning this part's palm-side
        # point toward its father's, about −s: positive curls toward the palm.
        hand.axis(part, own[0][3], joint, father_ring[3], -np.cross(u, n), [("OPEN", 0), ("CLOSED", closed[k])],
                  ranges[k])
        father, father_ring, joint, centre = part.name, own[-1], far_end, end


# ---------------------------------------------------------------- orienting, checking, writing

def _edges(poly):
    return list(zip(poly, poly[1:] + poly[:1]))


def orient(hand: Hand) -> None:
    """Turn polygons round until each edge is run in opposite directions by
    its two polygons, and then all of them if the normals point in."""
    polys = [(part, i) for part in hand.parts.values() for i in range(len(part.polygons))]
    by_edge: dict[frozenset, list[int]] = {}
    for index, (part, i) in enumerate(polys):
        for a, b in _edges(part.polygons[i]):
            by_edge.setdefault(frozenset((a, b)), []).append(index)
    bad = [sorted(e) for e, ps in by_edge.items() if len(ps) != 2]
    assert not bad, f"edges not shared by exactly two polygons: {bad[:3]}"
    done = [False] * len(polys)
    for seed in range(len(polys)):
        if done[seed]:
            continue
        done[seed] = True
        stack = [seed]
        while stack:
            part, i = polys[stack.pop()]
            for a, b in _edges(part.polygons[i]):
                for j in by_edge[frozenset((a, b))]:
                    if done[j]:
                        continue
                    other, oi = polys[j]
                    if (a, b) in _edges(other.polygons[oi]):  # runs the same way: turn it round
                        other.polygons[oi] = other.polygons[oi][::-1]
                    done[j] = True
                    stack.append(j)
    volume = 0.0
    for part, i in polys:
        ps = [hand.pos(h) for h in part.polygons[i]]
        volume += sum(np.dot(ps[0], np.cross(a, b)) for a, b in zip(ps[1:-1], ps[2:])) / 6.0
    if volume < 0:
        for part in hand.parts.values():
            part.polygons = [p[::-1] for p in part.polygons]


def check_closed(hand: Hand) -> None:
    """Every directed edge once, and its reverse once."""
    edges = [e for part in hand.parts.values() for poly in part.polygons for e in _edges(poly)]
    assert len(edges) == len(set(edges)), "an edge is run twice in the same direction"
    present = set(edges)
    assert all((b, a) in present for a, b in edges), "an edge belongs to one polygon only"


def _number(v: float) -> str:
    text = f"{v:.4f}"
    return "0.0000" if text == "-0.0000" else text


def body_text(hand: Hand) -> str:
    n_points = sum(len(p.points) for p in hand.parts.values())
    n_polys = sum(len(p.polygons) for p in hand.parts.values())
    out = [
        "# A right hand after Catmull (1972): the palm, and three parts for the",
        f"# thumb and for each finger; {n_points} points, {n_polys} polygons, one closed surface.",
        "# Generated by examples/make_hand.py, which explains how; do not edit it by",
        "# hand, but change the generator and run",
        "#     python examples/make_hand.py -o examples/hand.body",
        "",
    ]
    for part in hand.parts.values():
        def ref(h: Handle, part: Part = part) -> str:
            if h[0] == part.name:
                return str(h[1])
            assert h[0] == part.father, (part.name, h)
            return f"↑{h[1]}"

        out.append(f"NAME={part.name}")
        if part.father:
            out.append(f"FATHER={part.father}")
        out.append("COLOR=" + " ".join(f"{c:g}" for c in SKIN))
        out.append("POINTS")
        out += [f"{i} {_number(p[0])} {_number(p[1])} {_number(p[2])}" for i, p in enumerate(part.points, start=1)]
        out.append("POLYGONS")
        out += [" ".join(ref(h) for h in poly) for poly in part.polygons]
        for number, (refs, positions, limits) in enumerate(part.axes, start=1):
            out.append(f"AXIS {number} " + " ".join(ref(h) for h in refs))
            out.append(f"RANGE {limits[0]:g} {limits[1]:g}")
            out += [f"{k}={v:g}" for k, v in positions]
        out += [f"END {part.name}", ""]
    return "\n".join(out)


def hand_body_text() -> str:
    hand = build()
    orient(hand)
    check_closed(hand)
    return body_text(hand)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", help="write the body here (default: standard output)")
    args = parser.parse_args(argv)
    text = hand_body_text()
    if args.output:
        with open(args.output, "w", encoding="utf-8") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
